//! The LMIs (9)–(11) of the paper as a conic program `min q'x` s.t. `b - A x ∈ K`.
//!
//! The LMIs are posed in scaled coordinates `x = S x̂`, `T_delta = u_max û`, where
//! `S = diag(state_scale)`: then `Â = S⁻¹ A S`, `B̂ = S⁻¹ B u_max`, and the
//! normalization `Ŷ ⪰ I` says that the ellipsoid `x̂' Ŷ⁻¹ x̂ ≤ 1` contains the unit
//! ball of physical magnitudes. Eigenvalues and definiteness are unchanged by the
//! scaling; only the meaning of the margins and of the objective depends on it.

use crate::psd;
use crate::settings::{Objective, Settings};
use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;
use lpv::bicycle::FirstOrder;
use lpv::schedule::uncertainty::{self, Vertex};
use nalgebra::{Matrix4, Vector4};

/// A scalar affine function `Σ c_k x_k + constant` of the decision variables.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Affine {
    /// `(variable index, coefficient)` pairs, not necessarily merged.
    pub terms: Vec<(usize, f64)>,
    /// The constant part.
    pub constant: f64,
}

impl Affine {
    /// The single variable `x_k`.
    pub fn variable(k: usize) -> Affine {
        Affine {
            terms: vec![(k, 1.0)],
            constant: 0.0,
        }
    }

    /// The constant `c`.
    pub fn constant(c: f64) -> Affine {
        Affine {
            terms: Vec::new(),
            constant: c,
        }
    }

    /// `self + other`.
    pub fn add(&self, other: &Affine) -> Affine {
        let mut terms = self.terms.clone();
        terms.extend_from_slice(&other.terms);
        Affine {
            terms,
            constant: self.constant + other.constant,
        }
    }

    /// `self + c`.
    pub fn add_constant(&self, c: f64) -> Affine {
        Affine {
            terms: self.terms.clone(),
            constant: self.constant + c,
        }
    }

    /// `a · self`.
    pub fn scale(&self, a: f64) -> Affine {
        Affine {
            terms: self.terms.iter().map(|&(k, c)| (k, a * c)).collect(),
            constant: a * self.constant,
        }
    }

    /// `self += a · other`, in place to keep the assembly linear in size.
    pub fn axpy(&mut self, a: f64, other: &Affine) {
        if a == 0.0 {
            return;
        }
        self.terms
            .extend(other.terms.iter().map(|&(k, c)| (k, a * c)));
        self.constant += a * other.constant;
    }

    /// Coefficients summed per variable, zeros dropped, sorted by variable.
    pub fn merged(&self) -> Vec<(usize, f64)> {
        let mut t = self.terms.clone();
        t.sort_by_key(|&(k, _)| k);
        let mut out: Vec<(usize, f64)> = Vec::with_capacity(t.len());
        for (k, c) in t {
            match out.last_mut() {
                Some((last, acc)) if *last == k => *acc += c,
                _ => out.push((k, c)),
            }
        }
        out.retain(|&(_, c)| c != 0.0);
        out
    }
}

/// A dense matrix of [`Affine`] entries (row-major).
#[derive(Debug, Clone, PartialEq)]
pub struct AffineMatrix {
    /// Row count.
    pub rows: usize,
    /// Column count.
    pub cols: usize,
    data: Vec<Affine>,
}

impl AffineMatrix {
    /// The zero matrix.
    pub fn zeros(rows: usize, cols: usize) -> AffineMatrix {
        AffineMatrix {
            rows,
            cols,
            data: vec![Affine::default(); rows * cols],
        }
    }

