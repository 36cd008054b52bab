//! The communication fault kinds end to end (fmu-network/FAULTS.md): the link-loss stress
//! test of scenarios/link-loss.toml, the fault values' independence from the communication
//! step in a closed loop, and bad fault specifications as input errors.
//!
//! These tests run the real FMUs: `cargo build --workspace` (same profile) first.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use cosim::{Algorithm, RunOptions, Scenario};
use formation_study::metrics::FaultSource;
use formation_study::pack::NetworkConfig;
use formation_study::run_scenario;
use formation_study::study::{network_table, scenario_from_file, set_network};

const LINK_LOSS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/link-loss.toml");

use common::run_complete as run;

/// results.csv as column name → values, and the times.
fn read_csv(path: &Path) -> (Vec<f64>, BTreeMap<String, Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(str::to_owned).collect();
    let mut cols: BTreeMap<String, Vec<f64>> = header.iter().map(|h| (h.clone(), Vec::new())).collect();
    for l in lines {
        for (h, x) in header.iter().zip(l.split(',')) {
            cols.get_mut(h).unwrap().push(x.parse().unwrap());
        }
    }
    (cols["time"].clone(), cols)
}

/// The paper's network with `faults` (`[[faults]]` tables) after its own two, or instead of
/// them.
fn paper_with(faults: &str, keep_papers: bool) -> NetworkConfig {
    let mut text = NetworkConfig::paper().to_toml_string();
    let leader = text.find("\n[leader]").unwrap();
    let from = if keep_papers {
        leader
    } else {
        text.find("\n[[faults]]").unwrap()
    };
    text.replace_range(from..leader, &format!("\n{faults}\n"));
    NetworkConfig::from_toml_str(&text).unwrap()
}

fn fault(link: &str, start: f64, end: f64, kind: &str) -> String {
    format!("[[faults]]\nlink = {link}\nstart = {start:?}\nend = {end:?}\n{kind}\n\n")
}

const HARSH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/harsh.toml");
const HARSH_INFEASIBLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/harsh-infeasible.toml");
const LINK_LOSS_LAW2: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/link-loss-law2.toml");
const HARSH_LAW2: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/harsh-law2.toml");
const OUTAGES_BASE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/outages-base.toml");
const PAPER_CERTIFIED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/paper-certified.toml");
const OUTAGES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../campaigns/outages.toml");

/// The stress-test scenarios are generated, not hand-edited: each file is what its
/// generator writes (`WRITE_SCENARIOS=1 cargo test --release -p orchestrator --test faults
/// scenario_files` rewrites them after a change of the generator or of paper.toml).
#[test]
fn scenario_files_are_what_their_generators_write() {
    for (path, text) in [
        (LINK_LOSS, formation_study::study::link_loss_scenario()),
        (HARSH, formation_study::study::harsh_scenario()),
        (
            HARSH_INFEASIBLE,
            formation_study::study::harsh_infeasible_scenario(),
        ),
        (
            LINK_LOSS_LAW2,
            formation_study::study::link_loss_certified_scenario(),
        ),
        (HARSH_LAW2, formation_study::study::harsh_certified_scenario()),
        (OUTAGES_BASE, formation_study::study::outages_base_scenario()),
        (
            PAPER_CERTIFIED,
            formation_study::study::paper_certified_scenario(),
        ),
        (OUTAGES, formation_study::study::outages_campaign()),
    ] {
        if std::env::var_os("WRITE_SCENARIOS").is_some() {
            std::fs::write(path, &text).unwrap();
        }
        let file = std::fs::read_to_string(path).unwrap();
        assert!(
            file == text,
            "{path} is not what its generator writes; rerun with WRITE_SCENARIOS=1"
        );
    }
}

