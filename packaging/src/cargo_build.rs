//! Building a model with cargo, exactly as a user would: its `<crate>-fmu`
//! cdylib, and its `describe` binary from the same sources and embedded data.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Environment every build of the model crates gets (e.g. the schedule file).
pub type BuildEnv<'a> = &'a [(&'a str, &'a Path)];

fn cargo(workspace: &Path, env: BuildEnv<'_>, args: &[&str]) -> Result<(), String> {
    // `cargo run` sets CARGO to the cargo that runs us; fall back to PATH.
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut command = Command::new(&cargo);
    command.current_dir(workspace).args(args);
    for (key, value) in env {
        command.env(key, value);
    }
    let status = command
        .status()
        .map_err(|e| format!("cannot run {}: {e}", cargo.to_string_lossy()))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("cargo {} failed ({status})", args.join(" ")))
    }
}

fn target_dir(workspace: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace.join("target"))
}

/// Builds `crate_name`'s FMU binary (the `<crate>-fmu` cdylib) in release mode and returns the `.so`.
pub fn build_cdylib(
    workspace: &Path,
    crate_name: &str,
    env: BuildEnv<'_>,
) -> Result<PathBuf, String> {
    let package = format!("{crate_name}-fmu");
    cargo(workspace, env, &["build", "--release", "-p", &package])?;
    let so = target_dir(workspace)
        .join("release")
        .join(format!("lib{crate_name}_fmu.so"));
    if !so.is_file() {
        return Err(format!(
            "cargo reported success but {} is missing",
            so.display()
        ));
    }
    Ok(so)
}

/// Runs `crate_name`'s `<crate>-describe` binary, which writes `modelDescription.xml`
/// and `documentation_section.html` into `out`.
pub fn describe(
    workspace: &Path,
    crate_name: &str,
    env: BuildEnv<'_>,
    out: &Path,
) -> Result<(), String> {
    let bin = format!("{crate_name}-describe");
    let out = out.to_str().ok_or("the output directory is not UTF-8")?;
    cargo(
        workspace,
        env,
        &[
            "run",
            "--release",
            "-q",
            "-p",
            crate_name,
            "--bin",
            &bin,
            "--",
            out,
        ],
    )
}
