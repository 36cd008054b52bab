//! `network.fmu`: the virtual leader, the directed communication graph with faulty link
//! weights, and the non-local terms of the observer (docs/model.md#scenario,
//! docs/model.md#leader-observer, docs/model.md#fault-model, docs/model.md#fmu-interfaces).
//!
//! The outputs are algebraic in the inputs and the time (direct feedthrough, declared in
//! ModelStructure): at time t, per dimension,
//! ξ = L^f(t)-weighted disagreement with the leader (eq. leaderstateerror),
//! c = L⁻¹ ξ_p and g = Lᵀ w with the nominal L (eq. alpha). Each evaluation is O(edges):
//! the nominal Laplacian is factored once per dimension when the graph is loaded.
//!
//! Faults that act on the received values rather than the weights (`delay`, `noise`,
//! `dropout` with mode `hold`, FAULTS.md) make the receivers' values depend on the past
//! too: the network then keeps a history of the values sent, which is its FMU state.
//!
//! The graph comes from `resources/network.toml` (written by the packager for a scenario);
//! the variable table is generated from it, so the binary and modelDescription.xml agree.
#![forbid(unsafe_code)]

pub mod certified;
pub mod faults;
pub mod laplacian;
pub mod topology;

use std::path::Path;
use std::sync::Arc;

use fmi2_slave::{Ctx, Dependencies, Model, ModelDescription, ModelInfo, Values, VarTable, Vr};
use fmu_agent::table::{Decl, Unit};
use fmu_agent::variables;
use formation_control::trajectory::{LeaderState, LeaderTrajectory};
use serde::{Deserialize, Serialize};

use certified::{BoundMemory, DimBounds, LinkErrors};
use faults::{FaultSchedule, FaultState, Quantity, Received, Sources, ValuePlan};
use laplacian::DimGraph;
use topology::{Dim, FaultKind, FaultSpec, LeaderSpec, NetworkConfig};

const MODEL_IDENTIFIER: &str = "network";
/// Name of the graph file inside `resources/`.
pub const RESOURCE_FILE: &str = "network.toml";
/// Largest exact dependency list written for an [L⁻¹ξ]_i output; larger ones are declared
/// as depending on every input, which keeps modelDescription.xml O(edges) for big swarms.
const MAX_SOLVE_DEPS: usize = 64;

const M: Unit = Some("m");
const MS: Unit = Some("m/s");
const MS2: Unit = Some("m/s2");
const S: Unit = Some("s");
const PER_S: Unit = Some("1/s");
const RAD_S: Unit = Some("rad/s");

variables! {
    /// The seed S of rand(t) (docs/model.md#fault-model).
    pub(crate) struct SeedParam(seed: i32) {
        seed: parameter_int("seed", seed, Some(0),
            "Seed S of the fault generator rand(t) (see the model docs: fault-model)"),
    }
}

/// Fault `{n}` on `{link}`, overriding the window and the kind's parameter of network.toml
/// (docs/model.md#fault-model, FAULTS.md): `fault<n>_start`, `fault<n>_end` and, by kind,
/// `fault<n>_amplitude` (sin_rand), `_factor` (scale), `_p` (dropout), `_d` (delay) or
/// `_sigma` (noise); a loss has none.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FaultVars {
    start: Vr,
    end: Vr,
    param: Option<Vr>,
}

impl FaultVars {
    fn declare(decl: &mut Decl<'_>, f: &FaultSpec) -> Self {
        // The paper's rows, in their order and words: the GUID hashes the table.
        let start = decl.parameter(
            "fault{n}_start",
            f.start,
            S,
            ..,
            "Start of fault {n} on the {link} (eq. faultmodel)",
        );
        let end = decl.parameter(
            "fault{n}_end",
            f.end,
            S,
            ..,
            "End (exclusive) of fault {n} on the {link}",
        );
        const INF: f64 = f64::INFINITY;
        let param = match f.kind {
            FaultKind::SinRand => Some(decl.parameter(
                "fault{n}_amplitude",
                f.amplitude,
                None,
                ..,
                "Amplitude of fault {n}: delta = amplitude sin(t) rand(t)",
            )),
            FaultKind::Loss => None,
            FaultKind::Scale { factor } => Some(decl.parameter(
                "fault{n}_factor",
                factor,
                None,
                ..,
                "Factor of fault {n} (scale): the weight becomes factor times the nominal one",
            )),
            FaultKind::Dropout { p, .. } => Some(decl.parameter(
                "fault{n}_p",
                p,
                None,
                0.0..=1.0,
                "Probability that fault {n} (dropout) has the link down in each period",
            )),
            FaultKind::Delay { d } => Some(decl.parameter(
                "fault{n}_d",
                d,
                S,
                0.0..=INF,
                "Delay of fault {n}: the receiver gets the values d seconds late",
            )),
            FaultKind::Noise { sigma } => Some(decl.parameter(
                "fault{n}_sigma",
                sigma,
                None,
                0.0..=INF,
                "Standard deviation of the noise fault {n} adds to the received values",
            )),
        };
        FaultVars { start, end, param }
    }
}

