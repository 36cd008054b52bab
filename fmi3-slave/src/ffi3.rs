//! The FMI 3.0 Co-Simulation boundary: the C types of fmi3PlatformTypes.h and one generic
//! function per fmi3* export. Each is a translation onto the FMI 2.0 functions of
//! [`fmi2_slave::ffi`] for the same model: the instance behind an `fmi3Instance` is an
//! `fmi2Component` of `fmi2_slave`, with its state machine, values, FMU states, range and
//! finiteness checks and log filter. What FMI 3.0 changes is translated here
//! (docs/fmi-notes.md#fmi-30):
//!
//! - `fmi3InstantiateCoSimulation` checks `eventModeUsed`, turns the native `resourcePath`
//!   into the `file:` URI `fmi2Instantiate` takes and the instantiation token into its
//!   GUID, and gives it a logger that forwards to the FMI 3.0 `logMessage`, renaming the
//!   FMI 2.0 functions in the messages ([`fmi3_wording`]);
//! - `fmi3EnterInitializationMode` is `fmi2SetupExperiment` + `fmi2EnterInitializationMode`;
//!   `fmi3ExitInitializationMode` leads to Step Mode (this FMU has no event mode);
//! - Float64 / Int32 / Boolean / String are Real / Integer / Boolean / String, `nValues`
//!   must equal `nValueReferences` (all variables are scalars), fmi3Boolean is a C `bool`;
//!   the other types have no variable;
//! - the independent variable `time` has value reference `vars.len()`; this layer keeps the
//!   instance's time to answer it, and stores it in front of a serialized FMU state;
//! - `fmi3DoStep` writes its four outputs on every return.
//!
//! Nothing of `fmi2_slave` is changed for this: the FMI 2.0 binaries stay byte-identical.
//!
//! Every `unsafe` block covers one raw access and says in its `// SAFETY:` comment which
//! rule makes it sound; what the importer must guarantee is the `# Safety` section of each
//! `pub unsafe fn`. Section numbers (§) are those of the FMI 3.0 standard.
#![allow(non_camel_case_types, non_upper_case_globals)]
#![deny(clippy::undocumented_unsafe_blocks, clippy::multiple_unsafe_ops_per_block)]

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use fmi2_slave::ffi::{
    self as f2, fmi2Boolean, fmi2CallbackFunctions, fmi2CallbackLogger, fmi2Component,
    fmi2ComponentEnvironment, fmi2FMUstate, fmi2Status, fmi2String,
};
use fmi2_slave::{Causality, Dependencies, Model, ModelDescription, VarType};

#[cfg(not(all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64"))))]
compile_error!("the logger bridge below relies on the Linux x86-64 / AArch64 calling convention");

pub type fmi3Instance = *mut c_void;
pub type fmi3InstanceEnvironment = *mut c_void;
pub type fmi3FMUState = *mut c_void;
pub type fmi3ValueReference = u32;
pub type fmi3Float32 = f32;
pub type fmi3Float64 = f64;
pub type fmi3Int8 = i8;
pub type fmi3UInt8 = u8;
pub type fmi3Int16 = i16;
pub type fmi3UInt16 = u16;
pub type fmi3Int32 = i32;
pub type fmi3UInt32 = u32;
pub type fmi3Int64 = i64;
pub type fmi3UInt64 = u64;
/// C `bool`: one byte. Arrays of it coming from the importer are read as bytes (any
/// non-zero byte is true) and written as the bytes 0 and 1, never through Rust `bool`
/// references, for which other bit patterns are undefined.
pub type fmi3Boolean = bool;
pub type fmi3Char = c_char;
pub type fmi3String = *const fmi3Char;
pub type fmi3Byte = u8;
pub type fmi3Binary = *const fmi3Byte;
pub type fmi3Clock = bool;
pub type fmi3Status = c_int;
/// `fmi3DependencyKind` (a C enum).
pub type fmi3DependencyKind = c_int;
/// `fmi3IntervalQualifier` (a C enum).
pub type fmi3IntervalQualifier = c_int;

pub const fmi3OK: fmi3Status = 0;
pub const fmi3Warning: fmi3Status = 1;
pub const fmi3Discard: fmi3Status = 2;
pub const fmi3Error: fmi3Status = 3;
pub const fmi3Fatal: fmi3Status = 4;
/// `fmi3Dependent` of `fmi3DependencyKind`.
pub const fmi3Dependent: fmi3DependencyKind = 5;

/// `fmi3LogMessageCallback`: not variadic, and without an instance name.
pub type fmi3LogMessageCallback =
    unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);
/// `fmi3IntermediateUpdateCallback`: accepted and never called
/// (`providesIntermediateUpdate="false"`).
pub type fmi3IntermediateUpdateCallback = unsafe extern "C" fn(
    fmi3InstanceEnvironment,
    fmi3Float64,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Float64,
);
/// `fmi3ClockUpdateCallback` (Scheduled Execution, refused).
pub type fmi3ClockUpdateCallback = unsafe extern "C" fn(fmi3InstanceEnvironment);
/// `fmi3LockPreemptionCallback` / `fmi3UnlockPreemptionCallback` (Scheduled Execution).
pub type fmi3PreemptionCallback = unsafe extern "C" fn();

const MAGIC3: u64 = 0x464d_4933_5253_5431; // "FMI3RST1"

/// Where the FMI 2.0 logger of the inner component sends its messages: the importer's FMI
/// 3.0 callback. Boxed, so that its address (the inner component's environment) is stable.
struct LogTarget {
    logger: Option<fmi3LogMessageCallback>,
    env: fmi3InstanceEnvironment,
}

/// What an `fmi3Instance` points to.
struct Component3 {
    magic: u64,
    /// The FMI 2.0 component of `fmi2_slave` doing the work.
    inner: fmi2Component,
    log: Box<LogTarget>,
    desc: std::sync::Arc<ModelDescription>,
    /// The instance's time: the start time from `fmi3EnterInitializationMode`, the reached
    /// time after each step, the time of a restored state.
    time: f64,
    /// The time of each live FMU state (by handle).
    state_times: Vec<(fmi3FMUState, f64)>,
}

/// The FMI 2.0 names in the inner component's messages, in FMI 3.0 terms. Longer names
/// first, so that a prefix never shadows a longer match.
const WORDING: &[(&str, &str)] = &[
    ("fmi2Instantiate", "fmi3InstantiateCoSimulation"),
    ("fmi2SetupExperiment", "fmi3EnterInitializationMode"),
    ("fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"),
    ("fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"),
    ("fmi2GetReal", "fmi3GetFloat64"),
    ("fmi2SetReal", "fmi3SetFloat64"),
    ("fmi2GetInteger", "fmi3GetInt32"),
    ("fmi2SetInteger", "fmi3SetInt32"),
    ("FMUstate", "FMUState"),
    ("GUID", "instantiationToken"),
    ("is a Real,", "is a Float64,"),
    ("is a Integer,", "is an Int32,"),
    ("not a Real", "not a Float64"),
    ("not a Integer", "not an Int32"),
    ("fmi2", "fmi3"),
];

/// `msg` with the FMI 2.0 function, flag and type names of the inner component replaced
/// by their FMI 3.0 counterparts.
pub fn fmi3_wording(msg: &str) -> String {
    let mut s = msg.to_owned();
    for (from, to) in WORDING {
        if s.contains(from) {
            s = s.replace(from, to);
        }
    }
    s
}

/// The FMI 3.0 element of a variable of base type `ty`.
pub fn fmi3_type_name(ty: VarType) -> &'static str {
    match ty {
        VarType::Real => "Float64",
        VarType::Integer | VarType::Enumeration => "Int32",
        VarType::Boolean => "Boolean",
        VarType::String => "String",
    }
}

fn to_cstring(s: &str) -> CString {
    CString::new(s.replace('\0', "\u{fffd}")).unwrap_or_default()
}

