//! Crash and hang isolation: the master in a child process, the observers in the caller's.
//!
//! A foreign FMU's binary runs in our address space: if it writes through a bad pointer,
//! aborts, calls `exit()` or never returns from a call, an in-process master dies or hangs
//! with it, and the rows it had not yet written are lost. With isolation
//! ([`Isolation`], decided per run), [`crate::execution::run_scenario_with`] and
//! [`crate::simulate_fmu`] load the FMU files and lay out the run as usual, then `fork()`
//! before any instance exists. The child instantiates and steps the master exactly as the
//! in-process path does; the parent runs every observer (results.csv, the checks, a study's
//! metrics) on the rows the child streams to it, so the observers' state survives the
//! child.
//!
//! Both share one anonymous `MAP_SHARED` mapping, words of `AtomicU64`:
//! * a ring of fixed-size records (`observe` and `step_complete` of every communication
//!   point, with the row), written by the child and read by the parent (single producer,
//!   single consumer, a release store of the head per record: no system call per row);
//! * a *flight page*: per instance, the FMI call in flight, its sequence number and the
//!   instance's time, stored by `Flight` around every call (a few plain stores), and the
//!   instance whose thread took a fatal signal (stored by the child's signal handler);
//! * the parent's requests: stop (an observer ended the run) and cancel (Ctrl-C).
//!
//! The parent watches the flight page: a call whose sequence number has not moved for
//! longer than the call timeout is a hang, and the parent kills the child. When the child
//! dies without its summary (sent through a pipe once the stepping is over), the parent
//! words the failure from the wait status and the flight page: which instance, which file,
//! which call, which signal or exit status, at what time. The rows streamed until then are
//! exactly the rows an in-process run would have written before a failing step.

use std::io::{Read, Write};
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
use std::sync::atomic::{AtomicPtr, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use anyhow::Result;
use serde::{Deserialize, Serialize};

use crate::observer::Observer;
use crate::scenario::{FmuSource, Scenario};

/// Held while an isolated run forks, while an FMU's library is loaded or unloaded
/// (`FmuFile`), and by whoever starts a process in a program that also forks isolated runs
/// from other threads (the test harnesses). A fork while another thread's dlopen or
/// dlclose changes the dynamic linker's list of objects leaves the child a list in that
/// state, and the child's own dlopen (each instance binds the library) then fails the
/// linker's consistency assertion and exits with 127 ("Inconsistency detected by ld.so:
/// dl-open.c … RT_CONSISTENT", seen in the tests). Hold it around `Command::spawn` only,
/// not while waiting for the process.
pub fn spawn_guard() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

/// Whether a run's master runs in a child process (see the module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Isolation {
    /// Isolated when the run uses an FMU file that is not one of the project's builtin
    /// FMUs (`builtin:` in the scenario); `simulate` always isolates.
    #[default]
    Auto,
    /// Always in a child process.
    Always,
    /// Always in this process (a crashing FMU takes the orchestrator with it).
    Never,
}

impl std::str::FromStr for Isolation {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "auto" => Ok(Isolation::Auto),
            "always" => Ok(Isolation::Always),
            "never" => Ok(Isolation::Never),
            _ => Err(format!("{s:?} is no isolation; use auto, always or never")),
        }
    }
}

impl Isolation {
    /// Whether a run of `sc` is isolated.
    pub fn isolates(self, sc: &Scenario) -> bool {
        match self {
            Isolation::Auto => uses_foreign_fmus(sc),
            Isolation::Always => true,
            Isolation::Never => false,
        }
    }
}

/// The call timeout of an isolated run unless the caller gives one: far longer than any
/// communication step of a sane FMU, short enough that a hung campaign case is noticed.
pub const DEFAULT_CALL_TIMEOUT: Duration = Duration::from_secs(60);

/// Whether an instance of `sc` uses an FMU file rather than a builtin FMU.
pub fn uses_foreign_fmus(sc: &Scenario) -> bool {
    sc.instances
        .iter()
        .any(|i| !matches!(sc.fmu_source(&i.fmu), Ok(FmuSource::Builtin(_))))
}

/// The FMI calls the flight page names (index = the id stored).
const CALLS: [&str; 15] = [
    "no call",
    "fmi2Instantiate",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2DoStep",
    "fmi2Terminate",
    "fmi2FreeInstance",
];

