"""The client side of a campaign on Dask.

1. The case list comes from `orchestrator campaign FILE --list --json` (the one expansion of
   a campaign file; the driver keeps only the ids, streamed line by line).
2. One task per case is submitted to the scheduler, at most a few per worker thread at a
   time (a window refilled as tasks finish), so that the client's memory does not grow with
   the campaign; each task sends its case id to a serve process on its worker (worker.py),
   which writes DIR/cases/<id>/row.json.
3. `orchestrator campaign FILE --out DIR --collect` writes campaign.csv and the summary from
   the row files: the same code as the local command, hence the same bytes.

The workers write into DIR themselves, so DIR must be the same path on the workers as on
the client (a shared file system), as must the orchestrator binary, the campaign file and
what it refers to.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import types
import uuid
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# Task retries when a task raises (its serve process died twice in a row, say). A worker
# that dies while running a case is Dask's business: the scheduler reruns the case
# elsewhere, up to `distributed.scheduler.allowed-failures` (default 3) lost workers.
RETRIES = 2
EXIT_INPUT = 2


class CampaignError(Exception):
    """An error the driver reports and exits with (`code`)."""

    def __init__(self, message: str, code: int = 1):
        super().__init__(message)
        self.code = code


def default_orchestrator() -> str:
    """ORCHESTRATOR, else this checkout's target/release/orchestrator, else `orchestrator` on PATH."""
    env = os.environ.get("ORCHESTRATOR")
    if env:
        return env
    built = ROOT / "target" / "release" / "orchestrator"
    if built.is_file():
        return str(built)
    on_path = shutil.which("orchestrator")
    if on_path:
        return on_path
    raise CampaignError(f"no orchestrator binary: {built} does not exist and none is on PATH; build it "
                        "with `cargo build --release -p orchestrator` or pass --orchestrator PATH", EXIT_INPUT)


def check_orchestrator(path: str) -> str:
    resolved = shutil.which(path) if os.sep not in path else path
    if not resolved or not os.path.isfile(resolved) or not os.access(resolved, os.X_OK):
        raise CampaignError(f"--orchestrator {path}: not an executable file; build it with "
                            "`cargo build --release -p orchestrator` or give its path", EXIT_INPUT)
    return os.path.abspath(resolved)


def list_case_ids(orchestrator: str, campaign: str) -> list[str]:
    """The campaign's case ids in case order, from `--list --json` (streamed, ids kept only)."""
    argv = [orchestrator, "campaign", campaign, "--list", "--json"]
    ids: list[str] = []
    # stderr into a file, not a pipe: read after stdout, a full pipe would block the child.
    with tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=err, text=True)
        bad = None
        for number, line in enumerate(proc.stdout, 1):
            if bad or not line.strip():
                continue
            try:
                case = json.loads(line)
                case_id, index = case["id"], case["index"]
            except (ValueError, KeyError, TypeError) as e:
                bad = f"line {number} of `{' '.join(argv)}` is not a case object ({e}): {line[:200]!r}"
                continue
            if index != len(ids) or not isinstance(case_id, str) or not case_id or any(c.isspace() for c in case_id) \
                    or "/" in case_id:
                bad = (f"line {number} of `{' '.join(argv)}`: expected case index {len(ids)} with an id "
                       f"without blanks or '/', got {line[:200]!r}")
                continue
            ids.append(case_id)
        code = proc.wait()
        err.seek(0)
        message = err.read()
    if code != 0:
        # The orchestrator's own message names the file, the line, the field and the fix.
        raise CampaignError(message.rstrip() or f"`{' '.join(argv)}` exited with {code}", code)
    if bad:
        raise CampaignError(bad + "\n(is --orchestrator a build with the campaign command?)")
    return ids


def shipped_worker_module() -> types.ModuleType:
    """worker.py as a module that is not importable by name, so that Dask's pickling
    (pickle first, cloudpickle when that fails) sends its task function and plugin by value:
    the workers need dask and distributed, not this package."""
    path = Path(__file__).with_name("worker.py")
    module = types.ModuleType("formation_campaign_worker_by_value")
    module.__file__ = str(path)
    exec(compile(path.read_text(), str(path), "exec"), module.__dict__)
    return module


