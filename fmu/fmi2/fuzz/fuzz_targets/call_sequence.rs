//! Random sequences of FMI calls with random arguments on one BicycleLPV
//! instance, co-simulation or Model Exchange, through the safe `fmi2::Instance` API (the C layer above it only
//! converts pointers and catches panics).
//!
//! After every call:
//! - nothing panicked, and the status is not `fmi2Fatal` (the C layer would
//!   turn a panic into `fmi2Fatal`: either is a finding);
//! - a refused call (`fmi2Error`) left the instance's FMU state bit-identical,
//!   except that a failure inside the model may only switch the state to *error*;
//! - every Real value and the time are finite numbers;
//! - time moved only forwards, and only in `fmi2DoStep`, except through
//!   reset, setup (which follows a reset) and restoring an FMU state;
//! - a refused call also left the instance's saved FMU states as they were;
//! - what was set is what is read back; what was saved restores and
//!   serializes bit-exactly; a corrupted or truncated serialized state is refused.
//!
//! FMU states are saved, restored, serialized and freed through the same
//! `Instance` methods the C functions call, handles included.
//!
//! At the end the instance must still reset and run normally.
#![no_main]
// Covers the code written here. The entry point `fuzz_target!` expands to
// (libfuzzer-sys's `#[no_mangle] extern "C"` functions) is not checked: rustc
// does not report `unsafe_code` inside another crate's macro.
#![forbid(unsafe_code)]

use arbitrary::Arbitrary;
use bicycle::Bicycle;
use fmi2::snapshot::Snapshot;
use fmi2::{Fmi2Status, FmuStateHandle, Instance, State};
use fmi2_fuzz::{assert_recovers_after_reset, bytes, free, info, instance_for, serialized};
use libfuzzer_sys::fuzz_target;

/// The values that break careless numerical or bookkeeping code.
const SPECIAL: [f64; 16] = [
    0.0,
    -0.0,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MAX,
    f64::MIN,
    f64::MIN_POSITIVE,
    5e-324,
    1e-300,
    1e300,
    -1e300,
    1e155,
    1e10,
    -1e10,
    f64::EPSILON,
];

/// A Real argument: mostly values an importer might send, sometimes any bits.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Real {
    /// `k / 4`: ordinary values, exact in binary, of either sign; small so that
    /// two of them (a time offset and a step) are often of the same size.
    Small(i8),
    /// `m · 10^e`: every order of magnitude from 1e-128 to 1e127 equally likely,
    /// where random bits would hit most of them only rarely.
    Scaled(i8, i8),
    /// One of [`SPECIAL`].
    Special(u8),
    /// Any 64 bits (NaN payloads, subnormals, huge exponents).
    Bits(u64),
}

impl Real {
    fn get(self) -> f64 {
        match self {
            Real::Small(k) => f64::from(k) / 4.0,
            Real::Scaled(m, e) => f64::from(m) * 10f64.powi(i32::from(e)),
            Real::Special(i) => SPECIAL[usize::from(i) % SPECIAL.len()],
            Real::Bits(b) => f64::from_bits(b),
        }
    }
}

/// A value reference: one that exists (when the type has any) or any number.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Vr {
    Valid(u8),
    Any(u32),
}

impl Vr {
    fn get(self, count: usize) -> u32 {
        match self {
            Vr::Valid(i) if count > 0 => (usize::from(i) % count) as u32,
            Vr::Valid(i) => u32::from(i),
            Vr::Any(vr) => vr,
        }
    }
}

/// `currentCommunicationPoint`: the instance's time, near it, or anything.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Time {
    Now,
    NowPlus(Real),
    At(Real),
}

