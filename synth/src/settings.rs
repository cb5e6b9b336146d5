//! The synthesis settings: their data type is the LPV core's (a schedule records
//! them), their domain and defaults for the command line are here.

use crate::error::SynthError;
pub use lpv::schedule::{Objective, Settings};

/// The paper's default grid spacing `h` (m/s), used when no interval count is given.
pub const DEFAULT_SPACING: f64 = 0.05;

/// Number of intervals that gives the paper's spacing `h = 0.05` on `[v_min, gamma]`.
pub fn intervals_for_default_spacing(v_min: f64, gamma: f64) -> usize {
    (((gamma - v_min) / DEFAULT_SPACING).round() as usize).max(2)
}

/// Refuses values for which the problem is not defined, naming the setting.
pub fn validate(s: &Settings) -> Result<(), SynthError> {
    let bad = |flag: &str, value: String, why: &str| {
        Err(SynthError::InvalidSetting {
            flag: flag.to_string(),
            value,
            why: why.to_string(),
        })
    };
    let finite = |x: f64| x.is_finite();
    if !finite(s.gamma) || s.gamma <= 0.0 {
        return bad(
            "--gamma",
            s.gamma.to_string(),
            "must be a positive speed in m/s",
        );
    }
    if !finite(s.v_min) || s.v_min < 0.0 {
        return bad("--v-min", s.v_min.to_string(), "must be a speed ≥ 0 m/s");
    }
    if s.v_min >= s.gamma {
        return bad(
            "--v-min",
            s.v_min.to_string(),
            &format!("must be below --gamma = {}", s.gamma),
        );
    }
    if s.intervals < 2 {
        return bad(
            "--grid",
            s.intervals.to_string(),
            "needs at least 2 intervals",
        );
    }
    if !finite(s.rho) || s.rho < 0.0 {
        return bad("--rho", s.rho.to_string(), "must be ≥ 0 m/s²");
    }
    if !finite(s.zeta) || s.zeta <= 0.0 || s.zeta >= 1.0 {
        return bad("--zeta", s.zeta.to_string(), "must lie in (0, 1)");
    }
    if !finite(s.omega_n) || s.omega_n <= 0.0 {
        return bad(
            "--omega-n",
            s.omega_n.to_string(),
            "must be positive (rad/s)",
        );
    }
    if !finite(s.lmi_margin) || s.lmi_margin < 0.0 {
        return bad("--lmi-margin", s.lmi_margin.to_string(), "must be ≥ 0");
    }
    if !finite(s.decay_rate) || s.decay_rate < 0.0 {
        return bad("decay_rate", s.decay_rate.to_string(), "must be ≥ 0 (1/s)");
    }
    if !finite(s.regularization) || s.regularization < 0.0 {
        return bad(
            "regularization",
            s.regularization.to_string(),
            "must be ≥ 0",
        );
    }
    if let Some(x) = s.state_scale.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
        return bad(
            "state_scale",
            x.to_string(),
            "every magnitude must be positive",
        );
    }
    if !finite(s.u_max) || s.u_max <= 0.0 {
        return bad("u_max", s.u_max.to_string(), "must be positive (N·m)");
    }
    for (name, b) in lpv::schedule::uncertainty::GROUP_NAMES
        .iter()
        .zip(s.uncertainty.bounds())
    {
        if !(b.is_finite() && (0.0..1.0).contains(&b)) {
            return bad(
                "--uncertainty",
                format!("{name}={b}"),
                "a relative bound must lie in [0, 1) (a factor 1 - bound ≤ 0 flips the sign of the group)",
            );
        }
    }
    if let Some(rate) = s.uncertainty.decay_rate {
        if !finite(rate) || rate < 0.0 {
            return bad("--vertex-decay-rate", rate.to_string(), "must be ≥ 0 (1/s)");
        }
    }
    if !finite(s.sample_period) || s.sample_period <= 0.0 || s.sample_period > 1.0 {
        return bad(
            "--sample-period",
            s.sample_period.to_string(),
            "must lie in (0, 1] s",
        );
    }
    if s.verify_refinement < 10 {
        return bad(
            "verify_refinement",
            s.verify_refinement.to_string(),
            "the check grid must be at least 10× finer",
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_valid_and_use_the_papers_spacing() {
        let s = Settings::default();
        assert_eq!(intervals_for_default_spacing(s.v_min, s.gamma), s.intervals);
        assert!(validate(&s).is_ok());
    }

    #[test]
    fn bad_values_name_their_flag() {
        let s = Settings {
            zeta: 1.2,
            ..Settings::default()
        };
        let msg = validate(&s).unwrap_err().to_string();
        assert!(msg.contains("--zeta") && msg.contains("1.2"), "{msg}");
    }
}
