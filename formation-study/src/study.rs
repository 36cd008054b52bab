//! The study as a layer on cosim: the `[network]` and `[metrics]` extension tables and the builtin FMUs
//! (a [`Resolver`]), the embedded paper scenario, and the discovery of the formation's
//! agents in a scenario.
//!
//! A scenario is a study run when it has formation agents: instances whose outputs include
//! `pos_x` and `form_err_x` (the project's UAV and UGV FMUs, or any FMU with that
//! interface). Otherwise it is a plain co-simulation and gets no study metrics, report or
//! claims.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use anyhow::Result;
use cosim::scenario::{toml_error, Origin, Resolver, ResolverHandle, Scenario, Seg};
use fmi2_model::{Causality, ModelDescription};
use fmu_network::topology::NetworkConfig;

use crate::metrics::{AgentRef, CutOff, FaultSource, FaultWindowSpec, MetricsInfo, DEFAULT_TOLERANCE_M};
use crate::pack::FmiVersion;

/// The paper's study, embedded in the binary (docs/model.md#scenario).
pub const PAPER_TOML: &str = include_str!("../../scenarios/paper.toml");

/// The study's extension table.
const NETWORK: &str = "network";
/// The study's table of metric settings.
const METRICS: &str = "metrics";
/// The study's table of how the builtin FMUs are packed (`fmi_version`).
const BUILTIN: &str = "builtin";

/// `[builtin]`: how the study's `builtin:uav|ugv|network` FMUs are packed. Without the
/// table they are FMI 2.0, and the effective scenario.toml has no `[builtin]` either: the
/// table is written back as read, only when the scenario (or `run --fmi-version`) sets it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct BuiltinConfig {
    /// 2 (FMI 2.0, the default) or 3 (FMI 3.0 Co-Simulation).
    #[serde(default = "default_fmi_version")]
    pub(crate) fmi_version: i64,
}

fn default_fmi_version() -> i64 {
    2
}

impl Default for BuiltinConfig {
    fn default() -> Self {
        BuiltinConfig {
            fmi_version: default_fmi_version(),
        }
    }
}

/// `[metrics]`: settings of the study's metrics (docs/model.md#fault-metrics). A scenario
/// without the table gets the defaults, and its effective scenario.toml has no `[metrics]`
/// either: the table is written back as read, only when the scenario sets it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct MetricsConfig {
    /// The absolute tolerance a fault window's recovery is measured against, m.
    #[serde(default = "default_tolerance")]
    pub(crate) recovery_tolerance_m: f64,
}

fn default_tolerance() -> f64 {
    DEFAULT_TOLERANCE_M
}

impl Default for MetricsConfig {
    fn default() -> Self {
        MetricsConfig {
            recovery_tolerance_m: DEFAULT_TOLERANCE_M,
        }
    }
}

/// The study's resolver: `[network]`, `[metrics]`, `[builtin]` and `builtin:uav|ugv|network`.
#[derive(Debug, Default)]
pub struct Study;

/// The shared handle of [`Study`].
pub fn resolver() -> ResolverHandle {
    static HANDLE: OnceLock<Arc<Study>> = OnceLock::new();
    ResolverHandle(HANDLE.get_or_init(|| Arc::new(Study)).clone())
}

impl Resolver for Study {
    fn tables(&self) -> &[&'static str] {
        &[NETWORK, METRICS, BUILTIN, crate::container::CONTAINER]
    }

    fn builtins(&self) -> &[&'static str] {
        &["uav", "ugv", "network"]
    }

    fn check(&self, sc: &Scenario) -> Result<()> {
        if sc.extensions.contains_key(NETWORK) {
            let net = typed_network(sc)?;
            net.validate().map_err(|e| {
                sc.field_error(
                    &[Seg::Key(NETWORK)],
                    format!("the network configuration is invalid:\n{e}"),
                )
            })?;
        }
        if sc.extensions.contains_key(METRICS) {
            let m = typed_metrics(sc)?;
            let tol = m.recovery_tolerance_m;
            // Not `tol > 0.0` alone: NaN and infinity would make every window "recovered"
            // or none, silently.
            if !(tol.is_finite() && tol > 0.0) {
                return Err(sc.field_error(
                    &[Seg::Key(METRICS), Seg::Key("recovery_tolerance_m")],
                    format!(
                        "{tol} is not a recovery tolerance: give a finite length above 0 in \
                         metres, e.g. recovery_tolerance_m = {DEFAULT_TOLERANCE_M} (the \
                         default, the paper's 10 mm), or delete the key for the default"
                    ),
                ));
            }
        }
        if sc.extensions.contains_key(BUILTIN) {
            let v = typed_builtin(sc)?.fmi_version;
            if version_of(v).is_none() {
                return Err(sc.field_error(
                    &[Seg::Key(BUILTIN), Seg::Key("fmi_version")],
                    format!(
                        "{v} is not an FMI version the builtin FMUs are packed as: give \
                         fmi_version = 2 (FMI 2.0, the default) or fmi_version = 3 (FMI 3.0 \
                         Co-Simulation), or delete the key for the default"
                    ),
                ));
            }
        }
        Ok(())
    }

    fn pack(&self, sc: &Scenario, dir: &Path) -> Result<BTreeMap<String, PathBuf>> {
        let p = crate::pack::pack_builtin_version(dir, &network_config(sc), fmi_version(sc))?;
        Ok(BTreeMap::from([
            ("uav".to_owned(), p.uav),
            ("ugv".to_owned(), p.ugv),
            ("network".to_owned(), p.network),
        ]))
    }

    fn adapt(&self, sc: &Scenario, models: &[&ModelDescription]) -> Result<Option<Scenario>> {
        // a swarm's FMI 2.0 run is not searched name by name unless it names an element
        if fmi_version(sc) == FmiVersion::V2 && !crate::elements::names_elements(sc) {
            return Ok(None);
        }
        crate::elements::adapt(sc, models)
    }

    fn effective(&self, sc: &mut Scenario) {
        // The network actually packed, every default spelt out, so that the file
        // reproduces the run.
        if sc.extensions.contains_key(NETWORK) || sc.uses_builtin(NETWORK) {
            set_network(sc, &network_config(sc));
        }
    }
}

/// A study table of the scenario (`key`) as its type, `default()` without the table. A
/// table that does not deserialize is reported at its line when the scenario's text is
/// known: `located` reads the whole text with the table typed (`toml::from_str` into a
/// struct with the one field), whose error carries the position.
fn typed_table<T: serde::de::DeserializeOwned>(
    sc: &Scenario,
    key: &'static str,
    default: impl FnOnce() -> T,
    located: impl FnOnce(&str) -> Option<toml::de::Error>,
) -> Result<T> {
    let Some(v) = sc.extensions.get(key) else {
        return Ok(default());
    };
    v.clone().try_into::<T>().map_err(|e| {
        if let Some(err) = sc
            .origin
            .text
            .as_deref()
            .and_then(|text| located(text).map(|l| (text, l)))
        {
            return toml_error(&sc.origin, err.0, &err.1);
        }
        sc.field_error(&[Seg::Key(key)], e.message().trim())
    })
}

/// `[network]` as its type (the paper's without the table).
fn typed_network(sc: &Scenario) -> Result<NetworkConfig> {
    #[derive(serde::Deserialize)]
    struct Tables {
        #[allow(dead_code)]
        network: Option<NetworkConfig>,
    }
    typed_table(sc, NETWORK, NetworkConfig::paper, |text| {
        toml::from_str::<Tables>(text).err()
    })
}