/// Passes one message to the importer's FMI 3.0 logger, if there is one.
///
/// # Safety
/// `logger` and `env` are the `logMessage` and `instanceEnvironment` the importer passed to
/// `fmi3InstantiateCoSimulation`, callable while the instance lives (§2.3.1).
unsafe fn emit3(
    logger: Option<fmi3LogMessageCallback>,
    env: fmi3InstanceEnvironment,
    status: c_int,
    category: &str,
    message: &str,
) {
    if let Some(log) = logger {
        let cat = to_cstring(category);
        let msg = to_cstring(&fmi3_wording(message));
        // SAFETY: `log` is the importer's callback (this function's contract); both strings
        // are NUL-terminated and outlive the call.
        unsafe { log(env, status, cat.as_ptr(), msg.as_ptr()) };
    }
}

/// The FMI 2.0 logger given to the inner component. FMI 2.0's logger is variadic and the
/// inner component always calls it with the format `"%s"` and the message as the one
/// variadic argument; stable Rust cannot define a variadic function, so this takes that
/// argument as a sixth fixed parameter (see [`bridge_logger`]).
extern "C" fn bridge(
    env: fmi2ComponentEnvironment,
    _instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    _format: fmi2String,
    message: fmi2String,
) {
    let _ = catch_unwind(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: `env` is the `LogTarget` box of the `Component3` that owns the inner
        // component (set in `instantiate_co_simulation`), alive until after the inner
        // component is freed.
        let target = unsafe { &*env.cast::<LogTarget>() };
        // SAFETY: the inner component passes NUL-terminated strings that live during the call.
        let cat = unsafe { opt_str(category) }.unwrap_or_default();
        // SAFETY: as above.
        let msg = unsafe { opt_str(message) }.unwrap_or_default();
        // SAFETY: the importer's logger and environment, kept in `target`.
        unsafe { emit3(target.logger, target.env, status, &cat, &msg) };
    });
}

/// [`bridge`] as the variadic FMI 2.0 logger type.
fn bridge_logger() -> fmi2CallbackLogger {
    type Fixed =
        extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, fmi2String);
    // SAFETY: on the SysV x86-64 and AAPCS64 (Linux) calling conventions, which the
    // compile_error above restricts this crate to, the first six integer/pointer arguments
    // of a call travel in the same registers whether or not the callee is variadic, so the
    // `"%s"` argument arrives where `bridge` reads its sixth parameter.
    unsafe { std::mem::transmute::<Fixed, fmi2CallbackLogger>(bridge as Fixed) }
}

