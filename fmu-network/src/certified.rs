//! The certified bound of every agent (docs/model.md#certified-bound), evaluated where the
//! agents' network terms are: B_i ≥ |ζp,i − ζ0| and B_v,i ≥ |ζv,i − ζ0v| from what agent i
//! hears (its ξ, its neighbours' bounds, the declared link errors) and its own estimates,
//! never from the leader's true state. O(edges) per dimension and evaluation.
//!
//! At each communication point t, per dimension, the bound is the smallest of three valid
//! ones:
//! - the prediction from the last point ([`formation_control::certified::predict`]);
//! - through the neighbours, |ζ̃_i| ≤ (|ξ_i| + E_i + Σ_j |a^f_ij| B_j)/d^f_i, with the
//!   neighbours' predictions;
//! - while every weight of the dimension is nominal, the exact L⁻¹(|ξ| + E): L is an
//!   M-matrix, so L ζ̃ = ξ gives L|ζ̃| ≤ |ξ| componentwise and |ζ̃| ≤ L⁻¹|ξ|.
//!   This is also where the bound starts.

use serde::{Deserialize, Serialize};

use formation_control::certified::{predict, through_neighbours, BoundState, ABSOLUTE_SLACK, ROUNDING_SLACK};
use formation_control::trajectory::LeaderTrajectory;

use crate::faults::fault_active;
use crate::laplacian::DimGraph;
use crate::topology::{CertifiedSpec, DropoutMode, FaultKind, NetworkConfig};

/// What the bound remembers of the last communication point: per dimension and local agent,
/// the bound and the estimates; per link, whether it was down (weight 0); per dimension and
/// local agent, the reconnections so far.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BoundMemory {
    /// The time of the last point; `None` before the first.
    pub t: Option<f64>,
    pub dims: Vec<Vec<BoundState>>,
    pub edge_down: Vec<bool>,
    pub pin_down: Vec<bool>,
    pub reconnects: Vec<Vec<f64>>,
    /// Link values so far that broke the declared error bounds.
    pub declaration_violations: u64,
}

/// The declared error bounds of what the links deliver while a value fault acts on them
/// (docs/model.md#certified-bound): per edge and pin, position and velocity, at one time.
#[derive(Clone, Debug, Default)]
pub(crate) struct LinkErrors {
    pub(crate) edge: Vec<[f64; 2]>,
    pub(crate) pin: Vec<[f64; 2]>,
}

/// The largest |ζ̇0| and |ζ̈0| of the leader per dimension (x, y, z) once it moves; its
/// velocity jumps from rest to [vx, amp_y ω_y, 0] at t0, by the first.
pub fn leader_bounds(l: &LeaderTrajectory) -> ([f64; 3], [f64; 3]) {
    let w = l.omega_y.abs();
    (
        [l.vx.abs(), l.amp_y.abs() * w, 0.0],
        [0.0, l.amp_y.abs() * w * w, 0.0],
    )
}

/// ū0 per dimension: the declared bound, or the leader's own.
pub fn leader_accel(l: &LeaderTrajectory, spec: &CertifiedSpec) -> [f64; 3] {
    spec.leader_accel.unwrap_or(leader_bounds(l).1)
}

/// The leader as the configuration describes it.
pub fn leader_of(cfg: &NetworkConfig) -> LeaderTrajectory {
    let l = &cfg.leader;
    LeaderTrajectory {
        t0: l.t0,
        vx: l.vx,
        amp_y: l.amp_y,
        omega_y: l.omega_y,
        z: l.z,
    }
}

