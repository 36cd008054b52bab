//! [`Fmu3Instance`]: a co-simulation instance of an FMI 3.0 FMU, through the `fmi` crate's
//! FMI 3.0 binding of the library ([`Fmi3Binding`]: the raw functions) but with the
//! orchestrator's own logger and its own calls (the `fmi` crate's FMI 3.0 instance needs its
//! `Fmi3Import`, whose strict parse of modelDescription.xml the orchestrator does not use,
//! and logs through a callback of its own; see docs/decisions.md).
//!
//! The calls take the value references of the description's view (`super::v3`) and make
//! one fmi3Get/Set call per FMI 3.0 base type with whole arrays (FMI 3.0 §2.2.6.2: the
//! values of an array variable are passed together, in row-major order). It never panics
//! on what the FMU returns: a status outside `fmi3Status` is an fmi3Fatal that says so, a
//! function the binary lacks an fmi3Error, a NULL string an fmi3Error.

use std::collections::HashMap;
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Arc;

use fmi::fmi2::{Fmi2Error, Fmi2Res};
use fmi::fmi3::binding::{self as b, Fmi3Binding};
use fmi3_model::VarType as T3;

use super::callbacks::{c_bytes, sanitise};
use super::capture::record_fmu_error;
use super::v3::Element;

/// The outcome of a call, in the terms the master uses for both versions.
pub type Status = Result<Fmi2Res, Fmi2Error>;

/// Longest message or string read from the FMU.
const MAX_TEXT: usize = 64 << 20;

/// The `logMessage` callback of FMI 3.0 (§2.3.1): not variadic, the message is formatted.
/// `env` is the instance's name (a NUL-terminated string the instance owns).
unsafe extern "C" fn log_message(
    env: *mut c_void,
    status: b::fmi3Status,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: `env` is the CString the instance passed as its environment, alive until
        // after fmi3FreeInstance (or NULL if an FMU passes something else: then unnamed).
        let name = match unsafe { c_bytes(env.cast_const().cast::<c_char>(), 4096) } {
            Some((n, _)) => sanitise(n, false),
            None => "(FMI 3.0 instance)".to_owned(),
        };
        // SAFETY: FMI 3.0 requires a NUL-terminated message (NULL is taken as empty).
        let text = match unsafe { c_bytes(message, MAX_TEXT) } {
            Some((t, cut)) => sanitise(t, cut),
            None => "(the FMU logged a NULL message)".to_owned(),
        };
        // SAFETY: as the message.
        let category = unsafe { c_bytes(category, 4096) }.map(|(c, _)| sanitise(c, false));
        let level = match status {
            b::fmi3Status_fmi3OK => log::Level::Info,
            b::fmi3Status_fmi3Warning => log::Level::Warn,
            b::fmi3Status_fmi3Discard => log::Level::Trace,
            _ => log::Level::Error,
        };
        let text = match category {
            Some(c) if !c.is_empty() && level != log::Level::Error => format!("[{c}] {text}"),
            _ => text,
        };
        log::logger().log(
            &log::Record::builder()
                .args(format_args!("{text}"))
                .level(level)
                .module_path(Some("logger"))
                .target(&name)
                .build(),
        );
    });
}

pub struct Fmu3Instance {
    name: String,
    binding: Fmi3Binding,
    instance: b::fmi3Instance,
    /// The instance's name, passed as its instanceEnvironment (the logger reads it).
    _env: Box<CString>,
    elements: Arc<HashMap<u32, Element>>,
    /// Why the FMU ended the simulation (fmi3DoStep said terminateSimulation).
    ended: Option<String>,
    /// Per numeric array variable with start values for all its elements: the values last
    /// written (first the start values), for writing some of its elements.
    shadow: HashMap<u32, Vec<f64>>,
    /// The layouts of the last calls: a master gets and sets the same references at every
    /// step, and a layout costs a hash lookup per reference to build.
    layouts: Vec<Arc<Layout>>,
}

/// How many layouts an instance keeps (a master uses one or two per direction).
const LAYOUTS_KEPT: usize = 8;

impl std::fmt::Debug for Fmu3Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Fmu3Instance {} {{{:?}}}", self.name, self.instance)
    }
}

