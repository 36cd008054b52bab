//! The metrics' accumulator: which columns each metric reads ([`Lookup`], once, when the
//! run starts) and the update at every communication point
//! ([`MetricsAccumulator::observe`]: running maxima, sums and counters only, no allocation),
//! turned into the report at the end ([`MetricsAccumulator::finish`]).

use std::collections::{BTreeMap, HashMap, HashSet};

use fmi2_model::time::TOLERANCE;

use super::faults::{AgentSample, FaultTracker, FaultWindowSpec, PointSample};
use super::hull::{convex_hull_into, signed_margin};
use super::{claims, dim_names, MetricsReport, HULL_KEYS};

/// |u − v| above this counts as an active saturation.
const SAT_EPS: f64 = 1e-12;
/// Times at which hull containment is sampled (the snapshots of [`HULL_KEYS`]).
const HULL_TIMES: [f64; 3] = [10.0, 20.0, 30.0];
/// Interval of `hull_fraction_10_35`.
const HULL_RANGE: (f64, f64) = (10.0, 35.0);
/// Formation error statistics start here.
const FORMATION_FROM: f64 = 10.0;

/// One agent of the scenario.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AgentRef {
    /// Instance name (`uav1`, `ugv6`, ...).
    pub instance: String,
    /// The agent's number on the network FMU (`a<i>_...` variables).
    pub network_index: usize,
    /// UAV (dims x, y, z) or UGV (dims x, y).
    pub is_uav: bool,
}

/// What the metrics need to know about the scenario besides the columns.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricsInfo {
    /// Agents, in a deterministic order (UGV lists in the report follow it).
    pub agents: Vec<AgentRef>,
    /// Network instance name, if the scenario has one.
    pub network: Option<String>,
    /// Fault windows `[start, end)` in schedule order.
    pub(crate) fault_windows: Vec<(f64, f64)>,
    /// Start of the metrics (the run's `t_s`); earlier points are ignored.
    pub(crate) t_start: f64,
    /// Every fault window, network and actuator, for `fault_metrics`.
    pub(crate) fault_specs: Vec<FaultWindowSpec>,
}

/// How the run ended, supplied by the master.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RunInfo {
    /// The run reached its stop time.
    pub(crate) complete: bool,
    /// Why it stopped early (`None` when complete).
    pub(crate) reason: Option<String>,
    /// Last communication time reached.
    pub(crate) t_end_reached: f64,
    /// Wall-clock time of the run.
    pub(crate) wall_time_s: f64,
    /// Simulated duration (`t_end_reached − t_start`).
    pub(crate) sim_duration_s: f64,
}

/// A column of the row, or none: 4 bytes where `Option<usize>` takes 16, so that an agent's
/// columns take a quarter of the cache lines. None is `u32::MAX`, past the end of every row,
/// so that reading it is the row's own bounds check.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Col(u32);

impl Default for Col {
    fn default() -> Col {
        Col::NONE
    }
}

impl Col {
    const NONE: Col = Col(u32::MAX);

    /// Column `i`.
    fn at(i: usize) -> Col {
        Col(Col::narrow(i))
    }

    /// A column index in 4 bytes: the master refuses a row of `u32::MAX` columns or more
    /// (cosim's plan keeps its indices in 32 bits too).
    fn narrow(i: usize) -> u32 {
        u32::try_from(i)
            .ok()
            .filter(|&c| c != u32::MAX)
            .expect("a row of fewer than u32::MAX columns")
    }

    fn index(self) -> Option<usize> {
        (self != Col::NONE).then_some(self.0 as usize)
    }

    fn is_some(self) -> bool {
        self != Col::NONE
    }
}

/// The most dimensions of an agent (a UAV's x, y, z).
const MAX_DIMS: usize = 3;

#[derive(Debug, Clone, Copy, Default)]
struct DimCols {
    pos: Col,
    h: Col,
    zeta: Col,
    form_err: Col,
    lo: Col,
    hi: Col,
    v: Col,
    u: Col,
    xi: Col,
    leader: Col,
    /// The network's certified bound `a<i>_zeta_bound_<d>` (law = 2, docs/model.md#certified-bound).
    bound: Col,
}

#[derive(Debug, Clone, Copy)]
struct DimAcc {
    ratio_max: f64,
    ratio_n: u64,
    est_max: f64,
    est_n: u64,
    viol: u64,
    sat_active: u64,
    sat_n: u64,
    /// Points where |ζp − ζ0| exceeded the certified bound, the smallest B − |ζp − ζ0|,
    /// and the largest |ζp − ζ0|/B.
    bound_viol: u64,
    bound_margin: f64,
    bound_tight: f64,
    bound_n: u64,
}

impl Default for DimAcc {
    fn default() -> Self {
        DimAcc {
            ratio_max: f64::NEG_INFINITY,
            ratio_n: 0,
            est_max: f64::NEG_INFINITY,
            est_n: 0,
            viol: 0,
            sat_active: 0,
            sat_n: 0,
            bound_viol: 0,
            bound_margin: f64::INFINITY,
            bound_tight: f64::NEG_INFINITY,
            bound_n: 0,
        }
    }
}

#[derive(Debug, Clone)]
struct AgentCols {
    instance: String,
    is_uav: bool,
    /// The first [`AgentCols::n_dims`] entries are the agent's dimensions. Inline, not
    /// vectors: an agent's columns and sums are read at every point, and in one block
    /// they take half the cache lines (BENCHMARKS.md, "Cache lines per agent-step").
    dims: [DimCols; MAX_DIMS],
    acc: [DimAcc; MAX_DIMS],
    rho: Col,
    phi: Col,
    theta: Col,
    u1: Col,
    t1: Col,
    t2: Col,
    /// `observer_clamps` (a counter) and `rho_eps`, and the values of the counter, ρ and
    /// ρε at the previous point, for the fault metrics (a rise of ρ or ρε is a
    /// re-initialisation: the paper's performance functions never increase).
    clamps: Col,
    rho_eps: Col,
    last_clamps: f64,
    last_rho: f64,
    last_rho_eps: f64,
    /// Every dim has pos, h_p and leader_p.
    has_formation: bool,
    /// Some dim has form_err, lo and hi.
    has_vppb: bool,
    form_peak: f64,
    form_peak_n: u64,
}

#[derive(Debug, Clone, Copy)]
struct Rms {
    sum_sq: f64,
    n: u64,
}

impl Rms {
    const ZERO: Rms = Rms { sum_sq: 0.0, n: 0 };
    fn add(&mut self, e: f64) {
        self.sum_sq += e * e;
        self.n += 1;
    }
    fn value(&self) -> Option<f64> {
        (self.n > 0).then(|| (self.sum_sq / self.n as f64).sqrt())
    }
}

#[derive(Debug, Clone)]
struct HullState {
    /// (x, y) columns of every UAV.
    uav_xy: Vec<(usize, usize)>,
    /// (x, y) columns of every UGV.
    ugv_xy: Vec<(usize, usize)>,
    pts: Vec<[f64; 2]>,
    hull: Vec<[f64; 2]>,
    margin_now: Vec<f64>,
    snap: [Option<f64>; 3],
    snap_inside: [Vec<bool>; 3],
    range_n: u64,
    inside_n: Vec<u64>,
    min_margin: Vec<f64>,
}

