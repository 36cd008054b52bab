//! Writing a container FMU: the scenario as SSP (`cosim::ssp::export_ssp`, which packs the
//! builtin FMUs and checks the scenario against them), read back the way an instance will
//! read it, the interface resolved against the FMUs it holds, and the archive zipped by the
//! export layer with modelDescription.xml from [`crate::describe`].

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use cosim::scenario::FmuSource;
use cosim::ssp::ImportOptions;
use cosim::Scenario;
use fmi2_model::escape;
use fmi2_slave::package::{write_fmu, FmuPackage};

use crate::spec::{resolve, ContainerTable, OutputKind, Resolved};
use crate::{describe, SPEC_FILE, SYSTEM_FILE};

/// What [`export_fmu`] wrote.
#[derive(Clone, Debug)]
pub struct Exported {
    pub path: PathBuf,
    pub resolved: Resolved,
    /// The inner FMUs' file names.
    pub fmus: Vec<String>,
    pub instances: usize,
}

impl Exported {
    /// One line for the CLI.
    pub fn summary(&self) -> String {
        let r = &self.resolved;
        format!(
            "wrote {}: {} instances of {} inside ({}), {} parameters, {} inputs, {} outputs; \
             communication step {} s (a multiple of {} s)",
            self.path.display(),
            self.instances,
            self.fmus.len(),
            self.fmus.join(", "),
            r.parameters.len() + 1,
            r.inputs.len(),
            r.outputs.len(),
            r.step,
            r.inner_step,
        )
    }
}

/// Writes scenario `sc` as a container FMU at `out`; `binary` is this build's
/// `libcontainer.so`. `table` gives the interface from the scenario as the FMU will run it
/// (the SSP read back: its instances and the descriptions of their FMUs, in instance
/// order), so that a default can be made from the FMUs' variables.
pub fn export_fmu(
    sc: &Scenario,
    table: impl FnOnce(&Scenario, &[&fmi2_model::ModelDescription]) -> Result<ContainerTable>,
    binary: &Path,
    out: &Path,
) -> Result<Exported> {
    let tmp = tempfile::Builder::new()
        .prefix("orchestrator-export-fmu-")
        .tempdir()
        .context("creating a temporary folder")?;
    let ssp = tmp.path().join(SYSTEM_FILE);
    cosim::ssp::export_ssp(sc, &ssp)?;

    // what an instance will see: the SSP imported, its FMUs' descriptions
    let mut back = cosim::ssp::import_ssp(
        &ssp,
        &ImportOptions {
            extract_dir: tmp.path().join("inner"),
            step: Some(sc.experiment.step),
            stop: Some(sc.experiment.stop),
            resolver: Default::default(),
        },
    )
    .context("reading the exported SSP back")?;
    back.origin.stem = sc.origin.stem.clone();
    let mut files = Vec::new();
    let mut descs = Vec::new();
    for inst in &back.instances {
        let path = match back.fmu_source(&inst.fmu)? {
            FmuSource::Path(p) => p,
            FmuSource::Builtin(b) => anyhow::bail!("internal error: builtin:{b} left in the exported SSP"),
        };
        let (md, _) = cosim::fmu::inspect(&path)?;
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if !files.contains(&name) {
            files.push(name);
        }
        descs.push(md);
    }
    let models: Vec<&fmi2_model::ModelDescription> = descs.iter().collect();
    let table = table(&back, &models)?;
    let resolved = resolve(&back, &models, &table).map_err(|e| e.context(sc.origin.name.clone()))?;
    let desc = describe(&resolved);
    let spec_text = toml::to_string(&resolved).context("writing container.toml")?;
    let ssp_bytes = std::fs::read(&ssp).with_context(|| format!("reading {}", ssp.display()))?;
    write_fmu(
        &FmuPackage {
            desc: &desc,
            binary,
            documentation: documentation(&resolved, &back, &files),
            resources: vec![
                (SPEC_FILE.to_owned(), spec_text.into_bytes()),
                (SYSTEM_FILE.to_owned(), ssp_bytes),
            ],
        },
        out,
    )
    .map_err(anyhow::Error::msg)?;
    Ok(Exported {
        path: out.to_owned(),
        resolved,
        fmus: files,
        instances: back.instances.len(),
    })
}

/// Body of documentation/index.html: what is inside and how it steps.
fn documentation(r: &Resolved, sc: &Scenario, files: &[String]) -> String {
    let mut h = String::new();
    h.push_str(&format!(
        "<p>The scenario <code>{}</code> as one FMU: {} instances of {} ({}) with {} connections, \
         stepped inside each <code>fmi2DoStep</code> by the cosim master ({}) with the inner \
         step {} s. The communication step must be a whole multiple of {} s (default {} s); \
         other steps are refused with fmi2Error and a logged message. The FMUs and the \
         scenario are in <code>resources/{SYSTEM_FILE}</code> (SSP 1.0), the interface in \
         <code>resources/{SPEC_FILE}</code>.</p>\n",
        escape(&r.model_name),
        sc.instances.len(),
        files.len(),
        escape(files.join(", ")),
        sc.connections.len(),
        crate::spec::algorithm_name(sc.experiment.algorithm),
        r.inner_step,
        r.inner_step,
        r.step
    ));
    h.push_str("<p>Parameters set the inner instances' start values before they initialize; the outputs are read at the end of each communication step; the claims (<code>max_abs_ratio</code>, <code>count_outside</code>) reduce every inner step since the start. The FMU state is the inner FMUs' states together.</p>\n<h2>Outputs</h2>\n<table><tr><th>name</th><th>from</th></tr>\n");
    for o in &r.outputs {
        let from = match &o.kind {
            OutputKind::Source(s) => s.clone(),
            OutputKind::Ratio([n, d]) => format!("{n} / {d}"),
            OutputKind::MaxAbsRatio(p) => format!("max |n/d| over {} pairs", p.len()),
            OutputKind::CountOutside(t) => format!("count outside over {} triples", t.len()),
        };
        h.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td></tr>\n",
            escape(&o.name),
            escape(&from)
        ));
    }
    h.push_str("</table>\n");
    h
}