/// Ids of [`CALLS`].
pub(crate) mod call {
    pub(crate) const INSTANTIATE: u64 = 1;
    pub(crate) const SETUP_EXPERIMENT: u64 = 2;
    pub(crate) const ENTER_INIT: u64 = 3;
    pub(crate) const EXIT_INIT: u64 = 4;
    pub(crate) const SET_REAL: u64 = 5;
    pub(crate) const SET_INTEGER: u64 = 6;
    pub(crate) const SET_BOOLEAN: u64 = 7;
    pub(crate) const SET_STRING: u64 = 8;
    pub(crate) const GET_REAL: u64 = 9;
    pub(crate) const GET_INTEGER: u64 = 10;
    pub(crate) const GET_BOOLEAN: u64 = 11;
    pub(crate) const DO_STEP: u64 = 12;
    pub(crate) const TERMINATE: u64 = 13;
    pub(crate) const FREE_INSTANCE: u64 = 14;
    /// Added to an id for a call of an FMI 3.0 instance.
    pub(crate) const FMI3: u64 = 100;
}

// Word layout of the mapping. The head and the tail of the ring and each slot sit on
// cache lines of their own: they are written by different threads or processes.
const W_CANCEL: usize = 0;
const W_STOP: usize = 1;
/// Slot index + 1 of the instance whose thread took a fatal signal (0: none known).
const W_CULPRIT: usize = 2;
const W_HEAD: usize = 8;
const W_TAIL: usize = 16;
const W_SLOTS: usize = 24;
/// Per slot: sequence number, call id (0: none), the instance's time (f64 bits).
const SLOT_WORDS: usize = 8;
/// Per record: tag, k, t (f64 bits), flags; then the row.
const RECORD_HEAD: usize = 4;
const RING_BYTES: usize = 8 << 20;

const TAG_READY: u64 = 1;
const TAG_OBSERVE: u64 = 2;
const TAG_COMPLETE: u64 = 3;
const FLAG_RECORDED: u64 = 1;
const FLAG_LAST: u64 = 2;
/// The record holds the whole row (else: an observe record holds the columns read at every
/// step, a step-complete record none, its row being the one observed last).
const FLAG_ROW: u64 = 4;

/// The mapping shared by the parent and the child.
pub(crate) struct Shared {
    ptr: *mut AtomicU64,
    words: usize,
    slots: usize,
    stride: usize,
    capacity: u64,
}

// SAFETY: the mapping is only accessed through atomics; the pointer is owned by this value
// (unmapped in Drop, in the parent) and never freed while a reference to it is alive.
unsafe impl Send for Shared {}
// SAFETY: as above: every access is an atomic operation.
unsafe impl Sync for Shared {}

impl Shared {
    /// A mapping with `slots` instance slots and a ring of rows of `columns` values.
    pub(crate) fn new(slots: usize, columns: usize) -> Result<Shared> {
        let stride = RECORD_HEAD + columns;
        let capacity = (RING_BYTES / 8 / stride).max(16);
        let words = W_SLOTS + slots * SLOT_WORDS + capacity * stride;
        // SAFETY: an anonymous shared mapping of a fresh region; the result is checked.
        let p = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                words * 8,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED | libc::MAP_ANONYMOUS,
                -1,
                0,
            )
        };
        if p == libc::MAP_FAILED {
            return Err(anyhow::anyhow!(
                "cannot map {} MB of shared memory for the isolated run: {}; run with \
                 --isolation never",
                (words * 8) >> 20,
                std::io::Error::last_os_error()
            ));
        }
        Ok(Shared {
            ptr: p.cast(),
            words,
            slots,
            stride,
            capacity: capacity as u64,
        })
    }

    fn words(&self) -> &[AtomicU64] {
        // SAFETY: `ptr` is a page-aligned, zero-filled mapping of `words` 8-byte words that
        // lives as long as `self`; AtomicU64 has the size and alignment of u64 and every
        // access (here and in the other process) is atomic.
        unsafe { std::slice::from_raw_parts(self.ptr, self.words) }
    }

    fn word(&self, i: usize) -> &AtomicU64 {
        &self.words()[i]
    }

    fn slot(&self, i: usize) -> &[AtomicU64] {
        let base = W_SLOTS + i * SLOT_WORDS;
        &self.words()[base..base + 3]
    }

    fn record(&self, seq: u64) -> &[AtomicU64] {
        let base = W_SLOTS + self.slots * SLOT_WORDS + (seq % self.capacity) as usize * self.stride;
        &self.words()[base..base + self.stride]
    }

    /// The parent asked the child to stop at its next communication point (Ctrl-C).
    pub(crate) fn cancelled(&self) -> bool {
        self.word(W_CANCEL).load(Ordering::Relaxed) != 0
    }

    /// Asks the child to stop at its next communication point.
    pub(crate) fn cancel(&self) {
        self.word(W_CANCEL).store(1, Ordering::Relaxed);
    }

    /// The parent reads no more rows (an observer of its ended the run).
    pub(crate) fn stopped(&self) -> bool {
        self.word(W_STOP).load(Ordering::Relaxed) != 0
    }

    /// The flight recorder of instance `i`, for the child's lifetime.
    pub(crate) fn flight(&'static self, i: usize) -> Flight {
        Flight {
            slot: self.slot(i),
            index: i as u64,
        }
    }
}

