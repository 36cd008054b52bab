//! The validation rules: the valid description has no problem, and each broken one below
//! has exactly one, of the rule it breaks, on the line of the mistake.

use super::{line_of, problems, valid_with, VALID};
use crate::validate::is_structured_name;
use crate::RULES;

#[test]
fn the_valid_description_has_no_problem() {
    assert_eq!(problems(VALID), []);
}

/// Asserts that `xml` has exactly one problem, of `rule`, on the line of `at`.
fn assert_only(xml: &str, rule: &str, at: &str) {
    let p = problems(xml);
    assert_eq!(p.len(), 1, "expected one {rule} problem, got {p:#?}");
    assert_eq!(p[0].rule, rule, "{p:#?}");
    assert_eq!(p[0].line, Some(line_of(xml, at)), "{p:#?}");
    assert!(RULES.iter().any(|(id, _)| *id == rule), "{rule} is not in RULES");
}

/// One test per broken description: `name: rule, [edits of valid.xml], the text on the
/// line of the problem`. Also lists the rules the tests cover, for
/// [`every_rule_has_a_broken_description`].
macro_rules! broken {
    ($($name:ident: $rule:literal, [$(($from:expr, $to:expr)),* $(,)?], $at:expr;)*) => {
        $(
            #[test]
            fn $name() {
                let xml = valid_with(&[$(($from, $to)),*]);
                assert_only(&xml, $rule, $at);
            }
        )*
        /// Every broken description: test name, rule, edits of valid.xml.
        const CASES: &[(&str, &str, &[(&str, &str)])] = &[$((stringify!($name), $rule, &[$(($from, $to)),*])),*];
    };
}