#[test]
fn link_loss_scenario_is_the_paper_with_a21_and_b5_lost() {
    let sc = scenario_from_file(Path::new(LINK_LOSS)).unwrap();
    let paper = formation_study::study::paper().unwrap();
    assert_eq!(sc.connections, paper.connections);
    assert_eq!(sc.instances, paper.instances);
    assert_eq!(sc.experiment, paper.experiment);
    let want = paper_with(
        &(fault("{ from = 1, to = 2 }", 10.0, 15.0, "kind = \"loss\"")
            + &fault("{ pin = 5 }", 20.0, 25.0, "kind = \"loss\"")),
        false,
    );
    assert_eq!(network_table(&sc).unwrap(), want);
    // What the study will warn about: Assumption 3 broken, agents cut off.
    let cut = want.leader_cutoffs();
    let ids: Vec<Vec<usize>> = cut
        .iter()
        .map(|c| c.agents.iter().map(|a| a.0).collect())
        .collect();
    assert_eq!(ids, [vec![2, 3, 8], vec![5]]);
}

/// Measured (GS, 1 ms): while a21 is lost, agents 2, 3 and 8 get nothing from the leader
/// and extrapolate; the leader moves linearly in x and stands still in z, so their x and z
/// estimates stay exact (drift < 1e-11 m), but its y accelerates and their y estimate drifts
/// 0.84 m = 8.4 ρ∞. The first ξ_p,y after the recovery at 15 s is then 8 times its bound,
/// uav2's observer clamps on the very step, and through the network terms (ξ downstream,
/// Lᵀw upstream to uav1) every agent's y observer diverges within 10 ms and never recovers
/// (|ξ_p/ρ| ≈ 6e9); x and z keep their prescribed performance (ratio ≤ 0.23) to the end.
/// The run completes without a non-finite value: a stress test of Assumption 3, not a crash.
#[test]
fn losing_a21_for_five_seconds_loses_the_y_observers_at_the_recovery() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario_from_file(Path::new(LINK_LOSS)).unwrap();
    let out = run(&sc, dir.path());
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out.metrics_json).unwrap()).unwrap();
    assert_eq!(m["complete"], true);
    assert_eq!(m["nonfinite_values"], 0);
    let ratio = m["observer_max_ratio"].as_f64().unwrap();
    assert!(ratio > 1e8, "observer max ratio {ratio}, measured 5.9e9");
    assert_eq!(m["vppb_violations"], 0, "measured: the VPPB is never crossed");
    let peak = m["formation_peak_after_10s_m"].as_f64().unwrap();
    assert!(
        (100.0..300.0).contains(&peak),
        "formation peak after 10 s {peak} m, measured 187 m"
    );
    assert_eq!(m["claims_pass"], false);
    for (agent, dims) in m["observer_max_ratio_per_agent"].as_object().unwrap() {
        let dims: Vec<f64> = dims
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r.as_f64().unwrap())
            .collect();
        assert!(dims[0] < 0.25, "{agent} x: {}", dims[0]);
        assert!(dims[1] > 1e8, "{agent} y: {}", dims[1]);
        if let Some(z) = dims.get(2) {
            assert!(*z < 0.25, "{agent} z: {z}");
        }
    }

    let (time, c) = read_csv(&out.results_csv);
    let within = |t: f64, a: f64, b: f64| a <= t + 1e-9 && t + 1e-9 < b;
    let at = |t0: f64| time.iter().position(|&t| (t - t0).abs() < 1e-6).unwrap();
    for (k, &t) in time.iter().enumerate() {
        let a21 = if within(t, 10.0, 15.0) { 0.0 } else { 1.0 };
        assert_eq!(c["network.w_1_2"][k], a21, "a21 at {t}");
        let b5 = if within(t, 20.0, 25.0) { 0.0 } else { 1.0 };
        assert_eq!(c["network.b_5"][k], b5, "b5 at {t}");
        if within(t, 10.0, 15.0) {
            for l in ["x", "y", "z"] {
                assert_eq!(
                    c[&format!("network.a2_xi_p_{l}")][k],
                    0.0,
                    "agent 2 hears nothing at {t}"
                );
            }
        }
        // The prescribed performance holds up to the recovery, in every dimension.
        if t < 15.0 - 1e-9 {
            for (inst, id) in [("uav1", 1), ("uav2", 2), ("uav3", 3), ("uav4", 4), ("uav5", 5)] {
                for l in ["x", "y", "z"] {
                    let r = c[&format!("network.a{id}_xi_p_{l}")][k] / c[&format!("{inst}.rho")][k];
                    assert!(r.abs() < 1.0, "{inst} {l} at {t}: {r}");
                }
            }
        }
    }
    let before = at(14.991);
    let leader_y = c["network.leader_p_y"][before];
    for inst in ["uav2", "uav3", "ugv8"] {
        let drift = c[&format!("{inst}.zeta_p_y")][before] - leader_y;
        assert!(
            (0.7..1.0).contains(&drift.abs()),
            "{inst}: y drift {drift} m, measured 0.843 m"
        );
        let dx = c[&format!("{inst}.zeta_p_x")][before] - c["network.leader_p_x"][before];
        assert!(dx.abs() < 1e-9, "{inst}: x drift {dx}");
    }
    assert_eq!(c["uav2.observer_clamps"][before], 0.0);
    assert!(
        c["uav2.observer_clamps"][at(15.001)] >= 1.0,
        "uav2 clamps at the recovery"
    );
    for inst in ["uav1", "uav3", "uav4", "uav5", "ugv6", "ugv7", "ugv8", "ugv9"] {
        assert_eq!(c[&format!("{inst}.observer_clamps")][before], 0.0, "{inst}");
        assert!(
            c[&format!("{inst}.observer_clamps")][at(15.011)] >= 1.0,
            "{inst} clamps by 15.011 s"
        );
    }
}

