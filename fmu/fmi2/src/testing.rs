//! A small model for the layer's own tests: `y' = k·g·u` with parameters of
//! every kind, so that each rule of the layer has something to act on.

use crate::abi::Fmi2CallbackFunctions;
use crate::{Instance, InstantiateArgs, Logger, Model, ModelError, Values};
use model_description::{
    BooleanRef, Causality as C, Initial, IntegerRef, ModelDescription, RealRef, ScalarVariable,
    StringRef, Variability as V,
};

pub(crate) const U: RealRef = RealRef::new(0);
pub(crate) const Y: RealRef = RealRef::new(1);
pub(crate) const K: RealRef = RealRef::new(2);
pub(crate) const G: RealRef = RealRef::new(3);
pub(crate) const N: IntegerRef = IntegerRef::new(0);
pub(crate) const ON: BooleanRef = BooleanRef::new(0);
pub(crate) const LABEL: StringRef = StringRef::new(0);

/// An input that makes the step panic: it stands for a bug in a model, so that
/// catching panics at the C boundary can be tested.
pub(crate) const PANICKING_U: f64 = 13.0;

pub(crate) fn description(identifier: &str) -> ModelDescription {
    ModelDescription {
        model_name: identifier.into(),
        description: "test integrator".into(),
        author: String::new(),
        version: "0".into(),
        generation_tool: "tests".into(),
        model_exchange: None,
        co_simulation: crate::co_simulation(identifier),
        unit_definitions: vec![],
        log_categories: crate::log_categories(),
        default_experiment: None,
        variables: vec![
            ScalarVariable::real("u", U)
                .causality(C::Input)
                .start_real(0.0),
            ScalarVariable::real("y", Y)
                .causality(C::Output)
                .initial(Initial::Exact)
                .start_real(0.0)
                .depends_on(&[]),
            ScalarVariable::real("k", K)
                .causality(C::Parameter)
                .variability(V::Fixed)
                .start_real(1.0)
                .range(Some(0.0), Some(10.0)),
            ScalarVariable::real("g", G)
                .causality(C::Parameter)
                .variability(V::Tunable)
                .start_real(1.0),
            ScalarVariable::integer("n", N)
                .causality(C::Parameter)
                .variability(V::Fixed)
                .start_integer(3),
            ScalarVariable::boolean("on", ON)
                .causality(C::Parameter)
                .variability(V::Tunable)
                .start_boolean(true),
            ScalarVariable::string("label", LABEL)
                .causality(C::Parameter)
                .variability(V::Fixed)
                .start_string("hello"),
        ],
    }
}

/// The integrator; counts its steps as its own (serialized) state.
#[derive(Debug)]
pub(crate) struct Integrator {
    pub(crate) steps: u64,
}

impl Model for Integrator {
    crate::model_info!(description("Integrator"));

    fn new(_: &Values) -> Self {
        Integrator { steps: 0 }
    }

    fn do_step(
        &mut self,
        values: &mut Values,
        _: f64,
        h: f64,
        _: &Logger,
    ) -> Result<(), ModelError> {
        if !values[ON] {
            return Ok(());
        }
        if values[U] == PANICKING_U {
            panic!("the test model panics for u = {PANICKING_U}");
        }
        let next = values[Y] + values[K] * values[G] * values[U] * h;
        if !next.is_finite() {
            return Err(ModelError::error("y overflowed"));
        }
        values[Y] = next;
        self.steps += 1;
        Ok(())
    }

    fn save_state(&self, out: &mut Vec<u8>) {
        out.extend(self.steps.to_le_bytes());
    }

    fn restore_state(&mut self, bytes: &[u8], _: &Values) -> Option<()> {
        self.steps = u64::from_le_bytes(bytes.try_into().ok()?);
        Some(())
    }
}

/// Callbacks with no logger: messages are read from the logger's test capture.
pub(crate) fn callbacks() -> Fmi2CallbackFunctions {
    Fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    }
}

/// A fresh instance of `M` with the right GUID.
pub(crate) fn instance<M: Model>() -> Box<Instance<M>> {
    let guid = M::info().map(|i| i.guid.clone()).unwrap_or_default();
    let args = InstantiateArgs {
        instance_name: Some("test"),
        fmu_type: crate::abi::FMI2_CO_SIMULATION,
        guid: Some(&guid),
        resource_location: Some("file:///tmp/with%20space"),
        callbacks: Some(callbacks()),
        logging_on: false,
    };
    match Instance::<M>::instantiate(args) {
        Some(i) => i,
        None => panic!("instantiate failed"),
    }
}

/// The last message logged on `inst`.
pub(crate) fn last_message<M: Model>(inst: &Instance<M>) -> String {
    inst.log
        .captured
        .borrow()
        .last()
        .map(|m| m.2.clone())
        .unwrap_or_default()
}

/// The serialized bytes of the state `handle` names, as an importer obtains them.
pub(crate) fn serialized<M: Model>(
    inst: &Instance<M>,
    handle: Option<crate::FmuStateHandle>,
) -> Vec<u8> {
    let mut size = 0;
    assert_eq!(
        inst.serialized_fmu_state_size(handle, Some(&mut size)),
        crate::Fmi2Status::Ok
    );
    let mut bytes = vec![0; size];
    assert_eq!(
        inst.serialize_fmu_state(handle, Some(&mut bytes), size),
        crate::Fmi2Status::Ok
    );
    bytes
}