/// An owned copy of a host string, or `None` when it is NULL.
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string that stays unchanged during the call.
unsafe fn opt_str(p: *const c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: `p` is not NULL (checked above), so this function's contract makes it a
        // NUL-terminated string.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

/// A slice from a host array, or `None` when it is NULL with `n > 0`.
///
/// # Safety
/// When `n > 0` and `p` is not NULL, `p` points to `n` initialised, aligned elements that
/// nothing writes to during `'a`.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: `p` is not NULL and `n > 0` (checked above), so this function's contract
        // gives `n` readable elements at `p`.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// A mutable slice over a host array of plain numbers, or `None` when it is NULL with
/// `n > 0`.
///
/// # Safety
/// When `n > 0` and `p` is not NULL, `p` points to `n` aligned elements that nothing else
/// reads or writes during `'a`, and every bit pattern is a valid `T`.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: `p` is not NULL and `n > 0` (checked above), so this function's contract
        // gives `n` writable elements at `p`, borrowed by no one else.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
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

/// The component behind `c`, or `None` when `c` is NULL or does not carry the magic.
///
/// # Safety
/// `c` is NULL or an `fmi3Instance` that `instantiate_co_simulation` returned and that has
/// not been freed, and no other call on the same instance runs meanwhile (the functions of
/// one instance need not be thread-safe).
unsafe fn component3<'a>(c: fmi3Instance) -> Option<&'a mut Component3> {
    let p = c.cast::<Component3>();
    if p.is_null() {
        return None;
    }
    // SAFETY: `p` is not NULL (checked above), so by this function's contract it points to
    // a live `Component3`; the magic catches common misuse (an FMI 2.0 component).
    if unsafe { (*p).magic } != MAGIC3 {
        return None;
    }
    // SAFETY: as above; calls on one instance are serialised (this function's contract).
    Some(unsafe { &mut *p })
}

impl Component3 {
    /// Logs an error of this layer (the inner component logs its own) and returns fmi3Error.
    fn error(&self, func: &str, msg: impl std::fmt::Display) -> fmi3Status {
        // SAFETY: the importer's logger and environment, kept since instantiation.
        unsafe {
            emit3(
                self.log.logger,
                self.log.env,
                fmi3Error,
                "logStatusError",
                &format!("{func}: {msg}"),
            )
        };
        fmi3Error
    }

    fn time_vr(&self) -> fmi3ValueReference {
        self.desc.vars.len() as fmi3ValueReference
    }

    /// `nValues` must equal `nValueReferences`: every variable of this FMU is a scalar.
    fn check_counts(&self, func: &str, nvr: usize, nv: usize) -> Result<(), fmi3Status> {
        if nvr == nv {
            return Ok(());
        }
        Err(self.error(
            func,
            format!("nValues = {nv} but nValueReferences = {nvr}: every variable of this FMU is a scalar, so they must be equal"),
        ))
    }

    /// The FMI 3.0 type of value reference `vr`, with the variable's name.
    fn type_of(&self, vr: fmi3ValueReference) -> Option<(&str, &'static str)> {
        if vr == self.time_vr() {
            return Some(("time", "Float64"));
        }
        let v = self.desc.vars.get(vr as usize)?;
        Some((v.name.as_str(), fmi3_type_name(v.ty)))
    }
}

/// Runs `f` on the component (fmi3Error for a NULL or foreign instance), catching panics.
fn with3(c: fmi3Instance, func: &str, f: impl FnOnce(&mut Component3) -> fmi3Status) -> fmi3Status {
    // SAFETY: every caller passes the importer's instance, which FMI 3.0 requires to be
    // NULL or live and not in use by another call (the contract of `component3`).
    let Some(comp) = (unsafe { component3(c) }) else {
        return fmi3Error;
    };
    let log = (comp.log.logger, comp.log.env);
    match catch_unwind(AssertUnwindSafe(|| f(comp))) {
        Ok(s) => s,
        Err(p) => {
            // SAFETY: the importer's logger and environment, kept since instantiation.
            unsafe {
                emit3(
                    log.0,
                    log.1,
                    fmi3Fatal,
                    "logStatusFatal",
                    &format!("{func}: {}", panic_message(p)),
                )
            };
            fmi3Fatal
        }
    }
}

pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

/// A native absolute path as the `file:` URI `fmi2Instantiate` takes (percent-encoded).
fn path_to_uri(path: &str) -> String {
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.into());
    let mut uri = String::from("file://");
    for b in abs.as_os_str().as_encoded_bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(b) {
            uri.push(char::from(*b));
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri
}

/// `fmi3InstantiateCoSimulation`: a new instance of `M`, or NULL (after logging why) for a
/// NULL or empty instance name, event mode requested, a wrong instantiation token or a
/// model that refuses to instantiate. `resourcePath` is a native path, NULL or empty for
/// none; `earlyReturnAllowed` and the intermediate-update arguments are accepted and
/// unused (the FMU never returns early and provides no intermediate update).
///
/// # Safety
/// `instance_name`, `token` and `resource_path` are NULL or NUL-terminated strings;
/// `log_message` (if any) can be called with `env` until the instance is freed (§2.3.1).
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Model + Send>(
    instance_name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    _required_intermediate: *const fmi3ValueReference,
    _n_required_intermediate: usize,
    env: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
    _intermediate_update: Option<fmi3IntermediateUpdateCallback>,
) -> fmi3Instance
where
    M::Static: Send + Sync,
{
    const F: &str = "fmi3InstantiateCoSimulation";
    let result = catch_unwind(AssertUnwindSafe(|| -> Result<Box<Component3>, String> {
        // SAFETY: `instanceName` is NULL or an fmi3String (this function's contract).
        let name = unsafe { opt_str(instance_name) }.ok_or("instanceName is NULL")?;
        if name.is_empty() {
            return Err("instanceName is empty".into());
        }
        if event_mode_used {
            return Err(format!(
                "eventModeUsed = true requested, but {} declares hasEventMode=\"false\": it has no event mode",
                M::MODEL_IDENTIFIER
            ));
        }
        // SAFETY: `resourcePath` is NULL or an fmi3String (this function's contract).
        let resources = unsafe { opt_str(resource_path) }.filter(|p| !p.is_empty());
        let uri = resources.as_deref().map(path_to_uri).unwrap_or_default();
        let desc = description::<M>(resources.as_deref().map(std::path::Path::new))?;
        // SAFETY: `instantiationToken` is NULL or an fmi3String (this function's contract).
        let given = unsafe { opt_str(token) }.unwrap_or_default();
        let mut comp = Box::new(Component3 {
            magic: MAGIC3,
            inner: std::ptr::null_mut(),
            log: Box::new(LogTarget {
                logger: log_message,
                env,
            }),
            desc,
            time: 0.0,
            state_times: Vec::new(),
        });
        let callbacks = fmi2CallbackFunctions {
            logger: Some(bridge_logger()),
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: (&*comp.log as *const LogTarget).cast_mut().cast(),
        };
        let (name_c, token_c, uri_c) = (to_cstring(&name), to_cstring(&given), to_cstring(&uri));
        // SAFETY: NUL-terminated strings and callbacks that outlive the call (the callbacks
        // are copied); the logger's environment, `comp.log`, lives as long as the inner
        // component, which `free_instance` frees before dropping it.
        let inner = unsafe {
            f2::instantiate::<M>(
                name_c.as_ptr(),
                1, // fmi2CoSimulation
                token_c.as_ptr(),
                if uri.is_empty() {
                    std::ptr::null()
                } else {
                    uri_c.as_ptr()
                },
                &callbacks,
                fmi2Boolean::from(visible),
                fmi2Boolean::from(logging_on),
            )
        };
        if inner.is_null() {
            // the inner component logged why
            return Err(String::new());
        }
        comp.inner = inner;
        Ok(comp)
    }));
    let err = match result {
        Ok(Ok(comp)) => return Box::into_raw(comp).cast(),
        Ok(Err(e)) if e.is_empty() => return std::ptr::null_mut(),
        Ok(Err(e)) => e,
        Err(p) => panic_message(p),
    };
    // SAFETY: `log_message` and `env` are the importer's (this function's contract).
    unsafe {
        emit3(
            log_message,
            env,
            fmi3Error,
            "logStatusError",
            &format!("{F}: {err}"),
        )
    };
    std::ptr::null_mut()
}

/// The descriptions of this binary's live instances, by model and resources folder: a
/// swarm instantiates one FMU thousands of times, and [`Model::instantiate`] builds the
/// same description (names, descriptions, units) each time.
#[allow(clippy::type_complexity)]
static DESCRIPTIONS: std::sync::Mutex<
    Vec<(
        std::any::TypeId,
        Option<std::path::PathBuf>,
        std::sync::Weak<ModelDescription>,
    )>,
> = std::sync::Mutex::new(Vec::new());

/// The description of `M` for `resources` (the variable types and dependencies this layer
/// answers from), shared with the live instances of the same resources.
fn description<M: Model>(
    resources: Option<&std::path::Path>,
) -> Result<std::sync::Arc<ModelDescription>, String> {
    let id = std::any::TypeId::of::<M>();
    let mut list = DESCRIPTIONS.lock().unwrap_or_else(|e| e.into_inner());
    list.retain(|(_, _, d)| d.strong_count() > 0);
    if list.is_empty() {
        // the buffer too: nothing frees it at dlclose
        *list = Vec::new();
    }
    if let Some(d) = list
        .iter()
        .filter(|(m, r, _)| *m == id && r.as_deref() == resources)
        .find_map(|(_, _, d)| d.upgrade())
    {
        return Ok(d);
    }
    drop(list);
    let (_, _, desc) = M::instantiate(resources)?;
    let mut list = DESCRIPTIONS.lock().unwrap_or_else(|e| e.into_inner());
    list.push((
        id,
        resources.map(std::path::Path::to_path_buf),
        std::sync::Arc::downgrade(&desc),
    ));
    Ok(desc)
}

/// `fmi3InstantiateModelExchange` / `fmi3InstantiateScheduledExecution`: always NULL, after
/// logging that this FMU is Co-Simulation only.
///
/// # Safety
/// `log_message` (if any) can be called with `env` during this call (§2.3.1).
pub unsafe fn instantiate_refused<M: Model>(
    func: &str,
    interface: &str,
    env: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
) -> fmi3Instance {
    let msg = format!(
        "{func}: not supported: {} is a Co-Simulation FMU only (no <{interface}> element)",
        M::MODEL_IDENTIFIER
    );
    // SAFETY: `log_message` and `env` are the importer's (this function's contract).
    unsafe { emit3(log_message, env, fmi3Error, "logStatusError", &msg) };
    std::ptr::null_mut()
}

/// `fmi3FreeInstance`: frees the inner component (and its FMU states); NULL and foreign
/// instances are ignored.
///
/// # Safety
/// `c` is NULL or an instance of `M` that has not been freed and is not used after this
/// call (§2.3.1).
pub unsafe fn free_instance<M: Model>(c: fmi3Instance) {
    // SAFETY: `c` is NULL or a live instance (this function's contract).
    let Some(comp) = (unsafe { component3(c) }) else {
        return;
    };
    comp.magic = 0;
    // SAFETY: the inner component of a live instance, freed once, here; it logs through
    // `comp.log`, which is still alive.
    unsafe { f2::free_instance::<M>(comp.inner) };
    // SAFETY: `component3` found the magic, so `c` came from `Box::into_raw` in
    // `instantiate_co_simulation`; it is freed once (this function's contract) and the
    // reference above is not used again.
    let comp = unsafe { Box::from_raw(c.cast::<Component3>()) };
    drop(comp);
    // forget the descriptions no instance holds any more
    let mut list = DESCRIPTIONS.lock().unwrap_or_else(|e| e.into_inner());
    list.retain(|(_, _, d)| d.strong_count() > 0);
    if list.is_empty() {
        *list = Vec::new();
    }
}

/// `fmi3SetDebugLogging`.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile, and `categories`
/// is NULL or holds `n` entries, each NULL or an fmi3String.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi3Instance,
    logging_on: fmi3Boolean,
    n: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    with3(c, "fmi3SetDebugLogging", |comp| {
        // SAFETY: the importer's arguments (this function's contract); fmi3String and
        // fmi2String are both `const char*`.
        unsafe { f2::set_debug_logging::<M>(comp.inner, fmi2Boolean::from(logging_on), n, categories) }
    })
}

/// `fmi3EnterInitializationMode`: the experiment and the entry into initialization mode.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile.
pub unsafe fn enter_initialization_mode<M: Model>(
    c: fmi3Instance,
    tolerance_defined: fmi3Boolean,
    tolerance: f64,
    start: f64,
    stop_defined: fmi3Boolean,
    stop: f64,
) -> fmi3Status {
    with3(c, "fmi3EnterInitializationMode", |comp| {
        // SAFETY: the live inner component (this function's contract).
        let st = unsafe {
            f2::setup_experiment::<M>(
                comp.inner,
                fmi2Boolean::from(tolerance_defined),
                tolerance,
                start,
                fmi2Boolean::from(stop_defined),
                stop,
            )
        };
        if st >= fmi3Error {
            return st;
        }
        // SAFETY: as above.
        let st2 = unsafe { f2::enter_initialization_mode::<M>(comp.inner) };
        if st2 < fmi3Error {
            comp.time = start;
        }
        st.max(st2)
    })
}

