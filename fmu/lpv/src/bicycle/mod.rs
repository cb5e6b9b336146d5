//! Any bicycle: the linearized Whipple model in canonical form,
//! `M q'' + v C1 q' + (g K0 + v² K2) q = f`, `q = [phi, delta]`, `f = [T_phi, T_delta]`
//! (Meijaard et al. 2007), and the first-order form `x' = A(v) x + B T_delta + E T_phi`
//! that the plant, the synthesis and the controller use.
//!
//! A bicycle comes from its physical parameters ([`Whipple`]), from canonical
//! matrices, or from first-order matrices as the seed paper prints them; whichever
//! it comes from, [`Bicycle`] holds both forms, converted once.

pub mod analysis;
#[cfg(feature = "serde")]
mod file;
pub mod paper;
#[cfg(feature = "serde")]
pub(crate) mod record;
mod whipple;

#[cfg(feature = "serde")]
pub use file::{BicycleFile, Source, SHIPPED};
pub use whipple::Whipple;

use crate::LpvError;
use nalgebra::{Matrix2, Matrix4, Vector4};

/// The canonical matrices of the linearized Whipple model and the gravity they go with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Canonical {
    /// Mass matrix `M` (kg m², symmetric positive definite).
    pub m: Matrix2<f64>,
    /// `C1`, the damping per unit speed (kg m).
    pub c1: Matrix2<f64>,
    /// `K0`, the stiffness per unit gravity (kg m).
    pub k0: Matrix2<f64>,
    /// `K2`, the stiffness per unit speed squared (kg).
    pub k2: Matrix2<f64>,
    /// Gravity `g` (N/kg).
    pub g: f64,
}

/// The canonical matrices by name, in the order [`Canonical::parameters`] lists
/// them: name, unit, and what the matrix is.
pub const MATRICES: [(&str, &str, &str); 4] = [
    ("M", "kg.m2", "mass matrix"),
    ("C1", "kg.m", "damping matrix per unit speed (v C1 q')"),
    ("K0", "kg.m", "stiffness matrix per unit gravity (g K0 q)"),
    (
        "K2",
        "kg",
        "stiffness matrix per unit speed squared (v^2 K2 q)",
    ),
];

/// The parameter name of entry `(i, j)` (0-based) of matrix `k` of [`MATRICES`]:
/// `M_12`, `K0_21`, ... with 1-based row and column, `q = [phi, delta]`, as
/// Meijaard et al. 2007 number them. The plant FMU's parameters and the SSP
/// parameter files use these names.
pub fn parameter_name(k: usize, i: usize, j: usize) -> String {
    format!("{}_{}{}", MATRICES[k].0, i + 1, j + 1)
}

/// The first-order form: rows 3–4 of `A(v)` are `[S0 + v² S2, v D1]`, and the inputs
/// `B`, `E` are the second and first columns of `M⁻¹` (rows 3–4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstOrder {
    /// `S0 = -M⁻¹ g K0` (1/s²).
    pub stiffness_0: [[f64; 2]; 2],
    /// `S2 = -M⁻¹ K2` (1/m²).
    pub stiffness_2: [[f64; 2]; 2],
    /// `D1 = -M⁻¹ C1` (1/m).
    pub damping_1: [[f64; 2]; 2],
    /// Rows 3–4 of `B`, the steer-torque input: `M⁻¹ [0, 1]ᵀ` (1/(kg m²)).
    pub steer_input: [f64; 2],
    /// Rows 3–4 of `E`, the roll-torque input: `M⁻¹ [1, 0]ᵀ` (1/(kg m²)).
    pub roll_input: [f64; 2],
}

/// A named bicycle in both forms.
#[derive(Debug, Clone, PartialEq)]
pub struct Bicycle {
    /// What the bicycle is called (`paper`, `benchmark`, or the user's name).
    pub name: String,
    /// The canonical matrices.
    pub canonical: Canonical,
    /// The first-order form, as the plant uses it.
    pub first_order: FirstOrder,
}

fn rows(m: &Matrix2<f64>) -> [[f64; 2]; 2] {
    [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]]
}

fn matrix(r: &[[f64; 2]; 2]) -> Matrix2<f64> {
    Matrix2::new(r[0][0], r[0][1], r[1][0], r[1][1])
}

/// Whether a 2×2 matrix is symmetric to a relative 1e-12 and positive definite.
fn symmetric_positive_definite(m: &Matrix2<f64>) -> bool {
    let scale = m.amax();
    (m[(0, 1)] - m[(1, 0)]).abs() <= 1e-12 * scale && m[(0, 0)] > 0.0 && m.determinant() > 0.0
}