/// Streaming accumulator of the metrics; see the module documentation.
#[derive(Debug, Clone)]
pub(crate) struct MetricsAccumulator {
    t_start: f64,
    agents: Vec<AgentCols>,
    windows: Vec<(f64, f64)>,
    rms_after: Rms,
    rms_outside: Rms,
    rms_windows: Vec<Rms>,
    /// Indices of the windows holding the current point (reused, no allocation per point).
    active_windows: Vec<usize>,
    any_formation: bool,
    hull: Option<HullState>,
    ugv_names: Vec<String>,
    tilt_max: f64,
    true_tilt_max: f64,
    tilt_n: u64,
    thrust_max: f64,
    thrust_n: u64,
    torque_max: f64,
    torque_n: u64,
    /// Deduplicated indices of every column read, for the non-finite check (4 bytes each,
    /// as [`Col`]: the list is read at every point).
    used: Vec<u32>,
    columns: Vec<String>,
    nonfinite: u64,
    first_nonfinite: Option<(usize, f64)>,
    points: u64,
    missing: Vec<String>,
    /// The first loss of a claim while the run goes on (the observer's prescribed
    /// performance, the variable boundary), warned about once each at that moment.
    first_loss: Option<String>,
    first_exit: Option<String>,
    /// What to try when a claim is lost (the step, the algorithm).
    hint: String,
    /// The fault windows' metrics.
    faults: FaultTracker,
}

#[inline]
fn get(row: &[f64], col: Col) -> Option<f64> {
    row.get(col.0 as usize).copied()
}

/// Running maximum that sticks at NaN once a NaN enters.
#[inline]
fn upd_max(acc: &mut f64, n: &mut u64, x: f64) {
    if (x.is_nan() || x > *acc) && !acc.is_nan() {
        *acc = x;
    }
    *n += 1;
}

/// A maximum that sticks at NaN once a NaN enters.
#[inline]
fn sticky_max(acc: &mut f64, x: f64) {
    if (x.is_nan() || x > *acc) && !acc.is_nan() {
        *acc = x;
    }
}

/// Running minimum that sticks at NaN once a NaN enters.
#[inline]
fn upd_min(acc: &mut f64, x: f64) {
    if (x.is_nan() || x < *acc) && !acc.is_nan() {
        *acc = x;
    }
}

/// A running maximum, `None` when nothing entered it.
fn opt_max(m: f64, n: u64) -> Option<f64> {
    (n > 0).then_some(m)
}

#[inline]
fn in_window(t: f64, w: (f64, f64)) -> bool {
    t >= w.0 - TOLERANCE && t < w.1 - TOLERANCE
}

/// Finds columns by name, remembering the ones read (for the non-finite check) and the
/// ones missing (for `missing_columns`, in the order they were first asked for).
struct Lookup<'c> {
    index: HashMap<&'c str, usize>,
    used: Vec<usize>,
    // Sets, not `contains` on the lists: a 900-agent swarm looks up ~25 000 columns.
    used_seen: Vec<bool>,
    missing: Vec<String>,
    missing_seen: HashSet<String>,
}

impl<'c> Lookup<'c> {
    fn new(columns: &'c [String]) -> Self {
        let mut index: HashMap<&str, usize> = HashMap::with_capacity(columns.len());
        for (i, c) in columns.iter().enumerate() {
            index.entry(c.as_str()).or_insert(i);
        }
        Lookup {
            index,
            used: Vec::new(),
            used_seen: vec![false; columns.len()],
            missing: Vec::new(),
            missing_seen: HashSet::new(),
        }
    }

    fn col(&mut self, name: String) -> Col {
        match self.index.get(name.as_str()) {
            Some(&i) => {
                if !std::mem::replace(&mut self.used_seen[i], true) {
                    self.used.push(i);
                }
                Col::at(i)
            }
            None => {
                if self.missing_seen.insert(name.clone()) {
                    self.missing.push(name);
                }
                Col::NONE
            }
        }
    }

    /// A column only the fault metrics read: absent is not a missing column (the keys of
    /// the other metrics stay what they were before the fault metrics).
    fn optional(&mut self, name: &str) -> Col {
        let Some(&i) = self.index.get(name) else {
            return Col::NONE;
        };
        if !std::mem::replace(&mut self.used_seen[i], true) {
            self.used.push(i);
        }
        Col::at(i)
    }
}

impl AgentCols {
    /// `want_counters`: read `observer_clamps` and `rho_eps` (there are fault windows).
    fn new(a: &AgentRef, network: Option<&str>, want_counters: bool, look: &mut Lookup<'_>) -> Self {
        let inst = &a.instance;
        let mut dims = Vec::new();
        for l in dim_names(a.is_uav) {
            let (xi, leader, bound) = match network {
                Some(n) => (
                    look.col(format!("{n}.a{}_xi_p_{l}", a.network_index)),
                    look.col(format!("{n}.leader_p_{l}")),
                    look.optional(&format!("{n}.a{}_zeta_bound_{l}", a.network_index)),
                ),
                None => (Col::NONE, Col::NONE, Col::NONE),
            };
            dims.push(DimCols {
                pos: look.col(format!("{inst}.pos_{l}")),
                h: look.col(format!("{inst}.h_p_{l}")),
                zeta: look.col(format!("{inst}.zeta_p_{l}")),
                form_err: look.col(format!("{inst}.form_err_{l}")),
                lo: look.col(format!("{inst}.vppb_lo_{l}")),
                hi: look.col(format!("{inst}.vppb_hi_{l}")),
                v: look.col(format!("{inst}.v_{l}")),
                u: look.col(format!("{inst}.u_{l}")),
                xi,
                leader,
                bound,
            });
        }
        let rho = look.col(format!("{inst}.rho"));
        let (phi, theta, u1, t1, t2) = if a.is_uav {
            (
                look.col(format!("{inst}.phi")),
                look.col(format!("{inst}.theta")),
                look.col(format!("{inst}.U1")),
                Col::NONE,
                Col::NONE,
            )
        } else {
            (
                Col::NONE,
                Col::NONE,
                Col::NONE,
                look.col(format!("{inst}.T1")),
                look.col(format!("{inst}.T2")),
            )
        };
        let (clamps, rho_eps) = if want_counters {
            (
                look.optional(&format!("{inst}.observer_clamps")),
                look.optional(&format!("{inst}.rho_eps")),
            )
        } else {
            (Col::NONE, Col::NONE)
        };
        let has_formation = dims
            .iter()
            .all(|d| d.pos.is_some() && d.h.is_some() && d.leader.is_some());
        let has_vppb = dims
            .iter()
            .any(|d| d.form_err.is_some() && d.lo.is_some() && d.hi.is_some());
        let n_dims = dims.len();
        let mut inline = [DimCols::default(); MAX_DIMS];
        inline[..n_dims].copy_from_slice(&dims);
        AgentCols {
            instance: inst.clone(),
            is_uav: a.is_uav,
            dims: inline,
            acc: [DimAcc::default(); MAX_DIMS],
            rho,
            phi,
            theta,
            u1,
            t1,
            t2,
            clamps,
            rho_eps,
            last_clamps: 0.0,
            last_rho: f64::NAN,
            last_rho_eps: f64::NAN,
            has_formation,
            has_vppb,
            form_peak: f64::NEG_INFINITY,
            form_peak_n: 0,
        }
    }
}

impl AgentCols {
    /// The agent's dimensions: x, y (and z for a UAV).
    fn n_dims(&self) -> usize {
        dim_names(self.is_uav).len()
    }

    fn dims(&self) -> &[DimCols] {
        &self.dims[..self.n_dims()]
    }

    fn acc(&self) -> &[DimAcc] {
        &self.acc[..self.n_dims()]
    }
}

impl HullState {
    /// `None` without UAVs, or when some agent's XY position is not a column.
    fn new(agents: &[AgentCols]) -> Option<Self> {
        let xy = |a: &AgentCols| -> Option<(usize, usize)> {
            Some((a.dims()[0].pos.index()?, a.dims()[1].pos.index()?))
        };
        let uav_xy: Vec<_> = agents
            .iter()
            .filter(|a| a.is_uav)
            .map(xy)
            .collect::<Option<_>>()?;
        let ugv_xy: Vec<_> = agents
            .iter()
            .filter(|a| !a.is_uav)
            .map(xy)
            .collect::<Option<_>>()?;
        if uav_xy.is_empty() {
            return None;
        }
        let nu = uav_xy.len();
        let ng = ugv_xy.len();
        Some(HullState {
            pts: vec![[0.0; 2]; nu],
            hull: Vec::with_capacity(2 * nu + 2),
            margin_now: vec![0.0; ng],
            snap: [None; 3],
            snap_inside: [vec![false; ng], vec![false; ng], vec![false; ng]],
            range_n: 0,
            inside_n: vec![0; ng],
            min_margin: vec![f64::INFINITY; ng],
            uav_xy,
            ugv_xy,
        })
    }

