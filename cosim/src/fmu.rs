//! Importing FMI 2.0 co-simulation FMUs through the `fmi` crate.
//!
//! [`FmuFile::load`] opens a `.fmu` once and checks, before anything is loaded, what the
//! `fmi` crate does not: the archive is a zip with `modelDescription.xml` at its root, the
//! FMU is FMI 2.0 and has a `CoSimulation` element, `binaries/linux64/<modelIdentifier>.so`
//! is there, is an ELF64 library for this machine and exports the FMI functions the master
//! calls. It then unpacks the archive (once, into a temporary folder owned by the
//! [`FmuFile`]) with [`fmi::import::from_path`], whose strict parser must accept the model
//! description too. [`FmuFile::instantiate`] creates any number of co-simulation instances
//! of the unpacked FMU ([`FmuInstance`]: the `fmi` crate's binding of the library, but the
//! orchestrator's own callbacks, which no foreign FMU can crash; see `callbacks`). The
//! extra attributes the `fmi` crate drops (unit, min, max, dependencies) come from our own
//! parse in [`fmi2_model`].
//!
//! An FMI 3.0 FMU and a Model Exchange FMU without `<CoSimulation>` are refused with an
//! error that says what they are and what is supported (FMI 2.0 co-simulation).
//!
//! Every FMU is validated on load ([`fmi2_model::validate`]: the FMI 2.0 schema and the
//! rules of the standard's text, each problem with its line and rule): [`Validation`] says
//! whether an FMU with problems is refused (the default) or loaded with a warning
//! (`--no-validate`). The choice travels with the call ([`FmuFile::load_with`]), never
//! through global state.
//!
//! Every error says which file is wrong, what is wrong with it and what to do.

use std::io::Read;
use std::path::{Path, PathBuf};

use anyhow::Result;
use fmi::fmi2::import::Fmi2Import;

use crate::error::input;
use fmi2_model::{self, ModelDescription, Problem};

/// FMI 2.0 functions a master may call on a co-simulation FMU. fmpy resolves all of them
/// when it loads an FMU.
const FMI2_CS_FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// The functions this orchestrator calls; a binary without one of them is rejected.
const REQUIRED_FUNCTIONS: [&str; 16] = [
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2DoStep",
    "fmi2SetDebugLogging",
];

/// The platform folder of this build.
const PLATFORM: &str = "linux64";

/// What loading does with an FMU whose modelDescription.xml breaks FMI 2.0 (the problems
/// [`fmi2_model::validate`] finds).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Validation {
    /// Refuse it with an input error that lists every problem with its line and rule.
    #[default]
    Strict,
    /// Load it anyway and log the problems as a warning (the CLI's `--no-validate`).
    Warn,
}

/// Most problems an error or warning lists (`orchestrator info` lists them all).
const MAX_LISTED_PROBLEMS: usize = 40;

/// The problems as indented lines, "line N: what is wrong and how to fix it [rule]".
pub fn problem_list(problems: &[Problem], max: usize) -> String {
    let mut s = String::new();
    for p in problems.iter().take(max) {
        s.push_str("\n  ");
        s.push_str(&p.to_string());
    }
    if problems.len() > max {
        s.push_str(&format!(
            "\n  … and {} more (`orchestrator info FMU` lists them all)",
            problems.len() - max
        ));
    }
    s
}

/// "1 problem", "3 problems".
fn count_problems(n: usize) -> String {
    format!("{n} problem{}", if n == 1 { "" } else { "s" })
}

/// FMU files loaded once for many runs of one process.
///
/// A campaign worker runs hundreds of cases over the same few FMU files, and loading one
/// (the checks, unpacking the archive, two parses of its model description, opening the
/// library) is paid again by every run that loads it itself. A run given the cache
/// ([`crate::RunOptions::fmu_cache`]) takes the file already loaded; it still creates its
/// own instances, so nothing of one run's model state reaches another. An entry is reused
/// only while the file's size and modification time are those it was loaded with, under
/// the same [`Validation`]; a failed load is not kept (the next run reports it again).
///
/// An FMU that declares `canBeInstantiatedOnlyOncePerProcess="true"` keeps state in its
/// library's globals, which outlive its instances: it is never kept, so that every run
/// unpacks it afresh and opens a library of its own, and a case cannot see what the
/// previous one left there.
#[derive(Default)]
pub struct FmuCache {
    files: std::sync::Mutex<Vec<CachedFmu>>,
}

struct CachedFmu {
    path: PathBuf,
    stamp: Option<(u64, std::time::SystemTime)>,
    validation: Validation,
    file: std::sync::Arc<FmuFile>,
}

impl std::fmt::Debug for FmuCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmuCache").field("files", &self.len()).finish()
    }
}

/// Size and modification time: what says that a file at a path is the one loaded before.
fn stamp(path: &Path) -> Option<(u64, std::time::SystemTime)> {
    let m = std::fs::metadata(path).ok()?;
    Some((m.len(), m.modified().ok()?))
}

impl FmuCache {
    fn entries(&self) -> std::sync::MutexGuard<'_, Vec<CachedFmu>> {
        // Entries are only pushed and removed whole: a panic elsewhere leaves them usable.
        self.files.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The FMU at `path`, loaded by [`FmuFile::load_with`] the first time (and again when
    /// the file has changed since).
    pub fn load(&self, path: &Path, validation: Validation) -> Result<std::sync::Arc<FmuFile>> {
        let now = stamp(path);
        {
            let mut files = self.entries();
            if let Some(k) = files
                .iter()
                .position(|c| c.path == path && c.validation == validation)
            {
                if now.is_some() && files[k].stamp == now {
                    return Ok(files[k].file.clone());
                }
                files.remove(k);
            }
        }
        let file = std::sync::Arc::new(FmuFile::load_with(path, validation)?);
        if file
            .desc
            .co_simulation
            .as_ref()
            .is_some_and(|cs| cs.can_be_instantiated_only_once_per_process)
        {
            return Ok(file);
        }
        self.entries().push(CachedFmu {
            path: path.to_owned(),
            stamp: now,
            validation,
            file: file.clone(),
        });
        Ok(file)
    }

    /// Drops the entries of `path` (a file about to be deleted); runs holding it keep it
    /// until they end.
    pub fn forget(&self, path: &Path) {
        self.entries().retain(|c| c.path != path);
    }

    /// FMU files held.
    pub fn len(&self) -> usize {
        self.entries().len()
    }

    /// True when no FMU file is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One FMU file, unpacked once; instances are created from it.
pub struct FmuFile {
    path: PathBuf,
    desc: ModelDescription,
    import: Fmi2Import,
    /// What the validation of modelDescription.xml found (empty for a valid FMU, or with
    /// [`Validation::Warn`]).
    problems: Vec<Problem>,
    /// FMI functions of the standard set the binary does not export (warned about).
    pub missing_optional: Vec<&'static str>,
}

impl std::fmt::Debug for FmuFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmuFile")
            .field("path", &self.path)
            .field("model", &self.desc.model_name)
            .finish()
    }
}

