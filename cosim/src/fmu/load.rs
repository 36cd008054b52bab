//! Loading an FMU file: the checks before anything is loaded ([`inspect`]), then
//! [`FmuFile::load_with`] (unpacking, the `fmi` crate's parse, the library and its
//! functions, the validation).

use std::io::Read;
use std::path::{Path, PathBuf};

use anyhow::Result;
use fmi::fmi2::binding::Fmi2Binding;
use fmi::fmi2::import::Fmi2Import;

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

/// One FMU file, unpacked once; instances are created from it.
pub struct FmuFile {
    pub(super) path: PathBuf,
    pub(super) desc: ModelDescription,
    pub(super) import: Fmi2Import,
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
    /// co-simulation, the binary's file name), then the `fmi` crate's parser (which must
    /// accept the file whatever `validation` says: without it nothing can be instantiated)
    /// as it unpacks the FMU, then the validation, then the library (it loads, and exports
    /// the FMI functions).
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
        // last: opening the library runs the FMU's code, which a refused FMU never does
        let missing_optional = check_library(path, &lib, &import, &cs.model_identifier)?;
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
}

/// Opens the library `lib` of the FMU at `path` through the `fmi` crate's binding and
/// checks that it exports the FMI functions: a library that does not load, or lacks a
/// function the orchestrator calls, is refused with every missing one named; the other
/// missing ones are returned (and warned about). The library is closed again: each
/// instance opens it through a binding of its own.
fn check_library(path: &Path, lib: &str, import: &Fmi2Import, id: &str) -> Result<Vec<&'static str>> {
    let shown = path.display();
    let binding = guarded(|| fmi::traits::FmiImport::binding(import, id))
        .map_err(|panic| input(format!("{shown}: loading {lib} failed: {panic}")))?
        .map_err(|e| match e {
            fmi::Error::LibLoading { source } => input(format!(
                "{shown}: {lib} cannot be loaded: the loader says \"{source}\"; check that it \
                 is a shared library for Linux {} (`file {lib}` in the unpacked FMU) and that the \
                 libraries it needs are installed (`ldd {lib}`); re-export the FMU for this \
                 platform",
                std::env::consts::ARCH
            )),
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
    Ok(missing_optional)
}
