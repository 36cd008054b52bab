//! Every FMU is validated on load (`fmi2_model::validate`): `run` and `simulate` refuse an
//! FMU whose modelDescription.xml has an error (what fmpy's simulate_fmu refuses too) with
//! exit code 2, naming each problem's line and rule, and run one with only warnings (what
//! fmpy simulates), printing them once; `--no-validate` runs any of them with a warning;
//! `info` lists the problems and still shows the rest. One variant of the C test FMU per
//! rule family.

mod common;

use std::path::Path;

use common::*;
use cosim::exit_code;
use cosim::fmu::{FmuFile, Validation};

/// A variant of the C FMU's modelDescription.xml that breaks one rule.
struct Broken {
    name: &'static str,
    /// Text of LAG_XML to replace, and its replacement.
    from: &'static str,
    to: &'static str,
    /// The rule id the problem must name.
    rule: &'static str,
    /// Text on the line the problem must name (in the changed file).
    on_line: &'static str,
    /// Whether the problem is an error (fmpy's simulate_fmu refuses the file) rather than a
    /// warning.
    refused: bool,
}

const BROKEN: &[Broken] = &[
    Broken {
        name: "causality_variability",
        from: r#"causality="parameter" variability="fixed" initial="exact" description="rate""#,
        to: r#"causality="parameter" variability="continuous" initial="exact" description="rate""#,
        rule: "causality-variability",
        on_line: r#"name="k""#,
        refused: true,
    },
    Broken {
        name: "outputs",
        from: "      <Unknown index=\"9\" dependencies=\"\"/>\n",
        to: "",
        rule: "outputs",
        on_line: r#"name="positive""#,
        refused: false,
    },
    Broken {
        name: "unknown_element",
        from: r#"<DefaultExperiment startTime="0" stopTime="2" stepSize="0.01"/>"#,
        to: "<DefaultExperiment startTime=\"0\" stopTime=\"2\" stepSize=\"0.01\"/>\n  <Extras/>",
        rule: "unknown-element",
        on_line: "<Extras/>",
        refused: true,
    },
    Broken {
        name: "start_forbidden",
        from: r#"initial="calculated" description="state"><Real/>"#,
        to: r#"initial="calculated" description="state"><Real start="1"/>"#,
        rule: "start-forbidden",
        on_line: r#"name="x""#,
        refused: true,
    },
    Broken {
        name: "duplicate_value_reference",
        from: r#"name="d" valueReference="5""#,
        to: r#"name="d" valueReference="4""#,
        rule: "value-reference",
        on_line: r#"name="d""#,
        refused: false,
    },
    Broken {
        name: "structure_index",
        from: "      <Unknown index=\"14\"/>\n    </InitialUnknowns>",
        to: "      <Unknown index=\"14\"/>\n      <Unknown index=\"42\"/>\n    </InitialUnknowns>",
        rule: "model-structure-index",
        on_line: r#"index="42""#,
        refused: true,
    },
    Broken {
        name: "unknown_unit",
        from: r#"unit="1/s" min="0""#,
        to: r#"unit="m/s" min="0""#,
        rule: "unit",
        on_line: r#"name="k""#,
        refused: true,
    },
    Broken {
        name: "unknown_declared_type",
        from: r#"<Real start="1" unit="1/s""#,
        to: r#"<Real declaredType="Rate" start="1" unit="1/s""#,
        rule: "declared-type",
        on_line: r#"name="k""#,
        refused: true,
    },
    Broken {
        name: "start_out_of_range",
        from: r#"<Real start="1" unit="1/s" min="0" max="100"/>"#,
        to: r#"<Real start="200" unit="1/s" min="0" max="100"/>"#,
        rule: "start-range",
        on_line: r#"name="k""#,
        refused: false,
    },
];

impl Broken {
    fn xml(&self) -> String {
        assert_eq!(
            LAG_XML.matches(self.from).count(),
            1,
            "{}: the text to replace",
            self.name
        );
        LAG_XML.replace(self.from, self.to)
    }

    /// "line N:" of the problem in the changed file.
    fn line(&self) -> String {
        let xml = self.xml();
        let n = xml
            .lines()
            .position(|l| l.contains(self.on_line))
            .unwrap_or_else(|| panic!("{}: no line with {:?}", self.name, self.on_line));
        format!("line {}:", n + 1)
    }

