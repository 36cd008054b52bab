//! Scenario generators: the paper's study (the source of `scenarios/paper.toml`) and
//! swarms of any size for scale studies (`orchestrator scenario swarm`).
//!
//! A generated scenario is an ordinary scenario file: the graph goes in its `[network]`
//! table (packed into `network.fmu` by `run`), every agent is an instance of the built-in
//! UAV or UGV FMU, and the connections wire agent i to the network's `a<i>_*` variables.

use std::collections::{BTreeMap, BTreeSet};
use std::f64::consts::PI;

use fmu_network::topology::{
    AgentKind, AgentSpec, EdgeSpec, FaultKind, FaultSpec, LinkRef, NetworkConfig, PinSpec,
};
use formation_control::trajectory::{FormationOffset, PAPER_UAV_INITIAL, PAPER_UGV_INITIAL};

use cosim::checks::CheckSpec;
use cosim::scenario::{Algorithm, Experiment, InstanceSpec, Output, Record, Scenario, StartValue};

/// Instance name of agent `id` (docs/model.md#instances: `uav1` … `ugv9`).
pub fn instance_name(kind: AgentKind, id: usize) -> String {
    format!("{}{id}", kind.name())
}

/// The connections between every agent of `cfg` and the instance `network` (docs/model.md#wiring).
pub fn agent_connections(cfg: &NetworkConfig, network: &str) -> Vec<String> {
    let mut out = Vec::new();
    for a in &cfg.agents {
        let name = a.name.clone().unwrap_or_else(|| instance_name(a.kind, a.id));
        let i = a.id;
        for d in a.kind.dims() {
            let l = d.name();
            for v in ["xi_p", "xi_v", "linv_xi", "lt_w"] {
                out.push(format!("{network}.a{i}_{v}_{l} -> {name}.{v}_{l}"));
            }
            for v in ["leader_p", "leader_v", "leader_a"] {
                out.push(format!("{network}.{v}_{l} -> {name}.{v}_{l}"));
            }
            for v in ["zeta_p", "zeta_v", "w"] {
                out.push(format!("{name}.{v}_{l} -> {network}.a{i}_{v}_{l}"));
            }
        }
    }
    out
}

fn agent_start(kind: AgentKind, pos: &[f64], h: &FormationOffset) -> BTreeMap<String, StartValue> {
    let mut s = BTreeMap::new();
    let names: &[&str] = match kind {
        AgentKind::Uav => &["x0", "y0", "z0"],
        AgentKind::Ugv => &["x0", "y0"],
    };
    for (n, p) in names.iter().zip(pos) {
        s.insert((*n).to_owned(), StartValue::Float(*p));
    }
    if kind == AgentKind::Ugv {
        s.insert("heading0".into(), StartValue::Float(0.0));
    }
    s.insert("h_radius".into(), StartValue::Float(h.radius));
    s.insert("h_omega".into(), StartValue::Float(h.omega));
    s.insert("h_phase".into(), StartValue::Float(h.phase));
    s
}

fn scenario(cfg: NetworkConfig, starts: Vec<BTreeMap<String, StartValue>>, stop: f64, dir: &str) -> Scenario {
    let mut instances = vec![InstanceSpec {
        name: "network".into(),
        fmu: "network".into(),
        start: BTreeMap::new(),
    }];
    for (a, start) in cfg.agents.iter().zip(starts) {
        instances.push(InstanceSpec {
            name: a.name.clone().unwrap_or_else(|| instance_name(a.kind, a.id)),
            fmu: a.kind.name().into(),
            start,
        });
    }
    let fmus = ["uav", "ugv", "network"]
        .iter()
        .map(|f| ((*f).to_owned(), format!("builtin:{f}")))
        .collect();
    let mut sc = Scenario {
        connections: agent_connections(&cfg, "network"),
        experiment: Experiment {
            start: 0.001,
            stop,
            step: 0.001,
            algorithm: Algorithm::GaussSeidel,
            order: None,
        },
        record: Record {
            interval: Some(0.01),
            variables: Vec::new(),
        },
        output: Output {
            dir: Some(dir.into()),
        },
        fmus,
        instances,
        checks: Vec::new(),
        extensions: Default::default(),
        origin: Default::default(),
        resolver: crate::study::resolver(),
        overrides: Default::default(),
    };
    crate::study::set_network(&mut sc, &cfg);
    sc
}

