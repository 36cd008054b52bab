//! The `fmi2CallbackFunctions` of every instance the orchestrator creates.
//!
//! The `fmi` crate gives an FMU its own callbacks, with no way to choose others: a logger
//! that panics (which aborts the process, the panic cannot unwind through C) on a status
//! outside `fmi2Status` and reads NULL pointers, a C shim that passes the FMU's format
//! string and arguments to `vsnprintf` unchecked (a NULL format crashes it, `%n` writes),
//! and no `stepFinished` function (a rogue FMU calling it jumps to address 0). These are
//! ours:
//!
//! * `logger`: `cosim_fmi2_logger` in `logger.c` (a variadic C function, which stable Rust
//!   cannot define; compiled by build.rs). It walks the format itself, directive by
//!   directive, taking each argument with `va_arg` of its C type and formatting it with
//!   `snprintf`: `%n` writes nothing, `%s` with NULL prints `(null)`, an unknown directive
//!   stops the formatting with a note, and the message is cut at [`MAX_MESSAGE`] bytes. It
//!   hands the message to [`cosim_fmu_log`], which escapes it and logs it: a NULL instance
//!   name or format is shown as such, a status outside `fmi2Status` is a warning that says
//!   so. A pointer that is neither NULL nor valid, and a directive whose argument the FMU
//!   did not pass, are the FMU's undefined behaviour: they crash it, inside the
//!   orchestrator's process.
//! * `allocateMemory` / `freeMemory`: `calloc` and `free`.
//! * `stepFinished`: logs that the FMU called it (the orchestrator never runs a step
//!   asynchronously) and does nothing else.
//! * `componentEnvironment`: NULL; nothing the FMU passes back is trusted.

use std::ffi::c_char;

use fmi::fmi2::binding::{fmi2CallbackFunctions, fmi2ComponentEnvironment, fmi2Status, fmi2String};

/// Longest message shown, in bytes; a longer one is cut and says so (`MAX_MESSAGE` in
/// logger.c).
pub(super) const MAX_MESSAGE: usize = 8 * 1024;
/// Longest instance name shown, in bytes.
const MAX_NAME: usize = 256;

extern "C" {
    /// logger.c.
    fn cosim_fmi2_logger(
        env: fmi2ComponentEnvironment,
        instance: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    );
}

/// The callbacks (see the module documentation).
pub(super) fn functions() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: Some(cosim_fmi2_logger),
        allocateMemory: Some(libc::calloc),
        freeMemory: Some(libc::free),
        stepFinished: Some(step_finished),
        componentEnvironment: std::ptr::null_mut(),
    }
}

/// The bytes of the NUL-terminated string at `p`, at most `max` of them, and whether it
/// went on; `None` for NULL.
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string (or to at least `max` readable bytes).
pub(super) unsafe fn c_bytes<'a>(p: *const c_char, max: usize) -> Option<(&'a [u8], bool)> {
    if p.is_null() {
        return None;
    }
    // SAFETY: the caller's promise; strnlen reads no further than the NUL or `max` bytes.
    let n = unsafe { libc::strnlen(p, max + 1) };
    // SAFETY: the `min(n, max)` bytes at `p` were just read by strnlen.
    let bytes = unsafe { std::slice::from_raw_parts(p.cast::<u8>(), n.min(max)) };
    Some((bytes, n > max))
}

/// The message as one line: invalid UTF-8 replaced, control and bidi-override characters
/// escaped, trailing white space dropped, cut at [`MAX_MESSAGE`] bytes.
pub(super) fn sanitise(bytes: &[u8], cut: bool) -> String {
    let text = String::from_utf8_lossy(bytes);
    let mut s = String::new();
    for c in text.trim_end().chars() {
        if s.len() >= MAX_MESSAGE {
            return s + " […cut: the message is longer than 8 KiB]";
        }
        match c {
            '\n' => s.push_str("\\n"),
            '\r' => s.push_str("\\r"),
            '\t' => s.push(' '),
            c if c.is_control() || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}') => {
                s.push_str(&c.escape_unicode().to_string())
            }
            c => s.push(c),
        }
    }
    if cut {
        s.push_str(" […cut: the message is longer than 8 KiB]");
    }
    s
}

fn status_name(status: fmi2Status) -> Option<&'static str> {
    [
        "fmi2OK",
        "fmi2Warning",
        "fmi2Discard",
        "fmi2Error",
        "fmi2Fatal",
        "fmi2Pending",
    ]
    .get(status as usize)
    .copied()
}

