//! The thin `unsafe` boundary: C types of FMI 2.0 and one generic function per fmi2*
//! export. Each checks its pointers, catches panics (a panic must never unwind into the
//! host) and forwards queued messages to the environment's logger with a `"%s"` format.
//! [`crate::export_fmu!`] instantiates these for a model with `#[no_mangle]` names.
#![allow(non_camel_case_types, non_upper_case_globals, clippy::missing_safety_doc)]

use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::instance::{Instance, LogMessage, Snapshot, Status};
use crate::uri::file_uri_to_path;
use crate::Model;

pub type fmi2Component = *mut c_void;
pub type fmi2ComponentEnvironment = *mut c_void;
pub type fmi2FMUstate = *mut c_void;
pub type fmi2ValueReference = c_uint;
pub type fmi2Real = f64;
pub type fmi2Integer = c_int;
pub type fmi2Boolean = c_int;
pub type fmi2Char = c_char;
pub type fmi2String = *const c_char;
pub type fmi2Byte = c_char;
pub type fmi2Status = c_int;
pub type fmi2Type = c_int;
pub type fmi2StatusKind = c_int;

pub const fmi2OK: fmi2Status = 0;
pub const fmi2Warning: fmi2Status = 1;
pub const fmi2Discard: fmi2Status = 2;
pub const fmi2Error: fmi2Status = 3;
pub const fmi2Fatal: fmi2Status = 4;
pub const fmi2CoSimulation: fmi2Type = 1;

/// The logger is variadic in C; the message is always passed through `"%s"`.
pub type fmi2CallbackLogger =
    unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);

#[repr(C)]
pub struct fmi2CallbackFunctions {
    pub logger: Option<fmi2CallbackLogger>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status)>,
    pub component_environment: fmi2ComponentEnvironment,
}

const MAGIC: u64 = 0x464d_4932_5253_5431; // "FMI2RST1"

/// What an `fmi2Component` points to.
struct Component<M: Model> {
    magic: u64,
    inst: Instance<M>,
    logger: Option<fmi2CallbackLogger>,
    env: fmi2ComponentEnvironment,
    name_c: CString,
    /// Keeps the strings of the last `fmi2GetString` alive until the next call (FMI-NOTES §9).
    strings: Vec<CString>,
    string_scratch: Vec<String>,
    /// Live FMU states, so that a pointer the host passes back can be checked before use.
    states: Vec<*mut Snapshot<M>>,
}

fn to_cstring(s: &str) -> CString {
    CString::new(s.replace('\0', "\u{fffd}")).unwrap_or_default()
}

unsafe fn emit(
    logger: Option<fmi2CallbackLogger>,
    env: fmi2ComponentEnvironment,
    name: &CStr,
    status: Status,
    category: &str,
    message: &str,
) {
    if let Some(log) = logger {
        let cat = to_cstring(category);
        let msg = to_cstring(message);
        // SAFETY: the logger is the host's callback; every argument is a valid C string
        // and the message is passed as the argument of a constant "%s" format.
        unsafe {
            log(
                env,
                name.as_ptr(),
                status as c_int,
                cat.as_ptr(),
                c"%s".as_ptr(),
                msg.as_ptr(),
            )
        };
    }
}

impl<M: Model> Component<M> {
    fn flush_log(&mut self) {
        let msgs: Vec<LogMessage> = self.inst.drain_log();
        for m in msgs {
            // SAFETY: see `emit`.
            unsafe {
                emit(
                    self.logger,
                    self.env,
                    &self.name_c,
                    m.status,
                    m.category,
                    &m.message,
                )
            };
        }
    }

    fn live_state(&self, s: fmi2FMUstate) -> Option<usize> {
        self.states.iter().position(|p| *p as fmi2FMUstate == s)
    }
}

fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        format!("internal error (panic): {s}")
    } else if let Some(s) = p.downcast_ref::<String>() {
        format!("internal error (panic): {s}")
    } else {
        "internal error (panic)".to_owned()
    }
}

/// Runs `f` on the component behind `c`, catching panics and flushing the log.
unsafe fn with<M: Model>(
    c: fmi2Component,
    func: &str,
    f: impl FnOnce(&mut Component<M>) -> Status,
) -> fmi2Status {
    if c.is_null() {
        return fmi2Error;
    }
    // SAFETY: a non-null component is one this library returned from fmi2Instantiate and
    // the host has not freed (FMI 2.0 requires that); the magic catches common misuse.
    let comp = unsafe { &mut *(c as *mut Component<M>) };
    if comp.magic != MAGIC {
        return fmi2Error;
    }
    let st = match catch_unwind(AssertUnwindSafe(|| f(comp))) {
        Ok(s) => s,
        Err(p) => comp.inst.fatal(func, panic_message(p)),
    };
    comp.flush_log();
    st as fmi2Status
}

