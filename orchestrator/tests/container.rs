//! The whole scenario as one FMU (`orchestrator export-fmu`, fmu-container): the container
//! steps its inner FMUs as `orchestrator run` does, so that `simulate` of the container
//! reproduces the run bit for bit at its communication points; its parameters reach the
//! inner instances; its claims equal the run's metrics; a scenario of foreign FMUs exports
//! too; and what it refuses, it refuses with a message.

mod common;

use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use common::*;
use cosim::{simulate_fmu, Scenario, SimulateOptions, StartValue};

/// Log messages of the FMUs (the containers) of this test process: (instance, message).
fn captured() -> &'static Mutex<Vec<(String, String)>> {
    static LOG: OnceLock<Mutex<Vec<(String, String)>>> = OnceLock::new();
    LOG.get_or_init(|| {
        struct Keep;
        impl log::Log for Keep {
            fn enabled(&self, _: &log::Metadata<'_>) -> bool {
                true
            }
            fn log(&self, r: &log::Record<'_>) {
                if r.module_path() == Some("logger") {
                    if let Ok(mut l) = captured().lock() {
                        l.push((r.target().to_owned(), r.args().to_string()));
                    }
                }
            }
            fn flush(&self) {}
        }
        assert!(cosim::fmu::install_logger(Keep, log::LevelFilter::Trace));
        Mutex::new(Vec::new())
    })
}

/// Exports `sc` as a container FMU at `<dir>/<name>.fmu` with the study's interface.
fn export(sc: &Scenario, dir: &Path, name: &str) -> PathBuf {
    let out = dir.join(format!("{name}.fmu"));
    let binary = formation_study::pack::library_dir()
        .unwrap()
        .join("libcontainer.so");
    fmu_container::export::export_fmu(
        sc,
        |back, models| formation_study::container::container_table(sc, back, models),
        &binary,
        &out,
    )
    .expect("export-fmu");
    out
}

/// `simulate` of the container FMU to `stop`, its CSV at `<dir>/<name>.csv`.
fn simulate(
    fmu: &Path,
    dir: &Path,
    name: &str,
    stop: f64,
    starts: &[(&str, StartValue)],
) -> anyhow::Result<(Vec<String>, Vec<Vec<f64>>)> {
    captured();
    let output = dir.join(format!("{name}.csv"));
    let out = simulate_fmu(
        fmu,
        &SimulateOptions {
            stop_time: Some(stop),
            start_values: starts.iter().map(|(n, v)| ((*n).to_owned(), v.clone())).collect(),
            output: Some(output.clone()),
            fmu_logging: true,
            ..Default::default()
        },
    )?;
    if !out.complete {
        anyhow::bail!("{}", out.reason.unwrap_or_default());
    }
    Ok(read_csv(&output))
}

/// Every container output that copies an inner variable (`uav1_pos_x` from `uav1.pos_x`)
/// equals results.csv's column at every row, bit for bit; returns how many values matched.
fn assert_same_as_run(fmu: &Path, c: &(Vec<String>, Vec<Vec<f64>>), results: &Path) -> usize {
    let md = cosim::fmu::inspect(fmu).unwrap().0;
    let spec: fmu_container::Resolved = {
        let f = std::fs::File::open(fmu).unwrap();
        let mut z = zip::ZipArchive::new(f).unwrap();
        let mut text = String::new();
        std::io::Read::read_to_string(&mut z.by_name("resources/container.toml").unwrap(), &mut text)
            .unwrap();
        toml::from_str(&text).unwrap()
    };
    assert_eq!(md.model_name, spec.model_name);
    let (rh, rr) = read_csv(results);
    let (ch, cr) = c;
    assert_eq!(
        cr.len(),
        rr.len(),
        "one container row per recorded row of the run"
    );
    let mut n = 0;
    for o in &spec.outputs {
        let fmu_container::spec::OutputKind::Source(src) = &o.kind else {
            continue;
        };
        let (ci, ri) = (col(ch, &o.name), col(&rh, src));
        for (k, (a, b)) in cr.iter().zip(&rr).enumerate() {
            // the importer's grid (start + k·H) and the run's (start + j·h) may differ in the
            // last bit; the values must not
            assert!(
                (a[0] - b[0]).abs() <= 1e-12 * b[0].abs().max(1.0),
                "row {k}: time {} vs {}",
                a[0],
                b[0]
            );
            assert_eq!(
                a[ci].to_bits(),
                b[ri].to_bits(),
                "{} at t = {}: container {} run {}",
                o.name,
                a[0],
                a[ci],
                b[ri]
            );
            n += 1;
        }
    }
    n
}

