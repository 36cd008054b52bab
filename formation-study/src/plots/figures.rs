//! The figures: one function per figure, generic over the plotters backend (PNG, SVG).

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::data::{AgentSeries, RunData, DIMS};
use super::draw::*;
use super::PlotOptions;

/// Formation-error statistics start here (as in the metrics, docs/model.md#claims).
const FORMATION_FROM: f64 = 10.0;
/// Width of the legend strip on the right of each figure, px.
const LEGEND_W: u32 = 200;

/// The figures, in report order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Traj3d,
    Xy,
    ObsXz,
    ObsY,
    Transient,
    Formation,
    Focus,
    Links,
    Saturation,
}

pub(crate) const ALL: [Kind; 9] = [
    Kind::Traj3d,
    Kind::Xy,
    Kind::ObsXz,
    Kind::ObsY,
    Kind::Transient,
    Kind::Formation,
    Kind::Focus,
    Kind::Links,
    Kind::Saturation,
];

/// What a figure is drawn from.
pub(crate) struct Ctx<'a> {
    pub(crate) d: &'a RunData,
    pub(crate) opts: &'a PlotOptions,
    /// Index into `d.agents` of the focus agent (Fig. 9).
    pub(crate) focus: Option<usize>,
    /// Fault windows that overlap the run.
    pub(crate) windows: Vec<(f64, f64)>,
    /// Snapshot row indices with their nominal times.
    pub(crate) snaps: Vec<(f64, usize)>,
}

impl<'a> Ctx<'a> {
    pub(crate) fn new(d: &'a RunData, opts: &'a PlotOptions) -> Self {
        let focus = d.focus;
        let (t0, t1) = (d.t_first(), d.t_last());
        let windows = opts
            .fault_windows
            .iter()
            .copied()
            .filter(|&(a, b)| b > t0 && a < t1 && b > a)
            .collect();
        let snaps = opts
            .snapshot_times
            .iter()
            .filter_map(|&ts| d.index_at(ts).map(|i| (ts, i)))
            .collect();
        Ctx {
            d,
            opts,
            focus,
            windows,
            snaps,
        }
    }

    /// File stem, title and pixel size of a figure; None when the run lacks its data.
    pub(crate) fn spec(&self, k: Kind) -> Option<(String, String, (u32, u32))> {
        let d = self.d;
        let has_obs = d.agents.iter().any(|a| a.obs_err.iter().any(|e| !e.is_empty()));
        let (name, title, size): (String, String, (u32, u32)) = match k {
            Kind::Traj3d => (
                "fig3_trajectories_3d".into(),
                "Fig. 3 — Trajectories of the leader, UAVs and UGVs in XYZ".into(),
                (1500, 900),
            ),
            Kind::Xy => (
                "fig4_trajectories_xy".into(),
                "Fig. 4 — Trajectories in the XY plane, UAV convex hull at the snapshots".into(),
                (1700, self.xy_height(1700)),
            ),
            Kind::ObsXz => {
                if !has_obs {
                    return None;
                }
                (
                    "fig5_observer_errors_xz".into(),
                    if d.uavs().next().is_some() {
                        "Fig. 5 — Leader-state observation errors ζp − ζ0 in x and z, ±ρ(t)".into()
                    } else {
                        "Fig. 5 — Leader-state observation errors ζp − ζ0 in x, ±ρ(t)".into()
                    },
                    if d.uavs().next().is_some() {
                        (1600, 920)
                    } else {
                        (1600, 520)
                    },
                )
            }
            Kind::ObsY => {
                if !has_obs {
                    return None;
                }
                (
                    "fig6_observer_errors_y".into(),
                    "Fig. 6 — Leader-state observation errors ζp − ζ0 in y, ±ρ(t)".into(),
                    (1600, 520),
                )
            }
            Kind::Transient => {
                if !has_obs {
                    return None;
                }
                (
                    "fig7_observer_transient_xy".into(),
                    format!(
                        "Fig. 7 — Transient of the observation errors in x and y, first T = {} s",
                        tick(&self.opts.transient_t)
                    ),
                    (1600, 520),
                )
            }
            Kind::Formation => {
                if !d
                    .agents
                    .iter()
                    .any(|a| a.form_err_true.iter().any(|e| !e.is_empty()))
                {
                    return None;
                }
                let rows = if d.uavs().next().is_some() { 3 } else { 2 };
                (
                    "fig8_formation_errors".into(),
                    "Fig. 8 — Formation tracking errors pos − h − ζ0 of all agents".into(),
                    (1600, 120 + rows * 340),
                )
            }
            Kind::Focus => {
                let a = &d.agents[self.focus?];
                a.vppb[0].as_ref()?;
                (
                    format!("fig9_{}_formation_error_x", a.name),
                    format!(
                        "Fig. 9 — {} formation error εp,x with its variable boundary (−δ1ρε + q1, δ2ρε + q1)",
                        a.name.to_uppercase()
                    ),
                    (1800, 560),
                )
            }
            Kind::Links => {
                if d.weights.is_empty() {
                    return None;
                }
                (
                    "links_faulty_weights".into(),
                    "Faulty link weights a_ij^f(t), b_i^f(t) of the communication graph".into(),
                    (1400, 560),
                )
            }
            Kind::Saturation => {
                if !d.agents.iter().any(|a| a.sat.iter().any(|s| !s.is_empty())) {
                    return None;
                }
                let n = d.agents.len() as u32;
                (
                    "saturation_activity".into(),
                    "Input saturation activity per agent (|u − v| > 0) and its size".into(),
                    (1400, 150 + n * 42 + 330),
                )
            }
        };
        Some((name, title, size))
    }