/// Reads and checks an FMU's modelDescription.xml and archive layout without unpacking or
/// loading anything. Used by [`FmuFile::load`] and by `orchestrator info`.
pub fn inspect(path: &Path) -> Result<(ModelDescription, Vec<String>)> {
    let shown = path.display();
    let file = match std::fs::File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(input(format!(
                "FMU file {shown} does not exist; check the path (paths in a scenario file are \
                 relative to the scenario file)"
            )))
        }
        Err(e) => return Err(input(format!("cannot open FMU file {shown}: {e}"))),
    };
    if path.is_dir() {
        return Err(input(format!(
            "{shown} is a folder; give the .fmu file (a zip archive), not an unpacked FMU"
        )));
    }
    let mut archive = zip::ZipArchive::new(file).map_err(|e| {
        input(format!(
            "{shown} is not an FMU: it is not a zip archive ({e}); an FMU is a zip file with \
             modelDescription.xml at its root"
        ))
    })?;
    let names: Vec<String> = archive.file_names().map(str::to_owned).collect();
    let xml = {
        let mut entry = archive.by_name("modelDescription.xml").map_err(|_| {
            input(format!(
                "{shown} has no modelDescription.xml at the root of the archive; every FMU needs \
                 one (zip the FMU's folder contents, not the folder itself)"
            ))
        })?;
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).map_err(|e| {
            input(format!(
                "{shown}: cannot read modelDescription.xml from the archive: {e}"
            ))
        })?;
        String::from_utf8(bytes).map_err(|_| {
            input(format!(
                "{shown}: modelDescription.xml is not valid UTF-8; save it as UTF-8"
            ))
        })?
    };
    let desc = fmi2_model::parse(&xml).map_err(|e| {
        input(format!(
            "{shown}: modelDescription.xml is malformed: {e}; fix the file (it must follow the \
             FMI 2.0 schema) or re-export the FMU"
        ))
    })?;
    check_fmi_version(path, &xml, &desc)?;
    Ok((desc, names))
}

/// What the orchestrator supports, for the messages about FMUs it cannot run.
const SUPPORTED: &str = "the orchestrator supports FMI 2.0 co-simulation FMUs only";

/// Refuses an FMU of another FMI version, saying which it is.
fn check_fmi_version(path: &Path, xml: &str, desc: &ModelDescription) -> Result<()> {
    let shown = path.display();
    let version = desc.fmi_version.trim();
    if version.starts_with("2.") {
        return Ok(());
    }
    // the line of the attribute, for the message
    let line = xml
        .find("fmiVersion=")
        .map(|at| 1 + xml[..at].matches('\n').count());
    let at = line.map_or_else(String::new, |l| format!(", line {l}"));
    if version.is_empty() {
        return Err(input(format!(
            "{shown}: modelDescription.xml has no fmiVersion attribute{at}; an FMI 2.0 FMU says \
             fmiVersion=\"2.0\" ({SUPPORTED}): fix the file or re-export the FMU as FMI 2.0 \
             co-simulation"
        )));
    }
    let major = version.split('.').next().unwrap_or(version);
    let what = match major {
        "1" | "3" => format!("an FMI {major}.0 FMU"),
        _ => "not an FMI 2.0 FMU".to_owned(),
    };
    Err(input(format!(
        "{shown} is {what} (modelDescription.xml{at}: fmiVersion=\"{}\"); {SUPPORTED}: export \
         the model as FMI 2.0 co-simulation",
        desc.fmi_version
    )))
}

/// Why an FMU without `<CoSimulation>` cannot run: what it is and what is supported.
pub(crate) fn no_co_simulation(path: &Path, desc: &ModelDescription) -> String {
    let shown = path.display();
    let what = match &desc.model_exchange {
        Some(_) => {
            "is a Model Exchange FMU: its modelDescription.xml has <ModelExchange> but \
                    no <CoSimulation> element"
        }
        None => "has neither <CoSimulation> nor <ModelExchange> in its modelDescription.xml",
    };
    format!(
        "{shown} {what}; {SUPPORTED}: export it with FMI 2.0 co-simulation support (a \
         co-simulation FMU brings its own solver)"
    )
}

impl FmuFile {
    /// Opens, checks, validates and unpacks an FMU (see the module documentation),
    /// refusing one whose modelDescription.xml breaks FMI 2.0 ([`Validation::Strict`]).
    pub fn load(path: &Path) -> Result<FmuFile> {
        Self::load_with(path, Validation::Strict)
    }

