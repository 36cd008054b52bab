//! Packaging of the project's own FMUs (uav.fmu, ugv.fmu, network.fmu) from this build, as
//! FMI 2.0 or FMI 3.0 Co-Simulation FMUs: the model descriptions come from the same
//! functions the binaries call at `fmi2Instantiate` / `fmi3InstantiateCoSimulation`, the
//! binaries (`lib<m>.so`, `lib<m>_fmi3.so`) from the build folder next to this executable.
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use fmi2_slave::package::{write_fmu_with_binaries, FmuPackage};

pub mod platforms;

/// The FMI version of the packed archives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0: `lib<m>.so` under `binaries/linux64` (`fmi2_slave::package`).
    V2,
    /// FMI 3.0 Co-Simulation: `lib<m>_fmi3.so` under `binaries/x86_64-linux`
    /// (`fmi3_slave::package3`).
    V3,
}
pub use fmu_network::topology::NetworkConfig;

/// Paths of the three packed FMUs.
#[derive(Clone, Debug)]
pub struct PackedFmus {
    pub uav: PathBuf,
    pub ugv: PathBuf,
    pub network: PathBuf,
}

/// Environment variable naming the folder that holds `libuav.so` & co., when they are not
/// next to the running executable.
pub const LIB_DIR_ENV: &str = "FORMATION_FMU_LIB_DIR";

/// The FMU shared libraries (`lib<name>.so`) packing needs for each FMI version: the
/// three models' FMI 2.0 exports, or their FMI 3.0 exports. A folder is taken only when it
/// holds every library of the version asked for, so that a folder from a build before the
/// FMI 3.0 exports existed is not taken for one that can pack FMI 3.0 (a deployment that
/// packs FMI 2.0 only still needs just the three FMI 2.0 libraries next to the binary).
pub fn libraries(version: FmiVersion) -> &'static [&'static str] {
    match version {
        FmiVersion::V2 => &["uav", "ugv", "network"],
        FmiVersion::V3 => &["uav_fmi3", "ugv_fmi3", "network_fmi3"],
    }
}

/// The cargo packages of every FMU library the workspace builds (the container's too).
const LIBRARY_PACKAGES: &[&str] = &[
    "fmu-uav-export",
    "fmu-ugv-export",
    "fmu-network-export",
    "fmu-container-export",
    "fmu-uav-export3",
    "fmu-ugv-export3",
    "fmu-network-export3",
];

/// The cargo package whose cdylib is the library `crate_lib` (`uav_fmi3` ->
/// `fmu-uav-export3`), for the build command in an error.
fn package_of(crate_lib: &str) -> String {
    match crate_lib.strip_suffix("_fmi3") {
        Some(m) => format!("fmu-{m}-export3"),
        None => format!("fmu-{crate_lib}-export"),
    }
}

/// Folder holding the FMI 2.0 FMU shared libraries of this build.
pub fn library_dir() -> anyhow::Result<PathBuf> {
    library_dir_for(FmiVersion::V2)
}

/// Folder holding the FMU shared libraries of this build for FMI `version`.
pub fn library_dir_for(version: FmiVersion) -> anyhow::Result<PathBuf> {
    let libs = libraries(version);
    let mut candidates = Vec::new();
    if let Some(dir) = std::env::var_os(LIB_DIR_ENV) {
        candidates.push(PathBuf::from(dir));
    }
    if let Ok(exe) = std::env::current_exe() {
        if let Some(dir) = exe.parent() {
            candidates.push(dir.to_path_buf());
            // Test binaries live in target/<profile>/deps.
            if let Some(up) = dir.parent() {
                candidates.push(up.to_path_buf());
            }
        }
    }
    let complete = |dir: &Path| libs.iter().all(|m| dir.join(format!("lib{m}.so")).is_file());
    if let Some(dir) = candidates.iter().find(|d| complete(d)) {
        return Ok(dir.clone());
    }
    if let Some(dir) = build_under_cargo()? {
        if complete(&dir) {
            return Ok(dir);
        }
    }
    let names: Vec<String> = libs.iter().map(|m| format!("lib{m}.so")).collect();
    bail!(
        "the FMU libraries {} were not all found in {}; build them with `cargo build --release --workspace` (or set {LIB_DIR_ENV})",
        names.join(", "),
        candidates.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
    )
}

