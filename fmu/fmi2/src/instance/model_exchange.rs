//! The Model Exchange functions: the importer's integrator sets the time and the
//! continuous states and reads their derivatives. The models here have no
//! events, so event mode only passes through.

use super::Instance;
use crate::abi::{Fmi2EventInfo, Fmi2Status, FMI2_FALSE};
use crate::model::Model;
use crate::state::{Function, State};

impl<M: Model> Instance<M> {
    /// `fmi2EnterEventMode`.
    pub fn enter_event_mode(&mut self) -> Fmi2Status {
        if let Err(s) = self.check(Function::EnterEventMode) {
            return s;
        }
        self.state = State::EventMode;
        Fmi2Status::Ok
    }

    /// `fmi2NewDiscreteStates`: there are no discrete states, so no iteration is needed.
    pub fn new_discrete_states(&mut self, info: Option<&mut Fmi2EventInfo>) -> Fmi2Status {
        let f = Function::NewDiscreteStates;
        if let Err(s) = self.check(f) {
            return s;
        }
        let Some(info) = info else {
            return self.refuse(f, "eventInfo is NULL");
        };
        *info = Fmi2EventInfo {
            new_discrete_states_needed: FMI2_FALSE,
            terminate_simulation: FMI2_FALSE,
            nominals_of_continuous_states_changed: FMI2_FALSE,
            values_of_continuous_states_changed: FMI2_FALSE,
            next_event_time_defined: FMI2_FALSE,
            next_event_time: 0.0,
        };
        Fmi2Status::Ok
    }

    /// `fmi2EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&mut self) -> Fmi2Status {
        if let Err(s) = self.check(Function::EnterContinuousTimeMode) {
            return s;
        }
        self.state = State::ContinuousTimeMode;
        Fmi2Status::Ok
    }

    /// `fmi2CompletedIntegratorStep`: never asks for event mode nor to terminate.
    pub fn completed_integrator_step(&mut self) -> Result<(bool, bool), Fmi2Status> {
        self.check(Function::CompletedIntegratorStep)?;
        Ok((false, false))
    }

    /// `fmi2SetTime`: any finite time (an integrator may step back to retry).
    pub fn set_time(&mut self, time: f64) -> Fmi2Status {
        let f = Function::SetTime;
        if let Err(s) = self.check(f) {
            return s;
        }
        if !time.is_finite() {
            return self.refuse(f, &format!("time is {time}, not a finite number"));
        }
        self.time = time;
        self.model.derivatives(&mut self.values);
        Fmi2Status::Ok
    }

    /// Refuses a state vector of the wrong length, naming both.
    fn check_states_len(&self, f: Function, n: usize) -> Result<(), Fmi2Status> {
        let expected = self.info.states.len();
        if n == expected {
            return Ok(());
        }
        Err(self.refuse(
            f,
            &format!("nx is {n}, but this FMU has {expected} continuous states"),
        ))
    }

    /// `fmi2SetContinuousStates`: all or nothing, finite values only.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Fmi2Status {
        let f = Function::SetContinuousStates;
        if let Err(s) = self
            .check(f)
            .and_then(|()| self.check_states_len(f, x.len()))
        {
            return s;
        }
        if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            let name = &self.info.table.real[self.info.states[i] as usize].name;
            return self.refuse(
                f,
                &format!("x[{i}] ('{name}') must be a finite number, got {v}; no state is set"),
            );
        }
        for (&vr, &v) in self.info.states.iter().zip(x) {
            self.values.real[vr as usize] = v;
        }
        self.model.derivatives(&mut self.values);
        Fmi2Status::Ok
    }

    /// Copies the Reals `vrs` into `out`, after the state and length checks.
    fn get_vector(&self, f: Function, vrs: &[u32], out: &mut [f64]) -> Fmi2Status {
        if let Err(s) = self
            .check(f)
            .and_then(|()| self.check_states_len(f, out.len()))
        {
            return s;
        }
        for (o, &vr) in out.iter_mut().zip(vrs) {
            *o = self.values.real[vr as usize];
        }
        Fmi2Status::Ok
    }

    /// `fmi2GetContinuousStates`.
    pub fn get_continuous_states(&self, out: &mut [f64]) -> Fmi2Status {
        self.get_vector(Function::GetContinuousStates, &self.info.states, out)
    }

    /// `fmi2GetDerivatives`: refused (not NaN) if the state left the finite numbers.
    pub fn get_derivatives(&self, out: &mut [f64]) -> Fmi2Status {
        let f = Function::GetDerivatives;
        let status = self.get_vector(f, &self.info.derivatives, out);
        if status == Fmi2Status::Ok && !out.iter().all(|d| d.is_finite()) {
            return self.refuse(
                f,
                &format!(
                    "the derivatives are not finite at t = {}: {out:?}",
                    self.time
                ),
            );
        }
        status
    }

    /// `fmi2GetNominalsOfContinuousStates`: 1 for each (the states are of order 1 rad).
    pub fn get_nominals_of_continuous_states(&self, out: &mut [f64]) -> Fmi2Status {
        let f = Function::GetNominalsOfContinuousStates;
        if let Err(s) = self
            .check(f)
            .and_then(|()| self.check_states_len(f, out.len()))
        {
            return s;
        }
        out.fill(1.0);
        Fmi2Status::Ok
    }

    /// `fmi2GetEventIndicators`: there are none, so `ni` must be 0.
    pub fn get_event_indicators(&self, out: &mut [f64]) -> Fmi2Status {
        let f = Function::GetEventIndicators;
        if let Err(s) = self.check(f) {
            return s;
        }
        if !out.is_empty() {
            return self.refuse(
                f,
                &format!("ni is {}, but this FMU has no event indicators", out.len()),
            );
        }
        Fmi2Status::Ok
    }
}
