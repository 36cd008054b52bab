//! Running a scenario end to end: [`run_scenario`].
//!
//! Order of work: static checks of the scenario; the output folder is created; builtin FMUs
//! are packed into `<out>/fmus/`; every FMU file is loaded (once) and checked; the scenario
//! is resolved against the model descriptions (connections, start values, records); the
//! effective scenario is written to `<out>/scenario.toml`; every instance is instantiated.
//! Up to here any problem is an input error (`Err`, exit code 2) and nothing has run.
//! Then the master initializes and steps; from here on `results.csv` and `metrics.json`
//! are always written, and a failing FMU or an interrupt gives an `Ok` outcome with
//! `complete == false` and the reason (exit code 1 in the CLI).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result};

use crate::error::input;
use crate::fmu::FmuFile;
use crate::master::{all_outputs, ColumnNames, Master, MasterSpec};
use crate::md::{Causality, ModelDescription};
use crate::metrics::{AgentRef, MetricsAccumulator, MetricsInfo, MetricsReport, RunInfo};
use crate::recorder::CsvRecorder;
use crate::scenario::{Builtin, FmuSource, Scenario, Seg};

/// Options of a run besides the scenario itself.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output folder; overrides the scenario's `[output] dir`.
    pub out_dir: Option<PathBuf>,
    /// Show a progress bar (only drawn when stderr is a terminal).
    pub progress: bool,
    /// Set to true (e.g. by a Ctrl-C handler) to stop at the next communication point.
    pub cancel: Option<Arc<AtomicBool>>,
    /// Pass loggingOn = true to the FMUs (their messages go to the `log` crate).
    pub fmu_logging: bool,
    /// Worker threads for stepping independent instances; `None`: one per core. Results
    /// are byte-identical for any number.
    pub threads: Option<usize>,
}

/// One worker thread per core.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    pub out_dir: PathBuf,
    pub results_csv: PathBuf,
    pub metrics_json: PathBuf,
    pub scenario_toml: PathBuf,
    /// The run reached the stop time.
    pub complete: bool,
    /// Why it stopped early: which instance failed in which call at what time, or the
    /// interrupt.
    pub reason: Option<String>,
    /// Time of the last row observed.
    pub t_end_reached: f64,
    /// Communication steps done.
    pub steps: u64,
    /// Rows written to results.csv.
    pub rows_written: u64,
    /// Wall time of initialization and stepping.
    pub wall_time_s: f64,
    /// Columns of results.csv (without `time`).
    pub columns: Vec<String>,
    pub report: MetricsReport,
}

impl RunOutcome {
    /// The human-readable metrics summary.
    pub fn summary(&self) -> String {
        self.report.summary()
    }
}

/// The FMU files of a scenario, loaded, plus which file each instance uses.
pub struct LoadedFmus {
    pub files: Vec<FmuFile>,
    /// Per instance: index into `files`.
    pub instance_file: Vec<usize>,
    /// `[fmus]` key of each file.
    pub keys: Vec<String>,
}

/// Packs the builtin FMUs (if the scenario uses any) into `<out_dir>/fmus` and loads every
/// FMU file the instances use.
pub fn load_fmus(sc: &Scenario, out_dir: &Path) -> Result<LoadedFmus> {
    let mut sources = Vec::new();
    for key in sc.fmus.keys() {
        if sc.instances.iter().any(|i| &i.fmu == key) {
            sources.push((key.clone(), sc.fmu_source(key)?));
        }
    }
    let needs_pack = sources.iter().any(|(_, s)| matches!(s, FmuSource::Builtin(_)));
    let packed = if needs_pack {
        let dir = out_dir.join("fmus");
        std::fs::create_dir_all(&dir).map_err(|e| {
            input(format!(
                "cannot create {}: {e}; choose another output folder with --out",
                dir.display()
            ))
        })?;
        Some(
            crate::pack::pack_builtin(&dir, &sc.network_config())
                .with_context(|| format!("packing the builtin FMUs into {}", dir.display()))?,
        )
    } else {
        None
    };
    let mut files = Vec::new();
    let mut keys = Vec::new();
    for (key, src) in sources {
        let path = match (&src, &packed) {
            (FmuSource::Path(p), _) => p.clone(),
            (FmuSource::Builtin(b), Some(p)) => match b {
                Builtin::Uav => p.uav.clone(),
                Builtin::Ugv => p.ugv.clone(),
                Builtin::Network => p.network.clone(),
            },
            (FmuSource::Builtin(_), None) => unreachable!("packed above"),
        };
        let f = FmuFile::load(&path)
            .map_err(|e| sc.field_error(&[Seg::Key("fmus"), Seg::Key(&key)], format!("{e:#}")))?;
        files.push(f);
        keys.push(key);
    }
    let instance_file = sc
        .instances
        .iter()
        .map(|i| keys.iter().position(|k| k == &i.fmu).unwrap_or(0))
        .collect();
    Ok(LoadedFmus {
        files,
        instance_file,
        keys,
    })
}

