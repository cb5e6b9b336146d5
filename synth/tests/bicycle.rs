//! `synth bicycle` and `synth --bicycle` as a user runs them.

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

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn the_analysis_names_the_benchmarks_weave_capsize_and_controllability_losses() {
    let dir = std::env::temp_dir().join(format!("synth-bicycle-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("benchmark.json");
    let out = synth(&["bicycle", "benchmark", "--json", json.to_str().unwrap()]);
    let report = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    // Meijaard et al. 2007, Table 2: weave 4.29238253634111, capsize 6.02426201538837 m/s.
    assert!(
        report.contains("weave speed 4.292383 m/s, capsize speed 6.024262 m/s"),
        "{report}"
    );
    assert!(
        report.contains("it is stable, so it only fixes one closed-loop pole"),
        "{report}"
    );
    assert!(
        report.contains("it is unstable: no K(v) stabilizes"),
        "{report}"
    );
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["speeds"].as_array().unwrap().len(), 101);
    assert_eq!(doc["eigenvalues"][50].as_array().unwrap().len(), 4);
    assert_eq!(doc["canonical"]["M"][0][0], 80.81722);
    let losses = doc["controllability_losses"].as_array().unwrap();
    assert!(losses.iter().any(|l| l["stable"] == true), "{losses:?}");
}

#[test]
fn a_bicycle_that_is_neither_shipped_nor_a_file_is_refused_naming_it() {
    for args in [
        vec!["bicycle", "penny-farthing"],
        vec!["--bicycle", "penny-farthing"],
    ] {
        let out = synth(&args);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("--bicycle penny-farthing"), "{err}");
        assert!(err.contains("paper, benchmark"), "{err}");
    }
}

#[test]
fn a_schedule_for_the_benchmark_bicycle_verifies_and_records_its_bicycle() {
    // [1, 8] m/s: from the speed the paper's experiments start at, through the
    // benchmark's self-stable window (4.29-6.02 m/s), into its capsize-unstable range.
    let dir = std::env::temp_dir().join(format!("synth-benchmark-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("benchmark-schedule.json");
    let out = synth(&[
        "--bicycle",
        "benchmark",
        "--gamma",
        "8",
        // The nominal design: the default's ±20 % set certifies a smaller decay at its vertices.
        "--uncertainty",
        "0",
        "--quiet",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let schedule = synth::Schedule::from_json(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_eq!(schedule.settings.bicycle.name, "benchmark");
    assert_eq!(
        schedule.settings.bicycle,
        lpv::Bicycle::benchmark().unwrap(),
        "the file records the bicycle the synthesis used, exactly"
    );
    // Re-verified from the file alone, against the bicycle it records.
    let ver = synth::verify(&schedule, &schedule.settings).expect("verifies");
    assert!(
        ver.lyapunov_plus_rho.margin > 1.0 && ver.damping.margin >= 0.0,
        "{ver:?}"
    );
}

#[test]
fn help_states_the_defaults_a_run_without_flags_records() {
    let help = text(&synth(&["bicycle", "--help"]).stdout);
    let default_of = |flag: &str| -> f64 {
        let line = help
            .lines()
            .find(|l| l.trim_start().starts_with(flag))
            .unwrap_or_else(|| panic!("{flag} is not in the help:\n{help}"));
        let at = line.rfind("(default ").map(|i| i + "(default ".len());
        let value = at.and_then(|i| line[i..].split(')').next());
        match value.and_then(|v| v.parse::<f64>().ok()) {
            Some(x) => x,
            None => panic!("{flag} states no numeric default: {line}"),
        }
    };
    let dir = std::env::temp_dir().join(format!("synth-bicycle-defaults-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("default.json");
    let out = synth(&["bicycle", "--json", json.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let analysis: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let speeds: Vec<f64> = analysis["speeds"]
        .as_array()
        .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
        .unwrap_or_default();
    assert!(speeds.len() > 2, "{analysis}");
    // The speeds are j * step: their last is --v-max, their spacing --step (to rounding).
    assert_eq!(speeds[speeds.len() - 1], default_of("--v-max"));
    assert!((speeds[1] - speeds[0] - default_of("--step")).abs() < 1e-12);
    assert!(
        help.contains(&format!(
            "({}, the default;",
            analysis["bicycle"].as_str().unwrap_or("?")
        )),
        "the help's default bicycle is not the one a run analyses:\n{help}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
