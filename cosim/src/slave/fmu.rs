//! An FMU instance as a [`Slave`].

use std::ffi::CString;

use super::{Slave, Status};
use crate::fmu::{Common, FmuInstance};
use crate::isolation::{call, Flight};
use fmi::fmi2::{Fmi2Error, Fmi2Res};

/// A co-simulation instance of an FMU (freed when dropped).
pub struct FmuSlave(FmuInstance, Option<Flight>);

impl FmuSlave {
    pub(crate) fn new(inst: FmuInstance, flight: Option<Flight>) -> FmuSlave {
        FmuSlave(inst, flight)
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
        f: impl FnOnce(&mut FmuInstance) -> R,
    ) -> R {
        match self.1 {
            None => f(&mut self.0),
            Some(flight) => {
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
            flight.enter(call::FREE_INSTANCE, None);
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
        self.traced(call::SETUP_EXPERIMENT, Some(start), None, |i| {
            i.setup_experiment(None, start, Some(stop))
        })
    }

    #[inline]
    fn enter_initialization_mode(&mut self) -> Status {
        self.traced(call::ENTER_INIT, None, None, |i| i.enter_initialization_mode())
    }

    #[inline]
    fn exit_initialization_mode(&mut self) -> Status {
        self.traced(call::EXIT_INIT, None, None, |i| i.exit_initialization_mode())
    }

    #[inline]
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        self.traced(call::SET_REAL, None, None, |i| i.set_real(vrs, values))
    }

    #[inline]
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.traced(call::SET_INTEGER, None, None, |i| i.set_integer(vrs, values))
    }

    #[inline]
    fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.traced(call::SET_BOOLEAN, None, None, |i| i.set_boolean(vrs, values))
    }

    fn set_string(&mut self, vrs: &[u32], values: &[CString]) -> Status {
        // the fmi crate drops the status of fmi2SetString past its error
        self.traced(call::SET_STRING, None, None, |i| i.set_string(vrs, values))
            .map(|()| Fmi2Res::OK)
    }

    #[inline]
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        self.traced(call::GET_REAL, None, None, |i| i.get_real(vrs, values))
    }

    #[inline]
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        self.traced(call::GET_INTEGER, None, None, |i| i.get_integer(vrs, values))
    }

    #[inline]
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        self.traced(call::GET_BOOLEAN, None, None, |i| i.get_boolean(vrs, values))
    }

    #[inline]
    fn do_step(&mut self, t: f64, h: f64) -> Status {
        self.traced(call::DO_STEP, Some(t), Some(t + h), |i| i.do_step(t, h, true))
    }

    fn terminate(&mut self) -> Status {
        self.traced(call::TERMINATE, None, None, |i| i.terminate())
    }

    fn failure_detail(&mut self, instance: &str) -> Option<String> {
        // what the FMU logged about it (e.g. which variable became non-finite)
        crate::fmu::fmu_error_detail(instance)
    }

    // Not on the flight page: a master that saves states (a container FMU) runs in the
    // importer's process, never in an isolated child.
    fn save_state(&mut self) -> Result<Vec<u8>, Fmi2Error> {
        self.0.serialize_state()
    }

    fn load_state(&mut self, bytes: &[u8]) -> Status {
        self.0.restore_state(bytes)
    }
}
