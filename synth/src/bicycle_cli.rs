//! `synth bicycle [NAME|FILE]`: what a bicycle does uncontrolled — eigenvalues
//! against speed, weave and capsize speeds, the speeds where a mode cannot be
//! moved by the steer torque — as a table, and as JSON for figures.

use crate::error::SynthError;
use lpv::bicycle::analysis::{self, ControllabilityLoss, Crossing};
use lpv::Bicycle;
use std::path::{Path, PathBuf};

/// The bicycle named by a command-line value: a shipped name (`paper`,
/// `benchmark`, `paper-whipple`) or the path of a bicycle file.
pub fn load(spec: &str) -> Result<Bicycle, SynthError> {
    if let Some(shipped) = Bicycle::shipped(spec) {
        return Ok(shipped?);
    }
    let path = Path::new(spec);
    let text = std::fs::read_to_string(path).map_err(|e| SynthError::InvalidSetting {
        flag: "--bicycle".into(),
        value: spec.into(),
        why: format!("is neither a shipped bicycle (paper, benchmark, paper-whipple) nor a readable file ({e})"),
    })?;
    Bicycle::from_toml(&text).map_err(|e| SynthError::InvalidSetting {
        flag: "--bicycle".into(),
        value: spec.into(),
        why: e.to_string(),
    })
}

/// What `synth bicycle` is asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// The bicycle.
    pub bicycle: Bicycle,
    /// Highest speed analysed (m/s); the range starts at 0.
    pub v_max: f64,
    /// Spacing of the eigenvalue samples (m/s).
    pub step: f64,
    /// Where the JSON goes, if anywhere.
    pub json: Option<PathBuf>,
    /// A PBH distance below this counts as a loss of controllability.
    pub controllability_tol: f64,
    /// Print the usage and stop.
    pub help: bool,
}

impl Analysis {
    /// The analysis of `bicycle` on `[0, v_max]` sampled every `step`, with the
    /// command line's default controllability threshold and no output file.
    pub fn of(bicycle: Bicycle, v_max: f64, step: f64) -> Analysis {
        Analysis {
            bicycle,
            v_max,
            step,
            json: None,
            controllability_tol: DEFAULT_TOL,
            help: false,
        }
    }
}

/// The PBH distance below which `synth bicycle` calls a mode uncontrollable.
const DEFAULT_TOL: f64 = 1e-3;
/// The highest speed `synth bicycle` analyses without `--v-max` (m/s).
const DEFAULT_V_MAX: f64 = 10.0;
/// The speed spacing of its table and JSON without `--step` (m/s).
const DEFAULT_STEP: f64 = 0.1;
/// The bicycle it analyses without a name or file.
const DEFAULT_BICYCLE: &str = "paper";

/// The usage text of `synth bicycle`; its defaults are the constants `parse` uses.
pub fn usage() -> String {
    let others: Vec<&str> = lpv::bicycle::SHIPPED
        .iter()
        .map(|(name, _)| *name)
        .filter(|name| *name != DEFAULT_BICYCLE)
        .collect();
    format!(
        "synth bicycle: eigenvalues against speed, weave and capsize speeds, and the speeds\n\
         where a mode loses steer-torque controllability\n\n\
         usage: synth bicycle [NAME|FILE] [options]\n\
         \x20 NAME|FILE          a shipped bicycle ({DEFAULT_BICYCLE}, the default; {}) or a bicycle file (TOML)\n\
         \x20 --v-max X          highest speed, m/s (default {DEFAULT_V_MAX})\n\
         \x20 --step X           spacing of the eigenvalue table and JSON, m/s (default {DEFAULT_STEP})\n\
         \x20 --tol X            PBH distance below which a mode counts as uncontrollable (default {DEFAULT_TOL:e})\n\
         \x20 --json FILE        also write the analysis as JSON (for the eigenvalue figure)\n\
         \x20 --help             this text\n",
        others.join("; ")
    )
}

