//! `orchestrator info FMU`: what an FMU is, without running it.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;

use fmi2_model::ModelDescription;

/// A text description of the FMU: model, capabilities, default experiment, binaries, a
/// table of variables (name, value reference, type, causality, variability, unit, start,
/// min/max, description) and what the validation of its modelDescription.xml found.
pub fn fmu_info(path: &Path) -> Result<String> {
    fmu_info_with(path, true)
}

/// [`fmu_info`]; `validate = false` (the CLI's `--no-validate`) leaves the validation out.
/// An FMU with problems is shown all the same, with every problem, its line and rule.
pub fn fmu_info_with(path: &Path, validate: bool) -> Result<String> {
    let (md, names) = crate::fmu::inspect(path)?;
    if let Some(md3) = crate::fmu::inspect_fmi3(path)? {
        return Ok(fmi3_info(path, &md, &md3, &names, validate));
    }
    let mut s = format_info(path, &md, &names);
    if md.co_simulation.is_none() {
        let _ = writeln!(s, "\nNot runnable: {}", crate::fmu::no_co_simulation(path, &md));
    }
    if validate {
        write_validation(&mut s, &fmi2_model::validate(&md));
    } else {
        let _ = writeln!(s, "\nValidation: skipped (--no-validate)");
    }
    Ok(s)
}

/// [`fmu_info_with`] of an FMI 3.0 FMU: the model and capabilities as for FMI 2.0 (from
/// the view of its description), its variables as FMI 3.0 declares them (base type with
/// the array's shape, the structural parameters that size it), and the FMI 3.0 validation.
fn fmi3_info(
    path: &Path,
    view: &ModelDescription,
    md: &fmi3_model::ModelDescription,
    files: &[String],
    validate: bool,
) -> String {
    let mut s = String::new();
    write_model(&mut s, path, view, files);
    write_capabilities(&mut s, view);
    let rows: Vec<[String; 9]> = md
        .variables
        .iter()
        .map(|v| {
            let ty = if v.is_array() {
                let dims: Vec<String> = v
                    .dimensions
                    .iter()
                    .map(|d| match (d.start, d.value_reference) {
                        (Some(n), _) => n.to_string(),
                        (None, Some(vr)) => {
                            let p = md.variable_by_vr(vr);
                            let name = p.map_or_else(|| format!("vr {vr}"), |p| p.name.clone());
                            let n = p
                                .and_then(|p| p.start.first())
                                .and_then(fmi3_model::Value::as_u64)
                                .map_or_else(|| "?".to_owned(), |n| n.to_string());
                            format!("{name}={n}")
                        }
                        (None, None) => "?".to_owned(),
                    })
                    .collect();
                format!("{}[{}]", v.ty, dims.join(","))
            } else {
                v.ty.to_string()
            };
            let fmt = |x: &fmi3_model::Value| match x {
                fmi3_model::Value::String(t) => format!("{t:?}"),
                fmi3_model::Value::Boolean(b) => b.to_string(),
                fmi3_model::Value::Float(f) => f.to_string(),
                fmi3_model::Value::Int(i) => i.to_string(),
                fmi3_model::Value::UInt(u) => u.to_string(),
                fmi3_model::Value::Binary(b) => format!("{} bytes", b.len()),
            };
            let range = match (&v.min, &v.max) {
                (None, None) => String::new(),
                (a, b) => format!(
                    "{}..{}",
                    a.as_ref().map(fmt).unwrap_or_default(),
                    b.as_ref().map(fmt).unwrap_or_default()
                ),
            };
            [
                v.name.clone(),
                v.vr.to_string(),
                ty,
                v.causality.to_string(),
                v.variability.to_string(),
                v.unit.clone().unwrap_or_default(),
                v.start.iter().map(fmt).collect::<Vec<_>>().join(" "),
                range,
                v.description.clone().unwrap_or_default(),
            ]
        })
        .collect();
    write_table(&mut s, rows);
    let _ = writeln!(
        s,
        "Array elements are named with 1-based indices in row-major order (`u[1]`, `A[1,2]`) in \
         connections, start values and results."
    );
    if let Some(why) = crate::fmu::fmi3_refusal(path, md) {
        let _ = writeln!(s, "\nNot runnable: {why}");
    }
    if !validate {
        let _ = writeln!(s, "\nValidation: skipped (--no-validate)");
        return s;
    }
    let problems = fmi3_model::validate(md);
    if problems.is_empty() {
        let _ = writeln!(s, "\nValidation: modelDescription.xml follows FMI 3.0");
    } else {
        let (errors, warnings): (Vec<_>, Vec<_>) =
            problems.iter().cloned().partition(fmi2_model::Problem::is_error);
        let _ = writeln!(
            s,
            "\nValidation: modelDescription.xml does not follow FMI 3.0 ({} errors, {} warnings; \
             `run` and `simulate` refuse an FMU with errors unless given --no-validate):{}",
            errors.len(),
            warnings.len(),
            crate::fmu::problem_list(&problems, usize::MAX)
        );
    }
    s
}