/// Calls FMI 3.0 function `$f` on the instance with the other arguments and maps the
/// status; a function the binary lacks gives an error.
macro_rules! call {
    ($self:ident . $f:ident ( $($arg:expr),* )) => {
        match $self.binding.$f.as_ref() {
            Ok(f) => {
                // SAFETY: `f` was resolved from the FMU's binary under its FMI 3.0 name and
                // signature; `instance` is the live instance it returned (freed only in
                // Drop); pointer arguments point to buffers of at least the lengths passed.
                let s = unsafe { f($self.instance $(, $arg)*) };
                $self.status(stringify!($f), s)
            }
            Err(_) => $self.missing(stringify!($f)),
        }
    };
}

/// Why [`Fmu3Instance::new`] failed.
pub(super) enum New3Error {
    Null,
    Other(String),
}

impl Fmu3Instance {
    /// `fmi3InstantiateCoSimulation(name, token, resources, visible = false, loggingOn,
    /// eventModeUsed = false, earlyReturnAllowed = false, no intermediate variables, env,
    /// logMessage, no intermediateUpdate)`.
    pub(super) fn new(
        binding: Fmi3Binding,
        name: &str,
        token: &str,
        resources: &str,
        logging_on: bool,
        elements: Arc<HashMap<u32, Element>>,
        shadow: HashMap<u32, Vec<f64>>,
    ) -> Result<Fmu3Instance, New3Error> {
        let c = |what: &str, s: &str| {
            CString::new(s)
                .map_err(|_| New3Error::Other(format!("the {what} {s:?} contains a NUL character")))
        };
        let (c_name, c_token, c_res) = (
            c("instance name", name)?,
            c("instantiation token", token)?,
            c("resource path", resources)?,
        );
        let env = Box::new(c_name.clone());
        let instantiate = binding
            .fmi3InstantiateCoSimulation
            .as_ref()
            .map_err(|_| New3Error::Other("the binary does not export fmi3InstantiateCoSimulation".into()))?;
        // SAFETY: the strings are NUL-terminated and live through the call; the environment
        // is a CString in a Box the instance keeps until after fmi3FreeInstance; the logger
        // has the signature of fmi3LogMessageCallback.
        let instance = unsafe {
            instantiate(
                c_name.as_ptr(),
                c_token.as_ptr(),
                c_res.as_ptr(),
                false,
                logging_on,
                false,
                false,
                std::ptr::null(),
                0,
                env.as_ptr().cast_mut().cast::<c_void>(),
                Some(log_message),
                None,
            )
        };
        if instance.is_null() {
            return Err(New3Error::Null);
        }
        Ok(Fmu3Instance {
            name: name.to_owned(),
            binding,
            instance,
            _env: env,
            elements,
            ended: None,
            shadow,
            layouts: Vec::new(),
        })
    }

    fn status(&self, call: &str, s: b::fmi3Status) -> Status {
        match s {
            b::fmi3Status_fmi3OK => Ok(Fmi2Res::OK),
            b::fmi3Status_fmi3Warning => Ok(Fmi2Res::Warning),
            b::fmi3Status_fmi3Discard => Err(Fmi2Error::Discard),
            b::fmi3Status_fmi3Error => Err(Fmi2Error::Error),
            b::fmi3Status_fmi3Fatal => Err(Fmi2Error::Fatal),
            other => {
                self.report(format!(
                    "{call} returned {other}, which is not an fmi3Status (0 to 4): taken as fmi3Fatal"
                ));
                Err(Fmi2Error::Fatal)
            }
        }
    }

    fn missing(&self, call: &str) -> Status {
        self.report(format!("the binary does not export {call}"));
        Err(Fmi2Error::Error)
    }

    fn report(&self, msg: String) {
        log::error!("instance '{}': {msg}", self.name);
        record_fmu_error(&self.name, &msg);
    }

    /// Why the FMU ended the simulation, once fmi3DoStep said terminateSimulation = true.
    pub fn ended(&self) -> Option<&str> {
        self.ended.as_deref()
    }

    pub fn set_debug_logging(&mut self, on: bool) -> Status {
        call!(self.fmi3SetDebugLogging(on, 0, std::ptr::null()))
    }

    /// `fmi3EnterInitializationMode` without a tolerance, with the stop time defined.
    pub fn enter_initialization_mode(&mut self, start: f64, stop: f64) -> Status {
        call!(self.fmi3EnterInitializationMode(false, 0.0, start, true, stop))
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        call!(self.fmi3ExitInitializationMode())
    }

    pub fn terminate(&mut self) -> Status {
        call!(self.fmi3Terminate())
    }