/// A slice from a host array, or `None` when it is null with `n > 0`.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: the host promises `n` readable elements at `p`.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: the host promises `n` writable elements at `p`.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

unsafe fn opt_str(p: fmi2String) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: the host passes NUL-terminated strings.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: checked non-null; the struct is copied because the host may free it.
    let (logger, env) = unsafe { ((*functions).logger, (*functions).component_environment) };
    let result = catch_unwind(AssertUnwindSafe(
        || -> Result<Box<Component<M>>, (String, String)> {
            // SAFETY: host C strings.
            let name = unsafe { opt_str(instance_name) };
            let name = name.ok_or_else(|| ("?".to_owned(), "instanceName is NULL".to_owned()))?;
            let fail = |m: String| (name.clone(), m);
            if fmu_type != fmi2CoSimulation {
                return Err(fail(format!(
                    "fmuType {fmu_type} requested, but {} is a Co-Simulation FMU only (fmi2CoSimulation = 1)",
                    M::MODEL_IDENTIFIER
                )));
            }
            // SAFETY: host C string.
            let resources = match unsafe { opt_str(resource_location) } {
                Some(uri) if !uri.is_empty() => Some(file_uri_to_path(&uri).map_err(fail)?),
                _ => None,
            };
            let (model, st, desc) = M::instantiate(resources.as_deref()).map_err(fail)?;
            // SAFETY: host C string.
            let given = unsafe { opt_str(guid) }.unwrap_or_default();
            if given != desc.guid {
                return Err(fail(format!(
                "GUID {given:?} does not match this binary's {:?}: the modelDescription.xml and the binary come from different builds",
                desc.guid
            )));
            }
            let inst = Instance::new(&name, model, st, desc, logging_on != 0);
            Ok(Box::new(Component {
                magic: MAGIC,
                name_c: to_cstring(&name),
                inst,
                logger,
                env,
                strings: Vec::new(),
                string_scratch: Vec::new(),
                states: Vec::new(),
            }))
        },
    ));
    let err = match result {
        Ok(Ok(comp)) => return Box::into_raw(comp) as fmi2Component,
        Ok(Err(e)) => e,
        Err(p) => ("?".to_owned(), panic_message(p)),
    };
    let name = to_cstring(&err.0);
    // SAFETY: see `emit`.
    unsafe {
        emit(
            logger,
            env,
            &name,
            Status::Error,
            "logStatusError",
            &format!("fmi2Instantiate: {}", err.1),
        )
    };
    std::ptr::null_mut()
}

pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    // SAFETY: as in `with`; ownership returns to Rust exactly once.
    let comp = unsafe { &mut *(c as *mut Component<M>) };
    if comp.magic != MAGIC {
        return;
    }
    comp.magic = 0;
    // SAFETY: `c` came from Box::into_raw in `instantiate`; states from Box::into_raw in
    // `get_fmu_state` / `deserialize_fmu_state` and are still live.
    let comp = unsafe { Box::from_raw(c as *mut Component<M>) };
    for s in &comp.states {
        drop(unsafe { Box::from_raw(*s) });
    }
    drop(comp);
}

pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with::<M>(c, "fmi2SetDebugLogging", |comp| {
            let Some(cats) = slice(categories, n) else {
                return comp
                    .inst
                    .fail("fmi2SetDebugLogging", "categories is NULL with nCategories > 0");
            };
            let mut names = Vec::with_capacity(n);
            for p in cats {
                match opt_str(*p) {
                    Some(s) => names.push(s),
                    None => return comp.inst.fail("fmi2SetDebugLogging", "a category is NULL"),
                }
            }
            comp.inst.set_debug_logging(logging_on != 0, &names)
        })
    }
}

pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: f64,
    start: f64,
    stop_defined: fmi2Boolean,
    stop: f64,
) -> fmi2Status {
    unsafe {
        with::<M>(c, "fmi2SetupExperiment", |comp| {
            comp.inst.setup_experiment(
                (tolerance_defined != 0).then_some(tolerance),
                start,
                (stop_defined != 0).then_some(stop),
            )
        })
    }
}

pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with::<M>(c, "fmi2EnterInitializationMode", |comp| {
            comp.inst.enter_initialization_mode()
        })
    }
}

pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with::<M>(c, "fmi2ExitInitializationMode", |comp| {
            comp.inst.exit_initialization_mode()
        })
    }
}

pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe { with::<M>(c, "fmi2Terminate", |comp| comp.inst.terminate()) }
}

pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe { with::<M>(c, "fmi2Reset", |comp| comp.inst.reset()) }
}

macro_rules! getter {
    ($fn:ident, $name:literal, $t:ty, $method:ident, $conv:expr, $zero:expr) => {
        pub unsafe fn $fn<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            value: *mut $t,
        ) -> fmi2Status {
            unsafe {
                with::<M>(c, $name, |comp| {
                    let (Some(vrs), Some(out)) = (slice(vr, n), slice_mut(value, n)) else {
                        return comp.inst.fail($name, "vr or value is NULL with nvr > 0");
                    };
                    let mut tmp = vec![$zero; n];
                    let st = comp.inst.$method(vrs, &mut tmp);
                    if st < Status::Error {
                        for (o, x) in out.iter_mut().zip(tmp) {
                            *o = $conv(x);
                        }
                    }
                    st
                })
            }
        }
    };
}

pub unsafe fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with::<M>(c, "fmi2GetReal", |comp| {
            let (Some(vrs), Some(out)) = (slice(vr, n), slice_mut(value, n)) else {
                return comp.inst.fail("fmi2GetReal", "vr or value is NULL with nvr > 0");
            };
            comp.inst.get_real(vrs, out)
        })
    }
}

getter!(
    get_integer,
    "fmi2GetInteger",
    fmi2Integer,
    get_integer,
    |x: i32| x,
    0i32
);
getter!(
    get_boolean,
    "fmi2GetBoolean",
    fmi2Boolean,
    get_boolean,
    |x: bool| x as fmi2Boolean,
    false
);

pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    unsafe {
        with::<M>(c, "fmi2GetString", |comp| {
            let (Some(vrs), Some(out)) = (slice(vr, n), slice_mut(value, n)) else {
                return comp
                    .inst
                    .fail("fmi2GetString", "vr or value is NULL with nvr > 0");
            };
            let mut scratch = std::mem::take(&mut comp.string_scratch);
            let st = comp.inst.get_string(vrs, &mut scratch);
            if st < Status::Error {
                comp.strings = scratch.iter().map(|s| to_cstring(s)).collect();
                for (o, s) in out.iter_mut().zip(&comp.strings) {
                    *o = s.as_ptr();
                }
            }
            comp.string_scratch = scratch;
            st
        })
    }
}

pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    unsafe {
        with::<M>(c, "fmi2SetReal", |comp| {
            let (Some(vrs), Some(vals)) = (slice(vr, n), slice(value, n)) else {
                return comp.inst.fail("fmi2SetReal", "vr or value is NULL with nvr > 0");
            };
            comp.inst.set_real(vrs, vals)
        })
    }
}

pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    unsafe {
        with::<M>(c, "fmi2SetInteger", |comp| {
            let (Some(vrs), Some(vals)) = (slice(vr, n), slice(value, n)) else {
                return comp
                    .inst
                    .fail("fmi2SetInteger", "vr or value is NULL with nvr > 0");
            };
            comp.inst.set_integer(vrs, vals)
        })
    }
}

pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with::<M>(c, "fmi2SetBoolean", |comp| {
            let (Some(vrs), Some(vals)) = (slice(vr, n), slice(value, n)) else {
                return comp
                    .inst
                    .fail("fmi2SetBoolean", "vr or value is NULL with nvr > 0");
            };
            let vals: Vec<bool> = vals.iter().map(|b| *b != 0).collect();
            comp.inst.set_boolean(vrs, &vals)
        })
    }
}

pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with::<M>(c, "fmi2SetString", |comp| {
            let (Some(vrs), Some(vals)) = (slice(vr, n), slice(value, n)) else {
                return comp
                    .inst
                    .fail("fmi2SetString", "vr or value is NULL with nvr > 0");
            };
            let mut strs = Vec::with_capacity(n);
            for p in vals {
                match opt_str(*p) {
                    Some(s) => strs.push(s),
                    None => return comp.inst.fail("fmi2SetString", "a string value is NULL"),
                }
            }
            comp.inst.set_string(vrs, &strs)
        })
    }
}

pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2GetFMUstate";
    unsafe {
        with::<M>(c, F, |comp| {
            if let Err(s) = comp.inst.check_state_call(F) {
                return s;
            }
            if state.is_null() {
                return comp.inst.fail(F, "FMUstate is NULL");
            }
            let snap = comp.inst.snapshot();
            let existing = *state;
            if existing.is_null() {
                let p = Box::into_raw(Box::new(snap));
                comp.states.push(p);
                *state = p as fmi2FMUstate;
            } else if comp.live_state(existing).is_some() {
                *(existing as *mut Snapshot<M>) = snap;
            } else {
                return comp
                    .inst
                    .fail(F, "*FMUstate is neither NULL nor a state of this instance");
            }
            Status::Ok
        })
    }
}

pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2SetFMUstate";
    unsafe {
        with::<M>(c, F, |comp| {
            if let Err(s) = comp.inst.check_state_call(F) {
                return s;
            }
            if comp.live_state(state).is_none() {
                return comp.inst.fail(F, "FMUstate is not a live state of this instance");
            }
            let snap = &*(state as *const Snapshot<M>);
            comp.inst.restore(snap);
            Status::Ok
        })
    }
}

pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2FreeFMUstate";
    unsafe {
        with::<M>(c, F, |comp| {
            if state.is_null() || (*state).is_null() {
                return Status::Ok;
            }
            let Some(i) = comp.live_state(*state) else {
                return comp.inst.fail(F, "FMUstate is not a live state of this instance");
            };
            drop(Box::from_raw(comp.states.swap_remove(i)));
            *state = std::ptr::null_mut();
            Status::Ok
        })
    }
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    const F: &str = "fmi2SerializedFMUstateSize";
    unsafe {
        with::<M>(c, F, |comp| {
            if size.is_null() || comp.live_state(state).is_none() {
                return comp
                    .inst
                    .fail(F, "size is NULL or FMUstate is not a live state of this instance");
            }
            match comp.inst.serialize(&*(state as *const Snapshot<M>)) {
                Ok(b) => {
                    *size = b.len();
                    Status::Ok
                }
                Err(e) => comp.inst.fail(F, e),
            }
        })
    }
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    buf: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    const F: &str = "fmi2SerializeFMUstate";
    unsafe {
        with::<M>(c, F, |comp| {
            if comp.live_state(state).is_none() {
                return comp.inst.fail(F, "FMUstate is not a live state of this instance");
            }
            let bytes = match comp.inst.serialize(&*(state as *const Snapshot<M>)) {
                Ok(b) => b,
                Err(e) => return comp.inst.fail(F, e),
            };
            if bytes.len() > size {
                let msg = format!(
                    "buffer of {size} bytes is smaller than the {} the state needs",
                    bytes.len()
                );
                return comp.inst.fail(F, msg);
            }
            let Some(out) = slice_mut(buf as *mut u8, bytes.len()) else {
                return comp.inst.fail(F, "serializedState is NULL");
            };
            out.copy_from_slice(&bytes);
            Status::Ok
        })
    }
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    buf: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: &str = "fmi2DeSerializeFMUstate";
    unsafe {
        with::<M>(c, F, |comp| {
            if let Err(s) = comp.inst.check_state_call(F) {
                return s;
            }
            let (Some(bytes), false) = (slice(buf as *const u8, size), state.is_null()) else {
                return comp.inst.fail(F, "serializedState or FMUstate is NULL");
            };
            let snap = match comp.inst.deserialize(bytes) {
                Ok(s) => s,
                Err(e) => return comp.inst.fail(F, e),
            };
            let existing = *state;
            if !existing.is_null() && comp.live_state(existing).is_some() {
                *(existing as *mut Snapshot<M>) = snap;
            } else {
                let p = Box::into_raw(Box::new(snap));
                comp.states.push(p);
                *state = p as fmi2FMUstate;
            }
            Status::Ok
        })
    }
}

/// For functions this FMU does not provide (its capability flags say so).
pub unsafe fn unsupported<M: Model>(c: fmi2Component, func: &str, why: &str) -> fmi2Status {
    unsafe {
        with::<M>(c, func, |comp| {
            comp.inst.fail(func, format!("not supported: {why}"))
        })
    }
}

pub unsafe fn do_step<M: Model>(c: fmi2Component, t: f64, h: f64, _no_set_prior: fmi2Boolean) -> fmi2Status {
    unsafe { with::<M>(c, "fmi2DoStep", |comp| comp.inst.do_step(t, h)) }
}

/// `fmi2GetStatus` family: only the last successful time and the terminated flag apply to
/// a synchronous FMU; other kinds answer `fmi2Discard` as FMI 2.0 prescribes. Before
/// initialization is done the call is illegal (`fmi2Error`), see
/// [`Instance::check_status_call`].
pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut f64,
) -> fmi2Status {
    const F: &str = "fmi2GetRealStatus";
    unsafe {
        with::<M>(c, F, |comp| {
            if let Err(s) = comp.inst.check_status_call(F) {
                return s;
            }
            if value.is_null() {
                return comp.inst.fail(F, "value is NULL");
            }
            if kind == 2 {
                *value = comp.inst.last_successful_time();
                Status::Ok
            } else {
                Status::Discard
            }
        })
    }
}

pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2GetBooleanStatus";
    unsafe {
        with::<M>(c, F, |comp| {
            if let Err(s) = comp.inst.check_status_call(F) {
                return s;
            }
            if value.is_null() {
                return comp.inst.fail(F, "value is NULL");
            }
            if kind == 3 {
                *value = 0;
                Status::Ok
            } else {
                Status::Discard
            }
        })
    }
}

pub unsafe fn get_other_status<M: Model>(c: fmi2Component, func: &str) -> fmi2Status {
    unsafe {
        with::<M>(c, func, |comp| match comp.inst.check_status_call(func) {
            Ok(()) => Status::Discard,
            Err(s) => s,
        })
    }
}

/// Expands to the 34 FMI 2.0 Co-Simulation exports for model `$m`. Use once, in the
/// model's `cdylib` crate.
#[macro_export]
macro_rules! export_fmu {
    ($m:ty) => {
        #[allow(non_snake_case)]
        mod __fmi2_exports {
            use super::*;
            use std::ffi::c_char;
            use $crate::ffi::*;
            type M = $m;

            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                get_types_platform()
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                get_version()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                on: fmi2Boolean,
                n: usize,
                cats: *const fmi2String,
            ) -> fmi2Status {
                unsafe { set_debug_logging::<M>(c, on, n, cats) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: fmi2String,
                ty: fmi2Type,
                guid: fmi2String,
                res: fmi2String,
                f: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging: fmi2Boolean,
            ) -> fmi2Component {
                unsafe { instantiate::<M>(name, ty, guid, res, f, visible, logging) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                unsafe { free_instance::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                tol_defined: fmi2Boolean,
                tol: f64,
                start: f64,
                stop_defined: fmi2Boolean,
                stop: f64,
            ) -> fmi2Status {
                unsafe { setup_experiment::<M>(c, tol_defined, tol, start, stop_defined, stop) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { enter_initialization_mode::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { exit_initialization_mode::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                unsafe { terminate::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                unsafe { reset::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { get_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { get_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { get_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { get_string::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Real,
            ) -> fmi2Status {
                unsafe { set_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Integer,
            ) -> fmi2Status {
                unsafe { set_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Boolean,
            ) -> fmi2Status {
                unsafe { set_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2String,
            ) -> fmi2Status {
                unsafe { set_string::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status {
                unsafe { get_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status {
                unsafe { set_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status {
                unsafe { free_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                s: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2Status {
                unsafe { serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
                buf: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                unsafe { serialize_fmu_state::<M>(c, s, buf, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                buf: *const fmi2Byte,
                size: usize,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { deserialize_fmu_state::<M>(c, buf, size, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                _vu: *const fmi2ValueReference,
                _nu: usize,
                _vk: *const fmi2ValueReference,
                _nk: usize,
                _dvk: *const fmi2Real,
                _dvu: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    unsupported::<M>(
                        c,
                        "fmi2GetDirectionalDerivative",
                        "providesDirectionalDerivative=\"false\"",
                    )
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _n: usize,
                _order: *const fmi2Integer,
                _v: *const fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    unsupported::<M>(
                        c,
                        "fmi2SetRealInputDerivatives",
                        "canInterpolateInputs=\"false\": inputs are held over a step",
                    )
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _n: usize,
                _order: *const fmi2Integer,
                _v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    unsupported::<M>(
                        c,
                        "fmi2GetRealOutputDerivatives",
                        "maxOutputDerivativeOrder=\"0\"",
                    )
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                t: f64,
                h: f64,
                no_prior: fmi2Boolean,
            ) -> fmi2Status {
                unsafe { do_step::<M>(c, t, h, no_prior) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                unsafe {
                    unsupported::<M>(
                        c,
                        "fmi2CancelStep",
                        "steps are synchronous (canRunAsynchronuously=\"false\")",
                    )
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                _k: fmi2StatusKind,
                _v: *mut fmi2Status,
            ) -> fmi2Status {
                unsafe { get_other_status::<M>(c, "fmi2GetStatus") }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { get_real_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                _k: fmi2StatusKind,
                _v: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { get_other_status::<M>(c, "fmi2GetIntegerStatus") }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { get_boolean_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                _k: fmi2StatusKind,
                _v: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { get_other_status::<M>(c, "fmi2GetStringStatus") }
            }
        }
    };
}
