//! The run report: `RUN_DIR/report.md` (figures linked as `figures/*.png`) and a
//! self-contained `RUN_DIR/report.html` (the SVG figures inline), from `metrics.json`,
//! `scenario.toml` (when present) and the figures of [`crate::plots::render`]. The report
//! is built on the figures, not the other way round: [`render_run`] draws them and then
//! writes the report.
//!
//! Both files have the same content: the verdict on the paper's claims, the scenario
//! (instances, time grid, master algorithm), the claims table with PASS / FAIL /
//! NOT EVALUATED per claim exactly as `metrics.json` says, the other metrics of
//! docs/model.md#claims (errors in mm), per-agent and saturation tables, run time and
//! real-time factor, and the figures. `metrics.json` is read as a
//! [`crate::metrics::MetricsReport`], whose fields beyond the run's outcome and the claims
//! have defaults, so a file with fewer keys (an older run) still gives a report, with `n/a`
//! where a value is missing; the scenario is read as a [`cosim::Scenario`] and its
//! `[network]` as a [`fmu_network::topology::NetworkConfig`]. A plain co-simulation's
//! `metrics.json` (no formation agents) gives an error, not a report.
//!
//! In `report.md` every claim is one table line starting with `` | `name` `` and ending in its
//! verdict cell, so scripts (and the tests) can read them back.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use anyhow::{bail, Context, Result};
use cosim::table::{Cell, Table};
use cosim::Scenario;
use fmi2_model::escape;
use fmu_network::topology::{FaultKind, LinkRef, NetworkConfig};

use crate::metrics::{FaultMetrics, FaultSource, MetricsFile, MetricsReport};
use crate::plots::{Figure, PlotOptions};

/// What the report needs to know about the run besides its files.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportRunInfo {
    /// Scenario name (file stem or `paper`).
    pub scenario_name: String,
    /// Wall-clock time of the run, s; `None` takes `metrics.json`'s `wall_time_s`.
    pub wall_time_s: Option<f64>,
    /// Time spent drawing the figures, s.
    pub plot_time_s: f64,
}

/// The document, built once and written twice.
enum Block {
    Heading(u8, String),
    Para(String),
    Table(Table),
    Figure(Figure),
}

// ---------------------------------------------------------------------------------------
// Number formatting

fn num(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => {
            let a = x.abs();
            if a == 0.0 {
                "0".into()
            } else if !(1e-4..1e6).contains(&a) {
                format!("{x:.3e}")
            } else if a >= 100.0 {
                format!("{x:.1}")
            } else if x.fract() == 0.0 {
                format!("{x:.0}")
            } else {
                // four significant digits, without trailing zeros
                let digits = (3 - a.log10().floor() as i32).clamp(0, 8) as usize;
                let s = format!("{x:.digits$}");
                s.trim_end_matches('0').trim_end_matches('.').to_string()
            }
        }
        Some(x) => format!("{x}"),
        None => "n/a".into(),
    }
}

fn mm(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{:.3} mm", x * 1e3),
        Some(x) => format!("{x}"),
        None => "n/a".into(),
    }
}

fn pct(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{:.1} %", x * 100.0),
        _ => "n/a".into(),
    }
}

fn secs(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.3} s"),
        _ => "n/a".into(),
    }
}

// ---------------------------------------------------------------------------------------
// Sections

/// Short meaning of a claim, by name.
fn claim_meaning(name: &str) -> String {
    match name {
        "observer_max_ratio" => {
            "observer keeps its prescribed performance: max |ξp/ρ| over t, agents, dims".into()
        }
        "vppb_violations" => {
            "formation error inside its variable boundary (−δ1ρε + q1, δ2ρε + q1): points outside".into()
        }
        "formation_peak_after_10s_m" => "formation tracking error |pos − h − ζ0| after 10 s, peak [m]".into(),
        n if n.starts_with("hull_inside_") => {
            let t = n
                .trim_start_matches("hull_inside_")
                .trim_end_matches("s_all_ugvs");
            format!("UGVs inside the UAVs' convex hull at t = {t} s (count)")
        }
        _ => String::new(),
    }
}

fn verdict_cell(c: &crate::metrics::Claim) -> Cell {
    let (text, class) = if !c.evaluated {
        ("NOT EVALUATED", "na")
    } else if c.pass {
        ("PASS", "pass")
    } else {
        ("FAIL", "fail")
    };
    Cell {
        text: text.into(),
        code: false,
        class: Some(class),
    }
}

fn claims_section(m: &MetricsReport, doc: &mut Vec<Block>) {
    doc.push(Block::Heading(2, "The paper's claims".into()));
    if m.claims.is_empty() {
        doc.push(Block::Para("metrics.json lists no claims.".into()));
        return;
    }
    let mut t = Table::new(&["Claim", "Meaning", "Value", "Requirement", "Verdict"]);
    for c in &m.claims {
        let value_s = if c.name.ends_with("_m") {
            format!("{} ({})", num(c.value), mm(c.value))
        } else {
            num(c.value)
        };
        t.row(vec![
            Cell::code(&c.name),
            claim_meaning(&c.name).into(),
            value_s.into(),
            format!("{} {}", c.op, num(Some(c.threshold))).into(),
            verdict_cell(c),
        ]);
    }
    doc.push(Block::Table(t));
}