/// `[metrics]` as its type (the defaults without the table).
fn typed_metrics(sc: &Scenario) -> Result<MetricsConfig> {
    #[derive(serde::Deserialize)]
    struct Tables {
        #[allow(dead_code)]
        metrics: Option<MetricsConfig>,
    }
    typed_table(sc, METRICS, MetricsConfig::default, |text| {
        toml::from_str::<Tables>(text).err()
    })
}

/// `[builtin]` as its type (the defaults without the table).
fn typed_builtin(sc: &Scenario) -> Result<BuiltinConfig> {
    #[derive(serde::Deserialize)]
    struct Tables {
        #[allow(dead_code)]
        builtin: Option<BuiltinConfig>,
    }
    typed_table(sc, BUILTIN, BuiltinConfig::default, |text| {
        toml::from_str::<Tables>(text).err()
    })
}

/// The FMI version `fmi_version = v` names, if any.
fn version_of(v: i64) -> Option<FmiVersion> {
    match v {
        2 => Some(FmiVersion::V2),
        3 => Some(FmiVersion::V3),
        _ => None,
    }
}

/// The FMI version the scenario's builtin FMUs are packed as: `[builtin] fmi_version`,
/// default FMI 2.0 (a table [`Resolver::check`] refused never gets here).
pub fn fmi_version(sc: &Scenario) -> FmiVersion {
    typed_builtin(sc)
        .ok()
        .and_then(|b| version_of(b.fmi_version))
        .unwrap_or(FmiVersion::V2)
}

/// Sets the FMI version of the builtin FMUs (`orchestrator run --fmi-version`): writes
/// `[builtin] fmi_version`, except FMI 2.0 on a scenario without `[builtin]`, which stays
/// without it (2 is the default), so that its effective scenario is the one it had.
pub fn set_fmi_version(sc: &mut Scenario, version: FmiVersion) {
    if version == FmiVersion::V2 && !sc.extensions.contains_key(BUILTIN) {
        return;
    }
    let cfg = BuiltinConfig {
        fmi_version: match version {
            FmiVersion::V2 => 2,
            FmiVersion::V3 => 3,
        },
    };
    let value = toml::Value::try_from(cfg).expect("a [builtin] table is TOML");
    sc.extensions.insert(BUILTIN.to_owned(), value);
}

/// Whether the scenario uses one of the study's builtin FMUs.
pub fn uses_builtins(sc: &Scenario) -> bool {
    sc.resolver.builtins().iter().any(|b| sc.uses_builtin(b))
}

/// The scenario's metric settings: `[metrics]`, default [`MetricsConfig::default`] (a
/// table [`Resolver::check`] refused never gets here: a run checks its scenario first).
pub(crate) fn metrics_config(sc: &Scenario) -> MetricsConfig {
    typed_metrics(sc).unwrap_or_default()
}

/// The network configuration for `builtin:network`: `[network]`, default the paper's.
pub fn network_config(sc: &Scenario) -> NetworkConfig {
    typed_network(sc).unwrap_or_else(|_| NetworkConfig::paper())
}

/// The scenario's `[network]` table, if it has one.
pub fn network_table(sc: &Scenario) -> Option<NetworkConfig> {
    sc.extensions.get(NETWORK).and_then(|v| v.clone().try_into().ok())
}

/// Sets `[network]`.
pub fn set_network(sc: &mut Scenario, cfg: &NetworkConfig) {
    let value = toml::Value::try_from(cfg).expect("a network configuration is TOML");
    sc.extensions.insert(NETWORK.to_owned(), value);
}

/// The embedded paper scenario (scenarios/paper.toml).
pub fn paper() -> Result<Scenario> {
    Scenario::from_toml_str_with(
        PAPER_TOML,
        Origin {
            name: "the embedded paper scenario (scenarios/paper.toml)".into(),
            dir: PathBuf::from("."),
            stem: "paper".into(),
            text: None,
        },
        resolver(),
    )
}

/// Reads a scenario file with the study's tables.
pub fn scenario_from_file(path: &Path) -> Result<Scenario> {
    Scenario::from_file_with(path, resolver())
}

/// Builds the metrics' view of the scenario — the one discovery of the formation's agents:
/// the network instance (output `leader_p_x`), the agents (outputs `pos_x` and
/// `form_err_x`), their network index from the connection `<network>.a<i>_xi_p_x ->
/// <agent>.xi_p_x` (without a network: their order), UAV = has `pos_z`, and the fault
/// windows of the scenario's network configuration.
pub fn metrics_info(sc: &Scenario, models: &[&ModelDescription]) -> MetricsInfo {
    let is_output = |i: usize, n: &str| {
        crate::elements::declared(models[i], n)
            .and_then(|d| models[i].variable(&d))
            .is_some_and(|v| v.causality == Causality::Output)
    };
    let names: Vec<&str> = sc.instances.iter().map(|i| i.name.as_str()).collect();
    let (network, agents) = discover(&names, |k, var| is_output(k, var), &sc.connections);
    let fault_windows = if sc.extensions.contains_key(NETWORK) || sc.uses_builtin(NETWORK) {
        // One window per distinct (start, end): a generated swarm has hundreds of faulty
        // links in the same two windows, and the metrics' work per step grows with both the
        // agents and the windows.
        let mut windows: Vec<(f64, f64)> = Vec::new();
        for f in &network_config(sc).faults {
            if !windows.contains(&(f.start, f.end)) {
                windows.push((f.start, f.end));
            }
        }
        windows
    } else {
        Vec::new()
    };
    let net = (sc.extensions.contains_key(NETWORK) || sc.uses_builtin(NETWORK)).then(|| network_config(sc));
    let tolerance = metrics_config(sc).recovery_tolerance_m;
    let mut fault_specs = net
        .as_ref()
        .map_or_else(Vec::new, |cfg| network_fault_windows(cfg, tolerance));
    fault_specs.extend(actuator_fault_windows(sc, models, &agents, tolerance));
    if let Some(cfg) = &net {
        add_cutoffs(cfg, &agents, &mut fault_specs);
    }
    MetricsInfo {
        agents,
        network,
        fault_windows,
        t_start: sc.experiment.start,
        fault_specs,
    }
}

/// One line for a fault entry: its kind, parameters and link.
fn fault_line(f: &fmu_network::topology::FaultSpec) -> String {
    use fmu_network::topology::FaultKind;
    let what = match f.kind {
        FaultKind::SinRand => format!("sin_rand (amplitude {}, tau {} s)", f.amplitude, f.tau),
        FaultKind::Loss => "loss".to_owned(),
        FaultKind::Scale { factor } => format!("scale (factor {factor})"),
        FaultKind::Dropout { p, mode } => {
            format!("dropout (p {p}, tau {} s, mode {})", f.tau, mode.name())
        }
        FaultKind::Delay { d } => format!("delay (d {d} s)"),
        FaultKind::Noise { sigma } => format!("noise (sigma {sigma} m, tau {} s)", f.tau),
    };
    format!("{what} on the {}", f.link)
}

