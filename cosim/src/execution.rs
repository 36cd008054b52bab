//! Running a scenario end to end: [`run_scenario`] (a plain co-simulation) and
//! [`run_scenario_with`] (with an [`Observer`] of the caller's, e.g. a study's metrics).
//!
//! Order of work: static checks of the scenario; the output folder is created; builtin FMUs
//! are packed into `<out>/fmus/` by the scenario's resolver; every FMU file is loaded (once)
//! and checked; the scenario is resolved against the model descriptions (connections, start
//! values, records); the effective scenario is written to `<out>/scenario.toml`; every
//! instance is instantiated. Up to here any problem is an input error (`Err`, exit code 2)
//! and nothing has run. Then the master initializes and steps; from here on `results.csv`
//! is always written, and a failing FMU or an interrupt gives an `Ok` outcome with
//! `complete == false` and the reason (exit code 1 in the CLI).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result};
use fmi2_model::ModelDescription;
use serde::Serialize;

use crate::checks::{CheckResult, VariableChecks};
use crate::error::input;
use crate::fmu::FmuFile;
use crate::master::{all_outputs, ColumnNames, Master, MasterSpec, Planned};
use crate::observer::Observer;
use crate::recorder::CsvRecorder;
use crate::scenario::{FmuSource, Scenario, Seg};
use crate::slave::Slave;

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
    /// What to do with an FMU whose modelDescription.xml breaks FMI 2.0 (default: refuse
    /// it; the CLI's `--no-validate` gives `Validation::Warn`).
    pub validation: crate::fmu::Validation,
    /// FMU files already loaded by earlier runs of this process (a campaign worker's), used
    /// instead of loading them again; `None`: every run loads its own.
    pub fmu_cache: Option<Arc<crate::fmu::FmuCache>>,
    /// Whether the master runs in a child process (default: when the scenario uses an FMU
    /// file that is not builtin; see [`crate::isolation`]).
    pub isolation: crate::Isolation,
    /// An isolated run kills its child when one FMI call takes longer than this; `None`:
    /// [`crate::isolation::DEFAULT_CALL_TIMEOUT`], zero: no limit.
    pub call_timeout: Option<std::time::Duration>,
    /// Sum the stepping's wall time by kind of stage ([`RunOutcome::stage_times`]; runs in
    /// this process only).
    pub time_stages: bool,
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
    pub scenario_toml: PathBuf,
    /// The run reached the stop time.
    pub complete: bool,
    /// Why it stopped early: which instance failed in which call at what time, or the
    /// interrupt.
    pub reason: Option<String>,
    /// Time of the last row observed.
    pub t_end_reached: f64,
    /// Simulated time covered by the observed rows.
    pub sim_duration_s: f64,
    /// Communication steps done.
    pub steps: u64,
    /// Rows written to results.csv.
    pub rows_written: u64,
    /// Wall time of initialization and stepping.
    pub wall_time_s: f64,
    /// Wall time before the stepping: checks, loading (packing, unpacking, parsing the
    /// model descriptions), wiring, instantiation and the step plan.
    pub startup_s: f64,
    /// Columns of results.csv (without `time`).
    pub columns: Vec<String>,
    /// Instance names, in scenario order.
    pub instances: Vec<String>,
    /// Instances that returned fmi2Warning, and how often.
    pub warnings: Vec<(String, u32)>,
    /// The scenario's variable checks (`[[checks]]` with `variable`), in scenario order.
    pub checks: Vec<CheckResult>,
    /// The stepping's wall time by kind of stage, with [`RunOptions::time_stages`] when the
    /// master ran in this process.
    pub stage_times: Option<crate::master::StageTimes>,
}

/// What a plain run writes to `metrics.json`: the run itself, no study.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// Always `"co-simulation"`: what reads metrics.json back tells this report from a
    /// study's (`"formation-study"`) by it.
    pub kind: &'static str,
    pub complete: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    pub t_end_reached: f64,
    pub sim_duration_s: f64,
    pub wall_time_s: f64,
    pub real_time_factor: Option<f64>,
    pub steps: u64,
    pub rows_written: u64,
    pub instances: Vec<String>,
    /// Instance → number of fmi2Warning statuses.
    pub warnings: std::collections::BTreeMap<String, u32>,
    /// The scenario's checks (`[[checks]]`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub checks: Vec<CheckResult>,
    /// Every evaluated check passed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub checks_pass: Option<bool>,
}

