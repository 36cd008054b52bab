//! Every validation rule is hit by a broken sample, where the mistake is, and the valid
//! samples give no problem.

use std::collections::BTreeSet;

use super::{built, ARRAYS, BOUNCING_BALL};
use crate::{parse, validate, write, Causality, Problem, Severity, VarType, Variable, RULES};

/// A valid description small enough that one edit makes one mistake (the schema-location
/// attributes are namespaced, and no unknown attribute).
const MINIMAL: &str = include_str!("../../tests/data/minimal.xml");

/// After `<ModelVariables>` of MINIMAL (line 5 onwards).
const VARS: &str = "<ModelVariables>\n";

/// One broken sample: `base` with `from` (which must occur) replaced by `to`, and the rule
/// it breaks, at `line`.
struct Case {
    rule: &'static str,
    base: &'static str,
    from: &'static str,
    to: &'static str,
    line: Option<usize>,
}

const fn case(
    rule: &'static str,
    base: &'static str,
    from: &'static str,
    to: &'static str,
    line: usize,
) -> Case {
    Case {
        rule,
        base,
        from,
        to,
        line: if line == 0 { None } else { Some(line) },
    }
}

fn cases() -> Vec<Case> {
    vec![
        case("unknown-element", MINIMAL, VARS, "<ModelVariables>\n<Real name=\"r\" valueReference=\"9\"/>\n", 5),
        case("missing-element", MINIMAL, "  <ModelStructure>\n    <Output valueReference=\"1\"/>\n    <InitialUnknown valueReference=\"1\"/>\n  </ModelStructure>\n", "", 2),
        case("unknown-attribute", MINIMAL, VARS, "<ModelVariables>\n<Clock name=\"c\" valueReference=\"9\" causality=\"input\" variability=\"discrete\" start=\"1\"/>\n", 5),
        case("unknown-attribute", MINIMAL, "causality=\"output\"", "causality=\"output\" startt=\"1\"", 6),
        case("missing-attribute", MINIMAL, "<Float64 name=\"y\" ", "<Float64 ", 6),
        case("attribute-value", MINIMAL, "causality=\"output\"", "causality=\"output\" initial=\"exactly\"", 6),
        case("fmi-version", MINIMAL, "fmiVersion=\"3.0\"", "fmiVersion=\"2.0\"", 2),
        case("instantiation-token", MINIMAL, "instantiationToken=\"{x}\"", "instantiationToken=\" \"", 2),
        case("interface", MINIMAL, "  <CoSimulation modelIdentifier=\"M\"/>\n", "", 2),
        case("model-identifier", MINIMAL, "modelIdentifier=\"M\"", "modelIdentifier=\"1M\"", 3),
        case("unique-name", MINIMAL, VARS, "<ModelVariables>\n<Float64 name=\"y\" valueReference=\"7\"/>\n", 7),
        case("unique-value-reference", MINIMAL, VARS, "<ModelVariables>\n<Float64 name=\"z\" valueReference=\"1\"/>\n", 7),
        case("variable-name", MINIMAL, VARS, "<ModelVariables>\n<Float64 name=\"\" valueReference=\"7\"/>\n", 5),
        case("variable-name", ARRAYS, "name=\"u\"", "name=\"u-1\"", 20),
        case("definition-name", BOUNCING_BALL, "<Unit name=\"m/s2\">", "<Unit name=\"m\">", 24),
        case("declared-type", BOUNCING_BALL, "declaredType=\"Position\"", "declaredType=\"Positon\"", 40),
        case("unit", BOUNCING_BALL, "unit=\"m/s2\"", "unit=\"m/s^2\"", 31),
        case("display-unit", BOUNCING_BALL, "displayUnit=\"cm\"", "displayUnit=\"mm\"", 40),
        case(
            "display-unit",
            BOUNCING_BALL,
            "description=\"Position of the ball\"/>",
            "description=\"Position of the ball\"><Alias name=\"height\" displayUnit=\"mm\"/></Float64>",
            40,
        ),
        case("clocks", MINIMAL, "causality=\"output\"", "causality=\"output\" clocks=\"0\"", 6),
        case("derivative", BOUNCING_BALL, "derivative=\"1\"", "derivative=\"42\"", 41),
        case("previous", MINIMAL, VARS, "<ModelVariables>\n<Float64 name=\"z\" valueReference=\"7\" variability=\"discrete\" previous=\"7\" initial=\"exact\" start=\"0\"/>\n", 5),
        case("causality-variability", BOUNCING_BALL, "causality=\"parameter\" variability=\"fixed\"", "causality=\"parameter\" variability=\"continuous\"", 44),
        case("type-variability", ARRAYS, "causality=\"output\" variability=\"discrete\"", "causality=\"output\" variability=\"continuous\"", 26),
        case("initial", BOUNCING_BALL, "variability=\"fixed\" initial=\"exact\"", "variability=\"fixed\" initial=\"approx\"", 44),
        case("start-required", BOUNCING_BALL, "start=\"-9.81\" ", "", 44),
        case("start-forbidden", MINIMAL, "causality=\"independent\"", "causality=\"independent\" start=\"0\"", 5),
        case("independent", MINIMAL, VARS, "<ModelVariables>\n<Float64 name=\"t2\" valueReference=\"7\" causality=\"independent\"/>\n", 6),
        case("independent", MINIMAL, "    <Float64 name=\"time\" valueReference=\"0\" causality=\"independent\"/>\n", "", 4),
        case("independent-type", MINIMAL, "<Float64 name=\"time\" valueReference=\"0\" causality=\"independent\"/>", "<Float32 name=\"time\" valueReference=\"0\" causality=\"independent\"><Dimension start=\"2\"/></Float32>", 5),
        case("dimension", ARRAYS, "<Dimension start=\"4\"/>", "<Dimension start=\"4\" valueReference=\"1\"/>", 27),
        case("dimension-type", ARRAYS, "<UInt64 name=\"dims\"", "<UInt32 name=\"dims\"", 18),
        case("start-size", ARRAYS, "start=\"0.1 0.2 0.3\"", "start=\"0.1 0.2\"", 20),
        case("min-max", BOUNCING_BALL, "min=\"0.5\" max=\"1\"", "min=\"1.5\" max=\"1\"", 45),
        case("start-range", BOUNCING_BALL, "start=\"0.7\" min=\"0.5\"", "start=\"0.2\" min=\"0.5\"", 45),
        case("model-structure-reference", MINIMAL, "<Output valueReference=\"1\"/>", "<Output valueReference=\"1\"/>\n    <Output valueReference=\"8\"/>", 10),
        case("outputs", MINIMAL, "    <Output valueReference=\"1\"/>\n", "", 6),
        case("continuous-state-derivatives", BOUNCING_BALL, "<ContinuousStateDerivative valueReference=\"4\"/>", "<ContinuousStateDerivative valueReference=\"4\"/>\n    <ContinuousStateDerivative valueReference=\"5\"/>", 53),
        case("initial-unknowns", MINIMAL, "    <InitialUnknown valueReference=\"1\"/>\n", "", 6),
        case("dependencies-kind", ARRAYS, "dependenciesKind=\"dependent\"", "dependenciesKind=\"dependent constant\"", 44),
        case("dependencies", ARRAYS, "<Output valueReference=\"5\" dependencies=\"4\"", "<Output valueReference=\"5\" dependencies=\"3\"", 44),
    ]
}