impl Canonical {
    /// The 17 numbers by parameter name: `M_11`, `M_12`, `M_21`, `M_22`, then
    /// `C1`, `K0`, `K2` likewise (see [`parameter_name`]), then `g`.
    pub fn parameters(&self) -> Vec<(String, f64)> {
        let mut out = Vec::with_capacity(17);
        for (k, m) in [&self.m, &self.c1, &self.k0, &self.k2]
            .into_iter()
            .enumerate()
        {
            for (i, j) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                out.push((parameter_name(k, i, j), m[(i, j)]));
            }
        }
        out.push(("g".to_owned(), self.g));
        out
    }

    /// Refuses matrices no bicycle has: non-finite entries, `M` not symmetric
    /// positive definite, `g` not finite and non-negative.
    pub fn validate(&self) -> Result<(), LpvError> {
        const NAMES: [[&str; 4]; 4] = [
            ["M[0][0]", "M[0][1]", "M[1][0]", "M[1][1]"],
            ["C1[0][0]", "C1[0][1]", "C1[1][0]", "C1[1][1]"],
            ["K0[0][0]", "K0[0][1]", "K0[1][0]", "K0[1][1]"],
            ["K2[0][0]", "K2[0][1]", "K2[1][0]", "K2[1][1]"],
        ];
        for (names, m) in NAMES.iter().zip([&self.m, &self.c1, &self.k0, &self.k2]) {
            let entries = rows(m);
            for (k, name) in names.iter().enumerate() {
                let value = entries[k / 2][k % 2];
                if !value.is_finite() {
                    return Err(LpvError::NotFinite { name, value });
                }
            }
        }
        if !(self.g.is_finite() && self.g >= 0.0) {
            return Err(LpvError::OutOfRange {
                name: "g",
                value: self.g,
                range: "[0, ∞) N/kg",
            });
        }
        if !symmetric_positive_definite(&self.m) {
            return Err(LpvError::NotPositiveDefinite {
                matrix: "mass matrix M",
                entries: rows(&self.m),
            });
        }
        Ok(())
    }

    /// The first-order form: `M⁻¹` times each matrix.
    pub fn first_order(&self) -> Result<FirstOrder, LpvError> {
        self.validate()?;
        let not_invertible = || LpvError::NotPositiveDefinite {
            matrix: "mass matrix M",
            entries: rows(&self.m),
        };
        let n = self.m.try_inverse().ok_or_else(not_invertible)?;
        Ok(FirstOrder {
            stiffness_0: rows(&(-n * (self.k0 * self.g))),
            stiffness_2: rows(&(-n * self.k2)),
            damping_1: rows(&(-n * self.c1)),
            steer_input: [n[(0, 1)], n[(1, 1)]],
            roll_input: [n[(0, 0)], n[(1, 0)]],
        })
    }
}

impl FirstOrder {
    /// The first-order form from the seed paper's printed rows 3–4 of `A(v)` and `B`.
    ///
    /// The paper prints no `E`. It is the first column of `M⁻¹`; its second entry is
    /// `B`'s third (`M⁻¹` is symmetric), and its first, `(M⁻¹)₁₁ = a`, follows from the
    /// symmetry of `K0` in the Whipple model: with `M⁻¹ = [[a, b], [b, d]]` and
    /// `G = S0 = -M⁻¹ g K0`, `M G` is symmetric, which is linear in `a`:
    /// `d G₁₂ − b G₂₂ = a G₂₁ − b G₁₁`.
    pub fn from_printed(
        stiffness_0: [[f64; 2]; 2],
        stiffness_2: [[f64; 2]; 2],
        damping_1: [[f64; 2]; 2],
        steer_input: [f64; 2],
    ) -> Result<FirstOrder, LpvError> {
        let g = stiffness_0;
        let [b, d] = steer_input;
        if g[1][0] == 0.0 {
            // Then a does not enter the symmetry condition and E is not determined.
            return Err(LpvError::OutOfRange {
                name: "stiffness_0[1][0]",
                value: g[1][0],
                range: "the nonzero numbers (it fixes the roll-torque input E)",
            });
        }
        let a = (d * g[0][1] - b * g[1][1] + b * g[0][0]) / g[1][0];
        let first_order = FirstOrder {
            stiffness_0,
            stiffness_2,
            damping_1,
            steer_input,
            roll_input: [a, b],
        };
        first_order.validate()?;
        Ok(first_order)
    }

    /// `M⁻¹ = [[E₃, B₃], [E₄, B₄]]`.
    pub fn inverse_mass(&self) -> Matrix2<f64> {
        Matrix2::new(
            self.roll_input[0],
            self.steer_input[0],
            self.roll_input[1],
            self.steer_input[1],
        )
    }

    fn validate(&self) -> Result<(), LpvError> {
        let entries = [
            ("stiffness_0", self.stiffness_0.as_flattened()),
            ("stiffness_2", self.stiffness_2.as_flattened()),
            ("damping_1", self.damping_1.as_flattened()),
            ("steer_input", &self.steer_input[..]),
            ("roll_input", &self.roll_input[..]),
        ];
        for (name, values) in entries {
            if let Some(&value) = values.iter().find(|x| !x.is_finite()) {
                return Err(LpvError::NotFinite { name, value });
            }
        }
        if !symmetric_positive_definite(&self.inverse_mass()) {
            return Err(LpvError::NotPositiveDefinite {
                matrix: "inverse mass matrix M⁻¹ = [[E, B]] (rows 3–4)",
                entries: rows(&self.inverse_mass()),
            });
        }
        Ok(())
    }

