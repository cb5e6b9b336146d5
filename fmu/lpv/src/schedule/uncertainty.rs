//! The model error a schedule is certified for: relative bounds on four groups of
//! first-order coefficients, and the vertices of that box.
//!
//! Rows 3–4 of `A(v)` are `[S0 + v² S2, v D1]` and `B = [0, 0, b]`. Each group is
//! scaled by one factor `1 + d` with `|d| ≤ bound`:
//!
//! | group | coefficients | canonical origin |
//! |---|---|---|
//! | `gravity` | `S0 = -M⁻¹ g K0` | `K0` (or `g`) |
//! | `speed_squared` | `S2 = -M⁻¹ K2` | `K2` |
//! | `speed` | `D1 = -M⁻¹ C1` | `C1` |
//! | `input` | `b`, rows 3–4 of `B` | `M⁻¹`'s steer column |
//!
//! Why these groups and not the canonical `M, C1, K0, K2`: the LMIs are affine in
//! `(A, B)`, and `(A, B)` is affine in these four factors, so LMIs that hold at the
//! 2^4 vertices (with one `Y(v)`, `K_bar(v)`) hold on the whole box. A relative error of
//! `K0`, `K2` or `C1` alone is exactly a relative error of its group; an error of `M`
//! scales every group at once by `1/(1 + d)`, which the box contains when its bounds
//! cover `1/(1 ± d) − 1`. Each group scales together: the box does not contain
//! coefficients of one group scaled independently of each other.

use crate::bicycle::FirstOrder;

/// Number of coefficient groups.
pub const GROUPS: usize = 4;

/// The groups' names, in the order of [`Uncertainty::bounds`] and of a vertex's factors.
pub const GROUP_NAMES: [&str; GROUPS] = ["gravity", "speed_squared", "speed", "input"];

/// Relative bounds per coefficient group (0 means known exactly), and what is
/// certified at the vertices.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Uncertainty {
    /// Bound on the relative error of `S0` (the gravity terms).
    #[cfg_attr(feature = "serde", serde(default))]
    pub gravity: f64,
    /// Bound on the relative error of `S2` (the `v²` terms).
    #[cfg_attr(feature = "serde", serde(default))]
    pub speed_squared: f64,
    /// Bound on the relative error of `D1` (the `v` terms).
    #[cfg_attr(feature = "serde", serde(default))]
    pub speed: f64,
    /// Bound on the relative error of `B` (the steer-torque input).
    #[cfg_attr(feature = "serde", serde(default))]
    pub input: f64,
    /// Decay rate `alpha` (1/s) of (9) at the vertices; `None`: the nominal `decay_rate`.
    /// A smaller one certifies robust stability while the nominal model keeps its
    /// performance.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub decay_rate: Option<f64>,
    /// Whether the pole region (10)–(11) is imposed at the vertices too; otherwise
    /// on the nominal model only.
    #[cfg_attr(
        feature = "serde",
        serde(default = "yes", skip_serializing_if = "is_true")
    )]
    pub region: bool,
}

#[cfg(feature = "serde")]
fn yes() -> bool {
    true
}

#[cfg(feature = "serde")]
fn is_true(b: &bool) -> bool {
    *b
}

impl Default for Uncertainty {
    fn default() -> Self {
        Uncertainty::from_bounds([0.0; GROUPS])
    }
}

/// One plant whose LMIs are imposed and checked, with what is asked of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vertex {
    /// Its group factors; `None` for the nominal model.
    pub factors: Option<Factors>,
    /// The plant.
    pub plant: FirstOrder,
    /// The decay rate of (9) there (1/s).
    pub decay_rate: f64,
    /// Whether the pole region (10)–(11) is imposed there.
    pub region: bool,
}

/// One vertex of the box: the factor `1 ± bound` of each group, in [`GROUP_NAMES`] order.
pub type Factors = [f64; GROUPS];

/// A relative bound in percent, without the binary noise of `0.07 * 100` (7.000000000000001).
fn percent(bound: f64) -> f64 {
    (bound * 1e11).round() / 1e9
}

impl Uncertainty {
    /// The default design's set (synth/README.md, "Robustness"): ±20 % on every
    /// group, certified with decay rate 0.05 1/s at the vertices; the pole region
    /// and the nominal decay rate are imposed on the nominal model. Certifying the
    /// region or alpha = 2 at every vertex as well is infeasible or needs gains that
    /// saturate the actuator in the paper's tests.
    pub fn default_design() -> Uncertainty {
        Uncertainty {
            decay_rate: Some(0.05),
            region: false,
            ..Uncertainty::uniform(0.2)
        }
    }

    /// The same bound on every group.
    pub fn uniform(bound: f64) -> Uncertainty {
        Uncertainty::from_bounds([bound; GROUPS])
    }

