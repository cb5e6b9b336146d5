//! The C boundary, and the only module with `unsafe`.
//!
//! Each function checks its pointers, turns raw arguments into safe Rust values,
//! calls [`Instance`], and maps the result to a status. Every one catches panics:
//! a panic that crossed into the importer would abort its process.
//!
//! The functions are `unsafe fn`: their callers must uphold the FMI 2.0 calling
//! contract (pointers valid for the lengths given, a component obtained from
//! `fmi2Instantiate` and not yet freed). [`export_fmi2!`](crate::export_fmi2)
//! turns them into the 44 `extern "C"` symbols of one model.

use crate::abi::*;
use crate::instance::{Instance, InstantiateArgs, INSTANCE_MAGIC};
use crate::logging::Logger;
use crate::model::Model;
use crate::snapshot::Snapshot;
use crate::state::{Function, State};
use std::ffi::{c_char, c_int, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

impl Logger {
    /// Calls the importer's logger with format `"%s"` so that a `%` in a message
    /// is never interpreted.
    pub(crate) fn emit(&self, status: Fmi2Status, category: &CStr, message: &CStr) {
        let Some(callbacks) = self.callbacks else {
            return;
        };
        let Some(logger) = callbacks.logger else {
            return;
        };
        // SAFETY: `logger` is the importer's fmi2CallbackLogger (non-NULL, checked
        // above); every pointer passed is a NUL-terminated string alive for the call,
        // and the one variadic argument matches the "%s" format.
        unsafe {
            logger(
                callbacks.component_environment,
                self.instance_name.as_ptr(),
                status,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }
}

/// Converts a C string, NULL to `None`; invalid UTF-8 is replaced, not trusted.
///
/// # Safety
/// `s` is NULL or a NUL-terminated string valid for reads.
unsafe fn c_str<'a>(s: *const c_char) -> Option<std::borrow::Cow<'a, str>> {
    if s.is_null() {
        return None;
    }
    // SAFETY: non-NULL, and the caller guarantees a NUL-terminated string.
    Some(unsafe { CStr::from_ptr(s) }.to_string_lossy())
}

/// A slice from a C array; NULL with `n > 0` is `None`, `n == 0` is always empty.
///
/// # Safety
/// `p` is NULL or valid for `n` reads of `T`.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY: non-NULL and, by the caller's contract, valid for `n` elements.
    Some(unsafe { std::slice::from_raw_parts(p, n) })
}

/// A mutable slice from a C array, as [`slice`].
///
/// # Safety
/// `p` is NULL or valid for `n` writes of `T`, not aliased.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY: non-NULL and, by the caller's contract, valid and unaliased for `n` elements.
    Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// The instance behind a component, if it is one of ours and alive.
///
/// # Safety
/// `c` is NULL or a pointer returned by this model's `fmi2Instantiate` not yet freed.
unsafe fn instance<'a, M: Model>(c: Fmi2Component) -> Option<&'a mut Instance<M>> {
    if c.is_null() {
        return None;
    }
    // SAFETY: by the contract `c` came from `Box::into_raw` in `instantiate` and is
    // alive; the magic is a best-effort guard against stale or foreign pointers.
    let inst = unsafe { &mut *c.cast::<Instance<M>>() };
    (inst.magic == INSTANCE_MAGIC).then_some(inst)
}

/// Runs `body` on the instance behind `c` with panics caught: a panic makes the
/// instance fatal and returns `fmi2Fatal`.
///
/// # Safety
/// As [`instance`].
unsafe fn guard<M: Model>(
    c: Fmi2Component,
    f: Function,
    body: impl FnOnce(&mut Instance<M>) -> Fmi2Status,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    let Some(inst) = (unsafe { instance::<M>(c) }) else {
        return Fmi2Status::Error; // no instance, so no logger to explain it to
    };
    let inst_ptr: *mut Instance<M> = inst;
    match catch_unwind(AssertUnwindSafe(|| body(inst))) {
        Ok(status) => status,
        Err(payload) => {
            let why = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_owned());
            // SAFETY: the borrow given to `body` ended with the unwind; the instance
            // memory itself is still alive.
            let inst = unsafe { &mut *inst_ptr };
            inst.state = State::Fatal;
            inst.log.log(
                Fmi2Status::Fatal,
                crate::logging::Category::Fatal,
                &format!(
                    "{}: internal error, the instance is unusable: {why}",
                    f.name()
                ),
            );
            Fmi2Status::Fatal
        }
    }
}

/// Catches a panic in a function that has no instance to report to.
fn guard_plain<T>(fallback: T, body: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(body)).unwrap_or(fallback)
}

