//! Fixed-step co-simulation master: Gauss–Seidel and Jacobi.
//!
//! # Data layout
//! Every value the master reads from an FMU lives in one flat store of slots (`Store`:
//! f64 bits in atomics, so that parallel workers can publish their own instances' values;
//! Integer, Enumeration and Boolean values are stored exactly as f64). Each instance
//! (`Unit`) reads its Real outputs with **one** `fmi2GetReal` call per step into its own
//! buffer and publishes them to its contiguous slice of the store (Integer and Boolean
//! outputs, when there are any, with one call each), and sets its connected inputs with one
//! `fmi2SetReal` (…Integer, …Boolean) call from a gather buffer filled from the store. A
//! stage stepped on the calling thread publishes each instance right after its step.
//! Between two recorded rows only connection sources and the columns read at every step
//! (the metrics') are read and copied to the row; the rest only for recorded rows and the
//! last. The work per step is O(connections + values read at every step). The layout, the
//! gather lists and the stages are decided before any instance exists (`crate::plan`),
//! so that they can be tested without FMUs.
//!
//! # Simulators
//! The master steps any [`Slave`] (static dispatch: `Master<S>`): FMU instances
//! ([`Master::new`]) or the caller's, e.g. the mock slaves of the tests
//! ([`Master::with_slaves`], [`crate::slave::mock::MockSlave`]).
//!
//! # Parallel stages
//! Consecutive instances without feedthrough that read nothing another of them writes form
//! a stage (`Stage::Many`): each pool thread steps a block of them (`Partition`,
//! rebalanced by measured time; a thread done early takes chunks from the end of another's
//! block), the row is taken and observed beside them, and each thread publishes its block
//! once the row is taken and the block is stepped (`parallel`). Results do not depend on the
//! number of threads.
//!
//! # Algorithms (t_k = t0 + k·h, computed by multiplication)
//! Setup: every instance is instantiated (co-simulation), `fmi2SetupExperiment(t0, stop)`,
//! `fmi2EnterInitializationMode`, start values (in ModelVariables order, batched per type),
//! `fmi2ExitInitializationMode`; then every instance's outputs are read and an *initial
//! exchange* is done in the Gauss–Seidel order: each instance with direct feedthrough gets
//! its connected inputs and its outputs are read again, so that the connection values of t0
//! are consistent for both algorithms.
//!
//! * **gauss-seidel**: at t_k, for each instance in the order (default: instances with
//!   direct feedthrough first, then the others, each group in scenario order): set its
//!   connected inputs from the current connection values; if it has feedthrough, read its
//!   outputs now (values at t_k for the inputs just set); `fmi2DoStep(t_k, h)`; if it has no
//!   feedthrough, read its outputs after the step (values at t_{k+1}).
//! * **jacobi**: at t_k every instance sets its inputs from the connection values of t_k
//!   and steps (instance order); then every instance's outputs are read (values at t_{k+1}).
//!
//! # What a row holds
//! The row of t_k holds, for every column, the connection value *as the algorithm used it
//! at t_k*: for Gauss–Seidel, an instance's values are taken at its turn, after its inputs
//! are set (and, with feedthrough, its outputs read) and before it steps; for Jacobi, before
//! anyone steps. A recorded input that is connected shows the value of its source. The row
//! of the stop time (and of an interrupt) is taken after a final exchange like the initial
//! one (Gauss–Seidel) or as the values read after the last step (Jacobi).
//!
//! # Status
//! `fmi2Warning` is logged (the first few per instance); `fmi2Discard`, `fmi2Error`,
//! `fmi2Fatal` stop the run with a [`Failure`] naming the instance, the call and the time.
//! [`Master::shutdown`] then terminates every instance that can still be terminated;
//! dropping the master frees all of them.

mod parallel;

use std::ffi::CString;

use std::collections::HashMap;
use std::sync::Arc;

use crate::fmu::{FmuBinary, FmuFile};
use crate::plan::{self, Group, Plan, UnitPlan};
use crate::scenario::{Algorithm, Grid, Wiring};
use crate::slave::{Fmi2Error, Fmi2Res, FmuSlave, Slave, Status};
use fmi2_model::{Causality, ModelDescription, Value, VarType};
use parallel::{advance_masked, KeepAwake, Partition, MIN_UNITS_PER_THREAD};

/// An FMU call that did not succeed.
#[derive(Clone, Debug)]
pub struct Failure {
    pub instance: String,
    pub call: &'static str,
    pub time: f64,
    pub status: &'static str,
    /// Extra context (e.g. which start value).
    pub detail: Option<String>,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "instance '{}' returned {} from {} at t = {} s",
            self.instance, self.status, self.call, self.time
        )?;
        if let Some(d) = &self.detail {
            write!(f, " ({d})")?;
        }
        Ok(())
    }
}

fn status_name(e: &Fmi2Error) -> &'static str {
    match e {
        Fmi2Error::Discard => "fmi2Discard",
        Fmi2Error::Error => "fmi2Error",
        Fmi2Error::Fatal => "fmi2Fatal",
        Fmi2Error::TypesPlatformMismatch(_) => "a types-platform mismatch",
    }
}

/// Health of an instance, for shutting down.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Health {
    Ok,
    /// Returned fmi2Discard: may still be terminated.
    Discarded,
    /// Returned fmi2Error or fmi2Fatal: only freed.
    Broken,
}

const MAX_WARNINGS_LOGGED: u32 = 5;

/// The values the master read from the FMUs, one slot each, shared by the worker threads.
/// A slot holds an f64's bits in an `AtomicU64` (relaxed loads and stores compile to plain
/// moves), so that the instances of a parallel stage can publish their outputs from their
/// own threads while others read other slots: the stage rule (nobody reads what another
/// member writes) keeps each slot to one writer, and the pool's joins order the stages.
struct Store(Vec<std::sync::atomic::AtomicU64>);

impl Store {
    fn new(n: usize) -> Store {
        Store((0..n).map(|_| std::sync::atomic::AtomicU64::new(0)).collect())
    }

    #[inline]
    fn get(&self, i: usize) -> f64 {
        f64::from_bits(self.0[i].load(std::sync::atomic::Ordering::Relaxed))
    }

    #[inline]
    fn set(&self, i: usize, x: f64) {
        self.0[i].store(x.to_bits(), std::sync::atomic::Ordering::Relaxed)
    }

