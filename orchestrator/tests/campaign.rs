//! `orchestrator campaign`: the listing, the local run on one and two workers, a kill and a
//! resume, a failing case, bad campaign files and `--collect`, on a dozen short cases of the
//! paper scenario (1 s of simulated time each).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use common::run_cli;

/// Twelve cases: k1 of every UAV × the fault amplitude × two seeds, 1 s each.
const SMALL: &str = r#"
base = "builtin:paper"

[experiment]
stop = 1.0

[design]
kind = "factorial"
replicates = 2

[[factor]]
name = "k1"
start = "uav*.k1"
levels = [1.5, 2.0, 2.5]

[[factor]]
name = "amplitude"
network = "faults[*].amplitude"
levels = [0.5, 1.0]
"#;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs the campaign to completion; returns campaign.csv.
fn run_campaign(file: &Path, out: &Path, jobs: &str, extra: &[&str]) -> String {
    let mut args = vec!["campaign", s(file), "--out", s(out), "--jobs", jobs];
    args.extend_from_slice(extra);
    let (code, stdout, stderr) = run_cli(&args, Path::new("."));
    assert_eq!(code, 0, "stdout: {stdout}\nstderr: {stderr}");
    std::fs::read_to_string(out.join("campaign.csv")).unwrap()
}

/// The case ids of `--list --json`, in case order.
fn case_ids(file: &Path, out: &Path) -> Vec<String> {
    list_json(file, out)
        .iter()
        .map(|c| c["id"].as_str().unwrap().to_owned())
        .collect()
}

fn list_json(file: &Path, out: &Path) -> Vec<serde_json::Value> {
    let (code, stdout, stderr) = run_cli(
        &["campaign", s(file), "--out", s(out), "--list", "--json"],
        Path::new("."),
    );
    assert_eq!(code, 0, "{stderr}");
    stdout.lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

#[test]
fn the_listing_is_deterministic_in_case_order_and_ids_depend_only_on_the_effective_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let a = write(dir.path(), "a.toml", SMALL);
    let out = dir.path().join("out");
    let first = list_json(&a, &out);
    assert_eq!(first.len(), 12);
    assert_eq!(first, list_json(&a, &out), "the same listing twice");
    for (k, case) in first.iter().enumerate() {
        assert_eq!(case["index"], k);
        assert!(case["rerun"].as_str().unwrap().starts_with("orchestrator run "));
    }
    let ids: std::collections::HashSet<&str> = first.iter().map(|c| c["id"].as_str().unwrap()).collect();
    assert_eq!(ids.len(), 12, "every case has its own id");
    // the first factor varies slowest, replicates fastest
    assert_eq!(first[0]["factors"]["k1"], 1.5);
    assert_eq!(first[1]["factors"]["replicate"], 1);
    assert_eq!(first[2]["factors"]["amplitude"], 1.0);
    assert_eq!(first[4]["factors"]["k1"], 2.0);
    // Another file with the factors in the other order and comments lists the same cases
    // (the same effective scenarios) under the same ids.
    let swapped = SMALL.replace(
        "[[factor]]\nname = \"k1\"\nstart = \"uav*.k1\"\nlevels = [1.5, 2.0, 2.5]\n",
        "",
    )
        + "\n# k1 last\n[[factor]]\nname = \"k1\"\nstart = \"uav*.k1\"\nlevels = [1.5, 2.0, 2.5]\n";
    let b = write(dir.path(), "b.toml", &swapped);
    let mut other: Vec<String> = case_ids(&b, &out);
    let mut mine: Vec<String> = ids.iter().map(|s| (*s).to_owned()).collect();
    other.sort();
    mine.sort();
    assert_eq!(mine, other);
}