    fn totals(&self) -> HullTotals {
        let mut inside = BTreeMap::new();
        let mut snap_t = BTreeMap::new();
        for ((key, snap), snap_inside) in HULL_KEYS.iter().zip(&self.snap).zip(&self.snap_inside) {
            inside.insert(key.to_string(), snap.map(|_| snap_inside.clone()));
            snap_t.insert(key.to_string(), *snap);
        }
        let in_range = self.range_n > 0;
        let fraction = in_range.then(|| {
            self.inside_n
                .iter()
                .map(|&n| n as f64 / self.range_n as f64)
                .collect::<Vec<_>>()
        });
        let min_per: Option<Vec<Option<f64>>> =
            in_range.then(|| self.min_margin.iter().map(|&m| Some(m)).collect());
        let mut min: Option<f64> = None;
        if in_range {
            for &m in &self.min_margin {
                min = Some(match min {
                    None => m,
                    Some(a) if a.is_nan() || m.is_nan() => f64::NAN,
                    Some(a) => a.min(m),
                });
            }
        }
        HullTotals {
            inside,
            snap_t,
            fraction,
            min,
            min_per,
        }
    }

    fn observe(&mut self, t: f64, row: &[f64]) {
        let want_snap =
            (0..HULL_TIMES.len()).any(|k| self.snap[k].is_none() && t >= HULL_TIMES[k] - TOLERANCE);
        let in_range = t >= HULL_RANGE.0 - TOLERANCE && t <= HULL_RANGE.1 + TOLERANCE;
        if !want_snap && !in_range {
            return;
        }
        let mut finite = true;
        for (p, &(ix, iy)) in self.pts.iter_mut().zip(&self.uav_xy) {
            let x = row.get(ix).copied().unwrap_or(f64::NAN);
            let y = row.get(iy).copied().unwrap_or(f64::NAN);
            finite &= x.is_finite() && y.is_finite();
            *p = [x, y];
        }
        if finite {
            convex_hull_into(&mut self.pts, &mut self.hull);
        }
        for (m, &(ix, iy)) in self.margin_now.iter_mut().zip(&self.ugv_xy) {
            let q = [
                row.get(ix).copied().unwrap_or(f64::NAN),
                row.get(iy).copied().unwrap_or(f64::NAN),
            ];
            *m = if finite && q[0].is_finite() && q[1].is_finite() {
                signed_margin(&self.hull, q)
            } else {
                f64::NAN
            };
        }
        for ((target, snap), snap_inside) in HULL_TIMES
            .iter()
            .zip(self.snap.iter_mut())
            .zip(self.snap_inside.iter_mut())
        {
            if snap.is_none() && t >= target - TOLERANCE {
                *snap = Some(t);
                for (s, &m) in snap_inside.iter_mut().zip(&self.margin_now) {
                    *s = m > 0.0;
                }
            }
        }
        if in_range {
            self.range_n += 1;
            for ((n, min), &m) in self
                .inside_n
                .iter_mut()
                .zip(self.min_margin.iter_mut())
                .zip(&self.margin_now)
            {
                if m > 0.0 {
                    *n += 1;
                }
                upd_min(min, m);
            }
        }
    }
}

impl MetricsAccumulator {
    /// `columns` are "instance.variable" names in row order.
    pub(crate) fn new(columns: &[String], info: &MetricsInfo) -> Self {
        let mut look = Lookup::new(columns);
        let agents: Vec<AgentCols> = info
            .agents
            .iter()
            .map(|a| {
                AgentCols::new(
                    a,
                    info.network.as_deref(),
                    !info.fault_specs.is_empty(),
                    &mut look,
                )
            })
            .collect();
        let Lookup {
            mut used,
            mut missing,
            ..
        } = look;
        if info.network.is_none() {
            missing.push("<no network instance: xi_p and leader_p columns>".to_string());
        }
        let ugv_names: Vec<String> = agents
            .iter()
            .filter(|a| !a.is_uav)
            .map(|a| a.instance.clone())
            .collect();
        let hull = HullState::new(&agents);
        let faults = FaultTracker::new(
            &info.fault_specs,
            agents.iter().map(|a| (a.instance.clone(), a.is_uav)).collect(),
        );
        used.sort_unstable();
        let used = used.into_iter().map(Col::narrow).collect();
        MetricsAccumulator {
            t_start: info.t_start,
            any_formation: agents.iter().any(|a| a.has_formation),
            agents,
            windows: info.fault_windows.clone(),
            rms_after: Rms::ZERO,
            rms_outside: Rms::ZERO,
            rms_windows: vec![Rms::ZERO; info.fault_windows.len()],
            active_windows: Vec::with_capacity(info.fault_windows.len()),
            hull,
            ugv_names,
            tilt_max: f64::NEG_INFINITY,
            true_tilt_max: f64::NEG_INFINITY,
            tilt_n: 0,
            thrust_max: f64::NEG_INFINITY,
            thrust_n: 0,
            torque_max: f64::NEG_INFINITY,
            torque_n: 0,
            used,
            columns: columns.to_vec(),
            nonfinite: 0,
            first_nonfinite: None,
            points: 0,
            missing,
            first_loss: None,
            first_exit: None,
            hint: "a smaller step or the Gauss-Seidel algorithm may help".into(),
            faults,
        }
    }

    /// Sets what the warning of a lost claim suggests (e.g. the step and the algorithm).
    pub(crate) fn set_hint(&mut self, hint: String) {
        self.hint = hint;
    }

    /// The first claim lost so far, if any (for `--stop-on-claim-failure`).
    pub(crate) fn first_claim_lost(&self) -> Option<&str> {
        self.first_loss.as_deref().or(self.first_exit.as_deref())
    }

    /// The columns [`MetricsAccumulator::observe`] reads, ascending.
    pub(crate) fn used_columns(&self) -> Vec<usize> {
        self.used.iter().map(|&i| i as usize).collect()
    }

