//! Importing FMI 2.0 co-simulation FMUs through the `fmi` crate.
//!
//! [`FmuFile::load`] opens a `.fmu` once and checks, before anything is loaded, what the
//! `fmi` crate does not: the archive is a zip with `modelDescription.xml` at its root, the
//! FMU is FMI 2.0 and has a `CoSimulation` element, and `binaries/linux64/<modelIdentifier>.so`
//! is there ([`inspect`]). It then unpacks the archive (once, into a temporary folder owned
//! by the [`FmuFile`]) with [`fmi::import::from_path`], whose strict parser must accept the
//! model description too, and opens the library through the crate's binding, which must
//! load and export the FMI functions the master calls (`load`). [`FmuFile::instantiate`]
//! creates any number of co-simulation instances of the unpacked FMU ([`FmuInstance`]: the
//! `fmi` crate's binding of the library, but the orchestrator's own callbacks, which
//! handle what FMI 2.0 does not expect; see `callbacks`). The extra attributes the `fmi`
//! crate drops (unit, min, max, dependencies) come from our own parse in [`fmi2_model`].
//!
//! An FMI 3.0 FMU and a Model Exchange FMU without `<CoSimulation>` are refused with an
//! error that says what they are and what is supported (FMI 2.0 co-simulation).
//!
//! Every FMU is validated on load ([`fmi2_model::validate`]: the FMI 2.0 schema and the
//! rules of the standard's text, each problem with its line and rule): [`Validation`] says
//! whether an FMU with problems is refused (the default) or loaded with a warning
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
mod load;

pub use cache::FmuCache;
pub use capture::install_logger;
pub(crate) use capture::{fmu_error_detail, guarded};
pub use fmi::fmi2::instance::Common;
pub use instance::FmuInstance;
pub(crate) use load::no_co_simulation;
pub use load::{inspect, problem_list, FmuFile, Validation};
