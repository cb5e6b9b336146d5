//! BicycleLPV as an FMI model: its variables and its exact step.

use fmi2::{Logger, Model, ModelError, Values};
use lpv::bicycle::{parameter_name, Canonical, FirstOrder, MATRICES};
use lpv::discretization::Discretization;
use model_description::{
    units, Causality as C, DefaultExperiment, Initial, ModelDescription, RealRef, ScalarVariable,
    Variability as V,
};
use nalgebra::{Matrix2, Matrix4x2, Vector2, Vector4};

/// The bicycle this binary was built for (see `build.rs`).
mod packaged {
    include!(concat!(env!("OUT_DIR"), "/packaged_bicycle.rs"));
}

/// The bicycle this binary was built for: its parameters' start values.
pub fn packaged_bicycle() -> lpv::Bicycle {
    lpv::Bicycle {
        name: packaged::NAME.to_owned(),
        canonical: packaged::CANONICAL,
        first_order: packaged::FIRST_ORDER,
    }
}

/// Value references of the Real variables (the variable table below is the
/// single declaration; these name its rows).
pub mod vr {
    use model_description::RealRef;

    /// Input: steer torque `T_delta` (N.m).
    pub const T_DELTA: RealRef = RealRef::new(0);
    /// Input: roll disturbance torque `T_phi` (N.m).
    pub const T_PHI: RealRef = RealRef::new(1);
    /// Input: forward speed `v` (m/s).
    pub const V: RealRef = RealRef::new(2);
    /// Output/state: roll angle `phi` (rad).
    pub const PHI: RealRef = RealRef::new(3);
    /// Output/state: steer angle `delta` (rad).
    pub const DELTA: RealRef = RealRef::new(4);
    /// Output/state: roll rate `phi_dot` (rad/s).
    pub const PHI_DOT: RealRef = RealRef::new(5);
    /// Output/state: steer rate `delta_dot` (rad/s).
    pub const DELTA_DOT: RealRef = RealRef::new(6);
    /// The state `x = [phi, delta, phi_dot, delta_dot]` of eq. (2), in order.
    pub const STATE: [RealRef; 4] = [PHI, DELTA, PHI_DOT, DELTA_DOT];
    /// The inputs `u = [T_delta, T_phi]`, in the order of the columns of `[B E]`.
    pub const TORQUES: [RealRef; 2] = [T_DELTA, T_PHI];
    /// The first of the canonical matrices' 16 entries ([`lpv::bicycle::MATRICES`] order,
    /// each row by row); gravity `g` follows them.
    const FIRST_MATRIX_ENTRY: u32 = 7;
    /// Parameter: entry `(i, j)` (0-based) of canonical matrix `k` of [`super::MATRICES`].
    pub const fn matrix_entry(k: usize, i: usize, j: usize) -> RealRef {
        RealRef::new(FIRST_MATRIX_ENTRY + (4 * k + 2 * i + j) as u32)
    }
    /// Parameter: gravity `g` (m/s²).
    pub const G: RealRef = RealRef::new(FIRST_MATRIX_ENTRY + 16);
}

/// The packaged value of canonical matrix `k`'s entry `(i, j)`.
fn packaged_entry(k: usize, i: usize, j: usize) -> f64 {
    let c = &packaged::CANONICAL;
    [&c.m, &c.c1, &c.k0, &c.k2][k][(i, j)]
}

/// The bicycle the parameters describe, in both forms.
fn bicycle_of(values: &Values) -> Result<(Canonical, FirstOrder), ModelError> {
    for k in 0..4 {
        for (i, j) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            let value = values[vr::matrix_entry(k, i, j)];
            if !value.is_finite() {
                return Err(ModelError::error(format!(
                    "parameter {} = {value} is not a finite number",
                    parameter_name(k, i, j)
                )));
            }
        }
    }
    let matrix = |k: usize| {
        let e = |i, j| values[vr::matrix_entry(k, i, j)];
        Matrix2::new(e(0, 0), e(0, 1), e(1, 0), e(1, 1))
    };
    let canonical = Canonical {
        m: matrix(0),
        c1: matrix(1),
        k0: matrix(2),
        k2: matrix(3),
        g: values[vr::G],
    };
    // The packaged bicycle keeps its own first-order form: for the paper's bicycle
    // that is the printed A(v), B, which the canonical round trip reproduces only
    // to about 1e-13.
    if canonical == packaged::CANONICAL {
        return Ok((canonical, packaged::FIRST_ORDER));
    }
    let first_order = canonical.first_order().map_err(|e| {
        ModelError::error(format!(
            "the parameters M_11 ... K2_22, g do not describe a bicycle: {e} (M must be symmetric, M_12 = M_21, and positive definite)"
        ))
    })?;
    Ok((canonical, first_order))
}

