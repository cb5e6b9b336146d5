//! An interior-point method for the LMI chain whose normal equations are banded.
//!
//! The program is Clarabel's form restricted to PSD cones: `min q'x` s.t.
//! `S_c = B_c − Σ_i x_i F_{c,i} ⪰ 0` for every cone `c`. Each cone of (9)–(11)
//! touches the unknowns of one grid point, or of two neighbouring points for (9),
//! so with the unknowns numbered point by point the normal-equation matrix
//! `M_ik = Σ_c ⟨F̃_{c,i}, F̃_{c,k}⟩` is banded (half-bandwidth 28 for 15 unknowns
//! per point) and one iteration costs time linear in the grid, with small dense
//! kernels per cone instead of a general sparse LDLᵀ of the whole KKT system.
//!
//! The method is the textbook primal–dual one: Nesterov–Todd scaling, Mehrotra's
//! predictor–corrector, infeasible start (SDPT3's starting point), separate primal
//! and dual step lengths, and Clarabel's stopping test and default tolerances.
//! Near the optimum of fine grids `M` is too ill-conditioned for an f64 Cholesky
//! (its condition grows like `(rho/h)²/μ²`): the last iterations then assemble and
//! factor it in double-double arithmetic. It has no infeasibility certificates;
//! when it does not reach the tolerances [`crate::solve`] hands the same program to
//! Clarabel, which certifies infeasibility or solves it.

use crate::lmi::ConeProgram;
use crate::psd;
use clarabel::solver::SupportedConeT;
use nalgebra::DMatrix;
use std::time::Instant;

/// Tolerances and limits; the tolerances equal Clarabel's defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainSettings {
    /// Iteration limit.
    pub max_iter: u32,
    /// Bound on the relative primal and dual residuals (Clarabel's `tol_feas`).
    pub tol_feas: f64,
    /// Bound on the absolute duality gap (Clarabel's `tol_gap_abs`).
    pub tol_gap_abs: f64,
    /// Bound on the relative duality gap (Clarabel's `tol_gap_rel`).
    pub tol_gap_rel: f64,
    /// Fraction of the distance to the cone boundary a step may take.
    pub step_fraction: f64,
    /// Factor on SDPT3's starting slack: `S₀ = start_factor · η I` in every cone, with
    /// `η = max(10, √n, ‖B‖, maxₖ ‖F_k‖)`.
    pub start_factor: f64,
    /// Print one line per iteration on standard output.
    pub verbose: bool,
}