    pub fn reset(&mut self) -> Status {
        call!(self.fmi3Reset())
    }

    /// `fmi3DoStep(t, h, noSetFMUStatePriorToCurrentPoint = true)`. Early return was not
    /// allowed at instantiation, so an FMU that returns early anyway is an error; one that
    /// says terminateSimulation ends the run (`ended`: a Discard the master reports with
    /// the reason).
    pub fn do_step(&mut self, t: f64, h: f64) -> Status {
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, t);
        let r = call!(self.fmi3DoStep(t, h, true, &mut event, &mut terminate, &mut early, &mut last))?;
        if terminate {
            let said =
                super::capture::fmu_error_detail(&self.name).map_or_else(String::new, |m| format!(": {m}"));
            self.ended = Some(format!(
                "fmi3DoStep from t = {t} s returned terminateSimulation = true: the FMU ended the \
                 simulation at t = {last} s{said}; results up to t = {t} s are kept"
            ));
            return Err(Fmi2Error::Discard);
        }
        if early {
            self.report(format!(
                "fmi3DoStep from t = {t} s returned earlyReturn = true (at t = {last} s) although \
                 the instance was created with earlyReturnAllowed = false"
            ));
            return Err(Fmi2Error::Error);
        }
        if event {
            log::debug!(
                "instance '{}': fmi3DoStep at t = {t} s says eventHandlingNeeded; the instance \
                 was created with eventModeUsed = false, so it handles its events itself",
                self.name
            );
        }
        Ok(r)
    }

    /// The FMI 3.0 variables behind view references `vrs` ([`Layout`]), kept for the next
    /// call with the same references.
    fn layout(&mut self, call: &str, vrs: &[u32]) -> Result<Arc<Layout>, Fmi2Error> {
        if let Some(k) = self.layouts.iter().position(|l| l.vrs == vrs) {
            return Ok(self.layouts[k].clone());
        }
        let l = Arc::new(self.new_layout(call, vrs)?);
        if self.layouts.len() == LAYOUTS_KEPT {
            self.layouts.remove(0);
        }
        self.layouts.push(l.clone());
        Ok(l)
    }

    fn new_layout(&self, call: &str, vrs: &[u32]) -> Result<Layout, Fmi2Error> {
        let mut groups: Vec<Group> = Vec::new();
        // per group, FMI 3.0 value reference -> its position in the group
        let mut index: Vec<HashMap<u32, usize>> = Vec::new();
        let mut at = Vec::with_capacity(vrs.len());
        for &vr in vrs {
            let Some(e) = self.elements.get(&vr) else {
                self.report(format!("{call}: no variable has value reference {vr}"));
                return Err(Fmi2Error::Error);
            };
            let g = match groups.iter().position(|g| g.ty == e.ty) {
                Some(g) => g,
                None => {
                    groups.push(Group {
                        ty: e.ty,
                        vrs: Vec::new(),
                        offsets: Vec::new(),
                        n: 0,
                        whole: false,
                    });
                    index.push(HashMap::new());
                    groups.len() - 1
                }
            };
            let grp = &mut groups[g];
            let p = *index[g].entry(e.vr).or_insert_with(|| {
                grp.vrs.push(e.vr);
                grp.offsets.push(grp.n);
                grp.n += e.len;
                grp.vrs.len() - 1
            });
            at.push((g, grp.offsets[p] + e.index));
        }
        for (gi, g) in groups.iter_mut().enumerate() {
            let mut written = vec![false; g.n];
            for &(x, i) in &at {
                if x == gi {
                    written[i] = true;
                }
            }
            g.whole = written.iter().all(|&w| w);
        }
        Ok(Layout {
            vrs: vrs.to_vec(),
            groups,
            at,
        })
    }

    /// Reads the values at `vrs` as f64 (Float, Integer and Boolean types alike).
    fn get_numbers(
        &mut self,
        call: &str,
        vrs: &[u32],
        out: &mut dyn FnMut(usize, f64) -> Result<(), Fmi2Error>,
    ) -> Status {
        let l = self.layout(call, vrs)?;
        let (groups, at) = (&l.groups, &l.at);
        let mut worst = Fmi2Res::OK;
        let mut values: Vec<Vec<f64>> = Vec::with_capacity(groups.len());
        for g in groups {
            let (r, v) = self.get_group(g)?;
            if matches!(r, Fmi2Res::Warning) {
                worst = r;
            }
            values.push(v);
        }
        for (k, &(g, i)) in at.iter().enumerate() {
            out(k, values[g][i])?;
        }
        Ok(worst)
    }

    /// One fmi3Get<Type> call for a type group, its values as f64.
    fn get_group(&mut self, g: &Group) -> Result<(Fmi2Res, Vec<f64>), Fmi2Error> {
        macro_rules! get {
            ($f:ident, $t:ty, $zero:expr) => {{
                let mut buf: Vec<$t> = vec![$zero; g.n];
                let r = call!(self.$f(g.vrs.as_ptr(), g.vrs.len(), buf.as_mut_ptr(), buf.len()))?;
                (r, buf.into_iter().map(|x| x as f64).collect())
            }};
        }
        Ok(match g.ty {
            T3::Float64 => get!(fmi3GetFloat64, f64, 0.0),
            T3::Float32 => get!(fmi3GetFloat32, f32, 0.0),
            T3::Int8 => get!(fmi3GetInt8, i8, 0),
            T3::UInt8 => get!(fmi3GetUInt8, u8, 0),
            T3::Int16 => get!(fmi3GetInt16, i16, 0),
            T3::UInt16 => get!(fmi3GetUInt16, u16, 0),
            T3::Int32 => get!(fmi3GetInt32, i32, 0),
            T3::UInt32 => get!(fmi3GetUInt32, u32, 0),
            T3::Int64 | T3::Enumeration => get!(fmi3GetInt64, i64, 0),
            T3::UInt64 => get!(fmi3GetUInt64, u64, 0),
            T3::Boolean => {
                let mut buf = vec![false; g.n];
                let r = call!(self.fmi3GetBoolean(g.vrs.as_ptr(), g.vrs.len(), buf.as_mut_ptr(), buf.len()))?;
                (r, buf.into_iter().map(|x| f64::from(u8::from(x))).collect())
            }
            other => {
                self.report(format!("{other} values are not read as numbers"));
                return Err(Fmi2Error::Error);
            }
        })
    }

    /// Writes `values` (as f64) to `vrs`: every element of an array an element of which is
    /// written is first read, so that the elements not written keep their values.
    fn set_numbers(&mut self, call: &str, vrs: &[u32], values: &[f64]) -> Status {
        if vrs.len() != values.len() {
            self.report(format!(
                "{call}: {} value references but {} values",
                vrs.len(),
                values.len()
            ));
            return Err(Fmi2Error::Error);
        }
        let l = self.layout(call, vrs)?;
        let (groups, at) = (&l.groups, &l.at);
        let mut worst = Fmi2Res::OK;
        for (gi, g) in groups.iter().enumerate() {
            let whole = g.whole;
            // the elements not written: the values last written (or the start values), else
            // read from the FMU (FMI 3.0 allows no fmi3Get before Initialization Mode, and
            // an input's value is what the importer wrote last)
            let known: Option<Vec<f64>> = g
                .vrs
                .iter()
                .map(|vr| self.shadow.get(vr).cloned())
                .collect::<Option<Vec<Vec<f64>>>>()
                .map(|v| v.concat())
                .filter(|v| v.len() == g.n);
            let mut buf = match (whole, known) {
                (true, _) => vec![0.0; g.n],
                (false, Some(k)) => k,
                (false, None) => self.get_group(g)?.1,
            };
            for (&(x, i), &v) in at.iter().zip(values) {
                if x == gi {
                    buf[i] = v;
                }
            }
            if matches!(self.set_group(call, g, &buf)?, Fmi2Res::Warning) {
                worst = Fmi2Res::Warning;
            }
            for (k, &vr) in g.vrs.iter().enumerate() {
                if let Some(s) = self.shadow.get_mut(&vr) {
                    let end = g.offsets.get(k + 1).copied().unwrap_or(g.n);
                    s.copy_from_slice(&buf[g.offsets[k]..end]);
                }
            }
        }
        Ok(worst)
    }

    fn set_group(&mut self, call: &str, g: &Group, values: &[f64]) -> Status {
        macro_rules! set {
            ($f:ident, $t:ty) => {{
                let mut buf: Vec<$t> = Vec::with_capacity(values.len());
                for &v in values {
                    let x = v as $t;
                    if x as f64 != v && !(v.is_nan() && (x as f64).is_nan()) {
                        self.report(format!(
                            "{call}: {v} is not a value of an {} variable",
                            g.ty
                        ));
                        return Err(Fmi2Error::Error);
                    }
                    buf.push(x);
                }
                call!(self.$f(g.vrs.as_ptr(), g.vrs.len(), buf.as_ptr(), buf.len()))
            }};
        }
        match g.ty {
            T3::Float64 => {
                call!(self.fmi3SetFloat64(g.vrs.as_ptr(), g.vrs.len(), values.as_ptr(), values.len()))
            }
            T3::Float32 => {
                let buf: Vec<f32> = values.iter().map(|&v| v as f32).collect();
                call!(self.fmi3SetFloat32(g.vrs.as_ptr(), g.vrs.len(), buf.as_ptr(), buf.len()))
            }
            T3::Int8 => set!(fmi3SetInt8, i8),
            T3::UInt8 => set!(fmi3SetUInt8, u8),
            T3::Int16 => set!(fmi3SetInt16, i16),
            T3::UInt16 => set!(fmi3SetUInt16, u16),
            T3::Int32 => set!(fmi3SetInt32, i32),
            T3::UInt32 => set!(fmi3SetUInt32, u32),
            T3::Int64 | T3::Enumeration => set!(fmi3SetInt64, i64),
            T3::UInt64 => set!(fmi3SetUInt64, u64),
            T3::Boolean => {
                let buf: Vec<bool> = values.iter().map(|&v| v != 0.0).collect();
                call!(self.fmi3SetBoolean(g.vrs.as_ptr(), g.vrs.len(), buf.as_ptr(), buf.len()))
            }
            other => {
                self.report(format!("{call}: {other} values are not set as numbers"));
                Err(Fmi2Error::Error)
            }
        }
    }

    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        self.check_lengths("fmi3GetFloat64", vrs.len(), values.len())?;
        self.get_numbers("fmi3GetFloat64", vrs, &mut |k, x| {
            values[k] = x;
            Ok(())
        })
    }

    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        self.check_lengths("fmi3GetInt32", vrs.len(), values.len())?;
        let name = self.name.clone();
        self.get_numbers("fmi3GetInt32", vrs, &mut |k, x| match i32::try_from(x as i64) {
            Ok(v) => {
                values[k] = v;
                Ok(())
            }
            Err(_) => {
                let msg = format!(
                    "value {x} of value reference {} does not fit an Integer (i32)",
                    vrs[k]
                );
                log::error!("instance '{name}': {msg}");
                record_fmu_error(&name, &msg);
                Err(Fmi2Error::Error)
            }
        })
    }

    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        self.check_lengths("fmi3GetBoolean", vrs.len(), values.len())?;
        self.get_numbers("fmi3GetBoolean", vrs, &mut |k, x| {
            values[k] = i32::from(x != 0.0);
            Ok(())
        })
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        self.set_numbers("fmi3SetFloat64", vrs, values)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        let v: Vec<f64> = values.iter().map(|&x| f64::from(x)).collect();
        self.set_numbers("fmi3SetInt32", vrs, &v)
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        let v: Vec<f64> = values.iter().map(|&x| f64::from(u8::from(x != 0))).collect();
        self.set_numbers("fmi3SetBoolean", vrs, &v)
    }

    /// `fmi3SetString` of scalar String variables (String arrays are set whole by their
    /// FMI 3.0 value reference only through this call when every element is given).
    pub fn set_string(&mut self, vrs: &[u32], values: &[CString]) -> Status {
        self.check_lengths("fmi3SetString", vrs.len(), values.len())?;
        let l = self.layout("fmi3SetString", vrs)?;
        let (groups, at) = (&l.groups, &l.at);
        let mut worst = Fmi2Res::OK;
        for (gi, g) in groups.iter().enumerate() {
            if g.ty != T3::String {
                self.report(format!("fmi3SetString: value references of {} variables", g.ty));
                return Err(Fmi2Error::Error);
            }
            let mut ptrs: Vec<*const c_char> = vec![std::ptr::null(); g.n];
            for (&(x, i), v) in at.iter().zip(values) {
                if x == gi {
                    ptrs[i] = v.as_ptr();
                }
            }
            if ptrs.iter().any(|p| p.is_null()) {
                self.report("fmi3SetString: every element of a String array must be set together".into());
                return Err(Fmi2Error::Error);
            }
            if matches!(
                call!(self.fmi3SetString(g.vrs.as_ptr(), g.vrs.len(), ptrs.as_ptr(), ptrs.len()))?,
                Fmi2Res::Warning
            ) {
                worst = Fmi2Res::Warning;
            }
        }
        Ok(worst)
    }

    /// `fmi3GetString` of scalar String variables.
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, Fmi2Error> {
        let l = self.layout("fmi3GetString", vrs)?;
        let (groups, at) = (&l.groups, &l.at);
        let mut all: Vec<Vec<String>> = Vec::new();
        for g in groups {
            let mut ptrs: Vec<*const c_char> = vec![std::ptr::null(); g.n];
            call!(self.fmi3GetString(g.vrs.as_ptr(), g.vrs.len(), ptrs.as_mut_ptr(), ptrs.len()))?;
            let mut strings = Vec::with_capacity(g.n);
            for &p in &ptrs {
                if p.is_null() {
                    self.report("fmi3GetString returned a NULL string".into());
                    return Err(Fmi2Error::Error);
                }
                // SAFETY: fmi3GetString succeeded, so each pointer is a C string the FMU
                // keeps until its next call; it is copied at once.
                strings.push(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned());
            }
            all.push(strings);
        }
        Ok(at.iter().map(|&(g, i)| all[g][i].clone()).collect())
    }

    fn check_lengths(&self, call: &str, vrs: usize, values: usize) -> Result<(), Fmi2Error> {
        if vrs == values {
            return Ok(());
        }
        self.report(format!("{call}: {vrs} value references but {values} values"));
        Err(Fmi2Error::Error)
    }

    /// The instance's state as bytes: fmi3GetFMUState, fmi3SerializedFMUStateSize,
    /// fmi3SerializeFMUState, then fmi3FreeFMUState.
    pub fn serialize_state(&mut self) -> Result<Vec<u8>, Fmi2Error> {
        let mut state: b::fmi3FMUState = std::ptr::null_mut();
        call!(self.fmi3GetFMUState(&mut state))?;
        let mut size = 0usize;
        let mut out = call!(self.fmi3SerializedFMUStateSize(state, &mut size)).map(|_| Vec::new());
        if let Ok(buf) = out.as_mut() {
            buf.resize(size, 0u8);
            out =
                call!(self.fmi3SerializeFMUState(state, buf.as_mut_ptr(), size)).map(|_| std::mem::take(buf));
        }
        let _ = call!(self.fmi3FreeFMUState(&mut state));
        out
    }

    /// Sets a state [`Fmu3Instance::serialize_state`] gave: fmi3DeserializeFMUState,
    /// fmi3SetFMUState, fmi3FreeFMUState.
    pub fn restore_state(&mut self, bytes: &[u8]) -> Status {
        let mut state: b::fmi3FMUState = std::ptr::null_mut();
        call!(self.fmi3DeserializeFMUState(bytes.as_ptr(), bytes.len(), &mut state))?;
        let r = call!(self.fmi3SetFMUState(state));
        let _ = call!(self.fmi3FreeFMUState(&mut state));
        r
    }
}