/// The network's fault windows (docs/model.md#fault-metrics): one per distinct [start,
/// end) of `[network] faults`, in schedule order, listing its faults.
/// `tolerance` is every window's recovery tolerance, m.
fn network_fault_windows(cfg: &NetworkConfig, tolerance: f64) -> Vec<FaultWindowSpec> {
    let mut out: Vec<FaultWindowSpec> = Vec::new();
    for f in &cfg.faults {
        if f.end <= f.start {
            continue;
        }
        if let Some(w) = out.iter_mut().find(|w| w.start == f.start && w.end == f.end) {
            w.faults.push(fault_line(f));
            continue;
        }
        out.push(FaultWindowSpec {
            source: FaultSource::Network,
            start: f.start,
            end: f.end,
            faults: vec![fault_line(f)],
            agent: None,
            cut_off: Vec::new(),
            cut_off_worst_case: false,
            recovery_tolerance_m: tolerance,
        });
    }
    out
}

/// The agents the network's `leader_cutoffs()` finds cut off from the leader inside each
/// window (network or actuator: "who lost the leader while this fault was on"), clipped to
/// it and joined where one stretch continues another.
fn add_cutoffs(cfg: &NetworkConfig, agents: &[AgentRef], specs: &mut [FaultWindowSpec]) {
    use fmu_network::topology::FaultKind;
    let cutoffs = cfg.leader_cutoffs();
    let name = |id: usize| {
        agents
            .iter()
            .find(|a| a.network_index == id)
            .map(|a| a.instance.clone())
            .or_else(|| {
                cfg.agents
                    .iter()
                    .find(|a| a.id == id)
                    .and_then(|a| a.name.clone())
            })
            .unwrap_or_else(|| format!("agent {id}"))
    };
    for w in specs.iter_mut() {
        for c in &cutoffs {
            let (from, to) = (c.start.max(w.start), c.end.min(w.end));
            if to <= from || c.agents.is_empty() {
                continue;
            }
            // A dropout may, not must, cut its link: the stretch is a worst case.
            let random = cfg.faults.iter().any(|f| {
                matches!(f.kind, FaultKind::Dropout { p, .. } if p > 0.0)
                    && c.links.contains(&f.link)
                    && f.start <= c.start
                    && c.end <= f.end
            });
            w.cut_off_worst_case |= random;
            for (id, dims) in &c.agents {
                let agent = name(*id);
                let dims: Vec<String> = dims.iter().map(|d| d.name().to_owned()).collect();
                let joined = w
                    .cut_off
                    .iter_mut()
                    .find(|x| x.agent == agent && x.dims == dims && (x.to_s - from).abs() < 1e-9);
                match joined {
                    Some(x) => {
                        x.to_s = to;
                        x.duration_s = x.to_s - x.from_s;
                    }
                    None => w.cut_off.push(CutOff {
                        agent,
                        dims,
                        from_s: from,
                        to_s: to,
                        duration_s: to - from,
                    }),
                }
            }
        }
    }
}

/// Instance `k`'s value of `var`: its start value in the scenario, else its FMU's declared
/// start (Real or Integer).
fn start_value(sc: &Scenario, models: &[&ModelDescription], k: usize, var: &str) -> Option<f64> {
    use cosim::StartValue;
    use fmi2_model::Value;
    match sc.instances.get(k)?.start.get(var) {
        Some(StartValue::Float(x)) => Some(*x),
        Some(StartValue::Int(i)) => Some(*i as f64),
        _ => match models.get(k)?.variable(var)?.start.as_ref()? {
            Value::Real(x) => Some(*x),
            Value::Integer(i) => Some(f64::from(*i)),
            _ => None,
        },
    }
}

/// The UAVs whose actuator fault leaves them less thrust than following the formation needs,
/// one warning each, before the run: κ·U1_max + b against m √(g² + a²), where a = A Ω² +
/// r ω² bounds the lateral acceleration of the leader (`[network] leader`) and of the
/// agent's rotating formation offset. Such a run tests the airframe, not the law.
pub fn thrust_shortfalls(sc: &Scenario, models: &[&ModelDescription]) -> Vec<String> {
    let leader_acc = (sc.extensions.contains_key(NETWORK) || sc.uses_builtin(NETWORK))
        .then(|| network_config(sc).leader)
        .map_or(0.0, |l| l.amp_y.abs() * l.omega_y * l.omega_y);
    let mut out = Vec::new();
    for (k, inst) in sc.instances.iter().enumerate() {
        let v = |var: &str| start_value(sc, models, k, var);
        let (Some(u1_max), Some(m), Some(g), Some(kappa), Some(start), Some(end)) = (
            v("U1_max"),
            v("m"),
            v("g"),
            v("act_kappa"),
            v("act_fault_start"),
            v("act_fault_end"),
        ) else {
            continue;
        };
        if end <= start {
            continue;
        }
        let bias = v("act_bias_U1").unwrap_or(0.0);
        let offset_acc = v("h_radius").unwrap_or(0.0).abs() * v("h_omega").unwrap_or(0.0).powi(2);
        let a = leader_acc + offset_acc;
        let (available, hover, needed) = (kappa * u1_max + bias, m * g, m * (g * g + a * a).sqrt());
        if available < needed {
            out.push(format!(
                "scenario {}: {}'s actuator fault on [{start}, {end}) s leaves act_kappa U1_max + act_bias_U1 = {kappa} x {u1_max} + {bias} = {available:.3} N of thrust, below the m sqrt(g^2 + a^2) = {needed:.3} N it needs to follow a lateral acceleration of a = {a:.3} m/s^2 (the leader's A Omega^2 plus its formation offset's r omega^2; hover alone takes m g = {hover:.3} N): in that window it cannot both hold its altitude and follow the formation, which tests the airframe rather than the law; give act_kappa above {:.3} (the run goes on)",
                sc.origin.name,
                inst.name,
                (needed - bias) / u1_max,
            ));
        }
    }
    out
}

/// The agents' actuator fault windows: `[act_fault_start, act_fault_end)` from each agent's
/// start values, else its FMU's declared start; none when end <= start or the FMU has no
/// such parameters.
fn actuator_fault_windows(
    sc: &Scenario,
    models: &[&ModelDescription],
    agents: &[AgentRef],
    tolerance: f64,
) -> Vec<FaultWindowSpec> {
    let mut out = Vec::new();
    // By name, not a search per agent: that was quadratic in the swarm (BENCHMARKS.md, the
    // 100 000-agent start-up).
    let index = sc.instance_indices();
    for a in agents {
        let Some(&k) = index.get(a.instance.as_str()) else {
            continue;
        };
        let value = |var: &str| start_value(sc, models, k, var);
        let (Some(start), Some(end)) = (value("act_fault_start"), value("act_fault_end")) else {
            continue;
        };
        if end <= start {
            continue;
        }
        let mut line = format!("{}: kappa {}", a.instance, value("act_kappa").unwrap_or(1.0));
        // The biases per channel, whatever the FMU calls its channels (act_bias_<channel>).
        let mut biases: Vec<&str> = sc.instances[k]
            .start
            .keys()
            .map(String::as_str)
            .chain(
                models
                    .get(k)
                    .into_iter()
                    .flat_map(|m| m.variables.iter().map(|v| v.name.as_str())),
            )
            .filter(|n| n.starts_with("act_bias_"))
            .collect();
        biases.sort_unstable();
        biases.dedup();
        for var in biases {
            if let Some(b) = value(var).filter(|b| *b != 0.0) {
                line.push_str(&format!(", bias {} {b}", &var["act_bias_".len()..]));
            }
        }
        out.push(FaultWindowSpec {
            source: FaultSource::Actuator,
            start,
            end,
            faults: vec![line],
            agent: Some(a.instance.clone()),
            cut_off: Vec::new(),
            cut_off_worst_case: false,
            recovery_tolerance_m: tolerance,
        });
    }
    out
}

