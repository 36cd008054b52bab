//! Writing: what is written reads back to the same description, and the same description
//! always gives the same bytes.

use super::{built, normalized, ARRAYS, BOUNCING_BALL};
use crate::{parse, validate, write, CoSimulation, ModelDescription, Unknown, Value, VarType, Variable};

#[test]
fn a_description_built_in_code_reads_back_equal_after_writing() {
    let md = built();
    assert_eq!(validate(&md), [], "the built description is valid");
    let back = parse(&write(&md)).unwrap();
    assert_eq!(normalized(&back), normalized(&md));
    assert_eq!(validate(&back), []);
}

#[test]
fn the_samples_read_back_equal_after_writing() {
    for sample in [BOUNCING_BALL, ARRAYS] {
        let md = parse(sample).unwrap();
        let back = parse(&write(&md)).unwrap();
        assert_eq!(normalized(&back), normalized(&md));
        assert_eq!(validate(&back), []);
    }
}

#[test]
fn the_same_description_gives_the_same_bytes() {
    let md = built();
    let first = write(&md);
    assert_eq!(write(&md.clone()), first);
    assert_eq!(
        write(&parse(&first).unwrap()),
        first,
        "written, read and written again: the same bytes"
    );
}

#[test]
// built field by field, as code outside the crate must (`source` is private there)
#[allow(clippy::field_reassign_with_default)]
fn a_small_description_is_written_in_the_schemas_order_with_explicit_causality_and_variability() {
    let mut md = ModelDescription::default();
    md.fmi_version = "3.0".into();
    md.model_name = "tiny".into();
    md.instantiation_token = "{t}".into();
    md.co_simulation = Some(CoSimulation {
        model_identifier: "tiny".into(),
        ..Default::default()
    });
    md.variables = vec![
        Variable {
            causality: crate::Causality::Independent,
            ..Variable::new("time", 0, VarType::Float64)
        },
        Variable {
            causality: crate::Causality::Output,
            dimensions: vec![crate::Dimension::fixed(2)],
            ..Variable::new("y", 1, VarType::Float32)
        },
        Variable {
            causality: crate::Causality::Parameter,
            variability: crate::Variability::Fixed,
            start: vec![Value::String("a \"b\"".into())],
            ..Variable::new("s", 2, VarType::String)
        },
    ];
    md.model_structure.outputs = vec![Unknown::new(1)];
    md.model_structure.initial_unknowns = vec![Unknown::new(1)];
    let expected = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="tiny" instantiationToken="{t}">
  <CoSimulation modelIdentifier="tiny" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="false" canSerializeFMUState="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="false" maxOutputDerivativeOrder="0" recommendedIntermediateInputSmoothness="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float32 name="y" valueReference="1" causality="output" variability="continuous">
      <Dimension start="2"/>
    </Float32>
    <String name="s" valueReference="2" causality="parameter" variability="fixed">
      <Start value="a &quot;b&quot;"/>
    </String>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1"/>
    <InitialUnknown valueReference="1"/>
  </ModelStructure>
</fmiModelDescription>
"#;
    assert_eq!(write(&md), expected);
    assert_eq!(validate(&md), []);
}

#[test]
fn float32_starts_are_written_in_their_shortest_spelling_and_infinities_as_xs_double() {
    let md = built();
    let xml = write(&md);
    assert!(xml.contains(r#"name="rate" valueReference="4" causality="output" variability="discrete" initial="exact" start="0.1 INF""#), "{xml}");
    assert!(
        xml.contains(r#"start="-9223372036854775808""#) && xml.contains(r#"start="18446744073709551615""#),
        "{xml}"
    );
    assert!(xml.contains(r#"<Start value="00abff"/>"#), "{xml}");
    assert!(
        xml.contains(r#"<Start value=" spaced &amp; &lt;escaped&gt; "/>"#),
        "{xml}"
    );
    assert!(
        xml.contains(r#"dependencies="2 18" dependenciesKind="constant dependent""#),
        "{xml}"
    );
    assert!(
        xml.contains(r#"<Output valueReference="4" dependencies=""/>"#),
        "{xml}"
    );
}
