//! The `[network]` types, as the crate and the files name them.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use super::file_form::{FaultRepr, LinkRepr};

pub(super) fn one() -> f64 {
    1.0
}

pub(super) fn half() -> f64 {
    0.5
}

pub(super) fn tau() -> f64 {
    0.01
}

pub(super) fn default_seed() -> u64 {
    1
}

/// The whole network: graph, leader pins, fault schedule and leader trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkConfig {
    /// Followers with ids 1..=N, in order; the leader is agent 0 and not listed.
    pub agents: Vec<AgentSpec>,
    /// Directed links j → i: i listens to j (a_ij).
    pub edges: Vec<EdgeSpec>,
    /// Leader links 0 → i (b_i).
    pub pins: Vec<PinSpec>,
    /// Link faults; entry n (1-based, in this order) draws rand(t) from its own stream.
    #[serde(default)]
    pub faults: Vec<FaultSpec>,
    /// Seed S of the counter-based fault generator (docs/model.md#fault-model).
    #[serde(default = "default_seed")]
    pub seed: u64,
    #[serde(default)]
    pub leader: LeaderSpec,
    /// The certified bound of the agents under `law = 2` (docs/model.md#certified-bound):
    /// present, the network outputs it; absent, its variable table is what it always was.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certified: Option<CertifiedSpec>,
}

/// `[certified]`: what the certified bound assumes (docs/model.md#certified-bound). Each
/// declared bound is a promise about the run: the bound holds if they do.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CertifiedSpec {
    /// m of the floor (1 + m)(d_i B_i + Σ_j a_ij B_j + E_i) of ρ.
    #[serde(default = "half")]
    pub margin: f64,
    /// ū0, the bound of |ζ̈0| per dimension [x, y, z]; default: the leader's own
    /// ([0, amp_y ω_y², 0] for the paper's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leader_accel: Option<[f64; 3]>,
    /// A noise fault's σ times this is the bound of its error (Gaussian noise has none: 6σ
    /// is exceeded with probability 2·10⁻⁹ per draw).
    #[serde(default = "six")]
    pub noise_sigmas: f64,
    /// Bound of |ζ̇p| of what a link carries, per dimension (m/s): a delay d errs by at most
    /// d times it.
    #[serde(default = "speed_bound")]
    pub speed_bound: [f64; 3],
    /// Bound of |ζ̇v| of what a link carries, per dimension (m/s²).
    #[serde(default = "accel_bound")]
    pub accel_bound: [f64; 3],
    /// Longest a dropout with mode hold keeps a value (s).
    #[serde(default = "max_hold")]
    pub max_hold: f64,
}

pub(super) fn six() -> f64 {
    6.0
}

pub(super) fn speed_bound() -> [f64; 3] {
    [2.0, 2.0, 1.0]
}

pub(super) fn accel_bound() -> [f64; 3] {
    [2.0, 2.0, 2.0]
}

pub(super) fn max_hold() -> f64 {
    0.1
}

impl Default for CertifiedSpec {
    fn default() -> Self {
        CertifiedSpec {
            margin: half(),
            leader_accel: None,
            noise_sigmas: six(),
            speed_bound: speed_bound(),
            accel_bound: accel_bound(),
            max_hold: max_hold(),
        }
    }
}

/// One follower agent.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentSpec {
    pub id: usize,
    pub kind: AgentKind,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
}

/// The agent's plant, which decides the dimensions it takes part in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AgentKind {
    /// Quadrotor (eq. UAV): observes the leader in x, y and z.
    Uav,
    /// Two-wheeled robot (eq. UGV): observes the leader in x and y only.
    Ugv,
}

impl AgentKind {
    /// The leader-observer dimensions l of this kind of agent (docs/model.md#fmu-interfaces).
    pub fn dims(&self) -> &'static [Dim] {
        match self {
            AgentKind::Uav => &[Dim::X, Dim::Y, Dim::Z],
            AgentKind::Ugv => &[Dim::X, Dim::Y],
        }
    }

    pub(crate) fn has(&self, dim: Dim) -> bool {
        self.dims().contains(&dim)
    }

    /// "uav" or "ugv", as in files.
    pub fn name(&self) -> &'static str {
        match self {
            AgentKind::Uav => "uav",
            AgentKind::Ugv => "ugv",
        }
    }
}

/// A spatial dimension l; each runs its own observer graph (docs/model.md#scenario).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Dim {
    X,
    Y,
    Z,
}

impl Dim {
    pub const ALL: [Dim; 3] = [Dim::X, Dim::Y, Dim::Z];