    /// `store[off..off + xs.len()] = xs`, with one bounds check for the run.
    #[inline]
    fn set_run(&self, off: usize, xs: &[f64]) {
        for (cell, x) in self.0[off..off + xs.len()].iter().zip(xs) {
            cell.store(x.to_bits(), std::sync::atomic::Ordering::Relaxed)
        }
    }

    fn len(&self) -> usize {
        self.0.len()
    }
}

/// A typed group of value references read or written with one FMI call.
#[derive(Debug, Default)]
struct IntGroup {
    vrs: Vec<u32>,
    buf: Vec<i32>,
    /// Store slot (get) or source store slot (set), per entry.
    slots: Vec<usize>,
}

impl From<Group> for IntGroup {
    fn from(g: Group) -> IntGroup {
        IntGroup {
            buf: vec![0; g.vrs.len()],
            vrs: g.vrs,
            slots: g.slots,
        }
    }
}

/// One instance (a [`Slave`]) with its wiring. Units move to the worker threads that step
/// them, which `Slave: Send` allows.
pub(crate) struct Unit<S> {
    name: String,
    inst: S,
    feedthrough: bool,
    health: Health,
    /// Exited initialization mode (fmi2Terminate is only legal from then on).
    initialized: bool,
    warnings: u32,
    // outputs read each step: Reals straight into store[real_off..real_off + n]
    real_vrs: Vec<u32>,
    real_off: usize,
    /// `real_vrs[..real_every_step]` are read at every step (connection sources, what the
    /// metrics read); the rest only for the rows that are recorded.
    real_every_step: usize,
    /// How many of `real_vrs` the last `fetch_local` read (what `publish` copies).
    real_fetched: usize,
    get_int: IntGroup,
    get_bool: IntGroup,
    // connected inputs
    in_real_vrs: Vec<u32>,
    in_real_vals: Vec<f64>,
    in_real_src: Vec<u32>,
    set_int: IntGroup,
    set_bool: IntGroup,
    // (row index, store index) of the columns this unit owns
    snap: Vec<(u32, u32)>,
    /// `snap[..snap_every_step]` are the columns read at every step; the rest only matter
    /// for recorded rows.
    snap_every_step: usize,
    /// The outcome of a step run on a worker thread, checked in order afterwards.
    step_result: Option<Failure>,
    /// Real outputs read on a worker thread, before they are published to the store.
    out_real: Vec<f64>,
}

impl<S: Slave> Unit<S> {
    fn new(p: UnitPlan, inst: S) -> Unit<S> {
        Unit {
            name: p.name,
            inst,
            feedthrough: p.feedthrough,
            health: Health::Ok,
            initialized: false,
            warnings: 0,
            in_real_vals: vec![0.0; p.in_real_vrs.len()],
            out_real: vec![0.0; p.real_vrs.len()],
            real_vrs: p.real_vrs,
            real_off: p.real_off,
            real_every_step: p.real_every_step,
            real_fetched: 0,
            get_int: p.get_int.into(),
            get_bool: p.get_bool.into(),
            in_real_vrs: p.in_real_vrs,
            in_real_src: p.in_real_src,
            set_int: p.set_int.into(),
            set_bool: p.set_bool.into(),
            snap: p.snap,
            snap_every_step: p.snap_every_step,
            step_result: None,
        }
    }

    /// What a call's status means for the run: `fmi2OK` is the whole of a normal step, so
    /// it is decided inline; everything else (warnings counted and logged, failures) is
    /// [`Unit::check_other`].
    #[inline]
    fn check(&mut self, r: Status, call: &'static str, time: f64) -> Result<(), Failure> {
        if matches!(r, Ok(Fmi2Res::OK)) {
            return Ok(());
        }
        self.check_other(r, call, time)
    }

    #[inline(never)]
    fn check_other(&mut self, r: Status, call: &'static str, time: f64) -> Result<(), Failure> {
        match r {
            Ok(Fmi2Res::OK) => Ok(()),
            Ok(Fmi2Res::Warning) => {
                self.warnings += 1;
                if self.warnings <= MAX_WARNINGS_LOGGED {
                    log::warn!(
                        "instance '{}': {} at t = {time} s returned {}{}",
                        self.name,
                        self.inst.call_name(call),
                        self.inst.call_name("fmi2Warning"),
                        if self.warnings == MAX_WARNINGS_LOGGED {
                            " (further warnings of this instance are counted, not logged)"
                        } else {
                            ""
                        }
                    );
                }
                Ok(())
            }
            Ok(Fmi2Res::Pending) => {
                self.health = Health::Broken;
                Err(Failure {
                    instance: self.name.clone(),
                    call,
                    time,
                    status: "fmi2Pending",
                    detail: Some("asynchronous stepping is not supported".into()),
                })
            }
            Err(e) => {
                self.health = match e {
                    Fmi2Error::Discard => Health::Discarded,
                    _ => Health::Broken,
                };
                if let Some(why) = self.inst.ended() {
                    return Err(Failure {
                        instance: self.name.clone(),
                        call: self.inst.call_name(call),
                        time,
                        status: "terminateSimulation",
                        detail: Some(why),
                    });
                }
                Err(Failure {
                    instance: self.name.clone(),
                    call: self.inst.call_name(call),
                    time,
                    status: self.inst.call_name(status_name(&e)),
                    detail: self.inst.failure_detail(&self.name),
                })
            }
        }
    }

    /// Sets the connected inputs from the store (one call per type), the Reals gathered in
    /// `scratch`: the master's one buffer on its own thread, which stays in the cache where
    /// a buffer per unit, last touched a step earlier, would miss it in a swarm (BENCHMARKS.md,
    /// "Cache lines per agent-step").
    #[inline]
    fn set_inputs(&mut self, store: &Store, time: f64, scratch: &mut Vec<f64>) -> Result<(), Failure> {
        if !self.in_real_vrs.is_empty() {
            let n = self.in_real_vrs.len();
            if scratch.len() < n {
                scratch.resize(n, 0.0);
            }
            let vals = &mut scratch[..n];
            for (v, &s) in vals.iter_mut().zip(&self.in_real_src) {
                *v = store.get(s as usize);
            }
            let r = self.inst.set_real(&self.in_real_vrs, vals);
            self.check(r, "fmi2SetReal", time)?;
        }
        if !self.set_int.vrs.is_empty() {
            for (v, &s) in self.set_int.buf.iter_mut().zip(&self.set_int.slots) {
                *v = store.get(s) as i32;
            }
            let r = self.inst.set_integer(&self.set_int.vrs, &self.set_int.buf);
            self.check(r, "fmi2SetInteger", time)?;
        }
        if !self.set_bool.vrs.is_empty() {
            for (v, &s) in self.set_bool.buf.iter_mut().zip(&self.set_bool.slots) {
                *v = i32::from(store.get(s) != 0.0);
            }
            let r = self.inst.set_boolean(&self.set_bool.vrs, &self.set_bool.buf);
            self.check(r, "fmi2SetBoolean", time)?;
        }
        Ok(())
    }

