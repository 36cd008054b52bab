//! FMI 2.0 co-simulation master for the UAV–UGV formation study: FMU import ([`fmu`]),
//! scenario files ([`scenario`]), master algorithms ([`master`]), streamed CSV results
//! ([`recorder`]), metrics ([`metrics`]), packaging of the project's FMUs ([`pack`]), and the
//! commands behind the `orchestrator` CLI ([`run_scenario`], [`simulate::simulate_fmu`],
//! [`info::fmu_info`]).
//!
//! ```no_run
//! use orchestrator::{run_scenario, RunOptions, Scenario};
//!
//! let mut sc = Scenario::paper()?;
//! sc.experiment.stop = 12.0;
//! let out = run_scenario(&sc, &RunOptions { out_dir: Some("out/short".into()), ..Default::default() })?;
//! assert!(out.complete);
//! println!("{}", out.summary());
//! # Ok::<(), anyhow::Error>(())
//! ```
//!
//! No global state: everything a run needs lives in the values it creates, so several runs
//! may go on in one process (each FMU instance is used by one thread at a time).

pub mod bench;
pub mod elf;
pub mod error;
pub mod fmu;
pub mod generate;
pub mod info;
pub mod inprocess;
pub mod master;
pub mod md;
pub mod metrics;
pub mod pack;
pub mod plots;
pub mod recorder;
pub mod report;
pub mod runner;
pub mod scenario;
pub mod simulate;
pub mod ssp;

pub use error::{exit_code, InputError, SimulationError};
pub use runner::{run_scenario, RunOptions, RunOutcome};
pub use scenario::{Algorithm, Scenario, StartValue};
pub use simulate::{simulate_fmu, SimulateOptions, SimulateOutcome};
