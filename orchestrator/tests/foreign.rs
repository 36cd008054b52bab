//! FMUs from elsewhere: a rogue FMU that calls the master's callbacks in every odd way
//! (tests/fixtures/c-fmu/odd_logger.c) crashes and hangs neither `run` nor `simulate`, and
//! its messages are shown sanitised; FMI 3.0 and Model-Exchange-only FMUs are refused with
//! an error that says what they are and what the orchestrator supports.

mod common;

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

use common::*;
use cosim::fmu::{Common, FmuFile};

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures");

/// Zips `xml` as modelDescription.xml with `binary` (if any) as `binaries/linux64/<so>`.
fn zip_fmu(path: &Path, xml: &str, binary: Option<(&Path, &str)>) {
    let mut zip = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    let opts = zip::write::SimpleFileOptions::default();
    zip.start_file("modelDescription.xml", opts).unwrap();
    zip.write_all(xml.as_bytes()).unwrap();
    if let Some((so, name)) = binary {
        zip.start_file(format!("binaries/linux64/{name}"), opts).unwrap();
        zip.write_all(&std::fs::read(so).unwrap()).unwrap();
    }
    zip.finish().unwrap();
}

/// `<dir>/odd.fmu`: odd_logger.c compiled, with the lag FMU's modelDescription.xml.
fn odd_fmu(dir: &Path) -> PathBuf {
    let so = dir.join("odd_logger.so");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let mut child = {
        // Not while another test thread forks an isolated run (cosim::isolation::spawn_guard).
        let _spawning = cosim::isolation::spawn_guard();
        Command::new(&cc)
            .args(["-shared", "-fPIC", "-O2", "-o"])
            .arg(&so)
            .arg(Path::new(FIXTURES).join("c-fmu/odd_logger.c"))
            .arg("-lm")
            .spawn()
            .unwrap_or_else(|e| panic!("cannot run the C compiler {cc:?} (install gcc): {e}"))
    };
    let status = child.wait().expect("wait for the C compiler");
    assert!(status.success(), "compiling odd_logger.c failed");
    let fmu = dir.join("odd.fmu");
    zip_fmu(&fmu, LAG_XML, Some((&so, "lag.so")));
    fmu
}

/// Runs the orchestrator with `args` in `cwd` (and `RUST_LOG=info` if `info`), killing it
/// after a minute: (exit code, stderr). A crash shows as a signal's code (-1).
fn run_bounded(args: &[&str], cwd: &Path, info: bool) -> (i32, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_orchestrator"));
    cmd.args(args)
        .current_dir(cwd)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    if info {
        cmd.env("RUST_LOG", "info");
    }
    let mut child = {
        let _spawning = cosim::isolation::spawn_guard();
        cmd.spawn().expect("run the orchestrator binary")
    };
    let mut stderr = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = Vec::new();
        std::io::Read::read_to_end(&mut stderr, &mut s).unwrap();
        s
    });
    let started = Instant::now();
    let code = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status.code().unwrap_or(-1);
        }
        if started.elapsed() > Duration::from_secs(60) {
            child.kill().unwrap();
            panic!("orchestrator {args:?} hangs");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    (
        code,
        String::from_utf8_lossy(&reader.join().unwrap()).into_owned(),
    )
}

/// What every message of odd_logger.c must look like, once per step.
///
/// There are no dangling pointers (as instance name, category, format or `%s` argument) and
/// no directives without their arguments among them: those are undefined behaviour in C,
/// which the logger (a C function taking its arguments with `va_arg`) cannot detect; such
/// an FMU crashes, which is for the master's crash isolation to contain, not the logger.
const SANITISED: &[&str] = &[
    "warn: [lag] (logged with status 42, which is not an fmi2Status) odd status 42",
    "warn: [lag] (logged with status 4294967295, which is not an fmi2Status) odd status -1",
    "warn: [lag] NULL category",
    "warn: [(instance name NULL)] NULL instance name",
    "warn: [lag] (the FMU logged a NULL message)",
    "warn: [lag] (null)",
    "warn: [lag] %n with a pointer: done",
    "warn: [lag] wide w\u{ef}de ☺ (null)|, long double 2.500 1e+600, 44 12     ab|",
    "warn: [lag] unknown 3  [the rest is not shown: \"%y\" is not a printf directive]",
    "warn: [lag] escape \\u{1b}[2J\\u{1b}[31mred\\r\\nnew line \u{fffd}\u{fffd} end",
    " floats 1.5 2.5 3.5 4.5 5.5 6.5 7.5 8.5 9.5 10.5",
    " […cut: the message is longer than 8 KiB]",
    "warn: an FMU called fmi2StepFinished (with fmi2OK)",
    "warn: an FMU called fmi2StepFinished (with status 42)",
];

