//! The FMI 3.0 modelDescription.xml, written from the same [`ModelDescription`] as the
//! FMI 2.0 one: its variable table, and the header (name, description, version,
//! capabilities, default experiment) read back from its FMI 2.0 modelDescription.xml,
//! the one place `fmi2-slave` states them. The mapping (docs/fmi-notes.md#fmi-30):
//!
//! - Real → `<Float64>`, Integer → `<Int32>`, Boolean → `<Boolean>`, String → `<String>`
//!   with its start as a `<Start value="…"/>` child; value references unchanged;
//! - `instantiationToken` is the FMI 2.0 GUID, which `fmi3InstantiateCoSimulation` checks;
//! - the independent variable `time` (FMI 3.0 requires one) is a `<Float64>` with
//!   causality `independent` and value reference [`ModelDescription::time_vr`];
//! - `<Output>` for each output with the FMI 2.0 dependencies (value references in FMI
//!   3.0, indices in FMI 2.0: with value reference = index they are the same numbers),
//!   `<InitialUnknown>` for the outputs with initial approx/calculated and the calculated
//!   parameters, without a dependency list.
//!
//! Written directly here (the `fmi3-model` crate, the FMI 3.0 types, writer and validator
//! another branch builds, is the next home of the spelling); no `generationDateAndTime`,
//! so the same source gives the same bytes.

use std::fmt::Write as _;

use fmi2_model::escape;

use fmi2_slave::{
    Causality, Dependencies, Initial, ModelDescription, Start, VarType, Variability, LOG_CATEGORIES, UNITS,
};

/// The value reference of the independent variable `time` in FMI 3.0: the first one after
/// the table.
pub fn time_vr(d: &ModelDescription) -> u32 {
    u32::try_from(d.vars.len()).expect("a table of fewer than 2^32 variables")
}

/// The FMI 3.0 modelDescription.xml of `d`.
pub fn model_description_xml3(d: &ModelDescription) -> String {
    let md2 = fmi2_model::parse(&d.to_xml()).expect("fmi2-slave writes a well-formed modelDescription.xml");
    let cs = md2.co_simulation.clone().unwrap_or_default();
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{}\" instantiationToken=\"{}\" description=\"{}\" version=\"{}\" generationTool=\"fmi2-slave {}\" variableNamingConvention=\"flat\">",
        escape(&md2.model_name),
        escape(&d.guid),
        escape(md2.description.as_deref().unwrap_or("")),
        escape(md2.version.as_deref().unwrap_or("")),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        x,
        "  <CoSimulation modelIdentifier=\"{}\" canBeInstantiatedOnlyOncePerProcess=\"{}\" canGetAndSetFMUState=\"{}\" canSerializeFMUState=\"{}\" canHandleVariableCommunicationStepSize=\"true\" maxOutputDerivativeOrder=\"0\" providesIntermediateUpdate=\"false\" mightReturnEarlyFromDoStep=\"false\" canReturnEarlyAfterIntermediateUpdate=\"false\" hasEventMode=\"false\"/>",
        escape(&cs.model_identifier),
        cs.can_be_instantiated_only_once_per_process,
        cs.can_get_and_set_fmu_state,
        cs.can_serialize_fmu_state,
    );
    units(&mut x, d);
    x.push_str("  <LogCategories>\n");
    for (name, description) in LOG_CATEGORIES {
        let _ = writeln!(
            x,
            "    <Category name=\"{}\" description=\"{}\"/>",
            escape(*name),
            escape(*description)
        );
    }
    x.push_str("  </LogCategories>\n");
    if let Some(e) = &md2.default_experiment {
        x.push_str("  <DefaultExperiment");
        for (name, v) in [
            ("startTime", e.start_time),
            ("stopTime", e.stop_time),
            ("tolerance", e.tolerance),
            ("stepSize", e.step_size),
        ] {
            if let Some(v) = v {
                let _ = write!(x, " {name}=\"{}\"", real(v));
            }
        }
        x.push_str("/>\n");
    }
    variables(&mut x, d);
    model_structure(&mut x, d);
    x.push_str("</fmiModelDescription>\n");
    x
}

/// An xs:double: Rust's shortest representation that reads back to the same bits, and
/// `INF` / `-INF` / `NaN` as XML Schema spells them (the FMI 2.0 writer does the same).
fn real(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v.is_infinite() {
        if v > 0.0 { "INF" } else { "-INF" }.into()
    } else {
        format!("{v:?}")
    }
}

