//! Helpers shared by the C-ABI test binaries (`abi.rs`, `container.rs`, `fuzz.rs`,
//! `non_finite.rs`): the 34 FMI 2.0 function types, loading `libuav.so`, `libugv.so`,
//! `libnetwork.so` and `libcontainer.so` with `libloading` (with the freshness check), the
//! container's resources (the paper scenario exported by `orchestrator export-fmu` and
//! unpacked, [`container_fmu`]), the FMUs' value references, the `"%s"` logger and a safe
//! wrapper around one instance ([`Inst`]).
//!
//! The logger callback is variadic in C; stable Rust cannot define a variadic function, so
//! [`logger`] takes the one variadic argument the FMU passes (the message, behind a `"%s"`
//! format) as a sixth fixed parameter and is transmuted to the variadic pointer type. On the
//! SysV x86-64 and AAPCS64 (Linux) calling conventions the first six integer/pointer
//! arguments travel in the same registers whether or not the callee is variadic, so the
//! message arrives where `logger` reads it.
#![allow(dead_code)]

use std::ffi::{c_char, CStr, CString};
use std::path::{Path, PathBuf};
use std::ptr;
use std::sync::{Mutex, OnceLock};
use std::time::SystemTime;

use fmi2_slave::ffi::{
    fmi2Boolean, fmi2Byte, fmi2CallbackFunctions, fmi2CallbackLogger, fmi2Component,
    fmi2ComponentEnvironment, fmi2Error, fmi2FMUstate, fmi2Integer, fmi2OK, fmi2Real, fmi2Status,
    fmi2StatusKind, fmi2String, fmi2Type, fmi2ValueReference, fmi2Warning,
};
use fmi2_slave::{Causality, ModelDescription, VarType};

#[cfg(not(all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64"))))]
compile_error!("the logger transmute below relies on the Linux x86-64 / AArch64 calling convention");
// ---------------------------------------------------------------------------------------
// The 34 functions and their C signatures (fmi2FunctionTypes.h).

pub type FnString = unsafe extern "C" fn() -> *const c_char;
pub type FnSetDebugLogging =
    unsafe extern "C" fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status;
pub type FnInstantiate = unsafe extern "C" fn(
    fmi2String,
    fmi2Type,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
pub type FnFreeInstance = unsafe extern "C" fn(fmi2Component);
pub type FnSetupExperiment =
    unsafe extern "C" fn(fmi2Component, fmi2Boolean, f64, f64, fmi2Boolean, f64) -> fmi2Status;
pub type FnComponent = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
pub type FnGet<T> =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut T) -> fmi2Status;
pub type FnSet<T> =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const T) -> fmi2Status;
pub type FnGetState = unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
pub type FnSetState = unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status;
pub type FnStateSize = unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status;
pub type FnSerialize = unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status;
pub type FnDeSerialize =
    unsafe extern "C" fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status;
pub type FnDirectionalDerivative = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2ValueReference,
    usize,
    *const fmi2Real,
    *mut fmi2Real,
) -> fmi2Status;
pub type FnSetInputDerivatives = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Integer,
    *const fmi2Real,
) -> fmi2Status;
pub type FnGetOutputDerivatives = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Integer,
    *mut fmi2Real,
) -> fmi2Status;
pub type FnDoStep = unsafe extern "C" fn(fmi2Component, f64, f64, fmi2Boolean) -> fmi2Status;
pub type FnStatus<T> = unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut T) -> fmi2Status;

macro_rules! fmi2_api {
    ($($name:ident: $ty:ty,)*) => {
        /// The 34 FMI 2.0 common and co-simulation functions of one library.
        #[allow(non_snake_case)]
        pub struct Api {
            pub path: PathBuf,
            $(pub $name: $ty,)*
            /// Keeps the library mapped while the function pointers above are in use.
            _lib: libloading::Library,
        }

        /// Their names, in the order of the FMI 2.0 standard.
        pub const SYMBOLS: &[&str] = &[$(stringify!($name)),*];

        impl Api {
            #[allow(non_snake_case)]
            pub fn load(path: &Path) -> Result<Api, String> {
                // SAFETY: the library is one of this workspace's FMUs; loading it runs no
                // initialisers besides those of the Rust standard library.
                let lib = unsafe { libloading::Library::new(path) }
                    .map_err(|e| format!("cannot load {}: {e}", path.display()))?;
                $(
                    // SAFETY: the symbol is the FMI 2.0 function of that name, whose C
                    // signature is the one declared for it above.
                    let $name: $ty = unsafe {
                        *lib.get::<$ty>(concat!(stringify!($name), "\0").as_bytes())
                            .map_err(|e| format!("{}: {}: {e}", path.display(), stringify!($name)))?
                    };
                )*
                Ok(Api { path: path.to_owned(), $($name,)* _lib: lib })
            }
        }
    };
}

