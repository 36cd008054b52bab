//! `network.fmu`: the virtual leader, the directed communication graph with faulty link
//! weights, and the non-local terms of the observer (SPEC §1, §3, §6).
//!
//! The outputs are algebraic in the inputs and the time (direct feedthrough, declared in
//! ModelStructure): at time t, per dimension,
//! ξ = L^f(t)-weighted disagreement with the leader (eq. leaderstateerror),
//! c = L⁻¹ ξ_p and g = Lᵀ w with the nominal L (eq. alpha). Each evaluation is O(edges):
//! the nominal Laplacian is factored once per dimension when the graph is loaded.
//!
//! The graph comes from `resources/network.toml` (written by the packager for a scenario);
//! the variable table is generated from it, so the binary and modelDescription.xml agree.
#![forbid(unsafe_code)]

pub mod faults;
pub mod laplacian;
pub mod topology;

use std::path::Path;
use std::sync::Arc;

use fmi2_slave::{Ctx, Dependencies, Model, ModelDescription, ModelInfo, Values, VarTable, Vr};
use formation_control::trajectory::LeaderTrajectory;
use serde::{Deserialize, Serialize};

use faults::FaultSchedule;
use laplacian::DimGraph;
use topology::{Dim, NetworkConfig};

pub const MODEL_IDENTIFIER: &str = "network";
/// Name of the graph file inside `resources/`.
pub const RESOURCE_FILE: &str = "network.toml";
/// Largest exact dependency list written for an [L⁻¹ξ]_i output; larger ones are declared
/// as depending on every input, which keeps modelDescription.xml O(edges) for big swarms.
const MAX_SOLVE_DEPS: usize = 64;

/// Value references of one dimension of one agent.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AgentDimVars {
    pub zeta_p: Vr,
    pub zeta_v: Vr,
    pub w: Vr,
    pub xi_p: Vr,
    pub xi_v: Vr,
    pub linv_xi: Vr,
    pub lt_w: Vr,
}

