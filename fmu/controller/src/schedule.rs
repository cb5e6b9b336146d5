//! The embedded gain schedule and the paper's interpolation
//! `K(v) = K_bar(v) Y(v)⁻¹`, with `Y` and `K_bar` linear in `v` between grid points.

use crate::segment::Segment;
use nalgebra::{Matrix4, RowVector4};

/// A gain schedule as embedded at build time: grid speeds with `Y_j` and `K_bar_j`.
#[derive(Clone, Copy, Debug)]
pub struct GainSchedule {
    /// Grid speeds `v_j` (m/s), increasing.
    pub v: &'static [f64],
    /// `Y_j`, row-major 4×4, symmetric positive definite.
    pub y: &'static [[f64; 16]],
    /// `K_bar_j`.
    pub k_bar: &'static [[f64; 4]],
    /// Per segment `[v_j, v_{j+1}]`, `Y(v)⁻¹` in factored form (computed at build time).
    pub segments: &'static [Segment],
}

/// The gains for one speed, and whether that speed is inside the verified range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains {
    /// `K(v) = [k_phi, k_delta, k_phi_dot, k_delta_dot]`, `T_delta = K x`.
    pub k: [f64; 4],
    /// `v` lies in `[v_0, v_N]`; outside, `k` is the nearest end's.
    pub in_schedule: bool,
}

impl GainSchedule {
    /// The verified speed range `[v_0, v_N]`.
    pub fn range(&self) -> (f64, f64) {
        (self.v[0], self.v[self.v.len() - 1])
    }

    /// The segment holding `v` (clamped to the range) and the position `s ∈ [0, 1]` in it.
    fn locate(&self, v: f64) -> (bool, usize, f64) {
        let (lo, hi) = self.range();
        let in_schedule = (lo..=hi).contains(&v);
        let v = v.clamp(lo, hi);
        // Segment j holds v_j ≤ v ≤ v_{j+1}; the last point belongs to the last segment.
        let j = self
            .v
            .partition_point(|&vj| vj <= v)
            .clamp(1, self.v.len() - 1)
            - 1;
        (
            in_schedule,
            j,
            (v - self.v[j]) / (self.v[j + 1] - self.v[j]),
        )
    }

    fn k_bar_at(&self, j: usize, s: f64) -> [f64; 4] {
        let (b0, b1) = (&self.k_bar[j], &self.k_bar[j + 1]);
        std::array::from_fn(|i| (1.0 - s) * b0[i] + s * b1[i])
    }

    /// `K(v) = K_bar(v) Y(v)⁻¹`; outside the range the speed is clamped to the nearest end.
    ///
    /// `Y(v)⁻¹ = P (I + sΛ)⁻¹ Pᵀ` from the segment's factored form, so a new speed
    /// costs two 4×4 products and four independent divisions (see `segment.rs`);
    /// [`GainSchedule::gains_direct`] is the same formula with a Cholesky solve.
    pub fn gains(&self, v: f64) -> Gains {
        let (in_schedule, j, s) = self.locate(v);
        let k_bar = self.k_bar_at(j, s);
        let Segment { p, lambda } = &self.segments[j];
        let w: [f64; 4] = std::array::from_fn(|i| {
            (0..4).map(|m| k_bar[m] * p[m * 4 + i]).sum::<f64>() / (1.0 + s * lambda[i])
        });
        let k = std::array::from_fn(|c| (0..4).map(|i| w[i] * p[c * 4 + i]).sum());
        Gains { k, in_schedule }
    }

