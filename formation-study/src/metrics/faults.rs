//! Metrics of every fault window (docs/model.md#fault-metrics): peaks inside the window and
//! in the 5 s after it, the loss of the prescribed performance, the agents cut off from the
//! leader, and the recovery time of the formation error: against an absolute tolerance
//! (`[metrics] recovery_tolerance_m`, default [`DEFAULT_TOLERANCE_M`]) and, kept for
//! comparison with earlier runs, against 2 × the RMS of the 5 s before the window.
//!
//! Streaming like the rest of the metrics: [`FaultTracker::observe`] takes one summary of a
//! communication point ([`PointSample`], built by the accumulator from the row it reads
//! anyway) and updates O(1) state per window, so memory does not grow with the duration.

use serde::{Deserialize, Serialize};

use fmi2_model::time::TOLERANCE;

/// The span after a window whose peaks are reported (`*_after`), s.
pub(crate) const AFTER_S: f64 = 5.0;
/// The span before a window whose formation-error RMS sets the recovery threshold, s.
pub(crate) const BEFORE_S: f64 = 5.0;
/// How long the formation error must stay below the threshold to count as recovered, s.
pub(crate) const HOLD_S: f64 = 1.0;
/// The smallest recovery threshold, m (1 mm).
pub(crate) const MIN_THRESHOLD_M: f64 = 1e-3;
/// The default absolute recovery tolerance, m: the paper's formation claim (the error after
/// 10 s below 10 mm), so that "recovered" means "back to what the paper promises", not
/// "back to the error of before", which is 0.29 m for a window at 10 s.
pub(crate) const DEFAULT_TOLERANCE_M: f64 = 0.01;

/// Where a fault window comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultSource {
    /// Faults of the scenario's `[network] faults` with this window.
    Network,
    /// An agent's actuator fault (its `act_fault_start`, `act_fault_end` start values).
    Actuator,
}

/// An agent cut off from the leader during part of a window (from the network's
/// `leader_cutoffs()`, clipped to the window).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CutOff {
    /// The agent's instance.
    pub agent: String,
    /// The dimensions no path from the leader reaches (`x`, `y`, `z`).
    pub dims: Vec<String>,
    /// Start of the stretch, s.
    pub from_s: f64,
    /// End of the stretch, s.
    pub to_s: f64,
    /// `to_s − from_s`, s.
    pub duration_s: f64,
}

/// A fault window as the study found it in the scenario.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FaultWindowSpec {
    pub(crate) source: FaultSource,
    pub(crate) start: f64,
    pub(crate) end: f64,
    /// What is faulty, one line per fault entry (network) or the agent's parameters.
    pub(crate) faults: Vec<String>,
    /// The faulty agent (actuator windows).
    pub(crate) agent: Option<String>,
    /// Agents cut off from the leader inside the window.
    pub(crate) cut_off: Vec<CutOff>,
    /// The cut-offs are a worst case (a random dropout may, not must, cut the links).
    pub(crate) cut_off_worst_case: bool,
    /// The absolute recovery tolerance, m (`[metrics] recovery_tolerance_m`).
    pub(crate) recovery_tolerance_m: f64,
}

