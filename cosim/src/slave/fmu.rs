//! An FMU instance as a [`Slave`].

use std::ffi::CString;

use super::{Slave, Status};
use crate::fmu::{Common, FmuInstance};
use fmi::fmi2::Fmi2Res;

/// A co-simulation instance of an FMU (freed when dropped).
pub struct FmuSlave(FmuInstance);

impl FmuSlave {
    pub(crate) fn new(inst: FmuInstance) -> FmuSlave {
        FmuSlave(inst)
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
        self.0.setup_experiment(None, start, Some(stop))
    }

    #[inline]
    fn enter_initialization_mode(&mut self) -> Status {
        self.0.enter_initialization_mode()
    }

    #[inline]
    fn exit_initialization_mode(&mut self) -> Status {
        self.0.exit_initialization_mode()
    }

    #[inline]
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        self.0.set_real(vrs, values)
    }

    #[inline]
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.0.set_integer(vrs, values)
    }

    #[inline]
    fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.0.set_boolean(vrs, values)
    }

    fn set_string(&mut self, vrs: &[u32], values: &[CString]) -> Status {
        // the fmi crate drops the status of fmi2SetString past its error
        self.0.set_string(vrs, values).map(|()| Fmi2Res::OK)
    }

    #[inline]
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        self.0.get_real(vrs, values)
    }

    #[inline]
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        self.0.get_integer(vrs, values)
    }

    #[inline]
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        self.0.get_boolean(vrs, values)
    }

    #[inline]
    fn do_step(&mut self, t: f64, h: f64) -> Status {
        self.0.do_step(t, h, true)
    }

    fn terminate(&mut self) -> Status {
        self.0.terminate()
    }

    fn failure_detail(&mut self, instance: &str) -> Option<String> {
        // what the FMU logged about it (e.g. which variable became non-finite)
        crate::fmu::fmu_error_detail(instance)
    }
}
