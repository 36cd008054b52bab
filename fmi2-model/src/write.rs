//! Writing a [`ModelDescription`] as modelDescription.xml, in the schema's element and
//! attribute order, indented by two spaces.
//!
//! What is written is what the description holds: optional attributes only when set,
//! `causality` and `variability` always (explicit is never wrong, and spares the reader the
//! defaults), a variable's `unit`/`min`/`max` only where the variable itself gives them when
//! the description was read from a file (the rest comes from its declared type). The
//! exporter (`fmi2-slave`) builds its description in code and writes it with this; a
//! description read with [`crate::parse`] and written again says the same thing, except for
//! `dependenciesKind`, `quantity`, `nominal` and the other attributes the model does not
//! keep.

use crate::types::{
    BaseUnit, ModelDescription, OutputDependency, SimpleType, Value, VarType, VariableSource,
};
use crate::xml_out::{boolean, push, Attrs, XmlWriter};
use crate::xs::format_xs_double;

/// A bound of an Integer or Enumeration is an xs:int, of a Real an xs:double.
fn bound(ty: VarType, x: f64) -> String {
    if ty.is_integer_like() {
        (x as i64).to_string()
    } else {
        format_xs_double(x)
    }
}

/// The complete modelDescription.xml.
pub fn write(md: &ModelDescription) -> String {
    let mut w = XmlWriter::new();
    let mut root: Attrs = vec![
        ("fmiVersion", md.fmi_version.clone()),
        ("modelName", md.model_name.clone()),
        ("guid", md.guid.clone()),
    ];
    push(&mut root, "description", md.description.clone());
    push(&mut root, "author", md.author.clone());
    push(&mut root, "version", md.version.clone());
    push(&mut root, "copyright", md.copyright.clone());
    push(&mut root, "license", md.license.clone());
    push(&mut root, "generationTool", md.generation_tool.clone());
    push(
        &mut root,
        "generationDateAndTime",
        md.generation_date_and_time.clone(),
    );
    push(
        &mut root,
        "variableNamingConvention",
        md.variable_naming_convention.clone(),
    );
    push(
        &mut root,
        "numberOfEventIndicators",
        md.number_of_event_indicators.map(|n| n.to_string()),
    );
    w.open("fmiModelDescription", &root);
    interfaces(&mut w, md);
    unit_definitions(&mut w, md);
    type_definitions(&mut w, &md.type_definitions);
    if !md.log_categories.is_empty() {
        w.open("LogCategories", &[]);
        for c in &md.log_categories {
            let mut a = vec![("name", c.name.clone())];
            push(&mut a, "description", c.description.clone());
            w.empty("Category", &a);
        }
        w.close("LogCategories");
    }
    if let Some(d) = &md.default_experiment {
        let mut a = vec![];
        push(&mut a, "startTime", d.start_time.map(format_xs_double));
        push(&mut a, "stopTime", d.stop_time.map(format_xs_double));
        push(&mut a, "tolerance", d.tolerance.map(format_xs_double));
        push(&mut a, "stepSize", d.step_size.map(format_xs_double));
        w.empty("DefaultExperiment", &a);
    }
    model_variables(&mut w, md);
    w.open("ModelStructure", &[]);
    for (name, list) in [
        ("Outputs", &md.outputs),
        ("Derivatives", &md.derivatives),
        ("InitialUnknowns", &md.initial_unknowns),
    ] {
        unknowns(&mut w, name, list);
    }
    w.close("ModelStructure");
    w.close("fmiModelDescription");
    w.finish()
}

fn interfaces(w: &mut XmlWriter, md: &ModelDescription) {
    if let Some(id) = &md.model_exchange {
        w.empty("ModelExchange", &[("modelIdentifier", id.clone())]);
    }
    if let Some(cs) = &md.co_simulation {
        w.empty(
            "CoSimulation",
            &[
                ("modelIdentifier", cs.model_identifier.clone()),
                ("needsExecutionTool", boolean(cs.needs_execution_tool)),
                (
                    "canHandleVariableCommunicationStepSize",
                    boolean(cs.can_handle_variable_communication_step_size),
                ),
                ("canInterpolateInputs", boolean(cs.can_interpolate_inputs)),
                (
                    "maxOutputDerivativeOrder",
                    cs.max_output_derivative_order.to_string(),
                ),
                ("canRunAsynchronuously", boolean(cs.can_run_asynchronuously)),
                (
                    "canBeInstantiatedOnlyOncePerProcess",
                    boolean(cs.can_be_instantiated_only_once_per_process),
                ),
                (
                    "canNotUseMemoryManagementFunctions",
                    boolean(cs.can_not_use_memory_management_functions),
                ),
                ("canGetAndSetFMUstate", boolean(cs.can_get_and_set_fmu_state)),
                ("canSerializeFMUstate", boolean(cs.can_serialize_fmu_state)),
                (
                    "providesDirectionalDerivative",
                    boolean(cs.provides_directional_derivative),
                ),
            ],
        );
    }
}

