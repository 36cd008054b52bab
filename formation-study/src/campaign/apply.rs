//! From a design point to a case's effective scenario: the base, `[experiment]`, then the
//! factors in file order (generator options first, since they rebuild the scenario), then
//! the replicate's network seed, then (`[certified] rho_inf = "declared"`) the law-2 agents' ρ∞;
//! and the case id, a hash of the effective scenario.
//!
//! The scenario is changed through its own types — start values through
//! [`InstanceSpec::start`](cosim::scenario::InstanceSpec), the network through
//! [`study::network_config`] / [`study::set_network`], the experiment through
//! [`Scenario::set_step`] / [`Scenario::set_stop`] — never by editing TOML text.

use anyhow::Result;
use cosim::scenario::{Origin, Scenario, StartValue};
use fmu_network::topology::NetworkConfig;
use serde::Deserialize;
use sha2::{Digest, Sha256};

use crate::generate::{SwarmSpec, Topology};
use crate::study;

use super::spec::{Base, Factor, PathSeg, Spec, Target};

/// The fault parameters that belong to a kind (fmu-network/FAULTS.md): when a factor sets
/// `kind`, the previous kind's parameters go, so that `kind = "loss"` on a `sin_rand` fault
/// does not leave an `amplitude` the new kind refuses.
const FAULT_PARAMETERS: [&str; 7] = ["amplitude", "tau", "factor", "p", "mode", "d", "sigma"];

/// The options of `base = "generator:swarm"` (`[generator]` and generator factors), as
/// [`SwarmSpec`] with its defaults.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct SwarmOptions {
    #[serde(default = "d_uavs")]
    uavs: usize,
    #[serde(default = "d_ugvs")]
    ugvs: usize,
    #[serde(default = "d_degree")]
    degree: f64,
    #[serde(default = "d_branching")]
    branching: usize,
    #[serde(default = "d_seed")]
    seed: u64,
    #[serde(default = "d_fault_fraction")]
    fault_fraction: f64,
    #[serde(default = "d_stop")]
    stop: f64,
    #[serde(default)]
    topology: Topology,
    #[serde(default)]
    pins: Option<usize>,
}

fn d_uavs() -> usize {
    SwarmSpec::default().uavs
}
fn d_ugvs() -> usize {
    SwarmSpec::default().ugvs
}
fn d_degree() -> f64 {
    SwarmSpec::default().degree
}
fn d_branching() -> usize {
    SwarmSpec::default().branching
}
fn d_seed() -> u64 {
    SwarmSpec::default().seed
}
fn d_fault_fraction() -> f64 {
    SwarmSpec::default().fault_fraction
}
fn d_stop() -> f64 {
    SwarmSpec::default().stop
}

/// What every case starts from.
pub(crate) enum Start {
    Fixed(Box<Scenario>),
    Swarm(toml::Table),
}

/// Reads the base once.
pub(crate) fn start(spec: &Spec) -> Result<Start> {
    Ok(match &spec.base {
        Base::Paper => Start::Fixed(Box::new(study::paper()?)),
        Base::File(p) => Start::Fixed(Box::new(study::scenario_from_file(p).map_err(|e| {
            spec.error(
                spec.base_line,
                "base",
                format!("the base scenario is not valid: {e:#}"),
            )
        })?)),
        Base::Swarm(t) => Start::Swarm(t.clone()),
    })
}

