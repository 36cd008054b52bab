//! Test helpers: build the C test FMU (tests/fixtures/c-fmu) with gcc and zip it with the zip crate.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The modelDescription.xml of the C FMU, as written by hand.
pub const LAG_XML: &str = include_str!("../fixtures/c-fmu/modelDescription.xml");
const LAG_C: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/c-fmu/lag.c");
pub const LAG_GUID: &str = "{a5bd2b3c-7f0e-4c1f-9f4e-0c1a9b7e1d01}";

/// How to build a variant of the C FMU.
#[derive(Clone, Debug, Default)]
pub struct Variant {
    /// GUID compiled into the binary (default: the one in the XML).
    pub binary_guid: Option<String>,
    /// Leave fmi2DoStep out of the binary.
    pub omit_dostep: bool,
    /// Replace modelDescription.xml.
    pub xml: Option<String>,
    /// Do not put binaries/linux64/lag.so into the archive.
    pub no_binary: bool,
    /// What the step that reaches fail_at does instead of failing: "SEGV", "ABORT", "EXIT",
    /// "HANG" or "BADLOG" (lag.c's -DCRASH_… defines).
    pub crash: Option<&'static str>,
}

fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = tempfile::Builder::new()
            .prefix("orchestrator-cfmu-")
            .tempdir()
            .expect("temp dir");
        d.keep()
    })
}

/// Compiles lag.c (cached per set of defines) and returns the .so path.
pub fn compile(guid: Option<&str>, omit_dostep: bool) -> PathBuf {
    compile_with(guid, omit_dostep, None)
}

/// [`compile`], with one of lag.c's crash modes.
pub fn compile_with(guid: Option<&str>, omit_dostep: bool, crash: Option<&str>) -> PathBuf {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _g = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let tag = format!(
        "{}{}",
        guid.map(|g| g.replace(['{', '}', '-'], ""))
            .unwrap_or_else(|| "default".into()),
        if omit_dostep { "_nodostep" } else { "" }
    ) + &crash.map(|c| format!("_crash_{c}")).unwrap_or_default();
    let out = scratch().join(format!("lag_{tag}.so"));
    if out.exists() {
        return out;
    }
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let mut cmd = Command::new(&cc);
    cmd.args(["-shared", "-fPIC", "-O2", "-o"])
        .arg(&out)
        .arg(LAG_C)
        .arg("-lm");
    if let Some(g) = guid {
        cmd.arg(format!("-DMODEL_GUID=\"{g}\""));
    }
    if omit_dostep {
        cmd.arg("-DOMIT_DOSTEP");
    }
    if let Some(c) = crash {
        cmd.arg(format!("-DCRASH_{c}"));
    }
    let mut child = {
        let _spawning = cosim::isolation::spawn_guard();
        cmd.spawn()
            .unwrap_or_else(|e| panic!("cannot run the C compiler {cc:?} (install gcc): {e}"))
    };
    let status = child.wait().expect("wait for the C compiler");
    assert!(status.success(), "compiling {LAG_C} failed");
    out
}

/// Builds `<dir>/<name>.fmu` from the C FMU.
pub fn build_fmu(dir: &Path, name: &str, v: &Variant) -> PathBuf {
    let so = compile_with(v.binary_guid.as_deref(), v.omit_dostep, v.crash);
    let path = dir.join(format!("{name}.fmu"));
    let file = std::fs::File::create(&path).unwrap();
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    zip.start_file("modelDescription.xml", opts).unwrap();
    zip.write_all(v.xml.as_deref().unwrap_or(LAG_XML).as_bytes())
        .unwrap();
    if !v.no_binary {
        zip.start_file("binaries/linux64/lag.so", opts).unwrap();
        zip.write_all(&std::fs::read(&so).unwrap()).unwrap();
    }
    zip.start_file("documentation/index.html", opts).unwrap();
    zip.write_all(b"<html><body>lag test FMU</body></html>").unwrap();
    zip.finish().unwrap();
    path
}

/// The default C FMU in a fresh temp dir: (dir, fmu path).
pub fn lag_fmu() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let p = build_fmu(dir.path(), "lag", &Variant::default());
    (dir, p)
}

/// Reads a results CSV: (header, rows).
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(str::to_owned).collect();
    let rows = lines
        .map(|l| {
            let r: Vec<f64> = l.split(',').map(|c| c.parse().unwrap()).collect();
            assert_eq!(r.len(), header.len(), "row {l:?} has the wrong number of fields");
            r
        })
        .collect();
    (header, rows)
}

/// Column index by name.
pub fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

/// Runs the orchestrator binary; returns (exit code, stdout, stderr).
pub fn run_cli(args: &[&str], cwd: &Path) -> (i32, String, String) {
    let child = {
        let _spawning = cosim::isolation::spawn_guard();
        Command::new(env!("CARGO_BIN_EXE_orchestrator"))
            .args(args)
            .current_dir(cwd)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("run the orchestrator binary")
    };
    let out = child.wait_with_output().expect("run the orchestrator binary");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The C test FMU declaring canHandleVariableCommunicationStepSize="false", as
/// `<dir>/lag_fixed.fmu`.
pub fn build_fixed_step_fmu(dir: &Path) -> PathBuf {
    build_fmu(
        dir,
        "lag_fixed",
        &Variant {
            xml: Some(LAG_XML.replace(
                r#"canHandleVariableCommunicationStepSize="true""#,
                r#"canHandleVariableCommunicationStepSize="false""#,
            )),
            ..Default::default()
        },
    )
}

/// Runs a scenario of the study into `dir` and asserts it reached its stop time.
pub fn run_complete(sc: &cosim::Scenario, dir: &Path) -> formation_study::RunOutcome {
    let out = formation_study::run_scenario(
        sc,
        &cosim::RunOptions {
            out_dir: Some(dir.to_path_buf()),
            ..Default::default()
        },
    )
    .expect("the scenario runs");
    assert!(out.complete, "run stopped early: {:?}", out.reason);
    out
}

/// metrics.json without the fields that measure the machine, not the run (wall time, real-time
/// factor), at any depth.
pub fn without_wall_time(v: serde_json::Value) -> serde_json::Value {
    match v {
        serde_json::Value::Object(m) => m
            .into_iter()
            .filter(|(k, _)| !k.contains("wall") && !k.contains("real_time"))
            .map(|(k, v)| (k, without_wall_time(v)))
            .collect(),
        serde_json::Value::Array(a) => a.into_iter().map(without_wall_time).collect(),
        other => other,
    }
}