    /// How many Real outputs a read takes: all for a recorded row, else the every-step ones.
    #[inline]
    fn real_count(&self, full: bool) -> usize {
        if full {
            self.real_vrs.len()
        } else {
            self.real_every_step
        }
    }

    /// Reads the outputs (and other fetched variables) into the store: every one when `full`
    /// (a recorded row), else those read at every step; the Reals through `scratch` (see
    /// [`Unit::set_inputs`]).
    #[inline]
    fn fetch(&mut self, store: &Store, time: f64, full: bool, scratch: &mut Vec<f64>) -> Result<(), Failure> {
        let n = self.real_count(full);
        // Nothing is left for `publish` to copy.
        self.real_fetched = 0;
        if n > 0 {
            if scratch.len() < n {
                scratch.resize(n, 0.0);
            }
            let r = self.inst.get_real(&self.real_vrs[..n], &mut scratch[..n]);
            self.check(r, "fmi2GetReal", time)?;
        }
        self.fetch_discrete(time)?;
        store.set_run(self.real_off, &scratch[..n]);
        self.publish_discrete(store);
        Ok(())
    }

    /// Like [`Unit::fetch`], into the unit's own buffers (on a worker thread, where the
    /// store is shared read-only); [`Unit::publish`] copies them into the store afterwards.
    fn fetch_local(&mut self, time: f64, full: bool) -> Result<(), Failure> {
        let n = self.real_count(full);
        self.real_fetched = n;
        if n > 0 {
            let r = self.inst.get_real(&self.real_vrs[..n], &mut self.out_real[..n]);
            self.check(r, "fmi2GetReal", time)?;
        }
        self.fetch_discrete(time)
    }

    /// The Integer and Boolean reads of a fetch, into their groups' buffers.
    #[inline(always)]
    fn fetch_discrete(&mut self, time: f64) -> Result<(), Failure> {
        if !self.get_int.vrs.is_empty() {
            let r = self.inst.get_integer(&self.get_int.vrs, &mut self.get_int.buf);
            self.check(r, "fmi2GetInteger", time)?;
        }
        if !self.get_bool.vrs.is_empty() {
            let r = self.inst.get_boolean(&self.get_bool.vrs, &mut self.get_bool.buf);
            self.check(r, "fmi2GetBoolean", time)?;
        }
        Ok(())
    }

    fn publish(&self, store: &Store) {
        store.set_run(self.real_off, &self.out_real[..self.real_fetched]);
        self.publish_discrete(store);
    }

    #[inline(always)]
    fn publish_discrete(&self, store: &Store) {
        for (&v, &s) in self.get_int.buf.iter().zip(&self.get_int.slots) {
            store.set(s, f64::from(v));
        }
        for (&v, &s) in self.get_bool.buf.iter().zip(&self.get_bool.slots) {
            store.set(s, if v != 0 { 1.0 } else { 0.0 });
        }
    }

    /// Set inputs, step, read outputs locally: one instance's share of a parallel stage.
    fn advance(&mut self, store: &Store, t: f64, h: f64, t_next: f64, full: bool) -> Result<(), Failure> {
        let mut vals = std::mem::take(&mut self.in_real_vals);
        let set = self.set_inputs(store, t, &mut vals);
        self.in_real_vals = vals;
        set?;
        self.do_step(t, h)?;
        self.fetch_local(t_next, full)
    }

    #[inline]
    fn snapshot(&self, store: &Store, row: &mut [f64], full: bool) {
        let n = if full {
            self.snap.len()
        } else {
            self.snap_every_step
        };
        for &(r, s) in &self.snap[..n] {
            row[r as usize] = store.get(s as usize);
        }
    }

    #[inline]
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), Failure> {
        let r = self.inst.do_step(t, h);
        self.check(r, "fmi2DoStep", t)
    }

    fn apply_start_values(&mut self, names: &StartNames, starts: &[Start], t0: f64) -> Result<(), Failure> {
        let mut rv = (Vec::new(), Vec::new());
        let mut iv = (Vec::new(), Vec::new());
        let mut bv = (Vec::new(), Vec::new());
        let mut sv = (Vec::new(), Vec::new());
        for &Start { vr, ref value, .. } in starts {
            match value {
                Value::Real(x) => {
                    rv.0.push(vr);
                    rv.1.push(*x);
                }
                Value::Integer(x) => {
                    iv.0.push(vr);
                    iv.1.push(*x);
                }
                Value::Boolean(x) => {
                    bv.0.push(vr);
                    bv.1.push(i32::from(*x));
                }
                Value::String(s) => {
                    sv.0.push(vr);
                    sv.1.push(CString::new(s.as_bytes()).unwrap_or_default());
                }
            }
        }
        let detail = |vrs: &[u32]| {
            let names: Vec<&str> = starts
                .iter()
                .filter(|s| vrs.contains(&s.vr))
                .map(|s| names.name(s.variable))
                .collect();
            format!("setting start values of {}", names.join(", "))
        };
        let with = |mut f: Failure, d: String| {
            f.detail = Some(match f.detail.take() {
                Some(said) => format!("{d}: {said}"),
                None => d,
            });
            f
        };
        if !rv.0.is_empty() {
            let r = self.inst.set_real(&rv.0, &rv.1);
            self.check(r, "fmi2SetReal", t0)
                .map_err(|f| with(f, detail(&rv.0)))?;
        }
        if !iv.0.is_empty() {
            let r = self.inst.set_integer(&iv.0, &iv.1);
            self.check(r, "fmi2SetInteger", t0)
                .map_err(|f| with(f, detail(&iv.0)))?;
        }
        if !bv.0.is_empty() {
            let r = self.inst.set_boolean(&bv.0, &bv.1);
            self.check(r, "fmi2SetBoolean", t0)
                .map_err(|f| with(f, detail(&bv.0)))?;
        }
        if !sv.0.is_empty() {
            let r = self.inst.set_string(&sv.0, &sv.1);
            self.check(r, "fmi2SetString", t0)
                .map_err(|f| with(f, detail(&sv.0)))?;
        }
        Ok(())
    }
}