fn null_array(inst: &Instance<impl Model>, f: Function, what: &str, n: usize) -> Fmi2Status {
    inst.refuse(f, &format!("{what} is NULL but its length is {n}"))
}

/// `fmi2GetTypesPlatform`.
pub fn get_types_platform() -> *const c_char {
    TYPES_PLATFORM.as_ptr()
}

/// `fmi2GetVersion`.
pub fn get_version() -> *const c_char {
    VERSION.as_ptr()
}

/// `fmi2Instantiate`.
///
/// # Safety
/// String arguments are NULL or NUL-terminated; `functions` is NULL or points to
/// an `fmi2CallbackFunctions`.
pub unsafe fn instantiate<M: Model>(
    instance_name: Fmi2String,
    fmu_type: Fmi2Type,
    guid: Fmi2String,
    resource_location: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    guard_plain(std::ptr::null_mut(), || {
        // SAFETY: the caller's contract on each string.
        let (name, guid, resources) =
            unsafe { (c_str(instance_name), c_str(guid), c_str(resource_location)) };
        // SAFETY: NULL or a valid struct, copied so the importer's memory is not kept.
        let callbacks = unsafe { functions.as_ref() }.copied();
        let args = InstantiateArgs {
            instance_name: name.as_deref(),
            fmu_type,
            guid: guid.as_deref(),
            resource_location: resources.as_deref(),
            callbacks,
            logging_on: logging_on != FMI2_FALSE,
        };
        Instance::<M>::instantiate(args).map_or(std::ptr::null_mut(), |b| Box::into_raw(b).cast())
    })
}

/// `fmi2FreeInstance`: frees in any state (a leak would be worse than the standard's strictness).
///
/// # Safety
/// As [`instance`].
pub unsafe fn free_instance<M: Model>(c: Fmi2Component) {
    guard_plain((), || {
        // SAFETY: forwarded contract.
        if let Some(inst) = unsafe { instance::<M>(c) } {
            inst.magic = 0;
            // SAFETY: `c` came from `Box::into_raw` and is freed exactly once: the
            // magic was cleared, so a second free is refused above.
            drop(unsafe { Box::from_raw(c.cast::<Instance<M>>()) });
        }
    });
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// `categories` is NULL or valid for `n` C strings.
pub unsafe fn set_debug_logging<M: Model>(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n: usize,
    categories: *const Fmi2String,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, Function::SetDebugLogging, |inst| {
            let f = Function::SetDebugLogging;
            let Some(raw) = slice(categories, n) else {
                return null_array(inst, f, "categories", n);
            };
            let mut names = Vec::with_capacity(n);
            for &p in raw {
                match c_str(p) {
                    Some(s) => names.push(s.into_owned()),
                    None => return inst.refuse(f, "a category name is NULL"),
                }
            }
            inst.set_debug_logging(logging_on != FMI2_FALSE, names.iter().map(String::as_str))
        })
    }
}

/// `fmi2SetupExperiment`.
///
/// # Safety
/// As [`instance`].
pub unsafe fn setup_experiment<M: Model>(
    c: Fmi2Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: f64,
    start: f64,
    stop_defined: Fmi2Boolean,
    stop: f64,
) -> Fmi2Status {
    let stop = (stop_defined != FMI2_FALSE).then_some(stop);
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, Function::SetupExperiment, |i| {
            i.setup_experiment(start, stop)
        })
    }
}

/// `fmi2EnterInitializationMode`.
///
/// # Safety
/// As [`instance`].
pub unsafe fn enter_initialization_mode<M: Model>(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, Function::EnterInitializationMode, |i| {
            i.enter_initialization_mode()
        })
    }
}