impl RunOutcome {
    /// The plain run's report (`metrics.json` when no study observes the run).
    pub fn report(&self) -> RunReport {
        RunReport {
            kind: "co-simulation",
            complete: self.complete,
            reason: self.reason.clone(),
            t_end_reached: self.t_end_reached,
            sim_duration_s: self.sim_duration_s,
            wall_time_s: self.wall_time_s,
            real_time_factor: (self.wall_time_s > 0.0).then(|| self.sim_duration_s / self.wall_time_s),
            steps: self.steps,
            rows_written: self.rows_written,
            instances: self.instances.clone(),
            warnings: self.warnings.iter().cloned().collect(),
            checks: self.checks.clone(),
            checks_pass: (!self.checks.is_empty()).then(|| crate::checks::all_pass(&self.checks)),
        }
    }

    /// A short human-readable summary: instances, steps, wall time, warnings.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "run: {} ({} instances: {}), {} steps to t = {} s, {} rows, wall time {:.3} s",
            if self.complete {
                "complete"
            } else {
                "stopped early"
            },
            self.instances.len(),
            self.instances.join(", "),
            self.steps,
            self.t_end_reached,
            self.rows_written,
            self.wall_time_s
        );
        if let Some(r) = &self.reason {
            s.push_str(&format!("\nreason: {r}"));
        }
        for (name, n) in &self.warnings {
            s.push_str(&format!(
                "\nwarning: instance '{name}' returned fmi2Warning {n} times"
            ));
        }
        s
    }
}

/// The FMU files of a scenario, loaded, plus which file each instance uses.
pub struct LoadedFmus {
    pub files: Vec<Arc<FmuFile>>,
    /// Per instance: index into `files`.
    pub instance_file: Vec<usize>,
    /// `[fmus]` key of each file.
    pub keys: Vec<String>,
}

/// Packs the builtin FMUs (if the scenario uses any) into `<out_dir>/fmus` through the
/// scenario's resolver and loads every FMU file the instances use.
pub fn load_fmus(sc: &Scenario, out_dir: &Path) -> Result<LoadedFmus> {
    load_fmus_with(sc, out_dir, crate::fmu::Validation::Strict, None)
}

/// [`load_fmus`], with `validation` saying what to do with an FMU whose
/// modelDescription.xml breaks FMI 2.0, taking the files `cache` holds from it.
pub fn load_fmus_with(
    sc: &Scenario,
    out_dir: &Path,
    validation: crate::fmu::Validation,
    cache: Option<&crate::fmu::FmuCache>,
) -> Result<LoadedFmus> {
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
        sc.resolver
            .pack(sc, &dir)
            .with_context(|| format!("packing the builtin FMUs into {}", dir.display()))?
    } else {
        Default::default()
    };
    let mut files = Vec::new();
    let mut keys = Vec::new();
    for (key, src) in sources {
        let path = match &src {
            FmuSource::Path(p) => p.clone(),
            FmuSource::Builtin(b) => packed.get(b).cloned().ok_or_else(|| {
                anyhow::anyhow!("internal error: the resolver packed no FMU for builtin:{b}")
            })?,
        };
        let f = match cache {
            Some(c) => c.load(&path, validation),
            None => FmuFile::load_with(&path, validation).map(Arc::new),
        }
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

/// What an observer of a run can know before the run starts.
pub struct RunSetup<'a> {
    pub scenario: &'a Scenario,
    /// Model description of each instance.
    pub models: &'a [&'a ModelDescription],
    /// Names (`instance.variable`) of the columns of the rows the observer sees.
    pub columns: &'a [String],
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

/// Runs a plain co-simulation (see the module documentation) and writes `metrics.json`
/// with the [`RunReport`].
pub fn run_scenario(sc: &Scenario, opts: &RunOptions) -> Result<RunOutcome> {
    let (mut outcome, ()) = run_scenario_with(sc, opts, |_| Ok(()))?;
    add_metric_checks(sc, &mut outcome);
    let path = outcome.out_dir.join("metrics.json");
    let text = serde_json::to_string_pretty(&outcome.report())?;
    std::fs::write(&path, text + "\n").with_context(|| format!("writing {}", path.display()))?;
    Ok(outcome)
}