/// The paper with a fault of every kind, mild enough for the observers to keep their
/// prescribed performance: besides its sin_rand on a21 and b5, a32 scaled by 0.5, a43
/// dropping (zero) with p = 0.2, noise of 0.1 mm on a76, a 12.3 ms delay on a61, and a94
/// dropping (hold) with p = 0.2.
fn mild(step: f64) -> Scenario {
    let mut sc = formation_study::study::paper().unwrap();
    sc.experiment.stop = 26.001;
    sc.experiment.step = step;
    sc.experiment.algorithm = Algorithm::GaussSeidel;
    sc.record.interval = Some(0.01);
    let net = paper_with(
        &[
            fault(
                "{ from = 2, to = 3 }",
                10.0,
                15.0,
                "kind = \"scale\"\nfactor = 0.5",
            ),
            fault("{ from = 3, to = 4 }", 20.0, 25.0, "kind = \"dropout\"\np = 0.2"),
            fault(
                "{ from = 6, to = 7 }",
                10.0,
                15.0,
                "kind = \"noise\"\nsigma = 1e-4",
            ),
            fault("{ from = 1, to = 6 }", 20.0, 25.0, "kind = \"delay\"\nd = 0.0123"),
            fault(
                "{ from = 4, to = 9 }",
                10.0,
                15.0,
                "kind = \"dropout\"\np = 0.2\nmode = \"hold\"",
            ),
        ]
        .concat(),
        true,
    );
    assert_eq!(net.faults.len(), 7);
    set_network(&mut sc, &net);
    sc
}

/// Largest |a − b| over the position columns at common recorded times.
fn position_gap(a: &Path, b: &Path) -> f64 {
    let (ta, ca) = read_csv(a);
    let (tb, cb) = read_csv(b);
    let key = |t: f64| (t * 1e6).round() as i64;
    let rows_b: BTreeMap<i64, usize> = tb.iter().enumerate().map(|(k, &t)| (key(t), k)).collect();
    let mut worst = 0.0f64;
    for (ka, &t) in ta.iter().enumerate() {
        let Some(&kb) = rows_b.get(&key(t)) else { continue };
        for (name, col) in &ca {
            if name.contains(".pos_") {
                worst = worst.max((col[ka] - cb[name][kb]).abs());
            }
        }
    }
    worst
}

