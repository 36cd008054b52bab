//! The FMI 3.0 Co-Simulation boundary: the C types of fmi3PlatformTypes.h and one generic
//! function per fmi3* export, over the same [`Instance`] (state machine, values, FMU state,
//! logging) as the FMI 2.0 functions of [`crate::ffi`]. [`crate::export_fmu3!`]
//! instantiates these for a model with `#[no_mangle]` names.
//!
//! The mapping onto the FMI 2.0 instance (docs/fmi-notes.md#fmi-30):
//! - `fmi3EnterInitializationMode` carries the experiment (`fmi2SetupExperiment` +
//!   `fmi2EnterInitializationMode`); `fmi3ExitInitializationMode` goes straight to Step
//!   Mode (no event mode), the instance's `StepComplete`.
//! - Float64 / Int32 / Boolean / String are the instance's Real / Integer / Boolean /
//!   String; the other types have no variable, so any value reference is an error.
//! - The independent variable `time` has value reference `vars.len()` (the first one after
//!   the table): it is read here from the instance's time and can never be set.
//! - The instance's messages name FMI 2.0 functions; [`fmi3_wording`] renames them before
//!   they reach the FMI 3.0 logger.
//!
//! As in `ffi`, every `unsafe` block covers one raw access and says in its `// SAFETY:`
//! comment which rule makes it sound; what the importer must guarantee is the `# Safety`
//! section of each `pub unsafe fn`. Section numbers (§) are those of the FMI 3.0 standard.
#![allow(non_camel_case_types, non_upper_case_globals)]
#![deny(clippy::undocumented_unsafe_blocks, clippy::multiple_unsafe_ops_per_block)]

use std::ffi::{c_char, c_int, c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::ffi::{
    forget_dead_prototypes, instantiate_shared, opt_str, panic_message, slice, slice_mut, to_cstring,
};
use crate::instance::{Instance, Snapshot, Status};
use crate::variables::{Dependencies, VarType};
use crate::Causality;
use crate::Model;

#[cfg(test)]
mod tests;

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
/// non-zero byte is true), never as Rust `bool`, whose other bit patterns are undefined.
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

/// `fmi3LogMessageCallback`: not variadic, and without an instance name (§2.3.1).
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

/// What an `fmi3Instance` points to.
struct Component3<M: Model> {
    magic: u64,
    inst: Instance<M>,
    logger: Option<fmi3LogMessageCallback>,
    env: fmi3InstanceEnvironment,
    /// The value reference of the independent variable `time`.
    time_vr: fmi3ValueReference,
    /// Keeps the strings of the last `fmi3GetString` alive until the next call.
    strings: Vec<CString>,
    string_scratch: Vec<String>,
    /// Live FMU states; a handle from the host is only compared with these addresses.
    states: Vec<Box<Snapshot<M>>>,
}

fn handle<M>(s: &Snapshot<M>) -> fmi3FMUState {
    (s as *const Snapshot<M>).cast_mut().cast()
}

/// The FMI 2.0 names in the instance's messages, in FMI 3.0 terms. Longer names first, so
/// that a prefix never shadows a longer match.
const WORDING: &[(&str, &str)] = &[
    ("fmi2SetupExperiment", "fmi3EnterInitializationMode"),
    ("fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"),
    ("fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"),
    ("fmi2GetReal", "fmi3GetFloat64"),
    ("fmi2SetReal", "fmi3SetFloat64"),
    ("fmi2GetInteger", "fmi3GetInt32"),
    ("fmi2SetInteger", "fmi3SetInt32"),
    ("FMUstate", "FMUState"),
    ("is a Real,", "is a Float64,"),
    ("is a Integer,", "is an Int32,"),
    ("not a Real", "not a Float64"),
    ("not a Integer", "not an Int32"),
    ("fmi2", "fmi3"),
];

/// `msg` with the FMI 2.0 function, flag and type names of the shared instance replaced by
/// their FMI 3.0 counterparts.
pub(crate) fn fmi3_wording(msg: &str) -> String {
    if !msg.contains("fmi2")
        && !msg.contains("FMUstate")
        && !msg.contains(" a Real")
        && !msg.contains(" a Integer")
    {
        return msg.to_owned();
    }
    let mut s = msg.to_owned();
    for (from, to) in WORDING {
        if s.contains(from) {
            s = s.replace(from, to);
        }
    }
    s
}

/// Passes one message to the host's logger, if there is one.
///
/// # Safety
/// `logger` and `env` are the `logMessage` and `instanceEnvironment` the importer passed to
/// `fmi3InstantiateCoSimulation`, which must stay callable while the instance lives (§2.3.1).
unsafe fn emit3(
    logger: Option<fmi3LogMessageCallback>,
    env: fmi3InstanceEnvironment,
    status: Status,
    category: &str,
    message: &str,
) {
    if let Some(log) = logger {
        let cat = to_cstring(category);
        let msg = to_cstring(&fmi3_wording(message));
        // SAFETY: `log` is the importer's callback (this function's contract); both strings
        // are NUL-terminated and outlive the call. FMI 3.0's logger takes the message as
        // is, not as a format.
        unsafe { log(env, status as c_int, cat.as_ptr(), msg.as_ptr()) };
    }
}

impl<M: Model> Component3<M> {
    #[inline]
    fn flush_log(&mut self) {
        if self.inst.log_is_empty() {
            return;
        }
        self.flush_queued_log();
    }

    #[cold]
    #[inline(never)]
    fn flush_queued_log(&mut self) {
        for m in self.inst.drain_log() {
            // SAFETY: `logger` and `env` were copied from the importer's arguments in
            // `instantiate_co_simulation`, the only place a `Component3` is made.
            unsafe { emit3(self.logger, self.env, m.status, m.category, &m.message) };
        }
    }

    fn live_state(&self, s: fmi3FMUState) -> Option<usize> {
        self.states.iter().position(|b| handle(b) == s)
    }

    /// The FMI 3.0 type name of value reference `vr`, or `None` when there is no such one.
    fn type_of(&self, vr: fmi3ValueReference) -> Option<(&str, &'static str)> {
        if vr == self.time_vr {
            return Some(("time", "Float64"));
        }
        let v = self.inst.desc().vars.get(vr as usize)?;
        Some((v.name.as_str(), fmi3_type_name(v.ty)))
    }
}

/// The FMI 3.0 element of a variable of base type `ty` (docs/fmi-notes.md#fmi-30).
pub fn fmi3_type_name(ty: VarType) -> &'static str {
    match ty {
        VarType::Real => "Float64",
        VarType::Integer | VarType::Enumeration => "Int32",
        VarType::Boolean => "Boolean",
        VarType::String => "String",
    }
}