impl Drop for Shared {
    fn drop(&mut self) {
        // SAFETY: the mapping made in `new`, of that length; no reference into it outlives
        // `self` (references are tied to `&self`).
        unsafe {
            libc::munmap(self.ptr.cast(), self.words * 8);
        }
    }
}

thread_local! {
    /// Slot + 1 of the instance this thread is calling (0: none), for the signal handler.
    static CURRENT: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// Where the signal handler stores the culprit (set in the child only).
static CULPRIT: AtomicPtr<AtomicU64> = AtomicPtr::new(std::ptr::null_mut());

/// The flight page slot of one instance: what it is calling.
#[derive(Clone, Copy)]
pub(crate) struct Flight {
    slot: &'static [AtomicU64],
    index: u64,
}

impl Flight {
    /// Before call `id`; `time`: the instance's time, if the call says it.
    #[inline]
    pub(crate) fn enter(&self, id: u64, time: Option<f64>) {
        CURRENT.with(|c| c.set(self.index + 1));
        let s = self.slot;
        s[0].store(s[0].load(Ordering::Relaxed).wrapping_add(1), Ordering::Relaxed);
        if let Some(t) = time {
            s[2].store(t.to_bits(), Ordering::Relaxed);
        }
        s[1].store(id, Ordering::Relaxed);
    }

    /// After the call; `time`: the instance's time from now on, if it changed.
    #[inline]
    pub(crate) fn leave(&self, time: Option<f64>) {
        if let Some(t) = time {
            self.slot[2].store(t.to_bits(), Ordering::Relaxed);
        }
        self.slot[1].store(0, Ordering::Relaxed);
        CURRENT.with(|c| c.set(0));
    }
}

/// The child's handler of fatal signals: notes which instance's call this thread was in,
/// then returns; `SA_RESETHAND` has restored the default action, so the fault (or abort's
/// second raise) ends the process with the signal, which the parent reports.
extern "C" fn on_fatal_signal(_sig: libc::c_int) {
    let p = CULPRIT.load(Ordering::Relaxed);
    // `try_with`: never panics, and CURRENT has a const initializer and no destructor, so
    // reading it is a plain thread-local load (async-signal-safe).
    let current = CURRENT.try_with(|c| c.get()).unwrap_or(0);
    if !p.is_null() && current != 0 {
        // SAFETY: `p` points into the shared mapping, which the child never unmaps.
        unsafe { &*p }.store(current, Ordering::Relaxed);
    }
}

fn install_fatal_handlers(shared: &'static Shared) {
    CULPRIT.store(
        std::ptr::from_ref(shared.word(W_CULPRIT)).cast_mut(),
        Ordering::Relaxed,
    );
    for sig in [
        libc::SIGSEGV,
        libc::SIGBUS,
        libc::SIGABRT,
        libc::SIGFPE,
        libc::SIGILL,
    ] {
        // SAFETY: a zeroed sigaction with our handler (which only does atomic stores and
        // thread-local loads) and an empty mask, installed in the single-threaded child.
        unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_fatal_signal as extern "C" fn(libc::c_int) as usize;
            sa.sa_flags = libc::SA_RESETHAND | libc::SA_NODEFER;
            libc::sigemptyset(&mut sa.sa_mask);
            libc::sigaction(sig, &sa, std::ptr::null_mut());
        }
    }
}

