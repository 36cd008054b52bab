//! What the master asks of a simulator (a *slave*, in OSP libcosim's words): the FMI 2.0
//! co-simulation calls it makes, and nothing else. [`FmuSlave`] is an FMU instance;
//! [`mock::MockSlave`] is a model in plain Rust, so that the master's algorithms, exchanges
//! and failure handling are tested without any FMU.
//!
//! The master is generic over the slave ([`crate::master::Master`]`<S: Slave>`): calls are
//! dispatched statically, so stepping an FMU costs what calling it directly did.

use std::ffi::CString;

pub use fmi::fmi2::{Fmi2Error, Fmi2Res};

mod fmu;
pub mod mock;

pub(crate) use self::fmu::fmi3_name;
pub use self::fmu::FmuSlave;

/// The outcome of one call: `Ok(OK | Warning | Pending)` or `Err(Discard | Error | Fatal)`,
/// as FMI 2.0 defines them.
pub type Status = Result<Fmi2Res, Fmi2Error>;

/// One simulator, called by one thread at a time (`Send`, not `Sync`): the FMI 2.0
/// co-simulation calls the master makes, with value references into slices.
pub trait Slave: Send {
    /// `fmi2SetupExperiment` with no tolerance and the stop time defined.
    fn setup_experiment(&mut self, start: f64, stop: f64) -> Status;
    fn enter_initialization_mode(&mut self) -> Status;
    fn exit_initialization_mode(&mut self) -> Status;
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status;
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status;
    /// FMI booleans: 0 is false, anything else true.
    fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Status;
    fn set_string(&mut self, vrs: &[u32], values: &[CString]) -> Status;
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Status;
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Status;
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Status;
    /// `fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint = true)`.
    fn do_step(&mut self, t: f64, h: f64) -> Status;
    fn terminate(&mut self) -> Status;
    /// What the simulator said about the call that just failed (an FMU's logged errors),
    /// for the failure's message; `instance` is its instance name.
    fn failure_detail(&mut self, instance: &str) -> Option<String>;
    /// Why the simulator ended the simulation, if it did (an FMI 3.0 FMU whose fmi3DoStep
    /// said terminateSimulation = true); asked when a call failed.
    fn ended(&mut self) -> Option<String> {
        None
    }
    /// The name of the simulator's function the master's call `fmi2` (an FMI 2.0 name)
    /// made, for messages: an FMI 3.0 FMU's name for it.
    fn call_name(&self, fmi2: &'static str) -> &'static str {
        fmi2
    }
    /// The simulator's whole state as bytes (an FMU's serialised FMU state); `Err(Error)`
    /// from one that cannot (the default).
    fn save_state(&mut self) -> Result<Vec<u8>, Fmi2Error> {
        Err(Fmi2Error::Error)
    }
    /// Sets a state [`Slave::save_state`] gave.
    fn load_state(&mut self, _bytes: &[u8]) -> Status {
        Err(Fmi2Error::Error)
    }
}