impl Default for ChainSettings {
    fn default() -> Self {
        ChainSettings {
            max_iter: 100,
            tol_feas: 1e-8,
            tol_gap_abs: 1e-8,
            tol_gap_rel: 1e-8,
            step_fraction: 0.99,
            // Measured on the default LMIs at N = 100: factor 1 → 35 iterations,
            // 10 → 30, 100 → 26 (and 27 at N = 1000); larger gains nothing.
            start_factor: 100.0,
            verbose: false,
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum ChainStatus {
    /// Residuals and gap within the tolerances.
    Solved,
    /// Stopped without meeting them; the text says where and why.
    NotConverged(String),
}

/// The result of a run: the last iterate and its quality, in Clarabel's measures.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainResult {
    /// How it ended.
    pub status: ChainStatus,
    /// Iterations taken.
    pub iterations: u32,
    /// Primal unknowns `x`.
    pub x: Vec<f64>,
    /// `‖Fx + S − B‖₂ / max(1, ‖B‖∞ + ‖x‖₂ + ‖S‖₂)`.
    pub res_primal: f64,
    /// `‖F'Z + q‖₂ / max(1, ‖q‖∞ + ‖x‖₂ + ‖Z‖₂)`.
    pub res_dual: f64,
    /// `|q'x + ⟨B, Z⟩| / max(1, min(|q'x|, |⟨B, Z⟩|))`.
    pub gap_rel: f64,
    /// Primal objective `q'x`.
    pub objective: f64,
    /// Wall time from reading the program to the last iterate (s).
    pub solve_time: f64,
    /// Half-bandwidth of the normal equations.
    pub bandwidth: usize,
    /// Iterations whose normal equations needed double-double arithmetic.
    pub extended_iterations: u32,
}

/// A double-double number `hi + lo` (about 32 significant digits).
#[derive(Debug, Clone, Copy)]
struct Dd {
    hi: f64,
    lo: f64,
}

impl Dd {
    fn new(v: f64) -> Dd {
        Dd { hi: v, lo: 0.0 }
    }

    fn two_sum(a: f64, b: f64) -> Dd {
        let s = a + b;
        let bb = s - a;
        Dd {
            hi: s,
            lo: (a - (s - bb)) + (b - bb),
        }
    }

    /// Dekker's split of `a` into two 26-bit halves whose products are exact.
    fn split(a: f64) -> (f64, f64) {
        let t = 134_217_729.0 * a; // 2^27 + 1
        let hi = t - (t - a);
        (hi, a - hi)
    }

    /// `a·b` exactly (Dekker's product: baseline x86-64 has no fused multiply-add).
    fn two_prod(a: f64, b: f64) -> Dd {
        let p = a * b;
        let (ah, al) = Dd::split(a);
        let (bh, bl) = Dd::split(b);
        Dd {
            hi: p,
            lo: ((ah * bh - p) + ah * bl + al * bh) + al * bl,
        }
    }

    fn add(self, o: Dd) -> Dd {
        let s = Dd::two_sum(self.hi, o.hi);
        let lo = s.lo + self.lo + o.lo;
        let hi = s.hi + lo;
        Dd {
            hi,
            lo: lo - (hi - s.hi),
        }
    }

    fn sub(self, o: Dd) -> Dd {
        self.add(Dd {
            hi: -o.hi,
            lo: -o.lo,
        })
    }

    fn mul(self, o: Dd) -> Dd {
        let t = Dd::two_prod(self.hi, o.hi);
        let e = t.lo + (self.hi * o.lo + self.lo * o.hi);
        let hi = t.hi + e;
        Dd {
            hi,
            lo: e - (hi - t.hi),
        }
    }

    fn div(self, o: Dd) -> Dd {
        let q1 = self.hi / o.hi;
        let r = self.sub(o.mul(Dd::new(q1)));
        let q2 = r.hi / o.hi;
        let hi = q1 + q2;
        Dd {
            hi,
            lo: q2 - (hi - q1),
        }
    }

    fn sqrt(self) -> Dd {
        let x = self.hi.sqrt();
        let r = self.sub(Dd::two_prod(x, x));
        let c = r.hi / (2.0 * x);
        let hi = x + c;
        Dd {
            hi,
            lo: c - (hi - x),
        }
    }
}

/// Dot product with four accumulators, which the compiler keeps in vector registers.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

fn norm2(v: &[f64]) -> f64 {
    dot(v, v).sqrt()
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |acc: f64, x| acc.max(x.abs()))
}

/// `out = a · b` (or `a · bᵀ` with `transpose_b`) for `n×n` column-major matrices.
fn mul(n: usize, a: &[f64], b: &[f64], transpose_b: bool, out: &mut [f64]) {
    out.fill(0.0);
    for (j, out_col) in out.chunks_exact_mut(n).enumerate() {
        for (k, a_col) in a.chunks_exact(n).enumerate() {
            let coeff = if transpose_b {
                b[k * n + j]
            } else {
                b[j * n + k]
            };
            if coeff != 0.0 {
                axpy(coeff, a_col, out_col);
            }
        }
    }
}

/// `out = p · x · pᵀ`, with `work` of `n²` numbers.
fn congruence(n: usize, p: &[f64], x: &[f64], work: &mut [f64], out: &mut [f64]) {
    mul(n, p, x, false, work);
    mul(n, work, p, true, out);
}

fn identity(n: usize, c: f64) -> Vec<f64> {
    let mut m = vec![0.0; n * n];
    for i in 0..n {
        m[i * n + i] = c;
    }
    m
}

/// Average `m` with its transpose, against rounding drift in the updates.
fn symmetrize(n: usize, m: &mut [f64]) {
    for i in 0..n {
        for j in 0..i {
            let v = 0.5 * (m[j * n + i] + m[i * n + j]);
            m[j * n + i] = v;
            m[i * n + j] = v;
        }
    }
}

/// The entries `(i, j)` of a lower band of half-width `w` in Cholesky order, with the
/// first column `k0` that rows `i` and `j` share.
fn cholesky_order(n: usize, w: usize) -> impl Iterator<Item = (usize, usize, usize)> {
    (0..n).flat_map(move |i| {
        let j0 = i.saturating_sub(w);
        (j0..=i).map(move |j| (i, j, j0.max(j.saturating_sub(w))))
    })
}

/// The normal equations `M Δx = rhs`, lower band: row `i` holds `M[i][i−w ..= i]`.
struct Banded {
    n: usize,
    w: usize,
    band: Vec<f64>,
    // Low parts of a double-double factor, when the f64 one broke down.
    lo: Option<Vec<f64>>,
}

impl Banded {
    fn new(n: usize, w: usize) -> Banded {
        Banded {
            n,
            w,
            band: vec![0.0; n * (w + 1)],
            lo: None,
        }
    }

    fn index(&self, i: usize, j: usize) -> usize {
        i * (self.w + 1) + (j + self.w - i)
    }

    fn add(&mut self, i: usize, j: usize, v: f64) {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        let idx = self.index(i, j);
        self.band[idx] += v;
    }

    /// In-place Cholesky `M = L Lᵀ`; `false` if a pivot is not positive and finite.
    fn factor(&mut self) -> bool {
        self.lo = None;
        let (n, w) = (self.n, self.w);
        let stride = w + 1;
        for (i, j, k0) in cholesky_order(n, w) {
            let row_i = &self.band[i * stride + (k0 + w - i)..i * stride + (j + w - i)];
            let row_j = &self.band[j * stride + (k0 + w - j)..j * stride + w];
            let acc = self.band[i * stride + (j + w - i)] - dot(row_i, row_j);
            if j == i {
                if !(acc > 0.0 && acc.is_finite()) {
                    return false;
                }
                self.band[i * stride + w] = acc.sqrt();
            } else {
                self.band[i * stride + (j + w - i)] = acc / self.band[j * stride + w];
            }
        }
        true
    }

    /// [`Banded::factor`] of `hi + lo` in double-double arithmetic.
    fn factor_extended(&mut self, mut hi: Vec<f64>, mut lo: Vec<f64>) -> bool {
        let (n, w) = (self.n, self.w);
        let stride = w + 1;
        for (i, j, k0) in cholesky_order(n, w) {
            let idx = i * stride + (j + w - i);
            let mut acc = Dd {
                hi: hi[idx],
                lo: lo[idx],
            };
            for k in k0..j {
                let (a, b) = (i * stride + (k + w - i), j * stride + (k + w - j));
                acc = acc.sub(
                    Dd {
                        hi: hi[a],
                        lo: lo[a],
                    }
                    .mul(Dd {
                        hi: hi[b],
                        lo: lo[b],
                    }),
                );
            }
            let out = if j == i {
                if !(acc.hi > 0.0 && acc.hi.is_finite()) {
                    return false;
                }
                acc.sqrt()
            } else {
                let d = j * stride + w;
                acc.div(Dd {
                    hi: hi[d],
                    lo: lo[d],
                })
            };
            hi[idx] = out.hi;
            lo[idx] = out.lo;
        }
        self.band = hi;
        self.lo = Some(lo);
        true
    }