    /// Called at EVERY communication point (hot path: no allocation, O(columns used)).
    pub(crate) fn observe(&mut self, t: f64, row: &[f64]) {
        if t.is_nan() || t < self.t_start - TOLERANCE {
            return;
        }
        self.points += 1;

        for &i in &self.used {
            let i = i as usize;
            if let Some(&x) = row.get(i) {
                if !x.is_finite() {
                    self.nonfinite += 1;
                    if self.first_nonfinite.is_none() {
                        self.first_nonfinite = Some((i, t));
                    }
                }
            }
        }

        let after10 = t >= FORMATION_FROM - TOLERANCE;
        // The windows holding t, found once per point rather than once per agent.
        self.active_windows.clear();
        for (k, &w) in self.windows.iter().enumerate() {
            if in_window(t, w) {
                self.active_windows.push(k);
            }
        }
        let in_any_window = !self.active_windows.is_empty();
        // What the fault windows need of this point, over all agents.
        let track = !self.faults.is_empty();
        let mut sample = PointSample::EMPTY;

        for (ai, a) in self.agents.iter_mut().enumerate() {
            let rho = get(row, a.rho);
            let mut e2 = 0.0;
            let mut agent = AgentSample {
                observer_ratio: None,
                objective_ratio: None,
            };
            let n_dims = a.n_dims();
            for (k, (d, acc)) in a.dims[..n_dims].iter().zip(&mut a.acc[..n_dims]).enumerate() {
                // only the (rare) first-loss warnings name the dimension
                let dim = || dim_names(a.is_uav).get(k).copied().unwrap_or("?");
                let leader = get(row, d.leader);
                if let Some(rho) = rho {
                    if let Some(xi) = get(row, d.xi) {
                        let ratio = (xi / rho).abs();
                        upd_max(&mut acc.ratio_max, &mut acc.ratio_n, ratio);
                        if track {
                            sticky_max(agent.observer_ratio.get_or_insert(f64::NEG_INFINITY), ratio);
                            sticky_max(&mut sample.ratio_max, ratio);
                            if (ratio >= 1.0 || ratio.is_nan()) && sample.ratio_loss.is_none() {
                                sample.ratio_loss = Some((ai, k));
                            }
                        }
                        // NaN counts as a loss.
                        if (ratio >= 1.0 || ratio.is_nan()) && self.first_loss.is_none() {
                            let what = format!(
                                "t = {} s: {} lost the observer's prescribed performance in {} \
                                 (|xi_p/rho| = {ratio:.4} >= 1; the agent clamps it and goes on)",
                                cosim::scenario::shortest(t),
                                a.instance,
                                dim()
                            );
                            log::warn!("{what}; {}", self.hint);
                            self.first_loss = Some(what);
                        }
                    }
                    if let (Some(z), Some(l)) = (get(row, d.zeta), leader) {
                        let objective = (z - l).abs() / rho;
                        upd_max(&mut acc.est_max, &mut acc.est_n, objective);
                        if track {
                            sticky_max(agent.objective_ratio.get_or_insert(f64::NEG_INFINITY), objective);
                        }
                    }
                }
                if let (Some(z), Some(l), Some(b)) = (get(row, d.zeta), leader, get(row, d.bound)) {
                    let err = (z - l).abs();
                    acc.bound_n += 1;
                    // Negated so that NaN counts as a violation.
                    if !matches!(
                        err.partial_cmp(&b),
                        Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
                    ) {
                        acc.bound_viol += 1;
                    }
                    acc.bound_margin = acc.bound_margin.min(b - err);
                    sticky_max(&mut acc.bound_tight, err / b);
                }
                if let (Some(e), Some(lo), Some(hi)) = (get(row, d.form_err), get(row, d.lo), get(row, d.hi))
                {
                    // Negated so that NaN counts as a violation.
                    if !(lo < e && e < hi) {
                        acc.viol += 1;
                        if track {
                            sample.vppb += 1;
                            sample.vppb_first.get_or_insert((ai, k));
                        }
                        if self.first_exit.is_none() {
                            let what = format!(
                                "t = {} s: the formation error of {} in {} left its variable \
                                 boundary ({e:.4e} outside ({lo:.4e}, {hi:.4e}))",
                                cosim::scenario::shortest(t),
                                a.instance,
                                dim()
                            );
                            log::warn!("{what}; {}", self.hint);
                            self.first_exit = Some(what);
                        }
                    }
                }
                if let (Some(v), Some(u)) = (get(row, d.v), get(row, d.u)) {
                    acc.sat_n += 1;
                    if (u - v).abs() > SAT_EPS {
                        acc.sat_active += 1;
                    }
                }
                if a.has_formation {
                    if let (Some(p), Some(h), Some(l)) = (get(row, d.pos), get(row, d.h), leader) {
                        let c = p - h - l;
                        e2 += c * c;
                    } else {
                        // Short row: poison this point's error.
                        e2 = f64::NAN;
                    }
                }
            }
            if a.has_formation {
                let e = e2.sqrt();
                if after10 {
                    upd_max(&mut a.form_peak, &mut a.form_peak_n, e);
                    self.rms_after.add(e);
                    if !in_any_window {
                        self.rms_outside.add(e);
                    }
                }
                for &k in &self.active_windows {
                    self.rms_windows[k].add(e);
                }
                if track {
                    if (e.is_nan() || e > sample.err_max) && !sample.err_max.is_nan() {
                        sample.err_max = e;
                        sample.err_agent = ai;
                    }
                    sample.has_err = true;
                }
            }
            if track {
                self.faults.observe_agent(t, ai, &agent);
                // The counters only grow; a rise since the previous point is an event.
                if let Some(c) = get(row, a.clamps) {
                    if c > a.last_clamps {
                        sample.clamps += 1;
                        sample.clamp_first.get_or_insert(ai);
                    }
                    a.last_clamps = c;
                }
                // NaN at the first point: no rise.
                for (col, last) in [(a.rho, &mut a.last_rho), (a.rho_eps, &mut a.last_rho_eps)] {
                    if let Some(r) = get(row, col) {
                        *sample.reinits.get_or_insert(0) += u64::from(r > *last);
                        *last = r;
                    }
                }
            }
            if a.is_uav {
                if let (Some(phi), Some(theta)) = (get(row, a.phi), get(row, a.theta)) {
                    let tilt = phi.abs().max(theta.abs());
                    let tilt = if phi.is_nan() || theta.is_nan() {
                        f64::NAN
                    } else {
                        tilt
                    };
                    let true_tilt = (phi.cos() * theta.cos()).clamp(-1.0, 1.0).acos();
                    let mut n = 0;
                    upd_max(&mut self.tilt_max, &mut self.tilt_n, tilt.to_degrees());
                    upd_max(&mut self.true_tilt_max, &mut n, true_tilt.to_degrees());
                }
                if let Some(u1) = get(row, a.u1) {
                    upd_max(&mut self.thrust_max, &mut self.thrust_n, u1);
                }
            } else {
                for tq in [get(row, a.t1), get(row, a.t2)].into_iter().flatten() {
                    upd_max(&mut self.torque_max, &mut self.torque_n, tq.abs());
                }
            }
        }

        if let Some(h) = &mut self.hull {
            h.observe(t, row);
        }
        if track {
            self.faults.observe(t, &sample);
        }
    }