impl LinkErrors {
    /// The declared errors at t: a noise of σ adds `noise_sigmas`·σ, a delay of d adds d
    /// times the speed bound of what the link carries, a dropout with hold adds its hold
    /// bound times the same. Links without a value fault at t deliver exactly.
    pub(crate) fn at(cfg: &NetworkConfig, spec: &CertifiedSpec, dim: usize, t: f64, out: &mut LinkErrors) {
        out.edge.clear();
        out.edge.resize(cfg.edges.len(), [0.0; 2]);
        out.pin.clear();
        out.pin.resize(cfg.pins.len(), [0.0; 2]);
        let (speed, accel) = (spec.speed_bound[dim], spec.accel_bound[dim]);
        for f in cfg.faults.iter().filter(|f| fault_active(f, t)) {
            let e = match f.kind {
                FaultKind::Noise { sigma } => [spec.noise_sigmas * sigma; 2],
                FaultKind::Delay { d } => [d * speed, d * accel],
                FaultKind::Dropout {
                    mode: DropoutMode::Hold,
                    ..
                } => [spec.max_hold * speed, spec.max_hold * accel],
                _ => continue,
            };
            let slot = match cfg.link_index(&f.link) {
                Some(crate::topology::LinkIndex::Edge(k)) => &mut out.edge[k],
                Some(crate::topology::LinkIndex::Pin(k)) => &mut out.pin[k],
                None => continue,
            };
            slot[0] += e[0];
            slot[1] += e[1];
        }
    }
}

/// Everything the bound gives one dimension at one instant, per local agent.
#[derive(Clone, Debug, Default)]
pub(crate) struct DimBounds {
    pub(crate) b: Vec<f64>,
    pub(crate) b_v: Vec<f64>,
    pub(crate) floor: Vec<f64>,
    pub(crate) in_degree: Vec<f64>,
    pub(crate) reconnects: Vec<f64>,
    /// Link values that erred by more than declared at this instant.
    pub(crate) declaration_violations: u64,
    /// The agents' own estimates the bounds were evaluated with.
    pub(crate) zeta_p: Vec<f64>,
    pub(crate) zeta_v: Vec<f64>,
    /// Scratch: predictions, link errors, sums.
    pred: Vec<f64>,
    pred_v: Vec<f64>,
    e: Vec<f64>,
    e_v: Vec<f64>,
    wb: Vec<f64>,
    wb_v: Vec<f64>,
    d: Vec<f64>,
    heard: Vec<f64>,
    rhs: Vec<f64>,
    exact: Vec<f64>,
}

/// Per quantity (position, velocity) and link, what the receiver got where faults changed it.
pub(crate) type Recv<'a> = &'a [Vec<Option<f64>>; 2];

/// The inputs of one dimension's evaluation.
pub(crate) struct DimInputs<'a> {
    pub(crate) dim: usize,
    pub(crate) t: f64,
    pub(crate) zeta_p: &'a [f64],
    pub(crate) zeta_v: &'a [f64],
    pub(crate) xi_p: &'a [f64],
    pub(crate) xi_v: &'a [f64],
    pub(crate) edge_w: &'a [f64],
    pub(crate) pin_w: &'a [f64],
    pub(crate) errors: &'a LinkErrors,
    /// The leader's ū0 in this dimension and its velocity jump within (t_prev, t].
    pub(crate) u0: f64,
    pub(crate) jump: f64,
    /// What the receivers got where faults changed it (position, velocity; per edge and
    /// pin, `None`: the sender's current value), and the leader's ζ0, ζ0v: to count the
    /// declarations the links broke.
    pub(crate) received: Option<(Recv<'a>, Recv<'a>)>,
    pub(crate) zeta0: [f64; 2],
}

fn resize(v: &mut Vec<f64>, n: usize, x: f64) {
    v.clear();
    v.resize(n, x);
}