/// `fmi2ExitInitializationMode`.
///
/// # Safety
/// As [`instance`].
pub unsafe fn exit_initialization_mode<M: Model>(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, Function::ExitInitializationMode, |i| {
            i.exit_initialization_mode()
        })
    }
}

/// `fmi2Terminate`.
///
/// # Safety
/// As [`instance`].
pub unsafe fn terminate<M: Model>(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { guard::<M>(c, Function::Terminate, |i| i.terminate()) }
}

/// `fmi2Reset`.
///
/// # Safety
/// As [`instance`].
pub unsafe fn reset<M: Model>(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { guard::<M>(c, Function::Reset, |i| i.reset()) }
}

/// `fmi2GetReal`.
///
/// # Safety
/// `vr` and `value` are NULL or valid for `n` elements.
pub unsafe fn get_real<M: Model>(
    c: Fmi2Component,
    vr: *const u32,
    n: usize,
    value: *mut f64,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, Function::GetReal, |inst| {
            match (slice(vr, n), slice_mut(value, n)) {
                (Some(vr), Some(out)) => inst.get_real(vr, out),
                _ => null_array(inst, Function::GetReal, "vr or value", n),
            }
        })
    }
}

/// `fmi2GetInteger`.
///
/// # Safety
/// `vr` and `value` are NULL or valid for `n` elements.
pub unsafe fn get_integer<M: Model>(
    c: Fmi2Component,
    vr: *const u32,
    n: usize,
    value: *mut c_int,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, Function::GetInteger, |inst| {
            match (slice(vr, n), slice_mut(value, n)) {
                (Some(vr), Some(out)) => inst.get_integer(vr, out),
                _ => null_array(inst, Function::GetInteger, "vr or value", n),
            }
        })
    }
}

/// `fmi2GetBoolean`.
///
/// # Safety
/// `vr` and `value` are NULL or valid for `n` elements.
pub unsafe fn get_boolean<M: Model>(
    c: Fmi2Component,
    vr: *const u32,
    n: usize,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, Function::GetBoolean, |inst| {
            match (slice(vr, n), slice_mut(value, n)) {
                (Some(vr), Some(out)) => {
                    let mut flags = vec![false; n];
                    let status = inst.get_boolean(vr, &mut flags);
                    if status == Fmi2Status::Ok {
                        for (o, b) in out.iter_mut().zip(flags) {
                            *o = if b { FMI2_TRUE } else { FMI2_FALSE };
                        }
                    }
                    status
                }
                _ => null_array(inst, Function::GetBoolean, "vr or value", n),
            }
        })
    }
}

/// `fmi2GetString`: the pointers stay valid until the next call on the instance.
///
/// # Safety
/// `vr` and `value` are NULL or valid for `n` elements.
pub unsafe fn get_string<M: Model>(
    c: Fmi2Component,
    vr: *const u32,
    n: usize,
    value: *mut Fmi2String,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, Function::GetString, |inst| {
            match (slice(vr, n), slice_mut(value, n)) {
                (Some(vr), Some(out)) => match inst.get_string(vr) {
                    Ok(strings) => {
                        for (o, s) in out.iter_mut().zip(strings) {
                            *o = s.as_ptr();
                        }
                        Fmi2Status::Ok
                    }
                    Err(status) => status,
                },
                _ => null_array(inst, Function::GetString, "vr or value", n),
            }
        })
    }
}

/// `fmi2SetReal`.
///
/// # Safety
/// `vr` and `value` are NULL or valid for `n` elements.
pub unsafe fn set_real<M: Model>(
    c: Fmi2Component,
    vr: *const u32,
    n: usize,
    value: *const f64,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, Function::SetReal, |inst| {
            match (slice(vr, n), slice(value, n)) {
                (Some(vr), Some(v)) => inst.set_real(vr, v),
                _ => null_array(inst, Function::SetReal, "vr or value", n),
            }
        })
    }
}