#[derive(Arbitrary, Debug)]
enum Call {
    SetDebugLogging {
        on: bool,
        categories: Vec<String>,
    },
    SetupExperiment {
        start: Real,
        stop: Option<Real>,
    },
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal(Vec<Vr>),
    GetInteger(Vec<Vr>),
    GetBoolean(Vec<Vr>),
    GetString(Vec<Vr>),
    SetReal(Vec<(Vr, Real)>),
    SetInteger(Vec<(Vr, i32)>),
    SetBoolean(Vec<(Vr, bool)>),
    SetString(Vec<(Vr, Option<String>)>),
    DoStep {
        time: Time,
        step: Real,
    },
    /// `fmi2GetFMUstate` into a new handle (at most [`SLOTS`] are kept, the oldest freed).
    GetFmuState,
    /// `fmi2SetFMUstate` from a saved slot.
    SetFmuState(u8),
    /// Deserialize a saved slot's bytes with one byte XOR-ed with `xor`.
    DeserializeCorrupted {
        slot: u8,
        at: u16,
        xor: u8,
    },
    /// Deserialize a saved slot's bytes cut to `len` bytes, into that same slot.
    DeserializeTruncated {
        slot: u8,
        len: u16,
    },
    // Model Exchange (refused by a co-simulation instance).
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime(Real),
    SetContinuousStates(Vec<Real>),
    /// `fmi2GetContinuousStates` into an array of this length.
    GetContinuousStates(u8),
    GetDerivatives(u8),
    GetNominalsOfContinuousStates(u8),
    GetEventIndicators(u8),
}

/// Where the sequence starts: most interesting calls need an initialized
/// instance, which would otherwise cost the fuzzer three well-chosen calls.
#[derive(Arbitrary, Debug)]
enum Start {
    Instantiated,
    Initialized { start: Real, stop: Option<Real> },
}

#[derive(Arbitrary, Debug)]
struct Input {
    /// Instantiated for Model Exchange rather than co-simulation.
    model_exchange: bool,
    start: Start,
    calls: Vec<Call>,
}

const SLOTS: usize = 4;
const MAX_CALLS: usize = 64;

fuzz_target!(|input: Input| {
    let mut calls = match input.start {
        Start::Instantiated => vec![],
        Start::Initialized { start, stop } => vec![
            Call::SetupExperiment { start, stop },
            Call::EnterInitializationMode,
            Call::ExitInitializationMode,
        ],
    };
    calls.extend(input.calls.into_iter().take(MAX_CALLS));
    let mut instance = instance_for(if input.model_exchange {
        fmi2::abi::FMI2_MODEL_EXCHANGE
    } else {
        fmi2::abi::FMI2_CO_SIMULATION
    });
    let mut saved: Vec<FmuStateHandle> = Vec::new();
    for call in &calls {
        let before = instance.snapshot();
        let states_before = instance.saved_fmu_states();
        let status = apply(&mut instance, &mut saved, call);
        check(&instance, &before, call, status);
        if status == Fmi2Status::Error {
            assert_eq!(
                instance.saved_fmu_states(),
                states_before,
                "the refused {call:?} added or freed an FMU state"
            );
        }
    }
    assert_recovers_after_reset(&mut instance);
});