#[test]
fn campaign_csv_is_byte_identical_for_one_and_two_jobs_and_for_collect() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "small.toml", SMALL);
    let one = run_campaign(&file, &dir.path().join("one"), "1", &[]);
    let two = run_campaign(&file, &dir.path().join("two"), "2", &[]);
    assert_eq!(one, two);
    assert_eq!(one.lines().count(), 13, "a header and a row per case:\n{one}");
    assert!(
        one.starts_with("index,id,k1,amplitude,replicate,complete,reason,"),
        "{one}"
    );
    let summary = std::fs::read_to_string(dir.path().join("two/summary.html")).unwrap();
    assert!(summary.contains("<table id=\"claims\">"));
    assert!(!summary.contains("http"), "no external URL in summary.html");
    // The replicates are a distribution (an ECDF per key metric), not a table row each.
    assert!(summary.contains("<h2>Distributions</h2>"), "{summary}");
    assert!(
        !summary.contains("id=\"levels-replicate\""),
        "no per-replicate table"
    );
    assert!(
        summary.contains("2 replicates of every factor combination"),
        "{summary}"
    );
    let ecdf = std::fs::read_to_string(dir.path().join("two/figures/ecdf-observer-max-ratio.svg")).unwrap();
    assert!(
        ecdf.contains("distribution over 12 cases") && ecdf.contains("<path d=\"M"),
        "{ecdf}"
    );
    // --collect from the same rows writes the same bytes.
    let two_md = std::fs::read_to_string(dir.path().join("two/summary.md")).unwrap();
    std::fs::remove_file(dir.path().join("two/campaign.csv")).unwrap();
    let (code, stdout, stderr) = run_cli(
        &[
            "campaign",
            s(&file),
            "--out",
            s(&dir.path().join("two")),
            "--collect",
        ],
        Path::new("."),
    );
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("0 have none yet"), "{stdout}");
    assert_eq!(
        std::fs::read_to_string(dir.path().join("two/campaign.csv")).unwrap(),
        one
    );
    assert_eq!(
        std::fs::read_to_string(dir.path().join("two/summary.md")).unwrap(),
        two_md
    );
}

#[test]
fn serve_answers_done_per_id_and_collect_of_its_rows_equals_the_local_run() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "small.toml", SMALL);
    let local = run_campaign(&file, &dir.path().join("local"), "2", &[]);
    let served = dir.path().join("served");
    let ids: Vec<String> = case_ids(&file, &served);
    // half now: collect counts the rest as missing and lists only complete rows
    let half: String = ids.iter().rev().take(6).map(|i| format!("{i}\n")).collect();
    let serve = |input: String| {
        let mut child = Command::new(env!("CARGO_BIN_EXE_orchestrator"))
            .args(["campaign", s(&file), "--out", s(&served), "--serve"])
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        use std::io::Write as _;
        child.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
        let out = child.wait_with_output().unwrap();
        assert!(out.status.success());
        String::from_utf8(out.stdout).unwrap()
    };
    let answers = serve(half + "nosuchcase\n");
    let lines: Vec<&str> = answers.lines().collect();
    assert_eq!(lines.len(), 7, "{answers}");
    assert_eq!(lines[0], format!("done {}", ids[11]));
    assert!(lines[6].starts_with("error nosuchcase "), "{answers}");
    let (code, stdout, _) = run_cli(
        &["campaign", s(&file), "--out", s(&served), "--collect"],
        Path::new("."),
    );
    assert_eq!(code, 0);
    assert!(stdout.contains("6 have none yet"), "{stdout}");
    let partial = std::fs::read_to_string(served.join("campaign.csv")).unwrap();
    assert_eq!(partial.lines().count(), 7);
    serve(ids.iter().take(6).map(|i| format!("{i}\n")).collect());
    run_cli(
        &["campaign", s(&file), "--out", s(&served), "--collect"],
        Path::new("."),
    );
    assert_eq!(
        std::fs::read_to_string(served.join("campaign.csv")).unwrap(),
        local
    );
}

#[test]
fn a_campaign_killed_with_its_workers_resumes_to_the_identical_csv() {
    use std::os::unix::process::CommandExt as _;
    let dir = tempfile::tempdir().unwrap();
    // 3 s cases, so that the kill lands mid-campaign
    let file = write(
        dir.path(),
        "small.toml",
        &SMALL.replace("stop = 1.0", "stop = 3.0"),
    );
    let reference = run_campaign(&file, &dir.path().join("ref"), "2", &[]);
    let out = dir.path().join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_orchestrator"))
        .args(["campaign", s(&file), "--out", s(&out), "--jobs", "2"])
        .process_group(0)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let rows = |out: &Path| {
        std::fs::read_dir(out.join("cases"))
            .map(|d| {
                d.flatten()
                    .filter(|e| e.path().join("row.json").is_file())
                    .count()
            })
            .unwrap_or(0)
    };
    let t0 = Instant::now();
    while rows(&out) < 3 && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(20));
    }
    // the parent and its workers at once, mid-case
    let status = Command::new("kill")
        .args(["-KILL", "--", &format!("-{}", child.id())])
        .status()
        .unwrap();
    assert!(status.success());
    let _ = child.wait();
    let done = rows(&out);
    assert!((3..12).contains(&done), "killed after {done} rows");
    assert!(!out.join("campaign.csv").exists());
    // every row file there is complete
    for e in std::fs::read_dir(out.join("cases")).unwrap().flatten() {
        if let Ok(text) = std::fs::read_to_string(e.path().join("row.json")) {
            serde_json::from_str::<serde_json::Value>(&text).expect("a complete row");
        }
    }
    let resumed = run_campaign(&file, &out, "2", &["--resume"]);
    assert_eq!(resumed, reference);
}