/// The component behind `c`, or `None` when `c` is NULL or does not carry the magic.
///
/// # Safety
/// `c` is NULL or an `fmi3Instance` that `instantiate_co_simulation::<M>` returned and that
/// has not been freed, and no other call on the same instance runs meanwhile (§2.2.2:
/// the functions of one instance need not be thread-safe).
unsafe fn component3<'a, M: Model>(c: fmi3Instance) -> Option<&'a mut Component3<M>> {
    let p = c.cast::<Component3<M>>();
    if p.is_null() {
        return None;
    }
    // SAFETY: `p` is not NULL (checked above), so by this function's contract it points to
    // a live `Component3<M>`; the magic catches common misuse (an FMI 2.0 component).
    if unsafe { (*p).magic } != MAGIC3 {
        return None;
    }
    // SAFETY: as above; calls on one instance are serialised (this function's contract).
    Some(unsafe { &mut *p })
}

/// Runs `f` on the component (an error for a NULL or foreign instance), catching panics
/// and flushing the log.
fn with3<M: Model>(
    comp: Option<&mut Component3<M>>,
    func: &str,
    f: impl FnOnce(&mut Component3<M>) -> Status,
) -> fmi3Status {
    let Some(comp) = comp else {
        return fmi3Error;
    };
    let st = match catch_unwind(AssertUnwindSafe(|| f(comp))) {
        Ok(s) => s,
        Err(p) => comp.inst.fatal(func, panic_message(p)),
    };
    comp.flush_log();
    st as fmi3Status
}

/// `nValues` must equal `nValueReferences`: every variable here is a scalar.
fn check_counts<M: Model>(comp: &mut Component3<M>, func: &str, nvr: usize, nv: usize) -> Result<(), Status> {
    if nvr == nv {
        return Ok(());
    }
    let msg = format!(
        "nValues = {nv} but nValueReferences = {nvr}: every variable of this FMU is a scalar, so they must be equal"
    );
    Err(comp.inst.fail(func, msg))
}

pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

