//! Crash and hang isolation: a foreign FMU that segfaults, aborts, calls exit(), hands its
//! logger a bad pointer or never returns from fmi2DoStep (lag.c's -DCRASH_… modes, at
//! fail_at) takes neither `run`, `simulate` nor `campaign` with it. The orchestrator names
//! the instance, the file, the call, the signal or timeout and the time, keeps exactly the
//! rows a step that returned fmi2Error would have kept, writes scenario.toml and
//! metrics.json, and exits with 1; in a campaign the case is a failed row.

mod common;

use std::path::Path;
use std::time::{Duration, Instant};

use common::*;

/// The two-instance loop of lag FMUs built with `crash`, as `<dir>/two.toml` (lag.fmu),
/// instance a failing at t = 0.5 s.
fn scenario(dir: &Path, crash: Option<&'static str>) {
    build_fmu(
        dir,
        "lag",
        &Variant {
            crash,
            ..Default::default()
        },
    );
    let text = r#"connections = ["a.y -> b.u", "b.x -> a.u"]
[experiment]
start = 0.0
stop = 1.0
step = 0.01
[record]
interval = 0.05
[fmus]
lag = "lag.fmu"
[[instances]]
name = "a"
fmu = "lag"
start = { k = 1.0, x0 = 1.0, fail_at = 0.5 }
[[instances]]
name = "b"
fmu = "lag"
start = { k = 2, x0 = -1.0 }
"#;
    std::fs::write(dir.join("two.toml"), text).unwrap();
}

/// The crash modes, what the orchestrator must say of each, and the options they need.
const CASES: [(&str, &str); 5] = [
    ("SEGV", "crashed with SIGSEGV in fmi2DoStep at t = 0.5 s"),
    ("ABORT", "crashed with SIGABRT in fmi2DoStep at t = 0.5 s"),
    ("EXIT", "called exit(3) in fmi2DoStep at t = 0.5 s"),
    ("BADLOG", "crashed with SIGSEGV in fmi2DoStep at t = 0.5 s"),
    (
        "HANG",
        "did not return from fmi2DoStep at t = 0.5 s within 1 s (--call-timeout)",
    ),
];

/// results.csv and the reason of the same run with an FMU whose step returns fmi2Error.
fn reference(threads: &str) -> (Vec<u8>, String) {
    let dir = tempfile::tempdir().unwrap();
    scenario(dir.path(), None);
    let (code, _, stderr) = run_cli(
        &["run", "two.toml", "--out", "out", "--threads", threads],
        dir.path(),
    );
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("returned fmi2Error from fmi2DoStep at t = 0.5 s"),
        "{stderr}"
    );
    (std::fs::read(dir.path().join("out/results.csv")).unwrap(), stderr)
}

fn run_crashing(threads: &str) {
    let (want_csv, _) = reference(threads);
    let (_, rows) = {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("r.csv");
        std::fs::write(&p, &want_csv).unwrap();
        read_csv(&p)
    };
    assert_eq!(
        rows.last().unwrap()[0],
        0.45,
        "the failing run keeps the rows before t = 0.5 s"
    );
    for (mode, said) in CASES {
        let dir = tempfile::tempdir().unwrap();
        scenario(dir.path(), Some(mode));
        let began = Instant::now();
        let (code, _, stderr) = run_cli(
            &[
                "run",
                "two.toml",
                "--out",
                "out",
                "--threads",
                threads,
                "--call-timeout",
                "1",
            ],
            dir.path(),
        );
        assert_eq!(code, 1, "{mode}: {stderr}");
        let whole = format!("instance 'a' (lag.fmu) {said}");
        assert!(stderr.contains(&whole), "{mode}: {whole:?} not in {stderr}");
        assert!(stderr.contains("the run stopped early"), "{mode}: {stderr}");
        let out = dir.path().join("out");
        assert_eq!(
            std::fs::read(out.join("results.csv")).unwrap(),
            want_csv,
            "{mode}: results.csv holds every row a failing step keeps"
        );
        assert!(out.join("scenario.toml").exists(), "{mode}");
        let metrics: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
        assert_eq!(metrics["complete"], false, "{mode}");
        assert!(
            metrics["reason"].as_str().unwrap().contains(&whole),
            "{mode}: {metrics}"
        );
        assert_eq!(metrics["t_end_reached"], 0.49, "{mode}: {metrics}");
        if mode == "HANG" {
            assert!(
                began.elapsed() < Duration::from_secs(20),
                "the hang is cut at the call timeout"
            );
        }
    }
}

#[test]
fn run_on_one_thread_survives_every_crash_and_hang_of_a_foreign_fmu() {
    run_crashing("1");
}

#[test]
fn run_on_two_threads_survives_every_crash_and_hang_of_a_foreign_fmu() {
    run_crashing("2");
}