/// Makes the call, checking what only the call itself can know (values read
/// back, round trips); returns its status.
fn apply(
    instance: &mut Instance<Bicycle>,
    saved: &mut Vec<FmuStateHandle>,
    call: &Call,
) -> Fmi2Status {
    let table = &info().table;
    match call {
        Call::SetDebugLogging { on, categories } => {
            instance.set_debug_logging(*on, categories.iter().map(String::as_str))
        }
        Call::SetupExperiment { start, stop } => {
            instance.setup_experiment(start.get(), stop.map(Real::get))
        }
        Call::EnterInitializationMode => instance.enter_initialization_mode(),
        Call::ExitInitializationMode => instance.exit_initialization_mode(),
        Call::Terminate => instance.terminate(),
        Call::Reset => instance.reset(),
        Call::GetReal(vrs) => {
            let vrs: Vec<u32> = vrs.iter().map(|v| v.get(table.real.len())).collect();
            let mut out = vec![f64::NAN; vrs.len()];
            let status = instance.get_real(&vrs, &mut out);
            if status == Fmi2Status::Ok {
                let snapshot = instance.snapshot();
                let stored = snapshot.values.reals();
                for (vr, x) in vrs.iter().zip(&out) {
                    assert_eq!(x.to_bits(), stored[*vr as usize].to_bits());
                }
            }
            status
        }
        Call::GetInteger(vrs) => {
            let vrs: Vec<u32> = vrs.iter().map(|v| v.get(table.integer.len())).collect();
            instance.get_integer(&vrs, &mut vec![0; vrs.len()])
        }
        Call::GetBoolean(vrs) => {
            let vrs: Vec<u32> = vrs.iter().map(|v| v.get(table.boolean.len())).collect();
            instance.get_boolean(&vrs, &mut vec![false; vrs.len()])
        }
        Call::GetString(vrs) => {
            let vrs: Vec<u32> = vrs.iter().map(|v| v.get(table.string.len())).collect();
            match instance.get_string(&vrs) {
                Ok(strings) => {
                    assert_eq!(strings.len(), vrs.len());
                    Fmi2Status::Ok
                }
                Err(status) => status,
            }
        }
        Call::SetReal(pairs) => {
            let vrs: Vec<u32> = pairs.iter().map(|(v, _)| v.get(table.real.len())).collect();
            let values: Vec<f64> = pairs.iter().map(|(_, x)| x.get()).collect();
            let status = instance.set_real(&vrs, &values);
            if status == Fmi2Status::Ok {
                // The last write to a value reference wins.
                let snapshot = instance.snapshot();
                let stored = snapshot.values.reals();
                for (i, vr) in vrs.iter().enumerate() {
                    if !vrs[i + 1..].contains(vr) {
                        assert_eq!(stored[*vr as usize].to_bits(), values[i].to_bits());
                    }
                }
            }
            status
        }
        Call::SetInteger(pairs) => {
            let vrs: Vec<u32> = pairs
                .iter()
                .map(|(v, _)| v.get(table.integer.len()))
                .collect();
            let values: Vec<i32> = pairs.iter().map(|(_, x)| *x).collect();
            instance.set_integer(&vrs, &values)
        }
        Call::SetBoolean(pairs) => {
            let vrs: Vec<u32> = pairs
                .iter()
                .map(|(v, _)| v.get(table.boolean.len()))
                .collect();
            let values: Vec<bool> = pairs.iter().map(|(_, x)| *x).collect();
            instance.set_boolean(&vrs, &values)
        }
        Call::SetString(pairs) => {
            let vrs: Vec<u32> = pairs
                .iter()
                .map(|(v, _)| v.get(table.string.len()))
                .collect();
            let values: Vec<Option<&str>> = pairs.iter().map(|(_, s)| s.as_deref()).collect();
            instance.set_string(&vrs, &values)
        }
        Call::DoStep { time, step } => {
            let now = instance.time();
            let t = match time {
                Time::Now => now,
                Time::NowPlus(dt) => now + dt.get(),
                Time::At(t) => t.get(),
            };
            instance.do_step(t, step.get())
        }
        Call::GetFmuState => {
            let mut slot = None;
            let status = instance.get_fmu_state(Some(&mut slot));
            let Some(handle) = slot else {
                assert_ne!(status, Fmi2Status::Ok, "fmi2GetFMUstate gave no handle");
                return status;
            };
            // Every state an instance can save must serialize and come back bit-exactly.
            let saved_bytes = serialized(instance, handle);
            assert_eq!(saved_bytes, bytes(&instance.snapshot()));
            let mut back = None;
            let n = saved_bytes.len();
            match instance.deserialize_fmu_state(Some(&saved_bytes), n, Some(&mut back)) {
                Fmi2Status::Ok => {}
                status => panic!(
                    "a saved state (state {:?}, time {}) does not deserialize: {status:?}",
                    instance.state(),
                    instance.time()
                ),
            }
            let Some(back) = back else {
                panic!("fmi2DeSerializeFMUstate gave no handle");
            };
            assert_eq!(serialized(instance, back), saved_bytes);
            free(instance, back);
            if saved.len() == SLOTS {
                let oldest = saved.remove(0);
                free(instance, oldest);
            }
            saved.push(handle);
            status
        }
        Call::SetFmuState(slot) => {
            let Some(handle) = pick(saved, *slot) else {
                return Fmi2Status::Ok;
            };
            let expected = serialized(instance, handle);
            let status = instance.set_fmu_state(Some(handle));
            if status == Fmi2Status::Ok {
                assert_eq!(bytes(&instance.snapshot()), expected);
            }
            status
        }
        Call::DeserializeCorrupted { slot, at, xor } => {
            let Some(handle) = pick(saved, *slot) else {
                return Fmi2Status::Ok;
            };
            let original = serialized(instance, handle);
            let mut corrupted = original.clone();
            let at = usize::from(*at) % corrupted.len();
            corrupted[at] ^= xor;
            let mut back = None;
            let n = corrupted.len();
            let status = instance.deserialize_fmu_state(Some(&corrupted), n, Some(&mut back));
            match back {
                // FNV-1a changes with any single changed byte, so only xor 0 passes.
                Some(back) => {
                    assert_eq!(*xor, 0, "byte {at} ^ {xor:#04x} was not detected");
                    assert_eq!(serialized(instance, back), original);
                    free(instance, back);
                }
                None => assert_eq!(status, Fmi2Status::Error),
            }
            status
        }
        Call::EnterEventMode => instance.enter_event_mode(),
        Call::NewDiscreteStates => {
            let mut info = fmi2::abi::Fmi2EventInfo::default();
            let status = instance.new_discrete_states(Some(&mut info));
            if status == Fmi2Status::Ok {
                assert_eq!(info.new_discrete_states_needed, 0, "no discrete states");
            }
            status
        }
        Call::EnterContinuousTimeMode => instance.enter_continuous_time_mode(),
        Call::CompletedIntegratorStep => match instance.completed_integrator_step() {
            Ok(flags) => {
                assert_eq!(flags, (false, false), "no events, no termination");
                Fmi2Status::Ok
            }
            Err(status) => status,
        },
        Call::SetTime(t) => instance.set_time(t.get()),
        Call::SetContinuousStates(x) => {
            let x: Vec<f64> = x.iter().map(|r| r.get()).collect();
            let status = instance.set_continuous_states(&x);
            if status == Fmi2Status::Ok {
                let mut back = vec![0.0; x.len()];
                assert_eq!(instance.get_continuous_states(&mut back), Fmi2Status::Ok);
                assert_eq!(
                    back.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    "the states set are the states read"
                );
            }
            status
        }
        Call::GetContinuousStates(n) => {
            instance.get_continuous_states(&mut vec![0.0; usize::from(*n)])
        }
        Call::GetDerivatives(n) => {
            let mut dx = vec![0.0; usize::from(*n)];
            let status = instance.get_derivatives(&mut dx);
            if status == Fmi2Status::Ok {
                assert!(dx.iter().all(|d| d.is_finite()), "derivatives {dx:?}");
            }
            status
        }
        Call::GetNominalsOfContinuousStates(n) => {
            instance.get_nominals_of_continuous_states(&mut vec![0.0; usize::from(*n)])
        }
        Call::GetEventIndicators(n) => {
            instance.get_event_indicators(&mut vec![0.0; usize::from(*n)])
        }
        Call::DeserializeTruncated { slot, len } => {
            let Some(handle) = pick(saved, *slot) else {
                return Fmi2Status::Ok;
            };
            let original = serialized(instance, handle);
            let len = usize::from(*len) % (original.len() + 1);
            let mut into = Some(handle);
            let status =
                instance.deserialize_fmu_state(Some(&original[..len]), len, Some(&mut into));
            assert_eq!(
                into,
                Some(handle),
                "deserializing into a state changed its handle"
            );
            if status == Fmi2Status::Ok {
                assert_eq!(
                    len,
                    original.len(),
                    "a state cut to {len} bytes was accepted"
                );
            }
            // Accepted (whole) or refused, the state under the handle is unchanged.
            assert_eq!(serialized(instance, handle), original);
            status
        }
    }
}

