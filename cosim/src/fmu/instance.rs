//! [`FmuInstance`]: a co-simulation instance of an FMU, created with the orchestrator's own
//! callbacks (`super::callbacks`; the `fmi` crate's instances cannot be given other
//! callbacks), and [`FmuFile::instantiate`], which creates it. It implements the `fmi`
//! crate's [`Common`] trait and has the co-simulation calls as its own methods, so it is used
//! like the crate's `InstanceCS`; it also never panics on what the FMU returns: a status outside
//! `fmi2Status` is an `fmi2Fatal` that says so, a function the binary lacks an
//! `fmi2Error`, a NULL string an `fmi2Error`.

use std::ffi::{c_char, CString};
use std::sync::Arc;

use fmi::fmi2::binding::{self, fmi2CallbackFunctions, fmi2Component, Fmi2Binding};
use fmi::fmi2::instance::Common;
use fmi::fmi2::{Fmi2Error, Fmi2Res, Fmi2Status};
use fmi::traits::FmiInstance;

use anyhow::Result;

use super::callbacks::{self, c_bytes};
use super::capture::{fmu_error_detail, guarded, record_fmu_error, take_fmu_errors};
use super::{FmuBinary, FmuFile};
use crate::error::input;

/// Longest string read back from fmi2GetString.
const MAX_STRING: usize = 64 << 20;

pub struct FmuInstance {
    name: String,
    binding: Arc<Fmi2Binding>,
    component: fmi2Component,
    /// The callbacks the FMU was given: FMI 2.0 lets it keep the pointer until
    /// fmi2FreeInstance.
    _callbacks: Box<fmi2CallbackFunctions>,
    version: String,
    types_platform: String,
}

impl std::fmt::Debug for FmuInstance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FmuInstance {} {{{:?}}}", self.name, self.component)
    }
}

/// Why [`FmuInstance::new`] failed.
pub(super) enum NewError {
    /// fmi2Instantiate returned NULL.
    Null,
    /// A name, GUID or location with a NUL character, or no fmi2Instantiate.
    Other(String),
}

/// Calls FMI function `$f` of `$self` on its component with the other arguments and
/// maps the status; a function the binary lacks gives `fmi2Error`.
macro_rules! call {
    ($self:ident . $f:ident ( $($arg:expr),* )) => {
        match $self.binding.$f.as_ref() {
            Ok(f) => {
                // SAFETY: `f` was resolved from the FMU's binary under its FMI 2.0 name
                // and signature; `component` is the live instance that binary returned
                // (freed only in Drop); pointer arguments point to buffers of at least
                // the lengths passed with them.
                let s = unsafe { f($self.component $(, $arg)*) };
                $self.status(stringify!($f), s)
            }
            Err(_) => $self.missing(stringify!($f)),
        }
    };
}

impl FmuInstance {
    /// Instantiates the FMU of `binding` for co-simulation as `name`.
    pub(super) fn new(
        binding: Arc<Fmi2Binding>,
        name: &str,
        guid: &str,
        resources: &str,
        logging_on: bool,
    ) -> Result<FmuInstance, NewError> {
        let c = |what: &str, s: &str| {
            CString::new(s).map_err(|_| NewError::Other(format!("the {what} {s:?} contains a NUL character")))
        };
        let (c_name, c_guid, c_resources) = (
            c("instance name", name)?,
            c("GUID", guid)?,
            c("resource location", resources)?,
        );
        let callbacks = Box::new(callbacks::functions());
        let instantiate = binding
            .fmi2Instantiate
            .as_ref()
            .map_err(|_| NewError::Other("the binary does not export fmi2Instantiate".into()))?;
        // SAFETY: the strings are NUL-terminated and live through the call; the
        // callbacks struct lives in a Box the instance keeps until after
        // fmi2FreeInstance.
        let component = unsafe {
            instantiate(
                c_name.as_ptr(),
                binding::fmi2Type_fmi2CoSimulation,
                c_guid.as_ptr(),
                c_resources.as_ptr(),
                &*callbacks,
                0,
                i32::from(logging_on),
            )
        };
        if component.is_null() {
            return Err(NewError::Null);
        }
        let text = |f: &Result<unsafe extern "C" fn() -> *const c_char, _>| match f {
            // SAFETY: a function without arguments returning a C string the FMU owns (or
            // NULL, taken as empty), read at once.
            Ok(f) => unsafe { c_bytes(f(), 256) }
                .map(|(t, _)| String::from_utf8_lossy(t).into_owned())
                .unwrap_or_default(),
            Err(_) => String::new(),
        };
        let version = text(&binding.fmi2GetVersion);
        let types_platform = text(&binding.fmi2GetTypesPlatform);
        Ok(FmuInstance {
            name: name.to_owned(),
            binding,
            component,
            _callbacks: callbacks,
            version,
            types_platform,
        })
    }

