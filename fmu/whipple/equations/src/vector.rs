//! Three-vectors and 3×3 matrices over any [`Real`]: the little linear algebra the
//! kinematics need, written once for `f64` and dual numbers.

use crate::real::{Dual, Real};
use std::ops::{Add, Mul, Neg, Sub};

/// A vector of the inertial or a body frame (`x` forward, `y` right, `z` down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V3<T> {
    /// Forward component.
    pub x: T,
    /// Rightward component.
    pub y: T,
    /// Downward component.
    pub z: T,
}

impl<T: Real> V3<T> {
    /// The vector `(x, y, z)`.
    #[inline]
    pub const fn new(x: T, y: T, z: T) -> V3<T> {
        V3 { x, y, z }
    }

    /// A constant vector.
    #[inline]
    pub fn constant(v: V3<f64>) -> V3<T> {
        V3::new(T::constant(v.x), T::constant(v.y), T::constant(v.z))
    }

    /// The zero vector.
    #[inline]
    pub fn zero() -> V3<T> {
        V3::constant(V3::new(0.0, 0.0, 0.0))
    }

    /// `self · o`.
    #[inline]
    pub fn dot(self, o: V3<T>) -> T {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// `self × o`.
    #[inline]
    pub fn cross(self, o: V3<T>) -> V3<T> {
        V3::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }

    /// `s · self` for a scalar `s`.
    #[inline]
    pub fn times(self, s: T) -> V3<T> {
        V3::new(self.x * s, self.y * s, self.z * s)
    }

    /// The values, without derivatives.
    #[inline]
    pub fn value(self) -> V3<f64> {
        V3::new(self.x.value(), self.y.value(), self.z.value())
    }
}

impl V3<Dual> {
    /// The vector `v` changing at the rate `dv`.
    #[inline]
    pub fn moving(v: V3<f64>, dv: V3<f64>) -> V3<Dual> {
        V3::new(
            Dual::new(v.x, dv.x),
            Dual::new(v.y, dv.y),
            Dual::new(v.z, dv.z),
        )
    }

    /// The rate of change, without the values.
    #[inline]
    pub fn derivative(self) -> V3<f64> {
        V3::new(self.x.du, self.y.du, self.z.du)
    }
}

impl<T: Real> Add for V3<T> {
    type Output = V3<T>;
    #[inline]
    fn add(self, o: V3<T>) -> V3<T> {
        V3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl<T: Real> Sub for V3<T> {
    type Output = V3<T>;
    #[inline]
    fn sub(self, o: V3<T>) -> V3<T> {
        V3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl<T: Real> Neg for V3<T> {
    type Output = V3<T>;
    #[inline]
    fn neg(self) -> V3<T> {
        V3::new(-self.x, -self.y, -self.z)
    }
}

/// A 3×3 matrix by rows: a rotation from a body frame to the inertial one, or an
/// inertia tensor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct M3<T> {
    /// The rows.
    pub rows: [V3<T>; 3],
}

impl<T: Real> M3<T> {
    /// The matrix of these rows.
    #[inline]
    pub const fn from_rows(rows: [V3<T>; 3]) -> M3<T> {
        M3 { rows }
    }

    /// A constant matrix.
    #[inline]
    pub fn constant(m: M3<f64>) -> M3<T> {
        M3::from_rows(m.rows.map(V3::constant))
    }

    /// The column `j`.
    #[inline]
    pub fn column(&self, j: usize) -> V3<T> {
        let c = |r: &V3<T>| [r.x, r.y, r.z][j];
        V3::new(c(&self.rows[0]), c(&self.rows[1]), c(&self.rows[2]))
    }

    /// The transpose.
    #[inline]
    pub fn transpose(&self) -> M3<T> {
        M3::from_rows([self.column(0), self.column(1), self.column(2)])
    }

    /// `self · v`.
    #[inline]
    pub fn apply(&self, v: V3<T>) -> V3<T> {
        V3::new(
            self.rows[0].dot(v),
            self.rows[1].dot(v),
            self.rows[2].dot(v),
        )
    }
}

impl<T: Real> Mul for M3<T> {
    type Output = M3<T>;
    #[inline]
    fn mul(self, o: M3<T>) -> M3<T> {
        let t = o.transpose();
        M3::from_rows(self.rows.map(|r| t.apply(r)))
    }
}

/// The solution `x` of `a x = b` by Cramer's rule, or `None` when `a` is singular
/// (to the last bits). For the small, well-scaled systems of the contact
/// constraints, where it is exact to a few roundings and works for dual numbers.
pub fn solve3<T: Real>(a: &M3<T>, b: V3<T>) -> Option<V3<T>> {
    let [c0, c1, c2] = [a.column(0), a.column(1), a.column(2)];
    let det = c0.dot(c1.cross(c2));
    let scale = c0.value().dot(c0.value()).sqrt()
        * c1.value().dot(c1.value()).sqrt()
        * c2.value().dot(c2.value()).sqrt();
    if det.value().is_nan() || det.value().abs() <= 1e-12 * scale {
        return None;
    }
    Some(V3::new(
        b.dot(c1.cross(c2)) / det,
        c0.dot(b.cross(c2)) / det,
        c0.dot(c1.cross(b)) / det,
    ))
}

/// The inverse of `a` (adjugate over determinant), or `None` when it is singular
/// (to the last bits).
pub fn inverse3(a: &M3<f64>) -> Option<M3<f64>> {
    let [c0, c1, c2] = [a.column(0), a.column(1), a.column(2)];
    let rows = [c1.cross(c2), c2.cross(c0), c0.cross(c1)];
    let det = c0.dot(rows[0]);
    let scale = c0.dot(c0).sqrt() * c1.dot(c1).sqrt() * c2.dot(c2).sqrt();
    if det.is_nan() || det.abs() <= 1e-12 * scale {
        return None;
    }
    Some(M3::from_rows(rows.map(|r| r.times(1.0 / det))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cramer_solves_a_system_and_refuses_a_singular_one() {
        let a = M3::from_rows([
            V3::new(2.0, 1.0, 0.0),
            V3::new(1.0, 3.0, 1.0),
            V3::new(0.0, 1.0, 4.0),
        ]);
        let x = V3::new(0.5, -1.0, 2.0);
        let solved = solve3(&a, a.apply(x)).expect("regular");
        for (s, e) in [(solved.x, x.x), (solved.y, x.y), (solved.z, x.z)] {
            assert!((s - e).abs() < 1e-15, "{s} vs {e}");
        }
        let inverse = inverse3(&a).expect("regular");
        let back = inverse.apply(a.apply(x));
        assert!((back - x).value().dot(back - x).sqrt() < 1e-15);
        let singular = M3::from_rows([a.rows[0], a.rows[0], a.rows[2]]);
        assert_eq!(inverse3(&singular), None);
        assert_eq!(solve3(&singular, x), None);
    }
}
