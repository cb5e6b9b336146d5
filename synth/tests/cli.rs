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

/// The flags whose default `synth --help` states.
const FLAGS_WITH_DEFAULTS: [&str; 16] = [
    "--gamma",
    "--v-min",
    "--grid",
    "--rho",
    "--zeta",
    "--omega-n",
    "--objective",
    "--decay-rate",
    "--lmi-margin",
    "--regularization",
    "--state-scale",
    "--uncertainty",
    "--vertex-decay-rate",
    "--nominal-region",
    "--sample-period",
    "--solver",
];

#[test]
fn help_lists_every_flag() {
    let out = synth(&["--help"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    let others = [
        "--out",
        "--allow-uncontrollable",
        "--vertex-region",
        "--computation-delay",
        "--bicycle",
        "--problem-out",
        "--quiet",
    ];
    for flag in FLAGS_WITH_DEFAULTS.iter().chain(&others) {
        assert!(text.contains(flag), "{flag} missing from --help");
    }
}

/// `--flag ... (default X)` of every line of `synth --help` that states a default, joined
/// with the line after it where the text continues there.
fn documented_defaults() -> Vec<(String, String)> {
    let out = synth(&["--help"]);
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let mut entries: Vec<String> = Vec::new();
    for line in text.lines() {
        let trimmed = line.trim_start();
        if trimmed.starts_with("--") {
            entries.push(trimmed.to_string());
        } else if let Some(last) = entries.last_mut() {
            last.push(' ');
            last.push_str(trimmed);
        }
    }
    entries
        .iter()
        .filter_map(|entry| {
            let flag = entry.split_whitespace().next()?.to_string();
            let at = entry.rfind("(default")?;
            let rest = &entry[at + "(default".len()..];
            let value = rest
                .split(')')
                .next()?
                .trim_start_matches([' ', ':'])
                .trim();
            Some((flag, value.to_string()))
        })
        .collect()
}

fn number_in(text: &str, flag: &str) -> f64 {
    match text.parse::<f64>() {
        Ok(x) => x,
        Err(_) => panic!("{flag}: the documented default {text:?} is not a number"),
    }
}

#[test]
fn help_states_the_defaults_the_default_schedule_records() {
    // The committed default schedule is what `synth` with no flags writes
    // (tests/default_schedule.rs checks that); its settings are the defaults a user gets.
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/schedule/default.json");
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let schedule: serde_json::Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    let recorded = &schedule["settings"];
    let number = |key: &str| match recorded[key].as_f64() {
        Some(x) => x,
        None => panic!("{path}: settings.{key} is not a number"),
    };
    let uncertainty = &recorded["uncertainty"];
    let documented = documented_defaults();
    let mut checked = Vec::new();
    for (flag, value) in &documented {
        match flag.as_str() {
            "--gamma" | "--v-min" | "--rho" | "--zeta" | "--omega-n" | "--decay-rate"
            | "--lmi-margin" | "--regularization" | "--sample-period" => {
                let key = flag.trim_start_matches("--").replace('-', "_");
                assert_eq!(number_in(value, flag), number(&key), "{flag}");
            }
            "--grid" => {
                // "h = 0.05 m/s, 80 on [v_min, gamma] = [1, 5]"
                let spacing = value
                    .trim_start_matches("h =")
                    .split_whitespace()
                    .next()
                    .unwrap_or_default();
                assert_eq!(number_in(spacing, flag), number("h"), "{flag}: {value}");
                let intervals = value.split(", ").nth(1).and_then(|s| s.split(' ').next());
                assert_eq!(
                    intervals.map(|n| number_in(n, flag)),
                    Some(number("grid")),
                    "{flag}: {value}"
                );
            }
            "--objective" => assert_eq!(Some(value.as_str()), recorded["objective"].as_str()),
            "--state-scale" => {
                let documented: Vec<f64> = value.split(',').map(|x| number_in(x, flag)).collect();
                let scale: Vec<f64> = recorded["state_scale"]
                    .as_array()
                    .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
                    .unwrap_or_default();
                assert_eq!(documented, scale, "{flag}");
            }
            "--uncertainty" => {
                // One bound for every group.
                for group in ["gravity", "speed_squared", "speed", "input"] {
                    assert_eq!(
                        Some(number_in(value, flag)),
                        uncertainty[group].as_f64(),
                        "{flag}: {group}"
                    );
                }
            }
            "--vertex-decay-rate" => {
                assert_eq!(
                    Some(number_in(value, flag)),
                    uncertainty["decay_rate"].as_f64()
                )
            }
            "--nominal-region" | "--vertex-region" => {
                // Marked "(default)": the region at the vertices is off or on.
                let at_vertices = uncertainty["region"].as_bool().unwrap_or(true);
                assert_eq!(flag == "--vertex-region", at_vertices, "{flag}");
            }
            "--solver" => assert_eq!(Some(value.as_str()), schedule["solver"]["name"].as_str()),
            "--bicycle" | "--out" => {} // not settings of the synthesis: no record to compare
            other => panic!("{other} states a default this test does not check: {value:?}"),
        }
        checked.push(flag.as_str());
    }
    // Every setting with a default is documented (a default left out of --help fails too).
    for flag in FLAGS_WITH_DEFAULTS {
        assert!(
            checked.contains(&flag),
            "{flag} states no default in --help"
        );
    }
}
