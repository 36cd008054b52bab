//! From the row files to `campaign.csv` and the statistics of the summary.
//!
//! The rows are streamed in case order, twice: once for the column names (the union of the
//! metrics and claims the rows hold, so that a metric a newer build adds appears as a
//! column), once to write the CSV and gather the statistics. Only numbers are kept (one per
//! metric and case, for the quantiles), never the rows.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use anyhow::Result;

use super::runner::{persist, read_row, temp_beside, write_atomic, Row};
use super::spec::Domain;
use super::{case_dir, Campaign};

/// Metrics first in campaign.csv and the summary, when the rows have them; the others
/// follow in alphabetical order.
pub(crate) const PREFERRED: [&str; 12] = [
    "formation_rms_after_10s_m",
    "formation_peak_after_10s_m",
    "formation_rms_outside_faults_m",
    "formation_rms_fault_windows_max_m",
    "observer_max_ratio",
    "observer_max_estimate_ratio",
    "vppb_violations",
    "saturation_max_fraction",
    "hull_min_margin_m",
    "max_tilt_deg",
    "nonfinite_values",
    "t_end_reached",
];

/// The metrics shown per factor level (box plots) and in the worst-case ordering.
pub(crate) const MAIN_METRICS: [&str; 2] = ["observer_max_ratio", "formation_peak_after_10s_m"];

/// Bins of a factor sampled from a range, for its breakdown.
const RANGE_BINS: usize = 5;

/// Worst cases listed in the summary.
const WORST: usize = 10;

/// pass / fail / n/a counts of a claim.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Counts {
    pub pass: usize,
    pub fail: usize,
    pub na: usize,
}

impl Counts {
    fn add(&mut self, p: Option<bool>) {
        match p {
            Some(true) => self.pass += 1,
            Some(false) => self.fail += 1,
            None => self.na += 1,
        }
    }
}

/// One level (or bin) of a factor: its cases, the cases that did not fail, each main
/// metric's values.
#[derive(Clone, Debug, Default)]
pub(crate) struct Level {
    pub label: String,
    pub cases: usize,
    pub ok: usize,
    pub claims: Vec<Counts>,
    pub main: Vec<Vec<f64>>,
}

/// Factors i and j: per (level of i, level of j) the cases and those that did not fail.
#[derive(Clone, Debug)]
pub(crate) struct Pair {
    pub i: usize,
    pub j: usize,
    pub cells: Vec<Vec<(usize, usize)>>,
}

/// A case for the worst-case table.
#[derive(Clone, Debug)]
pub(crate) struct Worst {
    pub index: usize,
    pub id: String,
    pub factors: String,
    pub failed_claims: usize,
    pub complete: bool,
    pub reason: String,
    pub score: f64,
}

/// What collect found: the CSV's columns and the statistics of the summary.
#[derive(Clone, Debug, Default)]
pub struct Collected {
    pub cases: usize,
    pub rows: usize,
    /// Cases without a row yet.
    pub missing: usize,
    /// Rows of cases that stopped early, failed a claim or have a reason.
    pub failed: usize,
    pub csv: PathBuf,
    pub summary_md: PathBuf,
    pub summary_html: PathBuf,
    pub(crate) factor_names: Vec<String>,
    pub(crate) metric_names: Vec<String>,
    pub(crate) claim_names: Vec<String>,
    pub(crate) claims: Vec<Counts>,
    /// Finite values of each metric, over the rows.
    pub(crate) metrics: Vec<Vec<f64>>,
    /// Main metrics present (a subset of [`MAIN_METRICS`]).
    pub(crate) main: Vec<String>,
    /// Per factor, its levels in order.
    pub(crate) levels: Vec<Vec<Level>>,
    /// Pass-rate grids over pairs of factors.
    pub(crate) pairs: Vec<Pair>,
    pub(crate) worst: Vec<Worst>,
}

/// A value in a CSV cell: numbers as Rust prints them (shortest round trip), strings bare.
pub(crate) fn cell(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => String::new(),
        serde_json::Value::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) => i.to_string(),
            (None, Some(x)) => x.to_string(),
            _ => n.to_string(),
        },
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Each factor's levels as labels, and how a value maps to one.
enum Binning {
    Levels(Vec<String>),
    Range {
        min: f64,
        max: f64,
        log: bool,
        integer: bool,
    },
}

impl Binning {
    fn labels(&self) -> Vec<String> {
        match self {
            Binning::Levels(l) => l.clone(),
            &Binning::Range {
                min,
                max,
                log,
                integer,
            } => (0..RANGE_BINS)
                .map(|k| {
                    let (a, b) = (edge(min, max, log, k), edge(min, max, log, k + 1));
                    if integer {
                        format!(
                            "[{}, {}]",
                            a.ceil(),
                            if k + 1 == RANGE_BINS {
                                b.floor()
                            } else {
                                (b - 1e-9).floor()
                            }
                        )
                    } else {
                        format!("[{}, {})", round3(a), round3(b))
                    }
                })
                .collect(),
        }
    }