fn metric(dir: &Path, key: &str) -> f64 {
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    m[key]
        .as_f64()
        .unwrap_or_else(|| panic!("metrics.json has no number {key}"))
}

#[test]
fn the_paper_container_reproduces_the_run_bit_for_bit_with_its_claims() {
    let dir = tempfile::tempdir().unwrap();
    let mut sc = formation_study::study::paper().unwrap();
    let fmu = export(&sc, dir.path(), "formation");
    // the paper's run to 3 s, with the container's communication step (its record interval)
    sc.experiment.stop = 3.001;
    let run = run_complete(&sc, &dir.path().join("run"));
    let c = simulate(&fmu, dir.path(), "container", 3.001, &[]).unwrap();
    let n = assert_same_as_run(&fmu, &c, &run.results_csv);
    // positions and formation errors of 5 UAVs (x, y, z) and 4 UGVs (x, y), the leader
    assert_eq!(n, (2 * 23 + 3) * 301, "compared {n} values");
    let last = c.1.last().unwrap();
    assert_eq!(
        last[col(&c.0, "observer_max_ratio")].to_bits(),
        metric(&run.out_dir, "observer_max_ratio").to_bits(),
        "the claim so far at the end is the run's metric"
    );
    assert_eq!(
        last[col(&c.0, "vppb_violations")],
        metric(&run.out_dir, "vppb_violations")
    );
}

#[test]
fn the_law_parameter_reaches_every_agent_and_threads_change_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mut sc = formation_study::study::paper().unwrap();
    let fmu = export(&sc, dir.path(), "formation");
    sc.experiment.stop = 1.001;
    for i in sc.instances.iter_mut().filter(|i| i.name != "network") {
        i.start.insert("law".into(), StartValue::Int(1));
    }
    let run = run_complete(&sc, &dir.path().join("run-law1"));
    let law1 = simulate(&fmu, dir.path(), "law1", 1.001, &[("law", StartValue::Int(1))]).unwrap();
    assert_same_as_run(&fmu, &law1, &run.results_csv);
    let two = simulate(
        &fmu,
        dir.path(),
        "law1-threads2",
        1.001,
        &[("law", StartValue::Int(1)), ("threads", StartValue::Int(2))],
    )
    .unwrap();
    assert_eq!(law1, two, "two inner threads: the same bits");
    let law0 = simulate(&fmu, dir.path(), "law0", 1.001, &[]).unwrap();
    assert_ne!(law0.1, law1.1, "law = 1 is not the paper's law");
}

/// The fmiVersion of each FMU inside a container's resources/system.ssp.
fn inner_fmi_versions(container: &Path) -> Vec<(String, String)> {
    let read = |z: &mut zip::ZipArchive<std::io::Cursor<Vec<u8>>>, name: &str| -> Vec<u8> {
        let mut b = Vec::new();
        std::io::Read::read_to_end(&mut z.by_name(name).unwrap(), &mut b).unwrap();
        b
    };
    let mut outer = zip::ZipArchive::new(std::io::Cursor::new(std::fs::read(container).unwrap())).unwrap();
    let mut ssp =
        zip::ZipArchive::new(std::io::Cursor::new(read(&mut outer, "resources/system.ssp"))).unwrap();
    let names: Vec<String> = ssp
        .file_names()
        .filter(|n| n.ends_with(".fmu"))
        .map(String::from)
        .collect();
    let mut out = Vec::new();
    for n in names {
        let mut fmu = zip::ZipArchive::new(std::io::Cursor::new(read(&mut ssp, &n))).unwrap();
        let xml = String::from_utf8(read(&mut fmu, "modelDescription.xml")).unwrap();
        let at = xml.find("fmiVersion=\"").unwrap() + "fmiVersion=\"".len();
        out.push((n, xml[at..at + 3].to_owned()));
    }
    out.sort();
    out
}

