//! A-posteriori check of a schedule, independent of the solver's claim.
//!
//! On a grid `verify_refinement` times finer than the synthesis grid, with `Y(v)`
//! and `K_bar(v)` linearly interpolated and `K(v) = K_bar(v) Y(v)⁻¹`:
//! `Y(v) ≻ 0`; every eigenvalue of `A(v) + B K(v)` has damping `≥ zeta` and
//! modulus `≤ r`; and the parameter-dependent Lyapunov inequality (8)
//! `A_cl Y + Y A_cl' ∓ rho dY/dv ≺ 0` holds with `dY/dv` of the interpolant.

use crate::error::SynthError;
use crate::schedule::Schedule;
use crate::settings::Settings;
use nalgebra::{Matrix4, RowVector4, SymmetricEigen};

/// The worst margin of one check and the speed where it occurs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Check {
    /// Worst margin; negative means violated.
    pub margin: f64,
    /// Speed of the worst margin (m/s).
    pub v: f64,
}

impl Check {
    fn new() -> Check {
        Check {
            margin: f64::INFINITY,
            v: f64::NAN,
        }
    }

    fn update(&mut self, margin: f64, v: f64) {
        // NaN must count as a violation, not slip through a `<` comparison.
        if margin.is_nan() || margin < self.margin {
            self.margin = if margin.is_nan() {
                f64::NEG_INFINITY
            } else {
                margin
            };
            self.v = v;
        }
    }
}

/// The worst margins found by [`verify`].
#[derive(Debug, Clone, PartialEq)]
pub struct Verification {
    /// `λ_min(S⁻¹ Y(v) S⁻¹)` (dimensionless; the normalization makes it ≥ 1 on the grid).
    pub y_positive: Check,
    /// `min_i (-Re λ_i / |λ_i|) - zeta` of `A(v) + B K(v)`.
    pub damping: Check,
    /// `r - max_i |λ_i|` of `A(v) + B K(v)` (rad/s).
    pub radius: Check,
    /// `-λ_max(Y^{-1/2} L Y^{-1/2}) / 2` (1/s) for `L = A_cl Y + Y A_cl' - rho dY/dv` (`v' = +rho`).
    pub lyapunov_plus_rho: Check,
    /// The same with `v' = -rho`.
    pub lyapunov_minus_rho: Check,
    /// Number of speeds checked.
    pub points: usize,
    /// Largest `|K_i(v)|` over the check grid, per state.
    pub max_abs_k: [f64; 4],
    /// Largest `Σ_i |K_i(v)| s_i` (N·m): the worst `|T_delta|` over the box of physical
    /// magnitudes `|x_i| ≤ s_i`, and the speed where it occurs.
    pub max_box_torque: Check,
}

