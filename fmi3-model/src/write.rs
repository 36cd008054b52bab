//! Writing a [`ModelDescription`] as an FMI 3.0 modelDescription.xml, in the schema's
//! element order, indented by two spaces.
//!
//! What is written is what the description holds, and nothing depends on anything but the
//! description (no clock, no hash-map order): the same description gives the same bytes,
//! which the exporter relies on for reproducible FMUs. Optional attributes are written only
//! when set; `causality` and `variability` always (explicit is never wrong, and spares the
//! reader FMI 3.0's type-dependent defaults); the interface capability flags always, so that
//! a reader sees at a glance what the FMU does not support. Parsing the output gives the
//! description back (`tests::write`).

use fmi2_model::xml_out::{boolean, push, push_bool, push_display, push_double, Attrs, XmlWriter};

use crate::types::{BaseUnit, ClockAttributes, ModelDescription, TypeDefinition, Unknown, VarType, Variable};
use crate::xs::{format_list, format_value};

/// The complete modelDescription.xml.
pub fn write(md: &ModelDescription) -> String {
    let mut w = XmlWriter::new();
    let mut root: Attrs = vec![
        ("fmiVersion", md.fmi_version.clone()),
        ("modelName", md.model_name.clone()),
        ("instantiationToken", md.instantiation_token.clone()),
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
    push_display(
        &mut root,
        "variableNamingConvention",
        md.variable_naming_convention,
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
        push_double(&mut a, "startTime", d.start_time);
        push_double(&mut a, "stopTime", d.stop_time);
        push_double(&mut a, "tolerance", d.tolerance);
        push_double(&mut a, "stepSize", d.step_size);
        w.empty("DefaultExperiment", &a);
    }
    if md.variables.is_empty() {
        w.empty("ModelVariables", &[]);
    } else {
        w.open("ModelVariables", &[]);
        for v in &md.variables {
            variable(&mut w, v);
        }
        w.close("ModelVariables");
    }
    let ms = &md.model_structure;
    let lists: [(&str, &[Unknown]); 5] = [
        ("Output", &ms.outputs),
        ("ContinuousStateDerivative", &ms.continuous_state_derivatives),
        ("ClockedState", &ms.clocked_states),
        ("InitialUnknown", &ms.initial_unknowns),
        ("EventIndicator", &ms.event_indicators),
    ];
    if lists.iter().all(|(_, l)| l.is_empty()) {
        w.empty("ModelStructure", &[]);
    } else {
        w.open("ModelStructure", &[]);
        for (name, list) in lists {
            for u in list {
                let mut a = vec![("valueReference", u.vr.to_string())];
                push(&mut a, "dependencies", u.dependencies.as_ref().map(|d| join(d)));
                push(
                    &mut a,
                    "dependenciesKind",
                    u.dependencies_kind.as_ref().map(|k| join(k)),
                );
                w.empty(name, &a);
            }
        }
        w.close("ModelStructure");
    }
    w.close("fmiModelDescription");
    w.finish()
}

/// Items separated by single spaces.
fn join<T: ToString>(items: &[T]) -> String {
    items.iter().map(T::to_string).collect::<Vec<_>>().join(" ")
}

/// The attributes the three interface elements share.
#[allow(clippy::too_many_arguments)]
fn common<'a>(
    model_identifier: &str,
    needs_execution_tool: bool,
    can_be_instantiated_only_once_per_process: bool,
    can_get_and_set_fmu_state: bool,
    can_serialize_fmu_state: bool,
    provides_directional_derivatives: bool,
    provides_adjoint_derivatives: bool,
    provides_per_element_dependencies: bool,
) -> Attrs<'a> {
    vec![
        ("modelIdentifier", model_identifier.to_owned()),
        ("needsExecutionTool", boolean(needs_execution_tool)),
        (
            "canBeInstantiatedOnlyOncePerProcess",
            boolean(can_be_instantiated_only_once_per_process),
        ),
        ("canGetAndSetFMUState", boolean(can_get_and_set_fmu_state)),
        ("canSerializeFMUState", boolean(can_serialize_fmu_state)),
        (
            "providesDirectionalDerivatives",
            boolean(provides_directional_derivatives),
        ),
        (
            "providesAdjointDerivatives",
            boolean(provides_adjoint_derivatives),
        ),
        (
            "providesPerElementDependencies",
            boolean(provides_per_element_dependencies),
        ),
    ]
}