    /// The suffix used in variable names (`xi_p_x`, docs/model.md#fmu-interfaces).
    pub fn name(&self) -> &'static str {
        match self {
            Dim::X => "x",
            Dim::Y => "y",
            Dim::Z => "z",
        }
    }

    /// Position in [`Dim::ALL`], for per-dimension arrays.
    pub(crate) fn index(&self) -> usize {
        *self as usize
    }
}

/// The directed link j → i with nominal weight a_ij.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EdgeSpec {
    /// j, the agent that is listened to.
    pub from: usize,
    /// i, the agent that listens.
    pub to: usize,
    #[serde(default = "one")]
    pub weight: f64,
}

/// The leader link 0 → i with nominal weight b_i.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PinSpec {
    pub agent: usize,
    #[serde(default = "one")]
    pub weight: f64,
}

/// A link fault on `link` in the window [start, end) (docs/model.md#fault-model,
/// fmu-network/FAULTS.md): what `kind` does to the link's weight or to the values received
/// over it.
///
/// `amplitude` is the parameter of `sin_rand` only, and `tau` the generator period of the
/// kinds that draw from the counter-based generator (`sin_rand`, `dropout`, `noise`); the
/// other kinds ignore them, and files leave them out (they read back as the defaults 0.5 and
/// 0.01). The fields stay on the struct, rather than moving into [`FaultKind`], so that
/// code written for the paper's one kind keeps compiling.
///
/// With |amplitude| < weight a `sin_rand` weight stays positive (the paper's 0.5 on weight 1
/// keeps it in [0.5, 1.5]); larger amplitudes are accepted and let the weight change sign
/// transiently. Several faults on one link compose in schedule order (FAULTS.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "FaultRepr", into = "FaultRepr")]
pub struct FaultSpec {
    pub link: LinkRef,
    pub start: f64,
    pub end: f64,
    /// A of `sin_rand`: Δ(t) = A sin(t) rand(t).
    pub amplitude: f64,
    /// Period in seconds over which a generator draw is held (`sin_rand`, `dropout`, `noise`).
    pub tau: f64,
    pub kind: FaultKind,
}

/// What a fault does to its link while active (fmu-network/FAULTS.md has the definitions).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum FaultKind {
    /// The paper's weight corruption (eq. faultmodel): w^f = w + amplitude·sin(t)·rand(t).
    #[default]
    SinRand,
    /// The link carries nothing: w^f = 0.
    Loss,
    /// A degraded (0 < factor < 1), cut (0) or adversarial (< 0) link: w^f = factor·w.
    Scale { factor: f64 },
    /// In each period τ the link is lost with probability `p`, drawn from the generator.
    Dropout { p: f64, mode: DropoutMode },
    /// The receiver gets the sender's values `d` seconds late.
    Delay { d: f64 },
    /// Additive Gaussian noise of standard deviation `sigma` on the received values, held
    /// over each period τ.
    Noise { sigma: f64 },
}

/// What the receiver uses while a `dropout` has the link down.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum DropoutMode {
    /// The link's weight is 0.
    #[default]
    Zero,
    /// The receiver keeps the last value it got over the link (the weight is unchanged).
    Hold,
}

impl DropoutMode {
    pub fn name(&self) -> &'static str {
        match self {
            DropoutMode::Zero => "zero",
            DropoutMode::Hold => "hold",
        }
    }
}

impl FaultKind {
    /// The kind as written in files (`kind = "..."`).
    pub fn name(&self) -> &'static str {
        match self {
            FaultKind::SinRand => "sin_rand",
            FaultKind::Loss => "loss",
            FaultKind::Scale { .. } => "scale",
            FaultKind::Dropout { .. } => "dropout",
            FaultKind::Delay { .. } => "delay",
            FaultKind::Noise { .. } => "noise",
        }
    }

    /// Whether the kind acts on the values received over the link rather than (only) on its
    /// weight: those need the network to keep per-link data ([`crate::faults`]).
    pub fn acts_on_values(&self) -> bool {
        matches!(
            self,
            FaultKind::Delay { .. }
                | FaultKind::Noise { .. }
                | FaultKind::Dropout {
                    mode: DropoutMode::Hold,
                    ..
                }
        )
    }
}

/// The link a fault acts on. In files: `{ from = j, to = i }` or `{ pin = i }`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "LinkRepr", into = "LinkRepr")]
pub enum LinkRef {
    /// The edge j → i (a_ij), j = `from`, i = `to`.
    Edge { from: usize, to: usize },
    /// The leader pin of agent i (b_i).
    Pin { agent: usize },
}

