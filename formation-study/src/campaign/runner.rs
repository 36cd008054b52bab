//! A worker: runs cases one at a time (`orchestrator campaign FILE --out DIR --serve`) and
//! writes each one's `row.json` atomically.
//!
//! The builtin FMUs are packed once per worker: uav.fmu and ugv.fmu at the first case,
//! network.fmu once per distinct graph (every seed of a graph shares one file: the run sets
//! the FMU's `seed` parameter); each case then runs the packed files through `[fmus]` paths,
//! while the effective scenario written next to its row keeps `builtin:` so that it reruns
//! alone. Every FMU file a case names, packed or the user's, is loaded (unpacked, parsed,
//! its library opened) once per worker too: the cases share a [`cosim::fmu::FmuCache`] and
//! create their own instances from it.

use std::collections::{BTreeMap, HashMap, VecDeque};
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use cosim::scenario::Scenario;
use cosim::RunOptions;
use fmu_network::topology::NetworkConfig;
use serde::{Deserialize, Serialize};

use super::{apply, case_dir, Campaign};
use crate::pack::FmiVersion;

/// Top-level numbers of metrics.json that depend on the host or the bookkeeping, not on
/// the case: left out of rows so that campaign.csv is the same on every machine.
const NOT_METRICS: [&str; 5] = [
    "wall_time_s",
    "real_time_factor",
    "t_start",
    "points_observed",
    "sim_duration_s",
];

/// What a case's `row.json` holds: its factors, whether it ran to the end, why not or why it
/// failed, its key metrics and each claim's pass (true), fail (false) or n/a (null).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub(crate) struct Row {
    pub index: usize,
    pub id: String,
    pub factors: Vec<(String, serde_json::Value)>,
    /// The run reached its stop time.
    pub complete: bool,
    /// Why it stopped early (an FMU error, an input error of the case) or failed (non-finite
    /// values, the observer's prescribed performance lost); None: it did neither.
    pub reason: Option<String>,
    pub metrics: BTreeMap<String, Option<f64>>,
    pub claims: Vec<(String, Option<bool>)>,
}

impl Row {
    /// A case counts as failed when it stopped early, failed a claim or has a reason.
    pub(crate) fn failed(&self) -> bool {
        !self.complete || self.reason.is_some() || self.claims.iter().any(|(_, p)| *p == Some(false))
    }
}

/// Reads a row file (None: there is none yet, or it is not a row of this format).
pub(crate) fn read_row(path: &Path) -> Option<Row> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}

/// A name part unique to this process, also among processes of other hosts writing into
/// one shared folder (a Dask cluster on a network file system): the pid and a random word.
pub(crate) fn process_token() -> &'static str {
    static TOKEN: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    TOKEN.get_or_init(|| {
        use std::hash::{BuildHasher, Hasher};
        let mut h = std::collections::hash_map::RandomState::new().build_hasher();
        h.write_u32(std::process::id());
        format!("{}-{:08x}", std::process::id(), h.finish() as u32)
    })
}

/// An empty temporary file beside `path` (in its folder, so that persisting it is a rename
/// within one file system, which replaces `path` at once), named `.<file name>.<random>`.
/// It is created like a file of `std::fs::write` (0o666 less the umask), not with
/// tempfile's owner-only 0o600: the campaign's files are read by other users and hosts.
pub(crate) fn temp_beside(path: &Path) -> Result<tempfile::NamedTempFile> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map_or("file".into(), |n| n.to_string_lossy().into_owned());
    let prefix = format!(".{name}.");
    let mut b = tempfile::Builder::new();
    b.prefix(&prefix);
    #[cfg(unix)]
    b.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    b.tempfile_in(dir)
        .with_context(|| format!("creating a temporary file in {} for {name}", dir.display()))
}

/// Moves the written temporary file onto `path` (a rename: a reader sees the old file or
/// the whole new one).
pub(crate) fn persist(tmp: tempfile::NamedTempFile, path: &Path) -> Result<()> {
    tmp.persist(path)
        .map_err(|e| anyhow::Error::new(e.error))
        .with_context(|| format!("replacing {}", path.display()))?;
    Ok(())
}

