//! The study's names for the elements of FMI 3.0 arrays (docs/fmi-notes.md#fmi-30-arrays).
//!
//! The study names an agent's per-dimension variables as the FMI 2.0 FMUs declare them:
//! `pos_x`, `a3_xi_p_z`. The FMI 3.0 builtins declare each run of them as one array
//! (`fmi3_slave::arrays`), whose elements an importer names `pos[1]`, `a3_xi_p[3]`. Two
//! translations keep one study for both:
//!
//! - a scenario written in the FMI 2.0 names runs on the FMI 3.0 builtins: the resolver's
//!   [`cosim::scenario::Resolver::adapt`] renames each variable a builtin instance does not
//!   declare into its element ([`adapt`]); a scenario written in FMI 3.0 names (or whole
//!   arrays, `network.a1_xi_p -> uav1.xi_p`) is left as it is; the other way, an FMI 3.0
//!   run's effective scenario (elements) runs on the FMI 2.0 builtins;
//! - the metrics, figures and container read column and variable names through
//!   [`study_form`], which gives `uav1.pos_x` for `uav1.pos[1]`.

use std::borrow::Cow;

use anyhow::Result;
use cosim::scenario::{parse_connection, FmuSource, Scenario};
use fmi2_model::ModelDescription;

/// The dimension suffixes and the element indices (1-based) they stand for.
const DIMENSIONS: [(&str, char); 3] = [("_x", '1'), ("_y", '2'), ("_z", '3')];

/// The element name of the study name `name`: `pos[1]` for `pos_x`; `None` without a
/// dimension suffix.
pub(crate) fn element_form(name: &str) -> Option<String> {
    DIMENSIONS.iter().find_map(|(suffix, k)| {
        name.strip_suffix(suffix)
            .filter(|base| !base.is_empty())
            .map(|base| format!("{base}[{k}]"))
    })
}

/// The study name of a variable or column name: `pos_x` for `pos[1]`, `uav1.pos_z` for
/// `uav1.pos[3]`; any other name unchanged.
pub(crate) fn study_form(name: &str) -> Cow<'_, str> {
    let Some(base) = name.strip_suffix(']') else {
        return Cow::Borrowed(name);
    };
    let Some((base, k)) = base.rsplit_once('[') else {
        return Cow::Borrowed(name);
    };
    match DIMENSIONS.iter().find(|(_, c)| k.len() == 1 && k.starts_with(*c)) {
        Some((suffix, _)) if !base.is_empty() => Cow::Owned(format!("{base}{suffix}")),
        _ => Cow::Borrowed(name),
    }
}

/// The name `md` declares for the study's `name`: `name` itself, else its element form;
/// `None` when it declares neither.
pub(crate) fn declared<'a>(md: &ModelDescription, name: &'a str) -> Option<Cow<'a, str>> {
    if md.variable(name).is_some() {
        return Some(Cow::Borrowed(name));
    }
    element_form(name)
        .filter(|e| md.variable(e).is_some())
        .map(Cow::Owned)
}

/// The scenario with the variables of its builtin instances in the names their FMUs
/// declare (see the module documentation), read from the loaded descriptions `models`;
/// `None` when nothing needs renaming.
pub(crate) fn adapt(sc: &Scenario, models: &[&ModelDescription]) -> Result<Option<Scenario>> {
    let builtin: Vec<bool> = sc
        .instances
        .iter()
        .map(|i| matches!(sc.fmu_source(&i.fmu), Ok(FmuSource::Builtin(_))))
        .collect();
    if !builtin.contains(&true) {
        return Ok(None);
    }
    Ok(rename(sc, |k, var| {
        if !builtin[k] || models[k].variable(var).is_some() {
            return None;
        }
        // FMI 2.0 names on FMI 3.0 builtins, or the elements of an FMI 3.0 run's effective
        // scenario on FMI 2.0 builtins
        let other = element_form(var).or_else(|| Some(study_form(var).into_owned()).filter(|s| s != var));
        other.filter(|e| models[k].variable(e).is_some())
    }))
}

/// Whether the scenario names an array element anywhere (`pos[1]`): only then can a run of
/// the FMI 2.0 builtins need [`adapt`].
pub(crate) fn names_elements(sc: &Scenario) -> bool {
    let element = |s: &str| s.ends_with(']');
    sc.connections.iter().any(|c| c.contains("] ->") || element(c))
        || sc.record.variables.iter().any(|r| element(r))
        || sc.instances.iter().any(|i| i.start.keys().any(|k| element(k)))
        || sc
            .checks
            .iter()
            .any(|c| c.variable.as_deref().is_some_and(element))
}