/// Fault values are functions of time: at the common times of a 1 ms and a 0.5 ms run the
/// faulty weights agree bit for bit, except sin_rand's by an ulp or two, because the FMU's
/// own clock is t_k + h (fmi2-slave), which lands an ulp away from the other grid's time and
/// moves sin(t) by that much (rand and the dropout draws are immune, see the period's 1e-9
/// tolerance). In the closed loop the step changes the trajectories anyway (the master's
/// zero-order hold is first order: the fault-free paper moves 22.5 mm between 1 and 0.5 ms);
/// the faults, a 12.3 ms delay interpolated between samples among them, add little to that
/// (measured 28.3 mm): within 1.5 times the fault-free gap.
#[test]
fn fault_values_do_not_depend_on_the_communication_step() {
    let d = tempfile::tempdir().unwrap();
    let coarse = run(&mild(0.001), &d.path().join("1ms"));
    let fine = run(&mild(0.0005), &d.path().join("0.5ms"));
    for o in [&coarse, &fine] {
        let r = o.report.as_ref().unwrap();
        let ratio = r.observer_max_ratio.unwrap();
        assert!(ratio < 1.0 && r.vppb_violations == Some(0), "{}", o.summary());
    }
    let (t1, c1) = read_csv(&coarse.results_csv);
    let (t2, c2) = read_csv(&fine.results_csv);
    assert_eq!(t1, t2, "both record every 10 ms");
    let mut lost = 0;
    for (name, a) in &c1 {
        if !(name.starts_with("network.w_") || name.starts_with("network.b_")) {
            continue;
        }
        let b = &c2[name];
        for (k, t) in t1.iter().enumerate() {
            if name == "network.w_1_2" || name == "network.b_5" {
                // |d/dt 0.5 sin(t) rand| ≤ 0.5 times a clock offset of up to two ulps of t
                // (2ε·t), and the same again for rounding the product.
                let bound = 2.0 * (0.5 * 2.0 * f64::EPSILON * t.max(1.0));
                assert!(
                    (a[k] - b[k]).abs() <= bound,
                    "{name} at {t}: {} vs {}",
                    a[k],
                    b[k]
                );
            } else {
                assert_eq!(
                    a[k].to_bits(),
                    b[k].to_bits(),
                    "{name} at {t}: {} vs {}",
                    a[k],
                    b[k]
                );
            }
        }
        if name == "network.w_3_4" {
            lost = a.iter().filter(|&&w| w == 0.0).count();
        }
    }
    assert!(lost > 50, "the dropout on a43 acted at {lost} recorded times");

    let faulty = position_gap(&coarse.results_csv, &fine.results_csv);
    let clean = |step: f64, name: &str| {
        let mut sc = mild(step);
        set_network(&mut sc, &NetworkConfig::paper());
        run(&sc, &d.path().join(name))
    };
    let (p1, p2) = (clean(0.001, "paper-1ms"), clean(0.0005, "paper-0.5ms"));
    let fault_free = position_gap(&p1.results_csv, &p2.results_csv);
    assert!(
        faulty <= 1.5 * fault_free,
        "positions move {faulty} m between the steps with the faults, {fault_free} m without"
    );
}

#[test]
fn a_bad_fault_in_a_scenario_is_an_input_error_at_its_line() {
    let text = std::fs::read_to_string(LINK_LOSS).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for (bad, needles) in [
        ("kind = \"los\"", vec!["line", "did you mean kind = \"loss\""]),
        (
            "kind = \"dropout\"\np = 1.5",
            vec!["faults[0]", "p = 1.5", "[0, 1]"],
        ),
        ("kind = \"delay\"", vec!["line", "needs d"]),
    ] {
        let p = dir.path().join("bad.toml");
        std::fs::write(&p, text.replacen("kind = \"loss\"", bad, 1)).unwrap();
        let res = scenario_from_file(&p).and_then(|sc| {
            run_scenario(
                &sc,
                &RunOptions {
                    out_dir: Some(dir.path().join("out")),
                    ..Default::default()
                },
            )
        });
        let err = res
            .err()
            .unwrap_or_else(|| panic!("{bad}: the run should be refused"));
        assert_eq!(cosim::exit_code(&err), 2, "{bad}: input errors exit with 2");
        let msg = format!("{err:#}");
        for n in needles {
            assert!(msg.contains(n), "{bad}: {n:?} missing in {msg}");
        }
    }
}