fn verdict_line(m: Option<&MetricsReport>) -> String {
    let Some(m) = m else {
        return "No metrics.json in the run folder: the claims were not checked.".into();
    };
    let n = m.claims.len();
    let pass = m.claims.iter().filter(|c| c.pass).count();
    let not_eval = m.claims.iter().filter(|c| !c.evaluated).count();
    let mut s = format!(
        "Paper's claims: **{}** — {pass} of {n} hold",
        if m.claims_pass { "PASS" } else { "FAIL" }
    );
    if not_eval > 0 {
        let _ = write!(s, ", {not_eval} not evaluated");
    }
    s.push('.');
    if m.complete {
        let _ = write!(
            s,
            " The run reached its stop time ({}).",
            secs(Some(m.t_end_reached))
        );
    } else {
        let _ = write!(
            s,
            " **The run is INCOMPLETE** at t = {}: {}.",
            secs(Some(m.t_end_reached)),
            m.reason.as_deref().unwrap_or("no reason given")
        );
    }
    s
}

fn scenario_section(run_dir: &Path, m: Option<&MetricsReport>, doc: &mut Vec<Block>) {
    doc.push(Block::Heading(2, "Scenario".into()));
    let mut t = Table::new(&["Item", "Value"]);
    match crate::plots::run_scenario_file(run_dir) {
        None => doc.push(Block::Para(
            "No (readable) scenario.toml in the run folder; the figures and metrics come from results.csv and metrics.json alone.".into(),
        )),
        Some(sc) => scenario_rows(&sc, &mut t),
    }
    if let Some(m) = m {
        let ws: Vec<String> = m
            .fault_windows
            .iter()
            .map(|&(a, b)| format!("[{}, {}) s", num(Some(a)), num(Some(b))))
            .collect();
        t.pair(
            "fault windows",
            if ws.is_empty() {
                "none".to_string()
            } else {
                ws.join(", ")
            },
        );
    }
    if !t.is_empty() {
        doc.push(Block::Table(t));
    }
}

/// The time grid, the master, the instances by FMU, the connections and the network.
fn scenario_rows(sc: &Scenario, t: &mut Table) {
    let ex = &sc.experiment;
    t.pair("start", secs(Some(ex.start)));
    t.pair("stop", secs(Some(ex.stop)));
    t.pair("communication step", secs(Some(ex.step)));
    t.pair("master algorithm", ex.algorithm.to_string());
    if let Some(order) = &ex.order {
        t.pair("Gauss–Seidel order", order.join(", "));
    }
    t.pair(
        "record interval",
        sc.record
            .interval
            .map_or("every step".to_string(), |r| secs(Some(r))),
    );
    let mut by_fmu: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for inst in &sc.instances {
        by_fmu.entry(&inst.fmu).or_default().push(&inst.name);
    }
    for (fmu, names) in &by_fmu {
        let src = sc.fmus.get(*fmu).map_or("?", String::as_str);
        t.pair(
            &format!("instances of {fmu} ({src})"),
            format!("{}: {}", names.len(), names.join(", ")),
        );
    }
    t.pair("instances", sc.instances.len().to_string());
    t.pair("connections", sc.connections.len().to_string());
    match crate::study::network_table(sc) {
        Some(net) => network_rows(&net, t),
        None => t.pair("network", "paper default (docs/model.md#scenario)".into()),
    }
}

/// The `[network]` section: graph, pins, faults, seed.
fn network_rows(net: &NetworkConfig, t: &mut Table) {
    let or_none = |v: Vec<String>, sep: &str| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(sep)
        }
    };
    let edges: Vec<String> = net.edges.iter().map(|e| format!("{}→{}", e.from, e.to)).collect();
    t.pair(
        "communication graph",
        format!(
            "{} agents; {} edges j→i: {}",
            net.agents.len(),
            edges.len(),
            edges.join(", ")
        ),
    );
    let pins: Vec<String> = net.pins.iter().map(|p| format!("leader→{}", p.agent)).collect();
    t.pair("leader pins", or_none(pins, ", "));
    let faults: Vec<String> = net
        .faults
        .iter()
        .map(|f| {
            let what = match f.link {
                LinkRef::Pin { agent } => format!("b{agent} (leader→{agent})"),
                LinkRef::Edge { from, to } => format!("a{to}{from} ({from}→{to})"),
            };
            let kind = if f.kind == FaultKind::SinRand {
                format!("sin_rand amplitude {}", num(Some(f.amplitude)))
            } else {
                // Other kinds have parameters of their own, which their debug form names.
                format!("{:?}", f.kind)
            };
            format!(
                "{what} on [{}, {}) s, {kind}",
                num(Some(f.start)),
                num(Some(f.end))
            )
        })
        .collect();
    t.pair("link faults", or_none(faults, "; "));
    t.pair("fault seed", net.seed.to_string());
}

fn metrics_section(m: &MetricsReport, doc: &mut Vec<Block>) {
    doc.push(Block::Heading(2, "Metrics (docs/model.md#claims)".into()));
    let mut t = Table::new(&["Metric", "Value"]);
    observer_and_formation_rows(m, &mut t);
    hull_rows(m, &mut t);
    actuator_rows(m, &mut t);
    diagnostic_rows(m, &mut t);
    doc.push(Block::Table(t));
    if let Some(t) = per_agent_table(m) {
        doc.push(Block::Heading(3, "Per agent".into()));
        doc.push(Block::Table(t));
    }
}