/// `[builtin] fmi_version = 3` puts the FMI 3.0 builtin FMUs inside the container (the
/// inner master imports them like any FMI 3.0 FMU), and the container's outputs are the
/// FMI 2.0 container's to the bit.
#[test]
fn a_container_of_fmi3_builtin_fmus_gives_the_outputs_of_the_fmi2_container() {
    let dir = tempfile::tempdir().unwrap();
    let sc2 = formation_study::study::paper().unwrap();
    let mut sc3 = sc2.clone();
    sc3.extensions.insert(
        "builtin".into(),
        toml::Value::Table(toml::toml! { fmi_version = 3 }),
    );
    let fmu2 = export(&sc2, dir.path(), "formation2");
    let fmu3 = export(&sc3, dir.path(), "formation3");
    let versions = |v: &str| -> Vec<(String, String)> {
        ["network", "uav", "ugv"]
            .iter()
            .map(|m| (format!("resources/{m}.fmu"), v.to_owned()))
            .collect()
    };
    assert_eq!(inner_fmi_versions(&fmu2), versions("2.0"));
    assert_eq!(inner_fmi_versions(&fmu3), versions("3.0"));
    let c2 = simulate(&fmu2, dir.path(), "c2", 1.001, &[("law", StartValue::Int(1))]).unwrap();
    let c3 = simulate(&fmu3, dir.path(), "c3", 1.001, &[("law", StartValue::Int(1))]).unwrap();
    assert_eq!(c2.1.len(), 101);
    assert_eq!(c2, c3, "the same bits through the FMI 3.0 inner FMUs");
}

/// A scenario of two C FMUs (a first-order lag feeding another).
fn lag_pair(dir: &Path, extra: &str) -> Scenario {
    build_fmu(dir, "lag", &Variant::default());
    let text = format!(
        "connections = [\"a.y -> b.u\"]\n[experiment]\nstop = 2.0\nstep = 0.01\n[record]\ninterval = 0.05\n\
         [fmus]\nlag = \"lag.fmu\"\n[[instances]]\nname = \"a\"\nfmu = \"lag\"\nstart = {{ k = 2.0 }}\n\
         [[instances]]\nname = \"b\"\nfmu = \"lag\"\nstart = {{ x0 = -1.0 }}\n{extra}"
    );
    std::fs::write(dir.join("pair.toml"), &text).unwrap();
    formation_study::study::scenario_from_file(&dir.join("pair.toml")).unwrap()
}

#[test]
fn a_scenario_of_foreign_fmus_exports_and_reproduces_its_run() {
    let dir = tempfile::tempdir().unwrap();
    let sc = lag_pair(dir.path(), "");
    let fmu = export(&sc, dir.path(), "pair");
    let run = run_complete(&sc, &dir.path().join("run"));
    let c = simulate(&fmu, dir.path(), "pair", 2.0, &[]).unwrap();
    // every Real output of both instances, by default
    for name in ["a_x", "a_y", "b_x", "b_y"] {
        col(&c.0, name);
    }
    let n = assert_same_as_run(&fmu, &c, &run.results_csv);
    assert_eq!(n, 4 * 41);
}