class Progress:
    """Cases done, cases that failed (stopped early, a reason, a claim failed) and the time left, on stderr:
    one redrawn line on a terminal, otherwise a line at every tenth of the campaign."""

    def __init__(self, total: int, skipped: int):
        self.total, self.skipped = total, skipped
        self.done = self.failed = self.errors = 0
        self.start = time.monotonic()
        self.tty = sys.stderr.isatty()
        self.next_report = 0

    def case(self, failed: bool, error: bool) -> None:
        self.done += 1
        self.failed += failed
        self.errors += error
        if self.tty or self.done >= self.next_report or self.done == self.total:
            self.draw()
            self.next_report = self.done + max(1, self.total // 10)

    def draw(self) -> None:
        elapsed = time.monotonic() - self.start
        left = elapsed / self.done * (self.total - self.done) if self.done else 0.0
        text = (f"{self.done}/{self.total} cases" + (f" (+{self.skipped} resumed)" if self.skipped else "")
                + f", {self.failed} failed" + (f", {self.errors} errors" if self.errors else "")
                + f", {int(left) // 60}m{int(left) % 60:02d}s left")
        if self.tty:
            width = 24
            filled = width * self.done // max(1, self.total)
            sys.stderr.write(f"\r[{'#' * filled}{' ' * (width - filled)}] {text}\x1b[K")
            if self.done == self.total:
                sys.stderr.write("\n")
        else:
            sys.stderr.write(text + "\n")
        sys.stderr.flush()

    def end(self) -> None:
        if self.tty and self.done < self.total:
            sys.stderr.write("\n")


def row_failed(row_path: Path) -> bool:
    """Whether a row counts as a failed case, as the local command counts it: it stopped
    early, has a reason, or failed a claim (for the progress line only)."""
    try:
        row = json.loads(row_path.read_text())
        return (row.get("complete") is False or row.get("reason") is not None
                or any(pair[1] is False for pair in row.get("claims", [])))
    except (OSError, ValueError, AttributeError, TypeError, IndexError):
        return False


def has_row(path: Path, case_id: str) -> bool:
    """A complete row file of this case (what --resume skips, as the local command does)."""
    try:
        return json.loads(path.read_text()).get("id") == case_id
    except (OSError, ValueError, AttributeError):
        return False


def clean_leftovers(rows: Path) -> None:
    """Removes what killed serve processes left in the case folders, by the local command's
    rules: their run folders (.run-*) and temporary files (.*.tmp-*), never a row."""
    for case in rows.iterdir() if rows.is_dir() else ():
        if not case.is_dir():
            continue
        for entry in case.iterdir():
            if entry.name.startswith(".run-"):
                shutil.rmtree(entry, ignore_errors=True)
            elif entry.name.startswith(".") and ".tmp-" in entry.name:
                entry.unlink(missing_ok=True)


def window_size(client) -> int:
    """Tasks in flight: enough to keep every worker thread busy and the scheduler's queue
    fed, few enough that neither client nor scheduler holds the whole campaign."""
    threads = sum(client.nthreads().values())
    return max(16, 4 * threads)


def stream_cases(client, module, plugin_name: str, todo: list[str], out: Path, progress: Progress,
                 inflight: dict) -> list[tuple[str, str]]:
    """Submits the cases through a window and consumes their results as they come.
    Returns the (case id, message) of the cases that got no row."""
    from distributed import as_completed

    token = uuid.uuid4().hex[:8]
    pending = iter(enumerate(todo))
    results = as_completed()
    errors: list[tuple[str, str]] = []

    def submit_next() -> bool:
        nxt = next(pending, None)
        if nxt is None:
            return False
        index, case_id = nxt
        future = client.submit(module.run_case, plugin_name, case_id, key=f"case-{index}-{case_id}-{token}",
                               pure=False, retries=RETRIES, priority=-index)
        inflight[future] = case_id
        results.add(future)
        return True

    window, sized = window_size(client), time.monotonic()
    for _ in range(window):
        if not submit_next():
            break
    for future in results:
        case_id = inflight.pop(future)
        try:
            _, status, message = future.result()
        except Exception as exc:  # noqa: BLE001 - the task's error (retries spent) or a lost future
            status, message = "error", f"{type(exc).__name__}: {exc}"
        error = status != "done"
        if error:
            errors.append((case_id, message or "the serve process answered `error`"))
        future.release()
        progress.case(failed=not error and row_failed(out / "cases" / case_id / "row.json"), error=error)
        if time.monotonic() - sized > 10.0:  # workers may come and go
            window, sized = window_size(client), time.monotonic()
        while len(inflight) < window and submit_next():
            pass
    return errors


def run_collect(orchestrator: str, campaign: str, out: Path) -> int:
    proc = subprocess.run([orchestrator, "campaign", campaign, "--out", str(out), "--collect"])
    return proc.returncode


def connect(scheduler: str | None, workers: int | None):
    """A client of the given scheduler, or of a LocalCluster with one single-threaded worker
    per core (each case runs single-threaded, as in the local command)."""
    from distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler, timeout="30s"), None
    # The worker processes start with SIGINT ignored (inherited): a Ctrl-C in the terminal
    # reaches the whole process group, and it is the driver's to handle (cancel, close the
    # cluster), not each worker's (a KeyboardInterrupt traceback per worker).
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=None)
    finally:
        signal.signal(signal.SIGINT, previous)
    return Client(cluster), cluster


