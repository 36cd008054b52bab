//! Loading an FMU file: the checks before anything is loaded ([`inspect`]), then
//! [`FmuFile::load_with`] (the validation, unpacking, the library and its functions).
//!
//! The project's own parse ([`fmi2_model::parse`], the types the exporter writes with) is
//! the only one: the archive is unpacked with the zip crate and the library opened through
//! the `fmi` crate's binding ([`Unpacked`]), never through `fmi::import`, whose strict
//! parser would refuse files that fmpy and the FMI Library run.

use std::collections::HashSet;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use anyhow::Result;
use fmi::fmi2::binding::Fmi2Binding;

use super::capture::guarded;
use crate::error::input;
use fmi2_model::{self, ModelDescription, Problem};

/// Each of the 34 FMI 2.0 functions of a co-simulation FMU (a master may call any; fmpy
/// resolves all of them when it loads an FMU), and whether the `fmi` crate's binding found
/// it in the library: the binding has a field for each, so the compiler checks the names.
fn resolved(b: &Fmi2Binding) -> [(&'static str, bool); 34] {
    macro_rules! resolved {
        ($($f:ident),* $(,)?) => { [$((stringify!($f), b.$f.is_ok())),*] };
    }
    resolved!(
        fmi2GetTypesPlatform,
        fmi2GetVersion,
        fmi2SetDebugLogging,
        fmi2Instantiate,
        fmi2FreeInstance,
        fmi2SetupExperiment,
        fmi2EnterInitializationMode,
        fmi2ExitInitializationMode,
        fmi2Terminate,
        fmi2Reset,
        fmi2GetReal,
        fmi2GetInteger,
        fmi2GetBoolean,
        fmi2GetString,
        fmi2SetReal,
        fmi2SetInteger,
        fmi2SetBoolean,
        fmi2SetString,
        fmi2GetFMUstate,
        fmi2SetFMUstate,
        fmi2FreeFMUstate,
        fmi2SerializedFMUstateSize,
        fmi2SerializeFMUstate,
        fmi2DeSerializeFMUstate,
        fmi2GetDirectionalDerivative,
        fmi2SetRealInputDerivatives,
        fmi2GetRealOutputDerivatives,
        fmi2DoStep,
        fmi2CancelStep,
        fmi2GetStatus,
        fmi2GetRealStatus,
        fmi2GetIntegerStatus,
        fmi2GetBooleanStatus,
        fmi2GetStringStatus,
    )
}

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

/// The platform folder of this build in an FMI 3.0 FMU (FMI 3.0 §2.5.1.1: architecture-os).
const PLATFORM3: &str = "x86_64-linux";

/// What loading does with an FMU whose modelDescription.xml breaks FMI 2.0 (the problems
/// [`fmi2_model::validate`] finds).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Validation {
    /// Refuse it with an input error that lists every error-severity problem with its line
    /// and rule; the warnings ([`fmi2_model::Severity::Warning`]: what fmpy simulates) are
    /// logged once and the FMU runs.
    #[default]
    Strict,
    /// Load it anyway and log every problem as a warning (the CLI's `--no-validate`).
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

/// "1 warning", "3 warnings".
fn count_warnings(n: usize) -> String {
    format!("{n} warning{}", if n == 1 { "" } else { "s" })
}

/// An FMU unpacked into a temporary folder (deleted with it): where the binary and the
/// resources are. It stands in for the `fmi` crate's `Fmi2Import`, whose construction
/// parses modelDescription.xml with a parser of its own that refuses files fmpy runs.
pub(super) struct Unpacked {
    dir: tempfile::TempDir,
}

impl Unpacked {
    /// Unpacks the archive at `path` (the zip crate refuses entries that would land outside
    /// the folder).
    fn new(path: &Path) -> Result<Unpacked> {
        let shown = path.display();
        let dir = tempfile::Builder::new()
            .prefix("orchestrator-fmu-")
            .tempdir()
            .map_err(|e| anyhow::anyhow!("cannot create a temporary folder to unpack {shown} into: {e}"))?;
        let file =
            std::fs::File::open(path).map_err(|e| input(format!("cannot open FMU file {shown}: {e}")))?;
        zip::ZipArchive::new(file)
            .and_then(|mut a| a.extract(dir.path()))
            .map_err(|e| {
                input(format!(
                    "{shown}: cannot unpack the FMU: {e}; check that the archive is complete"
                ))
            })?;
        Ok(Unpacked { dir })
    }

    /// Opens `binaries/linux64/<id>.so` through the `fmi` crate's binding.
    pub(super) fn binding(&self, id: &str) -> Result<Fmi2Binding, fmi::Error> {
        let lib = self
            .dir
            .path()
            .join("binaries")
            .join(PLATFORM)
            .join(format!("{id}.so"));
        // Bound now, not lazily, as the FMI Library and Python's ctypes (fmpy) open FMUs: a
        // missing function fails here, not mid-run, and an isolated run's forked child never
        // resolves a symbol against a link map that another thread's dlopen was changing at
        // the fork (the dynamic linker then exits with 127: seen in the tests).
        use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
        // SAFETY: opening the library runs its initialisers, which is what importing an FMU
        // means; the binding only resolves symbols and checks nothing of their types, which
        // are those of the FMI 2.0 headers the binding was generated from.
        let lib = {
            // Not while another thread forks an isolated run (crate::isolation::spawn_guard).
            let _loading = crate::isolation::spawn_guard();
            unsafe { Library::open(Some(&lib), RTLD_NOW | RTLD_LOCAL) }.map_err(fmi::Error::from)?
        };
        // SAFETY: as above; the binding takes the library over.
        unsafe { Fmi2Binding::from_library(lib) }.map_err(fmi::Error::from)
    }

    /// Opens `binaries/x86_64-linux/<id>.so` through the `fmi` crate's FMI 3.0 binding, the
    /// way [`Unpacked::binding`] opens an FMI 2.0 one.
    pub(super) fn binding3(&self, id: &str) -> Result<fmi::fmi3::binding::Fmi3Binding, libloading::Error> {
        let lib = self
            .dir
            .path()
            .join("binaries")
            .join(PLATFORM3)
            .join(format!("{id}.so"));
        use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
        // SAFETY: as in `binding`: opening the library runs its initialisers, which is what
        // importing an FMU means; the binding resolves the symbols of the FMI 3.0 headers.
        let lib = {
            let _loading = crate::isolation::spawn_guard();
            unsafe { Library::open(Some(&lib), RTLD_NOW | RTLD_LOCAL) }?
        };
        // SAFETY: as above; the binding takes the library over.
        unsafe { fmi::fmi3::binding::Fmi3Binding::from_library(lib) }
    }

    /// The resource path fmi3InstantiateCoSimulation gets: the native absolute path of the
    /// unpacked `resources` folder with a trailing separator (FMI 3.0 §2.3.1).
    pub(super) fn resource_path3(&self) -> String {
        let resources = self.dir.path().join("resources");
        let resources = std::path::absolute(&resources).unwrap_or(resources);
        format!("{}/", resources.display())
    }

    /// The resource location fmi2Instantiate gets: the `file:` URI of the unpacked
    /// `resources` folder (FMI 2.0 §2.1.6: an IETF RFC 3986 URI), percent-encoded.
    pub(super) fn canonical_resource_path_string(&self) -> String {
        let resources = self.dir.path().join("resources");
        let resources = std::path::absolute(&resources).unwrap_or(resources);
        file_uri(&resources)
    }
}

/// `file:///…` for an absolute path, with every byte but RFC 3986's unreserved characters
/// and `/` percent-encoded.
fn file_uri(path: &Path) -> String {
    use std::os::unix::ffi::OsStrExt as _;
    let mut uri = String::from("file://");
    for &b in path.as_os_str().as_bytes() {
        if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
            uri.push(char::from(b));
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri
}

/// The FMU files whose warnings this process printed: each is printed once, however often
/// the file is loaded (a campaign loads it for each case).
static WARNED: Mutex<Option<HashSet<PathBuf>>> = Mutex::new(None);

/// Logs `message` unless it was logged for `path` already.
fn warn_once(path: &Path, message: &str) {
    let key = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned());
    let mut warned = WARNED.lock().unwrap_or_else(|e| e.into_inner());
    if warned.get_or_insert_with(HashSet::new).insert(key) {
        log::warn!("{message}");
    }
}

/// One FMU file, unpacked once; instances are created from it.
pub struct FmuFile {
    pub(super) desc: ModelDescription,
    /// What the instances need while they live: the unpacked archive and the library. The
    /// master keeps only this: it drops the description once the run is planned, before it
    /// instantiates (a swarm's network description was 12 kB per agent at 2 000 agents).
    pub(super) binary: Arc<FmuBinary>,
    /// What the validation of modelDescription.xml found and did not refuse: the warnings,
    /// or with [`Validation::Warn`] every problem.
    problems: Vec<Problem>,
    /// FMI functions of the standard set the binary does not export (warned about).
    pub missing_optional: Vec<&'static str>,
}

impl std::fmt::Debug for FmuFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmuFile")
            .field("path", &self.binary.path)
            .field("model", &self.desc.model_name)
            .finish()
    }
}