/// The paper's study (docs/model.md#scenario).
pub fn paper() -> Scenario {
    let cfg = NetworkConfig::paper();
    let mut starts = Vec::new();
    for a in &cfg.agents {
        let (pos, h): (Vec<f64>, _) = match a.kind {
            AgentKind::Uav => (
                PAPER_UAV_INITIAL[a.id - 1].to_vec(),
                FormationOffset::paper_uav(a.id),
            ),
            AgentKind::Ugv => (
                PAPER_UGV_INITIAL[a.id - 6].to_vec(),
                FormationOffset::paper_ugv(a.id),
            ),
        };
        starts.push(agent_start(a.kind, &pos, &h));
    }
    let mut sc = scenario(cfg, starts, 40.0, "out/paper");
    sc.checks = paper_checks();
    // The graph is the network FMU's own default; the file need not repeat it.
    sc.extensions.clear();
    sc
}

/// Parameters of a generated swarm.
#[derive(Clone, Debug)]
pub struct SwarmSpec {
    pub uavs: usize,
    pub ugvs: usize,
    /// Average in-degree (edges per agent, spanning-tree edge included).
    pub degree: f64,
    /// Growth of the graph's layers: each layer holds this many times the agents of the one
    /// above, so the depth is about log_b(n).
    pub branching: usize,
    pub seed: u64,
    /// Fraction of the edges that get a link fault.
    pub fault_fraction: f64,
    pub stop: f64,
    /// The graph's shape: layered (logarithmic depth) or a chain (depth = agents).
    pub topology: Topology,
    /// Agents that hear the leader in a layered graph (None: about √n/3); fewer pins make
    /// the graph deeper.
    pub pins: Option<usize>,
}

/// The shape of a generated swarm's graph.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Topology {
    /// Layers growing by `branching`, each listening to the one above.
    #[default]
    Layered,
    /// leader → 1 → 2 → … → n, unit weights: the deepest graph of n agents, the case of
    /// the observer's string-gain analysis (scripts/observer-string-gain.py).
    Chain,
}

impl Default for SwarmSpec {
    fn default() -> Self {
        SwarmSpec {
            uavs: 5,
            ugvs: 4,
            degree: 1.5,
            branching: 3,
            seed: 1,
            fault_fraction: 0.1,
            stop: 40.0,
            topology: Topology::Layered,
            pins: None,
        }
    }
}

/// A small deterministic generator, so that a swarm is the same on every machine for the
/// same seed (also the campaigns' sampling designs): the SplitMix64 sequence of the
/// network's fault generator ([`fmu_network::faults::splitmix64`]), output m being the
/// output function of seed + (m+1)·γ.
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    pub(crate) fn next(&mut self) -> u64 {
        let out = fmu_network::faults::splitmix64(self.0);
        self.0 = self.0.wrapping_add(fmu_network::faults::SPLITMIX_GAMMA);
        out
    }

    /// Uniform in [0, 1).
    pub(crate) fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in 0..n (n > 0).
    pub(crate) fn below(&mut self, n: usize) -> usize {
        (self.unit() * n as f64) as usize % n
    }
}

/// Ring layout: ring k holds `per_ring·(k+1)` agents at radius `r0·(k+1)`, all moving at
/// the same tangential speed `speed`.
fn ring_offsets(n: usize, per_ring: usize, r0: f64, speed: f64) -> Vec<FormationOffset> {
    let mut out = Vec::with_capacity(n);
    let mut k = 0;
    while out.len() < n {
        let slots = per_ring * (k + 1);
        let radius = r0 * (k + 1) as f64;
        let count = slots.min(n - out.len());
        for s in 0..count {
            out.push(FormationOffset {
                radius,
                omega: speed / radius,
                phase: 2.0 * PI * s as f64 / slots as f64 + 0.3 * k as f64,
                offset: [0.0; 3],
            });
        }
        k += 1;
    }
    out
}

