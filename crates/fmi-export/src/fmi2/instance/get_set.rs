//! fmi2Get* and fmi2Set*: value references checked against the model's variables, values
//! checked before any is stored, calculated values brought up to date before they are read.

use super::Instance;
use crate::fmi2::Model;
use crate::fmi2::logger::{self, Status};
use crate::fmi2::state::Standard;
use crate::fmi2::state::{Function, InstanceState};
use crate::fmi2::sys;
use crate::fmi2::variables::{Kind, Start, Variable};

/// A value for a Set call, before it is stored.
enum Value<'a> {
    Real(f64),
    Integer(i32),
    /// As the C caller passed it: only fmi2True (1) and fmi2False (0) are accepted.
    Boolean(sys::fmi2Boolean),
    String(&'a str),
}

impl<M: Model> Instance<M> {
    pub(super) fn lookup(&self, kind: Kind, vr: u32) -> Option<&'static Variable> {
        self.index.find(kind, vr).map(|i| &M::VARIABLES[i])
    }

    /// The name of a variable type in the instance's standard.
    pub(super) fn type_name(&self, kind: Kind) -> &'static str {
        match (self.standard, kind) {
            (Standard::Fmi2, Kind::Real) => "Real",
            (Standard::Fmi2, Kind::Integer) => "Integer",
            (Standard::Fmi3, Kind::Real) => "Float64",
            (Standard::Fmi3, Kind::Integer) => "Int32",
            (_, Kind::Boolean) => "Boolean",
            (_, Kind::String) => "String",
        }
    }

    /// Common part of the getters: state, value references, up-to-date values (once after
    /// each change of the model).
    pub(super) fn prepare_get(&mut self, f: Function, kind: Kind, vrs: &[u32]) -> Result<(), Status> {
        self.enter(f)?;
        if let Some(&vr) = vrs.iter().find(|&&vr| self.index.find(kind, vr).is_none()) {
            let kind = self.type_name(kind);
            return Err(self.fail(f, &format!("unknown value reference {vr}: no {kind} variable has it")));
        }
        // FMI 3.0 reads start values before initialization; a calculated value has none yet.
        if self.core.state == InstanceState::Instantiated
            && let Some(v) = vrs.iter().filter_map(|&vr| self.lookup(kind, vr)).find(|v| v.start == Start::None)
        {
            let message = format!("{} has no start value: it is calculated from initialization on", v.name);
            return Err(self.fail(f, &message));
        }
        if self.stale {
            if self.core.state == InstanceState::InitializationMode {
                self.core.model.update_initial_values(self.core.start_time);
            }
            self.core.model.forget_kept_values();
            self.stale = false;
        }
        Ok(())
    }

    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        let f = Function::GetReal;
        if let Err(s) = self.prepare_get(f, Kind::Real, vrs) {
            return s;
        }
        // One call for all values: the model shares what they have in common.
        let n = vrs.len().min(values.len());
        let (vrs, values) = (&vrs[..n], &mut values[..n]);
        self.core.model.get_reals(vrs, values);
        self.finite_or_fail(f, vrs, values, "")
    }

    /// No NaN reaches the host: a value that is not finite becomes 0 and fails the call,
    /// with the parameters' problems if they explain it; in Model Exchange, after the
    /// importer set the states, it is theirs (fmi2Discard). `what` names derivatives.
    pub(super) fn finite_or_fail(&mut self, f: Function, vrs: &[u32], values: &mut [f64], what: &str) -> Status {
        if values.iter().all(|v| v.is_finite()) {
            return Status::Ok;
        }
        let mut first_bad = None;
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            if !out.is_finite() {
                first_bad.get_or_insert((vr, *out));
                *out = 0.0;
            }
        }
        if let Some((vr, v)) = first_bad {
            let name = self.lookup(Kind::Real, vr).map_or("?", |v| v.name);
            if self.importer_states_explain() {
                return self.discard_non_finite(f, &format!("{what}{name}"), v);
            }
            let problems = self.core.model.parameter_problems();
            let message = if problems.is_empty() {
                format!("internal error: {what}{name} is not finite ({v}); 0 returned instead")
            } else {
                format!(
                    "{what}{name} is not finite ({v}): invalid parameters: {}; 0 returned instead",
                    problems.join("; ")
                )
            };
            return self.fail(f, &message);
        }
        Status::Ok
    }

    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        if let Err(s) = self.prepare_get(Function::GetInteger, Kind::Integer, vrs) {
            return s;
        }
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            *out = self.core.model.get_integer(vr);
        }
        Status::Ok
    }

    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [sys::fmi2Boolean]) -> Status {
        if let Err(s) = self.prepare_get(Function::GetBoolean, Kind::Boolean, vrs) {
            return s;
        }
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            *out = self.core.model.get_boolean(vr) as sys::fmi2Boolean;
        }
        Status::Ok
    }

    /// The strings stay owned by the instance until its next fmi2GetString call.
    pub fn get_string(&mut self, vrs: &[u32], values: &mut [sys::fmi2String]) -> Status {
        if let Err(s) = self.prepare_get(Function::GetString, Kind::String, vrs) {
            return s;
        }
        self.strings = vrs.iter().map(|&vr| logger::c_string(self.core.model.get_string(vr))).collect();
        for (s, out) in self.strings.iter().zip(values.iter_mut()) {
            *out = s.as_ptr();
        }
        Status::Ok
    }

    /// Checks every value of a Set call (all or nothing), then stores them; fmi2Warning, with
    /// a message each, for Real values the model limits ([`Model::limited_real`]).
    fn set<'v>(&mut self, f: Function, kind: Kind, vrs: &[u32], value: impl Fn(usize) -> Value<'v>) -> Status {
        if let Err(s) = self.enter(f) {
            return s;
        }
        for (i, &vr) in vrs.iter().enumerate() {
            let Some(var) = self.lookup(kind, vr) else {
                let kind = self.type_name(kind);
                return self.fail(f, &format!("unknown value reference {vr}: no {kind} variable has it"));
            };
            if let Err(e) = var.settable_in(self.core.state) {
                return self.fail(f, &e);
            }
            let checked = match value(i) {
                Value::Real(x) if !x.is_finite() => Err(format!("{} = {x} is not a finite number", var.name)),
                Value::Real(x) => var.check_range(x).and_then(|()| self.core.model.check_real(vr, x)),
                Value::Integer(n) => var.check_range(n as f64).and_then(|()| self.core.model.check_integer(vr, n)),
                // C's convention, which C hosts follow: any nonzero value is true.
                Value::Boolean(b) => self.core.model.check_boolean(vr, b != 0),
                Value::String(s) => self.core.model.check_string(vr, s),
            };
            if let Err(e) = checked {
                return self.fail(f, &format!("{e}; no value of this call was set"));
            }
        }
        let model = self.model_mut();
        for (i, &vr) in vrs.iter().enumerate() {
            match value(i) {
                Value::Real(x) => model.set_real(vr, x),
                Value::Integer(n) => model.set_integer(vr, n),
                Value::Boolean(b) => model.set_boolean(vr, b != 0),
                Value::String(s) => model.set_string(vr, s),
            }
        }
        let mut status = Status::Ok;
        for (i, &vr) in vrs.iter().enumerate() {
            if let Value::Real(x) = value(i)
                && let Some(why) = self.core.model.limited_real(vr, x)
            {
                self.logger.status(Status::Warning, &format!("{}: {why}", self.name(f)));
                status = Status::Warning;
            }
        }
        status
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        self.trace(|| format!("fmi2SetReal(vr={vrs:?}, value={values:?})"));
        self.set(Function::SetReal, Kind::Real, vrs, |i| Value::Real(values[i]))
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.trace(|| format!("fmi2SetInteger(vr={vrs:?}, value={values:?})"));
        self.set(Function::SetInteger, Kind::Integer, vrs, |i| Value::Integer(values[i]))
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[sys::fmi2Boolean]) -> Status {
        self.trace(|| format!("fmi2SetBoolean(vr={vrs:?}, value={values:?})"));
        self.set(Function::SetBoolean, Kind::Boolean, vrs, |i| Value::Boolean(values[i]))
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Status {
        self.set(Function::SetString, Kind::String, vrs, |i| Value::String(values[i]))
    }
}
