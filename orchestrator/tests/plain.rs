//! A scenario without formation agents (two instances of the C test FMU) runs as a plain
//! co-simulation through the CLI: results.csv, scenario.toml, metrics.json with the run's
//! report, a short run summary, no study claims and no figures; exit code 0.

mod common;

use common::*;

const TWO_LAGS: &str = r#"connections = ["a.y -> b.u", "b.x -> a.u"]
[experiment]
start = 0.0
stop = 1.0
step = 0.01
[fmus]
lag = "lag.fmu"
[[instances]]
name = "a"
fmu = "lag"
start = { k = 1.0, x0 = 1.0 }
[[instances]]
name = "b"
fmu = "lag"
start = { k = 2.0, x0 = -1.0 }
"#;

#[test]
fn a_scenario_without_formation_agents_runs_as_a_plain_co_simulation() {
    let dir = tempfile::tempdir().unwrap();
    build_fmu(dir.path(), "lag", &Variant::default());
    std::fs::write(dir.path().join("two.toml"), TWO_LAGS).unwrap();
    let (code, stdout, stderr) = run_cli(&["run", "two.toml", "--out", "out"], dir.path());
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let out = dir.path().join("out");
    assert!(out.join("results.csv").is_file());
    assert!(out.join("scenario.toml").is_file());
    assert!(!out.join("figures").exists(), "no study figures for a plain run");
    assert!(
        !out.join("report.html").exists(),
        "no study report for a plain run"
    );
    for word in ["claims", "observer", "formation", "n/a"] {
        assert!(!stdout.contains(word), "the summary mentions {word:?}:\n{stdout}");
    }
    assert!(
        stdout.contains("run: complete (2 instances: a, b), 100 steps"),
        "{stdout}"
    );
    assert!(!stderr.contains("missing columns"), "{stderr}");

    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["kind"], "co-simulation");
    assert_eq!(m["complete"], true);
    assert_eq!(m["steps"], 100);
    assert_eq!(m["instances"], serde_json::json!(["a", "b"]));
    assert!(m.get("claims").is_none() && m.get("claims_pass").is_none(), "{m}");
}

#[test]
fn a_plain_run_that_fails_keeps_its_rows_and_reports_why() {
    let dir = tempfile::tempdir().unwrap();
    build_fmu(dir.path(), "lag", &Variant::default());
    // the C test FMU fails fmi2DoStep when its fail_at parameter is reached
    let text = TWO_LAGS.replace(
        "start = { k = 2.0, x0 = -1.0 }",
        "start = { k = 2.0, x0 = -1.0, fail_at = 0.5 }",
    );
    std::fs::write(dir.path().join("two.toml"), text).unwrap();
    let (code, stdout, stderr) = run_cli(&["run", "two.toml", "--out", "out"], dir.path());
    assert_eq!(code, 1, "{stdout}\n{stderr}");
    assert!(stdout.contains("run: stopped early"), "{stdout}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("out/metrics.json")).unwrap()).unwrap();
    assert_eq!(m["complete"], false);
    assert!(m["reason"].as_str().unwrap().contains("fmi2DoStep"), "{m}");
}

#[test]
fn checks_on_a_foreign_fmu_fail_a_ci_run_with_exit_code_3() {
    let dir = tempfile::tempdir().unwrap();
    build_fmu(dir.path(), "lag", &Variant::default());
    // b follows a with k = 2: x_b stays within [-1, 1]; its final value is about 0.3
    let checks = r#"
[[checks]]
variable = "b.x"
kind = "max_abs"
below = 1.0000001

[[checks]]
name = "b ends near a"
variable = "b.x"
kind = "at"
at = 0.5
above = 5.0

[[checks]]
variable = "a.x"
kind = "max"
from = 0.5
to = 3.0
below = 10.0

[[checks]]
metric = "steps"
equals = 100.0
tolerance = 0.0
"#;
    std::fs::write(dir.path().join("two.toml"), format!("{TWO_LAGS}{checks}")).unwrap();
    let (code, stdout, stderr) = run_cli(&["run", "two.toml", "--out", "out"], dir.path());
    assert_eq!(
        code, 0,
        "without --check a failed check is reported, not an error: {stderr}"
    );
    assert!(
        stdout.contains("checks:") && stdout.contains("FAIL") && stdout.contains("n/a"),
        "{stdout}"
    );
    let (code, _, stderr) = run_cli(&["run", "two.toml", "--out", "out", "--check"], dir.path());
    assert_eq!(code, 3, "{stderr}");
    assert!(stderr.contains("1 of 4 checks failed: b ends near a"), "{stderr}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("out/metrics.json")).unwrap()).unwrap();
    let pass: Vec<serde_json::Value> = m["checks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["pass"].clone())
        .collect();
    assert_eq!(
        pass,
        [true.into(), false.into(), serde_json::Value::Null, true.into()],
        "{m}"
    );
    assert_eq!(m["checks_pass"], false);
}

#[test]
fn a_bad_check_is_an_input_error_naming_its_field() {
    let dir = tempfile::tempdir().unwrap();
    build_fmu(dir.path(), "lag", &Variant::default());
    let bad = "\n[[checks]]\nvariable = \"b.x\"\nkind = \"max\"\n";
    std::fs::write(dir.path().join("two.toml"), format!("{TWO_LAGS}{bad}")).unwrap();
    let (code, _, stderr) = run_cli(&["run", "two.toml", "--out", "out"], dir.path());
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("checks[0].below") && stderr.contains("needs a bound"),
        "{stderr}"
    );
}