/// `fmi3InstantiateCoSimulation`: a new instance of `M`, or NULL (after logging why) for a
/// NULL instance name, a wrong instantiation token, event mode requested, or a model that
/// refuses to instantiate. `resourcePath` is a native path (§2.3.1), NULL or empty for none.
///
/// # Safety
/// `instance_name`, `token` and `resource_path` are NULL or NUL-terminated strings;
/// `log_message` (if any) can be called with `env` until the instance is freed (§2.3.1).
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Model + Send>(
    instance_name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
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
    let result = catch_unwind(AssertUnwindSafe(|| -> Result<Box<Component3<M>>, String> {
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
        let resources = match unsafe { opt_str(resource_path) } {
            Some(p) if !p.is_empty() => Some(std::path::PathBuf::from(p)),
            _ => None,
        };
        let (model, st, desc) = instantiate_shared::<M>(resources.as_deref())?;
        // SAFETY: `instantiationToken` is NULL or an fmi3String (this function's contract).
        let given = unsafe { opt_str(token) }.unwrap_or_default();
        if given != desc.guid {
            return Err(format!(
                "instantiationToken {given:?} does not match this binary's {:?}: the modelDescription.xml and the binary come from different builds",
                desc.guid
            ));
        }
        let time_vr = fmi3ValueReference::try_from(desc.vars.len()).map_err(|_| "too many variables")?;
        let inst = Instance::new(model, st, desc, logging_on);
        Ok(Box::new(Component3 {
            magic: MAGIC3,
            inst,
            logger: log_message,
            env,
            time_vr,
            strings: Vec::new(),
            string_scratch: Vec::new(),
            states: Vec::new(),
        }))
    }));
    let err = match result {
        Ok(Ok(comp)) => return Box::into_raw(comp).cast(),
        Ok(Err(e)) => e,
        Err(p) => panic_message(p),
    };
    // SAFETY: `log_message` and `env` are the importer's (this function's contract).
    unsafe {
        emit3(
            log_message,
            env,
            Status::Error,
            "logStatusError",
            &format!("{F}: {err}"),
        )
    };
    std::ptr::null_mut()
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
    unsafe { emit3(log_message, env, Status::Error, "logStatusError", &msg) };
    std::ptr::null_mut()
}

/// `fmi3FreeInstance`: frees the instance and its FMU states; NULL and foreign instances
/// are ignored.
///
/// # Safety
/// `c` is NULL or an instance of `M` that has not been freed and is not used after this
/// call (§2.3.1).
pub unsafe fn free_instance<M: Model>(c: fmi3Instance) {
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let Some(comp) = (unsafe { component3::<M>(c) }) else {
        return;
    };
    comp.magic = 0;
    let (logger, env) = (comp.logger, comp.env);
    // SAFETY: `component3` found the magic, so `c` came from `Box::into_raw` in
    // `instantiate_co_simulation`; it is freed once (this function's contract) and the
    // reference above is not used again.
    let comp = unsafe { Box::from_raw(c.cast::<Component3<M>>()) };
    let dropped = catch_unwind(AssertUnwindSafe(|| drop(comp)));
    forget_dead_prototypes();
    if let Err(p) = dropped {
        let msg = format!("fmi3FreeInstance: {}", panic_message(p));
        // SAFETY: the importer's logger, valid during fmi3FreeInstance (§2.3.1).
        unsafe { emit3(logger, env, Status::Fatal, "logStatusFatal", &msg) };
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
    const F: &str = "fmi3SetDebugLogging";
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, F, |comp| {
        // SAFETY: `categories[]` holds `nCategories` entries (this function's contract).
        let Some(cats) = (unsafe { slice(categories, n) }) else {
            return comp.inst.fail(F, "categories is NULL with nCategories > 0");
        };
        let mut names = Vec::with_capacity(n);
        for p in cats {
            // SAFETY: each category is NULL or an fmi3String (this function's contract).
            match unsafe { opt_str(*p) } {
                Some(s) => names.push(s),
                None => return comp.inst.fail(F, "a category is NULL"),
            }
        }
        comp.inst.set_debug_logging(logging_on, &names)
    })
}

/// `fmi3EnterInitializationMode`: the experiment (tolerance, start, stop) and the entry
/// into initialization mode in one call.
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
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, "fmi3EnterInitializationMode", |comp| {
        let st = comp.inst.setup_experiment(
            tolerance_defined.then_some(tolerance),
            start,
            stop_defined.then_some(stop),
        );
        if st >= Status::Error {
            return st;
        }
        comp.inst.enter_initialization_mode().max(st)
    })
}

/// `fmi3ExitInitializationMode`: to Step Mode (this FMU has no event mode).
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile.
pub unsafe fn exit_initialization_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, "fmi3ExitInitializationMode", |comp| {
        comp.inst.exit_initialization_mode()
    })
}

/// `fmi3Terminate`.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile.
pub unsafe fn terminate<M: Model>(c: fmi3Instance) -> fmi3Status {
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, "fmi3Terminate", |comp| comp.inst.terminate())
}

/// `fmi3Reset`.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile.
pub unsafe fn reset<M: Model>(c: fmi3Instance) -> fmi3Status {
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, "fmi3Reset", |comp| comp.inst.reset())
}

