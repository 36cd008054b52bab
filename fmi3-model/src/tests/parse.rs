//! Reading: the samples give the values and lines they hold; only malformed XML fails.

use std::collections::HashMap;

use super::{ARRAYS, BOUNCING_BALL};
use crate::{
    parse, parse_bytes, validate, Causality, DependencyKind, Initial, NamingConvention, Value, VarType,
    Variability,
};

#[test]
fn the_bouncing_ball_is_read_with_its_values_and_lines() {
    let md = parse(BOUNCING_BALL).unwrap();
    assert_eq!(md.fmi_version, "3.0");
    assert_eq!(md.model_name, "BouncingBall");
    assert_eq!(md.instantiation_token, "{1AE5E10D-9521-4DE3-80B9-D0EAAA7D5AF1}");
    assert_eq!(
        md.generation_date_and_time.as_deref(),
        Some("2026-12-24T19:00:00Z")
    );
    let me = md.model_exchange.as_ref().unwrap();
    assert_eq!((me.model_identifier.as_str(), me.line), ("BouncingBall", 9));
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(md.co_simulation_identifier(), Some("BouncingBall"));
    assert!(cs.can_get_and_set_fmu_state && cs.can_serialize_fmu_state && cs.has_event_mode);
    assert!(cs.can_handle_variable_communication_step_size);
    assert!(!cs.might_return_early_from_do_step && !cs.provides_intermediate_update);
    assert_eq!(cs.line, 10);
    assert!(md.scheduled_execution.is_none());

    assert_eq!(md.units.len(), 3);
    let m = &md.units[0];
    assert_eq!((m.name.as_str(), m.line), ("m", 17));
    assert_eq!(m.base_unit.as_ref().unwrap().exponents, [0, 1, 0, 0, 0, 0, 0, 0]);
    assert_eq!(m.display_units[0].name, "cm");
    assert_eq!(m.display_units[0].factor, 0.01);
    assert_eq!(md.units[2].base_unit.as_ref().unwrap().exponents[2], -2);
    let types: Vec<_> = md
        .type_definitions
        .iter()
        .map(|t| (t.name.as_str(), t.ty, t.unit.as_deref(), t.line))
        .collect();
    assert_eq!(
        types,
        [
            ("Position", VarType::Float64, Some("m"), 29),
            ("Velocity", VarType::Float64, Some("m/s"), 30),
            ("Acceleration", VarType::Float64, Some("m/s2"), 31)
        ]
    );
    assert_eq!(md.log_categories[1].name, "logStatusError");
    let de = md.default_experiment.as_ref().unwrap();
    assert_eq!(
        (de.start_time, de.stop_time, de.step_size, de.tolerance),
        (Some(0.0), Some(3.0), Some(0.01), None)
    );

    assert_eq!(md.variables.len(), 8);
    let time = &md.variables[0];
    assert_eq!(
        (time.causality, time.variability, time.line),
        (Causality::Independent, Variability::Continuous, 39)
    );
    assert_eq!(time.initial_or_default(), None);
    let h = md.variable("h").unwrap();
    assert_eq!(
        (h.vr, h.line, h.causality, h.initial),
        (1, 40, Causality::Output, Some(Initial::Exact))
    );
    assert_eq!(h.start, [Value::Float(1.0)]);
    assert_eq!(h.declared_type.as_deref(), Some("Position"));
    assert_eq!(h.display_unit.as_deref(), Some("cm"));
    assert!(!h.is_array());
    assert_eq!(md.variable("der(h)").unwrap().derivative, Some(1));
    assert_eq!(md.variable("v").unwrap().reinit, Some(true));
    let e = md.variable("e").unwrap();
    assert_eq!(
        (e.min.clone(), e.max.clone()),
        (Some(Value::Float(0.5)), Some(Value::Float(1.0)))
    );
    assert_eq!(e.variability, Variability::Tunable);
    let v_min = md.variable("v_min").unwrap();
    assert_eq!(
        (v_min.causality, v_min.variability, v_min.initial_or_default()),
        (Causality::Local, Variability::Constant, Some(Initial::Exact)),
        "causality defaults to local, and a constant's initial to exact"
    );
    assert_eq!(md.index_of("g"), Some(5));
    assert_eq!(md.variable_by_vr(4).map(|v| v.name.as_str()), Some("der(v)"));

    let ms = &md.model_structure;
    let outputs: Vec<_> = ms
        .outputs
        .iter()
        .map(|u| (u.vr, u.line, u.dependencies.clone()))
        .collect();
    assert_eq!(outputs, [(1, 49, None), (3, 50, None)]);
    assert_eq!(
        ms.continuous_state_derivatives
            .iter()
            .map(|u| u.vr)
            .collect::<Vec<_>>(),
        [2, 4]
    );
    assert_eq!(
        ms.initial_unknowns.iter().map(|u| u.vr).collect::<Vec<_>>(),
        [2, 4]
    );
    assert_eq!((ms.event_indicators[0].vr, ms.event_indicators[0].line), (1, 55));
    assert!(ms.clocked_states.is_empty());
    assert_eq!(validate(&md), [], "the sample is valid");
}