/// What [`Master::save_state`] captures; values as their bits, so that a state round trip
/// is exact whatever the encoding.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct MasterState {
    /// Per instance: its serialised FMU state.
    pub units: Vec<Vec<u8>>,
    store: Vec<u64>,
    row: Vec<u64>,
}

/// The set of instances and their wiring, ready to step: FMU instances by default
/// ([`Master::new`]), or any [`Slave`]s ([`Master::with_slaves`], e.g. mock slaves).
///
/// Field order matters: the units (instances) are dropped, i.e. freed, before the FMU files
/// whose unpacked folders they use.
pub struct Master<S: Slave = FmuSlave> {
    units: Vec<Unit<S>>,
    /// Worker threads for `fmi2DoStep` of independent instances; `None`: all on this thread.
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
    /// The Gauss–Seidel order cut into stages (see [`Stage`]).
    stages: Vec<Stage>,
    /// Every unit's (row, store) column pairs (Jacobi takes the whole row at once): those
    /// read at every step, and those only recorded rows need.
    all_snap: Vec<(u32, u32)>,
    all_snap_rest: Vec<(u32, u32)>,
    /// Jacobi's blocks of units per thread.
    jacobi_part: Partition,
    /// Wall time per kind of stage, when asked for ([`Master::time_stages`]).
    stage_times: Option<StageTimes>,
    store: Store,
    /// The buffer through which the units stepped on this thread set and read their Reals
    /// ([`Unit::set_inputs`]).
    scratch: Vec<f64>,
    row: Vec<f64>,
    columns: Vec<String>,
    order: Vec<usize>,
    algorithm: Algorithm,
    grid: Grid,
    /// Per instance: index into `start_names`.
    instance_fmu: Vec<usize>,
    /// Per instance: its start values.
    starts: Vec<Vec<Start>>,
    /// Per model: the names of the variables given start values (for messages).
    start_names: Vec<StartNames>,
    /// The FMU binaries, kept loaded while their instances live (none for the caller's
    /// slaves). Not their descriptions: the master needs none once it is planned.
    #[allow(dead_code)] // held, never read
    binaries: Vec<Arc<FmuBinary>>,
}

/// The names of the plan's columns, in a list of their own size: collected in place, they
/// would keep the columns' buffer, twice theirs (5 MB at 2 000 agents).
fn column_names(columns: Vec<plan::Column>) -> Vec<String> {
    let mut names: Vec<String> = columns.into_iter().map(|c| c.name).collect();
    names.shrink_to_fit();
    names
}

/// What [`Master::assemble`] takes besides the slaves: the plan, and what the master keeps
/// of the models.
struct Parts {
    plan: Plan,
    start_names: Vec<StartNames>,
    binaries: Vec<Arc<FmuBinary>>,
    /// What the master keeps of the wiring: the scenario's wiring is not needed once the
    /// run is planned (its connections are 1.3 kB per agent of a swarm).
    schedule: Schedule,
}

/// The wiring's grid, order and algorithm, and its start values with their value references.
struct Schedule {
    grid: Grid,
    order: Vec<usize>,
    algorithm: Algorithm,
    starts: Vec<Vec<Start>>,
}

impl Schedule {
    fn of(wiring: &Wiring, models: &[&ModelDescription], instances: &[(String, usize)]) -> Schedule {
        let starts = instances
            .iter()
            .zip(&wiring.starts)
            .map(|((_, m), given)| {
                given
                    .iter()
                    .map(|(vi, value)| Start {
                        variable: *vi,
                        vr: models[*m].variables[*vi].vr,
                        value: value.clone(),
                    })
                    .collect()
            })
            .collect();
        Schedule {
            grid: wiring.grid,
            order: wiring.order.clone(),
            algorithm: wiring.algorithm,
            starts,
        }
    }
}

/// One start value of an instance, its value reference resolved when the run is planned.
struct Start {
    /// Index into the model's variables (for the name in a message).
    variable: usize,
    vr: u32,
    value: Value,
}

/// The names of the variables of one model that some instance gives a start value: all the
/// master keeps of a model description once the run is planned, for its messages.
#[derive(Debug, Default)]
struct StartNames(HashMap<usize, String>);

impl StartNames {
    /// Per model, the names of the variables of `starts` (per instance, as
    /// [`Wiring::starts`]).
    fn of(
        models: &[&ModelDescription],
        instances: &[(String, usize)],
        starts: &[Vec<(usize, Value)>],
    ) -> Vec<Self> {
        let mut out: Vec<StartNames> = models.iter().map(|_| StartNames::default()).collect();
        for ((_, m), given) in instances.iter().zip(starts) {
            for &(vi, _) in given {
                out[*m]
                    .0
                    .entry(vi)
                    .or_insert_with(|| models[*m].variables[vi].name.clone());
            }
        }
        out
    }

    /// Every variable of the starts it was made from has its name here.
    fn name(&self, variable: usize) -> &str {
        self.0.get(&variable).map_or("", String::as_str)
    }
}

/// A [`plan::Stage`] with what stepping it on the pool learns.
#[derive(Clone, Debug)]
enum Stage {
    One(usize),
    Many {
        members: Vec<usize>,
        mask: Vec<bool>,
        snap: Vec<(u32, u32)>,
        snap_rest: Vec<(u32, u32)>,
        part: Partition,
    },
}

impl From<plan::Stage> for Stage {
    fn from(s: plan::Stage) -> Stage {
        match s {
            plan::Stage::One(i) => Stage::One(i),
            plan::Stage::Many {
                members,
                mask,
                snap,
                snap_rest,
            } => Stage::Many {
                members,
                mask,
                snap,
                snap_rest,
                part: Partition::default(),
            },
        }
    }
}

/// Where a run's steps spent their wall time: in stages of one instance, which nothing runs
/// beside (the serial part that bounds what more threads can gain), and in parallel stages
/// (their instances stepped on the pool, or one after the other without one). The rest of a
/// step is the master's own: taking the row, the observers' work after the step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimes {
    pub serial_s: f64,
    pub parallel_s: f64,
}

/// Adds the wall time from its start to its drop (also on an early return) to a sum.
struct StageClock<'a>(Option<(&'a mut f64, std::time::Instant)>);

impl<'a> StageClock<'a> {
    fn start(sum: Option<&'a mut f64>) -> Self {
        StageClock(sum.map(|s| (s, std::time::Instant::now())))
    }
}

