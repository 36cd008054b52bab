//! summary.md and summary.html: each claim's pass rate with its Wilson 95 % interval, the
//! key metrics' median / p90 / max and their distributions over all cases (ECDFs: the
//! replicates and random draws are samples, not levels), the breakdown per factor level
//! (box plots), pass-rate heat maps over pairs of factors and the worst cases with the
//! command that reruns each.
//!
//! The figures are small SVG files under `figures/` written here (boxes, cells and text:
//! no fonts to embed), referenced by both pages; the HTML has no external URL.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use cosim::table::{Cell, Table};
use fmi2_model::escape;

use super::collect::{Collected, Counts, Level};
use super::{rerun_command, Campaign};

/// z of a two-sided 95 % interval.
const Z95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval of `k` successes in `n` trials at 95 % (None for n = 0).
pub(crate) fn wilson(k: usize, n: usize) -> Option<(f64, f64)> {
    if n == 0 {
        return None;
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = Z95 * Z95;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = Z95 * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denom;
    Some(((centre - half).max(0.0), (centre + half).min(1.0)))
}

/// The q-quantile of sorted values (linear interpolation between order statistics).
pub(crate) fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let h = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

fn sorted(v: &[f64]) -> Vec<f64> {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    s
}

/// Four significant digits.
fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let e = x.abs().log10().floor() as i32;
    if !(-3..6).contains(&e) {
        return format!("{x:.3e}");
    }
    let digits = (3 - e).max(0) as usize;
    format!("{x:.digits$}")
}

fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

/// A file name part from a factor or metric name.
fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect()
}

/// A table of plain cells, with its HTML id.
fn table(id: &str, header: Vec<String>, rows: Vec<Vec<String>>) -> Table {
    let head: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut t = Table::new(&head).with_id(id);
    for r in rows {
        t.row(r.into_iter().map(Cell::from).collect());
    }
    t
}

fn rate_cells(c: &Counts) -> Vec<String> {
    let n = c.pass + c.fail;
    let (rate, ci) = match wilson(c.pass, n) {
        Some((lo, hi)) => (
            pct(c.pass as f64 / n as f64),
            format!("[{}, {}]", pct(lo), pct(hi)),
        ),
        None => ("n/a".into(), "n/a".into()),
    };
    vec![c.pass.to_string(), c.fail.to_string(), c.na.to_string(), rate, ci]
}

/// The SVG of box plots of one metric over a factor's levels (log scale when the values
/// span more than two decades).
fn box_plot(title: &str, levels: &[Level], m: usize) -> String {
    let (w, h, left, bottom, top) = (640.0, 300.0, 70.0, 60.0, 30.0);
    let all: Vec<f64> = levels.iter().flat_map(|l| l.main[m].iter().copied()).collect();
    let (mut lo, mut hi) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
        (a.min(x), b.max(x))
    });
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    let log = lo > 0.0 && hi / lo > 100.0;
    let tf = |x: f64| if log { x.log10() } else { x };
    let (mut a, mut b) = (tf(lo), tf(hi));
    if (b - a).abs() < 1e-300 {
        a -= 0.5;
        b += 0.5;
    }
    let y = |x: f64| top + (h - top - bottom) * (1.0 - (tf(x) - a) / (b - a));
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n<text x=\"{}\" y=\"18\" text-anchor=\"middle\" font-size=\"13\">{}</text>\n",
        w / 2.0,
        escape(title)
    );
    let _ = writeln!(
        s,
        "<line x1=\"{left}\" y1=\"{top}\" x2=\"{left}\" y2=\"{}\" stroke=\"black\"/>",
        h - bottom
    );
    for k in 0..=4 {
        let v = a + (b - a) * k as f64 / 4.0;
        let val = if log { 10f64.powf(v) } else { v };
        let yy = y(val);
        let _ = writeln!(
            s,
            "<line x1=\"{}\" y1=\"{yy:.1}\" x2=\"{}\" y2=\"{yy:.1}\" stroke=\"#ddd\"/><text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
            left,
            w - 10.0,
            left - 4.0,
            yy + 4.0,
            escape(num(val))
        );
    }
    let n = levels.len().max(1) as f64;
    let slot = (w - left - 10.0) / n;
    for (k, l) in levels.iter().enumerate() {
        let cx = left + slot * (k as f64 + 0.5);
        let _ = writeln!(
            s,
            "<text x=\"{cx:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text><text x=\"{cx:.1}\" y=\"{:.1}\" text-anchor=\"middle\" fill=\"#666\">n = {}</text>",
            h - bottom + 16.0,
            escape(&l.label),
            h - bottom + 30.0,
            l.main[m].len()
        );
        let v = sorted(&l.main[m]);
        let (Some(q1), Some(q2), Some(q3)) = (quantile(&v, 0.25), quantile(&v, 0.5), quantile(&v, 0.75))
        else {
            continue;
        };
        let (mn, mx) = (v[0], v[v.len() - 1]);
        let bw = (slot * 0.5).min(60.0);
        let _ = writeln!(
            s,
            "<line x1=\"{cx:.1}\" y1=\"{:.1}\" x2=\"{cx:.1}\" y2=\"{:.1}\" stroke=\"black\"/>\n<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{bw:.1}\" height=\"{:.1}\" fill=\"#9ecae1\" stroke=\"black\"/>\n<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"#d62728\" stroke-width=\"2\"/>",
            y(mx),
            y(mn),
            cx - bw / 2.0,
            y(q3),
            (y(q1) - y(q3)).max(0.5),
            cx - bw / 2.0,
            y(q2),
            cx + bw / 2.0,
            y(q2)
        );
    }
    if log {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" fill=\"#666\">log scale</text>",
            left + 4.0,
            top - 4.0
        );
    }
    s.push_str("</svg>\n");
    s
}