/// The bounds of one dimension at `inp.t` from the memory of the last point.
pub(crate) fn evaluate(
    g: &DimGraph,
    cfg: &NetworkConfig,
    spec: &CertifiedSpec,
    mem: &BoundMemory,
    inp: &DimInputs<'_>,
    out: &mut DimBounds,
) {
    let n = g.n();
    let l = inp.dim;
    for v in [&mut out.pred, &mut out.pred_v, &mut out.b, &mut out.b_v] {
        resize(v, n, f64::INFINITY);
    }
    for v in [
        &mut out.e,
        &mut out.e_v,
        &mut out.wb,
        &mut out.wb_v,
        &mut out.d,
        &mut out.heard,
        &mut out.floor,
        &mut out.in_degree,
    ] {
        resize(v, n, 0.0);
    }
    // The prediction from the last point.
    if let (Some(t_prev), Some(prev)) = (mem.t, mem.dims.get(l)) {
        let h = inp.t - t_prev;
        for (i, p) in prev.iter().enumerate().take(n) {
            let (b, b_v) = predict(p, inp.zeta_p[i], inp.zeta_v[i], h, inp.u0, inp.jump);
            out.pred[i] = b;
            out.pred_v[i] = b_v;
        }
    }
    // Through the neighbours, with the weights in force and the declared link errors.
    let mut nominal = true;
    for &(j, i, k) in g.edges() {
        let w = inp.edge_w[k];
        nominal &= w == cfg.edges[k].weight;
        out.d[i] += w;
        out.heard[i] += w.abs();
        out.wb[i] += w.abs() * out.pred[j];
        out.wb_v[i] += w.abs() * out.pred_v[j];
        out.e[i] += w.abs() * inp.errors.edge[k][0];
        out.e_v[i] += w.abs() * inp.errors.edge[k][1];
    }
    for &(i, k) in g.pins() {
        let w = inp.pin_w[k];
        nominal &= w == cfg.pins[k].weight;
        out.d[i] += w;
        out.heard[i] += w.abs();
        out.e[i] += w.abs() * inp.errors.pin[k][0];
        out.e_v[i] += w.abs() * inp.errors.pin[k][1];
    }
    for i in 0..n {
        let mut b = out.pred[i];
        let mut b_v = out.pred_v[i];
        if let Some(x) = through_neighbours(inp.xi_p[i].abs(), out.e[i], out.wb[i], out.d[i]) {
            b = b.min(x);
        }
        if let Some(x) = through_neighbours(inp.xi_v[i].abs(), out.e_v[i], out.wb_v[i], out.d[i]) {
            b_v = b_v.min(x);
        }
        out.b[i] = b;
        out.b_v[i] = b_v;
        out.in_degree[i] = out.heard[i];
    }
    if nominal {
        for (xi, e, b) in [(inp.xi_p, &out.e, 0usize), (inp.xi_v, &out.e_v, 1usize)] {
            out.rhs.clear();
            out.rhs.extend(xi.iter().zip(e.iter()).map(|(x, e)| x.abs() + e));
            resize(&mut out.exact, n, 0.0);
            g.solve(&out.rhs, &mut out.exact);
            let target = if b == 0 { &mut out.b } else { &mut out.b_v };
            for (t, x) in target.iter_mut().zip(&out.exact) {
                *t = t.min(x * (1.0 + ROUNDING_SLACK));
            }
        }
    }
    // ζp − ζ0 itself is rounded at the scale of the positions.
    for (b, z) in out.b.iter_mut().zip(inp.zeta_p) {
        *b += ABSOLUTE_SLACK * (1.0 + z.abs());
    }
    for (b, z) in out.b_v.iter_mut().zip(inp.zeta_v) {
        *b += ABSOLUTE_SLACK * (1.0 + z.abs());
    }
    // The floor: (1 + m)(Σ_j max(a_ij, |a^f_ij|)(B_i + B_j) + max(b_i, |b^f_i|) B_i + E_i),
    // what |ξ_i| can reach under the nominal weights or those in force, so that no
    // reconnection takes ξ out of ρ ≥ floor.
    let m = spec.margin;
    let mut reach = std::mem::take(&mut out.wb);
    reach.clear();
    reach.resize(n, 0.0);
    for &(j, i, k) in g.edges() {
        let w = cfg.edges[k].weight.abs().max(inp.edge_w[k].abs());
        reach[i] += w * (out.b[i] + out.b[j]);
    }
    for &(i, k) in g.pins() {
        let w = cfg.pins[k].weight.abs().max(inp.pin_w[k].abs());
        reach[i] += w * out.b[i];
    }
    for ((f, r), e) in out.floor.iter_mut().zip(&reach).zip(&out.e) {
        *f = (1.0 + m) * (r + e) * (1.0 + ROUNDING_SLACK);
    }
    out.wb = reach;
    // The declarations themselves, checked against what the links delivered.
    out.declaration_violations = 0;
    if let Some((edge_recv, pin_recv)) = inp.received {
        for (q, current) in [inp.zeta_p, inp.zeta_v].into_iter().enumerate() {
            for &(j, _, k) in g.edges() {
                if let Some(r) = edge_recv[q][k] {
                    let declared = inp.errors.edge[k][q];
                    out.declaration_violations += u64::from(
                        (r - current[j]).abs() > declared * (1.0 + ROUNDING_SLACK) + ABSOLUTE_SLACK,
                    );
                }
            }
            for &(_, k) in g.pins() {
                if let Some(r) = pin_recv[q][k] {
                    let declared = inp.errors.pin[k][q];
                    out.declaration_violations += u64::from(
                        (r - inp.zeta0[q]).abs() > declared * (1.0 + ROUNDING_SLACK) + ABSOLUTE_SLACK,
                    );
                }
            }
        }
    }
    // Reconnections: a link of the dimension's graph that was down at the last point and
    // is up now. Every agent counts it, not only the receiver: the agents downstream of a
    // cut-off one had their floors widened by its bound too, and restart with it, once.
    resize(&mut out.reconnects, n, 0.0);
    if let Some(prev) = mem.reconnects.get(l) {
        out.reconnects.copy_from_slice(prev);
    }
    if mem.t.is_some() {
        let down = |v: &[bool], k: usize| v.get(k).copied().unwrap_or(false);
        let back = g
            .edges()
            .iter()
            .any(|&(_, _, k)| down(&mem.edge_down, k) && inp.edge_w[k] != 0.0)
            || g.pins()
                .iter()
                .any(|&(_, k)| down(&mem.pin_down, k) && inp.pin_w[k] != 0.0);
        if back {
            for r in &mut out.reconnects {
                *r += 1.0;
            }
        }
    }
}

