//! The crate's tests: reading the samples in `tests/data` (a BouncingBall in the style of the
//! Modelica Reference FMUs, and a model with arrays sized by structural parameters), writing,
//! every validation rule, and the values of the fifteen base types.

mod parse;
mod validate;
mod write;
mod xs;

use crate::{
    Causality, CoSimulation, DefaultExperiment, DependencyKind, Dimension, EnumerationItem, Initial,
    LogCategory, ModelDescription, TypeDefinition, Unit, Unknown, Value, VarType, Variability, Variable,
};

pub(crate) const BOUNCING_BALL: &str = include_str!("../../tests/data/BouncingBall.xml");
pub(crate) const ARRAYS: &str = include_str!("../../tests/data/Arrays.xml");

/// `md` without what only its origin knows (lines, what the parser saw), as text: two
/// descriptions that say the same thing give the same text, and a difference shows as a
/// readable diff.
pub(crate) fn normalized(md: &ModelDescription) -> String {
    let mut md = md.clone();
    md.source = Default::default();
    md.co_simulation.iter_mut().for_each(|c| c.line = 0);
    md.model_exchange.iter_mut().for_each(|c| c.line = 0);
    md.scheduled_execution.iter_mut().for_each(|c| c.line = 0);
    md.units.iter_mut().for_each(|u| u.line = 0);
    md.type_definitions.iter_mut().for_each(|t| t.line = 0);
    md.log_categories.iter_mut().for_each(|c| c.line = 0);
    for v in &mut md.variables {
        v.line = 0;
        v.dimensions.iter_mut().for_each(|d| d.line = 0);
        v.aliases.iter_mut().for_each(|a| a.line = 0);
    }
    let ms = &mut md.model_structure;
    for list in [
        &mut ms.outputs,
        &mut ms.continuous_state_derivatives,
        &mut ms.clocked_states,
        &mut ms.initial_unknowns,
        &mut ms.event_indicators,
    ] {
        list.iter_mut().for_each(|u| u.line = 0);
    }
    format!("{md:#?}")
}