/// Depth of a generated swarm's graph for `n` agents with `pins` pinned agents and
/// `branching` children per agent of the layer above: the layers hold pins, pins·b, pins·b², …
pub fn layer_sizes(n: usize, pins: usize, branching: usize) -> Vec<usize> {
    let mut sizes = Vec::new();
    let mut left = n;
    let mut size = pins.max(1);
    while left > 0 {
        let s = size.min(left);
        sizes.push(s);
        left -= s;
        size = size.saturating_mul(branching.max(2));
    }
    sizes
}

/// A swarm: agents 1..=uavs are UAVs, then the UGVs. The directed graph is layered: layer 1
/// is pinned to the leader, and every agent of layer k listens only to agents of layer k−1,
/// chosen near its own place in the layer so that neighbourhoods stay local. Every path from
/// the leader to an agent of layer k then has k edges, and the layers grow by `branching`,
/// so the depth is logarithmic in the swarm size. The depth is what matters: the observer
/// amplifies a disturbance by up to ≈1.5 per edge near 120 rad/s (it is not string stable,
/// see BENCHMARKS.md), so a chain hundreds of agents deep turns round-off into a lost
/// prescribed performance. UAVs fill the first layers, so a UAV's parents are UAVs (its z
/// observer needs them); a UGV may listen to anyone. Each agent has about `degree`
/// in-edges with its in-weights normalised to sum to 1; faults hit `fault_fraction` of the
/// edges in the paper's two windows.
pub fn swarm(spec: &SwarmSpec) -> Result<Scenario, String> {
    if spec.uavs == 0 {
        return Err("a swarm needs at least one UAV (--uavs): the leader's z is tracked by UAVs".into());
    }
    if !(spec.degree >= 1.0 && spec.degree.is_finite()) {
        return Err(format!(
            "--degree {} must be at least 1 (the spanning tree)",
            spec.degree
        ));
    }
    if spec.branching < 2 {
        return Err(format!(
            "--branching {} must be at least 2 (each layer larger than the one above)",
            spec.branching
        ));
    }
    if !(0.0..=1.0).contains(&spec.fault_fraction) {
        return Err(format!(
            "--fault-fraction {} must be in [0, 1]",
            spec.fault_fraction
        ));
    }
    let n = spec.uavs + spec.ugvs;
    let mut rng = Rng(spec.seed ^ 0x5157_4152_4D00_0000);
    let kind = |id: usize| {
        if id <= spec.uavs {
            AgentKind::Uav
        } else {
            AgentKind::Ugv
        }
    };
    let agents: Vec<AgentSpec> = (1..=n)
        .map(|id| AgentSpec {
            id,
            kind: kind(id),
            name: Some(instance_name(kind(id), id)),
        })
        .collect();
    if let Some(p) = spec.pins {
        if p == 0 || p > spec.uavs {
            return Err(format!(
                "pins = {p} must be between 1 and the number of UAVs ({}): the agents hearing \
                 the leader are UAVs",
                spec.uavs
            ));
        }
    }
    // About √n/3 agents hear the leader (2 of the paper's 9; 10 of 900), all UAVs.
    let n_pins = match (spec.topology, spec.pins) {
        (Topology::Chain, _) => 1,
        (Topology::Layered, Some(p)) => p,
        (Topology::Layered, None) => ((n as f64).sqrt() / 3.0).round().clamp(1.0, spec.uavs as f64) as usize,
    };
    // A chain is the layered graph with layers of one agent each and one parent per agent.
    let sizes = match spec.topology {
        Topology::Layered => layer_sizes(n, n_pins, spec.branching),
        Topology::Chain => vec![1; n],
    };
    let mut pins: Vec<PinSpec> = (1..=n_pins).map(|agent| PinSpec { agent, weight: 1.0 }).collect();
    // Parents per non-pinned agent, so that edges and pins together average `degree`.
    let per_agent = if spec.topology == Topology::Chain {
        1.0
    } else if n > n_pins {
        ((spec.degree * n as f64 - n_pins as f64) / (n - n_pins) as f64).max(1.0)
    } else {
        1.0
    };
    let mut edges = BTreeSet::new();
    let mut debt = 0.0;
    let mut first = 1 + sizes[0];
    for k in 1..sizes.len() {
        let (above, size) = (sizes[k - 1], sizes[k]);
        let above_first = first - above;
        for o in 0..size {
            let id = first + o;
            // UAVs come first and fill the layers in order: if this is a UAV, so is the whole
            // layer above; a UGV may take any agent there.
            let home = o * above / size;
            // What a small layer above cannot give (a layer of one offers one parent) is
            // carried over to the next agents.
            debt += per_agent;
            let want = ((debt.floor() as usize) + usize::from(rng.unit() < debt.fract())).clamp(1, above);
            debt -= want as f64;
            edges.insert((above_first + home, id));
            // Further parents from a window around `home`, widened until enough are found.
            let mut window = 2usize;
            let mut tries = 0;
            let mut have = 1;
            while have < want && tries < 64 {
                tries += 1;
                if tries % 8 == 0 {
                    window *= 2;
                }
                let lo = home.saturating_sub(window);
                let hi = (home + window).min(above - 1);
                let from = above_first + lo + rng.below(hi - lo + 1);
                if edges.insert((from, id)) {
                    have += 1;
                }
            }
        }
        first += size;
    }
    // Each agent's in-weights (pin included) sum to 1: the diagonal of every nominal
    // Laplacian is then 1, as for the paper's single-neighbour agents. With unit weights an
    // agent hearing five neighbours has a five times faster observer loop (about
    // 5·k1/ρ∞² = 1000 rad/s), which a 1 ms zero-order-hold coupling cannot keep stable.
    let mut indeg = vec![0usize; n + 1];
    for &(_, to) in &edges {
        indeg[to] += 1;
    }
    for p in &pins {
        indeg[p.agent] += 1;
    }
    for p in &mut pins {
        p.weight = 1.0 / indeg[p.agent] as f64;
    }
    let edges: Vec<EdgeSpec> = edges
        .into_iter()
        .map(|(from, to)| EdgeSpec {
            from,
            to,
            weight: 1.0 / indeg[to] as f64,
        })
        .collect();
    let mut faults = Vec::new();
    for e in &edges {
        if rng.unit() < spec.fault_fraction {
            let (start, end) = if faults.len() % 2 == 0 {
                (10.0, 15.0)
            } else {
                (20.0, 25.0)
            };
            faults.push(FaultSpec {
                link: LinkRef::Edge {
                    from: e.from,
                    to: e.to,
                },
                start,
                end,
                amplitude: 0.5,
                tau: 0.01,
                kind: FaultKind::SinRand,
            });
        }
    }
    if spec.fault_fraction > 0.0 {
        faults.push(FaultSpec {
            link: LinkRef::Pin { agent: 1 },
            start: 20.0,
            end: 25.0,
            amplitude: 0.5,
            tau: 0.01,
            kind: FaultKind::SinRand,
        });
    }
    let cfg = NetworkConfig {
        agents,
        edges,
        pins,
        faults,
        seed: spec.seed,
        leader: Default::default(),
        certified: None,
    };
    cfg.validate()?;
    let uav_h = ring_offsets(spec.uavs, 5, 3.0, 1.5);
    let ugv_h = ring_offsets(spec.ugvs, 4, 2.0, 0.6);
    let mut starts = Vec::with_capacity(n);
    for a in &cfg.agents {
        let h = match a.kind {
            AgentKind::Uav => uav_h[a.id - 1],
            AgentKind::Ugv => ugv_h[a.id - 1 - spec.uavs],
        };
        // Start near the formation slot around the leader's rest position, on the ground.
        let p = h.eval(0.0).h_p;
        let jitter = |r: &mut Rng| (r.unit() - 0.5) * 1.0;
        let pos: Vec<f64> = match a.kind {
            AgentKind::Uav => vec![p[0] + jitter(&mut rng), p[1] + jitter(&mut rng), 0.0],
            AgentKind::Ugv => vec![p[0] + jitter(&mut rng), p[1] + jitter(&mut rng)],
        };
        let mut start = agent_start(a.kind, &pos, &h);
        // Each agent's first guess of the leader is where its own formation slot puts it:
        // its position minus its offset. Starting the observers at the agents' positions
        // instead (as the paper's five UAVs do) makes neighbours on rings metres apart
        // disagree by more than the observer's start-up transient can absorb within ρ(t).
        start.insert("zeta_p0_offset_x".into(), StartValue::Float(-p[0]));
        start.insert("zeta_p0_offset_y".into(), StartValue::Float(-p[1]));
        starts.push(start);
    }
    let dir = format!("out/swarm-{}x{}", spec.uavs, spec.ugvs);
    let mut sc = scenario(cfg, starts, spec.stop, &dir);
    // results.csv keeps the trajectories (every output of a big swarm would be ~40 columns
    // per agent); the metrics still see every output at every step.
    let cfg = &crate::study::network_table(&sc).expect("set above");
    let mut vars: Vec<String> = ["x", "y", "z"]
        .iter()
        .map(|l| format!("network.leader_p_{l}"))
        .collect();
    for a in &cfg.agents {
        let name = a.name.clone().unwrap_or_else(|| instance_name(a.kind, a.id));
        for d in a.kind.dims() {
            vars.push(format!("{name}.pos_{}", d.name()));
        }
    }
    sc.record.variables = vars;
    Ok(sc)
}