fn problems_of(xml: &str) -> Vec<Problem> {
    validate(&parse(xml).unwrap())
}

#[test]
fn the_valid_samples_have_no_problem() {
    for sample in [MINIMAL, BOUNCING_BALL, ARRAYS] {
        assert_eq!(problems_of(sample), []);
    }
}

#[test]
fn each_rule_is_hit_by_its_broken_sample_at_the_line_of_the_mistake() {
    let mut missed = Vec::new();
    for c in cases() {
        assert!(
            c.base.contains(c.from),
            "{}: {:?} is not in the sample",
            c.rule,
            c.from
        );
        let problems = problems_of(&c.base.replacen(c.from, c.to, 1));
        if !problems.iter().any(|p| p.rule == c.rule && p.line == c.line) {
            missed.push(format!("{} at line {:?}: {problems:#?}", c.rule, c.line));
        }
    }
    assert!(missed.is_empty(), "{}", missed.join("\n"));
}

#[test]
fn every_rule_has_a_broken_sample() {
    let listed: BTreeSet<&str> = RULES.iter().map(|(id, _)| *id).collect();
    let tested: BTreeSet<&str> = cases().iter().map(|c| c.rule).collect();
    assert_eq!(listed, tested);
    assert!(cases().len() > RULES.len(), "some rules have more than one case");
    assert_eq!(listed.len(), RULES.len(), "rule ids are unique");
}