/// Writes `path` through a temporary file in the same folder and a rename, so that a kill
/// at any moment leaves either the old file, or none, or the whole new one.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut tmp = temp_beside(path)?;
    tmp.write_all(bytes)
        .with_context(|| format!("writing {}", tmp.path().display()))?;
    persist(tmp, path)
}

/// The key metrics of a metrics.json: its top-level numbers (less [`NOT_METRICS`]), the
/// largest saturation activity of any channel and the largest fault-window RMS.
fn key_metrics(m: &serde_json::Value) -> BTreeMap<String, Option<f64>> {
    let mut out = BTreeMap::new();
    let Some(obj) = m.as_object() else {
        return out;
    };
    for (k, v) in obj {
        if NOT_METRICS.contains(&k.as_str()) {
            continue;
        }
        if let Some(x) = v.as_f64() {
            out.insert(k.clone(), Some(x));
        } else if v.is_null() && super::collect::PREFERRED.contains(&k.as_str()) {
            // a metric the run could not measure (e.g. after 10 s in a shorter run)
            out.insert(k.clone(), None);
        }
    }
    let max_of = |vals: Vec<f64>| {
        vals.into_iter()
            .fold(None, |a: Option<f64>, x| Some(a.map_or(x, |a| a.max(x))))
    };
    if let Some(s) = obj.get("saturation_fraction").and_then(|v| v.as_object()) {
        out.insert(
            "saturation_max_fraction".into(),
            max_of(s.values().filter_map(|v| v.as_f64()).collect()),
        );
    }
    // Per fault window k (1-based, in metrics.json's order): the formation error's peak and
    // the observer ratio's peak inside it, the recovery time after it to the tolerance and,
    // for comparison with earlier campaigns, to 2 × the RMS before it; and the observer's
    // clamp points over all windows.
    if let Some(windows) = obj.get("fault_metrics").and_then(|v| v.as_array()) {
        let mut clamps = None;
        for (k, w) in windows.iter().enumerate() {
            for key in [
                "formation_peak_in_m",
                "observer_ratio_peak_in",
                "recovery_time_to_tolerance_s",
                "recovery_time_s",
            ] {
                out.insert(
                    format!("fault{}_{key}", k + 1),
                    w.get(key).and_then(|v| v.as_f64()),
                );
            }
            if let Some(c) = w.get("observer_clamp_points").and_then(|v| v.as_f64()) {
                clamps = Some(clamps.unwrap_or(0.0) + c);
            }
        }
        if !windows.is_empty() {
            out.insert("fault_observer_clamp_points".into(), clamps);
        }
    }
    if let Some(a) = obj
        .get("formation_rms_fault_windows_m")
        .and_then(|v| v.as_array())
    {
        out.insert(
            "formation_rms_fault_windows_max_m".into(),
            max_of(a.iter().filter_map(|v| v.as_f64()).collect()),
        );
    }
    out
}

/// The claims of a metrics.json: the scenario's checks when it has any, else the study's
/// claims.
fn claims(m: &serde_json::Value) -> Vec<(String, Option<bool>)> {
    let list = |key: &str| m.get(key).and_then(|v| v.as_array()).filter(|a| !a.is_empty());
    if let Some(checks) = list("checks") {
        return checks
            .iter()
            .map(|c| {
                (
                    c.get("name")
                        .and_then(|n| n.as_str())
                        .unwrap_or("check")
                        .to_owned(),
                    c.get("pass").and_then(|p| p.as_bool()),
                )
            })
            .collect();
    }
    list("claims")
        .map(|cl| {
            cl.iter()
                .map(|c| {
                    let evaluated = c.get("evaluated").and_then(|e| e.as_bool()).unwrap_or(true);
                    (
                        c.get("name")
                            .and_then(|n| n.as_str())
                            .unwrap_or("claim")
                            .to_owned(),
                        c.get("pass").and_then(|p| p.as_bool()).filter(|_| evaluated),
                    )
                })
                .collect()
        })
        .unwrap_or_default()
}