/// The fault metrics of link-loss.toml (docs/model.md#fault-metrics): the cut-off agents and
/// their durations are what the two losses imply (agents 2, 3 and 8 for the 5 s of the
/// first, agent 5 for the 5 s of the second); the prescribed performance holds through the
/// first window and is lost at its end, when uav2's observer clamps; the formation never
/// comes back below 10 mm, nor below the old threshold, after it (measured: error 187 m at
/// 40 s).
#[test]
fn link_loss_fault_metrics_name_the_cut_off_agents_and_the_lost_recovery() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario_from_file(Path::new(LINK_LOSS)).unwrap();
    let out = run(&sc, dir.path());
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out.metrics_json).unwrap()).unwrap();
    let w = m["fault_metrics"].as_array().expect("fault_metrics is a list");
    assert_eq!(w.len(), 2, "one entry per fault window: {w:?}");
    let cut = |k: usize| -> Vec<(String, Vec<String>, f64)> {
        w[k]["cut_off"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| {
                let dims = c["dims"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|d| d.as_str().unwrap().to_owned())
                    .collect();
                (
                    c["agent"].as_str().unwrap().to_owned(),
                    dims,
                    c["duration_s"].as_f64().unwrap(),
                )
            })
            .collect()
    };
    let xyz = || vec!["x".to_owned(), "y".to_owned(), "z".to_owned()];
    assert_eq!(
        cut(0),
        [
            ("uav2".to_owned(), xyz(), 5.0),
            ("uav3".to_owned(), xyz(), 5.0),
            ("ugv8".to_owned(), vec!["x".to_owned(), "y".to_owned()], 5.0)
        ]
    );
    assert_eq!(cut(1), [("uav5".to_owned(), xyz(), 5.0)]);
    for f in w {
        assert_eq!(f["source"], "network");
        assert_eq!(f["cut_off_worst_case"], false, "a loss cuts for certain");
    }
    assert_eq!(w[0]["start_s"], 10.0);
    assert_eq!(w[0]["end_s"], 15.0);
    assert_eq!(w[0]["faults"][0], "loss on the edge 1 -> 2 (a_21)");

    // Inside [10, 15) the observers keep their prescribed performance; at 15 s it is lost.
    let ratio_in = w[0]["observer_ratio_peak_in"].as_f64().unwrap();
    assert!(ratio_in < 1.0, "ratio inside the first window {ratio_in}");
    assert!(w[0]["observer_ratio_peak_after"].as_f64().unwrap() > 1e8);
    assert_eq!(w[0]["performance_lost"], true);
    let lost_at = w[0]["performance_lost_at_s"].as_f64().unwrap();
    assert!((15.0..15.002).contains(&lost_at), "lost at {lost_at}");
    let by = w[0]["performance_lost_by"].as_str().unwrap();
    assert!(by.starts_with("uav2"), "{by}");
    assert!(w[0]["observer_clamp_points"].as_u64().unwrap() > 1000);

    // Not recovered: a JSON null and a reason a script can read.
    assert_eq!(
        w[0]["recovery_tolerance_m"], 0.01,
        "the default, the paper's 10 mm"
    );
    assert_eq!(w[0]["recovered_within_tolerance"], false);
    assert!(w[0]["recovery_time_to_tolerance_s"].is_null());
    assert!(w[0]["recovered_within_tolerance_at_s"].is_null());
    let why = w[0]["not_recovered_within_tolerance_reason"].as_str().unwrap();
    assert!(why.contains("above 10.000 mm at the end of the run"), "{why}");
    assert_eq!(w[0]["recovered"], false);
    assert!(w[0]["recovery_time_s"].is_null());
    assert!(w[0]["recovered_at_s"].is_null());
    let why = w[0]["not_recovered_reason"].as_str().unwrap();
    assert!(why.contains("at the end of the run"), "{why}");
    // The threshold is twice the RMS of [5, 10) s, the end of the formation's convergence
    // (measured 0.144 m), far below the 16 m of the 5 s after the window.
    let pre = w[0]["pre_window_rms_m"].as_f64().unwrap();
    assert!((0.05..0.5).contains(&pre), "RMS before the first window {pre}");
    assert_eq!(w[0]["recovery_threshold_m"].as_f64().unwrap(), 2.0 * pre);
    assert!(w[0]["formation_peak_after_m"].as_f64().unwrap() > 10.0);
    // The summary printed by `run` has the windows.
    let s = out.summary();
    assert!(
        s.contains("[10, 15) s network") && s.contains("recovery below 10.000 mm: NOT RECOVERED"),
        "{s}"
    );
    assert!(s.contains("cut off from the leader: uav2 (x, y, z) 5 s"), "{s}");

    // The ξ ratio of the first window is vacuous for the cut-off agents (their ξ_p is 0 while
    // the link is gone); the paper's own objective |ζ_p − ζ0|/ρ shows their drift: 0.85 m
    // against ρ∞ = 0.1 m for the three cut off, half that for uav4 and ugv7, which average
    // a drifting neighbour (measured 8.52 and 4.26).
    let per_agent = w[0]["per_agent"].as_array().expect("per_agent is a list");
    let ratios = |name: &str, key: &str| -> f64 {
        let a = per_agent
            .iter()
            .find(|a| a["agent"] == name)
            .unwrap_or_else(|| panic!("{name} in {per_agent:?}"));
        a[key].as_f64().unwrap()
    };
    for name in ["uav2", "uav3", "ugv8"] {
        assert!(ratios(name, "observer_ratio_peak_in") < 0.002, "{name}");
        let obj = ratios(name, "objective_ratio_peak_in");
        assert!((8.0..9.0).contains(&obj), "{name}: objective ratio {obj}");
    }
    for name in ["uav4", "ugv7"] {
        let obj = ratios(name, "objective_ratio_peak_in");
        assert!((4.0..4.5).contains(&obj), "{name}: objective ratio {obj}");
    }
    assert!(
        ratios("uav1", "objective_ratio_peak_in") < 0.01,
        "uav1 keeps its link to the leader"
    );
    let obj_in = w[0]["objective_ratio_peak_in"].as_f64().unwrap();
    assert!(
        obj_in > 8.0 && ratio_in < 0.002,
        "window objective {obj_in}, xi ratio {ratio_in}"
    );
}