broken! {
    // the schema
    an_element_the_schema_does_not_know_is_an_unknown_element: "unknown-element",
        [(r#"<Real start="0" unit="m/s"/>"#, r#"<Real start="0" unit="m/s"/><Unit/>"#)], r#"name="u""#;
    a_moved_element_is_one_element_order_problem: "element-order",
        [(r#"  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.01"/>"#, ""),
         ("  <UnitDefinitions>", "  <DefaultExperiment startTime=\"0\" stopTime=\"2\" stepSize=\"0.01\"/>\n  <UnitDefinitions>")],
        "<DefaultExperiment";
    a_second_type_element_is_an_element_count_problem: "element-count",
        [(r#"<Real start="0" unit="m/s"/>"#, r#"<Real start="0" unit="m/s"/><Real/>"#)], r#"name="u""#;
    a_second_default_experiment_is_an_element_count_problem: "element-count",
        [("  <VendorAnnotations>", "  <DefaultExperiment/><VendorAnnotations>")], "<DefaultExperiment/>";
    a_variable_without_type_element_is_a_missing_element: "missing-element",
        [(r#"variability="continuous"><Real unit="s"/>"#, r#"variability="continuous">"#)], r#"name="time""#;
    an_empty_list_of_log_categories_is_a_missing_element: "missing-element",
        [(r#"<LogCategories><Category name="logAll" description="everything"/></LogCategories>"#, "<LogCategories/>")],
        "<LogCategories/>";
    a_description_without_co_simulation_or_model_exchange_is_a_missing_element: "missing-element",
        [("  <CoSimulation modelIdentifier=\"m\" canHandleVariableCommunicationStepSize=\"true\"/>\n", "")],
        "<fmiModelDescription";
    an_attribute_the_schema_does_not_know_is_an_unknown_attribute: "unknown-attribute",
        [(r#"name="k2" "#, r#"name="k2" foo="1" "#)], "foo=";
    a_model_description_without_guid_is_a_missing_attribute: "missing-attribute",
        [(r#" guid="{8c4e810f-3df3-4a00-8276-176fa3c9f000}""#, "")], "<fmiModelDescription";
    a_variable_without_value_reference_is_a_missing_attribute: "missing-attribute",
        [(r#"name="g" valueReference="7" "#, r#"name="g" "#)], r#"name="g""#;
    a_step_size_that_is_not_a_number_is_an_attribute_value_problem: "attribute-value",
        [(r#"stepSize="0.01""#, r#"stepSize="fast""#)], "<DefaultExperiment";
    a_causality_typo_is_one_attribute_value_problem: "attribute-value",
        [(r#"name="u" valueReference="1" causality="input""#, r#"name="u" valueReference="1" causality="Input""#)],
        r#"name="u""#;
    another_fmi_version_is_an_attribute_value_problem: "attribute-value",
        [(r#"fmiVersion="2.0""#, r#"fmiVersion="3.0""#)], "<fmiModelDescription";
    a_generation_date_that_is_no_date_time_is_an_attribute_value_problem: "attribute-value",
        [("2024-01-31T12:00:00Z", "31.01.2024")], "<fmiModelDescription";
    a_declared_encoding_other_than_utf8_is_an_encoding_problem: "encoding",
        [(r#"encoding="UTF-8""#, r#"encoding="ISO-8859-1""#)], "<?xml";
    text_inside_a_type_element_is_unexpected_text: "unexpected-text",
        [(r#"<Real start="0" unit="m/s"/>"#, r#"<Real start="0" unit="m/s">5</Real>"#)], r#"name="u""#;

    // names
    a_name_used_twice_breaks_unique_name: "unique-name",
        [(r#"name="k2" "#, r#"name="k" "#)], r#"valueReference="6""#;
    a_tab_in_a_flat_name_breaks_variable_name: "variable-name",
        [(r#"name="k2" "#, r#"name="k&#9;2" "#)], r#"valueReference="6""#;
    a_name_that_is_not_structured_breaks_variable_name: "variable-name",
        [(r#"variableNamingConvention="flat""#, r#"variableNamingConvention="structured""#),
         (r#"name="k2" "#, r#"name="2k" "#)],
        r#"valueReference="6""#;
    a_unit_defined_twice_breaks_definition_name: "definition-name",
        [(r#"<Unit name="s"><BaseUnit s="1"/></Unit>"#, "<Unit name=\"s\"><BaseUnit s=\"1\"/></Unit>\n    <Unit name=\"m\"/>")],
        r#"<Unit name="m"/>"#;
    a_type_named_like_a_variable_breaks_definition_name: "definition-name",
        [(r#"<SimpleType name="Mode">"#, r#"<SimpleType name="mode">"#),
         (r#"declaredType="Mode""#, r#"declaredType="mode""#)],
        r#"<SimpleType name="mode">"#;

    // variables
    a_boolean_without_variability_breaks_type_variability: "type-variability",
        [(r#"name="flag" valueReference="0" causality="input" variability="discrete""#, r#"name="flag" valueReference="0" causality="input""#)],
        r#"name="flag""#;
    a_continuous_parameter_breaks_causality_variability: "causality-variability",
        [(r#"name="k" valueReference="5" causality="parameter" variability="fixed""#, r#"name="k" valueReference="5" causality="parameter" variability="continuous""#)],
        r#"name="k" "#;
    a_constant_input_breaks_causality_variability: "causality-variability",
        [(r#"name="u" valueReference="1" causality="input" variability="continuous""#, r#"name="u" valueReference="1" causality="input" variability="constant""#)],
        r#"name="u" "#;
    an_input_with_initial_breaks_initial: "initial",
        [(r#"causality="input" variability="continuous">"#, r#"causality="input" variability="continuous" initial="exact">"#)],
        r#"name="u" "#;
    a_calculated_parameter_with_initial_exact_breaks_initial: "initial",
        [(r#"causality="calculatedParameter" variability="fixed""#, r#"causality="calculatedParameter" variability="fixed" initial="exact""#)],
        r#"name="k2" "#;
    a_parameter_without_start_breaks_start_required: "start-required",
        [(r#"<Real start="2" min="0" max="10"/>"#, r#"<Real min="0" max="10"/>"#)], r#"name="k" "#;
    an_input_without_start_breaks_start_required: "start-required",
        [(r#"<Boolean start="false"/>"#, "<Boolean/>")], r#"name="flag" "#;
    a_calculated_output_with_start_breaks_start_forbidden: "start-forbidden",
        [(r#"causality="output" variability="continuous"><Real declaredType="Length"/>"#, r#"causality="output" variability="continuous"><Real declaredType="Length" start="1"/>"#)],
        r#"name="y" "#;
    an_independent_variable_with_start_breaks_start_forbidden: "start-forbidden",
        [(r#"<Real unit="s"/>"#, r#"<Real unit="s" start="0"/>"#)], r#"name="time" "#;
    a_second_independent_variable_breaks_independent: "independent",
        [("  </ModelVariables>", "    <ScalarVariable name=\"t2\" valueReference=\"20\" causality=\"independent\"><Real/></ScalarVariable>\n  </ModelVariables>")],
        r#"name="t2" "#;
    min_above_max_breaks_min_max: "min-max",
        [(r#"<Real start="2" min="0" max="10"/>"#, r#"<Real start="2" min="20" max="10"/>"#)], r#"name="k" "#;
    a_type_with_min_above_max_breaks_min_max: "min-max",
        [(r#"<Real unit="m" min="0" max="100"/>"#, r#"<Real unit="m" min="200" max="100"/>"#)], r#"<SimpleType name="Length">"#;
    a_start_above_max_breaks_start_range: "start-range",
        [(r#"<Real start="2" min="0" max="10"/>"#, r#"<Real start="11" min="0" max="10"/>"#)], r#"name="k" "#;
    a_start_below_an_inherited_min_breaks_start_range: "start-range",
        [(r#"displayUnit="mm" start="1""#, r#"displayUnit="mm" start="-1""#)], r#"name="x" "#;

    // references
    two_settable_aliases_break_value_reference: "value-reference",
        [(r#"name="u" valueReference="1""#, r#"name="u" valueReference="5""#)], r#"name="k" "#;
    a_constant_aliased_to_a_variable_breaks_value_reference: "value-reference",
        [(r#"name="g" valueReference="7""#, r#"name="g" valueReference="4""#)], r#"name="g" "#;
    an_undefined_declared_type_breaks_declared_type: "declared-type",
        [(r#"name="y" valueReference="4" causality="output" variability="continuous"><Real declaredType="Length"/>"#, r#"name="y" valueReference="4" causality="output" variability="continuous"><Real declaredType="Lenght"/>"#)],
        r#"name="y" "#;
    a_declared_type_of_another_base_type_breaks_declared_type: "declared-type",
        [(r#"<Enumeration declaredType="Mode" start="1"/>"#, r#"<Enumeration declaredType="Length" start="1"/>"#)],
        r#"name="mode" "#;
    an_undefined_unit_breaks_unit: "unit",
        [(r#"<Real start="0" unit="m/s"/>"#, r#"<Real start="0" unit="km/h"/>"#)], r#"name="u" "#;
    a_type_with_an_undefined_unit_breaks_unit: "unit",
        [(r#"<Real unit="m" min="0" max="100"/>"#, r#"<Real unit="ft" min="0" max="100"/>"#)],
        r#"<SimpleType name="Length">"#;
    a_display_unit_of_another_unit_breaks_display_unit: "display-unit",
        [(r#"displayUnit="mm""#, r#"displayUnit="cm""#)], r#"name="x" "#;
    a_display_unit_without_unit_breaks_display_unit: "display-unit",
        [(r#"<Real start="2" min="0" max="10"/>"#, r#"<Real start="2" min="0" max="10" displayUnit="mm"/>"#)],
        r#"name="k" "#;
    a_derivative_of_a_parameter_breaks_derivative: "derivative",
        [(r#"<Real unit="m/s" derivative="3"/>"#, r#"<Real unit="m/s" derivative="6"/>"#)], r#"name="der_x" "#;
    a_derivative_beyond_the_variables_breaks_derivative: "derivative",
        [(r#"<Real unit="m/s" derivative="3"/>"#, r#"<Real unit="m/s" derivative="14"/>"#)], r#"name="der_x" "#;

    // ModelStructure
    an_output_index_beyond_the_variables_breaks_model_structure_index: "model-structure-index",
        [(r#"<Unknown index="9" dependencies=""/>"#, r#"<Unknown index="14" dependencies=""/>"#)], r#"index="14""#;
    a_dependency_index_of_zero_breaks_model_structure_index: "model-structure-index",
        [(r#"<Unknown index="7" dependencies="6"/>"#, r#"<Unknown index="7" dependencies="0"/>"#)], r#"index="7""#;
    an_output_missing_from_outputs_breaks_outputs: "outputs",
        [("      <Unknown index=\"9\" dependencies=\"\"/>\n", "")], r#"name="n" "#;
    a_local_listed_as_output_breaks_outputs: "outputs",
        [(r#"<Unknown index="9" dependencies=""/>"#, "<Unknown index=\"9\" dependencies=\"\"/>\n      <Unknown index=\"13\"/>")],
        r#"index="13""#;
    a_derivative_without_derivative_attribute_breaks_derivatives: "derivatives",
        [(r#"<Real unit="m/s" derivative="3"/>"#, r#"<Real unit="m/s"/>"#)], r#"<Unknown index="4" dependencies="2 3"/>"#;
    an_output_missing_from_initial_unknowns_breaks_initial_unknowns: "initial-unknowns",
        [("      <Unknown index=\"5\"/>\n", "")], r#"name="y" "#;
    a_parameter_listed_as_initial_unknown_breaks_initial_unknowns: "initial-unknowns",
        [(r#"<Unknown index="7" dependencies="6"/>"#, "<Unknown index=\"7\" dependencies=\"6\"/>\n      <Unknown index=\"6\"/>")],
        r#"<Unknown index="6"/>"#;
    fewer_kinds_than_dependencies_break_dependencies_kind: "dependencies-kind",
        [(r#"dependenciesKind="dependent dependent""#, r#"dependenciesKind="dependent""#)], "dependenciesKind=";
    kinds_without_dependencies_break_dependencies_kind: "dependencies-kind",
        [(r#"<Unknown index="5"/>"#, r#"<Unknown index="5" dependenciesKind="dependent"/>"#)],
        r#"index="5" dependenciesKind="dependent"/>"#;
    an_output_depending_on_a_parameter_breaks_dependencies: "dependencies",
        [(r#"dependencies="2 3" dependenciesKind="dependent dependent""#, r#"dependencies="2 6""#)], r#"<Unknown index="5" "#;
    an_initial_unknown_depending_on_a_calculated_variable_breaks_dependencies: "dependencies",
        [(r#"<Unknown index="7" dependencies="6"/>"#, r#"<Unknown index="7" dependencies="5"/>"#)], r#"<Unknown index="7" "#;
}

#[test]
fn every_rule_has_a_broken_description() {
    let untested: Vec<&str> = RULES
        .iter()
        .map(|(id, _)| *id)
        .filter(|id| !CASES.iter().any(|(_, rule, _)| rule == id))
        .collect();
    assert_eq!(untested, Vec::<&str>::new(), "rules without a broken description");
}

#[test]
fn rule_ids_are_unique() {
    let mut ids: Vec<&str> = RULES.iter().map(|(id, _)| *id).collect();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), RULES.len());
}

#[test]
fn aliases_the_standard_allows_have_no_problem() {
    // valid.xml has y and y_alias (one calculated Real), and Real, Integer, Boolean and
    // String variables that share value reference 0 (each base type has its own space);
    // two equal constants may share one too
    let xml = valid_with(&[(
        "  </ModelVariables>",
        "    <ScalarVariable name=\"g2\" valueReference=\"7\" causality=\"local\" variability=\"constant\"><Real start=\"9.81\"/></ScalarVariable>\n  </ModelVariables>",
    )]);
    assert_eq!(problems(&xml), []);
    let xml = xml.replace(
        r#"name="g2" valueReference="7" causality="local" variability="constant"><Real start="9.81"/>"#,
        r#"name="g2" valueReference="7" causality="local" variability="constant"><Real start="9.8"/>"#,
    );
    let p = problems(&xml);
    assert_eq!(
        p.iter().map(|p| p.rule).collect::<Vec<_>>(),
        ["value-reference"],
        "{p:#?}"
    );
    assert!(p[0].message.contains("same start value"), "{}", p[0].message);
}

#[test]
fn an_empty_outputs_list_is_a_missing_element_and_leaves_every_output_unlisted() {
    let xml = valid_with(&[(
        "    <Outputs>\n      <Unknown index=\"5\" dependencies=\"2 3\" dependenciesKind=\"dependent dependent\"/>\n      <Unknown index=\"9\" dependencies=\"\"/>\n    </Outputs>",
        "    <Outputs/>",
    )]);
    let p = problems(&xml);
    let at = |rule: &str| {
        p.iter()
            .filter(|p| p.rule == rule)
            .map(|p| p.line)
            .collect::<Vec<_>>()
    };
    assert_eq!(p.len(), 3, "{p:#?}");
    assert_eq!(at("missing-element"), [Some(line_of(&xml, "<Outputs/>"))]);
    assert_eq!(
        at("outputs"),
        [
            Some(line_of(&xml, r#"name="y" "#)),
            Some(line_of(&xml, r#"name="n" "#))
        ]
    );
}

#[test]
fn namespace_declarations_and_vendor_annotations_are_not_problems() {
    // valid.xml carries xmlns:xsi and a <Tool> annotation with content of its own
    assert!(VALID.contains("xmlns:xsi=") && VALID.contains("<anything goes=\"here\">"));
    let xml = valid_with(&[(
        "<fmiModelDescription ",
        "<fmiModelDescription xsi:noNamespaceSchemaLocation=\"fmi2ModelDescription.xsd\" ",
    )]);
    assert_eq!(problems(&xml), []);
}

#[test]
fn problems_come_in_file_order_and_read_with_line_and_rule() {
    let xml = valid_with(&[
        (
            r#"<Unknown index="9" dependencies=""/>"#,
            r#"<Unknown index="99" dependencies=""/>"#,
        ),
        (r#"name="k2" "#, r#"name="k" "#),
        (r#"stepSize="0.01""#, r#"stepSize="x""#),
    ]);
    let p = problems(&xml);
    assert_eq!(
        p.iter().map(|p| p.rule).collect::<Vec<_>>(),
        ["attribute-value", "unique-name", "model-structure-index"]
    );
    let shown = p[1].to_string();
    assert!(
        shown.starts_with(&format!("line {}: ", line_of(&xml, r#"valueReference="6""#))),
        "{shown}"
    );
    assert!(shown.ends_with(" [unique-name]"), "{shown}");
}

#[test]
fn a_mistake_is_reported_once_not_again_by_the_rules_that_depend_on_it() {
    // u is an input: with an unreadable causality it would otherwise also be a "dependency
    // that is not an input" of y and der_x
    let xml = valid_with(&[(
        r#"name="u" valueReference="1" causality="input""#,
        r#"name="u" valueReference="1" causality="in""#,
    )]);
    assert_eq!(problems(&xml).len(), 1);
    // an illegal combination leaves start and InitialUnknowns alone
    let xml = valid_with(&[(
        r#"causality="calculatedParameter" variability="fixed""#,
        r#"causality="calculatedParameter" variability="discrete""#,
    )]);
    assert_eq!(
        problems(&xml).iter().map(|p| p.rule).collect::<Vec<_>>(),
        ["causality-variability"]
    );
}

#[test]
fn structured_names_follow_the_grammar_of_the_standard() {
    for ok in [
        "x",
        "a.b",
        "a[1]",
        "a.b[1,2].c",
        "_x1",
        "der(x)",
        "der(a.b[3],2)",
        "'a b+c'",
        r"'it\'s'",
    ] {
        assert!(is_structured_name(ok), "{ok}");
    }
    for bad in [
        "", "1x", "a..b", "a[]", "a[1,]", "a[ 1]", "der(x", "der()", "der(x,)", "''", "'a", "a b", r"'\q'",
    ] {
        assert!(!is_structured_name(bad), "{bad}");
    }
}

#[test]
fn every_message_says_how_to_fix_it() {
    // a sample of broken descriptions: each message names the element or variable and an
    // action (add, remove, correct, …)
    let xml = valid_with(&[
        (r#"name="k2" "#, r#"name="k" "#),
        (r#"<Real start="0" unit="m/s"/>"#, r#"<Real unit="km/h"/>"#),
        ("      <Unknown index=\"5\"/>\n", ""),
    ]);
    let p = problems(&xml);
    assert_eq!(p.len(), 4, "{p:#?}");
    for p in &p {
        let m = &p.message;
        assert!(
            ["add", "remove", "rename", "correct", "define", "declare", "change", "give", "move", "swap"]
                .iter()
                .any(|verb| m.contains(verb)),
            "{m}"
        );
    }
}

/// The broken descriptions fmpy's `simulate_fmu` runs (tests/test_lenient_vs_fmpy.py
/// checks this against fmpy itself), whose problem is therefore a warning; every other one
/// is an error. The one deliberate difference: fmpy reads a dependency index of 0 as the
/// last variable (a negative Python index) and runs the file; for the orchestrator it
/// points nowhere, and the Gauss–Seidel order would be built on it.
const WARNINGS: &[&str] = &[
    "a_declared_encoding_other_than_utf8_is_an_encoding_problem",
    "a_tab_in_a_flat_name_breaks_variable_name",
    "a_name_that_is_not_structured_breaks_variable_name",
    "a_type_named_like_a_variable_breaks_definition_name",
    "an_input_with_initial_breaks_initial",
    "a_second_independent_variable_breaks_independent",
    "min_above_max_breaks_min_max",
    "a_type_with_min_above_max_breaks_min_max",
    "a_start_above_max_breaks_start_range",
    "a_start_below_an_inherited_min_breaks_start_range",
    "two_settable_aliases_break_value_reference",
    "a_constant_aliased_to_a_variable_breaks_value_reference",
    "a_declared_type_of_another_base_type_breaks_declared_type",
    "a_derivative_of_a_parameter_breaks_derivative",
    "an_output_missing_from_outputs_breaks_outputs",
    "a_local_listed_as_output_breaks_outputs",
    "a_derivative_without_derivative_attribute_breaks_derivatives",
    "an_output_missing_from_initial_unknowns_breaks_initial_unknowns",
    "a_parameter_listed_as_initial_unknown_breaks_initial_unknowns",
    "fewer_kinds_than_dependencies_break_dependencies_kind",
    "kinds_without_dependencies_break_dependencies_kind",
    "an_output_depending_on_a_parameter_breaks_dependencies",
    "an_initial_unknown_depending_on_a_calculated_variable_breaks_dependencies",
];

#[test]
fn a_broken_description_is_an_error_only_where_fmpy_refuses_to_simulate_it() {
    assert!(WARNINGS
        .iter()
        .all(|w| CASES.iter().any(|(name, _, _)| name == w)));
    let mut wrong = Vec::new();
    for (name, _, edits) in CASES {
        let p = problems(&valid_with(edits));
        let want = if WARNINGS.contains(name) {
            crate::Severity::Warning
        } else {
            crate::Severity::Error
        };
        if p[0].severity != want {
            wrong.push(format!("{name}: {:?}, not {want:?}", p[0].severity));
        }
    }
    assert_eq!(wrong, Vec::<String>::new());
}

#[test]
fn a_variable_may_be_called_time_or_der_of_a_state_and_use_declared_types() {
    // the public Reference FMUs' style: a local "time", der(x) names (structured and flat),
    // a state and derivative whose declaredType gives unit and bounds, and a derivative
    // whose dependencies name a parameter
    let xml = valid_with(&[
        (r#"name="der_x" "#, r#"name="der(x)" "#),
        (
            r#"<Unknown index="4" dependencies="2 3"/>"#,
            r#"<Unknown index="4" dependencies="2 3 6"/>"#,
        ),
    ]);
    let p = problems(&xml);
    assert_eq!(
        p.iter().map(|p| (p.rule, p.severity)).collect::<Vec<_>>(),
        [("dependencies", crate::Severity::Warning)],
        "{p:#?}"
    );
    let xml = xml.replace(
        r#"variableNamingConvention="flat""#,
        r#"variableNamingConvention="structured""#,
    );
    assert!(
        problems(&xml).iter().all(|p| !p.is_error()),
        "{:#?}",
        problems(&xml)
    );
}

#[test]
fn a_latin1_file_that_says_so_is_read_with_an_encoding_warning() {
    let xml = super::valid_with(&[
        (r#"encoding="UTF-8""#, r#"encoding="ISO-8859-1""#),
        (r#"modelName="M""#, r#"modelName="M°""#),
    ]);
    let bytes: Vec<u8> = xml.chars().map(|c| u8::try_from(u32::from(c)).unwrap()).collect();
    assert!(
        std::str::from_utf8(&bytes).is_err(),
        "° is one byte in ISO-8859-1"
    );
    let md = crate::parse_bytes(&bytes).unwrap();
    assert_eq!(md.model_name, "M°");
    let p = crate::validate(&md);
    assert_eq!(
        p.iter().map(|p| (p.rule, p.line, p.severity)).collect::<Vec<_>>(),
        [("encoding", Some(1), crate::Severity::Warning)]
    );
    // declared UTF-8, the same bytes are neither UTF-8 nor anything else
    let undeclared = super::valid_with(&[(r#"modelName="M""#, r#"modelName="M°""#)]);
    let bytes: Vec<u8> = undeclared
        .chars()
        .map(|c| u8::try_from(u32::from(c)).unwrap())
        .collect();
    let err = crate::parse_bytes(&bytes).unwrap_err();
    assert!(err.starts_with("line 2: not valid UTF-8"), "{err}");
}