/// `fmi3ExitInitializationMode`: to Step Mode.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile.
pub unsafe fn exit_initialization_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    // SAFETY: the live inner component (this function's contract).
    with3(c, "fmi3ExitInitializationMode", |comp| unsafe {
        f2::exit_initialization_mode::<M>(comp.inner)
    })
}

/// `fmi3Terminate`.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile.
pub unsafe fn terminate<M: Model>(c: fmi3Instance) -> fmi3Status {
    // SAFETY: the live inner component (this function's contract).
    with3(c, "fmi3Terminate", |comp| unsafe {
        f2::terminate::<M>(comp.inner)
    })
}

/// `fmi3Reset`.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile.
pub unsafe fn reset<M: Model>(c: fmi3Instance) -> fmi3Status {
    with3(c, "fmi3Reset", |comp| {
        // SAFETY: the live inner component (this function's contract).
        let st = unsafe { f2::reset::<M>(comp.inner) };
        if st < fmi3Error {
            comp.time = 0.0;
        }
        st
    })
}

/// The arrays of a getter or setter, or fmi3Error (logged) when the counts differ or an
/// array is NULL while not empty.
///
/// # Safety
/// `vr` is NULL or holds `nvr` value references, and `value` is NULL or holds `nv` values.
unsafe fn args<'a, T>(
    comp: &Component3,
    func: &str,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const T,
    nv: usize,
) -> Result<&'a [fmi3ValueReference], fmi3Status> {
    comp.check_counts(func, nvr, nv)?;
    // SAFETY: `vr[]` holds `nvr` value references (this function's contract).
    let vrs = unsafe { slice(vr, nvr) };
    match vrs {
        Some(v) if nvr == 0 || !value.is_null() => Ok(v),
        _ => Err(comp.error(
            func,
            "valueReferences or values is NULL with nValueReferences > 0",
        )),
    }
}

/// `fmi3GetFloat64`: the Real variables, and the independent variable `time`.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; `vr` is NULL or
/// holds `nvr` value references and `value` is NULL or has room for `nv` values.
pub unsafe fn get_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut fmi3Float64,
    nv: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetFloat64";
    with3(c, F, |comp| {
        // SAFETY: the arrays hold `nvr` and `nv` elements (this function's contract).
        let vrs = match unsafe { args(comp, F, vr, nvr, value.cast_const(), nv) } {
            Ok(v) => v,
            Err(s) => return s,
        };
        let tvr = comp.time_vr();
        if !vrs.contains(&tvr) {
            // SAFETY: the live inner component; `vr` and `value` hold `nvr` elements
            // (checked above and this function's contract).
            return unsafe { f2::get_real::<M>(comp.inner, vr, nvr, value) };
        }
        let others: Vec<u32> = vrs.iter().copied().filter(|v| *v != tvr).collect();
        let mut tmp = vec![0.0; others.len()];
        // SAFETY: the live inner component and arrays of `others.len()` elements.
        let st = unsafe { f2::get_real::<M>(comp.inner, others.as_ptr(), others.len(), tmp.as_mut_ptr()) };
        if st < fmi3Error {
            // SAFETY: `value` has room for `nv == nvr` f64 (this function's contract).
            let Some(out) = (unsafe { slice_mut(value, nv) }) else {
                return comp.error(F, "values is NULL");
            };
            let mut rest = tmp.into_iter();
            for (o, v) in out.iter_mut().zip(vrs) {
                *o = if *v == tvr {
                    comp.time
                } else {
                    rest.next().unwrap_or(f64::NAN)
                };
            }
        }
        st
    })
}

/// `fmi3GetInt32`.
///
/// # Safety
/// As [`get_float64`].
pub unsafe fn get_int32<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut fmi3Int32,
    nv: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetInt32";
    with3(c, F, |comp| {
        // SAFETY: the arrays hold `nvr` and `nv` elements (this function's contract).
        if let Err(s) = unsafe { args(comp, F, vr, nvr, value.cast_const(), nv) } {
            return s;
        }
        // SAFETY: the live inner component; fmi3Int32 is fmi2Integer (`int`).
        unsafe { f2::get_integer::<M>(comp.inner, vr, nvr, value) }
    })
}

/// `fmi3GetBoolean`: written as the bytes 0 and 1.
///
/// # Safety
/// As [`get_float64`].
pub unsafe fn get_boolean<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut fmi3Boolean,
    nv: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetBoolean";
    with3(c, F, |comp| {
        // SAFETY: the arrays hold `nvr` and `nv` elements (this function's contract).
        if let Err(s) = unsafe { args(comp, F, vr, nvr, value.cast_const(), nv) } {
            return s;
        }
        let mut tmp: Vec<fmi2Boolean> = vec![0; nvr];
        // SAFETY: the live inner component; `vr` holds `nvr` references and `tmp` has room.
        let st = unsafe { f2::get_boolean::<M>(comp.inner, vr, nvr, tmp.as_mut_ptr()) };
        if st < fmi3Error {
            // SAFETY: `value` has room for `nv` one-byte C `bool`s (this function's
            // contract), written as bytes.
            let Some(out) = (unsafe { slice_mut(value.cast::<u8>(), nv) }) else {
                return comp.error(F, "values is NULL");
            };
            for (o, x) in out.iter_mut().zip(tmp) {
                *o = u8::from(x != 0);
            }
        }
        st
    })
}

/// `fmi3GetString`: the strings stay valid until the next call on the instance.
///
/// # Safety
/// As [`get_float64`], with room for `nv` pointers.
pub unsafe fn get_string<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut fmi3String,
    nv: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetString";
    with3(c, F, |comp| {
        // SAFETY: the arrays hold `nvr` and `nv` elements (this function's contract).
        if let Err(s) = unsafe { args(comp, F, vr, nvr, value.cast_const(), nv) } {
            return s;
        }
        // SAFETY: the live inner component; fmi3String and fmi2String are `const char*`.
        unsafe { f2::get_string::<M>(comp.inner, vr, nvr, value) }
    })
}

/// `fmi3SetFloat64`: the independent variable `time` is never settable.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; `vr` and `value`
/// are NULL or hold `nvr` and `nv` elements.
pub unsafe fn set_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const fmi3Float64,
    nv: usize,
) -> fmi3Status {
    const F: &str = "fmi3SetFloat64";
    with3(c, F, |comp| {
        // SAFETY: the arrays hold `nvr` and `nv` elements (this function's contract).
        let vrs = match unsafe { args(comp, F, vr, nvr, value, nv) } {
            Ok(v) => v,
            Err(s) => return s,
        };
        if vrs.contains(&comp.time_vr()) {
            let msg = format!(
                "value reference {} is the independent variable time, which cannot be set",
                comp.time_vr()
            );
            return comp.error(F, msg);
        }
        // SAFETY: the live inner component and the importer's arrays.
        unsafe { f2::set_real::<M>(comp.inner, vr, nvr, value) }
    })
}

/// `fmi3SetInt32`.
///
/// # Safety
/// As [`set_float64`].
pub unsafe fn set_int32<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const fmi3Int32,
    nv: usize,
) -> fmi3Status {
    const F: &str = "fmi3SetInt32";
    with3(c, F, |comp| {
        // SAFETY: the arrays hold `nvr` and `nv` elements (this function's contract).
        if let Err(s) = unsafe { args(comp, F, vr, nvr, value, nv) } {
            return s;
        }
        // SAFETY: the live inner component and the importer's arrays.
        unsafe { f2::set_integer::<M>(comp.inner, vr, nvr, value) }
    })
}