fn observer_and_formation_rows(m: &MetricsReport, t: &mut Table) {
    t.pair(
        "observer max |ξp/ρ| (observer_max_ratio)",
        num(m.observer_max_ratio),
    );
    t.pair(
        "observer max |ζp − ζ0|/ρ (observer_max_estimate_ratio)",
        num(m.observer_max_estimate_ratio),
    );
    t.pair(
        "points outside the variable boundary (vppb_violations)",
        m.vppb_violations.map_or("n/a".into(), |v| v.to_string()),
    );
    t.pair(
        "formation peak error after 10 s",
        mm(m.formation_peak_after_10s_m),
    );
    t.pair("formation RMS error after 10 s", mm(m.formation_rms_after_10s_m));
    let rms_w = m.formation_rms_fault_windows_m.as_deref().unwrap_or_default();
    for (k, &(a, b)) in m.fault_windows.iter().enumerate() {
        t.pair(
            &format!(
                "formation RMS error in fault window [{}, {}) s",
                num(Some(a)),
                num(Some(b))
            ),
            mm(rms_w.get(k).copied().flatten()),
        );
    }
    t.pair(
        "formation RMS error outside the fault windows (t ≥ 10 s)",
        mm(m.formation_rms_outside_faults_m),
    );
}

fn hull_rows(m: &MetricsReport, t: &mut Table) {
    let ugv = |k: usize| {
        m.hull_ugvs
            .get(k)
            .cloned()
            .unwrap_or_else(|| format!("UGV {}", k + 1))
    };
    if let Some(h) = &m.hull_inside {
        let mut keys: Vec<&String> = h.keys().collect();
        keys.sort_by(|a, b| {
            a.parse::<f64>()
                .unwrap_or(0.0)
                .total_cmp(&b.parse::<f64>().unwrap_or(0.0))
        });
        for key in keys {
            let s = match &h[key] {
                None => "not reached".to_string(),
                Some(l) => {
                    let inside = l.iter().filter(|&&b| b).count();
                    let each: Vec<String> = l
                        .iter()
                        .enumerate()
                        .map(|(k, &b)| format!("{} {}", ugv(k), if b { "in" } else { "OUT" }))
                        .collect();
                    format!("{inside}/{}: {}", l.len(), each.join(", "))
                }
            };
            t.pair(
                &format!("UGVs inside the UAV hull at t = {key} s (hull_inside)"),
                s,
            );
        }
    } else {
        t.pair("UGVs inside the UAV hull (hull_inside)", "n/a".into());
    }
    t.pair(
        "time inside the hull over [10, 35] s (hull_fraction_10_35)",
        match &m.hull_fraction_10_35 {
            Some(l) => {
                let each: Vec<String> = l
                    .iter()
                    .enumerate()
                    .map(|(k, &v)| format!("{} {}", ugv(k), pct(Some(v))))
                    .collect();
                each.join(", ")
            }
            None => "n/a".into(),
        },
    );
    t.pair(
        "min hull margin over [10, 35] s",
        m.hull_min_margin_m
            .map_or("n/a".into(), |v| format!("{} m", num(Some(v)))),
    );
}

fn actuator_rows(m: &MetricsReport, t: &mut Table) {
    let with_unit =
        |v: Option<f64>, unit: &str| v.map_or("n/a".into(), |v| format!("{} {unit}", num(Some(v))));
    t.pair("max tilt max(|φ|, |θ|)", with_unit(m.max_tilt_deg, "°"));
    t.pair(
        "max true tilt acos(cos φ cos θ)",
        with_unit(m.max_true_tilt_deg, "°"),
    );
    t.pair("max thrust U1", with_unit(m.max_thrust_n, "N"));
    t.pair(
        "max wheel torque |T1|, |T2|",
        with_unit(m.max_wheel_torque_nm, "N·m"),
    );
    let vals: Vec<f64> = m.saturation_fraction.values().flatten().copied().collect();
    if !vals.is_empty() {
        let active = vals.iter().filter(|&&v| v > 0.0).count();
        let max = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mean = vals.iter().sum::<f64>() / vals.len() as f64;
        t.pair(
            "saturation (fraction of points with u ≠ v)",
            format!(
                "{active} of {} channels ever saturated; max {}, mean {}",
                vals.len(),
                pct(Some(max)),
                pct(Some(mean))
            ),
        );
    }
}

fn diagnostic_rows(m: &MetricsReport, t: &mut Table) {
    if m.nonfinite_values > 0 {
        t.pair(
            "non-finite values",
            format!(
                "{} (first: {})",
                m.nonfinite_values,
                m.first_nonfinite.as_deref().unwrap_or("?")
            ),
        );
    }
    let mc = &m.missing_columns;
    if !mc.is_empty() {
        let names: Vec<&str> = mc.iter().map(String::as_str).take(12).collect();
        let more = if mc.len() > 12 {
            format!(" and {} more", mc.len() - 12)
        } else {
            String::new()
        };
        t.pair(
            "columns the metrics wanted but the run lacks",
            format!("{}: {}{more}", mc.len(), names.join(", ")),
        );
    }
}