fmi2_api! {
    fmi2GetTypesPlatform: FnString,
    fmi2GetVersion: FnString,
    fmi2SetDebugLogging: FnSetDebugLogging,
    fmi2Instantiate: FnInstantiate,
    fmi2FreeInstance: FnFreeInstance,
    fmi2SetupExperiment: FnSetupExperiment,
    fmi2EnterInitializationMode: FnComponent,
    fmi2ExitInitializationMode: FnComponent,
    fmi2Terminate: FnComponent,
    fmi2Reset: FnComponent,
    fmi2GetReal: FnGet<fmi2Real>,
    fmi2GetInteger: FnGet<fmi2Integer>,
    fmi2GetBoolean: FnGet<fmi2Boolean>,
    fmi2GetString: FnGet<fmi2String>,
    fmi2SetReal: FnSet<fmi2Real>,
    fmi2SetInteger: FnSet<fmi2Integer>,
    fmi2SetBoolean: FnSet<fmi2Boolean>,
    fmi2SetString: FnSet<fmi2String>,
    fmi2GetFMUstate: FnGetState,
    fmi2SetFMUstate: FnSetState,
    fmi2FreeFMUstate: FnGetState,
    fmi2SerializedFMUstateSize: FnStateSize,
    fmi2SerializeFMUstate: FnSerialize,
    fmi2DeSerializeFMUstate: FnDeSerialize,
    fmi2GetDirectionalDerivative: FnDirectionalDerivative,
    fmi2SetRealInputDerivatives: FnSetInputDerivatives,
    fmi2GetRealOutputDerivatives: FnGetOutputDerivatives,
    fmi2DoStep: FnDoStep,
    fmi2CancelStep: FnComponent,
    fmi2GetStatus: FnStatus<fmi2Status>,
    fmi2GetRealStatus: FnStatus<fmi2Real>,
    fmi2GetIntegerStatus: FnStatus<fmi2Integer>,
    fmi2GetBooleanStatus: FnStatus<fmi2Boolean>,
    fmi2GetStringStatus: FnStatus<fmi2String>,
}

pub const FMI2_MODEL_EXCHANGE: fmi2Type = 0;
pub const FMI2_CO_SIMULATION: fmi2Type = 1;
pub const FMI2_LAST_SUCCESSFUL_TIME: fmi2StatusKind = 2;

// ---------------------------------------------------------------------------------------
// Finding the libraries.

/// The source folders compiled into each shared library (for the staleness check: a
/// library is only compared with the sources it is built from, since cargo relinks nothing
/// else).
pub fn source_dirs(kind: Kind) -> &'static [&'static str] {
    match kind {
        Kind::Uav => &[
            "fmi2-model/src",
            "fmi2-slave/src",
            "formation-control/src",
            "fmu-agent/src",
            "fmu-uav/src",
            "fmu-uav/export/src",
        ],
        Kind::Ugv => &[
            "fmi2-model/src",
            "fmi2-slave/src",
            "formation-control/src",
            "fmu-agent/src",
            "fmu-ugv/src",
            "fmu-ugv/export/src",
        ],
        Kind::Network => &[
            "fmi2-model/src",
            "fmi2-slave/src",
            "formation-control/src",
            "fmu-network/src",
            "fmu-network/export/src",
        ],
        // the container links cosim (and its C logger callback) besides the export layer
        Kind::Container => &[
            "fmi2-model/src",
            "fmi2-slave/src",
            "cosim/src",
            "cosim/build.rs",
            "fmu-container/src",
            "fmu-container/export/src",
        ],
    }
}

pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The newest source file under `dir`. Unit-test modules (`tests/` folders, `tests.rs`) are
/// compiled only under `cfg(test)`, never into a library, so editing them rebuilds nothing
/// and must not make a library look stale.
pub fn newest_source(dir: &Path, newest: &mut Option<(SystemTime, PathBuf)>) {
    if dir.is_file() {
        if let Ok(m) = std::fs::metadata(dir).and_then(|m| m.modified()) {
            if newest.as_ref().is_none_or(|(t, _)| m > *t) {
                *newest = Some((m, dir.to_owned()));
            }
        }
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.file_name().is_some_and(|n| n == "tests" || n == "tests.rs") {
            continue;
        }
        if p.is_dir() {
            newest_source(&p, newest);
        } else if p
            .extension()
            .is_some_and(|x| x == "rs" || x == "toml" || x == "html")
        {
            if let Ok(m) = e.metadata().and_then(|m| m.modified()) {
                if newest.as_ref().is_none_or(|(t, _)| m > *t) {
                    *newest = Some((m, p));
                }
            }
        }
    }
}