#[test]
fn a_container_table_chooses_the_interface_and_an_inner_failure_is_an_error_with_its_message() {
    let dir = tempfile::tempdir().unwrap();
    let sc = lag_pair(
        dir.path(),
        "[container]\nmodel_name = \"lags\"\nstep = 0.1\n\
         [[container.parameters]]\nname = \"fail_at\"\ntargets = [\"b.fail_at\"]\n\
         [[container.parameters]]\nname = \"rate\"\ntargets = [\"*.k\"]\n\
         [[container.outputs]]\nname = \"out\"\nsource = \"b.y\"\n\
         [[container.outputs]]\nname = \"peak\"\nmax_abs_ratio = [[\"a.y\", \"b.x0\"]]\n",
    );
    let fmu = export(&sc, dir.path(), "lags");
    let md = cosim::fmu::inspect(&fmu).unwrap().0;
    assert_eq!(md.model_name, "lags");
    let names: Vec<&str> = md.variables.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["threads", "fail_at", "rate", "out", "peak"]);
    assert_eq!(
        md.default_experiment.as_ref().and_then(|e| e.step_size),
        Some(0.1)
    );
    let k = md.variable("rate").unwrap();
    assert_eq!(
        k.unit.as_deref(),
        Some("1/s"),
        "units come from the inner variable"
    );
    assert!(
        k.description.as_deref().unwrap_or("").contains("a.k, b.k"),
        "{:?}",
        k.description
    );

    let c = simulate(&fmu, dir.path(), "ok", 2.0, &[("rate", StartValue::Float(3.0))]).unwrap();
    assert_eq!(c.1.len(), 21);
    let err = simulate(
        &fmu,
        dir.path(),
        "fails",
        2.0,
        &[("fail_at", StartValue::Float(0.5))],
    )
    .unwrap_err();
    let msg = format!("{err:#}");
    assert!(
        msg.contains("fmi2DoStep") && msg.contains("instance 'b'"),
        "{msg}"
    );
}

#[test]
fn a_step_that_is_not_a_multiple_of_the_inner_step_is_refused_at_export_and_at_run_time() {
    let dir = tempfile::tempdir().unwrap();
    let sc = lag_pair(
        dir.path(),
        "[container]\nstep = 0.015\n[[container.outputs]]\nname = \"y\"\nsource = \"b.y\"\n",
    );
    let binary = formation_study::pack::library_dir()
        .unwrap()
        .join("libcontainer.so");
    let err = fmu_container::export::export_fmu(
        &sc,
        |back, models| formation_study::container::container_table(&sc, back, models),
        &binary,
        &dir.path().join("bad.fmu"),
    )
    .unwrap_err();
    assert!(
        format!("{err:#}").contains("not a multiple of the scenario's experiment.step = 0.01"),
        "{err:#}"
    );

    let sc = lag_pair(dir.path(), "");
    let fmu = export(&sc, dir.path(), "pair");
    captured();
    let output = dir.path().join("odd.csv");
    let out = simulate_fmu(
        &fmu,
        &SimulateOptions {
            stop_time: Some(0.3),
            step: Some(0.015),
            output: Some(output),
            ..Default::default()
        },
    );
    let msg = match out {
        Ok(o) => o.reason.unwrap_or_default(),
        Err(e) => format!("{e:#}"),
    };
    assert!(
        msg.contains("not a whole multiple of the inner step 0.01 s"),
        "{msg}"
    );
}

#[test]
fn cli_export_fmu_writes_formation_fmu_for_the_paper() {
    let dir = tempfile::tempdir().unwrap();
    let (code, out, err) = run_cli(&["export-fmu"], dir.path());
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        out.contains("formation.fmu") && out.contains("10 instances"),
        "{out}"
    );
    let fmu = dir.path().join("formation.fmu");
    let md = cosim::fmu::inspect(&fmu).unwrap().0;
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(cs.model_identifier, "container");
    assert!(cs.can_get_and_set_fmu_state && cs.can_serialize_fmu_state);
    assert!(md.variable("observer_max_ratio").is_some() && md.variable("law").is_some());
    // exported twice: the same bytes
    let (code, ..) = run_cli(&["export-fmu", "--out", "again.fmu"], dir.path());
    assert_eq!(code, 0);
    assert_eq!(
        std::fs::read(&fmu).unwrap(),
        std::fs::read(dir.path().join("again.fmu")).unwrap()
    );
    // from an SSP: the same interface
    let (code, out, err) = run_cli(&["export-ssp", "--out", "paper.ssp"], dir.path());
    assert_eq!(code, 0, "{out}{err}");
    let (code, out, err) = run_cli(&["export-fmu", "paper.ssp"], dir.path());
    assert_eq!(code, 0, "{out}{err}");
    let from_ssp = cosim::fmu::inspect(&dir.path().join("paper.fmu")).unwrap().0;
    let names =
        |m: &fmi2_model::ModelDescription| m.variables.iter().map(|v| v.name.clone()).collect::<Vec<_>>();
    assert_eq!(names(&from_ssp), names(&md));
}

