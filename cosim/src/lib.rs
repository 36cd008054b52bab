//! Generic FMI 2.0 co-simulation, with no knowledge of any particular model or study.
//!
//! The parts, in the spirit of OSP libcosim:
//! - import: [`fmu`] (loading any FMI 2.0 co-simulation FMU through the `fmi` crate, with
//!   our own [`fmi2_model`] reading of its modelDescription.xml), [`info`];
//! - system description: [`scenario`] (instances, connections, time grid, start values,
//!   records; study tables pass through as extensions handled by a [`scenario::Resolver`]);
//! - algorithm: [`master`] (Gauss–Seidel and Jacobi over a pure plan of the store, the
//!   gathers, the columns and the stages, made before any FMU is instantiated), stepping
//!   any [`slave::Slave`]: an FMU instance, or a [`slave::mock::MockSlave`] in tests;
//! - observers: [`observer`] (the CSV [`recorder`] is one);
//! - execution: [`execution`] (the run loop, interrupts, failure handling), [`simulate`]
//!   (one FMU like `fmpy simulate`), [`isolation`] (the master in a child process, so that
//!   an FMU that crashes or hangs takes neither the orchestrator nor the rows with it);
//! - exchange: [`ssp`] (SSP 1.0 import and export).
//!
//! ```no_run
//! use cosim::{run_scenario, RunOptions, Scenario};
//!
//! let sc = Scenario::from_file(std::path::Path::new("system.toml"))?;
//! let out = run_scenario(&sc, &RunOptions { out_dir: Some("out/system".into()), ..Default::default() })?;
//! println!("{}", out.summary());
//! # Ok::<(), anyhow::Error>(())
//! ```
//!
//! No global state of its own but the FMU error capture: everything a run needs lives in the
//! values it creates, so several runs may go on in one process (each FMU instance is used
//! by one thread at a time). What is global is the `log` backend (one per process, as the
//! `log` crate has it; [`fmu::install_logger`] installs one that passes every record on and
//! keeps nothing itself) and, behind it, a thread-local list of the error messages FMU
//! instances logged, by instance name. An FMU logs on the thread that called it and the
//! master reads the list right after that call, on the same thread, so other runs do not
//! mix in; the list only words the reason of a failure, never a result (see
//! `cosim::fmu::capture`).

pub mod checks;
pub mod error;
pub mod execution;
pub mod fmu;
pub mod info;
pub mod isolation;
pub mod master;
pub mod observer;
pub(crate) mod plan;
pub mod progress;
pub mod recorder;
pub mod scenario;
pub mod simulate;
pub mod slave;
pub mod ssp;
pub mod table;
#[cfg(test)]
mod tests;

pub use error::{exit_code, InputError, SimulationError};
pub use execution::{run_scenario, run_scenario_with, RunOptions, RunOutcome, RunSetup};
pub use isolation::Isolation;
pub use observer::Observer;
pub use scenario::{Algorithm, Resolver, ResolverHandle, Scenario, StartValue};
pub use simulate::{simulate_fmu, SimulateOptions, SimulateOutcome};
