//! A simulator in plain Rust, for testing the master without FMUs (like libcosim's mock
//! slave): its outputs are a function of its inputs, its state and the time, given as two
//! closures, and it can be told to fail in a given call.
//!
//! ```
//! use cosim::slave::mock::{Journal, MockSlave, Vars};
//! use cosim::slave::Slave;
//!
//! // y (vr 1) = 2·u (vr 0), with direct feedthrough
//! let journal = Journal::default();
//! let mut gain = MockSlave::new("gain", &journal)
//!     .outputs(|v: &mut Vars, _t| v.set_real(1, 2.0 * v.real(0)));
//! gain.setup_experiment(0.0, 1.0).unwrap();
//! gain.set_real(&[0], &[3.0]).unwrap();
//! let mut y = [0.0];
//! gain.get_real(&[1], &mut y).unwrap();
//! assert_eq!(y, [6.0]);
//! assert_eq!(journal.calls_of("gain"), ["fmi2SetupExperiment", "fmi2SetReal", "fmi2GetReal"]);
//! ```

use std::collections::BTreeMap;
use std::ffi::CString;
use std::sync::{Arc, Mutex};

use super::{Fmi2Error, Fmi2Res, Slave, Status};

/// The variables of a mock, by value reference (every value reference set or computed
/// exists; reading any other is an `fmi2Error`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Vars {
    pub real: BTreeMap<u32, f64>,
    pub integer: BTreeMap<u32, i32>,
    pub boolean: BTreeMap<u32, bool>,
    pub string: BTreeMap<u32, String>,
}

impl Vars {
    /// Real `vr`, 0 until it is set.
    pub fn real(&self, vr: u32) -> f64 {
        self.real.get(&vr).copied().unwrap_or(0.0)
    }

    pub fn set_real(&mut self, vr: u32, x: f64) {
        self.real.insert(vr, x);
    }
}

/// One call a mock received.
#[derive(Clone, Debug, PartialEq)]
pub struct Call {
    pub instance: String,
    /// The FMI function's name, e.g. `fmi2DoStep`.
    pub call: &'static str,
    /// The mock's time when called (for `fmi2DoStep`, the communication point passed).
    pub time: f64,
    /// The value references passed (none for the calls without any).
    pub vrs: Vec<u32>,
}

/// The calls every mock of a test received, in order (shared: the master owns the mocks).
#[derive(Clone, Debug, Default)]
pub struct Journal(Arc<Mutex<Vec<Call>>>);

impl Journal {
    fn push(&self, call: Call) {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).push(call);
    }

    /// Every call so far.
    pub fn calls(&self) -> Vec<Call> {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// The names of the calls `instance` received, in order.
    pub fn calls_of(&self, instance: &str) -> Vec<&'static str> {
        self.calls()
            .into_iter()
            .filter(|c| c.instance == instance)
            .map(|c| c.call)
            .collect()
    }
}

/// What a failing call returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FailWith {
    /// `fmi2Warning`, after doing the call.
    Warning,
    Discard,
    Error,
    Fatal,
    /// `fmi2Pending`: a status the master cannot accept from a synchronous call.
    Pending,
}

impl FailWith {
    fn status(self) -> Status {
        match self {
            FailWith::Warning => Ok(Fmi2Res::Warning),
            FailWith::Pending => Ok(Fmi2Res::Pending),
            FailWith::Discard => Err(Fmi2Error::Discard),
            FailWith::Error => Err(Fmi2Error::Error),
            FailWith::Fatal => Err(Fmi2Error::Fatal),
        }
    }
}

/// The `nth` call (from 1) of function `call` returns `with`.
#[derive(Clone, Debug)]
struct Fault {
    call: &'static str,
    nth: usize,
    with: FailWith,
}

type OutputsFn = Box<dyn FnMut(&mut Vars, f64) + Send>;
type StepFn = Box<dyn FnMut(&mut Vars, f64, f64) + Send>;