    /// [`FmuFile::load`], with `validation` saying what to do with an FMU whose
    /// modelDescription.xml breaks FMI 2.0.
    ///
    /// Order of the checks: the archive and the model description (FMI version,
    /// co-simulation), the binary, then the `fmi` crate's parser (which must accept the file
    /// whatever `validation` says: without it nothing can be instantiated), then the
    /// validation.
    pub fn load_with(path: &Path, validation: Validation) -> Result<FmuFile> {
        let shown = path.display();
        let (desc, names) = inspect(path)?;
        let Some(cs) = &desc.co_simulation else {
            return Err(input(no_co_simulation(path, &desc)));
        };
        let lib = format!("binaries/{PLATFORM}/{}.so", cs.model_identifier);
        if !names.iter().any(|n| n == &lib) {
            let mut found: Vec<&str> = names
                .iter()
                .filter(|n| n.starts_with("binaries/") && !n.ends_with('/'))
                .map(String::as_str)
                .collect();
            found.sort_unstable();
            let found = if found.is_empty() {
                "it has no binaries at all (a source-only FMU needs compiling first)".to_string()
            } else {
                format!("it has: {}", found.join(", "))
            };
            return Err(input(format!(
                "{shown} has no binary for {PLATFORM}: {lib} is missing ({found}); the file \
                 name must be the modelIdentifier \"{}\" of <CoSimulation>; re-export the FMU \
                 for Linux x86-64",
                cs.model_identifier
            )));
        }
        let bytes = {
            let file =
                std::fs::File::open(path).map_err(|e| input(format!("cannot open FMU file {shown}: {e}")))?;
            let mut archive = zip::ZipArchive::new(file)
                .map_err(|e| input(format!("{shown} is not a zip archive: {e}")))?;
            let mut entry = archive
                .by_name(&lib)
                .map_err(|e| input(format!("{shown}: cannot read {lib}: {e}")))?;
            let mut bytes = Vec::new();
            entry
                .read_to_end(&mut bytes)
                .map_err(|e| input(format!("{shown}: cannot read {lib}: {e}")))?;
            bytes
        };
        let elf = crate::elf::read(&bytes).map_err(|e| {
            input(format!(
                "{shown}: {lib} cannot be loaded: {e}; re-export the FMU with a Linux x86-64 \
                 shared library"
            ))
        })?;
        if let Some(host) = crate::elf::host_machine() {
            if elf.machine != host {
                return Err(input(format!(
                    "{shown}: {lib} is built for {}, this machine is {}; re-export the FMU for \
                     this platform",
                    crate::elf::machine_name(elf.machine),
                    crate::elf::machine_name(host)
                )));
            }
        }
        let mut missing_optional = Vec::new();
        if let Some(exported) = &elf.exported {
            let missing: Vec<&str> = REQUIRED_FUNCTIONS
                .iter()
                .copied()
                .filter(|f| !exported.contains(*f))
                .collect();
            if !missing.is_empty() {
                return Err(input(format!(
                    "{shown}: {lib} does not export the FMI 2.0 function(s) {}; every FMI 2.0 \
                     co-simulation FMU must export all 34 fmi2* functions (check with \
                     `nm -D --defined-only`) — re-export the FMU",
                    missing.join(", ")
                )));
            }
            missing_optional = FMI2_CS_FUNCTIONS
                .iter()
                .copied()
                .filter(|f| !exported.contains(*f))
                .collect();
            if !missing_optional.is_empty() {
                log::warn!(
                    "{shown}: {lib} does not export {}; the orchestrator does not call them, \
                     but other tools (fmpy) refuse such an FMU",
                    missing_optional.join(", ")
                );
            }
        }
        let problems = fmi2_model::validate(&desc);
        // what the validation found, for the errors of the fmi crate's parser
        let found = if problems.is_empty() {
            String::new()
        } else {
            format!(
                "; the validation found {}:{}",
                count_problems(problems.len()),
                problem_list(&problems, MAX_LISTED_PROBLEMS)
            )
        };
        let import = guarded(|| fmi::import::from_path::<Fmi2Import>(path))
            .map_err(|panic| {
                input(format!(
                    "{shown}: the fmi crate failed while reading the FMU ({panic}); the \
                     modelDescription.xml is probably not valid FMI 2.0{found}"
                ))
            })?
            .map_err(|e| match e {
                fmi::Error::Schema(e) => input(format!(
                    "{shown}: the fmi crate's parser rejects modelDescription.xml: {e}; the file \
                     must follow the FMI 2.0 schema (an unknown attribute or element, or a value \
                     of the wrong type), even with --no-validate{found}"
                )),
                other => input(format!("{shown}: cannot unpack the FMU: {other}")),
            })?;
        let theirs = fmi::traits::FmiImport::model_description(&import).num_variables();
        if theirs != desc.variables.len() {
            return Err(input(format!(
                "{shown}: modelDescription.xml has {} ScalarVariables but the fmi crate read \
                 {theirs}; check the file for misplaced elements",
                desc.variables.len()
            )));
        }
        if !problems.is_empty() {
            let list = problem_list(&problems, MAX_LISTED_PROBLEMS);
            let n = count_problems(problems.len());
            match validation {
                Validation::Strict => {
                    return Err(input(format!(
                        "{shown}: modelDescription.xml does not follow FMI 2.0 ({n}):{list}\nfix \
                         the file or re-export the FMU; to run it anyway, give --no-validate"
                    )))
                }
                Validation::Warn => log::warn!(
                    "{shown}: modelDescription.xml does not follow FMI 2.0 ({n}); running it \
                     anyway, as --no-validate asks:{list}"
                ),
            }
        }
        Ok(FmuFile {
            path: path.to_owned(),
            desc,
            import,
            problems,
            missing_optional,
        })
    }

    /// What the validation of modelDescription.xml found (only with [`Validation::Warn`]
    /// can it be non-empty).
    pub fn problems(&self) -> &[Problem] {
        &self.problems
    }

    /// The FMU file.
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// The parsed model description.
    pub fn desc(&self) -> &ModelDescription {
        &self.desc
    }

    /// Creates a co-simulation instance called `name`, with the orchestrator's own
    /// callbacks (see [`FmuInstance`]).
    pub fn instantiate(&self, name: &str, logging_on: bool) -> Result<FmuInstance> {
        use fmi::traits::FmiImport as _;
        let shown = self.path.display();
        if name.contains('\0') {
            return Err(input(format!("instance name {name:?} contains a NUL character")));
        }
        take_fmu_errors(name); // forget what an earlier instance of that name said
        let id = self
            .desc
            .co_simulation
            .as_ref()
            .map(|cs| cs.model_identifier.as_str())
            .unwrap_or_default();
        let binding = guarded(|| self.import.binding(id))
            .map_err(|panic| {
                input(format!(
                    "instance '{name}' of {shown}: loading the binary failed: {panic}"
                ))
            })?
            .map_err(|e| match e {
                fmi::Error::LibLoading { source } => input(format!(
                    "instance '{name}': cannot load the binary of {shown}: {source}; a library it \
                     needs may be missing on this machine (check with `ldd`)"
                )),
                other => input(format!("instance '{name}' of {shown}: {other}")),
            })?;
        let resources = guarded(|| self.import.canonical_resource_path_string()).map_err(|panic| {
            input(format!(
                "instance '{name}' of {shown}: no resource location for the unpacked FMU: {panic}"
            ))
        })?;
        let res = guarded(|| FmuInstance::new(binding, name, &self.desc.guid, &resources, logging_on))
            .map_err(|panic| {
                input(format!(
                    "instance '{name}' of {shown}: instantiation failed: {panic}"
                ))
            })?;
        let said = fmu_error_detail(name);
        res.map_err(|e| match e {
            instance::NewError::Null => input(format!(
                "instance '{name}': fmi2Instantiate of {shown} returned NULL: the binary rejected \
                 the GUID/instantiation (the GUID in modelDescription.xml is {}); {}; if the GUIDs \
                 differ, the binary and modelDescription.xml come from different builds: \
                 re-export the FMU",
                self.desc.guid,
                said.as_deref().map_or_else(
                    || "the FMU's log says why".to_owned(),
                    |m| format!("the FMU said: {m}")
                )
            )),
            instance::NewError::Other(m) => input(format!("instance '{name}' of {shown}: {m}")),
        })
    }
}

// ---------------------------------------------------------------------------------------
// What the FMUs say when they fail.

/// Most FMU error messages kept per thread (the oldest are dropped).
const MAX_FMU_ERRORS: usize = 16;
/// Longest FMU error message kept, in bytes.
const MAX_FMU_ERROR_LEN: usize = 400;