/// Agent instance → network index i, from the connections `<network>.a<i>_xi_p_x ->
/// <agent>.xi_p_x`.
pub fn network_indices(connections: &[String], network: &str) -> HashMap<String, usize> {
    let mut fed = HashMap::new();
    for c in connections {
        let Some(c) = cosim::scenario::parse_connection(c) else {
            continue;
        };
        // an FMI 3.0 run connects the element `a<i>_xi_p[1] -> xi_p[1]` or the whole array
        let (from, to) = (
            crate::elements::study_form(&c.from_variable),
            crate::elements::study_form(&c.to_variable),
        );
        if c.from_instance == network && (to == "xi_p_x" || to == "xi_p") {
            let idx = from
                .strip_prefix('a')
                .and_then(|v| v.strip_suffix("_xi_p_x").or_else(|| v.strip_suffix("_xi_p")))
                .and_then(|v| v.parse::<usize>().ok());
            if let Some(i) = idx {
                fed.insert(c.to_instance, i);
            }
        }
    }
    fed
}

/// Reads a scenario for `orchestrator run`: a TOML file, an SSP archive (extracted into
/// `<out>/ssp/`), or the embedded paper scenario.
pub fn load_for_run(
    path: Option<&Path>,
    out: Option<&Path>,
    step: Option<f64>,
    stop: Option<f64>,
) -> Result<Scenario> {
    match path {
        Some(p) if cosim::ssp::is_ssp(p) => cosim::ssp::import_for_run(p, out, step, stop, resolver()),
        Some(p) => scenario_from_file(p),
        None => paper(),
    }
}

/// The formation's network instance and agents of a recorded run, from its column names
/// (`instance.variable`, e.g. the header of `results.csv`) and the scenario's connections,
/// by the rules of [`metrics_info`] with "has the output" read as "has the column": the
/// network is the first instance with `leader_p_x`; the agents are the instances with
/// `pos_x` and `form_err_x`, in column order; the network index comes from the connection
/// `<network>.a<i>_xi_p_x -> <agent>.xi_p_x` ([`network_indices`]), without a network it is
/// the agent's ordinal; an agent the network does not feed is left out; UAV = has `pos_z`.
/// Figures drawn from a run thus show the agents its metrics measured, as far as the run
/// recorded them: an agent whose `pos_x` or `form_err_x` is not a column (a `[record]
/// variables` list without it) is not seen.
pub fn agents_from_columns(columns: &[String], connections: &[String]) -> (Option<String>, Vec<AgentRef>) {
    let mut instances: Vec<&str> = Vec::new();
    let mut vars: HashMap<&str, std::collections::HashSet<std::borrow::Cow<'_, str>>> = HashMap::new();
    for c in columns {
        // Instance names have no dots; variable names may.
        let Some((inst, var)) = c.split_once('.') else {
            continue;
        };
        let set = vars.entry(inst).or_insert_with(|| {
            instances.push(inst);
            Default::default()
        });
        set.insert(crate::elements::study_form(var));
    }
    discover(
        &instances,
        |k, var| vars.get(instances[k]).is_some_and(|s| s.contains(var)),
        connections,
    )
}

/// The discovery rules, on instance names and a test "instance k has output `var`": the
/// network is the first instance with `leader_p_x`; agents have `pos_x` and `form_err_x`;
/// an agent's network index comes from the connection `<network>.a<i>_xi_p_x ->
/// <agent>.xi_p_x` (without a network: its order among the agents), and an agent the
/// network does not feed is left out; UAV = has `pos_z`.
fn discover(
    instances: &[&str],
    has: impl Fn(usize, &str) -> bool,
    connections: &[String],
) -> (Option<String>, Vec<AgentRef>) {
    let network = (0..instances.len())
        .find(|&k| has(k, "leader_p_x"))
        .map(|k| instances[k].to_owned());
    let fed_index = match &network {
        Some(net) => network_indices(connections, net),
        None => HashMap::new(),
    };
    let mut agents = Vec::new();
    let mut ordinal = 0;
    for (k, &inst) in instances.iter().enumerate() {
        if !(has(k, "pos_x") && has(k, "form_err_x")) {
            continue;
        }
        ordinal += 1;
        let network_index = match (fed_index.get(inst).copied(), &network) {
            (Some(i), _) => i,
            (None, None) => ordinal,
            (None, Some(net)) => {
                log::info!(
                    "agent '{inst}' is not fed by {net}.a<i>_xi_p_x; it is left out of the \
                     network metrics and figures"
                );
                continue;
            }
        };
        agents.push(AgentRef {
            instance: inst.to_owned(),
            network_index,
            is_uav: has(k, "pos_z"),
        });
    }
    (network, agents)
}

/// A stress test of the paper's study as a scenario file: scenarios/paper.toml without its
/// claims as `[[checks]]` (a stress test is expected to lose some), its results in
/// `out_dir`, the start values `starts` (instance, variable, value) added to the instances'
/// `start` tables, and `net` as its `[network]` table; `comment` (lines without the `# `)
/// heads the file. scenarios/link-loss.toml and scenarios/harsh.toml are written by it
/// ([`link_loss_scenario`], [`harsh_scenario`]; orchestrator/tests/faults.rs checks that
/// the files are what it writes).
pub fn stress_scenario_text(
    comment: &str,
    out_dir: &str,
    net: &NetworkConfig,
    starts: &[(&str, &str, f64)],
) -> String {
    use toml_edit::{value, DocumentMut, Item};
    let mut doc: DocumentMut = PAPER_TOML.parse().expect("scenarios/paper.toml is TOML");
    // The claims go with their heading comment, which is the first check's.
    doc.remove("checks");
    // The paper's heading comment is the first key's; the stress test's replaces it.
    let heading = comment_block(comment);
    if let Some(mut first) = doc.key_mut("connections") {
        first.leaf_decor_mut().set_prefix(heading);
    }
    doc["output"]["dir"] = value(out_dir);
    if let Some(instances) = doc.get_mut("instances").and_then(Item::as_array_of_tables_mut) {
        for inst in instances.iter_mut() {
            let name = inst
                .get("name")
                .and_then(Item::as_str)
                .unwrap_or_default()
                .to_owned();
            let Some(start) = inst.get_mut("start").and_then(Item::as_inline_table_mut) else {
                continue;
            };
            let mut added = false;
            for &(_, var, v) in starts.iter().filter(|(i, _, _)| *i == name) {
                start.insert(var, v.into());
                added = true;
            }
            if added {
                // The old last entry keeps the space it had before `}`: lay the table out anew.
                start.fmt();
            }
        }
    }
    let mut network = net.to_toml_table();
    network.decor_mut().set_prefix("\n");
    doc.insert("network", Item::Table(network));
    doc.to_string()
}