/// Logs one message of an FMU, formatted by logger.c: `message` is NULL (the FMU logged a
/// NULL format) or `len` bytes and a NUL, cut when `len` > [`MAX_MESSAGE`]. The category
/// is not shown: an FMU message is shown as `[instance] message`, the category being what
/// the FMU's debug-logging settings select, not something the user reads.
#[no_mangle]
extern "C" fn cosim_fmu_log(
    instance: *const c_char,
    status: fmi2Status,
    _category: *const c_char,
    message: *const c_char,
    len: usize,
) {
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: the FMU's instance name, NULL or a C string (FMI 2.0 requires it).
        let name = match unsafe { c_bytes(instance, MAX_NAME) } {
            Some((name, false)) => sanitise(name, false),
            Some((name, true)) => sanitise(name, false) + "…",
            None => "(instance name NULL)".to_owned(),
        };
        let mut text = if message.is_null() {
            "(the FMU logged a NULL message)".to_owned()
        } else {
            // SAFETY: logger.c passes its buffer of `len` formatted bytes, which lives until
            // this function returns.
            let bytes = unsafe { std::slice::from_raw_parts(message.cast::<u8>(), len) };
            sanitise(&bytes[..len.min(MAX_MESSAGE)], len > MAX_MESSAGE)
        };
        // the fmi crate's levels (Discard is a trace)
        let level = match status_name(status) {
            Some("fmi2OK" | "fmi2Pending") => log::Level::Info,
            Some("fmi2Warning") => log::Level::Warn,
            Some("fmi2Discard") => log::Level::Trace,
            Some(_) => log::Level::Error,
            None => {
                text = format!("(logged with status {status}, which is not an fmi2Status) {text}");
                log::Level::Warn
            }
        };
        log::logger().log(
            &log::Record::builder()
                .args(format_args!("{text}"))
                .level(level)
                .module_path(Some("logger"))
                .target(&name)
                .build(),
        );
    });
}

/// `stepFinished`: the orchestrator never runs a step asynchronously, so a call is a rogue
/// FMU's; it is logged and otherwise ignored.
extern "C" fn step_finished(_env: fmi2ComponentEnvironment, status: fmi2Status) {
    let _ = std::panic::catch_unwind(|| {
        log::warn!(
            "an FMU called fmi2StepFinished (with {}) although the orchestrator started no \
             asynchronous step (it runs every fmi2DoStep to its end); the call is ignored",
            status_name(status).map_or_else(|| format!("status {status}"), str::to_owned)
        );
    });
}

#[cfg(test)]
mod tests {
    use std::cell::RefCell;
    use std::ffi::{c_int, c_void};

    use super::*;

    thread_local! {
        /// (level, instance, message) of the FMU messages logged on this thread.
        static LOGGED: RefCell<Vec<(log::Level, String, String)>> = const { RefCell::new(Vec::new()) };
    }

    /// Keeps the FMU messages of each test's thread, behind the error capture.
    struct PerThread;

    impl log::Log for PerThread {
        fn enabled(&self, _: &log::Metadata<'_>) -> bool {
            true
        }
        fn log(&self, r: &log::Record<'_>) {
            if r.module_path() == Some("logger") {
                let entry = (r.level(), r.target().to_owned(), r.args().to_string());
                LOGGED.with(|l| l.borrow_mut().push(entry));
            }
        }
        fn flush(&self) {}
    }

    /// What the FMU messages that `log` sends on this thread are logged as.
    fn logged(log: impl FnOnce()) -> Vec<(log::Level, String, String)> {
        static INSTALL: std::sync::Once = std::sync::Once::new();
        INSTALL.call_once(|| {
            super::super::install_logger(PerThread, log::LevelFilter::Trace);
        });
        LOGGED.with(|l| l.borrow_mut().clear());
        log();
        LOGGED.with(|l| l.take())
    }

    /// The one message that `log` sends on this thread.
    fn message(log: impl FnOnce()) -> String {
        let mut got = logged(log);
        assert_eq!(got.len(), 1, "{got:?}");
        got.remove(0).2
    }

    const WARNING: fmi2Status = 1;

    #[test]
    fn each_directive_takes_its_argument_as_its_c_type() {
        let wide: Vec<u32> = "wïde".chars().map(u32::from).chain([0]).collect();
        let got = message(|| {
            // SAFETY: every directive of the format has its argument, of its C type.
            unsafe {
                cosim_fmi2_logger(
                    std::ptr::null_mut(),
                    c"i".as_ptr(),
                    WARNING,
                    c"logAll".as_ptr(),
                    c"%s|%5d|%-3c|%hhd|%hu|%ld|%lld|%jd|%zu|%td|%#x|%o|%+.2f|%e|%G|%a|%%|%*d|%-*d|%.*s|%p|%ls|%lc|%8.3s|"
                        .as_ptr(),
                    c"text".as_ptr(),
                    42 as c_int,
                    b'Z' as c_int,
                    300 as c_int,
                    70000 as c_int,
                    -5 as libc::c_long,
                    1i64 << 40,
                    -7 as libc::intmax_t,
                    12usize,
                    -3isize,
                    255 as libc::c_uint,
                    8 as libc::c_uint,
                    1.23456f64,
                    1234.5f64,
                    0.00001f64,
                    1.0f64,
                    4 as c_int,
                    9 as c_int,
                    -3 as c_int,
                    8 as c_int,
                    2 as c_int,
                    c"abc".as_ptr(),
                    std::ptr::without_provenance::<c_void>(16),
                    wide.as_ptr(),
                    0x263a as libc::c_uint,
                    c"abcdef".as_ptr(),
                );
            }
        });
        assert_eq!(
            got,
            "text|   42|Z  |44|4464|-5|1099511627776|-7|12|-3|0xff|10|+1.23|1.234500e+03|1E-05|0x1p+0|%|   9|8  |ab|0x10|wïde|☺|     abc|"
        );
    }