/// Evaluates the scenario's metric checks on the plain run's report (its keys: steps,
/// rows_written, t_end_reached, …) and puts every check in scenario order.
pub fn add_metric_checks(sc: &Scenario, outcome: &mut RunOutcome) {
    if sc.checks.iter().all(|c| c.metric.is_none()) {
        return;
    }
    let values = serde_json::to_value(outcome.report()).unwrap_or_default();
    let metric = crate::checks::metric_results(&sc.checks, &values);
    outcome.checks = crate::checks::in_scenario_order(&sc.checks, &outcome.checks, &metric);
}

/// Runs a scenario with the observer `make_observer` builds once the columns are known; the
/// observer is handed back with the outcome (for its report).
pub fn run_scenario_with<O: Observer>(
    sc: &Scenario,
    opts: &RunOptions,
    make_observer: impl FnOnce(&RunSetup<'_>) -> Result<O>,
) -> Result<(RunOutcome, O)> {
    let entered = Instant::now();
    sc.check_static()?;
    let out_dir = opts.out_dir.clone().unwrap_or_else(|| sc.output_dir());
    prepare_out_dir(&out_dir).map_err(|e| match (&opts.out_dir, &sc.output.dir) {
        // the folder came from the scenario: say where
        (None, Some(_)) => sc.field_error(&[Seg::Key("output"), Seg::Key("dir")], format!("{e:#}")),
        _ => e,
    })?;
    // Written first, when the process holds little else: its serialisation is a large run's
    // peak of memory otherwise (BENCHMARKS.md, "Swarms of 10 000 agents"). Written again
    // below when the FMUs make the resolver adapt it.
    let scenario_toml = write_effective(sc, &out_dir)?;
    let mut loaded = load_fmus_with(sc, &out_dir, opts.validation, opts.fmu_cache.as_deref())?;
    let models: Vec<&ModelDescription> = loaded
        .instance_file
        .iter()
        .map(|&f| loaded.files[f].desc())
        .collect();
    let adapted = sc.resolver.adapt(sc, &models)?;
    let sc = adapted.as_ref().unwrap_or(sc);
    let wiring = sc.resolve(&models)?;
    let mut layout = ColumnLayout::new(sc, &models, &wiring.record);
    let observer = make_observer(&RunSetup {
        scenario: sc,
        models: &models,
        columns: &layout.names,
    })?;
    let checks =
        VariableChecks::new(&sc.checks, &layout.names, &sc.origin.dir).map_err(|(k, field, msg)| {
            sc.field_error(&[Seg::Key("checks"), Seg::Index(k), Seg::Key(field)], msg)
        })?;
    drop(models);

    // The observer sees every step; what only results.csv needs is read for its rows.
    let mut every_step = vec![false; layout.columns.len()];
    for c in observer
        .every_step_columns()
        .into_iter()
        .chain(checks.every_step_columns())
    {
        every_step[c] = true;
    }
    let instances = sc
        .instances
        .iter()
        .zip(&loaded.instance_file)
        .map(|(i, &f)| (i.name.clone(), f))
        .collect();
    let isolated = opts.isolation.isolates(sc);
    // what an isolated run's child sends of each row
    let every: Vec<usize> = if isolated {
        (0..every_step.len()).filter(|&c| every_step[c]).collect()
    } else {
        Vec::new()
    };
    let files: Vec<String> = if isolated {
        loaded
            .instance_file
            .iter()
            .map(|&f| file_name(loaded.files[f].path()))
            .collect()
    } else {
        Vec::new()
    };
    // The master drops the descriptions once it has planned the run: nothing here keeps them.
    let spec = MasterSpec {
        fmus: std::mem::take(&mut loaded.files),
        instances,
        wiring: &wiring,
        columns: std::mem::take(&mut layout.columns),
        every_step,
        names: ColumnNames::Qualified,
        external: Vec::new(),
        logging_on: opts.fmu_logging,
        threads: opts.threads.unwrap_or_else(default_threads),
    };
    let planned = Master::plan(spec).map_err(|e| instantiation_error(sc, e))?;
    let t0 = wiring.grid.t0;
    drop(wiring); // the master keeps what it needs of it
    if adapted.is_some() {
        write_effective(sc, &out_dir)?;
    }
    return_freed_memory();
    let results_csv = out_dir.join("results.csv");
    let csv_columns: Vec<String> = layout.written().into_iter().map(str::to_owned).collect();
    let projection = layout.projection.take();
    let record = || {
        let written: Vec<&str> = csv_columns.iter().map(String::as_str).collect();
        CsvRecorder::create(&results_csv, &written, projection.clone())
    };
    let cancel = || opts.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed));

    let (stepped, warnings, observers) = if isolated {
        let names = sc
            .instances
            .iter()
            .zip(files)
            .map(|(i, f)| format!("instance '{}' ({f})", i.name))
            .collect();
        isolated_steps(
            planned,
            names,
            (&layout.names, every),
            opts,
            (checks, observer),
            record,
            |e| instantiation_error(sc, e),
        )?
    } else {
        let mut master = planned
            .instantiate(None)
            .map_err(|e| instantiation_error(sc, e))?;
        if opts.time_stages {
            master.time_stages();
        }
        anyhow::ensure!(
            master.columns() == &layout.names[..],
            "internal error: the observer's column names differ from the master's"
        );
        // the master's are the same: one list of every column's name is enough
        drop(std::mem::take(&mut layout.names));
        let mut observers = (record()?, (checks, observer));
        let stepped = step_loop(&mut master, &mut observers, opts.progress, &cancel);
        master.shutdown();
        let warnings = master.warning_counts();
        drop(master); // frees every instance
        (stepped, warnings, observers)
    };
    for (name, count) in &warnings {
        if *count > 1 {
            log::warn!("instance '{name}' returned fmi2Warning {count} times");
        }
    }
    let (recorder, (checks, observer)) = observers;
    let rows_written = recorder.rows();
    let flush = recorder.finish();
    if let Some(e) = stepped.observer_error {
        return Err(e);
    }
    flush?;

    let outcome = RunOutcome {
        out_dir,
        results_csv,
        scenario_toml,
        complete: stepped.reason.is_none(),
        reason: stepped.reason,
        t_end_reached: stepped.t_end,
        sim_duration_s: if stepped.observed_any {
            stepped.t_end - t0
        } else {
            0.0
        },
        steps: stepped.steps,
        rows_written,
        wall_time_s: stepped.wall_time_s,
        startup_s: stepped.started.duration_since(entered).as_secs_f64(),
        columns: csv_columns,
        instances: sc.instances.iter().map(|i| i.name.clone()).collect(),
        warnings,
        checks: checks.results(),
        stage_times: stepped.stage_times,
    };
    Ok((outcome, observer))
}

