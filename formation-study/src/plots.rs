//! Figures of a run (the paper's Figs. 3–9, plus link weights and saturation activity),
//! drawn in Rust with `plotters` as PNG and SVG into `RUN_DIR/figures/`.
//!
//! [`render`] streams `RUN_DIR/results.csv` once, keeping only the derived series the
//! figures draw (positions, ζp − ζ0, pos − h − ζ0, |u − v|, ρ, the focus agent's boundary,
//! the network's link weights), then draws every figure whose columns are present, the
//! figures in parallel on up to four threads. Long series are min/max-decimated to about two
//! points per pixel column (at most 2000 per series), so peaks survive and the cost does not
//! grow with the run length beyond the one read of the file.
//!
//! # Figures (file stems in `RUN_DIR/figures/`, each as `.png` and `.svg`)
//! | stem | paper | content |
//! |---|---|---|
//! | `fig3_trajectories_3d` | Fig. 3 | 3-D trajectories, markers and formation polygons at the snapshot times |
//! | `fig4_trajectories_xy` | Fig. 4 | XY trajectories (equal axes), UAV convex hull shaded at each snapshot |
//! | `fig5_observer_errors_xz` | Fig. 5 | ζp − ζ0 in x and z with ±ρ(t): whole run, and zoomed on the fault windows |
//! | `fig6_observer_errors_y` | Fig. 6 | the same in y |
//! | `fig7_observer_transient_xy` | Fig. 7 | ζp − ζ0 in x and y over t ≤ T with ±ρ(t) |
//! | `fig8_formation_errors` | Fig. 8 | pos − h − ζ0 per dimension: whole run (m), t ≥ 10 s (mm) |
//! | `fig9_<agent>_formation_error_x` | Fig. 9 | the focus agent's `form_err_x` with `vppb_lo_x`, `vppb_hi_x` |
//! | `links_faulty_weights` | — | the network's `w_<j>_<i>`, `b_<i>` over time |
//! | `saturation_activity` | — | per agent and channel, when \|u − v\| > 1e-12, and \|u − v\| |
//!
//! Axis ranges follow the errors, not the performance functions: ρ(t_s) is ~300 m and
//! ρε(t_s) ~1000 m at t_s = 1 ms, so the envelopes enter from the top of the axis, and a
//! zoom panel whose errors are far inside ±ρ says in its caption where ρ is instead.
//!
//! # Columns
//! The agents are those the run's metrics measured, found by the same rules
//! ([`crate::study::agents_from_columns`] on the header of `results.csv` and the connections
//! of `RUN_DIR/scenario.toml`): instances with `pos_x` and `form_err_x` columns (UAVs also
//! have `pos_z`), the network being the instance with `leader_p_x`, an agent's network index
//! coming from the connection `N.a<i>_xi_p_x -> A.xi_p_x`. A plain co-simulation (cosim's
//! report as `metrics.json`) has no study figures. Agents are ordered UAVs first, then
//! UGVs, each by network index; the k-th agent has the same colour in every figure, the
//! leader is black. Markers follow the paper: leader circle, UAV diamond, UGV triangle.
//!
//! The report ([`crate::report`]) is built on these figures, so this module does not use
//! it; [`plot_run`] is only the command line's name for [`crate::report::render_run`].
//!
//! # Text
//! PNG text is rasterised with `ab_glyph` from DejaVu Sans embedded in the binary (the
//! `dejavu` crate), so no system font, fontconfig or freetype is needed. SVG text names the
//! `sans-serif` family and is laid out with the same font metrics.

pub(crate) mod compare;
mod data;
mod draw;
mod figures;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, Once};

use anyhow::{anyhow, bail, Context, Result};
use cosim::Scenario;
use plotters::prelude::*;

use crate::metrics::{MetricsFile, MetricsReport};

/// The command line's name for two runs side by side (`plot RUN_A RUN_B`).
pub use crate::report::render_compare as plot_compare;
/// The command line's name for drawing a run's figures and writing its report; the report
/// is built on the figures, so the function lives there.
pub use crate::report::render_run as plot_run;

/// Image format of a figure file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    Png,
    Svg,
}

