//! One FMU instance: the FMI 2.0 co-simulation state machine in safe Rust.
//!
//! Every method returns a [`Status`] and leaves a message in the instance's log queue; the
//! FFI layer forwards the queue to the environment's logger. A call that returns
//! `Error` puts the instance into the error state, where only the calls FMI 2.0 allows
//! (getters, state get/set, reset, free, debug logging) succeed.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::variables::{Causality, Dependencies, Values, VarType, Variability};
use crate::{Ctx, LogLevel, Model, ModelDescription, LOG_CATEGORIES};

#[cfg(test)]
mod tests;

/// fmi2Status.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
}

/// The states of FMI 2.0 §4.2.4 that this FMU can be in (it never runs asynchronously).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) enum FsmState {
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    Error,
    Fatal,
}

impl FsmState {
    fn bit(self) -> u8 {
        match self {
            FsmState::Instantiated => 1,
            FsmState::InitializationMode => 2,
            FsmState::StepComplete => 4,
            FsmState::Terminated => 8,
            FsmState::Error => 16,
            FsmState::Fatal => 32,
        }
    }
}

const INSTANTIATED: u8 = 1;
const INIT: u8 = 2;
const STEP: u8 = 4;
const TERMINATED: u8 = 8;
const ERROR: u8 = 16;

/// Everything a `fmi2GetFMUstate` snapshot must restore.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct Snapshot<M> {
    state: FsmState,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    experiment_set: bool,
    values: Values,
    dirty: bool,
    model: M,
}

/// What the per-value checks of get/set need, packed per value reference: scanning the
/// full [`crate::Variable`]s (names, descriptions) on every call costs cache misses that
/// show in a profile.
#[derive(Clone, Copy, Debug)]
struct VarMeta {
    ty: VarType,
    /// [`SET_BEFORE_INIT`] | [`SET_AFTER_INIT`]: one mask test per value in the setters.
    settable: u8,
    min: f64,
    max: f64,
}

/// What the instances of one description check their calls against, derived from it once
/// and shared (by the description's [`ModelDescription::layout`]): per variable 24 bytes,
/// which a swarm of 10 000 agent instances would otherwise hold 10 000 times.
#[derive(Debug)]
pub(crate) struct Layout {
    meta: Vec<VarMeta>,
    /// Per value reference: the [`SET_BEFORE_INIT`] | [`SET_AFTER_INIT`] states in which it
    /// is a Real without bounds, so that `fmi2SetReal` checks only finiteness; 0 sends the
    /// value to the full check of [`VarMeta`]. One byte per reference keeps the check of a
    /// typical set (all unbounded inputs) to a byte load, a mask test and a finiteness test.
    unbounded_real: Vec<u8>,
    /// Value references of the Real outputs, checked for finiteness after every step, as
    /// runs of consecutive references (outputs are declared together: one or two runs).
    real_outputs: Vec<std::ops::Range<usize>>,
    /// Some output depends on an input (ModelStructure), or a tunable parameter exists: a
    /// value set while stepping can make the outputs stale.
    feedthrough: bool,
}

impl Layout {
    pub(crate) fn of(desc: &ModelDescription) -> Layout {
        let mut real_outputs: Vec<std::ops::Range<usize>> = Vec::new();
        for (i, v) in desc.vars.vars().iter().enumerate() {
            if v.ty == VarType::Real && v.causality == Causality::Output {
                match real_outputs.last_mut() {
                    Some(r) if r.end == i => r.end = i + 1,
                    _ => real_outputs.push(i..i + 1),
                }
            }
        }
        let feedthrough = desc.vars.vars().iter().any(|v| {
            (v.causality == Causality::Output && v.dependencies != Dependencies::None)
                || v.variability == Variability::Tunable
        });
        let meta = desc
            .vars
            .vars()
            .iter()
            .map(|v| VarMeta {
                ty: v.ty,
                settable: if v.settable_before_init() {
                    SET_BEFORE_INIT
                } else {
                    0
                } | if v.settable_after_init() {
                    SET_AFTER_INIT
                } else {
                    0
                },
                min: v.min.unwrap_or(f64::NEG_INFINITY),
                max: v.max.unwrap_or(f64::INFINITY),
            })
            .collect::<Vec<VarMeta>>();
        let unbounded_real = meta
            .iter()
            .map(|m| {
                let unbounded = m.min == f64::NEG_INFINITY && m.max == f64::INFINITY;
                if m.ty == VarType::Real && unbounded {
                    m.settable
                } else {
                    0
                }
            })
            .collect();
        Layout {
            meta,
            unbounded_real,
            real_outputs,
            feedthrough,
        }
    }

