//! A-posteriori check of a schedule, independent of the solver's claim.
//!
//! On a grid `verify_refinement` times finer than the synthesis grid, with `Y(v)`
//! and `K_bar(v)` linearly interpolated and `K(v) = K_bar(v) Y(v)⁻¹`:
//! `Y(v) ≻ 0`; every eigenvalue of `A(v) + B K(v)` has damping `≥ zeta` and
//! modulus `≤ r`; and the parameter-dependent Lyapunov inequality (8)
//! `A_cl Y + Y A_cl' ∓ rho dY/dv ≺ 0` holds with `dY/dv` of the interpolant —
//! each at every vertex of the uncertainty set (the plants are formed here from
//! the set, not taken from the LMIs); and the loop the controller runs, sampled
//! with a zero-order hold at `sample_period` (optionally one period of computation
//! delay), has a spectral radius below 1 at every speed and vertex.
//! This module only computes; what the checks mean (names, units, strictness) is
//! [`lpv::schedule::Check`]'s.

use crate::error::SynthError;
use crate::settings::Settings;
use lpv::discretization::Discretization;
use lpv::schedule::uncertainty::{self, Factors, Vertex};
use lpv::schedule::{Margin, Peak, Schedule, Verification};
use nalgebra::{Matrix4, Matrix4x2, RowVector4, SMatrix, SymmetricEigen, Vector4};

/// The worst margin seen so far of one check.
#[derive(Clone, Copy)]
struct Worst(Margin);

impl Worst {
    fn new() -> Worst {
        Worst(Margin::nominal(f64::INFINITY, f64::NAN))
    }

    fn update(&mut self, margin: f64, v: f64, vertex: Option<Factors>) {
        // NaN must count as a violation, not slip through a `<` comparison.
        if margin.is_nan() || margin < self.0.margin {
            self.0 = Margin {
                margin: if margin.is_nan() {
                    f64::NEG_INFINITY
                } else {
                    margin
                },
                v,
                vertex,
            };
        }
    }
}

/// The checks' running worst margins, in [`lpv::schedule::Check::ALL`] order.
struct Worsts {
    y_positive: Worst,
    damping: Worst,
    radius: Worst,
    plus_rho: Worst,
    minus_rho: Worst,
    sampled: Worst,
}

/// Checks a schedule against the region and rate bound of `settings`, at every
/// vertex of its uncertainty set, and its sampled loop.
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
    schedule.check_shape()?;
    let view = schedule.view();
    let m = settings.verify_refinement.max(10);
    let s_inv = Matrix4::from_diagonal(&nalgebra::Vector4::from(
        settings.state_scale.map(|s| 1.0 / s),
    ));
    let vertices = uncertainty::vertices(
        &settings.uncertainty,
        &settings.bicycle.first_order,
        settings.decay_rate,
    );
    let mut worst = Worsts {
        y_positive: Worst::new(),
        damping: Worst::new(),
        radius: Worst::new(),
        plus_rho: Worst::new(),
        minus_rho: Worst::new(),
        sampled: Worst::new(),
    };
    let mut points = 0;
    let mut max_abs_k = [0.0f64; 4];
    let mut max_box_torque = Peak {
        value: 0.0,
        v: f64::NAN,
    };
    for j in 0..schedule.v.len() - 1 {
        let dy = view.slope(j);
        // Both ends of every segment are checked with that segment's slope dY/dv.
        for k in 0..=m {
            let t = k as f64 / m as f64;
            let v = schedule.v[j] + t * (schedule.v[j + 1] - schedule.v[j]);
            let y = view.y_at(j, t);
            let y = (y + y.transpose()) * 0.5;
            let k_bar = view.k_bar_at(j, t);
            points += 1;
            worst.y_positive.update(
                SymmetricEigen::new(s_inv * y * s_inv).eigenvalues.min(),
                v,
                None,
            );
            let Some(gain) = check_point(settings, &vertices, v, &y, &k_bar, &dy, &mut worst)
            else {
                continue;
            };
            for (i, g) in gain.iter().enumerate() {
                max_abs_k[i] = max_abs_k[i].max(g.abs());
            }
            let box_torque: f64 = gain
                .iter()
                .zip(settings.state_scale)
                .map(|(g, s)| g.abs() * s)
                .sum();
            if box_torque > max_box_torque.value || box_torque.is_nan() {
                max_box_torque = Peak {
                    value: box_torque,
                    v,
                };
            }
        }
    }
    Ok(Verification {
        y_positive: worst.y_positive.0,
        damping: worst.damping.0,
        radius: worst.radius.0,
        lyapunov_plus_rho: worst.plus_rho.0,
        lyapunov_minus_rho: worst.minus_rho.0,
        sampled_decay: Some(worst.sampled.0),
        vertices: vertices.len(),
        points,
        max_abs_k,
        max_box_torque,
    })
}

