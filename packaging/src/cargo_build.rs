//! Building an FMU's cdylib with cargo, exactly as a user would.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Builds `crate_name` in release mode with its FMI export feature and returns the `.so`.
pub fn build_cdylib(workspace: &Path, crate_name: &str) -> Result<PathBuf, String> {
    // `cargo run` sets CARGO to the cargo that runs us; fall back to PATH.
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(&cargo)
        .current_dir(workspace)
        .args(["build", "--release", "--lib", "-p", crate_name])
        .args(["--features", &format!("{crate_name}/fmu-export")])
        .status()
        .map_err(|e| format!("cannot run {}: {e}", cargo.to_string_lossy()))?;
    if !status.success() {
        return Err(format!("cargo build of {crate_name} failed ({status})"));
    }
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace.join("target"));
    let so = target.join("release").join(format!("lib{crate_name}.so"));
    if !so.is_file() {
        return Err(format!(
            "cargo reported success but {} is missing",
            so.display()
        ));
    }
    Ok(so)
}
