//! What the two call-sequence fuzzers (`fuzz.rs` over the FMI 2.0 exports, `fuzz3.rs`
//! over the FMI 3.0 ones) share: the environment knobs, the splitmix64 generator, the
//! variables of an FMU sorted into pools, the value and argument generators drawn from
//! them, the shadow's states, the counters, and the loop that runs the sequences and
//! prints a failing one's seed, number and trace. Every generator draws exactly what
//! `fuzz.rs` drew before it was shared, so its sequences are unchanged.
//!
//! Included with `#[macro_use] #[path = "common/fuzzing.rs"] mod fuzzing;` (the macros
//! `ensure!` and `trace!` are textually scoped).
#![allow(dead_code)]

use std::time::Instant;

use fmi2_slave::{Causality, Start, VarType, Variable};

use crate::common::{Kind, H, T0};

/// `return Err(format!(...))` unless the condition holds.
macro_rules! ensure {
    ($cond:expr, $($arg:tt)*) => {
        if !$cond {
            return Err(format!($($arg)*));
        }
    };
}

/// Appends a line to the sequence's trace, when it keeps one.
macro_rules! trace {
    ($s:expr, $($arg:tt)*) => {
        if let Some(t) = $s.trace.as_mut() {
            t.push(format!($($arg)*));
        }
    };
}

pub fn env_u64(name: &str) -> Option<u64> {
    let v = std::env::var(name).ok()?;
    let t = v.trim().replace('_', "");
    let parsed = match t.strip_prefix("0x") {
        Some(hex) => u64::from_str_radix(hex, 16),
        None => t.parse(),
    };
    Some(parsed.unwrap_or_else(|_| panic!("{name}={v:?} is not a number")))
}

/// splitmix64: tiny, fast, and good enough to drive a fuzzer deterministically.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        let mut r = Rng(seed);
        r.next_u64();
        r
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }

    pub fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
        xs[self.below(xs.len())]
    }
}

/// The seed of sequence `k` of `kind`; `salt` separates the fuzzers' streams (0 for
/// `fuzz.rs`, whose streams predate the salt).
pub fn sequence_seed(base: u64, kind: Kind, k: u64, salt: u64) -> u64 {
    let mut r = Rng::new(base ^ salt ^ (kind as u64 + 1).wrapping_mul(0xa076_1d64_78bd_642f));
    r.next_u64() ^ k.wrapping_mul(0xe703_7ed1_a0b4_28db)
}

// ---------------------------------------------------------------------------------------
// What the fuzzers know about an FMU.

pub struct Vars {
    pub kind: Kind,
    pub n: u32,
    pub reals: Vec<u32>,
    pub inputs: Vec<u32>,
    pub outputs: Vec<u32>,
    /// Real parameters, without `max_internal_step` (see [`Vars::max_step`]).
    pub params: Vec<u32>,
    /// `max_internal_step` is only set to values that keep every step cheap.
    pub max_step: Option<u32>,
    pub ints: Vec<u32>,
    pub bools: Vec<u32>,
    pub strings: Vec<u32>,
}

impl Vars {
    pub fn new(kind: Kind) -> Vars {
        let max_step = kind.desc().vars.find("max_internal_step").map(|v| v as u32);
        let params = kind.vrs_where(|v| v.ty == VarType::Real && v.causality == Causality::Parameter);
        Vars {
            kind,
            n: kind.desc().vars.len() as u32,
            reals: kind.reals(),
            inputs: kind.inputs(),
            outputs: kind.outputs(),
            params: params.into_iter().filter(|v| Some(*v) != max_step).collect(),
            max_step,
            ints: kind.vrs_where(|v| v.ty == VarType::Integer),
            bools: kind.vrs_where(|v| v.ty == VarType::Boolean),
            strings: kind.vrs_where(|v| v.ty == VarType::String),
        }
    }

    pub fn var(&self, vr: u32) -> Option<&'static Variable> {
        self.kind.desc().vars.get(vr as usize)
    }

    pub fn of_type(&self, ty: VarType) -> &[u32] {
        match ty {
            VarType::Real => &self.reals,
            // the export layer has no Enumeration variables (VarTable::push refuses them)
            VarType::Integer | VarType::Enumeration => &self.ints,
            VarType::Boolean => &self.bools,
            VarType::String => &self.strings,
        }
    }
}

