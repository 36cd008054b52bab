//! The report as a printed table ([`MetricsReport::summary`]): metric, value, threshold and
//! verdict, then the per-agent lists, the fault windows and the diagnostics.

use std::fmt::Write as _;

use super::{Claim, FaultSource, MetricsReport, HULL_KEYS};

fn fmt_opt(v: Option<f64>, scale: f64, prec: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{:.*}", prec, x * scale),
        Some(x) => format!("{x}"),
        None => "n/a".to_string(),
    }
}

/// The rows of [`MetricsReport::summary`]'s table.
struct SummaryTable<'s>(&'s mut String);

impl SummaryTable<'_> {
    fn row(&mut self, name: &str, value: String, threshold: &str, result: &str) {
        let _ = writeln!(self.0, "{name:<40} {value:>14} {threshold:>12}  {result}");
    }

    /// A row without a threshold or verdict.
    fn info(&mut self, name: &str, value: String) {
        self.row(name, value, "", "");
    }
}

fn verdict(c: Option<&Claim>) -> &'static str {
    match c {
        Some(c) if !c.evaluated => "n/a",
        Some(c) if c.pass => "PASS",
        Some(_) => "FAIL",
        None => "",
    }
}

impl MetricsReport {
    /// A compact human-readable table: metric, value, threshold, pass/fail.
    pub(crate) fn summary(&self) -> String {
        let mut s = String::new();
        let status = if self.complete {
            "complete".to_string()
        } else {
            format!(
                "INCOMPLETE: {}",
                self.reason.as_deref().unwrap_or("no reason given")
            )
        };
        let _ = writeln!(
            s,
            "run {status}; t_end {} s, wall {:.3} s, real-time factor {}",
            self.t_end_reached,
            self.wall_time_s,
            fmt_opt(self.real_time_factor, 1.0, 1)
        );
        let _ = writeln!(s, "{:<40} {:>14} {:>12}  result", "metric", "value", "threshold");
        let _ = writeln!(s, "{}", "-".repeat(76));
        let mut t = SummaryTable(&mut s);
        self.summary_observer_and_formation(&mut t);
        self.summary_hull(&mut t);
        self.summary_actuators(&mut t);
        let _ = writeln!(s, "{}", "-".repeat(76));
        self.summary_per_agent(&mut s);
        self.summary_faults(&mut s);
        self.summary_diagnostics(&mut s);
        s
    }