/// An [`FmuFile`] without its description: what its instances are created from.
pub(crate) struct FmuBinary {
    pub(super) path: PathBuf,
    /// What fmi2Instantiate is given (FMI 2.0; an FMI 3.0 FMU's token is in `v3`).
    pub(super) guid: String,
    /// The library, held open from the check on load until the file is dropped (before the
    /// unpacked folder: fields drop in order). Instances open it again through bindings of
    /// their own; this one keeps it loaded between and after them, so that a library's
    /// process-wide state lives as long as the file: PythonFMU's binary finalizes the
    /// Python interpreter it started when it is unloaded, and an instance of another
    /// PythonFMU FMU freed after that would call into a finalized interpreter.
    /// The FMI 2.0 instances share this binding; an instance that outlives its file unloads
    /// the library when it is freed. `None` only while the file is dropped.
    library: Option<Library>,
    pub(super) import: Unpacked,
    /// An FMI 3.0 FMU's own description and the map from its view (the [`FmuFile`]'s
    /// description) back to its variables (`super::v3`); `None` for FMI 2.0.
    pub(crate) v3: Option<super::v3::V3>,
}

impl Drop for FmuBinary {
    /// Unloads the library under the fork guard: a fork while the dynamic linker's list of
    /// objects changes leaves the child a list it asserts on at its next dlopen
    /// (crate::isolation::spawn_guard).
    fn drop(&mut self) {
        let _unloading = crate::isolation::spawn_guard();
        drop(self.library.take());
    }
}