#[test]
fn simulate_survives_every_crash_and_hang_and_keeps_the_rows_before_it() {
    let sim = |dir: &Path| {
        run_cli(
            &[
                "simulate",
                "lag.fmu",
                "--stop",
                "1",
                "--step",
                "0.01",
                "--start-values",
                "fail_at=0.5",
                "--out",
                "sim.csv",
                "--call-timeout",
                "1",
            ],
            dir,
        )
    };
    let want = {
        let dir = tempfile::tempdir().unwrap();
        build_fmu(dir.path(), "lag", &Variant::default());
        let (code, _, stderr) = sim(dir.path());
        assert_eq!(code, 1, "{stderr}");
        std::fs::read(dir.path().join("sim.csv")).unwrap()
    };
    for (mode, said) in CASES {
        let dir = tempfile::tempdir().unwrap();
        build_fmu(
            dir.path(),
            "lag",
            &Variant {
                crash: Some(mode),
                ..Default::default()
            },
        );
        let (code, _, stderr) = sim(dir.path());
        assert_eq!(code, 1, "{mode}: {stderr}");
        let whole = format!("instance 'lag' (lag.fmu) {said}");
        assert!(stderr.contains(&whole), "{mode}: {whole:?} not in {stderr}");
        assert_eq!(
            std::fs::read(dir.path().join("sim.csv")).unwrap(),
            want,
            "{mode}: the rows up to t = 0.5 s"
        );
    }
}

#[test]
fn a_campaign_case_whose_fmu_crashes_is_a_failed_row_and_the_other_cases_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (mode, said) in CASES {
        scenario(d, Some(mode));
        std::fs::write(
            d.join("crash.toml"),
            "base = \"two.toml\"\n[[factor]]\nname = \"fail_at\"\nstart = \"a.fail_at\"\nlevels = [-1.0, 0.5, 2.0]\n",
        )
        .unwrap();
        let out = format!("camp-{mode}");
        let (code, stdout, stderr) = run_cli(
            &[
                "campaign",
                "crash.toml",
                "--out",
                &out,
                "--jobs",
                "2",
                "--call-timeout",
                "1",
            ],
            d,
        );
        assert_eq!(code, 0, "{mode}: {stdout}\n{stderr}");
        assert!(stdout.contains("1 of 3 cases failed"), "{mode}: {stdout}");
        let csv = std::fs::read_to_string(d.join(&out).join("campaign.csv")).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 4, "{csv}");
        assert!(lines[1].contains(",true,"), "fail_at = -1 never fails: {csv}");
        assert!(lines[2].contains(",false,"), "{csv}");
        let whole = format!("instance 'a' (lag.fmu) {said}");
        assert!(lines[2].contains(&whole), "{mode}: {whole:?} not in {csv}");
        assert!(
            lines[3].contains(",true,"),
            "fail_at = 2 is after the stop time: {csv}"
        );
    }
}

#[test]
fn with_isolation_never_a_crashing_fmu_takes_the_orchestrator_with_it() {
    let dir = tempfile::tempdir().unwrap();
    scenario(dir.path(), Some("SEGV"));
    let (code, _, stderr) = run_cli(
        &["run", "two.toml", "--out", "out", "--isolation", "never"],
        dir.path(),
    );
    assert_eq!(code, -1, "killed by the signal, no exit code: {stderr}");
    assert!(!stderr.contains("crashed with"), "{stderr}");
}

/// The study's observer stops a diverging run (--stop-on-claim-failure) in the parent; the
/// child, a few steps on by then, stops too, and the parent keeps only the rows up to the
/// point where its observer stopped: the same files as an in-process run.
#[test]
fn an_observer_that_stops_the_run_in_the_parent_keeps_the_rows_of_an_in_process_run() {
    use cosim::{Algorithm, Isolation, RunOptions};
    use formation_study::{run_scenario_with, study, StudyOptions};
    let mut sc = study::paper().unwrap();
    sc.experiment.algorithm = Algorithm::Jacobi;
    sc.set_step(0.002);
    let dir = tempfile::tempdir().unwrap();
    let run = |isolation, name: &str| {
        let out = run_scenario_with(
            &sc,
            &RunOptions {
                out_dir: Some(dir.path().join(name)),
                isolation,
                ..Default::default()
            },
            &StudyOptions {
                stop_on_claim_failure: true,
            },
        )
        .unwrap();
        assert!(!out.complete);
        out
    };
    let (a, b) = (run(Isolation::Never, "in"), run(Isolation::Always, "child"));
    assert_eq!(a.reason, b.reason);
    assert_eq!(a.t_end_reached, b.t_end_reached);
    assert_eq!(a.steps, b.steps);
    assert_eq!(
        std::fs::read(&a.results_csv).unwrap(),
        std::fs::read(&b.results_csv).unwrap()
    );
    let metrics = |o: &formation_study::RunOutcome| {
        let text = std::fs::read_to_string(&o.metrics_json).unwrap();
        common::without_wall_time(serde_json::from_str(&text).unwrap())
    };
    assert_eq!(metrics(&a), metrics(&b), "the metrics, observed in the parent");
}