/// Replaces the strings `"${name}"` inside a level by the case's value of factor `name`, so
/// that a table level can take another factor's value (`{ kind = "dropout", p =
/// "${severity}" }`).
fn substitute(v: &toml::Value, spec: &Spec, values: &[toml::Value], f: &Factor) -> Result<toml::Value> {
    Ok(match v {
        toml::Value::String(s) if s.starts_with("${") && s.ends_with('}') => {
            let name = &s[2..s.len() - 1];
            match spec.factors.iter().position(|g| g.name == name) {
                Some(k) if spec.factors[k].name != f.name => values[k].clone(),
                _ => {
                    let names: Vec<&str> = spec.factors.iter().map(|g| g.name.as_str()).collect();
                    return Err(spec.factor_error(
                        f,
                        "levels",
                        format!("{s:?} names no other factor; factors: {}", names.join(", ")),
                    ));
                }
            }
        }
        toml::Value::Table(t) => {
            let mut out = toml::Table::new();
            for (k, x) in t {
                out.insert(k.clone(), substitute(x, spec, values, f)?);
            }
            toml::Value::Table(out)
        }
        toml::Value::Array(a) => toml::Value::Array(
            a.iter()
                .map(|x| substitute(x, spec, values, f))
                .collect::<Result<_>>()?,
        ),
        other => other.clone(),
    })
}

/// The effective scenario of the design point `values`, replicate `replicate`.
pub(crate) fn scenario(
    spec: &Spec,
    base: &Start,
    values: &[toml::Value],
    replicate: usize,
) -> Result<Scenario> {
    let values: Vec<toml::Value> = spec
        .factors
        .iter()
        .zip(values)
        .map(|(f, v)| substitute(v, spec, values, f))
        .collect::<Result<_>>()?;
    let mut sc = match base {
        Start::Fixed(sc) => (**sc).clone(),
        Start::Swarm(table) => {
            let mut t = table.clone();
            for (f, v) in spec.factors.iter().zip(&values) {
                if let Target::Generator(key) = &f.target {
                    t.insert(key.clone(), v.clone());
                }
            }
            let o: SwarmOptions = toml::Value::Table(t).try_into().map_err(|e: toml::de::Error| {
                let f = spec.factors.iter().find(|f| matches!(f.target, Target::Generator(_)));
                let msg = format!(
                    "the generator options are not valid: {}; the options are uavs, ugvs, degree, branching, seed, fault_fraction, stop, topology (\"layered\" or \"chain\"), pins",
                    e.message().trim()
                );
                match f {
                    Some(f) => spec.factor_error(f, "generator", msg),
                    None => spec.error(spec.base_line, "generator", msg),
                }
            })?;
            let ss = SwarmSpec {
                uavs: o.uavs,
                ugvs: o.ugvs,
                degree: o.degree,
                branching: o.branching,
                seed: o.seed,
                fault_fraction: o.fault_fraction,
                stop: o.stop,
                topology: o.topology,
                pins: o.pins,
            };
            let mut sc = crate::generate::swarm(&ss).map_err(|m| {
                let f = spec
                    .factors
                    .iter()
                    .find(|f| matches!(f.target, Target::Generator(_)));
                match f {
                    Some(f) => spec.factor_error(f, "generator", m),
                    None => spec.error(spec.base_line, "generator", m),
                }
            })?;
            // A swarm of UAVs only uses no UGV FMU: an unused [fmus] entry would be warned
            // about at every check.
            let used: Vec<String> = sc.instances.iter().map(|i| i.fmu.clone()).collect();
            sc.fmus.retain(|k, _| used.contains(k));
            sc.origin = Origin {
                name: format!(
                    "the swarm of campaign {}",
                    spec.path.file_name().map_or("".into(), |n| n.to_string_lossy())
                ),
                dir: std::path::PathBuf::from("."),
                stem: "swarm".into(),
                text: None,
            };
            sc
        }
    };
    let e = &spec.experiment;
    if let Some(h) = e.step {
        sc.set_step(h);
    }
    if let Some(t) = e.stop {
        sc.set_stop(t);
    }
    if let Some(a) = &e.algorithm {
        sc.experiment.algorithm = a
            .parse()
            .map_err(|m: String| spec.error(1, "experiment.algorithm", m))?;
    }
    for (f, v) in spec.factors.iter().zip(&values) {
        apply(spec, f, v, &mut sc)?;
    }
    if spec.design.replicates > 1 {
        let mut cfg = network_of(spec, &sc, None)?;
        cfg.seed = cfg.seed.wrapping_add(replicate as u64);
        study::set_network(&mut sc, &cfg);
    }
    if spec.rho_inf_declared {
        study::raise_certified_rho_inf(&mut sc);
    }
    sc.output.dir = None;
    let resolver = sc.resolver.clone();
    resolver.effective(&mut sc);
    Ok(sc)
}