/// What the child reports once the stepping is over.
#[derive(Debug, Default, Serialize, Deserialize)]
pub(crate) struct Summary {
    /// The master could not be set up: (message, is an input error).
    pub(crate) setup_error: Option<(String, bool)>,
    pub(crate) reason: Option<String>,
    pub(crate) wall_time_s: f64,
    pub(crate) warnings: Vec<(String, u32)>,
}

impl Summary {
    pub(crate) fn setup(e: &anyhow::Error) -> Summary {
        Summary {
            setup_error: Some((
                format!("{e:#}"),
                e.chain().any(|c| c.is::<crate::error::InputError>()),
            )),
            ..Default::default()
        }
    }
}

/// The child's end of the summary pipe.
pub(crate) struct SummaryTx(Option<std::fs::File>);

impl SummaryTx {
    /// Sends the summary (once).
    pub(crate) fn send(&mut self, s: &Summary) {
        if let Some(mut f) = self.0.take() {
            let text = serde_json::to_vec(s).unwrap_or_default();
            let _ = f.write_all(&text);
        }
    }
}

/// The child's observer: streams every row to the parent, and stops when the parent asks.
///
/// The rows go as the observers read them: at every step the columns read at every step
/// (`every`; the others are stale between recorded rows, see [`crate::observer`]), and the
/// whole row once the step of a recorded row succeeded. The row a step completes is the row
/// observed before it (the master takes the row before the instances step), so a
/// step-complete record of a row that is not recorded carries no values.
pub(crate) struct RingWriter {
    shared: &'static Shared,
    head: u64,
    every: Vec<usize>,
    buf: Vec<f64>,
}

impl RingWriter {
    /// `every`: the columns the parent's observers read at every step.
    pub(crate) fn new(shared: &'static Shared, every: Vec<usize>) -> RingWriter {
        let buf = Vec::with_capacity(every.len());
        RingWriter {
            shared,
            head: 0,
            every,
            buf,
        }
    }

    fn push(&mut self, tag: u64, k: u64, t: f64, flags: u64, row: &[f64]) {
        let s = self.shared;
        while self.head - s.word(W_TAIL).load(Ordering::Acquire) >= s.capacity {
            if s.stopped() {
                return; // the parent reads no more rows
            }
            std::thread::sleep(Duration::from_micros(50));
        }
        let r = s.record(self.head);
        r[0].store(tag, Ordering::Relaxed);
        r[1].store(k, Ordering::Relaxed);
        r[2].store(t.to_bits(), Ordering::Relaxed);
        r[3].store(flags, Ordering::Relaxed);
        for (w, &x) in r[RECORD_HEAD..].iter().zip(row) {
            w.store(x.to_bits(), Ordering::Relaxed);
        }
        self.head += 1;
        s.word(W_HEAD).store(self.head, Ordering::Release);
    }

    /// The master is set up: the parent may create its observers.
    pub(crate) fn ready(&mut self) {
        self.push(TAG_READY, 0, 0.0, 0, &[]);
    }

    /// The step from t_k succeeded; `row`: its whole row, or `None` for the row observed
    /// last.
    pub(crate) fn complete(&mut self, k: u64, t: f64, row: Option<&[f64]>, recorded: bool, last: bool) {
        let flags = if recorded { FLAG_RECORDED } else { 0 }
            | if last { FLAG_LAST } else { 0 }
            | if row.is_some() { FLAG_ROW } else { 0 };
        self.push(TAG_COMPLETE, k, t, flags, row.unwrap_or(&[]));
    }
}

impl Observer for RingWriter {
    fn observe(&mut self, t: f64, row: &[f64]) {
        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        buf.extend(self.every.iter().map(|&c| row[c]));
        self.push(TAG_OBSERVE, 0, t, 0, &buf);
        self.buf = buf;
    }

    fn step_complete(&mut self, k: u64, t: f64, row: &[f64], recorded: bool, last: bool) -> Result<()> {
        self.complete(k, t, (recorded || last).then_some(row), recorded, last);
        Ok(())
    }

