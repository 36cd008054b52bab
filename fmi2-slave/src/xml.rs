//! modelDescription.xml, written from the variable table the instance itself uses.
//!
//! No `generationDateAndTime`: the attribute is optional and leaving it out keeps the
//! archive byte-identical across builds of the same source.

use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::Writer;

use crate::variables::{Causality, Dependencies, Initial, Start, VarType, UNITS};
use crate::{ModelDescription, LOG_CATEGORIES};

fn num(x: f64) -> String {
    if x.is_infinite() {
        if x > 0.0 {
            "INF".into()
        } else {
            "-INF".into()
        }
    } else {
        format!("{x:?}")
    }
}

struct W(Writer<Vec<u8>>);

impl W {
    fn open(&mut self, name: &str, attrs: &[(&str, String)], empty: bool) {
        let mut e = BytesStart::new(name);
        for (k, v) in attrs {
            e.push_attribute((*k, v.as_str()));
        }
        let ev = if empty { Event::Empty(e) } else { Event::Start(e) };
        self.0.write_event(ev).expect("writing to a Vec cannot fail");
    }

    fn close(&mut self, name: &str) {
        self.0
            .write_event(Event::End(BytesEnd::new(name)))
            .expect("writing to a Vec cannot fail");
    }
}

fn s(x: &str) -> String {
    x.to_owned()
}

/// The complete modelDescription.xml.
pub fn model_description_xml(d: &ModelDescription) -> String {
    let mut w = W(Writer::new_with_indent(Vec::new(), b' ', 2));
    w.0.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
        .expect("writing to a Vec cannot fail");
    w.open(
        "fmiModelDescription",
        &[
            ("fmiVersion", s("2.0")),
            ("modelName", d.info.model_name.clone()),
            ("guid", d.guid.clone()),
            ("description", d.info.description.clone()),
            ("version", s(d.info.version)),
            (
                "generationTool",
                format!("fmi2-slave {}", env!("CARGO_PKG_VERSION")),
            ),
            ("variableNamingConvention", s("flat")),
            ("numberOfEventIndicators", s("0")),
        ],
        false,
    );
    w.open(
        "CoSimulation",
        &[
            ("modelIdentifier", s(d.info.model_identifier)),
            ("needsExecutionTool", s("false")),
            ("canHandleVariableCommunicationStepSize", s("true")),
            ("canInterpolateInputs", s("false")),
            ("maxOutputDerivativeOrder", s("0")),
            ("canRunAsynchronuously", s("false")),
            ("canBeInstantiatedOnlyOncePerProcess", s("false")),
            ("canNotUseMemoryManagementFunctions", s("true")),
            ("canGetAndSetFMUstate", s("true")),
            ("canSerializeFMUstate", s("true")),
            ("providesDirectionalDerivative", s("false")),
        ],
        true,
    );

    let mut used: Vec<&str> = d.vars.vars().iter().filter_map(|v| v.unit).collect();
    used.sort_unstable();
    used.dedup();
    if !used.is_empty() {
        w.open("UnitDefinitions", &[], false);
        for u in used {
            w.open("Unit", &[("name", s(u))], false);
            if let Some((_, exps, factor)) = UNITS.iter().find(|(n, _, _)| *n == u) {
                let names = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
                let mut attrs: Vec<(&str, String)> = names
                    .iter()
                    .zip(exps)
                    .filter(|(_, e)| **e != 0)
                    .map(|(n, e)| (*n, e.to_string()))
                    .collect();
                if *factor != 1.0 {
                    attrs.push(("factor", num(*factor)));
                }
                w.open("BaseUnit", &attrs, true);
            }
            w.close("Unit");
        }
        w.close("UnitDefinitions");
    }

    w.open("LogCategories", &[], false);
    for (name, desc) in LOG_CATEGORIES {
        w.open("Category", &[("name", s(name)), ("description", s(desc))], true);
    }
    w.close("LogCategories");

    if let Some((start, stop, step)) = d.default_experiment {
        w.open(
            "DefaultExperiment",
            &[
                ("startTime", num(start)),
                ("stopTime", num(stop)),
                ("stepSize", num(step)),
            ],
            true,
        );
    }

    w.open("ModelVariables", &[], false);
    for (vr, v) in d.vars.vars().iter().enumerate() {
        let mut attrs = vec![("name", v.name.clone()), ("valueReference", vr.to_string())];
        if !v.description.is_empty() {
            attrs.push(("description", v.description.clone()));
        }
        attrs.push(("causality", s(v.causality.xml_name())));
        attrs.push(("variability", s(v.variability.xml_name())));
        if let Some(i) = v.initial {
            attrs.push(("initial", s(i.xml_name())));
        }
        w.open("ScalarVariable", &attrs, false);
        let mut ta: Vec<(&str, String)> = Vec::new();
        if let Some(u) = v.unit {
            ta.push(("unit", s(u)));
        }
        if v.ty == VarType::Real || v.ty == VarType::Integer {
            if let Some(m) = v.min {
                ta.push((
                    "min",
                    if v.ty == VarType::Integer {
                        (m as i64).to_string()
                    } else {
                        num(m)
                    },
                ));
            }
            if let Some(m) = v.max {
                ta.push((
                    "max",
                    if v.ty == VarType::Integer {
                        (m as i64).to_string()
                    } else {
                        num(m)
                    },
                ));
            }
        }
        match &v.start {
            Some(Start::Real(x)) => ta.push(("start", num(*x))),
            Some(Start::Integer(x)) => ta.push(("start", x.to_string())),
            Some(Start::Boolean(x)) => ta.push(("start", x.to_string())),
            Some(Start::String(x)) => ta.push(("start", x.clone())),
            None => {}
        }
        w.open(v.ty.xml_name(), &ta, true);
        w.close("ScalarVariable");
    }
    w.close("ModelVariables");

    w.open("ModelStructure", &[], false);
    let outputs: Vec<usize> = d
        .vars
        .vars()
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| i)
        .collect();
    if !outputs.is_empty() {
        w.open("Outputs", &[], false);
        for &i in &outputs {
            let mut attrs = vec![("index", (i + 1).to_string())];
            match &d.vars.vars()[i].dependencies {
                Dependencies::None => attrs.push(("dependencies", String::new())),
                Dependencies::All => {}
                Dependencies::Inputs(list) => {
                    let idx: Vec<String> = list.iter().map(|vr| (vr + 1).to_string()).collect();
                    attrs.push(("dependencies", idx.join(" ")));
                }
            }
            w.open("Unknown", &attrs, true);
        }
        w.close("Outputs");
    }
    // Outputs with initial="calculated"/"approx" and calculated parameters; their initial
    // values depend on the parameters, so no dependency list is claimed.
    let initial: Vec<usize> = d
        .vars
        .vars()
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            (v.causality == Causality::Output
                && matches!(v.initial, Some(Initial::Calculated | Initial::Approx) | None))
                || v.causality == Causality::CalculatedParameter
        })
        .map(|(i, _)| i)
        .collect();
    if !initial.is_empty() {
        w.open("InitialUnknowns", &[], false);
        for i in initial {
            w.open("Unknown", &[("index", (i + 1).to_string())], true);
        }
        w.close("InitialUnknowns");
    }
    w.close("ModelStructure");
    w.close("fmiModelDescription");
    let mut out = String::from_utf8(w.0.into_inner()).expect("quick-xml writes UTF-8");
    out.push('\n');
    out
}
