//! The report of a run's metrics: what `metrics.json` holds (docs/model.md#metrics-json).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::FaultMetrics;

/// One of the paper's claims, checked on the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Claim {
    /// Short identifier.
    pub name: String,
    /// Measured value (`null` when the columns are missing or the value is not finite).
    pub value: Option<f64>,
    /// The bound the value is compared against.
    pub threshold: f64,
    /// Comparison: `"<"` or `"=="`.
    pub op: String,
    /// Whether the needed columns/points were there at all.
    pub evaluated: bool,
    /// Whether the claim holds (false when not evaluated).
    pub pass: bool,
}

/// The metrics of a run; serialises to `metrics.json`. Field names are a contract
/// (docs/model.md#metrics-json).
///
/// Reading a `metrics.json` back needs only the run's outcome and the claims: they are in
/// every version of the file. Every other field has a default (`null`, empty, 0), so that a
/// file with fewer keys (an older run) still loads. The file's `kind` is not a field: it is
/// written and read by `super::file`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricsReport {
    /// The run reached its stop time.
    pub complete: bool,
    /// Why it stopped early (`null` when complete).
    pub reason: Option<String>,
    /// Last communication time reached, s.
    pub t_end_reached: f64,
    /// Wall-clock time, s.
    pub wall_time_s: f64,
    /// Simulated duration, s.
    pub sim_duration_s: f64,
    /// `sim_duration_s / wall_time_s` (`null` when the wall time is 0).
    pub real_time_factor: Option<f64>,
    /// First time used by the metrics, s.
    #[serde(default)]
    pub t_start: f64,
    /// Communication points observed with `t ≥ t_start`.
    #[serde(default)]
    pub points_observed: u64,

    /// max over t, agents and dims of |ξ_p / ρ|.
    pub observer_max_ratio: Option<f64>,
    /// agent → [max |ξ_p / ρ| per dimension].
    #[serde(default)]
    pub observer_max_ratio_per_agent: BTreeMap<String, Vec<Option<f64>>>,
    /// Recorded (point, agent, dim) where |ζ_p − ζ_0| exceeded the network's certified
    /// bound B (law = 2, docs/model.md#certified-bound); absent without the bound's columns.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certified_bound_violations: Option<u64>,
    /// The smallest B − |ζ_p − ζ_0| over the run, m (negative: the bound failed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certified_bound_min_margin_m: Option<f64>,
    /// The largest |ζ_p − ζ_0| / B over the run: how tight the bound is (≤ 1 when it holds).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certified_bound_max_tightness: Option<f64>,
    /// max over t, agents and dims of |ζ_p − ζ_0| / ρ.
    pub observer_max_estimate_ratio: Option<f64>,
    /// agent → [max |ζ_p − ζ_0| / ρ per dimension].
    #[serde(default)]
    pub observer_max_estimate_ratio_per_agent: BTreeMap<String, Vec<Option<f64>>>,

    /// Count of (point, agent, dim) with ε_p outside the open boundary (lo, hi).
    pub vppb_violations: Option<u64>,
    /// agent → violation count.
    #[serde(default)]
    pub vppb_violations_per_agent: BTreeMap<String, Option<u64>>,

    /// max over t ≥ 10 s and agents of |pos − h − ζ_0|, m.
    pub formation_peak_after_10s_m: Option<f64>,
    /// agent → peak formation error after 10 s, m.
    #[serde(default)]
    pub formation_peak_after_10s_per_agent_m: BTreeMap<String, Option<f64>>,
    /// RMS over agents and points with t ≥ 10 s, m.
    pub formation_rms_after_10s_m: Option<f64>,
    /// The fault windows `[start, end)` used below.
    #[serde(default)]
    pub fault_windows: Vec<(f64, f64)>,
    /// RMS over agents and points inside each fault window, m (one per window).
    pub formation_rms_fault_windows_m: Option<Vec<Option<f64>>>,
    /// RMS over agents and points with t ≥ 10 s outside every fault window, m.
    pub formation_rms_outside_faults_m: Option<f64>,

    /// Names of the UGVs, the order of every per-UGV list.
    #[serde(default)]
    pub hull_ugvs: Vec<String>,
    /// "10"/"20"/"30" → [inside per UGV] at the first point with t ≥ 10/20/30 s
    /// (`null` entry when that time was not reached).
    pub hull_inside: Option<BTreeMap<String, Option<Vec<bool>>>>,
    /// "10"/"20"/"30" → time of the point used for `hull_inside`.
    pub hull_snapshot_t: Option<BTreeMap<String, Option<f64>>>,
    /// Fraction of the points with 10 ≤ t ≤ 35 s at which each UGV is inside.
    pub hull_fraction_10_35: Option<Vec<f64>>,
    /// Minimum over UGVs and those points of the signed distance to the hull boundary, m.
    pub hull_min_margin_m: Option<f64>,
    /// Per UGV minimum signed distance over those points, m.
    pub hull_min_margin_per_ugv_m: Option<Vec<Option<f64>>>,

    /// "agent.dim" → fraction of points with |u − v| > 1e-12.
    #[serde(default)]
    pub saturation_fraction: BTreeMap<String, Option<f64>>,
    /// max over UAVs and t of max(|φ|, |θ|), degrees.
    pub max_tilt_deg: Option<f64>,
    /// max over UAVs and t of acos(cos φ cos θ), degrees.
    pub max_true_tilt_deg: Option<f64>,
    /// max over UAVs and t of U1, N.
    pub max_thrust_n: Option<f64>,
    /// max over UGVs and t of |T1|, |T2|, N·m.
    pub max_wheel_torque_nm: Option<f64>,

    /// Count of non-finite values read from the used columns.
    #[serde(default)]
    pub nonfinite_values: u64,
    /// Where the first non-finite value was (`column at t = ...`).
    pub first_nonfinite: Option<String>,
    /// Columns the metrics wanted but the run did not provide.
    #[serde(default)]
    pub missing_columns: Vec<String>,

    /// The paper's claims.
    pub claims: Vec<Claim>,
    /// At least one claim was evaluated and every evaluated claim passed (claims the run did
    /// not cover are n/a).
    pub claims_pass: bool,
    /// The scenario's checks (`[[checks]]`), evaluated on this run.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub checks: Vec<cosim::checks::CheckResult>,
    /// Every evaluated check passed (absent when the scenario has no checks).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checks_pass: Option<bool>,
    /// The metrics of every fault window, network and actuator
    /// (docs/model.md#fault-metrics).
    #[serde(default)]
    pub fault_metrics: Vec<FaultMetrics>,
    /// Fault windows whose formation error never got back below the recovery tolerance
    /// (docs/model.md#fault-metrics); absent without fault windows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fault_windows_not_recovered: Option<u64>,
    /// The longest recovery to the tolerance over the windows that recovered, s, each
    /// counted from the end of the last window overlapping it: with
    /// [`Self::fault_windows_not_recovered`], what a `[[checks]]` on recovery reads.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fault_recovery_worst_s: Option<f64>,
}

impl MetricsReport {
    /// The claim of that name, if the report has it.
    pub(super) fn claim(&self, name: &str) -> Option<&Claim> {
        self.claims.iter().find(|c| c.name == name)
    }
}