    /// `<dir>/<name>.fmu` and a scenario `<dir>/<name>.toml` with one instance of it.
    fn build(&self, dir: &Path) -> (String, String) {
        build_fmu(
            dir,
            self.name,
            &Variant {
                xml: Some(self.xml()),
                ..Default::default()
            },
        );
        let toml = format!(
            "[experiment]\nstart = 0.0\nstop = 0.5\nstep = 0.1\n[fmus]\nlag = \"{}.fmu\"\n\
             [[instances]]\nname = \"a\"\nfmu = \"lag\"\n",
            self.name
        );
        std::fs::write(dir.join(format!("{}.toml", self.name)), toml).unwrap();
        (format!("{}.fmu", self.name), format!("{}.toml", self.name))
    }

    /// The message names the file, the rule and the line.
    fn assert_named(&self, what: &str, text: &str) {
        for needle in [
            format!("{}.fmu", self.name),
            format!("[{}]", self.rule),
            self.line(),
        ] {
            assert!(
                text.contains(&needle),
                "{}: {what} lacks {needle:?}:\n{text}",
                self.name
            );
        }
    }
}

#[test]
fn run_and_simulate_refuse_each_broken_fmu_naming_its_rule_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for b in BROKEN.iter().filter(|b| b.refused) {
        let (fmu, toml) = b.build(d);
        let out = format!("{}_out.csv", b.name);
        let (code, _, err) = run_cli(&["simulate", &fmu, "--out", &out], d);
        assert_eq!(code, 2, "{}: simulate exits with 2: {err}", b.name);
        b.assert_named("simulate's error", &err);
        assert!(
            err.contains("does not follow FMI 2.0") && err.contains("--no-validate"),
            "{err}"
        );
        assert!(!d.join(&out).exists(), "{}: nothing ran", b.name);

        let run_out = format!("run_{}", b.name);
        let (code, _, err) = run_cli(&["run", &toml, "--out", &run_out, "--no-plots", "-q"], d);
        assert_eq!(code, 2, "{}: run exits with 2: {err}", b.name);
        b.assert_named("run's error", &err);
        assert!(
            !d.join(&run_out).join("results.csv").exists(),
            "{}: nothing ran",
            b.name
        );
    }
}

#[test]
fn run_and_simulate_run_each_fmu_fmpy_simulates_and_print_its_warning_once() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let warned: Vec<&Broken> = BROKEN.iter().filter(|b| !b.refused).collect();
    assert_eq!(
        warned.len(),
        3,
        "outputs, duplicate_value_reference, start_out_of_range"
    );
    for b in warned {
        let (fmu, _) = b.build(d);
        let out = format!("{}_out.csv", b.name);
        let (code, _, err) = run_cli(&["simulate", &fmu, "--out", &out], d);
        assert_eq!(code, 0, "{}: simulate runs it: {err}", b.name);
        b.assert_named("simulate's warning", &err);
        assert!(
            err.contains("warn") && err.contains("where fmpy and the FMI Library still run it"),
            "{err}"
        );
        assert!(d.join(&out).is_file());

        // two instances of the file: the warning is printed once
        let toml = format!(
            "[experiment]\nstart = 0.0\nstop = 0.5\nstep = 0.1\n[fmus]\nlag = \"{fmu}\"\n\
             [[instances]]\nname = \"a\"\nfmu = \"lag\"\n[[instances]]\nname = \"b\"\nfmu = \"lag\"\n"
        );
        let toml_path = format!("{}_twice.toml", b.name);
        std::fs::write(d.join(&toml_path), toml).unwrap();
        let run_out = format!("run_{}", b.name);
        let (code, _, err) = run_cli(&["run", &toml_path, "--out", &run_out, "--no-plots"], d);
        assert_eq!(code, 0, "{}: run runs it: {err}", b.name);
        assert_eq!(
            err.matches(&format!("[{}]", b.rule)).count(),
            1,
            "{}: printed once:\n{err}",
            b.name
        );
        assert!(d.join(&run_out).join("results.csv").is_file(), "{}", b.name);
    }
}

#[test]
fn no_validate_runs_each_broken_fmu_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for b in BROKEN {
        let (fmu, toml) = b.build(d);
        let out = format!("{}_out.csv", b.name);
        let (code, _, err) = run_cli(&["simulate", &fmu, "--out", &out, "--no-validate"], d);
        assert_eq!(code, 0, "{}: simulate --no-validate runs: {err}", b.name);
        assert!(err.contains("warn"), "{}: a warning: {err}", b.name);
        b.assert_named("simulate's warning", &err);
        assert!(d.join(&out).is_file());

        let run_out = format!("run_{}", b.name);
        let (code, _, err) = run_cli(
            &[
                "run",
                &toml,
                "--out",
                &run_out,
                "--no-plots",
                "-q",
                "--no-validate",
            ],
            d,
        );
        assert_eq!(code, 0, "{}: run --no-validate runs: {err}", b.name);
        assert!(d.join(&run_out).join("results.csv").is_file(), "{}", b.name);
    }
}