/// The `valueReferences[]` and `values[]` of a getter, or an error (logged) when the
/// counts differ or an array is NULL while not empty.
///
/// # Safety
/// `vr` is NULL or holds `nvr` value references, and `value` is NULL or has room for `nv`
/// values that nothing else accesses during `'a` (§2.2.6.2).
unsafe fn get_args3<'a, M: Model, T>(
    comp: &mut Component3<M>,
    func: &str,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut T,
    nv: usize,
) -> Result<(&'a [fmi3ValueReference], &'a mut [T]), Status> {
    check_counts(comp, func, nvr, nv)?;
    // SAFETY: `vr[]` holds `nvr` value references (this function's contract).
    let vrs = unsafe { slice(vr, nvr) };
    // SAFETY: `values[]` has room for `nv == nvr` values (this function's contract).
    let out = unsafe { slice_mut(value, nv) };
    match (vrs, out) {
        (Some(v), Some(o)) => Ok((v, o)),
        _ => Err(comp.inst.fail(
            func,
            "valueReferences or values is NULL with nValueReferences > 0",
        )),
    }
}

/// The `valueReferences[]` and `values[]` of a setter, or an error (logged) when the
/// counts differ or an array is NULL while not empty.
///
/// # Safety
/// `vr` is NULL or holds `nvr` value references, and `value` is NULL or holds `nv`
/// values, both unchanged during `'a` (§2.2.6.2).
unsafe fn set_args3<'a, M: Model, T>(
    comp: &mut Component3<M>,
    func: &str,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const T,
    nv: usize,
) -> Result<(&'a [fmi3ValueReference], &'a [T]), Status> {
    check_counts(comp, func, nvr, nv)?;
    // SAFETY: `vr[]` holds `nvr` value references (this function's contract).
    let vrs = unsafe { slice(vr, nvr) };
    // SAFETY: `values[]` holds `nv == nvr` values (this function's contract).
    let vals = unsafe { slice(value, nv) };
    match (vrs, vals) {
        (Some(v), Some(x)) => Ok((v, x)),
        _ => Err(comp.inst.fail(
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
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, F, |comp| {
        // SAFETY: the arrays hold `nvr` and `nv` elements (this function's contract).
        let (vrs, out) = match unsafe { get_args3(comp, F, vr, nvr, value, nv) } {
            Ok(a) => a,
            Err(s) => return s,
        };
        let tvr = comp.time_vr;
        if !vrs.contains(&tvr) {
            return comp.inst.get_real(vrs, out);
        }
        let others: Vec<u32> = vrs.iter().copied().filter(|v| *v != tvr).collect();
        let mut tmp = vec![0.0; others.len()];
        let st = comp.inst.get_real(&others, &mut tmp);
        if st < Status::Error {
            let t = comp.inst.last_successful_time();
            let mut rest = tmp.into_iter();
            for (o, v) in out.iter_mut().zip(vrs) {
                *o = if *v == tvr {
                    t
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
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, F, |comp| {
        // SAFETY: the arrays hold `nvr` and `nv` elements (this function's contract).
        match unsafe { get_args3(comp, F, vr, nvr, value, nv) } {
            Ok((vrs, out)) => comp.inst.get_integer(vrs, out),
            Err(s) => s,
        }
    })
}

/// `fmi3GetBoolean`.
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
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, F, |comp| {
        // SAFETY: the arrays hold `nvr` and `nv` elements (this function's contract); a C
        // `bool` is one byte, written here as the byte 0 or 1 (the importer's memory may
        // hold any bit pattern before, which a `&mut [bool]` must not see).
        let (vrs, out) = match unsafe { get_args3(comp, F, vr, nvr, value.cast::<u8>(), nv) } {
            Ok(a) => a,
            Err(s) => return s,
        };
        let mut tmp = vec![false; vrs.len()];
        let st = comp.inst.get_boolean(vrs, &mut tmp);
        if st < Status::Error {
            for (o, x) in out.iter_mut().zip(tmp) {
                *o = u8::from(x);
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
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, F, |comp| {
        // SAFETY: the arrays hold `nvr` and `nv` elements (this function's contract).
        let (vrs, out) = match unsafe { get_args3(comp, F, vr, nvr, value, nv) } {
            Ok(a) => a,
            Err(s) => return s,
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
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, F, |comp| {
        // SAFETY: the arrays hold `nvr` and `nv` elements (this function's contract).
        let (vrs, vals) = match unsafe { set_args3(comp, F, vr, nvr, value, nv) } {
            Ok(a) => a,
            Err(s) => return s,
        };
        if vrs.contains(&comp.time_vr) {
            let msg = format!(
                "value reference {} is the independent variable time, which cannot be set",
                comp.time_vr
            );
            return comp.inst.fail(F, msg);
        }
        comp.inst.set_real(vrs, vals)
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
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, F, |comp| {
        // SAFETY: the arrays hold `nvr` and `nv` elements (this function's contract).
        match unsafe { set_args3(comp, F, vr, nvr, value, nv) } {
            Ok((vrs, vals)) => comp.inst.set_integer(vrs, vals),
            Err(s) => s,
        }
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
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, F, |comp| {
        // SAFETY: the arrays hold `nvr` and `nv` elements (this function's contract); a C
        // `bool` is one byte, read here as `u8` so that any bit pattern is defined.
        match unsafe { set_args3(comp, F, vr, nvr, value.cast::<u8>(), nv) } {
            Ok((vrs, vals)) => {
                let vals: Vec<bool> = vals.iter().map(|b| *b != 0).collect();
                comp.inst.set_boolean(vrs, &vals)
            }
            Err(s) => s,
        }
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
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, F, |comp| {
        // SAFETY: the arrays hold `nvr` and `nv` elements (this function's contract).
        let (vrs, vals) = match unsafe { set_args3(comp, F, vr, nvr, value, nv) } {
            Ok(a) => a,
            Err(s) => return s,
        };
        let mut strs = Vec::with_capacity(nv);
        for p in vals {
            // SAFETY: each value is NULL or an fmi3String (this function's contract).
            match unsafe { opt_str(*p) } {
                Some(s) => strs.push(s),
                None => return comp.inst.fail(F, "a string value is NULL"),
            }
        }
        comp.inst.set_string(vrs, &strs)
    })
}

/// Getters and setters of a type no variable of this FMU has (Float32, the integer types
/// other than Int32, Binary, Clock): `fmi3OK` for an empty call in a state that allows
/// values to be accessed, else `fmi3Error` naming the value reference's real type.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; `vr` is NULL or
/// holds `nvr` value references.
pub unsafe fn no_variable_of_type<M: Model>(
    c: fmi3Instance,
    func: &str,
    ty: &str,
    vr: *const fmi3ValueReference,
    nvr: usize,
    nv: Option<usize>,
) -> fmi3Status {
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, func, |comp| {
        if let Some(nv) = nv {
            if let Err(s) = check_counts(comp, func, nvr, nv) {
                return s;
            }
        }
        // SAFETY: `vr[]` holds `nvr` value references (this function's contract).
        let Some(vrs) = (unsafe { slice(vr, nvr) }) else {
            return comp
                .inst
                .fail(func, "valueReferences is NULL with nValueReferences > 0");
        };
        if let Err(s) = comp.inst.check_state_call(func) {
            return s;
        }
        let Some(first) = vrs.first() else {
            return Status::Ok;
        };
        let msg = match comp.type_of(*first) {
            Some((name, real)) => format!(
                "value reference {first} ({name}) is a {real}, not a {ty}: this FMU has no {ty} variable"
            ),
            None => format!(
                "unknown value reference {first} (the model has {} variables and time = {}); this FMU has no {ty} variable",
                comp.inst.desc().vars.len(),
                comp.time_vr
            ),
        };
        comp.inst.fail(func, msg)
    })
}

/// For functions this FMU does not provide (Model Exchange, Scheduled Execution, event
/// mode, clocks, derivatives, configuration mode): `fmi3Error` with a logged message
/// naming the function and the capability flag that says so.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile.
pub unsafe fn unsupported<M: Model>(c: fmi3Instance, func: &str, why: &str) -> fmi3Status {
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, func, |comp| {
        comp.inst.fail(func, format!("not supported: {why}"))
    })
}

/// The inputs output `vr` depends on, as value references; `None` when `vr` is no
/// variable. A non-output depends on nothing it could be told about here.
fn dependencies_of<M: Model>(comp: &Component3<M>, vr: fmi3ValueReference) -> Option<Vec<u32>> {
    if vr == comp.time_vr {
        return Some(Vec::new());
    }
    let vars = comp.inst.desc().vars.vars();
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
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; `n` is NULL or
/// points to a writable `size_t`.
pub unsafe fn get_number_of_variable_dependencies<M: Model>(
    c: fmi3Instance,
    vr: fmi3ValueReference,
    n: *mut usize,
) -> fmi3Status {
    const F: &str = "fmi3GetNumberOfVariableDependencies";
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, F, |comp| {
        if let Err(s) = comp.inst.check_state_call(F) {
            return s;
        }
        let Some(deps) = dependencies_of(comp, vr) else {
            return comp.inst.fail(F, format!("unknown value reference {vr}"));
        };
        if n.is_null() {
            return comp.inst.fail(F, "nDependencies is NULL");
        }
        // SAFETY: `n` is not NULL (checked above) and points to a size_t (contract).
        unsafe { *n = deps.len() };
        Status::Ok
    })
}

/// `fmi3GetVariableDependencies`: element indices 0 (scalars), kind `fmi3Dependent`.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; each array is
/// NULL or has room for `n` elements.
pub unsafe fn get_variable_dependencies<M: Model>(
    c: fmi3Instance,
    vr: fmi3ValueReference,
    element_of_dependent: *mut usize,
    independents: *mut fmi3ValueReference,
    element_of_independents: *mut usize,
    kinds: *mut fmi3DependencyKind,
    n: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetVariableDependencies";
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, F, |comp| {
        if let Err(s) = comp.inst.check_state_call(F) {
            return s;
        }
        let Some(deps) = dependencies_of(comp, vr) else {
            return comp.inst.fail(F, format!("unknown value reference {vr}"));
        };
        if deps.len() != n {
            let msg = format!(
                "nDependencies = {n}, but value reference {vr} has {} dependencies",
                deps.len()
            );
            return comp.inst.fail(F, msg);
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
            return comp
                .inst
                .fail(F, "an output array is NULL with nDependencies > 0");
        };
        for (i, dep) in deps.iter().enumerate() {
            a[i] = 0;
            b[i] = *dep;
            d[i] = 0;
            k[i] = fmi3Dependent;
        }
        Status::Ok
    })
}

/// `fmi3GetFMUState`: a new state when `*state` is NULL, else overwrites that state.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; `state` is NULL
/// or points to a readable and writable `fmi3FMUState`.
pub unsafe fn get_fmu_state<M: Model>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    const F: &str = "fmi3GetFMUState";
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, F, |comp| {
        if let Err(s) = comp.inst.check_state_call(F) {
            return s;
        }
        if state.is_null() {
            return comp.inst.fail(F, "FMUState is NULL");
        }
        let snap = match comp.inst.snapshot() {
            Ok(s) => s,
            Err(e) => return comp.inst.fail(F, e),
        };
        // SAFETY: `state` is not NULL (checked above) and points to the importer's
        // fmi3FMUState (this function's contract).
        let existing = unsafe { *state };
        if existing.is_null() {
            let b = Box::new(snap);
            let h = handle(&b);
            comp.states.push(b);
            // SAFETY: as for the read above.
            unsafe { *state = h };
        } else if let Some(i) = comp.live_state(existing) {
            *comp.states[i] = snap;
        } else {
            return comp
                .inst
                .fail(F, "*FMUState is neither NULL nor a state of this instance");
        }
        Status::Ok
    })
}

/// `fmi3SetFMUState`.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile (`state` is only
/// compared with the instance's live states).
pub unsafe fn set_fmu_state<M: Model>(c: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
    const F: &str = "fmi3SetFMUState";
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, F, |comp| {
        if let Err(s) = comp.inst.check_state_call(F) {
            return s;
        }
        let Some(i) = comp.live_state(state) else {
            return comp.inst.fail(F, "FMUState is not a live state of this instance");
        };
        comp.inst.restore(&comp.states[i])
    })
}

/// `fmi3FreeFMUState`: frees `*state` and sets it to NULL; NULL is accepted.
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; `state` is NULL
/// or points to a readable and writable `fmi3FMUState`.
pub unsafe fn free_fmu_state<M: Model>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    const F: &str = "fmi3FreeFMUState";
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, F, |comp| {
        if state.is_null() {
            return Status::Ok;
        }
        // SAFETY: `state` is not NULL (checked above) and points to the importer's
        // fmi3FMUState (this function's contract).
        let s = unsafe { *state };
        if s.is_null() {
            return Status::Ok;
        }
        let Some(i) = comp.live_state(s) else {
            return comp.inst.fail(F, "FMUState is not a live state of this instance");
        };
        drop(comp.states.swap_remove(i));
        // SAFETY: as for the read above.
        unsafe { *state = std::ptr::null_mut() };
        Status::Ok
    })
}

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
    const F: &str = "fmi3SerializedFMUStateSize";
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, F, |comp| {
        let (false, Some(i)) = (size.is_null(), comp.live_state(state)) else {
            return comp
                .inst
                .fail(F, "size is NULL or FMUState is not a live state of this instance");
        };
        match comp.inst.serialize(&comp.states[i]) {
            Ok(b) => {
                // SAFETY: `size` is not NULL (checked above) and points to a writable
                // size_t (this function's contract).
                unsafe { *size = b.len() };
                Status::Ok
            }
            Err(e) => comp.inst.fail(F, e),
        }
    })
}

/// `fmi3SerializeFMUState`.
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
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, F, |comp| {
        let Some(i) = comp.live_state(state) else {
            return comp.inst.fail(F, "FMUState is not a live state of this instance");
        };
        let bytes = match comp.inst.serialize(&comp.states[i]) {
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
        // SAFETY: `buf` has room for `size >= bytes.len()` bytes (this function's
        // contract and the check above); NULL gives None.
        let Some(out) = (unsafe { slice_mut(buf, bytes.len()) }) else {
            return comp.inst.fail(F, "serializedState is NULL");
        };
        out.copy_from_slice(&bytes);
        Status::Ok
    })
}

/// `fmi3DeserializeFMUState`: a new state when `*state` is not one of the instance's live
/// states, else overwrites that state.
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
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    with3(comp, F, |comp| {
        if let Err(s) = comp.inst.check_state_call(F) {
            return s;
        }
        // SAFETY: `buf` holds `size` bytes (this function's contract); NULL gives None.
        let bytes = unsafe { slice(buf, size) };
        let (Some(bytes), false) = (bytes, state.is_null()) else {
            return comp.inst.fail(F, "serializedState or FMUState is NULL");
        };
        let snap = match comp.inst.deserialize(bytes) {
            Ok(s) => s,
            Err(e) => return comp.inst.fail(F, e),
        };
        // SAFETY: `state` is not NULL (checked above) and points to the importer's
        // fmi3FMUState (this function's contract).
        let existing = unsafe { *state };
        if let Some(i) = comp.live_state(existing) {
            *comp.states[i] = snap;
        } else {
            let b = Box::new(snap);
            let h = handle(&b);
            comp.states.push(b);
            // SAFETY: as for the read above.
            unsafe { *state = h };
        }
        Status::Ok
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

/// `fmi3DoStep`: one communication step. The four outputs are written on every return,
/// whatever the status: no event handling is ever needed, the FMU never asks to terminate
/// and never returns early, and `lastSuccessfulTime` is the time the instance reached
/// (`t + h` after a successful step, the unchanged time after a refused one).
///
/// # Safety
/// `c` is NULL or a live instance of `M` used by no other call meanwhile; each output
/// pointer is NULL or points to a writable value of its type (§4.2.1).
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: fmi3Instance,
    t: f64,
    h: f64,
    _no_set_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    const F: &str = "fmi3DoStep";
    // SAFETY: `c` is NULL or a live instance of `M` (this function's contract).
    let comp = unsafe { component3::<M>(c) };
    let Some(comp) = comp else {
        // No instance: the flags are still defined for the caller.
        // SAFETY: each pointer is NULL or writable (this function's contract).
        unsafe {
            put(event_handling_needed, false);
        }
        // SAFETY: as above.
        unsafe {
            put(terminate_simulation, false);
        }
        // SAFETY: as above.
        unsafe {
            put(early_return, false);
        }
        return fmi3Error;
    };
    with3(Some(comp), F, |comp| {
        let st = comp.inst.do_step(t, h);
        let reached = comp.inst.last_successful_time();
        // SAFETY: each pointer is NULL or writable (this function's contract).
        let a = unsafe { put(event_handling_needed, false) };
        // SAFETY: as above.
        let b = unsafe { put(terminate_simulation, false) };
        // SAFETY: as above.
        let e = unsafe { put(early_return, false) };
        // SAFETY: as above.
        let l = unsafe { put(last_successful_time, reached) };
        if !(a && b && e && l) {
            return comp.inst.fail(
                F,
                "eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime is NULL",
            );
        }
        st
    })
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
            /// The contract of `fmi2_slave::ffi3::set_debug_logging`, which this forwards to.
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
            /// The contract of `fmi2_slave::ffi3::instantiate_refused`.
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
            /// The contract of `fmi2_slave::ffi3::instantiate_co_simulation`.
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
            /// The contract of `fmi2_slave::ffi3::instantiate_refused`.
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
            /// The contract of `fmi2_slave::ffi3::free_instance`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { free_instance::<M>(c) }
            }
            /// # Safety
            /// The contract of `fmi2_slave::ffi3::enter_initialization_mode`.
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
            /// The contract of `fmi2_slave::ffi3::exit_initialization_mode`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { exit_initialization_mode::<M>(c) }
            }
            /// # Safety
            /// The contract of `fmi2_slave::ffi3::terminate`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3Terminate(c: fmi3Instance) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { terminate::<M>(c) }
            }
            /// # Safety
            /// The contract of `fmi2_slave::ffi3::reset`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3Reset(c: fmi3Instance) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { reset::<M>(c) }
            }
            /// # Safety
            /// The contract of `fmi2_slave::ffi3::get_float64`.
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
            /// The contract of `fmi2_slave::ffi3::get_int32`.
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
            /// The contract of `fmi2_slave::ffi3::get_boolean`.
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
            /// The contract of `fmi2_slave::ffi3::get_string`.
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
            /// The contract of `fmi2_slave::ffi3::set_float64`.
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
            /// The contract of `fmi2_slave::ffi3::set_int32`.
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
            /// The contract of `fmi2_slave::ffi3::set_boolean`.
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
            /// The contract of `fmi2_slave::ffi3::set_string`.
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
            /// The contract of `fmi2_slave::ffi3::no_variable_of_type`.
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
                unsafe { no_variable_of_type::<M>(c, "fmi3GetBinary", "Binary", vr, nvr, Some(nv)) }
            }
            /// # Safety
            /// The contract of `fmi2_slave::ffi3::no_variable_of_type`.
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
                unsafe { no_variable_of_type::<M>(c, "fmi3SetBinary", "Binary", vr, nvr, Some(nv)) }
            }
            /// # Safety
            /// The contract of `fmi2_slave::ffi3::no_variable_of_type`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetClock(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _v: *mut fmi3Clock,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { no_variable_of_type::<M>(c, "fmi3GetClock", "Clock", vr, nvr, None) }
            }
            /// # Safety
            /// The contract of `fmi2_slave::ffi3::no_variable_of_type`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetClock(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                _v: *const fmi3Clock,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { no_variable_of_type::<M>(c, "fmi3SetClock", "Clock", vr, nvr, None) }
            }
            /// # Safety
            /// The contract of `fmi2_slave::ffi3::get_number_of_variable_dependencies`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
                c: fmi3Instance,
                vr: fmi3ValueReference,
                n: *mut usize,
            ) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { get_number_of_variable_dependencies::<M>(c, vr, n) }
            }
            /// # Safety
            /// The contract of `fmi2_slave::ffi3::get_variable_dependencies`.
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
                unsafe { get_variable_dependencies::<M>(c, vr, elem_dep, indep, elem_indep, kinds, n) }
            }
            /// # Safety
            /// The contract of `fmi2_slave::ffi3::get_fmu_state`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { get_fmu_state::<M>(c, s) }
            }
            /// # Safety
            /// The contract of `fmi2_slave::ffi3::set_fmu_state`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFMUState(c: fmi3Instance, s: fmi3FMUState) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { set_fmu_state::<M>(c, s) }
            }
            /// # Safety
            /// The contract of `fmi2_slave::ffi3::free_fmu_state`.
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
                // SAFETY: the importer's arguments, unchanged (the callee's contract).
                unsafe { free_fmu_state::<M>(c, s) }
            }
            /// # Safety
            /// The contract of `fmi2_slave::ffi3::serialized_fmu_state_size`.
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
            /// The contract of `fmi2_slave::ffi3::serialize_fmu_state`.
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
            /// The contract of `fmi2_slave::ffi3::deserialize_fmu_state`.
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
            /// The contract of `fmi2_slave::ffi3::do_step`.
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
                (_a: *mut fmi3Boolean, _b: *mut fmi3Boolean, _c: *mut fmi3Boolean, _d: *mut fmi3Boolean, _e: *mut fmi3Boolean, _f: *mut fmi3Float64)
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
                (_vr: *const fmi3ValueReference, _n: usize, _c: *mut fmi3UInt64, _r: *mut fmi3UInt64, _q: *mut fmi3IntervalQualifier)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3GetShiftDecimal, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _s: *mut fmi3Float64)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3GetShiftFraction, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _c: *mut fmi3UInt64, _r: *mut fmi3UInt64)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3SetIntervalDecimal, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _i: *const fmi3Float64)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3SetIntervalFraction, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _c: *const fmi3UInt64, _r: *const fmi3UInt64)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3SetShiftDecimal, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _s: *const fmi3Float64)
            );
            $crate::__fmi3_unsupported!(
                M, fmi3SetShiftFraction, CLOCKS,
                (_vr: *const fmi3ValueReference, _n: usize, _c: *const fmi3UInt64, _r: *const fmi3UInt64)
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
        /// The contract of `fmi2_slave::ffi3::unsupported`: `c` is NULL or a live instance.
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
        /// The contract of `fmi2_slave::ffi3::no_variable_of_type`.
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: $crate::ffi3::fmi3Instance,
            vr: *const $crate::ffi3::fmi3ValueReference,
            nvr: usize,
            _v: *mut $t,
            nv: usize,
        ) -> $crate::ffi3::fmi3Status {
            // SAFETY: the importer's arguments, unchanged (the callee's contract).
            unsafe { $crate::ffi3::no_variable_of_type::<$m>(c, stringify!($name), $ty, vr, nvr, Some(nv)) }
        }
    };
    ($m:ty, set, $name:ident, $ty:expr, $t:ty) => {
        /// # Safety
        /// The contract of `fmi2_slave::ffi3::no_variable_of_type`.
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: $crate::ffi3::fmi3Instance,
            vr: *const $crate::ffi3::fmi3ValueReference,
            nvr: usize,
            _v: *const $t,
            nv: usize,
        ) -> $crate::ffi3::fmi3Status {
            // SAFETY: the importer's arguments, unchanged (the callee's contract).
            unsafe { $crate::ffi3::no_variable_of_type::<$m>(c, stringify!($name), $ty, vr, nvr, Some(nv)) }
        }
    };
}