/// A description built in code the way an exporter builds one: every base type, arrays of
/// fixed and structural size, every optional part of the file.
// built field by field, as code outside the crate must (`source` is private there)
#[allow(clippy::field_reassign_with_default)]
pub(crate) fn built() -> ModelDescription {
    let mut md = ModelDescription::default();
    md.fmi_version = "3.0".into();
    md.model_name = "network".into();
    md.instantiation_token = "{7f3c2a9e-0000-4000-8000-000000000001}".into();
    md.description = Some("per-agent vectors <sized> by \"n\" & co".into());
    md.generation_tool = Some("fmi3-model".into());
    md.generation_date_and_time = Some("2026-12-24T19:00:00Z".into());
    md.co_simulation = Some(CoSimulation {
        model_identifier: "network".into(),
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        can_handle_variable_communication_step_size: true,
        fixed_internal_step_size: Some(0.01),
        ..Default::default()
    });
    md.units = vec![Unit {
        name: "m".into(),
        base_unit: Some(crate::BaseUnit {
            exponents: [0, 1, 0, 0, 0, 0, 0, 0],
            ..Default::default()
        }),
        display_units: vec![crate::DisplayUnit {
            name: "km".into(),
            factor: 1000.0,
            ..Default::default()
        }],
        line: 0,
    }];
    md.type_definitions = vec![
        TypeDefinition {
            name: "Length".into(),
            ty: VarType::Float64,
            quantity: Some("Length".into()),
            unit: Some("m".into()),
            min: Some(Value::Float(-1e6)),
            ..Default::default()
        },
        TypeDefinition {
            name: "Fault".into(),
            ty: VarType::Enumeration,
            items: vec![
                EnumerationItem {
                    name: "none".into(),
                    value: 0,
                    description: None,
                },
                EnumerationItem {
                    name: "link_loss".into(),
                    value: 1,
                    description: Some("a link drops".into()),
                },
            ],
            ..Default::default()
        },
    ];
    md.log_categories = vec![LogCategory {
        name: "logAll".into(),
        description: Some("everything".into()),
        line: 0,
    }];
    md.default_experiment = Some(DefaultExperiment {
        start_time: Some(0.0),
        stop_time: Some(20.0),
        tolerance: None,
        step_size: Some(0.01),
    });
    let param = |name: &str, vr: u32, ty: VarType, start: Vec<Value>| Variable {
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        start,
        ..Variable::new(name, vr, ty)
    };
    md.variables = vec![
        Variable {
            causality: Causality::Independent,
            ..Variable::new("time", 0, VarType::Float64)
        },
        Variable {
            causality: Causality::StructuralParameter,
            variability: Variability::Fixed,
            start: vec![Value::UInt(3)],
            min: Some(Value::UInt(1)),
            ..Variable::new("n", 1, VarType::UInt64)
        },
        Variable {
            causality: Causality::Input,
            start: vec![Value::Float(0.0); 3],
            dimensions: vec![Dimension::structural(1)],
            declared_type: Some("Length".into()),
            display_unit: Some("km".into()),
            ..Variable::new("x", 2, VarType::Float64)
        },
        Variable {
            causality: Causality::Output,
            dimensions: vec![Dimension::structural(1), Dimension::fixed(2)],
            unit: Some("m".into()),
            ..Variable::new("zeta", 3, VarType::Float64)
        },
        Variable {
            causality: Causality::Output,
            variability: Variability::Discrete,
            initial: Some(Initial::Exact),
            start: vec![Value::Float(f64::from(0.1f32)), Value::Float(f64::INFINITY)],
            dimensions: vec![Dimension::fixed(2)],
            ..Variable::new("rate", 4, VarType::Float32)
        },
        param("i8", 5, VarType::Int8, vec![Value::Int(-128)]),
        param("u8", 6, VarType::UInt8, vec![Value::UInt(255)]),
        param("i16", 7, VarType::Int16, vec![Value::Int(-3)]),
        param("u16", 8, VarType::UInt16, vec![Value::UInt(65535)]),
        param("i32", 9, VarType::Int32, vec![Value::Int(i64::from(i32::MIN))]),
        param("u32", 10, VarType::UInt32, vec![Value::UInt(u64::from(u32::MAX))]),
        param("i64", 11, VarType::Int64, vec![Value::Int(i64::MIN)]),
        param("u64", 12, VarType::UInt64, vec![Value::UInt(u64::MAX)]),
        Variable {
            dimensions: vec![Dimension::fixed(2)],
            ..param(
                "on",
                13,
                VarType::Boolean,
                vec![Value::Boolean(true), Value::Boolean(false)],
            )
        },
        Variable {
            dimensions: vec![Dimension::fixed(2)],
            ..param(
                "graph",
                14,
                VarType::String,
                vec![
                    Value::String("0 1; 1 2".into()),
                    Value::String(" spaced & <escaped> ".into()),
                ],
            )
        },
        Variable {
            mime_type: Some("application/octet-stream".into()),
            max_size: Some(16),
            ..param(
                "blob",
                15,
                VarType::Binary,
                vec![Value::Binary(vec![0, 0xab, 0xff])],
            )
        },
        Variable {
            declared_type: Some("Fault".into()),
            variability: Variability::Tunable,
            ..param("fault", 16, VarType::Enumeration, vec![Value::Int(1)])
        },
        Variable {
            causality: Causality::Local,
            variability: Variability::Continuous,
            derivative: Some(18),
            ..Variable::new("der(p)", 17, VarType::Float64)
        },
        Variable {
            causality: Causality::Local,
            initial: Some(Initial::Exact),
            start: vec![Value::Float(-0.5)],
            nominal: Some(2.0),
            reinit: Some(false),
            aliases: vec![crate::Alias {
                name: "position".into(),
                description: Some("the same value".into()),
                ..Default::default()
            }],
            ..Variable::new("p", 18, VarType::Float64)
        },
    ];
    md.model_structure.outputs = vec![
        Unknown {
            vr: 3,
            dependencies: Some(vec![2, 18]),
            dependencies_kind: Some(vec![DependencyKind::Constant, DependencyKind::Dependent]),
            line: 0,
        },
        Unknown {
            vr: 4,
            dependencies: Some(vec![]),
            ..Default::default()
        },
    ];
    md.model_structure.continuous_state_derivatives = vec![Unknown::new(17)];
    md.model_structure.initial_unknowns = vec![Unknown::new(3), Unknown::new(17)];
    md
}
