//! Bad input: every error names the file and the field (and the line, for scenarios), says
//! how to fix it, maps to exit code 2, and nothing panics.

mod common;

use std::path::Path;

use common::*;
use cosim::fmu::FmuFile;
use cosim::{exit_code, RunOptions};
use formation_study::run_scenario;
use formation_study::study::scenario_from_file;

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/scenarios");

/// Copies the fixture next to a freshly built lag.fmu, runs it, returns the error message.
fn scenario_error(fixture: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    build_fmu(d, "lag", &Variant::default());
    build_fixed_step_fmu(d);
    let p = dir.path().join(fixture);
    std::fs::copy(Path::new(FIXTURES).join(fixture), &p).unwrap();
    let res = scenario_from_file(&p).and_then(|sc| {
        run_scenario(
            &sc,
            &RunOptions {
                out_dir: Some(dir.path().join("out")),
                ..Default::default()
            },
        )
    });
    let err = match res {
        Ok(o) => panic!("{fixture}: expected an error, the run gave {o:?}"),
        Err(e) => e,
    };
    assert_eq!(exit_code(&err), 2, "{fixture}: input errors exit with 2: {err:#}");
    let msg = format!("{err:#}");
    assert!(
        msg.contains(fixture),
        "{fixture}: the message names the file: {msg}"
    );
    msg
}

fn has(msg: &str, needles: &[&str]) {
    for n in needles {
        assert!(msg.contains(n), "missing {n:?} in: {msg}");
    }
}

#[test]
fn unknown_key_with_suggestion() {
    let m = scenario_error("unknown_key.toml");
    has(
        &m,
        &["line 8", "algoritm", "did you mean `algorithm`", "[experiment]"],
    );
}

#[test]
fn malformed_toml() {
    let m = scenario_error("malformed.toml");
    has(&m, &["line 4"]);
}

#[test]
fn connection_to_unknown_variable() {
    let m = scenario_error("unknown_variable.toml");
    has(
        &m,
        &[
            "line 2",
            "connections[0]",
            "no variable \"yy\"",
            "did you mean `y`",
        ],
    );
}

#[test]
fn input_fed_twice() {
    let m = scenario_error("input_fed_twice.toml");
    has(&m, &["line 3", "connections[1]", "already fed", "line 2", "b.u"]);
}

#[test]
fn connection_to_a_parameter() {
    let m = scenario_error("connection_to_parameter.toml");
    has(&m, &["line 2", "`b.k` is a parameter, not an input"]);
}

#[test]
fn connection_from_an_input() {
    let m = scenario_error("connection_from_input.toml");
    has(&m, &["line 2", "`a.u` is an input, not an output"]);
}

#[test]
fn connection_type_mismatch() {
    let m = scenario_error("type_mismatch.toml");
    has(&m, &["line 2", "type mismatch", "Real", "Integer"]);
}

#[test]
fn wrong_start_value_type() {
    let m = scenario_error("wrong_start_type.toml");
    has(&m, &["line 16", "instances[1].start.k", "is a Real", "a string"]);
}

#[test]
fn start_value_out_of_range() {
    let m = scenario_error("start_out_of_range.toml");
    has(&m, &["line 16", "instances[1].start.k", "max = 100", "[0, 100]"]);
}

#[test]
fn integer_start_value_written_as_float() {
    let m = scenario_error("integer_start_as_float.toml");
    has(
        &m,
        &[
            "instances[1].start.n_in",
            "is an Integer",
            "without a decimal point",
        ],
    );
}

#[test]
fn start_value_on_an_output() {
    let m = scenario_error("start_on_output.toml");
    has(
        &m,
        &[
            "instances[1].start.x",
            "is an output",
            "only parameters and inputs",
        ],
    );
}

#[test]
fn step_does_not_divide_the_interval() {
    let m = scenario_error("step_does_not_divide.toml");
    has(&m, &["line 7", "experiment.step", "does not divide"]);
}

#[test]
fn negative_step() {
    let m = scenario_error("negative_step.toml");
    has(&m, &["line 7", "experiment.step", "must be > 0"]);
}

#[test]
fn stop_before_start() {
    let m = scenario_error("stop_before_start.toml");
    has(
        &m,
        &["line 6", "experiment.stop", "greater than experiment.start"],
    );
}

#[test]
fn record_interval_not_a_multiple() {
    let m = scenario_error("record_interval.toml");
    has(&m, &["line 9", "record.interval", "not a multiple"]);
}

#[test]
fn unknown_fmu_key() {
    let m = scenario_error("unknown_fmu_key.toml");
    has(
        &m,
        &["line 12", "instances[0].fmu", "\"lga\"", "did you mean `lag`"],
    );
}

#[test]
fn missing_fmu_file() {
    let m = scenario_error("missing_fmu_file.toml");
    has(&m, &["line 9", "fmus.lag", "missing.fmu", "does not exist"]);
}

#[test]
fn duplicate_instance_name() {
    let m = scenario_error("duplicate_instance.toml");
    has(&m, &["line 14", "instances[1].name", "used twice"]);
}