impl Verification {
    /// The checks with their names as printed and stored.
    pub fn checks(&self) -> [(&'static str, Check); 5] {
        [
            ("Y_positive", self.y_positive),
            ("damping", self.damping),
            ("radius", self.radius),
            ("lyapunov_plus_rho", self.lyapunov_plus_rho),
            ("lyapunov_minus_rho", self.lyapunov_minus_rho),
        ]
    }

    /// Lines describing each failed check; empty when all pass.
    pub fn failures(&self) -> Vec<String> {
        self.checks()
            .iter()
            .filter(|(name, c)| {
                // Y ≻ 0 and (8) are strict; the region is closed.
                let strict = matches!(
                    *name,
                    "Y_positive" | "lyapunov_plus_rho" | "lyapunov_minus_rho"
                );
                if strict {
                    c.margin <= 0.0
                } else {
                    c.margin < 0.0
                }
            })
            .map(|(name, c)| format!("{name} margin {:.4e} at v = {:.4} m/s", c.margin, c.v))
            .collect()
    }

    /// A human-readable table of the worst margins.
    pub fn report(&self) -> String {
        let units = [
            "(λ_min of S⁻¹YS⁻¹)",
            "(damping - zeta)",
            "rad/s (r - |λ|)",
            "1/s (decay rate)",
            "1/s (decay rate)",
        ];
        let mut out = format!("verification on {} speeds:\n", self.points);
        for ((name, c), unit) in self.checks().iter().zip(units) {
            out.push_str(&format!(
                "  {name:<20} worst margin {:>11.4e} {unit:<22} at v = {:.4} m/s\n",
                c.margin, c.v
            ));
        }
        out.push_str(&format!(
            "  max |T_delta| over the box |x_i| <= state_scale: {:.3} N·m at v = {:.4} m/s\n",
            self.max_box_torque.margin, self.max_box_torque.v
        ));
        let k = self.max_abs_k;
        out.push_str(&format!(
            "  max |K|: phi {:.3} N·m/rad, delta {:.3} N·m/rad, phi_dot {:.3} N·m·s/rad, delta_dot {:.3} N·m·s/rad\n",
            k[0], k[1], k[2], k[3]
        ));
        out
    }
}

/// `λ_max` of a symmetric matrix.
fn max_eigenvalue(m: Matrix4<f64>) -> f64 {
    SymmetricEigen::new(m).eigenvalues.max()
}

/// Check a schedule against the region and rate bound of `settings`.
///
/// Returns the margins if every check passes, otherwise
/// [`SynthError::VerificationFailed`] listing the failed checks with their speeds.
pub fn verify(schedule: &Schedule, settings: &Settings) -> Result<Verification, SynthError> {
    let ver = margins(schedule, settings)?;
    let failures = ver.failures();
    if failures.is_empty() {
        Ok(ver)
    } else {
        Err(SynthError::VerificationFailed { failures })
    }
}

/// The worst margins, whether or not they pass.
pub fn margins(schedule: &Schedule, settings: &Settings) -> Result<Verification, SynthError> {
    let n = schedule.v.len();
    if n < 2 || schedule.y.len() != n || schedule.k_bar.len() != n {
        return Err(SynthError::Schedule(format!(
            "{} speeds, {} Y, {} K_bar: lengths must agree and be ≥ 2",
            n,
            schedule.y.len(),
            schedule.k_bar.len()
        )));
    }
    let m = settings.verify_refinement.max(10);
    let r = settings.r();
    let s_inv = Matrix4::from_diagonal(&nalgebra::Vector4::from(
        settings.state_scale.map(|s| 1.0 / s),
    ));
    let b = bicycle::plant::b_matrix();
    let mut ver = Verification {
        y_positive: Check::new(),
        damping: Check::new(),
        radius: Check::new(),
        lyapunov_plus_rho: Check::new(),
        lyapunov_minus_rho: Check::new(),
        points: 0,
        max_abs_k: [0.0; 4],
        max_box_torque: Check {
            margin: 0.0,
            v: f64::NAN,
        },
    };
    for j in 0..n - 1 {
        let h = schedule.v[j + 1] - schedule.v[j];
        let dy = (schedule.y[j + 1] - schedule.y[j]) / h;
        // Both ends of every segment are checked with that segment's slope dY/dv.
        for k in 0..=m {
            let t = k as f64 / m as f64;
            let v = schedule.v[j] + t * h;
            let y = schedule.y[j] * (1.0 - t) + schedule.y[j + 1] * t;
            let y = (y + y.transpose()) * 0.5;
            let k_bar: RowVector4<f64> = schedule.k_bar[j] * (1.0 - t) + schedule.k_bar[j + 1] * t;
            ver.points += 1;
            ver.y_positive
                .update(SymmetricEigen::new(s_inv * y * s_inv).eigenvalues.min(), v);
            let Some(chol) = y.cholesky() else {
                for c in [
                    &mut ver.damping,
                    &mut ver.radius,
                    &mut ver.lyapunov_plus_rho,
                    &mut ver.lyapunov_minus_rho,
                ] {
                    c.update(f64::NAN, v);
                }
                continue;
            };
            let gain = chol.solve(&k_bar.transpose()).transpose();
            for (i, g) in gain.iter().enumerate() {
                ver.max_abs_k[i] = ver.max_abs_k[i].max(g.abs());
            }
            let box_torque: f64 = gain
                .iter()
                .zip(settings.state_scale)
                .map(|(g, s)| g.abs() * s)
                .sum();
            if box_torque > ver.max_box_torque.margin || box_torque.is_nan() {
                ver.max_box_torque = Check {
                    margin: box_torque,
                    v,
                };
            }
            let a = bicycle::plant::a_matrix(v);
            let a_cl = a + b * gain;
            for lambda in a_cl.complex_eigenvalues().iter() {
                let modulus = lambda.norm();
                let damping = if modulus > 0.0 {
                    -lambda.re / modulus
                } else {
                    1.0
                };
                ver.damping.update(damping - settings.zeta, v);
                ver.radius.update(r - modulus, v);
            }
            // L = A Y + B K_bar + (·)' ∓ rho dY/dv, congruence by L_Y⁻¹ (Y = L_Y L_Y').
            let acl_y = a * y + b * k_bar;
            let sym = acl_y + acl_y.transpose();
            let l_inv = chol.l().try_inverse().unwrap_or_else(Matrix4::zeros);
            for (sign, check) in [
                (1.0, &mut ver.lyapunov_plus_rho),
                (-1.0, &mut ver.lyapunov_minus_rho),
            ] {
                let lyap = sym - dy * (sign * settings.rho);
                let normalized = l_inv * lyap * l_inv.transpose();
                let normalized = (normalized + normalized.transpose()) * 0.5;
                check.update(-0.5 * max_eigenvalue(normalized), v);
            }
        }
    }
    Ok(ver)
}