#[test]
fn the_arrays_sample_gives_dimensions_and_start_lists_of_every_base_type() {
    let md = parse(ARRAYS).unwrap();
    assert_eq!(md.variable_naming_convention, Some(NamingConvention::Structured));
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(
        (cs.model_identifier.as_str(), cs.fixed_internal_step_size),
        ("arrays_fmu", Some(0.001))
    );
    let mode = &md.type_definitions[0];
    assert_eq!((mode.ty, mode.items.len()), (VarType::Enumeration, 2));
    assert_eq!((mode.items[1].name.as_str(), mode.items[1].value), ("on", 2));
    assert_eq!(mode.items[1].description.as_deref(), Some("Running"));

    let n = md.variable("n").unwrap();
    assert_eq!(
        (n.ty, n.causality, n.start.clone()),
        (
            VarType::UInt64,
            Causality::StructuralParameter,
            vec![Value::UInt(3)]
        )
    );
    let gain = md.variable("gain").unwrap();
    let dims: Vec<_> = gain
        .dimensions
        .iter()
        .map(|d| (d.start, d.value_reference, d.line))
        .collect();
    assert_eq!(dims, [(None, Some(1), 17), (None, Some(2), 18)]);
    assert_eq!(gain.start.len(), 6);
    assert_eq!(gain.start[4], Value::Float(0.5));
    assert_eq!(md.shape(gain).unwrap(), [3, 2]);
    assert_eq!(md.array_size(gain).unwrap(), 6);
    let u = md.variable("u").unwrap();
    assert_eq!(u.ty, VarType::Float32);
    assert_eq!(
        u.start[0],
        Value::Float(f64::from(0.1f32)),
        "a Float32 start is the f32 nearest the text"
    );
    assert_eq!(
        u.initial_or_default(),
        Some(Initial::Exact),
        "an input's initial is exact"
    );
    let y = md.variable("y").unwrap();
    assert_eq!((y.start.len(), md.array_size(y).unwrap()), (0, 3));
    let counts = md.variable("counts").unwrap();
    assert_eq!(
        (counts.dimensions[0].start, md.array_size(counts).unwrap()),
        (Some(4), 4)
    );
    assert_eq!(
        md.variable("enabled").unwrap().start,
        [Value::Boolean(true), Value::Boolean(false)]
    );
    assert_eq!(
        md.variable("labels").unwrap().start,
        [Value::String("left".into()), Value::String("right wing".into())],
        "String starts are <Start> elements, spaces and all"
    );
    let blob = md.variable("blob").unwrap();
    assert_eq!(
        (blob.ty, blob.start.clone()),
        (VarType::Binary, vec![Value::Binary(vec![0x0a, 0xff])])
    );
    assert_eq!(md.variable("mode").unwrap().start, [Value::Int(2)]);
    let offset = md.variable("offset").unwrap();
    assert_eq!(
        (offset.start.clone(), offset.max.clone()),
        (vec![Value::Int(-128)], Some(Value::Int(0)))
    );
    assert_eq!(offset.variability, Variability::Fixed);

    let out = &md.model_structure.outputs;
    assert_eq!(out[0].dependencies, Some(vec![4]));
    assert_eq!(out[0].dependencies_kind, Some(vec![DependencyKind::Dependent]));
    assert_eq!(
        out[1].dependencies,
        Some(vec![]),
        "an empty dependencies attribute is no dependency"
    );
    assert_eq!(md.model_structure.initial_unknowns[1].dependencies, None);
    assert_eq!(validate(&md), [], "the sample is valid");
}

