//! `.fmu` archives: modelDescription.xml, `binaries/linux64/<id>.so` (and binaries of other
//! platforms built elsewhere, [`write_fmu_with_binaries`]), documentation and resources,
//! zipped with fixed timestamps so that the same build gives the same bytes.

use std::io::Write;
use std::path::Path;

use fmi2_model::escape;
use tempfile::NamedTempFile;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

use crate::variables::Start;
use crate::ModelDescription;

/// The FMI 2.0 platform folder of the binary this build ships.
pub const PLATFORM: &str = "linux64";

/// The 34 functions an FMI 2.0 Co-Simulation binary exports (fmi2Functions.h without the
/// Model Exchange ones), in the header's order: what a binary of another platform must
/// export before it goes into an archive (`formation_study::pack::platforms`).
pub const FMI2_FUNCTIONS: [&str; 34] = [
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

/// What goes into one archive.
pub struct FmuPackage<'a> {
    pub desc: &'a ModelDescription,
    /// The compiled `cdylib` (for example `target/release/libuav.so`).
    pub binary: &'a Path,
    /// Body of documentation/index.html: what the unit is and the equations it implements.
    pub documentation: String,
    /// Files under `resources/`, as (relative path, contents).
    pub resources: Vec<(String, Vec<u8>)>,
}

/// documentation/index.html: the given prose followed by the variable table.
pub(crate) fn documentation_html(desc: &ModelDescription, body_html: &str) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">");
    h.push_str(&format!("<title>{}</title>", escape(&desc.info.model_name)));
    h.push_str("<style>body{font-family:sans-serif;max-width:60em;margin:2em auto;line-height:1.45}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;font-size:90%}code{background:#f4f4f4}</style>");
    h.push_str("</head><body>\n");
    h.push_str(&format!(
        "<h1>{}</h1>\n<p>{}</p>\n",
        escape(&desc.info.model_name),
        escape(&desc.info.description)
    ));
    h.push_str(body_html);
    h.push_str(&format!(
        "\n<h2>Interface</h2>\n<p>FMI 2.0 Co-Simulation, model identifier <code>{}</code>, GUID <code>{}</code>. Inputs are held over a communication step; states are integrated with fixed-step RK4.</p>\n",
        escape(desc.info.model_identifier),
        escape(&desc.guid)
    ));
    h.push_str("<table><tr><th>vr</th><th>name</th><th>causality</th><th>variability</th><th>type</th><th>unit</th><th>start</th><th>description</th></tr>\n");
    for (vr, v) in desc.vars.vars().iter().enumerate() {
        let start = match &v.start {
            Some(Start::Real(x)) => format!("{x}"),
            Some(Start::Integer(x)) => x.to_string(),
            Some(Start::Boolean(x)) => x.to_string(),
            Some(Start::String(x)) => format!("\"{x}\""),
            None => String::new(),
        };
        h.push_str(&format!(
            "<tr><td>{vr}</td><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            escape(&v.name),
            v.causality.xml_name(),
            v.variability.xml_name(),
            v.ty.xml_name(),
            v.unit.unwrap_or(""),
            escape(&start),
            escape(&v.description)
        ));
    }
    h.push_str("</table>\n</body></html>\n");
    h
}

/// Writes the archive to `out`.
pub fn write_fmu(pkg: &FmuPackage, out: &Path) -> Result<(), String> {
    write_fmu_with_binaries(pkg, &[], out)
}

/// [`write_fmu`] with binaries of other platforms: each `(entry, bytes)` goes in as
/// `entry` (`binaries/<platform>/<id>.<ext>`, checked by the caller) right after the
/// native binary and in the order given, so that an archive without them has the bytes
/// [`write_fmu`] always wrote.
pub fn write_fmu_with_binaries(
    pkg: &FmuPackage,
    extra: &[(String, Vec<u8>)],
    out: &Path,
) -> Result<(), String> {
    let binary = std::fs::read(pkg.binary).map_err(|e| {
        format!(
            "cannot read the FMU binary {}: {e}; build it first with `cargo build --release --workspace`",
            pkg.binary.display()
        )
    })?;
    let id = pkg.desc.info.model_identifier;
    write_archive(
        out,
        pkg.desc.to_xml(),
        (format!("binaries/{PLATFORM}/{id}.so"), binary),
        extra,
        documentation_html(pkg.desc, &pkg.documentation),
        &pkg.resources,
    )
}

/// Writes an FMU archive to `out`, the layout of both FMI versions: modelDescription.xml,
/// the native binary `(entry, bytes)`, the binaries of other platforms ([`extra_binaries`]),
/// documentation/index.html and `resources/<name>`; deflated, with fixed timestamps, so the
/// same content gives the same bytes. Only a complete archive reaches `out`.
pub fn write_archive(
    out: &Path,
    model_description: String,
    native: (String, Vec<u8>),
    extra: &[(String, Vec<u8>)],
    documentation: String,
    resources: &[(String, Vec<u8>)],
) -> Result<(), String> {
    let dir = out
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let mut tmp =
        temporary_in(dir).map_err(|e| format!("cannot create a temporary file in {}: {e}", dir.display()))?;
    let tmp_path = tmp.path().to_owned();
    let mut zip = ZipWriter::new(tmp.as_file_mut());
    let opts = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default())
        .unix_permissions(0o644);
    let bin_opts = opts.unix_permissions(0o755);
    let mut entries: Vec<(String, Vec<u8>, SimpleFileOptions)> = vec![
        (
            "modelDescription.xml".into(),
            model_description.into_bytes(),
            opts,
        ),
        (native.0, native.1, bin_opts),
    ];
    extra_binaries(&mut entries, extra, bin_opts)?;
    entries.push((
        "documentation/index.html".into(),
        documentation.into_bytes(),
        opts,
    ));
    for (name, data) in resources {
        entries.push((format!("resources/{name}"), data.clone(), opts));
    }
    let werr = |e: &dyn std::fmt::Display| format!("cannot write {}: {e}", tmp_path.display());
    for (name, data, o) in entries {
        zip.start_file(name, o).map_err(|e| werr(&e))?;
        zip.write_all(&data).map_err(|e| werr(&e))?;
    }
    zip.finish().map_err(|e| werr(&e))?;
    // only a complete archive reaches `out`: on any error above, dropping `tmp` deletes it
    tmp.persist(out).map_err(|e| {
        format!(
            "cannot move {} to {}: {}",
            tmp_path.display(),
            out.display(),
            e.error
        )
    })?;
    Ok(())
}

/// Appends the binaries of other platforms to `entries`; an entry outside `binaries/` or
/// one already there (the native binary, a platform given twice) is a caller's bug that
/// would make an archive with two files of one name, which unzip tools treat differently.
pub fn extra_binaries<O: Copy>(
    entries: &mut Vec<(String, Vec<u8>, O)>,
    extra: &[(String, Vec<u8>)],
    opts: O,
) -> Result<(), String> {
    for (name, data) in extra {
        if !name.starts_with("binaries/") || entries.iter().any(|(n, _, _)| n == name) {
            return Err(format!(
                "cannot add {name} to the archive: binaries go under binaries/<platform>/, once each"
            ));
        }
        entries.push((name.clone(), data.clone(), opts));
    }
    Ok(())
}

/// A temporary file in `dir` (the destination's folder, so that persisting it is a rename)
/// with the permissions `File::create` would give it: tempfile's own are owner-only, and an
/// FMU is meant to be read by others.
fn temporary_in(dir: &Path) -> std::io::Result<NamedTempFile> {
    let mut builder = tempfile::Builder::new();
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    builder.suffix(".fmu.partial").tempfile_in(dir)
}