/// What the validation found: every problem, with its line and rule, the errors (which
/// `run` and `simulate` refuse) apart from the warnings (with which they run).
fn write_validation(s: &mut String, problems: &[fmi2_model::Problem]) {
    if problems.is_empty() {
        let _ = writeln!(s, "\nValidation: modelDescription.xml follows FMI 2.0");
        return;
    }
    let (errors, warnings): (Vec<_>, Vec<_>) =
        problems.iter().cloned().partition(fmi2_model::Problem::is_error);
    let plural = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
    let verdict = if errors.is_empty() {
        "`run` and `simulate` run the FMU and warn"
    } else {
        "`run` and `simulate` refuse the FMU for its errors unless given --no-validate"
    };
    let _ = writeln!(
        s,
        "\nValidation: modelDescription.xml does not follow FMI 2.0 ({}: {}, {}; {verdict}):",
        plural(problems.len(), "problem"),
        plural(errors.len(), "error"),
        plural(warnings.len(), "warning"),
    );
    if !errors.is_empty() {
        let _ = writeln!(
            s,
            "Errors (fmpy refuses to simulate these, the FMI Library to load them, or the run \
             would be wrong):{}",
            crate::fmu::problem_list(&errors, usize::MAX)
        );
    }
    if !warnings.is_empty() {
        let _ = writeln!(
            s,
            "Warnings (the FMU runs; fmpy's validate_fmu flags these too, or they break only the \
             standard's text):{}",
            crate::fmu::problem_list(&warnings, usize::MAX)
        );
    }
}