    /// Whether `vr = x` can be set in the states `bit`: a Real, settable, finite and within
    /// its bounds (the range test is false for NaN, and ±inf fail min/max unless unbounded).
    #[inline]
    fn real_settable(&self, vr: u32, x: f64, bit: u8) -> bool {
        match self.meta.get(vr as usize) {
            Some(m) => {
                m.ty == VarType::Real && m.settable & bit != 0 && x >= m.min && x <= m.max && x.is_finite()
            }
            None => false,
        }
    }
}

/// Settable in `Instantiated` and `InitializationMode`.
const SET_BEFORE_INIT: u8 = 1;
/// Settable in `StepComplete`.
const SET_AFTER_INIT: u8 = 2;

/// A queued log message.
#[derive(Clone, Debug)]
pub(crate) struct LogMessage {
    pub(crate) status: Status,
    pub(crate) category: &'static str,
    pub(crate) message: String,
}

/// One instance of model `M`.
pub(crate) struct Instance<M: Model> {
    desc: Arc<ModelDescription>,
    st: Arc<M::Static>,
    fresh_model: M,
    cur: Snapshot<M>,
    logging_on: bool,
    categories: Vec<bool>,
    log: Vec<LogMessage>,
    ctx: Ctx,
    layout: Arc<Layout>,
}

/// Tolerance for matching a communication point against the instance's time: the
/// project's one time tolerance, relative to that time.
fn time_tolerance(t: f64) -> f64 {
    fmi2_model::time::TOLERANCE * t.abs().max(1.0)
}

impl<M: Model> Instance<M> {
    /// A new instance in the `Instantiated` state.
    pub(crate) fn new(model: M, st: Arc<M::Static>, desc: Arc<ModelDescription>, logging_on: bool) -> Self {
        let values = desc.vars.start_values();
        let layout = desc.layout();
        Self {
            fresh_model: model.clone(),
            cur: Snapshot {
                state: FsmState::Instantiated,
                time: 0.0,
                start_time: 0.0,
                stop_time: None,
                experiment_set: false,
                values,
                dirty: true,
                model,
            },
            desc,
            st,
            logging_on,
            categories: vec![true; LOG_CATEGORIES.len()],
            log: Vec::new(),
            ctx: Ctx::default(),
            layout,
        }
    }

    /// Messages queued since the last drain that pass the debug-logging filter; errors and
    /// fatal messages always pass.
    #[inline]
    pub(crate) fn log_is_empty(&self) -> bool {
        self.log.is_empty()
    }

    pub(crate) fn drain_log(&mut self) -> Vec<LogMessage> {
        if self.log.is_empty() {
            return Vec::new();
        }
        let msgs = std::mem::take(&mut self.log);
        msgs.into_iter()
            .filter(|m| m.status >= Status::Error || self.category_enabled(m.category))
            .collect()
    }

    fn category_enabled(&self, category: &str) -> bool {
        self.logging_on
            && LOG_CATEGORIES
                .iter()
                .position(|(c, _)| *c == category)
                .is_none_or(|i| self.categories[i])
    }

    fn push_log(&mut self, status: Status, category: &'static str, message: String) {
        self.log.push(LogMessage {
            status,
            category,
            message,
        });
    }

    /// Logs an error and moves to the error state.
    pub(crate) fn fail(&mut self, func: &str, msg: impl std::fmt::Display) -> Status {
        self.push_log(Status::Error, "logStatusError", format!("{func}: {msg}"));
        if self.cur.state != FsmState::Fatal {
            self.cur.state = FsmState::Error;
        }
        Status::Error
    }