/// The metrics of one fault window, in `metrics.json` (`fault_metrics`; field names are a
/// contract: docs/model.md#fault-metrics).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultMetrics {
    /// `network` or `actuator`.
    pub source: FaultSource,
    /// Window `[start_s, end_s)`, s.
    pub start_s: f64,
    pub end_s: f64,
    /// The faults of the window, one line each.
    pub faults: Vec<String>,
    /// The faulty agent of an actuator window (`null` for a network window).
    pub agent: Option<String>,
    /// max over the points in the window and the agents of ‖pos − h − ζ0‖, m.
    pub formation_peak_in_m: Option<f64>,
    /// The agent of that peak.
    pub formation_peak_in_agent: Option<String>,
    /// The same over `[end, end + 5 s)`, m.
    pub formation_peak_after_m: Option<f64>,
    /// max over the points in the window, agents and dimensions of |ξ_p/ρ|.
    pub observer_ratio_peak_in: Option<f64>,
    /// The same over `[end, end + 5 s)`.
    pub observer_ratio_peak_after: Option<f64>,
    /// max over the points in the window, agents and dimensions of |ζ_p − ζ0|/ρ: the
    /// paper's objective (eq. obj) measured against the true leader, which |ξ_p/ρ| does not
    /// see for an agent whose links are gone (its ξ_p is then 0). `null` without the columns.
    #[serde(default)]
    pub objective_ratio_peak_in: Option<f64>,
    /// The same over `[end, end + 5 s)`.
    #[serde(default)]
    pub objective_ratio_peak_after: Option<f64>,
    /// Both ratios per agent, in the order of the agents.
    #[serde(default)]
    pub per_agent: Vec<AgentWindowRatios>,
    /// The prescribed performance was lost in `[start, end + 5 s)`: an observer clamped
    /// (|ξ_p/ρ| ≥ 1, `observer_clamps` rose) or a formation error left its VPPB.
    pub performance_lost: bool,
    /// The first time it was lost, s.
    pub performance_lost_at_s: Option<f64>,
    /// Who lost it first and how: `uav2 y: xi_p/rho outside (-1, 1)`, `uav1: observer
    /// clamped (xi_p/rho at +-1)`, `uav4 x: formation error outside its VPPB`.
    pub performance_lost_by: Option<String>,
    /// (point, agent) pairs in `[start, end + 5 s)` at which an observer clamped.
    pub observer_clamp_points: u64,
    /// (point, agent, dimension) triples in `[start, end + 5 s)` outside the VPPB.
    pub vppb_violations: u64,
    /// Re-initialisations of a performance function (the `rho_reinit` remedy) in
    /// `[start, end + 5 s)`: (point, agent, function) triples at which ρ or ρε rose — the
    /// paper's ρ and ρε never increase; `null` when the agents output neither.
    pub rho_reinits: Option<u64>,
    /// Agents cut off from the leader in the window, and for how long.
    pub cut_off: Vec<CutOff>,
    /// The cut-offs are a worst case: a random dropout may, not must, cut its links.
    pub cut_off_worst_case: bool,
    /// RMS over `[start − 5 s, start)` of the worst agent's formation error, m (`null`
    /// when the run has no point there).
    pub pre_window_rms_m: Option<f64>,
    /// max(2 × `pre_window_rms_m`, 1 mm), m.
    pub recovery_threshold_m: f64,
    /// The formation error came back below the threshold for 1 s after the window.
    pub recovered: bool,
    /// The first time t ≥ end from which it stayed below the threshold for 1 s, s.
    pub recovered_at_s: Option<f64>,
    /// `recovered_at_s − end_s`, s; `null` when not recovered.
    pub recovery_time_s: Option<f64>,
    /// Why not, when not recovered (`null` when recovered).
    pub not_recovered_reason: Option<String>,
    /// The absolute recovery tolerance, m (the scenario's `[metrics] recovery_tolerance_m`,
    /// default 10 mm); `null` only in a metrics.json written before it existed.
    #[serde(default)]
    pub recovery_tolerance_m: Option<f64>,
    /// The formation error came back below the tolerance for 1 s after the window.
    #[serde(default)]
    pub recovered_within_tolerance: bool,
    /// The first time t ≥ end from which it stayed below the tolerance for 1 s, s.
    #[serde(default)]
    pub recovered_within_tolerance_at_s: Option<f64>,
    /// `recovered_within_tolerance_at_s − end_s`, s; `null` when not recovered.
    #[serde(default)]
    pub recovery_time_to_tolerance_s: Option<f64>,
    /// Why not, when not recovered within the tolerance (`null` when recovered, and in a
    /// metrics.json written before the tolerance existed).
    #[serde(default)]
    pub not_recovered_within_tolerance_reason: Option<String>,
}