/// The network configuration of `sc`; a scenario without the study's network cannot take
/// network factors or replicates.
fn network_of(spec: &Spec, sc: &Scenario, f: Option<&Factor>) -> Result<NetworkConfig> {
    if !(sc.extensions.contains_key("network") || sc.uses_builtin("network")) {
        let msg =
            "the base scenario has no [network] and no builtin:network FMU, so it has no network to change";
        return Err(match f {
            Some(f) => spec.factor_error(f, "network", msg),
            None => spec.error(
                1,
                "design.replicates",
                format!("{msg}: replicates vary [network] seed; remove replicates"),
            ),
        });
    }
    Ok(study::network_config(sc))
}

/// Whether `name` matches the glob `pattern` (`*` any run, `?` one character).
pub(crate) fn glob(pattern: &str, name: &str) -> bool {
    fn go(p: &[char], n: &[char]) -> bool {
        match p.split_first() {
            None => n.is_empty(),
            Some(('*', rest)) => (0..=n.len()).any(|k| go(rest, &n[k..])),
            Some(('?', rest)) => !n.is_empty() && go(rest, &n[1..]),
            Some((c, rest)) => n.first() == Some(c) && go(rest, &n[1..]),
        }
    }
    let p: Vec<char> = pattern.chars().collect();
    let n: Vec<char> = name.chars().collect();
    go(&p, &n)
}

fn start_value(v: &toml::Value) -> Option<StartValue> {
    Some(match v {
        toml::Value::Boolean(b) => StartValue::Bool(*b),
        toml::Value::Integer(i) => StartValue::Int(*i),
        toml::Value::Float(x) => StartValue::Float(*x),
        toml::Value::String(s) => StartValue::Str(s.clone()),
        _ => return None,
    })
}

fn apply(spec: &Spec, f: &Factor, v: &toml::Value, sc: &mut Scenario) -> Result<()> {
    match &f.target {
        Target::Generator(_) | Target::Value => Ok(()),
        Target::Start { instances, variable } => {
            let value = start_value(v).ok_or_else(|| {
                spec.factor_error(
                    f,
                    "levels",
                    format!("{v} is not a start value; use a number, a boolean or a string"),
                )
            })?;
            let mut hit = 0;
            for inst in sc.instances.iter_mut().filter(|i| glob(instances, &i.name)) {
                inst.start.insert(variable.clone(), value.clone());
                hit += 1;
            }
            if hit == 0 {
                let names: Vec<&str> = sc.instances.iter().map(|i| i.name.as_str()).collect();
                return Err(spec.factor_error(
                    f,
                    "start",
                    format!(
                        "{instances:?} matches no instance of the base scenario; instances: {}",
                        names.join(", ")
                    ),
                ));
            }
            Ok(())
        }
        Target::Experiment(field) => {
            let num = || {
                v.as_float()
                    .or_else(|| v.as_integer().map(|i| i as f64))
                    .ok_or_else(|| {
                        spec.factor_error(f, "levels", format!("experiment.{field} = {v} must be a number"))
                    })
            };
            match field.as_str() {
                "step" => sc.set_step(num()?),
                "stop" => sc.set_stop(num()?),
                "start" => sc.experiment.start = num()?,
                _ => {
                    let name = v.as_str().ok_or_else(|| {
                        spec.factor_error(
                            f,
                            "levels",
                            "an algorithm is a string: \"gauss-seidel\" or \"jacobi\"",
                        )
                    })?;
                    sc.experiment.algorithm = name
                        .parse()
                        .map_err(|m: String| spec.factor_error(f, "levels", m))?;
                }
            }
            sc.grid()
                .map_err(|e| spec.factor_error(f, "levels", format!("{e:#}")))?;
            Ok(())
        }
        Target::Network(path) => {
            let cfg = network_of(spec, sc, Some(f))?;
            let mut value = toml::Value::try_from(&cfg).expect("a network configuration is TOML");
            set_path(&mut value, path, v).map_err(|m| spec.factor_error(f, "network", m))?;
            let cfg: NetworkConfig = value.try_into().map_err(|e: toml::de::Error| {
                spec.factor_error(
                    f,
                    "network",
                    format!("the network does not take this value: {}", e.message().trim()),
                )
            })?;
            cfg.validate().map_err(|e| {
                spec.factor_error(f, "network", format!("the changed network is not valid: {e}"))
            })?;
            study::set_network(sc, &cfg);
            Ok(())
        }
    }
}