thread_local! {
    /// (instance name, message) of the error-level messages FMUs logged on this thread.
    /// The FMU calls its logger on the thread that called it, and the master checks a
    /// call's status on that same thread, so a failure finds what its own FMU said even
    /// when instances are stepped on several threads or several runs share the process.
    static FMU_ERRORS: std::cell::RefCell<Vec<(String, String)>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Remembers an error message of FMU instance `instance` (for [`FmuLogCapture`]).
fn record_fmu_error(instance: &str, message: &str) {
    let mut msg = message.trim().to_owned();
    if msg.len() > MAX_FMU_ERROR_LEN {
        let mut end = MAX_FMU_ERROR_LEN;
        while !msg.is_char_boundary(end) {
            end -= 1;
        }
        msg.truncate(end);
        msg.push('…');
    }
    FMU_ERRORS.with(|e| {
        let mut e = e.borrow_mut();
        if e.len() >= MAX_FMU_ERRORS {
            e.remove(0);
        }
        e.push((instance.to_owned(), msg));
    });
}

/// The error messages instance `instance` logged on this thread since the last call, oldest
/// first; they are forgotten.
fn take_fmu_errors(instance: &str) -> Vec<String> {
    FMU_ERRORS.with(|e| {
        let mut e = e.borrow_mut();
        let (mine, rest): (Vec<_>, Vec<_>) = e.drain(..).partition(|(i, _)| i == instance);
        *e = rest;
        mine.into_iter().map(|(_, m)| m).collect()
    })
}

/// [`take_fmu_errors`] joined with `"; "`, or `None`.
pub(crate) fn fmu_error_detail(instance: &str) -> Option<String> {
    let msgs = take_fmu_errors(instance);
    (!msgs.is_empty()).then(|| msgs.join("; "))
}

/// A `log` backend wrapper that remembers the error-level messages the FMUs log (the `fmi`
/// crate forwards them with module path `logger` and the instance name as target), so that
/// a failure can say what the FMU reported, and passes every record on to `inner`. The
/// `fmi` crate calls the logger directly, past the `log` crate's level filter, so the
/// messages are captured whatever the verbosity.
struct FmuLogCapture<L> {
    inner: L,
}

impl<L: log::Log> log::Log for FmuLogCapture<L> {
    fn enabled(&self, metadata: &log::Metadata<'_>) -> bool {
        self.inner.enabled(metadata)
    }

    fn log(&self, record: &log::Record<'_>) {
        if record.module_path() == Some("logger") && record.level() == log::Level::Error {
            record_fmu_error(record.target(), &record.args().to_string());
        }
        if self.inner.enabled(record.metadata()) {
            self.inner.log(record);
        }
    }

    fn flush(&self) {
        self.inner.flush();
    }
}

/// Installs `inner` as the `log` backend, behind a wrapper that keeps the error-level
/// messages the FMUs log so that a failure can say what its FMU reported (the CLI does this
/// with its env_logger); `max_level` is the verbosity of `inner`. Returns false if a logger
/// was installed already.
pub fn install_logger<L: log::Log + 'static>(inner: L, max_level: log::LevelFilter) -> bool {
    let ok = log::set_boxed_logger(Box::new(FmuLogCapture { inner })).is_ok();
    if ok {
        log::set_max_level(max_level);
    }
    ok
}

/// Runs `f`, turning a panic inside it (the `fmi` crate panics on some malformed input) into
/// an error message.
pub(crate) fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|p| {
        if let Some(s) = p.downcast_ref::<&str>() {
            (*s).to_owned()
        } else if let Some(s) = p.downcast_ref::<String>() {
            s.clone()
        } else {
            "panic".to_owned()
        }
    })
}

// ---------------------------------------------------------------------------------------
// The callbacks a foreign FMU is given, and the instances that give them.

pub use fmi::fmi2::instance::{CoSimulation, Common};
pub use instance::FmuInstance;

/// The `fmi2CallbackFunctions` of every instance the orchestrator creates.
///
/// The `fmi` crate gives an FMU its own callbacks, with no way to choose others: a logger
/// that panics (which aborts the process, the panic cannot unwind through C) on a status
/// outside `fmi2Status` and reads NULL pointers, a C shim that passes the FMU's format
/// string and arguments to `vsnprintf` unchecked (a NULL format, or a `%s` without its
/// argument, crashes it), and no `stepFinished` function (a rogue FMU calling it jumps to
/// address 0). These are ours:
///
/// * `logger`: a variadic C function, which stable Rust cannot define; on x86-64 a small
///   assembly trampoline saves the argument registers and hands them to Rust, which
///   formats the message with its own `printf` interpreter. Every pointer the FMU passes
///   (instance name, format, `%s` arguments) and every argument read from the caller's
///   stack is copied through the kernel (`process_vm_readv`, or a pipe where that is
///   forbidden), which reports an unreadable address instead of faulting; `%n` writes
///   nothing; a status outside `fmi2Status` is logged as a warning that says so; messages
///   are cut at 8 KiB and their control characters escaped. On other architectures the
///   `fmi` crate's logger is used.
/// * `allocateMemory` / `freeMemory`: `calloc` and `free`.
/// * `stepFinished`: logs that the FMU called it (the orchestrator never runs a step
///   asynchronously) and does nothing else.
/// * `componentEnvironment`: NULL; nothing the FMU passes back is trusted.
mod callbacks {
    // elsewhere the fmi crate's logger is used, and the formatting is not
    #![cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]

    use std::ffi::{c_char, c_int, c_ulong, c_void, CString};

    use fmi::fmi2::binding::{fmi2CallbackFunctions, fmi2ComponentEnvironment, fmi2Status, fmi2String};

    /// Longest message shown, in bytes; a longer one is cut and says so.
    pub(super) const MAX_MESSAGE: usize = 8 * 1024;
    /// Longest instance name read from an FMU.
    const MAX_NAME: usize = 256;
    /// Most arguments one message may consume (a format with more directives shows `(?)`).
    const MAX_ARGS: usize = 64;
    /// Largest field width or precision honoured.
    const MAX_WIDTH: usize = 1024;

    extern "C" {
        fn calloc(nobj: usize, size: usize) -> *mut c_void;
        fn free(obj: *mut c_void);
        fn process_vm_readv(
            pid: c_int,
            local: *const IoVec,
            liovcnt: c_ulong,
            remote: *const IoVec,
            riovcnt: c_ulong,
            flags: c_ulong,
        ) -> isize;
        fn pipe2(fds: *mut c_int, flags: c_int) -> c_int;
        fn write(fd: c_int, buf: *const c_void, n: usize) -> isize;
        fn read(fd: c_int, buf: *mut c_void, n: usize) -> isize;
        fn close(fd: c_int) -> c_int;
        fn snprintf(buf: *mut c_char, n: usize, format: *const c_char, ...) -> c_int;
    }

