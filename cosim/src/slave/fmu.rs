//! An FMU instance as a [`Slave`].

use std::ffi::CString;

use super::{Slave, Status};
use crate::fmu::{AnyInstance, Common};
use crate::isolation::{call, Flight};
use fmi::fmi2::{Fmi2Error, Fmi2Res};

/// A co-simulation instance of an FMI 2.0 or FMI 3.0 FMU (freed when dropped).
pub struct FmuSlave(AnyInstance, Option<Flight>, Option<(f64, f64)>);

/// `$slave.traced(id, time, after, |i| i.$call)` on an FMI 2.0 instance, `$v3` on an FMI
/// 3.0 one.
macro_rules! both {
    ($self:ident, $id:expr, $time:expr, $after:expr, |$i:ident| $v2:expr, |$j:ident| $v3:expr) => {
        $self.traced($id, $time, $after, |inst| match inst {
            AnyInstance::V2($i) => $v2,
            AnyInstance::V3($j) => $v3,
        })
    };
}

impl FmuSlave {
    pub(crate) fn new(inst: AnyInstance, flight: Option<Flight>) -> FmuSlave {
        FmuSlave(inst, flight, None)
    }

    /// Makes call `id` on the instance, noted on the flight page of an isolated run (see
    /// `crate::isolation`); `time` is the instance's time during the call, `after` its time
    /// once the call succeeded, when either is known.
    #[inline(always)]
    fn traced<R>(
        &mut self,
        id: u64,
        time: Option<f64>,
        after: Option<f64>,
        f: impl FnOnce(&mut AnyInstance) -> R,
    ) -> R {
        match self.1 {
            None => f(&mut self.0),
            Some(flight) => {
                let id = if matches!(self.0, AnyInstance::V3(_)) {
                    id + call::FMI3
                } else {
                    id
                };
                flight.enter(id, time);
                let r = f(&mut self.0);
                flight.leave(after);
                r
            }
        }
    }

    /// Frees the instance (fmi2FreeInstance), noted on the flight page.
    pub(crate) fn free(self) {
        if let Some(flight) = self.1 {
            let v3 = if matches!(self.0, AnyInstance::V3(_)) {
                call::FMI3
            } else {
                0
            };
            flight.enter(call::FREE_INSTANCE + v3, None);
            drop(self.0);
            flight.leave(None);
        }
    }
}

// SAFETY: `FmuInstance` is not `Send` because it holds the raw `fmi2Component` pointer and
// the library's function pointers. Moving an instance to another thread is sound because
// (1) `FmuSlave` is not `Sync` and every call takes `&mut self`, so no two threads call one
// instance at the same time, which is what FMI 2.0 requires of an environment (the master
// reaches a slave only through `&mut`: rayon's workers each get their own block of units,
// and its own calls are sequential); (2) the instance's callbacks (our logger, forwarding
// to the thread-safe `log` crate; calloc/free) may run on any thread; (3) stepping
// *different* instances of one FMU at the same time assumes the FMU keeps no mutable state
// shared between instances, as FMI 2.0 implies for
// `canBeInstantiatedOnlyOncePerProcess="false"` (true of this project's FMUs, which have no
// global state); for a foreign FMU that breaks this, run with `--threads 1`, which never
// leaves the calling thread.
unsafe impl Send for FmuSlave {}

impl Slave for FmuSlave {
    #[inline]
    fn setup_experiment(&mut self, start: f64, stop: f64) -> Status {
        // FMI 3.0 has no fmi3SetupExperiment: the times go to fmi3EnterInitializationMode
        if matches!(self.0, AnyInstance::V3(_)) {
            self.2 = Some((start, stop));
            return Ok(Fmi2Res::OK);
        }
        both!(
            self,
            call::SETUP_EXPERIMENT,
            Some(start),
            None,
            |i| i.setup_experiment(None, start, Some(stop)),
            |_j| Ok(Fmi2Res::OK)
        )
    }

    #[inline]
    fn enter_initialization_mode(&mut self) -> Status {
        let (start, stop) = self.2.unwrap_or((0.0, 0.0));
        both!(
            self,
            call::ENTER_INIT,
            None,
            None,
            |i| Common::enter_initialization_mode(i),
            |j| j.enter_initialization_mode(start, stop)
        )
    }

    #[inline]
    fn exit_initialization_mode(&mut self) -> Status {
        both!(
            self,
            call::EXIT_INIT,
            None,
            None,
            |i| Common::exit_initialization_mode(i),
            |j| j.exit_initialization_mode()
        )
    }