/// The states of the shadow state machine (FMI 2.0 names; in FMI 3.0 terms Instantiated,
/// Initialization Mode, Step Mode, Terminated, and the state after an fmi3Error).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fsm {
    Instantiated,
    Init,
    Step,
    Terminated,
    Error,
}

/// The tolerance of the layer for matching a communication point (instance.rs).
pub fn tol(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
}

pub fn settable(v: &Variable, fsm: Fsm) -> bool {
    match fsm {
        Fsm::Instantiated | Fsm::Init => v.settable_before_init(),
        Fsm::Step => v.settable_after_init(),
        _ => false,
    }
}

pub fn in_range(v: &Variable, x: f64) -> bool {
    !(v.min.is_some_and(|m| x < m) || v.max.is_some_and(|m| x > m))
}

pub fn nullable<T>(v: &[T], null: bool) -> *const T {
    if null {
        std::ptr::null()
    } else {
        v.as_ptr()
    }
}

pub fn nullable_mut<T>(v: &mut [T], null: bool) -> *mut T {
    if null {
        std::ptr::null_mut()
    } else {
        v.as_mut_ptr()
    }
}

// ---------------------------------------------------------------------------------------
// The value pools.

/// A communication point: mostly the right one, sometimes slightly off (inside and
/// outside the layer's tolerance), far off or not finite.
pub fn time_point(rng: &mut Rng, time: f64) -> f64 {
    match rng.below(40) {
        0 => time + 0.5,
        1 => time - H,
        2 => f64::NAN,
        3 => f64::INFINITY,
        4 => -time - 1.0,
        5 => time + 0.4 * tol(time),
        6 => time + 3.0 * tol(time),
        _ => time,
    }
}

/// A communication step size: mostly H, sometimes zero, negative, not finite, subnormal,
/// or too large for the layer's limit of 10⁷ internal steps.
pub fn step_size(rng: &mut Rng) -> f64 {
    match rng.below(40) {
        0 => 0.0,
        1 => -H,
        2 => f64::NAN,
        3 => f64::INFINITY,
        4 => f64::NEG_INFINITY,
        5 => 1e5,
        6 => 1e9,
        7 => 1e300,
        8 => f64::MAX,
        9 => 5e-324,
        10 => 2.0 * H,
        11 => 5.0 * H,
        12 => 0.01,
        13 => 0.1,
        _ => H,
    }
}

/// The length of a getter's or setter's arrays.
pub fn count(rng: &mut Rng) -> usize {
    match rng.below(20) {
        0 => 0,
        1 => 40,
        2..=4 => 1,
        _ => 1 + rng.below(5),
    }
}

/// Value references: mostly from `pool`, some of another type, unknown or huge.
pub fn vrs(rng: &mut Rng, vars: &Vars, pool: &[u32], n: usize, ty: VarType) -> Vec<u32> {
    let n_vars = vars.n;
    (0..n)
        .map(|_| match rng.below(40) {
            0 => n_vars,
            1 => u32::MAX,
            2 => 1_000_000,
            3 | 4 => rng.below(n_vars as usize) as u32,
            5 if ty != VarType::Real => rng.pick(&vars.reals),
            _ if pool.is_empty() => rng.below(n_vars as usize) as u32,
            _ => pool[rng.below(pool.len())],
        })
        .collect()
}

/// A value for Real `vr`: valid, out of range, non-finite or huge; for a parameter mostly
/// near its start value; for the actuator fault window mostly an edge inside the few steps
/// a sequence makes, so that faults switch on and off while it runs.
pub fn real_value(rng: &mut Rng, vars: &Vars, vr: u32) -> f64 {
    let v = vars.var(vr);
    if Some(vr) == vars.max_step {
        return rng.pick(&[1e-3, 1e-3, 2e-3, 1e9, 0.0, -1.0, f64::NAN]);
    }
    let start = match v.and_then(|v| v.start.as_ref()) {
        Some(Start::Real(x)) => *x,
        _ => 0.0,
    };
    let min = v.and_then(|v| v.min);
    let max = v.and_then(|v| v.max);
    if v.is_some_and(|v| v.name.starts_with("act_fault_")) {
        return rng.pick(&[
            T0,
            T0 + 3.0 * H,
            T0 + 10.0 * H,
            T0 + 40.0 * H,
            -1.0,
            1e300,
            f64::NAN,
            f64::INFINITY,
        ]);
    }
    match rng.below(40) {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => f64::NEG_INFINITY,
        3 => min.map_or(-1e300, |m| m - 1.0),
        4 => max.filter(|m| m.is_finite()).map_or(1e300, |m| m + 1.0),
        5 => min.unwrap_or(0.0),
        6 => -start,
        7..=19 if v.is_some_and(|v| v.causality == Causality::Parameter) => start * (0.5 + 1.5 * rng.unit()),
        _ => (rng.unit() - 0.5) * rng.pick(&[0.02, 0.2, 2.0, 20.0]),
    }
}

