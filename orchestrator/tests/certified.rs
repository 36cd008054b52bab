//! The certified law (`law = 2`, docs/model.md#certified-bound) on the stress scenarios:
//! scenarios/link-loss-law2.toml and scenarios/harsh-law2.toml, what it promises there and
//! what it refuses before a run. The figures pinned here are docs/faults.md#certified-law's.
//!
//! These tests run the real FMUs: `cargo build --workspace` (same profile) first.

mod common;

use std::path::Path;

use cosim::StartValue;
use formation_study::study::scenario_from_file;

use common::run_complete as run;

const LINK_LOSS_LAW2: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/link-loss-law2.toml");
const HARSH_LAW2: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/harsh-law2.toml");
const LINK_LOSS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/link-loss.toml");
const PAPER_CERTIFIED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/paper-certified.toml");

#[test]
fn through_link_loss_the_certified_law_keeps_its_funnel_and_its_bound() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(
        &scenario_from_file(Path::new(LINK_LOSS_LAW2)).unwrap(),
        dir.path(),
    );
    let m = out.report.as_ref().unwrap();
    // |ξ_p/ρ| stays below 1/(1 + m) at every step: the floor holds it there.
    let ratio = m.observer_max_ratio.unwrap();
    assert!(ratio < 1.0 / 1.5 + 0.01, "max |xi_p/rho| = {ratio}");
    assert_eq!(m.certified_bound_violations, Some(0));
    let margin = m.certified_bound_min_margin_m.unwrap();
    assert!(margin > 0.0, "smallest margin {margin}");
    // The bound is not vacuous: somewhere it is as tight as the rounding slack.
    assert!(m.certified_bound_max_tightness.unwrap() > 0.99);
    // Back below 10 mm 2.27 s after a21 returns (the baseline: 3.28 s) and 3.41 s after b5
    // returns (the baseline: 9.35 s), within the claim's 6 s: the auxiliary system releases
    // the 4.7 m (uav5) and 3.6 m (ugv9) that the 5 s without the leader left along the
    // braking curve of cert_release_accel, without the paper's overshoot
    // (docs/faults.md#certified-law).
    let f = &m.fault_metrics;
    let (first, second) = (
        f[0].recovery_time_to_tolerance_s.unwrap(),
        f[1].recovery_time_to_tolerance_s.unwrap(),
    );
    assert!((first - 2.274).abs() < 5e-3, "{first}");
    assert!((second - 3.406).abs() < 5e-3, "{second}");
    assert_eq!(m.fault_windows_not_recovered, Some(0));
    // No reactive restart (the remedy of law 0 is off), and every claim holds.
    assert_eq!(m.checks_pass, Some(true), "{:?}", m.checks);
}

#[test]
fn without_the_release_the_certified_law_overshoots_and_misses_the_6_s_after_b5() {
    // cert_release_accel = 0: the paper's auxiliary system (omega_a = 8 throughout). The
    // estimates are the same; the vehicles overshoot the 4.7 m and 3.6 m gaps and swing
    // about the formation for 8.7 s (docs/decisions.md#certified-law-where-the-bound-lives-and-what-it-shares).
    let dir = tempfile::tempdir().unwrap();
    let mut sc = scenario_from_file(Path::new(LINK_LOSS_LAW2)).unwrap();
    for name in [
        "uav1", "uav2", "uav3", "uav4", "uav5", "ugv6", "ugv7", "ugv8", "ugv9",
    ] {
        sc.set_start(&format!("{name}.cert_release_accel"), StartValue::Float(0.0))
            .unwrap();
    }
    let out = run(&sc, dir.path());
    let m = out.report.as_ref().unwrap();
    assert_eq!(m.certified_bound_violations, Some(0));
    let f = &m.fault_metrics;
    let (first, second) = (
        f[0].recovery_time_to_tolerance_s.unwrap(),
        f[1].recovery_time_to_tolerance_s.unwrap(),
    );
    assert!((first - 2.554).abs() < 5e-3, "{first}");
    assert!((second - 8.733).abs() < 5e-3, "{second}");
}

#[test]
fn raised_to_the_declared_errors_a_law_2_agent_runs_where_the_papers_rho_inf_is_refused() {
    // The fault envelope's noise cell at sigma = 0.3 m: uav2 (a21) and uav5 (b5) need
    // (1 + 0.5) x 6 x 0.3 = 2.7 m; the others hear no faulty link and keep the paper's 0.1 m.
    let mut sc = scenario_from_file(Path::new(PAPER_CERTIFIED)).unwrap();
    let cfg = formation_study::study::network_config(&sc);
    let mut t = toml::Value::try_from(&cfg).unwrap();
    for f in t["faults"].as_array_mut().unwrap() {
        let f = f.as_table_mut().unwrap();
        f.retain(|k, _| matches!(k, "link" | "start" | "end"));
        f.insert("kind".into(), "noise".into());
        f.insert("sigma".into(), 0.3.into());
    }
    formation_study::study::set_network(&mut sc, &t.try_into().unwrap());
    sc.set_start("ugv9.law", StartValue::Int(0)).unwrap();
    sc.set_stop(0.05);
    let run_short = |sc: &cosim::Scenario| {
        let dir = tempfile::tempdir().unwrap();
        formation_study::run_scenario(
            sc,
            &cosim::RunOptions {
                out_dir: Some(dir.path().to_path_buf()),
                ..Default::default()
            },
        )
        .map(|_| ())
    };
    let err = format!("{:#}", run_short(&sc).unwrap_err());
    assert!(
        err.contains("uav2's rho_inf = 0.1 m") && err.contains("uav5's rho_inf = 0.1 m"),
        "{err}"
    );
    let raised = formation_study::study::raise_certified_rho_inf(&mut sc);
    assert_eq!(
        raised,
        vec![("uav2".to_string(), 0.1, 2.7), ("uav5".to_string(), 0.1, 2.7)]
    );
    run_short(&sc).unwrap();
    // A law-0 agent is left alone, and a second pass changes nothing.
    let ugv9 = sc.instances.iter().find(|i| i.name == "ugv9").unwrap();
    assert!(!ugv9.start.contains_key("rho_inf"));
    assert!(formation_study::study::raise_certified_rho_inf(&mut sc).is_empty());
}

