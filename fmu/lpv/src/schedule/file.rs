//! The schedule file: JSON, keys sorted, numbers in the shortest form that reads
//! back to the same `f64` (so a schedule round-trips bit for bit).

use super::{Schedule, Settings, SolverReport, Verification, FORMAT_NAME};
use crate::LpvError;
use nalgebra::{Matrix4, RowVector4};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What the file says about its own columns, for a reader without this crate.
const STATE: [&str; 4] = ["phi", "delta", "phi_dot", "delta_dot"];
const INPUT: &str = "T_delta";
const CONVENTION: &str =
    "u = K x; K(v) = K_bar(v) Y(v)^-1 with Y, K_bar linearly interpolated in v";

/// The per-speed lists, in the file's layout (matrices as rows).
#[derive(Serialize, Deserialize)]
struct Grid {
    v: Vec<f64>,
    #[serde(rename = "Y")]
    y: Vec<[[f64; 4]; 4]>,
    #[serde(rename = "K_bar")]
    k_bar: Vec<[f64; 4]>,
    #[serde(rename = "K")]
    k: Vec<[f64; 4]>,
}

/// The file as written: the schedule plus the self-description and the derived
/// settings (`h`, `theta`, `r`), which a reader need not recompute.
#[derive(Serialize)]
struct Written<'a> {
    format: &'static str,
    state: [&'static str; 4],
    input: &'static str,
    convention: &'static str,
    #[serde(flatten)]
    grid: Grid,
    settings: WrittenSettings<'a>,
    solver: &'a SolverReport,
    #[serde(skip_serializing_if = "Option::is_none")]
    verification: Option<&'a Verification>,
}

#[derive(Serialize)]
struct WrittenSettings<'a> {
    #[serde(flatten)]
    settings: &'a Settings,
    h: f64,
    theta: f64,
    r: f64,
}

/// The file as read: what is derived or descriptive is not read back.
#[derive(Deserialize)]
struct Read {
    format: String,
    #[serde(flatten)]
    grid: Grid,
    settings: Settings,
    solver: SolverReport,
    #[serde(default)]
    verification: Option<Verification>,
}

fn rows(m: &Matrix4<f64>) -> [[f64; 4]; 4] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

impl Schedule {
    /// The schedule as pretty-printed JSON, ending with a newline.
    pub fn to_json(&self) -> Result<String, LpvError> {
        let written = Written {
            format: FORMAT_NAME,
            state: STATE,
            input: INPUT,
            convention: CONVENTION,
            grid: Grid {
                v: self.v.clone(),
                y: self.y.iter().map(rows).collect(),
                k_bar: self
                    .k_bar
                    .iter()
                    .map(|r| [r[0], r[1], r[2], r[3]])
                    .collect(),
                k: self.k.iter().map(|r| [r[0], r[1], r[2], r[3]]).collect(),
            },
            settings: WrittenSettings {
                settings: &self.settings,
                h: self.settings.h(),
                theta: self.settings.theta(),
                r: self.settings.r(),
            },
            solver: &self.solver,
            verification: self.verification.as_ref(),
        };
        // Through a `Value`, whose map keeps its keys sorted: the file's layout does
        // not depend on the order of the struct fields.
        let value = serde_json::to_value(&written).map_err(|e| LpvError::Parse(e.to_string()))?;
        let mut text =
            serde_json::to_string_pretty(&value).map_err(|e| LpvError::Parse(e.to_string()))?;
        text.push('\n');
        Ok(text)
    }

    /// Reads a schedule written by [`Schedule::to_json`], checking its shape.
    pub fn from_json(text: &str) -> Result<Schedule, LpvError> {
        let read: Read = serde_json::from_str(text).map_err(|e| LpvError::Parse(e.to_string()))?;
        if read.format != FORMAT_NAME {
            return Err(LpvError::Format { found: read.format });
        }
        let grid = read.grid;
        let schedule = Schedule {
            v: grid.v,
            y: grid
                .y
                .iter()
                .map(|r| Matrix4::from_fn(|i, j| r[i][j]))
                .collect(),
            k_bar: grid.k_bar.iter().map(|r| RowVector4::from(*r)).collect(),
            k: grid.k.iter().map(|r| RowVector4::from(*r)).collect(),
            settings: read.settings,
            solver: read.solver,
            verification: read.verification,
        };
        schedule.check_shape()?;
        Ok(schedule)
    }
}

