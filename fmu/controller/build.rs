//! Embeds the gain schedule in the binary: no file is read at run time.
//!
//! The schedule is `synth/schedule/default.json` unless `RIDERLESS_SCHEDULE`
//! names another file (packaging sets it for a user's own bounds). It is read
//! with synth's own reader, so the format has one definition.

use std::fmt::Write as _;
use std::path::PathBuf;

include!("src/segment.rs");

fn main() {
    if let Err(e) = run() {
        eprintln!("controller build: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let manifest = PathBuf::from(env("CARGO_MANIFEST_DIR")?);
    let path = match std::env::var_os("RIDERLESS_SCHEDULE") {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => manifest.join("../../synth/schedule/default.json"),
    };
    println!("cargo:rerun-if-env-changed=RIDERLESS_SCHEDULE");
    println!("cargo:rerun-if-changed={}", path.display());
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read the schedule {}: {e}", path.display()))?;
    let schedule = synth::Schedule::from_json(&text)
        .map_err(|e| format!("{} is not a gain schedule: {e}", path.display()))?;

    let mut out = String::new();
    let n = schedule.v.len();
    let list = |xs: &mut dyn Iterator<Item = f64>| {
        xs.map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", ")
    };
    writeln!(out, "/// Grid speeds `v_j` (m/s).").ok();
    writeln!(
        out,
        "pub const V: [f64; {n}] = [{}];",
        list(&mut schedule.v.iter().copied())
    )
    .ok();
    writeln!(out, "/// `Y_j`, row-major.").ok();
    writeln!(out, "pub const Y: [[f64; 16]; {n}] = [").ok();
    for y in &schedule.y {
        // nalgebra is column-major; write rows.
        writeln!(
            out,
            "    [{}],",
            list(&mut (0..16).map(|i| y[(i / 4, i % 4)]))
        )
        .ok();
    }
    writeln!(
        out,
        "];\n/// `K_bar_j`.\npub const K_BAR: [[f64; 4]; {n}] = ["
    )
    .ok();
    for k in &schedule.k_bar {
        writeln!(out, "    [{}],", list(&mut k.iter().copied())).ok();
    }
    writeln!(
        out,
        "];\n/// Each segment's factored `Y(v)⁻¹` (see `segment.rs`).\npub const SEGMENTS: [crate::segment::Segment; {}] = [",
        n - 1
    )
    .ok();
    let rows =
        |y: &nalgebra::Matrix4<f64>| -> [f64; 16] { std::array::from_fn(|i| y[(i / 4, i % 4)]) };
    for (j, pair) in schedule.y.windows(2).enumerate() {
        let segment = factor_segment(&rows(&pair[0]), &rows(&pair[1])).ok_or_else(|| {
            format!(
                "{}: Y is not positive definite on the segment [{}, {}] m/s",
                path.display(),
                schedule.v[j],
                schedule.v[j + 1]
            )
        })?;
        writeln!(
            out,
            "    crate::segment::Segment {{ p: [{}], lambda: [{}] }},",
            list(&mut segment.p.iter().copied()),
            list(&mut segment.lambda.iter().copied())
        )
        .ok();
    }
    let s = &schedule.settings;
    let settings = format!(
        "gamma = {}, v_min = {}, grid = {}, rho = {}, zeta = {}, omega_n = {}, objective = {}",
        s.gamma,
        s.v_min,
        s.intervals,
        s.rho,
        s.zeta,
        s.omega_n,
        s.objective.name()
    );
    writeln!(
        out,
        "];\n/// The synthesis settings, for the description and documentation."
    )
    .ok();
    writeln!(out, "pub const SETTINGS: &str = {settings:?};").ok();
    writeln!(out, "/// SHA-256 of the schedule file's bytes.").ok();
    writeln!(
        out,
        "pub const SHA256: &str = {:?};",
        sha256_hex(text.as_bytes())
    )
    .ok();
    let out_dir = PathBuf::from(env("OUT_DIR")?);
    std::fs::write(out_dir.join("schedule_data.rs"), out)
        .map_err(|e| format!("cannot write the embedded schedule: {e}"))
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