/// Value references of the network.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct NetVars {
    /// Per dimension (x, y, z), per local agent index of that dimension's graph.
    pub dims: Vec<Vec<AgentDimVars>>,
    pub leader_p: [Vr; 3],
    pub leader_v: [Vr; 3],
    pub leader_a: [Vr; 3],
    pub edge_w: Vec<Vr>,
    pub pin_w: Vec<Vr>,
    pub seed: Vr,
    /// (start, end, amplitude) per fault entry.
    pub faults: Vec<[Vr; 3]>,
    /// t0, vx, amp_y, omega_y, z.
    pub leader: [Vr; 5],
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
    let mut t = VarTable::new();
    let seed = t.parameter_int(
        "seed",
        i32::try_from(cfg.seed).map_err(|_| "seed must fit in a 32-bit FMI Integer".to_string())?,
        Some(0),
        "Seed S of the fault generator rand(t) (SPEC 1)",
    );
    let mut fault_vars = Vec::new();
    for (k, f) in cfg.faults.iter().enumerate() {
        let n = k + 1;
        let what = f.link.to_string();
        fault_vars.push([
            t.parameter(
                &format!("fault{n}_start"),
                f.start,
                Some("s"),
                &format!("Start of fault {n} on the {what} (eq. faultmodel)"),
            ),
            t.parameter(
                &format!("fault{n}_end"),
                f.end,
                Some("s"),
                &format!("End (exclusive) of fault {n} on the {what}"),
            ),
            t.parameter(
                &format!("fault{n}_amplitude"),
                f.amplitude,
                None,
                &format!("Amplitude of fault {n}: delta = amplitude sin(t) rand(t)"),
            ),
        ]);
    }
    let l = &cfg.leader;
    let leader = [
        t.parameter(
            "leader_t0",
            l.t0,
            Some("s"),
            "Leader start time t0: at rest at [0, 0, z] before (SPEC 1)",
        ),
        t.parameter("leader_vx", l.vx, Some("m/s"), "Leader speed in x after t0"),
        t.parameter(
            "leader_amp_y",
            l.amp_y,
            Some("m"),
            "Leader amplitude in y: amp_y sin(omega_y (t - t0))",
        ),
        t.parameter(
            "leader_omega_y",
            l.omega_y,
            Some("rad/s"),
            "Leader angular rate in y",
        ),
        t.parameter("leader_z", l.z, Some("m"), "Leader altitude"),
    ];
    // Inputs first (per dimension, per agent), so that outputs can name them.
    let mut ins: Vec<Vec<[Vr; 3]>> = Vec::new();
    for g in &gs {
        let dn = g.dim().name();
        ins.push(
            g.agents()
                .iter()
                .map(|id| {
                    [
                        t.input(
                            &format!("a{id}_zeta_p_{dn}"),
                            Some("m"),
                            &format!("Agent {id}'s leader position estimate in {dn}"),
                        ),
                        t.input(
                            &format!("a{id}_zeta_v_{dn}"),
                            Some("m/s"),
                            &format!("Agent {id}'s leader velocity estimate in {dn}"),
                        ),
                        t.input(
                            &format!("a{id}_w_{dn}"),
                            Some("1/s"),
                            &format!("Agent {id}'s w = r p eps in {dn}"),
                        ),
                    ]
                })
                .collect(),
        );
    }
    let mut dims = Vec::new();
    for (g, ins) in gs.iter().zip(&ins) {
        let dn = g.dim().name();
        let pick = |locals: &[usize], k: usize| -> Vec<Vr> { locals.iter().map(|j| ins[*j][k]).collect() };
        let mut agents = Vec::new();
        for (i, id) in g.agents().iter().enumerate() {
            let xi_deps = g.xi_deps(i);
            let solve = match g.solve_deps(i, MAX_SOLVE_DEPS) {
                Some(d) => Dependencies::Inputs(pick(&d, 0)),
                None => Dependencies::All,
            };
            agents.push(AgentDimVars {
                zeta_p: ins[i][0],
                zeta_v: ins[i][1],
                w: ins[i][2],
                xi_p: t.output_depending(
                    &format!("a{id}_xi_p_{dn}"),
                    Some("m"),
                    &format!("xi_p of agent {id} in {dn} with the faulty weights (eq. leaderstateerror)"),
                    Dependencies::Inputs(pick(&xi_deps, 0)),
                ),
                xi_v: t.output_depending(
                    &format!("a{id}_xi_v_{dn}"),
                    Some("m/s"),
                    &format!("xi_v of agent {id} in {dn} with the faulty weights"),
                    Dependencies::Inputs(pick(&xi_deps, 1)),
                ),
                linv_xi: t.output_depending(
                    &format!("a{id}_linv_xi_{dn}"),
                    Some("m"),
                    &format!("[L^-1 xi_p]_{id} in {dn}, nominal L (eq. alpha)"),
                    solve,
                ),
                lt_w: t.output_depending(
                    &format!("a{id}_lt_w_{dn}"),
                    Some("1/s"),
                    &format!("[L^T w]_{id} in {dn}, nominal L (eq. alpha)"),
                    Dependencies::Inputs(pick(&g.lt_deps(i), 2)),
                ),
            });
        }
        dims.push(agents);
    }
    let names = ["x", "y", "z"];
    let leader_p = names.map(|d| {
        t.output(
            &format!("leader_p_{d}"),
            Some("m"),
            &format!("Virtual leader position zeta_0 in {d} (SPEC 1)"),
        )
    });
    let leader_v = names.map(|d| {
        t.output(
            &format!("leader_v_{d}"),
            Some("m/s"),
            &format!("Virtual leader velocity in {d}"),
        )
    });
    let leader_a = names.map(|d| {
        t.output(
            &format!("leader_a_{d}"),
            Some("m/s2"),
            &format!("Virtual leader acceleration in {d}"),
        )
    });
    let edge_w = cfg
        .edges
        .iter()
        .map(|e| {
            t.output(
                &format!("w_{}_{}", e.from, e.to),
                None,
                &format!(
                    "Faulty weight a_{}{}^f(t) of the link {} -> {} (eq. faultmodel)",
                    e.to, e.from, e.from, e.to
                ),
            )
        })
        .collect();
    let pin_w = cfg
        .pins
        .iter()
        .map(|p| {
            t.output(
                &format!("b_{}", p.agent),
                None,
                &format!("Faulty leader weight b_{}^f(t) (eq. faultmodel)", p.agent),
            )
        })
        .collect();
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
        dims,
        leader_p,
        leader_v,
        leader_a,
        edge_w,
        pin_w,
        seed,
        faults: fault_vars,
        leader,
    };
    Ok((
        ModelDescription::new(info, t, Some((0.001, 40.0, 0.001))),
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
    pub vars: NetVars,
    pub cfg: NetworkConfig,
    pub graphs: Vec<DimGraph>,
}

/// The network model. It has no dynamic state of its own (its outputs are algebraic in the
/// inputs, the parameters and the time); the fault schedule is a cache, rebuilt from the
/// parameters whenever it is missing.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Network {
    #[serde(skip)]
    rt: Option<Runtime>,
    #[serde(skip)]
    scratch: Scratch,
}

fn leader_of(cfg: &NetworkConfig) -> LeaderTrajectory {
    let l = &cfg.leader;
    LeaderTrajectory {
        t0: l.t0,
        vx: l.vx,
        amp_y: l.amp_y,
        omega_y: l.omega_y,
        z: l.z,
    }
}