/// Builds the metrics' view of the scenario: the network instance (outputs
/// `leader_p_x`), the agents (outputs `pos_x` and `form_err_x`), their network index from
/// the connection `<network>.a<i>_xi_p_x -> <agent>.xi_p_x`, UAV = has `pos_z`, and the
/// fault windows of the scenario's network configuration.
pub fn metrics_info(sc: &Scenario, models: &[&ModelDescription]) -> MetricsInfo {
    let is_output =
        |md: &ModelDescription, n: &str| md.variable(n).is_some_and(|v| v.causality == Causality::Output);
    let network = sc
        .instances
        .iter()
        .zip(models)
        .find(|(_, md)| is_output(md, "leader_p_x"))
        .map(|(i, _)| i.name.clone());
    // agent instance -> i of the connection `<network>.a<i>_xi_p_x -> <agent>.xi_p_x`
    let mut fed_index: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    if let Some(net) = &network {
        for c in &sc.connections {
            let Some(c) = crate::scenario::parse_connection(c) else {
                continue;
            };
            if &c.from_instance == net && c.to_variable == "xi_p_x" {
                let idx = c
                    .from_variable
                    .strip_prefix('a')
                    .and_then(|v| v.strip_suffix("_xi_p_x"))
                    .and_then(|v| v.parse::<usize>().ok());
                if let Some(i) = idx {
                    fed_index.insert(c.to_instance, i);
                }
            }
        }
    }
    let mut agents = Vec::new();
    let mut ordinal = 0;
    for (inst, md) in sc.instances.iter().zip(models) {
        if !(is_output(md, "pos_x") && is_output(md, "form_err_x")) {
            continue;
        }
        ordinal += 1;
        let from_conn = fed_index.get(&inst.name).copied();
        let network_index = match (from_conn, &network) {
            (Some(i), _) => i,
            (None, None) => ordinal,
            (None, Some(net)) => {
                log::info!(
                    "metrics: agent '{}' is not fed by {net}.a<i>_xi_p_x; it is left out of \
                     the network metrics",
                    inst.name
                );
                continue;
            }
        };
        agents.push(AgentRef {
            instance: inst.name.clone(),
            network_index,
            is_uav: is_output(md, "pos_z"),
        });
    }
    let uses_builtin_network = sc.fmus.values().any(|v| v.trim() == "builtin:network");
    let fault_windows = if sc.network.is_some() || uses_builtin_network {
        // One window per distinct (start, end): a generated swarm has hundreds of faulty
        // links in the same two windows, and the metrics' work per step grows with both the
        // agents and the windows.
        let mut windows: Vec<(f64, f64)> = Vec::new();
        for f in &sc.network_config().faults {
            if !windows.contains(&(f.start, f.end)) {
                windows.push((f.start, f.end));
            }
        }
        windows
    } else {
        Vec::new()
    };
    MetricsInfo {
        agents,
        network,
        fault_windows,
        t_start: sc.experiment.start,
    }
}

