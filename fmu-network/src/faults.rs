//! The link-fault model (docs/model.md#fault-model, fmu-network/FAULTS.md): the paper's
//! a_ij^f = a_ij + Δa_ij(t) with Δ(t) = amplitude·sin(t)·rand(t) (`sin_rand`), and the kinds
//! beside it: `loss`, `scale` and `dropout` with mode `zero` act on the link's weight;
//! `dropout` with mode `hold`, `delay` and `noise` act on the values received over it.
//!
//! Every random draw comes from a counter-based generator rather than a stateful one, so
//! that a fault's value depends only on (seed, entry, t): it does not change with the
//! communication step, the master algorithm, or how often the network is evaluated, and
//! other languages reproduce it bit for bit (docs/decisions.md#fault-generator).
//!
//! Key layout: key = (S << 32) ^ (n << 24) ^ k. Only the low 32 bits of the seed S reach
//! the key, entries n ≥ 256 overlap the seed's bits, and periods k ≥ 2²⁴ overlap n's bits
//! (k = 2²⁴ is 46.6 h at τ = 0.01 s); within those ranges every (S, n, k) gives a distinct
//! key. Draw m of a period is element m of the SplitMix64 sequence seeded with the key,
//! splitmix64(key + m·γ); m = 0 is the paper's rand(t), so the kinds that need more draws
//! per period (`noise`: two per channel) extend the stream rather than change it.
//!
//! The value faults need memory: `delay` a history of the values sent, `hold` the value
//! kept. That memory is [`FaultState`], part of the FMU state; the history is written once
//! per communication step (in `fmi2DoStep`, with the inputs of the step's start) and read
//! by linear interpolation, so that what a receiver sees between communication points
//! converges as the step shrinks (FAULTS.md#delay).

use std::collections::VecDeque;

// The slack on window edges and period boundaries: sample times t0 + k·h are computed in
// floating point and may land an ulp or so below the exact value (docs/decisions.md).
use fmi2_model::time::TOLERANCE;
use formation_control::trajectory::LeaderTrajectory;
use serde::{Deserialize, Serialize};

use crate::topology::NetworkConfig;
use crate::topology::{Dim, DropoutMode, FaultKind, FaultSpec, LinkIndex};

/// SplitMix64's increment γ (the golden ratio in 64-bit fixed point): draw m of a period
/// is the generator's output after m further increments.
pub const SPLITMIX_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's output function (Steele, Lea, Flood 2014), all arithmetic wrapping:
/// z += 0x9E3779B97F4A7C15; z = (z ^ (z >> 30))·0xBF58476D1CE4E5B9;
/// z = (z ^ (z >> 27))·0x94D049BB133111EB; return z ^ (z >> 31).
pub fn splitmix64(z: u64) -> u64 {
    let mut z = z.wrapping_add(SPLITMIX_GAMMA);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The hold period k = floor(t/τ + 1e−9) of time t, clamped to 0 for t < 0.
pub fn fault_period(t: f64, tau: f64) -> u64 {
    let k = (t / tau + TOLERANCE).floor();
    // Negative t (and a NaN from a bad τ) land in period 0; `as` saturates a huge k.
    if k > 0.0 {
        k as u64
    } else {
        0
    }
}

/// The generator's key of fault entry n (1-based) in period k: (S << 32) ^ (n << 24) ^ k.
pub fn fault_key(seed: u64, n: u64, k: u64) -> u64 {
    (seed << 32) ^ (n << 24) ^ k
}

/// Draw m ∈ [0, 1) of fault entry n in period k: (splitmix64(key + m·γ) >> 11)·2⁻⁵³, the
/// (m+1)-th output of a SplitMix64 generator seeded with the key.
pub fn fault_uniform(seed: u64, n: u64, k: u64, m: u64) -> f64 {
    let z = fault_key(seed, n, k).wrapping_add(m.wrapping_mul(SPLITMIX_GAMMA));
    // 53 bits fill the mantissa exactly, so the conversion and scaling are exact.
    const TWO_POW_M53: f64 = 1.0 / (1u64 << 53) as f64;
    (splitmix64(z) >> 11) as f64 * TWO_POW_M53
}

/// rand(t) for fault entry n (1-based): k = floor(t/τ + 1e−9), key = (S << 32) ^ (n << 24) ^ k, u = (splitmix64(key) >> 11)·2⁻⁵³.
///
/// u ∈ [0, 1), held constant over each period [kτ, (k+1)τ). It is draw 0 of
/// [`fault_uniform`].
pub fn fault_rand(seed: u64, n: u64, t: f64, tau: f64) -> f64 {
    fault_uniform(seed, n, fault_period(t, tau), 0)
}

/// Whether a `dropout` of probability p on entry n has its link down in period k: draw 0
/// of the period is below p (never for p = 0, always for p = 1, since draws are < 1).
pub fn dropout_lost(seed: u64, n: u64, k: u64, p: f64) -> bool {
    fault_uniform(seed, n, k, 0) < p
}

/// The quantity a received value is: an estimate of the leader's position or velocity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// ζ_p (m).
    P,
    /// ζ_v (m/s).
    V,
}