/// Observer ratio, boundary violations, formation peak and saturation of every agent the
/// metrics name; `None` when they name none.
fn per_agent_table(m: &MetricsReport) -> Option<Table> {
    let ratios = &m.observer_max_ratio_per_agent;
    let viol = &m.vppb_violations_per_agent;
    let peak = &m.formation_peak_after_10s_per_agent_m;
    let sat = &m.saturation_fraction;
    let mut agents: Vec<&str> = Vec::new();
    let keys = ratios
        .keys()
        .chain(viol.keys())
        .chain(peak.keys())
        .map(String::as_str);
    let sat_agents = sat.keys().filter_map(|k| k.rsplit_once('.')).map(|(a, _)| a);
    for a in keys.chain(sat_agents) {
        if !agents.contains(&a) {
            agents.push(a);
        }
    }
    if agents.is_empty() {
        return None;
    }
    agents.sort_by_key(|a| natural_key(a));
    let mut t = Table::new(&[
        "Agent",
        "max |ξp/ρ| x, y, z",
        "boundary violations",
        "formation peak after 10 s",
        "saturated x, y, z",
    ]);
    for a in agents {
        let r = ratios.get(a).map_or("n/a".to_string(), |l| {
            l.iter().map(|&v| num(v)).collect::<Vec<_>>().join(", ")
        });
        let v = viol
            .get(a)
            .copied()
            .flatten()
            .map_or("n/a".to_string(), |v| v.to_string());
        let p = mm(peak.get(a).copied().flatten());
        let s: Vec<String> = ["x", "y", "z"]
            .iter()
            .filter_map(|d| sat.get(&format!("{a}.{d}")))
            .map(|&v| pct(v))
            .collect();
        t.row(vec![
            a.into(),
            r.into(),
            v.into(),
            p.into(),
            if s.is_empty() {
                "n/a".to_string()
            } else {
                s.join(", ")
            }
            .into(),
        ]);
    }
    Some(t)
}

/// `uav10` after `uav9`.
fn natural_key(s: &str) -> (String, u64) {
    let digits = s.len() - s.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    let (head, tail) = s.split_at(s.len() - digits);
    (head.to_string(), tail.parse().unwrap_or(0))
}

fn timing_section(m: Option<&MetricsReport>, run: &ReportRunInfo, doc: &mut Vec<Block>) {
    doc.push(Block::Heading(2, "Run time".into()));
    let wall = run.wall_time_s.or(m.map(|m| m.wall_time_s));
    let sim = m.map(|m| m.sim_duration_s);
    let rtf = m.and_then(|m| m.real_time_factor).or_else(|| match (sim, wall) {
        (Some(s), Some(w)) if w > 0.0 => Some(s / w),
        _ => None,
    });
    let mut t = Table::new(&["Item", "Value"]);
    t.pair("simulated time", secs(sim));
    t.pair("wall-clock time of the run", secs(wall));
    t.pair(
        "real-time factor (simulated / wall)",
        rtf.map_or("n/a".into(), |r| format!("{r:.2}×")),
    );
    t.pair(
        "communication points used by the metrics",
        m.map_or("n/a".into(), |m| m.points_observed.to_string()),
    );
    t.pair("time to draw the figures", secs(Some(run.plot_time_s)));
    doc.push(Block::Table(t));
}

// ---------------------------------------------------------------------------------------
// Output

const CSS: &str = "body{font-family:system-ui,-apple-system,'DejaVu Sans',sans-serif;max-width:1500px;margin:2em auto;padding:0 1em;color:#222}\
table{border-collapse:collapse;margin:0.6em 0 1.4em}th,td{border:1px solid #ccc;padding:0.3em 0.6em;text-align:left;vertical-align:top}\
th{background:#f2f2f2}td.pass{color:#fff;background:#2a8a2a;font-weight:bold}td.fail{color:#fff;background:#c62828;font-weight:bold}\
td.na{background:#ddd;font-weight:bold}figure{margin:1em 0 2.5em}figure svg{max-width:100%;height:auto;border:1px solid #eee}\
figcaption{font-style:italic;margin-top:0.3em}code{background:#f4f4f4;padding:0 0.2em}.verdict{font-size:1.15em}";

fn inline(md_bold: &str) -> String {
    // `**x**` → <strong>x</strong>; everything escaped.
    let mut out = String::new();
    for (k, part) in md_bold.split("**").enumerate() {
        if k % 2 == 1 {
            let _ = write!(out, "<strong>{}</strong>", escape(part));
        } else {
            out.push_str(&escape(part));
        }
    }
    out
}