/// Puts an input error of [`Master::new`] (an FMU refused to instantiate) in the scenario's
/// terms: the file, and the line of the instance it names.
fn instantiation_error(sc: &Scenario, e: anyhow::Error) -> anyhow::Error {
    if !e.chain().any(|c| c.is::<crate::error::InputError>()) {
        return e;
    }
    let msg = format!("{e:#}");
    match sc
        .instances
        .iter()
        .position(|i| msg.contains(&format!("instance '{}'", i.name)))
    {
        Some(k) => sc.field_error(&[Seg::Key("instances"), Seg::Index(k), Seg::Key("fmu")], msg),
        None => sc.field_error(&[Seg::Key("instances")], msg),
    }
}

/// Creates the output folder (input error if that is impossible).
pub fn prepare_out_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| {
        input(format!(
            "cannot create the output folder {}: {e}; choose another with --out or [output] dir",
            dir.display()
        ))
    })?;
    let probe = dir.join(".orchestrator-write-test");
    std::fs::write(&probe, b"").map_err(|e| {
        input(format!(
            "the output folder {} is not writable: {e}; choose another with --out or \
             [output] dir",
            dir.display()
        ))
    })?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

/// Runs a scenario: see the module documentation.
pub fn run_scenario(sc: &Scenario, opts: &RunOptions) -> Result<RunOutcome> {
    sc.check_static()?;
    let out_dir = opts.out_dir.clone().unwrap_or_else(|| sc.output_dir());
    prepare_out_dir(&out_dir).map_err(|e| match (&opts.out_dir, &sc.output.dir) {
        // the folder came from the scenario: say where
        (None, Some(_)) => sc.field_error(&[Seg::Key("output"), Seg::Key("dir")], format!("{e:#}")),
        _ => e,
    })?;
    let loaded = load_fmus(sc, &out_dir)?;
    let models: Vec<&ModelDescription> = loaded
        .instance_file
        .iter()
        .map(|&f| loaded.files[f].desc())
        .collect();
    let wiring = sc.resolve(&models)?;

    // columns: every output, then recorded variables that are not outputs
    let mut columns = all_outputs(&models);
    let projection = if wiring.record.is_empty() {
        None
    } else {
        let mut proj = Vec::with_capacity(wiring.record.len());
        let mut position: std::collections::HashMap<(usize, usize), usize> =
            columns.iter().enumerate().map(|(p, c)| (*c, p)).collect();
        for r in &wiring.record {
            let p = *position.entry(*r).or_insert_with(|| {
                columns.push(*r);
                columns.len() - 1
            });
            proj.push(p);
        }
        Some(proj)
    };
    let info = metrics_info(sc, &models);

    let scenario_toml = out_dir.join("scenario.toml");
    let mut effective = sc.clone();
    effective.output.dir = Some(out_dir.display().to_string());
    if effective.network.is_none() && sc.fmus.values().any(|v| v.trim() == "builtin:network") {
        // the network actually packed, so that the file reproduces the run
        effective.network = Some(sc.network_config());
    }
    std::fs::write(&scenario_toml, effective.to_toml_string()?)
        .with_context(|| format!("writing {}", scenario_toml.display()))?;

    // The metrics see every step; what only results.csv needs is read for its rows.
    let col_names: Vec<String> = columns
        .iter()
        .map(|&(i, vi)| format!("{}.{}", sc.instances[i].name, models[i].variables[vi].name))
        .collect();
    let mut metrics = MetricsAccumulator::new(&col_names, &info);
    let mut every_step = vec![false; columns.len()];
    for &c in metrics.used_columns() {
        every_step[c] = true;
    }

    let instances = sc
        .instances
        .iter()
        .zip(&loaded.instance_file)
        .map(|(i, &f)| (i.name.clone(), f))
        .collect();
    let mut master = Master::new(MasterSpec {
        fmus: loaded.files,
        instances,
        wiring: &wiring,
        columns,
        every_step,
        names: ColumnNames::Qualified,
        external: Vec::new(),
        logging_on: opts.fmu_logging,
        threads: opts.threads.unwrap_or_else(default_threads),
    })
    .map_err(|e| instantiation_error(sc, e))?;

    let results_csv = out_dir.join("results.csv");
    let metrics_json = out_dir.join("metrics.json");
    anyhow::ensure!(
        master.columns() == &col_names[..],
        "internal error: the metrics' column names differ from the master's"
    );
    let written: Vec<&str> = match &projection {
        None => col_names.iter().map(String::as_str).collect(),
        Some(p) => p.iter().map(|&i| col_names[i].as_str()).collect(),
    };
    let mut recorder = CsvRecorder::create(&results_csv, &written, projection.clone())?;
    let csv_columns: Vec<String> = written.iter().map(|s| (*s).to_owned()).collect();

    let grid = *master.grid();
    let n = grid.n_steps;
    let progress = make_progress(opts.progress, n);
    let cancel = opts.cancel.clone();
    let started = Instant::now();

    let mut t_end = grid.t0;
    let mut steps_done = 0u64;
    let mut observed_any = false;
    let mut reason: Option<String> = None;
    let mut io_error: Option<anyhow::Error> = None;

    let pool = master.pool_handle();
    let loop_result = pool.run(|| {
        crate::fmu::guarded(|| -> Result<(), String> {
            master
                .initialize()
                .map_err(|f| format!("{f} during initialization"))?;
            let tick = (n / 200).max(1);
            let mut k = 0u64;
            loop {
                let interrupted = cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed));
                if k == n || interrupted {
                    master.final_row(k).map_err(|f| f.to_string())?;
                    let t = grid.t(k);
                    metrics.observe(t, master.row());
                    observed_any = true;
                    t_end = t;
                    if let Err(e) = recorder.write_row(t, master.row()) {
                        io_error = Some(e);
                    }
                    if interrupted && k < n {
                        return Err(format!(
                            "interrupted by the user (Ctrl-C) at t = {t} s; results up to that \
                         time are kept"
                        ));
                    }
                    return Ok(());
                }
                let t = grid.t(k);
                // The metrics observe the row of t_k while the agents step to t_k+1 (on the pool,
                // beside them). It is recorded once that step succeeded: a failing step ends
                // results.csv before its start time.
                let stepped = master.step_with(k, |row| metrics.observe(t, row));
                stepped.map_err(|f| f.to_string())?;
                steps_done = k + 1;
                observed_any = true;
                t_end = t;
                if k.is_multiple_of(grid.record_every) {
                    if let Err(e) = recorder.write_row(t, master.row()) {
                        io_error = Some(e);
                        return Err("writing results.csv failed".into());
                    }
                }
                if let Some(pb) = &progress {
                    if k.is_multiple_of(tick) {
                        pb.set_position(k);
                    }
                }
                k += 1;
            }
        })
    });
    let wall = started.elapsed().as_secs_f64();
    if let Some(pb) = &progress {
        pb.finish_and_clear();
    }
    match loop_result {
        Ok(Ok(())) => {}
        Ok(Err(r)) => reason = Some(r),
        Err(panic) => {
            reason = Some(format!(
                "an FMU call failed unexpectedly ({panic}); the FMU returned an invalid status \
                 or value"
            ))
        }
    }
    master.shutdown();
    for (name, count) in master.warning_counts() {
        if count > 1 {
            log::warn!("instance '{name}' returned fmi2Warning {count} times");
        }
    }
    drop(master); // frees every instance
    let rows_written = recorder.rows();
    let flush = recorder.finish();
    if let Some(e) = io_error {
        return Err(e);
    }
    flush?;

    let complete = reason.is_none();
    let report = metrics.finish(&RunInfo {
        complete,
        reason: reason.clone(),
        t_end_reached: t_end,
        wall_time_s: wall,
        sim_duration_s: if observed_any { t_end - grid.t0 } else { 0.0 },
    });
    std::fs::write(&metrics_json, report.to_json())
        .with_context(|| format!("writing {}", metrics_json.display()))?;

    Ok(RunOutcome {
        out_dir,
        results_csv,
        metrics_json,
        scenario_toml,
        complete,
        reason,
        t_end_reached: t_end,
        steps: steps_done,
        rows_written,
        wall_time_s: wall,
        columns: csv_columns,
        report,
    })
}

fn make_progress(enabled: bool, n: u64) -> Option<indicatif::ProgressBar> {
    if !enabled || !std::io::stderr().is_terminal() {
        return None;
    }
    let pb = indicatif::ProgressBar::new(n);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} steps (eta {eta})",
    ) {
        pb.set_style(style);
    }
    Some(pb)
}