/// `fmi2SetInteger`.
///
/// # Safety
/// `vr` and `value` are NULL or valid for `n` elements.
pub unsafe fn set_integer<M: Model>(
    c: Fmi2Component,
    vr: *const u32,
    n: usize,
    value: *const c_int,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, Function::SetInteger, |inst| {
            match (slice(vr, n), slice(value, n)) {
                (Some(vr), Some(v)) => inst.set_integer(vr, v),
                _ => null_array(inst, Function::SetInteger, "vr or value", n),
            }
        })
    }
}

/// `fmi2SetBoolean`.
///
/// # Safety
/// `vr` and `value` are NULL or valid for `n` elements.
pub unsafe fn set_boolean<M: Model>(
    c: Fmi2Component,
    vr: *const u32,
    n: usize,
    value: *const Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, Function::SetBoolean, |inst| {
            match (slice(vr, n), slice(value, n)) {
                (Some(vr), Some(v)) => {
                    let flags: Vec<bool> = v.iter().map(|&b| b != FMI2_FALSE).collect();
                    inst.set_boolean(vr, &flags)
                }
                _ => null_array(inst, Function::SetBoolean, "vr or value", n),
            }
        })
    }
}

/// `fmi2SetString`.
///
/// # Safety
/// `vr` and `value` are NULL or valid for `n` elements; each string NULL or NUL-terminated.
pub unsafe fn set_string<M: Model>(
    c: Fmi2Component,
    vr: *const u32,
    n: usize,
    value: *const Fmi2String,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, Function::SetString, |inst| {
            match (slice(vr, n), slice(value, n)) {
                (Some(vr), Some(v)) => {
                    let owned: Vec<Option<String>> = v
                        .iter()
                        .map(|&p| c_str(p).map(|s| s.into_owned()))
                        .collect();
                    let borrowed: Vec<Option<&str>> = owned.iter().map(|s| s.as_deref()).collect();
                    inst.set_string(vr, &borrowed)
                }
                _ => null_array(inst, Function::SetString, "vr or value", n),
            }
        })
    }
}

/// A saved FMU state behind an `fmi2FMUstate` handle.
struct StateBox {
    magic: u64,
    snapshot: Snapshot,
}

const STATE_MAGIC: u64 = 0x5244_4c53_5354_4154; // "RDLSSTAT"

/// # Safety
/// `s` is NULL or a handle from this library's `fmi2GetFMUstate`, not yet freed.
unsafe fn state_box<'a>(s: Fmi2FmuState) -> Option<&'a mut StateBox> {
    if s.is_null() {
        return None;
    }
    // SAFETY: by the contract `s` came from `Box::into_raw` of a `StateBox`.
    let b = unsafe { &mut *s.cast::<StateBox>() };
    (b.magic == STATE_MAGIC).then_some(b)
}

fn into_handle(snapshot: Snapshot) -> Fmi2FmuState {
    Box::into_raw(Box::new(StateBox {
        magic: STATE_MAGIC,
        snapshot,
    }))
    .cast()
}

/// `fmi2GetFMUstate`: a new handle, or the given one overwritten.
///
/// # Safety
/// `state` is NULL or valid for one read and write; `*state` NULL or a live handle.
pub unsafe fn get_fmu_state<M: Model>(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, Function::GetFmuState, |inst| {
            let f = Function::GetFmuState;
            if let Err(s) = inst.check(f) {
                return s;
            }
            let Some(slot) = state.as_mut() else {
                return inst.refuse(f, "FMUstate is NULL");
            };
            let snapshot = inst.snapshot();
            match state_box(*slot) {
                Some(existing) => existing.snapshot = snapshot,
                None if slot.is_null() => *slot = into_handle(snapshot),
                None => return inst.refuse(f, "*FMUstate is not a state of this FMU"),
            }
            Fmi2Status::Ok
        })
    }
}

/// `fmi2SetFMUstate`.
///
/// # Safety
/// `state` is NULL or a live handle.
pub unsafe fn set_fmu_state<M: Model>(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, Function::SetFmuState, |inst| match state_box(state) {
            Some(b) => inst.restore(&b.snapshot),
            None => inst.refuse(
                Function::SetFmuState,
                "FMUstate is NULL or not a state of this FMU",
            ),
        })
    }
}