/// The variables, in `ModelVariables` order.
fn variables() -> Vec<ScalarVariable> {
    let input = |name: &str, vr: RealRef, unit: &str, start: f64, what: &str| {
        ScalarVariable::real(name, vr)
            .causality(C::Input)
            .variability(V::Continuous)
            .start_real(start)
            .unit(unit, None)
            .description(what)
    };
    // States are outputs with initial=exact so that importers set the initial
    // state through them; no output depends directly on an input.
    let state = |name: &str, vr: RealRef, unit: &str, display: &str, what: &str| {
        ScalarVariable::real(name, vr)
            .causality(C::Output)
            .variability(V::Continuous)
            .initial(Initial::Exact)
            .start_real(0.0)
            .unit(unit, Some(display))
            .depends_on(&[])
            .description(what)
    };
    // The bicycle's canonical matrices: fixed, so that an importer can change the
    // bicycle before initialization without rebuilding the FMU.
    let parameter = |name: &str, vr: RealRef, unit: &str, start: f64, what: &str| {
        ScalarVariable::real(name, vr)
            .causality(C::Parameter)
            .variability(V::Fixed)
            .start_real(start)
            .unit(unit, None)
            .description(what)
    };
    let mut variables = vec![
        input(
            "T_delta",
            vr::T_DELTA,
            "N.m",
            0.0,
            "Steer torque applied on the handlebar axis",
        ),
        input(
            "T_phi",
            vr::T_PHI,
            "N.m",
            0.0,
            "Roll torque disturbance on the rear frame",
        ),
        input(
            "v",
            vr::V,
            "m/s",
            2.0,
            "Forward speed, the scheduling parameter of A(v)",
        ),
        state("phi", vr::PHI, "rad", "deg", "Roll angle"),
        state("delta", vr::DELTA, "rad", "deg", "Steer angle"),
        state("phi_dot", vr::PHI_DOT, "rad/s", "deg/s", "Roll rate"),
        state("delta_dot", vr::DELTA_DOT, "rad/s", "deg/s", "Steer rate"),
    ];
    for (k, (matrix, unit, what)) in MATRICES.iter().enumerate() {
        for (i, j) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            variables.push(parameter(
                &parameter_name(k, i, j),
                vr::matrix_entry(k, i, j),
                unit,
                packaged_entry(k, i, j),
                &format!(
                    "Canonical {what} {matrix}, row {} ({}), column {} ({})",
                    i + 1,
                    ["phi", "delta"][i],
                    j + 1,
                    ["phi", "delta"][j]
                ),
            ));
        }
    }
    variables.push(parameter(
        "g",
        vr::G,
        "m/s2",
        packaged::CANONICAL.g,
        "Gravity, the factor of K0",
    ));
    variables
}