impl FmuBinary {
    /// Whether the FMU is an FMI 3.0 one.
    pub(crate) fn is_fmi3(&self) -> bool {
        self.v3.is_some()
    }

    /// The FMI 2.0 binding of the library, which every instance shares; `None` for an
    /// FMI 3.0 FMU.
    pub(super) fn binding2(&self) -> Option<Arc<Fmi2Binding>> {
        match &self.library {
            Some(Library::V2(b)) => Some(Arc::clone(b)),
            _ => None,
        }
    }
}

/// The library an [`FmuFile`] holds open.
// The FMI 2.0 binding stays inline as before; the FMI 3.0 one is boxed.
#[allow(clippy::large_enum_variant)]
enum Library {
    V2(Arc<Fmi2Binding>),
    V3(#[allow(dead_code)] Box<fmi::fmi3::binding::Fmi3Binding>),
}

/// Reads and checks an FMU's modelDescription.xml and archive layout without unpacking or
/// loading anything. Used by [`FmuFile::load`] and by `orchestrator info`. An FMI 3.0 FMU
/// gives the FMI 2.0-shaped view of its description (`super::v3`).
pub fn inspect(path: &Path) -> Result<(ModelDescription, Vec<String>)> {
    inspect_any(path).map(|(md, names, _)| (md, names))
}

/// The FMI 3.0 description of the FMU at `path`, if it is one (for `orchestrator info`).
pub fn inspect_fmi3(path: &Path) -> Result<Option<fmi3_model::ModelDescription>> {
    inspect_any(path).map(|(_, _, v3)| v3.map(|v| v.md))
}

/// [`inspect`], with the FMI 3.0 description beside the view.
pub(crate) fn inspect_any(path: &Path) -> Result<(ModelDescription, Vec<String>, Option<super::v3::V3>)> {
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
        bytes
    };
    if let Some(v) = std::str::from_utf8(&xml).ok().and_then(super::v3::sniff_version) {
        if v.trim().starts_with("3.") {
            let text = String::from_utf8_lossy(&xml);
            if let Some(at) = text.find("<ScalarVariable") {
                let line = 1 + text[..at].matches('\n').count();
                let version_line = text
                    .find("fmiVersion=")
                    .map_or(1, |a| 1 + text[..a].matches('\n').count());
                return Err(input(format!(
                    "{shown}: modelDescription.xml says fmiVersion=\"{v}\" (line {version_line}) but \
                     has FMI 2.0 <ScalarVariable> elements (line {line}); an FMI 2.0 FMU says \
                     fmiVersion=\"2.0\", an FMI 3.0 one declares <Float64>, <Int32>, … variables: \
                     fix fmiVersion or re-export the FMU"
                )));
            }
            let md3 = fmi3_model::parse_bytes(&xml).map_err(|e| {
                input(format!(
                    "{shown}: modelDescription.xml is malformed: {e}; fix the file (it must follow \
                     the FMI 3.0 schema) or re-export the FMU"
                ))
            })?;
            let (view, v3) = super::v3::view(path, md3)?;
            return Ok((view, names, Some(v3)));
        }
    }
    // UTF-8, or ISO-8859-1 where the file declares it (fmpy reads that; a warning says
    // FMI 2.0 wants UTF-8)
    let desc = fmi2_model::parse_bytes(&xml).map_err(|e| {
        if std::str::from_utf8(&xml).is_err() && e.contains("not valid UTF-8") {
            input(format!(
                "{shown}: modelDescription.xml is not valid UTF-8; save it as UTF-8 ({e})"
            ))
        } else {
            input(format!(
                "{shown}: modelDescription.xml is malformed: {e}; fix the file (it must follow \
                 the FMI 2.0 schema) or re-export the FMU"
            ))
        }
    })?;
    let xml = String::from_utf8_lossy(&xml);
    check_fmi_version(path, &xml, &desc)?;
    Ok((desc, names, None))
}