/// The paper's own faults (sin_rand on a21 and b5) keep every weight positive: no agent is
/// cut off, the prescribed performance holds in both windows and the formation error is
/// below 10 mm, and below the old threshold, right at the end of each (the old threshold of
/// the first window is loose: the 5 s before 10 s hold the end of the convergence, RMS
/// 0.14 m; the second's is 1 mm).
#[test]
fn the_paper_keeps_its_performance_and_recovers_at_once_from_its_faults() {
    let dir = tempfile::tempdir().unwrap();
    let sc = formation_study::study::paper().unwrap();
    let out = run(&sc, dir.path());
    let r = out.report.as_ref().unwrap();
    assert!(r.claims_pass, "{}", out.summary());
    assert_eq!(r.fault_metrics.len(), 2);
    for (f, (a, b)) in r.fault_metrics.iter().zip([(10.0, 15.0), (20.0, 25.0)]) {
        assert_eq!((f.start_s, f.end_s), (a, b));
        assert!(f.cut_off.is_empty(), "{:?}", f.cut_off);
        assert!(!f.performance_lost, "{f:?}");
        assert_eq!(f.observer_clamp_points, 0);
        assert_eq!(f.vppb_violations, 0);
        assert_eq!(
            f.rho_reinits,
            Some(0),
            "the paper's performance functions never rise"
        );
        assert!(f.observer_ratio_peak_in.unwrap() < 1.0);
        let peak = f.formation_peak_in_m.unwrap();
        assert!(peak < 1e-3, "peak in [{a}, {b}) {peak} m, measured about 0.5 mm");
        let pre = f.pre_window_rms_m.unwrap();
        assert_eq!(f.recovery_threshold_m, (2.0 * pre).max(1e-3));
        let rec = f.recovery_time_s.unwrap();
        assert!(rec < 0.002, "recovery {rec} s after [{a}, {b})");
        assert_eq!(f.recovery_tolerance_m, Some(0.01));
        let rec = f.recovery_time_to_tolerance_s.unwrap();
        assert!(rec < 0.002, "recovery below 10 mm {rec} s after [{a}, {b})");
    }
}