    /// From bounds in [`GROUP_NAMES`] order.
    pub fn from_bounds(b: [f64; GROUPS]) -> Uncertainty {
        Uncertainty {
            gravity: b[0],
            speed_squared: b[1],
            speed: b[2],
            input: b[3],
            decay_rate: None,
            region: true,
        }
    }

    /// What a design with this set is certified for, in words, for documentation: the
    /// box and what holds at its vertices, or that the model was taken as exact.
    /// `nominal_decay_rate` is the design's `decay_rate`.
    pub fn certified(&self, nominal_decay_rate: f64) -> String {
        if self.is_none() {
            return format!(
                "the nominal model only (no model error certified), decay rate {nominal_decay_rate} 1/s"
            );
        }
        let bounds = self.bounds();
        let groups: Vec<&str> = GROUP_NAMES
            .iter()
            .zip(bounds)
            .filter(|(_, b)| *b != 0.0)
            .map(|(name, _)| *name)
            .collect();
        let box_text = if bounds.iter().all(|&b| b == bounds[0]) {
            format!(
                "+-{} % on each of {}",
                percent(bounds[0]),
                groups.join(", ")
            )
        } else {
            GROUP_NAMES
                .iter()
                .zip(bounds)
                .filter(|(_, b)| *b != 0.0)
                .map(|(name, b)| format!("+-{} % on {name}", percent(b)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let vertex_decay = self.decay_rate.unwrap_or(nominal_decay_rate);
        let region = if self.region {
            "the pole region (10)-(11) at every vertex too"
        } else {
            "the pole region (10)-(11) on the nominal model only"
        };
        format!(
            "certified for {box_text} ({} vertices): decay rate >= {vertex_decay} 1/s at the vertices, \
             {nominal_decay_rate} 1/s on the nominal model, {region}",
            1usize << groups.len()
        )
    }

    /// The bounds in [`GROUP_NAMES`] order.
    pub fn bounds(&self) -> [f64; GROUPS] {
        [self.gravity, self.speed_squared, self.speed, self.input]
    }

    /// Whether the model is taken as exact (every bound 0).
    pub fn is_none(&self) -> bool {
        self.bounds().iter().all(|&b| b == 0.0)
    }

    /// The vertices: 2^k factor sets for the k groups with a nonzero bound (the
    /// others keep factor 1), so the nominal model alone when there is no uncertainty.
    pub fn vertices(&self) -> Vec<Factors> {
        let bounds = self.bounds();
        let uncertain: Vec<usize> = (0..GROUPS).filter(|&g| bounds[g] != 0.0).collect();
        (0..1usize << uncertain.len())
            .map(|corner| {
                let mut f = [1.0; GROUPS];
                for (bit, &g) in uncertain.iter().enumerate() {
                    let sign = if corner >> bit & 1 == 1 { 1.0 } else { -1.0 };
                    f[g] = 1.0 + sign * bounds[g];
                }
                f
            })
            .collect()
    }
}

/// The plants the LMIs are imposed on and the verification checks: the vertices
/// of `uncertainty` around `nominal`, and the nominal model itself when more is
/// asked of it than of the vertices (a larger decay rate, or the region only there;
/// otherwise it is a convex combination of the vertices and needs no LMIs of its own).
pub fn vertices(uncertainty: &Uncertainty, nominal: &FirstOrder, decay_rate: f64) -> Vec<Vertex> {
    if uncertainty.is_none() {
        return vec![Vertex {
            factors: None,
            plant: *nominal,
            decay_rate,
            region: true,
        }];
    }
    let vertex_rate = uncertainty.decay_rate.unwrap_or(decay_rate);
    let own = vertex_rate < decay_rate || !uncertainty.region;
    let nominal_vertex = own.then_some(Vertex {
        factors: None,
        plant: *nominal,
        decay_rate,
        region: true,
    });
    nominal_vertex
        .into_iter()
        .chain(uncertainty.vertices().into_iter().map(|f| Vertex {
            factors: Some(f),
            plant: perturbed(nominal, &f),
            decay_rate: vertex_rate,
            region: uncertainty.region,
        }))
        .collect()
}

/// `first_order` with each group scaled by its factor (the roll input `E` is a
/// disturbance path the design does not use, and is left as it is).
pub fn perturbed(first_order: &FirstOrder, factors: &Factors) -> FirstOrder {
    let scale = |m: [[f64; 2]; 2], f: f64| m.map(|row| row.map(|x| x * f));
    FirstOrder {
        stiffness_0: scale(first_order.stiffness_0, factors[0]),
        stiffness_2: scale(first_order.stiffness_2, factors[1]),
        damping_1: scale(first_order.damping_1, factors[2]),
        steer_input: first_order.steer_input.map(|x| x * factors[3]),
        roll_input: first_order.roll_input,
    }
}

/// A vertex for reports: `gravity ×1.2, speed_squared ×0.8, …` (groups at 1 left out).
pub fn describe(factors: &Factors) -> String {
    let parts: Vec<String> = GROUP_NAMES
        .iter()
        .zip(factors)
        .filter(|(_, &f)| f != 1.0)
        .map(|(name, f)| format!("{name} ×{f}"))
        .collect();
    if parts.is_empty() {
        "nominal".to_owned()
    } else {
        parts.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_certified_set_reads_as_the_default_design_is() {
        let text = Uncertainty::default_design().certified(2.0);
        assert_eq!(
            text,
            "certified for +-20 % on each of gravity, speed_squared, speed, input (16 vertices): \
             decay rate >= 0.05 1/s at the vertices, 2 1/s on the nominal model, the pole region \
             (10)-(11) on the nominal model only"
        );
        let two = Uncertainty::from_bounds([0.07, 0.0, 0.0, 0.1]).certified(1.0);
        assert!(
            two.starts_with("certified for +-7 % on gravity, +-10 % on input (4 vertices)"),
            "{two}"
        );
        assert!(two.contains("region (10)-(11) at every vertex"), "{two}");
        assert!(Uncertainty::default()
            .certified(2.0)
            .contains("no model error"));
    }
    use crate::plant::paper;

    #[test]
    fn vertices_cover_only_the_uncertain_groups() {
        assert_eq!(Uncertainty::default().vertices(), vec![[1.0; GROUPS]]);
        let u = Uncertainty {
            gravity: 0.2,
            input: 0.1,
            ..Uncertainty::default()
        };
        assert!(u.region && u.decay_rate.is_none());
        let v = u.vertices();
        assert_eq!(v.len(), 4);
        assert!(v.contains(&[0.8, 1.0, 1.0, 1.1]) && v.contains(&[1.2, 1.0, 1.0, 0.9]));
        assert_eq!(Uncertainty::uniform(0.2).vertices().len(), 16);
    }

    #[test]
    fn a_perturbed_plant_is_affine_in_the_factors() {
        // A(v) at the midpoint of two vertices is the midpoint of their A(v): what
        // makes LMIs at the vertices hold on the whole box.
        let (f1, f2) = ([0.8, 1.2, 0.9, 1.1], [1.2, 0.8, 1.1, 0.9]);
        let mid: Factors = std::array::from_fn(|g| (f1[g] + f2[g]) / 2.0);
        let a = |f: &Factors| perturbed(&paper::FIRST_ORDER, f).a(2.5);
        let b = |f: &Factors| perturbed(&paper::FIRST_ORDER, f).b();
        assert!((a(&mid) - (a(&f1) + a(&f2)) / 2.0).amax() < 1e-12);
        assert!((b(&mid) - (b(&f1) + b(&f2)) / 2.0).amax() < 1e-15);
        let nominal = perturbed(&paper::FIRST_ORDER, &[1.0; GROUPS]);
        assert_eq!(nominal, paper::FIRST_ORDER);
        // The gravity block scales v-independent terms only.
        let g = perturbed(&paper::FIRST_ORDER, &[1.5, 1.0, 1.0, 1.0]);
        assert_eq!(g.a(0.0)[(2, 0)], 13.67 * 1.5);
        assert_eq!(g.a(2.0)[(3, 3)], paper::FIRST_ORDER.a(2.0)[(3, 3)]);
    }

    #[test]
    fn the_nominal_model_gets_its_own_lmis_only_when_more_is_asked_of_it() {
        let fo = paper::FIRST_ORDER;
        assert_eq!(vertices(&Uncertainty::default(), &fo, 2.0).len(), 1);
        let u = Uncertainty::uniform(0.1);
        let all = vertices(&u, &fo, 2.0);
        assert_eq!(all.len(), 16);
        assert!(all
            .iter()
            .all(|v| v.factors.is_some() && v.decay_rate == 2.0 && v.region));
        let relaxed = Uncertainty {
            decay_rate: Some(0.5),
            region: false,
            ..u
        };
        let all = vertices(&relaxed, &fo, 2.0);
        assert_eq!(all.len(), 17);
        assert_eq!(
            (all[0].factors, all[0].decay_rate, all[0].region),
            (None, 2.0, true)
        );
        assert!(all[1..].iter().all(|v| v.decay_rate == 0.5 && !v.region));
    }

    #[test]
    fn descriptions_name_the_scaled_groups() {
        assert_eq!(describe(&[1.0; GROUPS]), "nominal");
        assert_eq!(describe(&[1.2, 1.0, 1.0, 0.8]), "gravity ×1.2, input ×0.8");
    }
}
