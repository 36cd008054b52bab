//! [`Container`]: the container FMU's model on the shared export layer.
//!
//! Its state is the inner master's ([`cosim::master::MasterState`]: every inner FMU's
//! serialised state, the master's store and row), the inner step count and the reductions
//! so far. The running master itself is not part of the state: a snapshot carries its
//! saved state, and restoring one sets it into this instance's master (built first when the
//! instance has none, e.g. for a state deserialised into a fresh instance).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use cosim::master::{ColumnNames, Master, MasterSpec, MasterState};
use cosim::scenario::Grid;
use cosim::ssp::ImportOptions;
use cosim::StartValue;
use fmi2_slave::{Ctx, Model, ModelDescription, Values};
use serde::{Deserialize, Serialize};

use crate::reduce::{Acc, Plan};
use crate::spec::{steps_in, OutputKind, ParamType, Resolved};
use crate::{describe_with_layout, logging, Layout, SPEC_FILE, SYSTEM_FILE};

/// How each output is computed from the inner master's row.
#[derive(Clone, Debug)]
enum Out {
    Copy(usize),
    Ratio(usize, usize),
    /// Index into the reductions.
    Reduced(usize),
}

/// What never changes for an instance: the interface and where its columns are.
pub struct Static {
    r: Resolved,
    layout: Layout,
    resources: PathBuf,
    /// The inner variables the outputs read (`instance.variable`): the master's columns.
    columns: Vec<String>,
    /// Per column: read at every inner step (a reduction reads it).
    every_step: Vec<bool>,
    outs: Vec<Out>,
    plans: Vec<Plan>,
}

/// A parameter's value as the inner master was built with it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
enum PValue {
    Real(u64),
    Integer(i32),
    Boolean(bool),
}

/// What the inner master is built from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Key {
    t0: u64,
    stop: u64,
    threads: i32,
    params: Vec<PValue>,
}

/// The running inner master. Field order: the master (and its instances) is dropped before
/// the folder its FMUs were extracted into.
struct Live {
    master: Master,
    _extracted: tempfile::TempDir,
    grid: Grid,
    n_external: usize,
}

/// The container FMU's model (see the module documentation).
#[derive(Default, Serialize, Deserialize)]
pub struct Container {
    /// Tag of this instance's log records (0: not yet given one).
    #[serde(skip)]
    id: u64,
    #[serde(skip)]
    live: Option<Box<Live>>,
    /// The stop time fmi2SetupExperiment gave.
    stop: Option<f64>,
    /// Inner steps done since the start.
    k: u64,
    /// The inner master's build (None: not built).
    key: Option<Key>,
    /// The inputs the master was initialized with.
    init_inputs: Vec<u64>,
    acc: Acc,
    /// Only in a snapshot: the inner master's state.
    saved: Option<MasterState>,
}

impl Clone for Container {
    /// Everything but the running master (and the log tag).
    fn clone(&self) -> Self {
        Container {
            id: 0,
            live: None,
            stop: self.stop,
            k: self.k,
            key: self.key.clone(),
            init_inputs: self.init_inputs.clone(),
            acc: self.acc.clone(),
            saved: self.saved.clone(),
        }
    }
}

fn read_resolved(resources: &Path) -> Result<Resolved, String> {
    let path = resources.join(SPEC_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        format!(
            "cannot read {}: {e}; the container's resources must hold {SPEC_FILE} and \
             {SYSTEM_FILE} (re-export it with `orchestrator export-fmu`)",
            path.display()
        )
    })?;
    toml::from_str(&text).map_err(|e| {
        format!(
            "{}: {e}; the file is written by `orchestrator export-fmu`: re-export the FMU \
             rather than editing it",
            path.display()
        )
    })
}

impl Static {
    fn new(r: Resolved, resources: PathBuf) -> Static {
        let (_, layout) = describe_with_layout(&r);
        let mut columns: Vec<String> = Vec::new();
        let mut every_step: Vec<bool> = Vec::new();
        let mut col = |name: &str, every: bool| -> usize {
            let c = match columns.iter().position(|c| c == name) {
                Some(c) => c,
                None => {
                    columns.push(name.to_owned());
                    every_step.push(false);
                    columns.len() - 1
                }
            };
            every_step[c] |= every;
            c
        };
        let mut outs = Vec::new();
        let mut reduced: Vec<OutputKind> = Vec::new();
        for o in &r.outputs {
            outs.push(match &o.kind {
                OutputKind::Source(s) => Out::Copy(col(s, false)),
                OutputKind::Ratio([n, d]) => Out::Ratio(col(n, false), col(d, false)),
                k => {
                    for s in k.sources() {
                        col(s, true);
                    }
                    reduced.push(k.clone());
                    Out::Reduced(reduced.len() - 1)
                }
            });
        }
        let index = |name: &str| columns.iter().position(|c| c == name).unwrap_or(0);
        let plans = reduced.iter().filter_map(|k| Plan::new(k, &index)).collect();
        Static {
            r,
            layout,
            resources,
            columns,
            every_step,
            outs,
            plans,
        }
    }