impl Format {
    /// File extension, without the dot.
    pub(crate) fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
        }
    }
}

/// What to draw. [`Default`] gives the paper's values.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotOptions {
    /// Formats to write, each figure once per format.
    pub formats: Vec<Format>,
    /// Times of the formation snapshots in Figs. 3–4, s (paper: 10, 20, 30).
    pub snapshot_times: Vec<f64>,
    /// Convergence time T of ρ(t): the span of Fig. 7 and the start of the steady-state
    /// panel of Fig. 9, s (paper: 5).
    pub transient_t: f64,
    /// Fault windows `[start, end)`, s, shaded in the time plots and zoomed on in Figs. 5–6
    /// (paper: [10, 15) and [20, 25)).
    pub fault_windows: Vec<(f64, f64)>,
    /// Agent of Fig. 9 (paper: `uav4`); `None` skips Fig. 9. A name that is not in the run
    /// falls back to the first UAV.
    pub focus_agent: Option<String>,
}

impl Default for PlotOptions {
    fn default() -> Self {
        PlotOptions {
            formats: vec![Format::Png, Format::Svg],
            snapshot_times: vec![10.0, 20.0, 30.0],
            transient_t: 5.0,
            fault_windows: vec![(10.0, 15.0), (20.0, 25.0)],
            focus_agent: Some("uav4".to_string()),
        }
    }
}

impl PlotOptions {
    /// The defaults, with the fault windows of the run when `RUN_DIR/metrics.json` lists
    /// them (`fault_windows`, as the metrics found them in the scenario).
    pub fn for_run(run_dir: &Path) -> Self {
        match MetricsFile::read(run_dir) {
            Ok(Some(MetricsFile::Study(m))) => PlotOptions::for_metrics(Some(&m)),
            _ => PlotOptions::default(),
        }
    }

    /// The defaults, with the fault windows of the metrics when there are any metrics: the
    /// network's (`fault_windows`), then the actuator windows of `fault_metrics` that are
    /// not among them.
    pub(crate) fn for_metrics(metrics: Option<&MetricsReport>) -> Self {
        let mut o = PlotOptions::default();
        if let Some(m) = metrics {
            o.fault_windows.clone_from(&m.fault_windows);
            for f in &m.fault_metrics {
                if !o.fault_windows.contains(&(f.start_s, f.end_s)) {
                    o.fault_windows.push((f.start_s, f.end_s));
                }
            }
        }
        o
    }
}

/// The error message for a run folder without formation agents.
pub(crate) fn plain_run_message(run_dir: &Path) -> String {
    format!(
        "{} is a plain co-simulation run without formation agents; there are no study figures",
        run_dir.display()
    )
}

/// `RUN_DIR/scenario.toml` (the effective scenario the run wrote), `None` when there is
/// none. A file that does not read is logged and taken as absent: the figures and the
/// report still come from `results.csv` and `metrics.json`.
pub(crate) fn run_scenario_file(run_dir: &Path) -> Option<Scenario> {
    let path = run_dir.join("scenario.toml");
    if !path.exists() {
        return None;
    }
    crate::study::scenario_from_file(&path)
        .map_err(|e| log::warn!("{} is not a readable scenario: {e:#}", path.display()))
        .ok()
}

/// One figure as written.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File stem (`fig4_trajectories_xy`).
    pub name: String,
    /// Human title (also drawn on the figure).
    pub title: String,
    /// The files written, one per requested format, in [`PlotOptions::formats`] order.
    pub files: Vec<PathBuf>,
}

static FONTS: Once = Once::new();
static FONT_ERR: Mutex<Option<String>> = Mutex::new(None);

/// Registers the embedded DejaVu Sans for the families plotters asks for.
fn register_fonts() -> Result<()> {
    FONTS.call_once(|| {
        for family in [draw::FONT, "serif", "monospace"] {
            if plotters::style::register_font(family, FontStyle::Normal, dejavu::sans::regular()).is_err() {
                *FONT_ERR.lock().unwrap_or_else(|e| e.into_inner()) =
                    Some(format!("the embedded font could not be loaded for {family}"));
            }
        }
    });
    match FONT_ERR.lock().unwrap_or_else(|e| e.into_inner()).as_ref() {
        Some(e) => bail!("{e}"),
        None => Ok(()),
    }
}