#[test]
fn one_mistake_gives_one_problem() {
    // a parameter without its start: start-required only, nothing about its bounds or type
    let p = problems_of(&BOUNCING_BALL.replacen("start=\"-9.81\" ", "", 1));
    assert_eq!(
        p.iter().map(|p| p.rule).collect::<Vec<_>>(),
        ["start-required"],
        "{p:#?}"
    );
    // an impossible combination: no initial or start rule on top
    let p = problems_of(&BOUNCING_BALL.replacen(
        "causality=\"parameter\" variability=\"fixed\"",
        "causality=\"parameter\" variability=\"continuous\"",
        1,
    ));
    assert_eq!(
        p.iter().map(|p| p.rule).collect::<Vec<_>>(),
        ["causality-variability"],
        "{p:#?}"
    );
}

#[test]
fn the_outputs_must_be_listed_in_the_order_of_model_variables() {
    let swapped = BOUNCING_BALL.replacen(
        "<Output valueReference=\"1\"/>\n    <Output valueReference=\"3\"/>",
        "<Output valueReference=\"3\"/>\n    <Output valueReference=\"1\"/>",
        1,
    );
    let p = problems_of(&swapped);
    assert_eq!(p.len(), 1, "{p:#?}");
    assert_eq!((p[0].rule, p[0].line), ("outputs", Some(49)));
    assert!(p[0].message.contains("order"), "{p:#?}");
}

#[test]
fn a_dimension_must_name_an_integer_structural_parameter_or_constant() {
    let p = problems_of(&ARRAYS.replacen(
        "<Dimension valueReference=\"2\"/>",
        "<Dimension valueReference=\"3\"/>",
        1,
    ));
    let d: Vec<_> = p.iter().filter(|p| p.rule == "dimension").collect();
    assert_eq!(d.len(), 1, "{p:#?}");
    assert!(
        d[0].message
            .contains("refers to \"gain\", an array of Float64 with causality parameter"),
        "{p:#?}"
    );
    let p = problems_of(&ARRAYS.replacen("<Dimension start=\"4\"/>", "<Dimension/>", 1));
    assert!(
        p.iter()
            .any(|p| p.rule == "dimension" && p.message.contains("neither")),
        "{p:#?}"
    );
}

#[test]
fn an_array_may_have_one_start_value_for_all_its_elements() {
    let p = problems_of(&ARRAYS.replacen("start=\"0.1 0.2 0.3\"", "start=\"0.5\"", 1));
    assert_eq!(p, []);
}

#[test]
fn warnings_are_for_what_a_master_does_not_use_and_errors_for_the_rest() {
    let range =
        problems_of(&BOUNCING_BALL.replacen("start=\"0.7\" min=\"0.5\"", "start=\"0.2\" min=\"0.5\"", 1));
    assert!(
        range
            .iter()
            .all(|p| p.severity == Severity::Warning && !p.is_error()),
        "{range:#?}"
    );
    let vr = problems_of(&MINIMAL.replacen(
        VARS,
        "<ModelVariables>\n<Float64 name=\"z\" valueReference=\"1\"/>\n",
        1,
    ));
    assert!(
        vr.iter()
            .any(|p| p.rule == "unique-value-reference" && p.is_error()),
        "{vr:#?}"
    );
}