#[test]
fn a_failing_case_is_a_row_with_its_reason_not_a_failed_campaign() {
    let dir = tempfile::tempdir().unwrap();
    // k1 = 1e9 makes the observer of uav1 diverge
    let file = write(
        dir.path(),
        "fail.toml",
        "base = \"builtin:paper\"\n[experiment]\nstop = 0.5\n[design]\nkind = \"factorial\"\n[[factor]]\nname = \"k1\"\nstart = \"uav1.k1\"\nlevels = [2.0, 1e9]\n",
    );
    let out = dir.path().join("out");
    let csv = run_campaign(&file, &out, "2", &[]);
    assert_eq!(csv.lines().count(), 3, "{csv}");
    let cases = list_json(&file, &out);
    let row = |k: usize| -> serde_json::Value {
        let id = cases[k]["id"].as_str().unwrap();
        serde_json::from_str(&std::fs::read_to_string(out.join("cases").join(id).join("row.json")).unwrap())
            .unwrap()
    };
    let (good, bad) = (row(0), row(1));
    assert!(good["reason"].is_null(), "the paper's k1 runs clean: {good}");
    assert!(
        bad["reason"].as_str().is_some_and(|r| !r.is_empty()),
        "the diverging case says why: {bad}"
    );
    let observer = |r: &serde_json::Value| r["claims"][0][1].clone();
    assert_eq!(observer(&good), true);
    assert_eq!(observer(&bad), false, "{bad}");
    assert!(csv.lines().nth(2).unwrap().contains(",fail"), "{csv}");
}

#[test]
fn bad_campaign_files_are_input_errors_naming_the_line_and_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, String, &str, &str); 6] = [
        (
            "unknown field",
            SMALL.replace("replicates = 2", "replicate = 2"),
            "line 9",
            "unknown field `replicate`",
        ),
        (
            "bad design",
            SMALL.replace("\"factorial\"", "\"grid\""),
            "design.kind",
            "unknown design \"grid\"",
        ),
        (
            "unknown instance",
            SMALL.replace("uav*.k1", "drone*.k1"),
            "factor[1].start",
            "matches no instance",
        ),
        (
            "unknown variable",
            SMALL.replace("uav*.k1", "uav*.k9"),
            "factor[1].levels",
            "k9",
        ),
        (
            "unknown fault field",
            SMALL.replace("faults[*].amplitude", "faults[*].amplitud"),
            "factor[2].network",
            "amplitud",
        ),
        (
            "fault out of range",
            SMALL.replace("faults[*].amplitude", "faults[7].amplitude"),
            "factor[2].network",
            "out of range",
        ),
    ];
    for (what, text, field, msg) in cases {
        let file = write(dir.path(), "bad.toml", &text);
        let out = dir.path().join("out");
        let (code, _, stderr) = run_cli(&["campaign", s(&file), "--out", s(&out)], Path::new("."));
        assert_eq!(code, 2, "{what}: {stderr}");
        assert!(stderr.contains("bad.toml, line "), "{what}: {stderr}");
        assert!(stderr.contains(field), "{what}: {field} in {stderr}");
        assert!(stderr.contains(msg), "{what}: {msg} in {stderr}");
        assert!(!out.join("cases").exists(), "{what}: nothing ran");
    }
}

#[test]
fn a_case_rerun_alone_from_its_folder_gives_the_same_metrics() {
    let dir = tempfile::tempdir().unwrap();
    // seeds 1 and 2 through a fault window: the worker runs one network.fmu for both seeds
    let file = write(
        dir.path(),
        "seeds.toml",
        "base = \"builtin:paper\"\n[experiment]\nstop = 10.5\n[design]\nkind = \"factorial\"\nreplicates = 2\n",
    );
    let out = dir.path().join("out");
    run_campaign(&file, &out, "1", &[]);
    let metrics = |p: PathBuf| {
        let mut m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        let o = m.as_object_mut().unwrap();
        o.remove("wall_time_s");
        o.remove("real_time_factor");
        m
    };
    let mut seen = Vec::new();
    for case in list_json(&file, &out) {
        let id = case["id"].as_str().unwrap();
        let case_dir = out.join("cases").join(id);
        let rerun = case_dir.join("rerun");
        let (code, _, stderr) = run_cli(
            &[
                "run",
                s(&case_dir.join("scenario.toml")),
                "--out",
                s(&rerun),
                "--no-plots",
                "-q",
            ],
            Path::new("."),
        );
        assert_eq!(code, 0, "{stderr}");
        let m = metrics(case_dir.join("metrics.json"));
        assert_eq!(m, metrics(rerun.join("metrics.json")), "case {id}");
        seen.push(m["fault_metrics"].clone());
    }
    assert_ne!(seen[0], seen[1], "the two seeds draw different faults");
}