/// [`adapt`] before the FMUs are packed, from the variable tables of the FMI 3.0 builtins
/// (`fmi3_slave::arrays`), for a campaign worker that swaps `builtin:` for files of its own.
pub(crate) fn adapt_builtins(sc: &Scenario) -> Result<Option<Scenario>> {
    use fmi3_slave::arrays::Arrays3;
    let (uav, _) = fmu_uav::describe();
    let (ugv, _) = fmu_ugv::describe();
    let (network, _) = fmu_network::describe(&crate::study::network_config(sc))
        .map_err(|e| anyhow::anyhow!("network graph: {e}"))?;
    let tables: Vec<(&str, &fmi2_slave::VarTable, Arrays3)> =
        [("uav", &uav), ("ugv", &ugv), ("network", &network)]
            .into_iter()
            .map(|(b, d)| (b, &d.vars, Arrays3::of(&d.vars)))
            .collect();
    let of_instance: Vec<Option<usize>> = sc
        .instances
        .iter()
        .map(|i| match sc.fmu_source(&i.fmu) {
            Ok(FmuSource::Builtin(b)) => tables.iter().position(|(name, _, _)| *name == b),
            _ => None,
        })
        .collect();
    Ok(rename(sc, |k, var| {
        let (_, table, arrays) = &tables[of_instance[k]?];
        arrays.name3(table, var).filter(|e| e != var)
    }))
}