/// The noise channel c = 2·l + q of dimension l (x = 0, y = 1, z = 2) and quantity q
/// (ζ_p = 0, ζ_v = 1): each channel has its own pair of draws.
pub fn noise_channel(dim: Dim, q: Quantity) -> u64 {
    2 * dim.index() as u64
        + match q {
            Quantity::P => 0,
            Quantity::V => 1,
        }
}

/// A standard normal draw for noise channel c of entry n in period k, by Box–Muller on
/// draws 2c and 2c + 1: √(−2 ln(1 − u₂c))·cos(2π u₂c₊₁). 1 − u is in (0, 1] (exactly, as u
/// has 53 bits), so the logarithm is finite and |z| ≤ √(106 ln 2) ≈ 8.6.
pub fn noise_normal(seed: u64, n: u64, k: u64, channel: u64) -> f64 {
    let u1 = fault_uniform(seed, n, k, 2 * channel);
    let u2 = fault_uniform(seed, n, k, 2 * channel + 1);
    (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Whether t lies in the fault window [start, end), with the 1e−9 tolerance.
pub fn fault_active(f: &FaultSpec, t: f64) -> bool {
    let ts = t + TOLERANCE;
    f.start <= ts && ts < f.end
}

/// Δ(t) = amplitude·sin(t)·rand(t) of a `sin_rand` fault inside [start, end), 0 outside; 0
/// for the other kinds, which are not additive (see [`fault_weight`]). Window membership
/// with a 1e−9 tolerance (active iff start ≤ t + 1e−9 < end), so that sample times t0 + k·h
/// that land a rounding error below a window edge count as at the edge.
pub fn fault_delta(f: &FaultSpec, n: u64, seed: u64, t: f64) -> f64 {
    if !fault_active(f, t) {
        return 0.0;
    }
    match f.kind {
        FaultKind::SinRand => f.amplitude * t.sin() * fault_rand(seed, n, t, f.tau),
        _ => 0.0,
    }
}

/// The weight a link has after fault entry n acted on weight w at time t (the weight
/// before this fault: the nominal one, or what the faults before it in the schedule left).
/// Kinds that act on the received values leave the weight alone.
pub fn fault_weight(f: &FaultSpec, n: u64, seed: u64, t: f64, w: f64) -> f64 {
    match f.kind {
        // Added even outside the window (Δ = 0 there), exactly as the paper's schedule
        // always was, so that its results stay bit for bit.
        FaultKind::SinRand => w + fault_delta(f, n, seed, t),
        _ if !fault_active(f, t) => w,
        FaultKind::Loss => 0.0,
        FaultKind::Scale { factor } => factor * w,
        FaultKind::Dropout {
            p,
            mode: DropoutMode::Zero,
        } => {
            if dropout_lost(seed, n, fault_period(t, f.tau), p) {
                0.0
            } else {
                w
            }
        }
        FaultKind::Dropout {
            mode: DropoutMode::Hold,
            ..
        }
        | FaultKind::Delay { .. }
        | FaultKind::Noise { .. } => w,
    }
}

/// A fault schedule resolved against its graph: faulty weights of every
/// link at a time t, without searching the link lists on each call.
#[derive(Clone, Debug)]
pub struct FaultSchedule {
    seed: u64,
    /// (entry n, 1-based; the fault; where its link lives).
    entries: Vec<(u64, FaultSpec, LinkIndex)>,
    nominal_edge: Vec<f64>,
    nominal_pin: Vec<f64>,
}

impl FaultSchedule {
    /// Fails if a fault names a link that is not in the graph.
    pub fn new(cfg: &NetworkConfig) -> Result<Self, String> {
        let links = cfg.link_lookup();
        let entries = cfg
            .faults
            .iter()
            .enumerate()
            .map(|(k, f)| {
                let idx = links
                    .get(&f.link)
                    .ok_or_else(|| format!("faults[{k}]: the {} is not in the graph", f.link))?;
                Ok((k as u64 + 1, f.clone(), idx))
            })
            .collect::<Result<_, String>>()?;
        Ok(FaultSchedule {
            seed: cfg.seed,
            entries,
            nominal_edge: cfg.edges.iter().map(|e| e.weight).collect(),
            nominal_pin: cfg.pins.iter().map(|p| p.weight).collect(),
        })
    }

    /// a_ij^f(t) into `edge_w` and b_i^f(t) into `pin_w`, indexed like
    /// `cfg.edges` / `cfg.pins` (eq. faultmodel). The faults on one link act in schedule
    /// order, each on the weight the ones before it left ([`fault_weight`]): `sin_rand`
    /// corruptions add up, a `scale` multiplies what is there, a `loss` zeroes it.
    pub fn weights_at(&self, t: f64, edge_w: &mut [f64], pin_w: &mut [f64]) {
        edge_w.copy_from_slice(&self.nominal_edge);
        pin_w.copy_from_slice(&self.nominal_pin);
        for (n, f, idx) in &self.entries {
            let w = match *idx {
                LinkIndex::Edge(e) => &mut edge_w[e],
                LinkIndex::Pin(p) => &mut pin_w[p],
            };
            *w = fault_weight(f, *n, self.seed, t, *w);
        }
    }

    /// The longest total delay of any link (s): how far back the history must reach.
    fn max_delay(&self, plan: &ValuePlan) -> f64 {
        plan.links
            .iter()
            .map(|vl| {
                vl.delays
                    .iter()
                    .map(|&e| match self.entries[e].1.kind {
                        FaultKind::Delay { d } => d,
                        _ => 0.0,
                    })
                    .sum::<f64>()
            })
            .fold(0.0, f64::max)
    }
}

/// One value the receiver gets over a link: a quantity in one dimension, and where the
/// sender's value is found (the column of [`ValuePlan::columns`]; none for the leader,
/// whose trajectory is known at every time).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Channel {
    pub dim: Dim,
    pub q: Quantity,
    pub column: Option<usize>,
}

/// A link with at least one fault on its received values.
#[derive(Clone, Debug)]
pub(crate) struct ValueLink {
    pub link: LinkIndex,
    /// Per dimension the link exists in (both ends have it), ζ_p then ζ_v.
    pub channels: Vec<Channel>,
    /// Schedule indices of the link's `delay` faults.
    delays: Vec<usize>,
    /// Schedule indices of its `noise` and `hold` faults, in schedule order, with the hold
    /// slot in [`FaultState`] of each `hold`.
    stages: Vec<(usize, Option<usize>)>,
    /// Every schedule index of the above (the link needs work while one is active).
    entries: Vec<usize>,
}

/// Which links need their received values computed, and what the network must remember
/// for them: derived from the graph and the fault kinds of network.toml (which no FMU
/// parameter changes), once per instance.
#[derive(Clone, Debug, Default)]
pub(crate) struct ValuePlan {
    pub links: Vec<ValueLink>,
    /// The inputs the history records: (sender agent id, dimension, quantity).
    pub columns: Vec<(usize, Dim, Quantity)>,
    /// Channels per hold slot.
    hold_channels: Vec<usize>,
    /// Some edge has a `delay` or a `hold`: its sender's past values are needed.
    needs_history: bool,
}

impl ValuePlan {
    /// The plan for `cfg` (fault links must exist: a validated configuration).
    pub fn new(cfg: &NetworkConfig) -> Self {
        let mut plan = ValuePlan::default();
        let links = cfg.link_lookup();
        for (e, f) in cfg.faults.iter().enumerate() {
            if !f.kind.acts_on_values() {
                continue;
            }
            let Some(link) = links.get(&f.link) else {
                continue;
            };
            let pos = match plan.links.iter().position(|vl| vl.link == link) {
                Some(pos) => pos,
                None => {
                    let (sender, dims): (Option<usize>, Vec<Dim>) = match link {
                        LinkIndex::Edge(g) => {
                            let (j, i) = (cfg.edges[g].from, cfg.edges[g].to);
                            let dims = Dim::ALL
                                .into_iter()
                                .filter(|d| {
                                    [j, i]
                                        .iter()
                                        .all(|&a| cfg.agent(a).is_some_and(|s| s.kind.dims().contains(d)))
                                })
                                .collect();
                            (Some(j), dims)
                        }
                        LinkIndex::Pin(p) => {
                            let dims = cfg
                                .agent(cfg.pins[p].agent)
                                .map(|a| a.kind.dims().to_vec())
                                .unwrap_or_default();
                            (None, dims)
                        }
                    };
                    let mut channels = Vec::new();
                    for dim in dims {
                        for q in [Quantity::P, Quantity::V] {
                            let column = sender.map(|j| plan.column(j, dim, q));
                            channels.push(Channel { dim, q, column });
                        }
                    }
                    plan.links.push(ValueLink {
                        link,
                        channels,
                        delays: Vec::new(),
                        stages: Vec::new(),
                        entries: Vec::new(),
                    });
                    plan.links.len() - 1
                }
            };
            let vl = &mut plan.links[pos];
            vl.entries.push(e);
            let edge = matches!(link, LinkIndex::Edge(_));
            match f.kind {
                FaultKind::Delay { .. } => {
                    vl.delays.push(e);
                    plan.needs_history |= edge;
                }
                FaultKind::Dropout { .. } => {
                    let slot = plan.hold_channels.len();
                    plan.hold_channels.push(vl.channels.len());
                    vl.stages.push((e, Some(slot)));
                    plan.needs_history |= edge;
                }
                _ => vl.stages.push((e, None)),
            }
        }
        plan
    }

    fn column(&mut self, agent: usize, dim: Dim, q: Quantity) -> usize {
        let key = (agent, dim, q);
        match self.columns.iter().position(|c| *c == key) {
            Some(c) => c,
            None => {
                self.columns.push(key);
                self.columns.len() - 1
            }
        }
    }

    pub fn is_empty(&self) -> bool {
        self.links.is_empty()
    }

    /// An empty state of the right shape.
    pub fn fresh_state(&self) -> FaultState {
        FaultState {
            times: VecDeque::new(),
            values: VecDeque::new(),
            holds: self
                .hold_channels
                .iter()
                .map(|&c| HoldState {
                    held: vec![0.0; c],
                    ..HoldState::default()
                })
                .collect(),
        }
    }

    /// Whether `state` (e.g. a deserialised one) has this plan's shape, with finite values
    /// and increasing times.
    pub fn check_state(&self, state: &FaultState) -> Result<(), String> {
        let stride = self.columns.len();
        if state.values.len() != state.times.len() * stride {
            return Err(format!(
                "the delay history holds {} values for {} samples of {stride}",
                state.values.len(),
                state.times.len()
            ));
        }
        if !self.needs_history && !state.times.is_empty() {
            return Err("a delay history is present, but no fault needs one".into());
        }
        if state.holds.len() != self.hold_channels.len()
            || state
                .holds
                .iter()
                .zip(&self.hold_channels)
                .any(|(h, &c)| h.held.len() != c)
        {
            return Err("the dropout hold states do not match the fault schedule".into());
        }
        let finite = state.times.iter().chain(&state.values).all(|x| x.is_finite())
            && state
                .holds
                .iter()
                .all(|h| h.onset.is_none_or(f64::is_finite) && h.held.iter().all(|x| x.is_finite()));
        if !finite {
            return Err("the fault state holds a non-finite value".into());
        }
        if state
            .times
            .iter()
            .zip(state.times.iter().skip(1))
            .any(|(a, b)| a >= b)
        {
            return Err("the delay history's times do not increase".into());
        }
        Ok(())
    }

    /// The values received at time `src.t` over every link with a value fault active then,
    /// into `out` (links without one are left `None`: the receiver gets the sender's
    /// current value). Returns whether any link has one.
    pub fn received_at(
        &self,
        sched: &FaultSchedule,
        state: &FaultState,
        src: &Sources<'_>,
        out: &mut Received,
    ) -> bool {
        let ev = Eval {
            plan: self,
            sched,
            state,
            src,
        };
        let mut any = false;
        for vl in &self.links {
            let active = vl
                .entries
                .iter()
                .any(|&e| fault_active(&sched.entries[e].1, src.t));
            for (ch, c) in vl.channels.iter().enumerate() {
                let v = active.then(|| ev.recv(vl, vl.stages.len(), src.t, ch));
                out.set(vl.link, c.dim, c.q, v);
            }
            any |= active;
        }
        any
    }

    /// Ends the communication step from `src.t`: records the inputs of `src.t` in the
    /// history, remembers what each `hold` keeps, and forgets the history no delay can
    /// reach any more.
    pub fn commit(&self, sched: &FaultSchedule, state: &mut FaultState, src: &Sources<'_>) {
        let t = src.t;
        if self.needs_history {
            // Samples at or after t cannot come from FMI's forward stepping (a restored state
            // brings its own history); should a caller step from a time again, its new
            // inputs replace them, so that the times keep increasing.
            while state.times.back().is_some_and(|&last| last >= t - TOLERANCE) {
                state.times.pop_back();
                let keep = state.values.len() - self.columns.len();
                state.values.truncate(keep);
            }
            state.times.push_back(t);
            state.values.extend(src.current.iter().copied());
        }
        for vl in &self.links {
            for (idx, &(e, slot)) in vl.stages.iter().enumerate() {
                let Some(slot) = slot else { continue };
                let (n, f, _) = &sched.entries[e];
                let FaultKind::Dropout { p, .. } = f.kind else {
                    continue;
                };
                let k = fault_period(t, f.tau);
                let lost = fault_active(f, t) && dropout_lost(sched.seed, *n, k, p);
                let next = if lost {
                    let ev = Eval {
                        plan: self,
                        sched,
                        state,
                        src,
                    };
                    let (onset, first) = ev.onset(e, slot, t);
                    let h = &state.holds[slot];
                    let held = if h.onset == Some(onset) {
                        h.held.clone()
                    } else {
                        (0..vl.channels.len())
                            .map(|ch| ev.recv(vl, idx, onset, ch))
                            .collect()
                    };
                    HoldState {
                        onset: Some(onset),
                        first_period: first,
                        last_period: k,
                        held,
                    }
                } else {
                    // Nothing is kept outside a lost run: the state has one form per history.
                    HoldState {
                        held: vec![0.0; vl.channels.len()],
                        ..HoldState::default()
                    }
                };
                state.holds[slot] = next;
            }
        }
        if self.needs_history {
            // Later evaluations look back to t' − D ≥ t + h − D at the earliest (a hold's
            // onset lies after the last commit): keep the newest sample at or before t − D
            // for the interpolation, drop the older ones.
            let horizon = t - sched.max_delay(self);
            let stride = self.columns.len();
            while state.times.len() >= 2 && state.times[1] <= horizon {
                state.times.pop_front();
                state.values.drain(..stride);
            }
        }
    }
}

/// What the receivers can be given at the current time: the sender's current values (one
/// per [`ValuePlan::columns`], the inputs of this communication point) and the leader.
pub(crate) struct Sources<'a> {
    pub t: f64,
    pub current: &'a [f64],
    pub leader: &'a LeaderTrajectory,
}