/// `fmi3SetBoolean`: each value is read as a byte, non-zero meaning true.
///
/// # Safety
/// As [`set_float64`].
pub unsafe fn set_boolean<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const fmi3Boolean,
    nv: usize,
) -> fmi3Status {
    const F: &str = "fmi3SetBoolean";
    with3(c, F, |comp| {
        // SAFETY: the arrays hold `nvr` and `nv` elements (this function's contract).
        if let Err(s) = unsafe { args(comp, F, vr, nvr, value, nv) } {
            return s;
        }
        // SAFETY: `value` holds `nv` one-byte C `bool`s (this function's contract), read as
        // bytes so that any bit pattern is defined.
        let Some(bytes) = (unsafe { slice(value.cast::<u8>(), nv) }) else {
            return comp.error(F, "values is NULL");
        };
        let tmp: Vec<fmi2Boolean> = bytes.iter().map(|b| fmi2Boolean::from(*b != 0)).collect();
        // SAFETY: the live inner component; `vr` and `tmp` hold `nvr` elements.
        unsafe { f2::set_boolean::<M>(comp.inner, vr, nvr, tmp.as_ptr()) }
    })
}

/// `fmi3SetString`.
///
/// # Safety
/// As [`set_float64`]; each string is NULL or an fmi3String.
pub unsafe fn set_string<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const fmi3String,
    nv: usize,
) -> fmi3Status {
    const F: &str = "fmi3SetString";
    with3(c, F, |comp| {
        // SAFETY: the arrays hold `nvr` and `nv` elements (this function's contract).
        if let Err(s) = unsafe { args(comp, F, vr, nvr, value, nv) } {
            return s;
        }
        // SAFETY: the live inner component and the importer's arrays.
        unsafe { f2::set_string::<M>(comp.inner, vr, nvr, value) }
    })
}

/// Getters and setters of a type no variable of this FMU has (Float32, the integer types
/// other than Int32, Binary, Clock): fmi3OK for an empty call, else fmi3Error naming the
/// value reference's real type.
///
/// # Safety
/// `c` is NULL or a live instance used by no other call meanwhile; `vr` is NULL or holds
/// `nvr` value references.
pub unsafe fn no_variable_of_type(
    c: fmi3Instance,
    func: &str,
    ty: &str,
    vr: *const fmi3ValueReference,
    nvr: usize,
    nv: Option<usize>,
) -> fmi3Status {
    with3(c, func, |comp| {
        if let Some(nv) = nv {
            if let Err(s) = comp.check_counts(func, nvr, nv) {
                return s;
            }
        }
        // SAFETY: `vr[]` holds `nvr` value references (this function's contract).
        let Some(vrs) = (unsafe { slice(vr, nvr) }) else {
            return comp.error(func, "valueReferences is NULL with nValueReferences > 0");
        };
        let Some(first) = vrs.first() else {
            return fmi3OK;
        };
        let msg = match comp.type_of(*first) {
            Some((name, real)) => {
                format!("value reference {first} ({name}) is a {real}, not a {ty}: this FMU has no {ty} variable")
            }
            None => format!(
                "unknown value reference {first} (the model has value references 0 to {}); this FMU has no {ty} variable",
                comp.time_vr()
            ),
        };
        comp.error(func, msg)
    })
}

/// For functions this FMU does not provide (Model Exchange, Scheduled Execution, event
/// mode, clocks, derivatives, configuration mode): fmi3Error with a logged message naming
/// the function and the capability that says so; the instance goes to the error state.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile.
pub unsafe fn unsupported<M: Model>(c: fmi3Instance, func: &str, why: &str) -> fmi3Status {
    // SAFETY: the live inner component (this function's contract).
    with3(c, func, |comp| unsafe {
        f2::unsupported::<M>(comp.inner, func, why)
    })
}

/// The inputs output `vr` depends on, as value references; `None` when `vr` is no
/// variable. A variable that is not an output has no dependencies to report.
fn dependencies_of(comp: &Component3, vr: fmi3ValueReference) -> Option<Vec<u32>> {
    if vr == comp.time_vr() {
        return Some(Vec::new());
    }
    let vars = comp.desc.vars.vars();
    let v = vars.get(vr as usize)?;
    if v.causality != Causality::Output {
        return Some(Vec::new());
    }
    Some(match &v.dependencies {
        Dependencies::None => Vec::new(),
        Dependencies::Inputs(list) => list.iter().map(|i| *i as u32).collect(),
        Dependencies::All => vars
            .iter()
            .enumerate()
            .filter(|(_, x)| x.causality == Causality::Input)
            .map(|(i, _)| i as u32)
            .collect(),
    })
}

/// `fmi3GetNumberOfVariableDependencies`: the ModelStructure of modelDescription.xml.
///
/// # Safety
/// `c` is NULL or a live instance used by no other call meanwhile; `n` is NULL or points
/// to a writable `size_t`.
pub unsafe fn get_number_of_variable_dependencies(
    c: fmi3Instance,
    vr: fmi3ValueReference,
    n: *mut usize,
) -> fmi3Status {
    const F: &str = "fmi3GetNumberOfVariableDependencies";
    with3(c, F, |comp| {
        let Some(deps) = dependencies_of(comp, vr) else {
            return comp.error(F, format!("unknown value reference {vr}"));
        };
        if n.is_null() {
            return comp.error(F, "nDependencies is NULL");
        }
        // SAFETY: `n` is not NULL (checked above) and points to a size_t (contract).
        unsafe { n.write(deps.len()) };
        fmi3OK
    })
}

/// `fmi3GetVariableDependencies`: element indices 0 (scalars), kind `fmi3Dependent`.
///
/// # Safety
/// `c` is NULL or a live instance used by no other call meanwhile; each array is NULL or
/// has room for `n` elements.
pub unsafe fn get_variable_dependencies(
    c: fmi3Instance,
    vr: fmi3ValueReference,
    element_of_dependent: *mut usize,
    independents: *mut fmi3ValueReference,
    element_of_independents: *mut usize,
    kinds: *mut fmi3DependencyKind,
    n: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetVariableDependencies";
    with3(c, F, |comp| {
        let Some(deps) = dependencies_of(comp, vr) else {
            return comp.error(F, format!("unknown value reference {vr}"));
        };
        if deps.len() != n {
            let msg = format!(
                "nDependencies = {n}, but value reference {vr} has {} dependencies",
                deps.len()
            );
            return comp.error(F, msg);
        }
        // SAFETY: each array has room for `n` elements (this function's contract).
        let a = unsafe { slice_mut(element_of_dependent, n) };
        // SAFETY: as above.
        let b = unsafe { slice_mut(independents, n) };
        // SAFETY: as above.
        let d = unsafe { slice_mut(element_of_independents, n) };
        // SAFETY: as above.
        let k = unsafe { slice_mut(kinds, n) };
        let (Some(a), Some(b), Some(d), Some(k)) = (a, b, d, k) else {
            return comp.error(F, "an output array is NULL with nDependencies > 0");
        };
        for (i, dep) in deps.iter().enumerate() {
            a[i] = 0;
            b[i] = *dep;
            d[i] = 0;
            k[i] = fmi3Dependent;
        }
        fmi3OK
    })
}

/// `fmi3GetFMUState`: a new state when `*state` is NULL, else overwrites that state.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; `state` is NULL
/// or points to a readable and writable `fmi3FMUState`.
pub unsafe fn get_fmu_state<M: Model>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    with3(c, "fmi3GetFMUState", |comp| {
        // SAFETY: the live inner component and the importer's pointer.
        let st = unsafe { f2::get_fmu_state::<M>(comp.inner, state.cast::<fmi2FMUstate>()) };
        if st < fmi3Error {
            // SAFETY: the call succeeded, so `state` is not NULL and holds the handle.
            let h = unsafe { *state };
            comp.state_times.retain(|(s, _)| *s != h);
            comp.state_times.push((h, comp.time));
        }
        st
    })
}