/// Standard base64 with padding.
fn base64(data: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= c.len() {
                out.push(A[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// The SVG text without an XML declaration or DOCTYPE, ready to inline in HTML.
fn svg_inline(text: &str) -> &str {
    match text.find("<svg") {
        Some(i) => &text[i..],
        None => text,
    }
}

/// The report's blocks, in order.
fn document(
    run_dir: &Path,
    figures: &[Figure],
    run: &ReportRunInfo,
    m: Option<&MetricsReport>,
) -> Vec<Block> {
    let mut doc = vec![
        Block::Heading(1, format!("Run report: {}", run.scenario_name)),
        Block::Para(verdict_line(m)),
    ];
    scenario_section(run_dir, m, &mut doc);
    match m {
        Some(m) => {
            claims_section(m, &mut doc);
            metrics_section(m, &mut doc);
            faults_section(m, &mut doc);
        }
        None => doc.push(Block::Para(
            "No metrics.json in the run folder: no claims or metrics to show.".into(),
        )),
    }
    timing_section(m, run, &mut doc);
    doc.push(Block::Heading(2, "Figures".into()));
    if figures.is_empty() {
        doc.push(Block::Para("No figures were drawn for this run.".into()));
    }
    doc.extend(figures.iter().cloned().map(Block::Figure));
    doc
}

fn file_with_ext<'f>(fig: &'f Figure, ext: &str) -> Option<&'f Path> {
    fig.files
        .iter()
        .find(|p| p.extension().is_some_and(|e| e == ext))
        .map(|p| p.as_path())
}

/// `report.md`: figures linked by their path relative to the run folder.
fn markdown(doc: &[Block], run_dir: &Path) -> String {
    let rel = |p: &Path| {
        p.strip_prefix(run_dir)
            .map(|r| r.to_string_lossy().replace('\\', "/"))
            .unwrap_or_else(|_| format!("figures/{}", p.file_name().unwrap_or_default().to_string_lossy()))
    };
    let mut md = String::new();
    for b in doc {
        match b {
            Block::Heading(l, s) => {
                let _ = writeln!(md, "{} {s}\n", "#".repeat(*l as usize));
            }
            Block::Para(s) => {
                let _ = writeln!(md, "{s}\n");
            }
            Block::Table(t) => {
                md.push_str(&t.markdown());
                md.push('\n');
            }
            Block::Figure(fig) => {
                let _ = writeln!(md, "### {}\n", fig.title);
                match (file_with_ext(fig, "png"), file_with_ext(fig, "svg")) {
                    (Some(p), s) => {
                        let _ = writeln!(md, "![{}]({})\n", fig.title, rel(p));
                        if let Some(s) = s {
                            let _ = writeln!(md, "[SVG]({})\n", rel(s));
                        }
                    }
                    (None, Some(s)) => {
                        let _ = writeln!(md, "![{}]({})\n", fig.title, rel(s));
                    }
                    (None, None) => {}
                }
            }
        }
    }
    md
}

/// `report.html`: self-contained, so the figures are inline (SVG) or embedded (PNG).
fn html(doc: &[Block], run: &ReportRunInfo) -> Result<String> {
    let mut html = String::new();
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>Run report: {}</title>\n<style>{CSS}</style>\n</head>\n<body>\n",
        escape(&run.scenario_name)
    );
    let mut first_para = true;
    for b in doc {
        match b {
            Block::Heading(l, s) => {
                let _ = writeln!(html, "<h{l}>{}</h{l}>", escape(s));
            }
            Block::Para(s) => {
                let class = if std::mem::take(&mut first_para) {
                    " class=\"verdict\""
                } else {
                    ""
                };
                let _ = writeln!(html, "<p{class}>{}</p>", inline(s));
            }
            Block::Table(t) => html.push_str(&t.html()),
            Block::Figure(fig) => html_figure(fig, &mut html)?,
        }
    }
    html.push_str("</body>\n</html>\n");
    Ok(html)
}

fn html_figure(fig: &Figure, html: &mut String) -> Result<()> {
    let _ = writeln!(html, "<figure id=\"{}\">", escape(&fig.name));
    if let Some(p) = file_with_ext(fig, "svg") {
        let text = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
        html.push_str(svg_inline(&text));
        html.push('\n');
    } else if let Some(p) = file_with_ext(fig, "png") {
        let bytes = std::fs::read(p).with_context(|| format!("reading {}", p.display()))?;
        let _ = writeln!(
            html,
            "<img alt=\"{}\" style=\"max-width:100%\" src=\"data:image/png;base64,{}\">",
            escape(&fig.title),
            base64(&bytes)
        );
    } else {
        let _ = writeln!(html, "<p>(no file for {})</p>", escape(&fig.name));
    }
    let _ = writeln!(html, "<figcaption>{}</figcaption>\n</figure>", escape(&fig.title));
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Fault windows

/// The window's name in tables: `[10, 15) s network` or `[15, 25) s actuator uav3`.
fn window_name(f: &FaultMetrics) -> String {
    let src = match f.source {
        FaultSource::Network => "network".to_owned(),
        FaultSource::Actuator => format!("actuator {}", f.agent.as_deref().unwrap_or("?")),
    };
    format!("[{}, {}) s {src}", num(Some(f.start_s)), num(Some(f.end_s)))
}

fn lost_cell(f: &FaultMetrics) -> Cell {
    match (f.performance_lost_at_s, &f.performance_lost_by) {
        (Some(t), Some(by)) => Cell {
            text: format!(
                "LOST at {} ({by}); {} clamp points, {} VPPB violations",
                secs(Some(t)),
                f.observer_clamp_points,
                f.vppb_violations
            ),
            code: false,
            class: Some("fail"),
        },
        _ => Cell {
            text: "kept".into(),
            code: false,
            class: Some("pass"),
        },
    }
}

fn cut_off_text(f: &FaultMetrics) -> String {
    if f.cut_off.is_empty() {
        return "none".into();
    }
    let list: Vec<String> = f
        .cut_off
        .iter()
        .map(|c| format!("{} ({}) {}", c.agent, c.dims.join(", "), secs(Some(c.duration_s))))
        .collect();
    let may = if f.cut_off_worst_case { "at worst: " } else { "" };
    format!("{may}{}", list.join("; "))
}

/// The recovery against the absolute tolerance (docs/model.md#fault-metrics).
fn tolerance_recovery_cell(f: &FaultMetrics) -> Cell {
    let Some(tol) = f.recovery_tolerance_m else {
        return "n/a (metrics.json from before the tolerance)".into();
    };
    match (
        f.recovery_time_to_tolerance_s,
        &f.not_recovered_within_tolerance_reason,
    ) {
        (Some(r), _) => Cell {
            text: format!("{} (below {})", secs(Some(r)), mm(Some(tol))),
            code: false,
            class: Some("pass"),
        },
        (None, why) => Cell {
            text: format!(
                "not recovered below {}: {}",
                mm(Some(tol)),
                why.as_deref().unwrap_or("no reason given")
            ),
            code: false,
            class: Some("fail"),
        },
    }
}

/// The recovery against 2 × the RMS before the window, kept beside the tolerance's for
/// comparison with earlier runs; no pass or fail colour: its threshold is the formation
/// of before, not a claim.
fn recovery_cell(f: &FaultMetrics) -> Cell {
    match (f.recovery_time_s, &f.not_recovered_reason) {
        (Some(r), _) => Cell {
            text: format!("{} (below {})", secs(Some(r)), mm(Some(f.recovery_threshold_m))),
            code: false,
            class: None,
        },
        (None, why) => Cell {
            text: format!("not recovered: {}", why.as_deref().unwrap_or("no reason given")),
            code: false,
            class: None,
        },
    }
}

/// The rows of one window's metrics, as (metric, cell).
fn window_rows(f: &FaultMetrics) -> Vec<(&'static str, Cell)> {
    vec![
        ("faults", f.faults.join("; ").into()),
        ("formation peak in the window", mm(f.formation_peak_in_m).into()),
        (
            "formation peak in the 5 s after",
            mm(f.formation_peak_after_m).into(),
        ),
        (
            "observer max |ξp/ρ| in the window",
            num(f.observer_ratio_peak_in).into(),
        ),
        (
            "observer max |ξp/ρ| in the 5 s after",
            num(f.observer_ratio_peak_after).into(),
        ),
        ("prescribed performance", lost_cell(f)),
        (
            "ρ re-initialisations",
            f.rho_reinits.map_or("n/a".into(), |n| n.to_string()).into(),
        ),
        ("cut off from the leader", cut_off_text(f).into()),
        ("recovery time after the window", tolerance_recovery_cell(f)),
        ("formation RMS in the 5 s before", mm(f.pre_window_rms_m).into()),
        ("recovery time below max(2 × that RMS, 1 mm)", recovery_cell(f)),
    ]
}

/// Every fault window's metrics (docs/model.md#fault-metrics).
fn faults_section(m: &MetricsReport, doc: &mut Vec<Block>) {
    if m.fault_metrics.is_empty() {
        return;
    }
    doc.push(Block::Heading(
        2,
        "Fault windows (docs/model.md#fault-metrics)".into(),
    ));
    doc.push(Block::Para(
        "Peaks inside each window and in the 5 s after it; the prescribed performance is lost \
         when an observer clamps (|ξp/ρ| ≥ 1) or a formation error leaves its VPPB in [start, \
         end + 5 s); recovery: the first time after the window from which the worst agent's \
         formation error stays below the scenario's tolerance (`[metrics] \
         recovery_tolerance_m`, default 10 mm, the paper's claim) for 1 s; the last two rows \
         give the same against max(2 × its RMS in the 5 s before the window, 1 mm), the rule \
         of earlier runs, which for a window at 10 s is the end of the convergence (about \
         0.29 m)."
            .into(),
    ));
    for f in &m.fault_metrics {
        doc.push(Block::Heading(3, window_name(f)));
        let mut t = Table::new(&["Metric", "Value"]);
        for (k, v) in window_rows(f) {
            t.row(vec![k.into(), v]);
        }
        doc.push(Block::Table(t));
    }
}

// ---------------------------------------------------------------------------------------
// Two runs side by side

/// What `orchestrator plot RUN_A RUN_B` wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareOutput {
    /// `compare.md`, `compare.html` and `compare.json` (both runs' claims and fault
    /// metrics, for scripts).
    pub markdown: std::path::PathBuf,
    pub html: std::path::PathBuf,
    pub json: std::path::PathBuf,
    /// The overlaid figure (`figures/compare_errors.{png,svg}`).
    pub figure: Figure,
}

/// A run's legend label: its folder name and the control law its agents ran
/// (`law` start value: 0 the paper's, 1 the constant-gain baseline), with the `rho_reinit`
/// remedy when it was on.
fn run_label(run_dir: &Path) -> String {
    let name = run_dir.file_name().map_or_else(
        || run_dir.display().to_string(),
        |s| s.to_string_lossy().into_owned(),
    );
    let Some(sc) = crate::plots::run_scenario_file(run_dir) else {
        return name;
    };
    let value = |i: &cosim::scenario::InstanceSpec, var: &str| match i.start.get(var) {
        Some(cosim::StartValue::Int(v)) => *v as f64,
        Some(cosim::StartValue::Float(v)) => *v,
        Some(cosim::StartValue::Bool(b)) => f64::from(u8::from(*b)),
        _ => 0.0,
    };
    let agents: Vec<&cosim::scenario::InstanceSpec> = sc
        .instances
        .iter()
        .filter(|i| i.fmu == "uav" || i.fmu == "ugv")
        .collect();
    if agents.is_empty() {
        return name;
    }
    let baseline = agents.iter().filter(|i| value(i, "law") == 1.0).count();
    let law = match baseline {
        0 => "paper's law",
        n if n == agents.len() => "constant-gain baseline",
        _ => "mixed laws",
    };
    let remedy = if agents.iter().any(|i| value(i, "rho_reinit") != 0.0) {
        ", rho_reinit"
    } else {
        ""
    };
    format!("{name} ({law}{remedy})")
}

/// The windows of both runs, each once, in time order.
fn union_windows<'m>(runs: &[&'m MetricsReport; 2]) -> Vec<(FaultSource, f64, f64, Option<&'m str>)> {
    let mut out: Vec<(FaultSource, f64, f64, Option<&str>)> = Vec::new();
    for m in runs {
        for f in &m.fault_metrics {
            let key = (f.source, f.start_s, f.end_s, f.agent.as_deref());
            if !out.contains(&key) {
                out.push(key);
            }
        }
    }
    out.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.2.total_cmp(&b.2)));
    out
}