/// Received values that differ from the sender's current ones, per dimension and
/// quantity, indexed like `cfg.edges` / `cfg.pins` (`None`: the current value).
#[derive(Clone, Debug, Default)]
pub(crate) struct Received {
    pub edge: [[Vec<Option<f64>>; 2]; 3],
    pub pin: [[Vec<Option<f64>>; 2]; 3],
}

impl Received {
    pub fn new(n_edges: usize, n_pins: usize) -> Self {
        let per = |n: usize| std::array::from_fn(|_| std::array::from_fn(|_| vec![None; n]));
        Received {
            edge: per(n_edges),
            pin: per(n_pins),
        }
    }

    fn set(&mut self, link: LinkIndex, dim: Dim, q: Quantity, v: Option<f64>) {
        let qi = match q {
            Quantity::P => 0,
            Quantity::V => 1,
        };
        match link {
            LinkIndex::Edge(g) => self.edge[dim.index()][qi][g] = v,
            LinkIndex::Pin(p) => self.pin[dim.index()][qi][p] = v,
        }
    }
}

/// What a `hold` keeps while its link is down: the value received at the onset of the
/// current run of lost periods.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
struct HoldState {
    /// Start of the run (a period boundary, or the window's start); `None` outside a run.
    onset: Option<f64>,
    /// The run's first and latest known lost periods.
    first_period: u64,
    last_period: u64,
    /// Per channel of the link, the value received at `onset`.
    held: Vec<f64>,
}