    /// `K(v)` as the paper forms it: interpolate `Y` and `K_bar`, solve `Y Kᵀ = K_barᵀ`
    /// by Cholesky. The reference for [`GainSchedule::gains`].
    pub fn gains_direct(&self, v: f64) -> Gains {
        let (in_schedule, j, s) = self.locate(v);
        let y = Matrix4::from_row_slice(&self.y[j]) * (1.0 - s)
            + Matrix4::from_row_slice(&self.y[j + 1]) * s;
        let k_bar = RowVector4::from(self.k_bar_at(j, s));
        // Y(v) is a convex combination of positive definite matrices, so Cholesky
        // succeeds; zero gains would be the safe answer if it did not.
        let k = y
            .cholesky()
            .map(|chol| chol.solve(&k_bar.transpose()))
            .unwrap_or_default();
        Gains {
            k: [k[0], k[1], k[2], k[3]],
            in_schedule,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const I: [f64; 16] = [
        1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    ];
    const TWO_I: [f64; 16] = [
        2.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 2.0,
    ];
    // Y from I to 2I: L = I, M = I, so P = I and Λ = [1, 1, 1, 1].
    const TOY: GainSchedule = GainSchedule {
        v: &[1.0, 2.0],
        y: &[I, TWO_I],
        k_bar: &[[1.0, 2.0, 3.0, 4.0], [4.0, 4.0, 4.0, 4.0]],
        segments: &[Segment {
            p: I,
            lambda: [1.0; 4],
        }],
    };

    fn close(a: [f64; 4], b: [f64; 4]) -> bool {
        // The Cholesky solve rounds: a few ulps of the gains' size.
        a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= 1e-14 * y.abs().max(1.0))
    }

    #[test]
    fn the_direct_solve_agrees_on_the_toy() {
        for v in [1.0, 1.25, 1.5, 2.0] {
            assert!(close(TOY.gains_direct(v).k, TOY.gains(v).k), "v = {v}");
        }
    }

    #[test]
    fn grid_points_give_k_bar_times_y_inverse() {
        assert!(close(TOY.gains(1.0).k, [1.0, 2.0, 3.0, 4.0]));
        assert!(
            close(TOY.gains(2.0).k, [2.0, 2.0, 2.0, 2.0]),
            "{:?}",
            TOY.gains(2.0).k
        );
    }

    #[test]
    fn between_points_y_and_k_bar_are_interpolated_not_k() {
        // At v = 1.5: Y = 1.5 I, K_bar = [2.5, 3, 3.5, 4]; K = K_bar / 1.5.
        let k = TOY.gains(1.5).k;
        assert!(
            close(k, [2.5 / 1.5, 3.0 / 1.5, 3.5 / 1.5, 4.0 / 1.5]),
            "{k:?}"
        );
        // Interpolating K itself would give 2.75 for the first gain, not 1.667.
    }

    #[test]
    fn the_factored_form_equals_the_cholesky_solve_over_the_embedded_schedule() {
        let (lo, hi) = crate::EMBEDDED.range();
        let mut worst = 0.0f64;
        for i in 0..=4000 {
            let v = lo + (hi - lo) * f64::from(i) / 4000.0;
            let (fast, direct) = (
                crate::EMBEDDED.gains(v).k,
                crate::EMBEDDED.gains_direct(v).k,
            );
            let scale = direct.iter().fold(0.0f64, |m, k| m.max(k.abs()));
            for (a, b) in fast.iter().zip(direct) {
                worst = worst.max((a - b).abs() / scale);
            }
        }
        // Two orders of evaluating the same formula: rounding of 4×4 products and
        // an eigen-decomposition, well below the 1e-12 the tests of the FMU use.
        assert!(worst < 1e-12, "worst relative difference {worst:e}");
    }

    #[test]
    fn factoring_refuses_segments_that_leave_the_positive_definite_cone() {
        assert!(crate::segment::factor_segment(&I, &TWO_I).is_some());
        let mut indefinite = I;
        indefinite[0] = -1.0;
        assert_eq!(crate::segment::factor_segment(&indefinite, &I), None);
        assert_eq!(crate::segment::factor_segment(&I, &indefinite), None);
    }

    #[test]
    fn outside_the_range_the_nearest_end_is_held_and_flagged() {
        assert_eq!(
            TOY.gains(0.2),
            Gains {
                k: TOY.gains(1.0).k,
                in_schedule: false
            }
        );
        assert_eq!(
            TOY.gains(7.0),
            Gains {
                k: TOY.gains(2.0).k,
                in_schedule: false
            }
        );
        assert!(TOY.gains(1.0).in_schedule && TOY.gains(2.0).in_schedule);
    }
}
