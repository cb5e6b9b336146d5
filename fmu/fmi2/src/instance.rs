//! One co-simulation instance: the state machine, value access and stepping,
//! in safe Rust. The C boundary (`ffi`) only converts arguments and calls in.

use crate::abi::{Fmi2CallbackFunctions, Fmi2Status};
use crate::logging::Logger;
use crate::model::{Model, ModelInfo};
use crate::snapshot::Snapshot;
use crate::state::{Function, State};
use crate::uri::file_uri_to_path;
use crate::values::{Meta, Values};
use std::ffi::CString;
use std::path::PathBuf;

/// Tags live instances so that a stale or foreign pointer is refused, not used.
pub(crate) const INSTANCE_MAGIC: u64 = 0x5244_4c53_494e_5354; // "RDLSINST"

/// `doStep`'s `currentCommunicationPoint` may differ from the instance time by this
/// much relative to the larger of the time and the step: masters that compute
/// `t = k·h` instead of summing differ by a few ulps per step.
const TIME_RELATIVE_TOLERANCE: f64 = 1e-9;

/// The arguments of `fmi2Instantiate`, already converted from C.
#[derive(Debug)]
pub struct InstantiateArgs<'a> {
    /// Instance name (NULL arrives as `None`).
    pub instance_name: Option<&'a str>,
    /// `fmuType` as given.
    pub fmu_type: crate::abi::Fmi2Type,
    /// `fmuGUID` (NULL arrives as `None`).
    pub guid: Option<&'a str>,
    /// `fmuResourceLocation` (NULL arrives as `None`).
    pub resource_location: Option<&'a str>,
    /// The callbacks, copied (NULL arrives as `None`).
    pub callbacks: Option<Fmi2CallbackFunctions>,
    /// `loggingOn`.
    pub logging_on: bool,
}

/// A live instance of model `M`.
pub struct Instance<M: Model> {
    pub(crate) magic: u64,
    pub(crate) info: &'static ModelInfo,
    pub(crate) log: Logger,
    pub(crate) state: State,
    time: f64,
    stop_time: Option<f64>,
    values: Values,
    model: M,
    /// Keeps the strings handed out by `fmi2GetString` alive until the next call.
    pub(crate) string_out: Vec<CString>,
    resource_dir: Option<PathBuf>,
}

/// Refuses a call: logs `"<function>: <message>"` as an error and returns `fmi2Error`.
fn refuse(log: &Logger, function: Function, message: &str) -> Fmi2Status {
    log.error(&format!("{}: {message}", function.name()));
    Fmi2Status::Error
}

impl<M: Model> Instance<M> {
    /// `fmi2Instantiate`: checks every argument and logs why it returns no instance.
    pub fn instantiate(args: InstantiateArgs<'_>) -> Option<Box<Self>> {
        let f = Function::Instantiate;
        let name = args.instance_name.unwrap_or("");
        let log = Logger::new(
            args.callbacks,
            CString::new(name).unwrap_or_default(),
            args.logging_on,
        );
        let info = match M::info() {
            Ok(info) => info,
            Err(why) => {
                refuse(&log, f, &format!("the model description is invalid: {why}"));
                return None;
            }
        };
        let identifier = &info.description.co_simulation.model_identifier;
        // Without callbacks there is nobody to tell; the standard makes them mandatory.
        args.callbacks?;
        if name.is_empty() {
            refuse(&log, f, "instanceName is NULL or empty");
            return None;
        }
        if args.fmu_type != crate::abi::FMI2_CO_SIMULATION {
            let what = if args.fmu_type == crate::abi::FMI2_MODEL_EXCHANGE {
                "fmi2ModelExchange".to_owned()
            } else {
                format!("the unknown fmuType {}", args.fmu_type)
            };
            refuse(
                &log,
                f,
                &format!("{identifier} supports only fmi2CoSimulation, not {what}"),
            );
            return None;
        }
        match args.guid {
            Some(guid) if guid == info.guid => {}
            other => {
                refuse(
                    &log,
                    f,
                    &format!(
                        "fmuGUID '{}' does not match this binary's '{}': the modelDescription.xml and the binary are from different builds",
                        other.unwrap_or("(NULL)"),
                        info.guid
                    ),
                );
                return None;
            }
        }
        // The models need no resources, so a missing or odd location is only a warning.
        let resource_dir = match args.resource_location.filter(|s| !s.is_empty()) {
            None => None,
            Some(uri) => match file_uri_to_path(uri) {
                Ok(path) => Some(path),
                Err(why) => {
                    log.warning(&format!("{}: fmuResourceLocation: {why}", f.name()));
                    None
                }
            },
        };
        let values = Values::start(&info.description, &info.table);
        let model = M::new(&values);
        log.call(|| format!("{}(\"{name}\") -> instantiated", f.name()));
        Some(Box::new(Instance {
            magic: INSTANCE_MAGIC,
            info,
            log,
            state: State::Instantiated,
            time: 0.0,
            stop_time: None,
            values,
            model,
            string_out: Vec::new(),
            resource_dir,
        }))
    }