/// Reads `RUN_DIR/results.csv` (streamed; only the needed columns are kept) and writes the
/// figures into `RUN_DIR/figures/`. Figures whose columns are absent are skipped (logged);
/// the others are returned in report order. A plain co-simulation's run folder is an
/// error: it has no study figures.
pub fn render(run_dir: &Path, opts: &PlotOptions) -> Result<Vec<Figure>> {
    if let Ok(Some(MetricsFile::Plain)) = MetricsFile::read(run_dir) {
        bail!("{}", plain_run_message(run_dir));
    }
    render_study(run_dir, opts)
}

/// [`render`] of a run folder known to be a study's ([`crate::report::render_run`] has
/// read its `metrics.json` already).
pub(crate) fn render_study(run_dir: &Path, opts: &PlotOptions) -> Result<Vec<Figure>> {
    register_fonts()?;
    let connections = run_scenario_file(run_dir).map_or_else(Vec::new, |sc| sc.connections);
    let d = data::read_run(run_dir, &connections, opts.focus_agent.as_deref())?;
    if d.t.is_empty() {
        bail!("{} has no data rows", run_dir.join("results.csv").display());
    }
    if d.bad_rows > 0 {
        log::warn!("results.csv: skipped {} malformed rows", d.bad_rows);
    }
    let ctx = figures::Ctx::new(&d, opts);
    let out_dir = run_dir.join("figures");
    std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;

    let specs: Vec<(figures::Kind, String, String, (u32, u32))> = figures::ALL
        .iter()
        .filter_map(|&k| {
            let s = ctx.spec(k);
            if s.is_none() {
                log::info!("figure {k:?} skipped: its columns are not in results.csv");
            }
            s.map(|(n, t, sz)| (k, n, t, sz))
        })
        .collect();
    let tasks: Vec<(usize, Format)> = (0..specs.len())
        .flat_map(|i| opts.formats.iter().map(move |&f| (i, f)))
        .collect();
    let next = AtomicUsize::new(0);
    let errors: Mutex<Vec<anyhow::Error>> = Mutex::new(Vec::new());
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 4)
        .min(tasks.len().max(1));
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let t = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(i, fmt)) = tasks.get(t) else { break };
                let (kind, name, title, size) = &specs[i];
                let path = out_dir.join(format!("{name}.{}", fmt.extension()));
                let r = draw_one(&ctx, *kind, title, *size, fmt, &path)
                    .with_context(|| format!("drawing {}", path.display()));
                if let Err(e) = r {
                    errors.lock().unwrap_or_else(|e| e.into_inner()).push(e);
                }
            });
        }
    });
    if let Some(e) = errors
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .next()
    {
        return Err(e);
    }
    Ok(specs
        .into_iter()
        .map(|(_, name, title, _)| Figure {
            files: opts
                .formats
                .iter()
                .map(|f| out_dir.join(format!("{name}.{}", f.extension())))
                .collect(),
            name,
            title,
        })
        .collect())
}

fn draw_one(
    ctx: &figures::Ctx<'_>,
    kind: figures::Kind,
    title: &str,
    size: (u32, u32),
    fmt: Format,
    path: &Path,
) -> Result<()> {
    draw::set_segmented(fmt == Format::Png);
    match fmt {
        Format::Png => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            ctx.draw(kind, &root, title)?;
            root.present().map_err(|e| anyhow!("writing the PNG: {e}"))?;
        }
        Format::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
                ctx.draw(kind, &root, title)?;
                root.present().map_err(|e| anyhow!("finishing the SVG: {e}"))?;
            }
            // Round joins: min/max-decimated data turns sharply, and miter joins spike.
            let svg = svg.replace(
                "<polyline fill=\"none\"",
                "<polyline fill=\"none\" stroke-linejoin=\"round\" stroke-linecap=\"round\"",
            );
            std::fs::write(path, svg)?;
        }
    }
    Ok(())
}