/// One agent's ratios in one window (`fault_metrics[].per_agent`): max over its dimensions
/// and the points of |ξ_p/ρ| and of the objective |ζ_p − ζ0|/ρ, in the window and in the
/// 5 s after it (`null` where the agent has no such column or no point).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentWindowRatios {
    /// The agent's instance.
    pub agent: String,
    pub observer_ratio_peak_in: Option<f64>,
    pub observer_ratio_peak_after: Option<f64>,
    pub objective_ratio_peak_in: Option<f64>,
    pub objective_ratio_peak_after: Option<f64>,
}

/// What one agent says at one communication point, over its dimensions.
#[derive(Debug, Clone, Copy)]
pub(crate) struct AgentSample {
    /// max over dimensions of |ξ_p/ρ| (NaN sticks; `None`: no such column).
    pub(crate) observer_ratio: Option<f64>,
    /// max over dimensions of |ζ_p − ζ0|/ρ (NaN sticks; `None`: no such column).
    pub(crate) objective_ratio: Option<f64>,
}

/// What one communication point says about the faults, over all agents.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PointSample {
    /// max over agents of ‖pos − h − ζ0‖ (NaN when some agent's is), and the agent.
    pub(crate) err_max: f64,
    pub(crate) err_agent: usize,
    /// Whether some agent has a formation error at all.
    pub(crate) has_err: bool,
    /// max over agents and dimensions of |ξ_p/ρ| (−∞ when none).
    pub(crate) ratio_max: f64,
    /// The first (agent, dimension) with |ξ_p/ρ| ≥ 1 or NaN.
    pub(crate) ratio_loss: Option<(usize, usize)>,
    /// Agents whose `observer_clamps` rose since the previous point, and the first one.
    pub(crate) clamps: u64,
    pub(crate) clamp_first: Option<usize>,
    /// (agent, dimension) pairs outside the VPPB, and the first one.
    pub(crate) vppb: u64,
    pub(crate) vppb_first: Option<(usize, usize)>,
    /// (agent, function) pairs whose ρ or ρε rose since the previous point (`None`: no
    /// such column).
    pub(crate) reinits: Option<u64>,
}

impl PointSample {
    pub(crate) const EMPTY: PointSample = PointSample {
        err_max: f64::NEG_INFINITY,
        err_agent: 0,
        has_err: false,
        ratio_max: f64::NEG_INFINITY,
        ratio_loss: None,
        clamps: 0,
        clamp_first: None,
        vppb: 0,
        vppb_first: None,
        reinits: None,
    };
}

/// The recovery rule on a stream of (t, e): the first t_r ≥ `end` from which e < threshold
/// at every point of [t_r, t_r + 1 s].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Recovery {
    end: f64,
    threshold: f64,
    /// Start of the current stretch below the threshold.
    candidate: Option<f64>,
    recovered_at: Option<f64>,
    /// Last point seen at or after `end`.
    last_t: Option<f64>,
}

impl Recovery {
    pub(crate) fn new(end: f64, threshold: f64) -> Self {
        Recovery {
            end,
            threshold,
            candidate: None,
            recovered_at: None,
            last_t: None,
        }
    }

    /// One point; points before `end` are ignored. NaN counts as above the threshold.
    pub(crate) fn observe(&mut self, t: f64, e: f64) {
        if self.recovered_at.is_some() || t < self.end - TOLERANCE {
            return;
        }
        self.last_t = Some(t);
        if e < self.threshold {
            let since = *self.candidate.get_or_insert(t);
            if t - since >= HOLD_S - TOLERANCE {
                self.recovered_at = Some(since);
            }
        } else {
            self.candidate = None;
        }
    }

    /// The recovery time, or why there is none.
    pub(crate) fn result(&self) -> Result<f64, String> {
        if let Some(t) = self.recovered_at {
            return Ok(t);
        }
        let mm = self.threshold * 1e3;
        Err(match (self.last_t, self.candidate) {
            (None, _) => format!("the run ended before the window did (end {} s)", self.end),
            (Some(last), Some(since)) => {
                format!("below {mm:.3} mm since {since} s, but the run ended at {last} s, before 1 s of it")
            }
            (Some(last), None) => {
                format!("the formation error is above {mm:.3} mm at the end of the run ({last} s)")
            }
        })
    }
}