    /// One paragraph per fault window (docs/model.md#fault-metrics).
    fn summary_faults(&self, s: &mut String) {
        if self.fault_metrics.is_empty() {
            return;
        }
        let _ = writeln!(
            s,
            "fault windows: peaks in the window / in the 5 s after, recovery (error below the \
             scenario's tolerance for 1 s; as before, below max(2 x RMS of the 5 s before, 1 mm))"
        );
        for m in &self.fault_metrics {
            let what = match m.source {
                FaultSource::Network => format!("network, {} fault(s)", m.faults.len()),
                FaultSource::Actuator => format!("actuator {}", m.agent.as_deref().unwrap_or("?")),
            };
            let _ = writeln!(s, "  [{}, {}) s {what}", m.start_s, m.end_s);
            let _ = writeln!(
                s,
                "    formation peak {} / {} mm, observer |xi_p/rho| peak {} / {}, objective |zeta_p - zeta_0|/rho peak {} / {}",
                fmt_opt(m.formation_peak_in_m, 1e3, 3),
                fmt_opt(m.formation_peak_after_m, 1e3, 3),
                fmt_opt(m.observer_ratio_peak_in, 1.0, 4),
                fmt_opt(m.observer_ratio_peak_after, 1.0, 4),
                fmt_opt(m.objective_ratio_peak_in, 1.0, 4),
                fmt_opt(m.objective_ratio_peak_after, 1.0, 4)
            );
            let lost = match (m.performance_lost_at_s, &m.performance_lost_by) {
                (Some(t), Some(by)) => format!(
                    "LOST at {t} s ({by}); clamp points {}, VPPB violations {}",
                    m.observer_clamp_points, m.vppb_violations
                ),
                _ => "kept".to_string(),
            };
            let reinit = m
                .rho_reinits
                .map_or(String::new(), |n| format!(", rho re-initialised {n} times"));
            let _ = writeln!(s, "    prescribed performance {lost}{reinit}");
            if !m.cut_off.is_empty() {
                let list: Vec<String> = m
                    .cut_off
                    .iter()
                    .map(|c| {
                        format!(
                            "{} ({}) {} s",
                            c.agent,
                            c.dims.join(", "),
                            cosim::scenario::shortest(c.duration_s)
                        )
                    })
                    .collect();
                let may = if m.cut_off_worst_case { " (at worst)" } else { "" };
                let _ = writeln!(s, "    cut off from the leader{may}: {}", list.join(", "));
            }
            let to_tolerance = match (
                m.recovery_tolerance_m,
                m.recovery_time_to_tolerance_s,
                &m.not_recovered_within_tolerance_reason,
            ) {
                (Some(tol), Some(r), _) => format!("below {:.3} mm: {r:.3} s after the window", tol * 1e3),
                (Some(tol), None, Some(why)) => format!("below {:.3} mm: NOT RECOVERED: {why}", tol * 1e3),
                _ => "below a tolerance: n/a (metrics.json from before it)".to_string(),
            };
            let relative = match m.recovery_time_s {
                Some(r) => format!("{r:.3} s"),
                None => "not recovered".to_string(),
            };
            let _ = writeln!(
                s,
                "    recovery {to_tolerance}; below max(2 x RMS before, 1 mm) = {:.3} mm: {relative}",
                m.recovery_threshold_m * 1e3
            );
        }
    }

    fn summary_observer_and_formation(&self, t: &mut SummaryTable<'_>) {
        t.row(
            "observer max |xi_p/rho|",
            fmt_opt(self.observer_max_ratio, 1.0, 4),
            "< 1",
            verdict(self.claim("observer_max_ratio")),
        );
        t.info(
            "observer max |zeta_p - zeta_0|/rho",
            fmt_opt(self.observer_max_estimate_ratio, 1.0, 4),
        );
        t.row(
            "VPPB violations (points x dims)",
            self.vppb_violations.map_or("n/a".to_string(), |v| v.to_string()),
            "== 0",
            verdict(self.claim("vppb_violations")),
        );
        t.row(
            "formation peak after 10 s [mm]",
            fmt_opt(self.formation_peak_after_10s_m, 1e3, 3),
            "< 10",
            verdict(self.claim("formation_peak_after_10s_m")),
        );
        t.info(
            "formation RMS after 10 s [mm]",
            fmt_opt(self.formation_rms_after_10s_m, 1e3, 3),
        );
        for (k, w) in self.fault_windows.iter().enumerate() {
            let v = self
                .formation_rms_fault_windows_m
                .as_ref()
                .and_then(|l| l.get(k).copied().flatten());
            t.info(
                &format!("formation RMS fault [{}, {}) s [mm]", w.0, w.1),
                fmt_opt(v, 1e3, 3),
            );
        }
        t.info(
            "formation RMS outside faults [mm]",
            fmt_opt(self.formation_rms_outside_faults_m, 1e3, 3),
        );
    }