impl Drop for StageClock<'_> {
    fn drop(&mut self) {
        if let Some((sum, t0)) = self.0.take() {
            *sum += t0.elapsed().as_secs_f64();
        }
    }
}

/// The first failure of a parallel step, in `order`.
fn first_failure<S: Slave>(units: &mut [Unit<S>], order: impl Iterator<Item = usize>) -> Result<(), Failure> {
    for i in order {
        if let Some(f) = units[i].step_result.take() {
            return Err(f);
        }
    }
    Ok(())
}

/// The master's worker pool (or none), detached from the master so that a loop borrowing
/// the master mutably can run on it.
#[derive(Clone)]
pub struct PoolHandle(Option<std::sync::Arc<rayon::ThreadPool>>);

impl PoolHandle {
    /// Runs `f` (the stepping loop) on a thread of the worker pool, or here without one. The
    /// pool's threads then never wait for a thread outside it: the serial parts of each step
    /// run on one worker while the others idle briefly, which saves waking the caller and a
    /// worker at every step (tens of microseconds each on a virtual machine).
    pub fn run<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match &self.0 {
            Some(p) => p.install(f),
            None => f(),
        }
    }
}

/// How to name the columns of the row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnNames {
    /// `instance.variable`
    Qualified,
    /// bare variable names (single FMU, like fmpy)
    Bare,
}

/// What the master is built from.
pub struct MasterSpec<'a> {
    pub fmus: Vec<std::sync::Arc<FmuFile>>,
    /// Per instance: its name and the index of its FMU in `fmus`.
    pub instances: Vec<(String, usize)>,
    pub wiring: &'a Wiring,
    /// Row columns (instance, variable index).
    pub columns: Vec<(usize, usize)>,
    /// Per column: read at every step (true) or only for the rows that are recorded, every
    /// `record_every` steps and the last (false). Empty: every column at every step.
    /// Connection sources are read at every step regardless.
    pub every_step: Vec<bool>,
    pub names: ColumnNames,
    /// External signals: (instance, variable index) inputs fed from store slots that the
    /// caller writes through [`Master::set_external`] (e.g. an input table).
    pub external: Vec<(usize, usize)>,
    pub logging_on: bool,
    /// Worker threads for stepping independent instances (1: no worker threads).
    pub threads: usize,
}

/// The default columns: every output (not String) of every instance, in instance order and
/// then ModelVariables order.
pub fn all_outputs(models: &[&ModelDescription]) -> Vec<(usize, usize)> {
    let mut cols = Vec::new();
    for (i, md) in models.iter().enumerate() {
        for (vi, v) in md.variables.iter().enumerate() {
            if v.causality == Causality::Output && v.ty != VarType::String {
                cols.push((i, vi));
            }
        }
    }
    cols
}

/// What a master of slaves created by the caller is built from ([`Master::with_slaves`]):
/// [`MasterSpec`] with the model descriptions instead of the FMU files, and the slaves.
pub struct SlaveSpec<'a, S> {
    pub models: Vec<Arc<ModelDescription>>,
    /// Per instance: its name and the index of its model in `models`.
    pub instances: Vec<(String, usize)>,
    /// Per instance, in the order of `instances`: its slave, not yet set up.
    pub slaves: Vec<S>,
    pub wiring: &'a Wiring,
    /// As in [`MasterSpec`].
    pub columns: Vec<(usize, usize)>,
    pub every_step: Vec<bool>,
    pub names: ColumnNames,
    pub external: Vec<(usize, usize)>,
    pub threads: usize,
}

impl Master<FmuSlave> {
    /// Instantiates every instance and lays out the store. Errors here are input errors
    /// (the binary refused to instantiate).
    pub fn new(spec: MasterSpec<'_>) -> anyhow::Result<Master> {
        Master::new_traced(spec, None)
    }

    /// [`Master::new`] in the child of an isolated run: every FMI call of instance `i`,
    /// from fmi2Instantiate on, is noted in slot `i` of `flight` (`crate::isolation`).
    pub(crate) fn new_traced(
        spec: MasterSpec<'_>,
        flight: Option<&'static crate::isolation::Shared>,
    ) -> anyhow::Result<Master> {
        Master::plan(spec)?.instantiate(flight)
    }

    /// The first half of [`Master::new`]: the plan, made from the descriptions, which are
    /// then dropped (unless the caller keeps them, as a campaign's cache does), so that they
    /// are gone before the instances take their memory.
    pub(crate) fn plan(spec: MasterSpec<'_>) -> anyhow::Result<Planned> {
        let MasterSpec {
            fmus,
            instances,
            wiring,
            columns,
            every_step,
            names,
            external,
            logging_on,
            threads,
        } = spec;
        let models: Vec<&ModelDescription> = fmus.iter().map(|f| f.desc()).collect();
        let plan = Plan::new(
            &models,
            &instances,
            wiring,
            &columns,
            &every_step,
            names,
            &external,
        )
        .map_err(|e| once_per_process(&fmus[e.fmu].path().display(), &e))?;
        Ok(Planned {
            parts: Parts {
                plan,
                start_names: StartNames::of(&models, &instances, &wiring.starts),
                binaries: fmus.iter().map(|f| f.binary()).collect(),
                schedule: Schedule::of(wiring, &models, &instances),
            },
            instances,
            logging_on,
            threads,
        })
    }
}

/// A run planned by [`Master::plan`], its instances not created yet.
pub(crate) struct Planned {
    parts: Parts,
    instances: Vec<(String, usize)>,
    logging_on: bool,
    threads: usize,
}

impl Planned {
    /// The time grid of the run.
    pub(crate) fn grid(&self) -> Grid {
        self.parts.schedule.grid
    }

    /// The FMU binaries the instances will be created from. Whoever hands the plan to
    /// another process keeps them: their unpacked folders are the instances' resources.
    pub(crate) fn binaries(&self) -> Vec<Arc<FmuBinary>> {
        self.parts.binaries.clone()
    }