fn compare_document(
    dirs: [&Path; 2],
    labels: &[String; 2],
    runs: [&MetricsReport; 2],
    fig: &Figure,
) -> Vec<Block> {
    let mut doc = vec![Block::Heading(
        1,
        format!("Comparison: {} vs {}", labels[0], labels[1]),
    )];
    doc.push(Block::Para(format!(
        "A = {} ({}), B = {} ({}). Claims: A **{}**, B **{}**.",
        labels[0],
        dirs[0].display(),
        labels[1],
        dirs[1].display(),
        if runs[0].claims_pass { "PASS" } else { "FAIL" },
        if runs[1].claims_pass { "PASS" } else { "FAIL" },
    )));
    doc.push(Block::Heading(2, "The paper's claims".into()));
    let mut t = Table::new(&["Claim", "A value", "A verdict", "B value", "B verdict"]);
    let mut names: Vec<&str> = runs[0].claims.iter().map(|c| c.name.as_str()).collect();
    for c in &runs[1].claims {
        if !names.contains(&c.name.as_str()) {
            names.push(&c.name);
        }
    }
    for name in names {
        let mut row = vec![Cell::code(name)];
        for m in runs {
            match m.claims.iter().find(|c| c.name == name) {
                Some(c) => {
                    row.push(num(c.value).into());
                    row.push(verdict_cell(c));
                }
                None => row.extend(["n/a".into(), "n/a".into()]),
            }
        }
        t.row(row);
    }
    doc.push(Block::Table(t));
    doc.push(Block::Heading(
        2,
        "Fault windows (docs/model.md#fault-metrics)".into(),
    ));
    for (src, a, b, agent) in union_windows(&runs) {
        let find = |m: &MetricsReport| {
            m.fault_metrics
                .iter()
                .find(|f| f.source == src && f.start_s == a && f.end_s == b && f.agent.as_deref() == agent)
                .cloned()
        };
        let (fa, fb) = (find(runs[0]), find(runs[1]));
        let Some(any) = fa.as_ref().or(fb.as_ref()) else {
            continue;
        };
        doc.push(Block::Heading(3, window_name(any)));
        let mut t = Table::new(&["Metric", "A", "B"]);
        let rows_a = fa.as_ref().map(window_rows);
        let rows_b = fb.as_ref().map(window_rows);
        let n = rows_a.as_ref().or(rows_b.as_ref()).map_or(0, Vec::len);
        let mut ia = rows_a.map(|r| r.into_iter());
        let mut ib = rows_b.map(|r| r.into_iter());
        for _ in 0..n {
            let ra = ia.as_mut().and_then(Iterator::next);
            let rb = ib.as_mut().and_then(Iterator::next);
            let name = ra.as_ref().or(rb.as_ref()).map_or("", |r| r.0);
            t.row(vec![
                name.into(),
                ra.map_or_else(|| "not in this run".into(), |r| r.1),
                rb.map_or_else(|| "not in this run".into(), |r| r.1),
            ]);
        }
        doc.push(Block::Table(t));
    }
    doc.push(Block::Heading(2, "Figures".into()));
    doc.push(Block::Figure(fig.clone()));
    doc
}