    /// Solve `L Lᵀ y = rhs` in place after a factorization.
    fn solve(&self, y: &mut [f64]) {
        if let Some(lo) = &self.lo {
            self.solve_extended(lo, y);
            return;
        }
        let (n, w) = (self.n, self.w);
        let stride = w + 1;
        for i in 0..n {
            let k0 = i.saturating_sub(w);
            let acc = y[i]
                - dot(
                    &self.band[i * stride + (k0 + w - i)..i * stride + w],
                    &y[k0..i],
                );
            y[i] = acc / self.band[i * stride + w];
        }
        for i in (0..n).rev() {
            let end = n.min(i + w + 1);
            let mut acc = y[i];
            for (k, yk) in y.iter().enumerate().take(end).skip(i + 1) {
                acc -= self.band[k * stride + (i + w - k)] * yk;
            }
            y[i] = acc / self.band[i * stride + w];
        }
    }

    fn solve_extended(&self, lo: &[f64], y: &mut [f64]) {
        let (n, w) = (self.n, self.w);
        let stride = w + 1;
        let l = |idx: usize| Dd {
            hi: self.band[idx],
            lo: lo[idx],
        };
        let mut v: Vec<Dd> = y.iter().map(|&x| Dd::new(x)).collect();
        for i in 0..n {
            let k0 = i.saturating_sub(w);
            let mut acc = v[i];
            for (k, vk) in v.iter().enumerate().take(i).skip(k0) {
                acc = acc.sub(l(i * stride + (k + w - i)).mul(*vk));
            }
            v[i] = acc.div(l(i * stride + w));
        }
        for i in (0..n).rev() {
            let end = n.min(i + w + 1);
            let mut acc = v[i];
            for (k, vk) in v.iter().enumerate().take(end).skip(i + 1) {
                acc = acc.sub(l(k * stride + (i + w - k)).mul(*vk));
            }
            v[i] = acc.div(l(i * stride + w));
        }
        for (yi, vi) in y.iter_mut().zip(v) {
            *yi = vi.hi + vi.lo;
        }
    }
}

/// Pack a symmetric matrix as its diagonal followed by its strict upper triangle
/// (column by column), so that `trace(A B) = a_d·b_d + 2 a_o·b_o` ([`packed_dot`])
/// with the factor 2 exact, which the double-double sums need.
fn pack(n: usize, full: &[f64], out: &mut [f64]) {
    let (diag, off) = out.split_at_mut(n);
    let mut o = 0;
    for j in 0..n {
        diag[j] = full[j * n + j];
        off[o..o + j].copy_from_slice(&full[j * n..j * n + j]);
        o += j;
    }
}

/// Inverse of [`pack`].
fn unpack(n: usize, packed: &[f64], full: &mut [f64]) {
    let (diag, off) = packed.split_at(n);
    let mut o = 0;
    for j in 0..n {
        full[j * n + j] = diag[j];
        for i in 0..j {
            full[j * n + i] = off[o + i];
            full[i * n + j] = off[o + i];
        }
        o += j;
    }
}

/// `trace(A B)` of two packed symmetric matrices.
fn packed_dot(n: usize, a: &[f64], b: &[f64]) -> f64 {
    dot(&a[..n], &b[..n]) + 2.0 * dot(&a[n..], &b[n..])
}

/// [`packed_dot`] in double-double arithmetic.
fn packed_dot_extended(n: usize, a: &[f64], b: &[f64]) -> Dd {
    let sum = |x: &[f64], y: &[f64]| {
        x.iter()
            .zip(y)
            .fold(Dd::new(0.0), |acc, (p, q)| acc.add(Dd::two_prod(*p, *q)))
    };
    let off = sum(&a[n..], &b[n..]);
    sum(&a[..n], &b[..n]).add(off.add(off))
}

/// One PSD cone `S = B − Σ_k x_{vars[k]} F_k` with its iterate and scaling.
///
/// Matrices are `n×n`, column-major, both triangles, in flat vectors; the cones
/// are at most 8 rows wide, where general dense kernels spend more time packing
/// and allocating than multiplying. What every iteration streams through — the
/// F_k and F̃_k of every cone — is stored compactly (F_k as its few nonzeros, F̃_k
/// packed): on fine grids the iteration is bound by memory traffic, not flops.
struct Block {
    n: usize,
    vars: Vec<usize>,
    // Upper-triangle nonzeros (a ≤ b, value) of each F_k.
    f: Vec<Vec<(usize, usize, f64)>>,
    b: Vec<f64>,
    s: Vec<f64>,
    z: Vec<f64>,
    // Nesterov–Todd scaling: R⁻¹ S R⁻ᵀ = Rᵀ Z R = diag(lambda).
    r_inv: Vec<f64>,
    r_inv_t: Vec<f64>,
    lambda: Vec<f64>,
    // F̃_k = R⁻¹ F_k R⁻ᵀ packed, the primal residual r_p = Σ x F + S − B and R⁻¹ r_p R⁻ᵀ.
    f_scaled: Vec<f64>,
    rp: Vec<f64>,
    rp_scaled: Vec<f64>,
    // The iteration's work, allocated once: the complementarity right-hand side U,
    // R⁻¹ r_p R⁻ᵀ + U (packed), the predictor's and the corrector's Δs̃, Δz̃, and
    // the corrector's unscaled ΔS, ΔZ.
    u: Vec<f64>,
    shifted: Vec<f64>,
    ds_aff: Vec<f64>,
    dz_aff: Vec<f64>,
    ds: Vec<f64>,
    dz: Vec<f64>,
    ds_raw: Vec<f64>,
    dz_raw: Vec<f64>,
    work: Vec<f64>,
    work2: Vec<f64>,
    dense: Vec<f64>,
}

/// `m += alpha · F` for the upper-triangle nonzeros of a symmetric `F`.
fn add_sparse(n: usize, alpha: f64, entries: &[(usize, usize, f64)], m: &mut [f64]) {
    for &(a, b, v) in entries {
        m[b * n + a] += alpha * v;
        if a != b {
            m[a * n + b] += alpha * v;
        }
    }
}

/// `trace(F M)` for the upper-triangle nonzeros of a symmetric `F` and a symmetric `M`.
fn dot_sparse(n: usize, entries: &[(usize, usize, f64)], m: &[f64]) -> f64 {
    entries
        .iter()
        .map(|&(a, b, v)| {
            if a == b {
                v * m[b * n + a]
            } else {
                2.0 * v * m[b * n + a]
            }
        })
        .sum()
}

impl Block {
    /// The cone with SDPT3's starting point: `S₀ = start_factor · η I`, `Z₀ = ξ I`,
    /// `η = max(10, √n, ‖B‖, maxₖ ‖F_k‖)`, `ξ = max(10, √n, n · maxₖ (1 + |q_k|)/(1 + ‖F_k‖))`.
    fn new(
        n: usize,
        b: Vec<f64>,
        columns: Vec<(usize, Vec<f64>)>,
        q: &[f64],
        start_factor: f64,
    ) -> Block {
        let vars: Vec<usize> = columns.iter().map(|(v, _)| *v).collect();
        let f: Vec<Vec<(usize, usize, f64)>> = columns
            .iter()
            .map(|(_, packed)| {
                let full = psd::unpack(n, packed);
                (0..n)
                    .flat_map(|col| (0..=col).map(move |row| (row, col)))
                    .filter_map(|(row, col)| {
                        let v = full[(row, col)];
                        (v != 0.0).then_some((row, col, v))
                    })
                    .collect()
            })
            .collect();
        let k = vars.len();
        let root_n = (n as f64).sqrt();
        let f_norms: Vec<f64> = f
            .iter()
            .map(|e| {
                e.iter()
                    .map(|&(a, b, v)| if a == b { v * v } else { 2.0 * v * v })
                    .sum::<f64>()
                    .sqrt()
            })
            .collect();
        let eta = f_norms
            .iter()
            .copied()
            .fold(norm2(&b).max(10.0).max(root_n), f64::max);
        let xi = vars
            .iter()
            .zip(&f_norms)
            .map(|(&v, f_norm)| n as f64 * (1.0 + q[v].abs()) / (1.0 + f_norm))
            .fold(10.0f64.max(root_n), f64::max);
        let square = || vec![0.0; n * n];
        Block {
            n,
            vars,
            f,
            b,
            s: identity(n, start_factor * eta),
            z: identity(n, xi),
            r_inv: identity(n, 1.0),
            r_inv_t: identity(n, 1.0),
            lambda: vec![1.0; n],
            f_scaled: vec![0.0; k * psd::triangle_len(n)],
            rp: square(),
            rp_scaled: square(),
            u: square(),
            shifted: vec![0.0; psd::triangle_len(n)],
            ds_aff: square(),
            dz_aff: square(),
            ds: square(),
            dz: square(),
            ds_raw: square(),
            dz_raw: square(),
            work: square(),
            work2: square(),
            dense: square(),
        }
    }