fn number(flag: &str, value: Option<&String>) -> Result<f64, SynthError> {
    let value =
        value.ok_or_else(|| SynthError::Usage(format!("{flag} needs a value (see --help)")))?;
    value
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite() && *x > 0.0)
        .ok_or_else(|| SynthError::InvalidSetting {
            flag: flag.into(),
            value: value.clone(),
            why: "must be a positive number".into(),
        })
}

/// Reads the arguments after `bicycle`.
pub fn parse(args: &[String]) -> Result<Analysis, SynthError> {
    let mut spec = None;
    let (mut v_max, mut step, mut tol) = (DEFAULT_V_MAX, DEFAULT_STEP, DEFAULT_TOL);
    let (mut json, mut help) = (None, false);
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--v-max" => v_max = number(arg, it.next())?,
            "--step" => step = number(arg, it.next())?,
            "--tol" => tol = number(arg, it.next())?,
            "--json" => {
                json = Some(PathBuf::from(it.next().ok_or_else(|| {
                    SynthError::Usage("--json needs a file (see --help)".into())
                })?))
            }
            "--help" | "-h" => help = true,
            flag if flag.starts_with("--") => {
                return Err(SynthError::Usage(format!(
                    "unknown argument {flag:?} for synth bicycle (see synth bicycle --help)"
                )))
            }
            other if spec.is_none() => spec = Some(other.to_owned()),
            other => {
                return Err(SynthError::Usage(format!(
                    "synth bicycle takes one bicycle, got a second: {other:?}"
                )))
            }
        }
    }
    Ok(Analysis {
        bicycle: load(spec.as_deref().unwrap_or(DEFAULT_BICYCLE))?,
        v_max,
        step,
        json,
        controllability_tol: tol,
        help,
    })
}

/// The analysis's results.
struct Results {
    speeds: Vec<f64>,
    eigenvalues: Vec<[nalgebra::Complex<f64>; 4]>,
    crossings: Vec<Crossing>,
    weave: Option<f64>,
    capsize: Option<f64>,
    losses: Vec<ControllabilityLoss>,
}

fn analyse(a: &Analysis) -> Results {
    let n = (a.v_max / a.step).round().max(1.0) as usize;
    let speeds: Vec<f64> = (0..=n).map(|k| a.v_max * k as f64 / n as f64).collect();
    let b = &a.bicycle;
    Results {
        eigenvalues: speeds
            .iter()
            .map(|&v| analysis::eigenvalues(b, v))
            .collect(),
        crossings: analysis::crossings(b, 0.0, a.v_max, 0.01),
        weave: analysis::weave_speed(b, 0.0, a.v_max),
        capsize: analysis::capsize_speed(b, 0.0, a.v_max),
        losses: analysis::controllability_losses(b, 0.0, a.v_max, 1e-3, a.controllability_tol),
        speeds,
    }
}

fn complex(z: &nalgebra::Complex<f64>) -> String {
    if z.im == 0.0 {
        format!("{:>9.4}", z.re)
    } else {
        format!("{:>9.4}{:+.4}i", z.re, z.im)
    }
}