/// A running maximum with the agent it belongs to; NaN sticks.
#[derive(Debug, Clone, Copy)]
struct Peak {
    value: f64,
    agent: Option<usize>,
    n: u64,
}

impl Peak {
    const NONE: Peak = Peak {
        value: f64::NEG_INFINITY,
        agent: None,
        n: 0,
    };
    fn add(&mut self, x: f64, agent: Option<usize>) {
        if (x.is_nan() || x > self.value) && !self.value.is_nan() {
            self.value = x;
            self.agent = agent;
        }
        self.n += 1;
    }
    fn get(&self) -> Option<f64> {
        (self.n > 0).then_some(self.value)
    }
}

/// How the performance was first lost.
#[derive(Debug, Clone, Copy)]
enum Loss {
    Ratio(usize, usize),
    Clamp(usize),
    Vppb(usize, usize),
}

#[derive(Debug, Clone)]
struct WindowAcc {
    pre_sum_sq: f64,
    pre_n: u64,
    peak_in: Peak,
    peak_after: Peak,
    ratio_in: Peak,
    ratio_after: Peak,
    lost: Option<(f64, Loss)>,
    clamp_points: u64,
    vppb: u64,
    reinits: Option<u64>,
    /// Set at the first point at or after the window's end, from the RMS before it.
    recovery: Option<Recovery>,
    /// Against the absolute tolerance, known from the start.
    tolerance: Recovery,
    /// max |ζ_p − ζ0|/ρ over agents, in the window and after it.
    objective_in: Peak,
    objective_after: Peak,
    /// Per agent: |ξ_p/ρ| in, after; |ζ_p − ζ0|/ρ in, after.
    per_agent: Vec<[Peak; 4]>,
}

/// Every window's running state.
#[derive(Debug, Clone)]
pub(crate) struct FaultTracker {
    specs: Vec<FaultWindowSpec>,
    acc: Vec<WindowAcc>,
    /// (instance, is UAV) of the agents, in the accumulator's order.
    agents: Vec<(String, bool)>,
}

fn dim_name(is_uav: bool, k: usize) -> &'static str {
    super::dim_names(is_uav).get(k).copied().unwrap_or("?")
}

impl FaultTracker {
    pub(crate) fn new(specs: &[FaultWindowSpec], agents: Vec<(String, bool)>) -> Self {
        let acc = |w: &FaultWindowSpec| WindowAcc {
            pre_sum_sq: 0.0,
            pre_n: 0,
            peak_in: Peak::NONE,
            peak_after: Peak::NONE,
            ratio_in: Peak::NONE,
            ratio_after: Peak::NONE,
            lost: None,
            clamp_points: 0,
            vppb: 0,
            reinits: None,
            recovery: None,
            tolerance: Recovery::new(w.end, w.recovery_tolerance_m),
            objective_in: Peak::NONE,
            objective_after: Peak::NONE,
            per_agent: vec![[Peak::NONE; 4]; agents.len()],
        };
        FaultTracker {
            acc: specs.iter().map(acc).collect(),
            specs: specs.to_vec(),
            agents,
        }
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.specs.is_empty()
    }