/// The largest declared error E_i = Σ_j a_ij e_ij + b_i e_i0 of each agent's ξ_p over the
/// run (agent id, dimension, E), nominal weights: (1 + m) E_i is what ρ∞ must cover, since
/// a converged ξ_p is still as large as the links' errors. The value faults only change at
/// their windows' starts, where the maxima are.
pub fn declared_error_peaks(
    cfg: &NetworkConfig,
    spec: &CertifiedSpec,
) -> Vec<(usize, crate::topology::Dim, f64)> {
    let mut out = Vec::new();
    let mut errors = LinkErrors::default();
    for dim in crate::topology::Dim::ALL {
        let l = dim.index();
        let mut peak: std::collections::BTreeMap<usize, f64> = std::collections::BTreeMap::new();
        for f in &cfg.faults {
            LinkErrors::at(cfg, spec, l, f.start, &mut errors);
            let mut e: std::collections::BTreeMap<usize, f64> = std::collections::BTreeMap::new();
            for (k, edge) in cfg.edges.iter().enumerate() {
                let (a, b) = (cfg.agent(edge.from), cfg.agent(edge.to));
                if a.zip(b).is_some_and(|(a, b)| a.kind.has(dim) && b.kind.has(dim)) {
                    *e.entry(edge.to).or_default() += edge.weight.abs() * errors.edge[k][0];
                }
            }
            for (k, pin) in cfg.pins.iter().enumerate() {
                if cfg.agent(pin.agent).is_some_and(|a| a.kind.has(dim)) {
                    *e.entry(pin.agent).or_default() += pin.weight.abs() * errors.pin[k][0];
                }
            }
            for (id, x) in e {
                let p = peak.entry(id).or_default();
                *p = p.max(x);
            }
        }
        out.extend(
            peak.into_iter()
                .filter(|(_, e)| *e > 0.0)
                .map(|(id, e)| (id, dim, e)),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_leader_accelerates_in_y_only() {
        let cfg = crate::topology::NetworkConfig::paper();
        let (v, a) = leader_bounds(&leader_of(&cfg));
        assert_eq!(v, [1.0, 1.0, 0.0]);
        assert_eq!(a, [0.0, 0.5, 0.0]);
    }
}