#[test]
fn incomplete_order() {
    let m = scenario_error("order_incomplete.toml");
    has(&m, &["line 8", "experiment.order", "missing: c"]);
}

/// Loads an FMU variant and returns the error message.
fn fmu_error(v: &Variant) -> String {
    let dir = tempfile::tempdir().unwrap();
    let p = build_fmu(dir.path(), "variant", v);
    let err = FmuFile::load(&p).and_then(|f| f.instantiate("i", false).map(|_| ()));
    let err = err.expect_err("expected the FMU to be rejected");
    assert_eq!(exit_code(&err), 2, "{err:#}");
    let m = format!("{err:#}");
    assert!(m.contains("variant.fmu"), "the message names the file: {m}");
    m
}

#[test]
fn fmu_without_co_simulation() {
    let xml = LAG_XML.replace("<CoSimulation", "<ModelExchange");
    let m = fmu_error(&Variant {
        xml: Some(xml),
        ..Default::default()
    });
    has(
        &m,
        &["no <CoSimulation> element", "Model Exchange", "export it with"],
    );
}

#[test]
fn fmu_without_linux64_binary() {
    let m = fmu_error(&Variant {
        no_binary: true,
        ..Default::default()
    });
    has(
        &m,
        &[
            "no binary for linux64",
            "binaries/linux64/lag.so",
            "modelIdentifier",
        ],
    );
}

#[test]
fn fmu_with_malformed_model_description() {
    let xml = LAG_XML.replace("</ModelVariables>", "");
    let m = fmu_error(&Variant {
        xml: Some(xml),
        ..Default::default()
    });
    has(&m, &["modelDescription.xml is malformed", "line "]);
}

#[test]
fn fmu_model_description_with_an_attribute_the_schema_does_not_have_is_refused() {
    // well-formed XML, but an attribute the FMI 2.0 schema does not have: fmpy's
    // simulate_fmu refuses it too (its XSD validation), so it is an error, found by the
    // project's own validation (the fmi crate's parser is no longer consulted)
    let xml = LAG_XML.replace(
        "<ScalarVariable name=\"x\"",
        "<ScalarVariable foo=\"1\" name=\"x\"",
    );
    let m = fmu_error(&Variant {
        xml: Some(xml),
        ..Default::default()
    });
    has(
        &m,
        &[
            "modelDescription.xml does not follow FMI 2.0",
            "foo",
            "[unknown-attribute]",
            "--no-validate",
        ],
    );
}

#[test]
fn fmu_of_another_fmi_version() {
    let xml = LAG_XML.replace("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\"");
    let m = fmu_error(&Variant {
        xml: Some(xml),
        ..Default::default()
    });
    has(&m, &["fmiVersion=\"3.0\"", "FMI 2.0"]);
}

#[test]
fn fmu_with_guid_mismatch() {
    let m = fmu_error(&Variant {
        binary_guid: Some("{00000000-0000-0000-0000-000000000000}".into()),
        ..Default::default()
    });
    has(
        &m,
        &[
            "instance 'i'",
            "returned NULL",
            "rejected the GUID/instantiation",
            LAG_GUID,
        ],
    );
}

#[test]
fn fmu_binary_missing_a_function() {
    let m = fmu_error(&Variant {
        omit_dostep: true,
        ..Default::default()
    });
    has(&m, &["does not export", "fmi2DoStep", "nm -D"]);
}

#[test]
fn not_a_zip_and_missing_model_description() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("junk.fmu");
    std::fs::write(&p, b"this is not a zip file").unwrap();
    let e = FmuFile::load(&p).unwrap_err();
    has(&format!("{e:#}"), &["junk.fmu", "not a zip archive"]);

    let p = dir.path().join("empty.fmu");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&p).unwrap());
    zip.start_file("readme.txt", zip::write::SimpleFileOptions::default())
        .unwrap();
    zip.finish().unwrap();
    let e = FmuFile::load(&p).unwrap_err();
    has(&format!("{e:#}"), &["empty.fmu", "no modelDescription.xml"]);
}

#[test]
fn unwritable_output_folder() {
    let dir = tempfile::tempdir().unwrap();
    build_fmu(dir.path(), "lag", &Variant::default());
    let p = dir.path().join("ok.toml");
    std::fs::copy(Path::new(FIXTURES).join("unknown_variable.toml"), &p).unwrap();
    let text = std::fs::read_to_string(&p).unwrap().replace("a.yy", "a.y");
    std::fs::write(&p, text).unwrap();
    let sc = scenario_from_file(&p).unwrap();
    // a file where the folder should be
    let blocker = dir.path().join("blocker");
    std::fs::write(&blocker, b"").unwrap();
    let err = run_scenario(
        &sc,
        &RunOptions {
            out_dir: Some(blocker.join("out")),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert_eq!(exit_code(&err), 2);
    has(&format!("{err:#}"), &["cannot create the output folder", "--out"]);
}