    /// One communication point (t ≥ t_start).
    pub(crate) fn observe(&mut self, t: f64, p: &PointSample) {
        for (w, a) in self.specs.iter().zip(self.acc.iter_mut()) {
            let before = t >= w.start - BEFORE_S - TOLERANCE && t < w.start - TOLERANCE;
            let inside = t >= w.start - TOLERANCE && t < w.end - TOLERANCE;
            let after = t >= w.end - TOLERANCE && t < w.end + AFTER_S - TOLERANCE;
            if before && p.has_err {
                a.pre_sum_sq += p.err_max * p.err_max;
                a.pre_n += 1;
            }
            let err = p.has_err.then_some(p.err_max);
            if inside {
                if let Some(e) = err {
                    a.peak_in.add(e, Some(p.err_agent));
                }
                if p.ratio_max > f64::NEG_INFINITY || p.ratio_max.is_nan() {
                    a.ratio_in.add(p.ratio_max, None);
                }
            }
            if after {
                if let Some(e) = err {
                    a.peak_after.add(e, Some(p.err_agent));
                }
                if p.ratio_max > f64::NEG_INFINITY || p.ratio_max.is_nan() {
                    a.ratio_after.add(p.ratio_max, None);
                }
            }
            if inside || after {
                a.clamp_points += p.clamps;
                a.vppb += p.vppb;
                if let Some(r) = p.reinits {
                    *a.reinits.get_or_insert(0) += r;
                }
                if a.lost.is_none() {
                    let how = p
                        .clamp_first
                        .map(Loss::Clamp)
                        .or(p.ratio_loss.map(|(i, k)| Loss::Ratio(i, k)))
                        .or(p.vppb_first.map(|(i, k)| Loss::Vppb(i, k)));
                    a.lost = how.map(|h| (t, h));
                }
            }
            if t >= w.end - TOLERANCE {
                let rec = a.recovery.get_or_insert_with(|| {
                    let rms = (a.pre_n > 0).then(|| (a.pre_sum_sq / a.pre_n as f64).sqrt());
                    Recovery::new(w.end, threshold(rms))
                });
                rec.observe(t, err.unwrap_or(f64::NAN));
            }
            a.tolerance.observe(t, err.unwrap_or(f64::NAN));
        }
    }

    /// Agent `ai`'s ratios at the point `t` (called for every agent at every point, before
    /// or after [`FaultTracker::observe`] of the same point).
    pub(crate) fn observe_agent(&mut self, t: f64, ai: usize, s: &AgentSample) {
        for (w, a) in self.specs.iter().zip(self.acc.iter_mut()) {
            let inside = t >= w.start - TOLERANCE && t < w.end - TOLERANCE;
            let after = t >= w.end - TOLERANCE && t < w.end + AFTER_S - TOLERANCE;
            if !(inside || after) {
                continue;
            }
            let Some(peaks) = a.per_agent.get_mut(ai) else {
                continue;
            };
            let (xi, obj) = if inside { (0, 2) } else { (1, 3) };
            if let Some(r) = s.observer_ratio {
                peaks[xi].add(r, Some(ai));
            }
            if let Some(r) = s.objective_ratio {
                peaks[obj].add(r, Some(ai));
                if inside {
                    a.objective_in.add(r, Some(ai));
                } else {
                    a.objective_after.add(r, Some(ai));
                }
            }
        }
    }

    fn loss_text(&self, l: Loss) -> String {
        let name = |i: usize| self.agents.get(i).map_or("?", |a| a.0.as_str());
        let dim = |i: usize, k: usize| dim_name(self.agents.get(i).is_some_and(|a| a.1), k);
        match l {
            // No `|` in these texts: they go into Markdown table cells.
            Loss::Clamp(i) => format!("{}: observer clamped (xi_p/rho at +-1)", name(i)),
            Loss::Ratio(i, k) => format!("{} {}: xi_p/rho outside (-1, 1)", name(i), dim(i, k)),
            Loss::Vppb(i, k) => format!("{} {}: formation error outside its VPPB", name(i), dim(i, k)),
        }
    }