/// A simulator whose outputs `outputs(vars, t)` computes from its inputs, its state and the
/// time before every read (so an output depends on an input set just before: direct
/// feedthrough), and whose state `step(vars, t, h)` advances over `fmi2DoStep(t, h)`.
pub struct MockSlave {
    name: String,
    time: f64,
    vars: Vars,
    outputs: OutputsFn,
    step: StepFn,
    faults: Vec<Fault>,
    /// What [`Slave::failure_detail`] says after a fault.
    detail: Option<String>,
    failed: bool,
    counts: BTreeMap<&'static str, usize>,
    journal: Journal,
}

impl std::fmt::Debug for MockSlave {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MockSlave")
            .field("name", &self.name)
            .field("time", &self.time)
            .field("vars", &self.vars)
            .finish_non_exhaustive()
    }
}

impl MockSlave {
    /// A mock that computes nothing and records its calls in `journal` under `name`.
    pub fn new(name: &str, journal: &Journal) -> MockSlave {
        MockSlave {
            name: name.to_owned(),
            time: 0.0,
            vars: Vars::default(),
            outputs: Box::new(|_, _| {}),
            step: Box::new(|_, _, _| {}),
            faults: Vec::new(),
            detail: None,
            failed: false,
            counts: BTreeMap::new(),
            journal: journal.clone(),
        }
    }

    /// Real `vr` starts at `x` (a state, or an output nothing computes before the first step).
    pub fn start_real(mut self, vr: u32, x: f64) -> MockSlave {
        self.vars.set_real(vr, x);
        self
    }

    /// Computes the outputs from the variables and the time, before every read.
    pub fn outputs(mut self, f: impl FnMut(&mut Vars, f64) + Send + 'static) -> MockSlave {
        self.outputs = Box::new(f);
        self
    }

    /// Advances the state over a step `(t, h)`.
    pub fn step(mut self, f: impl FnMut(&mut Vars, f64, f64) + Send + 'static) -> MockSlave {
        self.step = Box::new(f);
        self
    }

    /// The `nth` call (counted from 1) of the FMI function `call` (e.g. `"fmi2DoStep"`)
    /// returns `with`.
    pub fn fail(mut self, call: &'static str, nth: usize, with: FailWith) -> MockSlave {
        self.faults.push(Fault { call, nth, with });
        self
    }

    /// The step from t_k (the `k + 1`-th `fmi2DoStep`) returns `with`.
    pub fn fail_step(self, k: usize, with: FailWith) -> MockSlave {
        self.fail("fmi2DoStep", k + 1, with)
    }

    /// What the mock says about a failure (as an FMU logs an error).
    pub fn saying(mut self, detail: &str) -> MockSlave {
        self.detail = Some(detail.to_owned());
        self
    }

    /// Records the call; `Some(status)` when a fault answers it instead of the model.
    fn enter(&mut self, call: &'static str, time: f64, vrs: &[u32]) -> Option<Status> {
        self.journal.push(Call {
            instance: self.name.clone(),
            call,
            time,
            vrs: vrs.to_vec(),
        });
        let n = self.counts.entry(call).or_insert(0);
        *n += 1;
        let n = *n;
        let with = self.faults.iter().find(|f| f.call == call && f.nth == n)?.with;
        self.failed = with != FailWith::Warning;
        Some(with.status())
    }

    /// The fault's status, or OK; a warning lets the call happen.
    fn answer(&mut self, call: &'static str, vrs: &[u32], act: impl FnOnce(&mut Self) -> Status) -> Status {
        match self.enter(call, self.time, vrs) {
            Some(Ok(Fmi2Res::Warning)) => act(self).map(|_| Fmi2Res::Warning),
            Some(fault) => fault,
            None => act(self),
        }
    }

