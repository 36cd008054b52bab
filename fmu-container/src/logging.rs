//! The inner FMUs' messages, out through the container's logger.
//!
//! The inner FMUs log through cosim's logger callback into the `log` crate (this library's
//! own copy of it, whatever the importer uses). The backend installed here queues each
//! record with the container instance whose call is running on the logging thread; that
//! instance hands them to its importer's logger at the end of the call, prefixed with the
//! inner instance's name. A record from a thread no container call runs on (a worker of
//! an inner master with `threads` > 1) goes to the next instance that drains the queue:
//! with one container instance per process, its own.

use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, Once};

use fmi2_slave::{Ctx, LogLevel};

/// A queued record: (container instance or 0, level, inner instance or "", message).
type Queued = (u64, log::Level, String, String);

static QUEUE: Mutex<Vec<Queued>> = Mutex::new(Vec::new());
static NEXT_ID: AtomicU64 = AtomicU64::new(1);

thread_local! {
    static CURRENT: Cell<u64> = const { Cell::new(0) };
}

/// A new container instance's tag.
pub(crate) fn new_id() -> u64 {
    NEXT_ID.fetch_add(1, Ordering::Relaxed)
}

struct Backend;

impl log::Log for Backend {
    fn enabled(&self, m: &log::Metadata<'_>) -> bool {
        m.level() <= log::Level::Info
    }

    fn log(&self, r: &log::Record<'_>) {
        if !self.enabled(r.metadata()) {
            return;
        }
        // cosim's logger callback logs an FMU's message with module path "logger" and the
        // instance name as target; cosim's own messages name the instance in their text.
        let inner = if r.module_path() == Some("logger") {
            r.target().to_owned()
        } else {
            String::new()
        };
        let id = CURRENT.with(Cell::get);
        let mut q = QUEUE.lock().unwrap_or_else(|e| e.into_inner());
        q.push((id, r.level(), inner, r.args().to_string()));
    }

    fn flush(&self) {}
}

/// Installs the backend once per process (cosim's wrapper around it keeps the FMUs' errors
/// for the failures' messages).
pub(crate) fn install() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        cosim::fmu::install_logger(Backend, log::LevelFilter::Info);
    });
}

/// Marks the calling thread as running a call of container `id` until dropped.
pub(crate) struct Running(u64);

impl Running {
    pub(crate) fn new(id: u64) -> Running {
        let before = CURRENT.with(|c| c.replace(id));
        Running(before)
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        CURRENT.with(|c| c.set(self.0));
    }
}

/// Moves container `id`'s queued records (and those of no container) into `ctx`, at the
/// level of a message (the call's status is what the inner calls returned, not what they
/// logged), in the category of their severity.
pub(crate) fn drain_into(id: u64, ctx: &mut Ctx) {
    let mine: Vec<Queued> = {
        let mut q = QUEUE.lock().unwrap_or_else(|e| e.into_inner());
        if q.is_empty() {
            return;
        }
        let (mine, rest) = std::mem::take(&mut *q)
            .into_iter()
            .partition(|(who, ..)| *who == id || *who == 0);
        *q = rest;
        mine
    };
    for (_, level, inner, msg) in mine {
        let category = match level {
            log::Level::Error => "logStatusError",
            log::Level::Warn => "logStatusWarning",
            _ => "logEvents",
        };
        let text = if inner.is_empty() {
            msg
        } else {
            format!("[{inner}] {msg}")
        };
        ctx.log(LogLevel::Info, category, text);
    }
}