pub fn string_value(rng: &mut Rng) -> &'static str {
    rng.pick(&[
        "observer",
        "observer",
        "leader",
        "observer_naive",
        "bogus",
        "",
        "%s%n%x",
    ])
}

pub const CATEGORIES: [&str; 5] = [
    "logEvents",
    "logStatusWarning",
    "logStatusError",
    "logStatusFatal",
    "logCalls",
];

/// FNV-1a of a string: what the fuzzers compare of a string value.
pub fn text_hash(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    })
}

// ---------------------------------------------------------------------------------------
// Counting and running.

#[derive(Default, Clone, Copy)]
pub struct Stats {
    pub sequences: u64,
    pub calls: u64,
    pub illegal: u64,
    pub legal_errors: u64,
    pub compared: u64,
}

impl Stats {
    pub fn add(&mut self, o: &Stats) {
        self.sequences += o.sequences;
        self.calls += o.calls;
        self.illegal += o.illegal;
        self.legal_errors += o.legal_errors;
        self.compared += o.compared;
    }
}

/// One generated sequence of calls.
pub trait Sequence {
    fn run(&mut self) -> Result<(), String>;
    /// The trace, when the sequence was made with one.
    fn take_trace(&mut self) -> Option<Vec<String>>;
    fn stats(&self) -> Stats;
}

/// What a fuzzer run is: its test binary and test, the FMU, the sequences to run.
pub struct Campaign<'a> {
    /// `fuzz` or `fuzz3`: the test binary, for the reproduction command.
    pub binary: &'a str,
    pub test: String,
    pub kind: Kind,
    pub sequences: u64,
    pub seed: u64,
    pub only: Option<u64>,
}

/// Runs the sequences `make(seed, with_trace)` builds; a failing one is run again with a
/// trace (the generator is deterministic) and reported with its seed, number and trace.
/// With `FUZZ_ONLY` the one sequence's trace is printed.
pub fn run_campaign<S: Sequence>(
    c: &Campaign,
    seed_of: impl Fn(u64) -> u64,
    make: impl Fn(u64, bool) -> S,
) -> Stats {
    let started = Instant::now();
    let mut stats = Stats::default();
    let range = match c.only {
        Some(k) => k..k + 1,
        None => 0..c.sequences,
    };
    let kind = c.kind;
    for k in range {
        let s = seed_of(k);
        let mut seq = make(s, c.only.is_some());
        let r = seq.run();
        if let Some(t) = seq.take_trace() {
            eprintln!("{kind:?} sequence {k}:\n  {}", t.join("\n  "));
        }
        if let Err(e) = r {
            drop(seq);
            let mut again = make(s, true);
            let _ = again.run();
            let trace = again.take_trace().unwrap_or_default();
            drop(again);
            panic!(
                "{kind:?}: sequence {k} failed: {e}\nreproduce with FUZZ_SEED={:#x} FUZZ_ONLY={k} cargo test \
                 --release -p abi-tests --test {} {} -- --nocapture\ntrace ({} calls):\n  {}",
                c.seed,
                c.binary,
                c.test,
                trace.len(),
                trace.join("\n  ")
            );
        }
        stats.add(&seq.stats());
    }
    eprintln!(
        "{} {}: {} sequences (seed {:#x}), {} calls ({} illegal, {} legal calls that failed in the model, \
         {} comparisons with the clean twin) in {:.2} s",
        c.binary,
        kind.identifier(),
        stats.sequences,
        c.seed,
        stats.calls,
        stats.illegal,
        stats.legal_errors,
        stats.compared,
        started.elapsed().as_secs_f64()
    );
    stats
}
