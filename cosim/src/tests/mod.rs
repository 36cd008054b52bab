//! The master with mock slaves (`crate::slave::mock`): its algorithms, exchanges, plan,
//! stages, failure handling and threads, proved without any FMU.

mod algorithms;
mod failures;
mod plan;
mod threads;

use std::sync::Arc;

use anyhow::Result;
use fmi2_model::{Causality, CoSimulation, ModelDescription, VarType, Variability, Variable};

use crate::execution::{step_loop, Stepped};
use crate::master::{ColumnNames, Master, SlaveSpec};
use crate::observer::Observer;
use crate::scenario::{Algorithm, Connection, Grid, Wiring};
use crate::slave::mock::{Journal, MockSlave};

/// A variable of type `ty` (continuous when Real, else discrete), with nothing else
/// declared: what the plan and the master read of a model description.
pub(crate) fn var(name: &str, vr: u32, ty: VarType, causality: Causality) -> Variable {
    Variable {
        name: name.into(),
        vr,
        ty,
        causality,
        variability: if ty == VarType::Real {
            Variability::Continuous
        } else {
            Variability::Discrete
        },
        initial: None,
        start: None,
        unit: None,
        min: None,
        max: None,
        description: None,
        declared_type: None,
        line: 0,
    }
}

/// A Real variable.
fn real(name: &str, vr: u32, causality: Causality) -> Variable {
    var(name, vr, VarType::Real, causality)
}

fn model(name: &str, vars: Vec<Variable>) -> Arc<ModelDescription> {
    // Not a struct literal: the name index is private (the plan does not look names up).
    let mut md = ModelDescription::default();
    md.fmi_version = "2.0".into();
    md.model_name = name.into();
    md.co_simulation = Some(CoSimulation::default());
    md.variables = vars;
    Arc::new(md)
}

/// t0 = 1 s, h = 0.25 s (exact in binary), 4 steps, every row recorded.
fn grid() -> Grid {
    Grid {
        t0: 1.0,
        h: 0.25,
        n_steps: 4,
        last_step: None,
        record_every: 1,
        stop: 2.0,
    }
}

/// Mock instances and their connections, before the master exists.
struct System {
    models: Vec<Arc<ModelDescription>>,
    instances: Vec<(String, usize)>,
    slaves: Vec<MockSlave>,
    feedthrough: Vec<bool>,
    connections: Vec<Connection>,
    journal: Journal,
    grid: Grid,
}

impl System {
    fn new() -> System {
        System {
            models: Vec::new(),
            instances: Vec::new(),
            slaves: Vec::new(),
            feedthrough: Vec::new(),
            connections: Vec::new(),
            journal: Journal::default(),
            grid: grid(),
        }
    }

    /// Adds instance `name` of model `md`, its mock made by `make`; returns its index.
    fn add(
        &mut self,
        name: &str,
        md: Arc<ModelDescription>,
        feedthrough: bool,
        make: impl FnOnce(MockSlave) -> MockSlave,
    ) -> usize {
        self.models.push(md);
        self.instances.push((name.into(), self.models.len() - 1));
        self.slaves.push(make(MockSlave::new(name, &self.journal)));
        self.feedthrough.push(feedthrough);
        self.instances.len() - 1
    }

    /// Changes the mock of instance `name` (e.g. to make it fail).
    fn adapt(&mut self, name: &str, f: impl FnOnce(MockSlave) -> MockSlave) {
        let i = self
            .instances
            .iter()
            .position(|(n, _)| n == name)
            .expect("an instance");
        let m = self.slaves.remove(i);
        self.slaves.insert(i, f(m));
    }

    fn var(&self, i: usize, name: &str) -> (usize, usize) {
        let vi = self.models[i]
            .variables
            .iter()
            .position(|v| v.name == name)
            .unwrap_or_else(|| panic!("instance {i} has no variable {name}"));
        (i, vi)
    }

    /// Connects Real output `from` to Real input `to`, each (instance, variable name).
    fn connect(&mut self, from: (usize, &str), to: (usize, &str)) {
        let c = Connection {
            from: self.var(from.0, from.1),
            to: self.var(to.0, to.1),
            ty: VarType::Real,
        };
        self.connections.push(c);
    }