    /// An `fmi2Error` the mock gives for a call it cannot do (e.g. an unknown value
    /// reference), with its reason as the failure's detail.
    fn refuse(&mut self, why: String) -> Status {
        self.failed = true;
        self.detail = Some(why);
        Err(Fmi2Error::Error)
    }

    fn set<T: Copy, U>(
        &mut self,
        call: &'static str,
        vrs: &[u32],
        values: &[T],
        map: impl Fn(&mut Vars) -> &mut BTreeMap<u32, U>,
        conv: impl Fn(T) -> U,
    ) -> Status {
        self.answer(call, vrs, |m| {
            let vars = map(&mut m.vars);
            for (&vr, &x) in vrs.iter().zip(values) {
                vars.insert(vr, conv(x));
            }
            Ok(Fmi2Res::OK)
        })
    }

    fn get<T, U: Copy>(
        &mut self,
        call: &'static str,
        vrs: &[u32],
        values: &mut [T],
        map: impl Fn(&Vars) -> &BTreeMap<u32, U>,
        conv: impl Fn(U) -> T,
    ) -> Status {
        self.answer(call, vrs, |m| {
            let t = m.time;
            (m.outputs)(&mut m.vars, t);
            for (&vr, x) in vrs.iter().zip(values.iter_mut()) {
                match map(&m.vars).get(&vr) {
                    Some(&v) => *x = conv(v),
                    None => return m.refuse(format!("{call}: no variable with value reference {vr}")),
                }
            }
            Ok(Fmi2Res::OK)
        })
    }
}

impl Slave for MockSlave {
    fn setup_experiment(&mut self, start: f64, _stop: f64) -> Status {
        self.time = start;
        self.answer("fmi2SetupExperiment", &[], |_| Ok(Fmi2Res::OK))
    }

    fn enter_initialization_mode(&mut self) -> Status {
        self.answer("fmi2EnterInitializationMode", &[], |_| Ok(Fmi2Res::OK))
    }

    fn exit_initialization_mode(&mut self) -> Status {
        self.answer("fmi2ExitInitializationMode", &[], |_| Ok(Fmi2Res::OK))
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        self.set("fmi2SetReal", vrs, values, |v| &mut v.real, |x| x)
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.set("fmi2SetInteger", vrs, values, |v| &mut v.integer, |x| x)
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.set("fmi2SetBoolean", vrs, values, |v| &mut v.boolean, |x| x != 0)
    }

    fn set_string(&mut self, vrs: &[u32], values: &[CString]) -> Status {
        self.answer("fmi2SetString", vrs, |m| {
            for (&vr, x) in vrs.iter().zip(values) {
                m.vars.string.insert(vr, x.to_string_lossy().into_owned());
            }
            Ok(Fmi2Res::OK)
        })
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        self.get("fmi2GetReal", vrs, values, |v| &v.real, |x| x)
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        self.get("fmi2GetInteger", vrs, values, |v| &v.integer, |x| x)
    }

    fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        self.get("fmi2GetBoolean", vrs, values, |v| &v.boolean, i32::from)
    }

    fn do_step(&mut self, t: f64, h: f64) -> Status {
        let done = match self.enter("fmi2DoStep", t, &[]) {
            None => Fmi2Res::OK,
            Some(Ok(Fmi2Res::Warning)) => Fmi2Res::Warning,
            Some(fault) => return fault,
        };
        if !fmi2_model::time::same_instant(t, self.time) {
            let now = self.time;
            return self.refuse(format!(
                "fmi2DoStep from t = {t} s, but the mock is at t = {now} s"
            ));
        }
        (self.step)(&mut self.vars, t, h);
        self.time = t + h;
        Ok(done)
    }

    fn terminate(&mut self) -> Status {
        self.answer("fmi2Terminate", &[], |_| Ok(Fmi2Res::OK))
    }

    fn failure_detail(&mut self, _instance: &str) -> Option<String> {
        if std::mem::take(&mut self.failed) {
            self.detail.clone()
        } else {
            None
        }
    }
}