fn interfaces(w: &mut XmlWriter, md: &ModelDescription) {
    if let Some(me) = &md.model_exchange {
        let mut a = common(
            &me.model_identifier,
            me.needs_execution_tool,
            me.can_be_instantiated_only_once_per_process,
            me.can_get_and_set_fmu_state,
            me.can_serialize_fmu_state,
            me.provides_directional_derivatives,
            me.provides_adjoint_derivatives,
            me.provides_per_element_dependencies,
        );
        a.push((
            "needsCompletedIntegratorStep",
            boolean(me.needs_completed_integrator_step),
        ));
        a.push((
            "providesEvaluateDiscreteStates",
            boolean(me.provides_evaluate_discrete_states),
        ));
        w.empty("ModelExchange", &a);
    }
    if let Some(cs) = &md.co_simulation {
        let mut a = common(
            &cs.model_identifier,
            cs.needs_execution_tool,
            cs.can_be_instantiated_only_once_per_process,
            cs.can_get_and_set_fmu_state,
            cs.can_serialize_fmu_state,
            cs.provides_directional_derivatives,
            cs.provides_adjoint_derivatives,
            cs.provides_per_element_dependencies,
        );
        a.push((
            "canHandleVariableCommunicationStepSize",
            boolean(cs.can_handle_variable_communication_step_size),
        ));
        push_double(&mut a, "fixedInternalStepSize", cs.fixed_internal_step_size);
        a.push((
            "maxOutputDerivativeOrder",
            cs.max_output_derivative_order.to_string(),
        ));
        a.push((
            "recommendedIntermediateInputSmoothness",
            cs.recommended_intermediate_input_smoothness.to_string(),
        ));
        a.push((
            "providesIntermediateUpdate",
            boolean(cs.provides_intermediate_update),
        ));
        a.push((
            "mightReturnEarlyFromDoStep",
            boolean(cs.might_return_early_from_do_step),
        ));
        a.push((
            "canReturnEarlyAfterIntermediateUpdate",
            boolean(cs.can_return_early_after_intermediate_update),
        ));
        a.push(("hasEventMode", boolean(cs.has_event_mode)));
        a.push((
            "providesEvaluateDiscreteStates",
            boolean(cs.provides_evaluate_discrete_states),
        ));
        w.empty("CoSimulation", &a);
    }
    if let Some(se) = &md.scheduled_execution {
        let a = common(
            &se.model_identifier,
            se.needs_execution_tool,
            se.can_be_instantiated_only_once_per_process,
            se.can_get_and_set_fmu_state,
            se.can_serialize_fmu_state,
            se.provides_directional_derivatives,
            se.provides_adjoint_derivatives,
            se.provides_per_element_dependencies,
        );
        w.empty("ScheduledExecution", &a);
    }
}

fn unit_definitions(w: &mut XmlWriter, md: &ModelDescription) {
    if md.units.is_empty() {
        return;
    }
    w.open("UnitDefinitions", &[]);
    for u in &md.units {
        let a = [("name", u.name.clone())];
        if u.base_unit.is_none() && u.display_units.is_empty() {
            w.empty("Unit", &a);
            continue;
        }
        w.open("Unit", &a);
        if let Some(b) = &u.base_unit {
            // exponents of 0, factor 1 and offset 0 are the defaults, left out
            let mut a: Attrs = BaseUnit::EXPONENT_NAMES
                .iter()
                .zip(&b.exponents)
                .filter(|(_, e)| **e != 0)
                .map(|(n, e)| (*n, e.to_string()))
                .collect();
            push_double(&mut a, "factor", Some(b.factor).filter(|f| *f != 1.0));
            push_double(&mut a, "offset", Some(b.offset).filter(|o| *o != 0.0));
            w.empty("BaseUnit", &a);
        }
        for d in &u.display_units {
            let mut a = vec![("name", d.name.clone())];
            push_double(&mut a, "factor", Some(d.factor).filter(|f| *f != 1.0));
            push_double(&mut a, "offset", Some(d.offset).filter(|o| *o != 0.0));
            push_bool(&mut a, "inverse", Some(true).filter(|_| d.inverse));
            w.empty("DisplayUnit", &a);
        }
        w.close("Unit");
    }
    w.close("UnitDefinitions");
}

fn clock_attributes<'a>(a: &mut Attrs<'a>, c: &ClockAttributes) {
    push_bool(a, "canBeDeactivated", c.can_be_deactivated);
    push_display(a, "priority", c.priority);
    push_display(a, "intervalVariability", c.interval_variability);
    push_double(a, "intervalDecimal", c.interval_decimal);
    push_double(a, "shiftDecimal", c.shift_decimal);
    push_bool(a, "supportsFraction", c.supports_fraction);
    push_display(a, "resolution", c.resolution);
    push_display(a, "intervalCounter", c.interval_counter);
    push_display(a, "shiftCounter", c.shift_counter);
}