fn yes(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

/// Formats [`fmu_info`]'s text.
fn format_info(path: &Path, md: &ModelDescription, files: &[String]) -> String {
    let mut s = String::new();
    write_model(&mut s, path, md, files);
    write_capabilities(&mut s, md);
    write_variables(&mut s, md);
    s
}

/// Model, FMI version, GUID, generation, platforms with binaries, sources.
fn write_model(s: &mut String, path: &Path, md: &ModelDescription, files: &[String]) {
    let _ = writeln!(s, "FMU:            {}", path.display());
    let _ = writeln!(s, "Model:          {}", md.model_name);
    let _ = writeln!(s, "FMI version:    {}", md.fmi_version);
    let _ = writeln!(s, "GUID:           {}", md.guid);
    if let Some(d) = &md.description {
        let _ = writeln!(s, "Description:    {d}");
    }
    if let Some(g) = &md.generation_tool {
        let _ = writeln!(s, "Generated by:   {g}");
    }
    if let Some(d) = &md.generation_date_and_time {
        let _ = writeln!(s, "Generated on:   {d}");
    }
    let mut platforms: Vec<&str> = files
        .iter()
        .filter_map(|f| f.strip_prefix("binaries/"))
        .filter_map(|f| f.split_once('/'))
        .filter(|(_, file)| !file.is_empty())
        .map(|(p, _)| p)
        .collect();
    platforms.sort_unstable();
    platforms.dedup();
    let _ = writeln!(
        s,
        "Platforms:      {}",
        if platforms.is_empty() {
            "none (no binaries)".to_string()
        } else {
            platforms.join(", ")
        }
    );
    let _ = writeln!(
        s,
        "Sources:        {}",
        yes(files
            .iter()
            .any(|f| f.starts_with("sources/") && !f.ends_with('/')))
    );
}

/// Co-simulation with its capability flags, model exchange, feedthrough, default
/// experiment.
fn write_capabilities(s: &mut String, md: &ModelDescription) {
    match &md.co_simulation {
        Some(cs) => {
            let _ = writeln!(s, "Co-simulation:  yes (modelIdentifier {})", cs.model_identifier);
            let caps = [
                (
                    "canHandleVariableCommunicationStepSize",
                    cs.can_handle_variable_communication_step_size,
                ),
                ("canInterpolateInputs", cs.can_interpolate_inputs),
                ("canRunAsynchronuously", cs.can_run_asynchronuously),
                (
                    "canBeInstantiatedOnlyOncePerProcess",
                    cs.can_be_instantiated_only_once_per_process,
                ),
                (
                    "canNotUseMemoryManagementFunctions",
                    cs.can_not_use_memory_management_functions,
                ),
                ("canGetAndSetFMUstate", cs.can_get_and_set_fmu_state),
                ("canSerializeFMUstate", cs.can_serialize_fmu_state),
                (
                    "providesDirectionalDerivative",
                    cs.provides_directional_derivative,
                ),
                ("needsExecutionTool", cs.needs_execution_tool),
            ];
            for (name, v) in caps {
                let _ = writeln!(s, "  {name:<40} {}", yes(v));
            }
            let _ = writeln!(
                s,
                "  {:<40} {}",
                "maxOutputDerivativeOrder", cs.max_output_derivative_order
            );
        }
        None => {
            let _ = writeln!(s, "Co-simulation:  no");
        }
    }
    let _ = writeln!(
        s,
        "Model exchange: {}",
        match &md.model_exchange {
            Some(id) => format!("yes (modelIdentifier {id})"),
            None => "no".into(),
        }
    );
    let _ = writeln!(s, "Direct feedthrough: {}", yes(md.has_feedthrough()));
    match &md.default_experiment {
        Some(de) => {
            let f = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_else(|| "-".into());
            let _ = writeln!(
                s,
                "Default experiment: start {}, stop {}, step {}, tolerance {}",
                f(de.start_time),
                f(de.stop_time),
                f(de.step_size),
                f(de.tolerance)
            );
        }
        None => {
            let _ = writeln!(s, "Default experiment: none");
        }
    }
}

/// The table of variables, one row each, columns as wide as their widest cell.
fn write_variables(s: &mut String, md: &ModelDescription) {
    let rows: Vec<[String; 9]> = md
        .variables
        .iter()
        .map(|v| {
            let range = match (v.min, v.max) {
                (None, None) => String::new(),
                (a, b) => format!(
                    "{}..{}",
                    a.map(|x| x.to_string()).unwrap_or_default(),
                    b.map(|x| x.to_string()).unwrap_or_default()
                ),
            };
            [
                v.name.clone(),
                v.vr.to_string(),
                v.ty.to_string(),
                v.causality.to_string(),
                v.variability.to_string(),
                v.unit.clone().unwrap_or_default(),
                v.start.as_ref().map(|x| x.to_string()).unwrap_or_default(),
                range,
                v.description.clone().unwrap_or_default(),
            ]
        })
        .collect();
    write_table(s, rows);
}

/// The table of variables from its rows, columns as wide as their widest cell.
fn write_table(s: &mut String, rows: Vec<[String; 9]>) {
    let _ = writeln!(s, "\nVariables ({}):", rows.len());
    let header = [
        "name",
        "vr",
        "type",
        "causality",
        "variability",
        "unit",
        "start",
        "min..max",
        "description",
    ];
    let mut widths = header.map(str::len);
    for r in &rows {
        for (w, c) in widths.iter_mut().zip(r.iter()) {
            *w = (*w).max(c.chars().count());
        }
    }
    let line = |cells: &[&str]| {
        let mut l = String::from("  ");
        for (i, c) in cells.iter().enumerate() {
            if i + 1 == cells.len() {
                l.push_str(c);
            } else {
                l.push_str(&format!("{c:<w$}  ", w = widths[i]));
            }
        }
        l.trim_end().to_owned()
    };
    let _ = writeln!(s, "{}", line(&header));
    for r in &rows {
        let cells: Vec<&str> = r.iter().map(String::as_str).collect();
        let _ = writeln!(s, "{}", line(&cells));
    }
}