fn units(x: &mut String, d: &ModelDescription) {
    let mut used: Vec<&str> = d.vars.vars().iter().filter_map(|v| v.unit).collect();
    used.push("s"); // the unit of `time`
    used.sort_unstable();
    used.dedup();
    const BASE: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
    x.push_str("  <UnitDefinitions>\n");
    for u in used {
        match UNITS.iter().find(|(n, _, _)| *n == u) {
            Some((_, exponents, factor)) => {
                let _ = write!(x, "    <Unit name=\"{}\">\n      <BaseUnit", escape(u));
                for (n, e) in BASE.iter().zip(exponents) {
                    if *e != 0 {
                        let _ = write!(x, " {n}=\"{e}\"");
                    }
                }
                if *factor != 1.0 {
                    let _ = write!(x, " factor=\"{}\"", real(*factor));
                }
                x.push_str("/>\n    </Unit>\n");
            }
            None => {
                let _ = writeln!(x, "    <Unit name=\"{}\"/>", escape(u));
            }
        }
    }
    x.push_str("  </UnitDefinitions>\n");
}

/// The FMI 3.0 element name of a variable of base type `ty`.
fn element(ty: VarType) -> &'static str {
    crate::ffi3::fmi3_type_name(ty)
}

fn variables(x: &mut String, d: &ModelDescription) {
    x.push_str("  <ModelVariables>\n");
    let _ = writeln!(
        x,
        "    <Float64 name=\"time\" valueReference=\"{}\" description=\"Simulation time\" causality=\"independent\" variability=\"continuous\" unit=\"s\"/>",
        time_vr(d)
    );
    for (vr, v) in d.vars.vars().iter().enumerate() {
        let el = element(v.ty);
        let _ = write!(
            x,
            "    <{el} name=\"{}\" valueReference=\"{vr}\"",
            escape(&v.name)
        );
        if !v.description.is_empty() {
            let _ = write!(x, " description=\"{}\"", escape(&v.description));
        }
        let _ = write!(
            x,
            " causality=\"{}\" variability=\"{}\"",
            v.causality.xml_name(),
            v.variability.xml_name()
        );
        if let Some(i) = v.initial {
            let _ = write!(x, " initial=\"{}\"", i.xml_name());
        }
        if v.ty == VarType::Real {
            if let Some(u) = v.unit {
                let _ = write!(x, " unit=\"{}\"", escape(u));
            }
        }
        match v.ty {
            VarType::Real => {
                if let Some(m) = v.min {
                    let _ = write!(x, " min=\"{}\"", real(m));
                }
                if let Some(m) = v.max {
                    let _ = write!(x, " max=\"{}\"", real(m));
                }
            }
            VarType::Integer | VarType::Enumeration => {
                if let Some(m) = v.min {
                    let _ = write!(x, " min=\"{}\"", m as i64);
                }
                if let Some(m) = v.max {
                    let _ = write!(x, " max=\"{}\"", m as i64);
                }
            }
            VarType::Boolean | VarType::String => {}
        }
        match &v.start {
            Some(Start::Real(s)) => {
                let _ = write!(x, " start=\"{}\"", real(*s));
            }
            Some(Start::Integer(s)) => {
                let _ = write!(x, " start=\"{s}\"");
            }
            Some(Start::Boolean(s)) => {
                let _ = write!(x, " start=\"{s}\"");
            }
            Some(Start::String(s)) => {
                let _ = write!(x, ">\n      <Start value=\"{}\"/>\n    </{el}>\n", escape(s));
                continue;
            }
            _ => {}
        }
        x.push_str("/>\n");
    }
    x.push_str("  </ModelVariables>\n");
}

fn model_structure(x: &mut String, d: &ModelDescription) {
    let vars = d.vars.vars();
    x.push_str("  <ModelStructure>\n");
    for (vr, v) in vars.iter().enumerate() {
        if v.causality != Causality::Output {
            continue;
        }
        match &v.dependencies {
            Dependencies::All => {
                let _ = writeln!(x, "    <Output valueReference=\"{vr}\"/>");
            }
            Dependencies::None => {
                let _ = writeln!(x, "    <Output valueReference=\"{vr}\" dependencies=\"\"/>");
            }
            Dependencies::Inputs(list) => {
                let deps: Vec<String> = list.iter().map(|i| i.to_string()).collect();
                let _ = writeln!(
                    x,
                    "    <Output valueReference=\"{vr}\" dependencies=\"{}\"/>",
                    deps.join(" ")
                );
            }
        }
    }
    for vr in initial_unknowns(d) {
        let _ = writeln!(x, "    <InitialUnknown valueReference=\"{vr}\"/>");
    }
    x.push_str("  </ModelStructure>\n");
}

/// The outputs with initial approx or calculated and the calculated parameters (FMI 3.0
/// §2.4.8: the model has no continuous states), in value-reference order.
fn initial_unknowns(d: &ModelDescription) -> Vec<usize> {
    d.vars
        .vars()
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            let initial = v.initial.or(match (v.causality, v.variability) {
                (Causality::Output, Variability::Constant) => Some(Initial::Exact),
                (Causality::Output, _) | (Causality::CalculatedParameter, _) => Some(Initial::Calculated),
                _ => None,
            });
            (v.causality == Causality::Output
                && matches!(initial, Some(Initial::Approx | Initial::Calculated)))
                || v.causality == Causality::CalculatedParameter
        })
        .map(|(i, _)| i)
        .collect()
}