/// `target/<profile>` holding all three libraries, preferring this executable's profile.
pub fn lib_dir() -> Result<PathBuf, String> {
    let mut candidates = Vec::new();
    // target/<profile>/deps/abi-<hash> → target/<profile>
    if let Ok(exe) = std::env::current_exe() {
        if let Some(profile) = exe.parent().and_then(Path::parent) {
            candidates.push(profile.to_owned());
        }
    }
    let target = workspace_root().join("target");
    candidates.push(target.join("debug"));
    candidates.push(target.join("release"));
    let found = candidates
        .iter()
        .find(|d| Kind::ALL.iter().all(|k| d.join(k.file_name()).is_file()))
        .ok_or_else(|| {
            format!(
                "libuav.so, libugv.so and libnetwork.so are not built (looked in {}): cdylibs are not built by \
                 `cargo test`; run `cargo build --workspace` (or `cargo build --release --workspace`) first",
                candidates.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", ")
            )
        })?;
    for k in Kind::ALL {
        check_fresh(&found.join(k.file_name()), source_dirs(k))?;
    }
    Ok(found.clone())
}

/// Refuses `built` (a library or executable) when a file under `sources` is newer.
pub fn check_fresh(built: &Path, sources: &[&str]) -> Result<(), String> {
    let mut newest = None;
    for d in sources {
        newest_source(&workspace_root().join(d), &mut newest);
    }
    if let Some((src_time, src)) = newest {
        let built_at = std::fs::metadata(built).and_then(|m| m.modified()).map_err(|e| {
            format!(
                "{}: {e}: run `cargo build --workspace` (or --release) first",
                built.display()
            )
        })?;
        if built_at < src_time {
            return Err(format!(
                "{} is older than {}: it is stale; run `cargo build --workspace` (with --release for \
                 target/release) first",
                built.display(),
                src.display()
            ));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// The three FMUs.

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Uav,
    Ugv,
    Network,
    /// `libcontainer.so` with the resources of the paper scenario exported as a container FMU
    /// ([`container_fmu`]); not in [`Kind::ALL`], which are the three agent/network FMUs.
    Container,
}

/// Start time of every run: the agents reject t0 <= 0 (ρ(0) = ∞,
/// docs/model.md#performance-functions).
pub const T0: f64 = 0.001;
/// Communication step.
pub const H: f64 = 0.001;

/// Communication point k, computed as t0 + k·h (never by accumulation).
pub fn tk(k: usize) -> f64 {
    T0 + k as f64 * H
}

impl Kind {
    pub const ALL: [Kind; 3] = [Kind::Uav, Kind::Ugv, Kind::Network];
    /// The three and the container, for the tests that hold for any FMU of this workspace.
    pub const EVERY: [Kind; 4] = [Kind::Uav, Kind::Ugv, Kind::Network, Kind::Container];

    pub fn identifier(self) -> &'static str {
        match self {
            Kind::Uav => "uav",
            Kind::Ugv => "ugv",
            Kind::Network => "network",
            Kind::Container => "container",
        }
    }

    pub fn file_name(self) -> String {
        format!("lib{}.so", self.identifier())
    }

    pub fn api(self) -> &'static Api {
        static APIS: [OnceLock<Result<Api, String>>; 4] =
            [OnceLock::new(), OnceLock::new(), OnceLock::new(), OnceLock::new()];
        let i = self as usize;
        let api = APIS[i].get_or_init(|| {
            let dir = lib_dir()?;
            let lib = dir.join(self.file_name());
            if self == Kind::Container {
                check_fresh(&lib, source_dirs(self))?;
            }
            Api::load(&lib)
        });
        match api {
            Ok(a) => a,
            Err(e) => panic!("{e}"),
        }
    }

    /// The model description the binary is built from.
    pub fn desc(self) -> &'static ModelDescription {
        static DESCS: [OnceLock<ModelDescription>; 4] =
            [OnceLock::new(), OnceLock::new(), OnceLock::new(), OnceLock::new()];
        DESCS[self as usize].get_or_init(|| match self {
            Kind::Uav => fmu_uav::describe().0,
            Kind::Ugv => fmu_ugv::describe().0,
            Kind::Network => {
                fmu_network::describe(&fmu_network::topology::NetworkConfig::paper())
                    .expect("the paper's network is valid")
                    .0
            }
            Kind::Container => fmu_container::describe(&container_fmu().resolved),
        })
    }

    pub fn vr(self, name: &str) -> fmi2ValueReference {
        let vr = self
            .desc()
            .vars
            .find(name)
            .unwrap_or_else(|| panic!("{self:?} has no variable {name}"));
        vr as fmi2ValueReference
    }

    pub fn vrs_where(self, f: impl Fn(&fmi2_slave::Variable) -> bool) -> Vec<fmi2ValueReference> {
        let vars = self.desc().vars.vars();
        (0..vars.len())
            .filter(|i| f(&vars[*i]))
            .map(|i| i as fmi2ValueReference)
            .collect()
    }

    pub fn reals(self) -> Vec<fmi2ValueReference> {
        self.vrs_where(|v| v.ty == VarType::Real)
    }

    pub fn outputs(self) -> Vec<fmi2ValueReference> {
        self.vrs_where(|v| v.ty == VarType::Real && v.causality == Causality::Output)
    }

    pub fn inputs(self) -> Vec<fmi2ValueReference> {
        self.vrs_where(|v| v.ty == VarType::Real && v.causality == Causality::Input)
    }

    /// A variable of each causality used by the bad-call tests.
    pub fn some_input(self) -> fmi2ValueReference {
        match self {
            Kind::Uav | Kind::Ugv => self.vr("xi_p_x"),
            Kind::Network => self.vr("a1_zeta_p_x"),
            Kind::Container => panic!("the paper's container has no inputs"),
        }
    }

    /// A Real the caller may set before initialization: an input, or for the container
    /// (which has none) a fixed parameter.
    pub fn some_real_to_set(self) -> fmi2ValueReference {
        match self {
            Kind::Container => self.some_fixed_parameter(),
            _ => self.some_input(),
        }
    }

    pub fn some_output(self) -> fmi2ValueReference {
        match self {
            Kind::Uav => self.vr("phi"),
            Kind::Ugv => self.vr("T1"),
            Kind::Network => self.vr("a2_xi_p_x"),
            Kind::Container => self.vr("observer_max_ratio"),
        }
    }

    pub fn some_fixed_parameter(self) -> fmi2ValueReference {
        match self {
            Kind::Uav | Kind::Ugv => self.vr("x0"),
            Kind::Network => self.vr("leader_vx"),
            Kind::Container => self.vr("leader_vx"),
        }
    }
}

