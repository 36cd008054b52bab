//! modelDescription.xml, written from the variable table the instance itself uses.
//!
//! This module says what an FMU of this layer declares (its capabilities, units, log
//! categories, ModelStructure); fmi2-model's writer, the counterpart of the importer's
//! parser, says how that is spelled in XML.
//!
//! No `generationDateAndTime`: the attribute is optional and leaving it out keeps the
//! archive byte-identical across builds of the same source.

use crate::variables::{Causality, Dependencies, UNITS};
use crate::{ModelDescription, LOG_CATEGORIES};

/// The complete modelDescription.xml.
pub(crate) fn model_description_xml(d: &ModelDescription) -> String {
    fmi2_model::write(&model(d))
}

/// The description in fmi2-model's terms.
fn model(d: &ModelDescription) -> fmi2_model::ModelDescription {
    let vars = d.vars.vars();
    // Not a struct literal: the description keeps private parts (a name index, what a
    // parser read), so it is built field by field.
    let mut md = fmi2_model::ModelDescription::default();
    md.fmi_version = "2.0".into();
    md.model_name = d.info.model_name.clone();
    md.guid = d.guid.clone();
    md.description = Some(d.info.description.clone());
    md.version = Some(d.info.version.into());
    md.generation_tool = Some(format!("fmi2-slave {}", env!("CARGO_PKG_VERSION")));
    md.variable_naming_convention = Some("flat".into());
    md.number_of_event_indicators = Some(0);
    md.co_simulation = Some(fmi2_model::CoSimulation {
        model_identifier: d.info.model_identifier.into(),
        needs_execution_tool: false,
        can_handle_variable_communication_step_size: true,
        can_interpolate_inputs: false,
        max_output_derivative_order: 0,
        can_run_asynchronuously: false,
        can_be_instantiated_only_once_per_process: d.only_once_per_process,
        // the instance allocates with Rust's allocator, never through the callbacks
        can_not_use_memory_management_functions: true,
        can_get_and_set_fmu_state: d.can_get_and_set_state,
        can_serialize_fmu_state: d.can_serialize_state,
        provides_directional_derivative: false,
    });
    md.default_experiment = d
        .default_experiment
        .map(|(start, stop, step)| fmi2_model::DefaultExperiment {
            start_time: Some(start),
            stop_time: Some(stop),
            tolerance: None,
            step_size: Some(step),
        });
    md.units = units(d);
    md.log_categories = LOG_CATEGORIES
        .iter()
        .map(|(name, description)| fmi2_model::LogCategory {
            name: (*name).into(),
            description: Some((*description).into()),
            line: 0,
        })
        .collect();
    md.variables = vars
        .iter()
        .enumerate()
        .map(|(vr, v)| fmi2_model::Variable {
            name: v.name.clone(),
            vr: u32::try_from(vr).expect("a table of at most 2^32 variables"),
            ty: v.ty,
            causality: v.causality,
            variability: v.variability,
            initial: v.initial,
            start: v.start.clone(),
            unit: v.unit.map(str::to_owned),
            min: v.min,
            max: v.max,
            description: Some(v.description.clone()).filter(|s| !s.is_empty()),
            declared_type: None,
            line: 0,
        })
        .collect();
    // Every output, in table order; a value reference is the variable's position.
    md.outputs = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, v)| fmi2_model::OutputDependency {
            variable: i,
            dependencies: match &v.dependencies {
                Dependencies::None => Some(Vec::new()),
                Dependencies::All => None,
                Dependencies::Inputs(list) => Some(list.clone()),
            },
        })
        .collect();
    // The initial values of the initial unknowns depend on the parameters, so no dependency
    // list is claimed.
    md.initial_unknowns = md
        .expected_initial_unknowns()
        .into_iter()
        .map(|variable| fmi2_model::OutputDependency {
            variable,
            dependencies: None,
        })
        .collect();
    md
}

/// The units the variables use, sorted, with their SI base units from [`UNITS`].
fn units(d: &ModelDescription) -> Vec<fmi2_model::Unit> {
    let mut used: Vec<&str> = d.vars.vars().iter().filter_map(|v| v.unit).collect();
    used.sort_unstable();
    used.dedup();
    used.into_iter()
        .map(|u| fmi2_model::Unit {
            name: u.into(),
            base_unit: UNITS
                .iter()
                .find(|(n, _, _)| *n == u)
                .map(|(_, exponents, factor)| fmi2_model::BaseUnit {
                    exponents: *exponents,
                    factor: *factor,
                    offset: 0.0,
                }),
            display_units: Vec::new(),
            line: 0,
        })
        .collect()
}
