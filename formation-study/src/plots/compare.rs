//! Two runs side by side (`orchestrator plot RUN_A RUN_B`): the worst agent's formation
//! error and the largest observer ratio over time, both runs overlaid, with the fault
//! windows of both shaded (figure `compare_errors`).
//!
//! Both series are derived while `results.csv` is streamed, one value per row: the error
//! max over agents of ‖pos − h_p − ζ0‖ (the metrics' formation error against the true
//! leader), the ratio max over agents and dimensions of |ξ_p/ρ| (the observer claim's
//! quantity). They span many decades in a failing run (metres and 1e9 where the paper's
//! run has 0.3 mm and 0.2), so the axes are logarithmic (log10 of the value is drawn).

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use plotters::prelude::*;

use super::data::{read_error, results_header, DIMS};
use super::draw::{self, font, DrawExt, LegendEntry, FAULT_SHADE};
use super::{Figure, Format};

/// File stem of the comparison figure.
pub(crate) const COMPARE_FIGURE: &str = "compare_errors";

/// The two series of one run, at its recorded times.
#[derive(Debug, Clone)]
pub(crate) struct CompareSeries {
    /// Legend label of the run.
    pub(crate) label: String,
    pub(crate) t: Vec<f64>,
    /// max over agents of ‖pos − h_p − ζ0‖, m (NaN where a column is missing or not finite).
    pub(crate) err: Vec<f64>,
    /// max over agents and dimensions of |ξ_p/ρ|.
    pub(crate) ratio: Vec<f64>,
}

/// A reader that keeps the last byte it gave out: whether the file ends in a line break.
struct LastByte<R> {
    inner: R,
    last: Option<u8>,
}

impl<R: Read> Read for LastByte<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        if n > 0 {
            self.last = Some(buf[n - 1]);
        }
        Ok(n)
    }
}

/// Column indices of one agent.
struct AgentCols {
    dims: Vec<(usize, usize, usize, Option<usize>)>,
    rho: Option<usize>,
}

/// Reads the two series from `RUN_DIR/results.csv` (agents by the metrics' rules, with the
/// connections of `RUN_DIR/scenario.toml`).
pub(crate) fn read_series(run_dir: &Path, label: &str) -> Result<CompareSeries> {
    let path = run_dir.join("results.csv");
    let file = File::open(&path).with_context(|| format!("opening {}", path.display()))?;
    let mut rd = csv::ReaderBuilder::new()
        .flexible(true)
        .buffer_capacity(1 << 20)
        .from_reader(LastByte {
            inner: file,
            last: None,
        });
    let names = results_header(&mut rd, &path)?;
    let connections = super::run_scenario_file(run_dir).map_or_else(Vec::new, |sc| sc.connections);
    let (network, agents) = crate::study::agents_from_columns(&names, &connections);
    let col = |n: String| names.iter().position(|c| *c == n);
    let mut cols = Vec::new();
    for a in &agents {
        let nd = if a.is_uav { 3 } else { 2 };
        let mut dims = Vec::new();
        for l in &DIMS[..nd] {
            let leader = network.as_ref().and_then(|n| col(format!("{n}.leader_p_{l}")));
            let xi = network
                .as_ref()
                .and_then(|n| col(format!("{n}.a{}_xi_p_{l}", a.network_index)));
            if let (Some(p), Some(h), Some(ld)) = (
                col(format!("{}.pos_{l}", a.instance)),
                col(format!("{}.h_p_{l}", a.instance)),
                leader,
            ) {
                dims.push((p, h, ld, xi));
            }
        }
        cols.push(AgentCols {
            dims,
            rho: col(format!("{}.rho", a.instance)),
        });
    }
    if cols.iter().all(|a| a.dims.is_empty()) {
        bail!(
            "{}: no formation agent with pos, h_p and the leader's position; \
             `plot RUN_A RUN_B` compares two study runs",
            path.display()
        );
    }
    let mut s = CompareSeries {
        label: label.to_owned(),
        t: Vec::new(),
        err: Vec::new(),
        ratio: Vec::new(),
    };
    let mut row: Vec<f64> = Vec::with_capacity(names.len());
    let mut rec = csv::ByteRecord::new();
    let mut last_kept = false;
    while rd.read_byte_record(&mut rec).map_err(|e| read_error(&path, e))? {
        last_kept = rec.len() == names.len();
        if !last_kept {
            continue;
        }
        row.clear();
        row.extend(rec.iter().map(|f| {
            std::str::from_utf8(f)
                .ok()
                .and_then(|f| f.trim().parse::<f64>().ok())
                .unwrap_or(f64::NAN)
        }));
        let (mut err, mut ratio) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
        for a in &cols {
            if a.dims.is_empty() {
                continue;
            }
            let mut e2 = 0.0;
            for &(p, h, ld, xi) in &a.dims {
                let c = row[p] - row[h] - row[ld];
                e2 += c * c;
                if let (Some(xi), Some(rho)) = (xi, a.rho) {
                    ratio = ratio.max((row[xi] / row[rho]).abs());
                }
            }
            err = err.max(e2.sqrt());
        }
        s.t.push(row[0]);
        s.err.push(err);
        s.ratio.push(ratio);
    }
    // The project's readers ignore an unterminated last line (README: results are never
    // lost): a run still writing may be read half-way through a row.
    if last_kept && rd.get_ref().last != Some(b'\n') {
        s.t.pop();
        s.err.pop();
        s.ratio.pop();
    }
    if s.t.is_empty() {
        bail!("{} has no data rows", path.display());
    }
    Ok(s)
}

/// The colours of run A and run B.
const RUN_COLORS: [RGBColor; 2] = [RGBColor(31, 119, 180), RGBColor(230, 110, 0)];