/// The resources' graph with the parameter overrides (seed, fault windows and amplitudes,
/// leader) applied.
fn effective_config(st: &NetStatic, v: &Values) -> Result<NetworkConfig, String> {
    let mut cfg = st.cfg.clone();
    cfg.seed = u64::try_from(v.int[st.vars.seed]).map_err(|_| "parameter seed must be >= 0".to_string())?;
    for (k, (f, vrs)) in cfg.faults.iter_mut().zip(&st.vars.faults).enumerate() {
        f.start = v.real[vrs[0]];
        f.end = v.real[vrs[1]];
        f.amplitude = v.real[vrs[2]];
        if f.start >= f.end {
            return Err(format!(
                "fault{n}_start = {} must be before fault{n}_end = {}",
                f.start,
                f.end,
                n = k + 1
            ));
        }
    }
    let lv = st.vars.leader.map(|vr| v.real[vr]);
    cfg.leader.t0 = lv[0];
    cfg.leader.vx = lv[1];
    cfg.leader.amp_y = lv[2];
    cfg.leader.omega_y = lv[3];
    cfg.leader.z = lv[4];
    Ok(cfg)
}

impl Network {
    /// Every output at time t from the current inputs.
    fn evaluate(&mut self, st: &NetStatic, v: &mut Values, t: f64) -> Result<(), String> {
        if self.rt.is_none() {
            let cfg = effective_config(st, v)?;
            self.rt = Some(Runtime {
                schedule: FaultSchedule::new(&cfg)?,
                leader: leader_of(&cfg),
            });
        }
        let rt = self.rt.as_ref().expect("built above");
        let s = &mut self.scratch;
        let vars = &st.vars;
        s.edge_w.resize(st.cfg.edges.len(), 0.0);
        s.pin_w.resize(st.cfg.pins.len(), 0.0);
        rt.schedule.weights_at(t, &mut s.edge_w, &mut s.pin_w);
        // The leader's branch (at rest or moving) is taken with the same 1e-9 tolerance as
        // the fault windows, so that a sample a rounding error below t0 counts as at t0.
        let leader = rt.leader.eval(t, t + 1e-9);
        let r = &mut v.real;
        for l in 0..3 {
            r[vars.leader_p[l]] = leader.p[l];
            r[vars.leader_v[l]] = leader.v[l];
            r[vars.leader_a[l]] = leader.a[l];
        }
        for (vr, w) in vars.edge_w.iter().zip(&s.edge_w) {
            r[*vr] = *w;
        }
        for (vr, w) in vars.pin_w.iter().zip(&s.pin_w) {
            r[*vr] = *w;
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
                s.zeta_p[i] = r[a.zeta_p];
                s.zeta_v[i] = r[a.zeta_v];
                s.w[i] = r[a.w];
            }
            g.xi(&s.zeta_p, leader.p[l], &s.edge_w, &s.pin_w, &mut s.xi_p);
            g.xi(&s.zeta_v, leader.v[l], &s.edge_w, &s.pin_w, &mut s.xi_v);
            g.solve(&s.xi_p, &mut s.c);
            g.transpose_mul(&s.w, &mut s.g);
            for (i, a) in agents.iter().enumerate() {
                r[a.xi_p] = s.xi_p[i];
                r[a.xi_v] = s.xi_v[i];
                r[a.linv_xi] = s.c[i];
                r[a.lt_w] = s.g[i];
            }
        }
        Ok(())
    }
}

/// Reads the graph shipped in `resources/`.
pub fn load_resources(resources: Option<&Path>) -> Result<NetworkConfig, String> {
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
        Ok((
            Network::default(),
            Arc::new(NetStatic { vars, cfg, graphs }),
            Arc::new(desc),
        ))
    }

    fn initialize(&mut self, st: &NetStatic, v: &mut Values, _ctx: &mut Ctx, t0: f64) -> Result<(), String> {
        // Parameters may have changed since the last evaluation.
        self.rt = None;
        self.evaluate(st, v, t0)
    }

    /// Nothing to integrate: the outputs of t + h are evaluated when next read
    /// (`LAZY_OUTPUTS`).
    fn do_step(
        &mut self,
        _st: &NetStatic,
        _v: &mut Values,
        _ctx: &mut Ctx,
        _t: f64,
        _h: f64,
    ) -> Result<(), String> {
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
            format!(
                "{} on [{}, {}) s, amplitude {}, τ = {} s",
                f.link, f.start, f.end, f.amplitude, f.tau
            )
        })
        .collect();
    format!(
        r#"<h2>What it computes (SPEC §1, §3)</h2>
<p>At time t, for every dimension l and agent i of that dimension's sub-graph (the agents that have dimension l, with their leader pins):</p>
<pre>
ξp,i = Σ_j a_ij^f(t) (ζp,i − ζp,j) + b_i^f(t) (ζp,i − ζ0)        ξv,i likewise      (eq. leaderstateerror)
c_i  = [L⁻¹ ξp]_i,   g_i = [Lᵀ w]_i                    nominal Laplacian L = D − A  (eq. alpha)
a_ij^f(t) = a_ij + Δa_ij(t),   Δ(t) = amplitude · sin(t) · rand(t)   inside the fault window (eq. faultmodel)
</pre>
<p>rand(t) is held over periods τ and drawn from splitmix64 of key (S ≪ 32) ⊕ (n ≪ 24) ⊕ ⌊t/τ + 10⁻⁹⌋ for fault entry n and seed S (parameter <code>seed</code>); fault windows and the leader's branch switch use a 10⁻⁹ s tolerance.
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
