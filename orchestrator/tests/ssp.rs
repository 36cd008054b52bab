//! SSP 1.0 export and import (`cosim::ssp`, `orchestrator export-ssp`,
//! `orchestrator run FILE.ssp`): the exported archive's layout, export → import → run gives a
//! byte-identical results.csv, .ssv files and system-level bindings, other tools' SSPs,
//! and unsupported SSP features reported by name.
//!
//! These tests run the real FMUs: `cargo build --release --workspace` first.

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Command;

use cosim::scenario::StartValue;
use cosim::ssp::{self, ImportOptions};
use cosim::{exit_code, Algorithm, RunOptions, Scenario};
use formation_study::run_scenario;

fn run_to(sc: &Scenario, dir: &Path) -> PathBuf {
    let out = run_scenario(
        sc,
        &RunOptions {
            out_dir: Some(dir.to_path_buf()),
            ..Default::default()
        },
    )
    .expect("the scenario runs");
    assert!(out.complete, "run stopped early: {:?}", out.reason);
    out.results_csv.clone()
}

/// The paper scenario exported to `<dir>/paper.ssp`.
fn export_paper(dir: &Path) -> PathBuf {
    let p = dir.join("paper.ssp");
    let s = ssp::export_ssp(&formation_study::study::paper().unwrap(), &p).expect("export");
    assert_eq!(s.components, 10);
    assert_eq!(s.connections, 230);
    p
}

fn read_entry(archive: &Path, name: &str) -> Vec<u8> {
    let mut z = zip::ZipArchive::new(std::fs::File::open(archive).unwrap()).unwrap();
    let mut e = z
        .by_name(name)
        .unwrap_or_else(|_| panic!("{} has no {name}", archive.display()));
    let mut b = Vec::new();
    e.read_to_end(&mut b).unwrap();
    b
}

fn ssd_text(archive: &Path) -> String {
    String::from_utf8(read_entry(archive, "SystemStructure.ssd")).unwrap()
}

/// Copies `src` to `dst` with SystemStructure.ssd replaced by `edit(ssd)` and `extra`
/// entries added.
fn rewrite(src: &Path, dst: &Path, edit: impl FnOnce(String) -> String, extra: &[(&str, &[u8])]) {
    let mut z = zip::ZipArchive::new(std::fs::File::open(src).unwrap()).unwrap();
    let mut w = zip::ZipWriter::new(std::fs::File::create(dst).unwrap());
    let opts = zip::write::SimpleFileOptions::default();
    for i in 0..z.len() {
        let e = z.by_index(i).unwrap();
        if e.name() == "SystemStructure.ssd" {
            continue;
        }
        w.raw_copy_file(e).unwrap();
    }
    w.start_file("SystemStructure.ssd", opts).unwrap();
    w.write_all(edit(ssd_text(src)).as_bytes()).unwrap();
    for (name, bytes) in extra {
        w.start_file(*name, opts).unwrap();
        w.write_all(bytes).unwrap();
    }
    w.finish().unwrap();
}

fn import(path: &Path, extract: &Path) -> anyhow::Result<Scenario> {
    ssp::import_ssp(
        path,
        &ImportOptions {
            extract_dir: extract.to_path_buf(),
            resolver: formation_study::study::resolver(),
            ..Default::default()
        },
    )
}

/// The text of the `<ssd:Component name="{name}" …>…</ssd:Component>` element.
fn component_span(ssd: &str, name: &str) -> (usize, usize) {
    let start = ssd
        .find(&format!("<ssd:Component name=\"{name}\""))
        .unwrap_or_else(|| panic!("no component {name}"));
    let end = start + ssd[start..].find("</ssd:Component>").unwrap() + "</ssd:Component>".len();
    (start, end)
}

fn start_values(sc: &Scenario, inst: &str) -> BTreeMap<String, StartValue> {
    sc.instances
        .iter()
        .find(|i| i.name == inst)
        .unwrap()
        .start
        .clone()
}

