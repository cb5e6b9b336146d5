//! The gain schedule as data: on each grid speed `v_j`, `Y_j`, `K_bar_j` and
//! `K_j = K_bar_j Y_j⁻¹`, with the settings, the solver's report and the
//! verification that stand behind it.

#[cfg(feature = "serde")]
mod file;
#[cfg(feature = "serde")]
pub use file::for_build;
mod settings;
mod solver;
pub mod uncertainty;
mod verification;

/// The format name a schedule file carries.
pub const FORMAT_NAME: &str = "riderless-gain-schedule/1";
pub use settings::{Objective, Settings, DEFAULT_SAMPLE_PERIOD};
pub use solver::{Solver, SolverReport};
pub use uncertainty::Uncertainty;
pub use verification::{Check, Failure, Margin, Peak, Verification};

use crate::interpolation::{solve_gain, GainSchedule};
use nalgebra::{Matrix4, RowVector4};

/// A synthesized schedule with its provenance.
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

/// `Y(v)`, `K_bar(v)` and `dY/dv` of the interpolant at one speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interpolated {
    /// `Y(v)`.
    pub y: Matrix4<f64>,
    /// `K_bar(v)`.
    pub k_bar: RowVector4<f64>,
    /// `dY/dv` on the segment holding `v`.
    pub dy_dv: Matrix4<f64>,
}

impl Schedule {
    /// The grid data as the interpolation reads it.
    pub fn view(&self) -> GainSchedule<'_> {
        GainSchedule {
            v: &self.v,
            y: &self.y,
            k_bar: &self.k_bar,
        }
    }

    /// `Y(v)` and `K_bar(v)` linearly interpolated, and `dY/dv`; `None` off the range.
    pub fn interpolate(&self, v: f64) -> Option<Interpolated> {
        let view = self.view();
        let at = view.locate(v);
        at.inside.then(|| Interpolated {
            y: view.y_at(at.segment, at.s),
            k_bar: view.k_bar_at(at.segment, at.s),
            dy_dv: view.slope(at.segment),
        })
    }

    /// The gain `K(v) = K_bar(v) Y(v)⁻¹` as the paper forms it, or `None` off the range.
    pub fn gain(&self, v: f64) -> Option<RowVector4<f64>> {
        let at = self.interpolate(v)?;
        solve_gain(&at.y, &at.k_bar)
    }

    /// Checks the shape: at least two increasing speeds, one `Y`, `K_bar` and `K` per speed.
    pub fn check_shape(&self) -> Result<(), crate::LpvError> {
        use crate::LpvError;
        let n = self.v.len();
        if n < 2 {
            return Err(LpvError::TooFewSpeeds { found: n });
        }
        // `partial_cmp` so that a NaN speed counts as not increasing.
        let increasing = |w: &[f64]| w[1].partial_cmp(&w[0]) == Some(std::cmp::Ordering::Greater);
        if let Some(j) = self.v.windows(2).position(|w| !increasing(w)) {
            return Err(LpvError::NotIncreasing {
                index: j + 1,
                previous: self.v[j],
                value: self.v[j + 1],
            });
        }
        for (field, found) in [
            ("Y", self.y.len()),
            ("K_bar", self.k_bar.len()),
            ("K", self.k.len()),
        ] {
            if found != n {
                return Err(LpvError::Length {
                    field,
                    found,
                    expected: n,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A small schedule with every field set, for the tests of this module and the file.
    pub(crate) fn sample() -> Schedule {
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
        let c = Margin {
            margin: 0.1 / 7.0,
            v: 1.5,
            vertex: Some([0.8, 1.0, 1.25, 1.0]),
        };
        Schedule {
            v,
            y,
            k_bar,
            k,
            settings: Settings {
                uncertainty: Uncertainty {
                    gravity: 0.2,
                    speed: 0.25,
                    ..Uncertainty::default()
                },
                sample_period: 0.02,
                computation_delay: true,
                ..Settings::default()
            },
            solver: SolverReport {
                name: Solver::Chain,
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
                lyapunov_minus_rho: Margin::nominal(-1e-300, 2.0),
                sampled_decay: Some(c),
                vertices: 4,
                points: 41,
                max_abs_k: [1.0, 2.0, 3.0, 4.0 / 3.0],
                max_box_torque: Peak {
                    value: 1.25,
                    v: 1.0,
                },
            }),
        }
    }

    #[test]
    fn gain_interpolates_y_and_k_bar_not_k() {
        let s = sample();
        let g = s.gain(1.25).unwrap();
        let y = (s.y[0] + s.y[1]) * 0.5;
        let kb = (s.k_bar[0] + s.k_bar[1]) * 0.5;
        let want = kb * y.try_inverse().unwrap();
        // A Cholesky solve against an explicit inverse: rounding of a 4×4 system.
        assert!((g - want).abs().max() < 1e-12);
        assert!(s.gain(2.5).is_none());
        let at = s.interpolate(1.75).unwrap();
        assert_eq!(at.dy_dv, (s.y[2] - s.y[1]) / 0.5);
    }

    #[test]
    fn shape_errors_name_what_disagrees() {
        let mut s = sample();
        s.k.pop();
        assert_eq!(
            s.check_shape(),
            Err(crate::LpvError::Length {
                field: "K",
                found: 2,
                expected: 3
            })
        );
        let mut s = sample();
        s.v[2] = 1.5;
        assert!(matches!(
            s.check_shape(),
            Err(crate::LpvError::NotIncreasing { index: 2, .. })
        ));
    }
}