    fn f_scaled_k(&self, k: usize) -> &[f64] {
        let t = psd::triangle_len(self.n);
        &self.f_scaled[k * t..(k + 1) * t]
    }

    /// `r_p = Σ x_k F_k + S − B`, and this cone's part of `F'Z` into `fz`.
    fn update_residual(&mut self, x: &[f64], fz: &mut [f64]) {
        for ((r, s), b) in self.rp.iter_mut().zip(&self.s).zip(&self.b) {
            *r = s - b;
        }
        for (entries, &var) in self.f.iter().zip(&self.vars) {
            add_sparse(self.n, x[var], entries, &mut self.rp);
            fz[var] += dot_sparse(self.n, entries, &self.z);
        }
    }

    /// Nesterov–Todd scaling of the current `(S, Z)`; `false` if either is not positive definite.
    fn scale(&mut self) -> bool {
        let n = self.n;
        let Some(l1) = DMatrix::from_column_slice(n, n, &self.s)
            .cholesky()
            .map(|c| c.unpack())
        else {
            return false;
        };
        let zl1 = DMatrix::from_column_slice(n, n, &self.z) * &l1;
        // L₁ᵀ Z L₁ = V Λ² Vᵀ. Near the central path every λ_i² ≈ μ, so this small
        // eigenproblem is well conditioned even when S and Z are not.
        let eig = l1.tr_mul(&zl1).symmetric_eigen();
        if eig.eigenvalues.iter().any(|l| !(*l > 0.0 && l.is_finite())) {
            return false;
        }
        // R⁻¹ = Λ^{-3/2} Vᵀ L₁ᵀ Z gives R⁻¹ S R⁻ᵀ = Rᵀ Z R = Λ.
        let mut r_inv = eig.eigenvectors.tr_mul(&zl1.transpose());
        for i in 0..n {
            let l = eig.eigenvalues[i].sqrt();
            self.lambda[i] = l;
            r_inv.row_mut(i).scale_mut(1.0 / (l * l.sqrt()));
        }
        self.r_inv.copy_from_slice(r_inv.as_slice());
        self.r_inv_t.copy_from_slice(r_inv.transpose().as_slice());
        true
    }

