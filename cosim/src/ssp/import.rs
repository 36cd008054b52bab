//! Reading an SSP 1.0 archive into a [`Scenario`] (see the module documentation of
//! [`crate::ssp`] for what is read and what is refused).

use std::collections::{BTreeMap, HashMap, HashSet};
use std::io::Read as _;
use std::path::{Path, PathBuf};

use anyhow::Result;

use super::{ANNOTATION_TYPE, FMU_MIME, NS_COSIM, NS_SSC, NS_SSD, NS_SSV, SSD_ENTRY, SSV_MIME};
use crate::error::{did_you_mean, input};
use crate::scenario::{
    make_grid, Algorithm, Experiment, InstanceSpec, LastStep, Origin, Output, Record, ResolverHandle,
    Scenario, StartValue,
};
use fmi2_model::xml::{self, Element};
use fmi2_model::{parse_xs_double, Causality, ModelDescription, VarType};

/// How to import an SSP.
#[derive(Clone, Debug, Default)]
pub struct ImportOptions {
    /// Folder the FMUs are extracted into (as `<extract_dir>/resources/<fmu>.fmu`, the path
    /// the SSD gives); the scenario's FMU paths point there, so it must outlive the run.
    pub extract_dir: PathBuf,
    /// Communication step: takes precedence over the SSP's (the `--step` option); required
    /// when the SSP gives none.
    pub step: Option<f64>,
    /// Stop time: takes precedence over the SSD's `DefaultExperiment stopTime`; required when
    /// the SSD has none.
    pub stop: Option<f64>,
    /// Handles the extension tables our annotation carries (e.g. a study's `[network]`).
    pub resolver: ResolverHandle,
}

/// Whether `path` names an SSP (extension `.ssp`, any case).
pub fn is_ssp(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.to_string_lossy().eq_ignore_ascii_case("ssp"))
}

/// Imports `path` for `orchestrator run`: the FMUs go to `<out>/ssp/` where `<out>` is
/// `out` or the default output folder `out/<ssp stem>`, which is where the run writes.
pub fn import_for_run(
    path: &Path,
    out: Option<&Path>,
    step: Option<f64>,
    stop: Option<f64>,
    resolver: ResolverHandle,
) -> Result<Scenario> {
    let stem = stem_of(path);
    let out_dir = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("out").join(&stem));
    import_ssp(
        path,
        &ImportOptions {
            extract_dir: out_dir.join("ssp"),
            step,
            stop,
            resolver,
        },
    )
}

fn stem_of(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "ssp".into())
}

/// A parameter value of an SSV parameter set.
#[derive(Clone, Debug)]
struct Param {
    name: String,
    value: StartValue,
    unit: Option<String>,
    /// Where it was given, for messages.
    at: String,
}

/// A parsed `ssd:Connector`.
#[derive(Clone, Debug)]
struct Connector {
    name: String,
    kind: String,
    /// Local name of the type element (`Real`, `Integer`, …).
    ty: Option<String>,
    unit: Option<String>,
    line: usize,
}

/// A parsed `ssd:Component`.
struct Component<'a> {
    node: &'a Element,
    name: String,
    source: String,
    connectors: Vec<Connector>,
    bindings: Vec<&'a Element>,
}

/// What our annotation says.
#[derive(Default)]
struct Ours {
    step: Option<f64>,
    algorithm: Option<Algorithm>,
    record_interval: Option<f64>,
    order: Option<Vec<String>>,
    record: Vec<String>,
    /// Extension tables (`fc:Extension table="..."`; `fc:Network` of earlier exports is the
    /// `network` table).
    extensions: BTreeMap<String, toml::Value>,
}

struct Importer {
    shown: String,
    zip: zip::ZipArchive<std::fs::File>,
    /// SSP features the orchestrator does not support, by name and place.
    unsupported: Vec<String>,
    /// Inconsistencies (names that do not exist, wrong kinds, malformed values).
    problems: Vec<String>,
}

fn at(n: &Element) -> String {
    match n.attr("name") {
        Some(name) => format!("<{} name=\"{name}\">, line {}", n.qname, n.line),
        None => format!("<{}>, line {}", n.qname, n.line),
    }
}

/// The archive entry a relative URI names, or why it cannot be one.
fn uri_to_entry(uri: &str) -> Result<String, &'static str> {
    let uri = uri.trim();
    if uri.contains('#') {
        return Err("a fragment identifier");
    }
    if let Some(colon) = uri.find(':') {
        let scheme = &uri[..colon];
        if !scheme.is_empty()
            && !scheme.contains('/')
            && scheme
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'))
        {
            return Err("a URI scheme (only paths relative to the SSD are supported)");
        }
    }
    if uri.starts_with('/') {
        return Err("an absolute path");
    }
    let mut decoded = Vec::with_capacity(uri.len());
    let b = uri.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = std::str::from_utf8(&b[i + 1..i + 3]).ok();
            if let Some(v) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                decoded.push(v);
                i += 3;
                continue;
            }
        }
        decoded.push(b[i]);
        i += 1;
    }
    let decoded = String::from_utf8(decoded).map_err(|_| "a malformed percent-encoding")?;
    let mut parts = Vec::new();
    for p in decoded.split('/') {
        match p {
            "" | "." => {}
            ".." => return Err("a path that leaves the archive (..)"),
            other => parts.push(other),
        }
    }
    if parts.is_empty() {
        return Err("an empty path");
    }
    Ok(parts.join("/"))
}

impl Importer {
    fn unsupported(&mut self, feature: impl Into<String>, node: &Element) {
        self.unsupported
            .push(format!("{} ({})", feature.into(), at(node)));
    }

    fn problem(&mut self, msg: impl Into<String>) {
        self.problems.push(msg.into());
    }