    /// Turns the counters into the report.
    pub(crate) fn finish(self, run: &RunInfo) -> MetricsReport {
        let agents = AgentTotals::of(&self.agents);
        let (hull_inside, hull_snapshot_t, hull_fraction, hull_min, hull_min_per) =
            match self.hull.as_ref().map(HullState::totals) {
                None => (None, None, None, None, None),
                Some(h) => (Some(h.inside), Some(h.snap_t), h.fraction, h.min, h.min_per),
            };
        let formation_rms_after = if self.any_formation {
            self.rms_after.value()
        } else {
            None
        };
        let formation_windows = self
            .any_formation
            .then(|| self.rms_windows.iter().map(Rms::value).collect::<Vec<_>>());
        let formation_outside = if self.any_formation {
            self.rms_outside.value()
        } else {
            None
        };

        let real_time_factor = (run.wall_time_s > 0.0 && run.wall_time_s.is_finite())
            .then(|| run.sim_duration_s / run.wall_time_s);

        let first_nonfinite = self.first_nonfinite.map(|(i, t)| {
            let name = self.columns.get(i).map(String::as_str).unwrap_or("?");
            format!("{name} at t = {t}")
        });

        let mut report = MetricsReport {
            complete: run.complete,
            reason: run.reason.clone(),
            t_end_reached: run.t_end_reached,
            wall_time_s: run.wall_time_s,
            sim_duration_s: run.sim_duration_s,
            real_time_factor,
            t_start: self.t_start,
            points_observed: self.points,
            observer_max_ratio: agents.observer_max,
            observer_max_ratio_per_agent: agents.observer_per,
            observer_max_estimate_ratio: agents.est_max,
            observer_max_estimate_ratio_per_agent: agents.est_per,
            vppb_violations: agents.viol_total,
            vppb_violations_per_agent: agents.viol_per,
            formation_peak_after_10s_m: agents.peak,
            formation_peak_after_10s_per_agent_m: agents.peak_per,
            formation_rms_after_10s_m: formation_rms_after,
            fault_windows: self.windows.clone(),
            formation_rms_fault_windows_m: formation_windows,
            formation_rms_outside_faults_m: formation_outside,
            hull_ugvs: self.ugv_names.clone(),
            hull_inside,
            hull_snapshot_t,
            hull_fraction_10_35: hull_fraction,
            hull_min_margin_m: hull_min,
            hull_min_margin_per_ugv_m: hull_min_per,
            saturation_fraction: agents.sat,
            max_tilt_deg: opt_max(self.tilt_max, self.tilt_n),
            max_true_tilt_deg: opt_max(self.true_tilt_max, self.tilt_n),
            max_thrust_n: opt_max(self.thrust_max, self.thrust_n),
            max_wheel_torque_nm: opt_max(self.torque_max, self.torque_n),
            nonfinite_values: self.nonfinite,
            first_nonfinite,
            missing_columns: self.missing.clone(),
            claims: Vec::new(),
            claims_pass: false,
            checks: Vec::new(),
            checks_pass: None,
            fault_metrics: self.faults.finish(),
            certified_bound_violations: None,
            certified_bound_min_margin_m: None,
            certified_bound_max_tightness: None,
            fault_windows_not_recovered: None,
            fault_recovery_worst_s: None,
        };
        if !report.fault_metrics.is_empty() {
            let f = &report.fault_metrics;
            report.fault_windows_not_recovered =
                Some(f.iter().filter(|w| !w.recovered_within_tolerance).count() as u64);
            // Counted from the end of the last window overlapping it: a formation cannot be
            // back while another fault is still on (harsh.toml's actuator window sits inside
            // its network window).
            report.fault_recovery_worst_s = f
                .iter()
                .filter_map(|w| {
                    let end = f
                        .iter()
                        .filter(|o| o.start_s < w.end_s && w.start_s < o.end_s)
                        .fold(w.end_s, |e, o| e.max(o.end_s));
                    w.recovered_within_tolerance_at_s.map(|at| (at - end).max(0.0))
                })
                .reduce(f64::max);
        }
        let bounded: Vec<&DimAcc> = self
            .agents
            .iter()
            .flat_map(|a| a.acc())
            .filter(|d| d.bound_n > 0)
            .collect();
        if !bounded.is_empty() {
            report.certified_bound_violations = Some(bounded.iter().map(|d| d.bound_viol).sum());
            report.certified_bound_min_margin_m = Some(
                bounded
                    .iter()
                    .map(|d| d.bound_margin)
                    .fold(f64::INFINITY, f64::min),
            );
            report.certified_bound_max_tightness = Some(
                bounded
                    .iter()
                    .map(|d| d.bound_tight)
                    .fold(f64::NEG_INFINITY, f64::max),
            );
        }
        report.claims = claims::build_claims(&report);
        report.claims_pass = claims::claims_pass(&report.claims);
        report
    }
}

/// The per-agent counters, as the report's maxima, counts and per-agent maps.
struct AgentTotals {
    observer_max: Option<f64>,
    est_max: Option<f64>,
    observer_per: BTreeMap<String, Vec<Option<f64>>>,
    est_per: BTreeMap<String, Vec<Option<f64>>>,
    viol_total: Option<u64>,
    viol_per: BTreeMap<String, Option<u64>>,
    sat: BTreeMap<String, Option<f64>>,
    peak: Option<f64>,
    peak_per: BTreeMap<String, Option<f64>>,
}

impl AgentTotals {
    fn of(agents: &[AgentCols]) -> Self {
        // A NaN in any agent makes the maximum over agents NaN.
        let combine = |acc: &mut Option<f64>, x: Option<f64>| {
            if let Some(x) = x {
                *acc = Some(match *acc {
                    None => x,
                    Some(a) if a.is_nan() || x.is_nan() => f64::NAN,
                    Some(a) => a.max(x),
                });
            }
        };
        let mut t = AgentTotals {
            observer_max: None,
            est_max: None,
            observer_per: BTreeMap::new(),
            est_per: BTreeMap::new(),
            viol_total: None,
            viol_per: BTreeMap::new(),
            sat: BTreeMap::new(),
            peak: None,
            peak_per: BTreeMap::new(),
        };
        for a in agents {
            let ratios: Vec<Option<f64>> = a.acc().iter().map(|d| opt_max(d.ratio_max, d.ratio_n)).collect();
            let ests: Vec<Option<f64>> = a.acc().iter().map(|d| opt_max(d.est_max, d.est_n)).collect();
            for &r in &ratios {
                combine(&mut t.observer_max, r);
            }
            for &r in &ests {
                combine(&mut t.est_max, r);
            }
            t.observer_per.insert(a.instance.clone(), ratios);
            t.est_per.insert(a.instance.clone(), ests);

            let viol = a.has_vppb.then(|| a.acc().iter().map(|d| d.viol).sum::<u64>());
            if let Some(v) = viol {
                *t.viol_total.get_or_insert(0) += v;
            }
            t.viol_per.insert(a.instance.clone(), viol);

            for (l, d) in dim_names(a.is_uav).iter().zip(a.acc()) {
                let f = (d.sat_n > 0).then(|| d.sat_active as f64 / d.sat_n as f64);
                t.sat.insert(format!("{}.{l}", a.instance), f);
            }

            let p = if a.has_formation {
                opt_max(a.form_peak, a.form_peak_n)
            } else {
                None
            };
            combine(&mut t.peak, p);
            t.peak_per.insert(a.instance.clone(), p);
        }
        t
    }
}

/// The hull counters as the report's values.
struct HullTotals {
    inside: BTreeMap<String, Option<Vec<bool>>>,
    snap_t: BTreeMap<String, Option<f64>>,
    fraction: Option<Vec<f64>>,
    min: Option<f64>,
    min_per: Option<Vec<Option<f64>>>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic run: named columns, rows set by name.
    struct Synth {
        columns: Vec<String>,
        index: HashMap<String, usize>,
    }

    impl Synth {
        fn new(cols: &[String]) -> Self {
            let index = cols.iter().enumerate().map(|(i, c)| (c.clone(), i)).collect();
            Synth {
                columns: cols.to_vec(),
                index,
            }
        }
        fn row(&self, values: &[(&str, f64)]) -> Vec<f64> {
            let mut r = vec![0.0; self.columns.len()];
            for (k, v) in values {
                r[self.index[*k]] = *v;
            }
            r
        }
    }

    fn agent(instance: &str, idx: usize, is_uav: bool) -> AgentRef {
        AgentRef {
            instance: instance.to_string(),
            network_index: idx,
            is_uav,
        }
    }

    fn info(agents: Vec<AgentRef>, windows: Vec<(f64, f64)>) -> MetricsInfo {
        MetricsInfo {
            agents,
            network: Some("network".to_string()),
            fault_windows: windows,
            t_start: 0.001,
            fault_specs: Vec::new(),
        }
    }

    /// Every column the metrics read, for the given agents.
    fn all_columns(agents: &[AgentRef]) -> Vec<String> {
        let mut c = Vec::new();
        for a in agents {
            let i = &a.instance;
            for l in dim_names(a.is_uav) {
                for v in ["pos", "h_p", "zeta_p", "form_err", "vppb_lo", "vppb_hi", "v", "u"] {
                    c.push(format!("{i}.{v}_{l}"));
                }
                c.push(format!("network.a{}_xi_p_{l}", a.network_index));
                let lead = format!("network.leader_p_{l}");
                if !c.contains(&lead) {
                    c.push(lead);
                }
            }
            c.push(format!("{i}.rho"));
            if a.is_uav {
                c.extend(["phi", "theta", "U1"].map(|v| format!("{i}.{v}")));
            } else {
                c.extend(["T1", "T2"].map(|v| format!("{i}.{v}")));
            }
        }
        c
    }