    fn bin(&self, v: &serde_json::Value) -> Option<usize> {
        match self {
            Binning::Levels(l) => l.iter().position(|x| *x == cell(v)),
            &Binning::Range { min, max, log, .. } => {
                let x = v.as_f64()?;
                let u = if log {
                    (x.ln() - min.ln()) / (max.ln() - min.ln())
                } else {
                    (x - min) / (max - min)
                };
                let u = if u.is_finite() { u } else { 0.0 };
                Some(((u * RANGE_BINS as f64).floor().max(0.0) as usize).min(RANGE_BINS - 1))
            }
        }
    }
}

fn edge(min: f64, max: f64, log: bool, k: usize) -> f64 {
    let u = k as f64 / RANGE_BINS as f64;
    if log {
        (min.ln() + u * (max.ln() - min.ln())).exp()
    } else {
        min + u * (max - min)
    }
}

/// Three significant digits, for bin labels.
fn round3(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let digits = (2 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.digits$}")
}

fn binnings(c: &Campaign) -> Vec<Binning> {
    let mut out: Vec<Binning> = c
        .spec
        .factors
        .iter()
        .map(|f| match &f.domain {
            Domain::Levels(l) => Binning::Levels(
                l.iter()
                    .map(|v| cell(&super::apply::shown_value(f, v)))
                    .fold(Vec::new(), |mut acc, s| {
                        if !acc.contains(&s) {
                            acc.push(s);
                        }
                        acc
                    }),
            ),
            &Domain::Range {
                min,
                max,
                log,
                integer,
            } => Binning::Range {
                min,
                max,
                log,
                integer,
            },
        })
        .collect();
    if c.spec.design.replicates > 1 {
        out.push(Binning::Levels(
            (0..c.spec.design.replicates).map(|r| r.to_string()).collect(),
        ));
    }
    out
}

fn csv_error(e: csv::Error) -> anyhow::Error {
    anyhow::anyhow!("writing campaign.csv: {e}")
}

