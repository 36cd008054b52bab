//! `orchestrator plot RUN_A RUN_B`: two runs side by side (formation-study's
//! report::render_compare), on link-loss.toml under the paper's law and under the
//! constant-gain baseline, shortened to 20 s (its first window, [10, 15) s, and the 5 s
//! after it).
//!
//! These tests run the real FMUs: `cargo build --workspace` (same profile) first.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use formation_study::study::scenario_from_file;

const LINK_LOSS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/link-loss.toml");
const AGENTS: [&str; 9] = [
    "uav1", "uav2", "uav3", "uav4", "uav5", "ugv6", "ugv7", "ugv8", "ugv9",
];
/// The compare figure's colours of run A and run B (plots/compare.rs).
const COLOR_A: &str = "stroke=\"#1F77B4\"";
const COLOR_B: &str = "stroke=\"#E66E00\"";

/// link-loss.toml to 20 s, with `law` on every agent.
fn run_link_loss(dir: &Path, law: i64) -> PathBuf {
    let mut sc = scenario_from_file(Path::new(LINK_LOSS)).unwrap();
    sc.set_stop(20.0);
    for a in AGENTS {
        sc.set_start(&format!("{a}.law"), cosim::StartValue::Int(law))
            .unwrap();
    }
    common::run_complete(&sc, dir).out_dir.clone()
}

fn metrics(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap()
}

/// The SVG's `<polyline>` elements drawn in `stroke`, after checking that the file is
/// well-formed XML with an `<svg>` root.
fn polylines_in(svg: &str, stroke: &str) -> usize {
    let mut reader = quick_xml::Reader::from_str(svg);
    let mut root = None;
    let mut n = 0;
    loop {
        match reader.read_event().expect("the compare SVG is well-formed XML") {
            quick_xml::events::Event::Eof => break,
            quick_xml::events::Event::Start(e) | quick_xml::events::Event::Empty(e) => {
                let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                root.get_or_insert(name.clone());
                let text = String::from_utf8_lossy(&e).into_owned();
                if name == "polyline" && text.contains(stroke) {
                    n += 1;
                }
            }
            _ => {}
        }
    }
    assert_eq!(root.as_deref(), Some("svg"));
    n
}

#[test]
fn plot_of_two_runs_overlays_both_series_and_tabulates_both_runs_fault_metrics() {
    let tmp = tempfile::tempdir().unwrap();
    let a = run_link_loss(&tmp.path().join("paper-law"), 0);
    let b = run_link_loss(&tmp.path().join("baseline"), 1);
    let out = tmp.path().join("cmp");
    let st = Command::new(env!("CARGO_BIN_EXE_orchestrator"))
        .args(["-q", "plot"])
        .arg(&a)
        .arg(&b)
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success(), "plot RUN_A RUN_B failed: {st}");

    // The figure: a valid SVG with both runs' series in both panels, and a PNG.
    let svg = std::fs::read_to_string(out.join("figures/compare_errors.svg")).unwrap();
    assert!(polylines_in(&svg, COLOR_A) >= 2, "run A's series in both panels");
    assert!(polylines_in(&svg, COLOR_B) >= 2, "run B's series in both panels");
    assert!(svg.contains("paper-law (paper&apos;s law)") || svg.contains("paper-law (paper's law)"));
    assert!(svg.contains("baseline (constant-gain baseline)"));
    let png = std::fs::read(out.join("figures/compare_errors.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let width = u32::from_be_bytes(png[16..20].try_into().unwrap());
    assert_eq!(width, 1400);

    // The table: both runs' fault metrics, exactly as their metrics.json have them.
    let cmp: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("compare.json")).unwrap()).unwrap();
    let (ma, mb) = (metrics(&a), metrics(&b));
    assert_eq!(cmp["runs"][0]["fault_metrics"], ma["fault_metrics"]);
    assert_eq!(cmp["runs"][1]["fault_metrics"], mb["fault_metrics"]);
    assert_eq!(cmp["runs"][0]["claims"], ma["claims"]);
    assert_eq!(cmp["runs"][1]["claims"], mb["claims"]);
    // The two laws differ after the recovery at 15 s (paper: diverges, baseline: recovers).
    let after = |m: &serde_json::Value| m["fault_metrics"][0]["formation_peak_after_m"].as_f64().unwrap();
    assert_ne!(after(&ma), after(&mb));
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap();
    assert!(md.contains("### [10, 15) s network"), "{md}");
    let mm = |v: f64| format!("{:.3} mm", v * 1e3);
    let row = md
        .lines()
        .find(|l| l.starts_with("| formation peak in the 5 s after |"))
        .unwrap_or_else(|| panic!("no peak row in {md}"));
    assert!(
        row.contains(&mm(after(&ma))) && row.contains(&mm(after(&mb))),
        "both runs' peaks in {row}"
    );
    let html = std::fs::read_to_string(out.join("compare.html")).unwrap();
    assert!(html.contains("<svg") && html.contains(&mm(after(&mb))));
}

#[test]
fn plot_out_with_a_single_run_is_a_usage_error() {
    let tmp = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_orchestrator"))
        .args(["plot"])
        .arg(tmp.path())
        .arg("--out")
        .arg(tmp.path().join("x"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("plot RUN_A RUN_B --out DIR"), "{err}");
}