impl std::fmt::Display for LinkRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LinkRef::Edge { from, to } => write!(f, "edge {from} -> {to} (a_{to}{from})"),
            LinkRef::Pin { agent } => write!(f, "pin of agent {agent} (b_{agent})"),
        }
    }
}

/// The virtual leader (eq. VL, docs/model.md#scenario): ζ0 = [vx(t−t0),
/// amp_y sin(omega_y(t−t0)), z] for t > t0, and [0, 0, z] at rest before
/// (docs/decisions.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LeaderSpec {
    pub t0: f64,
    pub vx: f64,
    pub amp_y: f64,
    pub omega_y: f64,
    pub z: f64,
    /// The leader comes from the network's inputs `leader_in_p_<d>`, `leader_in_v_<d>` and
    /// `leader_in_a_<d>` instead of this trajectory (a tool driving the formation, e.g.
    /// through a container FMU, docs/container.md); absent or false, the variable table is
    /// what it always was.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub input: bool,
}

impl Default for LeaderSpec {
    /// The paper's leader: ζ0 = [t − 5, 2 sin(0.5(t − 5)), 4].
    fn default() -> Self {
        LeaderSpec {
            t0: 5.0,
            vx: 1.0,
            amp_y: 2.0,
            omega_y: 0.5,
            z: 4.0,
            input: false,
        }
    }
}

/// Global index of a fault's link: into `cfg.edges` or `cfg.pins`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum LinkIndex {
    Edge(usize),
    Pin(usize),
}

/// The links of a configuration by their ends, for finding many faults' links: one
/// [`NetworkConfig::link_index`] per fault searches the edges, which is quadratic in a
/// swarm (15 000 faults × 150 000 edges at 100 000 agents).
pub(crate) struct LinkLookup {
    edges: HashMap<(usize, usize), usize>,
    pins: HashMap<usize, usize>,
}

impl LinkLookup {
    /// What [`NetworkConfig::link_index`] gives (the first of duplicate links too).
    pub(crate) fn get(&self, link: &LinkRef) -> Option<LinkIndex> {
        match *link {
            LinkRef::Edge { from, to } => self.edges.get(&(from, to)).map(|&k| LinkIndex::Edge(k)),
            LinkRef::Pin { agent } => self.pins.get(&agent).map(|&k| LinkIndex::Pin(k)),
        }
    }
}

impl NetworkConfig {
    /// Parses a TOML network description and [validates](Self::validate) it.
    /// Syntax errors name the offending field and its line.
    pub fn from_toml_str(s: &str) -> Result<Self, String> {
        let cfg: NetworkConfig = toml::from_str(s).map_err(|e| format!("network configuration: {e}"))?;
        cfg.validate()?;
        Ok(cfg)
    }

    pub fn n_agents(&self) -> usize {
        self.agents.len()
    }

    /// The agent with global id `id` (1..=N), if any.
    pub fn agent(&self, id: usize) -> Option<&AgentSpec> {
        id.checked_sub(1).and_then(|k| self.agents.get(k))
    }

    /// Index into `edges` of the edge j → i.
    pub fn edge_index(&self, from: usize, to: usize) -> Option<usize> {
        self.edges.iter().position(|e| e.from == from && e.to == to)
    }

    /// Index into `pins` of agent i's pin.
    pub fn pin_index(&self, agent: usize) -> Option<usize> {
        self.pins.iter().position(|p| p.agent == agent)
    }

    /// Where a fault's link lives in `edges` / `pins`.
    pub(crate) fn link_index(&self, link: &LinkRef) -> Option<LinkIndex> {
        match *link {
            LinkRef::Edge { from, to } => self.edge_index(from, to).map(LinkIndex::Edge),
            LinkRef::Pin { agent } => self.pin_index(agent).map(LinkIndex::Pin),
        }
    }

    /// Every link by its ends ([`LinkLookup`]).
    pub(crate) fn link_lookup(&self) -> LinkLookup {
        let mut edges = HashMap::with_capacity(self.edges.len());
        for (k, e) in self.edges.iter().enumerate() {
            edges.entry((e.from, e.to)).or_insert(k);
        }
        let mut pins = HashMap::with_capacity(self.pins.len());
        for (k, p) in self.pins.iter().enumerate() {
            pins.entry(p.agent).or_insert(k);
        }
        LinkLookup { edges, pins }
    }

    /// Agents (global ids, ascending) that have dimension `dim`.
    pub fn agents_with(&self, dim: Dim) -> Vec<usize> {
        self.agents
            .iter()
            .filter(|a| a.kind.has(dim))
            .map(|a| a.id)
            .collect()
    }
}
