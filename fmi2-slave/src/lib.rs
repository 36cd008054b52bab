//! FMI 2.0 co-simulation export layer shared by the project's FMUs.
//!
//! A model implements [`Model`] in safe Rust; [`export_fmu!`] expands, in the model's
//! `cdylib` crate, into the 34 `extern "C"` functions of FMI 2.0 for Co-Simulation, each a
//! thin call into [`ffi`], the only module allowed `unsafe` code (`unsafe_code` is denied
//! everywhere else). `instance::Instance` holds the FMI state machine; `xml` writes
//! modelDescription.xml from the same [`VarTable`] the instance uses, and [`package`] zips
//! the `.fmu`.
//!
//! Public is only what the model crates, their `cdylib`s (through [`export_fmu!`]), the
//! orchestrator and `tests/abi` use; everything else is `pub(crate)`.
#![deny(unsafe_code)]

#[allow(unsafe_code)]
pub mod ffi;
pub(crate) mod instance;
pub mod package;
pub(crate) mod uri;
pub(crate) mod variables;
pub(crate) mod xml;

#[cfg(test)]
mod tests;

use std::path::Path;
use std::sync::Arc;

pub use variables::{
    Causality, Dependencies, Initial, Start, Strings, Values, VarTable, VarType, Variability, Variable, Vr,
    UNITS,
};

/// Whether every value of `xs` is finite, in one pass without a branch per value: `x * 0` is
/// ±0 for a finite `x` and NaN for ±inf and NaN, so a sum of them stays 0 exactly when all
/// are finite (no overflow can fake a hit). Two independent sums let the compiler use both
/// lanes of a 128-bit register; about 1.5 instructions per value against 5 for a test per
/// value, which matters in the scans after every step (outputs, states).
#[inline]
pub fn all_finite(xs: &[f64]) -> bool {
    let mut pairs = xs.chunks_exact(2);
    let mut acc = [0.0f64; 2];
    for p in &mut pairs {
        acc[0] += p[0] * 0.0;
        acc[1] += p[1] * 0.0;
    }
    let tail = pairs.remainder().iter().fold(0.0, |a, x| a + x * 0.0);
    acc[0] + acc[1] + tail == 0.0
}

/// Log categories declared in modelDescription.xml and honoured by `fmi2SetDebugLogging`.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Model events: clamps, limits reached, state restores",
    ),
    ("logStatusWarning", "Calls that returned fmi2Warning"),
    ("logStatusError", "Calls that returned fmi2Error"),
    ("logStatusFatal", "Calls that returned fmi2Fatal"),
    ("logCalls", "Every FMI function call"),
];

/// Static facts about a model, written to modelDescription.xml.
#[derive(Clone, Debug)]
pub struct ModelInfo {
    pub model_name: String,
    pub model_identifier: &'static str,
    pub description: String,
    pub version: &'static str,
}

/// What an FMU is: its identity and its variable table.
#[derive(Clone, Debug)]
pub struct ModelDescription {
    pub(crate) info: ModelInfo,
    pub vars: VarTable,
    pub guid: String,
    /// Default experiment (start, stop, step) written to modelDescription.xml.
    pub(crate) default_experiment: Option<(f64, f64, f64)>,
    /// `canGetAndSetFMUstate` and `canSerializeFMUstate`: true unless the model says
    /// otherwise ([`ModelDescription::with_state_support`]); the instance refuses the state
    /// calls of a capability it does not declare.
    pub(crate) can_get_and_set_state: bool,
    pub(crate) can_serialize_state: bool,
    /// `canBeInstantiatedOnlyOncePerProcess` (false unless
    /// [`ModelDescription::only_once_per_process`]).
    pub(crate) only_once_per_process: bool,
    /// What the instances check their calls against ([`ModelDescription::layout`]).
    layout: LayoutCell,
}

/// The cell of [`ModelDescription::layout`]. A clone starts empty: the clone's table may
/// be changed before its first instance, and its layout is then derived from the change.
#[derive(Debug, Default)]
struct LayoutCell(std::sync::OnceLock<Arc<instance::Layout>>);

impl Clone for LayoutCell {
    fn clone(&self) -> Self {
        LayoutCell::default()
    }
}

impl ModelDescription {
    pub fn new(info: ModelInfo, vars: VarTable, default_experiment: Option<(f64, f64, f64)>) -> Self {
        let guid = vars.guid(info.model_identifier, info.version);
        Self {
            info,
            vars,
            guid,
            default_experiment,
            can_get_and_set_state: true,
            can_serialize_state: true,
            only_once_per_process: false,
            layout: LayoutCell::default(),
        }
    }

    /// The checks' view of the table, built at the first instantiation and shared by every
    /// instance of this description (the table does not change once instances exist).
    pub(crate) fn layout(&self) -> Arc<instance::Layout> {
        self.layout
            .0
            .get_or_init(|| Arc::new(instance::Layout::of(self)))
            .clone()
    }

    /// The description declaring `canBeInstantiatedOnlyOncePerProcess`: a container of an
    /// FMU that declares it instantiates that FMU once per instance of its own.
    pub fn only_once_per_process(mut self, once: bool) -> Self {
        self.only_once_per_process = once;
        self
    }