/// Why a complete run failed, from its metrics.
fn failure(m: &serde_json::Value) -> Option<String> {
    let num = |k: &str| m.get(k).and_then(|v| v.as_f64());
    if num("nonfinite_values").is_some_and(|n| n > 0.0) {
        let first = m
            .get("first_nonfinite")
            .map(|v| v.to_string())
            .unwrap_or_default();
        return Some(format!("non-finite values (first: {first})"));
    }
    if let Some(r) = num("observer_max_ratio").filter(|r| *r >= 1.0) {
        return Some(format!(
            "the observer lost its prescribed performance (max |xi_p/rho| = {r})"
        ));
    }
    if let Some(v) = num("vppb_violations").filter(|v| *v > 0.0) {
        return Some(format!(
            "the formation error left its variable boundary at {v} points"
        ));
    }
    None
}

/// One line: error messages and reasons go into a CSV cell.
fn one_line(s: &str) -> String {
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// A worker's packed FMUs and its map from ids to cases.
pub(crate) struct Worker<'a> {
    campaign: &'a Campaign,
    out: PathBuf,
    keep_results: bool,
    /// The call timeout of the cases that run their FMUs in a child process.
    call_timeout: Option<std::time::Duration>,
    /// The FMU files this worker packs: uav.fmu and ugv.fmu once per FMI version,
    /// network.fmu per graph and version.
    fmus: tempfile::TempDir,
    /// The FMU files loaded (checked, unpacked into folders of their own, parsed, their
    /// libraries open) once for all the worker's cases.
    loaded: std::sync::Arc<cosim::fmu::FmuCache>,
    /// (FMI version, its uav.fmu and ugv.fmu): a campaign may compare versions (a factor
    /// on `builtin.fmi_version`), so each version is packed when a case first asks for it.
    agents: Vec<(FmiVersion, (PathBuf, PathBuf))>,
    /// (FMI version, hash of the network, its packed FMU), most recent last.
    networks: VecDeque<(FmiVersion, String, PathBuf)>,
    ids: HashMap<String, usize>,
    next_id: usize,
}

/// Networks kept packed at once: a worker runs one case at a time, so a few suffice.
const NETWORKS_KEPT: usize = 8;

/// The seed network.fmu files are packed with (each run sets its own through the `seed`
/// parameter): the paper's, so that the network packed beside uav.fmu serves the paper.
const SHAPE_SEED: u64 = 1;