variables! {
    /// The virtual leader ζ0, overriding network.toml (docs/model.md#scenario).
    pub(crate) struct LeaderParams(l: &LeaderSpec) {
        t0: parameter("leader_t0", l.t0, S, ..,
            "Leader start time t0: at rest at [0, 0, z] before (see the model docs: scenario)"),
        vx: parameter("leader_vx", l.vx, MS, .., "Leader speed in x after t0"),
        amp_y: parameter("leader_amp_y", l.amp_y, M, ..,
            "Leader amplitude in y: amp_y sin(omega_y (t - t0))"),
        omega_y: parameter("leader_omega_y", l.omega_y, RAD_S, .., "Leader angular rate in y"),
        z: parameter("leader_z", l.z, M, .., "Leader altitude"),
    }
}

variables! {
    /// What agent `{id}` sends in `{dim}`.
    pub(crate) struct AgentInputs() {
        zeta_p: input("a{id}_zeta_p_{dim}", M, "Agent {id}'s leader position estimate in {dim}"),
        zeta_v: input("a{id}_zeta_v_{dim}", MS, "Agent {id}'s leader velocity estimate in {dim}"),
        w: input("a{id}_w_{dim}", PER_S, "Agent {id}'s w = r p eps in {dim}"),
    }
}

variables! {
    /// What agent `{id}` receives in `{dim}` (docs/model.md#leader-observer), each output
    /// with the inputs it feeds through from.
    pub(crate) struct AgentOutputs(
        xi_p_deps: Dependencies,
        xi_v_deps: Dependencies,
        linv_xi_deps: Dependencies,
        lt_w_deps: Dependencies,
    ) {
        xi_p: output_depending("a{id}_xi_p_{dim}", M,
            "xi_p of agent {id} in {dim} with the faulty weights (eq. leaderstateerror)", xi_p_deps),
        xi_v: output_depending("a{id}_xi_v_{dim}", MS,
            "xi_v of agent {id} in {dim} with the faulty weights", xi_v_deps),
        linv_xi: output_depending("a{id}_linv_xi_{dim}", M,
            "[L^-1 xi_p]_{id} in {dim}, nominal L (eq. alpha)", linv_xi_deps),
        lt_w: output_depending("a{id}_lt_w_{dim}", PER_S,
            "[L^T w]_{id} in {dim}, nominal L (eq. alpha)", lt_w_deps),
    }
}

variables! {
    /// The certified bound of agent `{id}` in `{dim}` (docs/model.md#certified-bound),
    /// declared when the network has `[certified]`.
    pub(crate) struct BoundOutputs() {
        b: output_depending("a{id}_zeta_bound_{dim}", M,
            "Certified bound B >= |zeta_p - zeta_0| of agent {id} in {dim} (see the model docs: certified-bound)", Dependencies::All),
        b_v: output_depending("a{id}_zeta_v_bound_{dim}", MS,
            "Certified bound B_v >= |zeta_v - zeta_0v| of agent {id} in {dim}", Dependencies::All),
        floor: output_depending("a{id}_rho_floor_{dim}", M,
            "Floor of rho for agent {id} in {dim}: (1 + m)(d_i B_i + sum_j a_ij B_j + E_i)", Dependencies::All),
        in_degree: output_depending("a{id}_in_degree_{dim}", None,
            "Faulty in-degree sum_j |a_ij^f| + |b_i^f| of agent {id} in {dim} (0: cut off)", Dependencies::All),
        reconnects: output_depending("a{id}_reconnects_{dim}", None,
            "Reconnections of agent {id}'s in-links in {dim} so far", Dependencies::All),
    }
}

variables! {
    /// The faulty weight of the edge `{from}` → `{to}` (docs/model.md#fault-model).
    pub(crate) struct EdgeVars() {
        a_f: output("w_{from}_{to}", None,
            "Faulty weight a_{to}{from}^f(t) of the link {from} -> {to} (eq. faultmodel)"),
    }
}

