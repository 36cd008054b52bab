"""Benchmarks of campaigns on Dask (BENCHMARKS.md, "Campaigns on Dask"); not tests.

    python -m formation_campaign.bench throughput [--cases 40] [--reps 3] [--orchestrator PATH]
        Cases per minute of `orchestrator campaign --jobs 2` and of the driver on a
        `dask scheduler` with two single-threaded `dask worker` processes on 127.0.0.1 (up
        before the clock starts), the paper scenario over --cases fault seeds, in turns.
    python -m formation_campaign.bench client-memory [--cases 10000] [--orchestrator PATH]
        Peak RSS of the driver (the client) on a campaign of --cases cases: the real
        orchestrator lists and collects, the workers' serve processes answer at once
        (tests/campaign_fake_orchestrator.py), so what is measured is the listing, the
        submission window and the streamed results. The scheduler's peak RSS is printed too.

    python -m formation_campaign.bench overhead [--cases 10] [--reps 3] [--orchestrator PATH]
        The per-case overhead of `orchestrator campaign --jobs 1` against
        `orchestrator run --no-plots --threads 1` of each case's own scenario.toml, one
        after the other (the paper scenario over --cases fault seeds), in turns with the
        order alternating; the median and the range of the paired ratios.

All print one JSON object. Run them on a quiet machine.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from formation_campaign.driver import ROOT, check_orchestrator, default_orchestrator

FAKE = ROOT / "tests" / "campaign_fake_orchestrator.py"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """`dask scheduler` and n `dask worker --nthreads 1` processes on 127.0.0.1."""

    def __init__(self, workdir: Path, workers: int = 2):
        dask = Path(sys.executable).with_name("dask")
        self.port = free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        log = open(workdir / "cluster.log", "ab")
        self.scheduler = subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port", str(self.port),
                                           "--no-dashboard"], stdout=log, stderr=log, start_new_session=True)
        self.workers = [subprocess.Popen([str(dask), "worker", self.address, "--nthreads", "1", "--no-nanny",
                                          "--no-dashboard", "--host", "127.0.0.1"], stdout=log, stderr=log,
                                         cwd=workdir, start_new_session=True) for _ in range(workers)]
        log.close()
        from distributed import Client
        deadline = time.monotonic() + 60
        while True:
            try:
                with Client(self.address, timeout="5s") as c:
                    c.wait_for_workers(workers, timeout=60)
                    break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)

    def scheduler_peak_rss_mb(self) -> float:
        for line in Path(f"/proc/{self.scheduler.pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
        return float("nan")

    def stop(self) -> None:
        for p in self.workers + [self.scheduler]:
            p.terminate()
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def run_measured(argv: list[str], env=None) -> tuple[float, float]:
    """(wall seconds, peak RSS in MB) of a command and its own process (not its children)."""
    start = time.monotonic()
    proc = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.monotonic() - start
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode(errors="replace")
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} exited with {proc.returncode}:\n{err[-3000:]}")
    return wall, usage.ru_maxrss / 1024


def seed_campaign(path: Path, cases: int) -> Path:
    """The paper scenario over `cases` fault seeds, as a campaign file at `path`."""
    path.write_text(f'base = "builtin:paper"\n\n[design]\nkind = "factorial"\nreplicates = {cases}\n')
    return path


def paired(ratios: list[float]) -> tuple[float, float, float]:
    """(median, lowest, highest) of the ratios of pairs run back to back (BENCHMARKS.md)."""
    return statistics.median(ratios), min(ratios), max(ratios)


def driver_env() -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT / "python")}


def throughput(args) -> dict:
    orchestrator = check_orchestrator(args.orchestrator or default_orchestrator())
    work = Path(tempfile.mkdtemp(prefix="campaign-bench-"))
    campaign = seed_campaign(work / "seeds.toml", args.cases)
    cluster = Cluster(work)
    local, dask = [], []
    try:
        out = work / "out"
        runs = {
            "local": ([orchestrator, "campaign", str(campaign), "--out", str(out), "--jobs", "2", "--quiet"], None),
            "dask": ([sys.executable, "-m", "formation_campaign", str(campaign), "--scheduler", cluster.address,
                      "--out", str(out), "--orchestrator", orchestrator], driver_env()),
        }
        tables = set()
        for rep in range(args.reps):
            # In turns, the order alternating, so that a drift of the machine's speed
            # weighs on both.
            for kind in (("local", "dask") if rep % 2 == 0 else ("dask", "local")):
                shutil.rmtree(out, ignore_errors=True)
                argv, env = runs[kind]
                (local if kind == "local" else dask).append(round(run_measured(argv, env=env)[0], 2))
                tables.add((out / "campaign.csv").read_bytes())
        assert len(tables) == 1, "campaign.csv differs between the runs"
    finally:
        cluster.stop()
        shutil.rmtree(work, ignore_errors=True)
    best_local, best_dask = min(local), min(dask)
    median, lo, hi = paired([a / b for a, b in zip(local, dask)])
    return {"cases": args.cases, "reps": args.reps, "local_jobs2_s": local, "dask_2_workers_s": dask,
            "local_jobs2_cases_per_min": round(60 * args.cases / best_local, 1),
            "dask_2_workers_cases_per_min": round(60 * args.cases / best_dask, 1),
            "dask_over_local_best": round(best_local / best_dask, 3),
            "dask_over_local_paired_median": round(median, 3),
            "dask_over_local_paired_range": [round(lo, 3), round(hi, 3)]}


def client_memory(args) -> dict:
    orchestrator = check_orchestrator(args.orchestrator or default_orchestrator())
    work = Path(tempfile.mkdtemp(prefix="campaign-bench-"))
    real = seed_campaign(work / "big.toml", args.cases)
    fake = work / "big-fake.toml"
    fake.write_text(f'cases = {args.cases}\nreal = "{orchestrator}"\nreal_campaign = "{real}"\n')
    cluster = Cluster(work)
    try:
        wall, rss = run_measured([sys.executable, "-m", "formation_campaign", str(fake), "--scheduler",
                                  cluster.address, "--out", str(work / "out"), "--orchestrator", str(FAKE)],
                                 env=driver_env())
        scheduler = cluster.scheduler_peak_rss_mb()
    finally:
        cluster.stop()
        shutil.rmtree(work, ignore_errors=True)
    return {"cases": args.cases, "client_peak_rss_mb": round(rss, 1), "wall_s": round(wall, 1),
            "tasks_per_s": round(args.cases / wall, 1), "scheduler_peak_rss_mb": round(scheduler, 1)}


def overhead(args) -> dict:
    orchestrator = check_orchestrator(args.orchestrator or default_orchestrator())
    work = Path(tempfile.mkdtemp(prefix="campaign-bench-"))
    campaign = seed_campaign(work / "seeds.toml", args.cases)
    out = work / "out"
    try:
        # the cases' own scenarios, as a user reruns one alone
        run_measured([orchestrator, "campaign", str(campaign), "--out", str(out), "--jobs", "1", "--quiet"])
        scenarios = sorted((out / "cases").glob("*/scenario.toml"))
        assert len(scenarios) == args.cases, f"{len(scenarios)} case folders"
        single = work / "single"

        def alone() -> float:
            total = 0.0
            for sc in scenarios:
                shutil.rmtree(single, ignore_errors=True)
                total += run_measured([orchestrator, "run", str(sc), "--out", str(single), "--no-plots",
                                       "--threads", "1", "--quiet"])[0]
            return total

        def as_campaign() -> float:
            shutil.rmtree(out, ignore_errors=True)
            return run_measured([orchestrator, "campaign", str(campaign), "--out", str(out), "--jobs", "1",
                                 "--quiet"])[0]

        pairs = []
        for rep in range(args.reps):
            if rep % 2 == 0:
                c, a = as_campaign(), alone()
            else:
                a, c = alone(), as_campaign()
            pairs.append((round(c, 3), round(a, 3)))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    median, lo, hi = paired([c / a for c, a in pairs])
    best_c = min(c for c, _ in pairs)
    return {"cases": args.cases, "reps": args.reps, "campaign_jobs1_s": [c for c, _ in pairs],
            "runs_alone_s": [a for _, a in pairs],
            "campaign_over_alone_median": round(median, 4),
            "campaign_over_alone_range": [round(lo, 4), round(hi, 4)],
            "per_case_overhead_percent": round(100 * (median - 1), 2),
            "local_jobs1_cases_per_min": round(60 * args.cases / best_c, 1)}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m formation_campaign.bench", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="what", required=True)
    t = sub.add_parser("throughput")
    t.add_argument("--cases", type=int, default=40)
    t.add_argument("--reps", type=int, default=3)
    t.add_argument("--orchestrator")
    m = sub.add_parser("client-memory")
    m.add_argument("--cases", type=int, default=10000)
    m.add_argument("--orchestrator")
    o = sub.add_parser("overhead")
    o.add_argument("--cases", type=int, default=10)
    o.add_argument("--reps", type=int, default=3)
    o.add_argument("--orchestrator")
    args = p.parse_args(argv)
    result = {"throughput": throughput, "client-memory": client_memory, "overhead": overhead}[args.what](args)
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