/// What the orchestrator supports, for the messages about FMUs it cannot run.
const SUPPORTED: &str = "the orchestrator supports FMI 2.0 and FMI 3.0 co-simulation FMUs";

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
        "1" => format!("an FMI {major}.0 FMU"),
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
    /// co-simulation, the binary's file name), then the validation (errors refuse the FMU
    /// unless `validation` is [`Validation::Warn`]; warnings are logged once), then
    /// unpacking, then the library (it loads, and exports the FMI functions).
    pub fn load_with(path: &Path, validation: Validation) -> Result<FmuFile> {
        let shown = path.display();
        let (mut desc, names, v3) = inspect_any(path)?;
        if let Some(v3) = v3 {
            return Self::load3(path, desc, names, v3, validation);
        }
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
        let problems = fmi2_model::validate(&desc);
        let problems = match validation {
            Validation::Strict => {
                let (errors, warnings): (Vec<Problem>, Vec<Problem>) =
                    problems.into_iter().partition(Problem::is_error);
                if !errors.is_empty() {
                    let list = problem_list(&errors, MAX_LISTED_PROBLEMS);
                    let n = count_problems(errors.len());
                    let also = if warnings.is_empty() {
                        String::new()
                    } else {
                        format!(
                            "\n(and {} that would only be warned about: `orchestrator info FMU` \
                             lists them)",
                            count_warnings(warnings.len())
                        )
                    };
                    return Err(input(format!(
                        "{shown}: modelDescription.xml does not follow FMI 2.0 ({n}):{list}\nfix \
                         the file or re-export the FMU; to run it anyway, give --no-validate{also}"
                    )));
                }
                if !warnings.is_empty() {
                    warn_once(
                        path,
                        &format!(
                            "{shown}: modelDescription.xml breaks FMI 2.0 where fmpy and the FMI \
                             Library still run it ({}); running it, but fix the file or tell its \
                             exporter:{}",
                            count_warnings(warnings.len()),
                            problem_list(&warnings, MAX_LISTED_PROBLEMS)
                        ),
                    );
                }
                warnings
            }
            Validation::Warn => {
                if !problems.is_empty() {
                    warn_once(
                        path,
                        &format!(
                            "{shown}: modelDescription.xml does not follow FMI 2.0 ({}); running \
                             it anyway, as --no-validate asks:{}",
                            count_problems(problems.len()),
                            problem_list(&problems, MAX_LISTED_PROBLEMS)
                        ),
                    );
                }
                problems
            }
        };
        // what only the validation reads goes (ModelStructure as written alone was 4.2 MB
        // of a 2 000-agent network's description)
        desc.forget_source();
        let import = Unpacked::new(path)?;
        // last: opening the library runs the FMU's code, which a refused FMU never does
        let (library, missing_optional) = check_library(path, &lib, &import, &desc)?;
        let binary = FmuBinary {
            path: path.to_owned(),
            guid: desc.guid.clone(),
            library: Some(Library::V2(Arc::new(library))),
            import,
            v3: None,
        };
        Ok(FmuFile {
            desc,
            binary: Arc::new(binary),
            problems,
            missing_optional,
        })
    }

    /// [`FmuFile::load_with`] for an FMI 3.0 FMU: refused for what the orchestrator does
    /// not run (`super::v3::refusal`), validated with [`fmi3_model::validate`], its binary
    /// at `binaries/x86_64-linux/<modelIdentifier>.so` opened like an FMI 2.0 one.
    fn load3(
        path: &Path,
        mut desc: ModelDescription,
        names: Vec<String>,
        v3: super::v3::V3,
        validation: Validation,
    ) -> Result<FmuFile> {
        let shown = path.display();
        if let Some(why) = super::v3::refusal(path, &v3.md) {
            return Err(input(why));
        }
        let id = v3.md.co_simulation_identifier().unwrap_or_default().to_owned();
        let lib = format!("binaries/{PLATFORM3}/{id}.so");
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
                "{shown} has no binary for {PLATFORM3}: {lib} is missing ({found}); FMI 3.0 \
                 names the folder binaries/x86_64-linux and the file after the modelIdentifier \
                 \"{id}\" of <CoSimulation>; re-export the FMU for Linux x86-64"
            )));
        }
        // the FMI 2.0 view is read back from its own writing, never validated
        desc.forget_source();
        let problems = fmi3_model::validate(&v3.md);
        let problems = match validation {
            Validation::Strict => {
                let (errors, warnings): (Vec<Problem>, Vec<Problem>) =
                    problems.into_iter().partition(Problem::is_error);
                if !errors.is_empty() {
                    return Err(input(format!(
                        "{shown}: modelDescription.xml does not follow FMI 3.0 ({}):{}\nfix the \
                         file or re-export the FMU; to run it anyway, give --no-validate",
                        count_problems(errors.len()),
                        problem_list(&errors, MAX_LISTED_PROBLEMS)
                    )));
                }
                if !warnings.is_empty() {
                    warn_once(
                        path,
                        &format!(
                            "{shown}: modelDescription.xml breaks FMI 3.0 where fmpy still runs \
                             it ({}); running it, but fix the file or tell its exporter:{}",
                            count_warnings(warnings.len()),
                            problem_list(&warnings, MAX_LISTED_PROBLEMS)
                        ),
                    );
                }
                warnings
            }
            Validation::Warn => {
                if !problems.is_empty() {
                    warn_once(
                        path,
                        &format!(
                            "{shown}: modelDescription.xml does not follow FMI 3.0 ({}); running \
                             it anyway, as --no-validate asks:{}",
                            count_problems(problems.len()),
                            problem_list(&problems, MAX_LISTED_PROBLEMS)
                        ),
                    );
                }
                problems
            }
        };
        let import = Unpacked::new(path)?;
        let binding = guarded(|| import.binding3(&id))
            .map_err(|panic| input(format!("{shown}: loading {lib} failed: {panic}")))?
            .map_err(|e| {
                input(format!(
                    "{shown}: {lib} cannot be loaded: the loader says \"{e}\"; check that it is \
                     a shared library for Linux {} (`file {lib}` in the unpacked FMU) and that \
                     the libraries it needs are installed (`ldd {lib}`); re-export the FMU for \
                     this platform",
                    std::env::consts::ARCH
                ))
            })?;
        let missing = super::instance3::missing_functions(&binding);
        let required: Vec<&str> = missing
            .iter()
            .copied()
            .filter(|f| super::instance3::REQUIRED3.contains(f))
            .collect();
        if !required.is_empty() {
            return Err(input(format!(
                "{shown}: {lib} does not export the FMI 3.0 function(s) {}, which the \
                 orchestrator calls (check with `nm -D --defined-only`); re-export the FMU",
                required.join(", ")
            )));
        }
        if !missing.is_empty() {
            log::warn!(
                "{shown}: {lib} does not export {}; the orchestrator does not call them, but \
                 other tools may refuse such an FMU",
                missing.join(", ")
            );
        }
        let binary = FmuBinary {
            path: path.to_owned(),
            guid: desc.guid.clone(),
            library: Some(Library::V3(Box::new(binding))),
            import,
            v3: Some(v3),
        };
        Ok(FmuFile {
            desc,
            binary: Arc::new(binary),
            problems,
            missing_optional: missing,
        })
    }

    /// Whether the FMU is an FMI 3.0 one.
    pub fn is_fmi3(&self) -> bool {
        self.binary.is_fmi3()
    }

    /// What the validation of modelDescription.xml found and loading let pass: the warnings
    /// (with [`Validation::Warn`], every problem).
    pub fn problems(&self) -> &[Problem] {
        &self.problems
    }

    /// The FMU file.
    pub(crate) fn path(&self) -> &Path {
        &self.binary.path
    }

    /// The parsed model description.
    pub fn desc(&self) -> &ModelDescription {
        &self.desc
    }

    /// What its instances are created from, without the description.
    pub(crate) fn binary(&self) -> Arc<FmuBinary> {
        Arc::clone(&self.binary)
    }
}