def run(args) -> int:
    orchestrator = check_orchestrator(args.orchestrator or default_orchestrator())
    # --list and --collect get the path as given (their messages and output name it as the
    # local command does); the workers get it absolute (their working folder may differ).
    campaign = args.campaign
    ids = list_case_ids(orchestrator, campaign)
    stem = Path(campaign).stem
    # The local command's default, so that both commands write to the same place.
    out = Path(args.out or Path("out") / f"campaign-{stem}").resolve()
    rows = out / "cases"
    try:
        rows.mkdir(parents=True, exist_ok=True)
        probe = out / ".formation-campaign-write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as e:
        raise CampaignError(f"the output folder {out} cannot be created or written ({e}); choose another "
                            "with --out", EXIT_INPUT) from None
    clean_leftovers(rows)
    todo = []
    for case_id in ids:
        row = rows / case_id / "row.json"
        if args.resume and has_row(row, case_id):
            continue
        if not args.resume:
            # A fresh run: no row of an earlier run may end up in this one's campaign.csv.
            row.unlink(missing_ok=True)
        todo.append(case_id)
    print(f"campaign {campaign}: {len(ids)} cases, {len(todo)} to run, rows in {rows}", file=sys.stderr)

    errors: list[tuple[str, str]] = []
    if todo:
        module = shipped_worker_module()
        # -q: the serve processes print errors only, as the local command starts them.
        argv = [orchestrator, "-q", "campaign", os.path.abspath(campaign), "--out", str(out), "--serve"] + \
            (["--keep-results"] if args.keep_results else [])
        name = "formation-campaign-" + hashlib.sha256("\0".join(argv).encode()).hexdigest()[:12]
        client, cluster = connect(args.scheduler, args.workers)
        inflight: dict = {}
        interrupted = False
        progress = Progress(len(todo), len(ids) - len(todo))
        try:
            if not client.nthreads():
                print(f"waiting for workers at {client.scheduler.address} ...", file=sys.stderr)
                client.wait_for_workers(1)
            plugin = module.CampaignPlugin(name, argv, os.getcwd(), os.path.abspath(campaign), str(out))
            try:
                client.register_plugin(plugin, name=name)
            except FileNotFoundError as e:
                raise CampaignError(str(e), EXIT_INPUT) from None
            errors = stream_cases(client, module, name, todo, out, progress, inflight)
        except KeyboardInterrupt:
            progress.end()
            if inflight:
                client.cancel(list(inflight))
            interrupted = True
        finally:
            try:
                # Stops the serve processes on the workers (an existing cluster lives on);
                # each finishes its current case first (CLOSE_GRACE_S), so its row is kept.
                client.unregister_worker_plugin(name)
            except Exception:  # noqa: BLE001 - the plugin may never have been registered
                pass
            client.close()
            if cluster is not None:
                cluster.close()
        if interrupted:
            done = sum(has_row(rows / i / "row.json", i) for i in ids)
            print(f"interrupted: {done} of {len(ids)} cases have a row in {rows}; "
                  "the same command with --resume runs the others", file=sys.stderr)
            raise KeyboardInterrupt
    code = run_collect(orchestrator, campaign, out)
    if code != 0:
        return code
    if errors:
        print(f"{len(errors)} cases have no row:", file=sys.stderr)
        for case_id, message in errors:
            print(f"  {case_id}: {message}", file=sys.stderr)
        return 1
    return 0


def parse_args(argv=None):
    p = argparse.ArgumentParser(
        prog="python -m formation_campaign",
        description="Runs an orchestrator campaign on a Dask cluster: one task per case, the rows "
                    "written by the workers into DIR (a path the workers share), then campaign.csv and "
                    "the summary by `orchestrator campaign --collect`, byte for byte as the local command.")
    p.add_argument("campaign", metavar="CAMPAIGN.toml")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="an existing scheduler (tcp://HOST:8786); default: a LocalCluster on this machine")
    p.add_argument("--workers", type=int, metavar="N",
                   help="LocalCluster workers (single-threaded), default one per core")
    p.add_argument("--out", metavar="DIR", help="output folder (default out/campaign-<file stem>, as the local command)")
    p.add_argument("--resume", action="store_true", help="run only the cases that have no DIR/cases/<id>/row.json")
    p.add_argument("--keep-results", action="store_true",
                   help="keep each case's results.csv (DIR/cases/<id>/results.csv), as the local command's option")
    p.add_argument("--orchestrator", metavar="PATH",
                   help="the orchestrator binary, the same path on the workers (default: $ORCHESTRATOR, "
                        "this checkout's target/release/orchestrator, or orchestrator on PATH)")
    args = p.parse_args(argv)
    if args.workers is not None and args.workers < 1:
        p.error("--workers must be at least 1")
    if args.workers is not None and args.scheduler:
        p.error("--workers sizes the LocalCluster; with --scheduler the cluster has its own workers")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    got = {"signal": signal.SIGINT}

    def on_term(signum, _frame):
        # SIGTERM ends the campaign as Ctrl-C does: futures cancelled, complete rows kept.
        got["signal"] = signum
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, on_term)
    # Ctrl-C is how a campaign is interrupted, even when started from a shell or a CI job
    # that ignores SIGINT for background commands (the ignored disposition is inherited).
    previous_int = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return run(args)
    except CampaignError as e:
        print(str(e), file=sys.stderr)
        return e.code
    except KeyboardInterrupt:
        return 128 + got["signal"]
    finally:
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGINT, previous_int)


def main_exit() -> None:
    """The `formation-campaign` console script."""
    sys.exit(main())