/// Sets the field at `path` of `root` to `v` (every element for `[*]`). A table value is
/// merged into a table field; setting a fault's `kind` drops the previous kind's parameters.
pub(crate) fn set_path(root: &mut toml::Value, path: &[PathSeg], v: &toml::Value) -> Result<(), String> {
    fn shown(path: &[PathSeg]) -> String {
        let mut s = String::new();
        for p in path {
            match p {
                PathSeg::Key(k) if s.is_empty() => s.push_str(k),
                PathSeg::Key(k) => s.push_str(&format!(".{k}")),
                PathSeg::Index(i) => s.push_str(&format!("[{i}]")),
                PathSeg::All => s.push_str("[*]"),
            }
        }
        s
    }
    fn go(node: &mut toml::Value, path: &[PathSeg], done: &[PathSeg], v: &toml::Value) -> Result<(), String> {
        let Some((seg, rest)) = path.split_first() else {
            return Ok(());
        };
        let here: Vec<PathSeg> = done.iter().chain([seg]).cloned().collect();
        match seg {
            PathSeg::Key(k) => {
                let toml::Value::Table(t) = node else {
                    return Err(format!(
                        "{} is not a table, so it has no field {k:?}",
                        shown(done)
                    ));
                };
                if rest.is_empty() {
                    let is_kind = k == "kind";
                    match (t.get_mut(k), v) {
                        (Some(toml::Value::Table(old)), toml::Value::Table(new)) => {
                            if new.contains_key("kind") {
                                for p in FAULT_PARAMETERS {
                                    old.remove(p);
                                }
                            }
                            for (nk, nv) in new {
                                old.insert(nk.clone(), nv.clone());
                            }
                        }
                        _ => {
                            if is_kind {
                                for p in FAULT_PARAMETERS {
                                    t.remove(p);
                                }
                            }
                            t.insert(k.clone(), v.clone());
                        }
                    }
                    return Ok(());
                }
                let Some(child) = t.get_mut(k) else {
                    let keys: Vec<&str> = t.keys().map(String::as_str).collect();
                    return Err(format!(
                        "the network has no field {}; the fields there are {}",
                        shown(&here),
                        keys.join(", ")
                    ));
                };
                go(child, rest, &here, v)
            }
            PathSeg::Index(_) | PathSeg::All => {
                let toml::Value::Array(a) = node else {
                    return Err(format!("{} is not a list, so [..] does not apply", shown(done)));
                };
                let indices: Vec<usize> = match seg {
                    PathSeg::Index(i) => vec![*i],
                    _ => (0..a.len()).collect(),
                };
                if let PathSeg::Index(i) = seg {
                    if *i >= a.len() {
                        return Err(format!(
                            "{} is out of range: {} has {} elements (indices 0 to {})",
                            shown(&here),
                            shown(done),
                            a.len(),
                            a.len().saturating_sub(1)
                        ));
                    }
                }
                if a.is_empty() {
                    return Err(format!("{} is empty: [*] selects nothing", shown(done)));
                }
                for k in indices {
                    if rest.is_empty() {
                        match (&mut a[k], v) {
                            (toml::Value::Table(old), toml::Value::Table(new)) => {
                                if new.contains_key("kind") {
                                    for p in FAULT_PARAMETERS {
                                        old.remove(p);
                                    }
                                }
                                for (nk, nv) in new {
                                    old.insert(nk.clone(), nv.clone());
                                }
                            }
                            (slot, _) => *slot = v.clone(),
                        }
                    } else {
                        go(&mut a[k], rest, &here, v)?;
                    }
                }
                Ok(())
            }
        }
    }
    go(root, path, &[], v)
}