#[test]
fn a_container_input_feeds_its_targets_at_every_inner_step() {
    let dir = tempfile::tempdir().unwrap();
    let with_input = lag_pair(
        dir.path(),
        "[container]\n[[container.inputs]]\nname = \"drive\"\ntargets = [\"a.u\"]\n\
         [[container.outputs]]\nname = \"a_y\"\nsource = \"a.y\"\n\
         [[container.outputs]]\nname = \"b_y\"\nsource = \"b.y\"\n",
    );
    let fmu = export(&with_input, dir.path(), "driven");
    let md = cosim::fmu::inspect(&fmu).unwrap().0;
    let drive = md.variable("drive").unwrap();
    assert_eq!(drive.causality, fmi2_model::Causality::Input);
    // the input held at 0.7 gives the run whose a.u starts (and stays) at 0.7
    let c = simulate(
        &fmu,
        dir.path(),
        "driven",
        2.0,
        &[("drive", StartValue::Float(0.7))],
    )
    .unwrap();
    let mut sc = lag_pair(dir.path(), "");
    sc.instances[0].start.insert("u".into(), StartValue::Float(0.7));
    let run = run_complete(&sc, &dir.path().join("run-0.7"));
    assert_eq!(assert_same_as_run(&fmu, &c, &run.results_csv), 2 * 41);
    let still = simulate(&fmu, dir.path(), "still", 2.0, &[]).unwrap();
    assert_ne!(still.1, c.1, "the input changes the outputs");

    // an input the scenario already feeds is refused at export
    let fed = lag_pair(
        dir.path(),
        "[container]\n[[container.inputs]]\nname = \"u\"\ntargets = [\"b.u\"]\n\
         [[container.outputs]]\nname = \"y\"\nsource = \"b.y\"\n",
    );
    let binary = formation_study::pack::library_dir()
        .unwrap()
        .join("libcontainer.so");
    let err = fmu_container::export::export_fmu(
        &fed,
        |back, models| formation_study::container::container_table(&fed, back, models),
        &binary,
        &dir.path().join("fed.fmu"),
    )
    .unwrap_err();
    assert!(
        format!("{err:#}").contains("b.u is fed by a connection"),
        "{err:#}"
    );
}

#[test]
fn an_inner_crash_is_caught_by_the_importers_isolation_and_named() {
    let dir = tempfile::tempdir().unwrap();
    build_fmu(
        dir.path(),
        "lag",
        &Variant {
            crash: Some("SEGV"),
            ..Default::default()
        },
    );
    std::fs::write(
        dir.path().join("crash.toml"),
        "[experiment]\nstop = 1.0\nstep = 0.01\n[fmus]\nlag = \"lag.fmu\"\n\
         [[instances]]\nname = \"a\"\nfmu = \"lag\"\nstart = { fail_at = 0.5 }\n",
    )
    .unwrap();
    let (code, out, err) = run_cli(&["export-fmu", "crash.toml", "--out", "crash.fmu"], dir.path());
    assert_eq!(code, 0, "{out}{err}");
    // simulate isolates the FMU it runs: the container's process dies, the orchestrator
    // reports it and keeps the rows before
    let (code, _, err) = run_cli(&["simulate", "crash.fmu", "--out", "crash.csv"], dir.path());
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("crashed with SIGSEGV in fmi2DoStep"), "{err}");
    let (_, rows) = read_csv(&dir.path().join("crash.csv"));
    assert!(
        !rows.is_empty() && rows.last().unwrap()[0] <= 0.5 + 1e-9,
        "{rows:?}"
    );
}

/// The paper with the network's leader as inputs (`[network.leader] input = true`) and the
/// leader starting at 0.5 s, recorded every 1 ms, to 1.5 s.
fn paper_with_input_leader() -> Scenario {
    let mut sc = formation_study::study::paper().unwrap();
    let mut cfg = formation_study::pack::NetworkConfig::paper();
    cfg.leader.input = true;
    cfg.leader.t0 = 0.5;
    sc.extensions
        .insert("network".into(), toml::Value::try_from(&cfg).unwrap());
    sc.experiment.stop = 1.501;
    sc.record.interval = Some(0.001);
    sc
}