/// log10 of the positive values (others NaN, which the decimation drops).
fn log10(v: &[f64]) -> Vec<f64> {
    v.iter()
        .map(|&x| {
            if x > 0.0 && x.is_finite() {
                x.log10()
            } else {
                f64::NAN
            }
        })
        .collect()
}

/// Tick label of a log10 axis: the value itself (1e-3, 0.01, 100, 1e9).
fn log_tick(v: &f64) -> String {
    draw::tick(&10f64.powf(*v))
}

/// Draws the comparison into `out_dir/figures/compare_errors.{png,svg}`.
pub(crate) fn draw_compare(
    runs: &[CompareSeries; 2],
    windows: &[(f64, f64)],
    out_dir: &Path,
) -> Result<Figure> {
    super::register_fonts()?;
    let dir = out_dir.join("figures");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let title = format!(
        "{} vs {}: worst formation error and largest observer ratio",
        runs[0].label, runs[1].label
    );
    let mut files: Vec<PathBuf> = Vec::new();
    for fmt in [Format::Png, Format::Svg] {
        let path = dir.join(format!("{COMPARE_FIGURE}.{}", fmt.extension()));
        draw::set_segmented(fmt == Format::Png);
        let size = (1400, 900);
        match fmt {
            Format::Png => {
                let root = BitMapBackend::new(&path, size).into_drawing_area();
                draw_into(&root, runs, windows, &title)?;
                root.present().map_err(|e| anyhow!("writing the PNG: {e}"))?;
            }
            Format::Svg => {
                let mut svg = String::new();
                {
                    let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
                    draw_into(&root, runs, windows, &title)?;
                    root.present().map_err(|e| anyhow!("finishing the SVG: {e}"))?;
                }
                std::fs::write(&path, svg).with_context(|| format!("writing {}", path.display()))?;
            }
        }
        files.push(path);
    }
    Ok(Figure {
        name: COMPARE_FIGURE.to_owned(),
        title,
        files,
    })
}

fn draw_into<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    runs: &[CompareSeries; 2],
    windows: &[(f64, f64)],
    title: &str,
) -> Result<()> {
    root.fill(&WHITE).dr()?;
    let root = root.titled(title, font(20)).dr()?;
    let (plots, side) = root.split_horizontally(root.dim_in_pixel().0.saturating_sub(400));
    let panels = plots.split_evenly((2, 1));
    let t0 = runs.iter().map(|r| r.t[0]).fold(f64::INFINITY, f64::min);
    let t1 = runs
        .iter()
        .map(|r| *r.t.last().unwrap_or(&t0))
        .fold(f64::NEG_INFINITY, f64::max)
        .max(t0 + 1e-3);
    /// A panel: caption, y-axis description, which series.
    type PanelOf = (&'static str, &'static str, fn(&CompareSeries) -> &Vec<f64>);
    let series: [PanelOf; 2] = [
        (
            "worst formation error max_i |pos - h - zeta_0| (log scale)",
            "error [m]",
            |r| &r.err,
        ),
        (
            "largest observer ratio max |xi_p / rho| (log scale; claim: < 1)",
            "|xi_p / rho|",
            |r| &r.ratio,
        ),
    ];
    for (k, (caption, y_desc, pick)) in series.iter().enumerate() {
        let logs: Vec<Vec<f64>> = runs.iter().map(|r| log10(pick(r))).collect();
        let mut ext = draw::Extent::default();
        for l in &logs {
            ext.add_all(l);
        }
        if k == 1 {
            ext.add(0.0); // the claim's bound, ratio 1
        }
        let (lo, hi) = if ext.is_empty() {
            (-1.0, 1.0)
        } else {
            ext.padded(0.05)
        };
        let (lo, hi) = if hi - lo < 0.5 {
            (lo - 0.25, hi + 0.25)
        } else {
            (lo, hi)
        };
        let mut chart = ChartBuilder::on(&panels[k])
            .margin(8)
            .margin_right(18)
            .x_label_area_size(42)
            .y_label_area_size(72)
            .caption(*caption, font(17))
            .build_cartesian_2d(t0..t1, lo..hi)
            .dr()?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(*y_desc)
            .axis_desc_style(font(16))
            .label_style(font(14))
            .y_label_formatter(&log_tick)
            .light_line_style(RGBColor(238, 238, 238))
            .bold_line_style(RGBColor(205, 205, 205))
            .max_light_lines(2)
            .x_labels(10)
            .y_labels(8)
            .draw()
            .dr()?;
        for &(a, b) in windows {
            let (a, b) = (a.max(t0), b.min(t1));
            if a < b {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(a, lo), (b, hi)],
                        FAULT_SHADE.mix(0.16).filled(),
                    )))
                    .dr()?;
            }
        }
        if k == 1 && lo < 0.0 && 0.0 < hi {
            draw::line(&mut chart, &[(t0, 0.0), (t1, 0.0)], BLACK.stroke_width(1), true)?;
        }
        let n = draw::points_for(&chart);
        for (r, (run, l)) in runs.iter().zip(&logs).enumerate() {
            let pts = draw::decimate(&run.t, l, 0..run.t.len(), n);
            draw::line(&mut chart, &pts, RUN_COLORS[r].stroke_width(2), false)?;
        }
    }
    let mut legend: Vec<LegendEntry> = runs
        .iter()
        .zip(RUN_COLORS)
        .map(|(r, c)| LegendEntry::line(r.label.clone(), c, None))
        .collect();
    if !windows.is_empty() {
        legend.push(LegendEntry::shade("fault window", FAULT_SHADE.mix(0.3)));
    }
    legend.push(LegendEntry::dashed("ratio 1 (claim bound)", BLACK));
    draw::legend(&side, &legend)
}
