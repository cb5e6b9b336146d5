//! The gain schedule: grid, `Y_j`, `K_bar_j`, `K_j`, and its provenance, as JSON.

use crate::error::SynthError;
use crate::settings::{Objective, Settings};
use crate::verify::{Check, Verification};
use nalgebra::{Matrix4, RowVector4};
use serde_json::{json, Map, Value};

/// What the solver reported for the solve that produced a schedule.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverReport {
    /// Which solver produced the schedule: `chain` (the banded interior-point method) or `clarabel`.
    pub name: String,
    /// Why the chain solver handed over to Clarabel, if it did.
    pub fallback: Option<String>,
    /// The solver's status word (`Solved`, ...).
    pub status: String,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Time spent assembling the conic program (s).
    pub build_time: f64,
    /// Time in the solvers, all attempts (s).
    pub solve_time: f64,
    /// Primal residual.
    pub res_primal: f64,
    /// Dual residual.
    pub res_dual: f64,
    /// Relative duality gap.
    pub gap_rel: f64,
    /// Primal objective value.
    pub objective: f64,
    /// Decision variables.
    pub variables: usize,
    /// Constraint rows.
    pub rows: usize,
    /// Clarabel runs made (a second one only if the first gave neither a solution nor a certificate; 0 for chain).
    pub attempts: u32,
    /// Whether the run reported here used Clarabel's equilibration.
    pub equilibrated: bool,
}

/// A synthesized schedule: on each grid speed `v_j`, `Y_j`, `K_bar_j` and `K_j = K_bar_j Y_j⁻¹`.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// The grid `v_j` (m/s).
    pub v: Vec<f64>,
    /// `Y_j` in physical coordinates.
    pub y: Vec<Matrix4<f64>>,
    /// `K_bar_j` in physical coordinates.
    pub k_bar: Vec<RowVector4<f64>>,
    /// `K_j` (N·m per unit of `[phi, delta, phi_dot, delta_dot]`), `u = K x`.
    pub k: Vec<RowVector4<f64>>,
    /// The inputs of the synthesis.
    pub settings: Settings,
    /// The solve that produced it.
    pub solver: SolverReport,
    /// The a-posteriori check, once run.
    pub verification: Option<Verification>,
}

/// Format version written into the file.
pub const FORMAT: &str = "riderless-gain-schedule/1";

impl Schedule {
    /// `Y(v)` and `K_bar(v)` linearly interpolated, and `dY/dv` of the interpolant.
    pub fn interpolate(&self, v: f64) -> Option<(Matrix4<f64>, RowVector4<f64>, Matrix4<f64>)> {
        let (j, t) = crate::grid::locate(&self.v, v)?;
        let h = self.v[j + 1] - self.v[j];
        let y = self.y[j] * (1.0 - t) + self.y[j + 1] * t;
        let k_bar = self.k_bar[j] * (1.0 - t) + self.k_bar[j + 1] * t;
        Some((y, k_bar, (self.y[j + 1] - self.y[j]) / h))
    }

    /// The gain `K(v) = K_bar(v) Y(v)⁻¹` as the paper forms it, or `None` off the range.
    pub fn gain(&self, v: f64) -> Option<RowVector4<f64>> {
        let (y, k_bar, _) = self.interpolate(v)?;
        let chol = y.cholesky()?;
        Some(chol.solve(&k_bar.transpose()).transpose())
    }

