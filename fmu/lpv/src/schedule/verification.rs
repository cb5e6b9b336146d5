//! The verification's results as data: the worst margin of each check and where.
//!
//! The checks themselves are computed by the synthesis tool; what a check means —
//! its name, its unit, whether its bound is strict — is stated here, once.

use super::uncertainty::{self, Factors};

/// The worst margin of one check over the speeds checked, and the speed where it occurs.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Margin {
    /// Worst margin; negative means violated.
    pub margin: f64,
    /// Speed of the worst margin (m/s).
    pub v: f64,
    /// The vertex of the uncertainty set where it occurs (group factors, see
    /// [`uncertainty::GROUP_NAMES`]); none for a nominal-only check.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub vertex: Option<Factors>,
}

impl Margin {
    /// A margin at a speed of the nominal model.
    pub fn nominal(margin: f64, v: f64) -> Margin {
        Margin {
            margin,
            v,
            vertex: None,
        }
    }
}

/// The largest value of a quantity over the speeds checked, and the speed where it occurs.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Peak {
    /// The largest value.
    pub value: f64,
    /// Speed where it occurs (m/s).
    pub v: f64,
}

/// One of the verification's pass/fail checks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Check {
    /// `Y(v) ≻ 0`: `λ_min(S⁻¹ Y(v) S⁻¹)` (the normalization makes it ≥ 1 on the grid).
    YPositive,
    /// Every eigenvalue of `A(v) + B K(v)` has damping `≥ zeta`: `min damping - zeta`.
    Damping,
    /// Every eigenvalue has modulus `≤ r`: `r - max |λ|` (rad/s).
    Radius,
    /// (8) with `v' = +rho`: the certified decay rate `-λ_max(Y^{-1/2} L Y^{-1/2}) / 2` (1/s).
    LyapunovPlusRho,
    /// (8) with `v' = -rho`.
    LyapunovMinusRho,
    /// The sampled loop (zero-order hold at `sample_period`, optionally one period of
    /// computation delay) is stable: its decay rate `-ln(spectral radius) / T` (1/s).
    SampledDecay,
}

impl Check {
    /// Every check, in report order.
    pub const ALL: [Check; 6] = [
        Check::YPositive,
        Check::Damping,
        Check::Radius,
        Check::LyapunovPlusRho,
        Check::LyapunovMinusRho,
        Check::SampledDecay,
    ];

    /// The name printed and stored in the schedule file.
    pub fn name(self) -> &'static str {
        match self {
            Check::YPositive => "Y_positive",
            Check::Damping => "damping",
            Check::Radius => "radius",
            Check::LyapunovPlusRho => "lyapunov_plus_rho",
            Check::LyapunovMinusRho => "lyapunov_minus_rho",
            Check::SampledDecay => "sampled_decay",
        }
    }

    /// What the margin measures, for reports.
    pub fn unit(self) -> &'static str {
        match self {
            Check::YPositive => "(λ_min of S⁻¹YS⁻¹)",
            Check::Damping => "(damping - zeta)",
            Check::Radius => "rad/s (r - |λ|)",
            Check::LyapunovPlusRho | Check::LyapunovMinusRho => "1/s (decay rate)",
            Check::SampledDecay => "1/s (-ln(spectral radius)/T)",
        }
    }

    /// Whether the bound is strict: `Y ≻ 0` and (8) are; the pole region is closed.
    pub fn is_strict(self) -> bool {
        matches!(
            self,
            Check::YPositive
                | Check::LyapunovPlusRho
                | Check::LyapunovMinusRho
                | Check::SampledDecay
        )
    }

    /// Whether a worst margin passes this check (a NaN margin never does).
    pub fn passes(self, margin: f64) -> bool {
        if self.is_strict() {
            margin > 0.0
        } else {
            margin >= 0.0
        }
    }
}

