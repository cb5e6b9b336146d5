//! BicycleLPV as an FMI model: its variables and its exact step.

use fmi2::{Logger, Model, ModelError, Values};
use lpv::discretization::Discretization;
use lpv::plant;
use model_description::{
    units, Causality as C, DefaultExperiment, DependencyKind as D, Initial, ModelDescription,
    RealRef, ScalarVariable, Variability as V,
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
    /// Parameter: initial roll angle `phi_0` (rad).
    pub const PHI_0: RealRef = RealRef::new(7);
    /// Parameter: initial steer angle `delta_0` (rad).
    pub const DELTA_0: RealRef = RealRef::new(8);
    /// Parameter: initial roll rate `phi_dot_0` (rad/s).
    pub const PHI_DOT_0: RealRef = RealRef::new(9);
    /// Parameter: initial steer rate `delta_dot_0` (rad/s).
    pub const DELTA_DOT_0: RealRef = RealRef::new(10);
    /// The initial state `x(0)`, in the order of [`STATE`].
    pub const INITIAL_STATE: [RealRef; 4] = [PHI_0, DELTA_0, PHI_DOT_0, DELTA_DOT_0];
    /// Model Exchange: `der(phi)` (rad/s).
    pub const DER_PHI: RealRef = RealRef::new(11);
    /// Model Exchange: `der(delta)` (rad/s).
    pub const DER_DELTA: RealRef = RealRef::new(12);
    /// Model Exchange: `der(phi_dot)` (rad/s2).
    pub const DER_PHI_DOT: RealRef = RealRef::new(13);
    /// Model Exchange: `der(delta_dot)` (rad/s2).
    pub const DER_DELTA_DOT: RealRef = RealRef::new(14);
    /// `x'`, in the order of [`STATE`].
    pub const DERIVATIVES: [RealRef; 4] = [DER_PHI, DER_DELTA, DER_PHI_DOT, DER_DELTA_DOT];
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
    // States are outputs calculated from the initial-state parameters: importers
    // that set only inputs and parameters (libcosim, the FMU Compliance Checker,
    // fmucontainer) can choose x(0). No output depends directly on an input.
    let state = |name: &str, vr: RealRef, unit: &str, display: &str, what: &str| {
        ScalarVariable::real(name, vr)
            .causality(C::Output)
            .variability(V::Continuous)
            .initial(Initial::Calculated)
            .unit(unit, Some(display))
            .depends_on(&[])
            .description(what)
    };
    let initial = |name: &str, vr: RealRef, unit: &str, display: &str, what: &str| {
        ScalarVariable::real(name, vr)
            .causality(C::Parameter)
            .variability(V::Fixed)
            .start_real(0.0)
            .unit(unit, Some(display))
            .description(what)
    };
    // Model Exchange: x' = A(v) x + B T_delta + E T_phi, linear in x with
    // coefficients that depend on v, constant ones on the torques.
    let derivative = |state: &str, vr: RealRef, unit: &str| {
        let x = ["phi", "delta", "phi_dot", "delta_dot"].map(|n| (n, D::Dependent));
        let u = [
            ("T_delta", D::Constant),
            ("T_phi", D::Constant),
            ("v", D::Dependent),
        ];
        ScalarVariable::real(&format!("der({state})"), vr)
            .causality(C::Local)
            .variability(V::Continuous)
            .initial(Initial::Calculated)
            .unit(unit, None)
            .derivative_of(state)
            .depends_on(&[x.as_slice(), &u].concat())
            .description(&format!(
                "Time derivative of {state}, A(v) x + B T_delta + E T_phi"
            ))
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
            "Forward speed, the scheduling parameter of A(v); the model is a linearization for forward riding",
        )
        .range(Some(plant::SPEED_RANGE.0), Some(plant::SPEED_RANGE.1)),
        state("phi", vr::PHI, "rad", "deg", "Roll angle"),
        state("delta", vr::DELTA, "rad", "deg", "Steer angle"),
        state("phi_dot", vr::PHI_DOT, "rad/s", "deg/s", "Roll rate"),
        state("delta_dot", vr::DELTA_DOT, "rad/s", "deg/s", "Steer rate"),
        initial("phi_0", vr::PHI_0, "rad", "deg", "Initial roll angle phi(0)"),
        initial("delta_0", vr::DELTA_0, "rad", "deg", "Initial steer angle delta(0)"),
        initial("phi_dot_0", vr::PHI_DOT_0, "rad/s", "deg/s", "Initial roll rate phi_dot(0)"),
        initial("delta_dot_0", vr::DELTA_DOT_0, "rad/s", "deg/s", "Initial steer rate delta_dot(0)"),
        derivative("phi", vr::DER_PHI, "rad/s"),
        derivative("delta", vr::DER_DELTA, "rad/s"),
        derivative("phi_dot", vr::DER_PHI_DOT, "rad/s2"),
        derivative("delta_dot", vr::DER_DELTA_DOT, "rad/s2"),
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
        model_exchange: Some(fmi2::model_exchange("BicycleLPV")),
        co_simulation: fmi2::co_simulation("BicycleLPV"),
        unit_definitions: units::definitions(&[
            units::N_M,
            units::M_PER_S,
            units::RAD,
            units::RAD_PER_S,
            units::RAD_PER_S2,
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

    fn calculate_initial(&mut self, values: &mut Values) {
        values.set_group(vr::STATE, values.group(vr::INITIAL_STATE));
    }

    fn derivatives(&mut self, values: &mut Values) {
        let x = Vector4::from(values.group(vr::STATE));
        let dx = plant::a_matrix(values[vr::V]) * x
            + plant::b_matrix() * values[vr::T_DELTA]
            + plant::e_matrix() * values[vr::T_PHI];
        values.set_group(vr::DERIVATIVES, dx.into());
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

    fn model_exchange() -> Box<Instance<Bicycle>> {
        Instance::<Bicycle>::standalone_model_exchange("me").unwrap()
    }

    #[test]
    fn model_exchange_runs_the_integrators_loop_on_the_derivatives_of_eq_2() {
        let mut i = model_exchange();
        let x0 = [0.02, -0.01, 0.1, 0.0];
        assert_eq!(
            i.set_real(&vr::INITIAL_STATE.map(RealRef::number), &x0),
            Fmi2Status::Ok
        );
        assert_eq!(i.set_real(&[vr::V.number()], &[3.0]), Fmi2Status::Ok);
        assert_eq!(i.enter_initialization_mode(), Fmi2Status::Ok);
        let mut x = [0.0; 4];
        assert_eq!(i.get_continuous_states(&mut x), Fmi2Status::Ok);
        assert_eq!(
            x, x0,
            "the states in initialization mode, from the parameters"
        );
        assert_eq!(i.exit_initialization_mode(), Fmi2Status::Ok);
        assert_eq!(i.state(), State::EventMode);
        let mut info = fmi2::abi::Fmi2EventInfo::default();
        assert_eq!(i.new_discrete_states(Some(&mut info)), Fmi2Status::Ok);
        assert_eq!(info.new_discrete_states_needed, 0);
        // Continuous states are set in continuous-time mode only.
        assert_eq!(i.set_continuous_states(&x0), Fmi2Status::Error);
        assert_eq!(i.enter_continuous_time_mode(), Fmi2Status::Ok);
        assert_eq!(i.set_time(0.5), Fmi2Status::Ok);
        let x1 = [0.1, 0.2, -0.3, 0.4];
        assert_eq!(i.set_continuous_states(&x1), Fmi2Status::Ok);
        assert_eq!(i.set_real(&[vr::T_DELTA.number()], &[0.5]), Fmi2Status::Ok);
        let mut dx = [0.0; 4];
        assert_eq!(i.get_derivatives(&mut dx), Fmi2Status::Ok);
        let expected = plant::a_matrix(3.0) * Vector4::from(x1) + plant::b_matrix() * 0.5;
        assert_eq!(
            Vector4::from(dx),
            expected,
            "x' = A(v) x + B T_delta + E T_phi"
        );
        let mut der = [0.0; 4];
        assert_eq!(
            i.get_real(&vr::DERIVATIVES.map(RealRef::number), &mut der),
            Fmi2Status::Ok
        );
        assert_eq!(der, dx, "the der(...) variables read the same");
        assert_eq!(i.completed_integrator_step(), Ok((false, false)));
        // Bad input: wrong lengths, non-finite states, co-simulation calls, event indicators.
        assert_eq!(i.set_continuous_states(&x1[..3]), Fmi2Status::Error);
        assert_eq!(i.get_derivatives(&mut dx[..2]), Fmi2Status::Error);
        assert_eq!(
            i.set_continuous_states(&[f64::NAN, 0.0, 0.0, 0.0]),
            Fmi2Status::Error
        );
        assert_eq!(i.set_time(f64::INFINITY), Fmi2Status::Error);
        assert_eq!(i.get_event_indicators(&mut []), Fmi2Status::Ok);
        assert_eq!(i.get_event_indicators(&mut [0.0]), Fmi2Status::Error);
        assert_eq!(i.do_step(0.5, 0.01), Fmi2Status::Error);
        assert_eq!(
            i.state(),
            State::ContinuousTimeMode,
            "refusals change nothing"
        );
        assert_eq!(i.get_continuous_states(&mut x), Fmi2Status::Ok);
        assert_eq!(x, x1);
        let mut nominal = [0.0; 4];
        assert_eq!(
            i.get_nominals_of_continuous_states(&mut nominal),
            Fmi2Status::Ok
        );
        assert_eq!(nominal, [1.0; 4]);
        assert_eq!(i.enter_event_mode(), Fmi2Status::Ok);
        assert_eq!(i.terminate(), Fmi2Status::Ok);
    }

    #[test]
    fn an_fmu_state_saved_in_continuous_time_mode_restores_there() {
        let mut i = model_exchange();
        assert_eq!(i.enter_initialization_mode(), Fmi2Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Fmi2Status::Ok);
        assert_eq!(i.enter_continuous_time_mode(), Fmi2Status::Ok);
        let x1 = [0.1, 0.2, -0.3, 0.4];
        assert_eq!(i.set_continuous_states(&x1), Fmi2Status::Ok);
        let mut slot = None;
        assert_eq!(i.get_fmu_state(Some(&mut slot)), Fmi2Status::Ok);
        assert_eq!(i.set_continuous_states(&[0.0; 4]), Fmi2Status::Ok);
        assert_eq!(i.enter_event_mode(), Fmi2Status::Ok);
        assert_eq!(i.set_fmu_state(slot), Fmi2Status::Ok);
        assert_eq!(i.state(), State::ContinuousTimeMode);
        let (mut x, mut dx) = ([0.0; 4], [0.0; 4]);
        assert_eq!(i.get_continuous_states(&mut x), Fmi2Status::Ok);
        assert_eq!(i.get_derivatives(&mut dx), Fmi2Status::Ok);
        assert_eq!(x, x1);
        assert_eq!(Vector4::from(dx), plant::a_matrix(2.0) * Vector4::from(x1));
        // A co-simulation instance refuses a state from continuous-time mode.
        let mut cs = initialized();
        let mut bytes_slot = None;
        let mut size = 0;
        assert_eq!(
            i.serialized_fmu_state_size(slot, Some(&mut size)),
            Fmi2Status::Ok
        );
        let mut bytes = vec![0; size];
        assert_eq!(
            i.serialize_fmu_state(slot, Some(&mut bytes), size),
            Fmi2Status::Ok
        );
        assert_eq!(
            cs.deserialize_fmu_state(Some(&bytes), size, Some(&mut bytes_slot)),
            Fmi2Status::Ok
        );
        assert_eq!(cs.set_fmu_state(bytes_slot), Fmi2Status::Error);
        assert_eq!(cs.state(), State::StepComplete);
    }

    #[test]
    fn the_initial_state_is_set_through_its_parameters_and_seen_in_initialization() {
        let mut i = Instance::<Bicycle>::standalone("test").unwrap();
        let x0 = [0.1, -0.2, 0.3, -0.4];
        let params = vr::INITIAL_STATE.map(RealRef::number);
        let states = vr::STATE.map(RealRef::number);
        assert_eq!(
            i.set_real(&states[..1], &[0.5]),
            Fmi2Status::Error,
            "outputs are calculated"
        );
        assert_eq!(i.set_real(&params, &x0), Fmi2Status::Ok);
        assert_eq!(i.enter_initialization_mode(), Fmi2Status::Ok);
        let mut x = [f64::NAN; 4];
        assert_eq!(i.get_real(&states, &mut x), Fmi2Status::Ok);
        assert_eq!(x, x0, "calculated on entering initialization mode");
        assert_eq!(i.set_real(&params[..1], &[0.7]), Fmi2Status::Ok);
        assert_eq!(i.get_real(&states[..1], &mut x[..1]), Fmi2Status::Ok);
        assert_eq!(x[0], 0.7, "and after each set in it");
        assert_eq!(i.exit_initialization_mode(), Fmi2Status::Ok);
        assert_eq!(i.set_real(&params[..1], &[0.0]), Fmi2Status::Error, "fixed");
    }

    #[test]
    fn speeds_outside_the_declared_range_are_refused_at_the_set() {
        let mut i = initialized();
        for v in [-0.5, 10.5] {
            assert_eq!(i.set_real(&[vr::V.number()], &[v]), Fmi2Status::Error);
        }
        for v in [0.0, 10.0] {
            assert_eq!(i.set_real(&[vr::V.number()], &[v]), Fmi2Status::Ok);
            assert_eq!(i.do_step(i.time(), 0.01), Fmi2Status::Ok);
        }
    }

    #[test]
    fn a_step_too_large_to_discretize_fails_instead_of_hanging() {
        // Found by the deserialize fuzz target (an FMU state with v = -2.04e40);
        // fmi2SetReal accepted the same speed then, and doStep never returned. Now
        // the speed is refused at the set, with the declared range.
        let mut i = initialized();
        assert_eq!(
            i.set_real(&[vr::V.number()], &[-2.0416942015256308e40]),
            Fmi2Status::Error
        );
        assert_eq!(i.state(), State::StepComplete);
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