    fn run_info() -> RunInfo {
        RunInfo {
            complete: true,
            reason: None,
            t_end_reached: 40.0,
            wall_time_s: 2.0,
            sim_duration_s: 39.999,
        }
    }

    /// Boundary wide open so that only the tested metric matters.
    fn quiet<'a>(agents: &'a [AgentRef], v: &mut Vec<(String, f64)>) -> &'a [AgentRef] {
        for a in agents {
            for l in dim_names(a.is_uav) {
                v.push((format!("{}.vppb_lo_{l}", a.instance), -1.0));
                v.push((format!("{}.vppb_hi_{l}", a.instance), 1.0));
            }
            v.push((format!("{}.rho", a.instance), 1.0));
        }
        agents
    }

    fn row_of(s: &Synth, agents: &[AgentRef], values: &[(String, f64)]) -> Vec<f64> {
        let mut v: Vec<(String, f64)> = Vec::new();
        quiet(agents, &mut v);
        v.extend_from_slice(values);
        let refs: Vec<(&str, f64)> = v.iter().map(|(k, x)| (k.as_str(), *x)).collect();
        s.row(&refs)
    }

    fn kv(k: &str, v: f64) -> (String, f64) {
        (k.to_string(), v)
    }

    #[test]
    fn observer_ratio_max_per_agent_and_dim() {
        let agents = vec![agent("uav1", 1, true), agent("ugv6", 6, false)];
        let cols = all_columns(&agents);
        let s = Synth::new(&cols);
        let mut m = MetricsAccumulator::new(&cols, &info(agents.clone(), vec![]));
        // Before t_start: ignored, even though the ratio is huge.
        m.observe(0.0, &row_of(&s, &agents, &[kv("network.a1_xi_p_x", 50.0)]));
        m.observe(
            0.001,
            &row_of(
                &s,
                &agents,
                &[
                    kv("uav1.rho", 2.0),
                    kv("network.a1_xi_p_x", -1.0), // 0.5
                    kv("network.a1_xi_p_z", 0.2),  // 0.1
                    kv("network.a6_xi_p_y", 0.3),  // 0.3 (ugv rho = 1)
                    kv("uav1.zeta_p_x", 1.5),
                    kv("network.leader_p_x", 1.0), // |0.5|/2 = 0.25
                    kv("ugv6.zeta_p_x", 1.0),
                ],
            ),
        );
        m.observe(
            0.002,
            &row_of(
                &s,
                &agents,
                &[
                    kv("uav1.rho", 0.5),
                    kv("network.a1_xi_p_y", 0.35), // 0.7
                    kv("network.a6_xi_p_y", -0.1),
                ],
            ),
        );
        let r = m.finish(&run_info());
        assert_eq!(r.observer_max_ratio, Some(0.7));
        let uav = &r.observer_max_ratio_per_agent["uav1"];
        assert_eq!(uav, &vec![Some(0.5), Some(0.7), Some(0.1)]);
        assert_eq!(r.observer_max_ratio_per_agent["ugv6"], vec![Some(0.0), Some(0.3)]);
        assert_eq!(r.observer_max_estimate_ratio, Some(0.25));
        assert_eq!(r.points_observed, 2);
        let c = &r.claims[0];
        assert!(c.pass && c.evaluated && c.name == "observer_max_ratio");

        // A ratio ≥ 1 fails the claim.
        let mut m = MetricsAccumulator::new(&cols, &info(agents.clone(), vec![]));
        m.observe(1.0, &row_of(&s, &agents, &[kv("network.a6_xi_p_x", 1.0)]));
        let r = m.finish(&run_info());
        assert_eq!(r.observer_max_ratio, Some(1.0));
        assert!(!r.claims[0].pass);
        assert!(!r.claims_pass);
    }

    #[test]
    fn vppb_violation_count_is_strict() {
        let agents = vec![agent("uav1", 1, true), agent("ugv6", 6, false)];
        let cols = all_columns(&agents);
        let s = Synth::new(&cols);
        let mut m = MetricsAccumulator::new(&cols, &info(agents.clone(), vec![]));
        // inside: no violation
        m.observe(1.0, &row_of(&s, &agents, &[kv("uav1.form_err_x", 0.99)]));
        // on the boundary (strict): violation; below lo: violation
        m.observe(
            2.0,
            &row_of(
                &s,
                &agents,
                &[kv("uav1.form_err_x", 1.0), kv("uav1.form_err_z", -1.5)],
            ),
        );
        // UGV above hi, with a moving boundary
        m.observe(
            3.0,
            &row_of(
                &s,
                &agents,
                &[
                    kv("ugv6.vppb_lo_y", 0.5),
                    kv("ugv6.vppb_hi_y", 0.7),
                    kv("ugv6.form_err_y", 0.6),
                    kv("ugv6.form_err_x", 1.2),
                ],
            ),
        );
        let r = m.finish(&run_info());
        assert_eq!(r.vppb_violations, Some(3));
        assert_eq!(r.vppb_violations_per_agent["uav1"], Some(2));
        assert_eq!(r.vppb_violations_per_agent["ugv6"], Some(1));
        let c = r.claims.iter().find(|c| c.name == "vppb_violations").unwrap();
        assert!(c.evaluated && !c.pass);
        assert_eq!(c.value, Some(3.0));

        // No violation passes.
        let mut m = MetricsAccumulator::new(&cols, &info(agents.clone(), vec![]));
        m.observe(1.0, &row_of(&s, &agents, &[]));
        let r = m.finish(&run_info());
        assert_eq!(r.vppb_violations, Some(0));
        assert!(r.claims[1].pass);
    }

    fn square_agents() -> Vec<AgentRef> {
        vec![
            agent("uav1", 1, true),
            agent("uav2", 2, true),
            agent("uav3", 3, true),
            agent("uav4", 4, true),
            agent("ugv6", 6, false),
            agent("ugv7", 7, false),
        ]
    }

    /// UAVs on the square (±1, ±1), UGV6 at (x6, 0), UGV7 at (x7, 0).
    fn square_row(s: &Synth, agents: &[AgentRef], x6: f64, x7: f64) -> Vec<f64> {
        let corners = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)];
        let mut v = Vec::new();
        for (k, (x, y)) in corners.iter().enumerate() {
            v.push(kv(&format!("uav{}.pos_x", k + 1), *x));
            v.push(kv(&format!("uav{}.pos_y", k + 1), *y));
            // Formation offsets equal to the positions: zero formation error.
            v.push(kv(&format!("uav{}.h_p_x", k + 1), *x));
            v.push(kv(&format!("uav{}.h_p_y", k + 1), *y));
        }
        v.push(kv("ugv6.pos_x", x6));
        v.push(kv("ugv7.pos_x", x7));
        v.push(kv("ugv6.h_p_x", x6));
        v.push(kv("ugv7.h_p_x", x7));
        row_of(s, agents, &v)
    }

    #[test]
    fn hull_inside_and_outside_a_square() {
        let agents = square_agents();
        let cols = all_columns(&agents);
        let s = Synth::new(&cols);
        let mut m = MetricsAccumulator::new(&cols, &info(agents.clone(), vec![]));
        // 10 s reached a hair early (t0 + k·h rounding).
        m.observe(10.0 - 1e-12, &square_row(&s, &agents, 0.0, 2.0));
        m.observe(20.0, &square_row(&s, &agents, 0.5, 0.9));
        let r = m.finish(&run_info());
        let hi = r.hull_inside.as_ref().unwrap();
        assert_eq!(hi["10"], Some(vec![true, false]));
        assert_eq!(hi["20"], Some(vec![true, true]));
        assert_eq!(hi["30"], None);
        assert_eq!(r.hull_ugvs, vec!["ugv6".to_string(), "ugv7".to_string()]);
        assert_eq!(r.hull_snapshot_t.as_ref().unwrap()["20"], Some(20.0));
        // margins: ugv6 min(1, 0.5) = 0.5, ugv7 min(-1, 0.1) = -1
        let per = r.hull_min_margin_per_ugv_m.clone().unwrap();
        assert!((per[0].unwrap() - 0.5).abs() < 1e-12);
        assert!((per[1].unwrap() + 1.0).abs() < 1e-12);
        assert!((r.hull_min_margin_m.unwrap() + 1.0).abs() < 1e-12);
        let names: Vec<_> = r.claims.iter().map(|c| c.name.as_str()).collect();
        let c10 = &r.claims[names
            .iter()
            .position(|&n| n == "hull_inside_10s_all_ugvs")
            .unwrap()];
        let c20 = &r.claims[names
            .iter()
            .position(|&n| n == "hull_inside_20s_all_ugvs")
            .unwrap()];
        let c30 = &r.claims[names
            .iter()
            .position(|&n| n == "hull_inside_30s_all_ugvs")
            .unwrap()];
        assert!(!c10.pass && c10.value == Some(1.0) && c10.threshold == 2.0);
        assert!(c20.pass);
        assert!(!c30.evaluated && !c30.pass);
    }

    #[test]
    fn hull_fraction_counts_points_in_10_35() {
        let agents = square_agents();
        let cols = all_columns(&agents);
        let s = Synth::new(&cols);
        let mut m = MetricsAccumulator::new(&cols, &info(agents.clone(), vec![]));
        // Outside [10, 35]: not counted, even when outside the hull.
        m.observe(5.0, &square_row(&s, &agents, 5.0, 5.0));
        // 10 points in range: ugv6 inside at 3, ugv7 inside at all.
        for k in 0..10 {
            let t = 10.0 + 2.5 * k as f64; // 10 .. 32.5
            let x6 = if k < 3 { 0.0 } else { 3.0 };
            m.observe(t, &square_row(&s, &agents, x6, 0.2));
        }
        m.observe(35.0, &square_row(&s, &agents, 0.0, 0.2)); // 11th, both inside
        m.observe(36.0, &square_row(&s, &agents, 5.0, 5.0)); // after 35 s: not counted
        let r = m.finish(&run_info());
        let f = r.hull_fraction_10_35.unwrap();
        assert!((f[0] - 4.0 / 11.0).abs() < 1e-12, "{f:?}");
        assert_eq!(f[1], 1.0);
        assert!((r.hull_min_margin_m.unwrap() + 2.0).abs() < 1e-12);
    }

    #[test]
    fn a_ugv_on_a_degenerate_uav_hull_is_not_inside() {
        // Collinear UAVs: the UGV on their segment is not inside.
        let agents = vec![
            agent("uav1", 1, true),
            agent("uav2", 2, true),
            agent("uav3", 3, true),
            agent("ugv6", 6, false),
        ];
        let cols = all_columns(&agents);
        let s = Synth::new(&cols);
        let mut m = MetricsAccumulator::new(&cols, &info(agents.clone(), vec![]));
        let row = row_of(
            &s,
            &agents,
            &[
                kv("uav1.pos_x", -1.0),
                kv("uav2.pos_x", 1.0),
                kv("uav3.pos_x", 0.5),
            ],
        );
        m.observe(10.0, &row);
        let r = m.finish(&run_info());
        assert_eq!(r.hull_inside.unwrap()["10"], Some(vec![false]));
        assert_eq!(r.hull_min_margin_m, Some(0.0));
    }

    #[test]
    fn formation_rms_per_window_and_outside() {
        let agents = vec![agent("uav1", 1, true), agent("ugv6", 6, false)];
        let cols = all_columns(&agents);
        let s = Synth::new(&cols);
        let windows = vec![(10.0, 15.0), (20.0, 25.0)];
        let mut m = MetricsAccumulator::new(&cols, &info(agents.clone(), windows.clone()));
        // e vector for uav1 = pos − h − leader; ugv6 error zero unless set.
        let pt = |e_uav: (f64, f64, f64), e_ugv: f64| {
            row_of(
                &s,
                &agents,
                &[
                    kv("network.leader_p_x", 1.0),
                    kv("network.leader_p_y", -2.0),
                    kv("network.leader_p_z", 4.0),
                    kv("uav1.h_p_x", 0.5),
                    kv("uav1.pos_x", 1.5 + e_uav.0),
                    kv("uav1.pos_y", -2.0 + e_uav.1),
                    kv("uav1.pos_z", 4.0 + e_uav.2),
                    kv("ugv6.pos_x", 1.0 + e_ugv),
                    kv("ugv6.pos_y", -2.0),
                ],
            )
        };
        m.observe(5.0, &pt((9.0, 0.0, 0.0), 9.0)); // before 10 s and every window
        m.observe(9.5, &pt((0.0, 0.0, 0.0), 0.0));
        m.observe(10.0, &pt((0.03, 0.0, 0.04), 0.0)); // |e| = 0.05, window 1
        m.observe(14.0, &pt((0.0, 0.0, 0.0), 0.01)); // window 1
        m.observe(15.0, &pt((0.0, 0.002, 0.0), 0.0)); // window end excluded: outside
        m.observe(22.0, &pt((0.0, 0.0, 0.0), -0.02)); // window 2
        m.observe(30.0, &pt((0.0, 0.0, 0.001), 0.0)); // outside
        let r = m.finish(&run_info());
        let w = r.formation_rms_fault_windows_m.clone().unwrap();
        // window 1: agents × points = 4 samples: 0.05, 0, 0, 0.01
        let w1 = ((0.05f64.powi(2) + 0.01f64.powi(2)) / 4.0).sqrt();
        assert!((w[0].unwrap() - w1).abs() < 1e-12, "{w:?}");
        let w2 = (0.02f64.powi(2) / 2.0).sqrt();
        assert!((w[1].unwrap() - w2).abs() < 1e-12);
        // outside, t ≥ 10: points 15 and 30 → 4 samples
        let out = ((0.002f64.powi(2) + 0.001f64.powi(2)) / 4.0).sqrt();
        assert!((r.formation_rms_outside_faults_m.unwrap() - out).abs() < 1e-12);
        // after 10 s: 5 points × 2 agents = 10 samples
        let all =
            ((0.05f64.powi(2) + 0.01f64.powi(2) + 0.002f64.powi(2) + 0.02f64.powi(2) + 0.001f64.powi(2))
                / 10.0)
                .sqrt();
        assert!((r.formation_rms_after_10s_m.unwrap() - all).abs() < 1e-12);
        assert!((r.formation_peak_after_10s_m.unwrap() - 0.05).abs() < 1e-12);
        assert!((r.formation_peak_after_10s_per_agent_m["ugv6"].unwrap() - 0.02).abs() < 1e-12);
        let c = r
            .claims
            .iter()
            .find(|c| c.name == "formation_peak_after_10s_m")
            .unwrap();
        assert!(c.evaluated && !c.pass);
    }

    #[test]
    fn saturation_fraction_tilt_thrust_torque() {
        let agents = vec![agent("uav1", 1, true), agent("ugv6", 6, false)];
        let cols = all_columns(&agents);
        let s = Synth::new(&cols);
        let mut m = MetricsAccumulator::new(&cols, &info(agents.clone(), vec![]));
        for k in 0..4 {
            let sat = if k == 0 { 0.5 } else { 0.0 };
            m.observe(
                1.0 + k as f64,
                &row_of(
                    &s,
                    &agents,
                    &[
                        kv("uav1.v_z", 3.0),
                        kv("uav1.u_z", 3.0 - sat),
                        kv("ugv6.v_y", 1.0),
                        kv("ugv6.u_y", if k < 2 { 0.5 } else { 1.0 }),
                        kv("uav1.phi", 0.1 * k as f64),
                        kv("uav1.theta", -0.2),
                        kv("uav1.U1", 10.0 + k as f64),
                        kv("ugv6.T2", -0.1),
                    ],
                ),
            );
        }
        let r = m.finish(&run_info());
        assert_eq!(r.saturation_fraction["uav1.z"], Some(0.25));
        assert_eq!(r.saturation_fraction["uav1.x"], Some(0.0));
        assert_eq!(r.saturation_fraction["ugv6.y"], Some(0.5));
        assert_eq!(r.saturation_fraction.len(), 5);
        assert!((r.max_tilt_deg.unwrap() - 0.3f64.to_degrees()).abs() < 1e-9);
        let tt = (0.3f64.cos() * 0.2f64.cos()).acos().to_degrees();
        assert!((r.max_true_tilt_deg.unwrap() - tt).abs() < 1e-9);
        assert_eq!(r.max_thrust_n, Some(13.0));
        assert_eq!(r.max_wheel_torque_nm, Some(0.1));
        assert!((r.real_time_factor.unwrap() - 39.999 / 2.0).abs() < 1e-12);
    }

    #[test]
    fn missing_columns_give_null() {
        let agents = square_agents();
        // Only positions of some agents: no network, no rho, no boundary, no u/v.
        let cols: Vec<String> = ["uav1.pos_x", "uav1.pos_y", "ugv6.pos_x", "uav2.phi"]
            .map(String::from)
            .to_vec();
        let mut inf = info(agents, vec![(10.0, 15.0)]);
        inf.network = None;
        let mut m = MetricsAccumulator::new(&cols, &inf);
        m.observe(10.0, &[1.0, 2.0, 3.0, 0.1]);
        m.observe(11.0, &[1.0]); // short row: no panic
        let r = m.finish(&RunInfo {
            complete: false,
            reason: Some("uav3 failed at t = 11".into()),
            t_end_reached: 11.0,
            wall_time_s: 0.0,
            sim_duration_s: 10.999,
        });
        assert_eq!(r.observer_max_ratio, None);
        assert!(r.observer_max_ratio_per_agent["uav1"].iter().all(Option::is_none));
        assert_eq!(r.vppb_violations, None);
        assert_eq!(r.formation_peak_after_10s_m, None);
        assert_eq!(r.formation_rms_fault_windows_m, None);
        assert_eq!(r.hull_inside, None);
        assert_eq!(r.hull_fraction_10_35, None);
        assert_eq!(r.max_tilt_deg, None);
        assert_eq!(r.max_thrust_n, None);
        assert_eq!(r.real_time_factor, None);
        assert_eq!(r.saturation_fraction["uav1.x"], None);
        assert!(r.missing_columns.contains(&"uav1.rho".to_string()));
        assert!(r.claims.iter().all(|c| !c.evaluated && !c.pass));
        assert!(!r.claims_pass);
        let j: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
        assert!(j["observer_max_ratio"].is_null());
        assert!(j["hull_inside"].is_null());
        assert!(j["formation_rms_fault_windows_m"].is_null());
        assert_eq!(j["complete"], serde_json::Value::Bool(false));
        assert_eq!(j["reason"], "uav3 failed at t = 11");
        let text = r.summary();
        assert!(text.contains("INCOMPLETE") && text.contains("n/a"), "{text}");
    }

    #[test]
    fn nonfinite_values_fail_the_claims() {
        let agents = square_agents();
        let cols = all_columns(&agents);
        let s = Synth::new(&cols);
        let mut m = MetricsAccumulator::new(&cols, &info(agents.clone(), vec![]));
        m.observe(10.0, &square_row(&s, &agents, 0.0, 0.0));
        let mut bad = square_row(&s, &agents, 0.0, 0.0);
        bad[s.index["network.a1_xi_p_x"]] = f64::NAN;
        bad[s.index["uav1.form_err_y"]] = f64::NAN;
        bad[s.index["uav2.pos_x"]] = f64::INFINITY;
        m.observe(12.0, &bad);
        m.observe(13.0, &square_row(&s, &agents, 0.0, 0.0));
        let r = m.finish(&run_info());
        assert_eq!(r.nonfinite_values, 3);
        assert!(r.first_nonfinite.as_deref().unwrap().contains("at t = 12"));
        assert!(r.observer_max_ratio.unwrap().is_nan());
        assert_eq!(r.vppb_violations, Some(1));
        assert!(!r.formation_peak_after_10s_m.unwrap().is_finite());
        assert!(r.hull_min_margin_m.unwrap().is_nan());
        let obs = &r.claims[0];
        assert!(obs.evaluated && !obs.pass && obs.value.is_none());
        assert!(!r.claims_pass);
        let j: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
        assert!(j["observer_max_ratio"].is_null());
    }

    #[test]
    fn json_has_every_documented_key_and_round_trips() {
        let agents = square_agents();
        let cols = all_columns(&agents);
        let s = Synth::new(&cols);
        let mut m = MetricsAccumulator::new(&cols, &info(agents.clone(), vec![(10.0, 15.0)]));
        for k in 0..=40 {
            m.observe(k as f64, &square_row(&s, &agents, 0.0, 0.3));
        }
        let r = m.finish(&run_info());
        let text = r.to_json();
        let j: serde_json::Value = serde_json::from_str(&text).unwrap();
        for key in [
            "complete",
            "reason",
            "t_end_reached",
            "wall_time_s",
            "real_time_factor",
            "observer_max_ratio",
            "observer_max_ratio_per_agent",
            "vppb_violations",
            "formation_peak_after_10s_m",
            "formation_rms_after_10s_m",
            "formation_rms_fault_windows_m",
            "formation_rms_outside_faults_m",
            "hull_inside",
            "hull_fraction_10_35",
            "saturation_fraction",
            "observer_max_estimate_ratio",
            "hull_min_margin_m",
            "max_tilt_deg",
            "max_thrust_n",
            "max_wheel_torque_nm",
            "claims",
        ] {
            assert!(j.get(key).is_some(), "metrics.json lacks {key}");
        }
        assert!(j["complete"].is_boolean());
        assert!(j["observer_max_ratio"].is_number());
        assert!(j["observer_max_ratio_per_agent"]["uav1"].is_array());
        assert_eq!(
            j["observer_max_ratio_per_agent"]["uav1"]
                .as_array()
                .unwrap()
                .len(),
            3
        );
        assert_eq!(
            j["observer_max_ratio_per_agent"]["ugv6"]
                .as_array()
                .unwrap()
                .len(),
            2
        );
        assert!(j["vppb_violations"].is_u64());
        assert_eq!(j["formation_rms_fault_windows_m"].as_array().unwrap().len(), 1);
        for k in ["10", "20", "30"] {
            assert_eq!(
                j["hull_inside"][k],
                serde_json::json!([true, true]),
                "hull_inside[{k}]"
            );
        }
        assert_eq!(j["hull_fraction_10_35"], serde_json::json!([1.0, 1.0]));
        assert!(j["saturation_fraction"]["uav1.x"].is_number());
        for c in j["claims"].as_array().unwrap() {
            for k in ["name", "value", "threshold", "pass"] {
                assert!(c.get(k).is_some());
            }
        }
        assert_eq!(j["claims"].as_array().unwrap().len(), 6);
        // Everything here is zero error and wide boundaries: all claims hold.
        assert!(r.claims_pass, "{}", r.summary());
        let back: MetricsReport = serde_json::from_str(&text).unwrap();
        assert_eq!(back.claims, r.claims);
        assert_eq!(back.hull_inside, r.hull_inside);
        assert_eq!(back.observer_max_ratio_per_agent.len(), 6);
        let text = r.summary();
        assert!(text.contains("PASS") && !text.contains("FAIL"), "{text}");
        assert!(text.contains("[mm]"));
    }
}