/// Two runs side by side (`orchestrator plot RUN_A RUN_B --out DIR`): writes
/// `DIR/figures/compare_errors.{png,svg}` (both runs' worst formation error and largest
/// observer ratio overlaid, every fault window of either run shaded), `DIR/compare.md`,
/// a self-contained `DIR/compare.html` (both runs' claims and fault metrics in tables) and
/// `DIR/compare.json` (the same numbers for scripts: per run its folder, label, claims,
/// `claims_pass` and `fault_metrics`).
pub fn render_compare(run_a: &Path, run_b: &Path, out_dir: &Path) -> Result<CompareOutput> {
    let read = |d: &Path| -> Result<MetricsReport> {
        study_metrics(d)?.ok_or_else(|| {
            anyhow::anyhow!(
                "{} has no metrics.json; `plot RUN_A RUN_B` compares two folders written by `orchestrator run`",
                d.display()
            )
        })
    };
    let (ma, mb) = (read(run_a)?, read(run_b)?);
    let labels = [run_label(run_a), run_label(run_b)];
    let series = [
        crate::plots::compare::read_series(run_a, &labels[0])?,
        crate::plots::compare::read_series(run_b, &labels[1])?,
    ];
    let windows: Vec<(f64, f64)> = union_windows(&[&ma, &mb])
        .into_iter()
        .map(|(_, a, b, _)| (a, b))
        .chain(ma.fault_windows.iter().chain(&mb.fault_windows).copied())
        .fold(Vec::new(), |mut v, w| {
            if !v.contains(&w) {
                v.push(w);
            }
            v
        });
    std::fs::create_dir_all(out_dir)
        .with_context(|| format!("creating {}; choose another --out", out_dir.display()))?;
    let fig = crate::plots::compare::draw_compare(&series, &windows, out_dir)?;
    let doc = compare_document([run_a, run_b], &labels, [&ma, &mb], &fig);
    let md_path = out_dir.join("compare.md");
    std::fs::write(&md_path, markdown(&doc, out_dir))
        .with_context(|| format!("writing {}", md_path.display()))?;
    let html_path = out_dir.join("compare.html");
    let info = ReportRunInfo {
        scenario_name: format!("{} vs {}", labels[0], labels[1]),
        wall_time_s: None,
        plot_time_s: 0.0,
    };
    std::fs::write(&html_path, html(&doc, &info)?)
        .with_context(|| format!("writing {}", html_path.display()))?;
    let json_path = out_dir.join("compare.json");
    let run_json = |d: &Path, label: &str, m: &MetricsReport| {
        serde_json::json!({
            "dir": d.display().to_string(),
            "label": label,
            "claims": m.claims,
            "claims_pass": m.claims_pass,
            "fault_metrics": m.fault_metrics,
        })
    };
    let json = serde_json::json!({
        "runs": [run_json(run_a, &labels[0], &ma), run_json(run_b, &labels[1], &mb)],
    });
    std::fs::write(&json_path, serde_json::to_string_pretty(&json)? + "\n")
        .with_context(|| format!("writing {}", json_path.display()))?;
    Ok(CompareOutput {
        markdown: md_path,
        html: html_path,
        json: json_path,
        figure: fig,
    })
}