variables! {
    /// The faulty weight of agent `{agent}`'s leader pin (docs/model.md#fault-model).
    pub(crate) struct PinVars() {
        b_f: output("b_{agent}", None, "Faulty leader weight b_{agent}^f(t) (eq. faultmodel)"),
    }
}

/// The leader's outputs, each once per dimension: ζ0 and its two derivatives
/// (docs/model.md#scenario).
const LEADER_OUTPUTS: [(&str, Unit, &str); 3] = [
    (
        "leader_p_{dim}",
        M,
        "Virtual leader position zeta_0 in {dim} (see the model docs: scenario)",
    ),
    ("leader_v_{dim}", MS, "Virtual leader velocity in {dim}"),
    ("leader_a_{dim}", MS2, "Virtual leader acceleration in {dim}"),
];

/// The variables of one agent in one dimension.
#[derive(Clone, Copy, Debug)]
pub(crate) struct AgentDimVars {
    inputs: AgentInputs,
    outputs: AgentOutputs,
}

/// Value references of the network.
#[derive(Clone, Debug)]
pub struct NetVars {
    seed: Vr,
    faults: Vec<FaultVars>,
    leader: LeaderParams,
    /// Per dimension (x, y, z), per local agent index of that dimension's graph.
    dims: Vec<Vec<AgentDimVars>>,
    leader_p: [Vr; 3],
    leader_v: [Vr; 3],
    leader_a: [Vr; 3],
    edges: Vec<EdgeVars>,
    pins: Vec<PinVars>,
    /// Per dimension and local agent, with `[certified]` (empty without).
    bounds: Vec<Vec<BoundOutputs>>,
    /// The count of link values that broke the declared error bounds, with `[certified]`.
    declaration_violations: Option<Vr>,
    /// With `[leader] input = true`: the inputs ζ0, ζ̇0 and ζ̈0 per dimension.
    leader_in: Option<[[Vr; 3]; 3]>,
}

fn graphs(cfg: &NetworkConfig) -> Result<Vec<DimGraph>, String> {
    Dim::ALL.iter().map(|d| DimGraph::new(cfg, *d)).collect()
}

/// The variable table for graph `cfg` (validated first).
pub fn describe(cfg: &NetworkConfig) -> Result<(ModelDescription, NetVars), String> {
    describe_with_graphs(cfg).map(|(d, v, _)| (d, v))
}

