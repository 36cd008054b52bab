//! The orchestrator on an FMU that the project's export layer did not produce: a tiny
//! first-order lag written in C (tests/fixtures/c-fmu), compiled with gcc and zipped by the test.

mod common;

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use common::*;
use cosim::fmu::FmuFile;
use cosim::scenario::Origin;
use cosim::{run_scenario, simulate_fmu, Algorithm, RunOptions, Scenario, SimulateOptions, StartValue};
use fmi::fmi2::instance::Common;

/// The cache of a campaign worker: the same loaded file while the file is unchanged, a
/// fresh load once it has been rewritten or forgotten, and a failed load not kept.
#[test]
fn the_fmu_cache_reuses_a_file_until_it_changes_or_is_forgotten() {
    use cosim::fmu::{FmuCache, Validation};
    let (_dir, path) = lag_fmu();
    let cache = FmuCache::default();
    let a = cache.load(&path, Validation::Strict).unwrap();
    let b = cache.load(&path, Validation::Strict).unwrap();
    assert!(Arc::ptr_eq(&a, &b));
    assert_eq!(cache.len(), 1);
    // the same bytes written again: a new modification time
    let bytes = std::fs::read(&path).unwrap();
    let later = std::time::SystemTime::now() + std::time::Duration::from_secs(5);
    std::fs::write(&path, &bytes).unwrap();
    std::fs::File::options()
        .write(true)
        .open(&path)
        .unwrap()
        .set_modified(later)
        .unwrap();
    let c = cache.load(&path, Validation::Strict).unwrap();
    assert!(!Arc::ptr_eq(&a, &c));
    assert_eq!(cache.len(), 1);
    cache.forget(&path);
    assert!(cache.is_empty());
    let d = cache.load(&path, Validation::Strict).unwrap();
    assert!(!Arc::ptr_eq(&c, &d));
    std::fs::write(&path, b"not a zip").unwrap();
    assert!(cache.load(&path, Validation::Strict).is_err());
    assert!(cache.is_empty(), "a failed load is not kept");
}

/// An FMU whose globals outlive its instances (canBeInstantiatedOnlyOncePerProcess) is
/// loaded afresh for every run, a library of its own each time.
#[test]
fn the_fmu_cache_never_keeps_an_fmu_that_can_be_instantiated_only_once_per_process() {
    use cosim::fmu::{FmuCache, Validation};
    let dir = tempfile::tempdir().unwrap();
    let xml = LAG_XML.replace(
        r#"canHandleVariableCommunicationStepSize="true""#,
        r#"canHandleVariableCommunicationStepSize="true"
    canBeInstantiatedOnlyOncePerProcess="true""#,
    );
    assert_ne!(xml, LAG_XML);
    let path = build_fmu(
        dir.path(),
        "lag_once",
        &Variant {
            xml: Some(xml),
            ..Default::default()
        },
    );
    let cache = FmuCache::default();
    let a = cache.load(&path, Validation::Strict).unwrap();
    let b = cache.load(&path, Validation::Strict).unwrap();
    assert!(!Arc::ptr_eq(&a, &b));
    assert!(cache.is_empty());
}

#[test]
fn loads_and_instantiates_twice() {
    let (_dir, path) = lag_fmu();
    let f = FmuFile::load(&path).unwrap();
    let md = f.desc();
    assert_eq!(md.model_name, "lag");
    assert!(md.has_feedthrough());
    let k = md.variable("k").unwrap();
    assert_eq!(k.unit.as_deref(), Some("1/s"));
    assert_eq!((k.min, k.max), (Some(0.0), Some(100.0)));
    assert!(f.missing_optional.is_empty());

    let mut a = f.instantiate("a", false).unwrap();
    let mut b = f.instantiate("b", false).unwrap();
    for (inst, kv) in [(&mut a, 1.0), (&mut b, 3.0)] {
        inst.setup_experiment(None, 0.0, Some(1.0)).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.set_real(&[3], &[kv]).unwrap();
        inst.exit_initialization_mode().unwrap();
    }
    for k in 0..10 {
        let t = k as f64 * 0.1;
        a.do_step(t, 0.1, true).unwrap();
        b.do_step(t, 0.1, true).unwrap();
    }
    let mut xa = [0.0];
    let mut xb = [0.0];
    a.get_real(&[0], &mut xa).unwrap();
    b.get_real(&[0], &mut xb).unwrap();
    // two independent instances of one unpacked FMU
    assert!((xa[0] - (-1.0f64).exp()).abs() < 1e-12, "{}", xa[0]);
    assert!((xb[0] - (-3.0f64).exp()).abs() < 1e-12, "{}", xb[0]);
}