/// The schedule an FMU build embeds, for the build scripts of both FMU crates (so
/// that the controller's gains and the plant's bicycle come from one file): the
/// file `RIDERLESS_SCHEDULE` names (packaging sets it), or else the committed
/// default `synth/schedule/default.json` found from `manifest_dir`, the crate's
/// `CARGO_MANIFEST_DIR` two levels below the workspace. Tells cargo to rebuild when
/// either changes. Returns the path, the file's text and the schedule.
pub fn for_build(manifest_dir: &Path) -> Result<(PathBuf, String, Schedule), String> {
    let path = match std::env::var_os("RIDERLESS_SCHEDULE") {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => manifest_dir.join("../../synth/schedule/default.json"),
    };
    println!("cargo:rerun-if-env-changed=RIDERLESS_SCHEDULE");
    println!("cargo:rerun-if-changed={}", path.display());
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read the schedule {}: {e}", path.display()))?;
    let schedule = Schedule::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok((path, text, schedule))
}

#[cfg(test)]
mod tests {
    use crate::schedule::tests::sample;
    use crate::{LpvError, Schedule};
    use serde_json::Value;

    #[test]
    fn schedule_round_trips_bit_for_bit_through_json() {
        // serde_json writes the shortest representation that reads back to the same f64.
        let s = sample();
        let back = Schedule::from_json(&s.to_json().unwrap()).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn writing_what_was_read_gives_the_same_bytes() {
        let text = sample().to_json().unwrap();
        assert_eq!(Schedule::from_json(&text).unwrap().to_json().unwrap(), text);
    }

    #[test]
    fn file_has_the_documented_fields() {
        let doc: Value = serde_json::from_str(&sample().to_json().unwrap()).unwrap();
        for key in ["v", "Y", "K_bar", "K", "settings", "solver", "verification"] {
            assert!(doc.get(key).is_some(), "missing {key}");
        }
        assert_eq!(doc["K"][0].as_array().unwrap().len(), 4);
        assert_eq!(doc["Y"][2][3].as_array().unwrap().len(), 4);
        assert_eq!(doc["settings"]["grid"], 80);
        assert_eq!(doc["settings"]["r"], 25.0);
        assert_eq!(doc["solver"]["status"], "Solved");
        assert_eq!(doc["solver"]["name"], "chain");
        assert_eq!(doc["verification"]["max_box_torque"]["value"], 1.25);
    }

    #[test]
    fn malformed_files_are_refused_with_the_reason() {
        let text = sample()
            .to_json()
            .unwrap()
            .replace("\"K_bar\"", "\"K_bar_renamed\"");
        let err = Schedule::from_json(&text).unwrap_err().to_string();
        assert!(err.contains("K_bar"), "{err}");
        assert!(Schedule::from_json("{").is_err());
        let other = sample()
            .to_json()
            .unwrap()
            .replace("riderless-gain-schedule/1", "riderless-gain-schedule/2");
        assert_eq!(
            Schedule::from_json(&other),
            Err(LpvError::Format {
                found: "riderless-gain-schedule/2".into()
            })
        );
    }

    #[test]
    fn files_without_the_later_fields_read_with_their_old_meaning() {
        // Written before the chain solver existed: no solver name, no equilibration flag.
        let mut doc: Value = serde_json::from_str(&sample().to_json().unwrap()).unwrap();
        let solver = doc["solver"].as_object_mut().unwrap();
        solver.remove("name");
        solver.remove("equilibrated");
        let back = Schedule::from_json(&doc.to_string()).unwrap();
        assert_eq!(back.solver.name, crate::schedule::Solver::Clarabel);
        assert!(back.solver.equilibrated);
    }

    #[test]
    fn files_without_uncertainty_or_sampling_read_as_nominal_and_unsampled() {
        // Written before issue 13: no uncertainty set, no sample period, no sampled check.
        let mut doc: Value = serde_json::from_str(&sample().to_json().unwrap()).unwrap();
        let settings = doc["settings"].as_object_mut().unwrap();
        for key in ["uncertainty", "sample_period", "computation_delay"] {
            assert!(settings.remove(key).is_some(), "{key} is written");
        }
        let ver = doc["verification"].as_object_mut().unwrap();
        assert!(ver.remove("sampled_decay").is_some());
        assert!(ver.remove("vertices").is_some());
        let back = Schedule::from_json(&doc.to_string()).unwrap();
        assert!(back.settings.uncertainty.is_none());
        assert_eq!(back.settings.sample_period, 0.01);
        assert!(!back.settings.computation_delay);
        let ver = back.verification.unwrap();
        assert_eq!((ver.sampled_decay, ver.vertices), (None, 1));
        // A nominal schedule writes no uncertainty entry and no vertex in its margins.
        let mut nominal = sample();
        nominal.settings.uncertainty = crate::schedule::Uncertainty::default();
        let text = nominal.to_json().unwrap();
        assert!(!text.contains("uncertainty"), "{text}");
    }
}