    fn read_entry(&mut self, name: &str) -> Result<Option<Vec<u8>>> {
        let mut entry = match self.zip.by_name(name) {
            Ok(e) => e,
            Err(zip::result::ZipError::FileNotFound) => return Ok(None),
            Err(e) => return Err(input(format!("{}: cannot read {name}: {e}", self.shown))),
        };
        let mut bytes = Vec::new();
        entry
            .read_to_end(&mut bytes)
            .map_err(|e| input(format!("{}: cannot read {name}: {e}", self.shown)))?;
        Ok(Some(bytes))
    }

    fn ssv_from_text(&mut self, text: &str, shown: &str) -> Result<Vec<Param>> {
        let root = xml::read(text).map_err(|m| input(format!("{}: {shown}: {m}", self.shown)))?;
        if !root.is(NS_SSV, "ParameterSet") {
            return Err(input(format!(
                "{}: {shown}: the root element is <{}> (namespace {}), expected ssv:ParameterSet \
                 of {NS_SSV}",
                self.shown,
                root.qname,
                root.ns.as_deref().unwrap_or("none")
            )));
        }
        Ok(self.parameter_set(&root, shown))
    }

    /// The parameters of an `ssv:ParameterSet`.
    fn parameter_set(&mut self, set: &Element, file: &str) -> Vec<Param> {
        if let Some(v) = set.attr("version") {
            if !v.starts_with("1.") {
                log::warn!(
                    "{}: {file}: parameter set version {v:?} (expected 1.x); reading it anyway",
                    self.shown
                );
            }
        }
        let mut out = Vec::new();
        for params in set.children_in(NS_SSV, "Parameters") {
            for p in params.children_in(NS_SSV, "Parameter") {
                let Some(name) = p.attr("name") else {
                    self.problem(format!("{file}: {}: a parameter without a name", at(p)));
                    continue;
                };
                let here = format!("{file}, line {}", p.line);
                let Some(typed) = p
                    .children
                    .iter()
                    .find(|c| c.ns.as_deref() == Some(NS_SSV) && c.name != "Annotations")
                else {
                    self.problem(format!("{here}: parameter {name:?} has no value element"));
                    continue;
                };
                let raw = typed.attr("value").unwrap_or_default();
                let value = match typed.name.as_str() {
                    "Real" => match parse_xs_double(raw) {
                        Some(x) => StartValue::Float(x),
                        None => {
                            self.problem(format!("{here}: parameter {name:?}: value {raw:?} is not a Real"));
                            continue;
                        }
                    },
                    "Integer" => match raw.trim().parse::<i64>() {
                        Ok(i) => StartValue::Int(i),
                        Err(_) => {
                            self.problem(format!(
                                "{here}: parameter {name:?}: value {raw:?} is not an Integer"
                            ));
                            continue;
                        }
                    },
                    "Boolean" => match raw.trim() {
                        "true" | "1" => StartValue::Bool(true),
                        "false" | "0" => StartValue::Bool(false),
                        _ => {
                            self.problem(format!(
                                "{here}: parameter {name:?}: value {raw:?} is not a Boolean"
                            ));
                            continue;
                        }
                    },
                    "String" => StartValue::Str(raw.to_owned()),
                    "Enumeration" | "Binary" => {
                        self.unsupported(
                            format!(
                                "{} parameter values (ssv:{}, parameter {name:?} in {file})",
                                typed.name, typed.name
                            ),
                            typed,
                        );
                        continue;
                    }
                    other => {
                        self.problem(format!(
                            "{here}: parameter {name:?}: unknown value element ssv:{other}"
                        ));
                        continue;
                    }
                };
                out.push(Param {
                    name: name.to_owned(),
                    value,
                    unit: typed.attr("unit").map(str::to_owned),
                    at: here,
                });
            }
        }
        out
    }

    /// The (prefixed) parameters of one `ssd:ParameterBinding`. `fmu` is the extracted FMU
    /// of the component that owns the binding (for `sourceBase="component"`).
    fn binding(&mut self, b: &Element, fmu: Option<&Path>) -> Result<Vec<Param>> {
        let ty = b.attr("type").unwrap_or(SSV_MIME);
        if ty != SSV_MIME {
            self.unsupported(format!("parameter bindings of type {ty:?} (only {SSV_MIME})"), b);
            return Ok(Vec::new());
        }
        for m in b.children_in(NS_SSD, "ParameterMapping") {
            self.unsupported("parameter mappings (ssd:ParameterMapping)", m);
        }
        let prefix = b.attr("prefix").unwrap_or("").to_owned();
        let inline = b.child_in(NS_SSD, "ParameterValues");
        let mut params = Vec::new();
        match (b.attr("source"), inline) {
            (Some(_), Some(_)) => {
                self.problem(format!(
                    "SystemStructure.ssd, {}: a parameter binding has both a source and inline \
                     ParameterValues; give one of them",
                    at(b)
                ));
            }
            (Some(src), None) => {
                let entry = match uri_to_entry(src) {
                    Ok(e) => e,
                    Err(why) => {
                        self.unsupported(format!("parameter sources given by {why} ({src:?})"), b);
                        return Ok(Vec::new());
                    }
                };
                let from_component = b.attr("sourceBase") == Some("component");
                let bytes = if from_component {
                    match fmu {
                        Some(f) => read_zip_entry(f, &entry)
                            .map_err(|e| input(format!("{}: {}: {e}", self.shown, f.display())))?,
                        None => {
                            self.problem(format!(
                                "SystemStructure.ssd, {}: sourceBase=\"component\" on a system-level binding",
                                at(b)
                            ));
                            return Ok(Vec::new());
                        }
                    }
                } else {
                    self.read_entry(&entry)?
                };
                let Some(bytes) = bytes else {
                    self.problem(format!(
                        "SystemStructure.ssd, {}: the parameter source {src:?} is not in the {}",
                        at(b),
                        if from_component { "component's FMU" } else { "SSP" }
                    ));
                    return Ok(Vec::new());
                };
                let text = String::from_utf8(bytes)
                    .map_err(|_| input(format!("{}: {entry} is not UTF-8 text", self.shown)))?;
                params = self.ssv_from_text(&text, &entry)?;
            }
            (None, Some(values)) => {
                for c in &values.children {
                    if c.is(NS_SSV, "ParameterSet") {
                        let mut ps = self.parameter_set(c, "SystemStructure.ssd");
                        params.append(&mut ps);
                    } else {
                        self.unsupported(
                            format!(
                                "inline parameter values other than ssv:ParameterSet (<{}>)",
                                c.qname
                            ),
                            c,
                        );
                    }
                }
            }
            (None, None) => {}
        }
        for p in &mut params {
            p.name = format!("{prefix}{}", p.name);
        }
        Ok(params)
    }