#[test]
fn under_the_harsh_network_the_certified_law_passes_every_check() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(&scenario_from_file(Path::new(HARSH_LAW2)).unwrap(), dir.path());
    let m = out.report.as_ref().unwrap();
    assert_eq!(m.checks_pass, Some(true), "{:?}", m.checks);
    assert_eq!(m.certified_bound_violations, Some(0));
    let (header, rows) = common::read_csv(&out.out_dir.join("results.csv"));
    let k = common::col(&header, "network.cert_declaration_violations");
    assert_eq!(rows.last().unwrap()[k], 0.0, "the declared link errors held");
}

#[test]
fn law_2_without_the_networks_certified_bound_is_refused_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let mut sc = scenario_from_file(Path::new(LINK_LOSS)).unwrap();
    sc.set_start("uav2.law", StartValue::Int(2)).unwrap();
    let result = formation_study::run_scenario(
        &sc,
        &cosim::RunOptions {
            out_dir: Some(dir.path().to_path_buf()),
            ..Default::default()
        },
    );
    let Err(err) = result else {
        panic!("a law-2 agent without [network.certified] ran");
    };
    let msg = format!("{err:#}");
    assert!(
        msg.contains("uav2 runs law = 2") && msg.contains("[network.certified]"),
        "{msg}"
    );
}

#[test]
fn a_rho_inf_below_the_declared_link_errors_is_refused_with_the_number_and_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, stderr) = common::run_cli(
        &[
            "run",
            HARSH_LAW2,
            "--set",
            "uav4.rho_inf=0.5",
            "--no-plots",
            "--out",
            dir.path().to_str().unwrap(),
        ],
        Path::new("."),
    );
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("uav4's rho_inf = 0.5 m is below (1 + margin) E = (1 + 0.5) x 0.7200 = 1.0800 m")
            && stderr.contains("set uav4.rho_inf >= 1.08"),
        "{stderr}"
    );
    assert!(
        !dir.path().join("results.csv").exists(),
        "refused before the first step"
    );
}

#[test]
fn law_2_with_its_inputs_unconnected_names_the_connections_missing() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(LINK_LOSS_LAW2).unwrap();
    let cut: String = text
        .lines()
        .filter(|l| !(l.contains("_in_degree_") || l.contains("_rho_floor_") || l.contains("_reconnects_")))
        .map(|l| format!("{l}\n"))
        .collect();
    let file = dir.path().join("unconnected.toml");
    std::fs::write(&file, cut).unwrap();
    let (code, _, stderr) = common::run_cli(
        &[
            "run",
            file.to_str().unwrap(),
            "--stop",
            "0.1",
            "--no-plots",
            "--out",
            dir.path().join("out").to_str().unwrap(),
        ],
        Path::new("."),
    );
    assert_ne!(code, 0, "{stderr}");
    assert!(
        stderr.contains("in_degree_x still has its start value -1") && stderr.contains("a<i>_rho_floor_x"),
        "{stderr}"
    );
}

#[test]
fn a_campaigns_certified_rho_inf_is_declared_or_own() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("c.toml");
    std::fs::write(
        &file,
        format!(
            "base = {PAPER_CERTIFIED:?}\n\n[certified]\nrho_inf = \"wide\"\n\n[[factor]]\nname = \"kind\"\nnetwork = \"faults[*]\"\nlevels = [{{ kind = \"noise\", sigma = 0.1 }}]\nlabels = [\"noise\"]\n\n[[factor]]\nname = \"law\"\nstart = \"u*.law\"\nlevels = [0, 2]\n"
        ),
    )
    .unwrap();
    let (code, _, stderr) = common::run_cli(&["campaign", file.to_str().unwrap(), "--list"], Path::new("."));
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("line 4, field `certified.rho_inf`") && stderr.contains("use \"declared\""),
        "{stderr}"
    );
    // The raised rho_inf is part of the law-2 case's effective scenario (so of its id); the
    // law-0 case is the same either way.
    let mut ids = Vec::new();
    for ok in ["declared", "own"] {
        let text = std::fs::read_to_string(&file).unwrap();
        let text = text
            .replace("\"wide\"", &format!("{ok:?}"))
            .replace("\"declared\"", &format!("{ok:?}"));
        std::fs::write(&file, text).unwrap();
        let (code, stdout, stderr) =
            common::run_cli(&["campaign", file.to_str().unwrap(), "--list"], Path::new("."));
        assert_eq!(code, 0, "{stderr}");
        let rows: Vec<Vec<String>> = stdout
            .lines()
            .filter_map(|l| {
                let w: Vec<String> = l.split_whitespace().map(str::to_owned).collect();
                (w.len() == 4 && w[0].parse::<usize>().is_ok()).then_some(w)
            })
            .collect();
        assert_eq!(rows.len(), 2, "{stdout}");
        ids.push((rows[0][1].clone(), rows[1][1].clone()));
    }
    assert_eq!(ids[0].0, ids[1].0, "law 0: {ids:?}");
    assert_ne!(ids[0].1, ids[1].1, "law 2: {ids:?}");
}