/// Writes DIR/campaign.csv, DIR/summary.md and DIR/summary.html from the row files of the
/// campaign's cases.
pub(crate) fn collect(c: &Campaign, out: &Path) -> Result<Collected> {
    std::fs::create_dir_all(out).map_err(|e| {
        cosim::error::input(format!(
            "cannot create {}: {e}; choose another --out",
            out.display()
        ))
    })?;
    // Pass 1: which cases have rows, and the union of their metrics and claims.
    let mut ids = Vec::with_capacity(c.len());
    let mut metric_set = BTreeSet::new();
    let mut claim_names: Vec<String> = c.claims.clone();
    for case in c.cases() {
        let case = case?;
        if let Some(row) = read_row(&case_dir(out, &case.id).join("row.json")) {
            metric_set.extend(row.metrics.keys().cloned());
            for (n, _) in &row.claims {
                if !claim_names.contains(n) {
                    claim_names.push(n.clone());
                }
            }
        }
        ids.push(case.id);
    }
    let mut metric_names: Vec<String> = PREFERRED
        .iter()
        .filter(|m| metric_set.contains(**m))
        .map(|m| (*m).to_owned())
        .collect();
    metric_names.extend(
        metric_set
            .iter()
            .filter(|m| !PREFERRED.contains(&m.as_str()))
            .cloned(),
    );
    let factor_names = c.factor_names();
    let main: Vec<String> = MAIN_METRICS
        .iter()
        .filter(|m| metric_set.contains(**m))
        .map(|m| (*m).to_owned())
        .collect();
    let main_idx: Vec<usize> = main
        .iter()
        .map(|m| metric_names.iter().position(|n| n == m).expect("listed"))
        .collect();
    let bins = binnings(c);
    let mut col = Collected {
        cases: c.len(),
        csv: out.join("campaign.csv"),
        summary_md: out.join("summary.md"),
        summary_html: out.join("summary.html"),
        claims: vec![Counts::default(); claim_names.len()],
        metrics: vec![Vec::new(); metric_names.len()],
        levels: bins
            .iter()
            .map(|b| {
                b.labels()
                    .into_iter()
                    .map(|label| Level {
                        label,
                        claims: vec![Counts::default(); claim_names.len()],
                        main: vec![Vec::new(); main.len()],
                        ..Default::default()
                    })
                    .collect()
            })
            .collect(),
        ..Default::default()
    };
    // Heat maps over the first three factors (the replicate is no factor of interest).
    let nf = c.spec.factors.len().min(3);
    for i in 0..nf {
        for j in i + 1..nf {
            let cells = vec![vec![(0, 0); col.levels[j].len()]; col.levels[i].len()];
            col.pairs.push(Pair { i, j, cells });
        }
    }

    // Pass 2: the CSV and the statistics.
    let tmp = temp_beside(&col.csv)?;
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(std::io::BufWriter::new(tmp));
    let mut header: Vec<String> = vec!["index".into(), "id".into()];
    header.extend(factor_names.iter().cloned());
    header.extend(["complete".into(), "reason".into()]);
    header.extend(metric_names.iter().cloned());
    header.extend(claim_names.iter().map(|n| format!("claim: {n}")));
    w.write_record(&header).map_err(csv_error)?;
    for (index, id) in ids.iter().enumerate() {
        let Some(row) = read_row(&case_dir(out, id).join("row.json")) else {
            col.missing += 1;
            continue;
        };
        col.rows += 1;
        let failed = row.failed();
        col.failed += usize::from(failed);
        let mut rec: Vec<String> = vec![index.to_string(), id.clone()];
        let factor_cells: Vec<String> = factor_names
            .iter()
            .map(|n| {
                row.factors
                    .iter()
                    .find(|(k, _)| k == n)
                    .map(|(_, v)| cell(v))
                    .unwrap_or_default()
            })
            .collect();
        rec.extend(factor_cells.iter().cloned());
        rec.push(row.complete.to_string());
        rec.push(row.reason.clone().unwrap_or_default());
        let values: Vec<Option<f64>> = metric_names
            .iter()
            .map(|m| row.metrics.get(m).copied().flatten())
            .collect();
        for (k, v) in values.iter().enumerate() {
            rec.push(v.map(|x| x.to_string()).unwrap_or_default());
            if let Some(x) = v.filter(|x| x.is_finite()) {
                col.metrics[k].push(x);
            }
        }
        let results: Vec<Option<bool>> = claim_names
            .iter()
            .map(|n| row.claims.iter().find(|(k, _)| k == n).and_then(|(_, p)| *p))
            .collect();
        for (k, p) in results.iter().enumerate() {
            rec.push(
                match p {
                    Some(true) => "pass",
                    Some(false) => "fail",
                    None => "na",
                }
                .into(),
            );
            col.claims[k].add(*p);
        }
        w.write_record(&rec).map_err(csv_error)?;
        // breakdowns
        let level_of: Vec<Option<usize>> = factor_names
            .iter()
            .zip(&bins)
            .map(|(n, b)| {
                row.factors
                    .iter()
                    .find(|(k, _)| k == n)
                    .and_then(|(_, v)| b.bin(v))
            })
            .collect();
        for (f, l) in level_of.iter().enumerate() {
            let Some(l) = *l else { continue };
            let level = &mut col.levels[f][l];
            level.cases += 1;
            level.ok += usize::from(!failed);
            for (k, p) in results.iter().enumerate() {
                level.claims[k].add(*p);
            }
            for (m, &k) in main_idx.iter().enumerate() {
                if let Some(x) = values[k].filter(|x| x.is_finite()) {
                    level.main[m].push(x);
                }
            }
        }
        for p in &mut col.pairs {
            if let (Some(a), Some(b)) = (level_of[p.i], level_of[p.j]) {
                p.cells[a][b].0 += 1;
                p.cells[a][b].1 += usize::from(!failed);
            }
        }
        note_worst(&mut col.worst, &row, &factor_cells, &factor_names, &results);
    }
    let tmp = w
        .into_inner()
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", col.csv.display()))?
        .into_inner()
        .map_err(|e| anyhow::anyhow!("writing {}: {}", col.csv.display(), e.error()))?;
    persist(tmp, &col.csv)?;
    col.factor_names = factor_names;
    col.metric_names = metric_names;
    col.claim_names = claim_names;
    col.main = main;
    let (md, html) = super::summary::render(c, out, &col)?;
    write_atomic(&col.summary_md, md.as_bytes())?;
    write_atomic(&col.summary_html, html.as_bytes())?;
    Ok(col)
}

/// Keeps the [`WORST`] worst cases: most failed claims, then stopped early, then the
/// largest observer ratio, then the largest formation peak; ties by case order.
fn note_worst(
    worst: &mut Vec<Worst>,
    row: &Row,
    cells: &[String],
    names: &[String],
    results: &[Option<bool>],
) {
    let failed_claims = results.iter().filter(|p| **p == Some(false)).count();
    let score = MAIN_METRICS
        .iter()
        .map(|m| row.metrics.get(*m).copied().flatten().unwrap_or(f64::INFINITY))
        .map(|x| if x.is_nan() { f64::INFINITY } else { x })
        .next()
        .unwrap_or(0.0);
    let w = Worst {
        index: row.index,
        id: row.id.clone(),
        factors: names
            .iter()
            .zip(cells)
            .map(|(n, v)| format!("{n} = {v}"))
            .collect::<Vec<_>>()
            .join(", "),
        failed_claims,
        complete: row.complete,
        reason: row.reason.clone().unwrap_or_default(),
        score,
    };
    let key = |w: &Worst| (w.failed_claims, !w.complete, w.score);
    let pos = worst
        .iter()
        .position(|o| {
            let (a, b) = (key(&w), key(o));
            a.0 > b.0 || (a.0 == b.0 && (a.1 & !b.1 || (a.1 == b.1 && a.2 > b.2)))
        })
        .unwrap_or(worst.len());
    if pos < WORST {
        worst.insert(pos, w);
        worst.truncate(WORST);
    }
}