    /// `F̃_k = R⁻¹ F_k R⁻ᵀ` (packed) and `R⁻¹ r_p R⁻ᵀ`.
    fn scale_data(&mut self) {
        let n = self.n;
        let t = psd::triangle_len(n);
        let p = &self.r_inv;
        for (k, entries) in self.f.iter().enumerate() {
            let dense = &mut self.dense;
            if entries.len() < 2 * n {
                // Σ v (p_a p_bᵀ + p_b p_aᵀ) over the entries, p_a = column a of R⁻¹:
                // n² per entry against 2n³ for the dense congruence.
                dense.fill(0.0);
                for &(a, b, v) in entries {
                    let (pa, pb) = (&p[a * n..(a + 1) * n], &p[b * n..(b + 1) * n]);
                    for (col, dst) in dense.chunks_exact_mut(n).enumerate() {
                        axpy(v * pa[col], if a == b { pa } else { pb }, dst);
                        if a != b {
                            axpy(v * pb[col], pa, dst);
                        }
                    }
                }
            } else {
                self.work.fill(0.0);
                add_sparse(n, 1.0, entries, &mut self.work);
                congruence(n, p, &self.work, &mut self.work2, dense);
            }
            pack(n, dense, &mut self.f_scaled[k * t..(k + 1) * t]);
        }
        congruence(n, p, &self.rp, &mut self.work, &mut self.rp_scaled);
    }

    /// Add this cone's `⟨F̃_i, F̃_k⟩` to `M`.
    fn add_to_normal(&self, normal: &mut Banded) {
        for (a, &va) in self.vars.iter().enumerate() {
            let fa = self.f_scaled_k(a);
            for (c, &vc) in self.vars.iter().enumerate().take(a + 1) {
                normal.add(va, vc, packed_dot(self.n, fa, self.f_scaled_k(c)));
            }
        }
    }

    /// Subtract this cone's `F̃ᵀ(R⁻¹ r_p R⁻ᵀ + U)` from the normal-equation right-hand side.
    fn add_to_rhs(&mut self, rhs: &mut [f64]) {
        for ((d, r), u) in self.dense.iter_mut().zip(&self.rp_scaled).zip(&self.u) {
            *d = r + u;
        }
        pack(self.n, &self.dense, &mut self.shifted);
        for (k, &var) in self.vars.iter().enumerate() {
            rhs[var] -= packed_dot(self.n, self.f_scaled_k(k), &self.shifted);
        }
    }

    /// This cone's part of the direction once `Δx` is known: `Δz̃ = F̃Δx + R⁻¹ r_p R⁻ᵀ + U`
    /// and `Δs̃ = U − Δz̃` for the predictor; for the corrector also the unscaled
    /// `ΔS = −r_p − Σ Δx_k F_k` (so the primal residual falls by exactly (1 − α)
    /// whatever the rounding in R), `Δs̃ = R⁻¹ ΔS R⁻ᵀ` and `ΔZ = R⁻ᵀ Δz̃ R⁻¹`.
    fn finish_direction(&mut self, dx: &[f64], corrector: bool) {
        let n = self.n;
        let t = psd::triangle_len(n);
        for (k, &var) in self.vars.iter().enumerate() {
            axpy(
                dx[var],
                &self.f_scaled[k * t..(k + 1) * t],
                &mut self.shifted,
            );
        }
        let dz = if corrector {
            &mut self.dz
        } else {
            &mut self.dz_aff
        };
        unpack(n, &self.shifted, dz);
        if !corrector {
            for ((ds, u), dz) in self.ds_aff.iter_mut().zip(&self.u).zip(&self.dz_aff) {
                *ds = u - dz;
            }
            return;
        }
        for (d, r) in self.ds_raw.iter_mut().zip(&self.rp) {
            *d = -r;
        }
        for (entries, &var) in self.f.iter().zip(&self.vars) {
            add_sparse(n, -dx[var], entries, &mut self.ds_raw);
        }
        congruence(n, &self.r_inv, &self.ds_raw, &mut self.work, &mut self.ds);
        congruence(n, &self.r_inv_t, &self.dz, &mut self.work, &mut self.dz_raw);
    }

