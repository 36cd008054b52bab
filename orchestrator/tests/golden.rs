//! Results that must not change by a bit: the paper run, scenarios/second.toml, a 90-agent
//! swarm and an SSP round trip of the paper scenario, against fixtures produced by commit
//! 0f0f5ea (before the split into cosim / formation-study); `scripts/golden-runs.sh`
//! writes them anew.
//!
//! The fixtures are the SHA-256 of each results.csv (33 MB for the paper run: too big to
//! commit) and each metrics.json without its wall-time fields (every key of it must keep its
//! value; keys added since may be there too). A change of the numerics, of
//! the master's order of calls or of the CSV formatting shows here. When a change of
//! results is intended, regenerate them with that script (it writes into
//! tests/fixtures/golden) and say why in the commit.
//!
//! These tests run the real FMUs: `cargo build --workspace` (same profile) first.

mod common;

use std::path::{Path, PathBuf};

use formation_study::generate::{swarm, SwarmSpec};
use formation_study::study;
use sha2::{Digest, Sha256};

const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/golden");

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn assert_golden(name: &str, run_dir: &Path) {
    let csv = std::fs::read(run_dir.join("results.csv")).unwrap();
    let digest: String = Sha256::digest(&csv).iter().map(|b| format!("{b:02x}")).collect();
    let want = std::fs::read_to_string(Path::new(GOLDEN).join(format!("{name}.results.sha256"))).unwrap();
    assert_eq!(
        digest,
        want.trim(),
        "{name}: results.csv differs from the golden run"
    );
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run_dir.join("metrics.json")).unwrap()).unwrap();
    let want: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(Path::new(GOLDEN).join(format!("{name}.metrics.json"))).unwrap(),
    )
    .unwrap();
    // Every key of the golden run keeps its value; keys added since (e.g. the checks) may
    // be there too.
    let metrics = common::without_wall_time(metrics);
    let (got, want) = (metrics.as_object().unwrap(), want.as_object().unwrap());
    for (k, v) in want {
        assert_eq!(
            got.get(k),
            Some(v),
            "{name}: metrics.json key {k:?} differs from the golden run"
        );
    }
}

use common::run_complete as run;

#[test]
fn the_paper_run_is_bit_identical_to_the_golden_run() {
    let dir = tempfile::tempdir().unwrap();
    run(&study::paper().unwrap(), dir.path());
    assert_golden("paper", dir.path());
}

#[test]
fn the_second_scenario_is_bit_identical_to_the_golden_run() {
    let dir = tempfile::tempdir().unwrap();
    let sc = study::scenario_from_file(&repo().join("scenarios/second.toml")).unwrap();
    run(&sc, dir.path());
    assert_golden("second", dir.path());
}

#[test]
fn a_ninety_agent_swarm_is_bit_identical_to_the_golden_run() {
    let dir = tempfile::tempdir().unwrap();
    let mut sc = swarm(&SwarmSpec {
        uavs: 50,
        ugvs: 40,
        degree: 2.0,
        stop: 16.0,
        ..Default::default()
    })
    .unwrap();
    // as `scenario swarm --out FILE` writes it and `run FILE` reads it back
    let file = dir.path().join("swarm90.toml");
    std::fs::write(&file, sc.to_toml_string().unwrap()).unwrap();
    sc = study::scenario_from_file(&file).unwrap();
    run(&sc, &dir.path().join("run"));
    assert_golden("swarm90", &dir.path().join("run"));
}

#[test]
fn an_ssp_round_trip_of_the_paper_is_bit_identical_to_the_golden_run() {
    let dir = tempfile::tempdir().unwrap();
    let ssp = dir.path().join("paper.ssp");
    cosim::ssp::export_ssp(&study::paper().unwrap(), &ssp).unwrap();
    let out = dir.path().join("ssp");
    let sc = cosim::ssp::import_for_run(&ssp, Some(&out), None, None, study::resolver()).unwrap();
    run(&sc, &out);
    assert_golden("ssp", &out);
}

/// The master in a child process (`--isolation always`), the observers in the parent:
/// the rows and the metrics travel through the shared ring bit for bit.
#[test]
fn the_paper_run_in_a_child_process_is_bit_identical_to_the_golden_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = formation_study::run_scenario(
        &study::paper().unwrap(),
        &cosim::RunOptions {
            out_dir: Some(dir.path().to_path_buf()),
            isolation: cosim::Isolation::Always,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(out.complete, "{:?}", out.reason);
    assert_golden("paper", dir.path());
}