/// The paper's claims (docs/model.md#claims) as the scenario's checks.
fn paper_checks() -> Vec<CheckSpec> {
    let check = |name: &str, metric: &str| CheckSpec {
        name: Some(name.into()),
        metric: Some(metric.into()),
        ..Default::default()
    };
    vec![
        CheckSpec {
            below: Some(1.0),
            ..check("observer keeps its prescribed performance", "observer_max_ratio")
        },
        CheckSpec {
            equals: Some(0.0),
            tolerance: Some(0.0),
            ..check("formation error inside its variable boundary", "vppb_violations")
        },
        CheckSpec {
            below: Some(0.01),
            ..check(
                "formation error peak after 10 s below 10 mm",
                "formation_peak_after_10s_m",
            )
        },
        CheckSpec {
            above: Some(0.5),
            ..check("every UGV inside the UAVs' hull at 10, 20, 30 s", "hull_inside")
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_generated_paper_scenario_is_the_embedded_one() {
        let embedded = crate::study::paper().unwrap();
        let generated = paper();
        assert_eq!(generated.connections, embedded.connections);
        assert_eq!(generated.instances, embedded.instances);
        assert_eq!(generated.experiment, embedded.experiment);
        assert_eq!(generated.fmus, embedded.fmus);
        assert_eq!(generated.checks, embedded.checks);
    }

    #[test]
    fn swarms_are_valid_acyclic_and_near_the_requested_degree() {
        for (uavs, ugvs) in [(5, 4), (50, 40), (500, 400)] {
            let spec = SwarmSpec {
                uavs,
                ugvs,
                degree: 2.0,
                ..Default::default()
            };
            let sc = swarm(&spec).unwrap();
            let cfg = &crate::study::network_table(&sc).unwrap();
            cfg.validate().unwrap();
            assert!(cfg.edges.iter().all(|e| e.from < e.to), "acyclic");
            let n = (uavs + ugvs) as f64;
            let deg = (cfg.edges.len() + cfg.pins.len()) as f64 / n;
            assert!((deg - 2.0).abs() < 0.25, "average in-degree {deg}");
            assert_eq!(sc.instances.len(), uavs + ugvs + 1);
        }
    }

    #[test]
    fn a_swarm_of_nine_hundred_is_five_layers_deep_and_every_path_has_its_layers_length() {
        let spec = SwarmSpec {
            uavs: 500,
            ugvs: 400,
            degree: 2.0,
            ..Default::default()
        };
        let sc = swarm(&spec).unwrap();
        let cfg = &crate::study::network_table(&sc).unwrap();
        // depth[i]: edges from the leader; every in-neighbour must sit exactly one layer up.
        let mut depth = vec![0usize; 901];
        for p in &cfg.pins {
            depth[p.agent] = 1;
        }
        let mut edges = cfg.edges.clone();
        edges.sort_by_key(|e| e.to);
        for e in &edges {
            assert!(
                depth[e.from] > 0,
                "edge {}->{} from an agent not yet reached",
                e.from,
                e.to
            );
            assert!(
                depth[e.to] == 0 || depth[e.to] == depth[e.from] + 1,
                "paths of two lengths"
            );
            depth[e.to] = depth[e.from] + 1;
        }
        assert!(depth[1..].iter().all(|&d| d > 0), "every agent reached");
        assert_eq!(*depth.iter().max().unwrap(), 5);
        for e in &cfg.edges {
            if e.to <= 500 {
                assert!(e.from <= 500, "UAV {} listens to UGV {}", e.to, e.from);
            }
        }
    }

    #[test]
    fn a_chain_is_as_deep_as_it_has_agents_with_one_pin_and_unit_weights() {
        let sc = swarm(&SwarmSpec {
            uavs: 12,
            ugvs: 0,
            topology: Topology::Chain,
            fault_fraction: 0.0,
            ..Default::default()
        })
        .unwrap();
        let cfg = crate::study::network_table(&sc).unwrap();
        assert_eq!(cfg.pins.len(), 1);
        assert_eq!((cfg.pins[0].agent, cfg.pins[0].weight), (1, 1.0));
        let edges: Vec<(usize, usize, f64)> = cfg.edges.iter().map(|e| (e.from, e.to, e.weight)).collect();
        assert_eq!(edges, (2..=12).map(|i| (i - 1, i, 1.0)).collect::<Vec<_>>());
        assert!(cfg.faults.is_empty());
    }

    #[test]
    fn fewer_pins_make_a_layered_graph_deeper() {
        let spec = |pins| SwarmSpec {
            uavs: 50,
            ugvs: 40,
            branching: 2,
            pins,
            ..Default::default()
        };
        let pins_of = |sc: &Scenario| crate::study::network_table(sc).unwrap().pins.len();
        assert_eq!(pins_of(&swarm(&spec(Some(1))).unwrap()), 1);
        assert_eq!(pins_of(&swarm(&spec(None)).unwrap()), 3);
        assert!(swarm(&spec(Some(0))).is_err());
        assert_eq!(layer_sizes(90, 1, 2).len(), 7);
    }

    #[test]
    fn layers_grow_by_the_branching_factor() {
        assert_eq!(layer_sizes(9, 1, 3), vec![1, 3, 5]);
        assert_eq!(layer_sizes(900, 10, 3), vec![10, 30, 90, 270, 500]);
        assert_eq!(layer_sizes(1, 1, 3), vec![1]);
    }

    #[test]
    fn the_same_seed_gives_the_same_swarm_and_another_seed_another() {
        let a = swarm(&SwarmSpec {
            uavs: 30,
            ugvs: 20,
            ..Default::default()
        })
        .unwrap();
        let b = swarm(&SwarmSpec {
            uavs: 30,
            ugvs: 20,
            ..Default::default()
        })
        .unwrap();
        let c = swarm(&SwarmSpec {
            uavs: 30,
            ugvs: 20,
            seed: 2,
            ..Default::default()
        })
        .unwrap();
        assert_eq!(a, b);
        assert_ne!(a.extensions, c.extensions);
    }

    /// Swarms and sampling designs of earlier runs stay what they were: the sequence is
    /// SplitMix64's published one (seed 0: e220a8397b1dcdaf, 6e789e6aa1b965f4, ...).
    #[test]
    fn the_generator_is_the_published_splitmix64_sequence() {
        let mut rng = Rng(0);
        let got: Vec<u64> = (0..3).map(|_| rng.next()).collect();
        assert_eq!(
            got,
            [
                0xE220_A839_7B1D_CDAF,
                0x6E78_9E6A_A1B9_65F4,
                0x06C4_5D18_8009_454F
            ]
        );
    }
}