    pub(crate) fn draw<DB: DrawingBackend>(
        &self,
        k: Kind,
        root: &DrawingArea<DB, Shift>,
        title: &str,
    ) -> Result<()> {
        root.fill(&WHITE).dr()?;
        let body = root.titled(title, font(24)).dr()?;
        let (w, _) = body.dim_in_pixel();
        let (main, leg) = body.split_horizontally(w.saturating_sub(LEGEND_W));
        match k {
            Kind::Traj3d => self.traj3d(&main, &leg),
            Kind::Xy => self.xy(&main, &leg),
            Kind::ObsXz => {
                let dims: &[usize] = if self.d.uavs().next().is_some() {
                    &[0, 2]
                } else {
                    &[0]
                };
                self.observer(&main, &leg, dims)
            }
            Kind::ObsY => self.observer(&main, &leg, &[1]),
            Kind::Transient => self.transient(&main, &leg),
            Kind::Formation => self.formation(&main, &leg),
            Kind::Focus => self.focus_fig(&main, &leg),
            Kind::Links => self.links(&main, &leg),
            Kind::Saturation => self.saturation(&main, &leg),
        }
    }

    // -----------------------------------------------------------------------------------
    // Shared pieces

    fn color(&self, k: usize) -> RGBColor {
        agent_color(k)
    }

    fn agent_marker(a: &AgentSeries) -> Marker {
        if a.is_uav {
            Marker::Diamond
        } else {
            Marker::Triangle
        }
    }

    fn has_leader(&self) -> bool {
        self.d.leader[0].is_some() && self.d.leader[1].is_some()
    }

    /// Legend entries of the leader and of every agent (having dimension `dim`, if given).
    fn agent_legend(&self, dim: Option<usize>, with_leader: bool, markers: bool) -> Vec<LegendEntry> {
        let mut v = Vec::new();
        if with_leader && self.has_leader() {
            v.push(LegendEntry::line(
                "leader ζ0",
                LEADER,
                markers.then_some(Marker::Circle),
            ));
        }
        for (k, a) in self.d.agents.iter().enumerate() {
            if dim.is_some_and(|d| d >= a.ndim()) {
                continue;
            }
            v.push(LegendEntry::line(
                a.name.clone(),
                self.color(k),
                markers.then_some(Self::agent_marker(a)),
            ));
        }
        v
    }

    fn fault_legend(&self, v: &mut Vec<LegendEntry>) {
        if !self.windows.is_empty() {
            v.push(LegendEntry::shade("fault window", FAULT_SHADE.mix(0.3)));
        }
    }

    fn time_range(&self) -> (f64, f64) {
        let (a, b) = (self.d.t_first(), self.d.t_last());
        if b > a {
            (a, b)
        } else {
            (a, a + 1.0)
        }
    }

    /// The zoom window on the faults (or the steady state after T if there are none).
    fn zoom_range(&self) -> ((f64, f64), String) {
        let (t0, t1) = self.time_range();
        if let (Some(a), Some(b)) = (
            self.windows.iter().map(|w| w.0).reduce(f64::min),
            self.windows.iter().map(|w| w.1).reduce(f64::max),
        ) {
            let pad = ((b - a) * 0.06).max(0.5);
            (
                ((a - pad).max(t0), (b + pad).min(t1)),
                "fault windows (zoom)".into(),
            )
        } else {
            let a = self.opts.transient_t.clamp(t0, t1);
            (
                (a, t1),
                format!("after T = {} s (zoom)", tick(&self.opts.transient_t)),
            )
        }
    }

    /// The ±ρ envelope(s) of agents having `dim`: one if all agents share ρ(t).
    fn envelopes(&self, dim: usize) -> Vec<(Option<usize>, &[f64])> {
        let agents: Vec<(usize, &AgentSeries)> = self
            .d
            .agents
            .iter()
            .enumerate()
            .filter(|(_, a)| dim < a.ndim() && !a.rho.is_empty())
            .collect();
        let Some(&(_, first)) = agents.first() else {
            return Vec::new();
        };
        let same = agents.iter().all(|(_, a)| {
            a.rho.len() == first.rho.len()
                && a.rho
                    .iter()
                    .zip(&first.rho)
                    .all(|(x, y)| (x - y).abs() <= 1e-12 * y.abs().max(1.0) || (x.is_nan() && y.is_nan()))
        });
        if same {
            vec![(None, first.rho.as_slice())]
        } else {
            agents.iter().map(|(k, a)| (Some(*k), a.rho.as_slice())).collect()
        }
    }

    // -----------------------------------------------------------------------------------
    // Fig. 3: 3-D trajectories

    fn traj3d<DB: DrawingBackend>(
        &self,
        main: &DrawingArea<DB, Shift>,
        leg: &DrawingArea<DB, Shift>,
    ) -> Result<()> {
        let (mut chart, z_span) = self.traj3d_axes(main)?;
        self.traj3d_paths(&mut chart)?;
        self.traj3d_snapshots(&mut chart, z_span)?;
        let mut entries = self.agent_legend(None, true, true);
        if !self.snaps.is_empty() {
            entries.push(LegendEntry::line(
                "formation at snapshot",
                RGBColor(90, 90, 90),
                None,
            ));
        }
        legend(leg, &entries)
    }