    fn summary_hull(&self, t: &mut SummaryTable<'_>) {
        let n_ugv = self.hull_ugvs.len();
        for key in HULL_KEYS {
            let c = self.claim(&format!("hull_inside_{key}s_all_ugvs"));
            t.row(
                &format!("UGVs inside UAV hull at {key} s"),
                c.and_then(|c| c.value)
                    .map_or("n/a".to_string(), |v| format!("{v}/{n_ugv}")),
                &format!("{n_ugv}/{n_ugv}"),
                verdict(c),
            );
        }
        let min_fraction = self
            .hull_fraction_10_35
            .as_ref()
            .and_then(|f| f.iter().copied().reduce(f64::min));
        t.info(
            "min hull fraction over [10, 35] s",
            fmt_opt(min_fraction, 100.0, 1) + " %",
        );
        t.info(
            "min hull margin over [10, 35] s [m]",
            fmt_opt(self.hull_min_margin_m, 1.0, 3),
        );
    }

    fn summary_actuators(&self, t: &mut SummaryTable<'_>) {
        let max_sat = self
            .saturation_fraction
            .values()
            .flatten()
            .copied()
            .reduce(f64::max);
        t.info(
            "max saturation fraction (channel)",
            fmt_opt(max_sat, 100.0, 2) + " %",
        );
        t.info(
            "max tilt max(|phi|,|theta|) [deg]",
            fmt_opt(self.max_tilt_deg, 1.0, 2),
        );
        t.info(
            "max true tilt acos(cos phi cos theta)",
            fmt_opt(self.max_true_tilt_deg, 1.0, 2),
        );
        t.info("max thrust U1 [N]", fmt_opt(self.max_thrust_n, 1.0, 3));
        t.info(
            "max wheel torque [N m]",
            fmt_opt(self.max_wheel_torque_nm, 1.0, 4),
        );
        if self.nonfinite_values > 0 {
            t.row(
                "non-finite values",
                self.nonfinite_values.to_string(),
                "== 0",
                "FAIL",
            );
        }
    }

    fn summary_per_agent(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "per agent: max |xi_p/rho| per dim, VPPB violations, peak after 10 s [mm]"
        );
        for (name, ratios) in &self.observer_max_ratio_per_agent {
            let r: Vec<String> = ratios.iter().map(|&r| fmt_opt(r, 1.0, 4)).collect();
            let viol = self
                .vppb_violations_per_agent
                .get(name)
                .copied()
                .flatten()
                .map_or("n/a".to_string(), |v| v.to_string());
            let peak = self
                .formation_peak_after_10s_per_agent_m
                .get(name)
                .copied()
                .flatten();
            let _ = writeln!(
                s,
                "  {name:<10} [{}]  viol {viol}  peak {}",
                r.join(", "),
                fmt_opt(peak, 1e3, 3)
            );
        }
        if let Some(fr) = &self.hull_fraction_10_35 {
            let _ = writeln!(s, "hull fraction over [10, 35] s per UGV:");
            for (k, name) in self.hull_ugvs.iter().enumerate() {
                let margin = self
                    .hull_min_margin_per_ugv_m
                    .as_ref()
                    .and_then(|m| m.get(k).copied().flatten());
                let _ = writeln!(
                    s,
                    "  {name:<10} {:>6.1} %  min margin {} m",
                    fr.get(k).copied().unwrap_or(f64::NAN) * 100.0,
                    fmt_opt(margin, 1.0, 3)
                );
            }
        }
    }

    fn summary_diagnostics(&self, s: &mut String) {
        if !self.missing_columns.is_empty() {
            let _ = writeln!(
                s,
                "missing columns ({}): {}",
                self.missing_columns.len(),
                self.missing_columns.join(", ")
            );
        }
        if let Some(f) = &self.first_nonfinite {
            let _ = writeln!(s, "first non-finite value: {f}");
        }
        let not_covered = self.claims.iter().filter(|c| !c.evaluated).count();
        let _ = writeln!(
            s,
            "claims: {}{}",
            if self.claims_pass {
                "ALL PASS"
            } else {
                "NOT ALL PASS"
            },
            match not_covered {
                0 => String::new(),
                n => format!(" ({n} n/a: not covered by this run)"),
            }
        );
        if !self.checks.is_empty() {
            s.push_str(&cosim::checks::table(&self.checks));
        }
    }
}