impl<'a> Worker<'a> {
    pub(crate) fn new(
        campaign: &'a Campaign,
        out: &Path,
        keep_results: bool,
        call_timeout: Option<std::time::Duration>,
    ) -> Result<Worker<'a>> {
        Ok(Worker {
            campaign,
            out: out.to_owned(),
            keep_results,
            call_timeout,
            fmus: tempfile::Builder::new().prefix("campaign-fmus-").tempdir()?,
            loaded: Default::default(),
            agents: Vec::new(),
            networks: VecDeque::new(),
            ids: HashMap::new(),
            next_id: 0,
        })
    }

    /// The index of case `id`: ids are computed in case order as far as needed (a worker is
    /// mostly fed in that order, so the whole expansion is computed at most once).
    fn index_of(&mut self, id: &str) -> Result<Option<usize>> {
        if let Some(&i) = self.ids.get(id) {
            return Ok(Some(i));
        }
        while self.next_id < self.campaign.len() {
            let i = self.next_id;
            self.next_id += 1;
            let case = self.campaign.case(i)?;
            let found = case.id == id;
            self.ids.insert(case.id, i);
            if found {
                return Ok(Some(i));
            }
        }
        Ok(None)
    }

    fn agent_fmus(&mut self, version: FmiVersion) -> Result<(PathBuf, PathBuf)> {
        if let Some((_, a)) = self.agents.iter().find(|(v, _)| *v == version) {
            return Ok(a.clone());
        }
        let dir = self
            .fmus
            .path()
            .join(format!("agents-fmi{}", version_number(version)));
        let p = crate::pack::pack_builtin_version(&dir, &NetworkConfig::paper(), version)?;
        self.agents.push((version, (p.uav.clone(), p.ugv.clone())));
        // The paper's network came with them.
        self.networks
            .push_back((version, network_key(&NetworkConfig::paper()), p.network));
        Ok((p.uav, p.ugv))
    }

    fn network_fmu(&mut self, cfg: &NetworkConfig, version: FmiVersion) -> Result<PathBuf> {
        let key = network_key(cfg);
        if let Some(k) = self
            .networks
            .iter()
            .position(|(v, h, _)| *v == version && *h == key)
        {
            let entry = self.networks.remove(k).expect("present");
            let path = entry.2.clone();
            self.networks.push_back(entry);
            return Ok(path);
        }
        let dir = self
            .fmus
            .path()
            .join(format!("net-fmi{}-{key}", version_number(version)));
        let path = dir.join("network.fmu");
        let (desc, _) = fmu_network::describe(cfg).map_err(|e| anyhow::anyhow!("network graph: {e}"))?;
        // `libraries` lists uav, ugv, network in that order for either version.
        let library = crate::pack::libraries(version)[2];
        let binary = crate::pack::library_dir_for(version)?.join(format!("lib{library}.so"));
        let pkg = fmi2_slave::package::FmuPackage {
            desc: &desc,
            binary: &binary,
            documentation: fmu_network::documentation(cfg),
            resources: vec![(
                fmu_network::RESOURCE_FILE.to_string(),
                cfg.to_toml_string().into_bytes(),
            )],
        };
        match version {
            FmiVersion::V2 => fmi2_slave::package::write_fmu(&pkg, &path),
            FmiVersion::V3 => fmi3_slave::package3::write_fmu3(&pkg, &path),
        }
        .map_err(anyhow::Error::msg)?;
        self.networks.push_back((version, key, path.clone()));
        while self.networks.len() > NETWORKS_KEPT {
            if let Some((_, _, old)) = self.networks.pop_front() {
                // only the network's own file: the first one sits beside uav.fmu and ugv.fmu
                self.loaded.forget(&old);
                let _ = std::fs::remove_file(&old);
            }
        }
        Ok(path)
    }

    /// The scenario as this worker runs it: builtin FMUs replaced by the worker's packed
    /// files, and, unless results are kept, results.csv cut to one column (the metrics and
    /// checks see every output at every step whatever is recorded).
    fn runnable(&mut self, sc: &Scenario) -> Result<Scenario> {
        let network = crate::study::network_config(sc);
        let version = crate::study::fmi_version(sc);
        // the FMI 2.0 names of the FMI 3.0 builtins' array elements, renamed while the
        // instances are still `builtin:` (crate::elements)
        let mut run = match version {
            FmiVersion::V3 => crate::elements::adapt_builtins(sc)?.unwrap_or_else(|| sc.clone()),
            FmiVersion::V2 => sc.clone(),
        };
        let keys: Vec<String> = run.fmus.keys().cloned().collect();
        for key in keys {
            let v = run.fmus[&key].trim().to_owned();
            let path = match v.strip_prefix("builtin:") {
                Some("uav") => self.agent_fmus(version)?.0,
                Some("ugv") => self.agent_fmus(version)?.1,
                Some("network") => {
                    self.agent_fmus(version)?;
                    // One network.fmu for every seed of a graph: the FMU's parameter `seed`
                    // overrides its resources' (fmu-network, effective_config), so a seed
                    // campaign packs once instead of once per case. A start value the
                    // scenario gives itself wins, as it would over the packed seed.
                    let mut shape = network.clone();
                    shape.seed = SHAPE_SEED;
                    let path = self.network_fmu(&shape, version)?;
                    for inst in run.instances.iter_mut().filter(|i| i.fmu == key) {
                        inst.start
                            .entry("seed".to_owned())
                            .or_insert(cosim::StartValue::Int(network.seed as i64));
                    }
                    path
                }
                _ => continue,
            };
            run.fmus.insert(key, path.display().to_string());
        }
        if !self.keep_results {
            if let Some(c) = run
                .connections
                .first()
                .and_then(|c| cosim::scenario::parse_connection(c))
            {
                run.record.variables = vec![format!("{}.{}", c.from_instance, c.from_variable)];
            }
        }
        Ok(run)
    }

    /// Runs case `index` and writes its folder: scenario.toml (first, so that even a case
    /// killed mid-run can be rerun alone), metrics.json, results.csv with `--keep-results`,
    /// and row.json last.
    pub(crate) fn run_case(&mut self, index: usize) -> Result<Row> {
        let c = self.campaign;
        let sc = c.scenario(index)?;
        let (info, text) = c.info(index, &sc)?;
        let dir = case_dir(&self.out, &info.id);
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        write_atomic(&dir.join("scenario.toml"), text.as_bytes())?;
        let work = dir.join(format!(".run-{}", process_token()));
        let _ = std::fs::remove_dir_all(&work);
        let run = self.runnable(&sc)?;
        let opts = RunOptions {
            out_dir: Some(work.clone()),
            progress: false,
            cancel: None,
            fmu_logging: false,
            threads: Some(1),
            validation: cosim::fmu::Validation::Strict,
            fmu_cache: Some(self.loaded.clone()),
            // The worker packs the builtin FMUs into files of its own (`runnable`): whether
            // the case is isolated is decided on the campaign's scenario, where they are
            // still `builtin:`. A crash or hang of a foreign FMU is then a failed row.
            isolation: if cosim::isolation::uses_foreign_fmus(&sc) {
                cosim::Isolation::Always
            } else {
                cosim::Isolation::Never
            },
            call_timeout: self.call_timeout,
            time_stages: false,
        };
        let mut row = Row {
            index,
            id: info.id.clone(),
            factors: info.factors,
            complete: false,
            reason: None,
            metrics: BTreeMap::new(),
            claims: Vec::new(),
        };
        match crate::run_scenario_with(&run, &opts, &crate::StudyOptions::default()) {
            Ok(outcome) => {
                let text = std::fs::read_to_string(&outcome.metrics_json)
                    .with_context(|| format!("reading {}", outcome.metrics_json.display()))?;
                let m: serde_json::Value = serde_json::from_str(&text)?;
                write_atomic(&dir.join("metrics.json"), text.as_bytes())?;
                if self.keep_results {
                    std::fs::rename(&outcome.results_csv, dir.join("results.csv"))?;
                }
                row.complete = outcome.complete;
                row.reason = outcome.reason.as_deref().map(one_line).or_else(|| failure(&m));
                row.metrics = key_metrics(&m);
                row.claims = claims(&m);
            }
            Err(e) => {
                row.reason = Some(one_line(&format!("{e:#}")));
                row.claims = c.claims.iter().map(|n| (n.clone(), None)).collect();
            }
        }
        let _ = std::fs::remove_dir_all(&work);
        // A reason names files: the worker's own (its packed FMUs, its run folder) would make
        // the row depend on the process that ran it.
        if let Some(r) = &mut row.reason {
            *r = r
                .replace(&self.fmus.path().display().to_string(), "<builtin FMUs>")
                .replace(&work.display().to_string(), &dir.display().to_string());
        }
        let json = serde_json::to_string_pretty(&row)? + "\n";
        write_atomic(&dir.join("row.json"), json.as_bytes())?;
        Ok(row)
    }
}