/// The closed-loop checks at one speed and every vertex; the gain `K(v)`, or `None`
/// (every check then counted as violated) when `Y(v)` is not positive definite.
fn check_point(
    settings: &Settings,
    vertices: &[Vertex],
    v: f64,
    y: &Matrix4<f64>,
    k_bar: &RowVector4<f64>,
    dy: &Matrix4<f64>,
    worst: &mut Worsts,
) -> Option<RowVector4<f64>> {
    let Some(chol) = y.cholesky() else {
        for c in [
            &mut worst.damping,
            &mut worst.radius,
            &mut worst.plus_rho,
            &mut worst.minus_rho,
            &mut worst.sampled,
        ] {
            c.update(f64::NAN, v, None);
        }
        return None;
    };
    let gain = chol.solve(&k_bar.transpose()).transpose();
    let l_inv = chol.l().try_inverse().unwrap_or_else(Matrix4::zeros);
    let r = settings.r();
    for vertex in vertices {
        let at = vertex.factors;
        let b = vertex.plant.b();
        let a = vertex.plant.a(v);
        let a_cl = a + b * gain;
        for lambda in a_cl.complex_eigenvalues().iter() {
            let modulus = lambda.norm();
            let damping = if modulus > 0.0 {
                -lambda.re / modulus
            } else {
                1.0
            };
            if vertex.region {
                worst.damping.update(damping - settings.zeta, v, at);
                worst.radius.update(r - modulus, v, at);
            }
        }
        // L = A Y + B K_bar + (·)' ∓ rho dY/dv, congruence by L_Y⁻¹ (Y = L_Y L_Y').
        let acl_y = a * y + b * k_bar;
        let sym = acl_y + acl_y.transpose();
        for (sign, check) in [(1.0, &mut worst.plus_rho), (-1.0, &mut worst.minus_rho)] {
            let lyap = sym - dy * (sign * settings.rho);
            let normalized = l_inv * lyap * l_inv.transpose();
            let normalized = (normalized + normalized.transpose()) * 0.5;
            check.update(
                -0.5 * SymmetricEigen::new(normalized).eigenvalues.max(),
                v,
                at,
            );
        }
        let decay = sampled_decay(
            &a,
            &b,
            &gain,
            settings.sample_period,
            settings.computation_delay,
        );
        worst.sampled.update(decay, v, at);
    }
    Some(gain)
}

/// The decay rate `-ln(spectral radius) / T` (1/s) of the loop the controller runs:
/// the plant held by a zero-order hold over `T`, `u_k = K x_k`, applied at once or,
/// with `delay`, one period later (state `[x_k, u_{k-1}]`). NaN when the step cannot
/// be discretized (then it counts as failed).
pub fn sampled_decay(
    a: &Matrix4<f64>,
    b: &Vector4<f64>,
    gain: &RowVector4<f64>,
    period: f64,
    delay: bool,
) -> f64 {
    let g = Matrix4x2::from_columns(&[*b, Vector4::zeros()]);
    let Some(d) = Discretization::checked(a, &g, period) else {
        return f64::NAN;
    };
    let gamma = d.gamma.column(0).into_owned();
    let radius = if delay {
        let mut m = SMatrix::<f64, 5, 5>::zeros();
        m.fixed_view_mut::<4, 4>(0, 0).copy_from(&d.phi);
        m.fixed_view_mut::<4, 1>(0, 4).copy_from(&gamma);
        m.fixed_view_mut::<1, 4>(4, 0).copy_from(gain);
        spectral_radius(m.complex_eigenvalues().iter().map(|l| l.norm()))
    } else {
        let m = d.phi + gamma * gain;
        spectral_radius(m.complex_eigenvalues().iter().map(|l| l.norm()))
    };
    -radius.ln() / period
}

/// The largest modulus; NaN if any is NaN.
fn spectral_radius(moduli: impl Iterator<Item = f64>) -> f64 {
    moduli.fold(0.0, |acc: f64, x| {
        if x.is_nan() || acc.is_nan() {
            f64::NAN
        } else {
            acc.max(x)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sampled_decay_of_a_known_loop_is_its_continuous_rate() {
        // x' = -c x with no feedback: exp(-c T) per step, so -ln(radius)/T = c
        // exactly, with or without the delay (whose extra pole sits at 0).
        let a = Matrix4::from_diagonal_element(-3.0);
        let b = Vector4::new(0.0, 0.0, 1.0, 2.0);
        for delay in [false, true] {
            let d = sampled_decay(&a, &b, &RowVector4::zeros(), 0.05, delay);
            assert!((d - 3.0).abs() < 1e-12, "{d}");
        }
        // A scalar loop x' = u, u = -k x: radius |1 - k T| undelayed; with one
        // sample of delay z² - z + k T = 0, whose roots have modulus √(k T) when complex.
        let mut a = Matrix4::from_diagonal_element(-100.0);
        a[(0, 0)] = 0.0;
        let b = Vector4::new(1.0, 0.0, 0.0, 0.0);
        let gain = RowVector4::new(-5.0, 0.0, 0.0, 0.0);
        let t = 0.1;
        let undelayed = sampled_decay(&a, &b, &gain, t, false);
        assert!((undelayed + (0.5f64).ln() / t).abs() < 1e-9, "{undelayed}");
        let delayed = sampled_decay(&a, &b, &gain, t, true);
        assert!(
            (delayed + (0.5f64).sqrt().ln() / t).abs() < 1e-9,
            "{delayed}"
        );
    }
}