    /// The description with the FMU-state capabilities `get_set` and `serialize` (serialising
    /// needs get/set: `serialize` counts only with `get_set`). A model whose state lives
    /// partly outside it (a container of other FMUs) declares what its parts support.
    pub fn with_state_support(mut self, get_set: bool, serialize: bool) -> Self {
        self.can_get_and_set_state = get_set;
        self.can_serialize_state = get_set && serialize;
        self
    }

    /// modelDescription.xml for this description.
    pub fn to_xml(&self) -> String {
        xml::model_description_xml(self)
    }
}

/// Severity of a message a model reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogLevel {
    Info,
    Warning,
    Error,
}

/// Messages produced during one call; the instance forwards them to the logger.
#[derive(Debug, Default)]
pub struct Ctx {
    messages: Vec<(LogLevel, &'static str, String)>,
}

impl Ctx {
    /// Something went wrong but the computation continues (category `logStatusWarning`).
    pub fn warning(&mut self, msg: impl Into<String>) {
        self.messages
            .push((LogLevel::Warning, "logStatusWarning", msg.into()));
    }

    /// A message in `category` (one of [`LOG_CATEGORIES`]) at `level`: shown when the
    /// importer enabled logging and that category (errors always).
    pub fn log(&mut self, level: LogLevel, category: &'static str, msg: impl Into<String>) {
        self.messages.push((level, category, msg.into()));
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.messages.is_empty()
    }

    pub fn drain(&mut self) -> std::vec::Drain<'_, (LogLevel, &'static str, String)> {
        self.messages.drain(..)
    }
}

/// A co-simulation model in safe Rust. The instance owns a [`Values`] array indexed by
/// value reference; the model reads parameters and inputs from it and writes outputs.
///
/// `Self` is the model's dynamic state: everything `fmi2GetFMUstate` and
/// `fmi2SerializeFMUstate` must capture. What never changes after instantiation (value
/// references, a graph read from the resources) is [`Model::Static`], shared by the
/// instance and passed to every call, never serialised. No global state.
pub trait Model: Clone + serde::Serialize + serde::de::DeserializeOwned + 'static {
    /// The model identifier: also the name of the shared library in the archive.
    const MODEL_IDENTIFIER: &'static str;

    /// Immutable data of one instance.
    type Static: 'static;

    /// The outputs are algebraic in the inputs, the parameters and the time (no state):
    /// `fmi2DoStep` then only advances the time, and the outputs are computed by
    /// [`Model::update_outputs`] when next read. A master that sets new inputs before
    /// reading (Gauss–Seidel) so pays for one evaluation per step instead of two.
    const LAZY_OUTPUTS: bool = false;

    /// Builds the model description, the static data and a fresh state; `resources` is the
    /// unpacked `resources/` folder when the importer gave one. The result must depend on
    /// the resources only: while an instance of the same resources lives, a new instance
    /// gets a clone of its fresh state and shares its description and static data.
    #[allow(clippy::type_complexity)]
    fn instantiate(
        resources: Option<&Path>,
    ) -> Result<(Self, Arc<Self::Static>, Arc<ModelDescription>), String>;

    /// Reads parameters, sets the initial state and writes every output for time `t0`.
    /// Called at `fmi2ExitInitializationMode`, and in initialization mode whenever outputs
    /// are read after a change, so that it must be idempotent.
    fn initialize(&mut self, st: &Self::Static, v: &mut Values, ctx: &mut Ctx, t0: f64)
        -> Result<(), String>;

    /// Advances from `t` to `t + h` with the inputs held, then writes the outputs.
    fn do_step(
        &mut self,
        st: &Self::Static,
        v: &mut Values,
        ctx: &mut Ctx,
        t: f64,
        h: f64,
    ) -> Result<(), String>;

    /// Recomputes the outputs that have direct feedthrough after inputs changed at time `t`.
    fn update_outputs(
        &mut self,
        _st: &Self::Static,
        _v: &mut Values,
        _ctx: &mut Ctx,
        _t: f64,
    ) -> Result<(), String> {
        Ok(())
    }

    /// Checks that a deserialised state fits this instance (sizes, finite values).
    fn check_state(&self, _st: &Self::Static) -> Result<(), String> {
        Ok(())
    }

    /// The state `fmi2GetFMUstate` keeps. A model whose whole state is `Self` is its own
    /// snapshot; one that drives live resources (other FMUs' instances) captures them here.
    fn snapshot(&mut self, _st: &Self::Static) -> Result<Self, String> {
        Ok(self.clone())
    }

    /// Makes `self` the state `snapshot` was taken of (`fmi2SetFMUstate`, and a deserialised
    /// state). The default replaces `self`; a model with live resources keeps them and
    /// restores their state.
    fn restore(&mut self, _st: &Self::Static, snapshot: &Self) -> Result<(), String> {
        *self = snapshot.clone();
        Ok(())
    }

    /// `fmi2SetupExperiment` accepted `start` and `stop` (`None`: no stop time defined);
    /// `initialize` gets the start time again. Nothing by default: a model that must know
    /// the stop time before it initializes (a container sizing its inner time grid) keeps it.
    fn setup_experiment(&mut self, _start: f64, _stop: Option<f64>) {}

    /// `fmi2Terminate`: what the model must end (live resources); nothing by default.
    fn terminate(&mut self, _st: &Self::Static, _ctx: &mut Ctx) -> Result<(), String> {
        Ok(())
    }
}