/// [`describe`], also handing back the factored per-dimension graphs it is built from.
fn describe_with_graphs(cfg: &NetworkConfig) -> Result<(ModelDescription, NetVars, Vec<DimGraph>), String> {
    cfg.validate()?;
    let gs = graphs(cfg)?;
    let seed = i32::try_from(cfg.seed).map_err(|_| "seed must fit in a 32-bit FMI Integer".to_string())?;
    let mut table = VarTable::new();
    let mut decl = Decl::new(&mut table);
    let seed = SeedParam::declare(&mut decl, seed).seed;
    let faults = (1..)
        .zip(&cfg.faults)
        .map(|(n, f)| FaultVars::declare(&mut decl.with("n", n).with("link", f.link), f))
        .collect();
    let leader = LeaderParams::declare(&mut decl, &cfg.leader);
    // Inputs first (per dimension, per agent), so that the outputs can name them.
    let mut inputs: Vec<Vec<AgentInputs>> = Vec::new();
    for g in &gs {
        let mut decl = decl.with("dim", g.dim().name());
        inputs.push(
            g.agents()
                .iter()
                .map(|id| AgentInputs::declare(&mut decl.with("id", id)))
                .collect(),
        );
    }
    let mut dims = Vec::new();
    for (g, ins) in gs.iter().zip(&inputs) {
        let mut decl = decl.with("dim", g.dim().name());
        let from = |locals: &[usize], vr: fn(&AgentInputs) -> Vr| {
            Dependencies::Inputs(locals.iter().map(|j| vr(&ins[*j])).collect())
        };
        let mut agents = Vec::new();
        for (i, id) in g.agents().iter().enumerate() {
            let xi_deps = g.xi_deps(i);
            let solve_deps = match g.solve_deps(i, MAX_SOLVE_DEPS) {
                Some(d) => from(&d, |a| a.zeta_p),
                None => Dependencies::All,
            };
            let outputs = AgentOutputs::declare(
                &mut decl.with("id", id),
                from(&xi_deps, |a| a.zeta_p),
                from(&xi_deps, |a| a.zeta_v),
                solve_deps,
                from(&g.lt_deps(i), |a| a.w),
            );
            agents.push(AgentDimVars {
                inputs: ins[i],
                outputs,
            });
        }
        dims.push(agents);
    }
    let [leader_p, leader_v, leader_a] = LEADER_OUTPUTS.map(|(name, unit, description)| {
        Dim::ALL.map(|d| decl.with("dim", d.name()).output(name, unit, description))
    });
    let edges = cfg
        .edges
        .iter()
        .map(|e| EdgeVars::declare(&mut decl.with("from", e.from).with("to", e.to)))
        .collect();
    let pins = cfg
        .pins
        .iter()
        .map(|p| PinVars::declare(&mut decl.with("agent", p.agent)))
        .collect();
    // Last, so that a network without [certified] has the table it always had.
    let bounds = if cfg.certified.is_some() {
        gs.iter()
            .map(|g| {
                let mut decl = decl.with("dim", g.dim().name());
                g.agents()
                    .iter()
                    .map(|id| BoundOutputs::declare(&mut decl.with("id", id)))
                    .collect()
            })
            .collect()
    } else {
        Vec::new()
    };
    let declaration_violations = cfg.certified.is_some().then(|| {
        decl.output_depending(
            "cert_declaration_violations",
            None,
            "Link values so far that erred by more than [certified] declares (each one voids the certified bound's promise; see the model docs: certified-bound)",
            Dependencies::All,
        )
    });
    // Last as well: the input leader (docs/container.md).
    let leader_in = cfg.leader.input.then(|| {
        [
            (
                "leader_in_p_{dim}",
                M,
                "Leader position zeta_0 in {dim}, from the environment ([leader] input = true)",
            ),
            (
                "leader_in_v_{dim}",
                MS,
                "Leader velocity in {dim}, from the environment",
            ),
            (
                "leader_in_a_{dim}",
                MS2,
                "Leader acceleration in {dim}, from the environment",
            ),
        ]
        .map(|(name, unit, description)| {
            Dim::ALL.map(|d| decl.with("dim", d.name()).input(name, unit, description))
        })
    });
    drop(decl);
    if leader_in.is_some() {
        // Every output may now depend on the leader's inputs: the pinned agents' ξ and,
        // through L^-1, the others'.
        for vr in 0..table.len() {
            if table
                .get(vr)
                .is_some_and(|v| v.causality == fmi2_slave::Causality::Output)
            {
                table.set_dependencies(vr, Dependencies::All);
            }
        }
    }
    let info = ModelInfo {
        model_name: "network".into(),
        model_identifier: MODEL_IDENTIFIER,
        description: format!(
            "Virtual leader and directed communication graph ({} agents, {} edges, {} leader pins, {} link faults) supplying the distributed leader-state errors and the non-local observer terms",
            cfg.agents.len(),
            cfg.edges.len(),
            cfg.pins.len(),
            cfg.faults.len()
        ),
        version: env!("CARGO_PKG_VERSION"),
    };
    let vars = NetVars {
        seed,
        faults,
        leader,
        dims,
        leader_p,
        leader_v,
        leader_a,
        edges,
        pins,
        bounds,
        declaration_violations,
        leader_in,
    };
    // The paper's run: 40 s from t_s = 1 ms (docs/decisions.md), steps of 1 ms.
    Ok((
        ModelDescription::new(info, table, Some((0.001, 40.0, 0.001))),
        vars,
        gs,
    ))
}

/// Working vectors of one evaluation (not part of the FMU state).
#[derive(Clone, Debug, Default)]
struct Scratch {
    zeta_p: Vec<f64>,
    zeta_v: Vec<f64>,
    w: Vec<f64>,
    xi_p: Vec<f64>,
    xi_v: Vec<f64>,
    c: Vec<f64>,
    g: Vec<f64>,
    edge_w: Vec<f64>,
    pin_w: Vec<f64>,
    /// The senders' current values, per column of the value plan.
    current: Vec<f64>,
    received: Received,
    /// The certified bounds of each dimension at the last evaluation.
    bounds: Vec<DimBounds>,
    link_errors: LinkErrors,
}

/// The fault schedule and the leader with the parameter overrides applied: derived from the
/// parameters, rebuilt after a state is deserialised.
#[derive(Clone, Debug)]
struct Runtime {
    schedule: FaultSchedule,
    leader: LeaderTrajectory,
}