/// The report printed on standard output.
fn report(a: &Analysis, r: &Results) -> String {
    let b = &a.bicycle;
    let c = &b.canonical;
    let m = |m: &nalgebra::Matrix2<f64>| {
        format!(
            "[[{:.6}, {:.6}], [{:.6}, {:.6}]]",
            m[(0, 0)],
            m[(0, 1)],
            m[(1, 0)],
            m[(1, 1)]
        )
    };
    let mut out = format!(
        "bicycle {}\n  M  = {}\n  C1 = {}\n  K0 = {}\n  K2 = {}\n  g  = {}\n\n  v (m/s)  eigenvalues (1/s)\n",
        b.name,
        m(&c.m),
        m(&c.c1),
        m(&c.k0),
        m(&c.k2),
        c.g
    );
    let every = ((0.5 / a.step).round() as usize).max(1);
    for (k, (v, eig)) in r.speeds.iter().zip(&r.eigenvalues).enumerate() {
        if k % every == 0 || k + 1 == r.speeds.len() {
            let row: Vec<String> = eig.iter().map(complex).collect();
            out.push_str(&format!("  {v:7.3}  {}\n", row.join("  ")));
        }
    }
    out.push('\n');
    for c in &r.crossings {
        out.push_str(&format!(
            "  at {:.6} m/s {} mode becomes {}{}\n",
            c.v,
            if c.oscillatory {
                "an oscillatory"
            } else {
                "a real"
            },
            if c.stabilizes { "stable" } else { "unstable" },
            if c.oscillatory {
                format!(" (frequency {:.4} rad/s)", c.frequency)
            } else {
                String::new()
            }
        ));
    }
    let speed =
        |s: Option<f64>| s.map_or("none in the range".to_owned(), |v| format!("{v:.6} m/s"));
    out.push_str(&format!(
        "  weave speed {}, capsize speed {}\n",
        speed(r.weave),
        speed(r.capsize)
    ));
    if r.losses.is_empty() {
        out.push_str(&format!(
            "  every mode is steer-controllable on [0, {}] m/s (PBH distance ≥ {:e})\n",
            a.v_max, a.controllability_tol
        ));
    }
    for l in &r.losses {
        out.push_str(&format!(
            "  at {:.4} m/s the mode {} loses steer controllability (PBH distance {:.1e}): {}\n",
            l.v,
            complex(&l.lambda).trim(),
            l.distance,
            if l.is_stable() {
                "it is stable, so it only fixes one closed-loop pole there"
            } else {
                "it is unstable: no K(v) stabilizes the bicycle at that speed"
            }
        ));
    }
    out
}

fn json(a: &Analysis, r: &Results) -> serde_json::Value {
    let z = |z: &nalgebra::Complex<f64>| serde_json::json!([z.re, z.im]);
    let c = &a.bicycle.canonical;
    let m = |m: &nalgebra::Matrix2<f64>| {
        serde_json::json!([[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]])
    };
    let f = &a.bicycle.first_order;
    serde_json::json!({
        "bicycle": a.bicycle.name,
        "canonical": {"M": m(&c.m), "C1": m(&c.c1), "K0": m(&c.k0), "K2": m(&c.k2), "g": c.g},
        "first_order": {
            "stiffness_0": f.stiffness_0, "stiffness_2": f.stiffness_2, "damping_1": f.damping_1,
            "steer_input": f.steer_input, "roll_input": f.roll_input,
        },
        "speeds": r.speeds,
        "eigenvalues": r.eigenvalues.iter().map(|e| e.iter().map(z).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "crossings": r.crossings.iter().map(|c| serde_json::json!({
            "v": c.v, "oscillatory": c.oscillatory, "stabilizes": c.stabilizes, "frequency": c.frequency,
        })).collect::<Vec<_>>(),
        "weave_speed": r.weave,
        "capsize_speed": r.capsize,
        "controllability_losses": r.losses.iter().map(|l| serde_json::json!({
            "v": l.v, "lambda": z(&l.lambda), "distance": l.distance, "stable": l.is_stable(),
        })).collect::<Vec<_>>(),
    })
}

/// Runs `synth bicycle`.
pub fn run(a: &Analysis) -> Result<(), SynthError> {
    if a.help {
        print!("{}", usage());
        return Ok(());
    }
    let results = analyse(a);
    print!("{}", report(a, &results));
    match &a.json {
        Some(path) => write(a, &results, path),
        None => Ok(()),
    }
}

/// Writes the analysis as JSON (what `synth bicycle --json FILE` writes), without the report.
pub fn write_json(a: &Analysis, path: &Path) -> Result<(), SynthError> {
    write(a, &analyse(a), path)
}

fn write(a: &Analysis, results: &Results, path: &Path) -> Result<(), SynthError> {
    let mut text = serde_json::to_string_pretty(&json(a, results))
        .map_err(|e| SynthError::Usage(e.to_string()))?;
    text.push('\n');
    std::fs::write(path, text).map_err(|e| SynthError::Io {
        path: path.to_path_buf(),
        why: format!("cannot write: {e}"),
    })
}