// ---------------------------------------------------------------------------------------
// The container FMU.

/// The paper scenario exported as a container FMU (`orchestrator export-fmu`) and unpacked,
/// once per test process.
pub struct ContainerFmu {
    /// The unpacked archive.
    pub dir: PathBuf,
    pub resources: PathBuf,
    /// resources/container.toml, parsed.
    pub resolved: fmu_container::Resolved,
    /// modelDescription.xml of the archive.
    pub xml: String,
}

impl ContainerFmu {
    /// `file:///…` of the unpacked resources folder, percent-encoded.
    pub fn uri(&self) -> String {
        format!("file://{}", percent_encode(&self.resources))
    }
}

/// The source folders of the orchestrator binary that write the archive's resources.
const EXPORTER_SOURCES: &[&str] = &[
    "fmi2-model/src",
    "fmi2-slave/src",
    "cosim/src",
    "fmu-container/src",
    "formation-study/src",
    "orchestrator/src",
];

/// Exports the paper scenario with this build's `orchestrator export-fmu` (0.2 s) into
/// `target/<profile>/abi-container/<pid>` (folders of finished processes are removed) and
/// unpacks it. Panics with the fix when the orchestrator is missing or stale.
pub fn container_fmu() -> &'static ContainerFmu {
    static FMU: OnceLock<Result<ContainerFmu, String>> = OnceLock::new();
    let r = FMU.get_or_init(|| {
        let dir = lib_dir()?;
        let exe = dir.join("orchestrator");
        check_fresh(&exe, EXPORTER_SOURCES)?;
        let root = dir.join("abi-container");
        if let Ok(entries) = std::fs::read_dir(&root) {
            for e in entries.flatten() {
                let pid = e.file_name().to_string_lossy().into_owned();
                if pid.parse::<u32>().is_ok() && !Path::new("/proc").join(&pid).exists() {
                    let _ = std::fs::remove_dir_all(e.path());
                }
            }
        }
        let out = root.join(std::process::id().to_string());
        let _ = std::fs::remove_dir_all(&out);
        std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
        let fmu = out.join("formation.fmu");
        let done = std::process::Command::new(&exe)
            .args(["--quiet", "export-fmu", "--out"])
            .arg(&fmu)
            .output()
            .map_err(|e| format!("{}: {e}", exe.display()))?;
        if !done.status.success() {
            return Err(format!(
                "orchestrator export-fmu failed: {}",
                String::from_utf8_lossy(&done.stderr)
            ));
        }
        let unpacked = out.join("unpacked with space");
        let file = std::fs::File::open(&fmu).map_err(|e| format!("{}: {e}", fmu.display()))?;
        zip::ZipArchive::new(file)
            .and_then(|mut z| z.extract(&unpacked))
            .map_err(|e| format!("unzipping {}: {e}", fmu.display()))?;
        let resources = unpacked.join("resources");
        let spec = resources.join(fmu_container::SPEC_FILE);
        let text = std::fs::read_to_string(&spec).map_err(|e| format!("{}: {e}", spec.display()))?;
        let resolved = toml::from_str(&text).map_err(|e| format!("{}: {e}", spec.display()))?;
        let xml =
            std::fs::read_to_string(unpacked.join("modelDescription.xml")).map_err(|e| e.to_string())?;
        Ok(ContainerFmu {
            dir: unpacked,
            resources,
            resolved,
            xml,
        })
    });
    match r {
        Ok(f) => f,
        Err(e) => panic!("{e}"),
    }
}