    /// Overwrite `rhs` with `U` solving `Λ ∘ U = rhs`, `X ∘ Y = (XY + YX)/2`.
    fn solve_lyapunov(&self, rhs: &mut [f64]) {
        let n = self.n;
        for (j, col) in rhs.chunks_exact_mut(n).enumerate() {
            for (i, v) in col.iter_mut().enumerate() {
                *v *= 2.0 / (self.lambda[i] + self.lambda[j]);
            }
        }
    }
}

/// Read the program's cones into blocks; an error names a cone that is not PSD.
fn blocks_of(program: &ConeProgram, start_factor: f64) -> Result<Vec<Block>, String> {
    let (_, a) = program.matrices();
    let mut row_of_cone = Vec::new();
    let mut rows = 0;
    for cone in &program.cones {
        match cone {
            SupportedConeT::PSDTriangleConeT(n) => {
                row_of_cone.push((rows, *n));
                rows += psd::triangle_len(*n);
            }
            other => return Err(format!("cone {other:?} is not a PSD cone")),
        }
    }
    let mut cone_of_row = vec![0usize; rows];
    for (c, &(r0, n)) in row_of_cone.iter().enumerate() {
        cone_of_row[r0..r0 + psd::triangle_len(n)].fill(c);
    }
    let mut columns: Vec<Vec<(usize, Vec<f64>)>> = vec![Vec::new(); row_of_cone.len()];
    for col in 0..a.n {
        for idx in a.colptr[col]..a.colptr[col + 1] {
            let r = a.rowval[idx];
            let c = cone_of_row[r];
            let (r0, n) = row_of_cone[c];
            let list = &mut columns[c];
            if list.last().map(|(v, _)| *v) != Some(col) {
                list.push((col, vec![0.0; psd::triangle_len(n)]));
            }
            if let Some((_, packed)) = list.last_mut() {
                packed[r - r0] = a.nzval[idx];
            }
        }
    }
    Ok(row_of_cone
        .iter()
        .zip(columns)
        .map(|(&(r0, n), cols)| {
            let b = psd::unpack(n, &program.b[r0..r0 + psd::triangle_len(n)]);
            Block::new(n, b.as_slice().to_vec(), cols, &program.q, start_factor)
        })
        .collect())
}

/// `‖B‖∞` of the packed (√2-scaled) triangle, as Clarabel measures `b`.
fn packed_inf_norm(n: usize, m: &[f64]) -> f64 {
    let mut out: f64 = 0.0;
    for j in 0..n {
        for i in 0..=j {
            out = out.max(m[j * n + i].abs() * psd::weight(i, j));
        }
    }
    out
}

/// Solve `program` (PSD cones only) by the banded interior-point method.
pub fn solve(program: &ConeProgram, settings: &ChainSettings) -> Result<ChainResult, String> {
    let start = Instant::now();
    let mut blocks = blocks_of(program, settings.start_factor)?;
    let n = program.n_vars;
    let q = &program.q;
    let w = blocks
        .iter()
        .filter_map(|b| Some(b.vars.last()? - b.vars.first()?))
        .max()
        .unwrap_or(0);
    let nu: f64 = blocks.iter().map(|b| b.n as f64).sum();
    let mut normal = Banded::new(n, w);
    let mut x = vec![0.0; n];
    let b_norm = blocks
        .iter()
        .map(|b| packed_inf_norm(b.n, &b.b))
        .fold(0.0, f64::max);
    let q_norm = inf_norm(q);
    let mut result = ChainResult {
        status: ChainStatus::NotConverged("no iteration ran".into()),
        iterations: 0,
        x: Vec::new(),
        res_primal: f64::INFINITY,
        res_dual: f64::INFINITY,
        gap_rel: f64::INFINITY,
        objective: f64::NAN,
        solve_time: 0.0,
        bandwidth: w,
        extended_iterations: 0,
    };
    if settings.verbose {
        println!(
            "chain: {n} unknowns, {} PSD cones, normal equations {n}×{n} with half-bandwidth {w}",
            blocks.len()
        );
        println!("iter    pcost         dcost         gap       pres      dres      step");
    }
    let mut last_step = f64::NAN;
    for iter in 0..=settings.max_iter {
        let mut r_d = q.clone();
        let (mut rp2, mut s2, mut z2, mut gap, mut dcost) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for b in &mut blocks {
            b.update_residual(&x, &mut r_d);
            rp2 += dot(&b.rp, &b.rp);
            s2 += dot(&b.s, &b.s);
            z2 += dot(&b.z, &b.z);
            gap += dot(&b.s, &b.z);
            dcost -= dot(&b.b, &b.z);
        }
        let x_norm = norm2(&x);
        let pcost = dot(q, &x);
        let res_primal = rp2.sqrt() / (b_norm + x_norm + s2.sqrt()).max(1.0);
        let res_dual = norm2(&r_d) / (q_norm + x_norm + z2.sqrt()).max(1.0);
        let gap_abs = (pcost - dcost).abs();
        let gap_rel = gap_abs / pcost.abs().min(dcost.abs()).max(1.0);
        if settings.verbose {
            println!(
                "{iter:3}  {pcost:+.5e}  {dcost:+.5e}  {gap_abs:.2e}  {res_primal:.2e}  {res_dual:.2e}  {last_step:.2e}"
            );
        }
        result.iterations = iter;
        result.res_primal = res_primal;
        result.res_dual = res_dual;
        result.gap_rel = gap_rel;
        result.objective = pcost;
        if !(res_primal.is_finite() && res_dual.is_finite() && gap_abs.is_finite()) {
            result.status =
                ChainStatus::NotConverged(format!("non-finite iterate at iteration {iter}"));
            break;
        }
        if res_primal <= settings.tol_feas
            && res_dual <= settings.tol_feas
            && (gap_abs <= settings.tol_gap_abs || gap_rel <= settings.tol_gap_rel)
        {
            result.status = ChainStatus::Solved;
            break;
        }
        if pcost.abs().max(dcost.abs()) > DIVERGENCE {
            // An unbounded iterate is how an infeasible-start method meets an
            // infeasible (or unbounded) problem; Clarabel then says which.
            result.status = ChainStatus::NotConverged(format!(
                "iterates diverge at iteration {iter} (primal cost {pcost:.1e}, dual cost {dcost:.1e}): \
                 the LMIs look infeasible"
            ));
            break;
        }
        if iter == settings.max_iter {
            result.status = ChainStatus::NotConverged(format!(
                "iteration limit {} (primal residual {res_primal:.1e}, dual {res_dual:.1e}, gap {gap_rel:.1e})",
                settings.max_iter
            ));
            break;
        }
        let mu = gap / nu;

        // Scaling, scaled data and M in one pass, so each cone's F̃ is summed into M
        // while it is still in cache.
        normal.band.fill(0.0);
        let mut inside = true;
        for b in blocks.iter_mut() {
            inside = b.scale();
            if !inside {
                break;
            }
            b.scale_data();
            b.add_to_normal(&mut normal);
        }
        if !inside {
            result.status =
                ChainStatus::NotConverged(format!("an iterate left the cone at iteration {iter}"));
            break;
        }
        match factor_normal(&blocks, &mut normal) {
            Some(extended) => result.extended_iterations += u32::from(extended),
            None => {
                result.status = ChainStatus::NotConverged(format!(
                    "normal equations singular even in double-double at iteration {iter} (gap {gap_rel:.1e})"
                ));
                break;
            }
        }

        // Predictor: Λ ∘ (Δs̃ + Δz̃) = −Λ², i.e. U = −Λ.
        for b in blocks.iter_mut() {
            b.u.fill(0.0);
            for i in 0..b.n {
                b.u[i * b.n + i] = -b.lambda[i];
            }
        }
        direction(&mut blocks, &normal, &r_d, false);
        let (alpha_p, alpha_d) = step_lengths(&blocks, false, 1.0);
        let mut gap_aff = 0.0;
        for b in &blocks {
            // ⟨Λ + α_p Δs̃, Λ + α_d Δz̃⟩.
            gap_aff += alpha_p * alpha_d * dot(&b.ds_aff, &b.dz_aff);
            for i in 0..b.n {
                let d = i * b.n + i;
                gap_aff +=
                    b.lambda[i] * (b.lambda[i] + alpha_p * b.ds_aff[d] + alpha_d * b.dz_aff[d]);
            }
        }
        let sigma = (gap_aff / gap).clamp(0.0, 1.0).powi(3);

        // Corrector: Λ ∘ U = σμI − Λ² − Δs̃_a ∘ Δz̃_a.
        for b in blocks.iter_mut() {
            let nb = b.n;
            mul(nb, &b.ds_aff, &b.dz_aff, false, &mut b.work);
            for j in 0..nb {
                for i in 0..nb {
                    b.u[j * nb + i] = -0.5 * (b.work[j * nb + i] + b.work[i * nb + j]);
                }
                b.u[j * nb + j] += sigma * mu - b.lambda[j] * b.lambda[j];
            }
            let mut u = std::mem::take(&mut b.u);
            b.solve_lyapunov(&mut u);
            b.u = u;
        }
        let dx = direction(&mut blocks, &normal, &r_d, true);
        let (alpha_p, alpha_d) = step_lengths(&blocks, true, 1.0 / settings.step_fraction);
        let alpha_p = (settings.step_fraction * alpha_p).min(1.0);
        let alpha_d = (settings.step_fraction * alpha_d).min(1.0);
        last_step = alpha_p.min(alpha_d);
        axpy(alpha_p, &dx, &mut x);
        for b in blocks.iter_mut() {
            axpy(alpha_p, &b.ds_raw, &mut b.s);
            axpy(alpha_d, &b.dz_raw, &mut b.z);
            symmetrize(b.n, &mut b.s);
            symmetrize(b.n, &mut b.z);
        }
        if last_step < 1e-10 {
            result.status = ChainStatus::NotConverged(format!(
                "step length {last_step:.1e} at iteration {iter}"
            ));
            break;
        }
    }
    result.x = x;
    result.solve_time = start.elapsed().as_secs_f64();
    if settings.verbose {
        println!(
            "chain: {:?} after {} iterations ({:.3} s), {} of them with double-double normal equations",
            result.status, result.iterations, result.solve_time, result.extended_iterations
        );
    }
    Ok(result)
}

/// Costs beyond this mean the iterates run away along a ray (the optimum of a feasible
/// program here is of order 1; the starting costs are of order 1e4).
const DIVERGENCE: f64 = 1e12;

/// Factor the assembled `M`; `Some(true)` if that needed double-double arithmetic
/// (reassembling it from the cones), `None` if even that failed.
fn factor_normal(blocks: &[Block], normal: &mut Banded) -> Option<bool> {
    if normal.factor() {
        return Some(false);
    }
    // The f64 sums and the f64 Cholesky both lose the small eigenvalues here;
    // rounding only the assembled M or only the factorization was measured not to suffice.
    let len = normal.band.len();
    let mut band = vec![Dd::new(0.0); len];
    for b in blocks {
        for (a, &va) in b.vars.iter().enumerate() {
            let fa = b.f_scaled_k(a);
            for (c, &vc) in b.vars.iter().enumerate().take(a + 1) {
                let v = packed_dot_extended(b.n, fa, b.f_scaled_k(c));
                let idx = normal.index(va.max(vc), va.min(vc));
                band[idx] = band[idx].add(v);
            }
        }
    }
    let hi = band.iter().map(|d| d.hi).collect();
    let lo = band.iter().map(|d| d.lo).collect();
    normal.factor_extended(hi, lo).then_some(true)
}

/// `Δx` of the Newton direction for the cones' current `U`, whose per-cone parts
/// [`Block::finish_direction`] fills in (`corrector` selects which buffers).
fn direction(blocks: &mut [Block], normal: &Banded, r_d: &[f64], corrector: bool) -> Vec<f64> {
    // M Δx = −r_d − Σ_c F̃_cᵀ(R⁻¹ r_p R⁻ᵀ + U_c).
    let mut dx: Vec<f64> = r_d.iter().map(|v| -v).collect();
    for b in blocks.iter_mut() {
        b.add_to_rhs(&mut dx);
    }
    normal.solve(&mut dx);
    for b in blocks.iter_mut() {
        b.finish_direction(&dx, corrector);
    }
    dx
}

/// The largest steps (≤ `cap`) keeping every `Λ + αΔs̃` (primal) and `Λ + αΔz̃` (dual)
/// semidefinite. A Cholesky test (n³/6 flops) clears the cones that do not shorten
/// the step found so far; only the others need their eigenvalues.
fn step_lengths(blocks: &[Block], corrector: bool, cap: f64) -> (f64, f64) {
    let (mut p, mut d) = (cap, cap);
    for b in blocks {
        let (ds, dz) = if corrector {
            (&b.ds, &b.dz)
        } else {
            (&b.ds_aff, &b.dz_aff)
        };
        if !is_positive_definite(&b.lambda, ds, p) {
            p = p.min(max_step(&b.lambda, ds, cap));
        }
        if !is_positive_definite(&b.lambda, dz, d) {
            d = d.min(max_step(&b.lambda, dz, cap));
        }
    }
    (p, d)
}

/// Whether `diag(lambda) + alpha·d` is positive definite (Cholesky on the stack).
fn is_positive_definite(lambda: &[f64], d: &[f64], alpha: f64) -> bool {
    const MAX: usize = 8;
    let n = lambda.len();
    if n > MAX {
        return false;
    }
    let mut l = [0.0f64; MAX * MAX];
    for j in 0..n {
        for i in j..n {
            let mut acc = alpha * d[j * n + i] + if i == j { lambda[i] } else { 0.0 };
            for k in 0..j {
                acc -= l[i * MAX + k] * l[j * MAX + k];
            }
            if i == j {
                // `acc > 0.0` is false for NaN too: not positive definite.
                if acc.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                    return false;
                }
                l[j * MAX + j] = acc.sqrt();
            } else {
                l[i * MAX + j] = acc / l[j * MAX + j];
            }
        }
    }
    true
}