/// The constant-gain baseline on link-loss.toml is back below the paper's 10 mm 3.279 s
/// after a21 returns and 9.346 s after b5 does (measured at the 1 ms communication points;
/// issue 21's 3.3 s and 9.4 s are read off the 10 ms recorded grid, on which the second is
/// 9.351 s), well after the 1.922 s and 5.320 s of the old rule, whose threshold (2 × the
/// RMS of the 5 s before the window) is 303 mm and 1.48 m. A scenario's `[metrics]
/// recovery_tolerance_m` replaces the 10 mm and is written into the effective
/// scenario.toml, which has no `[metrics]` when the scenario sets none.
#[test]
fn the_baselines_recovery_from_link_loss_is_measured_against_10_mm_or_the_scenarios_tolerance() {
    let baseline = |sc: &mut Scenario| {
        for a in [
            "uav1", "uav2", "uav3", "uav4", "uav5", "ugv6", "ugv7", "ugv8", "ugv9",
        ] {
            sc.set_start(&format!("{a}.law"), cosim::StartValue::Int(1))
                .unwrap();
        }
    };
    let dir = tempfile::tempdir().unwrap();
    let mut sc = scenario_from_file(Path::new(LINK_LOSS)).unwrap();
    baseline(&mut sc);
    let out = run(&sc, &dir.path().join("default"));
    let f = &out.report.as_ref().unwrap().fault_metrics;
    for (w, tol, old) in [(&f[0], 3.279, 1.922), (&f[1], 9.346, 5.320)] {
        assert_eq!(w.recovery_tolerance_m, Some(0.01));
        let t = w.recovery_time_to_tolerance_s.unwrap();
        assert!(
            (t - tol).abs() < 5e-4,
            "[{}, {}): {t} s below 10 mm",
            w.start_s,
            w.end_s
        );
        let t = w.recovery_time_s.unwrap();
        assert!(
            (t - old).abs() < 5e-4,
            "[{}, {}): {t} s below the old threshold",
            w.start_s,
            w.end_s
        );
        assert!(w.recovery_threshold_m > 0.3, "{}", w.recovery_threshold_m);
    }
    let effective = std::fs::read_to_string(out.out_dir.join("scenario.toml")).unwrap();
    assert!(!effective.contains("[metrics]"), "{effective}");

    // Half a metre, looser than the old threshold of the first window (303 mm): back below
    // it sooner than below that threshold, but not at once (1.46 m in the 5 s after).
    let file = dir.path().join("tolerance.toml");
    let text = std::fs::read_to_string(LINK_LOSS).unwrap();
    std::fs::write(&file, format!("{text}\n[metrics]\nrecovery_tolerance_m = 0.5\n")).unwrap();
    let mut sc = scenario_from_file(&file).unwrap();
    baseline(&mut sc);
    sc.set_stop(19.0);
    let out = run(&sc, &dir.path().join("loose"));
    let w = &out.report.as_ref().unwrap().fault_metrics[0];
    assert_eq!(w.recovery_tolerance_m, Some(0.5));
    let t = w.recovery_time_to_tolerance_s.unwrap();
    assert!(t > 0.1 && t < w.recovery_time_s.unwrap(), "{t} s below 0.5 m");
    let effective = std::fs::read_to_string(out.out_dir.join("scenario.toml")).unwrap();
    assert!(
        effective.contains("[metrics]\nrecovery_tolerance_m = 0.5"),
        "{effective}"
    );
    assert!(
        out.summary().contains("recovery below 500.000 mm: "),
        "{}",
        out.summary()
    );
}

