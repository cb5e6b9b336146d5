//! Clarabel's PSD-triangle convention.
//!
//! A symmetric `n×n` matrix `X` in a `PSDTriangleConeT(n)` is the vector of its
//! upper triangle read column by column, `(0,0), (0,1), (1,1), (0,2), …`, with the
//! off-diagonal entries multiplied by `√2` so that the vector inner product equals
//! `trace(X Z)`.

use nalgebra::DMatrix;

/// Length `n(n+1)/2` of the packed triangle of an `n×n` matrix.
pub const fn triangle_len(n: usize) -> usize {
    n * (n + 1) / 2
}

/// Position of entry `(i, j)` (either order) in the packed upper triangle.
pub fn index(i: usize, j: usize) -> usize {
    let (row, col) = if i <= j { (i, j) } else { (j, i) };
    col * (col + 1) / 2 + row
}

/// Factor applied to entry `(i, j)` when packing: `1` on the diagonal, `√2` off it.
pub fn weight(i: usize, j: usize) -> f64 {
    if i == j {
        1.0
    } else {
        std::f64::consts::SQRT_2
    }
}

/// Pack the upper triangle of a symmetric matrix in Clarabel's scaled order.
pub fn pack(x: &DMatrix<f64>) -> Vec<f64> {
    let n = x.nrows();
    let mut v = vec![0.0; triangle_len(n)];
    for col in 0..n {
        for row in 0..=col {
            v[index(row, col)] = weight(row, col) * x[(row, col)];
        }
    }
    v
}

/// Inverse of [`pack`]: the symmetric matrix whose packed triangle is `v`.
pub fn unpack(n: usize, v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_fn(n, n, |i, j| v[index(i, j)] / weight(i, j))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lmi::{AffineMatrix, ConeProgram};
    use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus};

    #[test]
    fn packing_preserves_the_trace_inner_product() {
        let x = DMatrix::from_row_slice(3, 3, &[2.0, -1.0, 0.5, -1.0, 3.0, 0.25, 0.5, 0.25, 1.0]);
        let z = DMatrix::from_row_slice(3, 3, &[1.0, 0.3, -0.2, 0.3, -2.0, 0.7, -0.2, 0.7, 4.0]);
        let dot: f64 = pack(&x).iter().zip(pack(&z)).map(|(a, b)| a * b).sum();
        assert!((dot - (&x * &z).trace()).abs() < 1e-12);
        assert_eq!(unpack(3, &pack(&x)), x);
        assert_eq!(index(0, 2), 3);
        assert_eq!(index(2, 1), 4);
    }

    /// `min trace(C X)` s.t. `trace X = 1`, `X ⪰ 0` has the value `λ_min(C)`:
    /// a known answer that fails if the packing order or the `√2` were wrong.
    #[test]
    fn small_sdp_through_our_assembly_returns_the_smallest_eigenvalue() {
        let n = 3;
        #[rustfmt::skip]
        let c = DMatrix::from_row_slice(n, n, &[
            2.0, 1.0, 0.0,
            1.0, 2.0, 1.0,
            0.0, 1.0, 2.0,
        ]);
        // Eigenvalues of this tridiagonal matrix are 2 - √2, 2, 2 + √2.
        let expected = 2.0 - std::f64::consts::SQRT_2;
        let x = AffineMatrix::symmetric_variable(0, n);
        let mut program = ConeProgram::new(triangle_len(n));
        for col in 0..n {
            for row in 0..=col {
                let k = index(row, col);
                // trace(C X) = Σ C_ii X_ii + 2 Σ_{i<j} C_ij X_ij.
                program.q[k] = if row == col {
                    c[(row, col)]
                } else {
                    2.0 * c[(row, col)]
                };
            }
        }
        let mut trace = x.entry(0, 0).clone();
        for i in 1..n {
            trace = trace.add(x.entry(i, i));
        }
        program.zero(&trace.add_constant(-1.0));
        program.psd(&x);
        let (p, a) = program.matrices();
        let settings = DefaultSettings {
            verbose: false,
            ..DefaultSettings::default()
        };
        let mut solver =
            DefaultSolver::new(&p, &program.q, &a, &program.b, &program.cones, settings).unwrap();
        solver.solve();
        assert_eq!(solver.solution.status, SolverStatus::Solved);
        // Clarabel's default tolerances are 1e-8 relative; 1e-6 leaves room for them.
        assert!(
            (solver.solution.obj_val - expected).abs() < 1e-6,
            "{}",
            solver.solution.obj_val
        );
        // The minimizer is the eigenvector [1, -√2, 1]/2 as an outer product.
        let xs = DMatrix::from_fn(n, n, |i, j| solver.solution.x[index(i, j)]);
        let v = nalgebra::DVector::from_vec(vec![0.5, -std::f64::consts::FRAC_1_SQRT_2, 0.5]);
        assert!((xs - &v * v.transpose()).abs().max() < 1e-4);
    }
}
