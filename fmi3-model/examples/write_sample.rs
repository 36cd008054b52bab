//! Writes an FMI 3.0 modelDescription.xml, for the schema check of fmpy in
//! tests/test_fmi3_model.py, and shows how an exporter builds a description with the public
//! API.
//!
//! `write_sample OUT.xml`: a network-like model whose per-agent vectors are arrays sized by
//! the structural parameter `n`, with a variable of every base type but Clock.
//! `write_sample OUT.xml IN.xml`: IN.xml read and written again.
//!
//! Exits with 1, printing the problems, when the description does not pass [`validate`].

use std::process::ExitCode;

use fmi3_model::{
    parse, validate, write, Causality, CoSimulation, DefaultExperiment, Dimension, EnumerationItem,
    ModelDescription, TypeDefinition, Unit, Unknown, Value, VarType, Variability, Variable,
};

fn network() -> ModelDescription {
    let mut md = ModelDescription::default();
    md.fmi_version = "3.0".into();
    md.model_name = "network".into();
    md.instantiation_token = "{0d7e1f0a-3b7c-4c55-9a39-fmi3sample0001}".into();
    md.description = Some("consensus of n agents: per-agent vectors as arrays".into());
    md.generation_tool = Some("fmi3-model write_sample".into());
    md.co_simulation = Some(CoSimulation {
        model_identifier: "network".into(),
        can_handle_variable_communication_step_size: true,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        ..Default::default()
    });
    md.units = vec![Unit {
        name: "m".into(),
        base_unit: Some(fmi3_model::BaseUnit {
            exponents: [0, 1, 0, 0, 0, 0, 0, 0],
            ..Default::default()
        }),
        ..Default::default()
    }];
    md.type_definitions = vec![TypeDefinition {
        name: "Fault".into(),
        ty: VarType::Enumeration,
        items: vec![
            EnumerationItem {
                name: "none".into(),
                value: 1,
                description: None,
            },
            EnumerationItem {
                name: "link_loss".into(),
                value: 2,
                description: Some("an edge of the graph drops".into()),
            },
        ],
        ..Default::default()
    }];
    md.default_experiment = Some(DefaultExperiment {
        start_time: Some(0.0),
        stop_time: Some(20.0),
        step_size: Some(0.01),
        tolerance: None,
    });
    let per_agent = vec![Dimension::structural(1)];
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
            start: vec![Value::UInt(4)],
            min: Some(Value::UInt(1)),
            description: Some("number of agents".into()),
            ..Variable::new("n", 1, VarType::UInt64)
        },
        Variable {
            causality: Causality::Input,
            start: vec![Value::Float(0.0)],
            dimensions: per_agent.clone(),
            unit: Some("m".into()),
            ..Variable::new("xi_p", 2, VarType::Float64)
        },
        Variable {
            causality: Causality::Output,
            dimensions: per_agent.clone(),
            unit: Some("m".into()),
            ..Variable::new("zeta_p", 3, VarType::Float64)
        },
        Variable {
            dimensions: vec![Dimension::structural(1), Dimension::structural(1)],
            start: vec![Value::Float(0.0)],
            ..param("w", 4, VarType::Float64, vec![])
        },
        Variable {
            dimensions: per_agent.clone(),
            ..param("pinned", 5, VarType::Boolean, vec![Value::Boolean(false)])
        },
        param("seed", 6, VarType::UInt32, vec![Value::UInt(7)]),
        param("gain", 7, VarType::Float32, vec![Value::Float(f64::from(0.5f32))]),
        param("shift", 8, VarType::Int8, vec![Value::Int(-1)]),
        param("steps", 9, VarType::Int64, vec![Value::Int(1000)]),
        param(
            "graph",
            10,
            VarType::String,
            vec![Value::String("1-2 2-3 3-4".into())],
        ),
        param("key", 11, VarType::Binary, vec![Value::Binary(vec![0xde, 0xad])]),
        Variable {
            declared_type: Some("Fault".into()),
            variability: Variability::Tunable,
            ..param("fault", 12, VarType::Enumeration, vec![Value::Int(1)])
        },
        Variable {
            causality: Causality::Output,
            variability: Variability::Discrete,
            dimensions: per_agent,
            ..Variable::new("links", 13, VarType::UInt16)
        },
    ];
    md.model_structure.outputs = vec![
        Unknown {
            dependencies: Some(vec![2]),
            ..Unknown::new(3)
        },
        Unknown {
            dependencies: Some(vec![]),
            ..Unknown::new(13)
        },
    ];
    md.model_structure.initial_unknowns = vec![Unknown::new(3), Unknown::new(13)];
    md
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let md = match args.as_slice() {
        [_out] => network(),
        [_out, input] => {
            let text = match std::fs::read_to_string(input) {
                Ok(t) => t,
                Err(e) => {
                    eprintln!("{input}: {e}");
                    return ExitCode::FAILURE;
                }
            };
            match parse(&text) {
                Ok(md) => md,
                Err(e) => {
                    eprintln!("{input}: {e}");
                    return ExitCode::FAILURE;
                }
            }
        }
        _ => {
            eprintln!("usage: write_sample OUT.xml [IN.xml]");
            return ExitCode::from(2);
        }
    };
    let problems = validate(&md);
    if !problems.is_empty() {
        for p in &problems {
            eprintln!("{p}");
        }
        return ExitCode::FAILURE;
    }
    if let Err(e) = std::fs::write(&args[0], write(&md)) {
        eprintln!("{}: {e}", args[0]);
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}