/// `fmi3SetFMUState`.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile.
pub unsafe fn set_fmu_state<M: Model>(c: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
    with3(c, "fmi3SetFMUState", |comp| {
        // SAFETY: the live inner component; the handle is only compared with live ones.
        let st = unsafe { f2::set_fmu_state::<M>(comp.inner, state) };
        if st < fmi3Error {
            if let Some((_, t)) = comp.state_times.iter().find(|(s, _)| *s == state) {
                comp.time = *t;
            }
        }
        st
    })
}

/// `fmi3FreeFMUState`: frees `*state` and sets it to NULL; NULL is accepted.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; `state` is NULL
/// or points to a readable and writable `fmi3FMUState`.
pub unsafe fn free_fmu_state<M: Model>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    with3(c, "fmi3FreeFMUState", |comp| {
        let h = if state.is_null() {
            std::ptr::null_mut()
        } else {
            // SAFETY: `state` is not NULL (checked above) and readable (contract).
            unsafe { *state }
        };
        // SAFETY: the live inner component and the importer's pointer.
        let st = unsafe { f2::free_fmu_state::<M>(comp.inner, state.cast::<fmi2FMUstate>()) };
        if st < fmi3Error {
            comp.state_times.retain(|(s, _)| *s != h);
        }
        st
    })
}

/// The bytes this layer puts in front of the inner component's serialized state: a tag
/// and the instance's time.
const TIME_HEADER: usize = 16;
const TIME_TAG: &[u8; 8] = b"FMI3TIME";

/// `fmi3SerializedFMUStateSize`.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; `size` is NULL
/// or points to a writable `size_t`.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi3Instance,
    state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    with3(c, "fmi3SerializedFMUStateSize", |comp| {
        // SAFETY: the live inner component and the importer's pointer.
        let st = unsafe { f2::serialized_fmu_state_size::<M>(comp.inner, state, size) };
        if st < fmi3Error {
            // SAFETY: the call succeeded, so `size` is not NULL and was written.
            unsafe { *size += TIME_HEADER };
        }
        st
    })
}

/// `fmi3SerializeFMUState`: the time of the state, then the inner component's bytes.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; `buf` is NULL or
/// has room for `size` bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi3Instance,
    state: fmi3FMUState,
    buf: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    const F: &str = "fmi3SerializeFMUState";
    with3(c, F, |comp| {
        if size < TIME_HEADER || buf.is_null() {
            return comp.error(
                F,
                format!("serializedState is NULL or its {size} bytes are too few"),
            );
        }
        // SAFETY: `buf` has room for `size >= TIME_HEADER` bytes (this function's contract).
        let rest = unsafe { buf.add(TIME_HEADER) };
        // SAFETY: the live inner component; `rest` has room for `size - TIME_HEADER` bytes.
        let st = unsafe { f2::serialize_fmu_state::<M>(comp.inner, state, rest.cast(), size - TIME_HEADER) };
        if st < fmi3Error {
            let t = comp
                .state_times
                .iter()
                .find(|(s, _)| *s == state)
                .map_or(comp.time, |(_, t)| *t);
            // SAFETY: `buf` has room for at least TIME_HEADER bytes (checked above).
            let Some(head) = (unsafe { slice_mut(buf, TIME_HEADER) }) else {
                return comp.error(F, "serializedState is NULL");
            };
            head[..8].copy_from_slice(TIME_TAG);
            head[8..].copy_from_slice(&t.to_le_bytes());
        }
        st
    })
}

/// `fmi3DeserializeFMUState`.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; `buf` is NULL or
/// holds `size` bytes, and `state` is NULL or points to a readable and writable
/// `fmi3FMUState`.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi3Instance,
    buf: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    const F: &str = "fmi3DeserializeFMUState";
    with3(c, F, |comp| {
        // SAFETY: `buf` holds `size` bytes (this function's contract); NULL gives None.
        let Some(bytes) = (unsafe { slice(buf, size) }) else {
            return comp.error(F, "serializedState is NULL");
        };
        if bytes.len() < TIME_HEADER || &bytes[..8] != TIME_TAG {
            return comp.error(F, "the buffer is not a serialised FMI 3.0 state of this FMU");
        }
        let mut t = [0u8; 8];
        t.copy_from_slice(&bytes[8..TIME_HEADER]);
        let t = f64::from_le_bytes(t);
        let body = &bytes[TIME_HEADER..];
        // SAFETY: the live inner component; `body` holds `body.len()` bytes and `state` is
        // the importer's pointer.
        let st = unsafe {
            f2::deserialize_fmu_state::<M>(comp.inner, body.as_ptr().cast(), body.len(), state.cast())
        };
        if st < fmi3Error {
            // SAFETY: the call succeeded, so `state` is not NULL and holds the handle.
            let h = unsafe { *state };
            comp.state_times.retain(|(s, _)| *s != h);
            comp.state_times.push((h, t));
        }
        st
    })
}

/// Writes `x` through `p` when `p` is not NULL; says whether it was.
///
/// # Safety
/// `p` is NULL or points to a writable `T`.
unsafe fn put<T>(p: *mut T, x: T) -> bool {
    if p.is_null() {
        return false;
    }
    // SAFETY: `p` is not NULL (checked above) and writable (this function's contract).
    unsafe { p.write(x) };
    true
}

/// `fmi3DoStep`: one communication step. The four outputs are written on every return:
/// no event handling is ever needed, the FMU never asks to terminate and never returns
/// early, and `lastSuccessfulTime` is the time the instance reached (`t + h` after a
/// successful step, the unchanged time after a refused one). A NULL output pointer is
/// refused (the non-NULL ones written) before the step reaches the model, which stays as
/// it was.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; each output
/// pointer is NULL or points to a writable value of its type.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: fmi3Instance,
    t: f64,
    h: f64,
    no_set_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    const F: &str = "fmi3DoStep";
    let flags = || {
        // SAFETY: each pointer is NULL or writable (this function's contract).
        unsafe { put(event_handling_needed, false) };
        // SAFETY: as above.
        unsafe { put(terminate_simulation, false) };
        // SAFETY: as above.
        unsafe { put(early_return, false) };
    };
    let any_null = event_handling_needed.is_null()
        || terminate_simulation.is_null()
        || early_return.is_null()
        || last_successful_time.is_null();
    let st = with3(c, F, |comp| {
        if any_null {
            // Refused before the model sees the step: an fmi3Error after a step that was
            // taken (or refused by the model, leaving it in its error state) would change
            // the instance behind a call that reports failure.
            flags();
            // SAFETY: NULL or writable (this function's contract).
            unsafe { put(last_successful_time, comp.time) };
            return comp.error(
                F,
                "eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime is NULL",
            );
        }
        // SAFETY: the live inner component (this function's contract).
        let st = unsafe { f2::do_step::<M>(comp.inner, t, h, fmi2Boolean::from(no_set_prior)) };
        if st < fmi3Error {
            let mut reached = t + h;
            // SAFETY: the live inner component after a successful step (stepComplete),
            // where fmi2GetRealStatus(fmi2LastSuccessfulTime) is legal; `reached` is
            // writable.
            let s2 = unsafe { f2::get_real_status::<M>(comp.inner, 2, &mut reached) };
            if s2 < fmi3Error {
                comp.time = reached;
            }
        }
        flags();
        // SAFETY: not NULL (checked above) and writable (this function's contract).
        unsafe { put(last_successful_time, comp.time) };
        st
    });
    if st == fmi3Error && c.is_null() {
        // no instance: the flags are still defined for the caller
        flags();
    }
    st
}