    /// The schedule as pretty-printed JSON (format in the README).
    pub fn to_json(&self) -> String {
        let mat = |m: &Matrix4<f64>| -> Value {
            Value::from(
                (0..4)
                    .map(|i| (0..4).map(|j| m[(i, j)]).collect::<Vec<_>>())
                    .collect::<Vec<_>>(),
            )
        };
        let row =
            |r: &RowVector4<f64>| -> Value { Value::from(r.iter().copied().collect::<Vec<_>>()) };
        let s = &self.settings;
        let r = &self.solver;
        let mut doc = json!({
            "format": FORMAT,
            "state": ["phi", "delta", "phi_dot", "delta_dot"],
            "input": "T_delta",
            "convention": "u = K x; K(v) = K_bar(v) Y(v)^-1 with Y, K_bar linearly interpolated in v",
            "v": self.v,
            "Y": self.y.iter().map(mat).collect::<Vec<_>>(),
            "K_bar": self.k_bar.iter().map(row).collect::<Vec<_>>(),
            "K": self.k.iter().map(row).collect::<Vec<_>>(),
            "settings": {
                "gamma": s.gamma,
                "v_min": s.v_min,
                "grid": s.intervals,
                "h": s.h(),
                "rho": s.rho,
                "zeta": s.zeta,
                "theta": s.theta(),
                "omega_n": s.omega_n,
                "r": s.r(),
                "objective": s.objective.name(),
                "lmi_margin": s.lmi_margin,
                "decay_rate": s.decay_rate,
                "regularization": s.regularization,
                "state_scale": s.state_scale,
                "u_max": s.u_max,
                "controllability_tol": s.controllability_tol,
                "allow_uncontrollable": s.allow_uncontrollable,
                "verify_refinement": s.verify_refinement,
            },
            "solver": {
                "name": r.name,
                "fallback": r.fallback,
                "status": r.status,
                "iterations": r.iterations,
                "build_time_s": r.build_time,
                "solve_time_s": r.solve_time,
                "res_primal": r.res_primal,
                "res_dual": r.res_dual,
                "gap_rel": r.gap_rel,
                "objective": r.objective,
                "variables": r.variables,
                "rows": r.rows,
                "attempts": r.attempts,
                "equilibrated": r.equilibrated,
            },
        });
        if let (Some(ver), Some(obj)) = (&self.verification, doc.as_object_mut()) {
            obj.insert("verification".into(), ver.to_json_value());
        }
        let mut text = serde_json::to_string_pretty(&doc).unwrap_or_default();
        text.push('\n');
        text
    }

    /// Read a schedule written by [`Schedule::to_json`].
    pub fn from_json(text: &str) -> Result<Schedule, SynthError> {
        let doc: Value = serde_json::from_str(text)
            .map_err(|e| SynthError::Schedule(format!("not JSON: {e}")))?;
        let field = |obj: &Value, key: &str| -> Result<Value, SynthError> {
            obj.get(key)
                .cloned()
                .ok_or_else(|| SynthError::Schedule(format!("missing \"{key}\"")))
        };
        let num = |val: &Value, what: &str| -> Result<f64, SynthError> {
            val.as_f64()
                .ok_or_else(|| SynthError::Schedule(format!("\"{what}\" is not a number: {val}")))
        };
        let nums = |val: &Value, what: &str, len: usize| -> Result<Vec<f64>, SynthError> {
            let arr = val.as_array().filter(|a| a.len() == len).ok_or_else(|| {
                SynthError::Schedule(format!("\"{what}\" must hold {len} numbers"))
            })?;
            arr.iter().map(|x| num(x, what)).collect()
        };
        let list = |key: &str| -> Result<Vec<Value>, SynthError> {
            field(&doc, key)?
                .as_array()
                .cloned()
                .ok_or_else(|| SynthError::Schedule(format!("\"{key}\" is not a list")))
        };
        let v = list("v")?
            .iter()
            .map(|x| num(x, "v"))
            .collect::<Result<Vec<_>, _>>()?;
        let n = v.len();
        if n < 2 || v.windows(2).any(|w| w[1] <= w[0]) {
            return Err(SynthError::Schedule(
                "\"v\" must hold at least 2 increasing speeds".into(),
            ));
        }
        let rows4 = |key: &str| -> Result<Vec<RowVector4<f64>>, SynthError> {
            let l = list(key)?;
            if l.len() != n {
                return Err(SynthError::Schedule(format!(
                    "\"{key}\" has {} entries, \"v\" has {n}",
                    l.len()
                )));
            }
            l.iter()
                .map(|r| nums(r, key, 4).map(|x| RowVector4::from_row_slice(&x)))
                .collect()
        };
        let y_list = list("Y")?;
        if y_list.len() != n {
            return Err(SynthError::Schedule(format!(
                "\"Y\" has {} entries, \"v\" has {n}",
                y_list.len()
            )));
        }
        let y = y_list
            .iter()
            .map(|m| {
                let rows = m
                    .as_array()
                    .filter(|a| a.len() == 4)
                    .ok_or_else(|| SynthError::Schedule("each \"Y\" must be 4 rows".into()))?;
                let mut out = Matrix4::zeros();
                for (i, r) in rows.iter().enumerate() {
                    for (j, x) in nums(r, "Y", 4)?.into_iter().enumerate() {
                        out[(i, j)] = x;
                    }
                }
                Ok(out)
            })
            .collect::<Result<Vec<_>, SynthError>>()?;
        let k_bar = rows4("K_bar")?;
        let k = rows4("K")?;

        let s = field(&doc, "settings")?;
        let f = |key: &str| -> Result<f64, SynthError> { num(&field(&s, key)?, key) };
        let objective_name = field(&s, "objective")?;
        let objective = objective_name
            .as_str()
            .and_then(Objective::from_name)
            .ok_or_else(|| SynthError::Schedule(format!("unknown objective {objective_name}")))?;
        let scale = nums(&field(&s, "state_scale")?, "state_scale", 4)?;
        let count = |key: &str| -> Result<usize, SynthError> {
            field(&s, key)?
                .as_u64()
                .map(|x| x as usize)
                .ok_or_else(|| SynthError::Schedule(format!("\"{key}\" is not a count")))
        };
        let settings = Settings {
            gamma: f("gamma")?,
            v_min: f("v_min")?,
            intervals: count("grid")?,
            rho: f("rho")?,
            zeta: f("zeta")?,
            omega_n: f("omega_n")?,
            objective,
            lmi_margin: f("lmi_margin")?,
            decay_rate: f("decay_rate")?,
            regularization: f("regularization")?,
            state_scale: [scale[0], scale[1], scale[2], scale[3]],
            u_max: f("u_max")?,
            controllability_tol: f("controllability_tol")?,
            allow_uncontrollable: field(&s, "allow_uncontrollable")?
                .as_bool()
                .unwrap_or(false),
            verify_refinement: count("verify_refinement")?,
        };
        let sol = field(&doc, "solver")?;
        let g = |key: &str| -> Result<f64, SynthError> { num(&field(&sol, key)?, key) };
        let solver = SolverReport {
            // Files written before the chain solver existed name no solver: Clarabel's.
            name: sol
                .get("name")
                .and_then(Value::as_str)
                .unwrap_or("clarabel")
                .to_string(),
            fallback: sol
                .get("fallback")
                .and_then(Value::as_str)
                .map(str::to_string),
            status: field(&sol, "status")?
                .as_str()
                .unwrap_or_default()
                .to_string(),
            iterations: g("iterations")? as u32,
            build_time: g("build_time_s")?,
            solve_time: g("solve_time_s")?,
            res_primal: g("res_primal")?,
            res_dual: g("res_dual")?,
            gap_rel: g("gap_rel")?,
            objective: g("objective")?,
            variables: g("variables")? as usize,
            rows: g("rows")? as usize,
            attempts: g("attempts")? as u32,
            equilibrated: field(&sol, "equilibrated")?.as_bool().unwrap_or(true),
        };
        let verification = match doc.get("verification") {
            Some(ver) => Some(Verification::from_json_value(ver)?),
            None => None,
        };
        Ok(Schedule {
            v,
            y,
            k_bar,
            k,
            settings,
            solver,
            verification,
        })
    }
}