/// The messages of `steps` steps of odd_logger.c are all there, sanitised, and nothing
/// crashed.
fn assert_sanitised(err: &str, steps: usize) {
    for s in SANITISED {
        assert!(err.contains(s), "missing {s:?} in:\n{}", short(err));
    }
    assert_eq!(
        err.matches("which is not an fmi2Status) odd status 42").count(),
        steps
    );
    // both 1 MB messages of each step, cut
    assert_eq!(
        err.matches("longer than 8 KiB]").count(),
        2 * steps,
        "{}",
        short(err)
    );
    assert!(
        err.lines().all(|l| l.len() < 9 * 1024),
        "messages are cut at 8 KiB"
    );
    assert!(
        !err.contains('\u{1b}') && !err.contains('\r'),
        "control characters are escaped"
    );
    assert!(!err.contains("wrote through %n"), "%n writes nothing");
    assert!(
        !err.contains("never read"),
        "nothing after an unknown directive is formatted"
    );
    assert!(
        !err.contains("panicked") && !err.contains("internal error"),
        "{}",
        short(err)
    );
}

/// The start of each line of `s`, for failure messages.
fn short(s: &str) -> String {
    s.lines()
        .map(|l| l.chars().take(200).collect::<String>())
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_rogue_fmus_callbacks_crash_neither_simulate_nor_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    odd_fmu(d);
    let (code, err) = run_bounded(
        &[
            "simulate", "odd.fmu", "--stop", "0.03", "--step", "0.01", "--out", "odd.csv",
        ],
        d,
        false,
    );
    assert_eq!(code, 0, "simulate: {}", short(&err));
    assert_sanitised(&err, 3);
    let (header, rows) = read_csv(&d.join("odd.csv"));
    assert_eq!((header[0].as_str(), rows.len()), ("time", 4));

    // two instances stepped on two threads
    std::fs::write(
        d.join("odd.toml"),
        "connections = [\"a.y -> b.u\"]\n[experiment]\nstart = 0.0\nstop = 0.03\nstep = 0.01\n\
         [fmus]\nodd = \"odd.fmu\"\n[[instances]]\nname = \"a\"\nfmu = \"odd\"\n\
         [[instances]]\nname = \"b\"\nfmu = \"odd\"\n",
    )
    .unwrap();
    let (code, err) = run_bounded(
        &["run", "odd.toml", "--out", "out", "--no-plots", "--threads", "2"],
        d,
        false,
    );
    assert_eq!(code, 0, "run: {}", short(&err));
    assert_eq!(err.matches("odd status 42").count(), 6, "3 steps of 2 instances");
    assert!(
        !err.contains("panicked") && !err.contains("internal error"),
        "{}",
        short(&err)
    );
    assert!(d.join("out/results.csv").is_file());

    // an fmi2Pending status is logged at info level
    let (code, err) = run_bounded(
        &[
            "simulate", "odd.fmu", "--stop", "0.01", "--step", "0.01", "--out", "o.csv",
        ],
        d,
        true,
    );
    assert_eq!(code, 0);
    assert!(err.contains("info: [lag] status fmi2Pending"), "{}", short(&err));
}

#[test]
fn a_status_outside_fmi2status_from_do_step_is_a_clear_failure() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    odd_fmu(d);
    // odd_logger.c returns 42 where lag.c would fail the step
    let (code, err) = run_bounded(
        &[
            "simulate",
            "odd.fmu",
            "--stop",
            "0.05",
            "--step",
            "0.01",
            "--out",
            "odd.csv",
            "--start-values",
            "fail_at=0.02",
        ],
        d,
        false,
    );
    assert_eq!(code, 1, "a simulation failure: {}", short(&err));
    assert!(
        err.contains("returned fmi2Fatal from fmi2DoStep at t = 0.02 s")
            && err.contains("fmi2DoStep returned 42, which is not an fmi2Status"),
        "{}",
        short(&err)
    );
}