/// What never changes after instantiation: the graph of the resources, its variables and
/// the factorisation of its nominal Laplacians (no parameter changes the topology).
#[derive(Clone, Debug)]
pub struct NetStatic {
    vars: NetVars,
    cfg: NetworkConfig,
    graphs: Vec<DimGraph>,
    /// The links whose received values faults change, and what the state keeps for them.
    plan: ValuePlan,
    /// The input behind each column of the plan (the sender's ζ_p or ζ_v in a dimension).
    column_vrs: Vec<Vr>,
}

/// The network model. Without value faults (`delay`, `noise`, `dropout` with mode `hold`)
/// it has no dynamic state (its outputs are algebraic in the inputs, the parameters and the
/// time); with them, its state is what those faults remember ([`FaultState`]: the history
/// of the values sent, the values held), saved and restored with the FMU state. The fault
/// schedule is a cache, rebuilt from the parameters whenever it is missing.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Network {
    #[serde(skip)]
    rt: Option<Runtime>,
    #[serde(skip)]
    scratch: Scratch,
    faults: FaultState,
    /// The certified bound's memory of the last communication point (empty without
    /// `[certified]`).
    #[serde(default)]
    bounds: BoundMemory,
}

use certified::leader_of;

/// The resources' graph with the parameter overrides (seed, fault windows and amplitudes,
/// leader) applied.
fn effective_config(st: &NetStatic, v: &Values) -> Result<NetworkConfig, String> {
    let mut cfg = st.cfg.clone();
    cfg.seed = u64::try_from(v.int[st.vars.seed]).map_err(|_| "parameter seed must be >= 0".to_string())?;
    for (k, (f, vrs)) in cfg.faults.iter_mut().zip(&st.vars.faults).enumerate() {
        f.start = v.real[vrs.start];
        f.end = v.real[vrs.end];
        if let Some(vr) = vrs.param {
            let x = v.real[vr];
            match &mut f.kind {
                FaultKind::SinRand => f.amplitude = x,
                FaultKind::Loss => {}
                FaultKind::Scale { factor } => *factor = x,
                FaultKind::Dropout { p, .. } => *p = x,
                FaultKind::Delay { d } => *d = x,
                FaultKind::Noise { sigma } => *sigma = x,
            }
        }
        let n = k + 1;
        if f.start >= f.end {
            return Err(format!(
                "fault{n}_start = {} must be before fault{n}_end = {}",
                f.start, f.end,
            ));
        }
        if let Some((field, e)) = f.parameter_errors().into_iter().next() {
            return Err(format!("parameter fault{n}_{field}: {e}"));
        }
    }
    let l = &st.vars.leader;
    cfg.leader.t0 = v.real[l.t0];
    cfg.leader.vx = v.real[l.vx];
    cfg.leader.amp_y = v.real[l.amp_y];
    cfg.leader.omega_y = v.real[l.omega_y];
    cfg.leader.z = v.real[l.z];
    Ok(cfg)
}

impl Network {
    /// The fault state a fresh instance of `st` starts from.
    pub fn new(st: &NetStatic) -> Self {
        Network {
            faults: st.plan.fresh_state(),
            ..Network::default()
        }
    }

    /// The memory of the value faults (for tests and diagnostics).
    pub fn fault_state(&self) -> &FaultState {
        &self.faults
    }

    fn ensure_runtime(&mut self, st: &NetStatic, v: &Values) -> Result<(), String> {
        if self.rt.is_none() {
            let cfg = effective_config(st, v)?;
            self.rt = Some(Runtime {
                schedule: FaultSchedule::new(&cfg)?,
                leader: leader_of(&cfg),
            });
        }
        Ok(())
    }

    /// The senders' current values, per column of the value plan, into the scratch.
    fn gather_current(&mut self, st: &NetStatic, v: &Values) {
        let cur = &mut self.scratch.current;
        cur.clear();
        cur.extend(st.column_vrs.iter().map(|&vr| v.real[vr]));
    }