#[test]
fn an_input_leader_drives_the_formation_through_the_container() {
    let dir = tempfile::tempdir().unwrap();
    // the run with the network's own leader, whose trajectory the container is then fed
    let mut own = formation_study::study::paper().unwrap();
    own.experiment.stop = 1.501;
    own.record.interval = Some(0.001);
    own.instances[0]
        .start
        .insert("leader_t0".into(), StartValue::Float(0.5));
    let run = run_complete(&own, &dir.path().join("own-leader"));
    let (h, rows) = read_csv(&run.results_csv);
    let mut table = String::from("time");
    let mut cols = Vec::new();
    for q in ["p", "v", "a"] {
        for d in ["x", "y", "z"] {
            table.push_str(&format!(",leader_in_{q}_{d}"));
            cols.push(col(&h, &format!("network.leader_{q}_{d}")));
        }
    }
    table.push('\n');
    for r in &rows {
        table.push_str(&format!("{}", r[0]));
        for &c in &cols {
            table.push_str(&format!(",{}", r[c]));
        }
        table.push('\n');
    }
    std::fs::write(dir.path().join("leader.csv"), table).unwrap();

    let sc = paper_with_input_leader();
    let fmu = export(&sc, dir.path(), "driven");
    let md = cosim::fmu::inspect(&fmu).unwrap().0;
    let inputs: Vec<&str> = md
        .variables
        .iter()
        .filter(|v| v.causality == fmi2_model::Causality::Input)
        .map(|v| v.name.as_str())
        .collect();
    assert_eq!(inputs.len(), 9, "{inputs:?}");
    let output = dir.path().join("driven.csv");
    let out = simulate_fmu(
        &fmu,
        &SimulateOptions {
            stop_time: Some(1.501),
            step: Some(0.001),
            input: Some(dir.path().join("leader.csv")),
            output: Some(output.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(out.complete, "{:?}", out.reason);
    let (ch, cr) = read_csv(&output);
    assert_eq!(cr.len(), rows.len());
    // fed the leader's samples at its own grid points, the formation follows as with the
    // network's own leader
    let mut worst = 0.0f64;
    for name in ["uav1_pos_x", "uav3_pos_y", "ugv9_pos_x"] {
        let c = col(&ch, name);
        let src = name.replacen('_', ".", 1).replace("leader.p", "network.leader_p");
        let r = col(&h, &src);
        for (a, b) in cr.iter().zip(&rows) {
            worst = worst.max((a[c] - b[r]).abs());
        }
    }
    // bit for bit: the input table's samples are the run's leader at the container's own
    // communication points (a network output read at the end of a step, such as
    // leader_p_y, shows the input held over the step: one step late)
    assert_eq!(worst, 0.0, "largest difference {worst}");
    let leader_y = col(&ch, "leader_p_y");
    assert!(cr.last().unwrap()[leader_y].abs() > 0.5, "the leader moved");
}

#[test]
fn a_container_of_an_fmu_instantiable_once_per_process_declares_it_too() {
    let dir = tempfile::tempdir().unwrap();
    build_fmu(
        dir.path(),
        "lag",
        &Variant {
            xml: Some(LAG_XML.replace(
                r#"canHandleVariableCommunicationStepSize="true""#,
                r#"canHandleVariableCommunicationStepSize="true"
    canBeInstantiatedOnlyOncePerProcess="true""#,
            )),
            ..Default::default()
        },
    );
    std::fs::write(
        dir.path().join("once.toml"),
        "[experiment]\nstop = 1.0\nstep = 0.01\n[fmus]\nlag = \"lag.fmu\"\n[[instances]]\nname = \"a\"\nfmu = \"lag\"\n",
    )
    .unwrap();
    let sc = formation_study::study::scenario_from_file(&dir.path().join("once.toml")).unwrap();
    let md = cosim::fmu::inspect(&export(&sc, dir.path(), "once")).unwrap().0;
    assert!(
        md.co_simulation
            .unwrap()
            .can_be_instantiated_only_once_per_process
    );
    let paper = cosim::fmu::inspect(&export(
        &formation_study::study::paper().unwrap(),
        dir.path(),
        "paper",
    ))
    .unwrap()
    .0;
    assert!(
        !paper
            .co_simulation
            .unwrap()
            .can_be_instantiated_only_once_per_process
    );
}
