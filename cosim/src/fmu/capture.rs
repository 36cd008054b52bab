//! What the FMUs say when they fail: the error capture behind the `log` backend
//! ([`install_logger`]), and [`guarded`] for the `fmi` crate's panics.
//!
//! What is shared, and why several runs in one process can use it: the `log` backend is
//! process-global (the `log` crate has one), installed once by the program, and holds no
//! state of its own; the messages it captures go to a thread-local list, keyed by instance
//! name. An FMU logs on the thread that called it and the master checks that call's status
//! on the same thread right after, so a failure finds what its own FMU said, whatever other
//! runs or threads do meanwhile. A run's results never depend on the list: it only words
//! the reason of a failure. What may cross runs is a message that an instance logged at
//! error level without failing: it stays in the list (at most `MAX_FMU_ERRORS` per
//! thread) until a failure of an instance of the same name on that thread reports it, or an
//! instance of that name is instantiated there.

/// Most FMU error messages kept per thread (the oldest are dropped).
const MAX_FMU_ERRORS: usize = 16;
/// Longest FMU error message kept, in bytes.
const MAX_FMU_ERROR_LEN: usize = 400;

thread_local! {
    /// (instance name, message) of the error-level messages FMUs logged on this thread.
    /// The FMU calls its logger on the thread that called it, and the master checks a
    /// call's status on that same thread, so a failure finds what its own FMU said even
    /// when instances are stepped on several threads or several runs share the process.
    static FMU_ERRORS: std::cell::RefCell<Vec<(String, String)>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Remembers an error message of FMU instance `instance` (for [`FmuLogCapture`]).
pub(super) fn record_fmu_error(instance: &str, message: &str) {
    let mut msg = message.trim().to_owned();
    if msg.len() > MAX_FMU_ERROR_LEN {
        let mut end = MAX_FMU_ERROR_LEN;
        while !msg.is_char_boundary(end) {
            end -= 1;
        }
        msg.truncate(end);
        msg.push('…');
    }
    FMU_ERRORS.with(|e| {
        let mut e = e.borrow_mut();
        if e.len() >= MAX_FMU_ERRORS {
            e.remove(0);
        }
        e.push((instance.to_owned(), msg));
    });
}

/// The error messages instance `instance` logged on this thread since the last call, oldest
/// first; they are forgotten.
pub(super) fn take_fmu_errors(instance: &str) -> Vec<String> {
    FMU_ERRORS.with(|e| {
        let mut e = e.borrow_mut();
        let (mine, rest): (Vec<_>, Vec<_>) = e.drain(..).partition(|(i, _)| i == instance);
        *e = rest;
        mine.into_iter().map(|(_, m)| m).collect()
    })
}

/// [`take_fmu_errors`] joined with `"; "`, or `None`.
pub(crate) fn fmu_error_detail(instance: &str) -> Option<String> {
    let msgs = take_fmu_errors(instance);
    (!msgs.is_empty()).then(|| msgs.join("; "))
}

/// A `log` backend wrapper that remembers the error-level messages the FMUs log (the
/// logger callback forwards them with module path `logger` and the instance name as
/// target: `super::callbacks`), so that a failure can say what the FMU reported, and passes
/// every record on to `inner`. The callback calls the backend directly, past the `log`
/// crate's level filter, so the messages are captured whatever the verbosity.
struct FmuLogCapture<L> {
    inner: L,
}

impl<L: log::Log> log::Log for FmuLogCapture<L> {
    fn enabled(&self, metadata: &log::Metadata<'_>) -> bool {
        self.inner.enabled(metadata)
    }

    fn log(&self, record: &log::Record<'_>) {
        if record.module_path() == Some("logger") && record.level() == log::Level::Error {
            record_fmu_error(record.target(), &record.args().to_string());
        }
        if self.inner.enabled(record.metadata()) {
            self.inner.log(record);
        }
    }

    fn flush(&self) {
        self.inner.flush();
    }
}

/// Installs `inner` as the `log` backend, behind a wrapper that keeps the error-level
/// messages the FMUs log so that a failure can say what its FMU reported (the CLI does this
/// with its env_logger); `max_level` is the verbosity of `inner`. Returns false if a logger
/// was installed already.
pub fn install_logger<L: log::Log + 'static>(inner: L, max_level: log::LevelFilter) -> bool {
    let ok = log::set_boxed_logger(Box::new(FmuLogCapture { inner })).is_ok();
    if ok {
        log::set_max_level(max_level);
    }
    ok
}

/// Runs `f`, turning a panic inside it (the `fmi` crate panics on some malformed input) into
/// an error message.
pub(crate) fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|p| {
        if let Some(s) = p.downcast_ref::<&str>() {
            (*s).to_owned()
        } else if let Some(s) = p.downcast_ref::<String>() {
            s.clone()
        } else {
            "panic".to_owned()
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failure_gets_the_errors_of_its_own_instance_once() {
        record_fmu_error("mine", "first  ");
        record_fmu_error("other", "not mine");
        record_fmu_error("mine", &"x".repeat(MAX_FMU_ERROR_LEN + 10));
        let detail = fmu_error_detail("mine").unwrap();
        assert_eq!(detail, format!("first; {}…", "x".repeat(MAX_FMU_ERROR_LEN)));
        assert_eq!(fmu_error_detail("mine"), None, "taken once");
        assert_eq!(fmu_error_detail("other").as_deref(), Some("not mine"));
    }

    #[test]
    fn only_the_newest_errors_of_a_thread_are_kept() {
        for k in 0..MAX_FMU_ERRORS + 3 {
            record_fmu_error("many", &k.to_string());
        }
        let kept = take_fmu_errors("many");
        assert_eq!(kept.len(), MAX_FMU_ERRORS);
        assert_eq!(kept[0], "3");
    }
}