    /// The 3-D box around every trajectory, its axes and their labels; also the height
    /// of the box.
    fn traj3d_axes<'m, DB: DrawingBackend>(
        &self,
        main: &'m DrawingArea<DB, Shift>,
    ) -> Result<(Chart3d<'m, DB>, f64)> {
        let d = self.d;
        let (mut ex, mut ey, mut ez) = (Extent::default(), Extent::default(), Extent::default());
        ez.add(0.0);
        for a in &d.agents {
            ex.add_all(&a.pos[0]);
            ey.add_all(&a.pos[1]);
            if a.is_uav {
                ez.add_all(&a.pos[2]);
            }
        }
        for (e, l) in [&mut ex, &mut ey, &mut ez].into_iter().zip(&d.leader) {
            if let Some(l) = l {
                e.add_all(l);
            }
        }
        let (x0, x1) = ex.padded(0.03);
        let (y0, y1) = ey.padded(0.05);
        let (z0, z1) = ez.padded(0.05);
        let z0 = z0.min(0.0);
        // plotters' 3-D y axis is the vertical one: plot (x, z, y).
        let mut chart = ChartBuilder::on(main)
            .margin(30)
            .build_cartesian_3d(x0..x1, z0..z1, y0..y1)
            .dr()?;
        // A long x box (the leader travels along x), flatter y and z.
        let (w, h) = main.dim_in_pixel();
        let base = w.min(h) as f64 * 0.8;
        chart.set_3d_pixel_range(((base * 1.45) as i32, (base * 0.62) as i32, (base * 0.62) as i32));
        chart.with_projection(|mut p| {
            p.pitch = 0.38;
            p.yaw = 0.45;
            p.scale = 0.92;
            p.into_matrix()
        });
        chart
            .configure_axes()
            .light_grid_style(RGBColor(225, 225, 225))
            .bold_grid_style(RGBColor(200, 200, 200))
            .max_light_lines(2)
            .label_style(font(14))
            .x_formatter(&|v| tick(v))
            .y_formatter(&|v| tick(v))
            .z_formatter(&|v| tick(v))
            .draw()
            .dr()?;
        let axis = font(16);
        chart
            .draw_series([
                Text::new(
                    "x [m]",
                    ((x0 + x1) / 2.0, z0, y1 + (y1 - y0) * 0.22),
                    axis.clone(),
                ),
                Text::new(
                    "y [m]",
                    (x1 + (x1 - x0) * 0.03, z0, (y0 + y1) / 2.0),
                    axis.clone(),
                ),
                Text::new("z [m]", (x0, z1 + (z1 - z0) * 0.08, y1), axis.clone()),
            ])
            .dr()?;
        Ok((chart, z1 - z0))
    }

    fn traj3d_paths<DB: DrawingBackend>(&self, chart: &mut Chart3d<'_, DB>) -> Result<()> {
        let d = self.d;
        let idx = stride_indices(0..d.t.len(), 2000);
        if let (Some(lx), Some(ly)) = (&d.leader[0], &d.leader[1]) {
            let lz = d.leader[2].as_ref();
            let pts = idx
                .iter()
                .filter(|&&i| lx[i].is_finite() && ly[i].is_finite())
                .map(|&i| (lx[i], lz.map_or(0.0, |z| z[i]), ly[i]));
            chart
                .draw_series(polyline(pts.collect(), LEADER.stroke_width(3)))
                .dr()?;
        }
        for (k, a) in d.agents.iter().enumerate() {
            let pts = idx
                .iter()
                .filter(|&&i| a.pos[0][i].is_finite() && a.pos[1][i].is_finite() && z_of(a, i).is_finite())
                .map(|&i| (a.pos[0][i], z_of(a, i), a.pos[1][i]));
            chart
                .draw_series(polyline(pts.collect(), self.color(k).stroke_width(2)))
                .dr()?;
        }
        Ok(())
    }

    /// Formation polygons and markers at the snapshots, the time above the highest agent.
    fn traj3d_snapshots<DB: DrawingBackend>(&self, chart: &mut Chart3d<'_, DB>, z_span: f64) -> Result<()> {
        let d = self.d;
        let top_z = |i: usize| {
            d.agents
                .iter()
                .map(|a| z_of(a, i))
                .filter(|z| z.is_finite())
                .fold(d.leader[2].as_ref().map_or(0.0, |z| z[i]), f64::max)
        };
        for &(ts, i) in &self.snaps {
            for uav in [true, false] {
                let group: Vec<&AgentSeries> = d.agents.iter().filter(|a| a.is_uav == uav).collect();
                let pts: Vec<[f64; 2]> = group.iter().map(|a| [a.pos[0][i], a.pos[1][i]]).collect();
                let hull = convex_hull(&pts);
                if hull.len() >= 3 {
                    let z = group.iter().map(|a| z_of(a, i)).sum::<f64>() / group.len() as f64;
                    let mut ring: Vec<(f64, f64, f64)> = hull.iter().map(|p| (p[0], z, p[1])).collect();
                    ring.push(ring[0]);
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            ring,
                            RGBColor(90, 90, 90).stroke_width(1),
                        )))
                        .dr()?;
                }
            }
            if let (Some(lx), Some(ly)) = (&d.leader[0], &d.leader[1]) {
                let lz = d.leader[2].as_ref().map_or(0.0, |z| z[i]);
                chart
                    .draw_series(std::iter::once(marker(
                        (lx[i], lz, ly[i]),
                        Marker::Circle,
                        6,
                        LEADER,
                    )))
                    .dr()?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("t = {} s", tick(&ts)),
                        (lx[i], top_z(i) + z_span * 0.1, ly[i]),
                        font(15).pos(Pos::new(HPos::Center, VPos::Bottom)),
                    )))
                    .dr()?;
            }
            for (k, a) in d.agents.iter().enumerate() {
                let c = (a.pos[0][i], z_of(a, i), a.pos[1][i]);
                chart
                    .draw_series(std::iter::once(marker(
                        c,
                        Self::agent_marker(a),
                        6,
                        self.color(k),
                    )))
                    .dr()?;
                chart
                    .draw_series(std::iter::once(marker_outline(c, Self::agent_marker(a), 6)))
                    .dr()?;
            }
        }
        Ok(())
    }

    // -----------------------------------------------------------------------------------
    // Fig. 4: XY trajectories with the UAV hull

    /// XY extents of all trajectories, padded.
    fn xy_extent(&self) -> ((f64, f64), (f64, f64)) {
        let d = self.d;
        let (mut ex, mut ey) = (Extent::default(), Extent::default());
        for a in &d.agents {
            ex.add_all(&a.pos[0]);
            ey.add_all(&a.pos[1]);
        }
        if let (Some(lx), Some(ly)) = (&d.leader[0], &d.leader[1]) {
            ex.add_all(lx);
            ey.add_all(ly);
        }
        (ex.padded(0.03), ey.padded(0.08))
    }

    /// Figure height that fits the trajectories at equal scale in a `width` px figure.
    fn xy_height(&self, width: u32) -> u32 {
        let ((x0, x1), (y0, y1)) = self.xy_extent();
        let pw = width.saturating_sub(LEGEND_W) as f64 - 72.0 - 26.0;
        // plot height + title, x labels and margins
        let h = pw * (y1 - y0) / (x1 - x0) + 40.0 + 42.0 + 16.0;
        if h.is_finite() {
            (h as u32).clamp(520, 1100)
        } else {
            780
        }
    }

    fn xy<DB: DrawingBackend>(
        &self,
        main: &DrawingArea<DB, Shift>,
        leg: &DrawingArea<DB, Shift>,
    ) -> Result<()> {
        let d = self.d;
        let n = d.t.len();
        let idx = stride_indices(0..n, 2000);
        let ((x0, x1), (y0, y1)) = self.xy_extent();
        // Equal scale on both axes (the hull's shape matters), from the plot's pixel size.
        let (w, h) = main.dim_in_pixel();
        let (pw, ph) = (
            (w as f64 - 72.0 - 26.0).max(50.0),
            (h as f64 - 42.0 - 16.0).max(50.0),
        );
        let s = ((x1 - x0) / pw).max((y1 - y0) / ph);
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        let xr = (cx - s * pw / 2.0, cx + s * pw / 2.0);
        let yr = (cy - s * ph / 2.0, cy + s * ph / 2.0);
        let mut chart = panel(
            main,
            &PanelSpec {
                caption: "",
                x: xr,
                y: yr,
                x_desc: "x [m]",
                y_desc: "y [m]",
                fault_windows: &[],
            },
        )?;
        let hull_fill = RGBColor(70, 130, 200);
        let uav_pts = |i: usize| -> Vec<[f64; 2]> {
            d.uavs()
                .map(|a| [a.pos[0][i], a.pos[1][i]])
                .filter(|p| p[0].is_finite() && p[1].is_finite())
                .collect()
        };
        for &(_, i) in &self.snaps {
            let hull = convex_hull(&uav_pts(i));
            if hull.len() >= 3 {
                let poly: Vec<(f64, f64)> = hull.iter().map(|p| (p[0], p[1])).collect();
                chart
                    .draw_series(std::iter::once(Polygon::new(poly, hull_fill.mix(0.16).filled())))
                    .dr()?;
            }
        }
        let pts_of = |x: &[f64], y: &[f64]| -> Vec<(f64, f64)> {
            idx.iter()
                .map(|&i| (x[i], y[i]))
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect()
        };
        if let (Some(lx), Some(ly)) = (&d.leader[0], &d.leader[1]) {
            line(&mut chart, &pts_of(lx, ly), LEADER.stroke_width(3), false)?;
        }
        for (k, a) in d.agents.iter().enumerate() {
            line(
                &mut chart,
                &pts_of(&a.pos[0], &a.pos[1]),
                self.color(k).stroke_width(2),
                false,
            )?;
        }
        for &(ts, i) in &self.snaps {
            let hull = convex_hull(&uav_pts(i));
            if hull.len() >= 2 {
                let mut ring: Vec<(f64, f64)> = hull.iter().map(|p| (p[0], p[1])).collect();
                ring.push(ring[0]);
                line(&mut chart, &ring, hull_fill.stroke_width(1), true)?;
                let top = hull.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max);
                let cx = hull.iter().map(|p| p[0]).sum::<f64>() / hull.len() as f64;
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("t = {} s", tick(&ts)),
                        (cx, top + s * 10.0),
                        font(15).pos(Pos::new(HPos::Center, VPos::Bottom)),
                    )))
                    .dr()?;
            }
            if let (Some(lx), Some(ly)) = (&d.leader[0], &d.leader[1]) {
                chart
                    .draw_series(std::iter::once(marker((lx[i], ly[i]), Marker::Circle, 6, LEADER)))
                    .dr()?;
            }
            for (k, a) in d.agents.iter().enumerate() {
                let c = (a.pos[0][i], a.pos[1][i]);
                let m = Self::agent_marker(a);
                chart
                    .draw_series(std::iter::once(marker(c, m, 7, self.color(k))))
                    .dr()?;
                chart.draw_series(std::iter::once(marker_outline(c, m, 7))).dr()?;
            }
        }
        let mut entries = self.agent_legend(None, true, true);
        if !self.snaps.is_empty() {
            entries.push(LegendEntry::shade("UAV convex hull", hull_fill.mix(0.3)));
        }
        legend(leg, &entries)
    }

    // -----------------------------------------------------------------------------------
    // Figs. 5–7: observer errors

    /// One observer-error panel over `tr`; returns whether the envelope was off scale.
    fn obs_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        dim: usize,
        tr: (f64, f64),
        caption: &str,
    ) -> Result<()> {
        let d = self.d;
        let r = d.range(tr.0, tr.1);
        let mut err = Extent::default();
        for a in d.agents.iter().filter(|a| dim < a.ndim()) {
            if let Some(e) = a.obs_err.get(dim).filter(|e| !e.is_empty()) {
                err.add_all(&e[r.clone()]);
            }
        }
        let envs = self.envelopes(dim);
        let mut rho_min = f64::INFINITY;
        for (_, rho) in &envs {
            for &v in &rho[r.clone()] {
                if v.is_finite() {
                    rho_min = rho_min.min(v.abs());
                }
            }
        }
        let e_max = err.abs_max();
        // The envelope is drawn to scale when the errors are not much smaller than it, or
        // when they are at round-off level (then only the caption can show them); in
        // between the axis follows the errors and the caption says where ρ is.
        let roundoff = rho_min.is_finite() && e_max < 1e-9 * rho_min;
        let show_rho = rho_min.is_finite() && (e_max >= 0.2 * rho_min || roundoff);
        let ylim = if show_rho {
            1.12 * e_max.max(rho_min)
        } else {
            1.25 * e_max
        };
        let ylim = if ylim > 0.0 && ylim.is_finite() {
            ylim
        } else {
            rho_min.clamp(1e-6, 1.0)
        };
        let cap = if roundoff {
            format!("{caption}   (max |error| {} m: round-off)", tick(&e_max))
        } else if !show_rho && rho_min.is_finite() {
            format!("{caption}   (±ρ ≥ {} m, off scale)", tick(&rho_min))
        } else {
            caption.to_string()
        };
        let mut chart = panel(
            area,
            &PanelSpec {
                caption: &cap,
                x: tr,
                y: (-ylim, ylim),
                x_desc: "t [s]",
                y_desc: &format!("ζp,{0} − ζ0,{0} [m]", DIMS[dim]),
                fault_windows: &self.windows,
            },
        )?;
        let np = points_for(&chart);
        for (k, a) in d.agents.iter().enumerate().filter(|(_, a)| dim < a.ndim()) {
            if let Some(e) = a.obs_err.get(dim).filter(|e| !e.is_empty()) {
                line(
                    &mut chart,
                    &decimate(&d.t, e, r.clone(), np),
                    self.color(k).stroke_width(2),
                    false,
                )?;
            }
        }
        for (who, rho) in envs {
            let c = who.map_or(ENVELOPE, |k| self.color(k));
            let up = decimate(&d.t, rho, r.clone(), np);
            let lo: Vec<(f64, f64)> = up.iter().map(|&(t, v)| (t, -v)).collect();
            line(&mut chart, &up, c.stroke_width(2), true)?;
            line(&mut chart, &lo, c.stroke_width(2), true)?;
        }
        Ok(())
    }

    fn observer<DB: DrawingBackend>(
        &self,
        main: &DrawingArea<DB, Shift>,
        leg: &DrawingArea<DB, Shift>,
        dims: &[usize],
    ) -> Result<()> {
        let rows = main.split_evenly((dims.len(), 2));
        let (zoom, zoom_cap) = self.zoom_range();
        for (r, &dim) in dims.iter().enumerate() {
            let full = self.time_range();
            self.obs_panel(&rows[2 * r], dim, full, &format!("{}: whole run", DIMS[dim]))?;
            self.obs_panel(&rows[2 * r + 1], dim, zoom, &format!("{}: {zoom_cap}", DIMS[dim]))?;
        }
        let mut e = self.agent_legend(dims.iter().min().copied(), false, false);
        e.push(LegendEntry::dashed("±ρ(t)", ENVELOPE));
        self.fault_legend(&mut e);
        legend(leg, &e)
    }

    fn transient<DB: DrawingBackend>(
        &self,
        main: &DrawingArea<DB, Shift>,
        leg: &DrawingArea<DB, Shift>,
    ) -> Result<()> {
        let cols = main.split_evenly((1, 2));
        let (t0, t1) = self.time_range();
        // ρ(t) = ρ∞ csc(πt / 2T) on absolute time: the transient ends at t = T.
        let tr = (t0, self.opts.transient_t.min(t1).max(t0 + 1e-6));
        for (c, dim) in [0usize, 1].into_iter().enumerate() {
            self.obs_panel(
                &cols[c],
                dim,
                tr,
                &format!("{}: t ≤ {} s", DIMS[dim], tick(&tr.1)),
            )?;
        }
        let mut e = self.agent_legend(Some(1), false, false);
        e.push(LegendEntry::dashed("±ρ(t)", ENVELOPE));
        legend(leg, &e)
    }

    // -----------------------------------------------------------------------------------
    // Fig. 8: formation tracking errors

    fn formation<DB: DrawingBackend>(
        &self,
        main: &DrawingArea<DB, Shift>,
        leg: &DrawingArea<DB, Shift>,
    ) -> Result<()> {
        let d = self.d;
        let nd = if d.uavs().next().is_some() { 3 } else { 2 };
        let cells = main.split_evenly((nd, 2));
        let full = self.time_range();
        let late = (FORMATION_FROM.max(full.0), full.1);
        for dim in 0..nd {
            for (c, (tr, scale, unit, cap)) in [
                (full, 1.0, "m", format!("{}: whole run", DIMS[dim])),
                (
                    late,
                    1e3,
                    "mm",
                    format!("{}: t ≥ {} s", DIMS[dim], tick(&FORMATION_FROM)),
                ),
            ]
            .into_iter()
            .enumerate()
            {
                let area = &cells[2 * dim + c];
                if tr.1 <= tr.0 {
                    continue;
                }
                let r = d.range(tr.0, tr.1);
                let series: Vec<(usize, Vec<f64>)> = d
                    .agents
                    .iter()
                    .enumerate()
                    .filter(|(_, a)| dim < a.ndim() && !a.form_err_true[dim].is_empty())
                    .map(|(k, a)| (k, a.form_err_true[dim].iter().map(|v| v * scale).collect()))
                    .collect();
                let mut ext = Extent::default();
                for (_, s) in &series {
                    ext.add_all(&s[r.clone()]);
                }
                let mut chart = panel(
                    area,
                    &PanelSpec {
                        caption: &cap,
                        x: tr,
                        // Round-off (1e-10 mm) shows as a flat zero, not as noise.
                        y: if c == 1 && ext.abs_max() < 1e-3 {
                            (-1e-3, 1e-3)
                        } else {
                            ext.padded(0.08)
                        },
                        x_desc: "t [s]",
                        y_desc: &format!("{} error [{unit}]", DIMS[dim]),
                        fault_windows: &self.windows,
                    },
                )?;
                let np = points_for(&chart);
                for (k, s) in &series {
                    line(
                        &mut chart,
                        &decimate(&d.t, s, r.clone(), np),
                        self.color(*k).stroke_width(2),
                        false,
                    )?;
                }
            }
        }
        let mut e = self.agent_legend(None, false, false);
        self.fault_legend(&mut e);
        legend(leg, &e)
    }

    // -----------------------------------------------------------------------------------
    // Fig. 9: the focus agent's x error and its variable boundary

    fn focus_fig<DB: DrawingBackend>(
        &self,
        main: &DrawingArea<DB, Shift>,
        leg: &DrawingArea<DB, Shift>,
    ) -> Result<()> {
        let d = self.d;
        let Some(k) = self.focus else { return Ok(()) };
        let a = &d.agents[k];
        let Some([fe, lo, hi]) = &a.vppb[0] else {
            return Ok(());
        };
        let cols = main.split_evenly((1, 3));
        let full = self.time_range();
        let steady = (self.opts.transient_t.clamp(full.0, full.1), full.1);
        let bound_c = ENVELOPE;
        let t_s = tick(&self.opts.transient_t);
        let late = (FORMATION_FROM.clamp(full.0, full.1), full.1);
        for (c, tr) in [full, steady, late].into_iter().enumerate() {
            if tr.1 <= tr.0 {
                continue;
            }
            let r = d.range(tr.0, tr.1);
            let mut ee = Extent::default();
            ee.add_all(&fe[r.clone()]);
            let mut eb = Extent::default();
            eb.add_all(&lo[r.clone()]);
            eb.add_all(&hi[r.clone()]);
            let (y, cap, scale, unit) = match c {
                // The boundary starts near ±ρε(t_s) ≈ 1e3 m: follow the error.
                0 => {
                    let m = ee.abs_max().max(1e-9);
                    (
                        (-1.3 * m, 1.3 * m),
                        "whole run (boundary clipped)".to_string(),
                        1.0,
                        "m",
                    )
                }
                1 => {
                    let mut both = eb;
                    both.add(ee.lo);
                    both.add(ee.hi);
                    (
                        both.padded(0.08),
                        format!("t ≥ T = {t_s} s, with the boundary"),
                        1.0,
                        "m",
                    )
                }
                _ => {
                    let m = ee.abs_max().max(1e-12) * 1e3;
                    (
                        (-1.3 * m, 1.3 * m),
                        format!("t ≥ {} s, error in mm", tick(&FORMATION_FROM)),
                        1e3,
                        "mm",
                    )
                }
            };
            let mut chart = panel(
                &cols[c],
                &PanelSpec {
                    caption: &cap,
                    x: tr,
                    y,
                    x_desc: "t [s]",
                    y_desc: &format!("εp,x [{unit}]"),
                    fault_windows: &self.windows,
                },
            )?;
            let np = points_for(&chart);
            let scaled = |v: &[f64]| -> Vec<(f64, f64)> {
                decimate(&d.t, v, r.clone(), np)
                    .into_iter()
                    .map(|(t, y)| (t, y * scale))
                    .collect()
            };
            line(&mut chart, &scaled(lo), bound_c.stroke_width(2), true)?;
            line(&mut chart, &scaled(hi), bound_c.stroke_width(2), true)?;
            line(&mut chart, &scaled(fe), self.color(k).stroke_width(2), false)?;
        }
        let mut e = vec![
            LegendEntry::line(format!("{} εp,x", a.name), self.color(k), None),
            LegendEntry::dashed("−δ1ρε + q1, δ2ρε + q1", bound_c),
        ];
        self.fault_legend(&mut e);
        legend(leg, &e)
    }

    // -----------------------------------------------------------------------------------
    // Link weights

    fn links<DB: DrawingBackend>(
        &self,
        main: &DrawingArea<DB, Shift>,
        leg: &DrawingArea<DB, Shift>,
    ) -> Result<()> {
        let d = self.d;
        let full = self.time_range();
        let r = 0..d.t.len();
        let mut ext = Extent::default();
        for w in &d.weights {
            ext.add_all(&w.values);
        }
        let mut chart = panel(
            main,
            &PanelSpec {
                caption: "",
                x: full,
                y: ext.padded(0.08),
                x_desc: "t [s]",
                y_desc: "weight [-]",
                fault_windows: &self.windows,
            },
        )?;
        let np = points_for(&chart);
        let varies = |v: &[f64]| {
            let mut e = Extent::default();
            e.add_all(v);
            !e.is_empty() && e.hi - e.lo > 1e-12
        };
        let mut entries = Vec::new();
        let mut constant = Vec::new();
        let mut palette = 0;
        for w in &d.weights {
            if !varies(&w.values) {
                constant.push(w);
                continue;
            }
            let color =
                w.to.and_then(|i| d.agents.iter().position(|a| a.index == i))
                    .map(|k| self.color(k))
                    .unwrap_or_else(|| {
                        palette += 1;
                        agent_color(20 + palette)
                    });
            line(
                &mut chart,
                &decimate(&d.t, &w.values, r.clone(), np),
                color.stroke_width(2),
                false,
            )?;
            entries.push(LegendEntry::line(w.label.clone(), color, None));
        }
        let grey = RGBColor(150, 150, 150);
        for w in &constant {
            line(
                &mut chart,
                &decimate(&d.t, &w.values, r.clone(), np),
                grey.stroke_width(1),
                false,
            )?;
        }
        if !constant.is_empty() {
            let values: Vec<String> = {
                let mut v: Vec<String> = constant
                    .iter()
                    .filter_map(|w| w.values.first())
                    .map(tick)
                    .collect();
                v.dedup();
                v
            };
            entries.push(LegendEntry::line(
                format!("{} constant (= {})", constant.len(), values.join(", ")),
                grey,
                None,
            ));
        }
        self.fault_legend(&mut entries);
        legend(leg, &entries)
    }

    // -----------------------------------------------------------------------------------
    // Saturation activity

    fn saturation<DB: DrawingBackend>(
        &self,
        main: &DrawingArea<DB, Shift>,
        leg: &DrawingArea<DB, Shift>,
    ) -> Result<()> {
        let (_, h) = main.dim_in_pixel();
        let (top, bottom) = main.split_vertically(h.saturating_sub(330));
        self.saturation_strip(&top)?;
        self.saturation_size(&bottom)?;
        let mut e = self.agent_legend(None, false, false);
        self.fault_legend(&mut e);
        legend(leg, &e)
    }

    /// One row per agent, a band per channel where |u − v| > 0, and the fraction of the
    /// run each channel saturates.
    fn saturation_strip<DB: DrawingBackend>(&self, top: &DrawingArea<DB, Shift>) -> Result<()> {
        let d = self.d;
        let n = d.agents.len();
        let full = self.time_range();
        let mut chart = ChartBuilder::on(top)
            .caption(
                "active saturation (bands: x, y, z channel; % of the run on the right)",
                font(17),
            )
            .margin(8)
            .x_label_area_size(42)
            .y_label_area_size(72)
            .right_y_label_area_size(150)
            .build_cartesian_2d(full.0..full.1, 0.0..n as f64)
            .dr()?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .axis_desc_style(font(15))
            .label_style(font(14))
            .x_label_formatter(&tick)
            .y_label_formatter(&|_| String::new())
            .disable_y_mesh()
            .max_light_lines(2)
            .light_line_style(RGBColor(238, 238, 238))
            .bold_line_style(RGBColor(205, 205, 205))
            .draw()
            .dr()?;
        for &(a, b) in &self.windows {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(a.max(full.0), 0.0), (b.min(full.1), n as f64)],
                    FAULT_SHADE.mix(0.16).filled(),
                )))
                .dr()?;
        }
        let pw = chart.plotting_area().dim_in_pixel().0.max(1) as f64;
        let px = (full.1 - full.0) / pw;
        for (k, a) in d.agents.iter().enumerate() {
            let row = (n - 1 - k) as f64;
            let nd = a.ndim();
            let mut fracs = Vec::new();
            for dim in 0..nd {
                let s = &a.sat[dim];
                if s.is_empty() {
                    fracs.push(None);
                    continue;
                }
                let active = |i: usize| s[i] > 1e-12;
                let cnt = (0..s.len()).filter(|&i| active(i)).count();
                fracs.push(Some(cnt as f64 / s.len().max(1) as f64));
                let runs = activity_runs(&d.t, s.len(), active, px);
                let band = 0.8 / nd as f64;
                let y0 = row + 0.9 - (dim + 1) as f64 * band;
                let alpha = [1.0, 0.65, 0.4][dim.min(2)];
                let c = self.color(k).mix(alpha);
                chart
                    .draw_series(runs.iter().map(|&(ta, tb)| {
                        Rectangle::new([(ta, y0 + 0.02), (tb.max(ta + px), y0 + band - 0.02)], c.filled())
                    }))
                    .dr()?;
            }
            let label_style = font(14).pos(Pos::new(HPos::Right, VPos::Center));
            chart
                .draw_series(std::iter::once(Text::new(
                    a.name.clone(),
                    (full.0 - 10.0 * px, row + 0.5),
                    label_style,
                )))
                .dr()?;
            let txt: Vec<String> = fracs
                .iter()
                .enumerate()
                .map(|(dim, f)| match f {
                    Some(f) => format!("{} {:.1}%", DIMS[dim], 100.0 * f),
                    None => format!("{} n/a", DIMS[dim]),
                })
                .collect();
            chart
                .draw_series(std::iter::once(Text::new(
                    txt.join("  "),
                    (full.1 + 8.0 * px, row + 0.5),
                    font(13).pos(Pos::new(HPos::Left, VPos::Center)),
                )))
                .dr()?;
            if k + 1 < n {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(full.0, row), (full.1, row)],
                        RGBColor(220, 220, 220).stroke_width(1),
                    )))
                    .dr()?;
            }
        }
        Ok(())
    }

    /// |u − v| per agent (Euclidean over the channels).
    fn saturation_size<DB: DrawingBackend>(&self, bottom: &DrawingArea<DB, Shift>) -> Result<()> {
        let d = self.d;
        let full = self.time_range();
        let norms: Vec<(usize, Vec<f64>)> = d
            .agents
            .iter()
            .enumerate()
            .filter(|(_, a)| a.sat.iter().all(|s| !s.is_empty()))
            .map(|(k, a)| {
                let v = (0..d.t.len())
                    .map(|i| a.sat.iter().map(|s| s[i] * s[i]).sum::<f64>().sqrt())
                    .collect();
                (k, v)
            })
            .collect();
        let r = d.range(full.0 + 0.1, full.1);
        let mut ext = Extent::default();
        ext.add(0.0);
        for (_, v) in &norms {
            ext.add_all(&v[r.clone()]);
        }
        let (_, yhi) = ext.padded(0.05);
        // Same plot width as the strip above (its right label area holds the percentages).
        let bottom = bottom.margin(0, 0, 0, 140);
        let mut chart = panel(
            &bottom,
            &PanelSpec {
                caption: "|u − v| (after the first 0.1 s)",
                x: full,
                y: (0.0, yhi),
                x_desc: "t [s]",
                y_desc: "|u − v| [m/s²]",
                fault_windows: &self.windows,
            },
        )?;
        let np = points_for(&chart);
        for (k, v) in &norms {
            line(
                &mut chart,
                &decimate(&d.t, v, 0..d.t.len(), np),
                self.color(*k).stroke_width(2),
                false,
            )?;
        }
        Ok(())
    }
}