// ---------------------------------------------------------------------------------------
// The logger.

#[derive(Clone, Debug)]
pub struct LogEntry {
    pub instance: String,
    pub status: fmi2Status,
    pub category: String,
    pub format: String,
    pub message: String,
}

pub type Sink = Mutex<Vec<LogEntry>>;

pub fn c_text(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".to_owned()
    } else {
        // SAFETY: the FMU passes NUL-terminated strings that live for the call.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// The logger, with the variadic part declared as the one argument a `"%s"` format takes.
/// It never panics (a panic here would abort inside the FMU's call): it records what it got
/// and the tests check the format afterwards.
pub extern "C" fn logger(
    env: fmi2ComponentEnvironment,
    instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    format: fmi2String,
    message: fmi2String,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: `env` is the `Sink` that the instance's owner keeps boxed for the lifetime of
    // the instance (see `Inst`) and passed as componentEnvironment.
    let sink = unsafe { &*(env as *const Sink) };
    let format = c_text(format);
    // Only a "%s" format guarantees that the variadic argument is a string.
    let message = if format == "%s" {
        c_text(message)
    } else {
        "<format is not %s: argument not read>".to_owned()
    };
    let entry = LogEntry {
        instance: c_text(instance),
        status,
        category: c_text(category),
        format,
        message,
    };
    sink.lock().unwrap_or_else(|e| e.into_inner()).push(entry);
}

pub type FixedLogger =
    extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, fmi2String);

pub fn variadic_logger() -> fmi2CallbackLogger {
    // SAFETY: both are C function pointers of the same size; on the supported targets (see
    // the module docs) a call through the variadic type with one variadic pointer argument
    // passes the six arguments exactly where `logger` reads them.
    unsafe { std::mem::transmute::<FixedLogger, fmi2CallbackLogger>(logger as FixedLogger) }
}

pub fn callbacks(sink: &Sink, with_logger: bool) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: with_logger.then(variadic_logger),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: sink as *const Sink as fmi2ComponentEnvironment,
    }
}

pub fn take(sink: &Sink) -> Vec<LogEntry> {
    let entries = std::mem::take(&mut *sink.lock().unwrap_or_else(|e| e.into_inner()));
    for e in &entries {
        assert_eq!(
            e.format, "%s",
            "the logger must get the message through a \"%s\" format: {e:?}"
        );
    }
    entries
}

// ---------------------------------------------------------------------------------------
// Network resources.

/// A `resources/` folder holding the paper's `network.toml`, under a path with a space.
pub struct Resources {
    pub dir: tempfile::TempDir,
}

impl Resources {
    pub fn paper() -> Resources {
        let dir = tempfile::Builder::new()
            .prefix("abi net res ")
            .tempdir()
            .expect("a temporary folder");
        let toml = fmu_network::topology::NetworkConfig::paper().to_toml_string();
        std::fs::write(dir.path().join(fmu_network::RESOURCE_FILE), toml).expect("writing network.toml");
        Resources { dir }
    }