/// Opens the library `lib` of the FMU at `path` through the `fmi` crate's binding and
/// checks that it exports the FMI functions: a library that does not load, or lacks a
/// function the orchestrator calls, is refused with every missing one named; the other
/// missing ones are returned (and warned about), with the binding, which the [`FmuFile`]
/// keeps.
fn check_library(
    path: &Path,
    lib: &str,
    import: &Unpacked,
    desc: &ModelDescription,
) -> Result<(Fmi2Binding, Vec<&'static str>)> {
    let shown = path.display();
    let id = desc
        .co_simulation
        .as_ref()
        .map_or("", |cs| cs.model_identifier.as_str());
    let binding = guarded(|| import.binding(id))
        .map_err(|panic| input(format!("{shown}: loading {lib} failed: {panic}")))?
        .map_err(|e| match e {
            fmi::Error::LibLoading { source } => input(match needs_python(&source.to_string()) {
                Some(symbol) => python_missing(path, lib, desc, symbol),
                None => format!(
                    "{shown}: {lib} cannot be loaded: the loader says \"{source}\"; check that \
                     it is a shared library for Linux {} (`file {lib}` in the unpacked FMU) and \
                     that the libraries it needs are installed (`ldd {lib}`); re-export the FMU \
                     for this platform",
                    std::env::consts::ARCH
                ),
            }),
            other => input(format!("{shown}: cannot load {lib}: {other}")),
        })?;
    let functions = resolved(&binding);
    let lacks = |f: &str| functions.iter().any(|&(name, found)| name == f && !found);
    let missing: Vec<&str> = REQUIRED_FUNCTIONS.iter().copied().filter(|f| lacks(f)).collect();
    if !missing.is_empty() {
        return Err(input(format!(
            "{shown}: {lib} does not export the FMI 2.0 function(s) {}; every FMI 2.0 \
             co-simulation FMU must export all 34 fmi2* functions (check with \
             `nm -D --defined-only`) — re-export the FMU",
            missing.join(", ")
        )));
    }
    let missing_optional: Vec<&'static str> = functions
        .iter()
        .filter(|&&(_, found)| !found)
        .map(|&(name, _)| name)
        .collect();
    if !missing_optional.is_empty() {
        log::warn!(
            "{shown}: {lib} does not export {}; the orchestrator does not call them, but other \
             tools (fmpy) refuse such an FMU",
            missing_optional.join(", ")
        );
    }
    Ok((binding, missing_optional))
}