#[test]
fn a_description_built_in_code_is_checked_without_lines() {
    let mut md = built();
    md.variables.push(Variable {
        causality: Causality::Input,
        ..Variable::new("w", 99, VarType::Int32)
    });
    let p = validate(&md);
    assert_eq!(p.len(), 1, "{p:#?}");
    assert_eq!((p[0].rule, p[0].line), ("start-required", None));
    assert!(
        p[0].to_string().starts_with("variable \"w\" has no start value"),
        "{}",
        p[0]
    );
}

#[test]
fn the_initial_unknowns_an_exporter_writes_are_those_the_rules_expect() {
    assert_eq!(
        parse(BOUNCING_BALL).unwrap().expected_initial_unknowns(),
        [2, 4],
        "the derivatives"
    );
    assert_eq!(
        parse(ARRAYS).unwrap().expected_initial_unknowns(),
        [5, 6],
        "the outputs"
    );
    assert_eq!(built().expected_initial_unknowns(), [3, 17]);
    // a clocked output is computed when its clock ticks, not in Initialization Mode
    let clocked = MINIMAL
        .replacen(
            VARS,
            "<ModelVariables>\n<Clock name=\"tick\" valueReference=\"9\" causality=\"input\" variability=\"discrete\"/>\n",
            1,
        )
        .replacen("causality=\"output\"", "causality=\"output\" variability=\"discrete\" clocks=\"9\"", 1)
        .replacen("    <InitialUnknown valueReference=\"1\"/>\n", "", 1);
    let md = parse(&clocked).unwrap();
    assert_eq!(md.expected_initial_unknowns(), [0u32; 0]);
    assert_eq!(validate(&md), []);
}

#[test]
fn a_description_read_and_then_changed_in_code_is_still_checked() {
    let mut md = parse(MINIMAL).unwrap();
    md.variables.push(Variable {
        causality: Causality::Parameter,
        variability: crate::Variability::Fixed,
        ..Variable::new("k", 5, VarType::Float64)
    });
    let p = validate(&md);
    assert_eq!(
        p.iter().map(|p| (p.rule, p.line)).collect::<Vec<_>>(),
        [("start-required", None)],
        "{p:#?}"
    );
    md.variables.clear();
    let p = validate(&md);
    assert!(p.iter().any(|p| p.rule == "independent"), "{p:#?}");
}

#[test]
fn no_edit_of_a_sample_makes_the_reader_the_rules_or_the_writer_panic() {
    let mut edits = 0;
    for sample in [BOUNCING_BALL, ARRAYS] {
        let lines: Vec<&str> = sample.lines().collect();
        let mut variants = Vec::new();
        for i in 0..lines.len() {
            // a line left out
            variants.push([&lines[..i], &lines[i + 1..]].concat().join("\n"));
        }
        // each attribute value emptied, made a word, made a huge number
        let quotes: Vec<usize> = sample.match_indices('"').map(|(i, _)| i).collect();
        for pair in quotes.chunks(2).filter(|p| p.len() == 2) {
            for value in ["", "x", "99999999999999999999", "-1", "0"] {
                variants.push(format!("{}{value}{}", &sample[..pair[0] + 1], &sample[pair[1]..]));
            }
        }
        for xml in variants {
            edits += 1;
            if let Ok(md) = parse(&xml) {
                let problems = validate(&md);
                let again = parse(&write(&md)).expect("what is written is well-formed");
                // what was written says what was read, problems aside
                assert_eq!(super::normalized(&again), super::normalized(&md), "{problems:#?}");
            }
        }
    }
    assert!(edits > 1000, "{edits}");
}
