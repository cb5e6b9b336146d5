//! The embedded gain schedule and the paper's interpolation
//! `K(v) = K_bar(v) Y(v)⁻¹`, with `Y` and `K_bar` linear in `v` between grid points.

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

    /// `K(v)`: outside the range the speed is clamped to the nearest end.
    pub fn gains(&self, v: f64) -> Gains {
        let (lo, hi) = self.range();
        let in_schedule = (lo..=hi).contains(&v);
        let v = v.clamp(lo, hi);
        // Segment j holds v_j ≤ v ≤ v_{j+1}; the last point belongs to the last segment.
        let j = self
            .v
            .partition_point(|&vj| vj <= v)
            .clamp(1, self.v.len() - 1)
            - 1;
        let s = (v - self.v[j]) / (self.v[j + 1] - self.v[j]);
        let y = Matrix4::from_row_slice(&self.y[j]) * (1.0 - s)
            + Matrix4::from_row_slice(&self.y[j + 1]) * s;
        let k_bar = RowVector4::from_row_slice(&self.k_bar[j]) * (1.0 - s)
            + RowVector4::from_row_slice(&self.k_bar[j + 1]) * s;
        // Y(v) is a convex combination of positive definite matrices, so Cholesky
        // succeeds; K = K_bar Y⁻¹ is the solution of Y Kᵀ = K_barᵀ (Y symmetric).
        let k = match y.cholesky() {
            Some(chol) => chol.solve(&k_bar.transpose()),
            None => y.lu().solve(&k_bar.transpose()).unwrap_or_default(),
        };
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
    const TOY: GainSchedule = GainSchedule {
        v: &[1.0, 2.0],
        y: &[I, TWO_I],
        k_bar: &[[1.0, 2.0, 3.0, 4.0], [4.0, 4.0, 4.0, 4.0]],
    };

    fn close(a: [f64; 4], b: [f64; 4]) -> bool {
        // The Cholesky solve rounds: a few ulps of the gains' size.
        a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= 1e-14 * y.abs().max(1.0))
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