    /// The state-machine check every function passes first.
    pub fn check(&self, f: Function) -> Result<(), Fmi2Status> {
        if f.allowed_states().contains(self.state) {
            return Ok(());
        }
        let why = if f.is_model_exchange_only() {
            format!(
                "{} is a Co-Simulation FMU; Model Exchange functions are not supported",
                self.info.description.co_simulation.model_identifier
            )
        } else {
            let allowed: Vec<&str> = State::ALL
                .iter()
                .filter(|s| f.allowed_states().contains(**s))
                .map(|s| s.name())
                .collect();
            format!(
                "illegal call in state {} (allowed in: {})",
                self.state.name(),
                if allowed.is_empty() {
                    "none".to_owned()
                } else {
                    allowed.join(", ")
                }
            )
        };
        Err(refuse(&self.log, f, &why))
    }

    /// Refuses `f` with `message` (logged), leaving the instance unchanged.
    pub fn refuse(&self, f: Function, message: &str) -> Fmi2Status {
        refuse(&self.log, f, message)
    }

    /// The current state (for tests and the C layer).
    pub fn state(&self) -> State {
        self.state
    }

    /// The current communication point.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The resource directory decoded from `fmuResourceLocation`, if any.
    pub fn resource_dir(&self) -> Option<&std::path::Path> {
        self.resource_dir.as_deref()
    }

    /// The logger, for the C layer's messages.
    pub fn logger(&self) -> &Logger {
        &self.log
    }