    fn stop_reason(&self) -> Option<String> {
        self.shared
            .stopped()
            .then(|| "stopped by the parent process".to_owned())
    }
}

/// Forks the child, which runs `body` with the shared mapping and the summary pipe and then
/// ends without running any destructor of the parent's state (the FMU files' unpacked
/// folders belong to the parent). Returns the parent's supervisor of the child.
pub(crate) fn spawn<'a>(
    shared: &'a Shared,
    names: Vec<String>,
    timeout: Option<Duration>,
    body: impl FnOnce(&'static Shared, &mut SummaryTx),
) -> Result<Supervisor<'a>> {
    let mut fds = [0; 2];
    // SAFETY: `fds` has room for the two descriptors pipe2 writes.
    if unsafe { libc::pipe2(fds.as_mut_ptr(), libc::O_CLOEXEC) } != 0 {
        return Err(anyhow::anyhow!(
            "cannot create a pipe for the isolated run: {}",
            std::io::Error::last_os_error()
        ));
    }
    // SAFETY: pipe2 returned two fresh descriptors that nothing else owns.
    let (rx, tx) = unsafe { (OwnedFd::from_raw_fd(fds[0]), OwnedFd::from_raw_fd(fds[1])) };
    let parent = std::process::id() as libc::pid_t;
    // No other thread of ours may hold the standard streams' locks across the fork (the
    // child, which logs to stderr, would wait for them forever): hold them ourselves.
    let out = std::io::stdout().lock();
    let err = std::io::stderr().lock();
    let spawning = spawn_guard();
    // SAFETY: the child only runs `body` (our code and the FMUs', on this thread's copy of
    // the memory) and then _exit; glibc makes malloc usable after fork.
    let pid = unsafe { libc::fork() };
    drop((out, err, spawning));
    if pid < 0 {
        return Err(anyhow::anyhow!(
            "cannot start the isolated simulation process: {}; run with --isolation never",
            std::io::Error::last_os_error()
        ));
    }
    if pid == 0 {
        drop(rx);
        // SAFETY: prctl and getppid take no pointers; the child dies with its parent.
        unsafe {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
            if libc::getppid() != parent {
                libc::_exit(1);
            }
        }
        let shared: &'static Shared = Box::leak(Box::new(Shared {
            ptr: shared.ptr,
            words: shared.words,
            slots: shared.slots,
            stride: shared.stride,
            capacity: shared.capacity,
        }));
        install_fatal_handlers(shared);
        let mut tx = SummaryTx(Some(std::fs::File::from(tx)));
        let ran = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| body(shared, &mut tx)));
        if let Err(p) = ran {
            let msg = p
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "panic".into());
            tx.send(&Summary::setup(&anyhow::anyhow!("internal error: {msg}")));
        }
        drop(tx);
        // SAFETY: ends the child at once: the parent's state it copied is the parent's.
        unsafe { libc::_exit(0) };
    }
    drop(tx);
    // SAFETY: fcntl on a descriptor we own.
    unsafe {
        let fl = libc::fcntl(rx.as_raw_fd(), libc::F_GETFL);
        libc::fcntl(rx.as_raw_fd(), libc::F_SETFL, fl | libc::O_NONBLOCK);
    }
    Ok(Supervisor {
        shared,
        pid,
        rx: std::fs::File::from(rx),
        summary: Vec::new(),
        status: None,
        tail: 0,
        names,
        timeout,
        seen: vec![(0, 0, Instant::now()); shared.slots],
        killed_for: None,
        last_watch: Instant::now(),
    })
}

/// How waiting for the child's master ended.
pub(crate) enum Setup {
    /// Instantiated: rows follow.
    Ready,
    /// The master could not be set up (the error as the in-process path gives it).
    Error(anyhow::Error),
    /// The child died or was killed before: why.
    Died(String),
}

/// What the parent made of the child's rows.
pub(crate) struct Streamed {
    pub(crate) reason: Option<String>,
    pub(crate) observer_error: Option<anyhow::Error>,
    pub(crate) t_end: f64,
    pub(crate) steps: u64,
    pub(crate) observed_any: bool,
    pub(crate) wall_time_s: f64,
    pub(crate) warnings: Vec<(String, u32)>,
}

