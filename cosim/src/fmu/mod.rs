//! Importing FMI 2.0 co-simulation FMUs through the `fmi` crate.
//!
//! [`FmuFile::load`] opens a `.fmu` once and checks, before anything is loaded, what the
//! `fmi` crate does not: the archive is a zip with `modelDescription.xml` at its root, the
//! FMU is FMI 2.0 and has a `CoSimulation` element, and `binaries/linux64/<modelIdentifier>.so`
//! is there ([`inspect`]). It then validates the description, unpacks the archive (once,
//! into a temporary folder owned by the [`FmuFile`]) with the zip crate and opens the library
//! through the `fmi` crate's binding, which must load and export the FMI functions the master
//! calls (`load`). The project's own parse ([`fmi2_model::parse`], one set of types for the
//! exporter and the importer) is the only parse: the `fmi` crate's import, whose strict parser
//! refuses files that fmpy and the FMI Library run, is not used, so `--no-validate` runs any
//! FMU whose binary loads. [`FmuFile::instantiate`] creates any number of co-simulation
//! instances of the unpacked FMU ([`FmuInstance`]: the `fmi` crate's binding of the library,
//! but the orchestrator's own callbacks, which handle what FMI 2.0 does not expect; see
//! `callbacks`).
//!
//! An FMI 3.0 Co-Simulation FMU is loaded next to FMI 2.0 ones (`v3`: its description,
//! validated with [`fmi3_model::validate`], and the FMI 2.0-shaped view of it the rest of
//! cosim reads; `instance3`: its instances, through the `fmi` crate's FMI 3.0 binding). A
//! Model Exchange FMU without `<CoSimulation>`, and an FMI 3.0 FMU with clocks, Scheduled
//! Execution only or needsExecutionTool, are refused with an error that says what they are
//! and what is supported.
//!
//! Every FMU is validated on load ([`fmi2_model::validate`]: the FMI 2.0 schema and the
//! rules of the standard's text, each problem with its line, rule and
//! [`fmi2_model::Severity`]). An error (what fmpy's `simulate_fmu` refuses, what the FMI
//! Library does not load, what would make the run wrong) refuses the FMU; a warning (the rest
//! of the standard, all that only fmpy's `validate_fmu` flags) is logged once and the FMU
//! runs. [`Validation`] says whether errors refuse (the default) or are warnings too
//! (`--no-validate`). The choice travels with the call ([`FmuFile::load_with`]), never
//! through global state.
//!
//! What an FMU logs goes to the `log` crate; the error-level messages are also kept, so
//! that a failure can say what its FMU reported (`capture`, [`install_logger`]).
//! [`FmuFile`]s can be shared by the runs of one process through an [`FmuCache`].
//!
//! Every error says which file is wrong, what is wrong with it and what to do.

mod cache;
mod callbacks;
mod capture;
mod instance;
mod instance3;
mod load;
mod v3;

pub use cache::FmuCache;
pub use capture::install_logger;
pub(crate) use capture::{fmu_error_detail, guarded};
pub use fmi::fmi2::instance::Common;
pub use instance::FmuInstance;
pub use instance3::Fmu3Instance;

/// An instance of an FMI 2.0 or an FMI 3.0 FMU ([`FmuFile::instantiate_any`]).
// The FMI 2.0 instance stays inline, where the master reached it before FMI 3.0 came;
// the FMI 3.0 one is boxed.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum AnyInstance {
    V2(FmuInstance),
    V3(Box<Fmu3Instance>),
}

impl FmuFile {
    /// Creates a co-simulation instance called `name` of the FMU, whichever its FMI version.
    pub fn instantiate_any(&self, name: &str, logging_on: bool) -> anyhow::Result<AnyInstance> {
        self.binary.instantiate_any(name, logging_on)
    }
}

impl FmuBinary {
    /// [`FmuFile::instantiate_any`].
    pub(crate) fn instantiate_any(&self, name: &str, logging_on: bool) -> anyhow::Result<AnyInstance> {
        if self.v3.is_some() {
            self.instantiate3(name, logging_on)
                .map(|i| AnyInstance::V3(Box::new(i)))
        } else {
            self.instantiate(name, logging_on).map(AnyInstance::V2)
        }
    }
}
pub(crate) use load::no_co_simulation;
pub(crate) use load::FmuBinary;
pub use load::{inspect, inspect_fmi3, problem_list, FmuFile, Validation};
pub(crate) use v3::refusal as fmi3_refusal;