/// What a call reaches: its type groups, and for each value reference given (its group,
/// the position of its value in the group's buffer).
/// The FMI 3.0 variables behind the view references `vrs` of a call: per base type, the
/// distinct value references (in order of appearance) and their total number of values, and
/// for each requested reference (type group, position of its value in the group's buffer).
struct Layout {
    vrs: Vec<u32>,
    groups: Vec<Group>,
    at: Vec<(usize, usize)>,
}

/// The FMI 3.0 variables of one base type a call reaches.
struct Group {
    ty: T3,
    vrs: Vec<u32>,
    /// Offset of each variable's first value in the call's buffer.
    offsets: Vec<usize>,
    /// Number of values.
    n: usize,
    /// Whether the call gives every one of them (a set then needs no values read first).
    whole: bool,
}

impl Drop for Fmu3Instance {
    fn drop(&mut self) {
        if let Ok(free) = self.binding.fmi3FreeInstance.as_ref() {
            // SAFETY: the live instance of this binary, freed once.
            unsafe { free(self.instance) };
        }
    }
}

/// The FMI 3.0 functions the orchestrator calls; a binary without one of them is refused.
pub(super) const REQUIRED3: [&str; 20] = [
    "fmi3InstantiateCoSimulation",
    "fmi3FreeInstance",
    "fmi3SetDebugLogging",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3DoStep",
    "fmi3Terminate",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetInt16",
    "fmi3GetInt32",
    "fmi3GetInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt32",
    "fmi3SetBoolean",
    "fmi3SetString",
];

