//! The `synth` binary as a user runs it: exit codes and messages.

use std::process::{Command, Output};

fn synth(args: &[&str]) -> Output {
    match Command::new(env!("CARGO_BIN_EXE_synth"))
        .args(args)
        .output()
    {
        Ok(out) => out,
        Err(e) => panic!("cannot run synth: {e}"),
    }
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn bad_values_are_rejected_naming_flag_and_value() {
    for (args, flag, value) in [
        (vec!["--rho", "-0.1"], "--rho", "-0.1"),
        (vec!["--zeta", "1"], "--zeta", "1"),
        (vec!["--zeta", "0"], "--zeta", "0"),
        (vec!["--grid", "1"], "--grid", "1"),
        (vec!["--v-min", "5", "--gamma", "5"], "--v-min", "5"),
        (vec!["--omega-n", "fast"], "--omega-n", "fast"),
        (vec!["--grid", "ten"], "--grid", "ten"),
        (vec!["--objective", "best"], "--objective", "best"),
        (vec!["--solver", "scs"], "--solver", "scs"),
        (vec!["--uncertainty", "1.5"], "--uncertainty", "1.5"),
        (vec!["--uncertainty", "mass=0.1"], "--uncertainty", "mass"),
        (
            vec!["--uncertainty", "gravity=-0.1"],
            "--uncertainty",
            "-0.1",
        ),
        (
            vec!["--vertex-decay-rate", "-1"],
            "--vertex-decay-rate",
            "-1",
        ),
        (vec!["--sample-period", "0"], "--sample-period", "0"),
    ] {
        let out = synth(&args);
        let msg = stderr(&out);
        // Usage errors exit with 2, before any solve.
        assert_eq!(out.status.code(), Some(2), "{args:?}: {msg}");
        assert!(msg.contains(flag) && msg.contains(value), "{args:?}: {msg}");
    }
}

#[test]
fn a_range_containing_v_star_is_refused() {
    let dir = std::env::temp_dir().join(format!("synth-cli-vstar-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("s.json");
    let out = synth(&[
        "--v-min",
        "0",
        "--grid",
        "100",
        "--out",
        file.to_str().unwrap(),
    ]);
    let msg = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{msg}");
    // v* ≈ 0.034 m/s must be named, with the way out.
    assert!(msg.contains("v* = 0.03"), "{msg}");
    assert!(msg.contains("--allow-uncontrollable"), "{msg}");
    assert!(!file.exists(), "no schedule may be written");
}

#[test]
fn an_infeasible_request_is_reported_as_infeasible() {
    let dir = std::env::temp_dir().join(format!("synth-cli-infeasible-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("s.json");
    let path = file.to_str().unwrap();
    // omega_n = 1 rad/s gives r = 1.25 rad/s: the stable mode near -3.73 rad/s must be
    // moved inside the disc, and it is uncontrollable at v ≈ 1.83 m/s. The PBH scan
    // proves the infeasibility before any solve ...
    let out = synth(&["--omega-n", "1", "--grid", "10", "--quiet", "--out", path]);
    let msg = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{msg}");
    assert!(
        msg.contains("infeasible") && msg.contains("v* = 1.83"),
        "{msg}"
    );
    // ... and with the scan overridden Clarabel certifies it.
    let out = synth(&[
        "--omega-n",
        "1",
        "--grid",
        "10",
        "--quiet",
        "--allow-uncontrollable",
        "--out",
        path,
    ]);
    let msg = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{msg}");
    assert!(
        msg.contains("infeasible") && msg.contains("PrimalInfeasible"),
        "{msg}"
    );
    assert!(!file.exists(), "no schedule may be written");
}

#[test]
fn help_lists_every_flag() {
    let out = synth(&["--help"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    for flag in [
        "--gamma",
        "--v-min",
        "--grid",
        "--rho",
        "--zeta",
        "--omega-n",
        "--objective",
        "--out",
        "--allow-uncontrollable",
        "--uncertainty",
        "--vertex-decay-rate",
        "--nominal-region",
        "--sample-period",
        "--computation-delay",
    ] {
        assert!(text.contains(flag), "{flag} missing from --help");
    }
}
