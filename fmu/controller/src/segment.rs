// The factored form of `Y(v)⁻¹` on one schedule segment, computed once per
// segment at build time (this file is also `include!`d by build.rs).
//
// With `Y(s) = Y_j + s (Y_{j+1} − Y_j)`, `s ∈ [0, 1]`, and `Y_j = L Lᵀ`:
// `Y(s) = L (I + s M) Lᵀ` with `M = L⁻¹ (Y_{j+1} − Y_j) L⁻ᵀ = Q Λ Qᵀ`, so
// `Y(s)⁻¹ = P (I + s Λ)⁻¹ Pᵀ` with `P = L⁻ᵀ Q`. The paper's
// `K(v) = K_bar(v) Y(v)⁻¹` is then two 4×4 products and four independent
// divisions instead of a factorization at every sample: the same formula,
// evaluated in another order.

use nalgebra::Matrix4;

/// `P = L⁻ᵀ Q` (row-major) and `Λ` of one segment: `Y(s)⁻¹ = P (I + sΛ)⁻¹ Pᵀ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// `P`, row-major.
    pub p: [f64; 16],
    /// The eigenvalues `λ_i` of `M`; `1 + s λ_i > 0` on `[0, 1]` as `Y(s) ≻ 0`.
    pub lambda: [f64; 4],
}

/// The factored form for the segment from `y0` to `y1` (row-major, symmetric
/// positive definite); `None` if `y0` is not positive definite or the ends do not
/// keep `Y(s)` positive definite on the whole segment.
pub fn factor_segment(y0: &[f64; 16], y1: &[f64; 16]) -> Option<Segment> {
    let y0 = Matrix4::from_row_slice(y0);
    let l_inv = y0.cholesky()?.l().try_inverse()?;
    let m = l_inv * (Matrix4::from_row_slice(y1) - y0) * l_inv.transpose();
    // Symmetric up to rounding; the symmetric eigensolver wants it exactly.
    let eig = ((m + m.transpose()) * 0.5).symmetric_eigen();
    let p = l_inv.transpose() * eig.eigenvectors;
    let lambda = [
        eig.eigenvalues[0],
        eig.eigenvalues[1],
        eig.eigenvalues[2],
        eig.eigenvalues[3],
    ];
    // Y(s) ≻ 0 on [0, 1] ⇔ 1 + s λ_i > 0 there ⇔ 1 + λ_i > 0 (the s = 1 end).
    // Written so that a NaN eigenvalue is refused too.
    let positive_definite = lambda.iter().all(|&l| 1.0 + l > 0.0);
    if !positive_definite {
        return None;
    }
    Some(Segment {
        p: std::array::from_fn(|i| p[(i / 4, i % 4)]),
        lambda,
    })
}