fn type_definitions(w: &mut XmlWriter, types: &[TypeDefinition]) {
    if types.is_empty() {
        return;
    }
    w.open("TypeDefinitions", &[]);
    for t in types {
        let mut a = vec![("name", t.name.clone())];
        push(&mut a, "description", t.description.clone());
        if t.ty.has_bounds() {
            push(&mut a, "quantity", t.quantity.clone());
        }
        if t.ty.is_float() {
            push(&mut a, "unit", t.unit.clone());
            push(&mut a, "displayUnit", t.display_unit.clone());
            push_bool(&mut a, "relativeQuantity", t.relative_quantity);
            push_bool(&mut a, "unbounded", t.unbounded);
        }
        if t.ty.has_bounds() {
            push(&mut a, "min", t.min.as_ref().map(|x| format_value(t.ty, x)));
            push(&mut a, "max", t.max.as_ref().map(|x| format_value(t.ty, x)));
        }
        if t.ty.is_float() {
            push_double(&mut a, "nominal", t.nominal);
        }
        match t.ty {
            VarType::Binary => {
                push(&mut a, "mimeType", t.mime_type.clone());
                push_display(&mut a, "maxSize", t.max_size);
            }
            VarType::Clock => clock_attributes(&mut a, &t.clock),
            _ => {}
        }
        let name = t.ty.type_definition_name();
        if t.ty == VarType::Enumeration && !t.items.is_empty() {
            w.open(name, &a);
            for i in &t.items {
                let mut ia = vec![("name", i.name.clone()), ("value", i.value.to_string())];
                push(&mut ia, "description", i.description.clone());
                w.empty("Item", &ia);
            }
            w.close(name);
        } else {
            w.empty(name, &a);
        }
    }
    w.close("TypeDefinitions");
}

fn variable(w: &mut XmlWriter, v: &Variable) {
    let ty = v.ty;
    let mut a = vec![("name", v.name.clone()), ("valueReference", v.vr.to_string())];
    push(&mut a, "description", v.description.clone());
    a.push(("causality", v.causality.xml_name().to_owned()));
    a.push(("variability", v.variability.xml_name().to_owned()));
    push_bool(
        &mut a,
        "canHandleMultipleSetPerTimeInstant",
        v.can_handle_multiple_set_per_time_instant,
    );
    push(
        &mut a,
        "clocks",
        Some(&v.clocks).filter(|c| !c.is_empty()).map(|c| join(c)),
    );
    if ty != VarType::Clock {
        push_bool(&mut a, "intermediateUpdate", v.intermediate_update);
        push_display(&mut a, "previous", v.previous);
    }
    push(&mut a, "declaredType", v.declared_type.clone());
    if ty.has_bounds() {
        push(&mut a, "quantity", v.quantity.clone());
    }
    if ty.is_float() {
        push(&mut a, "unit", v.unit.clone());
        push(&mut a, "displayUnit", v.display_unit.clone());
        push_bool(&mut a, "relativeQuantity", v.relative_quantity);
        push_bool(&mut a, "unbounded", v.unbounded);
    }
    if ty.has_bounds() {
        push(&mut a, "min", v.min.as_ref().map(|x| format_value(ty, x)));
        push(&mut a, "max", v.max.as_ref().map(|x| format_value(ty, x)));
    }
    if ty.is_float() {
        push_double(&mut a, "nominal", v.nominal);
    }
    if ty != VarType::Clock {
        push_display(&mut a, "initial", v.initial);
    }
    if !ty.start_as_elements() && ty != VarType::Clock && !v.start.is_empty() {
        a.push(("start", format_list(ty, &v.start)));
    }
    if ty.is_float() {
        push_display(&mut a, "derivative", v.derivative);
        push_bool(&mut a, "reinit", v.reinit);
    }
    match ty {
        VarType::Binary => {
            push(&mut a, "mimeType", v.mime_type.clone());
            push_display(&mut a, "maxSize", v.max_size);
        }
        VarType::Clock => clock_attributes(&mut a, &v.clock),
        _ => {}
    }
    let starts = if ty.start_as_elements() { &v.start[..] } else { &[] };
    if v.dimensions.is_empty() && starts.is_empty() && v.aliases.is_empty() {
        w.empty(ty.xml_name(), &a);
        return;
    }
    w.open(ty.xml_name(), &a);
    for d in &v.dimensions {
        let mut da = vec![];
        push_display(&mut da, "start", d.start);
        push_display(&mut da, "valueReference", d.value_reference);
        w.empty("Dimension", &da);
    }
    for s in starts {
        w.empty("Start", &[("value", format_value(ty, s))]);
    }
    for al in &v.aliases {
        let mut aa = vec![("name", al.name.clone())];
        push(&mut aa, "description", al.description.clone());
        push(&mut aa, "displayUnit", al.display_unit.clone());
        w.empty("Alias", &aa);
    }
    w.close(ty.xml_name());
}