/// The worst margins of a verification.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Verification {
    /// [`Check::YPositive`].
    #[cfg_attr(feature = "serde", serde(rename = "Y_positive"))]
    pub y_positive: Margin,
    /// [`Check::Damping`].
    pub damping: Margin,
    /// [`Check::Radius`].
    pub radius: Margin,
    /// [`Check::LyapunovPlusRho`].
    pub lyapunov_plus_rho: Margin,
    /// [`Check::LyapunovMinusRho`].
    pub lyapunov_minus_rho: Margin,
    /// [`Check::SampledDecay`]; none in files written before the sampled loop was checked.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub sampled_decay: Option<Margin>,
    /// Number of vertices of the uncertainty set checked at every speed (1: nominal).
    #[cfg_attr(feature = "serde", serde(default = "one"))]
    pub vertices: usize,
    /// Number of speeds checked.
    #[cfg_attr(feature = "serde", serde(default))]
    pub points: usize,
    /// Largest `|K_i(v)|` over the check grid, per state.
    #[cfg_attr(feature = "serde", serde(rename = "max_abs_K"))]
    pub max_abs_k: [f64; 4],
    /// Largest `Σ_i |K_i(v)| s_i` (N·m): the worst `|T_delta|` over the box of physical
    /// magnitudes `|x_i| ≤ s_i`.
    pub max_box_torque: Peak,
}

#[cfg(feature = "serde")]
fn one() -> usize {
    1
}

/// A check that failed, with its worst margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Failure {
    /// Which check.
    pub check: Check,
    /// Its worst margin and where.
    pub worst: Margin,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} margin {:.4e} at v = {:.4} m/s",
            self.check.name(),
            self.worst.margin,
            self.worst.v
        )?;
        match &self.worst.vertex {
            Some(factors) => write!(f, " (vertex {})", uncertainty::describe(factors)),
            None => Ok(()),
        }
    }
}

impl Verification {
    /// The worst margin of `check`, or `None` for a check that was not run.
    pub fn margin(&self, check: Check) -> Option<Margin> {
        match check {
            Check::YPositive => Some(self.y_positive),
            Check::Damping => Some(self.damping),
            Check::Radius => Some(self.radius),
            Check::LyapunovPlusRho => Some(self.lyapunov_plus_rho),
            Check::LyapunovMinusRho => Some(self.lyapunov_minus_rho),
            Check::SampledDecay => self.sampled_decay,
        }
    }

    /// The checks that failed; empty when all pass.
    pub fn failures(&self) -> Vec<Failure> {
        Check::ALL
            .into_iter()
            .filter_map(|check| self.margin(check).map(|worst| Failure { check, worst }))
            .filter(|f| !f.check.passes(f.worst.margin))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strict_checks_fail_at_zero_closed_ones_do_not_and_nan_always_fails() {
        assert!(!Check::YPositive.passes(0.0) && Check::YPositive.passes(1e-300));
        assert!(!Check::LyapunovMinusRho.passes(0.0));
        assert!(Check::Damping.passes(0.0) && !Check::Damping.passes(-1e-300));
        for check in Check::ALL {
            assert!(!check.passes(f64::NAN), "{check:?}");
        }
    }

    #[test]
    fn failures_name_the_check_its_margin_and_speed() {
        let ok = Margin::nominal(1.0, 2.0);
        let mut ver = Verification {
            y_positive: ok,
            damping: ok,
            radius: ok,
            lyapunov_plus_rho: ok,
            lyapunov_minus_rho: ok,
            sampled_decay: None,
            vertices: 1,
            points: 3,
            max_abs_k: [0.0; 4],
            max_box_torque: Peak { value: 1.0, v: 1.0 },
        };
        assert!(ver.failures().is_empty());
        ver.lyapunov_plus_rho = Margin::nominal(-0.25, 3.5);
        ver.radius = Margin::nominal(0.0, 5.0);
        let failures = ver.failures();
        assert_eq!(failures.len(), 1, "r - |λ| = 0 lies on the closed region");
        assert_eq!(
            failures[0].to_string(),
            "lyapunov_plus_rho margin -2.5000e-1 at v = 3.5000 m/s"
        );
        ver.sampled_decay = Some(Margin {
            margin: -0.5,
            v: 1.25,
            vertex: Some([1.2, 1.0, 1.0, 0.8]),
        });
        let failures = ver.failures();
        assert_eq!(failures.len(), 2, "{failures:?}");
        assert_eq!(
            failures[1].to_string(),
            "sampled_decay margin -5.0000e-1 at v = 1.2500 m/s (vertex gravity ×1.2, input ×0.8)"
        );
    }
}