/// The parent's side of an isolated run.
pub(crate) struct Supervisor<'a> {
    shared: &'a Shared,
    pid: libc::pid_t,
    rx: std::fs::File,
    summary: Vec<u8>,
    /// The child's wait status, once it ended.
    status: Option<libc::c_int>,
    tail: u64,
    /// Per slot: `instance 'a' (lag.fmu)`.
    names: Vec<String>,
    timeout: Option<Duration>,
    /// Per slot: (sequence number, call) last seen and since when.
    seen: Vec<(u64, u64, Instant)>,
    killed_for: Option<String>,
    last_watch: Instant,
}

impl Supervisor<'_> {
    /// The next record, its values copied into `row` (those of the columns `every` of an
    /// observe record, the whole row of a record with one).
    fn next(&mut self, row: &mut [f64], every: &[usize]) -> Option<(u64, u64, f64, u64)> {
        let s = self.shared;
        if self.tail == s.word(W_HEAD).load(Ordering::Acquire) {
            return None;
        }
        let r = s.record(self.tail);
        let head = (
            r[0].load(Ordering::Relaxed),
            r[1].load(Ordering::Relaxed),
            f64::from_bits(r[2].load(Ordering::Relaxed)),
            r[3].load(Ordering::Relaxed),
        );
        let values = &r[RECORD_HEAD..];
        if head.0 == TAG_OBSERVE {
            for (&c, w) in every.iter().zip(values) {
                row[c] = f64::from_bits(w.load(Ordering::Relaxed));
            }
        } else if head.3 & FLAG_ROW != 0 {
            for (x, w) in row.iter_mut().zip(values) {
                *x = f64::from_bits(w.load(Ordering::Relaxed));
            }
        }
        self.tail += 1;
        s.word(W_TAIL).store(self.tail, Ordering::Release);
        Some(head)
    }

    /// Reads what the child sent through the pipe, reaps it once it ended, and kills it
    /// when a call has run longer than the timeout.
    fn housekeeping(&mut self) {
        let mut buf = [0u8; 4096];
        while let Ok(n) = self.rx.read(&mut buf) {
            if n == 0 {
                break;
            }
            self.summary.extend_from_slice(&buf[..n]);
        }
        if self.status.is_none() {
            let mut st = 0;
            // SAFETY: waits without blocking for our own child; `st` receives its status.
            let r = unsafe { libc::waitpid(self.pid, &mut st, libc::WNOHANG) };
            if r == self.pid {
                self.status = Some(st);
            }
        }
        if self.status.is_none() && self.last_watch.elapsed() >= Duration::from_millis(20) {
            self.last_watch = Instant::now();
            self.watch();
        }
    }

    fn watch(&mut self) {
        let Some(limit) = self.timeout else { return };
        if self.killed_for.is_some() {
            return;
        }
        for i in 0..self.seen.len() {
            let s = self.shared.slot(i);
            let (seq, id) = (s[0].load(Ordering::Relaxed), s[1].load(Ordering::Relaxed));
            let (seq0, id0, since) = self.seen[i];
            if seq != seq0 || id != id0 || id == 0 {
                self.seen[i] = (seq, id, Instant::now());
                continue;
            }
            if since.elapsed() > limit {
                let t = f64::from_bits(s[2].load(Ordering::Relaxed));
                self.killed_for = Some(format!(
                    "{} did not return from {} at t = {t} s within {} s (--call-timeout); \
                     the orchestrator killed it. If its calls are that slow, raise \
                     --call-timeout (0: no limit)",
                    self.names[i],
                    call_name(id),
                    limit.as_secs_f64()
                ));
                // SAFETY: signals our own child.
                unsafe {
                    libc::kill(self.pid, libc::SIGKILL);
                }
                return;
            }
        }
    }

    /// Waits until the child's master is set up, or the child failed.
    pub(crate) fn wait_ready(&mut self) -> Setup {
        let mut row = [];
        loop {
            if let Some((tag, ..)) = self.next(&mut row, &[]) {
                debug_assert_eq!(tag, TAG_READY);
                return Setup::Ready;
            }
            if self.status.is_some() && self.shared.word(W_HEAD).load(Ordering::Acquire) == self.tail {
                self.housekeeping();
                let summary = self.summary();
                if let Some(Summary {
                    setup_error: Some((msg, is_input)),
                    ..
                }) = summary
                {
                    return Setup::Error(if is_input {
                        crate::error::input(msg)
                    } else {
                        anyhow::anyhow!(msg)
                    });
                }
                return Setup::Died(self.death(0.0));
            }
            self.housekeeping();
            std::thread::sleep(Duration::from_micros(200));
        }
    }

    fn summary(&self) -> Option<Summary> {
        serde_json::from_slice(&self.summary).ok()
    }

    /// Streams the child's rows into `observers` until the child ended (see
    /// `crate::execution::step_loop` for what each record means to them); `cancel` is
    /// passed on to the child, `progress` follows the steps.
    pub(crate) fn stream<O: Observer>(
        &mut self,
        observers: &mut O,
        columns: usize,
        every: &[usize],
        cancel: &dyn Fn() -> bool,
        progress: Option<&indicatif::ProgressBar>,
        tick: u64,
    ) -> Streamed {
        let started = Instant::now();
        let mut row = vec![0.0; columns];
        let mut out = Streamed {
            reason: None,
            observer_error: None,
            t_end: 0.0,
            steps: 0,
            observed_any: false,
            wall_time_s: 0.0,
            warnings: Vec::new(),
        };
        let mut stopped = false;
        loop {
            let ended = self.status.is_some();
            let mut n = 0;
            while let Some((tag, k, t, flags)) = self.next(&mut row, every) {
                n += 1;
                if !stopped {
                    stopped = self.deliver(observers, &mut out, &row, (tag, k, t, flags));
                    if stopped {
                        self.shared.word(W_STOP).store(1, Ordering::Relaxed);
                    }
                    if let Some(pb) = progress {
                        if tag == TAG_COMPLETE && k.is_multiple_of(tick) {
                            pb.set_position(k);
                        }
                    }
                }
                if n == 4096 {
                    break;
                }
            }
            if ended && n == 0 {
                break;
            }
            if cancel() {
                self.shared.cancel();
            }
            self.housekeeping();
            if n == 0 {
                std::thread::sleep(Duration::from_micros(200));
            }
        }
        self.housekeeping();
        let summary = self.summary();
        let status = self.status.unwrap_or(0);
        let clean = libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0;
        match summary {
            // The summary comes once the stepping is over: what happened after it (a crash
            // or a hang while the instances were freed) leaves the results complete.
            Some(s) => {
                if !clean || self.killed_for.is_some() {
                    log::warn!(
                        "after the stepping, {}; the results are complete",
                        self.death(out.t_end)
                    );
                }
                out.wall_time_s = s.wall_time_s;
                out.warnings = s.warnings;
                if out.reason.is_none() {
                    out.reason = s.reason;
                }
            }
            _ => {
                out.wall_time_s = started.elapsed().as_secs_f64();
                if out.reason.is_none() {
                    out.reason = Some(self.death(out.t_end));
                }
            }
        }
        out
    }

    /// Hands one record to the observers; true when they stopped the run.
    fn deliver<O: Observer>(
        &self,
        o: &mut O,
        out: &mut Streamed,
        row: &[f64],
        rec: (u64, u64, f64, u64),
    ) -> bool {
        let (tag, k, t, flags) = rec;
        match tag {
            TAG_OBSERVE => o.observe(t, row),
            TAG_COMPLETE => {
                let (recorded, last) = (flags & FLAG_RECORDED != 0, flags & FLAG_LAST != 0);
                out.observed_any = true;
                out.t_end = t;
                if last {
                    if let Err(e) = o.step_complete(k, t, row, recorded, true) {
                        out.observer_error = Some(e);
                    }
                    return false;
                }
                out.steps = k + 1;
                if let Err(e) = o.step_complete(k, t, row, recorded, false) {
                    out.reason = Some(format!("{e:#}"));
                    out.observer_error = Some(e);
                    return true;
                }
                if let Some(r) = o.stop_reason() {
                    out.reason = Some(r);
                    return true;
                }
            }
            _ => {}
        }
        false
    }

    /// Why the child ended without its summary: a timeout, a signal or an exit, with the
    /// instance, file, call and time the flight page names.
    fn death(&self, t_end: f64) -> String {
        if let Some(r) = &self.killed_for {
            return r.clone();
        }
        let status = self.status.unwrap_or(0);
        let how = if libc::WIFSIGNALED(status) {
            format!("crashed with {}", signal_name(libc::WTERMSIG(status)))
        } else {
            format!("called exit({})", libc::WEXITSTATUS(status))
        };
        let culprit = self.shared.word(W_CULPRIT).load(Ordering::Relaxed);
        let in_flight: Vec<usize> = (0..self.seen.len())
            .filter(|&i| self.shared.slot(i)[1].load(Ordering::Relaxed) != 0)
            .collect();
        let who = if culprit != 0 {
            Some((culprit - 1) as usize)
        } else {
            in_flight.first().copied()
        };
        match who {
            Some(i) => {
                let s = self.shared.slot(i);
                let t = f64::from_bits(s[2].load(Ordering::Relaxed));
                let mut msg = format!(
                    "{} {how} in {} at t = {t} s",
                    self.names[i],
                    call_name(s[1].load(Ordering::Relaxed))
                );
                let others: Vec<&str> = in_flight
                    .iter()
                    .filter(|&&j| j != i)
                    .map(|&j| self.names[j].as_str())
                    .collect();
                if culprit == 0 && !others.is_empty() {
                    msg.push_str(&format!(" (or {}, also in a call)", others.join(", ")));
                }
                msg.push_str(
                    " (the FMU's own code failed: --fmu-logging may show what it logged; \
                     report it to the FMU's vendor)",
                );
                msg
            }
            None => format!(
                "the simulation process {how} outside any FMU call after t = {t_end} s (a bug \
                 of the orchestrator: please report it)"
            ),
        }
    }
}