    /// Every output at time t from the current inputs.
    fn evaluate(&mut self, st: &NetStatic, v: &mut Values, t: f64) -> Result<(), String> {
        self.ensure_runtime(st, v)?;
        let value_faults = !st.plan.is_empty();
        if value_faults {
            self.gather_current(st, v);
        }
        let rt = self.rt.as_ref().expect("built above");
        let s = &mut self.scratch;
        let vars = &st.vars;
        s.edge_w.resize(st.cfg.edges.len(), 0.0);
        s.pin_w.resize(st.cfg.pins.len(), 0.0);
        rt.schedule.weights_at(t, &mut s.edge_w, &mut s.pin_w);
        // Only links with a value fault active at t get a received value of their own; the
        // paper's schedule never takes this branch.
        let corrupted = value_faults && {
            if s.received.edge[0][0].len() != st.cfg.edges.len()
                || s.received.pin[0][0].len() != st.cfg.pins.len()
            {
                s.received = Received::new(st.cfg.edges.len(), st.cfg.pins.len());
            }
            let src = Sources {
                t,
                current: &s.current,
                leader: &rt.leader,
            };
            st.plan
                .received_at(&rt.schedule, &self.faults, &src, &mut s.received)
        };
        // The leader's branch (at rest or moving) is taken with the same tolerance as the
        // fault windows, so that a sample a rounding error below t0 counts as at t0
        // (docs/decisions.md).
        let leader = match &vars.leader_in {
            Some([p, vel, a]) => LeaderState {
                p: p.map(|vr| v.real[vr]),
                v: vel.map(|vr| v.real[vr]),
                a: a.map(|vr| v.real[vr]),
            },
            None => rt.leader.eval(t, t + fmi2_model::time::TOLERANCE),
        };
        let r = &mut v.real;
        for l in 0..3 {
            r[vars.leader_p[l]] = leader.p[l];
            r[vars.leader_v[l]] = leader.v[l];
            r[vars.leader_a[l]] = leader.a[l];
        }
        for (e, w) in vars.edges.iter().zip(&s.edge_w) {
            r[e.a_f] = *w;
        }
        for (p, w) in vars.pins.iter().zip(&s.pin_w) {
            r[p.b_f] = *w;
        }
        for (g, agents) in st.graphs.iter().zip(&vars.dims) {
            let n = g.n();
            let l = g.dim().index();
            for buf in [
                &mut s.zeta_p,
                &mut s.zeta_v,
                &mut s.w,
                &mut s.xi_p,
                &mut s.xi_v,
                &mut s.c,
                &mut s.g,
            ] {
                buf.resize(n, 0.0);
            }
            for (i, a) in agents.iter().enumerate() {
                s.zeta_p[i] = r[a.inputs.zeta_p];
                s.zeta_v[i] = r[a.inputs.zeta_v];
                s.w[i] = r[a.inputs.w];
            }
            if corrupted {
                let (re, rp) = (&s.received.edge[l], &s.received.pin[l]);
                g.xi_received(
                    &s.zeta_p,
                    leader.p[l],
                    &s.edge_w,
                    &s.pin_w,
                    &re[0],
                    &rp[0],
                    &mut s.xi_p,
                );
                g.xi_received(
                    &s.zeta_v,
                    leader.v[l],
                    &s.edge_w,
                    &s.pin_w,
                    &re[1],
                    &rp[1],
                    &mut s.xi_v,
                );
            } else {
                g.xi(&s.zeta_p, leader.p[l], &s.edge_w, &s.pin_w, &mut s.xi_p);
                g.xi(&s.zeta_v, leader.v[l], &s.edge_w, &s.pin_w, &mut s.xi_v);
            }
            // c = L⁻¹ξ_p sees the faults through the ξ_p the agents are handed; g = Lᵀw is
            // the nominal L with the current w (FAULTS.md#non-local-terms).
            g.solve(&s.xi_p, &mut s.c);
            g.transpose_mul(&s.w, &mut s.g);
            for (i, a) in agents.iter().enumerate() {
                r[a.outputs.xi_p] = s.xi_p[i];
                r[a.outputs.xi_v] = s.xi_v[i];
                r[a.outputs.linv_xi] = s.c[i];
                r[a.outputs.lt_w] = s.g[i];
            }
            if let Some(spec) = &st.cfg.certified {
                certified::LinkErrors::at(&st.cfg, spec, l, t, &mut s.link_errors);
                s.bounds.resize_with(st.graphs.len(), DimBounds::default);
                let out = &mut s.bounds[l];
                let inp = certified::DimInputs {
                    dim: l,
                    t,
                    zeta_p: &s.zeta_p,
                    zeta_v: &s.zeta_v,
                    xi_p: &s.xi_p,
                    xi_v: &s.xi_v,
                    edge_w: &s.edge_w,
                    pin_w: &s.pin_w,
                    errors: &s.link_errors,
                    u0: certified::leader_accel(&rt.leader, spec)[l],
                    jump: match self.bounds.t {
                        // The leader starts at t0 (the tolerance of its branch switch).
                        Some(tp)
                            if tp + fmi2_model::time::TOLERANCE < rt.leader.t0
                                && rt.leader.t0 <= t + fmi2_model::time::TOLERANCE =>
                        {
                            certified::leader_bounds(&rt.leader).0[l]
                        }
                        _ => 0.0,
                    },
                    received: corrupted.then(|| (&s.received.edge[l], &s.received.pin[l])),
                    zeta0: [leader.p[l], leader.v[l]],
                };
                certified::evaluate(g, &st.cfg, spec, &self.bounds, &inp, out);
                out.zeta_p.clone_from(&s.zeta_p);
                out.zeta_v.clone_from(&s.zeta_v);
                if let Some(vr) = vars.declaration_violations {
                    let now: u64 = s.bounds.iter().map(|b| b.declaration_violations).sum();
                    r[vr] = (self.bounds.declaration_violations + now) as f64;
                }
                let out = &s.bounds[l];
                for (i, o) in vars.bounds[l].iter().enumerate() {
                    r[o.b] = out.b[i];
                    r[o.b_v] = out.b_v[i];
                    r[o.floor] = out.floor[i];
                    r[o.in_degree] = out.in_degree[i];
                    r[o.reconnects] = out.reconnects[i];
                }
            }
        }
        Ok(())
    }