    /// The canonical matrices for gravity `g`: `M = (M⁻¹)⁻¹`, `K0 = -M S0 / g`, ...
    pub fn canonical(&self, g: f64) -> Result<Canonical, LpvError> {
        self.validate()?;
        if !(g.is_finite() && g > 0.0) {
            return Err(LpvError::OutOfRange {
                name: "g",
                value: g,
                range: "(0, ∞) N/kg (K0 = -M S0 / g)",
            });
        }
        let canonical = self.convert(g);
        canonical.validate()?;
        Ok(canonical)
    }

    /// [`FirstOrder::canonical`] without the checks, for data known to be valid.
    fn convert(&self, g: f64) -> Canonical {
        let n = self.inverse_mass();
        // The explicit 2×2 inverse: M⁻¹ is positive definite, so its determinant is not 0.
        let det = n.determinant();
        let m = Matrix2::new(n[(1, 1)], -n[(0, 1)], -n[(1, 0)], n[(0, 0)]) / det;
        // M⁻¹ is symmetric, so its inverse is too up to rounding; make it exactly so.
        let m = (m + m.transpose()) * 0.5;
        Canonical {
            m,
            c1: -m * matrix(&self.damping_1),
            k0: -m * matrix(&self.stiffness_0) / g,
            k2: -m * matrix(&self.stiffness_2),
            g,
        }
    }

    /// The state matrix `A(v)` at forward speed `v` (m/s).
    pub fn a(&self, v: f64) -> Matrix4<f64> {
        let k0 = self.stiffness_0;
        let k2 = self.stiffness_2;
        let c1 = self.damping_1;
        let v2 = v * v;
        let row = |i: usize| {
            [
                k0[i][0] + v2 * k2[i][0],
                k0[i][1] + v2 * k2[i][1],
                v * c1[i][0],
                v * c1[i][1],
            ]
        };
        let (r3, r4) = (row(0), row(1));
        #[rustfmt::skip]
        let a = Matrix4::new(
            0.0,   0.0,   1.0,   0.0,
            0.0,   0.0,   0.0,   1.0,
            r3[0], r3[1], r3[2], r3[3],
            r4[0], r4[1], r4[2], r4[3],
        );
        a
    }

    /// The steer-torque input `B` (`T_delta` in N·m).
    pub fn b(&self) -> Vector4<f64> {
        Vector4::new(0.0, 0.0, self.steer_input[0], self.steer_input[1])
    }

    /// The roll-torque input `E` (`T_phi` in N·m).
    pub fn e(&self) -> Vector4<f64> {
        Vector4::new(0.0, 0.0, self.roll_input[0], self.roll_input[1])
    }
}

impl Bicycle {
    /// A bicycle from its physical parameters.
    pub fn from_whipple(name: &str, parameters: &Whipple) -> Result<Bicycle, LpvError> {
        Bicycle::from_canonical(name, parameters.canonical()?)
    }

    /// A bicycle from its canonical matrices.
    pub fn from_canonical(name: &str, canonical: Canonical) -> Result<Bicycle, LpvError> {
        Ok(Bicycle {
            name: name.to_owned(),
            first_order: canonical.first_order()?,
            canonical,
        })
    }

    /// A bicycle from its first-order form; `g` only scales the canonical `K0`.
    pub fn from_first_order(
        name: &str,
        first_order: FirstOrder,
        g: f64,
    ) -> Result<Bicycle, LpvError> {
        Ok(Bicycle {
            name: name.to_owned(),
            canonical: first_order.canonical(g)?,
            first_order,
        })
    }

    /// The seed paper's bicycle: eq. (4) as printed, `E` from the symmetry of `K0`,
    /// canonical `K0` for `g = 9.81 N/kg` (the paper's `A(v)` holds `g K0`).
    pub fn paper() -> Bicycle {
        Bicycle {
            name: "paper".to_owned(),
            canonical: paper::FIRST_ORDER.convert(paper::G),
            first_order: paper::FIRST_ORDER,
        }
    }

    /// Whether this is the seed paper's bicycle, exactly.
    pub fn is_paper(&self) -> bool {
        self.name == "paper" && self.first_order == paper::FIRST_ORDER
    }

    /// The benchmark bicycle of Meijaard et al. 2007 (Table 1).
    pub fn benchmark() -> Result<Bicycle, LpvError> {
        Bicycle::from_whipple("benchmark", &Whipple::benchmark())
    }

    /// `A(v)`.
    pub fn a(&self, v: f64) -> Matrix4<f64> {
        self.first_order.a(v)
    }

    /// `B`.
    pub fn b(&self) -> Vector4<f64> {
        self.first_order.b()
    }

    /// `E`.
    pub fn e(&self) -> Vector4<f64> {
        self.first_order.e()
    }
}

#[cfg(test)]
mod tests;