#[test]
fn exported_ssd_has_the_ssp_layout() {
    let dir = tempfile::tempdir().unwrap();
    let p = export_paper(dir.path());
    let names: Vec<String> = zip::ZipArchive::new(std::fs::File::open(&p).unwrap())
        .unwrap()
        .file_names()
        .map(str::to_owned)
        .collect();
    for n in [
        "SystemStructure.ssd",
        "resources/network.fmu",
        "resources/uav.fmu",
        "resources/ugv.fmu",
    ] {
        assert!(names.iter().any(|x| x == n), "{n} in {names:?}");
    }
    // every resource is an FMU the orchestrator accepts
    for n in names.iter().filter(|n| n.ends_with(".fmu")) {
        let f = dir.path().join(n.replace('/', "_"));
        std::fs::write(&f, read_entry(&p, n)).unwrap();
        cosim::fmu::inspect(&f).expect("an FMU");
    }
    let ssd = ssd_text(&p);
    for ns in [
        r#"xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription""#,
        r#"xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon""#,
        r#"xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues""#,
        r#"xmlns:ssb="http://ssp-standard.org/SSP1/SystemStructureSignalDictionary""#,
        r#"xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping""#,
        r#"version="1.0""#,
    ] {
        assert!(ssd.contains(ns), "{ns}");
    }
    assert_eq!(ssd.matches("<ssd:Component ").count(), 10);
    assert_eq!(
        ssd.matches(r#"type="application/x-fmu-sharedlibrary" source="resources/uav.fmu""#)
            .count(),
        5
    );
    assert_eq!(ssd.matches("<ssd:Connection ").count(), 230);
    // 5 UAVs × 21 inputs + 4 UGVs × 14 + the network's 69, every one connected, and the
    // certified law's 3 per dimension (5 × 9 + 4 × 6), which the paper's law leaves open
    assert_eq!(ssd.matches(r#"kind="input""#).count(), 230 + 69);
    assert!(ssd.contains(r#"kind="output""#) && ssd.contains(r#"kind="parameter""#));
    assert!(ssd.contains("<ssc:Real/>") && !ssd.contains("<ssc:String/>"));
    // start values: one parameter set per agent, none for the network
    assert_eq!(ssd.matches("<ssd:ParameterBinding>").count(), 9);
    assert_eq!(ssd.matches("<ssv:Parameter ").count(), 54);
    let (a, b) = component_span(&ssd, "uav1");
    let uav1 = &ssd[a..b];
    assert!(uav1.contains(r#"<ssv:ParameterSet version="1.0" name="uav1">"#));
    assert!(uav1.contains(r#"<ssv:Parameter name="h_phase">"#));
    assert!(uav1.contains(r#"<ssv:Real value="1.2566370614359172"/>"#));
    assert!(ssd.contains(r#"<ssd:DefaultExperiment startTime="0.001" stopTime="40.0">"#));
    assert!(ssd.contains(r#"<ssc:Annotation type="org.formation-fmu.cosim">"#));
    assert!(ssd.contains(r#"stepSize="0.001" algorithm="gauss-seidel" recordInterval="0.01""#));
    // deterministic: the same scenario gives the same archive
    let again = dir.path().join("again.ssp");
    ssp::export_ssp(&formation_study::study::paper().unwrap(), &again).unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), std::fs::read(&again).unwrap());
}

#[test]
fn export_import_run_gives_a_byte_identical_results_csv() {
    let dir = tempfile::tempdir().unwrap();
    let sc = formation_study::study::paper().unwrap();
    let p = export_paper(dir.path());
    let back = import(&p, &dir.path().join("x")).expect("import");
    assert_eq!(back.instances.len(), sc.instances.len());
    for (a, b) in back.instances.iter().zip(&sc.instances) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.fmu, b.fmu, "FMU keys come from resources/<key>.fmu");
        assert_eq!(a.start, b.start, "{}", a.name);
    }
    assert_eq!(back.connections, sc.connections);
    assert_eq!(back.experiment, sc.experiment);
    assert_eq!(back.record, sc.record);
    assert_eq!(
        formation_study::study::network_table(&back),
        Some(formation_study::study::network_config(&sc))
    );
    assert_eq!(back.fmus["uav"], "resources/uav.fmu");

    let direct = run_to(&sc, &dir.path().join("direct"));
    let imported = run_to(&back, &dir.path().join("imported"));
    let (a, b) = (std::fs::read(&direct).unwrap(), std::fs::read(&imported).unwrap());
    assert!(a.len() > 1_000_000, "the full 40 s run");
    assert!(
        a == b,
        "results.csv differs between the direct and the imported run"
    );
}

#[test]
fn cli_export_ssp_and_run_ssp() {
    let dir = tempfile::tempdir().unwrap();
    let exe = env!("CARGO_BIN_EXE_orchestrator");
    let sh = |args: &[&str]| {
        let o = Command::new(exe)
            .args(args)
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "orchestrator {args:?}: {}\n{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let said = sh(&["export-ssp", "--out", "sys/paper.ssp"]);
    assert!(
        said.contains("10 components") && said.contains("230 connections"),
        "{said}"
    );
    let common = ["--algorithm", "jacobi", "--stop", "5.001", "--quiet"];
    sh(&[&["run", "--out", "direct"][..], &common[..]].concat());
    sh(&[&["run", "sys/paper.ssp", "--out", "imported"][..], &common[..]].concat());
    let a = std::fs::read(dir.path().join("direct/results.csv")).unwrap();
    let b = std::fs::read(dir.path().join("imported/results.csv")).unwrap();
    assert!(a == b, "results.csv differs");
    assert!(dir.path().join("imported/ssp/resources/uav.fmu").is_file());
    // the effective scenario written next to the results reproduces the run from the
    // extracted FMUs
    let eff = std::fs::read_to_string(dir.path().join("imported/scenario.toml")).unwrap();
    assert!(eff.contains("imported/ssp/resources/uav.fmu"), "{eff}");
    // the default output folder is out/<ssp stem>, with the FMUs extracted into it
    sh(&["run", "sys/paper.ssp", "--stop", "0.101", "--quiet"]);
    assert!(dir.path().join("out/paper/results.csv").is_file());
    assert!(dir.path().join("out/paper/ssp/resources/network.fmu").is_file());
}

#[test]
fn ssv_files_and_system_level_bindings() {
    let dir = tempfile::tempdir().unwrap();
    let p = export_paper(dir.path());
    let edited = dir.path().join("edited.ssp");
    let mut ssv = String::new();
    rewrite(
        &p,
        &edited,
        |ssd| {
            // uav1: its inline parameter set moves to resources/params/uav1.ssv
            let (a, b) = component_span(&ssd, "uav1");
            let comp = &ssd[a..b];
            let ps = comp.find("<ssv:ParameterSet").unwrap();
            let pe = comp.find("</ssv:ParameterSet>").unwrap() + "</ssv:ParameterSet>".len();
            ssv = format!(
                "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{}",
                comp[ps..pe].replacen(
                    "<ssv:ParameterSet ",
                    "<ssv:ParameterSet xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" ",
                    1
                )
            );
            let bs = comp.find("<ssd:ParameterBinding>").unwrap();
            let be = comp.find("</ssd:ParameterBinding>").unwrap() + "</ssd:ParameterBinding>".len();
            let new_comp = format!(
                "{}<ssd:ParameterBinding source=\"resources/params/uav1.ssv\"/>{}",
                &comp[..bs],
                &comp[be..]
            );
            // a system-level binding with a prefix overrides uav2.x0 and sets uav2.k1
            let system_binding = r#"<ssd:ParameterBindings>
      <ssd:ParameterBinding prefix="uav2.">
        <ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="overrides">
            <ssv:Parameters>
              <ssv:Parameter name="x0"><ssv:Real value="-7.5"/></ssv:Parameter>
              <ssv:Parameter name="k1"><ssv:Real value="2.5" unit="1/s"/></ssv:Parameter>
              <ssv:Parameter name="reference"><ssv:String value="leader"/></ssv:Parameter>
            </ssv:Parameters>
          </ssv:ParameterSet>
        </ssd:ParameterValues>
      </ssd:ParameterBinding>
    </ssd:ParameterBindings>
    <ssd:Elements>"#;
            format!("{}{new_comp}{}", &ssd[..a], &ssd[b..]).replacen("<ssd:Elements>", system_binding, 1)
        },
        &[],
    );
    // the .ssv is added in a second pass (its text comes from the first)
    let edited2 = dir.path().join("edited2.ssp");
    rewrite(
        &edited,
        &edited2,
        |s| s,
        &[("resources/params/uav1.ssv", ssv.as_bytes())],
    );

    let orig = formation_study::study::paper().unwrap();
    let sc = import(&edited2, &dir.path().join("x")).expect("import");
    assert_eq!(start_values(&sc, "uav1"), start_values(&orig, "uav1"));
    let uav2 = start_values(&sc, "uav2");
    assert_eq!(uav2["x0"], StartValue::Float(-7.5));
    assert_eq!(uav2["k1"], StartValue::Float(2.5));
    assert_eq!(uav2["reference"], StartValue::Str("leader".into()));
    assert_eq!(uav2["y0"], start_values(&orig, "uav2")["y0"]);

    // a missing .ssv is an error naming it
    let e = import(&edited, &dir.path().join("y")).unwrap_err();
    assert_eq!(exit_code(&e), 2);
    assert!(format!("{e:#}").contains("resources/params/uav1.ssv"), "{e:#}");
}

#[test]
fn unsupported_features_are_reported_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let p = export_paper(dir.path());
    let bad = dir.path().join("bad.ssp");
    rewrite(
        &p,
        &bad,
        |ssd| {
            let ssd = ssd
                // a nested system
                .replacen(
                    "<ssd:Elements>",
                    "<ssd:Elements>\n<ssd:System name=\"sub\"/>",
                    1,
                )
                // a signal dictionary
                .replacen(
                    "</ssd:Connections>",
                    "</ssd:Connections>\n<ssd:SignalDictionaries><ssd:SignalDictionary name=\"d\"/></ssd:SignalDictionaries>",
                    1,
                )
                // a parameter mapping
                .replacen(
                    "</ssd:ParameterValues>",
                    "</ssd:ParameterValues>\n<ssd:ParameterMapping source=\"resources/m.ssm\"/>",
                    1,
                )
                // a transformation on a connection
                .replacen(
                    r#"endConnector="xi_p_x"/>"#,
                    r#"endConnector="xi_p_x"><ssc:LinearTransformation factor="2"/></ssd:Connection>"#,
                    1,
                );
            // a unit conversion: uav1.x0 given in mm (the FMU uses m)
            let (a, _) = component_span(&ssd, "uav1");
            let i = a + ssd[a..].find(r#"<ssv:Parameter name="x0">"#).unwrap();
            let j = i + ssd[i..].find("/>").unwrap();
            format!(
                "{}<ssv:Parameter name=\"x0\">\n<ssv:Real value=\"1000.0\" unit=\"mm\"{}",
                &ssd[..i],
                &ssd[j..]
            )
        },
        &[],
    );
    let e = import(&bad, &dir.path().join("x")).unwrap_err();
    assert_eq!(exit_code(&e), 2);
    let msg = format!("{e:#}");
    for feature in [
        "nested systems",
        "signal dictionaries",
        "parameter mappings",
        "connection transformations (ssc:LinearTransformation)",
        "unit conversions of parameter values (uav1.x0 given in \"mm\"",
    ] {
        assert!(msg.contains(feature), "{feature:?} in:\n{msg}");
    }
    assert!(msg.contains("bad.ssp"), "{msg}");
    assert!(msg.contains("line "), "{msg}");

    // connections to the system's own connectors, Model Exchange, nested SSPs, URLs
    let bad2 = dir.path().join("bad2.ssp");
    rewrite(
        &p,
        &bad2,
        |ssd| {
            ssd.replacen(
                r#"startElement="network" startConnector="a1_xi_p_x" "#,
                r#"startConnector="u" "#,
                1,
            )
            .replacen(
                r#"source="resources/ugv.fmu" implementation="CoSimulation""#,
                r#"source="resources/ugv.fmu" implementation="ModelExchange""#,
                1,
            )
            .replacen(
                "<ssd:Elements>",
                "<ssd:Elements><ssd:Component name=\"other\" type=\"application/x-ssp-package\" \
                 source=\"https://example.org/other.ssp\"/>",
                1,
            )
        },
        &[],
    );
    let msg = format!("{:#}", import(&bad2, &dir.path().join("y")).unwrap_err());
    for feature in [
        "connections to the system's own connectors",
        "Model Exchange components",
        "components of type \"application/x-ssp-package\" (a nested SSP)",
        "component sources given by a URI scheme",
    ] {
        assert!(msg.contains(feature), "{feature:?} in:\n{msg}");
    }
}

#[test]
fn inconsistencies_with_the_fmus_are_listed() {
    let dir = tempfile::tempdir().unwrap();
    let p = export_paper(dir.path());
    let bad = dir.path().join("bad.ssp");
    rewrite(
        &p,
        &bad,
        |ssd| {
            ssd.replacen(
                r#"<ssd:Connector name="xi_p_x" kind="input">"#,
                r#"<ssd:Connector name="xi_px" kind="input">"#,
                1,
            )
            .replacen(
                r#"<ssv:Parameter name="h_radius">"#,
                r#"<ssv:Parameter name="h_raduis">"#,
                1,
            )
            .replacen(
                r#"<ssd:Connector name="pos_x" kind="output">"#,
                r#"<ssd:Connector name="pos_x" kind="input">"#,
                1,
            )
        },
        &[],
    );
    let msg = format!("{:#}", import(&bad, &dir.path().join("x")).unwrap_err());
    assert!(msg.contains("does not match its FMUs"), "{msg}");
    assert!(
        msg.contains(r#"connector "xi_px""#) && msg.contains("did you mean `xi_p_x`"),
        "{msg}"
    );
    assert!(
        msg.contains(r#""h_raduis""#) && msg.contains("did you mean `h_radius`"),
        "{msg}"
    );
    assert!(
        msg.contains(r#"pos_x has kind="input", but the FMU variable is an output"#),
        "{msg}"
    );
}

#[test]
fn the_step_comes_from_the_annotation_another_tool_or_the_step_option() {
    let dir = tempfile::tempdir().unwrap();
    let p = export_paper(dir.path());
    // every annotation: ours (in the default experiment) and OMSimulator's (on the system)
    let strip = |mut ssd: String| {
        while let Some(a) = ssd.find("<ssd:Annotations>") {
            let b = a + ssd[a..].find("</ssd:Annotations>").unwrap() + "</ssd:Annotations>".len();
            ssd.replace_range(a..b, "");
        }
        ssd
    };
    let plain = dir.path().join("plain.ssp");
    rewrite(&p, &plain, strip, &[]);
    let e = import(&plain, &dir.path().join("x")).unwrap_err();
    assert_eq!(exit_code(&e), 2);
    let msg = format!("{e:#}");
    assert!(msg.contains("--step"), "{msg}");
    assert!(msg.contains("org.formation-fmu.cosim"), "{msg}");
    let sc = ssp::import_ssp(
        &plain,
        &ImportOptions {
            extract_dir: dir.path().join("x"),
            step: Some(0.002),
            stop: Some(1.001),
            resolver: formation_study::study::resolver(),
        },
    )
    .unwrap();
    assert_eq!((sc.experiment.step, sc.experiment.stop), (0.002, 1.001));
    assert_eq!(sc.experiment.algorithm, Algorithm::GaussSeidel);
    assert_eq!(sc.record.interval, None);
    assert!(sc.extensions.is_empty());

    // OMSimulator's way of writing the step
    let oms = dir.path().join("oms.ssp");
    rewrite(
        &p,
        &oms,
        |ssd| {
            strip(ssd).replacen(
                "</ssd:System>",
                r#"<ssd:Annotations><ssc:Annotation type="org.openmodelica"><oms:Annotations xmlns:oms="https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"><oms:SimulationInformation><oms:FixedStepMaster description="oms-ma" stepSize="0.003"/></oms:SimulationInformation></oms:Annotations></ssc:Annotation></ssd:Annotations></ssd:System>"#,
                1,
            )
        },
        &[],
    );
    let sc = import(&oms, &dir.path().join("y")).unwrap();
    assert_eq!(sc.experiment.step, 0.003);
    assert_eq!(sc.experiment.stop, 40.0);
}

/// An SSP written by hand the way another tool might: a default namespace, other prefixes,
/// `type` left to its default, a component without connectors, a percent-encoded source,
/// geometry, no step or stop time (given with the options).
#[test]
fn imports_and_runs_a_foreign_ssp() {
    let dir = tempfile::tempdir().unwrap();
    let p = export_paper(dir.path());
    let uav = read_entry(&p, "resources/uav.fmu");
    let ssd = r#"<?xml version="1.0" encoding="UTF-8"?>
<SystemStructureDescription xmlns="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:c="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:v="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    version="1.0" name="solo">
  <System name="root">
    <Elements>
      <Component name="drone" source="./resources/my%20uav.fmu">
        <ParameterBindings>
          <ParameterBinding>
            <ParameterValues>
              <v:ParameterSet version="1.0" name="p">
                <v:Parameters>
                  <v:Parameter name="x0"><v:Real value="2"/></v:Parameter>
                  <v:Parameter name="reference"><v:String value="leader"/></v:Parameter>
                </v:Parameters>
              </v:ParameterSet>
            </ParameterValues>
          </ParameterBinding>
        </ParameterBindings>
      </Component>
    </Elements>
    <SystemGeometry x1="0" y1="0" x2="1" y2="1"/>
  </System>
  <DefaultExperiment startTime="0.01"/>
</SystemStructureDescription>"#;
    let solo = dir.path().join("solo.ssp");
    {
        let mut w = zip::ZipWriter::new(std::fs::File::create(&solo).unwrap());
        let o = zip::write::SimpleFileOptions::default();
        w.start_file("SystemStructure.ssd", o).unwrap();
        w.write_all(ssd.as_bytes()).unwrap();
        w.start_file("resources/my uav.fmu", o).unwrap();
        w.write_all(&uav).unwrap();
        w.finish().unwrap();
    }
    let sc = ssp::import_ssp(
        &solo,
        &ImportOptions {
            extract_dir: dir.path().join("x"),
            step: Some(0.01),
            stop: Some(0.5),
            resolver: formation_study::study::resolver(),
        },
    )
    .expect("import");
    assert_eq!(sc.instances[0].name, "drone");
    assert_eq!(sc.instances[0].fmu, "my uav");
    assert_eq!(sc.instances[0].start["x0"], StartValue::Float(2.0));
    assert!(sc.connections.is_empty());
    let csv = run_to(&sc, &dir.path().join("run"));
    let text = std::fs::read_to_string(csv).unwrap();
    assert!(text.starts_with("time,drone.zeta_p_x,"), "{}", &text[..80]);
    assert_eq!(text.lines().count(), 1 + 50, "t = 0.01, 0.02, …, 0.5");
    // without a stop time the import says how to give one
    let e = ssp::import_ssp(
        &solo,
        &ImportOptions {
            extract_dir: dir.path().join("y"),
            step: Some(0.01),
            stop: None,
            resolver: formation_study::study::resolver(),
        },
    )
    .unwrap_err();
    assert!(format!("{e:#}").contains("--stop"), "{e:#}");
}

/// A scenario whose [fmus] are files: the archive holds those files, byte for byte.
#[test]
fn exports_the_scenarios_own_fmu_files() {
    let dir = tempfile::tempdir().unwrap();
    let fmus = dir.path().join("fmus");
    formation_study::pack::pack_builtin(&fmus, &formation_study::pack::NetworkConfig::paper()).unwrap();
    let toml = formation_study::study::PAPER_TOML
        .replace(r#"uav = "builtin:uav""#, r#"uav = "fmus/uav.fmu""#)
        .replace(r#"ugv = "builtin:ugv""#, r#"ugv = "fmus/ugv.fmu""#)
        .replace(
            r#"network = "builtin:network""#,
            r#"network = "fmus/network.fmu""#,
        );
    let file = dir.path().join("files.toml");
    std::fs::write(&file, toml).unwrap();
    let sc = formation_study::study::scenario_from_file(&file).unwrap();
    let p = dir.path().join("files.ssp");
    let s = ssp::export_ssp(&sc, &p).unwrap();
    assert_eq!(
        s.resources,
        ["resources/network.fmu", "resources/uav.fmu", "resources/ugv.fmu"]
    );
    for m in ["uav", "ugv", "network"] {
        assert_eq!(
            read_entry(&p, &format!("resources/{m}.fmu")),
            std::fs::read(fmus.join(format!("{m}.fmu"))).unwrap(),
            "{m}"
        );
    }
    let ssd = ssd_text(&p);
    assert!(ssd.contains(r#"name="files""#));
    // no builtin network and no [network]: no network configuration in the annotation
    assert!(!ssd.contains("<fc:Network") && !ssd.contains("<fc:Extension"));
    let back = import(&p, &dir.path().join("x")).unwrap();
    assert!(back.extensions.is_empty());
    assert_eq!(back.connections, sc.connections);
}

#[test]
fn helpers() {
    for x in [0.001, 40.0, 1e-7, 1e300, -2.5, 1.2566370614359172, 0.1 + 0.2] {
        let s = ssp::xs_double(x);
        assert_eq!(fmi2_model::parse_xs_double(&s), Some(x), "{s}");
    }
    assert_eq!(ssp::xs_double(f64::INFINITY), "INF");
    assert_eq!(ssp::xs_double(f64::NAN), "NaN");
    assert!(ssp::is_ssp(Path::new("a/b.SSP")));
    assert!(!ssp::is_ssp(Path::new("a/b.toml")));
    let e = import(Path::new("/nonexistent/x.ssp"), Path::new("/tmp")).unwrap_err();
    assert!(format!("{e}").contains("does not exist"));
    let dir = tempfile::tempdir().unwrap();
    let not_zip = dir.path().join("n.ssp");
    std::fs::write(&not_zip, "hello").unwrap();
    let e = import(&not_zip, dir.path()).unwrap_err();
    assert!(format!("{e}").contains("not a zip archive"), "{e}");
}