    /// The second half of [`Master::new`]: instantiates every instance (noted on `flight`
    /// in an isolated run) and lays out the store.
    pub(crate) fn instantiate(
        self,
        flight: Option<&'static crate::isolation::Shared>,
    ) -> anyhow::Result<Master> {
        let Planned {
            parts,
            instances,
            logging_on,
            threads,
        } = self;
        let t0 = parts.schedule.grid.t0;
        let mut slaves = Vec::with_capacity(instances.len());
        for (i, (name, fi)) in instances.iter().enumerate() {
            let flight = flight.map(|f| f.flight(i));
            if let Some(f) = flight {
                let v3 = if parts.binaries[*fi].is_fmi3() {
                    crate::isolation::call::FMI3
                } else {
                    0
                };
                f.enter(crate::isolation::call::INSTANTIATE + v3, Some(t0));
            }
            let inst = parts.binaries[*fi].instantiate_any(name, logging_on);
            if let Some(f) = flight {
                f.leave(None);
            }
            slaves.push(FmuSlave::new(inst?, flight));
        }
        Master::assemble(parts, slaves, &instances, threads)
    }
}

impl Master<FmuSlave> {
    /// Frees every instance, in order, each fmi2FreeInstance noted on the flight page of an
    /// isolated run.
    pub(crate) fn free_instances(&mut self) {
        for u in self.units.drain(..) {
            u.inst.free();
        }
    }
}

/// The input error of an FMU instantiated twice that may only be instantiated once.
fn once_per_process(fmu: &dyn std::fmt::Display, e: &plan::OnlyOncePerProcess) -> anyhow::Error {
    crate::error::input(format!(
        "{fmu} declares canBeInstantiatedOnlyOncePerProcess=\"true\", but the scenario \
         instantiates it {} times ({}); use one instance of it",
        e.instances.len(),
        e.instances.join(", ")
    ))
}

impl<S: Slave> Master<S> {
    /// A master of the caller's slaves (e.g. [`crate::slave::mock::MockSlave`]s): the plan is
    /// made as in [`Master::new`], and `slaves[i]` plays instance `i`.
    pub fn with_slaves(spec: SlaveSpec<'_, S>) -> anyhow::Result<Master<S>> {
        let SlaveSpec {
            models,
            instances,
            slaves,
            wiring,
            columns,
            every_step,
            names,
            external,
            threads,
        } = spec;
        anyhow::ensure!(
            slaves.len() == instances.len(),
            "{} slaves for {} instances",
            slaves.len(),
            instances.len()
        );
        let descs: Vec<&ModelDescription> = models.iter().map(|m| &**m).collect();
        let plan = Plan::new(
            &descs,
            &instances,
            wiring,
            &columns,
            &every_step,
            names,
            &external,
        )
        .map_err(|e| once_per_process(&format!("model '{}'", models[e.fmu].model_name), &e))?;
        let parts = Parts {
            plan,
            start_names: StartNames::of(&descs, &instances, &wiring.starts),
            binaries: Vec::new(),
            schedule: Schedule::of(wiring, &descs, &instances),
        };
        Master::assemble(parts, slaves, &instances, threads)
    }

    /// The master of `slaves` wired by `parts.plan`, with its worker pool.
    fn assemble(
        parts: Parts,
        slaves: Vec<S>,
        instances: &[(String, usize)],
        threads: usize,
    ) -> anyhow::Result<Master<S>> {
        let Parts {
            plan,
            start_names,
            binaries,
            schedule,
        } = parts;
        if plan.store_len >= u32::MAX as usize || plan.columns.len() >= u32::MAX as usize {
            return Err(crate::error::input(format!(
                "the run needs {} values and {} columns; the master holds fewer than {} of each \
                 (its index lists are 32-bit): split the scenario",
                plan.store_len,
                plan.columns.len(),
                u32::MAX
            )));
        }
        let Plan {
            store_len,
            units: unit_plans,
            columns,
            stages,
            all_snap,
            all_snap_rest,
        } = plan;
        let n = instances.len();
        let units: Vec<Unit<S>> = unit_plans
            .into_iter()
            .zip(slaves)
            .map(|(p, inst)| Unit::new(p, inst))
            .collect();
        let pool = if threads > 1 && n > 1 {
            let p = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .thread_name(|i| format!("fmu-step-{i}"))
                .build()
                .map_err(|e| {
                    crate::error::input(format!(
                        "cannot start {threads} worker threads: {e}; use --threads 1"
                    ))
                })?;
            Some(std::sync::Arc::new(p))
        } else {
            None
        };
        let stages: Vec<Stage> = stages.into_iter().map(Stage::from).collect();
        log::debug!(
            "stages: {:?}",
            stages
                .iter()
                .map(|s| match s {
                    Stage::One(i) => format!("{i}"),
                    Stage::Many { members, .. } => format!("{}..x{}", members[0], members.len()),
                })
                .collect::<Vec<_>>()
        );
        Ok(Master {
            units,
            pool,
            stages,
            all_snap,
            all_snap_rest,
            jacobi_part: Partition::default(),
            stage_times: None,
            store: Store::new(store_len),
            scratch: Vec::new(),
            row: vec![0.0; columns.len()],
            columns: column_names(columns),
            order: schedule.order,
            algorithm: schedule.algorithm,
            grid: schedule.grid,
            instance_fmu: instances.iter().map(|(_, f)| *f).collect(),
            starts: schedule.starts,
            start_names,
            binaries,
        })
    }

    /// The stages of the Gauss–Seidel order: (stepped as `Stage::Many`, its instances).
    #[cfg(test)]
    pub(crate) fn stage_members(&self) -> Vec<(bool, Vec<usize>)> {
        self.stages
            .iter()
            .map(|s| match s {
                Stage::One(i) => (false, vec![*i]),
                Stage::Many { members, .. } => (true, members.clone()),
            })
            .collect()
    }

    /// Where to run the stepping loop: see [`PoolHandle::run`].
    /// From now on, sums the wall time of the stages by kind ([`Master::stage_times`]). Two
    /// clock reads per stage and step: off unless asked for.
    pub fn time_stages(&mut self) {
        self.stage_times.get_or_insert_with(StageTimes::default);
    }

    /// The stages' wall time so far, if [`Master::time_stages`] was called.
    pub fn stage_times(&self) -> Option<StageTimes> {
        self.stage_times
    }

    pub fn pool_handle(&self) -> PoolHandle {
        PoolHandle(self.pool.clone())
    }

    /// Column names of [`Master::row`].
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The current row.
    pub fn row(&self) -> &[f64] {
        &self.row
    }

    /// The time grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Store slots of the external signals, in the order given to [`Master::new`].
    pub fn set_external(&mut self, n_external: usize, values: impl IntoIterator<Item = f64>) {
        let first = self.store.len() - n_external;
        for (j, x) in values.into_iter().take(n_external).enumerate() {
            self.store.set(first + j, x);
        }
    }

