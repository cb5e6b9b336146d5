//! Exact zero-order-hold discretization of `x' = A x + G u` over a step `h`.

use nalgebra::{Matrix4, Matrix4x2, SMatrix, Vector2, Vector4};

/// `x(t+h) = Phi x(t) + Gamma u` for inputs `u` held constant over the step.
#[derive(Clone, Debug, PartialEq)]
pub struct Discretization {
    /// `Phi = exp(A h)`.
    pub phi: Matrix4<f64>,
    /// `Gamma = ∫₀ʰ exp(A s) ds · G`.
    pub gamma: Matrix4x2<f64>,
}

/// The largest 1-norm of `[[A, G], [0, 0]] h` whose exponential is attempted.
///
/// nalgebra's `exp` picks its Padé order from norms of powers of the matrix up
/// to the 10th; beyond a norm of about 6e30 those overflow to infinity, its
/// scaling count becomes `u64::MAX`, and it squares the matrix forever. Any
/// physical step is far below the bound (v = 100 m/s, h = 1e4 s give about 1e8).
pub const MAX_EXPONENT_NORM: f64 = 1e30;

impl Discretization {
    /// Both blocks at once from the exponential of the augmented matrix
    /// `[[A, G], [0, 0]] h`, whose top rows are `[Phi, Gamma]`.
    pub fn new(a: &Matrix4<f64>, g: &Matrix4x2<f64>, h: f64) -> Discretization {
        Self::exponential(&augmented(a, g, h))
    }

    /// As [`Discretization::new`], or `None` when the augmented matrix has a
    /// non-finite entry or a 1-norm above [`MAX_EXPONENT_NORM`].
    pub fn checked(a: &Matrix4<f64>, g: &Matrix4x2<f64>, h: f64) -> Option<Discretization> {
        let m = augmented(a, g, h);
        let norm = m
            .column_iter()
            .map(|column| column.iter().map(|x| x.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        // Written so that a NaN norm (and so a NaN or infinite entry) is refused.
        let tractable = norm <= MAX_EXPONENT_NORM && m.iter().all(|x| x.is_finite());
        tractable.then(|| Self::exponential(&m))
    }

    fn exponential(m: &SMatrix<f64, 6, 6>) -> Discretization {
        let e = m.exp();
        Discretization {
            phi: e.fixed_view::<4, 4>(0, 0).into_owned(),
            gamma: e.fixed_view::<4, 2>(0, 4).into_owned(),
        }
    }

    /// The state one step later.
    #[inline]
    pub fn step(&self, x: &Vector4<f64>, u: &Vector2<f64>) -> Vector4<f64> {
        self.phi * x + self.gamma * u
    }
}

/// `[[A, G], [0, 0]] h`.
fn augmented(a: &Matrix4<f64>, g: &Matrix4x2<f64>, h: f64) -> SMatrix<f64, 6, 6> {
    let mut m = SMatrix::<f64, 6, 6>::zeros();
    m.fixed_view_mut::<4, 4>(0, 0).copy_from(&(a * h));
    m.fixed_view_mut::<4, 2>(0, 4).copy_from(&(g * h));
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_case_matches_closed_form() {
        // x' = -2 x + u: Phi = e^{-2h}, Gamma = (1 - e^{-2h}) / 2.
        let mut a = Matrix4::zeros();
        a[(0, 0)] = -2.0;
        let mut g = Matrix4x2::zeros();
        g[(0, 0)] = 1.0;
        let d = Discretization::new(&a, &g, 0.3);
        let e = (-0.6f64).exp();
        assert!((d.phi[(0, 0)] - e).abs() < 1e-15);
        assert!((d.gamma[(0, 0)] - (1.0 - e) / 2.0).abs() < 1e-15);
    }

    #[test]
    fn two_half_steps_equal_one_full_step() {
        // The semigroup property holds for the exact solution, not for Euler.
        let a = crate::plant::a_matrix(2.0);
        let g = Matrix4x2::from_columns(&[crate::plant::b_matrix(), crate::plant::e_matrix()]);
        let (x, u) = (Vector4::new(0.1, -0.05, 0.2, 0.0), Vector2::new(0.3, -1.0));
        let full = Discretization::new(&a, &g, 0.02).step(&x, &u);
        let half = Discretization::new(&a, &g, 0.01);
        let twice = half.step(&half.step(&x, &u), &u);
        assert!((full - twice).amax() < 1e-14, "{}", (full - twice).amax());
    }

    #[test]
    fn checked_refuses_what_exp_cannot_finish_and_agrees_elsewhere() {
        let g = Matrix4x2::from_columns(&[crate::plant::b_matrix(), crate::plant::e_matrix()]);
        let a = crate::plant::a_matrix(3.0);
        assert_eq!(
            Discretization::checked(&a, &g, 0.01),
            Some(Discretization::new(&a, &g, 0.01))
        );
        // Found by the deserialize fuzz target: at v = -2.04e40 (h = 0.01) the
        // unchecked exponential never returns.
        let huge = crate::plant::a_matrix(-2.0416942015256308e40);
        assert_eq!(Discretization::checked(&huge, &g, 0.01), None);
        assert_eq!(Discretization::checked(&a, &g, f64::MAX), None);
        assert_eq!(
            Discretization::checked(&crate::plant::a_matrix(1e200), &g, 0.01),
            None
        );
    }
}