    fn key(&self, v: &Values, t0: f64, stop: Option<f64>) -> Key {
        let params = self
            .r
            .parameters
            .iter()
            .zip(self.layout.parameters.clone())
            .map(|(p, vr)| match p.ty {
                ParamType::Real => PValue::Real(v.real[vr].to_bits()),
                ParamType::Integer => PValue::Integer(v.int[vr]),
                ParamType::Boolean => PValue::Boolean(v.boolean[vr]),
            })
            .collect();
        // Without a stop time from the importer, the scenario's; a start after it gets a grid
        // of one step, and stepping further is refused with the fix.
        let stop = stop.unwrap_or(self.r.stop).max(t0 + self.r.inner_step);
        Key {
            t0: t0.to_bits(),
            stop: stop.to_bits(),
            threads: v.int[self.layout.threads],
            params,
        }
    }

    fn inputs(&self, v: &Values) -> Vec<f64> {
        self.r
            .inputs
            .iter()
            .zip(self.layout.inputs.clone())
            .flat_map(|(i, vr)| std::iter::repeat_n(v.real[vr], i.targets.len()))
            .collect()
    }

    /// A new inner master for `key`: the SSP imported into a folder of its own, the
    /// parameters set as start values, the FMUs loaded and instantiated (not initialized).
    fn build(&self, key: &Key) -> Result<Live, String> {
        let dir = tempfile::Builder::new()
            .prefix("container-")
            .tempdir()
            .map_err(|e| format!("cannot create a folder for the inner FMUs: {e}"))?;
        let ssp = self.resources.join(SYSTEM_FILE);
        let (t0, stop) = (f64::from_bits(key.t0), f64::from_bits(key.stop));
        let mut sc = cosim::ssp::import_ssp(
            &ssp,
            &ImportOptions {
                extract_dir: dir.path().to_owned(),
                step: Some(self.r.inner_step),
                stop: Some(stop),
                resolver: Default::default(),
            },
        )
        .map_err(|e| format!("{e:#}"))?;
        // the study's tables travel in the SSP for the record; the FMUs are built already
        sc.extensions.clear();
        sc.checks.clear();
        sc.experiment.start = t0;
        sc.experiment.stop = stop;
        for (p, value) in self.r.parameters.iter().zip(&key.params) {
            let value = match value {
                PValue::Real(b) => StartValue::Float(f64::from_bits(*b)),
                PValue::Integer(i) => StartValue::Int(i64::from(*i)),
                PValue::Boolean(b) => StartValue::Bool(*b),
            };
            for t in &p.targets {
                let (inst, var) = t.split_once('.').unwrap_or((t, ""));
                let Some(i) = sc.instances.iter_mut().find(|i| i.name == inst) else {
                    return Err(format!(
                        "parameter {}: the scenario has no instance '{inst}'",
                        p.name
                    ));
                };
                i.start.insert(var.to_owned(), value.clone());
            }
        }
        let loaded = cosim::execution::load_fmus_with(&sc, dir.path(), cosim::fmu::Validation::Strict, None)
            .map_err(|e| format!("{e:#}"))?;
        let models: Vec<&fmi2_model::ModelDescription> = loaded
            .instance_file
            .iter()
            .map(|&f| loaded.files[f].desc())
            .collect();
        let wiring = sc.resolve(&models).map_err(|e| format!("{e:#}"))?;
        let var_of = |name: &str| -> Result<(usize, usize), String> {
            let (inst, var) = name.split_once('.').unwrap_or((name, ""));
            let i = sc
                .instances
                .iter()
                .position(|x| x.name == inst)
                .ok_or_else(|| format!("{name}: the scenario has no instance '{inst}'"))?;
            let vi = models[i]
                .variables
                .iter()
                .position(|v| v.name == var)
                .ok_or_else(|| format!("{name}: instance '{inst}' has no variable {var:?}"))?;
            Ok((i, vi))
        };
        let columns = self
            .columns
            .iter()
            .map(|c| var_of(c))
            .collect::<Result<Vec<_>, _>>()?;
        let external = self
            .r
            .inputs
            .iter()
            .flat_map(|i| i.targets.iter())
            .map(|t| var_of(t))
            .collect::<Result<Vec<_>, _>>()?;
        let n_external = external.len();
        let instances: Vec<(String, usize)> = sc
            .instances
            .iter()
            .zip(&loaded.instance_file)
            .map(|(i, &f)| (i.name.clone(), f))
            .collect();
        let grid = *wiring.grid();
        drop(models);
        // More workers than inner instances would only idle (the results are the same for
        // any number); an importer's `threads` = i32::MAX would otherwise start rayon's
        // maximum of 65535 threads and hang the call.
        let threads = usize::try_from(key.threads.max(1))
            .unwrap_or(1)
            .min(instances.len().max(1));
        let master = Master::new(MasterSpec {
            fmus: loaded.files.clone(),
            instances,
            wiring: &wiring,
            columns,
            every_step: self.every_step.clone(),
            names: ColumnNames::Qualified,
            external,
            logging_on: false,
            threads,
        })
        .map_err(|e| format!("{e:#}"))?;
        if master.columns() != &self.columns[..] {
            return Err("internal error: the inner master's columns differ from the container's".into());
        }
        Ok(Live {
            master,
            _extracted: dir,
            grid,
            n_external,
        })
    }