    /// Setup experiment, initialization mode, start values, exit initialization, initial
    /// read of all outputs and the initial exchange.
    pub fn initialize(&mut self) -> Result<(), Failure> {
        self.initialize_begin()?;
        self.initialize_end(false)
    }

    /// `fmi2SetupExperiment`, `fmi2EnterInitializationMode` and the start values.
    pub fn initialize_begin(&mut self) -> Result<(), Failure> {
        let t0 = self.grid.t0;
        let stop = self.grid.stop;
        for i in 0..self.units.len() {
            let names = &self.start_names[self.instance_fmu[i]];
            let u = &mut self.units[i];
            let r = u.inst.setup_experiment(t0, stop);
            u.check(r, "fmi2SetupExperiment", t0)?;
            let r = u.inst.enter_initialization_mode();
            u.check(r, "fmi2EnterInitializationMode", t0)?;
            u.apply_start_values(names, &self.starts[i], t0)?;
        }
        Ok(())
    }

    /// Optionally sets the connected/external inputs in initialization mode (the
    /// single-FMU simulate does, like fmpy), exits initialization mode, reads every
    /// instance's outputs and does the initial exchange.
    pub fn initialize_end(&mut self, set_inputs_in_init: bool) -> Result<(), Failure> {
        let t0 = self.grid.t0;
        let Master {
            units,
            store,
            scratch,
            ..
        } = self;
        if set_inputs_in_init {
            for u in units.iter_mut() {
                u.set_inputs(store, t0, scratch)?;
            }
        }
        for u in units.iter_mut() {
            let r = u.inst.exit_initialization_mode();
            u.check(r, "fmi2ExitInitializationMode", t0)?;
            u.initialized = true;
        }
        for u in units.iter_mut() {
            u.fetch(store, t0, true, scratch)?;
        }
        self.exchange(t0)
    }

    /// Feedthrough instances, in order: set inputs, read outputs.
    fn exchange(&mut self, t: f64) -> Result<(), Failure> {
        let Master {
            units,
            store,
            order,
            scratch,
            ..
        } = self;
        for &i in order.iter() {
            let u = &mut units[i];
            if u.feedthrough {
                u.set_inputs(store, t, scratch)?;
                u.fetch(store, t, true, scratch)?;
            }
        }
        Ok(())
    }

    /// One communication step from t_k; afterwards [`Master::row`] holds the row of t_k.
    pub fn step(&mut self, k: u64) -> Result<(), Failure> {
        self.step_with(k, |_| {})
    }

    /// One communication step from t_k that hands the row of t_k to `observe` as soon as it
    /// is complete: while the last stage's instances step on the pool, the row is taken and
    /// observed beside them (it reads values of t_k, which the stepping instances no longer
    /// change in the store). `observe` is called once, unless an instance failed before the
    /// row was complete; it is also called when the step that follows the row fails, since
    /// the values of t_k are valid.
    pub fn step_with<F: FnOnce(&[f64]) + Send>(&mut self, k: u64, observe: F) -> Result<(), Failure> {
        let t = self.grid.t(k);
        let t_next = self.grid.t(k + 1);
        let h = self.grid.step_size(k);
        // The row of t_k+1 is recorded (or the last): read every column for it.
        let full = (k + 1).is_multiple_of(self.grid.record_every) || k + 1 >= self.grid.n_steps;
        let Master {
            units,
            store,
            scratch,
            row,
            stages,
            pool,
            algorithm,
            all_snap,
            all_snap_rest,
            jacobi_part,
            stage_times,
            ..
        } = self;
        // A feedthrough instance is read at t_k for the row of t_k.
        let full_now = k.is_multiple_of(self.grid.record_every);
        let mut observe = Some(observe);
        match algorithm {
            Algorithm::GaussSeidel => {
                let last = stages.len().saturating_sub(1);
                // While the serial stages run, keep a worker awake for the parallel one.
                let awake = match (pool.as_ref(), stages.first()) {
                    (Some(p), Some(Stage::One(_)))
                        if stages.iter().any(|s| {
                            matches!(s, Stage::Many { members, .. }
                                if members.len() >= MIN_UNITS_PER_THREAD * p.current_num_threads())
                        }) =>
                    {
                        Some(KeepAwake::spawn(p))
                    }
                    _ => None,
                };
                for (si, stage) in stages.iter_mut().enumerate() {
                    let _clock = StageClock::start(stage_times.as_mut().map(|s| match stage {
                        Stage::One(_) => &mut s.serial_s,
                        Stage::Many { .. } => &mut s.parallel_s,
                    }));
                    match stage {
                        Stage::One(i) => {
                            let u = &mut units[*i];
                            u.set_inputs(store, t, scratch)?;
                            if u.feedthrough {
                                u.fetch(store, t, full_now, scratch)?;
                            }
                            u.snapshot(store, row, full_now);
                            if si == last {
                                if let Some(f) = observe.take() {
                                    f(row);
                                }
                            }
                            u.do_step(t, h)?;
                            if !u.feedthrough {
                                u.fetch(store, t_next, full, scratch)?;
                            }
                        }
                        Stage::Many {
                            members,
                            mask,
                            snap,
                            snap_rest,
                            part,
                        } => {
                            let (members, mask) = (&*members, &*mask);
                            let rest: &[(u32, u32)] = if full_now { snap_rest } else { &[] };
                            let snap = snap.iter().chain(rest);
                            // Nobody in the stage reads what another writes, so the row can be
                            // taken first and the outputs published after everyone stepped.
                            let f = if si == last { observe.take() } else { None };
                            let on_pool = pool.as_ref().is_some_and(|p| {
                                members.len() >= MIN_UNITS_PER_THREAD * p.current_num_threads()
                            });
                            if let Some(a) = &awake {
                                a.release();
                            }
                            if !on_pool {
                                // One after the other on this thread: each instance's outputs
                                // go straight to the store while its data is in the cache.
                                for &(r, s) in snap {
                                    row[r as usize] = store.get(s as usize);
                                }
                                if let Some(f) = f {
                                    f(row);
                                }
                                for &i in members {
                                    let u = &mut units[i];
                                    u.set_inputs(store, t, scratch)?;
                                    u.do_step(t, h)?;
                                    u.fetch(store, t_next, full, scratch)?;
                                }
                                continue;
                            }
                            let row_ref: &mut Vec<f64> = row;
                            let store_ref: &Store = store;
                            let published = advance_masked(
                                pool,
                                part,
                                units,
                                store_ref,
                                Some(mask),
                                members.len(),
                                t,
                                h,
                                t_next,
                                full,
                                true,
                                || {
                                    for &(r, s) in snap {
                                        row_ref[r as usize] = store_ref.get(s as usize);
                                    }
                                    if let Some(f) = f {
                                        f(row_ref);
                                    }
                                },
                            );
                            first_failure(units, members.iter().copied())?;
                            if !published {
                                for &i in members {
                                    units[i].publish(store);
                                }
                            }
                        }
                    }
                }
            }
            Algorithm::Jacobi => {
                // Everyone reads the values of t_k: outputs are published only after all
                // instances stepped.
                let n = units.len();
                let row_ref: &mut Vec<f64> = row;
                let store_ref: &Store = store;
                let f = observe.take();
                let _clock = StageClock::start(stage_times.as_mut().map(|s| &mut s.parallel_s));
                advance_masked(
                    pool,
                    jacobi_part,
                    units,
                    store_ref,
                    None,
                    n,
                    t,
                    h,
                    t_next,
                    full,
                    false,
                    || {
                        let rest: &[(u32, u32)] = if full_now { all_snap_rest } else { &[] };
                        for &(r, s) in all_snap.iter().chain(rest) {
                            row_ref[r as usize] = store_ref.get(s as usize);
                        }
                        if let Some(f) = f {
                            f(row_ref);
                        }
                    },
                );
                first_failure(units, 0..n)?;
                for u in units.iter() {
                    u.publish(store);
                }
            }
        }
        if let Some(f) = observe.take() {
            f(row);
        }
        Ok(())
    }