fn unit_definitions(w: &mut XmlWriter, md: &ModelDescription) {
    if md.units.is_empty() {
        return;
    }
    w.open("UnitDefinitions", &[]);
    for u in &md.units {
        w.open("Unit", &[("name", u.name.clone())]);
        if let Some(b) = &u.base_unit {
            // exponents of 0, factor 1 and offset 0 are the defaults, left out
            let mut a: Attrs = BaseUnit::EXPONENT_NAMES
                .iter()
                .zip(&b.exponents)
                .filter(|(_, e)| **e != 0)
                .map(|(n, e)| (*n, e.to_string()))
                .collect();
            push(
                &mut a,
                "factor",
                (b.factor != 1.0).then(|| format_xs_double(b.factor)),
            );
            push(
                &mut a,
                "offset",
                (b.offset != 0.0).then(|| format_xs_double(b.offset)),
            );
            w.empty("BaseUnit", &a);
        }
        for d in &u.display_units {
            let mut a = vec![("name", d.name.clone())];
            push(
                &mut a,
                "factor",
                (d.factor != 1.0).then(|| format_xs_double(d.factor)),
            );
            push(
                &mut a,
                "offset",
                (d.offset != 0.0).then(|| format_xs_double(d.offset)),
            );
            w.empty("DisplayUnit", &a);
        }
        w.close("Unit");
    }
    w.close("UnitDefinitions");
}

fn type_definitions(w: &mut XmlWriter, types: &[SimpleType]) {
    if types.is_empty() {
        return;
    }
    w.open("TypeDefinitions", &[]);
    for t in types {
        let mut a = vec![("name", t.name.clone())];
        push(&mut a, "description", t.description.clone());
        w.open("SimpleType", &a);
        let mut ta = vec![];
        push(&mut ta, "quantity", t.quantity.clone());
        match t.ty {
            VarType::Real => {
                push(&mut ta, "unit", t.unit.clone());
                push(&mut ta, "displayUnit", t.display_unit.clone());
                push(&mut ta, "min", t.min.map(|x| bound(t.ty, x)));
                push(&mut ta, "max", t.max.map(|x| bound(t.ty, x)));
            }
            VarType::Integer => {
                push(&mut ta, "min", t.min.map(|x| bound(t.ty, x)));
                push(&mut ta, "max", t.max.map(|x| bound(t.ty, x)));
            }
            VarType::Boolean | VarType::String | VarType::Enumeration => {}
        }
        if t.ty == VarType::Enumeration {
            w.open("Enumeration", &ta);
            for i in &t.items {
                let mut ia = vec![("name", i.name.clone()), ("value", i.value.to_string())];
                push(&mut ia, "description", i.description.clone());
                w.empty("Item", &ia);
            }
            w.close("Enumeration");
        } else {
            w.empty(t.ty.xml_name(), &ta);
        }
        w.close("SimpleType");
    }
    w.close("TypeDefinitions");
}

fn model_variables(w: &mut XmlWriter, md: &ModelDescription) {
    w.open("ModelVariables", &[]);
    for (i, v) in md.variables.iter().enumerate() {
        let assumed;
        let src = match md.source.variables.get(i) {
            Some(s) => s,
            None => {
                assumed = VariableSource::assumed(v);
                &assumed
            }
        };
        let mut a = vec![("name", v.name.clone()), ("valueReference", v.vr.to_string())];
        push(&mut a, "description", v.description.clone());
        a.push(("causality", v.causality.xml_name().to_owned()));
        a.push(("variability", v.variability.xml_name().to_owned()));
        push(&mut a, "initial", v.initial.map(|x| x.xml_name().to_owned()));
        w.open("ScalarVariable", &a);
        let mut ta = vec![];
        push(&mut ta, "declaredType", v.declared_type.clone());
        if v.ty == VarType::Real {
            push(&mut ta, "unit", v.unit.clone().filter(|_| src.unit_given));
            push(&mut ta, "displayUnit", src.display_unit.clone());
        }
        if matches!(v.ty, VarType::Real | VarType::Integer | VarType::Enumeration) {
            push(
                &mut ta,
                "min",
                v.min.filter(|_| src.min_given).map(|x| bound(v.ty, x)),
            );
            push(
                &mut ta,
                "max",
                v.max.filter(|_| src.max_given).map(|x| bound(v.ty, x)),
            );
        }
        push(
            &mut ta,
            "start",
            v.start.as_ref().map(|s| match s {
                Value::Real(x) => format_xs_double(*x),
                Value::Integer(x) => x.to_string(),
                Value::Boolean(x) => boolean(*x),
                Value::String(x) => x.clone(),
            }),
        );
        push(&mut ta, "derivative", src.derivative.map(|d| d.to_string()));
        w.empty(v.ty.xml_name(), &ta);
        w.close("ScalarVariable");
    }
    w.close("ModelVariables");
}

/// One ModelStructure list, left out when empty (the schema wants at least one entry).
fn unknowns(w: &mut XmlWriter, name: &str, list: &[OutputDependency]) {
    if list.is_empty() {
        return;
    }
    w.open(name, &[]);
    for u in list {
        let mut a = vec![("index", (u.variable + 1).to_string())];
        push(
            &mut a,
            "dependencies",
            u.dependencies.as_ref().map(|d| {
                d.iter()
                    .map(|j| (j + 1).to_string())
                    .collect::<Vec<_>>()
                    .join(" ")
            }),
        );
        w.empty("Unknown", &a);
    }
    w.close(name);
}