    /// A symmetric `n×n` variable whose entry `(i, j)` is `x_{offset + psd::index(i, j)}`.
    pub fn symmetric_variable(offset: usize, n: usize) -> AffineMatrix {
        let mut m = AffineMatrix::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                *m.entry_mut(i, j) = Affine::variable(offset + psd::index(i, j));
            }
        }
        m
    }

    /// A `1×n` row variable `[x_offset, …, x_{offset+n-1}]`.
    pub fn row_variable(offset: usize, n: usize) -> AffineMatrix {
        let mut m = AffineMatrix::zeros(1, n);
        for j in 0..n {
            *m.entry_mut(0, j) = Affine::variable(offset + j);
        }
        m
    }

    /// `c · I`.
    pub fn identity(n: usize, c: f64) -> AffineMatrix {
        let mut m = AffineMatrix::zeros(n, n);
        for i in 0..n {
            *m.entry_mut(i, i) = Affine::constant(c);
        }
        m
    }

    /// Entry `(i, j)`.
    pub fn entry(&self, i: usize, j: usize) -> &Affine {
        &self.data[i * self.cols + j]
    }

    /// Mutable entry `(i, j)`.
    pub fn entry_mut(&mut self, i: usize, j: usize) -> &mut Affine {
        &mut self.data[i * self.cols + j]
    }

    /// `C · self` for a constant matrix `C` given row-major as `c_rows × self.rows`.
    pub fn left_mul(&self, c: &[f64], c_rows: usize) -> AffineMatrix {
        let mut out = AffineMatrix::zeros(c_rows, self.cols);
        for i in 0..c_rows {
            for j in 0..self.cols {
                let mut acc = Affine::default();
                for l in 0..self.rows {
                    acc.axpy(c[i * self.rows + l], self.entry(l, j));
                }
                *out.entry_mut(i, j) = acc;
            }
        }
        out
    }

    /// `self + other`.
    pub fn add(&self, other: &AffineMatrix) -> AffineMatrix {
        self.zip(other, |a, b| a.add(b))
    }

    /// `self - other`.
    pub fn sub(&self, other: &AffineMatrix) -> AffineMatrix {
        self.zip(other, |a, b| a.add(&b.scale(-1.0)))
    }

    /// `a · self`.
    pub fn scale(&self, a: f64) -> AffineMatrix {
        AffineMatrix {
            rows: self.rows,
            cols: self.cols,
            data: self.data.iter().map(|e| e.scale(a)).collect(),
        }
    }

    /// The transpose.
    pub fn transpose(&self) -> AffineMatrix {
        let mut out = AffineMatrix::zeros(self.cols, self.rows);
        for i in 0..self.rows {
            for j in 0..self.cols {
                *out.entry_mut(j, i) = self.entry(i, j).clone();
            }
        }
        out
    }

    /// The block matrix `[[a, b], [c, d]]`.
    pub fn blocks(
        a: &AffineMatrix,
        b: &AffineMatrix,
        c: &AffineMatrix,
        d: &AffineMatrix,
    ) -> AffineMatrix {
        let (r1, c1) = (a.rows, a.cols);
        let mut out = AffineMatrix::zeros(r1 + c.rows, c1 + b.cols);
        for (blk, r0, c0) in [(a, 0, 0), (b, 0, c1), (c, r1, 0), (d, r1, c1)] {
            for i in 0..blk.rows {
                for j in 0..blk.cols {
                    *out.entry_mut(r0 + i, c0 + j) = blk.entry(i, j).clone();
                }
            }
        }
        out
    }

    fn zip(&self, other: &AffineMatrix, f: impl Fn(&Affine, &Affine) -> Affine) -> AffineMatrix {
        AffineMatrix {
            rows: self.rows,
            cols: self.cols,
            data: self
                .data
                .iter()
                .zip(&other.data)
                .map(|(a, b)| f(a, b))
                .collect(),
        }
    }
}

/// A conic program in Clarabel's form: `min q'x` s.t. `b - A x = s`, `s ∈ K`.
#[derive(Debug, Clone, Default)]
pub struct ConeProgram {
    /// Number of decision variables.
    pub n_vars: usize,
    /// Linear cost.
    pub q: Vec<f64>,
    /// Right-hand side.
    pub b: Vec<f64>,
    /// The cones, in row order.
    pub cones: Vec<SupportedConeT<f64>>,
    triplet_rows: Vec<usize>,
    triplet_cols: Vec<usize>,
    triplet_vals: Vec<f64>,
}