    #[cfg(target_arch = "x86_64")]
    extern "C" {
        /// The trampoline below.
        fn cosim_fmi2_logger(
            env: fmi2ComponentEnvironment,
            instance: fmi2String,
            status: fmi2Status,
            category: fmi2String,
            message: fmi2String,
            ...
        );
    }

    /// `struct iovec`.
    #[repr(C)]
    struct IoVec {
        base: *mut c_void,
        len: usize,
    }

    const EFAULT: i32 = 14;
    const O_CLOEXEC: c_int = 0o2_000_000;
    const PAGE: usize = 4096;

    /// The callbacks (see the module documentation).
    pub(super) fn functions() -> fmi2CallbackFunctions {
        fmi2CallbackFunctions {
            logger: Some(logger()),
            allocateMemory: Some(calloc),
            freeMemory: Some(free),
            stepFinished: Some(step_finished),
            componentEnvironment: std::ptr::null_mut(),
        }
    }

    type Logger =
        unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);

    #[cfg(target_arch = "x86_64")]
    fn logger() -> Logger {
        cosim_fmi2_logger
    }

    #[cfg(not(target_arch = "x86_64"))]
    fn logger() -> Logger {
        fmi::fmi2::binding::logger::callback_logger_handler
    }

    /// Copies `buf.len()` bytes (within one page) from address `addr` of this process, or
    /// returns false when they are not readable, without touching the memory directly: a
    /// bad pointer from an FMU then cannot crash the process.
    fn copy_from(addr: usize, buf: &mut [u8]) -> bool {
        if addr == 0 {
            return false;
        }
        let local = IoVec {
            base: buf.as_mut_ptr().cast(),
            len: buf.len(),
        };
        let remote = IoVec {
            base: addr as *mut c_void,
            len: buf.len(),
        };
        // SAFETY: the kernel writes at most `local.len` bytes into `buf` and reads the
        // remote range itself, failing with EFAULT where it is not mapped readable.
        let n = unsafe { process_vm_readv(std::process::id() as c_int, &local, 1, &remote, 1, 0) };
        if n >= 0 {
            return n as usize == buf.len();
        }
        match std::io::Error::last_os_error().raw_os_error() {
            Some(EFAULT) => false,
            // process_vm_readv forbidden (seccomp) or missing: a pipe checks the same way
            _ => copy_through_pipe(addr, buf),
        }
    }

    /// [`copy_from`] through a pipe: `write` fails with EFAULT on an unreadable source.
    fn copy_through_pipe(addr: usize, buf: &mut [u8]) -> bool {
        let mut fds = [-1 as c_int; 2];
        // SAFETY: `fds` has room for the two descriptors pipe2 writes.
        if unsafe { pipe2(fds.as_mut_ptr(), O_CLOEXEC) } != 0 {
            return false;
        }
        // SAFETY: write only reads `buf.len()` (≤ one page, less than a pipe holds, so it
        // does not block) bytes at `addr`, checked by the kernel; read writes at most
        // `buf.len()` bytes into `buf`; both descriptors are ours and closed here.
        unsafe {
            let w = write(fds[1], addr as *const c_void, buf.len());
            let ok =
                w >= 0 && w as usize == buf.len() && read(fds[0], buf.as_mut_ptr().cast(), buf.len()) == w;
            close(fds[0]);
            close(fds[1]);
            ok
        }
    }

    /// A C string an FMU handed over.
    #[derive(Debug, PartialEq, Eq)]
    pub(super) enum Foreign {
        Null,
        Unreadable,
        /// Its bytes (at most the limit asked for), and whether it went on (longer than the
        /// limit, or unterminated before unreadable memory).
        Text(Vec<u8>, bool),
    }

    /// Reads the NUL-terminated string at `ptr`, at most `max` bytes of it.
    pub(super) fn read_c_string(ptr: *const c_char, max: usize) -> Foreign {
        let mut addr = ptr as usize;
        if addr == 0 {
            return Foreign::Null;
        }
        let mut out = Vec::new();
        let mut page = [0u8; PAGE];
        loop {
            // one byte beyond `max` tells whether the string goes on
            let want = (PAGE - addr % PAGE).min(max + 1 - out.len());
            if !copy_from(addr, &mut page[..want]) {
                return if out.is_empty() {
                    Foreign::Unreadable
                } else {
                    Foreign::Text(out, true)
                };
            }
            if let Some(nul) = page[..want].iter().position(|&b| b == 0) {
                out.extend_from_slice(&page[..nul]);
                return Foreign::Text(out, false);
            }
            out.extend_from_slice(&page[..want]);
            if out.len() > max {
                out.truncate(max);
                return Foreign::Text(out, true);
            }
            addr += want;
        }
    }

    fn read_u64(addr: usize) -> Option<u64> {
        let mut b = [0u8; 8];
        // the overflow area is 8-byte aligned: 8 bytes never cross a page
        copy_from(addr, &mut b).then(|| u64::from_ne_bytes(b))
    }

    /// What the trampoline saved: the six integer argument registers, the eight vector
    /// registers and the address of the arguments on the stack (System V x86-64).
    #[repr(C)]
    pub(super) struct Saved {
        gp: [u64; 6],
        fp: [[u64; 2]; 8],
        overflow: usize,
    }

    /// `va_arg` over [`Saved`]: the logger's five named arguments took five integer
    /// registers, so the variadic ones start with the sixth.
    struct Args<'a> {
        saved: &'a Saved,
        gp: usize,
        fp: usize,
        overflow: usize,
        taken: usize,
    }

    impl Args<'_> {
        fn new(saved: &Saved) -> Args<'_> {
            Args {
                saved,
                gp: 5,
                fp: 0,
                overflow: saved.overflow,
                taken: 0,
            }
        }

        fn count(&mut self) -> bool {
            self.taken += 1;
            self.taken <= MAX_ARGS
        }

        fn int(&mut self) -> Option<u64> {
            if !self.count() {
                return None;
            }
            if self.gp < self.saved.gp.len() {
                self.gp += 1;
                return Some(self.saved.gp[self.gp - 1]);
            }
            let v = read_u64(self.overflow);
            self.overflow += 8;
            v
        }

        fn float(&mut self) -> Option<f64> {
            if !self.count() {
                return None;
            }
            if self.fp < self.saved.fp.len() {
                self.fp += 1;
                return Some(f64::from_bits(self.saved.fp[self.fp - 1][0]));
            }
            let v = read_u64(self.overflow).map(f64::from_bits);
            self.overflow += 8;
            v
        }

        /// A `long double`: 16 bytes in memory, 16-aligned (not interpreted).
        fn skip_long_double(&mut self) {
            if self.count() {
                self.overflow = self.overflow.div_ceil(16) * 16 + 16;
            }
        }
    }

    /// One argument for [`c_format`].
    enum CArg {
        Int(i64),
        Uint(u64),
        Float(f64),
        Ptr(usize),
    }

    /// `snprintf` with a format we built (one conversion, matching `arg`).
    fn c_format(spec: &str, arg: CArg) -> Vec<u8> {
        let Ok(fmt) = CString::new(spec) else {
            return Vec::new();
        };
        let mut buf = vec![0u8; 2 * MAX_WIDTH + 512];
        let (p, n) = (buf.as_mut_ptr().cast::<c_char>(), buf.len());
        // SAFETY: `fmt` holds exactly one conversion, with flags, width and precision we
        // checked and bounded, whose argument type is the one passed; snprintf writes at
        // most `n` bytes into `buf`.
        let written = unsafe {
            match arg {
                CArg::Int(v) => snprintf(p, n, fmt.as_ptr(), v),
                CArg::Uint(v) => snprintf(p, n, fmt.as_ptr(), v),
                CArg::Float(v) => snprintf(p, n, fmt.as_ptr(), v),
                CArg::Ptr(v) => snprintf(p, n, fmt.as_ptr(), v as *const c_void),
            }
        };
        buf.truncate(usize::try_from(written).unwrap_or(0).min(n - 1));
        buf
    }

    /// A conversion of a printf format, as far as it was read.
    #[derive(Default)]
    struct Spec {
        flags: String,
        width: Option<usize>,
        left: bool,
        precision: Option<usize>,
        length: &'static str,
    }

    impl Spec {
        fn c(&self, conv: char, length: &str) -> String {
            let mut s = format!("%{}", self.flags);
            if self.left {
                s.push('-');
            }
            if let Some(w) = self.width {
                s.push_str(&w.to_string());
            }
            if let Some(p) = self.precision {
                s.push_str(&format!(".{p}"));
            }
            s.push_str(length);
            s.push(conv);
            s
        }

        /// `text` padded to the width.
        fn pad(&self, mut text: Vec<u8>) -> Vec<u8> {
            let w = self.width.unwrap_or(0);
            if text.len() < w {
                let fill = vec![b' '; w - text.len()];
                if self.left {
                    text.extend(fill);
                } else {
                    text.splice(0..0, fill);
                }
            }
            text
        }
    }

    /// Formats `fmt` as printf would, reading the arguments from `a`, safely: see the
    /// module documentation.
    fn format(fmt: &[u8], mut a: Args<'_>) -> Vec<u8> {
        let mut out = Vec::new();
        let mut i = 0;
        while i < fmt.len() && out.len() <= MAX_MESSAGE {
            if fmt[i] != b'%' {
                let next = fmt[i..]
                    .iter()
                    .position(|&b| b == b'%')
                    .map_or(fmt.len(), |k| i + k);
                out.extend_from_slice(&fmt[i..next]);
                i = next;
                continue;
            }
            let start = i;
            i += 1;
            let mut spec = Spec::default();
            while let Some(&c) = fmt.get(i) {
                match c {
                    b'-' => spec.left = true,
                    b'+' | b' ' | b'#' | b'0' | b'\'' => {
                        if !spec.flags.contains(c as char) {
                            spec.flags.push(c as char);
                        }
                    }
                    _ => break,
                }
                i += 1;
            }
            if fmt.get(i) == Some(&b'*') {
                i += 1;
                let w = a.int().unwrap_or(0) as u32 as i32;
                spec.left |= w < 0;
                spec.width = Some((w.unsigned_abs() as usize).min(MAX_WIDTH));
            } else {
                let digits = fmt[i..].iter().take_while(|b| b.is_ascii_digit()).count();
                if digits > 0 {
                    let w = std::str::from_utf8(&fmt[i..i + digits])
                        .ok()
                        .and_then(|s| s.parse().ok());
                    spec.width = Some(w.unwrap_or(MAX_WIDTH).min(MAX_WIDTH));
                    i += digits;
                }
            }
            if fmt.get(i) == Some(&b'.') {
                i += 1;
                if fmt.get(i) == Some(&b'*') {
                    i += 1;
                    let p = a.int().unwrap_or(0) as u32 as i32;
                    spec.precision = (p >= 0).then(|| (p as usize).min(MAX_WIDTH));
                } else {
                    let digits = fmt[i..].iter().take_while(|b| b.is_ascii_digit()).count();
                    let p = std::str::from_utf8(&fmt[i..i + digits])
                        .ok()
                        .and_then(|s| s.parse().ok());
                    spec.precision = Some(p.unwrap_or(0usize).min(MAX_WIDTH));
                    i += digits;
                }
            }
            for l in ["hh", "h", "ll", "l", "j", "z", "t", "L", "q"] {
                if fmt[i..].starts_with(l.as_bytes()) {
                    spec.length = l;
                    i += l.len();
                    break;
                }
            }
            let Some(&conv) = fmt.get(i) else {
                out.extend_from_slice(&fmt[start..]);
                break;
            };
            i += 1;
            let long = matches!(spec.length, "l" | "ll" | "j" | "z" | "t" | "q");
            let unknown = b"(?)".to_vec();
            let piece = match conv {
                b'%' => b"%".to_vec(),
                b'd' | b'i' => a.int().map_or(unknown, |v| {
                    let v = match spec.length {
                        _ if long => v as i64,
                        "hh" => i64::from(v as i8),
                        "h" => i64::from(v as i16),
                        _ => i64::from(v as i32),
                    };
                    c_format(&spec.c('d', "ll"), CArg::Int(v))
                }),
                b'u' | b'o' | b'x' | b'X' => a.int().map_or(unknown, |v| {
                    let v = match spec.length {
                        _ if long => v,
                        "hh" => u64::from(v as u8),
                        "h" => u64::from(v as u16),
                        _ => u64::from(v as u32),
                    };
                    c_format(&spec.c(conv as char, "ll"), CArg::Uint(v))
                }),
                b'c' => a.int().map_or(unknown, |v| spec.pad(vec![v as u8])),
                b's' if spec.length == "l" => a.int().map_or(unknown, |_| b"(wide string)".to_vec()),
                b's' => a.int().map_or(unknown, |p| {
                    // one byte more than a message holds, so that a cut shows
                    let max = spec.precision.unwrap_or(MAX_MESSAGE + 1).min(MAX_MESSAGE + 1);
                    spec.pad(match read_c_string(p as *const c_char, max) {
                        Foreign::Null => b"(null)".to_vec(),
                        Foreign::Unreadable => b"(unreadable string)".to_vec(),
                        Foreign::Text(t, _) => t,
                    })
                }),
                b'p' => a.int().map_or(unknown, |p| {
                    let spec = Spec {
                        precision: None,
                        ..spec
                    };
                    c_format(&spec.c('p', ""), CArg::Ptr(p as usize))
                }),
                // never written to: the pointer is consumed and nothing else happens
                b'n' => a.int().map_or(unknown, |_| Vec::new()),
                b'f' | b'F' | b'e' | b'E' | b'g' | b'G' | b'a' | b'A' if spec.length == "L" => {
                    a.skip_long_double();
                    b"(long double)".to_vec()
                }
                b'f' | b'F' | b'e' | b'E' | b'g' | b'G' | b'a' | b'A' => a
                    .float()
                    .map_or(unknown, |v| c_format(&spec.c(conv as char, ""), CArg::Float(v))),
                // not a conversion printf knows (or glibc's %m): shown as written
                _ => fmt[start..i].to_vec(),
            };
            out.extend(piece);
        }
        out
    }

    /// The message as one line: invalid UTF-8 replaced, control and bidi-override
    /// characters escaped, trailing white space dropped, cut at [`MAX_MESSAGE`] bytes.
    pub(super) fn sanitise(bytes: &[u8], cut: bool) -> String {
        let text = String::from_utf8_lossy(bytes);
        let mut s = String::new();
        for c in text.trim_end().chars() {
            if s.len() >= MAX_MESSAGE {
                return s + " […cut: the message is longer than 8 KiB]";
            }
            match c {
                '\n' => s.push_str("\\n"),
                '\r' => s.push_str("\\r"),
                '\t' => s.push(' '),
                c if c.is_control() || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}') => {
                    s.push_str(&c.escape_unicode().to_string())
                }
                c => s.push(c),
            }
        }
        if cut {
            s.push_str(" […cut: the message is longer than 8 KiB]");
        }
        s
    }

    fn status_name(status: fmi2Status) -> Option<&'static str> {
        [
            "fmi2OK",
            "fmi2Warning",
            "fmi2Discard",
            "fmi2Error",
            "fmi2Fatal",
            "fmi2Pending",
        ]
        .get(status as usize)
        .copied()
    }

    /// Formats and logs one message of an FMU.
    fn log_message(instance: *const c_char, status: fmi2Status, format_ptr: *const c_char, args: Args<'_>) {
        let name = match read_c_string(instance, MAX_NAME) {
            Foreign::Text(t, cut) => sanitise(&t, cut),
            Foreign::Null => "(instance name NULL)".to_owned(),
            Foreign::Unreadable => "(instance name unreadable)".to_owned(),
        };
        let mut text = match read_c_string(format_ptr, MAX_MESSAGE) {
            Foreign::Text(f, cut) => {
                let formatted = format(&f, args);
                let cut = cut || formatted.len() > MAX_MESSAGE;
                sanitise(&formatted[..formatted.len().min(MAX_MESSAGE)], cut)
            }
            Foreign::Null => "(the FMU logged a NULL message)".to_owned(),
            Foreign::Unreadable => "(the FMU logged a message at an unreadable address)".to_owned(),
        };
        // the fmi crate's levels (Discard is a trace)
        let level = match status_name(status) {
            Some("fmi2OK" | "fmi2Pending") => log::Level::Info,
            Some("fmi2Warning") => log::Level::Warn,
            Some("fmi2Discard") => log::Level::Trace,
            Some(_) => log::Level::Error,
            None => {
                text = format!("(logged with status {status}, which is not an fmi2Status) {text}");
                log::Level::Warn
            }
        };
        log::logger().log(
            &log::Record::builder()
                .args(format_args!("{text}"))
                .level(level)
                .module_path(Some("logger"))
                .target(&name)
                .build(),
        );
    }

    /// The trampoline's Rust half: the logger's named arguments and the saved registers.
    #[cfg(target_arch = "x86_64")]
    extern "C" fn log_entry(
        _env: fmi2ComponentEnvironment,
        instance: fmi2String,
        status: fmi2Status,
        _category: fmi2String,
        format: fmi2String,
        saved: *const Saved,
    ) {
        let _ = std::panic::catch_unwind(|| {
            // SAFETY: `saved` points to the block the trampoline wrote in full on its own
            // stack frame, which lives until this function returns.
            let saved = unsafe { &*saved };
            log_message(instance, status, format, Args::new(saved));
        });
    }

    // `cosim_fmi2_logger(env, instance, status, category, format, ...)`: saves rdi..r9 and
    // xmm0..xmm7 with the address of the stack arguments in a `Saved` block on its frame and
    // calls `log_entry` with the five named arguments and the block (System V x86-64; the
    // stack stays 16-byte aligned: 8 for the return address, 8 for rbp, 192 for the block).
    #[cfg(target_arch = "x86_64")]
    std::arch::global_asm!(
        ".pushsection .text.cosim_fmi2_logger,\"ax\",@progbits",
        ".globl cosim_fmi2_logger",
        ".hidden cosim_fmi2_logger",
        ".type cosim_fmi2_logger,@function",
        ".p2align 4",
        "cosim_fmi2_logger:",
        ".cfi_startproc",
        "endbr64",
        "push rbp",
        ".cfi_def_cfa_offset 16",
        ".cfi_offset rbp, -16",
        "mov rbp, rsp",
        ".cfi_def_cfa_register rbp",
        "sub rsp, 192",
        "mov qword ptr [rsp], rdi",
        "mov qword ptr [rsp + 8], rsi",
        "mov qword ptr [rsp + 16], rdx",
        "mov qword ptr [rsp + 24], rcx",
        "mov qword ptr [rsp + 32], r8",
        "mov qword ptr [rsp + 40], r9",
        "movaps xmmword ptr [rsp + 48], xmm0",
        "movaps xmmword ptr [rsp + 64], xmm1",
        "movaps xmmword ptr [rsp + 80], xmm2",
        "movaps xmmword ptr [rsp + 96], xmm3",
        "movaps xmmword ptr [rsp + 112], xmm4",
        "movaps xmmword ptr [rsp + 128], xmm5",
        "movaps xmmword ptr [rsp + 144], xmm6",
        "movaps xmmword ptr [rsp + 160], xmm7",
        "lea rax, [rbp + 16]",
        "mov qword ptr [rsp + 176], rax",
        "mov r9, rsp",
        "call {entry}",
        "leave",
        ".cfi_def_cfa rsp, 8",
        "ret",
        ".cfi_endproc",
        ".size cosim_fmi2_logger, . - cosim_fmi2_logger",
        ".popsection",
        entry = sym log_entry,
    );

    /// `stepFinished`: the orchestrator never runs a step asynchronously, so a call is a
    /// rogue FMU's; it is logged and otherwise ignored.
    extern "C" fn step_finished(_env: fmi2ComponentEnvironment, status: fmi2Status) {
        let _ = std::panic::catch_unwind(|| {
            log::warn!(
                "an FMU called fmi2StepFinished (with {}) although the orchestrator started no \
                 asynchronous step (it runs every fmi2DoStep to its end); the call is ignored",
                status_name(status).map_or_else(|| format!("status {status}"), str::to_owned)
            );
        });
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn strings_at_bad_addresses_are_reported_not_read() {
            assert_eq!(read_c_string(std::ptr::null(), 10), Foreign::Null);
            assert_eq!(read_c_string(16 as *const c_char, 10), Foreign::Unreadable);
            let s = c"hello";
            assert_eq!(
                read_c_string(s.as_ptr(), 10),
                Foreign::Text(b"hello".to_vec(), false)
            );
            assert_eq!(read_c_string(s.as_ptr(), 3), Foreign::Text(b"hel".to_vec(), true));
        }

        /// Registers as the trampoline saves them: `gp[5]` and `fp` hold the first
        /// variadic arguments, `stack` the rest.
        fn saved(gp5: u64, fp: &[f64], stack: &[u64]) -> Saved {
            let mut s = Saved {
                gp: [0, 0, 0, 0, 0, gp5],
                fp: [[0; 2]; 8],
                overflow: stack.as_ptr() as usize,
            };
            for (r, x) in s.fp.iter_mut().zip(fp) {
                r[0] = x.to_bits();
            }
            s
        }

        #[test]
        fn formats_register_and_stack_arguments_as_printf() {
            let world = c"world";
            let stack = [7, (-3i64) as u64, u64::from(b'Z'), 0];
            let s = saved(world.as_ptr() as u64, &[2.5, 4.04], &stack);
            let got = format(
                b"hello %s, %g and %d, %lld; %5.1f|%-3c|%%%n end %y",
                Args::new(&s),
            );
            assert_eq!(
                String::from_utf8_lossy(&got),
                "hello world, 2.5 and 7, -3;   4.0|Z  |% end %y"
            );
        }

        #[test]
        fn a_format_with_too_many_directives_shows_question_marks() {
            let stack = [1u64; 80];
            let s = saved(1, &[], &stack);
            let got = format("%d".repeat(70).as_bytes(), Args::new(&s));
            assert_eq!(
                String::from_utf8_lossy(&got),
                format!("{}{}", "1".repeat(64), "(?)".repeat(6))
            );
        }

        #[test]
        fn sanitise_escapes_control_characters_and_cuts() {
            assert_eq!(sanitise(b"a\x1b[31mb\nc\n", false), "a\\u{1b}[31mb\\nc");
            assert!(sanitise(&[b'x'; MAX_MESSAGE + 10], false).ends_with("longer than 8 KiB]"));
            assert_eq!(sanitise(&[0xff, b'a'], false), "\u{fffd}a");
        }
    }
}