/// The model description of BicycleLPV, the single source of its XML and dispatch.
pub fn description() -> ModelDescription {
    ModelDescription {
        model_name: "BicycleLPV".into(),
        description: format!(
            "Riderless bicycle lateral dynamics, the speed-scheduled LPV model \
             x' = A(v) x + B T_delta + E T_phi of Andreo, Cerone, Dzung, Regruto, \
             eq. (2)-(4), stepped exactly (zero-order hold); the linearized Whipple \
             model M q'' + v C1 q' + (g K0 + v^2 K2) q = f with the canonical matrices \
             as parameters (packaged bicycle: {})",
            packaged::NAME
        ),
        author: "riderless".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        generation_tool: concat!("riderless ", env!("CARGO_PKG_VERSION")).into(),
        co_simulation: fmi2::co_simulation("BicycleLPV"),
        unit_definitions: units::definitions(&[
            units::N_M,
            units::M_PER_S,
            units::RAD,
            units::RAD_PER_S,
            units::KG_M2,
            units::KG_M,
            units::KG,
            units::M_PER_S2,
        ]),
        log_categories: fmi2::log_categories(),
        default_experiment: Some(DefaultExperiment {
            start_time: 0.0,
            stop_time: 5.0,
            step_size: 0.01,
        }),
        variables: variables(),
    }
}

/// The discretization in use and the (speed, step) it was computed for.
#[derive(Clone, Debug)]
struct Cached {
    v: f64,
    h: f64,
    discretization: Discretization,
}

/// BicycleLPV: the state lives in the output values; the model keeps the
/// first-order form of the bicycle its parameters describe and caches the
/// discretization, both derived data and not part of the FMU state.
#[derive(Clone, Debug)]
pub struct Bicycle {
    /// `None` after restoring an FMU state whose parameters describe no bicycle
    /// (possible only before initialization checked them): stepping then fails.
    first_order: Option<FirstOrder>,
    cache: Option<Cached>,
}

impl Default for Bicycle {
    fn default() -> Self {
        Bicycle {
            first_order: Some(packaged::FIRST_ORDER),
            cache: None,
        }
    }
}

impl Bicycle {
    /// Steps with `first_order` from now on; the cached discretization was for another.
    fn set_first_order(&mut self, first_order: Option<FirstOrder>) {
        if first_order != self.first_order {
            self.first_order = first_order;
            self.cache = None;
        }
    }

    /// The discretization of `plant` (the model's own) for speed `v` and step `h`,
    /// recomputed only when either changes; `None` when `A(v) h` is too large to exponentiate (see
    /// [`lpv::discretization::MAX_EXPONENT_NORM`]).
    fn discretization(&mut self, plant: &FirstOrder, v: f64, h: f64) -> Option<&Discretization> {
        let stale = !matches!(&self.cache, Some(c) if c.v == v && c.h == h);
        if stale {
            let g = Matrix4x2::from_columns(&[plant.b(), plant.e()]);
            let discretization = Discretization::checked(&plant.a(v), &g, h)?;
            self.cache = Some(Cached {
                v,
                h,
                discretization,
            });
        }
        self.cache.as_ref().map(|c| &c.discretization)
    }
}

impl Model for Bicycle {
    fmi2::model_info!(description());

    fn new(_values: &Values) -> Self {
        Bicycle::default()
    }

    fn exit_initialization(
        &mut self,
        values: &mut Values,
        _time: f64,
        _log: &Logger,
    ) -> Result<(), ModelError> {
        let (_, first_order) = bicycle_of(values)?;
        self.set_first_order(Some(first_order));
        Ok(())
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        time: f64,
        h: f64,
        _: &Logger,
    ) -> Result<(), ModelError> {
        let x = Vector4::from(values.group(vr::STATE));
        let u = Vector2::from(values.group(vr::TORQUES));
        let v = values[vr::V];
        let plant = match self.first_order {
            Some(plant) => plant,
            None => {
                return Err(bicycle_of(values).err().unwrap_or_else(|| {
                    ModelError::error("the bicycle's parameters changed after initialization")
                }))
            }
        };
        let Some(discretization) = self.discretization(&plant, v, h) else {
            return Err(ModelError::error(format!(
                "cannot step from t = {time} with v = {v} and h = {h}: the matrix A(v)·h is beyond what the exact discretization can compute (1-norm above {:e})",
                lpv::discretization::MAX_EXPONENT_NORM
            )));
        };
        let next = discretization.step(&x, &u);
        if !next.iter().all(|x| x.is_finite()) {
            return Err(ModelError::error(format!(
                "the state left the finite numbers at t = {time} (v = {v}, h = {h}, T_delta = {}, T_phi = {}); it is left at its previous value",
                u[0], u[1]
            )));
        }
        values.set_group(vr::STATE, next.into());
        Ok(())
    }

