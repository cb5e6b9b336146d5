//! The seed paper's bicycle, eq. (2)–(4): `x' = A(v) x + B T_delta + E T_phi`,
//! with the matrices as printed.
//!
//! This is the single definition of the paper's plant: the BicycleLPV FMU, the
//! LMI synthesis and its verification all read it from here (any other bicycle is
//! a [`crate::bicycle::Bicycle`]; [`crate::bicycle::Bicycle::paper`] is this one).

use nalgebra::{Matrix2, Matrix4, Vector4};

/// Number of states: `x = [phi, delta, phi_dot, delta_dot]`.
pub const STATES: usize = 4;

pub use crate::bicycle::paper;

/// The forward speeds (m/s) the model is declared for, `[min, max]` of the FMUs'
/// `v`. The model linearizes the Whipple bicycle about upright forward riding:
/// `v < 0` (riding backwards) is outside it, `v = 0` (standing) is its limit. Above
/// 10 m/s (36 km/h) the assumptions it rests on (rolling without slip, no
/// aerodynamic drag, rigid frame) stop being the dominant physics for an
/// unridden bicycle, and the paper's experiments and the schedule (1 to 5 m/s)
/// stay well inside.
pub const SPEED_RANGE: (f64, f64) = (0.0, 10.0);

/// `(M⁻¹)₁₁`, the one entry of `M⁻¹` the paper does not print.
pub fn inverse_mass_11() -> f64 {
    paper::INVERSE_MASS_11
}

/// The state matrix `A(v)` of eq. (4) at forward speed `v` (m/s).
pub fn a_matrix(v: f64) -> Matrix4<f64> {
    paper::FIRST_ORDER.a(v)
}

/// The steer-torque input matrix `B` of eq. (4): `T_delta` in N·m.
pub fn b_matrix() -> Vector4<f64> {
    paper::FIRST_ORDER.b()
}

/// The roll-torque disturbance input `E = [0, 0, (M⁻¹)₁₁, (M⁻¹)₂₁]ᵀ`: `T_phi` in N·m.
pub fn e_matrix() -> Vector4<f64> {
    paper::FIRST_ORDER.e()
}

/// The mass matrix `M` implied by the paper's `B` and the symmetry of `K0`.
pub fn mass_matrix() -> Option<Matrix2<f64>> {
    paper::FIRST_ORDER.inverse_mass().try_inverse()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_mass_entry_matches_design_note() {
        // DESIGN.md derives 0.1458 by hand; four digits is what it prints.
        assert!(
            (inverse_mass_11() - 0.1458).abs() < 5e-5,
            "{}",
            inverse_mass_11()
        );
    }

    #[test]
    fn implied_mass_matrix_is_symmetric_positive_definite_and_k0_symmetric() {
        let m = mass_matrix().expect("M⁻¹ is invertible");
        assert!((m[(0, 1)] - m[(1, 0)]).abs() < 1e-12);
        assert!(m[(0, 0)] > 0.0 && m.determinant() > 0.0, "{m}");
        let g = Matrix2::new(13.67, 0.225, 4.857, 10.81);
        let k0 = -m * g;
        // Symmetric to rounding: the paper's numbers have 3–4 digits.
        assert!((k0[(0, 1)] - k0[(1, 0)]).abs() < 1e-9, "{k0}");
    }

    #[test]
    fn a_matrix_reproduces_eq_4_entries() {
        let a = a_matrix(2.0);
        assert_eq!(a[(2, 1)], 0.225 - 1.319 * 4.0);
        assert_eq!(a[(3, 3)], -2.388 * 2.0);
        assert_eq!(a[(3, 0)], 4.857);
        assert_eq!(a[(0, 2)], 1.0);
    }

    #[test]
    fn open_loop_poles_at_standstill_match_the_paper() {
        // Paper: ±3.23 and ±3.74 at v = 0 (DESIGN.md recomputes ±3.24, ±3.74).
        let eig = a_matrix(0.0).complex_eigenvalues();
        let mut re: Vec<f64> = eig.iter().map(|c| c.re).collect();
        re.sort_by(f64::total_cmp);
        for (got, want) in re.iter().zip([-3.74, -3.24, 3.24, 3.74]) {
            assert!((got - want).abs() < 0.01, "poles {re:?}");
        }
        assert!(eig.iter().all(|c| c.im.abs() < 1e-9));
    }

    fn max_real_part(v: f64) -> f64 {
        a_matrix(v)
            .complex_eigenvalues()
            .iter()
            .map(|c| c.re)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    #[test]
    fn self_stable_speed_window_lies_between_weave_and_capsize_speeds() {
        // DESIGN.md: weave stabilises near 3.3 m/s, capsize crosses near 4.0 m/s.
        assert!(max_real_part(3.0) > 0.0);
        assert!(max_real_part(3.6) < 0.0);
        assert!(max_real_part(4.3) > 0.0);
    }
}
