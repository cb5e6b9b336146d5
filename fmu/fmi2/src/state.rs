//! The FMI 2.0 co-simulation state machine as data: each function has the set
//! of states it may be called in, checked in one place before its body runs.

/// A state of a co-simulation instance (FMI 2.0 §4.2.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum State {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated = 0,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    InitializationMode = 1,
    /// Ready for `fmi2DoStep`.
    StepComplete = 2,
    /// An asynchronous step runs (never entered: steps are synchronous).
    StepInProgress = 3,
    /// A step was discarded.
    StepFailed = 4,
    /// A step was canceled (never entered).
    StepCanceled = 5,
    /// After `fmi2Terminate`.
    Terminated = 6,
    /// A call returned `fmi2Error`; only reset, set-state and free remain.
    Error = 7,
    /// A call returned `fmi2Fatal`; only free remains.
    Fatal = 8,
}

impl State {
    /// Every state, for tables and tests.
    pub const ALL: [State; 9] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepInProgress,
        State::StepFailed,
        State::StepCanceled,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];

    /// The standard's name of the state, for log messages.
    pub fn name(self) -> &'static str {
        match self {
            State::Instantiated => "instantiated",
            State::InitializationMode => "initializationMode",
            State::StepComplete => "stepComplete",
            State::StepInProgress => "stepInProgress",
            State::StepFailed => "stepFailed",
            State::StepCanceled => "stepCanceled",
            State::Terminated => "terminated",
            State::Error => "error",
            State::Fatal => "fatal",
        }
    }

    /// The state from its serialized number.
    pub fn from_u8(n: u8) -> Option<State> {
        State::ALL.get(usize::from(n)).copied()
    }

    const fn bit(self) -> u16 {
        1 << self as u8
    }
}

/// A set of states, as a bit mask.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct States(u16);

impl States {
    /// Whether `state` is in the set.
    pub const fn contains(self, state: State) -> bool {
        self.0 & state.bit() != 0
    }

    const fn of(states: &[State]) -> States {
        let mut bits = 0;
        let mut i = 0;
        while i < states.len() {
            bits |= states[i].bit();
            i += 1;
        }
        States(bits)
    }
}

use State::*;

const NONE: States = States(0);
const ANY_BUT_FATAL: States = States::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
/// States in which an FMU state may be saved, restored or freed, and the
/// instance reset (the standard's "all but stepInProgress and fatal").
const SETTABLE: States = States::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
/// States in which values may be read.
const READABLE: States = States::of(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
/// States in which some values may be written (which ones is decided per variable).
const WRITABLE: States = States::of(&[Instantiated, InitializationMode, StepComplete]);
const STATUS_QUERY: States = States::of(&[
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
]);

macro_rules! functions {
    ($($variant:ident => $name:literal, $states:expr;)*) => {
        /// One of the 44 FMI 2.0 functions (Model Exchange ones included).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum Function { $(
            #[doc = concat!("`", $name, "`")]
            $variant,
        )* }

        impl Function {
            /// All 44 functions.
            pub const ALL: &'static [Function] = &[$(Function::$variant),*];

            /// The C name of the function.
            pub const fn name(self) -> &'static str {
                match self { $(Function::$variant => $name),* }
            }

            /// The states in which the standard allows the call.
            pub const fn allowed_states(self) -> States {
                match self { $(Function::$variant => $states),* }
            }
        }
    };
}