/// The Python C-API symbol a loader error names as undefined (`_Py_NoneStruct`,
/// `PyLong_FromLong`, …): the binary embeds Python without linking libpython, as
/// PythonFMU's do, expecting the importing process to have it.
fn needs_python(loader: &str) -> Option<&str> {
    let symbol = loader
        .split("undefined symbol: ")
        .nth(1)?
        .split_whitespace()
        .next()?;
    (symbol.starts_with("Py") || symbol.starts_with("_Py")).then_some(symbol)
}

/// What an FMU whose binary needs libpython in the process needs, and how to provide it.
fn python_missing(path: &Path, lib: &str, desc: &ModelDescription, symbol: &str) -> String {
    let shown = path.display();
    let by = desc
        .generation_tool
        .as_deref()
        .map_or_else(String::new, |t| format!(" (it was generated by {t})"));
    let tool = if desc
        .co_simulation
        .as_ref()
        .is_some_and(|cs| cs.needs_execution_tool)
    {
        "; its modelDescription.xml says needsExecutionTool=\"true\": it runs inside a tool it \
         does not bring"
    } else {
        ""
    };
    format!(
        "{shown}: {lib} needs a Python interpreter in the process: it calls Python's C API \
         ({symbol} is undefined) but does not link libpython{by}{tool}; provide it by \
         preloading the libpython of the Python the FMU is meant for (the one with the FMU's \
         Python packages installed), e.g. LD_PRELOAD=\"$(python3 -c 'import os, sysconfig; \
         print(os.path.join(sysconfig.get_config_var(\"LIBDIR\"), \
         sysconfig.get_config_var(\"INSTSONAME\")))')\" orchestrator …"
    )
}

#[cfg(test)]
mod tests {
    use super::{file_uri, needs_python};
    use std::path::Path;

    #[test]
    fn the_resource_location_is_a_file_uri_with_reserved_bytes_percent_encoded() {
        assert_eq!(
            file_uri(Path::new("/tmp/a-b_c.~d/resources")),
            "file:///tmp/a-b_c.~d/resources"
        );
        assert_eq!(
            file_uri(Path::new("/tmp/my fmu/#1/é")),
            "file:///tmp/my%20fmu/%231/%C3%A9"
        );
    }

    #[test]
    fn an_undefined_python_symbol_is_taken_for_a_missing_libpython_and_nothing_else_is() {
        let loader = "/tmp/x/binaries/linux64/Lag.so: undefined symbol: _Py_NoneStruct";
        assert_eq!(needs_python(loader), Some("_Py_NoneStruct"));
        assert_eq!(
            needs_python("a.so: undefined symbol: PyLong_FromLong"),
            Some("PyLong_FromLong")
        );
        assert_eq!(needs_python("a.so: undefined symbol: cblas_dgemm"), None);
        assert_eq!(needs_python("libfoo.so: cannot open shared object file"), None);
    }
}