#[test]
fn the_shipped_campaigns_load_and_list_their_cases() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../campaigns");
    for (name, cases) in [("paper-seeds", 200), ("fault-envelope", 48), ("depth", 35)] {
        let file = dir.join(format!("{name}.toml"));
        let tmp = tempfile::tempdir().unwrap();
        let listed = list_json(&file, tmp.path());
        assert_eq!(listed.len(), cases, "{name}");
    }
}

/// A worker loads each FMU file once for all its cases: the folders the importer unpacks
/// into (`orchestrator-fmu-*` under TMPDIR) are the same ones after its first case
/// and after its third — a run loading its own FMUs would have removed them at its end.
#[test]
fn a_worker_unpacks_each_fmu_once_for_all_its_cases() {
    use std::io::{BufRead as _, BufReader, Write as _};
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "gains.toml",
        r#"
base = "builtin:paper"

[experiment]
stop = 0.2

# no [design]: the full factorial, once each
[[factor]]
name = "k1"
start = "uav*.k1"
levels = [1.5, 2.0, 2.5]
"#,
    );
    let out = dir.path().join("out");
    let tmp = dir.path().join("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    let ids: Vec<String> = case_ids(&file, &out);
    assert_eq!(ids.len(), 3);
    let unpacked = || {
        let mut v: Vec<String> = std::fs::read_dir(&tmp)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with("orchestrator-fmu-"))
            .collect();
        v.sort();
        v
    };
    let mut child = Command::new(env!("CARGO_BIN_EXE_orchestrator"))
        .args(["campaign", s(&file), "--out", s(&out), "--serve"])
        .env("TMPDIR", &tmp)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let mut answers = BufReader::new(child.stdout.take().unwrap()).lines();
    let mut ask = |id: &str| {
        writeln!(stdin, "{id}").unwrap();
        stdin.flush().unwrap();
        let answer = answers.next().unwrap().unwrap();
        assert_eq!(answer, format!("done {id}"));
    };
    ask(&ids[0]);
    let after_first = unpacked();
    ask(&ids[1]);
    ask(&ids[2]);
    let after_third = unpacked();
    drop(stdin);
    assert!(child.wait().unwrap().success());
    assert_eq!(
        after_first.len(),
        3,
        "uav.fmu, ugv.fmu and network.fmu unpacked once each: {after_first:?}"
    );
    assert_eq!(after_third, after_first);
    assert!(unpacked().is_empty(), "the worker removes its folders at its end");
}

/// A campaign whose base scenario packs its builtin FMUs as FMI 3.0 (`[builtin]
/// fmi_version = 3`) runs them (the workers pack each version asked for) and, the models
/// being the same code behind either ABI, gives every metric of the FMI 2.0 campaign to
/// the bit; only the case ids differ, as the scenarios do.
#[test]
fn a_campaign_over_fmi3_builtin_fmus_gives_the_metrics_of_the_fmi2_campaign() {
    let dir = tempfile::tempdir().unwrap();
    let paper =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper.toml"))
            .unwrap();
    write(dir.path(), "base2.toml", &paper);
    write(
        dir.path(),
        "base3.toml",
        &format!("{paper}\n[builtin]\nfmi_version = 3\n"),
    );
    let mut csv = Vec::new();
    for v in ["2", "3"] {
        let file = write(
            dir.path(),
            &format!("c{v}.toml"),
            &format!(
                "base = \"base{v}.toml\"\n\n[experiment]\nstop = 0.5\n\n[design]\nkind = \"factorial\"\n\n\
                 [[factor]]\nname = \"k1\"\nstart = \"uav*.k1\"\nlevels = [1.5, 2.5]\n"
            ),
        );
        csv.push(run_campaign(&file, &dir.path().join(format!("out{v}")), "2", &[]));
    }
    // Every column but the id (the second) is the same.
    let without_id = |text: &str| -> Vec<String> {
        text.lines()
            .map(|l| {
                let mut f: Vec<&str> = l.split(',').collect();
                f.remove(1);
                f.join(",")
            })
            .collect()
    };
    assert_eq!(csv[0].lines().count(), 3, "{}", csv[0]);
    assert_eq!(without_id(&csv[0]), without_id(&csv[1]));
    assert_ne!(
        csv[0], csv[1],
        "the FMI 3.0 cases are other scenarios, with other ids"
    );
    assert!(csv[1].contains(",true,"), "the cases completed:\n{}", csv[1]);
}