    #[inline]
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        both!(
            self,
            call::SET_REAL,
            None,
            None,
            |i| i.set_real(vrs, values),
            |j| j.set_real(vrs, values)
        )
    }

    #[inline]
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        both!(
            self,
            call::SET_INTEGER,
            None,
            None,
            |i| i.set_integer(vrs, values),
            |j| j.set_integer(vrs, values)
        )
    }

    #[inline]
    fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        both!(
            self,
            call::SET_BOOLEAN,
            None,
            None,
            |i| i.set_boolean(vrs, values),
            |j| j.set_boolean(vrs, values)
        )
    }

    fn set_string(&mut self, vrs: &[u32], values: &[CString]) -> Status {
        // the fmi crate drops the status of fmi2SetString past its error
        both!(
            self,
            call::SET_STRING,
            None,
            None,
            |i| i.set_string(vrs, values).map(|()| Fmi2Res::OK),
            |j| j.set_string(vrs, values)
        )
    }

    #[inline]
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        both!(
            self,
            call::GET_REAL,
            None,
            None,
            |i| i.get_real(vrs, values),
            |j| j.get_real(vrs, values)
        )
    }

    #[inline]
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        both!(
            self,
            call::GET_INTEGER,
            None,
            None,
            |i| i.get_integer(vrs, values),
            |j| j.get_integer(vrs, values)
        )
    }

    #[inline]
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        both!(
            self,
            call::GET_BOOLEAN,
            None,
            None,
            |i| i.get_boolean(vrs, values),
            |j| j.get_boolean(vrs, values)
        )
    }

    #[inline]
    fn do_step(&mut self, t: f64, h: f64) -> Status {
        both!(
            self,
            call::DO_STEP,
            Some(t),
            Some(t + h),
            |i| i.do_step(t, h, true),
            |j| j.do_step(t, h)
        )
    }

    fn terminate(&mut self) -> Status {
        both!(self, call::TERMINATE, None, None, |i| Common::terminate(i), |j| j
            .terminate())
    }

    fn failure_detail(&mut self, instance: &str) -> Option<String> {
        // what the FMU logged about it (e.g. which variable became non-finite)
        crate::fmu::fmu_error_detail(instance)
    }

    fn ended(&mut self) -> Option<String> {
        match &self.0 {
            AnyInstance::V3(j) => j.ended().map(str::to_owned),
            AnyInstance::V2(_) => None,
        }
    }

    fn call_name(&self, fmi2: &'static str) -> &'static str {
        match &self.0 {
            AnyInstance::V2(_) => fmi2,
            AnyInstance::V3(_) => fmi3_name(fmi2),
        }
    }

    // Not on the flight page: a master that saves states (a container FMU) runs in the
    // importer's process, never in an isolated child.
    fn save_state(&mut self) -> Result<Vec<u8>, Fmi2Error> {
        match &mut self.0 {
            AnyInstance::V2(i) => i.serialize_state(),
            AnyInstance::V3(j) => j.serialize_state(),
        }
    }

    fn load_state(&mut self, bytes: &[u8]) -> Status {
        match &mut self.0 {
            AnyInstance::V2(i) => i.restore_state(bytes),
            AnyInstance::V3(j) => j.restore_state(bytes),
        }
    }
}

/// The FMI 3.0 function the master's FMI 2.0 call name stands for on an FMI 3.0 instance.
pub(crate) fn fmi3_name(fmi2: &'static str) -> &'static str {
    match fmi2 {
        "fmi2Instantiate" => "fmi3InstantiateCoSimulation",
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => "fmi3EnterInitializationMode",
        "fmi2ExitInitializationMode" => "fmi3ExitInitializationMode",
        "fmi2SetReal" => "fmi3SetFloat64",
        "fmi2SetInteger" => "fmi3SetInt32",
        "fmi2SetBoolean" => "fmi3SetBoolean",
        "fmi2SetString" => "fmi3SetString",
        "fmi2GetReal" => "fmi3GetFloat64",
        "fmi2GetInteger" => "fmi3GetInt32",
        "fmi2GetBoolean" => "fmi3GetBoolean",
        "fmi2DoStep" => "fmi3DoStep",
        "fmi2Terminate" => "fmi3Terminate",
        "fmi2FreeInstance" => "fmi3FreeInstance",
        "fmi2GetFMUstate" => "fmi3GetFMUState",
        "fmi2Warning" => "fmi3Warning",
        "fmi2Discard" => "fmi3Discard",
        "fmi2Error" => "fmi3Error",
        "fmi2Fatal" => "fmi3Fatal",
        "fmi2SetFMUstate" => "fmi3SetFMUState",
        other => other,
    }
}