    /// The report's entries, one per window in the order of the specifications.
    pub(crate) fn finish(&self) -> Vec<FaultMetrics> {
        self.specs
            .iter()
            .zip(&self.acc)
            .map(|(w, a)| {
                let rms = (a.pre_n > 0).then(|| (a.pre_sum_sq / a.pre_n as f64).sqrt());
                let thr = threshold(rms);
                let rec = a.recovery.unwrap_or_else(|| Recovery::new(w.end, thr)).result();
                let tol = a.tolerance.result();
                let finite = |v: Option<f64>| v.filter(|x| x.is_finite());
                FaultMetrics {
                    source: w.source,
                    start_s: w.start,
                    end_s: w.end,
                    faults: w.faults.clone(),
                    agent: w.agent.clone(),
                    formation_peak_in_m: finite(a.peak_in.get()),
                    formation_peak_in_agent: a
                        .peak_in
                        .agent
                        .and_then(|i| self.agents.get(i))
                        .map(|a| a.0.clone()),
                    formation_peak_after_m: finite(a.peak_after.get()),
                    observer_ratio_peak_in: finite(a.ratio_in.get()),
                    observer_ratio_peak_after: finite(a.ratio_after.get()),
                    objective_ratio_peak_in: finite(a.objective_in.get()),
                    objective_ratio_peak_after: finite(a.objective_after.get()),
                    per_agent: self
                        .agents
                        .iter()
                        .zip(&a.per_agent)
                        .map(|((name, _), p)| AgentWindowRatios {
                            agent: name.clone(),
                            observer_ratio_peak_in: finite(p[0].get()),
                            observer_ratio_peak_after: finite(p[1].get()),
                            objective_ratio_peak_in: finite(p[2].get()),
                            objective_ratio_peak_after: finite(p[3].get()),
                        })
                        .collect(),
                    performance_lost: a.lost.is_some(),
                    performance_lost_at_s: a.lost.map(|l| l.0),
                    performance_lost_by: a.lost.map(|l| self.loss_text(l.1)),
                    observer_clamp_points: a.clamp_points,
                    vppb_violations: a.vppb,
                    rho_reinits: a.reinits,
                    cut_off: w.cut_off.clone(),
                    cut_off_worst_case: w.cut_off_worst_case,
                    pre_window_rms_m: rms,
                    recovery_threshold_m: thr,
                    recovered: rec.is_ok(),
                    recovered_at_s: rec.as_ref().ok().copied(),
                    recovery_time_s: rec.as_ref().ok().map(|t| t - w.end),
                    not_recovered_reason: rec.err(),
                    recovery_tolerance_m: Some(w.recovery_tolerance_m),
                    recovered_within_tolerance: tol.is_ok(),
                    recovered_within_tolerance_at_s: tol.as_ref().ok().copied(),
                    recovery_time_to_tolerance_s: tol.as_ref().ok().map(|t| t - w.end),
                    not_recovered_within_tolerance_reason: tol.err(),
                }
            })
            .collect()
    }
}

