//! Embeds the packaged bicycle: the one the controller's schedule was designed for.
//!
//! The schedule (`synth/schedule/default.json`, or the file `RIDERLESS_SCHEDULE`
//! names, as for the controller) records its bicycle in both forms; the plant takes
//! it from there, so both FMUs of one build are for the same bicycle by
//! construction. Its canonical matrices become the start values of BicycleLPV's
//! parameters, and its first-order form is what the plant steps with while those
//! parameters keep their start values (exactly, so the paper's bicycle runs on
//! its printed coefficients).

use lpv::bicycle::{Canonical, FirstOrder};
use std::path::PathBuf;

fn main() {
    if let Err(e) = run() {
        eprintln!("bicycle build: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let manifest = PathBuf::from(env("CARGO_MANIFEST_DIR")?);
    let (_, _, schedule) = lpv::schedule::for_build(&manifest)?;
    let bicycle = &schedule.settings.bicycle;
    let out = format!(
        "/// The packaged bicycle's name.\n\
         pub const NAME: &str = {:?};\n\
         /// Its canonical matrices: the parameters' start values.\n\
         pub const CANONICAL: lpv::bicycle::Canonical = {};\n\
         /// Its first-order form, used while the parameters keep their start values.\n\
         pub const FIRST_ORDER: lpv::bicycle::FirstOrder = {};\n",
        bicycle.name,
        canonical(&bicycle.canonical),
        first_order(&bicycle.first_order)
    );
    let out_dir = PathBuf::from(env("OUT_DIR")?);
    std::fs::write(out_dir.join("packaged_bicycle.rs"), out)
        .map_err(|e| format!("cannot write the packaged bicycle: {e}"))
}

/// A 2×2 matrix as a const nalgebra literal (storage is column-major); `{:?}`
/// prints each double so that it reads back to the same bits.
fn matrix2(m: &nalgebra::Matrix2<f64>) -> String {
    format!(
        "nalgebra::Matrix2::from_array_storage(nalgebra::ArrayStorage([[{:?}, {:?}], [{:?}, {:?}]]))",
        m[(0, 0)],
        m[(1, 0)],
        m[(0, 1)],
        m[(1, 1)]
    )
}

fn rows(r: &[[f64; 2]; 2]) -> String {
    format!(
        "[[{:?}, {:?}], [{:?}, {:?}]]",
        r[0][0], r[0][1], r[1][0], r[1][1]
    )
}

fn canonical(c: &Canonical) -> String {
    format!(
        "lpv::bicycle::Canonical {{ m: {}, c1: {}, k0: {}, k2: {}, g: {:?} }}",
        matrix2(&c.m),
        matrix2(&c.c1),
        matrix2(&c.k0),
        matrix2(&c.k2),
        c.g
    )
}

fn first_order(f: &FirstOrder) -> String {
    format!(
        "lpv::bicycle::FirstOrder {{ stiffness_0: {}, stiffness_2: {}, damping_1: {}, steer_input: [{:?}, {:?}], roll_input: [{:?}, {:?}] }}",
        rows(&f.stiffness_0),
        rows(&f.stiffness_2),
        rows(&f.damping_1),
        f.steer_input[0],
        f.steer_input[1],
        f.roll_input[0],
        f.roll_input[1]
    )
}

fn env(name: &str) -> Result<String, String> {
    std::env::var(name).map_err(|_| format!("cargo did not set {name}"))
}