/// FMU log messages of this test process, by instance name.
fn captured() -> &'static Mutex<Vec<(String, String)>> {
    static LOG: OnceLock<Mutex<Vec<(String, String)>>> = OnceLock::new();
    LOG.get_or_init(|| {
        struct Keep;
        impl log::Log for Keep {
            fn enabled(&self, _: &log::Metadata<'_>) -> bool {
                true
            }
            fn log(&self, r: &log::Record<'_>) {
                if r.module_path() == Some("logger") {
                    if let Ok(mut l) = captured().lock() {
                        l.push((r.target().to_owned(), r.args().to_string()));
                    }
                }
            }
            fn flush(&self) {}
        }
        assert!(cosim::fmu::install_logger(Keep, log::LevelFilter::Trace));
        Mutex::new(Vec::new())
    })
}

#[test]
fn the_logger_formats_its_arguments_as_printf_does() {
    let log = captured();
    let dir = tempfile::tempdir().unwrap();
    let fmu = odd_fmu(dir.path());
    let f = FmuFile::load(&fmu).unwrap();
    let mut inst = f.instantiate("printf", false).unwrap();
    inst.setup_experiment(None, 0.0, Some(1.0)).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    inst.do_step(0.0, 0.25, true).unwrap();
    inst.do_step(0.25, 0.25, true).unwrap();
    let mine: Vec<String> = log
        .lock()
        .unwrap()
        .iter()
        .filter(|(i, _)| i == "printf")
        .map(|(_, m)| m.clone())
        .collect();
    // what C's printf makes of odd_logger.c's format: six integer and eight floating-point
    // arguments travel in registers, the rest on the stack
    for (t, step) in [("0", 1), ("0.25", 2)] {
        let want = format!(
            "t = {t}, step {step} of lag:  3.14|7   |ff|Z|% ints 1 2 3 4 5 6 7 8 floats 1.5 2.5 3.5 \
             4.5 5.5 6.5 7.5 8.5 9.5 10.5"
        );
        assert!(mine.contains(&want), "{want:?} not in {mine:#?}");
    }
    let big = mine
        .iter()
        .find(|m| m.starts_with("MMMM"))
        .expect("the 1 MB message");
    assert_eq!(
        big.len(),
        8 * 1024 + " […cut: the message is longer than 8 KiB]".len()
    );
}

/// An FMI 3.0 FMU is read as FMI 3.0 (no FMI 2.0 validation of it): `info` shows it, and
/// without a binary for x86_64-linux `simulate` and `run` say which file is missing in the
/// FMI 3.0 layout (the FMI 3.0 import itself is tested in fmi3_import.rs).
#[test]
fn an_fmi3_fmu_is_read_as_fmi3_and_one_without_its_binary_is_refused_naming_the_fmi3_path() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let xml = std::fs::read_to_string(Path::new(FIXTURES).join("fmi3/modelDescription.xml")).unwrap();
    zip_fmu(&d.join("fmi3.fmu"), &xml, None);
    std::fs::write(
        d.join("fmi3.toml"),
        "[experiment]\nstart = 0.0\nstop = 1.0\nstep = 0.1\n[fmus]\nball = \"fmi3.fmu\"\n\
         [[instances]]\nname = \"ball\"\nfmu = \"ball\"\n",
    )
    .unwrap();
    for args in [
        vec!["simulate", "fmi3.fmu"],
        vec!["run", "fmi3.toml", "--out", "out", "--no-plots"],
    ] {
        let (code, _, err) = run_cli(&args, d);
        assert_eq!(code, 2, "{args:?}: {err}");
        for needle in [
            "fmi3.fmu has no binary for x86_64-linux: binaries/x86_64-linux/BouncingBall.so is missing",
            "FMI 3.0 names the folder binaries/x86_64-linux",
        ] {
            assert!(err.contains(needle), "{args:?}: {needle:?} missing in {err}");
        }
        assert!(
            !err.contains("[unknown-element]"),
            "no FMI 2.0 validation of an FMI 3.0 file: {err}"
        );
    }
    let (code, out, err) = run_cli(&["info", "fmi3.fmu"], d);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("FMI version:    3.0"), "{out}");
    assert!(out.contains("Float64"), "FMI 3.0 types: {out}");
    assert!(out.contains("Platforms:      none (no binaries)"), "{out}");
}