    fn save_state(&self, _out: &mut Vec<u8>) {}

    fn restore_state(&mut self, bytes: &[u8], values: &Values) -> Option<()> {
        if !bytes.is_empty() {
            return None;
        }
        // The parameters come back with the values. Before initialization they may
        // be half set (M_12 changed, M_21 not yet): exitInitializationMode checks
        // them; a state saved after it holds checked ones.
        self.set_first_order(bicycle_of(values).ok().map(|(_, f)| f));
        Some(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi2::{Fmi2Status, Instance, State};

    fn initialized() -> Box<Instance<Bicycle>> {
        let mut i = Instance::<Bicycle>::standalone("test").unwrap();
        assert_eq!(i.enter_initialization_mode(), Fmi2Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Fmi2Status::Ok);
        i
    }

    #[test]
    fn a_step_too_large_to_discretize_fails_instead_of_hanging() {
        // Found by the deserialize fuzz target (an FMU state with v = -2.04e40);
        // fmi2SetReal accepts the same speed, and doStep then never returned.
        let mut i = initialized();
        assert_eq!(
            i.set_real(&[vr::V.number()], &[-2.0416942015256308e40]),
            Fmi2Status::Ok
        );
        assert_eq!(i.do_step(0.0, 0.01), Fmi2Status::Error);
        assert_eq!((i.state(), i.time()), (State::Error, 0.0));
        let mut x = [f64::NAN; 4];
        let states = vr::STATE.map(RealRef::number);
        assert_eq!(i.get_real(&states, &mut x), Fmi2Status::Ok);
        assert_eq!(x, [0.0; 4], "the state is left at its previous value");
        // A huge step at an ordinary speed fails the same way.
        let mut i = initialized();
        assert_eq!(i.do_step(0.0, 1e300), Fmi2Status::Error);
        assert_eq!(i.state(), State::Error);
    }

    fn states(i: &mut Instance<Bicycle>) -> [f64; 4] {
        let mut x = [f64::NAN; 4];
        assert_eq!(
            i.get_real(&vr::STATE.map(RealRef::number), &mut x),
            Fmi2Status::Ok
        );
        x
    }

    /// Sets every canonical parameter to `bicycle`'s matrices.
    fn set_bicycle(i: &mut Instance<Bicycle>, c: &Canonical) {
        let mut refs = Vec::new();
        let mut values = Vec::new();
        for (k, m) in [&c.m, &c.c1, &c.k0, &c.k2].into_iter().enumerate() {
            for (r, col) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                refs.push(vr::matrix_entry(k, r, col).number());
                values.push(m[(r, col)]);
            }
        }
        refs.push(vr::G.number());
        values.push(c.g);
        assert_eq!(i.set_real(&refs, &values), Fmi2Status::Ok);
    }

    /// Steps from roll 0.05 rad at `v` for `n` steps of `h`.
    fn run(i: &mut Instance<Bicycle>, v: f64, h: f64, n: usize) -> [f64; 4] {
        assert_eq!(i.set_real(&[vr::V.number()], &[v]), Fmi2Status::Ok);
        for k in 0..n {
            assert_eq!(i.do_step(k as f64 * h, h), Fmi2Status::Ok);
        }
        states(i)
    }

    fn exact(bicycle: &FirstOrder, v: f64, h: f64, n: usize) -> [f64; 4] {
        let g = Matrix4x2::from_columns(&[bicycle.b(), bicycle.e()]);
        let d = Discretization::new(&bicycle.a(v), &g, h);
        let mut x = Vector4::new(0.05, 0.0, 0.0, 0.0);
        for _ in 0..n {
            x = d.step(&x, &Vector2::zeros());
        }
        x.into()
    }

    fn instantiated_at_roll() -> Box<Instance<Bicycle>> {
        let mut i = Instance::<Bicycle>::standalone("test").unwrap();
        assert_eq!(i.set_real(&[vr::PHI.number()], &[0.05]), Fmi2Status::Ok);
        i
    }

    #[test]
    fn the_packaged_bicycle_steps_with_its_own_first_order_form_bit_for_bit() {
        // The default build packages the paper's bicycle: its printed A(v), B,
        // not the canonical round trip (which differs in the last digits).
        let mut i = instantiated_at_roll();
        assert_eq!(i.enter_initialization_mode(), Fmi2Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Fmi2Status::Ok);
        let x = run(&mut i, 2.0, 0.01, 100);
        assert_eq!(x, exact(&packaged::FIRST_ORDER, 2.0, 0.01, 100));
        assert_eq!(packaged_bicycle().first_order, packaged::FIRST_ORDER);
    }

    #[test]
    fn another_bicycle_set_through_the_parameters_is_the_one_stepped() {
        let benchmark = lpv::Bicycle::benchmark().unwrap();
        let mut i = instantiated_at_roll();
        set_bicycle(&mut i, &benchmark.canonical);
        assert_eq!(i.enter_initialization_mode(), Fmi2Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Fmi2Status::Ok);
        // 5 m/s: the benchmark is self-stable there (weave 4.29, capsize 6.02 m/s).
        let x = run(&mut i, 5.0, 0.01, 200);
        assert_eq!(x, exact(&benchmark.first_order, 5.0, 0.01, 200));
        assert!(x[0].abs() < 0.05, "self-stable at 5 m/s: phi = {}", x[0]);
        // Reset goes back to the packaged bicycle.
        assert_eq!(i.reset(), Fmi2Status::Ok);
        assert_eq!(i.set_real(&[vr::PHI.number()], &[0.05]), Fmi2Status::Ok);
        assert_eq!(i.enter_initialization_mode(), Fmi2Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Fmi2Status::Ok);
        assert_eq!(
            run(&mut i, 5.0, 0.01, 10),
            exact(&packaged::FIRST_ORDER, 5.0, 0.01, 10)
        );
    }

    fn start_values() -> Values {
        let info = Bicycle::info().as_ref().unwrap();
        Values::start(&info.description, &info.table)
    }

    #[test]
    fn parameters_that_describe_no_bicycle_are_refused_at_initialization() {
        let mut i = instantiated_at_roll();
        // M_12 changed without M_21: M is no longer symmetric.
        let m12 = vr::matrix_entry(0, 0, 1).number();
        assert_eq!(
            i.set_real(&[m12], &[packaged_entry(0, 0, 1) + 0.5]),
            Fmi2Status::Ok
        );
        assert_eq!(i.enter_initialization_mode(), Fmi2Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Fmi2Status::Error);

        let mut values = start_values();
        values[vr::matrix_entry(3, 1, 0)] = f64::NAN;
        let e = bicycle_of(&values).unwrap_err();
        assert!(e.message.contains("K2_21 = NaN"), "{}", e.message);
        let mut values = start_values();
        values[vr::matrix_entry(0, 1, 1)] = -1.0;
        let e = bicycle_of(&values).unwrap_err();
        assert!(e.message.contains("mass matrix M"), "{}", e.message);
    }

    #[test]
    fn an_fmu_state_brings_its_bicycle_back() {
        let benchmark = lpv::Bicycle::benchmark().unwrap();
        let mut i = instantiated_at_roll();
        set_bicycle(&mut i, &benchmark.canonical);
        assert_eq!(i.enter_initialization_mode(), Fmi2Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Fmi2Status::Ok);
        let mut slot = None;
        assert_eq!(i.get_fmu_state(Some(&mut slot)), Fmi2Status::Ok);
        let mut other = instantiated_at_roll();
        assert_eq!(other.enter_initialization_mode(), Fmi2Status::Ok);
        assert_eq!(other.exit_initialization_mode(), Fmi2Status::Ok);
        let x = run(&mut i, 5.0, 0.01, 50);
        assert_eq!(i.set_fmu_state(slot), Fmi2Status::Ok);
        assert_eq!(run(&mut i, 5.0, 0.01, 50), x);
        assert_eq!(x, exact(&benchmark.first_order, 5.0, 0.01, 50));
    }
}