    /// `fmi2SetDebugLogging`.
    pub fn set_debug_logging<'a>(
        &mut self,
        on: bool,
        categories: impl IntoIterator<Item = &'a str>,
    ) -> Fmi2Status {
        let f = Function::SetDebugLogging;
        if let Err(s) = self.check(f) {
            return s;
        }
        match self.log.set_categories(on, categories) {
            Ok(()) => Fmi2Status::Ok,
            Err(name) => self.refuse(
                f,
                &format!("unknown log category '{name}' (declared: logStatusWarning, logStatusError, logStatusFatal, logEvents, logCalls)"),
            ),
        }
    }

    /// `fmi2SetupExperiment` (the tolerance is not used: the plant steps exactly).
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Fmi2Status {
        let f = Function::SetupExperiment;
        if let Err(s) = self.check(f) {
            return s;
        }
        if !start.is_finite() {
            return self.refuse(f, &format!("startTime is {start}, not a finite number"));
        }
        if let Some(stop) = stop {
            if stop.is_nan() || stop < start {
                return self.refuse(f, &format!("stopTime {stop} is before startTime {start}"));
            }
        }
        self.time = start;
        self.stop_time = stop;
        self.log
            .call(|| format!("{}(start={start}, stop={stop:?})", f.name()));
        Fmi2Status::Ok
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Fmi2Status {
        if let Err(s) = self.check(Function::EnterInitializationMode) {
            return s;
        }
        self.state = State::InitializationMode;
        Fmi2Status::Ok
    }

    /// `fmi2ExitInitializationMode`: the model computes its calculated values.
    pub fn exit_initialization_mode(&mut self) -> Fmi2Status {
        let f = Function::ExitInitializationMode;
        if let Err(s) = self.check(f) {
            return s;
        }
        match self
            .model
            .exit_initialization(&mut self.values, self.time, &self.log)
        {
            Ok(()) => {
                self.state = State::StepComplete;
                Fmi2Status::Ok
            }
            Err(e) => self.model_failed(f, e),
        }
    }

    fn model_failed(&mut self, f: Function, e: crate::ModelError) -> Fmi2Status {
        self.log.log(
            e.status,
            crate::logging::Category::for_status(e.status),
            &format!("{}: {}", f.name(), e.message),
        );
        self.state = match e.status {
            Fmi2Status::Discard => State::StepFailed,
            Fmi2Status::Fatal => State::Fatal,
            _ => State::Error,
        };
        e.status
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Fmi2Status {
        if let Err(s) = self.check(Function::Terminate) {
            return s;
        }
        self.state = State::Terminated;
        Fmi2Status::Ok
    }

    /// `fmi2Reset`: back to *instantiated* with the start values; logging settings stay.
    pub fn reset(&mut self) -> Fmi2Status {
        if let Err(s) = self.check(Function::Reset) {
            return s;
        }
        self.values = Values::start(&self.info.description, &self.info.table);
        self.model = M::new(&self.values);
        self.state = State::Instantiated;
        self.time = 0.0;
        self.stop_time = None;
        Fmi2Status::Ok
    }

    /// Resolves value references to metadata, refusing any out of range.
    fn metas<'m>(
        &self,
        f: Function,
        metas: &'m [Meta],
        vrs: &[u32],
    ) -> Result<Vec<(usize, &'m Meta)>, Fmi2Status> {
        vrs.iter()
            .map(|&vr| match metas.get(vr as usize) {
                Some(m) => Ok((vr as usize, m)),
                None => Err(self.refuse(
                    f,
                    &format!(
                        "value reference {vr} does not exist (this FMU has {} of this type: 0..{})",
                        metas.len(),
                        metas.len().saturating_sub(1)
                    ),
                )),
            })
            .collect()
    }

    fn get<T: Copy>(
        &self,
        f: Function,
        metas: &[Meta],
        store: &[T],
        vrs: &[u32],
        out: &mut [T],
    ) -> Fmi2Status {
        if let Err(s) = self.check(f) {
            return s;
        }
        // Check every reference before writing anything.
        let resolved = match self.metas(f, metas, vrs) {
            Ok(r) => r,
            Err(s) => return s,
        };
        for (slot, (vr, _)) in out.iter_mut().zip(resolved) {
            *slot = store[vr];
        }
        Fmi2Status::Ok
    }

    /// `fmi2GetReal`.
    pub fn get_real(&self, vrs: &[u32], out: &mut [f64]) -> Fmi2Status {
        self.get(
            Function::GetReal,
            &self.info.table.real,
            &self.values.real,
            vrs,
            out,
        )
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&self, vrs: &[u32], out: &mut [i32]) -> Fmi2Status {
        self.get(
            Function::GetInteger,
            &self.info.table.integer,
            &self.values.integer,
            vrs,
            out,
        )
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&self, vrs: &[u32], out: &mut [bool]) -> Fmi2Status {
        self.get(
            Function::GetBoolean,
            &self.info.table.boolean,
            &self.values.boolean,
            vrs,
            out,
        )
    }

    /// `fmi2GetString`: the strings stay valid until the next call on this instance.
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<&[CString], Fmi2Status> {
        let f = Function::GetString;
        self.check(f)?;
        let resolved = self.metas(f, &self.info.table.string, vrs)?;
        self.string_out = resolved
            .iter()
            .map(|(vr, _)| {
                CString::new(self.values.string[*vr].replace('\0', "")).unwrap_or_default()
            })
            .collect();
        Ok(&self.string_out)
    }

    /// Checks that every `vrs[i]` may be set now, with `check_value` for each value,
    /// and returns the indices; nothing is written unless all pass.
    fn settable<T>(
        &self,
        f: Function,
        metas: &[Meta],
        vrs: &[u32],
        values: &[T],
        check_value: impl Fn(&Meta, &T) -> Option<String>,
    ) -> Result<Vec<usize>, Fmi2Status> {
        self.check(f)?;
        let resolved = self.metas(f, metas, vrs)?;
        for ((_, meta), value) in resolved.iter().zip(values) {
            if let Some(why) = meta.refuse_set(self.state) {
                return Err(self.refuse(
                    f,
                    &format!(
                        "cannot set '{}' ({}) in state {}: {why}",
                        meta.name,
                        meta.kind(),
                        self.state.name()
                    ),
                ));
            }
            if let Some(why) = check_value(meta, value) {
                return Err(self.refuse(f, &format!("'{}' {why}; the value is not set", meta.name)));
            }
        }
        Ok(resolved.into_iter().map(|(vr, _)| vr).collect())
    }

    /// `fmi2SetReal`: refuses non-finite values and values outside `[min, max]`.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Fmi2Status {
        let check = |meta: &Meta, &x: &f64| -> Option<String> {
            if !x.is_finite() {
                return Some(format!("must be a finite number, got {x}"));
            }
            range_violation(meta, x)
        };
        match self.settable(Function::SetReal, &self.info.table.real, vrs, values, check) {
            Ok(idx) => {
                for (i, x) in idx.into_iter().zip(values) {
                    self.values.real[i] = *x;
                }
                Fmi2Status::Ok
            }
            Err(s) => s,
        }
    }

    /// `fmi2SetInteger`.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Fmi2Status {
        let check = |meta: &Meta, &x: &i32| range_violation(meta, f64::from(x));
        match self.settable(
            Function::SetInteger,
            &self.info.table.integer,
            vrs,
            values,
            check,
        ) {
            Ok(idx) => {
                for (i, x) in idx.into_iter().zip(values) {
                    self.values.integer[i] = *x;
                }
                Fmi2Status::Ok
            }
            Err(s) => s,
        }
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Fmi2Status {
        match self.settable(
            Function::SetBoolean,
            &self.info.table.boolean,
            vrs,
            values,
            |_, _| None,
        ) {
            Ok(idx) => {
                for (i, x) in idx.into_iter().zip(values) {
                    self.values.boolean[i] = *x;
                }
                Fmi2Status::Ok
            }
            Err(s) => s,
        }
    }

    /// `fmi2SetString` (`None` is a NULL string, which is refused).
    pub fn set_string(&mut self, vrs: &[u32], values: &[Option<&str>]) -> Fmi2Status {
        let check =
            |_: &Meta, s: &Option<&str>| s.is_none().then(|| "is given a NULL string".to_owned());
        match self.settable(
            Function::SetString,
            &self.info.table.string,
            vrs,
            values,
            check,
        ) {
            Ok(idx) => {
                for (i, s) in idx.into_iter().zip(values) {
                    self.values.string[i] = s.unwrap_or_default().to_owned();
                }
                Fmi2Status::Ok
            }
            Err(s) => s,
        }
    }

    /// `fmi2DoStep`: from `time` to `time + step`, which must continue where the
    /// instance is.
    pub fn do_step(&mut self, time: f64, step: f64) -> Fmi2Status {
        let f = Function::DoStep;
        if let Err(s) = self.check(f) {
            return s;
        }
        if !(step > 0.0 && step.is_finite()) {
            return self.refuse(
                f,
                &format!("communicationStepSize is {step}; it must be a finite number > 0"),
            );
        }
        let tolerance = TIME_RELATIVE_TOLERANCE * self.time.abs().max(step);
        // Written so that a NaN time is refused too.
        let on_time = (time - self.time).abs() <= tolerance;
        if !on_time {
            return self.refuse(
                f,
                &format!(
                    "currentCommunicationPoint is {time} but the instance is at {}",
                    self.time
                ),
            );
        }
        self.log
            .call(|| format!("{}(t={time}, h={step})", f.name()));
        match self.model.do_step(&mut self.values, time, step, &self.log) {
            Ok(()) => {
                self.time = time + step;
                Fmi2Status::Ok
            }
            Err(e) => self.model_failed(f, e),
        }
    }

    /// `fmi2GetFMUstate`: a plain-data copy of the instance.
    pub fn snapshot(&self) -> Snapshot {
        let mut model = Vec::new();
        self.model.save_state(&mut model);
        Snapshot {
            state: self.state,
            time: self.time,
            stop_time: self.stop_time,
            values: self.values.clone(),
            model,
        }
    }

    /// `fmi2SetFMUstate`: puts the instance back to `snapshot` (all or nothing).
    pub fn restore(&mut self, snapshot: &Snapshot) -> Fmi2Status {
        let f = Function::SetFmuState;
        if let Err(s) = self.check(f) {
            return s;
        }
        let table = &self.info.table;
        let v = &snapshot.values;
        if v.real.len() != table.real.len()
            || v.integer.len() != table.integer.len()
            || v.boolean.len() != table.boolean.len()
            || v.string.len() != table.string.len()
        {
            return self.refuse(f, "the FMU state does not belong to this model");
        }
        let mut model = M::new(&snapshot.values);
        if model
            .restore_state(&snapshot.model, &snapshot.values)
            .is_none()
        {
            return self.refuse(f, "the FMU state's model data is invalid");
        }
        self.model = model;
        self.values.clone_from(&snapshot.values);
        self.state = snapshot.state;
        self.time = snapshot.time;
        self.stop_time = snapshot.stop_time;
        Fmi2Status::Ok
    }

    /// `fmi2SerializeFMUstate`'s bytes for `snapshot`.
    pub fn serialize(&self, snapshot: &Snapshot) -> Vec<u8> {
        snapshot.encode(&self.info.guid)
    }

    /// `fmi2DeSerializeFMUstate`: reads bytes back, refusing anything not a state of this FMU.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot, Fmi2Status> {
        let f = Function::DeSerializeFmuState;
        self.check(f)?;
        let snapshot = Snapshot::decode(bytes, &self.info.guid, &self.info.table)
            .map_err(|e| self.refuse(f, &format!("refused: {}", e.0)))?;
        let mut probe = M::new(&snapshot.values);
        if probe
            .restore_state(&snapshot.model, &snapshot.values)
            .is_none()
        {
            return Err(self.refuse(f, "refused: the model data in the buffer is invalid"));
        }
        Ok(snapshot)
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
    pub fn last_successful_time(&self) -> f64 {
        self.time
    }
}

fn range_violation(meta: &Meta, x: f64) -> Option<String> {
    match (meta.min, meta.max) {
        (Some(lo), _) if x < lo => Some(format!("must be >= {lo}, got {x}")),
        (_, Some(hi)) if x > hi => Some(format!("must be <= {hi}, got {x}")),
        _ => None,
    }
}