    /// The row of t_k at the end of a run (k = N) or at an interrupt.
    pub fn final_row(&mut self, k: u64) -> Result<(), Failure> {
        let t = self.grid.t(k);
        let gs = self.algorithm == Algorithm::GaussSeidel;
        {
            // An interrupt can come after a step that read only the every-step columns.
            let Master {
                units,
                store,
                scratch,
                ..
            } = self;
            for u in units.iter_mut().filter(|u| !(gs && u.feedthrough)) {
                u.fetch(store, t, true, scratch)?;
            }
        }
        if gs {
            self.exchange(t)?;
        }
        let Master {
            units, store, row, ..
        } = self;
        for u in units.iter() {
            u.snapshot(store, row, true);
        }
        Ok(())
    }

    /// Snapshot of every column without any FMI call (the simulate command records the
    /// values read after each step, like fmpy).
    pub fn snapshot_all(&mut self) {
        let Master {
            units, store, row, ..
        } = self;
        for u in units.iter() {
            u.snapshot(store, row, true);
        }
    }

    /// Single-FMU stepping in fmpy's order: set inputs (from the store), step, read.
    pub fn step_simple(&mut self, k: u64) -> Result<(), Failure> {
        let t = self.grid.t(k);
        let t_next = self.grid.t(k + 1);
        let h = self.grid.step_size(k);
        let Master {
            units,
            store,
            scratch,
            ..
        } = self;
        for u in units.iter_mut() {
            u.set_inputs(store, t, scratch)?;
        }
        for u in units.iter_mut() {
            u.do_step(t, h)?;
        }
        for u in units.iter_mut() {
            u.fetch(store, t_next, true, scratch)?;
        }
        Ok(())
    }

    /// The master's state between two steps: every instance's serialised FMU state, the
    /// store and the row (a container FMU's `fmi2GetFMUstate`). `t` is the time, for the
    /// failure's message.
    pub fn save_state(&mut self, t: f64) -> Result<MasterState, Failure> {
        let mut units = Vec::with_capacity(self.units.len());
        for u in self.units.iter_mut() {
            let r = u.inst.save_state();
            let bytes = match r {
                Ok(b) => b,
                Err(e) => {
                    u.check(Err(e), "fmi2SerializeFMUstate", t)?;
                    Vec::new()
                }
            };
            units.push(bytes);
        }
        Ok(MasterState {
            units,
            store: (0..self.store.len())
                .map(|i| self.store.get(i).to_bits())
                .collect(),
            row: self.row.iter().map(|x| x.to_bits()).collect(),
        })
    }

    /// Sets a state [`Master::save_state`] gave (of this master or of one built from the
    /// same scenario): the instances may be fresh (instantiated only), as FMI 2.0 allows
    /// fmi2SetFMUstate there.
    pub fn load_state(&mut self, s: &MasterState, t: f64) -> Result<(), Failure> {
        if s.units.len() != self.units.len()
            || s.store.len() != self.store.len()
            || s.row.len() != self.row.len()
        {
            return Err(Failure {
                instance: String::new(),
                call: "fmi2SetFMUstate",
                time: t,
                status: "fmi2Error",
                detail: Some(format!(
                    "the state holds {} instances, {} values and {} columns, this master {}, {} \
                     and {}",
                    s.units.len(),
                    s.store.len(),
                    s.row.len(),
                    self.units.len(),
                    self.store.len(),
                    self.row.len()
                )),
            });
        }
        for (u, bytes) in self.units.iter_mut().zip(&s.units) {
            let r = u.inst.load_state(bytes);
            u.check(r, "fmi2SetFMUstate", t)?;
            u.initialized = true;
            u.health = Health::Ok;
        }
        for (i, &x) in s.store.iter().enumerate() {
            self.store.set(i, f64::from_bits(x));
        }
        for (r, &x) in self.row.iter_mut().zip(&s.row) {
            *r = f64::from_bits(x);
        }
        Ok(())
    }

    /// Terminates every instance that can still be terminated. Instances are freed when the
    /// master is dropped.
    pub fn shutdown(&mut self) {
        for u in self.units.iter_mut() {
            if u.health == Health::Broken || !u.initialized {
                continue;
            }
            if let Err(e) = u.inst.terminate() {
                log::warn!(
                    "instance '{}': fmi2Terminate returned {}",
                    u.name,
                    status_name(&e)
                );
            }
        }
    }

    /// Instance names.
    pub fn instance_names(&self) -> impl Iterator<Item = &str> {
        self.units.iter().map(|u| u.name.as_str())
    }

    /// Number of fmi2Warning statuses seen per instance.
    pub fn warning_counts(&self) -> Vec<(String, u32)> {
        self.units
            .iter()
            .filter(|u| u.warnings > 0)
            .map(|u| (u.name.clone(), u.warnings))
            .collect()
    }
}
