//! BicycleLPV as an FMI model: its variables and its exact step.

use fmi2::{Logger, Model, ModelError, Values};
use lpv::discretization::Discretization;
use lpv::plant;
use model_description::{
    units, Causality as C, DefaultExperiment, Initial, ModelDescription, RealRef, ScalarVariable,
    Variability as V,
};
use nalgebra::{Matrix4x2, Vector2, Vector4};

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
    vec![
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
    ]
}

/// The model description of BicycleLPV, the single source of its XML and dispatch.
pub fn description() -> ModelDescription {
    ModelDescription {
        model_name: "BicycleLPV".into(),
        description: "Riderless bicycle lateral dynamics, the speed-scheduled LPV model \
                      x' = A(v) x + B T_delta + E T_phi of Andreo, Cerone, Dzung, Regruto, \
                      eq. (2)-(4), stepped exactly (zero-order hold)"
            .into(),
        author: "riderless".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        generation_tool: concat!("riderless ", env!("CARGO_PKG_VERSION")).into(),
        model_exchange: None,
        co_simulation: fmi2::co_simulation("BicycleLPV"),
        unit_definitions: units::definitions(&[
            units::N_M,
            units::M_PER_S,
            units::RAD,
            units::RAD_PER_S,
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

/// BicycleLPV: the state lives in the output values; the model only caches the
/// discretization, which is derived data and not part of the FMU state.
#[derive(Clone, Debug, Default)]
pub struct Bicycle {
    cache: Option<Cached>,
}

impl Bicycle {
    /// The discretization for speed `v` and step `h`, recomputed only when either
    /// changes; `None` when `A(v) h` is too large to exponentiate (see
    /// [`lpv::discretization::MAX_EXPONENT_NORM`]).
    fn discretization(&mut self, v: f64, h: f64) -> Option<&Discretization> {
        let stale = !matches!(&self.cache, Some(c) if c.v == v && c.h == h);
        if stale {
            let g = Matrix4x2::from_columns(&[plant::b_matrix(), plant::e_matrix()]);
            let discretization = Discretization::checked(&plant::a_matrix(v), &g, h)?;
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
        let Some(discretization) = self.discretization(v, h) else {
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

    fn restore_state(&mut self, bytes: &[u8], _values: &Values) -> Option<()> {
        bytes.is_empty().then_some(())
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
}