    /// The certified bound's memory becomes that of t (the evaluation at t, from the inputs
    /// the step holds).
    fn commit_bounds(&mut self, st: &NetStatic, v: &mut Values, t: f64) -> Result<(), String> {
        self.evaluate(st, v, t)?;
        let s = &self.scratch;
        let m = &mut self.bounds;
        m.t = Some(t);
        m.dims = s
            .bounds
            .iter()
            .map(|b| {
                (0..b.b.len())
                    .map(|i| formation_control::certified::BoundState {
                        b: b.b[i],
                        b_v: b.b_v[i],
                        zeta_p: b.zeta_p[i],
                        zeta_v: b.zeta_v[i],
                    })
                    .collect()
            })
            .collect();
        m.reconnects = s.bounds.iter().map(|b| b.reconnects.clone()).collect();
        m.edge_down = s.edge_w.iter().map(|&w| w == 0.0).collect();
        m.pin_down = s.pin_w.iter().map(|&w| w == 0.0).collect();
        m.declaration_violations += s.bounds.iter().map(|b| b.declaration_violations).sum::<u64>();
        Ok(())
    }
}

/// Reads the graph shipped in `resources/`.
fn load_resources(resources: Option<&Path>) -> Result<NetworkConfig, String> {
    let dir = resources.ok_or("network.fmu needs its resources folder (fmuResourceLocation was empty)")?;
    let path = dir.join(RESOURCE_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        format!(
            "cannot read {}: {e}; repack the FMU with `orchestrator pack`",
            path.display()
        )
    })?;
    NetworkConfig::from_toml_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

impl Model for Network {
    const MODEL_IDENTIFIER: &'static str = MODEL_IDENTIFIER;
    type Static = NetStatic;
    const LAZY_OUTPUTS: bool = true;

    fn instantiate(
        resources: Option<&Path>,
    ) -> Result<(Self, Arc<NetStatic>, Arc<ModelDescription>), String> {
        let cfg = load_resources(resources)?;
        let (desc, vars, graphs) = describe_with_graphs(&cfg)?;
        let plan = ValuePlan::new(&cfg);
        let column_vrs = plan
            .columns
            .iter()
            .map(|&(agent, dim, q)| {
                let g = &graphs[dim.index()];
                let local = g
                    .local_index(agent)
                    .expect("a link's dimensions are those both of its agents have");
                let ins = &vars.dims[dim.index()][local].inputs;
                match q {
                    Quantity::P => ins.zeta_p,
                    Quantity::V => ins.zeta_v,
                }
            })
            .collect();
        let st = NetStatic {
            vars,
            cfg,
            graphs,
            plan,
            column_vrs,
        };
        Ok((Network::new(&st), Arc::new(st), Arc::new(desc)))
    }

    fn initialize(&mut self, st: &NetStatic, v: &mut Values, _ctx: &mut Ctx, t0: f64) -> Result<(), String> {
        // Parameters may have changed since the last evaluation, and a run starts with no
        // history.
        self.rt = None;
        self.faults = st.plan.fresh_state();
        self.bounds = BoundMemory::default();
        self.evaluate(st, v, t0)
    }

