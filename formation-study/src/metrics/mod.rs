//! Streaming metrics of a co-simulation run (docs/model.md#claims; the keys of `metrics.json`
//! in docs/model.md#metrics-json).
//!
//! The master calls [`MetricsAccumulator::observe`] at every communication point with the
//! full output row; the accumulator keeps only running maxima, sums and counters, so a run
//! of any length costs O(columns used) per point and no allocation after
//! [`MetricsAccumulator::new`]. [`MetricsAccumulator::finish`] turns the counters into a
//! [`MetricsReport`], which serialises to `metrics.json` ([`MetricsReport::to_json`]) and
//! prints as a table ([`MetricsReport::summary`]).
//!
//! # Columns
//! Columns are `instance.variable` names. For an agent instance `A` (UAV dims `x,y,z`, UGV
//! dims `x,y`) the metrics read `A.pos_l`, `A.h_p_l`, `A.zeta_p_l`, `A.form_err_l`,
//! `A.vppb_lo_l`, `A.vppb_hi_l`, `A.v_l`, `A.u_l`, `A.rho`, UAV `A.phi`, `A.theta`, `A.U1`,
//! UGV `A.T1`, `A.T2`; from the network instance `N` they read `N.a<i>_xi_p_l`
//! (`i` = [`AgentRef::network_index`]) and `N.leader_p_l`. A metric whose columns are absent
//! is reported as `null` (and the absent columns are listed in `missing_columns`); nothing
//! here panics on a missing column or a short row.
//!
//! # Conventions
//! * Only points with `t ≥ t_start` are used (all time comparisons use
//!   [`fmi2_model::time::TOLERANCE`], 1e-9 s, as an absolute tolerance, so that `t0 + k·h`
//!   landing a hair below 10 s still counts as 10 s).
//! * Lists "per dimension" are in the order `x, y, z` (UAV) or `x, y` (UGV).
//! * Lists "per UGV" follow the order of the UGVs in [`MetricsInfo::agents`]; their names
//!   are in `hull_ugvs`.
//! * Formation error is against the *true* leader: `e = pos − h_p − leader_p`, Euclidean
//!   norm over the agent's dims.
//! * Convex hull: of the XY positions of all UAVs (Andrew's monotone chain). A UGV is
//!   *inside* when its signed distance to the hull boundary is strictly positive, i.e. it is
//!   in the open interior; a degenerate hull (all UAVs collinear or coincident) contains
//!   nothing. The margin is positive inside, negative outside (minus the distance to the
//!   hull).
//! * `max_tilt_deg` is the largest single Euler angle, max(|φ|, |θ|), which is what the
//!   UAV's 30° attitude limit bounds; `max_true_tilt_deg` is the angle between body z and
//!   world z, acos(cos φ cos θ).
//! * Non-finite values poison the maxima they enter (they then serialise as `null`, since
//!   JSON has no NaN) and make the claims that depend on them fail; `nonfinite_values`
//!   counts them and `first_nonfinite` says where the first one was.
//!
//! # Modules
//! * `accumulator`: the column lookup and the per-point update ([`MetricsAccumulator`]),
//!   and its totals at the end of the run;
//! * `claims`: the paper's claims and their thresholds, from the report;
//! * `hull`: the convex hull and the signed distance to it (pure geometry);
//! * `report`: the report's types ([`MetricsReport`], [`Claim`]);
//! * `summary`: the report as a printed table ([`MetricsReport::summary`]);
//! * `file`: `metrics.json` itself, its `kind` and reading it back ([`MetricsFile`]);
//! * `faults`: the metrics of each fault window (docs/model.md#fault-metrics).

mod accumulator;
mod claims;
mod faults;
mod file;
pub(crate) mod hull;
mod report;
mod summary;

pub use accumulator::{AgentRef, MetricsInfo};
pub(crate) use accumulator::{MetricsAccumulator, RunInfo};
pub use faults::{AgentWindowRatios, CutOff, FaultMetrics, FaultSource};
pub(crate) use faults::{FaultWindowSpec, DEFAULT_TOLERANCE_M};
pub(crate) use file::MetricsFile;
pub use report::{Claim, MetricsReport};

/// Keys of the hull snapshots in `hull_inside` (at 10, 20 and 30 s), also in the claims'
/// names.
const HULL_KEYS: [&str; 3] = ["10", "20", "30"];

/// The names of an agent's dimensions, the order of every list per dimension.
fn dim_names(is_uav: bool) -> &'static [&'static str] {
    if is_uav {
        &["x", "y", "z"]
    } else {
        &["x", "y"]
    }
}