    fn connectors(&mut self, element: &Element) -> Vec<Connector> {
        let mut out = Vec::new();
        for cs in element.children_in(NS_SSD, "Connectors") {
            for c in cs.children_in(NS_SSD, "Connector") {
                let name = c.attr("name").unwrap_or_default().to_owned();
                let kind = c.attr("kind").unwrap_or_default().to_owned();
                if kind == "inout" {
                    self.unsupported("inout connectors (kind=\"inout\")", c);
                }
                let typed = c.children.iter().find(|t| {
                    t.ns.as_deref() == Some(NS_SSC)
                        && matches!(
                            t.name.as_str(),
                            "Real" | "Integer" | "Boolean" | "String" | "Enumeration" | "Binary"
                        )
                });
                if let Some(t) = typed.filter(|t| t.name == "Binary") {
                    self.unsupported("Binary connectors (ssc:Binary)", t);
                }
                out.push(Connector {
                    name,
                    kind,
                    ty: typed.map(|t| t.name.clone()),
                    unit: typed.and_then(|t| t.attr("unit")).map(str::to_owned),
                    line: c.line,
                });
            }
        }
        out
    }

    /// Our annotation (the first one; default: empty) and the first `FixedStepMaster
    /// stepSize` found in another tool's annotation, with that annotation's type.
    fn annotations(&mut self, lists: &[&Element]) -> (Ours, Option<(f64, String)>) {
        let mut ours = None;
        let mut foreign_step = None;
        for list in lists {
            for a in list.children_in(NS_SSC, "Annotation") {
                let ty = a.attr("type").unwrap_or_default();
                if ty != ANNOTATION_TYPE {
                    let step = a
                        .descendants()
                        .into_iter()
                        .find(|d| d.name == "FixedStepMaster" && d.attr("stepSize").is_some())
                        .and_then(|d| parse_xs_double(d.attr("stepSize").unwrap_or_default()));
                    match step {
                        Some(h) if foreign_step.is_none() => {
                            foreign_step = Some((h, ty.to_owned()));
                        }
                        _ => log::info!(
                            "{}: ignoring the annotation of type {ty:?} (line {})",
                            self.shown,
                            a.line
                        ),
                    }
                    continue;
                }
                let Some(c) = a.child_in(NS_COSIM, "CoSimulation") else {
                    self.problem(format!(
                        "SystemStructure.ssd, line {}: the {ANNOTATION_TYPE} annotation has no \
                         CoSimulation element of namespace {NS_COSIM}",
                        a.line
                    ));
                    continue;
                };
                if ours.is_some() {
                    log::warn!(
                        "{}: a second {ANNOTATION_TYPE} annotation (line {}) is ignored",
                        self.shown,
                        a.line
                    );
                    continue;
                }
                ours = Some(self.our_annotation(c));
            }
        }
        (ours.unwrap_or_default(), foreign_step)
    }

    /// What our `fc:CoSimulation` element says.
    fn our_annotation(&mut self, c: &Element) -> Ours {
        if c.attr("version").is_some_and(|v| v != "1") {
            log::warn!(
                "{}: {ANNOTATION_TYPE} annotation version {:?}; reading it as version 1",
                self.shown,
                c.attr("version").unwrap_or_default()
            );
        }
        let mut o = Ours::default();
        let num = |key: &str, me: &mut Self| -> Option<f64> {
            let s = c.attr(key)?;
            let v = parse_xs_double(s);
            if v.is_none() {
                me.problem(format!(
                    "SystemStructure.ssd, line {}: {ANNOTATION_TYPE} annotation: {key}={s:?} is \
                     not a number",
                    c.line
                ));
            }
            v
        };
        o.step = num("stepSize", self);
        o.record_interval = num("recordInterval", self);
        if let Some(a) = c.attr("algorithm") {
            match a.parse::<Algorithm>() {
                Ok(alg) => o.algorithm = Some(alg),
                Err(m) => self.problem(format!(
                    "SystemStructure.ssd, line {}: {ANNOTATION_TYPE} annotation: {m}",
                    c.line
                )),
            }
        }
        if let Some(order) = c.child_in(NS_COSIM, "Order") {
            o.order = Some(
                order
                    .children_in(NS_COSIM, "Instance")
                    .filter_map(|i| i.attr("name").map(str::to_owned))
                    .collect(),
            );
        }
        for r in c.children_in(NS_COSIM, "Record") {
            o.record.extend(
                r.children_in(NS_COSIM, "Variable")
                    .filter_map(|v| v.attr("name").map(str::to_owned)),
            );
        }
        let legacy = c.child_in(NS_COSIM, "Network").map(|n| ("network", n));
        let tables = c
            .children_in(NS_COSIM, "Extension")
            .filter_map(|n| n.attr("table").map(|t| (t, n)));
        for (table, n) in legacy.into_iter().chain(tables) {
            match n.text.parse::<toml::Table>() {
                Ok(v) => {
                    o.extensions.insert(table.to_owned(), toml::Value::Table(v));
                }
                Err(e) => self.problem(format!(
                    "SystemStructure.ssd, line {}: {ANNOTATION_TYPE} annotation: the {table} \
                     configuration does not parse: {e}",
                    n.line
                )),
            }
        }
        o
    }
}