/// The memory of the value faults, part of the network's FMU state: the history of the
/// values sent over delayed and held edges (sample times, and per sample one value per
/// column: one sender's ζ_p or ζ_v in one dimension), and what each `hold` keeps.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FaultState {
    times: VecDeque<f64>,
    values: VecDeque<f64>,
    holds: Vec<HoldState>,
}

impl FaultState {
    /// Number of samples in the delay history.
    pub fn history_len(&self) -> usize {
        self.times.len()
    }
}

/// One evaluation of received values at some time: the plan, the parameters, the memory and
/// the current inputs.
struct Eval<'a> {
    plan: &'a ValuePlan,
    sched: &'a FaultSchedule,
    state: &'a FaultState,
    src: &'a Sources<'a>,
}

impl Eval<'_> {
    /// The sender's value of channel `ch` of `vl` at time s (s ≤ the current time).
    fn sent(&self, vl: &ValueLink, ch: usize, s: f64) -> f64 {
        let c = vl.channels[ch];
        let Some(col) = c.column else {
            let st = self.src.leader.eval(s, s + TOLERANCE);
            return match c.q {
                Quantity::P => st.p[c.dim.index()],
                Quantity::V => st.v[c.dim.index()],
            };
        };
        let cur = self.src.current[col];
        let t = self.src.t;
        if s >= t - TOLERANCE {
            return cur;
        }
        let (times, values) = (&self.state.times, &self.state.values);
        let stride = self.plan.columns.len();
        // The first sample after s (a sample within the tolerance counts as at s).
        let i = times.partition_point(|&x| x <= s + TOLERANCE);
        if i == 0 {
            // Before the first communication point a sender is taken to have sent its
            // first value all along.
            return if times.is_empty() { cur } else { values[col] };
        }
        let (ta, va) = (times[i - 1], values[(i - 1) * stride + col]);
        if s - ta <= TOLERANCE {
            return va;
        }
        let (tb, vb) = match times.get(i) {
            Some(&tb) => (tb, values[i * stride + col]),
            None => (t, cur),
        };
        va + (vb - va) * ((s - ta) / (tb - ta))
    }

    /// What the receiver of `vl` gets on channel `ch` at time s after the link's delays and
    /// its first `k_end` noise/hold stages.
    fn recv(&self, vl: &ValueLink, k_end: usize, s: f64, ch: usize) -> f64 {
        let entries = &self.sched.entries;
        let delay: f64 = vl
            .delays
            .iter()
            .map(|&e| &entries[e].1)
            .filter(|f| fault_active(f, s))
            .map(|f| match f.kind {
                FaultKind::Delay { d } => d,
                _ => 0.0,
            })
            .sum();
        let mut r = self.sent(vl, ch, s - delay);
        for (idx, &(e, _)) in vl.stages[..k_end].iter().enumerate() {
            let (n, f, _) = &entries[e];
            if !fault_active(f, s) {
                continue;
            }
            let k = fault_period(s, f.tau);
            match f.kind {
                FaultKind::Noise { sigma } => {
                    let c = vl.channels[ch];
                    r += sigma * noise_normal(self.sched.seed, *n, k, noise_channel(c.dim, c.q));
                }
                FaultKind::Dropout { p, .. } if dropout_lost(self.sched.seed, *n, k, p) => {
                    r = self.held(vl, idx, s, ch);
                }
                _ => {}
            }
        }
        r
    }

    /// The value stage `idx` (a `hold` whose link is down at s) keeps: what the stages
    /// before it delivered at the onset of the run, remembered or recomputed.
    fn held(&self, vl: &ValueLink, idx: usize, s: f64, ch: usize) -> f64 {
        let (e, slot) = vl.stages[idx];
        let slot = slot.expect("a dropout stage has a hold slot");
        let (onset, _) = self.onset(e, slot, s);
        let h = &self.state.holds[slot];
        if h.onset == Some(onset) {
            h.held[ch]
        } else {
            self.recv(vl, idx, onset, ch)
        }
    }

    /// Onset time and first period of the run of lost periods of dropout entry `e` that
    /// contains s (whose period is lost): scanned back period by period until a period that
    /// is not lost, the window's start, or the run the hold state already knows.
    fn onset(&self, e: usize, slot: usize, s: f64) -> (f64, u64) {
        let (n, f, _) = &self.sched.entries[e];
        let FaultKind::Dropout { p, .. } = f.kind else {
            unreachable!("hold slots belong to dropout faults")
        };
        let first = fault_period(f.start, f.tau);
        let h = &self.state.holds[slot];
        let mut j = fault_period(s, f.tau);
        loop {
            if let Some(o) = h.onset {
                if h.first_period <= j && j <= h.last_period + 1 {
                    return (o, h.first_period);
                }
            }
            if j <= first || !dropout_lost(self.sched.seed, *n, j - 1, p) {
                break;
            }
            j -= 1;
        }
        ((j as f64 * f.tau).max(f.start), j)
    }
}
