//! The scalars the kinematics are written for: `f64`, and dual numbers `a + b ε`
//! (ε² = 0), which carry a time derivative through the same code. Evaluating the
//! velocities at a configuration moving along its rates, `q + q̇ ε`, gives their
//! time derivative at fixed speeds in the ε part: the accelerations Kane's
//! equations need beside the mass matrix, without a second derivation by hand.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// `(sin x, cos x)` of an `f64`, the same bits on every platform: the libm crate's, in Rust,
/// not the platform C library's (glibc's and msvcrt's last bits differ, and the nonlinear
/// bicycle's trajectories would then differ between its binaries).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// A scalar the kinematics can be evaluated in.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The constant `x` (no derivative).
    fn constant(x: f64) -> Self;
    /// The value, without its derivative.
    fn value(self) -> f64;
    /// `(sin x, cos x)`.
    fn sin_cos(self) -> (Self, Self);
    /// `√x`.
    fn sqrt(self) -> Self;
    /// `self · x` for a constant `x`.
    fn scale(self, x: f64) -> Self;
}

impl Real for f64 {
    #[inline]
    fn constant(x: f64) -> f64 {
        x
    }
    #[inline]
    fn value(self) -> f64 {
        self
    }
    #[inline]
    fn sin_cos(self) -> (f64, f64) {
        sin_cos(self)
    }
    #[inline]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline]
    fn scale(self, x: f64) -> f64 {
        self * x
    }
}

/// A dual number `re + du ε`: a value and its derivative along one direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual {
    /// The value.
    pub re: f64,
    /// The derivative.
    pub du: f64,
}

impl Dual {
    /// The value `re` moving at rate `du`.
    pub const fn new(re: f64, du: f64) -> Dual {
        Dual { re, du }
    }
}

impl Add for Dual {
    type Output = Dual;
    #[inline]
    fn add(self, o: Dual) -> Dual {
        Dual::new(self.re + o.re, self.du + o.du)
    }
}

impl Sub for Dual {
    type Output = Dual;
    #[inline]
    fn sub(self, o: Dual) -> Dual {
        Dual::new(self.re - o.re, self.du - o.du)
    }
}

impl Mul for Dual {
    type Output = Dual;
    #[inline]
    fn mul(self, o: Dual) -> Dual {
        Dual::new(self.re * o.re, self.re * o.du + self.du * o.re)
    }
}

impl Div for Dual {
    type Output = Dual;
    #[inline]
    fn div(self, o: Dual) -> Dual {
        let q = self.re / o.re;
        Dual::new(q, (self.du - q * o.du) / o.re)
    }
}

impl Neg for Dual {
    type Output = Dual;
    #[inline]
    fn neg(self) -> Dual {
        Dual::new(-self.re, -self.du)
    }
}

impl Real for Dual {
    #[inline]
    fn constant(x: f64) -> Dual {
        Dual::new(x, 0.0)
    }
    #[inline]
    fn value(self) -> f64 {
        self.re
    }
    #[inline]
    fn sin_cos(self) -> (Dual, Dual) {
        let (s, c) = sin_cos(self.re);
        (Dual::new(s, c * self.du), Dual::new(c, -s * self.du))
    }
    #[inline]
    fn sqrt(self) -> Dual {
        let r = self.re.sqrt();
        Dual::new(r, self.du / (2.0 * r))
    }
    #[inline]
    fn scale(self, x: f64) -> Dual {
        Dual::new(self.re * x, self.du * x)
    }
}

#[cfg(test)]
// The platform's own sin and cos (std's) are the independent reference here.
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;

    #[test]
    fn dual_numbers_differentiate_a_composition_exactly() {
        // f(x) = sin(x)·√x / (1 + x²), f'(x) by hand.
        let x = 0.7_f64;
        let f = |x: Dual| {
            let (s, _) = x.sin_cos();
            s * x.sqrt() / (Dual::constant(1.0) + x * x)
        };
        let d = f(Dual::new(x, 1.0));
        let num = x.sin() * x.sqrt();
        let den = 1.0 + x * x;
        let dnum = x.cos() * x.sqrt() + x.sin() / (2.0 * x.sqrt());
        let expected = (dnum * den - num * 2.0 * x) / (den * den);
        // A few roundings of the same formula, with the two libraries' sin and cos each
        // within an ulp of the true value.
        assert!((d.re - num / den).abs() <= 4.0 * f64::EPSILON * (num / den).abs());
        assert!((d.du - expected).abs() <= 8.0 * f64::EPSILON * expected.abs());
    }

    #[test]
    fn sin_cos_is_as_accurate_as_the_platforms() {
        // Over every angle the bicycle meets and beyond (yaw grows without bound), the libm
        // crate's sin and cos are within ε·|value| (one or two ulps, by where the value lies
        // in its binade) of the C library's: both are faithfully rounded.
        let mut worst = 0.0_f64;
        for k in -20_000..=20_000 {
            let x = f64::from(k) * 1e-3 + 1e-7;
            let (s, c) = sin_cos(x);
            for (ours, theirs) in [(s, x.sin()), (c, x.cos())] {
                let ulp = f64::EPSILON * theirs.abs().max(f64::MIN_POSITIVE);
                worst = worst.max((ours - theirs).abs() / ulp);
            }
        }
        assert!(
            worst <= 1.0,
            "libm's sin/cos differ from the platform's by {worst} ulp"
        );
    }
}