/// harsh.toml's windows as the metrics find them: its 36 network faults (a delay, noise and
/// a dropout on each of the 12 links) share [10, 30) s; uav3's actuator window comes from its
/// start values; a dropout may cut every link, so every agent is cut off at worst, for the
/// whole of each window. Stopped at 16 s, the run ends inside both windows: "not recovered",
/// with that reason.
#[test]
fn harsh_fault_windows_come_from_the_network_table_and_the_agents_start_values() {
    let dir = tempfile::tempdir().unwrap();
    let mut sc = scenario_from_file(Path::new(HARSH)).unwrap();
    sc.set_stop(16.0);
    let out = run(&sc, dir.path());
    let f = &out.report.as_ref().unwrap().fault_metrics;
    assert_eq!(f.len(), 2, "{f:?}");
    let (net, act) = (&f[0], &f[1]);
    assert_eq!(
        (net.source, net.start_s, net.end_s),
        (FaultSource::Network, 10.0, 30.0)
    );
    assert_eq!(net.faults.len(), 36);
    assert_eq!(net.faults[0], "delay (d 0.05 s) on the edge 1 -> 2 (a_21)");
    assert_eq!(
        net.faults[2],
        "dropout (p 0.3, tau 0.02 s, mode hold) on the edge 1 -> 2 (a_21)"
    );
    assert_eq!(
        (act.source, act.start_s, act.end_s),
        (FaultSource::Actuator, 15.0, 25.0)
    );
    assert_eq!(act.agent.as_deref(), Some("uav3"));
    assert_eq!(act.faults, ["uav3: kappa 0.6"]);
    for (w, span) in [(net, 20.0), (act, 10.0)] {
        assert!(w.cut_off_worst_case);
        let agents: Vec<&str> = w.cut_off.iter().map(|c| c.agent.as_str()).collect();
        assert_eq!(
            agents,
            ["uav1", "uav2", "uav3", "uav4", "uav5", "ugv6", "ugv7", "ugv8", "ugv9"]
        );
        assert!(w.cut_off.iter().all(|c| c.duration_s == span), "{:?}", w.cut_off);
        assert!(!w.recovered && w.recovery_time_s.is_none());
        let why = w.not_recovered_reason.as_deref().unwrap();
        assert!(why.contains("the run ended before the window did"), "{why}");
        assert!(!w.recovered_within_tolerance && w.recovery_time_to_tolerance_s.is_none());
        let why = w.not_recovered_within_tolerance_reason.as_deref().unwrap();
        assert!(why.contains("the run ended before the window did"), "{why}");
        assert!(w.formation_peak_in_m.is_some() && w.formation_peak_after_m.is_none());
    }
    // The figures shade the actuator window too.
    let windows = formation_study::plots::PlotOptions::for_run(&out.out_dir).fault_windows;
    assert_eq!(windows, [(10.0, 30.0), (15.0, 25.0)]);
}

/// harsh-infeasible.toml's actuator fault leaves uav3 no thrust beyond its hover (0.5 ×
/// 29.43 N against the 14.73 N it needs to follow the leader's 0.5 m/s² and its offset's
/// lateral acceleration): the run warns before it starts, naming the agent, the window, both
/// forces and the κ that would do. harsh.toml's κ = 0.6 (17.7 N) gets no such warning.
#[test]
fn an_actuator_fault_below_the_thrust_the_formation_needs_is_warned_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let stderr_of = |file: &str, out: &str| {
        let out = dir.path().join(out);
        let (code, _, stderr) = common::run_cli(
            &[
                "run",
                file,
                "--stop",
                "10.1",
                "--no-plots",
                "--out",
                out.to_str().unwrap(),
            ],
            Path::new("."),
        );
        assert!(code == 0 || code == 3, "{stderr}");
        stderr
    };
    let infeasible = stderr_of(HARSH_INFEASIBLE, "infeasible");
    let warning = infeasible
        .lines()
        .find(|l| l.contains("actuator fault on [15, 25) s leaves"))
        .unwrap_or_else(|| panic!("no thrust warning in:\n{infeasible}"));
    assert!(
        warning.starts_with("warn") && warning.contains("uav3's"),
        "{warning}"
    );
    assert!(
        warning.contains("0.5 x 29.43 + 0 = 14.715 N of thrust"),
        "{warning}"
    );
    assert!(warning.contains("hover alone takes m g = 14.715 N"), "{warning}");
    assert!(warning.contains("give act_kappa above 0.50"), "{warning}");
    let feasible = stderr_of(HARSH, "feasible");
    assert!(!feasible.contains("actuator fault on"), "{feasible}");
}