fn read_zip_entry(archive: &Path, name: &str) -> Result<Option<Vec<u8>>, String> {
    let f = std::fs::File::open(archive).map_err(|e| e.to_string())?;
    let mut z = zip::ZipArchive::new(f).map_err(|e| e.to_string())?;
    let mut entry = match z.by_name(name) {
        Ok(e) => e,
        Err(zip::result::ZipError::FileNotFound) => return Ok(None),
        Err(e) => return Err(e.to_string()),
    };
    let mut bytes = Vec::new();
    entry.read_to_end(&mut bytes).map_err(|e| e.to_string())?;
    Ok(Some(bytes))
}

fn causality_of_kind(kind: &str) -> Option<Causality> {
    match kind {
        "input" => Some(Causality::Input),
        "output" => Some(Causality::Output),
        "parameter" => Some(Causality::Parameter),
        "calculatedParameter" => Some(Causality::CalculatedParameter),
        _ => None,
    }
}

fn type_matches(ty: &str, v: VarType) -> bool {
    matches!(
        (ty, v),
        ("Real", VarType::Real)
            | ("Integer", VarType::Integer)
            | ("Boolean", VarType::Boolean)
            | ("String", VarType::String)
            | ("Enumeration", VarType::Enumeration)
            | ("Integer", VarType::Enumeration)
    )
}

/// Imports an SSP 1.0 archive (see [`crate::ssp`]). The FMUs are extracted into
/// `opts.extract_dir`; the returned scenario is checked against them.
///
/// Every phase records what it cannot honour instead of failing at once, so that one error
/// lists every unsupported feature and every mismatch; only what the later phases cannot
/// do without (a readable SSD with a system, the FMUs and parameter files it names) fails
/// on the spot.
pub fn import_ssp(path: &Path, opts: &ImportOptions) -> Result<Scenario> {
    let mut im = Importer::open(path)?;
    let root = im.read_ssd()?;
    let system = im.system(&root)?;
    let (start, ssd_stop) = im.default_experiment(&root);
    let (ours, foreign_step) = im.annotations(&annotation_lists(&root, &system));
    let fmus = im.extract_fmus(&system.components, &opts.extract_dir)?;
    im.check_connectors(&system, &fmus);
    let connections = im.connections(&system, &fmus);
    let starts = im.parameter_bindings(&system, &fmus, &opts.extract_dir)?;
    let step = im.communication_step(opts.step, ours.step, foreign_step.as_ref());
    im.refuse_what_cannot_be_honoured()?;
    let (experiment, interval) = im.experiment(start, step, opts.stop.or(ssd_stop), opts.step, &ours)?;

    let sc = Scenario {
        connections,
        experiment,
        record: Record {
            interval,
            variables: ours.record,
        },
        output: Output::default(),
        instances: instances(&system.components, &fmus, starts),
        fmus: fmus.entries,
        checks: Vec::new(),
        extensions: ours.extensions,
        origin: Origin {
            name: format!("{} (SSP)", im.shown),
            dir: opts.extract_dir.clone(),
            stem: stem_of(path),
            text: None,
        },
        resolver: opts.resolver.clone(),
        overrides: Default::default(),
    };
    sc.check_static()?;
    let per_instance: Vec<&ModelDescription> = sc.instances.iter().map(|i| &fmus.models[&i.fmu]).collect();
    sc.resolve(&per_instance)?;
    Ok(sc)
}

/// What the import reads of the `ssd:System`.
struct System<'a> {
    components: Vec<Component<'a>>,
    /// `ssd:Connection` elements, in document order.
    connections: Vec<&'a Element>,
    /// System-level `ssd:ParameterBinding` elements.
    bindings: Vec<&'a Element>,
    /// The system's `ssd:Annotations` lists.
    annotations: Vec<&'a Element>,
    /// The system's own connectors (nothing may connect to them).
    connectors: Vec<Connector>,
}

impl<'a> System<'a> {
    /// The first component called `name`.
    fn component(&self, name: &str) -> Option<&Component<'a>> {
        self.components.iter().find(|c| c.name == name)
    }

    /// The model description of the first component called `name`, if its FMU was read.
    fn model<'f>(&self, fmus: &'f Fmus, name: &str) -> Option<&'f ModelDescription> {
        fmus.model(self.component(name)?)
    }

    /// The connector `name` that component `comp` declares.
    fn connector(&self, comp: &str, name: &str) -> Option<&Connector> {
        self.component(comp)?.connectors.iter().find(|k| k.name == name)
    }
}

/// The components' FMUs, extracted once per source.
struct Fmus {
    /// `[fmus]` key → archive entry (also the path under the extract folder).
    entries: BTreeMap<String, String>,
    /// Component source → `[fmus]` key.
    key_of_source: HashMap<String, String>,
    /// `[fmus]` key → model description.
    models: HashMap<String, ModelDescription>,
}

impl Fmus {
    fn key(&self, c: &Component<'_>) -> Option<&String> {
        self.key_of_source.get(&c.source)
    }

    fn model(&self, c: &Component<'_>) -> Option<&ModelDescription> {
        self.models.get(self.key(c)?)
    }
}