/// `fmi2FreeFMUstate`: frees the handle and sets `*state` to NULL.
///
/// # Safety
/// `state` is NULL or valid for one read and write; `*state` NULL or a live handle.
pub unsafe fn free_fmu_state<M: Model>(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, Function::FreeFmuState, |inst| {
            let f = Function::FreeFmuState;
            if let Err(s) = inst.check(f) {
                return s;
            }
            let Some(slot) = state.as_mut() else {
                return inst.refuse(f, "FMUstate is NULL");
            };
            if slot.is_null() {
                return Fmi2Status::Ok; // freeing nothing is allowed
            }
            let Some(b) = state_box(*slot) else {
                return inst.refuse(f, "*FMUstate is not a state of this FMU");
            };
            b.magic = 0;
            drop(Box::from_raw(slot.cast::<StateBox>()));
            *slot = std::ptr::null_mut();
            Fmi2Status::Ok
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// `state` a live handle; `size` valid for one write.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut usize,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, Function::SerializedFmuStateSize, |inst| {
            let f = Function::SerializedFmuStateSize;
            if let Err(s) = inst.check(f) {
                return s;
            }
            match (state_box(state), size.as_mut()) {
                (Some(b), Some(out)) => {
                    *out = inst.serialize(&b.snapshot).len();
                    Fmi2Status::Ok
                }
                (None, _) => inst.refuse(f, "FMUstate is NULL or not a state of this FMU"),
                (_, None) => inst.refuse(f, "size is NULL"),
            }
        })
    }
}

/// `fmi2SerializeFMUstate`: `size` must be the size reported by `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// `state` a live handle; `bytes` valid for `size` writes.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: Fmi2Component,
    state: Fmi2FmuState,
    bytes: *mut Fmi2Byte,
    size: usize,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, Function::SerializeFmuState, |inst| {
            let f = Function::SerializeFmuState;
            if let Err(s) = inst.check(f) {
                return s;
            }
            let Some(b) = state_box(state) else {
                return inst.refuse(f, "FMUstate is NULL or not a state of this FMU");
            };
            let encoded = inst.serialize(&b.snapshot);
            if size < encoded.len() {
                return inst.refuse(
                    f,
                    &format!(
                        "the buffer has {size} bytes, the state needs {}",
                        encoded.len()
                    ),
                );
            }
            let Some(out) = slice_mut(bytes.cast::<u8>(), encoded.len()) else {
                return null_array(inst, f, "serializedState", size);
            };
            out.copy_from_slice(&encoded);
            Fmi2Status::Ok
        })
    }
}

/// `fmi2DeSerializeFMUstate`: a new handle, or the given one overwritten.
///
/// # Safety
/// `bytes` valid for `size` reads; `state` valid for one read and write.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: Fmi2Component,
    bytes: *const Fmi2Byte,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, Function::DeSerializeFmuState, |inst| {
            let f = Function::DeSerializeFmuState;
            let Some(raw) = slice(bytes.cast::<u8>(), size) else {
                return null_array(inst, f, "serializedState", size);
            };
            let Some(slot) = state.as_mut() else {
                return inst.refuse(f, "FMUstate is NULL");
            };
            let snapshot = match inst.deserialize(raw) {
                Ok(s) => s,
                Err(status) => return status,
            };
            match state_box(*slot) {
                Some(existing) => existing.snapshot = snapshot,
                None if slot.is_null() => *slot = into_handle(snapshot),
                None => return inst.refuse(f, "*FMUstate is not a state of this FMU"),
            }
            Fmi2Status::Ok
        })
    }
}

/// `fmi2DoStep`.
///
/// # Safety
/// As [`instance`].
pub unsafe fn do_step<M: Model>(
    c: Fmi2Component,
    time: f64,
    step: f64,
    _no_set_prior: Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { guard::<M>(c, Function::DoStep, |i| i.do_step(time, step)) }
}

/// A function this FMU declares it does not provide (capability flag false):
/// checked against the state table, then refused with the reason.
///
/// # Safety
/// As [`instance`].
pub unsafe fn unsupported<M: Model>(c: Fmi2Component, f: Function, why: &str) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, f, |inst| match inst.check(f) {
            Err(s) => s,
            Ok(()) => inst.refuse(f, why),
        })
    }
}