/// The functions of the FMI 3.0 co-simulation set the binary does not export (the binding
/// has a field for each, so the compiler checks the names).
pub(super) fn missing_functions(b: &Fmi3Binding) -> Vec<&'static str> {
    macro_rules! missing {
        ($($f:ident),* $(,)?) => {{
            let all = [$((stringify!($f), b.$f.is_ok())),*];
            all.into_iter().filter(|(_, ok)| !ok).map(|(n, _)| n).collect()
        }};
    }
    missing!(
        fmi3GetVersion,
        fmi3SetDebugLogging,
        fmi3InstantiateCoSimulation,
        fmi3FreeInstance,
        fmi3EnterInitializationMode,
        fmi3ExitInitializationMode,
        fmi3EnterEventMode,
        fmi3Terminate,
        fmi3Reset,
        fmi3GetFloat32,
        fmi3GetFloat64,
        fmi3GetInt8,
        fmi3GetUInt8,
        fmi3GetInt16,
        fmi3GetUInt16,
        fmi3GetInt32,
        fmi3GetUInt32,
        fmi3GetInt64,
        fmi3GetUInt64,
        fmi3GetBoolean,
        fmi3GetString,
        fmi3GetBinary,
        fmi3SetFloat32,
        fmi3SetFloat64,
        fmi3SetInt8,
        fmi3SetUInt8,
        fmi3SetInt16,
        fmi3SetUInt16,
        fmi3SetInt32,
        fmi3SetUInt32,
        fmi3SetInt64,
        fmi3SetUInt64,
        fmi3SetBoolean,
        fmi3SetString,
        fmi3SetBinary,
        fmi3GetFMUState,
        fmi3SetFMUState,
        fmi3FreeFMUState,
        fmi3SerializedFMUStateSize,
        fmi3SerializeFMUState,
        fmi3DeserializeFMUState,
        fmi3EnterStepMode,
        fmi3DoStep,
    )
}

