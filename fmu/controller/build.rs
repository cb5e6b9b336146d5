//! Embeds the gain schedule in the binary: no file is read at run time.
//!
//! The schedule is `synth/schedule/default.json` unless `RIDERLESS_SCHEDULE`
//! names another file (packaging sets it for a user's own bounds). It is read
//! and each segment's `Y(v)⁻¹` factored by the LPV core, so the format and the
//! factorization have one definition each.

use lpv::{Schedule, Segment};
use nalgebra::{Matrix4, RowVector4};
use std::path::PathBuf;

fn main() {
    if let Err(e) = run() {
        eprintln!("controller build: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let manifest = PathBuf::from(env("CARGO_MANIFEST_DIR")?);
    let (path, text, schedule) = lpv::schedule::for_build(&manifest)?;
    let segments = schedule
        .y
        .windows(2)
        .enumerate()
        .map(|(j, pair)| {
            Segment::factor(&pair[0], &pair[1]).ok_or_else(|| {
                format!(
                    "{}: Y is not positive definite on the segment [{}, {}] m/s",
                    path.display(),
                    schedule.v[j],
                    schedule.v[j + 1]
                )
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let out = source(&schedule, &segments, &sha256_hex(text.as_bytes()));
    let out_dir = PathBuf::from(env("OUT_DIR")?);
    std::fs::write(out_dir.join("schedule_data.rs"), out)
        .map_err(|e| format!("cannot write the embedded schedule: {e}"))
}

/// `xs` as Rust literals that read back to the same doubles.
fn list(xs: impl IntoIterator<Item = f64>) -> String {
    xs.into_iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A const nalgebra matrix literal (its storage is column-major).
fn matrix(m: &Matrix4<f64>) -> String {
    let columns: Vec<String> = (0..4)
        .map(|c| format!("[{}]", list((0..4).map(|r| m[(r, c)]))))
        .collect();
    format!(
        "Matrix4::from_array_storage(ArrayStorage([{}]))",
        columns.join(", ")
    )
}

fn row(r: &RowVector4<f64>) -> String {
    let columns: Vec<String> = r.iter().map(|x| format!("[{x:?}]")).collect();
    format!(
        "RowVector4::from_array_storage(ArrayStorage([{}]))",
        columns.join(", ")
    )
}

/// The generated module: the grid data, the factored segments, the provenance.
fn source(schedule: &Schedule, segments: &[Segment], sha256: &str) -> String {
    let n = schedule.v.len();
    let mut out = String::from("use nalgebra::{ArrayStorage, Matrix4, RowVector4};\n");
    let mut line = |text: String| {
        out.push_str(&text);
        out.push('\n');
    };
    line("/// Grid speeds `v_j` (m/s).".into());
    line(format!(
        "pub const V: [f64; {n}] = [{}];",
        list(schedule.v.iter().copied())
    ));
    line("/// `Y_j`.".into());
    line(format!("pub const Y: [Matrix4<f64>; {n}] = ["));
    schedule
        .y
        .iter()
        .for_each(|y| line(format!("    {},", matrix(y))));
    line("];\n/// `K_bar_j`.".into());
    line(format!("pub const K_BAR: [RowVector4<f64>; {n}] = ["));
    schedule
        .k_bar
        .iter()
        .for_each(|k| line(format!("    {},", row(k))));
    line("];\n/// Each segment's factored `Y(v)⁻¹` (see `lpv::Segment`).".into());
    line(format!(
        "pub const SEGMENTS: [lpv::Segment; {}] = [",
        segments.len()
    ));
    for segment in segments {
        line(format!(
            "    lpv::Segment {{ p: [{}], lambda: [{}] }},",
            list(segment.p),
            list(segment.lambda)
        ));
    }
    let s = &schedule.settings;
    let settings = format!(
        "gamma = {}, v_min = {}, grid = {}, rho = {}, zeta = {}, omega_n = {}, objective = {}, sample period {} s; {}",
        s.gamma,
        s.v_min,
        s.intervals,
        s.rho,
        s.zeta,
        s.omega_n,
        s.objective.name(),
        s.sample_period,
        s.uncertainty.certified(s.decay_rate)
    );
    line("];\n/// The synthesis settings, for the description and documentation.".into());
    line(format!("pub const SETTINGS: &str = {settings:?};"));
    line("/// SHA-256 of the schedule file's bytes.".into());
    line(format!("pub const SHA256: &str = {sha256:?};"));
    out
}

fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn env(name: &str) -> Result<String, String> {
    std::env::var(name).map_err(|_| format!("cargo did not set {name}"))
}