/// A co-simulation instance of an FMU, created with [`callbacks`] (the `fmi` crate's
/// instances cannot be given other callbacks). It implements the `fmi` crate's instance
/// traits ([`Common`], [`CoSimulation`]), so it is used like the crate's `InstanceCS`; it
/// also never panics on what the FMU returns: a status outside `fmi2Status` is an
/// `fmi2Fatal` that says so, a function the binary lacks an `fmi2Error`, a string at an
/// unreadable address an `fmi2Error`.
mod instance {
    use std::ffi::{c_char, CString};

    use fmi::fmi2::binding::{self, fmi2CallbackFunctions, fmi2Component, Fmi2Binding};
    use fmi::fmi2::instance::{CoSimulation, Common};
    use fmi::fmi2::{Fmi2Error, Fmi2Res, Fmi2Status};
    use fmi::traits::FmiInstance;

    use super::callbacks::{self, read_c_string, Foreign};

    /// Longest string read back from fmi2GetString.
    const MAX_STRING: usize = 64 << 20;

    pub struct FmuInstance {
        name: String,
        binding: Fmi2Binding,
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
            binding: Fmi2Binding,
            name: &str,
            guid: &str,
            resources: &str,
            logging_on: bool,
        ) -> Result<FmuInstance, NewError> {
            let c = |what: &str, s: &str| {
                CString::new(s)
                    .map_err(|_| NewError::Other(format!("the {what} {s:?} contains a NUL character")))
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
                // SAFETY: a function without arguments returning a string the FMU owns;
                // the string is only read through `read_c_string`.
                Ok(f) => match read_c_string(unsafe { f() }, 256) {
                    Foreign::Text(t, _) => String::from_utf8_lossy(&t).into_owned(),
                    _ => String::new(),
                },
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
            super::record_fmu_error(&self.name, &msg);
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
                match read_c_string(p, MAX_STRING) {
                    Foreign::Text(t, false) => {
                        *value = CString::new(t).map_err(|_| Fmi2Error::Error)?;
                    }
                    other => {
                        self.report(format!(
                            "fmi2GetString returned {}",
                            match other {
                                Foreign::Null => "a NULL string",
                                Foreign::Unreadable => "a string at an unreadable address",
                                Foreign::Text(..) => "a string longer than 64 MiB or unterminated",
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

    impl CoSimulation for FmuInstance {
        fn do_step(&self, t: f64, h: f64, new_step: bool) -> Result<Fmi2Res, Fmi2Error> {
            call!(self.fmi2DoStep(t, h, i32::from(new_step)))
        }

        fn cancel_step(&self) -> Result<Fmi2Res, Fmi2Error> {
            call!(self.fmi2CancelStep())
        }

        fn do_step_status(&mut self) -> Result<Fmi2Status, Fmi2Error> {
            let mut s = binding::fmi2Status_fmi2OK;
            call!(self.fmi2GetStatus(binding::fmi2StatusKind_fmi2DoStepStatus, &mut s))?;
            Ok(Fmi2Status::from(s))
        }

        fn pending_status(&mut self) -> Result<&str, Fmi2Error> {
            // the FMU's string would have to outlive this call: not offered
            Err(Fmi2Error::Error)
        }

        fn last_successful_time(&mut self) -> Result<f64, Fmi2Error> {
            let mut t = 0.0;
            call!(self.fmi2GetRealStatus(binding::fmi2StatusKind_fmi2LastSuccessfulTime, &mut t))?;
            Ok(t)
        }

        fn terminated(&mut self) -> Result<bool, Fmi2Error> {
            let mut b = 0;
            call!(self.fmi2GetBooleanStatus(binding::fmi2StatusKind_fmi2Terminated, &mut b))?;
            Ok(b != 0)
        }
    }
}