impl ConeProgram {
    /// An empty program over `n_vars` variables with zero cost.
    pub fn new(n_vars: usize) -> ConeProgram {
        ConeProgram {
            n_vars,
            q: vec![0.0; n_vars],
            ..ConeProgram::default()
        }
    }

    /// Number of constraint rows so far.
    pub fn n_rows(&self) -> usize {
        self.b.len()
    }

    fn push_row(&mut self, slack: &Affine, weight: f64) {
        // s = b - A x = weight · slack(x)  ⇒  b = weight · constant, A = -weight · coefficients.
        let row = self.b.len();
        for (k, c) in slack.merged() {
            self.triplet_rows.push(row);
            self.triplet_cols.push(k);
            self.triplet_vals.push(-weight * c);
        }
        self.b.push(weight * slack.constant);
    }

    /// Require the symmetric matrix `g(x) ⪰ 0` (only its upper triangle is read).
    pub fn psd(&mut self, g: &AffineMatrix) {
        let n = g.rows;
        for col in 0..n {
            for row in 0..=col {
                self.push_row(g.entry(row, col), psd::weight(row, col));
            }
        }
        self.cones.push(SupportedConeT::PSDTriangleConeT(n));
    }

    /// Require `a(x) ≥ 0`.
    pub fn nonnegative(&mut self, a: &Affine) {
        self.push_row(a, 1.0);
        match self.cones.last_mut() {
            Some(SupportedConeT::NonnegativeConeT(k)) => *k += 1,
            _ => self.cones.push(SupportedConeT::NonnegativeConeT(1)),
        }
    }

    /// Require `a(x) = 0`.
    pub fn zero(&mut self, a: &Affine) {
        self.push_row(a, 1.0);
        match self.cones.last_mut() {
            Some(SupportedConeT::ZeroConeT(k)) => *k += 1,
            _ => self.cones.push(SupportedConeT::ZeroConeT(1)),
        }
    }

    /// The (zero) quadratic cost `P` and the constraint matrix `A`, in compressed columns.
    pub fn matrices(&self) -> (CscMatrix<f64>, CscMatrix<f64>) {
        let p = CscMatrix::zeros((self.n_vars, self.n_vars));
        let a = CscMatrix::new_from_triplets(
            self.n_rows(),
            self.n_vars,
            self.triplet_rows.clone(),
            self.triplet_cols.clone(),
            self.triplet_vals.clone(),
        );
        (p, a)
    }
}

/// Where each grid point's unknowns sit in the variable vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// Grid points `N + 1`.
    pub points: usize,
    /// Variables per grid point: 10 for `Ŷ_j`, 4 for `K̂_bar_j`, and 1 for `mu_j` if used.
    pub per_point: usize,
}

impl Layout {
    /// First index of `Ŷ_j` (packed upper triangle, unscaled entries).
    pub fn y(&self, j: usize) -> usize {
        j * self.per_point
    }

    /// First index of `K̂_bar_j`.
    pub fn k_bar(&self, j: usize) -> usize {
        j * self.per_point + psd::triangle_len(4)
    }

    /// Index of `mu_j`, the bound on `K̂_bar_j Ŷ_j⁻¹ K̂_bar_j'`.
    pub fn mu(&self, j: usize) -> Option<usize> {
        (self.per_point > 14).then_some(j * self.per_point + 14)
    }

    /// Total number of variables.
    pub fn n_vars(&self) -> usize {
        self.points * self.per_point
    }
}

/// The scaling `S = diag(state_scale)` as a matrix.
pub fn scaling(settings: &Settings) -> Matrix4<f64> {
    Matrix4::from_diagonal(&Vector4::from(settings.state_scale))
}

/// `Â(v) = S⁻¹ A(v) S` of the nominal bicycle.
pub fn scaled_a(settings: &Settings, v: f64) -> Matrix4<f64> {
    scaled_a_of(settings, &settings.bicycle.first_order, v)
}

/// `B̂ = S⁻¹ B u_max` of the nominal bicycle.
pub fn scaled_b(settings: &Settings) -> Vector4<f64> {
    scaled_b_of(settings, &settings.bicycle.first_order)
}