    /// Logs a fatal error (a panic caught at the boundary) and moves to the fatal state.
    pub(crate) fn fatal(&mut self, func: &str, msg: impl std::fmt::Display) -> Status {
        self.push_log(Status::Fatal, "logStatusFatal", format!("{func}: {msg}"));
        self.cur.state = FsmState::Fatal;
        Status::Fatal
    }

    /// Whether `func` may be called now (`states`: the states that allow it). The answer of
    /// a normal call, allowed and not logged, is decided inline: it is taken three times per
    /// instance and step.
    #[inline]
    fn allow(&mut self, func: &str, states: u8) -> Result<(), Status> {
        if states & self.cur.state.bit() != 0 && self.cur.state != FsmState::Fatal && !self.logging_on {
            return Ok(());
        }
        self.allow_or_say_why(func, states)
    }

    #[inline(never)]
    fn allow_or_say_why(&mut self, func: &str, states: u8) -> Result<(), Status> {
        if self.cur.state == FsmState::Fatal {
            self.push_log(
                Status::Error,
                "logStatusError",
                format!("{func}: the instance is in the fatal state; only fmi2FreeInstance is allowed"),
            );
            return Err(Status::Error);
        }
        if states & self.cur.state.bit() == 0 {
            let msg = format!("illegal call in state {:?}", self.cur.state);
            return Err(self.fail(func, msg));
        }
        if self.logging_on && self.category_enabled("logCalls") {
            self.push_log(Status::Ok, "logCalls", func.to_owned());
        }
        Ok(())
    }

    fn flush_ctx(&mut self) -> Status {
        if self.ctx.is_empty() {
            return Status::Ok;
        }
        let mut status = Status::Ok;
        let msgs: Vec<_> = self.ctx.drain().collect();
        for (level, cat, msg) in msgs {
            let st = match level {
                LogLevel::Info => Status::Ok,
                LogLevel::Warning => {
                    status = Status::Warning;
                    Status::Warning
                }
                LogLevel::Error => Status::Error,
            };
            self.push_log(st, cat, msg);
        }
        status
    }

    pub(crate) fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Status {
        const ALL: u8 = INSTANTIATED | INIT | STEP | TERMINATED | ERROR;
        if let Err(s) = self.allow("fmi2SetDebugLogging", ALL) {
            return s;
        }
        self.logging_on = on;
        if categories.is_empty() {
            self.categories.iter_mut().for_each(|c| *c = on);
            return Status::Ok;
        }
        for cat in categories {
            match LOG_CATEGORIES.iter().position(|(c, _)| c == cat) {
                Some(i) => self.categories[i] = on,
                None => {
                    let known: Vec<_> = LOG_CATEGORIES.iter().map(|c| c.0).collect();
                    let msg = format!("unknown log category {cat:?}; known: {}", known.join(", "));
                    return self.fail("fmi2SetDebugLogging", msg);
                }
            }
        }
        Status::Ok
    }