/// The vertical position of an agent in the 3-D figure: a UGV drives on the ground.
fn z_of(a: &AgentSeries, i: usize) -> f64 {
    if a.is_uav {
        a.pos[2][i]
    } else {
        0.0
    }
}

/// Time spans `[start, end]` where `active` holds over the first `len` points, merged when
/// closer than `px` (a pixel: the gap would not show).
fn activity_runs(t: &[f64], len: usize, active: impl Fn(usize) -> bool, px: f64) -> Vec<(f64, f64)> {
    let mut runs: Vec<(f64, f64)> = Vec::new();
    let mut i = 0;
    while i < len {
        if !active(i) {
            i += 1;
            continue;
        }
        let start = i;
        while i < len && active(i) {
            i += 1;
        }
        let (ta, tb) = (t[start], t[i.min(len - 1)]);
        match runs.last_mut() {
            Some(last) if ta - last.1 < px => last.1 = tb,
            _ => runs.push((ta, tb)),
        }
    }
    runs
}

/// Convex hull of the finite points, counter-clockwise, without collinear points: the
/// metrics' hull (`crate::metrics::hull`), so that the figures draw the hull the claims use.
pub(crate) fn convex_hull(pts: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p: Vec<[f64; 2]> = pts
        .iter()
        .copied()
        .filter(|q| q[0].is_finite() && q[1].is_finite())
        .collect();
    let mut h = Vec::with_capacity(2 * p.len() + 2);
    crate::metrics::hull::convex_hull_into(&mut p, &mut h);
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_square_with_inner_point() {
        let h = convex_hull(&[
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 0.5],
            [0.5, 0.0],
        ]);
        assert_eq!(h.len(), 4);
        assert!(!h.contains(&[0.5, 0.5]));
    }
}