    /// The outputs at the end of a communication step: the row (read in full by
    /// `final_row`) and the reductions including this point.
    fn write_outputs(&self, v: &mut Values, row: &[f64], acc: &Acc) {
        let mut now = acc.clone();
        now.observe(&self.plans, row);
        for (o, vr) in self.outs.iter().zip(self.layout.outputs.clone()) {
            v.real[vr] = match *o {
                Out::Copy(c) => row[c],
                Out::Ratio(n, d) => row[n] / row[d],
                Out::Reduced(r) => now.0[r],
            };
        }
    }
}

impl Container {
    fn id(&mut self) -> u64 {
        if self.id == 0 {
            self.id = logging::new_id();
        }
        self.id
    }

    fn live(&mut self) -> Result<&mut Live, String> {
        self.live
            .as_deref_mut()
            .ok_or_else(|| "the inner master is not running (not initialized)".to_owned())
    }
}

impl Model for Container {
    const MODEL_IDENTIFIER: &'static str = crate::MODEL_IDENTIFIER;
    type Static = Static;

    fn instantiate(resources: Option<&Path>) -> Result<(Self, Arc<Static>, Arc<ModelDescription>), String> {
        let Some(resources) = resources else {
            return Err(format!(
                "a container FMU needs its resources folder ({SPEC_FILE}, {SYSTEM_FILE}); the \
                 importer gave no fmuResourceLocation"
            ));
        };
        let r = read_resolved(resources)?;
        if !resources.join(SYSTEM_FILE).is_file() {
            return Err(format!(
                "{} is missing; re-export the FMU with `orchestrator export-fmu`",
                resources.join(SYSTEM_FILE).display()
            ));
        }
        logging::install();
        let desc = crate::describe(&r);
        let st = Static::new(r, resources.to_owned());
        Ok((Container::default(), Arc::new(st), Arc::new(desc)))
    }

    fn setup_experiment(&mut self, _start: f64, stop: Option<f64>) {
        self.stop = stop;
    }

    fn initialize(&mut self, st: &Static, v: &mut Values, ctx: &mut Ctx, t0: f64) -> Result<(), String> {
        let id = self.id();
        let _running = logging::Running::new(id);
        let key = st.key(v, t0, self.stop);
        let inputs = st.inputs(v);
        let bits: Vec<u64> = inputs.iter().map(|x| x.to_bits()).collect();
        let r = (|| {
            if self.live.is_none() || self.key.as_ref() != Some(&key) || self.init_inputs != bits {
                self.live = None; // the old inner instances go first
                self.live = Some(Box::new(st.build(&key)?));
                self.key = Some(key);
                self.init_inputs = bits;
                self.k = 0;
                self.acc = Acc(vec![0.0; st.plans.len()]);
                let live = self.live()?;
                live.master.set_external(live.n_external, inputs);
                live.master
                    .initialize()
                    .map_err(|f| format!("{f} during initialization"))?;
                live.master.final_row(0).map_err(|f| f.to_string())?;
            }
            let live = self.live.as_deref().ok_or("no inner master")?;
            st.write_outputs(v, live.master.row(), &self.acc);
            Ok(())
        })();
        logging::drain_into(id, ctx);
        if r.is_err() {
            self.live = None;
            self.key = None;
        }
        r
    }