    pub fn path(&self) -> &Path {
        self.dir.path()
    }

    /// `file:///…`, percent-encoded.
    pub fn uri(&self) -> String {
        format!("file://{}", percent_encode(self.path()))
    }

    /// `file:/…`, percent-encoded.
    pub fn uri_single_slash(&self) -> String {
        format!("file:{}", percent_encode(self.path()))
    }
}

pub fn percent_encode(p: &Path) -> String {
    let s = p.to_str().expect("temporary paths are UTF-8");
    let mut out = String::new();
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

// ---------------------------------------------------------------------------------------
// One instance.

/// How to call fmi2Instantiate.
#[derive(Clone, Debug)]
pub struct Opts {
    pub name: Option<&'static str>,
    pub fmu_type: fmi2Type,
    pub guid: Option<String>,
    /// None: the kind's default (a resources folder for the network, NULL otherwise).
    pub resource_uri: Option<Option<String>>,
    pub functions: bool,
    pub logger: bool,
    pub logging_on: bool,
}

impl Default for Opts {
    fn default() -> Self {
        Opts {
            name: Some("inst"),
            fmu_type: FMI2_CO_SIMULATION,
            guid: None,
            resource_uri: None,
            functions: true,
            logger: true,
            logging_on: true,
        }
    }
}

/// An instance with a safe call interface; freed on drop. The statuses are returned raw.
pub struct Inst {
    pub kind: Kind,
    pub api: &'static Api,
    pub c: fmi2Component,
    /// The logger's componentEnvironment; boxed so that its address is stable.
    pub sink: Box<Sink>,
    pub _resources: Option<Resources>,
}

impl Drop for Inst {
    fn drop(&mut self) {
        // SAFETY: `c` came from fmi2Instantiate of this library and is freed exactly once.
        unsafe { (self.api.fmi2FreeInstance)(self.c) };
    }
}

pub fn cstring(s: &str) -> CString {
    CString::new(s).expect("no NUL in test strings")
}

impl Inst {
    pub fn new(kind: Kind) -> Inst {
        Inst::try_new(kind, &Opts::default())
            .unwrap_or_else(|log| panic!("fmi2Instantiate of {kind:?} failed: {log:#?}"))
    }

    /// fmi2Instantiate; the messages logged on failure.
    pub fn try_new(kind: Kind, o: &Opts) -> Result<Inst, Vec<LogEntry>> {
        Inst::try_new_on(kind.api(), kind, o)
    }

    /// fmi2Instantiate of `api`, a library of model `kind` (another copy of it, e.g. the
    /// binary of an unpacked archive).
    pub fn try_new_on(api: &'static Api, kind: Kind, o: &Opts) -> Result<Inst, Vec<LogEntry>> {
        let sink: Box<Sink> = Box::default();
        let resources = (kind == Kind::Network && o.resource_uri.is_none()).then(Resources::paper);
        let uri = match (&o.resource_uri, &resources) {
            (Some(u), _) => u.clone(),
            (None, Some(r)) => Some(r.uri()),
            (None, None) if kind == Kind::Container => Some(container_fmu().uri()),
            (None, None) => None,
        };
        let uri = uri.map(|u| cstring(&u));
        let name = o.name.map(cstring);
        let guid = cstring(o.guid.as_deref().unwrap_or(&kind.desc().guid));
        // Freed right after the call: the FMU must copy it (docs/fmi-notes.md#exporting).
        let functions = Box::new(callbacks(&sink, o.logger));
        let fp: *const fmi2CallbackFunctions = if o.functions { &*functions } else { ptr::null() };
        // SAFETY: every pointer is NULL (where the test wants it) or a valid NUL-terminated
        // string / callbacks struct that outlives the call; the sink outlives the instance.
        let c = unsafe {
            (api.fmi2Instantiate)(
                name.as_ref().map_or(ptr::null(), |n| n.as_ptr()),
                o.fmu_type,
                guid.as_ptr(),
                uri.as_ref().map_or(ptr::null(), |u| u.as_ptr()),
                fp,
                0,
                fmi2Boolean::from(o.logging_on),
            )
        };
        drop(functions);
        if c.is_null() {
            return Err(take(&sink));
        }
        Ok(Inst {
            kind,
            api,
            c,
            sink,
            _resources: resources,
        })
    }

    /// Instantiated, set up from T0 without stop time and initialized.
    pub fn initialized(kind: Kind) -> Inst {
        let i = Inst::new(kind);
        i.init();
        i
    }

    pub fn take_log(&self) -> Vec<LogEntry> {
        take(&self.sink)
    }

    /// Asserts that an error message containing every `needle` was logged since the last
    /// take, and that it named this instance.
    pub fn assert_logged(&self, needles: &[&str]) {
        let log = self.take_log();
        assert!(
            log.iter().any(|e| e.status >= fmi2Error
                && e.instance == "inst"
                && needles.iter().all(|n| e.message.contains(n))),
            "{:?}: expected an error message containing {needles:?}, got {log:#?}",
            self.kind
        );
    }

    pub fn setup(&self, start: f64, stop: Option<f64>) -> fmi2Status {
        // SAFETY: `c` is a live instance of this library.
        unsafe {
            (self.api.fmi2SetupExperiment)(
                self.c,
                0,
                0.0,
                start,
                fmi2Boolean::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn enter(&self) -> fmi2Status {
        // SAFETY: `c` is a live instance of this library.
        unsafe { (self.api.fmi2EnterInitializationMode)(self.c) }
    }

    pub fn exit(&self) -> fmi2Status {
        // SAFETY: `c` is a live instance of this library.
        unsafe { (self.api.fmi2ExitInitializationMode)(self.c) }
    }

    pub fn terminate(&self) -> fmi2Status {
        // SAFETY: `c` is a live instance of this library.
        unsafe { (self.api.fmi2Terminate)(self.c) }
    }

    pub fn reset(&self) -> fmi2Status {
        // SAFETY: `c` is a live instance of this library.
        unsafe { (self.api.fmi2Reset)(self.c) }
    }

    pub fn init_with(&self, stop: Option<f64>) {
        assert_eq!(self.setup(T0, stop), fmi2OK, "{:?}", self.take_log());
        assert_eq!(self.enter(), fmi2OK, "{:?}", self.take_log());
        assert!(self.exit() <= fmi2Warning, "{:?}", self.take_log());
    }

    pub fn init(&self) {
        self.init_with(None);
    }

    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: `c` is a live instance of this library.
        unsafe { (self.api.fmi2DoStep)(self.c, t, h, 1) }
    }

    pub fn get_real(&self, vrs: &[fmi2ValueReference]) -> (fmi2Status, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        // SAFETY: both arrays hold vrs.len() elements.
        let st = unsafe { (self.api.fmi2GetReal)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (st, out)
    }

    /// One Real, asserting the call succeeds.
    pub fn real(&self, vr: fmi2ValueReference) -> f64 {
        let (st, v) = self.get_real(&[vr]);
        assert_eq!(st, fmi2OK, "fmi2GetReal({vr}): {:?}", self.take_log());
        v[0]
    }

    /// The bit patterns of `vrs`, asserting the call succeeds.
    pub fn bits(&self, vrs: &[fmi2ValueReference]) -> Vec<u64> {
        let (st, v) = self.get_real(vrs);
        assert_eq!(st, fmi2OK, "fmi2GetReal: {:?}", self.take_log());
        v.iter().map(|x| x.to_bits()).collect()
    }

    pub fn set_real(&self, vrs: &[fmi2ValueReference], vals: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), vals.len());
        // SAFETY: both arrays hold vrs.len() elements.
        unsafe { (self.api.fmi2SetReal)(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }

    pub fn get_integer(&self, vrs: &[fmi2ValueReference]) -> (fmi2Status, Vec<i32>) {
        let mut out = vec![0; vrs.len()];
        // SAFETY: both arrays hold vrs.len() elements.
        let st = unsafe { (self.api.fmi2GetInteger)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (st, out)
    }

    pub fn set_integer(&self, vrs: &[fmi2ValueReference], vals: &[i32]) -> fmi2Status {
        assert_eq!(vrs.len(), vals.len());
        // SAFETY: both arrays hold vrs.len() elements.
        unsafe { (self.api.fmi2SetInteger)(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }

    pub fn get_boolean(&self, vrs: &[fmi2ValueReference]) -> (fmi2Status, Vec<bool>) {
        let mut out: Vec<fmi2Boolean> = vec![0; vrs.len()];
        // SAFETY: both arrays hold vrs.len() elements.
        let st = unsafe { (self.api.fmi2GetBoolean)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (st, out.into_iter().map(|b| b != 0).collect())
    }

    pub fn set_boolean(&self, vrs: &[fmi2ValueReference], vals: &[bool]) -> fmi2Status {
        assert_eq!(vrs.len(), vals.len());
        let vals: Vec<fmi2Boolean> = vals.iter().map(|&b| fmi2Boolean::from(b)).collect();
        // SAFETY: both arrays hold vrs.len() elements.
        unsafe { (self.api.fmi2SetBoolean)(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }

    pub fn get_string(&self, vr: fmi2ValueReference) -> (fmi2Status, Option<String>) {
        let mut out: fmi2String = ptr::null();
        // SAFETY: one value reference, one output slot; the returned string is read before
        // the next call on this instance (it is valid until then).
        let st = unsafe { (self.api.fmi2GetString)(self.c, &vr, 1, &mut out) };
        (st, (st == fmi2OK).then(|| c_text(out)))
    }

    pub fn set_string(&self, vr: fmi2ValueReference, value: &str) -> fmi2Status {
        let s = cstring(value);
        let p = s.as_ptr();
        // SAFETY: one value reference, one valid C string.
        unsafe { (self.api.fmi2SetString)(self.c, &vr, 1, &p) }
    }

    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> fmi2Status {
        let cs: Vec<CString> = categories.iter().map(|c| cstring(c)).collect();
        let ps: Vec<fmi2String> = cs.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `ps` holds categories.len() valid C strings.
        unsafe { (self.api.fmi2SetDebugLogging)(self.c, fmi2Boolean::from(on), ps.len(), ps.as_ptr()) }
    }

    pub fn last_successful_time(&self) -> f64 {
        let mut t = f64::NAN;
        // SAFETY: one writable f64.
        let st = unsafe { (self.api.fmi2GetRealStatus)(self.c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) };
        assert_eq!(st, fmi2OK);
        t
    }

    pub fn get_state(&self, s: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: `s` is a writable slot holding NULL or a state of this instance.
        unsafe { (self.api.fmi2GetFMUstate)(self.c, s) }
    }

    /// The FMU checks `s` against its live states before using it, which is exactly what
    /// the bogus-pointer tests exercise; it never dereferences a pointer it did not make.
    pub fn set_state(&self, s: fmi2FMUstate) -> fmi2Status {
        // SAFETY: see above.
        unsafe { (self.api.fmi2SetFMUstate)(self.c, s) }
    }

    pub fn free_state(&self, s: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: `s` is a writable slot; the FMU checks its content as in `set_state`.
        unsafe { (self.api.fmi2FreeFMUstate)(self.c, s) }
    }

    pub fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        // SAFETY: one writable usize; `s` is checked by the FMU as in `set_state`.
        let st = unsafe { (self.api.fmi2SerializedFMUstateSize)(self.c, s, &mut size) };
        assert_eq!(st, fmi2OK, "{:?}", self.take_log());
        assert!(size > 0);
        let mut buf = vec![0u8; size];
        // SAFETY: `buf` has `size` writable bytes.
        let st = unsafe { (self.api.fmi2SerializeFMUstate)(self.c, s, buf.as_mut_ptr().cast(), size) };
        assert_eq!(st, fmi2OK, "{:?}", self.take_log());
        buf
    }

    pub fn deserialize(&self, bytes: &[u8], s: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: `bytes` has bytes.len() readable bytes; `s` is a writable slot.
        unsafe { (self.api.fmi2DeSerializeFMUstate)(self.c, bytes.as_ptr().cast(), bytes.len(), s) }
    }

    /// Inputs of step k, different per `salt` (finite, small, varying).
    pub fn drive(&self, k: usize, salt: f64) {
        let ins = self.kind.inputs();
        let vals: Vec<f64> = ins
            .iter()
            .enumerate()
            .map(|(j, _)| 0.05 * (0.37 * j as f64 + salt + 0.02 * k as f64).sin())
            .collect();
        assert_eq!(self.set_real(&ins, &vals), fmi2OK, "{:?}", self.take_log());
    }

    /// Steps k0..k0+n with driven inputs; the bits of every Real variable after each step.
    pub fn run(&self, k0: usize, n: usize, salt: f64) -> Vec<Vec<u64>> {
        let reals = self.kind.reals();
        (k0..k0 + n)
            .map(|k| {
                self.drive(k, salt);
                let st = self.step(tk(k), H);
                assert!(
                    st <= fmi2Warning,
                    "{:?} step {k}: {st} {:?}",
                    self.kind,
                    self.take_log()
                );
                self.bits(&reals)
            })
            .collect()
    }
}