/// What the certified law refuses before the run (docs/model.md#certified-bound): an
/// agent under `law = 2` whose ρ∞ is below (1 + m) E_i, the floor its declared link errors
/// give ξ_p once converged, so that its funnel could not hold. One message per agent, with
/// the number and the fix.
pub fn certified_refusals(sc: &Scenario, models: &[&ModelDescription]) -> Vec<String> {
    let Some(cfg) = network_table(sc) else {
        return Vec::new();
    };
    let info = metrics_info(sc, models);
    let mut out = Vec::new();
    let uses_law2 = |k: usize| start_value(sc, models, k, "law") == Some(2.0);
    let Some(spec) = &cfg.certified else {
        for (k, inst) in sc.instances.iter().enumerate() {
            if uses_law2(k) {
                out.push(format!(
                    "scenario {}: {} runs law = 2, which needs the network's certified bound, but [network] has no [network.certified] table; add one (`[network.certified]` with its defaults is enough; see the model docs: certified-bound)",
                    sc.origin.name, inst.name
                ));
            }
        }
        return out;
    };
    let peaks = fmu_network::certified::declared_error_peaks(&cfg, spec);
    for (k, inst) in sc.instances.iter().enumerate() {
        if !uses_law2(k) {
            continue;
        }
        let Some(agent) = info.agents.iter().find(|a| a.instance == inst.name) else {
            continue;
        };
        let rho_inf = start_value(sc, models, k, "rho_inf").unwrap_or(f64::NAN);
        let worst = peaks
            .iter()
            .filter(|(id, _, _)| *id == agent.network_index)
            .max_by(|a, b| a.2.total_cmp(&b.2));
        if let Some((_, dim, e)) = worst {
            let need = (1.0 + spec.margin) * e;
            // NaN (no rho_inf) is refused too.
            if rho_inf
                .partial_cmp(&need)
                .is_none_or(|o| o == std::cmp::Ordering::Less)
            {
                out.push(format!(
                    "scenario {}: {}'s rho_inf = {rho_inf} m is below (1 + margin) E = (1 + {}) x {e:.4} = {need:.4} m, what its declared link errors (noise_sigmas x sigma, delay and hold times speed_bound, [network.certified]) can leave in xi_p in {} once converged: its funnel could not hold; set {}.rho_inf >= {:.4}, or declare smaller errors",
                    sc.origin.name,
                    inst.name,
                    spec.margin,
                    dim.name(),
                    inst.name,
                    (need * 1e4).ceil() / 1e4,
                ));
            }
        }
    }
    out
}

/// Each `law = 2` agent's ρ∞ raised to what its declared link errors need, before the run
/// (docs/model.md#certified-bound): `rho_inf` = max(its own, (1 + m) E_i rounded up to
/// 0.1 mm), E_i its largest declared error (`declared_error_peaks`), so that
/// [`certified_refusals`] has nothing to refuse; an agent without a `rho_inf` start value
/// has the FMUs' default (the paper's 0.1 m). Laws 0 and 1 and agents without declared
/// errors are left as they are. Returns (instance, old, new) of every raised agent.
pub fn raise_certified_rho_inf(sc: &mut Scenario) -> Vec<(String, f64, f64)> {
    use cosim::StartValue;
    let Some(cfg) = network_table(sc) else {
        return Vec::new();
    };
    let Some(spec) = &cfg.certified else {
        return Vec::new();
    };
    let peaks = fmu_network::certified::declared_error_peaks(&cfg, spec);
    let default = formation_control::perf::PerformanceFunction::observer_paper().rho_inf;
    let number = |v: Option<&StartValue>| match v {
        Some(StartValue::Float(x)) => Some(*x),
        Some(StartValue::Int(i)) => Some(*i as f64),
        _ => None,
    };
    let mut out = Vec::new();
    for inst in &mut sc.instances {
        if number(inst.start.get("law")) != Some(2.0) {
            continue;
        }
        let Some(agent) = cfg.agents.iter().find(|a| {
            a.name
                .clone()
                .unwrap_or_else(|| crate::generate::instance_name(a.kind, a.id))
                == inst.name
        }) else {
            continue;
        };
        let need = peaks
            .iter()
            .filter(|(id, _, _)| *id == agent.id)
            .map(|(_, _, e)| (1.0 + spec.margin) * e)
            .reduce(f64::max);
        let Some(need) = need else {
            continue;
        };
        let need = (need * 1e4).ceil() / 1e4;
        let own = number(inst.start.get("rho_inf")).unwrap_or(default);
        if own < need {
            inst.start.insert("rho_inf".to_owned(), StartValue::Float(need));
            out.push((inst.name.clone(), own, need));
        }
    }
    out
}

/// `comment` as a TOML comment block (`# ` before each line, `#` for an empty one) and an
/// empty line: the heading of a generated scenario file.
fn comment_block(comment: &str) -> String {
    comment
        .lines()
        .map(|l| {
            if l.is_empty() {
                "#\n".to_owned()
            } else {
                format!("# {l}\n")
            }
        })
        .chain(["\n".to_owned()])
        .collect()
}

/// The certified law's connections of every agent (docs/model.md#certified-bound): the
/// floor of ρ, the faulty in-degree and the reconnections, per dimension.
pub fn certified_connections(cfg: &NetworkConfig, network: &str) -> Vec<String> {
    let mut out = Vec::new();
    for a in &cfg.agents {
        let name = a
            .name
            .clone()
            .unwrap_or_else(|| crate::generate::instance_name(a.kind, a.id));
        for d in a.kind.dims() {
            let l = d.name();
            for v in ["rho_floor", "in_degree", "reconnects"] {
                out.push(format!("{network}.a{}_{v}_{l} -> {name}.{v}_{l}", a.id));
            }
        }
    }
    out
}