    /// The status of FMI call `call`, as the `fmi` crate's types say it.
    fn status(&self, call: &str, s: binding::fmi2Status) -> Result<Fmi2Res, Fmi2Error> {
        match s {
            binding::fmi2Status_fmi2OK => Ok(Fmi2Res::OK),
            binding::fmi2Status_fmi2Warning => Ok(Fmi2Res::Warning),
            binding::fmi2Status_fmi2Pending => Ok(Fmi2Res::Pending),
            binding::fmi2Status_fmi2Discard => Err(Fmi2Error::Discard),
            binding::fmi2Status_fmi2Error => Err(Fmi2Error::Error),
            binding::fmi2Status_fmi2Fatal => Err(Fmi2Error::Fatal),
            other => {
                self.report(format!(
                    "{call} returned {other}, which is not an fmi2Status (0 to 5): taken as \
                     fmi2Fatal"
                ));
                Err(Fmi2Error::Fatal)
            }
        }
    }

    fn missing(&self, call: &str) -> Result<Fmi2Res, Fmi2Error> {
        self.report(format!("the binary does not export {call}"));
        Err(Fmi2Error::Error)
    }

    /// Logs a problem of this instance and keeps it for the failure's reason.
    fn report(&self, msg: String) {
        log::error!("instance '{}': {msg}", self.name);
        record_fmu_error(&self.name, &msg);
    }

    fn check_lengths(&self, call: &str, vrs: usize, values: usize) -> Result<(), Fmi2Error> {
        if vrs == values {
            return Ok(());
        }
        self.report(format!("{call}: {vrs} value references but {values} values"));
        Err(Fmi2Error::Error)
    }
}

impl Drop for FmuInstance {
    fn drop(&mut self) {
        if let Ok(free) = self.binding.fmi2FreeInstance.as_ref() {
            // SAFETY: the component is the live instance of this binary, freed once.
            unsafe { free(self.component) };
        }
    }
}

impl FmiInstance for FmuInstance {
    type ModelDescription = fmi::fmi2::schema::Fmi2ModelDescription;
    type ValueRef = binding::fmi2ValueReference;
    type Status = Fmi2Status;

    fn name(&self) -> &str {
        &self.name
    }

    fn get_version(&self) -> &str {
        &self.version
    }

    fn interface_type(&self) -> fmi::InterfaceType {
        fmi::InterfaceType::CoSimulation
    }

    fn set_debug_logging(&mut self, logging_on: bool, categories: &[&str]) -> Result<Fmi2Res, Fmi2Error> {
        Common::set_debug_logging(self, logging_on, categories)
    }

    fn enter_initialization_mode(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<Fmi2Res, Fmi2Error> {
        Common::setup_experiment(self, tolerance, start_time, stop_time)?;
        Common::enter_initialization_mode(self)
    }

    fn exit_initialization_mode(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        Common::exit_initialization_mode(self)
    }

    fn terminate(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        Common::terminate(self)
    }

    fn reset(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        Common::reset(self)
    }
}

impl Common for FmuInstance {
    fn get_version(&self) -> &str {
        &self.version
    }

    fn get_types_platform(&self) -> &str {
        &self.types_platform
    }

    fn set_debug_logging(&mut self, logging_on: bool, categories: &[&str]) -> Result<Fmi2Res, Fmi2Error> {
        let Ok(cats) = categories
            .iter()
            .map(|c| CString::new(*c))
            .collect::<Result<Vec<_>, _>>()
        else {
            self.report("fmi2SetDebugLogging: a category contains a NUL character".into());
            return Err(Fmi2Error::Error);
        };
        let ptrs: Vec<*const c_char> = cats.iter().map(|c| c.as_ptr()).collect();
        call!(self.fmi2SetDebugLogging(i32::from(logging_on), ptrs.len(), ptrs.as_ptr()))
    }

    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<Fmi2Res, Fmi2Error> {
        call!(self.fmi2SetupExperiment(
            i32::from(tolerance.is_some()),
            tolerance.unwrap_or(0.0),
            start_time,
            i32::from(stop_time.is_some()),
            stop_time.unwrap_or(0.0)
        ))
    }

    fn enter_initialization_mode(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        call!(self.fmi2EnterInitializationMode())
    }

    fn exit_initialization_mode(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        call!(self.fmi2ExitInitializationMode())
    }

    fn terminate(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        call!(self.fmi2Terminate())
    }