/// The study's metrics of a run folder: `None` without `metrics.json`; an error for a plain
/// co-simulation's, which has no study to report.
fn study_metrics(run_dir: &Path) -> Result<Option<MetricsReport>> {
    match MetricsFile::read(run_dir)? {
        Some(MetricsFile::Study(m)) => Ok(Some(*m)),
        Some(MetricsFile::Plain) => bail!("{}", crate::plots::plain_run_message(run_dir)),
        None => Ok(None),
    }
}

/// Writes `RUN_DIR/report.md` and a self-contained `RUN_DIR/report.html` (SVGs inline)
/// from `RUN_DIR/metrics.json`, `RUN_DIR/scenario.toml` (if present) and the figures.
pub fn write_report(run_dir: &Path, figures: &[Figure], run: &ReportRunInfo) -> Result<()> {
    write_report_with(run_dir, figures, run, study_metrics(run_dir)?.as_ref())
}

fn write_report_with(
    run_dir: &Path,
    figures: &[Figure],
    run: &ReportRunInfo,
    metrics: Option<&MetricsReport>,
) -> Result<()> {
    let doc = document(run_dir, figures, run, metrics);
    let md_path = run_dir.join("report.md");
    std::fs::write(&md_path, markdown(&doc, run_dir))
        .with_context(|| format!("writing {}", md_path.display()))?;
    let html_path = run_dir.join("report.html");
    std::fs::write(&html_path, html(&doc, run)?)
        .with_context(|| format!("writing {}", html_path.display()))?;
    Ok(())
}

/// Draws the figures of the run in `run_dir` ([`crate::plots::render`]) and writes its
/// report; returns the seconds it took. `wall_time_s`: the run's own wall time, when known
/// (else `metrics.json`'s). A plain co-simulation's run folder is an error: it has no
/// study figures.
pub fn render_run(run_dir: &Path, scenario_name: &str, wall_time_s: Option<f64>) -> Result<f64> {
    let t = std::time::Instant::now();
    let metrics = study_metrics(run_dir)?;
    let figs = crate::plots::render_study(run_dir, &PlotOptions::for_metrics(metrics.as_ref()))?;
    let plot_time_s = t.elapsed().as_secs_f64();
    let run = ReportRunInfo {
        scenario_name: scenario_name.to_owned(),
        wall_time_s,
        plot_time_s,
    };
    write_report_with(run_dir, &figs, &run, metrics.as_ref())?;
    Ok(t.elapsed().as_secs_f64())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_four_significant_digits_and_their_unit() {
        assert_eq!(num(Some(0.2123)), "0.2123");
        assert_eq!(num(Some(12.5)), "12.5");
        assert_eq!(num(Some(4.0)), "4");
        assert_eq!(num(Some(0.01)), "0.01");
        assert_eq!(num(Some(1234.5)), "1234.5");
        assert_eq!(num(None), "n/a");
        assert_eq!(mm(Some(0.000534)), "0.534 mm");
        assert_eq!(pct(Some(0.125)), "12.5 %");
    }

    #[test]
    fn html_is_escaped_bold_is_kept_and_svg_loses_its_declaration() {
        assert_eq!(
            inline("a<b & **\"c\"** 'd'"),
            "a&lt;b &amp; <strong>&quot;c&quot;</strong> &apos;d&apos;"
        );
        assert_eq!(inline("x **PASS** y"), "x <strong>PASS</strong> y");
        assert_eq!(svg_inline("<?xml version=\"1.0\"?>\n<svg a>"), "<svg a>");
    }

    #[test]
    fn agents_sort_by_their_number_not_its_digits() {
        assert!(natural_key("uav9") < natural_key("uav10"));
    }

    #[test]
    fn base64_pads_to_whole_quads() {
        assert_eq!(base64(b"Ma"), "TWE=");
        assert_eq!(base64(b"Man"), "TWFu");
        assert_eq!(base64(b"M"), "TQ==");
        assert_eq!(base64(b""), "");
    }
}
