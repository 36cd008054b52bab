//! FMI 3.0 `.fmu` archives: modelDescription.xml (FMI 3.0), `binaries/x86_64-linux/<id>.so`
//! (the model's FMI 3.0 `cdylib`, `lib<id>_fmi3.so`, under the model identifier's name; and
//! binaries of other platforms built elsewhere, [`write_fmu3_with_binaries`]),
//! documentation and resources, zipped with fixed timestamps like the FMI 2.0 archives of
//! `fmi2_slave::package`, so that the same build gives the same bytes.

use std::path::Path;

use fmi2_model::escape;
use fmi2_slave::package::FmuPackage;
use fmi2_slave::Start;

use crate::ffi3::fmi3_type_name;

/// The FMI 3.0 platform tuple of the binaries this build ships.
pub const PLATFORM: &str = "x86_64-linux";

/// Every function of fmi3Functions.h, as `crate::export_fmu3!` exports them: what a binary
/// of another platform must export before it goes into an archive
/// (`formation_study::pack::platforms`; its unit test checks this list against the
/// exports of this build's `libuav_fmi3.so`).
pub const FMI3_FUNCTIONS: [&str; 75] = [
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
];

/// documentation/index.html: the given prose, the interface and the variable table in FMI
/// 3.0 terms.
fn documentation_html(pkg: &FmuPackage) -> String {
    let desc = pkg.desc;
    let md2 =
        fmi2_model::parse(&desc.to_xml()).expect("fmi2-slave writes a well-formed modelDescription.xml");
    let id = md2
        .co_simulation
        .as_ref()
        .map(|c| c.model_identifier.clone())
        .unwrap_or_default();
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">");
    h.push_str(&format!("<title>{}</title>", escape(&md2.model_name)));
    h.push_str("<style>body{font-family:sans-serif;max-width:60em;margin:2em auto;line-height:1.45}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;font-size:90%}code{background:#f4f4f4}</style>");
    h.push_str("</head><body>\n");
    h.push_str(&format!(
        "<h1>{}</h1>\n<p>{}</p>\n",
        escape(&md2.model_name),
        escape(md2.description.as_deref().unwrap_or(""))
    ));
    h.push_str(&pkg.documentation);
    h.push_str(&format!(
        "\n<h2>Interface</h2>\n<p>FMI 3.0 Co-Simulation, model identifier <code>{}</code>, instantiation token <code>{}</code>. Inputs are held over a communication step; states are integrated with fixed-step RK4. The independent variable <code>time</code> has value reference {}.</p>\n",
        escape(&id),
        escape(&desc.guid),
        crate::time_vr(desc)
    ));
    h.push_str("<table><tr><th>vr</th><th>name</th><th>causality</th><th>variability</th><th>type</th><th>unit</th><th>start</th><th>description</th></tr>\n");
    for (vr, v) in desc.vars.vars().iter().enumerate() {
        let start = match &v.start {
            Some(Start::Real(x)) => format!("{x}"),
            Some(Start::Integer(x)) => x.to_string(),
            Some(Start::Boolean(x)) => x.to_string(),
            Some(Start::String(x)) => format!("\"{x}\""),
            _ => String::new(),
        };
        h.push_str(&format!(
            "<tr><td>{vr}</td><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            escape(&v.name),
            v.causality.xml_name(),
            v.variability.xml_name(),
            fmi3_type_name(v.ty),
            v.unit.unwrap_or(""),
            escape(&start),
            escape(&v.description)
        ));
    }
    h.push_str("</table>\n</body></html>\n");
    h
}

/// Writes the FMI 3.0 archive to `out`; `pkg.binary` is the FMI 3.0 `cdylib`.
pub fn write_fmu3(pkg: &FmuPackage, out: &Path) -> Result<(), String> {
    write_fmu3_with_binaries(pkg, &[], out)
}

/// [`write_fmu3`] with binaries of other platforms, `(binaries/<tuple>/<id>.<ext>, bytes)`,
/// right after the native one (see `fmi2_slave::package::write_fmu_with_binaries`).
pub fn write_fmu3_with_binaries(
    pkg: &FmuPackage,
    extra: &[(String, Vec<u8>)],
    out: &Path,
) -> Result<(), String> {
    let binary = std::fs::read(pkg.binary).map_err(|e| {
        format!(
            "cannot read the FMI 3.0 FMU binary {}: {e}; build it first with `cargo build --release --workspace`",
            pkg.binary.display()
        )
    })?;
    let md2 = fmi2_model::parse(&pkg.desc.to_xml()).map_err(|e| format!("modelDescription.xml: {e}"))?;
    let id = md2
        .co_simulation
        .as_ref()
        .map(|c| c.model_identifier.clone())
        .ok_or("the description has no Co-Simulation interface")?;
    fmi2_slave::package::write_archive(
        out,
        crate::model_description_xml3(pkg.desc),
        (format!("binaries/{PLATFORM}/{id}.so"), binary),
        extra,
        documentation_html(pkg),
        &pkg.resources,
    )
}