/// A stress scenario's text under the certified law (`law = 2` for every agent,
/// docs/model.md#certified-bound): its network gets `[certified]` with `spec`, every agent
/// the law and the connections of [`certified_connections`], and the file the law's claims
/// as `[[checks]]` (with `law_checks`; else it keeps its own); `comment` replaces the
/// heading, `out_dir` the output directory.
pub fn certified_variant(
    text: &str,
    comment: &str,
    out_dir: &str,
    spec: &fmu_network::topology::CertifiedSpec,
    law_checks: bool,
) -> String {
    use toml_edit::{value, ArrayOfTables, DocumentMut, Item, Table};
    let mut doc: DocumentMut = text.parse().expect("a generated scenario is TOML");
    let mut sc: toml::Table = toml::from_str(text).expect("a generated scenario is TOML");
    // Without a [network] table the scenario runs the paper's (the builtin default).
    let mut net: NetworkConfig = sc
        .remove("network")
        .map(|t| t.try_into().expect("a generated [network] reads back"))
        .unwrap_or_else(NetworkConfig::paper);
    net.certified = Some(spec.clone());
    let heading = comment_block(comment);
    if let Some(conns) = doc.get_mut("connections").and_then(Item::as_array_mut) {
        for c in certified_connections(&net, "network") {
            conns.push(c);
        }
        for v in conns.iter_mut() {
            v.decor_mut().set_prefix("\n  ");
        }
        conns.set_trailing("\n");
        conns.set_trailing_comma(true);
    }
    if let Some(mut first) = doc.key_mut("connections") {
        first.leaf_decor_mut().set_prefix(heading);
    }
    doc["output"]["dir"] = value(out_dir);
    if let Some(instances) = doc.get_mut("instances").and_then(Item::as_array_of_tables_mut) {
        for inst in instances.iter_mut() {
            if inst.get("fmu").and_then(Item::as_str) == Some("network") {
                continue;
            }
            let name = inst
                .get("name")
                .and_then(Item::as_str)
                .unwrap_or_default()
                .to_owned();
            if let Some(start) = inst.get_mut("start").and_then(Item::as_inline_table_mut) {
                start.insert("law", 2.into());
                // ρ∞ covers what the declared link errors leave in ξ_p (certified_refusals).
                let id = net.agents.iter().find(|a| {
                    a.name
                        .clone()
                        .unwrap_or_else(|| crate::generate::instance_name(a.kind, a.id))
                        == name
                });
                let need = id.and_then(|a| {
                    fmu_network::certified::declared_error_peaks(&net, spec)
                        .into_iter()
                        .filter(|(i, _, _)| *i == a.id)
                        .map(|(_, _, e)| (1.0 + spec.margin) * e)
                        .reduce(f64::max)
                });
                if let Some(need) = need {
                    start.insert("rho_inf", ((need * 1e4).ceil() / 1e4).into());
                }
                start.fmt();
            }
        }
    }
    let mut network = net.to_toml_table();
    network.decor_mut().set_prefix("\n");
    doc.insert("network", Item::Table(network));
    if !law_checks {
        return doc.to_string();
    }
    let mut checks = ArrayOfTables::new();
    for (name, metric, bound) in [
        (
            "observer inside its widened funnel",
            "observer_max_ratio",
            ("below", 1.0),
        ),
        (
            "leader estimate inside its certified bound",
            "certified_bound_violations",
            ("equals", 0.0),
        ),
        (
            "no value outside the finite numbers",
            "nonfinite_values",
            ("equals", 0.0),
        ),
        (
            "every fault window recovers below the tolerance",
            "fault_windows_not_recovered",
            ("equals", 0.0),
        ),
        (
            "formation error back below 10 mm within 6 s of each window's end",
            "fault_recovery_worst_s",
            ("below", 6.0),
        ),
    ] {
        let mut t = Table::new();
        t.insert("name", value(name));
        t.insert("metric", value(metric));
        t.insert(bound.0, value(bound.1));
        if bound.0 == "equals" {
            t.insert("tolerance", value(0.0));
        }
        checks.push(t);
    }
    doc.insert("checks", Item::ArrayOfTables(checks));
    doc.to_string()
}

/// scenarios/link-loss-law2.toml: scenarios/link-loss.toml under the certified law.
pub fn link_loss_certified_scenario() -> String {
    certified_variant(
        &link_loss_scenario(),
        LINK_LOSS_CERTIFIED_COMMENT,
        "out/link-loss-law2",
        &fmu_network::topology::CertifiedSpec::default(),
        true,
    )
}

/// scenarios/harsh-law2.toml: scenarios/harsh.toml under the certified law.
pub fn harsh_certified_scenario() -> String {
    certified_variant(
        &harsh_scenario(),
        HARSH_CERTIFIED_COMMENT,
        "out/harsh-law2",
        &fmu_network::topology::CertifiedSpec::default(),
        true,
    )
}