impl Check {
    fn to_json_value(self) -> Value {
        json!({ "margin": self.margin, "v": self.v })
    }

    fn from_json_value(val: &Value, key: &str) -> Result<Check, SynthError> {
        let get = |k: &str| {
            val.get(k)
                .and_then(Value::as_f64)
                .ok_or_else(|| SynthError::Schedule(format!("verification.{key}.{k} missing")))
        };
        Ok(Check {
            margin: get("margin")?,
            v: get("v")?,
        })
    }
}

impl Verification {
    /// The verification block of the schedule file.
    pub fn to_json_value(&self) -> Value {
        let mut m = Map::new();
        for (name, c) in self.checks() {
            m.insert(name.to_string(), c.to_json_value());
        }
        m.insert("points".into(), json!(self.points));
        m.insert("max_abs_K".into(), json!(self.max_abs_k));
        m.insert(
            "max_box_torque".into(),
            json!({ "value": self.max_box_torque.margin, "v": self.max_box_torque.v }),
        );
        Value::Object(m)
    }

    /// Read the verification block back.
    pub fn from_json_value(val: &Value) -> Result<Verification, SynthError> {
        let c = |key: &str| -> Result<Check, SynthError> {
            Check::from_json_value(
                val.get(key)
                    .ok_or_else(|| SynthError::Schedule(format!("verification.{key} missing")))?,
                key,
            )
        };
        let max = val
            .get("max_abs_K")
            .and_then(Value::as_array)
            .map(|a| a.iter().filter_map(Value::as_f64).collect::<Vec<_>>())
            .filter(|a| a.len() == 4)
            .ok_or_else(|| {
                SynthError::Schedule("verification.max_abs_K must hold 4 numbers".into())
            })?;
        Ok(Verification {
            y_positive: c("Y_positive")?,
            damping: c("damping")?,
            radius: c("radius")?,
            lyapunov_plus_rho: c("lyapunov_plus_rho")?,
            lyapunov_minus_rho: c("lyapunov_minus_rho")?,
            points: val.get("points").and_then(Value::as_u64).unwrap_or(0) as usize,
            max_abs_k: [max[0], max[1], max[2], max[3]],
            max_box_torque: {
                let b = val.get("max_box_torque").ok_or_else(|| {
                    SynthError::Schedule("verification.max_box_torque missing".into())
                })?;
                let get = |k: &str| {
                    b.get(k).and_then(Value::as_f64).ok_or_else(|| {
                        SynthError::Schedule(format!("verification.max_box_torque.{k} missing"))
                    })
                };
                Check {
                    margin: get("value")?,
                    v: get("v")?,
                }
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::verify::Check;

    fn sample() -> Schedule {
        let v = vec![1.0, 1.5, 2.0];
        let y: Vec<Matrix4<f64>> = (0..3)
            .map(|j| Matrix4::identity() * (1.0 + j as f64) + Matrix4::from_element(0.1 / 3.0))
            .collect();
        let k_bar: Vec<RowVector4<f64>> = (0..3)
            .map(|j| RowVector4::new(1.0 / 3.0, -2.0, 0.125 * j as f64, 1e-17))
            .collect();
        let k = k_bar
            .iter()
            .zip(&y)
            .map(|(kb, yj)| kb * yj.try_inverse().unwrap())
            .collect();
        let c = Check {
            margin: 0.1 / 7.0,
            v: 1.5,
        };
        Schedule {
            v,
            y,
            k_bar,
            k,
            settings: Settings::default(),
            solver: SolverReport {
                name: "chain".into(),
                fallback: Some("a reason".into()),
                status: "Solved".into(),
                iterations: 31,
                build_time: 0.01,
                solve_time: 1.0 / 3.0,
                res_primal: 1e-11,
                res_dual: 3e-10,
                gap_rel: 4e-9,
                objective: 2.7,
                variables: 46,
                rows: 300,
                attempts: 2,
                equilibrated: true,
            },
            verification: Some(Verification {
                y_positive: c,
                damping: c,
                radius: c,
                lyapunov_plus_rho: c,
                lyapunov_minus_rho: Check {
                    margin: -1e-300,
                    v: 2.0,
                },
                points: 41,
                max_abs_k: [1.0, 2.0, 3.0, 4.0 / 3.0],
                max_box_torque: Check {
                    margin: 1.25,
                    v: 1.0,
                },
            }),
        }
    }

    #[test]
    fn schedule_round_trips_bit_for_bit_through_json() {
        // serde_json writes the shortest representation that reads back to the same f64.
        let s = sample();
        let back = Schedule::from_json(&s.to_json()).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn file_has_the_documented_fields() {
        let doc: Value = serde_json::from_str(&sample().to_json()).unwrap();
        for key in ["v", "Y", "K_bar", "K", "settings", "solver", "verification"] {
            assert!(doc.get(key).is_some(), "missing {key}");
        }
        assert_eq!(doc["K"][0].as_array().unwrap().len(), 4);
        assert_eq!(doc["Y"][2][3].as_array().unwrap().len(), 4);
        assert_eq!(doc["settings"]["grid"], 80);
        assert_eq!(doc["solver"]["status"], "Solved");
    }

    #[test]
    fn malformed_files_are_refused_with_the_reason() {
        let text = sample().to_json().replace("\"K_bar\"", "\"K_bar_renamed\"");
        let err = Schedule::from_json(&text).unwrap_err().to_string();
        assert!(err.contains("K_bar"), "{err}");
        assert!(Schedule::from_json("{").is_err());
    }

    #[test]
    fn gain_interpolates_y_and_k_bar_not_k() {
        let s = sample();
        let g = s.gain(1.25).unwrap();
        let y = (s.y[0] + s.y[1]) * 0.5;
        let kb = (s.k_bar[0] + s.k_bar[1]) * 0.5;
        let want = kb * y.try_inverse().unwrap();
        assert!((g - want).abs().max() < 1e-12);
        assert!(s.gain(2.5).is_none());
    }
}