/// Under `cargo test` or `cargo run` (cargo sets `CARGO`), builds the FMU libraries with
/// the profile of the running executable, once per process: a cdylib is not built by
/// `cargo test`, so `cargo test --workspace` on a fresh clone would otherwise find none.
/// Returns the folder they were built into.
fn build_under_cargo() -> anyhow::Result<Option<PathBuf>> {
    static BUILT: std::sync::Mutex<Option<PathBuf>> = std::sync::Mutex::new(None);
    let Some(cargo) = std::env::var_os("CARGO") else {
        return Ok(None);
    };
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(dir) = built.as_ref() {
        return Ok(Some(dir.clone()));
    }
    let exe = std::env::current_exe()?;
    // target/<profile>/deps/<test> or target/<profile>/<binary>
    let mut dir = exe.parent().map(Path::to_path_buf).unwrap_or_default();
    if dir.file_name().is_some_and(|n| n == "deps") {
        dir.pop();
    }
    let profile = match dir.file_name().and_then(|n| n.to_str()) {
        Some("debug") => "dev".to_owned(),
        Some(p) => p.to_owned(),
        None => return Ok(None),
    };
    let target_dir = dir.parent().map(Path::to_path_buf).unwrap_or_default();
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    log::info!(
        "building the FMU libraries ({profile} profile) into {}",
        dir.display()
    );
    let packages: Vec<&str> = LIBRARY_PACKAGES.iter().flat_map(|p| ["-p", p]).collect();
    let status = std::process::Command::new(cargo)
        .current_dir(&workspace)
        .args(["build", "--profile", &profile, "--target-dir"])
        .arg(&target_dir)
        .args(&packages)
        .status()
        .context("running cargo to build the FMU libraries")?;
    if !status.success() {
        bail!("`cargo build {}` failed ({status})", packages.join(" "));
    }
    *built = Some(dir.clone());
    Ok(Some(dir))
}

/// Writes `uav.fmu`, `ugv.fmu` and `network.fmu` (for `network`) into `out_dir`, as FMI 2.0.
pub fn pack_builtin(out_dir: &Path, network: &NetworkConfig) -> anyhow::Result<PackedFmus> {
    pack_builtin_version(out_dir, network, FmiVersion::V2)
}

/// Writes `uav.fmu`, `ugv.fmu` and `network.fmu` (for `network`) into `out_dir` as FMUs of
/// `version`: the same descriptions, documentation and resources either way; FMI 3.0 takes
/// the `lib<m>_fmi3.so` binaries.
pub fn pack_builtin_version(
    out_dir: &Path,
    network: &NetworkConfig,
    version: FmiVersion,
) -> anyhow::Result<PackedFmus> {
    pack_builtin_with(out_dir, network, version, &[])
}

/// [`pack_builtin_version`] with the binaries of other platforms of `add` (from
/// [`platforms::parse_add_binaries`]) in each archive next to the native one. Every
/// binary is found and checked before any archive is written, so that a refusal leaves
/// no FMU of a half-merged set behind.
pub fn pack_builtin_with(
    out_dir: &Path,
    network: &NetworkConfig,
    version: FmiVersion,
    add: &[platforms::AddBinaries],
) -> anyhow::Result<PackedFmus> {
    let lib = library_dir_for(version)?;
    std::fs::create_dir_all(out_dir)
        .with_context(|| format!("cannot create the output folder {}", out_dir.display()))?;
    let (uav_desc, _) = fmu_uav::describe();
    let (ugv_desc, _) = fmu_ugv::describe();
    let (net_desc, _) = fmu_network::describe(network).map_err(|e| anyhow::anyhow!("network graph: {e}"))?;
    let packs = [
        (&uav_desc, "uav", fmu_uav::documentation(), Vec::new()),
        (&ugv_desc, "ugv", fmu_ugv::documentation(), Vec::new()),
        (
            &net_desc,
            "network",
            fmu_network::documentation(network),
            vec![(
                fmu_network::RESOURCE_FILE.to_string(),
                network.to_toml_string().into_bytes(),
            )],
        ),
    ];
    let mut extras = Vec::new();
    for ((desc, name, _, _), crate_lib) in packs.iter().zip(libraries(version)) {
        if add.is_empty() {
            extras.push(Vec::new());
            continue;
        }
        let fmu = format!("{name}.fmu");
        let package = package_of(crate_lib);
        // the identifier the archive's binaries are named by, as the writers read it
        let id = fmi2_model::parse(&desc.to_xml())
            .ok()
            .and_then(|md| md.co_simulation.map(|c| c.model_identifier))
            .with_context(|| format!("{fmu}: the description has no Co-Simulation model identifier"))?;
        extras.push(platforms::collect(
            version,
            add,
            &platforms::FmuBinary {
                fmu: &fmu,
                id: &id,
                crate_lib,
                package: &package,
            },
        )?);
    }
    for ((desc, name, documentation, resources), extra) in packs.into_iter().zip(extras) {
        let binary = match version {
            FmiVersion::V2 => lib.join(format!("lib{name}.so")),
            FmiVersion::V3 => lib.join(format!("lib{name}_fmi3.so")),
        };
        let pkg = FmuPackage {
            desc,
            binary: &binary,
            documentation,
            resources,
        };
        let out = out_dir.join(format!("{name}.fmu"));
        match version {
            FmiVersion::V2 => write_fmu_with_binaries(&pkg, &extra, &out),
            FmiVersion::V3 => fmi3_slave::package3::write_fmu3_with_binaries(&pkg, &extra, &out),
        }
        .map_err(anyhow::Error::msg)?;
    }
    Ok(PackedFmus {
        uav: out_dir.join("uav.fmu"),
        ugv: out_dir.join("ugv.fmu"),
        network: out_dir.join("network.fmu"),
    })
}