functions! {
    GetTypesPlatform => "fmi2GetTypesPlatform", ANY_BUT_FATAL;
    GetVersion => "fmi2GetVersion", ANY_BUT_FATAL;
    SetDebugLogging => "fmi2SetDebugLogging", ANY_BUT_FATAL;
    Instantiate => "fmi2Instantiate", NONE;
    FreeInstance => "fmi2FreeInstance", SETTABLE;
    SetupExperiment => "fmi2SetupExperiment", States::of(&[Instantiated]);
    EnterInitializationMode => "fmi2EnterInitializationMode", States::of(&[Instantiated]);
    ExitInitializationMode => "fmi2ExitInitializationMode", States::of(&[InitializationMode]);
    Terminate => "fmi2Terminate", States::of(&[StepComplete, StepFailed]);
    Reset => "fmi2Reset", SETTABLE;
    GetReal => "fmi2GetReal", READABLE;
    GetInteger => "fmi2GetInteger", READABLE;
    GetBoolean => "fmi2GetBoolean", READABLE;
    GetString => "fmi2GetString", READABLE;
    SetReal => "fmi2SetReal", WRITABLE;
    SetInteger => "fmi2SetInteger", WRITABLE;
    SetBoolean => "fmi2SetBoolean", WRITABLE;
    SetString => "fmi2SetString", WRITABLE;
    GetFmuState => "fmi2GetFMUstate", SETTABLE;
    SetFmuState => "fmi2SetFMUstate", SETTABLE;
    FreeFmuState => "fmi2FreeFMUstate", SETTABLE;
    SerializedFmuStateSize => "fmi2SerializedFMUstateSize", SETTABLE;
    SerializeFmuState => "fmi2SerializeFMUstate", SETTABLE;
    DeSerializeFmuState => "fmi2DeSerializeFMUstate", SETTABLE;
    GetDirectionalDerivative => "fmi2GetDirectionalDerivative", READABLE;
    SetRealInputDerivatives => "fmi2SetRealInputDerivatives", WRITABLE;
    GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives", States::of(&[StepComplete, StepFailed, StepCanceled, Terminated, Error]);
    DoStep => "fmi2DoStep", States::of(&[StepComplete]);
    CancelStep => "fmi2CancelStep", States::of(&[StepInProgress]);
    GetStatus => "fmi2GetStatus", STATUS_QUERY;
    GetRealStatus => "fmi2GetRealStatus", STATUS_QUERY;
    GetIntegerStatus => "fmi2GetIntegerStatus", STATUS_QUERY;
    GetBooleanStatus => "fmi2GetBooleanStatus", STATUS_QUERY;
    GetStringStatus => "fmi2GetStringStatus", STATUS_QUERY;
    // Model Exchange: never allowed in a co-simulation instance.
    EnterEventMode => "fmi2EnterEventMode", NONE;
    NewDiscreteStates => "fmi2NewDiscreteStates", NONE;
    EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode", NONE;
    CompletedIntegratorStep => "fmi2CompletedIntegratorStep", NONE;
    SetTime => "fmi2SetTime", NONE;
    SetContinuousStates => "fmi2SetContinuousStates", NONE;
    GetDerivatives => "fmi2GetDerivatives", NONE;
    GetEventIndicators => "fmi2GetEventIndicators", NONE;
    GetContinuousStates => "fmi2GetContinuousStates", NONE;
    GetNominalsOfContinuousStates => "fmi2GetNominalsOfContinuousStates", NONE;
}

impl Function {
    /// Whether the function belongs to the Model Exchange interface only.
    pub fn is_model_exchange_only(self) -> bool {
        matches!(
            self,
            Function::EnterEventMode
                | Function::NewDiscreteStates
                | Function::EnterContinuousTimeMode
                | Function::CompletedIntegratorStep
                | Function::SetTime
                | Function::SetContinuousStates
                | Function::GetDerivatives
                | Function::GetEventIndicators
                | Function::GetContinuousStates
                | Function::GetNominalsOfContinuousStates
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn there_are_44_distinct_functions() {
        let mut names: Vec<&str> = Function::ALL.iter().map(|f| f.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 44);
        assert_eq!(
            Function::ALL
                .iter()
                .filter(|f| f.is_model_exchange_only())
                .count(),
            10
        );
    }

    #[test]
    fn do_step_only_from_step_complete_and_nothing_but_free_after_fatal() {
        for state in State::ALL {
            assert_eq!(
                Function::DoStep.allowed_states().contains(state),
                state == StepComplete
            );
            if state == Fatal {
                assert!(Function::ALL
                    .iter()
                    .all(|f| !f.allowed_states().contains(state)));
            }
        }
    }

    #[test]
    fn error_state_allows_reset_and_set_fmu_state_but_not_stepping() {
        assert!(Function::Reset.allowed_states().contains(Error));
        assert!(Function::SetFmuState.allowed_states().contains(Error));
        assert!(Function::FreeInstance.allowed_states().contains(Error));
        assert!(!Function::Terminate.allowed_states().contains(Error));
        assert!(!Function::SetReal.allowed_states().contains(Error));
    }

    #[test]
    fn state_numbers_round_trip() {
        for state in State::ALL {
            assert_eq!(State::from_u8(state as u8), Some(state));
        }
        assert_eq!(State::from_u8(9), None);
    }
}
