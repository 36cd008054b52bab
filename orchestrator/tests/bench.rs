//! `orchestrator bench --json` runs end to end and reports the keys docs/model.md#bench-json names, the ratios'
//! intervals and the CPU steal: a smoke test with tiny swarms (the figures themselves are
//! for BENCHMARKS.md, not for assertions; their statistics are unit-tested in
//! formation-study's bench::stats).

use std::process::Command;

#[test]
fn bench_json_reports_the_paper_ratios_and_one_and_two_threads_for_the_largest_swarm() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_orchestrator"))
        .args(["bench", "--json", "--no-fmpy", "--reps", "1", "--swarms", "9,40"])
        .args(["--swarm-stop", "0.05", "--threads", "2", "--work-dir"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "paper_fmu_s",
        "paper_inprocess_s",
        "ratio_fmu_over_inprocess",
        "paper_run_s",
        "container_load_s",
        "container_s",
        "container_fmu_bytes",
    ] {
        let x = j[key].as_f64().unwrap_or_else(|| panic!("{key} in {j}"));
        assert!(x > 0.0 && x.is_finite(), "{key} = {x}");
    }
    assert!(j["paper_fmpy_s"].is_null(), "--no-fmpy: {}", j["paper_fmpy_s"]);
    let swarm = j["swarm"].as_array().unwrap();
    let rows: Vec<(u64, u64)> = swarm
        .iter()
        .map(|s| (s["agents"].as_u64().unwrap(), s["threads"].as_u64().unwrap()))
        .collect();
    // The smallest swarm on one thread, like the largest it is compared with.
    assert_eq!(rows, vec![(9, 1), (40, 1), (40, 2)]);
    // Every ratio carries its interval, pairs and verdict; one pair is no 95 % interval, so
    // no verdict can be given.
    let figures = j["figures"].as_array().unwrap();
    let names: Vec<&str> = figures.iter().map(|f| f["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "fmu_over_inprocess",
            "container_over_run",
            "one_over_two_threads",
            "scale_largest_over_smallest"
        ]
    );
    for f in figures {
        let (m, lo, hi) = (
            f["median"].as_f64().unwrap(),
            f["ci"]["lo"].as_f64().unwrap(),
            f["ci"]["hi"].as_f64().unwrap(),
        );
        assert!(lo <= m && m <= hi && m > 0.0, "{f}");
        assert_eq!(f["pairs"], 1, "{f}");
        assert_eq!(f["verdict"], "inconclusive", "{f}");
    }
    assert!(
        j["steal"].as_f64().is_some_and(|s| (0.0..=1.0).contains(&s)),
        "{}",
        j["steal"]
    );
    for s in swarm {
        assert!(s["startup_s"].as_f64().unwrap() > 0.0, "{s}");
    }
    for s in swarm {
        for key in ["wall_s", "ns_per_agent_step", "peak_rss_mb"] {
            assert!(s[key].as_f64().unwrap() > 0.0, "{key} in {s}");
        }
        assert!(s["observer_max_ratio"].as_f64().unwrap() < 1.0);
        // The stages' wall time is part of the stepping's.
        let (serial, parallel, wall) = (
            s["serial_s"].as_f64().unwrap(),
            s["parallel_s"].as_f64().unwrap(),
            s["wall_s"].as_f64().unwrap(),
        );
        assert!(serial > 0.0 && parallel > 0.0 && serial + parallel <= wall, "{s}");
    }
}