/// The file name of an FMU, as failures name it.
pub(crate) fn file_name(p: &Path) -> String {
    p.file_name()
        .map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into_owned())
}

/// How [`isolated_steps`] ended: the stepping, the instances' warnings, the observers.
type SteppedApart<O> = (Stepped, Vec<(String, u32)>, (CsvRecorder, O));

/// The stepping of [`run_scenario_with`] in a child process (`crate::isolation`): the
/// child instantiates and steps the master of `spec`; here the observers — results.csv,
/// created by `record` once the instances exist, then `others` — see its rows. `names`:
/// per instance, how a failure names it; `columns`: the names of the row's columns, and
/// those some observer reads at every step.
fn isolated_steps<O: Observer>(
    planned: Planned,
    names: Vec<String>,
    (columns, every): (&[String], Vec<usize>),
    opts: &RunOptions,
    others: O,
    record: impl FnOnce() -> Result<CsvRecorder>,
    setup_error: impl FnOnce(anyhow::Error) -> anyhow::Error,
) -> Result<SteppedApart<O>> {
    use crate::isolation::{self, RingWriter, Setup, Shared, Summary};
    let n_cols = columns.len();
    let grid = planned.grid();
    // The child's instances read the unpacked folders, which go with the last of these.
    let _unpacked = planned.binaries();
    let shared = Shared::new(names.len(), n_cols)?;
    let timeout = isolation::effective_timeout(opts.call_timeout);
    if opts.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed)) {
        shared.cancel();
    }
    let mut child = isolation::spawn(&shared, names, timeout, |shared, tx| {
        let mut master = match planned.instantiate(Some(shared)) {
            Ok(m) if m.columns() == columns => m,
            Ok(_) => {
                let e =
                    anyhow::anyhow!("internal error: the observer's column names differ from the master's");
                return tx.send(&Summary::setup(&e));
            }
            Err(e) => return tx.send(&Summary::setup(&e)),
        };
        let mut ring = RingWriter::new(shared, every.clone());
        ring.ready();
        let stepped = step_loop(&mut master, &mut ring, false, &|| shared.cancelled());
        master.shutdown();
        tx.send(&Summary {
            setup_error: None,
            reason: stepped.reason,
            wall_time_s: stepped.wall_time_s,
            warnings: master.warning_counts(),
        });
        master.free_instances();
    })?;
    let reason = match child.wait_ready() {
        Setup::Ready => None,
        Setup::Error(e) => return Err(setup_error(e)),
        Setup::Died(r) => Some(r),
    };
    let mut observers = (record()?, others);
    let progress = make_progress(opts.progress && reason.is_none(), grid.n_steps);
    let cancel = || opts.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed));
    let began = Instant::now();
    let streamed = match reason {
        None => child.stream(
            &mut observers,
            n_cols,
            &every,
            &cancel,
            progress.as_ref(),
            (grid.n_steps / 200).max(1),
        ),
        Some(r) => isolation::Streamed {
            reason: Some(r),
            observer_error: None,
            t_end: grid.t0,
            steps: 0,
            observed_any: false,
            wall_time_s: 0.0,
            warnings: Vec::new(),
        },
    };
    if let Some(pb) = &progress {
        pb.finish_and_clear();
    }
    drop(child);
    let stepped = Stepped {
        reason: streamed.reason,
        observer_error: streamed.observer_error,
        t_end: if streamed.observed_any {
            streamed.t_end
        } else {
            grid.t0
        },
        steps: streamed.steps,
        observed_any: streamed.observed_any,
        wall_time_s: streamed.wall_time_s,
        // the stepping began about when the instances were ready
        started: began,
        stage_times: None,
    };
    Ok((stepped, streamed.warnings, observers))
}