#[test]
fn the_library_refuses_or_keeps_the_problems_as_asked() {
    let dir = tempfile::tempdir().unwrap();
    let b = &BROKEN[0];
    b.build(dir.path());
    let path = dir.path().join(format!("{}.fmu", b.name));
    let err = FmuFile::load(&path).unwrap_err();
    assert_eq!(exit_code(&err), 2);
    b.assert_named("FmuFile::load's error", &format!("{err:#}"));
    let f = FmuFile::load_with(&path, Validation::Warn).unwrap();
    assert_eq!(f.problems().len(), 1, "{:?}", f.problems());
    assert_eq!(f.problems()[0].rule, b.rule);
    f.instantiate("a", false).unwrap();

    let (_d, lag) = lag_fmu();
    assert!(
        FmuFile::load(&lag).unwrap().problems().is_empty(),
        "the C test FMU is valid"
    );
}

#[test]
fn info_lists_the_problems_and_still_shows_the_rest() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for b in BROKEN {
        let (fmu, _) = b.build(d);
        let (code, out, err) = run_cli(&["info", &fmu], d);
        assert_eq!(code, 0, "{}: {err}", b.name);
        b.assert_named("info", &out);
        assert!(out.contains("does not follow FMI 2.0"), "{out}");
        let kind = if b.refused { "Errors (" } else { "Warnings (" };
        assert!(out.contains(kind), "{}: listed under {kind}: {out}", b.name);
        assert!(
            out.contains("Variables (14)") && out.contains("fail_at"),
            "the table: {out}"
        );

        let (code, out, _) = run_cli(&["info", &fmu, "--no-validate"], d);
        assert_eq!(code, 0);
        assert!(!out.contains(&format!("[{}]", b.rule)), "{out}");
        assert!(out.contains("Validation: skipped"), "{out}");
    }
    let (_d, lag) = lag_fmu();
    let (code, out, _) = run_cli(&["info", lag.to_str().unwrap()], d);
    assert_eq!(code, 0);
    assert!(
        out.contains("Validation: modelDescription.xml follows FMI 2.0"),
        "{out}"
    );
}

#[test]
fn the_projects_own_fmus_validate_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (code, _, err) = run_cli(
        &["run", "--stop", "1.001", "--out", "paper", "--no-plots", "-q"],
        d,
    );
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("FMI 2.0"), "no validation problem: {err}");
    let mut checked = 0;
    for e in std::fs::read_dir(d.join("paper").join("fmus")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "fmu") {
            let (code, out, err) = run_cli(&["info", p.to_str().unwrap()], d);
            assert_eq!(code, 0, "{err}");
            assert!(
                out.contains("Validation: modelDescription.xml follows FMI 2.0"),
                "{}: {out}",
                p.display()
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 3, "uav, ugv and network");
}

#[test]
fn no_validate_runs_a_description_the_fmi_crates_parser_refuses() {
    // an attribute the FMI 2.0 schema does not have: the fmi crate's parser refuses the
    // file, which used to stop the FMU before --no-validate could apply
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let xml = LAG_XML.replace(
        "<ScalarVariable name=\"x\"",
        "<ScalarVariable foo=\"1\" name=\"x\"",
    );
    build_fmu(
        d,
        "foo",
        &Variant {
            xml: Some(xml),
            ..Default::default()
        },
    );
    assert!(
        fmi::import::from_path::<fmi::fmi2::import::Fmi2Import>(d.join("foo.fmu")).is_err(),
        "the premise: the fmi crate's parser refuses it"
    );
    let (code, _, err) = run_cli(&["simulate", "foo.fmu", "--out", "foo.csv"], d);
    assert_eq!(
        code, 2,
        "an error without --no-validate (fmpy refuses it too): {err}"
    );
    assert!(err.contains("[unknown-attribute]"), "{err}");
    let (code, _, err) = run_cli(&["simulate", "foo.fmu", "--out", "foo.csv", "--no-validate"], d);
    assert_eq!(code, 0, "--no-validate runs it: {err}");
    assert!(
        err.contains("warn") && err.contains("[unknown-attribute]"),
        "{err}"
    );
    assert!(d.join("foo.csv").is_file());
}