/// The SVG heat map of the pass rate over two factors' levels.
fn heat_map(title: &str, rows: &[Level], cols: &[Level], cells: &[Vec<(usize, usize)>]) -> String {
    let (cw, ch, left, top) = (80.0, 34.0, 120.0, 50.0);
    let w = left + cw * cols.len() as f64 + 20.0;
    let h = top + ch * rows.len() as f64 + 30.0;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n<text x=\"{}\" y=\"18\" text-anchor=\"middle\" font-size=\"13\">{}</text>\n",
        w / 2.0,
        escape(title)
    );
    for (j, c) in cols.iter().enumerate() {
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
            left + cw * (j as f64 + 0.5),
            top - 6.0,
            escape(&c.label)
        );
    }
    for (i, r) in rows.iter().enumerate() {
        let yy = top + ch * i as f64;
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
            left - 6.0,
            yy + ch / 2.0 + 4.0,
            escape(&r.label)
        );
        for (j, &(n, ok)) in cells[i].iter().enumerate() {
            let xx = left + cw * j as f64;
            let (fill, text) = if n == 0 {
                ("#eeeeee".to_owned(), "—".to_owned())
            } else {
                let p = ok as f64 / n as f64;
                // red (0) → yellow → green (1)
                let (r, g) = if p < 0.5 {
                    (220.0, 60.0 + 320.0 * p)
                } else {
                    (220.0 - 340.0 * (p - 0.5), 220.0)
                };
                (
                    format!("rgb({},{},80)", r.round() as i32, g.round() as i32),
                    format!("{ok}/{n}"),
                )
            };
            let _ = writeln!(
                s,
                "<rect x=\"{xx:.1}\" y=\"{yy:.1}\" width=\"{cw}\" height=\"{ch}\" fill=\"{fill}\" stroke=\"white\"/><text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{text}</text>",
                xx + cw / 2.0,
                yy + ch / 2.0 + 4.0
            );
        }
    }
    s.push_str("</svg>\n");
    s
}

/// Most points an ECDF is drawn with: evenly spaced order statistics beyond that, so that a
/// 10 000-case campaign's figure stays small.
const ECDF_POINTS: usize = 1000;