fn pick(saved: &[FmuStateHandle], slot: u8) -> Option<FmuStateHandle> {
    (!saved.is_empty()).then(|| saved[usize::from(slot) % saved.len()])
}

/// The invariants every call must keep, whatever it was and however it ended.
fn check(instance: &Instance<Bicycle>, before: &Snapshot, call: &Call, status: Fmi2Status) {
    let after = instance.snapshot();
    assert!(
        matches!(
            status,
            Fmi2Status::Ok | Fmi2Status::Warning | Fmi2Status::Error
        ),
        "{call:?} returned {status:?}"
    );
    assert_ne!(
        instance.state(),
        State::Fatal,
        "{call:?} made the instance fatal"
    );
    assert!(
        after.time.is_finite(),
        "{call:?} left time at {}",
        after.time
    );
    // Finite inputs may still overflow x' = A(v) x + B T_delta + E T_phi (T_delta =
    // -1.8e308, found by this target): only the der(...) variables may then leave the
    // finite numbers, and fmi2GetDerivatives refuses to hand them out.
    let derivatives = &info().derivatives;
    let non_finite: Vec<usize> = (0..after.values.reals().len())
        .filter(|&vr| !after.values.reals()[vr].is_finite())
        .collect();
    assert!(
        non_finite
            .iter()
            .all(|&vr| derivatives.contains(&(vr as u32))),
        "{call:?} left a non-finite Real: {:?}",
        after.values.reals()
    );
    if !non_finite.is_empty() && instance.state() == State::ContinuousTimeMode {
        assert_eq!(
            instance.get_derivatives(&mut [0.0; 4]),
            Fmi2Status::Error,
            "non-finite derivatives handed out"
        );
    }

    if status == Fmi2Status::Error {
        let model_failed = matches!(call, Call::DoStep { .. } | Call::ExitInitializationMode)
            && after.state == State::Error;
        let mut expected = before.clone();
        if model_failed {
            expected.state = State::Error;
        }
        assert_eq!(
            bytes(&after),
            bytes(&expected),
            "the refused {call:?} changed the instance"
        );
        return;
    }

    match call {
        Call::DoStep { step, .. } => assert!(
            after.time >= before.time,
            "doStep(h = {}) moved time backwards from {} to {}",
            step.get(),
            before.time,
            after.time
        ),
        // An integrator may set any time, also back to retry a step.
        Call::Reset | Call::SetupExperiment { .. } | Call::SetFmuState(_) | Call::SetTime(_) => {}
        _ => assert_eq!(
            after.time.to_bits(),
            before.time.to_bits(),
            "{call:?} changed the time"
        ),
    }
    let reads_only = matches!(
        call,
        Call::GetReal(_)
            | Call::GetInteger(_)
            | Call::GetBoolean(_)
            | Call::GetString(_)
            | Call::GetFmuState
            | Call::DeserializeCorrupted { .. }
            | Call::DeserializeTruncated { .. }
            | Call::SetDebugLogging { .. }
            | Call::NewDiscreteStates
            | Call::CompletedIntegratorStep
            | Call::GetContinuousStates(_)
            | Call::GetDerivatives(_)
            | Call::GetNominalsOfContinuousStates(_)
            | Call::GetEventIndicators(_)
    );
    if reads_only {
        assert_eq!(
            bytes(&after),
            bytes(before),
            "{call:?} changed the instance"
        );
    }
}