    pub(crate) fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        if let Err(s) = self.allow("fmi2SetupExperiment", INSTANTIATED) {
            return s;
        }
        let _ = tolerance;
        if !start.is_finite() {
            return self.fail("fmi2SetupExperiment", format!("startTime {start} is not finite"));
        }
        if let Some(stop) = stop {
            if !stop.is_finite() || stop < start {
                return self.fail(
                    "fmi2SetupExperiment",
                    format!("stopTime {stop} must be finite and not before startTime {start}"),
                );
            }
        }
        self.cur.start_time = start;
        self.cur.time = start;
        self.cur.stop_time = stop;
        self.cur.experiment_set = true;
        self.cur.model.setup_experiment(start, stop);
        Status::Ok
    }

    pub(crate) fn enter_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.allow("fmi2EnterInitializationMode", INSTANTIATED) {
            return s;
        }
        if !self.cur.experiment_set {
            // FMI 2.0 requires fmi2SetupExperiment first; default to t = 0 as most tools do,
            // and say so.
            self.push_log(
                Status::Warning,
                "logStatusWarning",
                "fmi2EnterInitializationMode: fmi2SetupExperiment was not called; using startTime = 0".into(),
            );
            self.cur.experiment_set = true;
        }
        self.cur.state = FsmState::InitializationMode;
        self.cur.dirty = true;
        Status::Ok
    }

    fn refresh_outputs(&mut self, func: &str) -> Result<(), Status> {
        if !self.cur.dirty {
            return Ok(());
        }
        let t = self.cur.time;
        let r = match self.cur.state {
            FsmState::Instantiated | FsmState::InitializationMode => {
                self.cur
                    .model
                    .initialize(&self.st, &mut self.cur.values, &mut self.ctx, t)
            }
            FsmState::StepComplete => {
                self.cur
                    .model
                    .update_outputs(&self.st, &mut self.cur.values, &mut self.ctx, t)
            }
            _ => Ok(()),
        };
        self.flush_ctx();
        match r {
            Ok(()) => {
                if let Some(name) = self.non_finite_output() {
                    // e.g. direct feedthrough of huge inputs: refuse it here, at the source,
                    // rather than hand the value to the next FMU
                    let msg =
                        format!("output {name} is not finite at t = {t}; check the inputs and parameters");
                    return Err(self.fail(func, msg));
                }
                self.cur.dirty = false;
                Ok(())
            }
            Err(e) => Err(self.fail(func, e)),
        }
    }

    pub(crate) fn exit_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.allow("fmi2ExitInitializationMode", INIT) {
            return s;
        }
        let t = self.cur.time;
        let r = self
            .cur
            .model
            .initialize(&self.st, &mut self.cur.values, &mut self.ctx, t);
        let st = self.flush_ctx();
        if let Err(e) = r {
            return self.fail("fmi2ExitInitializationMode", e);
        }
        if let Some(name) = self.non_finite_output() {
            return self.fail(
                "fmi2ExitInitializationMode",
                format!("output {name} is not finite at t = {t}; check the parameters"),
            );
        }
        self.cur.dirty = false;
        self.cur.state = FsmState::StepComplete;
        st
    }

    pub(crate) fn terminate(&mut self) -> Status {
        if let Err(s) = self.allow("fmi2Terminate", STEP) {
            return s;
        }
        let r = self.cur.model.terminate(&self.st, &mut self.ctx);
        let logged = self.flush_ctx();
        if let Err(e) = r {
            return self.fail("fmi2Terminate", e);
        }
        self.cur.state = FsmState::Terminated;
        logged
    }

    pub(crate) fn reset(&mut self) -> Status {
        if let Err(s) = self.allow("fmi2Reset", INSTANTIATED | INIT | STEP | TERMINATED | ERROR) {
            return s;
        }
        self.cur = Snapshot {
            state: FsmState::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            experiment_set: false,
            values: self.desc.vars.start_values(),
            dirty: true,
            model: self.fresh_model.clone(),
        };
        Status::Ok
    }

    /// The name of the first non-finite Real output, if any. Runs after every step: the
    /// common case (all finite) is one pass without a branch per value, which the compiler
    /// vectorises; only a hit searches for the name.
    #[inline]
    fn non_finite_output(&self) -> Option<&str> {
        let real = &self.cur.values.real;
        if self
            .layout
            .real_outputs
            .iter()
            .all(|r| crate::all_finite(&real[r.clone()]))
        {
            return None;
        }
        self.first_non_finite_output()
    }

    #[cold]
    #[inline(never)]
    fn first_non_finite_output(&self) -> Option<&str> {
        let real = &self.cur.values.real;
        let i = self.layout.real_outputs.iter().find_map(|r| {
            real[r.clone()]
                .iter()
                .position(|x| !x.is_finite())
                .map(|p| r.start + p)
        })?;
        Some(self.desc.vars.vars()[i].name.as_str())
    }

    pub(crate) fn do_step(&mut self, t: f64, h: f64) -> Status {
        const F: &str = "fmi2DoStep";
        if let Err(s) = self.allow(F, STEP) {
            return s;
        }
        if !t.is_finite() || !h.is_finite() || h <= 0.0 {
            return self.fail(
                F,
                format!("communicationStepSize {h} at {t} must be finite and > 0"),
            );
        }
        if (t - self.cur.time).abs() > time_tolerance(self.cur.time) {
            let msg = format!(
                "currentCommunicationPoint {t} does not match the instance time {}",
                self.cur.time
            );
            return self.fail(F, msg);
        }
        let t_next = t + h;
        if let Some(stop) = self.cur.stop_time {
            if t_next > stop + time_tolerance(stop) {
                return self.fail(F, format!("step to {t_next} goes past the stop time {stop}"));
            }
        }
        // Outputs left stale by new inputs are computed (and checked) first, so that a
        // non-finite value is reported by the call that steps past it.
        if let Err(s) = self.refresh_outputs(F) {
            return s;
        }
        let r = self
            .cur
            .model
            .do_step(&self.st, &mut self.cur.values, &mut self.ctx, t, h);
        let st = self.flush_ctx();
        if let Err(e) = r {
            return self.fail(F, format!("at t = {t}: {e}"));
        }
        if M::LAZY_OUTPUTS {
            // Outputs of t_next are computed by the next read (checked for finiteness there).
            self.cur.time = t_next;
            self.cur.dirty = true;
            return st;
        }
        if let Some(name) = self.non_finite_output() {
            let msg = format!("output {name} became non-finite in the step from t = {t} to {t_next}");
            return self.fail(F, msg);
        }
        // A state that is not an output can go non-finite first; stop there too rather than
        // hand out finite outputs computed from it on the next step.
        if let Err(e) = self.cur.model.check_state(&self.st) {
            let msg = format!("the model state became non-finite in the step from t = {t} to {t_next}: {e}");
            return self.fail(F, msg);
        }
        self.cur.time = t_next;
        self.cur.dirty = false;
        st
    }

    #[inline]
    fn check_vr(&mut self, func: &str, vr: u32, ty: VarType) -> Result<usize, Status> {
        let i = vr as usize;
        match self.layout.meta.get(i) {
            Some(m) if m.ty == ty => Ok(i),
            _ => Err(self.bad_vr(func, vr, ty)),
        }
    }

    #[cold]
    fn bad_vr(&mut self, func: &str, vr: u32, ty: VarType) -> Status {
        let i = vr as usize;
        let r: Result<usize, Status> = match self.desc.vars.get(i) {
            Some(v) if v.ty == ty => Ok(i),
            Some(v) => {
                let msg = format!(
                    "value reference {vr} ({}) is a {}, not a {}",
                    v.name,
                    v.ty.xml_name(),
                    ty.xml_name()
                );
                Err(self.fail(func, msg))
            }
            None => {
                let msg = format!(
                    "unknown value reference {vr} (the model has {} variables)",
                    self.desc.vars.len()
                );
                Err(self.fail(func, msg))
            }
        };
        r.err().unwrap_or(Status::Error)
    }

    fn begin_get(&mut self, func: &str) -> Result<(), Status> {
        self.allow(func, INIT | STEP | TERMINATED | ERROR)?;
        if self.cur.state != FsmState::Error {
            self.refresh_outputs(func)?;
        }
        Ok(())
    }

    /// The [`VarMeta::settable`] bit the current state asks for (0: nothing is settable).
    #[inline]
    fn settable_bit(&self) -> u8 {
        match self.cur.state {
            FsmState::Instantiated | FsmState::InitializationMode => SET_BEFORE_INIT,
            FsmState::StepComplete => SET_AFTER_INIT,
            _ => 0,
        }
    }

    #[inline]
    fn check_settable(&mut self, func: &str, i: usize) -> Result<(), Status> {
        if self.layout.meta[i].settable & self.settable_bit() != 0 {
            Ok(())
        } else {
            Err(self.not_settable(func, i))
        }
    }

    #[cold]
    fn not_settable(&mut self, func: &str, i: usize) -> Status {
        let var = &self.desc.vars.vars()[i];
        let msg = format!(
            "{} (causality {}, variability {}) cannot be set in state {:?}",
            var.name,
            var.causality.xml_name(),
            var.variability.xml_name(),
            self.cur.state
        );
        self.fail(func, msg)
    }

    pub(crate) fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        const F: &str = "fmi2GetReal";
        if let Err(s) = self.begin_get(F) {
            return s;
        }
        // Slices in registers (see `set_real`); a reference that is not a Real stops the copy
        // and is named by the slow path.
        let meta = self.layout.meta.as_slice();
        let real = self.cur.values.real.as_slice();
        let bad = vrs.iter().zip(out.iter_mut()).position(|(vr, o)| {
            let i = *vr as usize;
            match (meta.get(i), real.get(i)) {
                (Some(m), Some(x)) if m.ty == VarType::Real => {
                    *o = *x;
                    false
                }
                _ => true,
            }
        });
        match bad {
            None => Status::Ok,
            Some(k) => self.bad_vr(F, vrs[k], VarType::Real),
        }
    }

    pub(crate) fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Status {
        const F: &str = "fmi2GetInteger";
        if let Err(s) = self.begin_get(F) {
            return s;
        }
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            match self.check_vr(F, *vr, VarType::Integer) {
                Ok(i) => *o = self.cur.values.int[i],
                Err(s) => return s,
            }
        }
        Status::Ok
    }

    pub(crate) fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Status {
        const F: &str = "fmi2GetBoolean";
        if let Err(s) = self.begin_get(F) {
            return s;
        }
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            match self.check_vr(F, *vr, VarType::Boolean) {
                Ok(i) => *o = self.cur.values.boolean[i],
                Err(s) => return s,
            }
        }
        Status::Ok
    }

    /// String values for `vrs`; the FFI layer keeps them alive until the next call.
    pub(crate) fn get_string(&mut self, vrs: &[u32], out: &mut Vec<String>) -> Status {
        const F: &str = "fmi2GetString";
        if let Err(s) = self.begin_get(F) {
            return s;
        }
        out.clear();
        for vr in vrs {
            match self.check_vr(F, *vr, VarType::String) {
                Ok(i) => out.push(self.cur.values.string[i].clone()),
                Err(s) => return s,
            }
        }
        Status::Ok
    }

    fn begin_set(&mut self, func: &str) -> Result<(), Status> {
        self.allow(func, INSTANTIATED | INIT | STEP)
    }

    pub(crate) fn set_real(&mut self, vrs: &[u32], vals: &[f64]) -> Status {
        const F: &str = "fmi2SetReal";
        if let Err(s) = self.begin_set(F) {
            return s;
        }
        // Check everything before writing anything, so that a rejected call changes nothing.
        // The common case, every reference an unbounded Real settable now and every value
        // finite, is two passes without a branch per value: the references' flags ANDed, the
        // values' finiteness summed (`all_finite`). Anything else is checked value by value
        // against its type, state and range, and the first that fails is named.
        let bit = self.settable_bit();
        let n = vrs.len().min(vals.len());
        // Slices, not the vectors: a store through a `Vec` may alias its header as far as
        // the compiler knows, which reloads pointer and length for every value.
        let unbounded = self.layout.unbounded_real.as_slice();
        let flags = vrs.iter().fold(u8::MAX, |acc, vr| {
            acc & unbounded.get(*vr as usize).copied().unwrap_or(0)
        });
        if !(flags & bit != 0 && crate::all_finite(&vals[..n])) {
            for (vr, x) in vrs.iter().zip(vals) {
                if !self.layout.real_settable(*vr, *x, bit) {
                    return self.reject_real(F, *vr, *x);
                }
            }
        }
        let real = self.cur.values.real.as_mut_slice();
        for (vr, x) in vrs.iter().zip(vals) {
            real[*vr as usize] = *x;
        }
        self.inputs_changed();
        Status::Ok
    }

    /// After values were set: outputs are stale, except while stepping in a model whose
    /// outputs depend on no input and which has no tunable parameter.
    #[inline]
    fn inputs_changed(&mut self) {
        if self.layout.feedthrough || self.cur.state != FsmState::StepComplete {
            self.cur.dirty = true;
        }
    }

    /// Why `vr = x` cannot be set (the caller found that it cannot).
    #[cold]
    fn reject_real(&mut self, func: &str, vr: u32, x: f64) -> Status {
        let i = match self.check_vr(func, vr, VarType::Real) {
            Ok(i) => i,
            Err(s) => return s,
        };
        if let Err(s) = self.check_settable(func, i) {
            return s;
        }
        let var = &self.desc.vars.vars()[i];
        let msg = if !x.is_finite() {
            format!("{} = {x} is not finite", var.name)
        } else {
            format!(
                "{} = {x} is outside [{}, {}]",
                var.name,
                var.min.unwrap_or(f64::NEG_INFINITY),
                var.max.unwrap_or(f64::INFINITY)
            )
        };
        self.fail(func, msg)
    }

    pub(crate) fn set_integer(&mut self, vrs: &[u32], vals: &[i32]) -> Status {
        const F: &str = "fmi2SetInteger";
        if let Err(s) = self.begin_set(F) {
            return s;
        }
        for (vr, x) in vrs.iter().zip(vals) {
            let i = match self.check_vr(F, *vr, VarType::Integer) {
                Ok(i) => i,
                Err(s) => return s,
            };
            if let Err(s) = self.check_settable(F, i) {
                return s;
            }
            let var = &self.desc.vars.vars()[i];
            let xf = f64::from(*x);
            if var.min.is_some_and(|m| xf < m) || var.max.is_some_and(|m| xf > m) {
                let range = match (var.min, var.max) {
                    (Some(lo), Some(hi)) => format!("from {lo} to {hi}"),
                    (Some(lo), None) => format!("of at least {lo}"),
                    (None, Some(hi)) => format!("of at most {hi}"),
                    (None, None) => "of any value".to_owned(),
                };
                let msg = format!(
                    "{} = {x} is out of range: it takes integers {range} ({}); give one of them",
                    var.name, var.description
                );
                return self.fail(F, msg);
            }
        }
        for (vr, x) in vrs.iter().zip(vals) {
            self.cur.values.int[*vr as usize] = *x;
        }
        self.inputs_changed();
        Status::Ok
    }

    pub(crate) fn set_boolean(&mut self, vrs: &[u32], vals: &[bool]) -> Status {
        const F: &str = "fmi2SetBoolean";
        if let Err(s) = self.begin_set(F) {
            return s;
        }
        for vr in vrs {
            let i = match self.check_vr(F, *vr, VarType::Boolean) {
                Ok(i) => i,
                Err(s) => return s,
            };
            if let Err(s) = self.check_settable(F, i) {
                return s;
            }
        }
        for (vr, x) in vrs.iter().zip(vals) {
            self.cur.values.boolean[*vr as usize] = *x;
        }
        self.inputs_changed();
        Status::Ok
    }

    pub(crate) fn set_string(&mut self, vrs: &[u32], vals: &[String]) -> Status {
        const F: &str = "fmi2SetString";
        if let Err(s) = self.begin_set(F) {
            return s;
        }
        for vr in vrs {
            let i = match self.check_vr(F, *vr, VarType::String) {
                Ok(i) => i,
                Err(s) => return s,
            };
            if let Err(s) = self.check_settable(F, i) {
                return s;
            }
        }
        for (vr, x) in vrs.iter().zip(vals) {
            self.cur.values.string[*vr as usize] = x.clone();
        }
        self.inputs_changed();
        Status::Ok
    }

    /// Allowed states for FMU state handling.
    pub(crate) fn check_state_call(&mut self, func: &str) -> Result<(), Status> {
        self.allow(func, INSTANTIATED | INIT | STEP | TERMINATED | ERROR)
    }

    /// Allowed states for the `fmi2Get*Status` functions. FMI 2.0 allows them once the
    /// instance can step (stepComplete, terminated), not before initialization is done; the
    /// error state is accepted too, like the getters, so that a master can still read
    /// `fmi2LastSuccessfulTime` after a failed step.
    pub(crate) fn check_status_call(&mut self, func: &str) -> Result<(), Status> {
        self.allow(func, STEP | TERMINATED | ERROR)
    }

    /// The current state, for `fmi2GetFMUstate`; an error when the model declares no
    /// FMU-state support or cannot capture its state.
    pub(crate) fn snapshot(&mut self) -> Result<Snapshot<M>, String> {
        if !self.desc.can_get_and_set_state {
            return Err(
                "this FMU declares canGetAndSetFMUstate=\"false\" (one of the FMUs it contains \
                 cannot get and set its state)"
                    .into(),
            );
        }
        let model = self.cur.model.snapshot(&self.st)?;
        let c = &self.cur;
        Ok(Snapshot {
            state: c.state,
            time: c.time,
            start_time: c.start_time,
            stop_time: c.stop_time,
            experiment_set: c.experiment_set,
            values: c.values.clone(),
            dirty: c.dirty,
            model,
        })
    }

    /// `fmi2SetFMUstate` of `s`.
    pub(crate) fn restore(&mut self, s: &Snapshot<M>) -> Status {
        const F: &str = "fmi2SetFMUstate";
        if let Err(e) = self.cur.model.restore(&self.st, &s.model) {
            return self.fail(F, e);
        }
        let c = &mut self.cur;
        c.state = s.state;
        c.time = s.time;
        c.start_time = s.start_time;
        c.stop_time = s.stop_time;
        c.experiment_set = s.experiment_set;
        c.values.clone_from(&s.values);
        c.dirty = s.dirty;
        self.push_log(
            Status::Ok,
            "logEvents",
            format!("FMU state restored at t = {}", s.time),
        );
        Status::Ok
    }

    /// Serialised snapshot: a magic prefix, the GUID (so a state is never restored into a
    /// different model), then the postcard encoding.
    pub(crate) fn serialize(&self, s: &Snapshot<M>) -> Result<Vec<u8>, String> {
        self.check_serializable()?;
        let mut out = Vec::new();
        out.extend_from_slice(b"FMI2RSST");
        let guid = self.desc.guid.as_bytes();
        out.extend_from_slice(&(guid.len() as u32).to_le_bytes());
        out.extend_from_slice(guid);
        let body = postcard::to_stdvec(s).map_err(|e| format!("cannot serialise the state: {e}"))?;
        out.extend_from_slice(&body);
        Ok(out)
    }

    /// An error when the model declares no serialisation of its state.
    fn check_serializable(&self) -> Result<(), String> {
        if self.desc.can_serialize_state {
            return Ok(());
        }
        Err(
            "this FMU declares canSerializeFMUstate=\"false\" (one of the FMUs it contains cannot \
             serialize its state)"
                .into(),
        )
    }

    pub(crate) fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot<M>, String> {
        self.check_serializable()?;
        let guid = self.desc.guid.as_bytes();
        let header = 8 + 4 + guid.len();
        if bytes.len() < header || &bytes[..8] != b"FMI2RSST" {
            return Err("the buffer is not a serialised state of this FMU".into());
        }
        if &bytes[12..header] != guid {
            return Err("the serialised state belongs to another model (GUID differs)".into());
        }
        let s: Snapshot<M> =
            postcard::from_bytes(&bytes[header..]).map_err(|e| format!("corrupt serialised state: {e}"))?;
        let n = self.desc.vars.len();
        let v = &s.values;
        let strings = self
            .desc
            .vars
            .vars()
            .iter()
            .enumerate()
            .filter(|(_, x)| x.ty == VarType::String);
        if v.real.len() != n
            || v.int.len() != n
            || v.boolean.len() != n
            || !v.string.vrs().eq(strings.map(|(i, _)| i))
        {
            return Err("the serialised state has a different number of variables".into());
        }
        if !s.time.is_finite() || !s.start_time.is_finite() {
            return Err("the serialised state has a non-finite time".into());
        }
        s.model.check_state(&self.st)?;
        Ok(s)
    }

    pub(crate) fn last_successful_time(&self) -> f64 {
        self.cur.time
    }
}