    fn do_step(&mut self, st: &Static, v: &mut Values, ctx: &mut Ctx, t: f64, h: f64) -> Result<(), String> {
        let id = self.id();
        let _running = logging::Running::new(id);
        let r = self.step(st, v, t, h);
        logging::drain_into(id, ctx);
        r
    }

    fn snapshot(&mut self, _st: &Static) -> Result<Self, String> {
        let mut s = self.clone();
        s.saved = match self.live.as_deref_mut() {
            Some(live) => {
                let t = live.grid.t(self.k);
                Some(live.master.save_state(t).map_err(|f| f.to_string())?)
            }
            None => None,
        };
        Ok(s)
    }

    fn restore(&mut self, st: &Static, from: &Self) -> Result<(), String> {
        let id = self.id();
        let _running = logging::Running::new(id);
        let r = (|| {
            match (&from.saved, &from.key) {
                (Some(state), Some(key)) => {
                    if self.live.is_none() || self.key.as_ref() != Some(key) {
                        self.live = None;
                        self.live = Some(Box::new(st.build(key)?));
                    }
                    let t = {
                        let live = self.live()?;
                        live.grid.t(from.k)
                    };
                    self.live()?
                        .master
                        .load_state(state, t)
                        .map_err(|f| f.to_string())?;
                }
                // taken before the inner master existed
                _ => self.live = None,
            }
            self.stop = from.stop;
            self.k = from.k;
            self.key = from.key.clone();
            self.init_inputs = from.init_inputs.clone();
            self.acc = from.acc.clone();
            self.saved = None;
            Ok(())
        })();
        if r.is_err() {
            // a half-restored master is not this instance's state any more
            self.live = None;
            self.key = None;
        }
        r
    }

    fn terminate(&mut self, _st: &Static, ctx: &mut Ctx) -> Result<(), String> {
        let id = self.id();
        let _running = logging::Running::new(id);
        if let Some(live) = self.live.as_deref_mut() {
            live.master.shutdown();
        }
        logging::drain_into(id, ctx);
        Ok(())
    }

    fn check_state(&self, st: &Static) -> Result<(), String> {
        if self.acc.0.len() != st.plans.len() && self.key.is_some() {
            return Err(format!(
                "the state has {} reductions, this container {}",
                self.acc.0.len(),
                st.plans.len()
            ));
        }
        if self
            .key
            .as_ref()
            .is_some_and(|k| k.params.len() != st.r.parameters.len())
        {
            return Err("the state was saved by a container with other parameters".into());
        }
        Ok(())
    }
}

impl Container {
    /// One communication step [t, t + h]: h / inner step inner steps.
    fn step(&mut self, st: &Static, v: &mut Values, t: f64, h: f64) -> Result<(), String> {
        let inner = st.r.inner_step;
        let Some(n) = steps_in(h, inner) else {
            return Err(format!(
                "communication step {h} s is not a whole multiple of the inner step {inner} s \
                 (modelDescription.xml says so in the description; its DefaultExperiment \
                 stepSize is {} s): use a multiple",
                st.r.step
            ));
        };
        let inputs = st.inputs(v);
        let k0 = self.k;
        let Container { live, acc, .. } = self;
        let live = live
            .as_deref_mut()
            .ok_or("the inner master is not running (not initialized)")?;
        let grid = live.grid;
        let expected = grid.t(k0);
        if (t - expected).abs() > 1e-9 * t.abs().max(1.0) {
            return Err(format!(
                "communication point {t} s is not where the inner master is ({expected} s)"
            ));
        }
        if k0 + n > grid.n_steps {
            return Err(format!(
                "stepping to {} s goes past the inner master's stop time {} s; give a stop time \
                 (fmi2SetupExperiment) that covers the run",
                t + h,
                grid.t(grid.n_steps)
            ));
        }
        live.master.set_external(live.n_external, inputs);
        let master = &mut live.master;
        let plans = &st.plans;
        let stepped = master.pool_handle().run(|| {
            for k in k0..k0 + n {
                let acc = &mut *acc;
                master
                    .step_with(k, |row| acc.observe(plans, row))
                    .map_err(|f| (k, f.to_string()))?;
            }
            Ok(())
        });
        if let Err((k, msg)) = stepped {
            self.k = k;
            return Err(msg);
        }
        self.k = k0 + n;
        let live = self.live()?;
        live.master.final_row(k0 + n).map_err(|f| f.to_string())?;
        let live = self.live.as_deref().ok_or("no inner master")?;
        st.write_outputs(v, live.master.row(), &self.acc);
        Ok(())
    }
}