/// The scenario with each variable `var` of instance `k` that `renamed(k, var)` names
/// otherwise renamed: in the connections, start values, recorded variables and checks.
fn rename(sc: &Scenario, renamed: impl Fn(usize, &str) -> Option<String>) -> Option<Scenario> {
    let by_name = sc.instance_indices();
    let index = |inst: &str| by_name.get(inst).copied();
    let rename = |k: usize, var: &str| renamed(k, var);
    let reference = |r: &str| -> Option<String> {
        let (inst, var) = r.split_once('.')?;
        rename(index(inst)?, var).map(|v| format!("{inst}.{v}"))
    };
    let mut out = sc.clone();
    let mut changed = false;
    for c in &mut out.connections {
        let Some(spec) = parse_connection(c) else { continue };
        let from = index(&spec.from_instance).and_then(|k| rename(k, &spec.from_variable));
        let to = index(&spec.to_instance).and_then(|k| rename(k, &spec.to_variable));
        if from.is_none() && to.is_none() {
            continue;
        }
        *c = format!(
            "{}.{} -> {}.{}",
            spec.from_instance,
            from.as_deref().unwrap_or(&spec.from_variable),
            spec.to_instance,
            to.as_deref().unwrap_or(&spec.to_variable),
        );
        changed = true;
    }
    for (k, inst) in out.instances.iter_mut().enumerate() {
        let renamed: Vec<(String, String)> = inst
            .start
            .keys()
            .filter_map(|var| rename(k, var).map(|e| (var.clone(), e)))
            .collect();
        for (var, e) in renamed {
            let value = inst.start.remove(&var).expect("a key just listed");
            inst.start.insert(e, value);
            changed = true;
        }
    }
    for r in &mut out.record.variables {
        if let Some(e) = reference(r) {
            *r = e;
            changed = true;
        }
    }
    for check in &mut out.checks {
        if let Some(e) = check.variable.as_deref().and_then(reference) {
            check.variable = Some(e);
            changed = true;
        }
    }
    changed.then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use cosim::scenario::Origin;

    /// A description whose variables are `names` (Real outputs), in fmi2-model's terms, as
    /// cosim's view of an FMI 3.0 FMU gives them.
    fn model(names: &[&str]) -> ModelDescription {
        let vars: String = names
            .iter()
            .enumerate()
            .map(|(k, n)| {
                format!(
                    "<ScalarVariable name=\"{n}\" valueReference=\"{k}\" causality=\"output\" variability=\"continuous\" initial=\"calculated\"><Real/></ScalarVariable>"
                )
            })
            .collect();
        let outputs: String = (1..=names.len())
            .map(|k| format!("<Unknown index=\"{k}\"/>"))
            .collect();
        fmi2_model::parse(&format!(
            "<?xml version=\"1.0\"?><fmiModelDescription fmiVersion=\"2.0\" modelName=\"m\" guid=\"g\">\
             <CoSimulation modelIdentifier=\"m\"/><ModelVariables>{vars}</ModelVariables>\
             <ModelStructure><Outputs>{outputs}</Outputs></ModelStructure></fmiModelDescription>"
        ))
        .unwrap()
    }

    fn scenario(text: &str) -> Scenario {
        let origin = Origin {
            name: "x.toml".into(),
            dir: ".".into(),
            stem: "x".into(),
            text: None,
        };
        Scenario::from_toml_str_with(text, origin, crate::study::resolver()).unwrap()
    }

    #[test]
    fn a_builtin_instance_that_declares_only_the_element_gets_its_fmi2_names_renamed() {
        let sc = scenario(
            r#"
            connections = ["net.leader_p_x -> a.pos_x", "net.leader_p[2] -> a.pos[2]", "net.w -> b.pos_x"]
            fmus = { net = "builtin:network", u = "builtin:uav", f = "foreign.fmu" }
            [experiment]
            stop = 1.0
            step = 0.5
            [record]
            variables = ["a.pos_z", "b.pos_x", "net.w"]
            [[instances]]
            name = "net"
            fmu = "net"
            [[instances]]
            name = "a"
            fmu = "u"
            start = { pos_y = 2.0, law = 1 }
            [[instances]]
            name = "b"
            fmu = "f"
            "#,
        );
        let (net, a, b) = (
            model(&["leader_p[1]", "leader_p[2]", "w"]),
            model(&["pos[1]", "pos[2]", "pos[3]", "law"]),
            model(&["pos[1]"]),
        );
        let out = adapt(&sc, &[&net, &a, &b]).unwrap().expect("names to rename");
        assert_eq!(
            out.connections,
            [
                "net.leader_p[1] -> a.pos[1]",
                "net.leader_p[2] -> a.pos[2]",
                "net.w -> b.pos_x" // not a builtin: run as written
            ]
        );
        assert_eq!(out.record.variables, ["a.pos[3]", "b.pos_x", "net.w"]);
        let starts: Vec<&str> = out.instances[1].start.keys().map(String::as_str).collect();
        assert_eq!(starts, ["law", "pos[2]"]);
        // a scenario already in the declared names is run as it is
        assert!(adapt(&out, &[&net, &a, &b]).unwrap().is_none());
    }

    #[test]
    fn the_builtin_tables_rename_the_papers_fmi2_names_to_the_fmi3_elements() {
        let sc = crate::study::paper().unwrap();
        let out = adapt_builtins(&sc).unwrap().expect("names to rename");
        assert_eq!(out.connections[0], "network.a1_xi_p[1] -> uav1.xi_p[1]");
        assert!(
            out.connections
                .iter()
                .all(|c| !c.contains("_x ") && !c.ends_with("_x")),
            "{:?}",
            out.connections
        );
        let ugv = out
            .connections
            .iter()
            .find(|c| c.contains("-> ugv6.xi_p"))
            .unwrap();
        assert_eq!(ugv, "network.a6_xi_p[1] -> ugv6.xi_p[1]");
        assert!(out.connections.len() == sc.connections.len());
        assert!(adapt_builtins(&out).unwrap().is_none(), "FMI 3.0 names are kept");
    }

    #[test]
    fn dimension_suffixes_and_element_indices_translate_both_ways() {
        assert_eq!(element_form("pos_x").as_deref(), Some("pos[1]"));
        assert_eq!(element_form("a12_xi_p_z").as_deref(), Some("a12_xi_p[3]"));
        assert_eq!(element_form("w_1_2"), None);
        assert_eq!(element_form("_x"), None);
        assert_eq!(study_form("uav1.pos[1]"), "uav1.pos_x");
        assert_eq!(study_form("network.a12_xi_p[3]"), "network.a12_xi_p_z");
        for kept in ["uav1.pos_x", "u[4]", "A[1,2]", "[1]", "x[12]"] {
            assert_eq!(study_form(kept), kept);
        }
        for name in ["pos_x", "leader_a_y", "a3_zeta_v_z"] {
            assert_eq!(study_form(&element_form(name).unwrap()), name);
        }
    }
}