/// The columns of the master's row: every output, then the recorded variables that are not
/// outputs; and which of them results.csv holds.
struct ColumnLayout {
    /// (instance, variable index) of each column.
    columns: Vec<(usize, usize)>,
    /// `instance.variable` of each column.
    names: Vec<String>,
    /// Row indices written to results.csv (None: the whole row).
    projection: Option<Vec<usize>>,
}

impl ColumnLayout {
    fn new(sc: &Scenario, models: &[&ModelDescription], record: &[(usize, usize)]) -> ColumnLayout {
        let mut columns = all_outputs(models);
        let projection = if record.is_empty() {
            None
        } else {
            let mut proj = Vec::with_capacity(record.len());
            let mut position: std::collections::HashMap<(usize, usize), usize> =
                columns.iter().enumerate().map(|(p, c)| (*c, p)).collect();
            for r in record {
                let p = *position.entry(*r).or_insert_with(|| {
                    columns.push(*r);
                    columns.len() - 1
                });
                proj.push(p);
            }
            Some(proj)
        };
        let names = columns
            .iter()
            .map(|&(i, vi)| format!("{}.{}", sc.instances[i].name, models[i].variables[vi].name))
            .collect();
        ColumnLayout {
            columns,
            names,
            projection,
        }
    }

    /// Names of the columns results.csv holds.
    fn written(&self) -> Vec<&str> {
        match &self.projection {
            None => self.names.iter().map(String::as_str).collect(),
            Some(p) => p.iter().map(|&i| self.names[i].as_str()).collect(),
        }
    }
}

/// Writes `<out>/scenario.toml`: the scenario as it runs (the resolver fills in what the
/// run uses implicitly), so that the file reproduces the run.
fn write_effective(sc: &Scenario, out_dir: &Path) -> Result<PathBuf> {
    let scenario_toml = out_dir.join("scenario.toml");
    let mut effective = sc.clone();
    effective.output.dir = Some(out_dir.display().to_string());
    sc.resolver.effective(&mut effective);
    std::fs::write(&scenario_toml, effective.into_toml_string()?)
        .with_context(|| format!("writing {}", scenario_toml.display()))?;
    Ok(scenario_toml)
}

/// Hands the pages that the reading of the descriptions and the plan freed back to the
/// system before the instances are created. glibc keeps freed memory below the top of its
/// heap resident, and the run's largest transients (the descriptions, the plan's scratch)
/// lie below what outlives them: at 10 000 agents that was 60 MB of the stepping's RSS.
fn return_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only releases free pages of glibc's own heaps; it reads no
    // pointer of ours and is safe to call at any time from any thread.
    unsafe {
        libc::malloc_trim(0);
    }
}