    /// The master of these mocks, every output a column read at every step.
    fn master(self, algorithm: Algorithm, order: Vec<usize>, threads: usize) -> Master<MockSlave> {
        self.master_reading(algorithm, order, threads, Vec::new())
    }

    /// The master of these mocks, every output a column, read at every step where
    /// `every_step` says so (empty: all).
    fn master_reading(
        self,
        algorithm: Algorithm,
        order: Vec<usize>,
        threads: usize,
        every_step: Vec<bool>,
    ) -> Master<MockSlave> {
        let n = self.instances.len();
        let wiring = Wiring {
            grid: self.grid,
            connections: self.connections,
            starts: vec![Vec::new(); n],
            record: Vec::new(),
            order,
            feedthrough: self.feedthrough,
            algorithm,
        };
        let descs: Vec<&ModelDescription> = self.models.iter().map(|m| &**m).collect();
        let columns = crate::master::all_outputs(&descs);
        Master::with_slaves(SlaveSpec {
            models: self.models.clone(),
            instances: self.instances,
            slaves: self.slaves,
            wiring: &wiring,
            columns,
            every_step,
            names: ColumnNames::Qualified,
            external: Vec::new(),
            threads,
        })
        .expect("a master of mocks")
    }
}

const CLOCK: usize = 0;
const GAIN: usize = 1;
const HOLD: usize = 2;

/// clock (y = t, no feedthrough) → gain (y = 2·u, direct feedthrough) → hold (y becomes u
/// at each step, from 0). `adapt` may change each mock, given its name (e.g. to fail).
fn chain(adapt: impl Fn(&str, MockSlave) -> MockSlave) -> System {
    let mut s = System::new();
    let clock = model("clock", vec![real("y", 0, Causality::Output)]);
    let io = |name| {
        model(
            name,
            vec![real("u", 0, Causality::Input), real("y", 1, Causality::Output)],
        )
    };
    s.add("clock", clock, false, |m| {
        adapt("clock", m.outputs(|v, t| v.set_real(0, t)))
    });
    s.add("gain", io("gain"), true, |m| {
        adapt("gain", m.outputs(|v, _| v.set_real(1, 2.0 * v.real(0))))
    });
    s.add("hold", io("hold"), false, |m| {
        adapt(
            "hold",
            m.start_real(1, 0.0).step(|v, _, _| v.set_real(1, v.real(0))),
        )
    });
    s.connect((CLOCK, "y"), (GAIN, "u"));
    s.connect((GAIN, "y"), (HOLD, "u"));
    s
}

/// The Gauss–Seidel order the scenario gives by default: feedthrough first.
const CHAIN_ORDER: [usize; 3] = [GAIN, CLOCK, HOLD];

/// Rows with their times.
type TimedRows = Vec<(f64, Vec<f64>)>;

/// The master's stages: (stepped as `Stage::Many`, its instances).
type Stages = Vec<(bool, Vec<usize>)>;

/// The rows a run showed its observer: every row observed, and the rows of completed
/// points (what results.csv holds when every row is recorded).
#[derive(Default)]
struct Rows {
    observed: TimedRows,
    completed: TimedRows,
}

impl Observer for Rows {
    fn observe(&mut self, t: f64, row: &[f64]) {
        self.observed.push((t, row.to_vec()));
    }

    fn step_complete(&mut self, _k: u64, t: f64, row: &[f64], recorded: bool, _last: bool) -> Result<()> {
        if recorded {
            self.completed.push((t, row.to_vec()));
        }
        Ok(())
    }
}

/// Runs the master as a scenario run does (initialize, step to the stop time or a failure,
/// shut down).
fn run(master: &mut Master<MockSlave>) -> (Stepped, Rows) {
    let mut rows = Rows::default();
    let stepped = step_loop(master, &mut rows, false, &|| false);
    master.shutdown();
    (stepped, rows)
}

/// t_k of [`grid`].
fn t(k: u64) -> f64 {
    grid().t(k)
}
