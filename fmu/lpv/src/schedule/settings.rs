//! The inputs of a synthesis, as a schedule records them.

use super::uncertainty::Uncertainty;
use crate::bicycle::Bicycle;

/// What the synthesis minimizes besides satisfying (9)–(11).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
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

    /// The objective with this name.
    pub fn from_name(name: &str) -> Option<Objective> {
        [Objective::Feasibility, Objective::ActuatorBound]
            .into_iter()
            .find(|o| o.name() == name)
    }
}

/// The inputs of one synthesis run.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Settings {
    /// Upper end of the speed range `gamma` (m/s).
    pub gamma: f64,
    /// Lower end of the speed range `v_min` (m/s).
    pub v_min: f64,
    /// Number of grid intervals `N`; the spacing is `h = (gamma - v_min) / N`.
    #[cfg_attr(feature = "serde", serde(rename = "grid"))]
    pub intervals: usize,
    /// Bound on the acceleration `rho` (m/s²): `|v'| ≤ rho`.
    pub rho: f64,
    /// Minimum closed-loop damping ratio `zeta` (`theta = acos zeta`).
    pub zeta: f64,
    /// Natural-frequency bound `omega_n` (rad/s); the disc radius is `r = omega_n / sin theta`.
    pub omega_n: f64,
    /// What the synthesis minimizes.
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
    #[cfg_attr(feature = "serde", serde(default))]
    pub allow_uncontrollable: bool,
    /// Verification points per grid interval (≥ 10).
    pub verify_refinement: usize,
    /// The bicycle the schedule is for. A file that names none is for the seed
    /// paper's bicycle (every file written before bicycles could be chosen), and
    /// the paper's bicycle is written as no entry, so those files keep their bytes.
    #[cfg_attr(
        feature = "serde",
        serde(
            default = "Bicycle::paper",
            skip_serializing_if = "Bicycle::is_paper",
            with = "crate::bicycle::record"
        )
    )]
    pub bicycle: Bicycle,
    /// The model error the LMIs are imposed for (at every vertex) and the
    /// verification checks; none (written as no entry) for the nominal model.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Uncertainty::is_none")
    )]
    pub uncertainty: Uncertainty,
    /// Period of the digital controller (s): the verification checks the loop
    /// sampled with a zero-order hold at this period. A file without it was not
    /// checked sampled; it reads as the controller's 0.01 s.
    #[cfg_attr(feature = "serde", serde(default = "default_sample_period"))]
    pub sample_period: f64,
    /// Whether the sampled loop applies `u_k = K x_k` one period late (a whole
    /// sample of computation delay), as the verification checks it.
    #[cfg_attr(feature = "serde", serde(default))]
    pub computation_delay: bool,
}

/// The controller FMU's default `sample_period` (s).
pub const DEFAULT_SAMPLE_PERIOD: f64 = 0.01;

#[cfg(feature = "serde")]
fn default_sample_period() -> f64 {
    DEFAULT_SAMPLE_PERIOD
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
            bicycle: Bicycle::paper(),
            uncertainty: Uncertainty::default_design(),
            sample_period: DEFAULT_SAMPLE_PERIOD,
            computation_delay: false,
        }
    }
}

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

    /// The grid `v_j = v_min + j h`, `j = 0..=N`.
    pub fn speeds(&self) -> Vec<f64> {
        crate::grid::speeds(self.v_min, self.gamma, self.intervals)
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
        assert_eq!(s.speeds().len(), s.intervals + 1);
    }

    #[test]
    fn names_round_trip() {
        for o in [Objective::Feasibility, Objective::ActuatorBound] {
            assert_eq!(Objective::from_name(o.name()), Some(o));
        }
    }
}