const LINK_LOSS_CERTIFIED_COMMENT: &str = "\
scenarios/link-loss.toml (a21 lost on [10, 15) s, b5 on [20, 25) s) under the certified law
(law = 2, docs/model.md#certified-bound): the network computes every agent's certified bound
B >= |zeta_p - zeta_0| from what the agent hears ([network.certified]), each agent widens rho
to the floor (1 + m)(d_i B_i + sum_j a_ij B_j), restarts rho and rho_eps once on the paper's
curve when a link comes back, predicts while it hears nobody, and closes the gap a
reconnection leaves along the braking curve of cert_release_accel (1.5 m/s2). The checks
are the law's claims (docs/faults.md#certified-law).
Written by formation_study::study::link_loss_certified_scenario (do not edit by hand).";

const HARSH_CERTIFIED_COMMENT: &str = "\
scenarios/harsh.toml (every link delayed 50 ms, noisy at 1 cm and dropping 30 % of its 20 ms
periods on [10, 30) s; uav3's actuators at 60 % on [15, 25) s) under the certified law
(law = 2, docs/model.md#certified-bound). The declared link errors of [network.certified]
(6 sigma of noise, the delay and the hold times the speed bounds) enter the floor of rho.
The checks are the law's claims (docs/faults.md#certified-law).
Written by formation_study::study::harsh_certified_scenario (do not edit by hand).";

/// scenarios/paper-certified.toml: the paper's study with the network's certified bound and
/// the certified law's connections (every agent at `law = 2`), keeping the paper's claims:
/// the base of campaigns/fault-envelope.toml, whose `law` factor picks the law.
pub fn paper_certified_scenario() -> String {
    certified_variant(
        PAPER_TOML,
        PAPER_CERTIFIED_COMMENT,
        "out/paper-certified",
        &fmu_network::topology::CertifiedSpec::default(),
        false,
    )
}

const PAPER_CERTIFIED_COMMENT: &str = "\
The paper's study (scenarios/paper.toml, its faults and claims) with the network's certified
bound ([network.certified]) and the certified law's connections, every agent at law = 2
(docs/model.md#certified-bound): the base of campaigns/fault-envelope.toml, whose law factor
sets the law; under laws 0 and 1 the runs are the paper's, bit for bit, with the bound's
columns beside them.
Written by formation_study::study::paper_certified_scenario (do not edit by hand).";

/// scenarios/outages-base.toml: the paper's study with one link lost (a21 on [10, 15) s, the
/// placeholder campaigns/outages.toml replaces) under the certified law, with its checks.
pub fn outages_base_scenario() -> String {
    use fmu_network::topology::{FaultKind, LinkRef};
    let net = paper_network_with(vec![fault(
        LinkRef::Edge { from: 1, to: 2 },
        10.0,
        15.0,
        FaultKind::Loss,
        0.01,
    )]);
    let text = stress_scenario_text("", "out/outages-base", &net, &[]);
    certified_variant(
        &text,
        OUTAGES_BASE_COMMENT,
        "out/outages-base",
        &fmu_network::topology::CertifiedSpec::default(),
        true,
    )
}

const OUTAGES_BASE_COMMENT: &str = "\
The base of campaigns/outages.toml: the paper's study (scenarios/paper.toml) with one link
lost, under the certified law (law = 2, docs/model.md#certified-bound) with its checks; the
campaign replaces the outage (a21 on [10, 15) s here) and the law.
Written by formation_study::study::outages_base_scenario (do not edit by hand).";

/// Every link of the paper's graph: its ten edges, then its two leader pins.
fn paper_links() -> Vec<fmu_network::topology::LinkRef> {
    use fmu_network::topology::LinkRef;
    let paper = NetworkConfig::paper();
    paper
        .edges
        .iter()
        .map(|e| LinkRef::Edge {
            from: e.from,
            to: e.to,
        })
        .chain(paper.pins.iter().map(|p| LinkRef::Pin { agent: p.agent }))
        .collect()
}

/// The outages of campaigns/outages.toml: `n` losses of one link or pin of the paper's graph,
/// each drawn uniformly (SplitMix64 from `seed`): the link among the ten edges and two pins,
/// the start in [8, 30] s and the duration in [0.5, 5] s, both on a 10 ms grid. Returns
/// (label, link, start, end).
pub fn outage_draws(n: usize, seed: u64) -> Vec<(String, fmu_network::topology::LinkRef, f64, f64)> {
    use fmu_network::faults::splitmix64;
    use fmu_network::topology::LinkRef;
    let links = paper_links();
    let mut state = seed;
    let mut next = || {
        state = state.wrapping_add(1);
        splitmix64(state)
    };
    // A uniform integer in [0, m) from the top bits (m is small: no visible bias).
    let mut below = |m: u64| ((u128::from(next()) * u128::from(m)) >> 64) as u64;
    (0..n)
        .map(|_| {
            let link = links[below(links.len() as u64) as usize];
            let start = 8.0 + below(2201) as f64 * 0.01;
            let duration = 0.5 + below(451) as f64 * 0.01;
            let (start, end) = (round2(start), round2(start + duration));
            let name = match link {
                LinkRef::Edge { from, to } => format!("a{to}{from}"),
                LinkRef::Pin { agent } => format!("b{agent}"),
            };
            (format!("{name} [{start}, {end})"), link, start, end)
        })
        .collect()
}

fn round2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

/// campaigns/outages.toml: [`outage_draws`] (200, seed 1) × the three laws, on
/// scenarios/outages-base.toml.
pub fn outages_campaign() -> String {
    use fmu_network::topology::LinkRef;
    let draws = outage_draws(200, 1);
    let mut levels = String::new();
    let mut labels = String::new();
    for (label, link, start, end) in &draws {
        let link = match link {
            LinkRef::Edge { from, to } => format!("{{ from = {from}, to = {to} }}"),
            LinkRef::Pin { agent } => format!("{{ pin = {agent} }}"),
        };
        levels.push_str(&format!(
            "  {{ link = {link}, start = {start:?}, end = {end:?}, kind = \"loss\" }},\n"
        ));
        labels.push_str(&format!("  \"{label}\",\n"));
    }
    format!(
        "{OUTAGES_HEADER}base = \"../scenarios/outages-base.toml\"\n\n[design]\nkind = \"factorial\"\n\n\
         [[factor]]\nname = \"outage\"\nnetwork = \"faults[0]\"\nlevels = [\n{levels}]\nlabels = [\n{labels}]\n\n\
         [[factor]]\nname = \"law\"\nstart = \"u*.law\"     # every UAV and UGV\nlevels = [0, 1, 2]\n"
    )
}

const OUTAGES_HEADER: &str = "\
# 200 random outages x the three laws: one link or leader pin of the paper's graph lost,
# the link drawn among the ten edges and two pins, the start in [8, 30] s and the duration
# in [0.5, 5] s (formation_study::study::outage_draws, seed 1), under the paper's law (0),
# the constant-gain baseline (1) and the certified law (2, docs/model.md#certified-bound).
# The base (scenarios/outages-base.toml) carries the network's certified bound for every
# law, so that each run says whether |zeta_p - zeta_0| stayed below it, and the certified
# law's checks. Written by formation_study::study::outages_campaign (do not edit by hand).
# Run: orchestrator campaign campaigns/outages.toml   (docs/campaigns.md)
";

/// The paper's network with `faults` instead of its own.
fn paper_network_with(faults: Vec<fmu_network::topology::FaultSpec>) -> NetworkConfig {
    let mut net = NetworkConfig::paper();
    net.faults = faults;
    net
}

fn fault(
    link: fmu_network::topology::LinkRef,
    start: f64,
    end: f64,
    kind: fmu_network::topology::FaultKind,
    tau: f64,
) -> fmu_network::topology::FaultSpec {
    fmu_network::topology::FaultSpec {
        link,
        start,
        end,
        amplitude: 0.5,
        tau,
        kind,
    }
}

/// scenarios/link-loss.toml: the paper's study with a21 lost on [10, 15) s and b5 on
/// [20, 25) s.
pub fn link_loss_scenario() -> String {
    use fmu_network::topology::{FaultKind, LinkRef};
    let net = paper_network_with(vec![
        fault(
            LinkRef::Edge { from: 1, to: 2 },
            10.0,
            15.0,
            FaultKind::Loss,
            0.01,
        ),
        fault(LinkRef::Pin { agent: 5 }, 20.0, 25.0, FaultKind::Loss, 0.01),
    ]);
    stress_scenario_text(LINK_LOSS_COMMENT, "out/link-loss", &net, &[])
}

const LINK_LOSS_COMMENT: &str = "\
The paper's study (scenarios/paper.toml, docs/model.md#scenario) with its two link faults
replaced by losses: a21 (the edge 1 -> 2) carries nothing on [10, 15) s and b5 (agent 5's
leader pin) nothing on [20, 25) s (fmu-network/FAULTS.md). Both break the paper's
Assumption 3: agents 2, 3 and 8 are cut off from the leader during the first window,
agent 5 during the second. orchestrator/tests/faults.rs runs it and pins what happens.
Written by formation_study::study::link_loss_scenario (do not edit by hand); the paper's
claims are not checks here: a stress test is expected to lose some (docs/faults.md).
Under the constant-gain baseline: `orchestrator run scenarios/link-loss.toml` with
`--set <agent>.law=1` for each of the nine agents (docs/faults.md).";

/// The network faults of scenarios/harsh.toml: on every link (edges and pins) over
/// [`HARSH_WINDOW`], in this order, a delay of 50 ms, noise of 1 cm held over 10 ms, and
/// dropouts with p = 0.3 in periods of 20 ms in the `hold` mode.
pub const HARSH_WINDOW: (f64, f64) = (10.0, 30.0);

/// uav3's actuator effectiveness in scenarios/harsh.toml: within its authority, 0.6 × 29.43 N
/// = 17.7 N of thrust against the 14.7 N of its hover.
pub const HARSH_KAPPA: f64 = 0.6;

/// uav3's actuator effectiveness in scenarios/harsh-infeasible.toml: 0.5 × 29.43 N, no more
/// than its hover thrust m g (the study warns before the run).
pub const HARSH_INFEASIBLE_KAPPA: f64 = 0.5;

/// scenarios/harsh.toml: every link of the paper's graph delayed by 50 ms, noisy (1 cm) and
/// dropping 30 % of its 20 ms periods (the receiver holding the last value) on [10, 30) s,
/// and uav3's actuators at [`HARSH_KAPPA`] effectiveness on [15, 25) s.
pub fn harsh_scenario() -> String {
    harsh_with(HARSH_KAPPA, HARSH_COMMENT, "out/harsh")
}

/// scenarios/harsh-infeasible.toml: harsh.toml with uav3 at [`HARSH_INFEASIBLE_KAPPA`], which
/// leaves it no thrust beyond its hover: a test of the airframe, not of the law.
pub fn harsh_infeasible_scenario() -> String {
    harsh_with(
        HARSH_INFEASIBLE_KAPPA,
        HARSH_INFEASIBLE_COMMENT,
        "out/harsh-infeasible",
    )
}

fn harsh_with(kappa: f64, comment: &str, out_dir: &str) -> String {
    use fmu_network::topology::{DropoutMode, FaultKind};
    let links = paper_links();
    let (a, b) = HARSH_WINDOW;
    let mut faults = Vec::new();
    for link in links {
        faults.push(fault(link, a, b, FaultKind::Delay { d: 0.05 }, 0.01));
        faults.push(fault(link, a, b, FaultKind::Noise { sigma: 0.01 }, 0.01));
        faults.push(fault(
            link,
            a,
            b,
            FaultKind::Dropout {
                p: 0.3,
                mode: DropoutMode::Hold,
            },
            0.02,
        ));
    }
    let starts = [
        ("uav3", "act_fault_start", 15.0),
        ("uav3", "act_fault_end", 25.0),
        ("uav3", "act_kappa", kappa),
    ];
    stress_scenario_text(comment, out_dir, &paper_network_with(faults), &starts)
}

const HARSH_INFEASIBLE_COMMENT: &str = "\
scenarios/harsh.toml (docs/faults.md) with uav3's thrust and torques at 50 % effectiveness
(act_kappa = 0.5) on [15, 25) s: 0.5 x 29.43 N = 14.7 N of thrust, no more than the m g =
14.7 N it needs to hover, so that it can neither climb nor tilt to follow the formation in
that window. The study warns of the shortfall before the run. This tests the airframe, not
the law: it is kept because earlier measurements (docs/faults.md) were made with it.
Otherwise as harsh.toml: on [10, 30) s every link delayed by 50 ms, with 1 cm of noise held
over 10 ms, dropping 30 % of its 20 ms periods (mode hold).
Written by formation_study::study::harsh_infeasible_scenario (do not edit by hand). Under
the constant-gain baseline: `--set <agent>.law=1` for each of the nine agents.";

const HARSH_COMMENT: &str = "\
The paper's study (scenarios/paper.toml) under a harsh network and an actuator fault
(docs/faults.md): on [10, 30) s every link of the graph (the ten edges and the two leader
pins) delivers its values 50 ms late, with 1 cm of noise (held over 10 ms), and drops 30 %
of its 20 ms periods; uav3's thrust and torques are at 60 % effectiveness (act_kappa =
0.6, 17.7 N of thrust against the 14.7 N of its hover: within its authority) on [15, 25) s.
The paper's own sin_rand faults are left out so that the faults are exactly these;
scenarios/harsh-infeasible.toml is the same at act_kappa = 0.5.
Dropouts: mode \"hold\", the receiver keeps the last value it got, as a packet link's
receiver does (\"zero\" would also take the weight, and with it the graph's spanning tree,
away at random); tau = 20 ms, a 50 Hz message rate, twenty communication steps, short
against the observer's convergence (T = 5 s) so that a lost period is a stale sample, not
an outage. A dropout may cut every link at once: the study warns that Assumption 3 is
broken on [10, 30) s (at worst) and runs anyway.
Written by formation_study::study::harsh_scenario (do not edit by hand). Under the
constant-gain baseline: `--set <agent>.law=1` for each of the nine agents.";

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's scenario with `extra` appended, as if read from `scenarios/x.toml`.
    fn read(extra: &str) -> Result<Scenario> {
        Scenario::from_toml_str_with(
            &format!("{PAPER_TOML}\n{extra}"),
            Origin {
                name: "scenarios/x.toml".into(),
                dir: PathBuf::from("."),
                stem: "x".into(),
                text: None,
            },
            resolver(),
        )
    }

    fn line_of(extra: &str, key: &str) -> usize {
        let text = format!("{PAPER_TOML}\n{extra}");
        text.lines()
            .position(|l| l.trim_start().starts_with(key))
            .unwrap()
            + 1
    }

    #[test]
    fn the_recovery_tolerance_is_10_mm_unless_the_scenario_sets_it() {
        assert_eq!(metrics_config(&paper().unwrap()).recovery_tolerance_m, 0.01);
        let sc = read("[metrics]\nrecovery_tolerance_m = 0.05\n").unwrap();
        assert_eq!(metrics_config(&sc).recovery_tolerance_m, 0.05);
    }

    #[test]
    fn the_metrics_table_is_in_the_effective_scenario_only_when_set() {
        let mut sc = paper().unwrap();
        sc.resolver.clone().effective(&mut sc);
        assert!(!sc.to_toml_string().unwrap().contains("[metrics]"));
        let mut sc = read("[metrics]\nrecovery_tolerance_m = 0.05\n").unwrap();
        sc.resolver.clone().effective(&mut sc);
        let text = sc.to_toml_string().unwrap();
        assert!(text.contains("[metrics]\nrecovery_tolerance_m = 0.05"), "{text}");
    }

    #[test]
    fn a_recovery_tolerance_that_is_not_a_positive_length_names_the_file_the_line_and_the_fix() {
        for bad in ["0.0", "-0.01", "nan", "inf"] {
            let extra = format!("[metrics]\nrecovery_tolerance_m = {bad}\n");
            let e = format!("{:#}", read(&extra).unwrap_err());
            let line = line_of(&extra, "recovery_tolerance_m");
            assert!(
                e.contains(&format!("scenarios/x.toml, line {line}"))
                    && e.contains("metrics.recovery_tolerance_m")
                    && e.contains("finite length above 0")
                    && e.contains("recovery_tolerance_m = 0.01"),
                "{bad}: {e}"
            );
        }
    }

    #[test]
    fn the_builtin_fmus_are_fmi_2_unless_the_scenario_says_3() {
        let mut sc = paper().unwrap();
        assert_eq!(fmi_version(&sc), FmiVersion::V2);
        set_fmi_version(&mut sc, FmiVersion::V2);
        sc.resolver.clone().effective(&mut sc);
        assert!(!sc.to_toml_string().unwrap().contains("[builtin]"));
        let mut sc = read("[builtin]\nfmi_version = 3\n").unwrap();
        assert_eq!(fmi_version(&sc), FmiVersion::V3);
        sc.resolver.clone().effective(&mut sc);
        let text = sc.to_toml_string().unwrap();
        assert!(text.contains("[builtin]\nfmi_version = 3"), "{text}");
        let mut sc = paper().unwrap();
        set_fmi_version(&mut sc, FmiVersion::V3);
        assert_eq!(fmi_version(&sc), FmiVersion::V3);
    }

    #[test]
    fn an_fmi_version_other_than_2_or_3_is_refused_with_the_field_and_the_allowed_values() {
        for bad in ["4", "1", "0", "-3"] {
            let extra = format!("[builtin]\nfmi_version = {bad}\n");
            let e = format!("{:#}", read(&extra).unwrap_err());
            let line = line_of(&extra, "fmi_version");
            assert!(
                e.contains(&format!("scenarios/x.toml, line {line}"))
                    && e.contains("builtin.fmi_version")
                    && e.contains("fmi_version = 2")
                    && e.contains("fmi_version = 3"),
                "{bad}: {e}"
            );
        }
        for (extra, key) in [
            ("[builtin]\nfmi_version = \"3\"\n", "fmi_version"),
            ("[builtin]\nfmi = 3\n", "fmi"),
        ] {
            let e = format!("{:#}", read(extra).unwrap_err());
            let line = line_of(extra, key);
            assert!(e.contains(&format!("line {line}")), "{extra}: {e}");
        }
    }

    #[test]
    fn a_misspelt_or_mistyped_metrics_key_is_refused_at_its_line() {
        let extra = "[metrics]\nrecovery_tolerance = 0.01\n";
        let e = format!("{:#}", read(extra).unwrap_err());
        let line = line_of(extra, "recovery_tolerance");
        assert!(
            e.contains(&format!("line {line}")) && e.contains("recovery_tolerance_m"),
            "{e}"
        );
        let extra = "[metrics]\nrecovery_tolerance_m = \"10 mm\"\n";
        let e = format!("{:#}", read(extra).unwrap_err());
        let line = line_of(extra, "recovery_tolerance_m");
        assert!(e.contains(&format!("line {line}")), "{e}");
    }
}