#[test]
fn array_sizes_follow_the_structural_parameters_the_importer_sets() {
    let md = parse(ARRAYS).unwrap();
    let gain = md.variable("gain").unwrap();
    let set = HashMap::from([(1, 5)]);
    assert_eq!(
        md.shape_with(gain, &set).unwrap(),
        [5, 2],
        "n is set, dims keeps its start"
    );
    assert_eq!(md.array_size_with(md.variable("y").unwrap(), &set).unwrap(), 5);
    assert_eq!(
        md.array_size(md.variable("time").unwrap()).unwrap(),
        1,
        "a scalar has one value"
    );
    let big = HashMap::from([(1, u64::MAX), (2, 2)]);
    let e = md.array_size_with(gain, &big).unwrap_err();
    assert!(e.0.contains("overflows"), "{e}");
    let broken = parse(&ARRAYS.replace(
        "<Dimension valueReference=\"2\"/>",
        "<Dimension valueReference=\"77\"/>",
    ))
    .unwrap();
    let e = broken.array_size(broken.variable("gain").unwrap()).unwrap_err();
    assert!(e.0.contains("value reference 77"), "{e}");
}

#[test]
fn malformed_xml_and_another_root_fail_with_their_line() {
    let e = parse("<fmiModelDescription fmiVersion=\"3.0\">\n<ModelVariables>\n</fmiModelDescription>")
        .unwrap_err();
    assert!(e.starts_with("line 3: malformed XML"), "{e}");
    let e = parse("<?xml version=\"1.0\"?>\n<fmiModelDescriptions/>").unwrap_err();
    assert!(
        e.starts_with("line 2: the root element is <fmiModelDescriptions>"),
        "{e}"
    );
}

#[test]
fn unreadable_values_are_kept_as_problems_with_their_lines_and_the_file_still_reads() {
    let xml = BOUNCING_BALL
        .replace("valueReference=\"6\"", "valueReference=\"six\"")
        .replace("start=\"-9.81\"", "start=\"-9,81\"")
        .replace(
            "causality=\"local\" variability=\"continuous\" declaredType=\"Velocity\"",
            "causality=\"lokal\" variability=\"continuous\" declaredType=\"Velocity\"",
        )
        .replace(
            "canSerializeFMUState=\"true\"\n",
            "canSerializeFMUState=\"yes\"\n",
        );
    let md = parse(&xml).unwrap();
    assert_eq!(md.variables.len(), 8, "every variable is still read");
    let problems: Vec<_> = validate(&md)
        .into_iter()
        .filter(|p| p.rule == "attribute-value")
        .map(|p| (p.line, p.message))
        .collect();
    let lines: Vec<_> = problems.iter().map(|p| p.0).collect();
    assert_eq!(lines, [Some(13), Some(41), Some(44), Some(45)], "{problems:#?}");
    assert!(
        problems[0]
            .1
            .contains("canSerializeFMUState=\"yes\" is not a boolean"),
        "{problems:#?}"
    );
    assert!(
        problems[1]
            .1
            .contains("causality=\"lokal\" is not one of structuralParameter, parameter"),
        "{problems:#?}"
    );
    assert!(
        problems[2].1.contains("\"-9,81\" is not a Float64"),
        "{problems:#?}"
    );
    assert!(problems[3].1.contains("valueReference=\"six\""), "{problems:#?}");
    assert_eq!(
        md.variable("der(h)").unwrap().causality,
        Causality::Local,
        "an unreadable value is its default"
    );
}

#[test]
fn a_value_outside_its_types_range_is_a_problem() {
    let xml = ARRAYS
        .replace("start=\"-128\"", "start=\"-129\"")
        .replace("start=\"3\" min=\"1\"", "start=\"-3\" min=\"1\"");
    let md = parse(&xml).unwrap();
    let messages: Vec<_> = validate(&md)
        .into_iter()
        .filter(|p| p.rule == "attribute-value")
        .map(|p| p.message)
        .collect();
    assert_eq!(messages.len(), 2, "{messages:#?}");
    assert!(
        messages[0].contains("-3 is beyond the range of UInt64 [0, 18446744073709551615]"),
        "{messages:#?}"
    );
    assert!(
        messages[1].contains("-129 is beyond the range of Int8 [-128, 127]"),
        "{messages:#?}"
    );
}

#[test]
fn bytes_are_read_as_utf8_with_or_without_a_byte_order_mark() {
    let mut bytes = b"\xef\xbb\xbf".to_vec();
    bytes.extend_from_slice(BOUNCING_BALL.as_bytes());
    assert_eq!(parse_bytes(&bytes).unwrap().model_name, "BouncingBall");
    let mut latin1 = BOUNCING_BALL
        .replace("Simulation time", "Zeit \u{fc}")
        .into_bytes();
    let at = latin1.windows(2).position(|w| w == "\u{fc}".as_bytes()).unwrap();
    latin1.splice(at..at + 2, [0xfc]);
    let e = parse_bytes(&latin1).unwrap_err();
    assert!(e.starts_with("line 39: not valid UTF-8"), "{e}");
}