/// The number in the FMU folders' names.
fn version_number(v: FmiVersion) -> u8 {
    match v {
        FmiVersion::V2 => 2,
        FmiVersion::V3 => 3,
    }
}

fn network_key(cfg: &NetworkConfig) -> String {
    apply::case_id(&cfg.to_toml_string())
}

/// `--serve`: reads case ids from `input`, one per line, runs each and answers `done <id>`
/// (or `error <id> <message>` when not even a row could be written) on `output`, flushed
/// after every line; returns at the end of the input.
pub fn serve(
    c: &Campaign,
    out: &Path,
    keep_results: bool,
    call_timeout: Option<std::time::Duration>,
    input: &mut dyn BufRead,
    output: &mut dyn Write,
) -> Result<()> {
    std::fs::create_dir_all(out.join("cases")).map_err(|e| {
        cosim::error::input(format!(
            "cannot create {}: {e}; choose another --out",
            out.join("cases").display()
        ))
    })?;
    let mut worker = Worker::new(c, out, keep_results, call_timeout)?;
    let mut line = String::new();
    loop {
        line.clear();
        if input.read_line(&mut line)? == 0 {
            return Ok(());
        }
        let id = line.trim();
        if id.is_empty() {
            continue;
        }
        let answer = match worker.index_of(id) {
            Ok(Some(i)) => match worker.run_case(i) {
                Ok(_) => format!("done {id}"),
                Err(e) => format!("error {id} {}", one_line(&format!("{e:#}"))),
            },
            Ok(None) => format!(
                "error {id} no case of {} has this id; list them with --list",
                c.path().display()
            ),
            Err(e) => format!("error {id} {}", one_line(&format!("{e:#}"))),
        };
        writeln!(output, "{answer}")?;
        output.flush()?;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_fault_windows_recovery_is_collected_to_the_tolerance_and_to_the_old_threshold() {
        let m = serde_json::json!({
            "fault_metrics": [
                {"recovery_time_to_tolerance_s": 3.3, "recovery_time_s": 1.9, "observer_clamp_points": 4},
                {"recovery_time_to_tolerance_s": null, "recovery_time_s": 5.3, "observer_clamp_points": 1}
            ]
        });
        let k = key_metrics(&m);
        assert_eq!(k["fault1_recovery_time_to_tolerance_s"], Some(3.3));
        assert_eq!(k["fault1_recovery_time_s"], Some(1.9));
        // Not recovered within the tolerance: the run's value is missing, not 0.
        assert_eq!(k["fault2_recovery_time_to_tolerance_s"], None);
        assert_eq!(k["fault2_recovery_time_s"], Some(5.3));
        assert_eq!(k["fault_observer_clamp_points"], Some(5.0));
    }

    /// The FMI version of the FMU file at `path`, as `orchestrator info` reads it.
    fn fmi_version_of(path: &Path) -> String {
        let info = cosim::info::fmu_info_with(path, false).unwrap();
        let line = info
            .lines()
            .find(|l| l.starts_with("FMI version:"))
            .expect("a version line");
        line["FMI version:".len()..].trim().to_owned()
    }

    #[test]
    fn a_worker_runs_each_case_on_the_builtin_fmus_of_its_fmi_version() {
        let dir = tempfile::tempdir().unwrap();
        let base3 = format!("{}\n[builtin]\nfmi_version = 3\n", crate::study::PAPER_TOML);
        std::fs::write(dir.path().join("base2.toml"), crate::study::PAPER_TOML).unwrap();
        std::fs::write(dir.path().join("base3.toml"), base3).unwrap();
        for (v, expected) in [("2", "2.0"), ("3", "3.0")] {
            let file = dir.path().join(format!("c{v}.toml"));
            std::fs::write(
                &file,
                format!("base = \"base{v}.toml\"\n\n[experiment]\nstop = 0.01\n\n[design]\nkind = \"factorial\"\n"),
            )
            .unwrap();
            let c = Campaign::load(&file).unwrap();
            let mut w = Worker::new(&c, &dir.path().join(format!("out{v}")), false, None).unwrap();
            let run = w.runnable(&c.scenario(0).unwrap()).unwrap();
            for key in ["uav", "ugv", "network"] {
                assert_eq!(
                    fmi_version_of(Path::new(&run.fmus[key])),
                    expected,
                    "{key}.fmu of base{v}.toml"
                );
            }
        }
    }
}
