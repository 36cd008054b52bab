//! The local command: N worker processes (`--serve`) fed one case at a time, a progress bar,
//! and the collect step at the end.
//!
//! The parent holds the case ids, one in-flight case per worker and counters — never the
//! rows. A Ctrl-C stops the feeding; rows already written are complete files (each worker
//! renames its row into place), so `--resume` picks up where the campaign stopped. A worker
//! that dies mid-case has its case given to another (once).

use std::collections::{HashSet, VecDeque};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Context, Result};

use super::collect::Collected;
use super::runner::read_row;
use super::{case_dir, Campaign};

/// Options of the local command.
pub struct LocalOptions {
    pub out: PathBuf,
    pub jobs: usize,
    /// Run only the cases without a row.
    pub resume: bool,
    pub keep_results: bool,
    /// No progress bar.
    pub quiet: bool,
    pub cancel: Arc<AtomicBool>,
    /// The command that starts one worker (`orchestrator campaign FILE --out DIR --serve`).
    pub worker: Box<dyn Fn() -> Command>,
}

/// What the local command did.
#[derive(Debug)]
pub struct LocalOutcome {
    /// Cases run now (not counting the rows a resume found).
    pub ran: usize,
    /// Cases a resume found done.
    pub skipped: usize,
    /// Cases whose row could not be written (`error` answers).
    pub errors: Vec<String>,
    /// None when interrupted (nothing collected).
    pub collected: Option<Collected>,
}

enum Event {
    Line(usize, String),
    Eof(usize),
}

struct Slot {
    child: Child,
    stdin: Option<ChildStdin>,
    case: Option<String>,
    alive: bool,
}

fn spawn(o: &LocalOptions, k: usize, tx: &mpsc::Sender<Event>) -> Result<Slot> {
    let mut cmd = (o.worker)();
    cmd.stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit());
    let mut child = cmd.spawn().context("starting a campaign worker process")?;
    let stdout = child.stdout.take().expect("piped");
    let stdin = child.stdin.take();
    let tx = tx.clone();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            match line {
                Ok(l) => {
                    if tx.send(Event::Line(k, l)).is_err() {
                        return;
                    }
                }
                Err(_) => break,
            }
        }
        let _ = tx.send(Event::Eof(k));
    });
    Ok(Slot {
        child,
        stdin,
        case: None,
        alive: true,
    })
}

fn progress_bar(quiet: bool, n: usize) -> indicatif::ProgressBar {
    let pb = cosim::progress::bar(!quiet, n as u64, "cases");
    pb.set_message(", 0 failed");
    pb
}

/// Removes what killed workers may have left in the case folders (their run folders and
/// temporary files: never a row).
fn clean_leftovers(out: &Path) {
    let Ok(cases) = std::fs::read_dir(out.join("cases")) else {
        return;
    };
    for case in cases.flatten() {
        let Ok(entries) = std::fs::read_dir(case.path()) else {
            continue;
        };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with(".run-") {
                let _ = std::fs::remove_dir_all(e.path());
            } else if name.starts_with('.') && name.contains(".tmp-") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// Runs the campaign on `o.jobs` local worker processes, then collects.
pub fn run_local(c: &Campaign, o: &LocalOptions) -> Result<LocalOutcome> {
    cosim::execution::prepare_out_dir(&o.out)?;
    std::fs::create_dir_all(o.out.join("cases"))
        .with_context(|| format!("creating {}", o.out.join("cases").display()))?;
    clean_leftovers(&o.out);
    let mut queue = VecDeque::new();
    let mut skipped = 0;
    for case in c.cases() {
        let case = case?;
        let row = case_dir(&o.out, &case.id).join("row.json");
        if o.resume && read_row(&row).is_some() {
            skipped += 1;
            continue;
        }
        if !o.resume {
            let _ = std::fs::remove_file(&row);
        }
        queue.push_back(case.id);
    }
    let total = queue.len();
    let pb = progress_bar(o.quiet, total);
    let (tx, rx) = mpsc::channel();
    let n = o.jobs.max(1).min(total);
    let mut slots = Vec::with_capacity(n);
    for k in 0..n {
        slots.push(spawn(o, k, &tx)?);
    }
    let feed = |slot: &mut Slot, queue: &mut VecDeque<String>, stop: bool| {
        let next = if stop { None } else { queue.pop_front() };
        match (next, slot.stdin.as_mut()) {
            (Some(id), Some(stdin)) => {
                if writeln!(stdin, "{id}").and_then(|_| stdin.flush()).is_ok() {
                    slot.case = Some(id);
                } else {
                    queue.push_front(id);
                    slot.stdin = None;
                }
            }
            (next, _) => {
                if let Some(id) = next {
                    queue.push_front(id);
                }
                slot.stdin = None; // end of input: the worker exits
            }
        }
    };
    for slot in &mut slots {
        feed(slot, &mut queue, false);
    }
    let (mut ran, mut failed) = (0usize, 0usize);
    let mut errors = Vec::new();
    let mut retried: HashSet<String> = HashSet::new();
    let mut respawns = 0;
    let mut stopping = false;
    while slots.iter().any(|s| s.alive) {
        if !stopping && o.cancel.load(Ordering::SeqCst) {
            stopping = true;
            for slot in &mut slots {
                slot.stdin = None;
            }
        }
        let event = match rx.recv_timeout(Duration::from_millis(100)) {
            Ok(e) => e,
            Err(mpsc::RecvTimeoutError::Timeout) => continue,
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        };
        match event {
            Event::Line(k, line) => {
                let slot = &mut slots[k];
                let (verb, rest) = line.split_once(' ').unwrap_or((line.as_str(), ""));
                let id = rest.split(' ').next().unwrap_or("").to_owned();
                match verb {
                    "done" => {
                        ran += 1;
                        if read_row(&case_dir(&o.out, &id).join("row.json")).is_none_or(|r| r.failed()) {
                            failed += 1;
                            pb.set_message(format!(", {failed} failed"));
                        }
                    }
                    "error" => {
                        errors.push(rest.to_owned());
                        pb.println(format!("error: case {rest}"));
                    }
                    _ => continue,
                }
                pb.inc(1);
                slot.case = None;
                feed(slot, &mut queue, stopping);
            }
            Event::Eof(k) => {
                let slot = &mut slots[k];
                slot.alive = false;
                slot.stdin = None;
                let _ = slot.child.wait();
                if let Some(id) = slot.case.take() {
                    if stopping {
                        continue;
                    }
                    if retried.insert(id.clone()) {
                        queue.push_front(id);
                    } else {
                        errors.push(format!("{id} the worker died twice running this case"));
                        pb.inc(1);
                    }
                }
                let busy = slots.iter().filter(|s| s.alive).count();
                if !stopping && !queue.is_empty() && busy < n && respawns < 2 * n {
                    respawns += 1;
                    let mut s = spawn(o, k, &tx)?;
                    feed(&mut s, &mut queue, false);
                    slots[k] = s;
                }
            }
        }
    }
    for slot in &mut slots {
        let _ = slot.child.wait();
    }
    pb.finish_and_clear();
    if stopping {
        return Ok(LocalOutcome {
            ran,
            skipped,
            errors,
            collected: None,
        });
    }
    if !queue.is_empty() {
        anyhow::bail!(
            "every worker process died; {} cases were not run (their messages are above); `--resume` runs them",
            queue.len()
        );
    }
    let collected = super::collect::collect(c, &o.out)?;
    Ok(LocalOutcome {
        ran,
        skipped,
        errors,
        collected: Some(collected),
    })
}