/// The empirical distribution function of `values` (all cases' values of one metric) as an
/// SVG step curve, on a log axis when the values are positive and span over two decades,
/// with the median and the 90th percentile marked.
fn ecdf_plot(title: &str, values: &[f64]) -> String {
    let (w, h, left, right, bottom, top) = (640.0, 300.0, 60.0, 20.0, 45.0, 30.0);
    let s_sorted = sorted(values);
    let finite: Vec<f64> = s_sorted.iter().copied().filter(|x| x.is_finite()).collect();
    let (mut lo, mut hi) = match (finite.first(), finite.last()) {
        (Some(&a), Some(&b)) => (a, b),
        _ => (0.0, 1.0),
    };
    let log = lo > 0.0 && hi / lo > 100.0;
    let tf = |x: f64| if log { x.log10() } else { x };
    if (tf(hi) - tf(lo)).abs() < 1e-300 {
        (lo, hi) = if log {
            (lo / 2.0, hi * 2.0)
        } else {
            (lo - 0.5, hi + 0.5)
        };
    }
    let (a, b) = (tf(lo), tf(hi));
    let x = |v: f64| left + (w - left - right) * (tf(v) - a) / (b - a);
    let y = |p: f64| top + (h - top - bottom) * (1.0 - p);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n<text x=\"{}\" y=\"18\" text-anchor=\"middle\" font-size=\"13\">{}</text>\n",
        w / 2.0,
        escape(title)
    );
    for k in 0..=4 {
        let p = k as f64 / 4.0;
        let _ = writeln!(
            s,
            "<line x1=\"{left}\" y1=\"{yy:.1}\" x2=\"{}\" y2=\"{yy:.1}\" stroke=\"#ddd\"/><text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{p:.2}</text>",
            w - right,
            left - 4.0,
            y(p) + 4.0,
            yy = y(p)
        );
        let v = a + (b - a) * p;
        let val = if log { 10f64.powf(v) } else { v };
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
            x(val),
            h - bottom + 16.0,
            escape(num(val))
        );
    }
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}{}</text>",
        left + (w - left - right) / 2.0,
        h - 8.0,
        escape(title.split(':').next().unwrap_or(title)),
        if log { " (log scale)" } else { "" }
    );
    let n = finite.len();
    if n > 0 {
        let step = n.div_ceil(ECDF_POINTS).max(1);
        let mut path = format!("M{:.1},{:.1}", x(finite[0]), y(0.0));
        let mut i = 0;
        while i < n {
            let (xx, p_before, p_after) = (x(finite[i]), i as f64 / n as f64, (i + 1) as f64 / n as f64);
            let _ = write!(path, " L{xx:.1},{:.1} L{xx:.1},{:.1}", y(p_before), y(p_after));
            i += step;
        }
        let _ = write!(
            path,
            " L{:.1},{:.1} L{:.1},{:.1}",
            x(finite[n - 1]),
            y(1.0),
            w - right,
            y(1.0)
        );
        let _ = writeln!(
            s,
            "<path d=\"{path}\" fill=\"none\" stroke=\"#1f77b4\" stroke-width=\"1.5\"/>"
        );
        for (q, label) in [(0.5, "median"), (0.9, "p90")] {
            if let Some(v) = quantile(&finite, q) {
                let _ = writeln!(
                    s,
                    "<line x1=\"{xx:.1}\" y1=\"{}\" x2=\"{xx:.1}\" y2=\"{}\" stroke=\"#d62728\" stroke-dasharray=\"4 3\"/><text x=\"{:.1}\" y=\"{}\" fill=\"#d62728\">{label} {}</text>",
                    top,
                    h - bottom,
                    x(v) + 3.0,
                    top + 12.0 + if q > 0.5 { 12.0 } else { 0.0 },
                    escape(num(v)),
                    xx = x(v)
                );
            }
        }
    }
    if n < s_sorted.len() {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{} non-finite value(s) not drawn</text>",
            w - right,
            top + 12.0,
            s_sorted.len() - n
        );
    }
    s.push_str("</svg>\n");
    s
}