/// How the stepping loop ended.
pub(crate) struct Stepped {
    /// Why the run stopped early (None: it reached the stop time).
    pub(crate) reason: Option<String>,
    /// An observer's error (e.g. writing results.csv failed): the run is an error.
    pub(crate) observer_error: Option<anyhow::Error>,
    pub(crate) t_end: f64,
    pub(crate) steps: u64,
    pub(crate) observed_any: bool,
    pub(crate) wall_time_s: f64,
    /// When initialization began.
    pub(crate) started: Instant,
    pub(crate) stage_times: Option<crate::master::StageTimes>,
}

/// Initializes the master and steps it to the stop time, an interrupt or a failure, on a
/// thread of the master's worker pool.
pub(crate) fn step_loop<S: Slave, O: Observer>(
    master: &mut Master<S>,
    observers: &mut O,
    progress: bool,
    cancel: &(dyn Fn() -> bool + Sync),
) -> Stepped {
    let grid = *master.grid();
    let n = grid.n_steps;
    let progress = make_progress(progress, n);
    let started = Instant::now();

    let mut t_end = grid.t0;
    let mut steps_done = 0u64;
    let mut observed_any = false;
    let mut observer_error: Option<anyhow::Error> = None;

    let pool = master.pool_handle();
    let loop_result = pool.run(|| {
        stepping(|| {
            crate::fmu::guarded(|| -> Result<(), String> {
                master
                    .initialize()
                    .map_err(|f| format!("{f} during initialization"))?;
                let tick = (n / 200).max(1);
                let mut k = 0u64;
                loop {
                    let interrupted = cancel();
                    if k == n || interrupted {
                        master.final_row(k).map_err(|f| f.to_string())?;
                        let t = grid.t(k);
                        observers.observe(t, master.row());
                        observed_any = true;
                        t_end = t;
                        if let Err(e) = observers.step_complete(k, t, master.row(), true, true) {
                            observer_error = Some(e);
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
                    let recorded = k.is_multiple_of(grid.record_every);
                    // The observer sees the row of t_k while the instances step to t_k+1 (on the
                    // pool, beside them). The step is complete once it succeeded: a failing step
                    // ends results.csv before its start time.
                    let stepped = master.step_with(k, |row| {
                        observers.observe(t, row);
                        observers.prepare(k, t, row, recorded);
                    });
                    stepped.map_err(|f| f.to_string())?;
                    steps_done = k + 1;
                    observed_any = true;
                    t_end = t;
                    if let Err(e) = observers.step_complete(k, t, master.row(), recorded, false) {
                        let msg = format!("{e:#}");
                        observer_error = Some(e);
                        return Err(msg);
                    }
                    if let Some(r) = observers.stop_reason() {
                        return Err(r);
                    }
                    if let Some(pb) = &progress {
                        if k.is_multiple_of(tick) {
                            pb.set_position(k);
                        }
                    }
                    k += 1;
                }
            })
        })
    });
    let wall_time_s = started.elapsed().as_secs_f64();
    if let Some(pb) = &progress {
        pb.finish_and_clear();
    }
    let reason = match loop_result {
        Ok(Ok(())) => None,
        Ok(Err(r)) => Some(r),
        Err(panic) => Some(format!(
            "an FMU call failed unexpectedly ({panic}); the FMU returned an invalid status or \
             value"
        )),
    };
    Stepped {
        reason,
        observer_error,
        t_end,
        steps: steps_done,
        observed_any,
        wall_time_s,
        started,
        stage_times: master.stage_times(),
    }
}

/// The run's initialization and stepping, on the pool thread. Never inlined:
/// perf-harness counts a run's stepping by this function's name (callgrind's
/// --toggle-collect, whose state is per thread).
#[inline(never)]
fn stepping<R>(f: impl FnOnce() -> R) -> R {
    f()
}

fn make_progress(enabled: bool, n: u64) -> Option<indicatif::ProgressBar> {
    // None rather than a hidden bar: the stepping loop then skips the position updates.
    let pb = crate::progress::bar(enabled, n, "steps");
    (!pb.is_hidden()).then_some(pb)
}