/// Largest `alpha ≤ cap` with `diag(lambda) + alpha·d ⪰ 0`, from the eigenvalues of
/// `Λ^{-1/2} d Λ^{-1/2}`.
fn max_step(lambda: &[f64], d: &[f64], cap: f64) -> f64 {
    let n = lambda.len();
    let inv_sqrt: Vec<f64> = lambda.iter().map(|l| 1.0 / l.sqrt()).collect();
    let scaled = DMatrix::from_fn(n, n, |i, j| d[j * n + i] * inv_sqrt[i] * inv_sqrt[j]);
    let min_eig = scaled
        .symmetric_eigenvalues()
        .iter()
        .fold(f64::INFINITY, |a, &b| a.min(b));
    if min_eig >= -1.0 / cap {
        cap
    } else {
        -1.0 / min_eig
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lmi::{AffineMatrix, ConeProgram};

    #[test]
    fn finds_the_smallest_eigenvalue_as_an_sdp() {
        // max t s.t. C − t I ⪰ 0 has the answer λ_min(C) = 2 − √2 for this C.
        let c = [2.0, 1.0, 0.0, 1.0, 2.0, 1.0, 0.0, 1.0, 2.0];
        let mut program = ConeProgram::new(1);
        program.q[0] = -1.0;
        let mut g = AffineMatrix::zeros(3, 3);
        for i in 0..3 {
            for j in 0..3 {
                let mut e = crate::lmi::Affine::constant(c[i * 3 + j]);
                if i == j {
                    e.axpy(-1.0, &crate::lmi::Affine::variable(0));
                }
                *g.entry_mut(i, j) = e;
            }
        }
        program.psd(&g);
        let result = solve(&program, &ChainSettings::default()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(result.status, ChainStatus::Solved);
        // The gap tolerance is 1e-8 absolute; 1e-7 leaves room for it.
        assert!(
            (result.x[0] - (2.0 - 2f64.sqrt())).abs() < 1e-7,
            "{}",
            result.x[0]
        );
        assert_eq!(result.bandwidth, 0);
    }

    #[test]
    fn refuses_cones_that_are_not_psd() {
        let mut program = ConeProgram::new(1);
        program.nonnegative(&crate::lmi::Affine::variable(0));
        let err = solve(&program, &ChainSettings::default())
            .err()
            .unwrap_or_default();
        assert!(err.contains("not a PSD cone"), "{err}");
    }

    #[test]
    fn banded_cholesky_solves_in_f64_and_in_double_double() {
        // A tridiagonal-plus system with half-bandwidth 2 and a known solution.
        let (n, w) = (7, 2);
        let dense = |i: usize, j: usize| -> f64 {
            match i.abs_diff(j) {
                0 => 6.0 + i as f64,
                1 => -1.5,
                2 => 0.25,
                _ => 0.0,
            }
        };
        let x_true: Vec<f64> = (0..n).map(|i| (i as f64 - 3.0) * 0.7).collect();
        let rhs: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| dense(i, j) * x_true[j]).sum())
            .collect();
        let mut m = Banded::new(n, w);
        for i in 0..n {
            for j in i.saturating_sub(w)..=i {
                m.add(i, j, dense(i, j));
            }
        }
        let pristine = m.band.clone();
        let solve_error = |m: &Banded| {
            let mut y = rhs.clone();
            m.solve(&mut y);
            y.iter()
                .zip(&x_true)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        assert!(m.factor());
        let err = solve_error(&m);
        assert!(err < 1e-13, "f64 error {err}");
        assert!(m.factor_extended(pristine, vec![0.0; n * (w + 1)]));
        let err = solve_error(&m);
        assert!(err < 1e-15, "double-double error {err}");
    }

    #[test]
    fn double_double_keeps_what_f64_rounds_away() {
        // (1 + 2⁻⁴⁰)² − 1 − 2⁻³⁹ = 2⁻⁸⁰: invisible in f64, exact in double-double.
        let a = 1.0 + 2f64.powi(-40);
        let p = Dd::two_prod(a, a)
            .sub(Dd::new(1.0))
            .sub(Dd::new(2f64.powi(-39)));
        assert_eq!(p.hi + p.lo, 2f64.powi(-80));
        let r = Dd::new(2.0).sqrt();
        let back = r.mul(r).sub(Dd::new(2.0));
        assert!((back.hi + back.lo).abs() < 1e-30);
    }
}
