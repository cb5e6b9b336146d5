//! Every input of the synthesis, with the paper's defaults.

use crate::error::SynthError;

/// What the SDP minimizes besides satisfying (9)–(11).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Objective {
    /// No objective: any feasible point (gains are then arbitrary, often huge).
    Feasibility,
    /// Minimize the mean over the grid of `mu_j ≥ K_bar_j Y_j⁻¹ K_bar_j' / u_max²`,
    /// the bound on `(T_delta / u_max)²` over the ellipsoid `x' Y_j⁻¹ x ≤ 1`, which
    /// contains the ball of physical magnitudes (`Y_j ⪰ S²`).
    ActuatorBound,
}

impl Objective {
    /// The name used on the command line and in the schedule file.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Feasibility => "feasibility",
            Objective::ActuatorBound => "actuator-bound",
        }
    }

    /// Parse the command-line name.
    pub fn from_name(name: &str) -> Option<Objective> {
        match name {
            "feasibility" => Some(Objective::Feasibility),
            "actuator-bound" => Some(Objective::ActuatorBound),
            _ => None,
        }
    }
}

/// The inputs of one synthesis run.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Upper end of the speed range `gamma` (m/s).
    pub gamma: f64,
    /// Lower end of the speed range `v_min` (m/s).
    pub v_min: f64,
    /// Number of grid intervals `N`; the spacing is `h = (gamma - v_min) / N`.
    pub intervals: usize,
    /// Bound on the acceleration `rho` (m/s²): `|v'| ≤ rho`.
    pub rho: f64,
    /// Minimum closed-loop damping ratio `zeta` (`theta = acos zeta`).
    pub zeta: f64,
    /// Natural-frequency bound `omega_n` (rad/s); the disc radius is `r = omega_n / sin theta`.
    pub omega_n: f64,
    /// What the SDP minimizes.
    pub objective: Objective,
    /// Margin `epsilon` that turns each strict LMI `F ≺ 0` into `F ⪯ -epsilon I` (scaled coordinates).
    pub lmi_margin: f64,
    /// Decay-rate margin `alpha` (1/s) added to (9): `... + 2 alpha Y ⪯ -epsilon I`.
    pub decay_rate: f64,
    /// Weight of the mean of `trace Ŷ_j` next to the mean of `mu_j` in the
    /// actuator-bound objective (keeps the optimum unique and the ellipsoids bounded).
    pub regularization: f64,
    /// Physical magnitudes of `[phi, delta, phi_dot, delta_dot]` (rad, rad, rad/s, rad/s)
    /// that scale the states; the normalization is `S⁻¹ Y S⁻¹ ⪰ I`.
    pub state_scale: [f64; 4],
    /// Actuator limit `u_max` on `T_delta` (N·m) that scales the input.
    pub u_max: f64,
    /// A speed whose PBH distance is below this is called (nearly) uncontrollable.
    pub controllability_tol: f64,
    /// Let the range contain a (nearly) uncontrollable speed.
    pub allow_uncontrollable: bool,
    /// Verification points per grid interval (≥ 10).
    pub verify_refinement: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            gamma: 5.0,
            v_min: 1.0,
            intervals: 80,
            rho: 0.5,
            zeta: 0.6,
            omega_n: 20.0,
            objective: Objective::ActuatorBound,
            lmi_margin: 1e-3,
            decay_rate: 2.0,
            regularization: 1e-3,
            state_scale: [0.04, 0.04, 0.1, 0.2],
            u_max: 1.5,
            controllability_tol: 1e-2,
            allow_uncontrollable: false,
            verify_refinement: 20,
        }
    }
}

/// The paper's default grid spacing `h` (m/s), used when no interval count is given.
pub const DEFAULT_SPACING: f64 = 0.05;

impl Settings {
    /// Sector half-angle `theta = acos zeta` (rad).
    pub fn theta(&self) -> f64 {
        self.zeta.acos()
    }

    /// Disc radius `r = omega_n / sin theta` (rad/s).
    pub fn r(&self) -> f64 {
        self.omega_n / self.theta().sin()
    }