impl Drop for Supervisor<'_> {
    fn drop(&mut self) {
        if self.status.is_none() {
            // SAFETY: kills and reaps our own child (an early return of the parent).
            unsafe {
                libc::kill(self.pid, libc::SIGKILL);
                libc::waitpid(self.pid, std::ptr::null_mut(), 0);
            }
        }
    }
}

fn call_name(id: u64) -> &'static str {
    if id >= call::FMI3 {
        // a call of an FMI 3.0 instance: its FMI 3.0 name
        return CALLS
            .get((id - call::FMI3) as usize)
            .map_or("an FMI call", |n| crate::slave::fmi3_name(n));
    }
    CALLS.get(id as usize).copied().unwrap_or("an FMI call")
}

fn signal_name(sig: libc::c_int) -> String {
    match sig {
        libc::SIGSEGV => "SIGSEGV".into(),
        libc::SIGABRT => "SIGABRT".into(),
        libc::SIGBUS => "SIGBUS".into(),
        libc::SIGFPE => "SIGFPE".into(),
        libc::SIGILL => "SIGILL".into(),
        libc::SIGKILL => "SIGKILL".into(),
        libc::SIGTERM => "SIGTERM".into(),
        s => format!("signal {s}"),
    }
}

/// The call timeout of an isolated run: `None` for no limit (`0`).
pub(crate) fn effective_timeout(t: Option<Duration>) -> Option<Duration> {
    match t {
        None => Some(DEFAULT_CALL_TIMEOUT),
        Some(d) if d.is_zero() => None,
        Some(d) => Some(d),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn isolation_parses_its_three_names_and_refuses_others() {
        assert_eq!("auto".parse::<Isolation>(), Ok(Isolation::Auto));
        assert_eq!("always".parse::<Isolation>(), Ok(Isolation::Always));
        assert_eq!("never".parse::<Isolation>(), Ok(Isolation::Never));
        assert!("sometimes"
            .parse::<Isolation>()
            .unwrap_err()
            .contains("auto, always or never"));
    }

    #[test]
    fn a_zero_call_timeout_is_no_limit_and_none_is_the_default() {
        assert_eq!(effective_timeout(None), Some(DEFAULT_CALL_TIMEOUT));
        assert_eq!(effective_timeout(Some(Duration::ZERO)), None);
        assert_eq!(
            effective_timeout(Some(Duration::from_secs(2))),
            Some(Duration::from_secs(2))
        );
    }
}