#[test]
fn simulate_matches_the_analytic_solution() {
    let (dir, path) = lag_fmu();
    let out = dir.path().join("out.csv");
    let o = simulate_fmu(
        &path,
        &SimulateOptions {
            stop_time: Some(2.0),
            step: Some(0.01),
            start_values: vec![
                ("k".into(), StartValue::Float(2.0)),
                ("x0".into(), StartValue::Int(3)),
            ],
            output: Some(out.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(o.complete, "{:?}", o.reason);
    assert_eq!(o.rows, 201);
    let (header, rows) = read_csv(&out);
    // fmpy's order: Real outputs, Integer outputs, Boolean outputs; bare names
    assert_eq!(
        header,
        ["time", "x", "y", "count", "n_out", "positive", "flag_out"]
    );
    for (k, r) in rows.iter().enumerate() {
        let t = k as f64 * 0.01;
        assert_eq!(r[0], t, "time is t0 + k h");
        let exact = 3.0 * (-2.0 * t).exp();
        assert!(
            (r[1] - exact).abs() < 1e-12 * exact.max(1.0),
            "t={t}: {} vs {exact}",
            r[1]
        );
        assert_eq!(r[2], r[1], "y = x + d u with u = 0");
        assert_eq!(r[3], k as f64, "count");
        assert_eq!(r[5], 1.0, "positive");
    }
}

#[test]
fn simulate_with_an_input_table_follows_fmpy() {
    let (dir, path) = lag_fmu();
    let table = dir.path().join("in.csv");
    std::fs::write(&table, "time,u,n_in\n0,0,0\n1,2,5\n2,2,7\n").unwrap();
    let out = dir.path().join("out.csv");
    let h = 0.1;
    let o = simulate_fmu(
        &path,
        &SimulateOptions {
            stop_time: Some(2.0),
            step: Some(h),
            input: Some(table),
            output: Some(out.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(o.complete, "{:?}", o.reason);
    let (header, rows) = read_csv(&out);
    let (ix, iy, in_out) = (col(&header, "x"), col(&header, "y"), col(&header, "n_out"));
    // reference: u(t) linear (continuous Real), n_in the last sample at or before t
    // (discrete Integer; fmpy applies inputs before a step with after_event = True)
    let u_at = |t: f64| if t <= 1.0 { 2.0 * t } else { 2.0 };
    let n_at = |t: f64| if t < 1.0 - 1e-9 { 0 } else { 5 };
    let (k_rate, d) = (1.0f64, 0.5);
    let e = (-k_rate * h).exp();
    let mut x = 1.0;
    let mut u_prev = u_at(0.0);
    let mut n_prev = n_at(0.0);
    for (k, r) in rows.iter().enumerate() {
        let t = k as f64 * h;
        assert!((r[ix] - x).abs() < 1e-12, "x at t={t}: {} vs {x}", r[ix]);
        // the row of t_k shows the input applied at t_{k-1} (fmpy records before applying)
        assert!((r[iy] - (x + d * u_prev)).abs() < 1e-12, "y at t={t}");
        assert_eq!(r[in_out], (n_prev + k as i32) as f64, "n_out at t={t}");
        let u = u_at(t);
        x = x * e + u * (1.0 - e) / k_rate;
        u_prev = u;
        n_prev = n_at(t);
    }
}

/// The C FMU as a plain Rust model, for the reference masters below.
#[derive(Clone, Copy)]
struct Lag {
    x: f64,
    u: f64,
    n_in: i32,
    flag_in: bool,
    steps: i32,
    k: f64,
    d: f64,
}

impl Lag {
    fn outputs(&self) -> [f64; 6] {
        [
            self.x,
            self.x + self.d * self.u,
            self.steps as f64,
            if self.x > 0.0 { 1.0 } else { 0.0 },
            (self.n_in + self.steps) as f64,
            if self.flag_in { 1.0 } else { 0.0 },
        ]
    }
    fn step(&mut self, h: f64) {
        let e = (-self.k * h).exp();
        self.x = self.x * e + self.u * (1.0 - e) / self.k;
        self.steps += 1;
    }
}

/// Reference of the documented algorithms for the two-instance loop
/// a.y -> b.u, b.x -> a.u, a.n_out -> b.n_in, a.flag_out -> b.flag_in
/// (both instances have feedthrough, order [a, b]). Returns the rows t_0..t_N.
fn reference(alg: Algorithm, n: usize, h: f64) -> Vec<[f64; 12]> {
    let mut m = [
        Lag {
            x: 1.0,
            u: 0.0,
            n_in: 0,
            flag_in: true,
            steps: 0,
            k: 1.0,
            d: 0.5,
        },
        Lag {
            x: -1.0,
            u: 0.0,
            n_in: 0,
            flag_in: false,
            steps: 0,
            k: 2.0,
            d: 0.25,
        },
    ];
    let mut store = [m[0].outputs(), m[1].outputs()];
    let set = |m: &mut [Lag; 2], i: usize, store: &[[f64; 6]; 2]| {
        if i == 0 {
            m[0].u = store[1][0];
        } else {
            m[1].u = store[0][1];
            m[1].n_in = store[0][4] as i32;
            m[1].flag_in = store[0][5] != 0.0;
        }
    };
    // initial exchange (both have feedthrough)
    for i in 0..2 {
        set(&mut m, i, &store);
        store[i] = m[i].outputs();
    }
    let mut rows = Vec::new();
    let row = |s: &[[f64; 6]; 2]| {
        let mut r = [0.0; 12];
        r[..6].copy_from_slice(&s[0]);
        r[6..].copy_from_slice(&s[1]);
        r
    };
    for _ in 0..n {
        let mut snap = [[0.0; 6]; 2];
        match alg {
            Algorithm::GaussSeidel => {
                for i in 0..2 {
                    set(&mut m, i, &store);
                    store[i] = m[i].outputs();
                    snap[i] = store[i];
                    m[i].step(h);
                }
            }
            Algorithm::Jacobi => {
                for i in 0..2 {
                    set(&mut m, i, &store);
                    snap[i] = store[i];
                }
                for lag in m.iter_mut() {
                    lag.step(h);
                }
                for i in 0..2 {
                    store[i] = m[i].outputs();
                }
            }
        }
        rows.push(row(&snap));
    }
    if alg == Algorithm::GaussSeidel {
        for i in 0..2 {
            set(&mut m, i, &store);
            store[i] = m[i].outputs();
        }
    }
    rows.push(row(&store));
    rows
}

fn two_lag_scenario(dir: &std::path::Path, extra: &str) -> Scenario {
    let (_d, _) = (0, 0);
    build_fmu(dir, "lag", &Variant::default());
    let text = format!(
        r#"connections = [
  "a.y -> b.u",
  "b.x -> a.u",
  "a.n_out -> b.n_in",
  "a.flag_out -> b.flag_in",
]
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
start = {{ k = 1.0, x0 = 1.0, d = 0.5, flag_in = true }}
[[instances]]
name = "b"
fmu = "lag"
start = {{ k = 2, x0 = -1.0, d = 0.25, label = "second" }}
{extra}"#
    );
    let p = dir.join("two.toml");
    std::fs::write(&p, text).unwrap();
    Scenario::from_file(&p).unwrap()
}

fn check_against_reference(alg: Algorithm) {
    let dir = tempfile::tempdir().unwrap();
    let mut sc = two_lag_scenario(dir.path(), "");
    sc.experiment.algorithm = alg;
    let out = run_scenario(
        &sc,
        &RunOptions {
            out_dir: Some(dir.path().join(format!("out-{alg}"))),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(out.complete, "{:?}", out.reason);
    assert_eq!(out.steps, 100);
    let (header, rows) = read_csv(&out.results_csv);
    let names: Vec<String> = ["a", "b"]
        .iter()
        .flat_map(|i| {
            ["x", "y", "count", "positive", "n_out", "flag_out"]
                .iter()
                .map(move |v| format!("{i}.{v}"))
        })
        .collect();
    assert_eq!(header[0], "time");
    assert_eq!(
        &header[1..],
        &names[..],
        "every output, instance order then ModelVariables order"
    );
    let reference = reference(alg, 100, 0.01);
    let recorded: Vec<usize> = (0..=100).filter(|k| k % 5 == 0).collect();
    assert_eq!(
        rows.len(),
        recorded.len(),
        "rows at the record interval, start and stop"
    );
    for (r, &k) in rows.iter().zip(&recorded) {
        assert_eq!(r[0], k as f64 * 0.01);
        for (j, (&got, &want)) in r[1..].iter().zip(reference[k].iter()).enumerate() {
            assert!(
                (got - want).abs() <= 1e-13 * want.abs().max(1.0),
                "{alg} t={} {}: {got} vs {want}",
                r[0],
                names[j]
            );
        }
    }
    let metrics = std::fs::read_to_string(out.out_dir.join("metrics.json")).unwrap();
    assert!(metrics.contains("\"complete\": true"), "{metrics}");
    let eff = std::fs::read_to_string(&out.scenario_toml).unwrap();
    assert!(eff.contains(alg.name()), "{eff}");
}

#[test]
fn two_instances_gauss_seidel() {
    check_against_reference(Algorithm::GaussSeidel);
}

#[test]
fn two_instances_jacobi() {
    check_against_reference(Algorithm::Jacobi);
}

#[test]
fn algorithms_differ_but_converge() {
    // with a feedback loop the algorithms differ at finite h and agree as h -> 0
    let diff = |n: usize| {
        let h = 1.0 / n as f64;
        let gs = reference(Algorithm::GaussSeidel, n, h);
        let ja = reference(Algorithm::Jacobi, n, h);
        (gs[n][6] - ja[n][6]).abs()
    };
    let (d1, d2) = (diff(100), diff(200));
    assert!(d1 > 1e-6 && d2 < 0.6 * d1, "{d1} {d2}");
}

#[test]
fn two_runs_give_identical_results() {
    let dir = tempfile::tempdir().unwrap();
    let sc = two_lag_scenario(dir.path(), "");
    let mut bytes = Vec::new();
    for i in 0..2 {
        let out = run_scenario(
            &sc,
            &RunOptions {
                out_dir: Some(dir.path().join(format!("run{i}"))),
                ..Default::default()
            },
        )
        .unwrap();
        bytes.push(std::fs::read(out.results_csv).unwrap());
    }
    assert!(!bytes[0].is_empty());
    assert_eq!(bytes[0], bytes[1]);
}

#[test]
fn recorded_selection_and_connected_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let mut sc = two_lag_scenario(dir.path(), "");
    sc.record.variables = vec!["b.u".into(), "a.x".into(), "b.k".into()];
    let out = run_scenario(
        &sc,
        &RunOptions {
            out_dir: Some(dir.path().join("sel")),
            ..Default::default()
        },
    )
    .unwrap();
    let (header, rows) = read_csv(&out.results_csv);
    assert_eq!(header, ["time", "b.u", "a.x", "b.k"]);
    let reference = reference(Algorithm::GaussSeidel, 100, 0.01);
    for r in &rows {
        let k = (r[0] / 0.01).round() as usize;
        // a connected input shows its source's value: b.u = a.y
        assert!((r[1] - reference[k][1]).abs() < 1e-13, "t={}", r[0]);
        assert!((r[2] - reference[k][0]).abs() < 1e-13);
        assert_eq!(r[3], 2.0);
    }
}

#[test]
fn failure_mid_run_keeps_results_and_says_who_and_when() {
    let dir = tempfile::tempdir().unwrap();
    let mut sc = two_lag_scenario(dir.path(), "");
    sc.set_start("a.fail_at", StartValue::Float(0.5)).unwrap();
    let out = run_scenario(
        &sc,
        &RunOptions {
            out_dir: Some(dir.path().join("fail")),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(!out.complete);
    let reason = out.reason.clone().unwrap();
    assert!(reason.contains("instance 'a'"), "{reason}");
    assert!(reason.contains("fmi2DoStep"), "{reason}");
    assert!(reason.contains("fmi2Error"), "{reason}");
    assert!(reason.contains("at t = 0.5 s"), "{reason}");
    let (_, rows) = read_csv(&out.results_csv);
    assert_eq!(
        rows.last().unwrap()[0],
        0.45,
        "every row up to the failure is kept"
    );
    assert_eq!(rows.len(), 10);
    let metrics = std::fs::read_to_string(out.out_dir.join("metrics.json")).unwrap();
    assert!(metrics.contains("\"complete\": false"), "{metrics}");
    assert!(metrics.contains("fmi2DoStep"), "{metrics}");
}

#[test]
fn interrupt_stops_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let sc = two_lag_scenario(dir.path(), "");
    let out = run_scenario(
        &sc,
        &RunOptions {
            out_dir: Some(dir.path().join("int")),
            cancel: Some(Arc::new(AtomicBool::new(true))),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(!out.complete);
    assert!(out.reason.unwrap().contains("interrupted"));
    let (_, rows) = read_csv(&out.results_csv);
    assert_eq!(rows.len(), 1, "the row of the interrupt time");
}

#[test]
fn info_shows_variables_and_capabilities() {
    let (_dir, path) = lag_fmu();
    let text = cosim::info::fmu_info(&path).unwrap();
    for needle in [
        "Model:          lag",
        "canHandleVariableCommunicationStepSize   yes",
        "linux64",
        "1/s",
        "0..100",
        "Default experiment: start 0, stop 2, step 0.01",
        "fail_at",
        "Direct feedthrough: yes",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
}

#[test]
fn cli_run_simulate_info_and_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let sc = two_lag_scenario(dir.path(), "");
    let _ = sc;
    let d = dir.path();
    let (code, stdout, stderr) = run_cli(&["run", "two.toml", "--out", "cli", "--algorithm", "jacobi"], d);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    assert!(d.join("cli/results.csv").exists());
    assert!(std::fs::read_to_string(d.join("cli/scenario.toml"))
        .unwrap()
        .contains("jacobi"));

    let (code, _, stderr) = run_cli(&["run", "two.toml", "--out", "cli2", "--set", "a.fail_at=0.2"], d);
    assert_eq!(code, 1, "a simulation failure exits with 1: {stderr}");
    assert!(stderr.contains("instance 'a'"), "{stderr}");

    let (code, _, stderr) = run_cli(&["run", "two.toml", "--step=-0.3"], d);
    assert_eq!(code, 2, "an input error exits with 2: {stderr}");
    assert!(
        stderr.contains("--step") && stderr.contains("experiment.step = -0.3 must be > 0"),
        "the message names the flag that set it: {stderr}"
    );
    assert!(
        !stderr.contains("panicked") && !stderr.contains("backtrace"),
        "{stderr}"
    );

    let (code, _, stderr) = run_cli(&["run", "two.toml", "--set", "a.kk=1"], d);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("did you mean `k`"), "{stderr}");

    let (code, stdout, stderr) = run_cli(
        &[
            "simulate",
            "lag.fmu",
            "--stop",
            "1",
            "--step",
            "0.1",
            "--start-values",
            "k=2",
            "x0=2",
            "--out",
            "sim.csv",
        ],
        d,
    );
    assert_eq!(code, 0, "{stdout}{stderr}");
    let (header, rows) = read_csv(&d.join("sim.csv"));
    assert_eq!(rows.len(), 11);
    let x = rows[10][col(&header, "x")];
    assert!((x - 2.0 * (-2.0f64).exp()).abs() < 1e-12);

    let (code, stdout, _) = run_cli(&["info", "lag.fmu"], d);
    assert_eq!(code, 0);
    assert!(stdout.contains("fail_at"));

    let (code, _, stderr) = run_cli(&["info", "missing.fmu"], d);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("missing.fmu") && stderr.contains("does not exist"),
        "{stderr}"
    );

    let (code, _, _) = run_cli(&["run", "--no-such-option"], d);
    assert_eq!(code, 2, "clap usage errors exit with 2");
}

#[test]
fn origin_for_inline_scenarios() {
    let dir = tempfile::tempdir().unwrap();
    build_fmu(dir.path(), "lag", &Variant::default());
    let sc = Scenario::from_toml_str(
        "[experiment]\nstop = 1.0\nstep = 0.5\n[fmus]\nlag = \"lag.fmu\"\n[[instances]]\nname = \"a\"\nfmu = \"lag\"\n",
        Origin {
            name: "inline".into(),
            dir: dir.path().to_owned(),
            stem: "inline".into(),
            text: None,
        },
    )
    .unwrap();
    let out = run_scenario(
        &sc,
        &RunOptions {
            out_dir: Some(dir.path().join("o")),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(out.complete);
    assert_eq!(out.rows_written, 3);
}