/// `Â(v)` of one plant of the uncertainty set.
pub fn scaled_a_of(settings: &Settings, plant: &FirstOrder, v: f64) -> Matrix4<f64> {
    let s = settings.state_scale;
    let a = plant.a(v);
    Matrix4::from_fn(|i, j| a[(i, j)] * s[j] / s[i])
}

/// `B̂` of one plant of the uncertainty set.
pub fn scaled_b_of(settings: &Settings, plant: &FirstOrder) -> Vector4<f64> {
    let s = settings.state_scale;
    let b = plant.b();
    Vector4::from_fn(|i, _| b[i] * settings.u_max / s[i])
}

/// The plants the LMIs are imposed on (see [`uncertainty::vertices`]).
pub fn vertex_plants(settings: &Settings) -> Vec<Vertex> {
    uncertainty::vertices(
        &settings.uncertainty,
        &settings.bicycle.first_order,
        settings.decay_rate,
    )
}

/// Assemble (9)–(11), `Ŷ_j ⪰ I` and the objective on the grid `v`; (9)–(11) at
/// every vertex of the uncertainty set, with the same `Ŷ_j`, `K̂_bar_j` for all.
pub fn build(settings: &Settings, v: &[f64]) -> (ConeProgram, Layout) {
    let n_points = v.len();
    let with_bound = settings.objective == Objective::ActuatorBound;
    let layout = Layout {
        points: n_points,
        per_point: if with_bound { 15 } else { 14 },
    };
    let mut program = ConeProgram::new(layout.n_vars());
    let eps = settings.lmi_margin;
    let (sin_t, cos_t) = settings.theta().sin_cos();
    let r = settings.r();
    let plants = vertex_plants(settings);

    let y: Vec<AffineMatrix> = (0..n_points)
        .map(|j| AffineMatrix::symmetric_variable(layout.y(j), 4))
        .collect();
    let k_bar: Vec<AffineMatrix> = (0..n_points)
        .map(|j| AffineMatrix::row_variable(layout.k_bar(j), 4))
        .collect();
    // M_j = Â_j Ŷ_j + B̂ K̂_bar_j per vertex: the closed-loop term A_cl Y that every LMI is built from.
    let m: Vec<Vec<AffineMatrix>> = plants
        .iter()
        .map(|vertex| {
            let plant = &vertex.plant;
            let b_hat = scaled_b_of(settings, plant);
            (0..n_points)
                .map(|j| {
                    let a = scaled_a_of(settings, plant, v[j]);
                    let a_rows: Vec<f64> = (0..16).map(|k| a[(k / 4, k % 4)]).collect();
                    let ay = y[j].left_mul(&a_rows, 4);
                    let bk = k_bar[j].left_mul(b_hat.as_slice(), 4);
                    ay.add(&bk)
                })
                .collect()
        })
        .collect();
    let neg_eps = |n: usize| AffineMatrix::identity(n, -eps);

    // Point by point, so that the chain solver sees the cones of one grid point together.
    for j in 0..n_points {
        // Normalization Ŷ_j ⪰ I: fixes the scale of the homogeneous LMIs and gives Y ≻ 0.
        program.psd(&y[j].sub(&AffineMatrix::identity(4, 1.0)));
        for (vertex, m) in plants.iter().zip(&m) {
            if !vertex.region {
                continue;
            }
            let (mj, mjt) = (&m[j], m[j].transpose());
            let sym = mj.add(&mjt);
            // (10): [[-r Y, M], [M', -r Y]] ⪯ -eps I.
            let ry = y[j].scale(r);
            let disc = AffineMatrix::blocks(&ry, &mj.scale(-1.0), &mjt.scale(-1.0), &ry);
            program.psd(&disc.add(&neg_eps(8)));
            // (11): [[sinθ (M+M'), cosθ (M-M')], [cosθ (M'-M), sinθ (M+M')]] ⪯ -eps I.
            let diag = sym.scale(-sin_t);
            let off = mj.sub(&mjt).scale(-cos_t);
            let sector = AffineMatrix::blocks(&diag, &off, &off.transpose(), &diag);
            program.psd(&sector.add(&neg_eps(8)));
        }
        if with_bound {
            // [[mu_j, K_bar_j], [K_bar_j', Y_j]] ⪰ 0 ⇔ mu_j ≥ K_bar_j Y_j⁻¹ K_bar_j' (Schur).
            let mu = layout.mu(j).map(Affine::variable).unwrap_or_default();
            let mut mu_m = AffineMatrix::zeros(1, 1);
            *mu_m.entry_mut(0, 0) = mu.clone();
            program.psd(&AffineMatrix::blocks(
                &mu_m,
                &k_bar[j],
                &k_bar[j].transpose(),
                &y[j],
            ));
        }
        if j + 1 < n_points {
            // (9) on segment j with the forward difference, at both of its ends, for ±rho.
            let h = v[j + 1] - v[j];
            let dy = y[j + 1].sub(&y[j]).scale(settings.rho / h);
            for (vertex, m) in plants.iter().zip(&m) {
                for end in [j, j + 1] {
                    let base = m[end]
                        .add(&m[end].transpose())
                        .add(&y[end].scale(2.0 * vertex.decay_rate));
                    for sign in [1.0, -1.0] {
                        let lyap = base.add(&dy.scale(sign));
                        program.psd(&lyap.scale(-1.0).add(&neg_eps(4)));
                    }
                }
            }
        }
    }
    if with_bound {
        // The mean over the grid (a uniform weight per speed, i.e. the integral over
        // [v_min, gamma] up to h) of the bound mu_j, plus a small multiple of the mean
        // trace Ŷ_j that keeps the ellipsoids from growing where mu_j does not care.
        let w = 1.0 / n_points as f64;
        for j in 0..n_points {
            if let Some(mu) = layout.mu(j) {
                program.q[mu] += w;
            }
            for i in 0..4 {
                program.q[layout.y(j) + psd::index(i, i)] += settings.regularization * w;
            }
        }
    }
    (program, layout)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn affine_merging_sums_duplicates_and_drops_zeros() {
        let a = Affine {
            terms: vec![(3, 1.0), (1, 2.0), (3, -1.0), (1, 0.5)],
            constant: 0.0,
        };
        assert_eq!(a.merged(), vec![(1, 2.5)]);
    }

    /// The default settings without an uncertainty set: one plant per grid point.
    fn nominal() -> Settings {
        Settings {
            uncertainty: lpv::schedule::Uncertainty::default(),
            ..Settings::default()
        }
    }

    #[test]
    fn problem_size_grows_linearly_with_the_grid() {
        let s = nominal();
        let (p1, _) = build(&s, &lpv::grid::speeds(1.0, 5.0, 10));
        let (p2, _) = build(&s, &lpv::grid::speeds(1.0, 5.0, 20));
        // Per point: 10 + 36 + 36 + 15 rows, per segment 4 × 10.
        let per_point = 10 + 36 + 36 + 15;
        assert_eq!(p2.n_rows() - p1.n_rows(), 10 * (per_point + 40));
    }

    #[test]
    fn every_vertex_gets_its_own_region_and_lyapunov_lmis_and_no_new_unknowns() {
        let nominal = nominal();
        let robust = Settings {
            uncertainty: lpv::schedule::Uncertainty {
                gravity: 0.1,
                input: 0.1,
                ..Default::default()
            },
            ..nominal.clone()
        };
        let grid = lpv::grid::speeds(1.0, 5.0, 10);
        let (p0, _) = build(&nominal, &grid);
        let (p4, _) = build(&robust, &grid);
        assert_eq!(p0.n_vars, p4.n_vars, "one Y_j, K_bar_j for all vertices");
        // 3 more vertices, each with (10), (11) (36 rows each) at 11 points and
        // (9) for ±rho at both ends (4 × 10 rows) of 10 segments.
        assert_eq!(p4.n_rows() - p0.n_rows(), 3 * (11 * 72 + 10 * 40));
    }
}