/// Expands to every function of fmi3Functions.h for model `$m`: the Co-Simulation ones
/// over [`crate::ffi3`], the rest (Model Exchange, Scheduled Execution, event mode,
/// clocks, derivatives, configuration mode) as logged `fmi3Error`s. Use once, in the
/// model's FMI 3.0 `cdylib` crate.
#[macro_export]
macro_rules! export_fmu3 {
    ($m:ty) => {
        #[allow(non_snake_case, clippy::too_many_arguments)]
        mod __fmi3_exports {
            use super::*;
            use std::ffi::c_char;
            use $crate::ffi3::*;
            type M = $m;

            #[no_mangle]
            pub extern "C" fn fmi3GetVersion() -> *const c_char {
                get_version()
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::set_debug_logging`, which this forwards to.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                c: fmi3Instance,
                on: fmi3Boolean,
                n: usize,
                cats: *const fmi3String,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { set_debug_logging::<M>(c, on, n, cats) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::instantiate_refused`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                _name: fmi3String,
                _token: fmi3String,
                _res: fmi3String,
                _visible: fmi3Boolean,
                _logging: fmi3Boolean,
                env: fmi3InstanceEnvironment,
                log: Option<fmi3LogMessageCallback>,
            ) -> fmi3Instance {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { instantiate_refused::<M>("fmi3InstantiateModelExchange", "ModelExchange", env, log) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::instantiate_co_simulation`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: fmi3String,
                token: fmi3String,
                res: fmi3String,
                visible: fmi3Boolean,
                logging: fmi3Boolean,
                event_mode_used: fmi3Boolean,
                early_return_allowed: fmi3Boolean,
                required: *const fmi3ValueReference,
                n_required: usize,
                env: fmi3InstanceEnvironment,
                log: Option<fmi3LogMessageCallback>,
                update: Option<fmi3IntermediateUpdateCallback>,
            ) -> fmi3Instance {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe {
                    instantiate_co_simulation::<M>(
                        name,
                        token,
                        res,
                        visible,
                        logging,
                        event_mode_used,
                        early_return_allowed,
                        required,
                        n_required,
                        env,
                        log,
                        update,
                    )
                }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::instantiate_refused`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                _name: fmi3String,
                _token: fmi3String,
                _res: fmi3String,
                _visible: fmi3Boolean,
                _logging: fmi3Boolean,
                env: fmi3InstanceEnvironment,
                log: Option<fmi3LogMessageCallback>,
                _clock_update: Option<fmi3ClockUpdateCallback>,
                _lock: Option<fmi3PreemptionCallback>,
                _unlock: Option<fmi3PreemptionCallback>,
            ) -> fmi3Instance {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe {
                    instantiate_refused::<M>("fmi3InstantiateScheduledExecution", "ScheduledExecution", env, log)
                }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::free_instance`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { free_instance::<M>(c) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::enter_initialization_mode`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                c: fmi3Instance,
                tol_defined: fmi3Boolean,
                tol: fmi3Float64,
                start: fmi3Float64,
                stop_defined: fmi3Boolean,
                stop: fmi3Float64,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { enter_initialization_mode::<M>(c, tol_defined, tol, start, stop_defined, stop) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::exit_initialization_mode`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { exit_initialization_mode::<M>(c) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::terminate`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3Terminate(c: fmi3Instance) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { terminate::<M>(c) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::reset`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3Reset(c: fmi3Instance) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { reset::<M>(c) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::get_float64`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFloat64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *mut fmi3Float64,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { get_float64::<M>(c, vr, nvr, v, nv) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::get_int32`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt32(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *mut fmi3Int32,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { get_int32::<M>(c, vr, nvr, v, nv) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::get_boolean`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetBoolean(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *mut fmi3Boolean,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { get_boolean::<M>(c, vr, nvr, v, nv) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::get_string`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetString(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *mut fmi3String,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { get_string::<M>(c, vr, nvr, v, nv) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::set_float64`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFloat64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *const fmi3Float64,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { set_float64::<M>(c, vr, nvr, v, nv) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::set_int32`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt32(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *const fmi3Int32,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { set_int32::<M>(c, vr, nvr, v, nv) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::set_boolean`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetBoolean(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *const fmi3Boolean,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { set_boolean::<M>(c, vr, nvr, v, nv) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::set_string`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetString(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                v: *const fmi3String,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { set_string::<M>(c, vr, nvr, v, nv) }
            }
            $crate::__fmi3_no_variable!(M, get, fmi3GetFloat32, "Float32", fmi3Float32);
            $crate::__fmi3_no_variable!(M, get, fmi3GetInt8, "Int8", fmi3Int8);
            $crate::__fmi3_no_variable!(M, get, fmi3GetUInt8, "UInt8", fmi3UInt8);
            $crate::__fmi3_no_variable!(M, get, fmi3GetInt16, "Int16", fmi3Int16);
            $crate::__fmi3_no_variable!(M, get, fmi3GetUInt16, "UInt16", fmi3UInt16);
            $crate::__fmi3_no_variable!(M, get, fmi3GetUInt32, "UInt32", fmi3UInt32);
            $crate::__fmi3_no_variable!(M, get, fmi3GetInt64, "Int64", fmi3Int64);
            $crate::__fmi3_no_variable!(M, get, fmi3GetUInt64, "UInt64", fmi3UInt64);
            $crate::__fmi3_no_variable!(M, set, fmi3SetFloat32, "Float32", fmi3Float32);
            $crate::__fmi3_no_variable!(M, set, fmi3SetInt8, "Int8", fmi3Int8);
            $crate::__fmi3_no_variable!(M, set, fmi3SetUInt8, "UInt8", fmi3UInt8);
            $crate::__fmi3_no_variable!(M, set, fmi3SetInt16, "Int16", fmi3Int16);
            $crate::__fmi3_no_variable!(M, set, fmi3SetUInt16, "UInt16", fmi3UInt16);
            $crate::__fmi3_no_variable!(M, set, fmi3SetUInt32, "UInt32", fmi3UInt32);
            $crate::__fmi3_no_variable!(M, set, fmi3SetInt64, "Int64", fmi3Int64);
            $crate::__fmi3_no_variable!(M, set, fmi3SetUInt64, "UInt64", fmi3UInt64);
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::no_variable_of_type`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetBinary(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _sizes: *mut usize,
                _v: *mut fmi3Binary,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { no_variable_of_type(c, "fmi3GetBinary", "Binary", vr, nvr, Some(nv)) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::no_variable_of_type`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetBinary(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _sizes: *const usize,
                _v: *const fmi3Binary,
                nv: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { no_variable_of_type(c, "fmi3SetBinary", "Binary", vr, nvr, Some(nv)) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::no_variable_of_type`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetClock(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _v: *mut fmi3Clock,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { no_variable_of_type(c, "fmi3GetClock", "Clock", vr, nvr, None) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::no_variable_of_type`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetClock(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _v: *const fmi3Clock,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { no_variable_of_type(c, "fmi3SetClock", "Clock", vr, nvr, None) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::get_number_of_variable_dependencies`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
                c: fmi3Instance,
                vr: fmi3ValueReference,
                n: *mut usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { get_number_of_variable_dependencies(c, vr, n) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::get_variable_dependencies`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(
                c: fmi3Instance,
                vr: fmi3ValueReference,
                elem_dep: *mut usize,
                indep: *mut fmi3ValueReference,
                elem_indep: *mut usize,
                kinds: *mut fmi3DependencyKind,
                n: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { get_variable_dependencies(c, vr, elem_dep, indep, elem_indep, kinds, n) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::get_fmu_state`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { get_fmu_state::<M>(c, s) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::set_fmu_state`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFMUState(c: fmi3Instance, s: fmi3FMUState) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { set_fmu_state::<M>(c, s) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::free_fmu_state`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { free_fmu_state::<M>(c, s) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::serialized_fmu_state_size`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                c: fmi3Instance,
                s: fmi3FMUState,
                size: *mut usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { serialized_fmu_state_size::<M>(c, s, size) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::serialize_fmu_state`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                c: fmi3Instance,
                s: fmi3FMUState,
                buf: *mut fmi3Byte,
                size: usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { serialize_fmu_state::<M>(c, s, buf, size) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::deserialize_fmu_state`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                c: fmi3Instance,
                buf: *const fmi3Byte,
                size: usize,
                s: *mut fmi3FMUState,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { deserialize_fmu_state::<M>(c, buf, size, s) }
            }
            /// # Safety
            /// The contract of `fmi3_slave::ffi3::do_step`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DoStep(
                c: fmi3Instance,
                t: fmi3Float64,
                h: fmi3Float64,
                no_prior: fmi3Boolean,
                event: *mut fmi3Boolean,
                term: *mut fmi3Boolean,
                early: *mut fmi3Boolean,
                last: *mut fmi3Float64,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { do_step::<M>(c, t, h, no_prior, event, term, early, last) }
            }

            const DERIV: &str = "providesDirectionalDerivatives=\"false\" and providesAdjointDerivatives=\"false\"";
            const EVENT: &str = "hasEventMode=\"false\": this FMU has no event mode";
            const CLOCKS: &str = "this FMU has no clocks";
            const CONFIG: &str = "this FMU has no structural parameters (no configuration mode)";
            const ME: &str = "this is a Co-Simulation FMU only (no <ModelExchange> element)";
            const SE: &str = "this is a Co-Simulation FMU only (no <ScheduledExecution> element)";

            $crate::__fmi3_unsupported!(M, fmi3EnterEventMode, EVENT, ());
            $crate::__fmi3_unsupported!(M, fmi3EnterStepMode, EVENT, ());
            $crate::__fmi3_unsupported!(M, fmi3EvaluateDiscreteStates, EVENT, ());
            $crate::__fmi3_unsupported!(
                M, fmi3UpdateDiscreteStates, EVENT,
                (_a: *mut fmi3Boolean, _b: *mut fmi3Boolean, _c3: *mut fmi3Boolean, _d: *mut fmi3Boolean, _e: *mut fmi3Boolean, _f: *mut fmi3Float64)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3GetDirectionalDerivative, DERIV,
                (_u: *const fmi3ValueReference, _nu: usize, _k: *const fmi3ValueReference, _nk: usize, _s: *const fmi3Float64, _ns: usize, _o: *mut fmi3Float64, _no: usize)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3GetAdjointDerivative, DERIV,
                (_u: *const fmi3ValueReference, _nu: usize, _k: *const fmi3ValueReference, _nk: usize, _s: *const fmi3Float64, _ns: usize, _o: *mut fmi3Float64, _no: usize)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3GetOutputDerivatives, "maxOutputDerivativeOrder=\"0\"",
                (_vr: *const fmi3ValueReference, _n: usize, _o: *const fmi3Int32, _v: *mut fmi3Float64, _nv: usize)
            );
            $crate::__fmi3_unsupported!(M, fmi3EnterConfigurationMode, CONFIG, ());
            $crate::__fmi3_unsupported!(M, fmi3ExitConfigurationMode, CONFIG, ());
            $crate::__fmi3_unsupported!(
                M, fmi3GetIntervalDecimal, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _i: *mut fmi3Float64, _q: *mut fmi3IntervalQualifier)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3GetIntervalFraction, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _counters: *mut fmi3UInt64, _r: *mut fmi3UInt64, _q: *mut fmi3IntervalQualifier)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3GetShiftDecimal, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _s: *mut fmi3Float64)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3GetShiftFraction, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _counters: *mut fmi3UInt64, _r: *mut fmi3UInt64)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3SetIntervalDecimal, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _i: *const fmi3Float64)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3SetIntervalFraction, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _counters: *const fmi3UInt64, _r: *const fmi3UInt64)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3SetShiftDecimal, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _s: *const fmi3Float64)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3SetShiftFraction, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _counters: *const fmi3UInt64, _r: *const fmi3UInt64)
            );
            $crate::__fmi3_unsupported!(M, fmi3ActivateModelPartition, SE, (_clock: fmi3ValueReference, _t: fmi3Float64));
            $crate::__fmi3_unsupported!(M, fmi3EnterContinuousTimeMode, ME, ());
            $crate::__fmi3_unsupported!(
                M, fmi3CompletedIntegratorStep, ME,
                (_no_prior: fmi3Boolean, _enter: *mut fmi3Boolean, _term: *mut fmi3Boolean)
            );
            $crate::__fmi3_unsupported!(M, fmi3SetTime, ME, (_t: fmi3Float64));
            $crate::__fmi3_unsupported!(M, fmi3SetContinuousStates, ME, (_x: *const fmi3Float64, _n: usize));
            $crate::__fmi3_unsupported!(M, fmi3GetContinuousStateDerivatives, ME, (_x: *mut fmi3Float64, _n: usize));
            $crate::__fmi3_unsupported!(M, fmi3GetEventIndicators, ME, (_x: *mut fmi3Float64, _n: usize));
            $crate::__fmi3_unsupported!(M, fmi3GetContinuousStates, ME, (_x: *mut fmi3Float64, _n: usize));
            $crate::__fmi3_unsupported!(M, fmi3GetNominalsOfContinuousStates, ME, (_x: *mut fmi3Float64, _n: usize));
            $crate::__fmi3_unsupported!(M, fmi3GetNumberOfEventIndicators, ME, (_n: *mut usize));
            $crate::__fmi3_unsupported!(M, fmi3GetNumberOfContinuousStates, ME, (_n: *mut usize));
        }
    };
}

/// One export of a function this FMU does not provide (see [`export_fmu3!`]).
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_unsupported {
    ($m:ty, $name:ident, $why:expr, ($($arg:ident: $t:ty),*)) => {
        /// # Safety
        /// The contract of `fmi3_slave::ffi3::unsupported`: `c` is NULL or a live instance.
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: $crate::ffi3::fmi3Instance $(, $arg: $t)*) -> $crate::ffi3::fmi3Status {
            // SAFETY: the importer's instance, unchanged (the callee's contract).
            unsafe { $crate::ffi3::unsupported::<$m>(c, stringify!($name), $why) }
        }
    };
}

/// One getter or setter of a type without variables (see [`export_fmu3!`]).
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_no_variable {
    ($m:ty, get, $name:ident, $ty:expr, $t:ty) => {
        /// # Safety
        /// The contract of `fmi3_slave::ffi3::no_variable_of_type`.
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: $crate::ffi3::fmi3Instance,
            vr: *const $crate::ffi3::fmi3ValueReference,
            nvr: usize,
            _v: *mut $t,
            nv: usize,
        ) -> $crate::ffi3::fmi3Status {
            // SAFETY: the importer's arguments, unchanged (the callee's contract).
            unsafe { $crate::ffi3::no_variable_of_type(c, stringify!($name), $ty, vr, nvr, Some(nv)) }
        }
    };
    ($m:ty, set, $name:ident, $ty:expr, $t:ty) => {
        /// # Safety
        /// The contract of `fmi3_slave::ffi3::no_variable_of_type`.
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: $crate::ffi3::fmi3Instance,
            vr: *const $crate::ffi3::fmi3ValueReference,
            nvr: usize,
            _v: *const $t,
            nv: usize,
        ) -> $crate::ffi3::fmi3Status {
            // SAFETY: the importer's arguments, unchanged (the callee's contract).
            unsafe { $crate::ffi3::no_variable_of_type(c, stringify!($name), $ty, vr, nvr, Some(nv)) }
        }
    };
}