#[test]
fn a_model_exchange_only_fmu_is_refused_saying_what_it_is_and_what_is_supported() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let xml = std::fs::read_to_string(Path::new(FIXTURES).join("me-only/modelDescription.xml")).unwrap();
    // with a binary of the right name: what is missing is the co-simulation interface
    zip_fmu(
        &d.join("me.fmu"),
        &xml,
        Some((&compile(None, false), "lag_me.so")),
    );
    std::fs::write(
        d.join("me.toml"),
        "[experiment]\nstart = 0.0\nstop = 1.0\nstep = 0.1\n[fmus]\nlag = \"me.fmu\"\n\
         [[instances]]\nname = \"lag\"\nfmu = \"lag\"\n",
    )
    .unwrap();
    let what = [
        "me.fmu is a Model Exchange FMU",
        "has <ModelExchange> but no <CoSimulation> element",
        "the orchestrator supports FMI 2.0 and FMI 3.0 co-simulation FMUs",
    ];
    for args in [
        vec!["simulate", "me.fmu"],
        vec!["run", "me.toml", "--out", "out", "--no-plots"],
    ] {
        let (code, _, err) = run_cli(&args, d);
        assert_eq!(code, 2, "{args:?}: {err}");
        for needle in what {
            assert!(err.contains(needle), "{args:?}: {needle:?} missing in {err}");
        }
    }
    // `info` shows it, and why it cannot run
    let (code, out, err) = run_cli(&["info", "me.fmu"], d);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("Model exchange: yes (modelIdentifier lag_me)"),
        "{out}"
    );
    assert!(
        out.contains("Not runnable: ") && what.iter().all(|w| out.contains(w)),
        "{out}"
    );
    assert!(
        out.contains("Validation: modelDescription.xml follows FMI 2.0"),
        "{out}"
    );
}

#[test]
fn a_binary_that_does_not_load_is_refused_quoting_the_loader() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let junk = d.join("junk.so");
    std::fs::write(&junk, b"not a shared library").unwrap();
    let fmu = d.join("junk.fmu");
    zip_fmu(&fmu, LAG_XML, Some((&junk, "lag.so")));
    let e = format!("{:#}", FmuFile::load(&fmu).unwrap_err());
    for needle in [
        "junk.fmu: binaries/linux64/lag.so cannot be loaded: the loader says",
        "lag.so: ", // dlopen's own message names the file it read
        "check that it is a shared library for Linux",
        "`ldd binaries/linux64/lag.so`",
    ] {
        assert!(e.contains(needle), "{needle:?} missing in {e}");
    }
}

#[test]
fn a_library_without_the_fmi_functions_is_refused_naming_every_missing_one() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let src = d.join("bare.c");
    std::fs::write(&src, "int fmi2DoStep(void) { return 0; }\n").unwrap();
    let so = d.join("bare.so");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let mut child = {
        let _spawning = cosim::isolation::spawn_guard();
        Command::new(&cc)
            .args(["-shared", "-fPIC", "-o"])
            .arg(&so)
            .arg(&src)
            .spawn()
            .unwrap_or_else(|e| panic!("cannot run the C compiler {cc:?} (install gcc): {e}"))
    };
    let status = child.wait().expect("wait for the C compiler");
    assert!(status.success(), "compiling bare.c failed");
    let fmu = d.join("bare.fmu");
    zip_fmu(&fmu, LAG_XML, Some((&so, "lag.so")));
    let e = format!("{:#}", FmuFile::load(&fmu).unwrap_err());
    assert!(
        e.contains(
            "bare.fmu: binaries/linux64/lag.so does not export the FMI 2.0 function(s) \
             fmi2Instantiate, fmi2FreeInstance, fmi2SetupExperiment, \
             fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2Terminate, \
             fmi2GetReal, fmi2GetInteger, fmi2GetBoolean, fmi2GetString, fmi2SetReal, \
             fmi2SetInteger, fmi2SetBoolean, fmi2SetString, fmi2SetDebugLogging;"
        ) && e.contains("nm -D --defined-only"),
        "{e}"
    );
}