    /// Grid spacing `h` (m/s).
    pub fn h(&self) -> f64 {
        (self.gamma - self.v_min) / self.intervals as f64
    }

    /// Number of intervals that gives the paper's spacing `h = 0.05` on `[v_min, gamma]`.
    pub fn intervals_for_default_spacing(v_min: f64, gamma: f64) -> usize {
        (((gamma - v_min) / DEFAULT_SPACING).round() as usize).max(2)
    }

    /// Reject values for which the problem is not defined, naming the setting.
    pub fn validate(&self) -> Result<(), SynthError> {
        let bad = |flag: &str, value: String, why: &str| {
            Err(SynthError::InvalidSetting {
                flag: flag.to_string(),
                value,
                why: why.to_string(),
            })
        };
        let finite = |x: f64| x.is_finite();
        if !finite(self.gamma) || self.gamma <= 0.0 {
            return bad(
                "--gamma",
                self.gamma.to_string(),
                "must be a positive speed in m/s",
            );
        }
        if !finite(self.v_min) || self.v_min < 0.0 {
            return bad("--v-min", self.v_min.to_string(), "must be a speed ≥ 0 m/s");
        }
        if self.v_min >= self.gamma {
            return bad(
                "--v-min",
                self.v_min.to_string(),
                &format!("must be below --gamma = {}", self.gamma),
            );
        }
        if self.intervals < 2 {
            return bad(
                "--grid",
                self.intervals.to_string(),
                "needs at least 2 intervals",
            );
        }
        if !finite(self.rho) || self.rho < 0.0 {
            return bad("--rho", self.rho.to_string(), "must be ≥ 0 m/s²");
        }
        if !finite(self.zeta) || self.zeta <= 0.0 || self.zeta >= 1.0 {
            return bad("--zeta", self.zeta.to_string(), "must lie in (0, 1)");
        }
        if !finite(self.omega_n) || self.omega_n <= 0.0 {
            return bad(
                "--omega-n",
                self.omega_n.to_string(),
                "must be positive (rad/s)",
            );
        }
        if !finite(self.lmi_margin) || self.lmi_margin < 0.0 {
            return bad("--lmi-margin", self.lmi_margin.to_string(), "must be ≥ 0");
        }
        if !finite(self.decay_rate) || self.decay_rate < 0.0 {
            return bad(
                "decay_rate",
                self.decay_rate.to_string(),
                "must be ≥ 0 (1/s)",
            );
        }
        if !finite(self.regularization) || self.regularization < 0.0 {
            return bad(
                "regularization",
                self.regularization.to_string(),
                "must be ≥ 0",
            );
        }
        if let Some(s) = self
            .state_scale
            .iter()
            .find(|s| !(s.is_finite() && **s > 0.0))
        {
            return bad(
                "state_scale",
                s.to_string(),
                "every magnitude must be positive",
            );
        }
        if !finite(self.u_max) || self.u_max <= 0.0 {
            return bad("u_max", self.u_max.to_string(), "must be positive (N·m)");
        }
        if self.verify_refinement < 10 {
            return bad(
                "verify_refinement",
                self.verify_refinement.to_string(),
                "the check grid must be at least 10× finer",
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_give_the_papers_region_and_spacing() {
        let s = Settings::default();
        // Paper: r ≈ 25 rad/s, theta ≈ 0.93 rad, h = 0.05 m/s.
        assert!((s.r() - 25.0).abs() < 1e-9, "{}", s.r());
        assert!((s.theta() - 0.9273).abs() < 1e-4);
        assert!((s.h() - 0.05).abs() < 1e-12);
        assert_eq!(
            Settings::intervals_for_default_spacing(s.v_min, s.gamma),
            s.intervals
        );
        assert!(s.validate().is_ok());
    }

    #[test]
    fn bad_values_name_their_flag() {
        let s = Settings {
            zeta: 1.2,
            ..Settings::default()
        };
        let msg = s.validate().unwrap_err().to_string();
        assert!(msg.contains("--zeta") && msg.contains("1.2"), "{msg}");
    }
}