    #[test]
    fn null_pointers_are_logged_as_such_and_percent_n_writes_nothing() {
        let mut untouched: c_int = 7;
        let got = logged(|| {
            // SAFETY: NULL where FMI 2.0 wants strings, which the logger handles; `%n` has
            // its pointer.
            unsafe {
                cosim_fmi2_logger(
                    std::ptr::null_mut(),
                    std::ptr::null(),
                    WARNING,
                    std::ptr::null(),
                    c"%s and %n%ls".as_ptr(),
                    std::ptr::null::<c_char>(),
                    &mut untouched as *mut c_int,
                    std::ptr::null::<u32>(),
                );
                cosim_fmi2_logger(
                    std::ptr::null_mut(),
                    c"i".as_ptr(),
                    WARNING,
                    c"logAll".as_ptr(),
                    std::ptr::null(),
                );
            }
        });
        assert_eq!(untouched, 7);
        let texts: Vec<(&str, &str)> = got.iter().map(|(_, i, m)| (i.as_str(), m.as_str())).collect();
        assert_eq!(
            texts,
            [
                ("(instance name NULL)", "(null) and (null)"),
                ("i", "(the FMU logged a NULL message)")
            ]
        );
    }

    #[test]
    fn an_unknown_directive_ends_the_message_with_a_note() {
        let got = message(|| {
            // SAFETY: the directives before the unknown one have their arguments.
            unsafe {
                cosim_fmi2_logger(
                    std::ptr::null_mut(),
                    c"i".as_ptr(),
                    WARNING,
                    c"logAll".as_ptr(),
                    c"a %d b %1$s c %s".as_ptr(),
                    1 as c_int,
                );
            }
        });
        assert_eq!(
            got,
            "a 1 b  [the rest is not shown: \"%1$\" is not a printf directive]"
        );
    }

    #[test]
    fn a_long_message_is_cut_at_8_kib_as_format_and_as_argument() {
        let big = std::ffi::CString::new("M".repeat(1 << 20)).unwrap();
        let got = logged(|| {
            // SAFETY: the first format has its one argument, the second none.
            unsafe {
                cosim_fmi2_logger(
                    std::ptr::null_mut(),
                    c"i".as_ptr(),
                    WARNING,
                    c"logAll".as_ptr(),
                    c"%s".as_ptr(),
                    big.as_ptr(),
                );
                cosim_fmi2_logger(
                    std::ptr::null_mut(),
                    c"i".as_ptr(),
                    WARNING,
                    c"logAll".as_ptr(),
                    big.as_ptr(),
                );
            }
        });
        let cut = format!(
            "{} […cut: the message is longer than 8 KiB]",
            "M".repeat(MAX_MESSAGE)
        );
        assert_eq!(got.len(), 2);
        assert!(got.iter().all(|(_, _, m)| *m == cut));
        // exactly 8 KiB is not cut
        let fits = std::ffi::CString::new("M".repeat(MAX_MESSAGE)).unwrap();
        let got = message(|| {
            // SAFETY: a format without directives.
            unsafe {
                cosim_fmi2_logger(
                    std::ptr::null_mut(),
                    c"i".as_ptr(),
                    WARNING,
                    c"c".as_ptr(),
                    fits.as_ptr(),
                )
            }
        });
        assert_eq!(got, "M".repeat(MAX_MESSAGE));
    }

    #[test]
    fn statuses_pick_the_level_and_an_odd_one_is_a_warning_that_says_so() {
        let got = logged(|| {
            for status in [0, 1, 2, 3, 4, 5, 42] {
                // SAFETY: the format has its argument.
                unsafe {
                    cosim_fmi2_logger(
                        std::ptr::null_mut(),
                        c"i".as_ptr(),
                        status,
                        c"logAll".as_ptr(),
                        c"%s".as_ptr(),
                        c"m".as_ptr(),
                    );
                }
            }
        });
        use log::Level::*;
        let levels: Vec<log::Level> = got.iter().map(|(l, _, _)| *l).collect();
        assert_eq!(levels, [Info, Warn, Trace, Error, Error, Info, Warn]);
        assert_eq!(got[6].2, "(logged with status 42, which is not an fmi2Status) m");
    }

    #[test]
    fn sanitise_escapes_control_characters_and_cuts() {
        assert_eq!(sanitise(b"a\x1b[31mb\nc\n", false), "a\\u{1b}[31mb\\nc");
        assert!(sanitise(&[b'x'; MAX_MESSAGE + 10], false).ends_with("longer than 8 KiB]"));
        assert_eq!(sanitise(&[0xff, b'a'], false), "\u{fffd}a");
    }
}