/// Renders both pages and writes the figures into `out/figures`.
pub(crate) fn render(c: &Campaign, out: &Path, col: &Collected) -> Result<(String, String)> {
    let figures = out.join("figures");
    std::fs::create_dir_all(&figures).with_context(|| format!("creating {}", figures.display()))?;
    let title = format!("Campaign {}", c.stem());
    let d = &c.spec.design;
    let design = format!(
        "{:?} design{}, {} replicate(s); base {}",
        d.kind,
        if d.samples > 0 {
            format!(" of {} samples (seed {})", d.samples, d.seed)
        } else {
            String::new()
        },
        d.replicates,
        match &c.spec.base {
            super::spec::Base::Paper => "builtin:paper".to_owned(),
            super::spec::Base::File(p) => p.display().to_string(),
            super::spec::Base::Swarm(_) => "generator:swarm".to_owned(),
        }
    );
    let intro = format!(
        "{} cases, {} with a row ({} missing), {} failed (stopped early, a claim failed, or a reason).",
        col.cases, col.rows, col.missing, col.failed
    );
    let mut md = format!("# {title}\n\n{design}\n\n{intro}\n\n");
    let mut html = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>body{{font-family:sans-serif;margin:2em;max-width:1100px}}table{{border-collapse:collapse;margin:0.5em 0 1.5em}}td,th{{border:1px solid #ccc;padding:3px 8px;text-align:right}}th{{background:#f4f4f4}}td:first-child,th:first-child{{text-align:left}}code{{font-size:90%}}img{{max-width:100%;border:1px solid #eee;margin:4px}}</style>\n</head><body>\n<h1>{}</h1>\n<p>{}</p>\n<p>{}</p>\n",
        escape(&title),
        escape(&title),
        escape(&design),
        escape(&intro)
    );

    let claims = table(
        "claims",
        ["claim", "pass", "fail", "n/a", "pass rate", "Wilson 95 %"]
            .map(String::from)
            .to_vec(),
        col.claim_names
            .iter()
            .zip(&col.claims)
            .map(|(n, k)| {
                let mut r = vec![n.clone()];
                r.extend(rate_cells(k));
                r
            })
            .collect(),
    );
    md.push_str("## Claims\n\n");
    md.push_str(&claims.markdown());
    html.push_str("<h2>Claims</h2>\n");
    html.push_str(&claims.html());

    let metrics = table(
        "metrics",
        ["metric", "n", "median", "p90", "max"].map(String::from).to_vec(),
        col.metric_names
            .iter()
            .zip(&col.metrics)
            .map(|(n, v)| {
                let s = sorted(v);
                let q = |p: f64| quantile(&s, p).map_or("".into(), num);
                vec![
                    n.clone(),
                    s.len().to_string(),
                    q(0.5),
                    q(0.9),
                    s.last().map_or("".into(), |x| num(*x)),
                ]
            })
            .collect(),
    );
    md.push_str("\n## Key metrics\n\n");
    md.push_str(&metrics.markdown());
    html.push_str("<h2>Key metrics</h2>\n");
    html.push_str(&metrics.html());

    // Replicates and random draws are samples of a distribution: shown as one, not as a row
    // per value.
    let intro = "Over all cases (replicates and random draws included): the share of cases at or below each value, with the median and the 90th percentile marked.";
    let _ = write!(md, "\n## Distributions\n\n{intro}\n\n");
    let _ = writeln!(html, "<h2>Distributions</h2>\n<p>{}</p>", escape(intro));
    for name in &col.main {
        let Some(k) = col.metric_names.iter().position(|n| n == name) else {
            continue;
        };
        let values = &col.metrics[k];
        if values.is_empty() {
            continue;
        }
        let file = format!("ecdf-{}.svg", slug(name));
        std::fs::write(
            figures.join(&file),
            ecdf_plot(
                &format!("{name}: distribution over {} cases", values.len()),
                values,
            ),
        )?;
        let _ = writeln!(md, "![distribution of {name}](figures/{file})\n");
        let _ = writeln!(
            html,
            "<img src=\"figures/{file}\" alt=\"distribution of {}\">",
            escape(name)
        );
    }

    md.push_str("\n## Per factor level\n\n");
    html.push_str("<h2>Per factor level</h2>\n");
    for (f, name) in col.factor_names.iter().enumerate() {
        let levels = &col.levels[f];
        if f >= c.spec.factors.len() {
            // the replicates: their spread is the distribution above, the worst cases below
            let text = format!(
                "{} replicates of every factor combination: their spread is in the distributions above, the worst cases are listed below.",
                levels.len()
            );
            let _ = write!(md, "### {name}\n\n{text}\n\n");
            let _ = writeln!(html, "<h3>{}</h3>\n<p>{}</p>", escape(name), escape(&text));
            continue;
        }
        // claims no case evaluated (n/a everywhere) get no column here
        let shown: Vec<usize> = (0..col.claim_names.len())
            .filter(|&k| col.claims[k].pass + col.claims[k].fail > 0)
            .collect();
        let mut header = vec![name.clone(), "cases".into(), "not failed".into()];
        header.extend(
            shown
                .iter()
                .map(|&k| format!("pass rate: {}", col.claim_names[k])),
        );
        header.extend(col.main.iter().map(|m| format!("median {m}")));
        let rows = levels
            .iter()
            .map(|l| {
                let mut r = vec![l.label.clone(), l.cases.to_string(), l.ok.to_string()];
                for k in shown.iter().map(|&k| &l.claims[k]) {
                    let n = k.pass + k.fail;
                    r.push(if n == 0 {
                        "n/a".into()
                    } else {
                        pct(k.pass as f64 / n as f64)
                    });
                }
                for v in &l.main {
                    r.push(quantile(&sorted(v), 0.5).map_or("".into(), num));
                }
                r
            })
            .collect();
        let t = table(&format!("levels-{}", slug(name)), header, rows);
        let _ = write!(md, "### {name}\n\n{}\n", t.markdown());
        let _ = write!(html, "<h3>{}</h3>\n{}", escape(name), t.html());
        for (m, metric) in col.main.iter().enumerate() {
            // no breakdown of a metric no case of this factor has
            if levels.iter().all(|l| l.main[m].is_empty()) {
                continue;
            }
            let file = format!("box-{}-{}.svg", slug(name), slug(metric));
            std::fs::write(
                figures.join(&file),
                box_plot(&format!("{metric} by {name}"), levels, m),
            )?;
            let _ = writeln!(md, "![{metric} by {name}](figures/{file})\n");
            let _ = writeln!(
                html,
                "<img src=\"figures/{file}\" alt=\"{} by {}\">",
                escape(metric),
                escape(name)
            );
        }
    }

    if !col.pairs.is_empty() {
        md.push_str("\n## Pass rate over two factors\n\nThe share of cases that did not fail (ran to the end, no claim failed, no reason).\n\n");
        html.push_str("<h2>Pass rate over two factors</h2>\n<p>The share of cases that did not fail (ran to the end, no claim failed, no reason).</p>\n");
        for p in &col.pairs {
            let (i, j, cells) = (p.i, p.j, &p.cells);
            let (a, b) = (&col.factor_names[i], &col.factor_names[j]);
            let file = format!("heat-{}-{}.svg", slug(a), slug(b));
            std::fs::write(
                figures.join(&file),
                heat_map(
                    &format!("cases not failed: {a} (rows) × {b} (columns)"),
                    &col.levels[i],
                    &col.levels[j],
                    cells,
                ),
            )?;
            let _ = writeln!(md, "![pass rate over {a} and {b}](figures/{file})\n");
            let _ = writeln!(
                html,
                "<img src=\"figures/{file}\" alt=\"pass rate over {} and {}\">",
                escape(a),
                escape(b)
            );
        }
    }

    let worst = table(
        "worst",
        [
            "index",
            "id",
            "factors",
            "failed claims",
            "complete",
            "reason",
            "rerun alone",
        ]
        .map(String::from)
        .to_vec(),
        col.worst
            .iter()
            .map(|w| {
                vec![
                    w.index.to_string(),
                    w.id.clone(),
                    w.factors.clone(),
                    w.failed_claims.to_string(),
                    w.complete.to_string(),
                    w.reason.clone(),
                    rerun_command(out, &w.id),
                ]
            })
            .collect(),
    );
    md.push_str("\n## Worst cases\n\n");
    md.push_str(&worst.markdown());
    html.push_str("<h2>Worst cases</h2>\n");
    html.push_str(&worst.html());
    html.push_str("<p>Every case's row is <code>cases/&lt;id&gt;/row.json</code>, its metrics <code>metrics.json</code> and its effective scenario <code>scenario.toml</code>; all rows are in <code>campaign.csv</code>.</p>\n</body></html>\n");
    Ok((md, html))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wilson_interval_matches_the_textbook_values() {
        // 8 of 10: [0.490, 0.943] (Wilson 1927, as tabulated by Newcombe 1998)
        let (lo, hi) = wilson(8, 10).unwrap();
        assert!(
            (lo - 0.4902).abs() < 1e-3 && (hi - 0.9433).abs() < 1e-3,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson(0, 20).unwrap();
        assert_eq!(lo, 0.0);
        assert!((hi - 0.1611).abs() < 1e-3, "{hi}");
        assert_eq!(wilson(0, 0), None);
    }

    #[test]
    fn an_ecdf_steps_once_per_value_and_takes_a_log_axis_over_decades() {
        let linear = ecdf_plot("m: 4", &[3.0, 1.0, 2.0, 4.0]);
        let path = linear
            .split("<path d=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        // a rise at each of the four values, then the flat top to the right edge
        assert_eq!(path.matches(" L").count(), 2 * 4 + 2, "{path}");
        assert!(
            !linear.contains("log scale") && linear.contains("median 2.500"),
            "{linear}"
        );
        let log = ecdf_plot("m: 3", &[1e-3, 1.0, 1e3]);
        assert!(log.contains("(log scale)"), "{log}");
        // NaN and infinities are counted, not drawn; no value at all is an empty plot
        let odd = ecdf_plot("m: 3", &[f64::NAN, 1.0, f64::INFINITY]);
        assert!(odd.contains("2 non-finite value(s) not drawn"), "{odd}");
        assert!(!ecdf_plot("m: 0", &[]).contains("<path"));
        // a 10 000-case campaign draws at most ECDF_POINTS steps
        let many: Vec<f64> = (0..10_000).map(f64::from).collect();
        let big = ecdf_plot("m: 10000", &many);
        assert!(big.matches(" L").count() <= 2 * ECDF_POINTS + 2, "{}", big.len());
    }

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.5), Some(3.0));
        assert_eq!(quantile(&v, 0.9), Some(4.6));
        assert_eq!(quantile(&[], 0.5), None);
    }
}