/// The status queries (`fmi2Get*Status`): steps are synchronous, so only the last
/// successful time and "not terminated" are known; the rest is `fmi2Discard`.
///
/// # Safety
/// `out` is NULL or valid for one write of `T`.
pub unsafe fn get_status<M: Model, T>(
    c: Fmi2Component,
    f: Function,
    kind: Fmi2StatusKind,
    out: *mut T,
    answer: impl FnOnce(&Instance<M>, Fmi2StatusKind) -> Option<T>,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, f, |inst| {
            if let Err(s) = inst.check(f) {
                return s;
            }
            let Some(slot) = out.as_mut() else {
                return inst.refuse(f, "value is NULL");
            };
            match answer(inst, kind) {
                Some(v) => {
                    *slot = v;
                    Fmi2Status::Ok
                }
                None => {
                    inst.logger().warning(&format!(
                        "{}: status kind {kind} is not available: this FMU steps synchronously",
                        f.name()
                    ));
                    Fmi2Status::Discard
                }
            }
        })
    }
}

/// Ignored pointer type of Model Exchange's `fmi2EventInfo`.
pub type EventInfo = c_void;

/// Exports the 44 FMI 2.0 functions for a model type.
///
/// Invoke once per model, in a crate of type `cdylib` only (`fmu/<model>/export`):
/// no Rust program can link that crate, so two models' symbols never clash.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        /// FMI 2.0 C entry points of this model.
        #[allow(non_snake_case, clippy::missing_safety_doc, missing_docs)]
        mod fmi2_exports {
            use super::*;
            use $crate::abi::*;
            use $crate::ffi;
            use $crate::Function as F;
            use ::std::ffi::{c_char, c_int};
            type M = $model;
            const NO_ME: &str = "this FMU implements Co-Simulation only; Model Exchange functions are not supported";

            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char { ffi::get_types_platform() }
            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> *const c_char { ffi::get_version() }

            // SAFETY (every block below): the importer calls these under the FMI 2.0
            // contract that each `ffi` function documents; the arguments are forwarded unchanged.
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(c: Fmi2Component, on: Fmi2Boolean, n: usize, cats: *const Fmi2String) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::set_debug_logging::<M>(c, on, n, cats) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(name: Fmi2String, kind: Fmi2Type, guid: Fmi2String, resources: Fmi2String, functions: *const Fmi2CallbackFunctions, visible: Fmi2Boolean, logging_on: Fmi2Boolean) -> Fmi2Component {
                // SAFETY: see above.
                unsafe { ffi::instantiate::<M>(name, kind, guid, resources, functions, visible, logging_on) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
                // SAFETY: see above.
                unsafe { ffi::free_instance::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(c: Fmi2Component, tol_defined: Fmi2Boolean, tol: f64, start: f64, stop_defined: Fmi2Boolean, stop: f64) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::setup_experiment::<M>(c, tol_defined, tol, start, stop_defined, stop) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::enter_initialization_mode::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::exit_initialization_mode::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::terminate::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::reset::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(c: Fmi2Component, vr: *const u32, n: usize, v: *mut f64) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::get_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(c: Fmi2Component, vr: *const u32, n: usize, v: *mut c_int) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::get_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(c: Fmi2Component, vr: *const u32, n: usize, v: *mut Fmi2Boolean) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::get_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(c: Fmi2Component, vr: *const u32, n: usize, v: *mut Fmi2String) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::get_string::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(c: Fmi2Component, vr: *const u32, n: usize, v: *const f64) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::set_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(c: Fmi2Component, vr: *const u32, n: usize, v: *const c_int) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::set_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(c: Fmi2Component, vr: *const u32, n: usize, v: *const Fmi2Boolean) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::set_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(c: Fmi2Component, vr: *const u32, n: usize, v: *const Fmi2String) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::set_string::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: Fmi2Component, s: *mut Fmi2FmuState) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::get_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, s: Fmi2FmuState) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::set_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(c: Fmi2Component, s: *mut Fmi2FmuState) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::free_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: Fmi2Component, s: Fmi2FmuState, size: *mut usize) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(c: Fmi2Component, s: Fmi2FmuState, bytes: *mut Fmi2Byte, size: usize) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::serialize_fmu_state::<M>(c, s, bytes, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(c: Fmi2Component, bytes: *const Fmi2Byte, size: usize, s: *mut Fmi2FmuState) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::deserialize_fmu_state::<M>(c, bytes, size, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(c: Fmi2Component, _u: *const u32, _nu: usize, _k: *const u32, _nk: usize, _dk: *const f64, _du: *mut f64) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::unsupported::<M>(c, F::GetDirectionalDerivative, "providesDirectionalDerivative is false") }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(c: Fmi2Component, _vr: *const u32, _n: usize, _o: *const c_int, _v: *const f64) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::unsupported::<M>(c, F::SetRealInputDerivatives, "canInterpolateInputs is false") }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(c: Fmi2Component, _vr: *const u32, _n: usize, _o: *const c_int, _v: *mut f64) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::unsupported::<M>(c, F::GetRealOutputDerivatives, "maxOutputDerivativeOrder is 0") }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(c: Fmi2Component, t: f64, h: f64, no_prior: Fmi2Boolean) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::do_step::<M>(c, t, h, no_prior) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::unsupported::<M>(c, F::CancelStep, "canRunAsynchronuously is false") }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(c: Fmi2Component, k: Fmi2StatusKind, v: *mut Fmi2Status) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::get_status::<M, Fmi2Status>(c, F::GetStatus, k, v, |_, _| None) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(c: Fmi2Component, k: Fmi2StatusKind, v: *mut f64) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::get_status::<M, f64>(c, F::GetRealStatus, k, v, |i, k| (k == FMI2_LAST_SUCCESSFUL_TIME).then(|| i.last_successful_time())) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(c: Fmi2Component, k: Fmi2StatusKind, v: *mut c_int) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::get_status::<M, c_int>(c, F::GetIntegerStatus, k, v, |_, _| None) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(c: Fmi2Component, k: Fmi2StatusKind, v: *mut Fmi2Boolean) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::get_status::<M, Fmi2Boolean>(c, F::GetBooleanStatus, k, v, |_, k| (k == FMI2_TERMINATED).then_some(FMI2_FALSE)) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(c: Fmi2Component, k: Fmi2StatusKind, v: *mut Fmi2String) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::get_status::<M, Fmi2String>(c, F::GetStringStatus, k, v, |_, _| None) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterEventMode(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::unsupported::<M>(c, F::EnterEventMode, NO_ME) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(c: Fmi2Component, _info: *mut ffi::EventInfo) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::unsupported::<M>(c, F::NewDiscreteStates, NO_ME) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: Fmi2Component) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::unsupported::<M>(c, F::EnterContinuousTimeMode, NO_ME) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(c: Fmi2Component, _np: Fmi2Boolean, _ev: *mut Fmi2Boolean, _term: *mut Fmi2Boolean) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::unsupported::<M>(c, F::CompletedIntegratorStep, NO_ME) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetTime(c: Fmi2Component, _t: f64) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::unsupported::<M>(c, F::SetTime, NO_ME) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetContinuousStates(c: Fmi2Component, _x: *const f64, _n: usize) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::unsupported::<M>(c, F::SetContinuousStates, NO_ME) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDerivatives(c: Fmi2Component, _dx: *mut f64, _n: usize) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::unsupported::<M>(c, F::GetDerivatives, NO_ME) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetEventIndicators(c: Fmi2Component, _z: *mut f64, _n: usize) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::unsupported::<M>(c, F::GetEventIndicators, NO_ME) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetContinuousStates(c: Fmi2Component, _x: *mut f64, _n: usize) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::unsupported::<M>(c, F::GetContinuousStates, NO_ME) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(c: Fmi2Component, _x: *mut f64, _n: usize) -> Fmi2Status {
                // SAFETY: see above.
                unsafe { ffi::unsupported::<M>(c, F::GetNominalsOfContinuousStates, NO_ME) }
            }
        }
    };
}