    fn reset(&mut self) -> Result<Fmi2Res, Fmi2Error> {
        call!(self.fmi2Reset())
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<Fmi2Res, Fmi2Error> {
        self.check_lengths("fmi2GetReal", vrs.len(), values.len())?;
        call!(self.fmi2GetReal(vrs.as_ptr(), vrs.len(), values.as_mut_ptr()))
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<Fmi2Res, Fmi2Error> {
        self.check_lengths("fmi2GetInteger", vrs.len(), values.len())?;
        call!(self.fmi2GetInteger(vrs.as_ptr(), vrs.len(), values.as_mut_ptr()))
    }

    fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<Fmi2Res, Fmi2Error> {
        self.check_lengths("fmi2GetBoolean", vrs.len(), values.len())?;
        call!(self.fmi2GetBoolean(vrs.as_ptr(), vrs.len(), values.as_mut_ptr()))
    }

    fn get_string(&mut self, vrs: &[u32], values: &mut [CString]) -> Result<(), Fmi2Error> {
        self.check_lengths("fmi2GetString", vrs.len(), values.len())?;
        let mut ptrs: Vec<binding::fmi2String> = vec![std::ptr::null(); vrs.len()];
        call!(self.fmi2GetString(vrs.as_ptr(), vrs.len(), ptrs.as_mut_ptr()))?;
        for (value, &p) in values.iter_mut().zip(&ptrs) {
            // SAFETY: fmi2GetString returned fmi2OK or fmi2Warning, so every pointer is NULL
            // or a C string the FMU keeps until its next call, which is read at once.
            match unsafe { c_bytes(p, MAX_STRING) } {
                Some((t, false)) => {
                    *value = CString::new(t).map_err(|_| Fmi2Error::Error)?;
                }
                other => {
                    self.report(format!(
                        "fmi2GetString returned {}",
                        if other.is_none() {
                            "a NULL string"
                        } else {
                            "a string longer than 64 MiB"
                        }
                    ));
                    return Err(Fmi2Error::Error);
                }
            }
        }
        Ok(())
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<Fmi2Res, Fmi2Error> {
        self.check_lengths("fmi2SetReal", vrs.len(), values.len())?;
        call!(self.fmi2SetReal(vrs.as_ptr(), vrs.len(), values.as_ptr()))
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<Fmi2Res, Fmi2Error> {
        self.check_lengths("fmi2SetInteger", vrs.len(), values.len())?;
        call!(self.fmi2SetInteger(vrs.as_ptr(), vrs.len(), values.as_ptr()))
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<Fmi2Res, Fmi2Error> {
        self.check_lengths("fmi2SetBoolean", vrs.len(), values.len())?;
        call!(self.fmi2SetBoolean(vrs.as_ptr(), vrs.len(), values.as_ptr()))
    }

    fn set_string(&mut self, vrs: &[u32], values: &[CString]) -> Result<(), Fmi2Error> {
        self.check_lengths("fmi2SetString", vrs.len(), values.len())?;
        let ptrs: Vec<binding::fmi2String> = values.iter().map(|v| v.as_ptr()).collect();
        call!(self.fmi2SetString(vrs.as_ptr(), vrs.len(), ptrs.as_ptr())).map(|_| ())
    }

    fn get_directional_derivative(
        &self,
        unknown_vrs: &[u32],
        known_vrs: &[u32],
        dv_known_values: &[f64],
        dv_unknown_values: &mut [f64],
    ) -> Result<Fmi2Res, Fmi2Error> {
        self.check_lengths(
            "fmi2GetDirectionalDerivative",
            known_vrs.len(),
            dv_known_values.len(),
        )?;
        self.check_lengths(
            "fmi2GetDirectionalDerivative",
            unknown_vrs.len(),
            dv_unknown_values.len(),
        )?;
        call!(self.fmi2GetDirectionalDerivative(
            unknown_vrs.as_ptr(),
            unknown_vrs.len(),
            known_vrs.as_ptr(),
            known_vrs.len(),
            dv_known_values.as_ptr(),
            dv_unknown_values.as_mut_ptr()
        ))
    }
}

/// The co-simulation calls, as inherent methods rather than the `fmi` crate's
/// `CoSimulation` trait: that trait also demands `pending_status`, a string the FMU owns that
/// would have to outlive the call, which the master never asks for.
impl FmuInstance {
    /// `fmi2DoStep` over [t, t + h].
    pub fn do_step(&self, t: f64, h: f64, new_step: bool) -> Result<Fmi2Res, Fmi2Error> {
        call!(self.fmi2DoStep(t, h, i32::from(new_step)))
    }

    /// `fmi2CancelStep`.
    pub fn cancel_step(&self) -> Result<Fmi2Res, Fmi2Error> {
        call!(self.fmi2CancelStep())
    }

    /// `fmi2GetStatus(fmi2DoStepStatus)`.
    pub fn do_step_status(&mut self) -> Result<Fmi2Status, Fmi2Error> {
        let mut s = binding::fmi2Status_fmi2OK;
        call!(self.fmi2GetStatus(binding::fmi2StatusKind_fmi2DoStepStatus, &mut s))?;
        Ok(Fmi2Status::from(s))
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
    pub fn last_successful_time(&mut self) -> Result<f64, Fmi2Error> {
        let mut t = 0.0;
        call!(self.fmi2GetRealStatus(binding::fmi2StatusKind_fmi2LastSuccessfulTime, &mut t))?;
        Ok(t)
    }

    /// The instance's state as bytes: `fmi2GetFMUstate`, `fmi2SerializedFMUstateSize`,
    /// `fmi2SerializeFMUstate`, then `fmi2FreeFMUstate` (a container FMU keeps the bytes of
    /// its parts: they outlive the instance, and a state handle would not).
    pub fn serialize_state(&mut self) -> Result<Vec<u8>, Fmi2Error> {
        let mut state: binding::fmi2FMUstate = std::ptr::null_mut();
        call!(self.fmi2GetFMUstate(&mut state))?;
        let mut size = 0usize;
        let mut out = call!(self.fmi2SerializedFMUstateSize(state, &mut size)).map(|_| Vec::new());
        if let Ok(buf) = out.as_mut() {
            buf.resize(size, 0u8);
            let p = buf.as_mut_ptr().cast::<binding::fmi2Byte>();
            out = call!(self.fmi2SerializeFMUstate(state, p, size)).map(|_| std::mem::take(buf));
        }
        // freed whatever the serialisation gave
        let _ = call!(self.fmi2FreeFMUstate(&mut state));
        out
    }

    /// Sets the state serialised by [`FmuInstance::serialize_state`] (of this instance or of
    /// another instance of the same FMU): `fmi2DeSerializeFMUstate`, `fmi2SetFMUstate`,
    /// `fmi2FreeFMUstate`.
    pub fn restore_state(&mut self, bytes: &[u8]) -> Result<Fmi2Res, Fmi2Error> {
        let mut state: binding::fmi2FMUstate = std::ptr::null_mut();
        let p = bytes.as_ptr().cast::<binding::fmi2Byte>();
        call!(self.fmi2DeSerializeFMUstate(p, bytes.len(), &mut state))?;
        let r = call!(self.fmi2SetFMUstate(state));
        let _ = call!(self.fmi2FreeFMUstate(&mut state));
        r
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`.
    pub fn terminated(&mut self) -> Result<bool, Fmi2Error> {
        let mut b = 0;
        call!(self.fmi2GetBooleanStatus(binding::fmi2StatusKind_fmi2Terminated, &mut b))?;
        Ok(b != 0)
    }
}

impl FmuFile {
    /// Creates a co-simulation instance called `name`, with the orchestrator's own
    /// callbacks (see [`FmuInstance`]).
    pub fn instantiate(&self, name: &str, logging_on: bool) -> Result<FmuInstance> {
        self.binary.instantiate(name, logging_on)
    }
}

impl FmuBinary {
    /// [`FmuFile::instantiate`].
    pub(crate) fn instantiate(&self, name: &str, logging_on: bool) -> Result<FmuInstance> {
        let shown = self.path.display();
        if name.contains('\0') {
            return Err(input(format!("instance name {name:?} contains a NUL character")));
        }
        if self.v3.is_some() {
            return Err(input(format!(
                "instance '{name}' of {shown}: an FMI 3.0 FMU is instantiated with instantiate_any"
            )));
        }
        // forget what an earlier instance of that name said
        take_fmu_errors(name);
        // One binding for all instances of the FMU: the library is one (dlopen counts
        // references) and so are its functions; a binding of each instance's own was 2 kB
        // of function pointers and dlsym messages per instance.
        let Some(binding) = self.binding2() else {
            return Err(input(format!(
                "instance '{name}' of {shown}: the binary is no longer loaded"
            )));
        };
        let resources = guarded(|| self.import.canonical_resource_path_string()).map_err(|panic| {
            input(format!(
                "instance '{name}' of {shown}: no resource location for the unpacked FMU: {panic}"
            ))
        })?;
        let res = guarded(|| FmuInstance::new(binding, name, &self.guid, &resources, logging_on)).map_err(
            |panic| {
                input(format!(
                    "instance '{name}' of {shown}: instantiation failed: {panic}"
                ))
            },
        )?;
        let said = fmu_error_detail(name);
        res.map_err(|e| match e {
            NewError::Null => input(format!(
                "instance '{name}': fmi2Instantiate of {shown} returned NULL: the binary rejected \
                 the GUID/instantiation (the GUID in modelDescription.xml is {}); {}; if the GUIDs \
                 differ, the binary and modelDescription.xml come from different builds: \
                 re-export the FMU",
                self.guid,
                said.as_deref().map_or_else(
                    || "the FMU's log says why".to_owned(),
                    |m| format!("the FMU said: {m}")
                )
            )),
            NewError::Other(m) => input(format!("instance '{name}' of {shown}: {m}")),
        })
    }
}