/// The case id: the first 12 hex digits of the SHA-256 of the effective scenario's TOML.
pub(crate) fn case_id(toml_text: &str) -> String {
    let digest = Sha256::digest(toml_text.as_bytes());
    digest.iter().take(6).map(|b| format!("{b:02x}")).collect()
}

/// A factor's value as it appears in campaign.csv and `--list --json`: its label, or the
/// value itself (numbers, strings, booleans; tables as inline TOML).
pub(crate) fn shown_value(f: &Factor, v: &toml::Value) -> serde_json::Value {
    if let (Some(labels), super::spec::Domain::Levels(levels)) = (&f.labels, &f.domain) {
        if let Some(k) = levels.iter().position(|l| l == v) {
            return serde_json::Value::String(labels[k].clone());
        }
    }
    match v {
        toml::Value::Integer(i) => serde_json::Value::from(*i),
        toml::Value::Float(x) => {
            serde_json::Number::from_f64(*x).map_or(serde_json::Value::Null, serde_json::Value::Number)
        }
        toml::Value::Boolean(b) => serde_json::Value::Bool(*b),
        toml::Value::String(s) => serde_json::Value::String(s.clone()),
        other => serde_json::Value::String(other.to_string()),
    }
}

/// Factor name → shown value, in factor order.
pub(crate) fn shown_factors(spec: &Spec, values: &[toml::Value]) -> Vec<(String, serde_json::Value)> {
    spec.factors
        .iter()
        .zip(values)
        .map(|(f, v)| (f.name.clone(), shown_value(f, v)))
        .collect()
}

/// For the summary's tables: the scenario's check names in order.
pub(crate) fn check_names(sc: &Scenario) -> Vec<String> {
    sc.checks
        .iter()
        .enumerate()
        .map(|(k, c)| c.name.clone().unwrap_or_else(|| format!("check {}", k + 1)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globs_match_instance_names() {
        assert!(glob("uav*", "uav1"));
        assert!(glob("*", "ugv9"));
        assert!(glob("u?v1", "ugv1"));
        assert!(!glob("uav*", "ugv1"));
        assert!(!glob("uav1", "uav10"));
    }

    #[test]
    fn a_path_sets_every_fault_and_a_kind_drops_the_old_parameters() {
        let mut v: toml::Value = toml::from_str::<toml::Table>(
            "faults = [{ start = 1.0, end = 2.0, amplitude = 0.5, tau = 0.01 }, { start = 3.0, end = 4.0, amplitude = 0.5 }]",
        )
        .map(toml::Value::Table)
        .unwrap();
        let path = super::super::spec::parse_path("faults[*].end").unwrap();
        set_path(&mut v, &path, &toml::Value::Float(9.0)).unwrap();
        assert_eq!(v["faults"][0]["end"].as_float(), Some(9.0));
        assert_eq!(v["faults"][1]["end"].as_float(), Some(9.0));
        let mut kind = toml::Table::new();
        kind.insert("kind".into(), "scale".into());
        kind.insert("factor".into(), toml::Value::Float(0.5));
        set_path(
            &mut v,
            &super::super::spec::parse_path("faults[0]").unwrap(),
            &toml::Value::Table(kind),
        )
        .unwrap();
        assert!(v["faults"][0].get("amplitude").is_none());
        assert_eq!(v["faults"][0]["factor"].as_float(), Some(0.5));
        let err = set_path(
            &mut v,
            &super::super::spec::parse_path("faults[5].end").unwrap(),
            &toml::Value::Float(1.0),
        )
        .unwrap_err();
        assert!(err.contains("out of range"), "{err}");
    }
}