impl super::load::FmuBinary {
    /// Creates a co-simulation instance of an FMI 3.0 FMU called `name`.
    pub(super) fn instantiate3(&self, name: &str, logging_on: bool) -> anyhow::Result<Fmu3Instance> {
        use super::capture::{fmu_error_detail, guarded, take_fmu_errors};
        use crate::error::input;
        let shown = self.path.display();
        let Some(v3) = &self.v3 else {
            return Err(input(format!("{shown} is not an FMI 3.0 FMU")));
        };
        if name.contains('\0') {
            return Err(input(format!("instance name {name:?} contains a NUL character")));
        }
        take_fmu_errors(name);
        let id = v3.md.co_simulation_identifier().unwrap_or_default();
        let binding = guarded(|| self.import.binding3(id))
            .map_err(|panic| {
                input(format!(
                    "instance '{name}' of {shown}: loading the binary failed: {panic}"
                ))
            })?
            .map_err(|e| {
                input(format!(
                    "instance '{name}': cannot load the binary of {shown}: {e}; a library it needs \
                     may be missing on this machine (check with `ldd`)"
                ))
            })?;
        let resources = self.import.resource_path3();
        let token = v3.md.instantiation_token.clone();
        let elements = Arc::clone(&v3.elements);
        let shadow = v3.array_starts.clone();
        let res =
            guarded(|| Fmu3Instance::new(binding, name, &token, &resources, logging_on, elements, shadow))
                .map_err(|panic| {
                    input(format!(
                        "instance '{name}' of {shown}: instantiation failed: {panic}"
                    ))
                })?;
        let said = fmu_error_detail(name);
        res.map_err(|e| match e {
            New3Error::Null => input(format!(
                "instance '{name}': fmi3InstantiateCoSimulation of {shown} returned NULL: the binary \
                 rejected the instantiation (the instantiationToken in modelDescription.xml is {token}); \
                 {}; if the tokens differ, the binary and modelDescription.xml come from different \
                 builds: re-export the FMU",
                said.as_deref().map_or_else(
                    || "the FMU's log says why".to_owned(),
                    |m| format!("the FMU said: {m}")
                )
            )),
            New3Error::Other(m) => input(format!("instance '{name}' of {shown}: {m}")),
        })
    }
}