/// max(2 × the RMS before the window, 1 mm); 1 mm when there is no RMS (or it is not
/// finite).
fn threshold(rms: Option<f64>) -> f64 {
    match rms {
        Some(r) if r.is_finite() => (2.0 * r).max(MIN_THRESHOLD_M),
        _ => MIN_THRESHOLD_M,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// e(t) on a 10 ms grid from a closure.
    fn run(end: f64, thr: f64, t_stop: f64, e: impl Fn(f64) -> f64) -> Recovery {
        let mut r = Recovery::new(end, thr);
        let mut k = 0;
        loop {
            let t = k as f64 * 0.01;
            if t > t_stop + TOLERANCE {
                break;
            }
            r.observe(t, e(t));
            k += 1;
        }
        r
    }

    #[test]
    fn recovery_is_the_start_of_the_first_full_second_below_the_threshold() {
        // Above until 17 s, a dip below on [17.5, 17.8), above again to 18.2, below after.
        let e = |t: f64| {
            if t < 17.0 || (17.8..18.2).contains(&t) {
                5e-3
            } else if (17.0..17.5).contains(&t) {
                2e-3
            } else {
                0.5e-3
            }
        };
        let r = run(15.0, 1e-3, 40.0, e);
        let at = r.result().unwrap();
        assert!((at - 18.2).abs() < 1e-9, "recovered at {at}, want 18.2");
    }

    #[test]
    fn an_error_below_the_threshold_at_the_end_of_the_window_recovers_at_once() {
        let r = run(15.0, 1e-3, 40.0, |_| 0.2e-3);
        assert!((r.result().unwrap() - 15.0).abs() < 1e-9);
    }

    #[test]
    fn points_before_the_end_of_the_window_do_not_count() {
        // Below the threshold inside the window, above for the first 2 s after it.
        let e = |t: f64| if (15.0..17.0).contains(&t) { 3e-3 } else { 0.1e-3 };
        let r = run(15.0, 1e-3, 40.0, e);
        assert!((r.result().unwrap() - 17.0).abs() < 1e-9);
    }

    #[test]
    fn a_stretch_shorter_than_one_second_at_the_end_of_the_run_is_not_a_recovery() {
        let e = |t: f64| if t < 39.5 { 1.0 } else { 0.0 };
        let why = run(15.0, 1e-3, 40.0, e).result().unwrap_err();
        assert!(
            why.contains("since 39.5 s") && why.contains("before 1 s"),
            "{why}"
        );
        let why = run(15.0, 1e-3, 40.0, |_| 1.0).result().unwrap_err();
        assert!(why.contains("above 1.000 mm at the end of the run"), "{why}");
        let why = run(50.0, 1e-3, 40.0, |_| 0.0).result().unwrap_err();
        assert!(why.contains("before the window did"), "{why}");
    }

    #[test]
    fn nan_breaks_a_stretch_below_the_threshold() {
        let e = |t: f64| if (16.0..16.01).contains(&t) { f64::NAN } else { 0.0 };
        let r = run(15.5, 1e-3, 40.0, e);
        assert!((r.result().unwrap() - 16.01).abs() < 1e-9);
    }

    #[test]
    fn the_threshold_is_twice_the_rms_before_the_window_but_at_least_1_mm() {
        assert_eq!(threshold(Some(2e-3)), 4e-3);
        assert_eq!(threshold(Some(1e-4)), 1e-3);
        assert_eq!(threshold(None), 1e-3);
        assert_eq!(threshold(Some(f64::NAN)), 1e-3);
    }

    fn spec(start: f64, end: f64) -> FaultWindowSpec {
        FaultWindowSpec {
            source: FaultSource::Network,
            start,
            end,
            faults: vec!["loss on the edge 1 -> 2 (a_21)".into()],
            agent: None,
            cut_off: Vec::new(),
            cut_off_worst_case: false,
            recovery_tolerance_m: DEFAULT_TOLERANCE_M,
        }
    }

    /// A point with only a formation error (agent 0), nothing lost.
    fn err_point(e: f64) -> PointSample {
        PointSample {
            err_max: e,
            err_agent: 0,
            has_err: true,
            ratio_max: 0.5,
            ..PointSample::EMPTY
        }
    }

    #[test]
    fn recovery_within_tolerance_waits_for_the_absolute_error_not_the_error_before_the_window() {
        // A formation still converging before the window (100 mm, so 2 × RMS = 200 mm), 50 mm
        // after it until 20 s, then 1 mm: the relative rule calls it recovered at the end of
        // the window, the 10 mm tolerance only at 20 s.
        let mut tr = FaultTracker::new(&[spec(10.0, 15.0)], vec![("uav1".into(), true)]);
        for k in 0..4000 {
            let t = 0.001 + k as f64 * 0.01;
            let e = if t < 15.0 {
                0.1
            } else if t < 20.0 {
                0.05
            } else {
                1e-3
            };
            tr.observe(t, &err_point(e));
        }
        let m = &tr.finish()[0];
        assert!((m.recovery_threshold_m - 0.2).abs() < 1e-12);
        assert!((m.recovery_time_s.unwrap() - 0.001).abs() < 1e-9);
        assert_eq!(m.recovery_tolerance_m, Some(0.01));
        assert!(m.recovered_within_tolerance);
        assert!((m.recovered_within_tolerance_at_s.unwrap() - 20.001).abs() < 1e-9);
        assert!((m.recovery_time_to_tolerance_s.unwrap() - 5.001).abs() < 1e-9);
        assert_eq!(m.not_recovered_within_tolerance_reason, None);
    }

    #[test]
    fn the_recovery_tolerance_is_the_windows_own() {
        // The same series against a 60 mm tolerance recovers at the end of the window, and
        // against 0.5 mm never, with the tolerance in the reason.
        let mut loose = spec(10.0, 15.0);
        loose.recovery_tolerance_m = 0.06;
        let mut tight = spec(10.0, 15.0);
        tight.recovery_tolerance_m = 0.5e-3;
        let mut tr = FaultTracker::new(&[loose, tight], vec![("uav1".into(), true)]);
        for k in 0..4000 {
            let t = 0.001 + k as f64 * 0.01;
            tr.observe(t, &err_point(if t < 20.0 { 0.05 } else { 1e-3 }));
        }
        let m = tr.finish();
        assert_eq!(m[0].recovery_tolerance_m, Some(0.06));
        assert!((m[0].recovery_time_to_tolerance_s.unwrap() - 0.001).abs() < 1e-9);
        assert_eq!(m[1].recovery_tolerance_m, Some(0.5e-3));
        assert!(!m[1].recovered_within_tolerance);
        assert_eq!(m[1].recovery_time_to_tolerance_s, None);
        let why = m[1].not_recovered_within_tolerance_reason.as_deref().unwrap();
        assert!(why.contains("above 0.500 mm at the end of the run"), "{why}");
    }

    #[test]
    fn window_peaks_losses_and_recovery_from_a_hand_built_series() {
        let mut tr = FaultTracker::new(
            &[spec(10.0, 15.0)],
            vec![("uav1".into(), true), ("uav2".into(), true)],
        );
        // e = 1 mm before, a triangle peaking at 12 s inside (uav2, 30 mm), 10 mm right after
        // the window decaying to 0.1 mm at 16.5 s; ratio 0.5 inside, 2 (clamped) at 15.2 s.
        for k in 0..4000 {
            let t = 0.001 + k as f64 * 0.01;
            let e = if t < 10.0 {
                1e-3
            } else if t < 15.0 {
                30e-3 * (1.0 - (t - 12.0).abs() / 3.0)
            } else if t < 16.5 {
                10e-3
            } else {
                0.1e-3
            };
            let clamped = (15.2..15.21).contains(&t);
            let p = PointSample {
                err_max: e,
                err_agent: 1,
                has_err: true,
                ratio_max: if clamped { 2.0 } else { 0.5 },
                ratio_loss: clamped.then_some((1, 1)),
                clamps: clamped as u64,
                clamp_first: clamped.then_some(1),
                vppb: 0,
                vppb_first: None,
                reinits: None,
            };
            tr.observe(t, &p);
        }
        let m = &tr.finish()[0];
        assert!((m.formation_peak_in_m.unwrap() - 30e-3).abs() < 1e-4);
        assert_eq!(m.formation_peak_in_agent.as_deref(), Some("uav2"));
        assert_eq!(m.formation_peak_after_m, Some(10e-3));
        assert_eq!(m.observer_ratio_peak_in, Some(0.5));
        assert_eq!(m.observer_ratio_peak_after, Some(2.0));
        assert!(m.performance_lost);
        assert!((m.performance_lost_at_s.unwrap() - 15.201).abs() < 1e-9);
        assert_eq!(
            m.performance_lost_by.as_deref(),
            Some("uav2: observer clamped (xi_p/rho at +-1)")
        );
        assert_eq!(m.observer_clamp_points, 1);
        assert!((m.pre_window_rms_m.unwrap() - 1e-3).abs() < 1e-15);
        assert!((m.recovery_threshold_m - 2e-3).abs() < 1e-15);
        assert!(m.recovered);
        assert!((m.recovered_at_s.unwrap() - 16.501).abs() < 1e-9);
        assert!((m.recovery_time_s.unwrap() - 1.501).abs() < 1e-9);
        assert_eq!(m.not_recovered_reason, None);
        // The 10 mm right after the window is not below the 10 mm tolerance either.
        assert!((m.recovered_within_tolerance_at_s.unwrap() - 16.501).abs() < 1e-9);
        assert_eq!(m.rho_reinits, None);
    }
}