/// Where annotations may be: in the system, in the default experiment and at the root, in
/// the order they are read (the first of our annotations counts).
fn annotation_lists<'a>(root: &'a Element, system: &System<'a>) -> Vec<&'a Element> {
    let mut lists = system.annotations.clone();
    if let Some(de) = root.child_in(NS_SSD, "DefaultExperiment") {
        lists.extend(de.children_in(NS_SSD, "Annotations"));
    }
    lists.extend(root.children_in(NS_SSD, "Annotations"));
    lists
}

/// One instance per component, with the start values bound to it.
fn instances(
    components: &[Component<'_>],
    fmus: &Fmus,
    starts: Vec<BTreeMap<String, StartValue>>,
) -> Vec<InstanceSpec> {
    components
        .iter()
        .zip(starts)
        .map(|(c, start)| InstanceSpec {
            name: c.name.clone(),
            fmu: fmus.key(c).cloned().unwrap_or_default(),
            start,
        })
        .collect()
}

impl Importer {
    /// Opens the archive.
    fn open(path: &Path) -> Result<Importer> {
        let shown = path.display().to_string();
        let file = match std::fs::File::open(path) {
            Ok(f) => f,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(input(format!("SSP file {shown} does not exist; check the path")))
            }
            Err(e) => return Err(input(format!("cannot open SSP file {shown}: {e}"))),
        };
        let zip = zip::ZipArchive::new(file).map_err(|e| {
            input(format!(
                "{shown} is not an SSP: it is not a zip archive ({e}); an SSP is a zip file with \
                 SystemStructure.ssd at its root"
            ))
        })?;
        Ok(Importer {
            shown,
            zip,
            unsupported: Vec::new(),
            problems: Vec::new(),
        })
    }

    /// The root element of `SystemStructure.ssd` (other `.ssd` variants are not read).
    fn read_ssd(&mut self) -> Result<Element> {
        let shown = self.shown.clone();
        let others: Vec<String> = self
            .zip
            .file_names()
            .filter(|n| n.ends_with(".ssd") && *n != SSD_ENTRY)
            .map(str::to_owned)
            .collect();
        let Some(bytes) = self.read_entry(SSD_ENTRY)? else {
            return Err(input(format!(
                "{shown} has no {SSD_ENTRY} at the root of the archive{}; every SSP needs one",
                if others.is_empty() {
                    String::new()
                } else {
                    format!(" (it has {})", others.join(", "))
                }
            )));
        };
        if !others.is_empty() {
            log::info!(
                "{shown}: using {SSD_ENTRY}; the variants {} are not read",
                others.join(", ")
            );
        }
        let text = String::from_utf8(bytes).map_err(|_| {
            input(format!(
                "{shown}: {SSD_ENTRY} is not valid UTF-8; save it as UTF-8"
            ))
        })?;
        let root = xml::read(&text).map_err(|m| input(format!("{shown}: {SSD_ENTRY}: {m}")))?;
        if !root.is(NS_SSD, "SystemStructureDescription") {
            return Err(input(format!(
                "{shown}: {SSD_ENTRY}: the root element is <{}> in namespace {}; an SSP 1.0 SSD has \
                 ssd:SystemStructureDescription in namespace {NS_SSD}",
                root.qname,
                root.ns.as_deref().unwrap_or("(none)")
            )));
        }
        Ok(root)
    }

    /// The `ssd:System`: its components, connections, bindings, annotations and connectors.
    fn system<'a>(&mut self, root: &'a Element) -> Result<System<'a>> {
        let shown = self.shown.clone();
        if let Some(v) = root.attr("version") {
            if !v.starts_with("1.") {
                self.unsupported(format!("SSD version {v:?} (this importer reads SSP 1.x)"), root);
            }
        }
        let Some(system) = root.child_in(NS_SSD, "System") else {
            return Err(input(format!("{shown}: {SSD_ENTRY} has no ssd:System element")));
        };
        let mut out = System {
            components: Vec::new(),
            connections: Vec::new(),
            bindings: Vec::new(),
            annotations: Vec::new(),
            connectors: self.connectors(system),
        };
        for child in &system.children {
            if child.ns.as_deref() != Some(NS_SSD) {
                log::warn!(
                    "{shown}: ignoring <{}> in the system (line {})",
                    child.qname,
                    child.line
                );
                continue;
            }
            match child.name.as_str() {
                "Connectors" | "ElementGeometry" | "SystemGeometry" | "GraphicalElements" => {}
                "ParameterBindings" => out.bindings.extend(child.children_in(NS_SSD, "ParameterBinding")),
                "Elements" => {
                    for e in &child.children {
                        self.element(e, &mut out.components);
                    }
                }
                "Connections" => out.connections.extend(child.children_in(NS_SSD, "Connection")),
                "SignalDictionaries" => {
                    self.unsupported("signal dictionaries (ssd:SignalDictionaries)", child)
                }
                "Annotations" => out.annotations.push(child),
                other => log::warn!(
                    "{shown}: ignoring ssd:{other} in the system (line {})",
                    child.line
                ),
            }
        }
        if out.components.is_empty() && self.unsupported.is_empty() {
            return Err(input(format!("{shown}: the system has no components")));
        }
        Ok(out)
    }

    /// One child of `ssd:Elements`: a component is added to `components`, anything else is
    /// unsupported.
    fn element<'a>(&mut self, e: &'a Element, components: &mut Vec<Component<'a>>) {
        match (e.ns.as_deref() == Some(NS_SSD), e.name.as_str()) {
            (true, "Component") => {
                let ty = e.attr("type").unwrap_or(FMU_MIME);
                if ty != FMU_MIME {
                    let what = match ty {
                        "application/x-ssp-definition" => " (a nested SSD)",
                        "application/x-ssp-package" => " (a nested SSP)",
                        _ => "",
                    };
                    self.unsupported(format!("components of type {ty:?}{what}"), e);
                }
                if e.attr("implementation") == Some("ModelExchange") {
                    self.unsupported("Model Exchange components (implementation=\"ModelExchange\")", e);
                }
                let connectors = self.connectors(e);
                let bindings = e
                    .children_in(NS_SSD, "ParameterBindings")
                    .flat_map(|b| b.children_in(NS_SSD, "ParameterBinding"))
                    .collect();
                let (Some(name), Some(source)) = (e.attr("name"), e.attr("source")) else {
                    self.problem(format!(
                        "{SSD_ENTRY}, {}: a component needs name and source",
                        at(e)
                    ));
                    return;
                };
                components.push(Component {
                    node: e,
                    name: name.to_owned(),
                    source: source.to_owned(),
                    connectors,
                    bindings,
                });
            }
            (true, "System") => self.unsupported("nested systems (ssd:System inside ssd:Elements)", e),
            (true, "SignalDictionaryReference") => {
                self.unsupported("signal dictionaries (ssd:SignalDictionaryReference)", e)
            }
            _ => self.unsupported(format!("elements of kind <{}>", e.qname), e),
        }
    }

    /// `DefaultExperiment startTime` (default 0) and `stopTime`.
    fn default_experiment(&mut self, root: &Element) -> (f64, Option<f64>) {
        let mut start = 0.0;
        let mut stop = None;
        if let Some(de) = root.child_in(NS_SSD, "DefaultExperiment") {
            if let Some(s) = de.attr("startTime") {
                match parse_xs_double(s) {
                    Some(v) => start = v,
                    None => self.problem(format!(
                        "{SSD_ENTRY}, line {}: startTime={s:?} is not a number",
                        de.line
                    )),
                }
            }
            if let Some(s) = de.attr("stopTime") {
                match parse_xs_double(s) {
                    Some(v) => stop = Some(v),
                    None => self.problem(format!(
                        "{SSD_ENTRY}, line {}: stopTime={s:?} is not a number",
                        de.line
                    )),
                }
            }
        }
        (start, stop)
    }

    /// Extracts each component's FMU into `extract_dir` (once per source) and reads its
    /// model description. A component whose FMU is refused gets no `[fmus]` key.
    fn extract_fmus(&mut self, components: &[Component<'_>], extract_dir: &Path) -> Result<Fmus> {
        let shown = self.shown.clone();
        let mut fmus = Fmus {
            entries: BTreeMap::new(),
            key_of_source: HashMap::new(),
            models: HashMap::new(),
        };
        let mut keys_taken = HashSet::new();
        for c in components {
            if fmus.key_of_source.contains_key(&c.source) {
                continue;
            }
            let entry = match uri_to_entry(&c.source) {
                Ok(e) => e,
                Err(why) => {
                    self.unsupported(
                        format!(
                            "component sources given by {why} ({:?}); the FMU must be in the SSP",
                            c.source
                        ),
                        c.node,
                    );
                    continue;
                }
            };
            let Some(bytes) = self.read_entry(&entry)? else {
                return Err(input(format!(
                    "{shown}: component {:?} has source {:?}, but the SSP has no {entry}",
                    c.name, c.source
                )));
            };
            let dest = extract_dir.join(&entry);
            if let Some(dir) = dest.parent() {
                std::fs::create_dir_all(dir).map_err(|e| {
                    input(format!(
                        "cannot create {} to extract the FMUs of {shown}: {e}; choose another output \
                         folder with --out",
                        dir.display()
                    ))
                })?;
            }
            std::fs::write(&dest, &bytes)
                .map_err(|e| input(format!("cannot write {}: {e}", dest.display())))?;
            let (md, _) = crate::fmu::inspect(&dest)
                .map_err(|e| input(format!("{shown}: component {:?} ({}): {e:#}", c.name, c.source)))?;
            if md.co_simulation.is_none() {
                self.unsupported(
                    format!("Model Exchange FMUs ({} has no <CoSimulation>)", c.source),
                    c.node,
                );
            }
            let stem = Path::new(&entry)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "fmu".into());
            let mut key = stem.clone();
            let mut n = 2;
            while !keys_taken.insert(key.clone()) {
                key = format!("{stem}-{n}");
                n += 1;
            }
            fmus.entries.insert(key.clone(), entry);
            fmus.key_of_source.insert(c.source.clone(), key.clone());
            fmus.models.insert(key, md);
        }
        Ok(fmus)
    }

    /// Checks the declared connectors against the FMU variables: name, kind, type, unit.
    fn check_connectors(&mut self, system: &System<'_>, fmus: &Fmus) {
        for c in &system.components {
            let Some(md) = system.model(fmus, &c.name) else {
                continue;
            };
            for k in &c.connectors {
                let Some(v) = md.variable(&k.name) else {
                    self.problem(format!(
                        "{SSD_ENTRY}, line {}: component {:?} has a connector {:?}, but its FMU has no \
                         such variable{}",
                        k.line,
                        c.name,
                        k.name,
                        did_you_mean(&k.name, md.variables.iter().map(|v| v.name.as_str()))
                    ));
                    continue;
                };
                if let Some(want) = causality_of_kind(&k.kind) {
                    if want != v.causality {
                        self.problem(format!(
                            "{SSD_ENTRY}, line {}: connector {}.{} has kind={:?}, but the FMU variable \
                             is {} {}",
                            k.line,
                            c.name,
                            k.name,
                            k.kind,
                            if v.causality.name().starts_with(['a', 'e', 'i', 'o', 'u']) {
                                "an"
                            } else {
                                "a"
                            },
                            v.causality
                        ));
                    }
                }
                if let Some(ty) = &k.ty {
                    if ty != "Binary" && !type_matches(ty, v.ty) {
                        self.problem(format!(
                            "{SSD_ENTRY}, line {}: connector {}.{} is ssc:{ty}, but the FMU variable is {}",
                            k.line, c.name, k.name, v.ty
                        ));
                    }
                }
                if let (Some(u), Some(vu)) = (&k.unit, &v.unit) {
                    if u != vu {
                        self.unsupported.push(format!(
                            "unit conversions (connector {}.{} has unit {u:?}, its FMU variable {vu:?}; \
                             line {})",
                            c.name, k.name, k.line
                        ));
                    }
                }
            }
        }
    }

    /// The connections as `"a.x -> b.y"`, oriented output → input (an SSD may give either
    /// end first).
    fn connections(&mut self, system: &System<'_>, fmus: &Fmus) -> Vec<String> {
        let mut out = Vec::new();
        for c in &system.connections {
            if let Some(conn) = self.connection(system, fmus, c) {
                out.push(conn);
            }
        }
        if !system.connectors.is_empty() && out.len() == system.connections.len() {
            log::warn!(
                "{}: the system declares connectors of its own ({}); nothing connects them, \
                 they are ignored",
                self.shown,
                system
                    .connectors
                    .iter()
                    .map(|k| k.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        out
    }

    /// One `ssd:Connection`, or `None` when it cannot be honoured (said why).
    fn connection(&mut self, system: &System<'_>, fmus: &Fmus, c: &Element) -> Option<String> {
        let shown = self.shown.clone();
        let (Some(sc_), Some(ec)) = (c.attr("startConnector"), c.attr("endConnector")) else {
            self.problem(format!(
                "{SSD_ENTRY}, {}: a connection needs startConnector and endConnector",
                at(c)
            ));
            return None;
        };
        let (Some(se), Some(ee)) = (c.attr("startElement"), c.attr("endElement")) else {
            let uses: Vec<&str> = [
                c.attr("startElement").map(|_| ec),
                c.attr("endElement").map(|_| sc_),
            ]
            .into_iter()
            .flatten()
            .collect();
            self.unsupported(
                format!(
                    "connections to the system's own connectors (system inputs/outputs: {})",
                    if uses.is_empty() {
                        format!("{sc_} → {ec}")
                    } else {
                        uses.join(", ")
                    }
                ),
                c,
            );
            return None;
        };
        for t in c.children.iter().filter(|t| t.ns.as_deref() == Some(NS_SSC)) {
            self.unsupported(format!("connection transformations (ssc:{})", t.name), t);
        }
        let mut ends = Vec::new();
        for (el, con) in [(se, sc_), (ee, ec)] {
            let Some(md) = system.model(fmus, el) else {
                if system.component(el).is_none() {
                    self.problem(format!(
                        "{SSD_ENTRY}, line {}: connection {se}.{sc_} → {ee}.{ec}: there is no component {el:?}{}",
                        c.line,
                        did_you_mean(el, system.components.iter().map(|k| k.name.as_str()))
                    ));
                }
                break;
            };
            let Some(v) = md.variable(con) else {
                self.problem(format!(
                    "{SSD_ENTRY}, line {}: connection {se}.{sc_} → {ee}.{ec}: the FMU of {el:?} has \
                     no variable {con:?}{}",
                    c.line,
                    did_you_mean(con, md.variables.iter().map(|v| v.name.as_str()))
                ));
                break;
            };
            if system.connector(el, con).is_none() {
                log::warn!(
                    "{shown}: connection {se}.{sc_} → {ee}.{ec} (line {}) uses {el}.{con}, which \
                     component {el:?} does not declare as a connector",
                    c.line
                );
            }
            ends.push((el, con, v.causality));
        }
        let [a, b] = ends.as_slice() else { return None };
        let (from, to) = match (a.2, b.2) {
            (Causality::Output, Causality::Input) => (a, b),
            (Causality::Input, Causality::Output) => (b, a),
            (Causality::Output, Causality::Parameter | Causality::CalculatedParameter)
            | (Causality::Parameter | Causality::CalculatedParameter, Causality::Output)
            | (Causality::Parameter | Causality::CalculatedParameter, Causality::Input)
            | (Causality::Input, Causality::Parameter | Causality::CalculatedParameter)
            | (Causality::Parameter, Causality::Parameter) => {
                self.unsupported(
                    format!("connections to or from parameters ({se}.{sc_} → {ee}.{ec})"),
                    c,
                );
                return None;
            }
            (x, y) => {
                self.problem(format!(
                    "{SSD_ENTRY}, line {}: connection {se}.{sc_} → {ee}.{ec} joins {x} {} and {y} {}; \
                     a connection goes from an output to an input",
                    c.line, a.1, b.1
                ));
                return None;
            }
        };
        let suppress = matches!(c.attr("suppressUnitConversion"), Some("true" | "1"));
        if !suppress {
            let unit = |el: &str, con: &str| {
                system
                    .connector(el, con)
                    .and_then(|k| k.unit.clone())
                    .or_else(|| {
                        system
                            .model(fmus, el)
                            .and_then(|m| m.variable(con))
                            .and_then(|v| v.unit.clone())
                    })
            };
            if let (Some(u1), Some(u2)) = (unit(from.0, from.1), unit(to.0, to.1)) {
                if u1 != u2 {
                    self.unsupported(
                        format!(
                            "unit conversions ({}.{} in {u1:?} → {}.{} in {u2:?})",
                            from.0, from.1, to.0, to.1
                        ),
                        c,
                    );
                }
            }
        }
        Some(format!("{}.{} -> {}.{}", from.0, from.1, to.0, to.1))
    }

    /// The start values of each component: its own bindings, then the system's, which take
    /// precedence (later bindings override earlier ones).
    fn parameter_bindings(
        &mut self,
        system: &System<'_>,
        fmus: &Fmus,
        extract_dir: &Path,
    ) -> Result<Vec<BTreeMap<String, StartValue>>> {
        let components = &system.components;
        let mut starts: Vec<BTreeMap<String, StartValue>> = vec![BTreeMap::new(); components.len()];
        for (ci, comp) in components.iter().enumerate() {
            let fmu = fmus
                .key(comp)
                .and_then(|k| fmus.entries.get(k))
                .map(|e| extract_dir.join(e));
            for b in &comp.bindings {
                let params = self.binding(b, fmu.as_deref())?;
                for p in &params {
                    self.apply(system, fmus, ci, &p.name, p, &mut starts[ci]);
                }
            }
        }
        for b in &system.bindings {
            let params = self.binding(b, None)?;
            for p in &params {
                match p.name.split_once('.') {
                    Some((comp, var)) if components.iter().any(|c| c.name == comp) => {
                        let ci = components.iter().position(|c| c.name == comp).unwrap_or_default();
                        self.apply(system, fmus, ci, var, p, &mut starts[ci]);
                    }
                    Some((comp, _)) => self.problem(format!(
                        "{}: system-level parameter {:?}: there is no component {comp:?}{}",
                        p.at,
                        p.name,
                        did_you_mean(comp, components.iter().map(|c| c.name.as_str()))
                    )),
                    None => self.unsupported.push(format!(
                        "parameters of the system's own connectors ({:?}; {})",
                        p.name, p.at
                    )),
                }
            }
        }
        Ok(starts)
    }

    /// Sets `var` of component `ci` to the value of `p`, if its FMU has that variable in
    /// the parameter's unit.
    fn apply(
        &mut self,
        system: &System<'_>,
        fmus: &Fmus,
        ci: usize,
        var: &str,
        p: &Param,
        starts: &mut BTreeMap<String, StartValue>,
    ) {
        let comp = &system.components[ci];
        let Some(md) = system.model(fmus, &comp.name) else {
            return;
        };
        let Some(v) = md.variable(var) else {
            self.problem(format!(
                "{}: parameter {:?} is bound to component {:?}, whose FMU has no variable {var:?}{}",
                p.at,
                p.name,
                comp.name,
                did_you_mean(var, md.variables.iter().map(|v| v.name.as_str()))
            ));
            return;
        };
        if let (Some(u), Some(vu)) = (&p.unit, &v.unit) {
            if u != vu {
                self.unsupported.push(format!(
                    "unit conversions of parameter values ({}.{var} given in {u:?}, the FMU uses {vu:?}; {})",
                    comp.name, p.at
                ));
                return;
            }
        }
        starts.insert(var.to_owned(), p.value.clone());
    }

    /// The communication step: `--step`, else our annotation's, else another tool's.
    fn communication_step(
        &self,
        forced: Option<f64>,
        ours: Option<f64>,
        foreign: Option<&(f64, String)>,
    ) -> Option<f64> {
        if forced.is_none() && ours.is_none() {
            if let Some((h, ty)) = foreign {
                log::info!(
                    "{}: taking the communication step {h} s from the {ty:?} annotation",
                    self.shown
                );
            }
        }
        forced.or(ours).or(foreign.map(|(h, _)| *h))
    }

    /// Fails with every unsupported feature and every mismatch the phases recorded.
    fn refuse_what_cannot_be_honoured(&self) -> Result<()> {
        let shown = &self.shown;
        if self.unsupported.is_empty() && self.problems.is_empty() {
            return Ok(());
        }
        let mut msg = String::new();
        if !self.unsupported.is_empty() {
            msg.push_str(&format!(
                "{shown} uses SSP features the orchestrator does not support:\n{}",
                self.unsupported
                    .iter()
                    .map(|u| format!("  - {u}"))
                    .collect::<Vec<_>>()
                    .join("\n")
            ));
            msg.push_str(
                "\nflatten the system into FMU components wired output to input, with the parameter \
                 values given directly (no mappings, transformations or unit conversions)",
            );
        }
        if !self.problems.is_empty() {
            if !msg.is_empty() {
                msg.push('\n');
            }
            msg.push_str(&format!(
                "{shown}: {SSD_ENTRY} does not match its FMUs:\n{}",
                self.problems
                    .iter()
                    .map(|u| format!("  - {u}"))
                    .collect::<Vec<_>>()
                    .join("\n")
            ));
        }
        Err(input(msg))
    }

    /// `[experiment]` and the record interval. A record interval that `--step` (`forced`)
    /// does not divide is dropped, as `--step` does for a scenario file.
    fn experiment(
        &self,
        start: f64,
        step: Option<f64>,
        stop: Option<f64>,
        forced: Option<f64>,
        ours: &Ours,
    ) -> Result<(Experiment, Option<f64>)> {
        let shown = &self.shown;
        let Some(step) = step else {
            return Err(input(format!(
                "{shown}: the SSP does not give the communication step (it has no {ANNOTATION_TYPE} \
                 annotation with stepSize, and no FixedStepMaster stepSize in another tool's \
                 annotation); give it with --step SECONDS"
            )));
        };
        let Some(stop) = stop else {
            return Err(input(format!(
                "{shown}: the SSD has no DefaultExperiment stopTime; give the stop time with --stop \
                 SECONDS"
            )));
        };
        let mut interval = ours.record_interval;
        if let (Some(iv), Some(h)) = (interval, forced) {
            if make_grid(start, stop, h, Some(iv), LastStep::Shorten).is_err()
                && make_grid(start, stop, h, None, LastStep::Shorten).is_ok()
            {
                log::warn!(
                    "--step {h}: the SSP's record interval {iv} is not a multiple of it; recording \
                     every step"
                );
                interval = None;
            }
        }
        let experiment = Experiment {
            start,
            stop,
            step,
            algorithm: ours.algorithm.unwrap_or_default(),
            order: ours.order.clone(),
        };
        Ok((experiment, interval))
    }
}