    /// Nothing to integrate: the outputs of t + h are evaluated when next read
    /// (`LAZY_OUTPUTS`). The value faults record the inputs of t, which the step holds.
    fn do_step(
        &mut self,
        st: &NetStatic,
        v: &mut Values,
        _ctx: &mut Ctx,
        t: f64,
        _h: f64,
    ) -> Result<(), String> {
        // Before the value faults move on: the bound's evaluation at t reads their memory of t.
        if st.cfg.certified.is_some() {
            self.commit_bounds(st, v, t)?;
        }
        if st.plan.is_empty() {
            return Ok(());
        }
        self.ensure_runtime(st, v)?;
        self.gather_current(st, v);
        let rt = self.rt.as_ref().expect("built above");
        let src = Sources {
            t,
            current: &self.scratch.current,
            leader: &rt.leader,
        };
        st.plan.commit(&rt.schedule, &mut self.faults, &src);
        Ok(())
    }

    fn update_outputs(
        &mut self,
        st: &NetStatic,
        v: &mut Values,
        _ctx: &mut Ctx,
        t: f64,
    ) -> Result<(), String> {
        self.evaluate(st, v, t)
    }

    fn check_state(&self, st: &NetStatic) -> Result<(), String> {
        st.plan.check_state(&self.faults)
    }
}

/// Body of documentation/index.html for graph `cfg`.
pub fn documentation(cfg: &NetworkConfig) -> String {
    let edges: Vec<String> = cfg
        .edges
        .iter()
        .map(|e| format!("{}→{} ({})", e.from, e.to, e.weight))
        .collect();
    let pins: Vec<String> = cfg
        .pins
        .iter()
        .map(|p| format!("0→{} ({})", p.agent, p.weight))
        .collect();
    let faults: Vec<String> = cfg
        .faults
        .iter()
        .map(|f| {
            let what = match f.kind {
                FaultKind::SinRand => format!("amplitude {}, τ = {} s", f.amplitude, f.tau),
                FaultKind::Loss => "loss".to_string(),
                FaultKind::Scale { factor } => format!("scale by {factor}"),
                FaultKind::Dropout { p, mode } => {
                    format!("dropout p = {p} per τ = {} s, mode {}", f.tau, mode.name())
                }
                FaultKind::Delay { d } => format!("delay {d} s"),
                FaultKind::Noise { sigma } => format!("noise σ = {sigma}, τ = {} s", f.tau),
            };
            format!("{} on [{}, {}) s, {what}", f.link, f.start, f.end)
        })
        .collect();
    format!(
        r#"<h2>What it computes (see the model docs: leader-observer, fault-model)</h2>
<p>At time t, for every dimension l and agent i of that dimension's sub-graph (the agents that have dimension l, with their leader pins):</p>
<pre>
ξp,i = Σ_j a_ij^f(t) (ζp,i − ζp,j) + b_i^f(t) (ζp,i − ζ0)        ξv,i likewise      (eq. leaderstateerror)
c_i  = [L⁻¹ ξp]_i,   g_i = [Lᵀ w]_i                    nominal Laplacian L = D − A  (eq. alpha)
a_ij^f(t) = a_ij + Δa_ij(t),   Δ(t) = amplitude · sin(t) · rand(t)   inside the fault window (eq. faultmodel)
</pre>
<p>rand(t) is held over periods τ and drawn from splitmix64 of key (S ≪ 32) ⊕ (n ≪ 24) ⊕ ⌊t/τ + 10⁻⁹⌋ for fault entry n and seed S (parameter <code>seed</code>); fault windows and the leader's branch switch use a 10⁻⁹ s tolerance.
Besides the paper's sin_rand, a fault may be a loss (weight 0), a scale (weight times a factor), a dropout (the link lost with probability p in each period τ: weight 0, or the receiver holding the last value it got), a delay (the receiver gets the values d seconds late, interpolated linearly in a history kept in the FMU state) or noise (Gaussian, standard deviation σ, held over τ, added to the received values); several faults on one link act in schedule order, delays first.
The leader is ζ0 = [vx (t − t0), amp_y sin(ω_y (t − t0)), z] after t0 and at rest at [0, 0, z] before.
Each evaluation is O(edges): the nominal Laplacian of each dimension is permuted to block-triangular form (strongly connected components) and its diagonal blocks factored once, at load.
Outputs have direct feedthrough from the inputs listed in ModelStructure.</p>
<h2>This graph (resources/network.toml)</h2>
<p>{} agents; edges j→i (i listens to j): {}; leader pins: {}; faults: {}; seed {}.</p>"#,
        cfg.agents.len(),
        edges.join(", "),
        pins.join(", "),
        if faults.is_empty() {
            "none".to_string()
        } else {
            faults.join("; ")
        },
        cfg.seed
    )
}
