//! Generic FMI 2.0 co-simulation, with no knowledge of any particular model or study.
//!
//! The parts, in the spirit of OSP libcosim:
//! - import: [`fmu`] (loading any FMI 2.0 co-simulation FMU through the `fmi` crate, with
//!   our own [`fmi2_model`] reading of its modelDescription.xml), [`elf`], [`info`];
//! - system description: [`scenario`] (instances, connections, time grid, start values,
//!   records; study tables pass through as extensions handled by a [`scenario::Resolver`]);
//! - algorithm: [`master`] (Gauss–Seidel and Jacobi over a pure plan of the store, the
//!   gathers, the columns and the stages, made before any FMU is instantiated);
//! - observers: [`observer`] (the CSV [`recorder`] is one);
//! - execution: [`execution`] (the run loop, interrupts, failure handling), [`simulate`]
//!   (one FMU like `fmpy simulate`);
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
//! No global state: everything a run needs lives in the values it creates, so several runs
//! may go on in one process (each FMU instance is used by one thread at a time).

pub mod checks;
pub mod elf;
pub mod error;
pub mod execution;
pub mod fmu;
pub mod info;
pub mod master;
pub mod observer;
pub(crate) mod plan;
pub mod progress;
pub mod recorder;
pub mod scenario;
pub mod simulate;
pub mod ssp;
pub mod table;

pub use error::{exit_code, InputError, SimulationError};
pub use execution::{run_scenario, run_scenario_with, RunOptions, RunOutcome, RunSetup};
pub use observer::Observer;
pub use scenario::{Algorithm, Resolver, ResolverHandle, Scenario, StartValue};
pub use simulate::{simulate_fmu, SimulateOptions, SimulateOutcome};
