"""Session fixtures of the fmpy cross-validation.

The suite uses this build: `target/release/orchestrator` (set ORCHESTRATOR=PATH for another
binary) and the FMUs it packs. Nothing is skipped: a missing binary is an error that says
how to build it (`cargo build --release --workspace`, which scripts/test.sh runs first).

* `orchestrator`: the binary's path.
* `fmus` / `second_fmus`: {"uav": Path, "ugv": Path, "network": Path} packed once per session
  by `orchestrator pack --out DIR` (paper graph) and `orchestrator pack --scenario
  scenarios/second.toml --out DIR`.
* `runs`: the co-simulation runs, each done once per session and shared by the tests:
  `runs.orchestrator(scenario, algorithm)` (the run's output folder) and
  `runs.python(scenario, algorithm)` (the CSV of tests/fmpy_master.py). Runs run in the
  background on all cores; the ones the collected tests need (tests marked
  `@pytest.mark.runs((kind, scenario, algorithm), ...)`) are started as soon as the session
  has its FMUs, so they overlap with the other tests.
"""
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
TESTS = ROOT / "tests"
SCENARIOS = {"paper": ROOT / "scenarios" / "paper.toml", "second": ROOT / "scenarios" / "second.toml"}
ORCHESTRATOR = Path(os.environ.get("ORCHESTRATOR", ROOT / "target" / "release" / "orchestrator"))


def pytest_configure(config):
    config.addinivalue_line("markers", "runs(*keys): co-simulation runs (kind, scenario, algorithm) the test uses")


@pytest.hookimpl(trylast=True)  # after -k / -m deselection
def pytest_collection_modifyitems(config, items):
    wanted = []
    for item in items:
        for m in item.iter_markers("runs"):
            wanted += [k for k in m.args if k not in wanted]
    config.xval_wanted = wanted


def sh(args, timeout=900, **kw):
    """Runs a command; on failure the assertion shows its output."""
    p = subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=timeout, **kw)
    assert p.returncode == 0, f"{' '.join(map(str, args))} exited with {p.returncode}\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}"
    return p


@pytest.fixture(scope="session")
def orchestrator():
    if not ORCHESTRATOR.is_file():
        pytest.fail(f"{ORCHESTRATOR} does not exist: build it first with `cargo build --release --workspace` "
                    "(scripts/test.sh does), or point ORCHESTRATOR at a binary")
    return ORCHESTRATOR


def _pack(orchestrator, out, scenario=None):
    sh([orchestrator, "pack", "--out", out] + (["--scenario", scenario] if scenario else []))
    fmus = {m: out / f"{m}.fmu" for m in ("uav", "ugv", "network")}
    assert all(p.is_file() for p in fmus.values()), f"pack did not write all three FMUs into {out}"
    return fmus


@pytest.fixture(scope="session")
def fmus(orchestrator, tmp_path_factory):
    return _pack(orchestrator, tmp_path_factory.mktemp("fmus"))


@pytest.fixture(scope="session")
def second_fmus(orchestrator, tmp_path_factory):
    return _pack(orchestrator, tmp_path_factory.mktemp("fmus_second"), SCENARIOS["second"])


class Runs:
    """Each (kind, scenario, algorithm) run once, in a thread pool."""

    def __init__(self, orchestrator, fmu_dirs, workdir):
        self.orch, self.fmu_dirs, self.dir = orchestrator, fmu_dirs, workdir
        self.pool = ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 2))
        self.futures, self.seconds = {}, {}

    def _orchestrator(self, scenario, algorithm):
        out = self.dir / f"orchestrator-{scenario}-{algorithm}"
        sh([self.orch, "run", SCENARIOS[scenario], "--out", out, "--algorithm", algorithm, "--quiet"])
        return out

    def _python(self, scenario, algorithm):
        out = self.dir / f"python-{scenario}-{algorithm}.csv"
        sh([sys.executable, TESTS / "fmpy_master.py", SCENARIOS[scenario], "--fmus", self.fmu_dirs[scenario],
            "--out", out, "--algorithm", algorithm])
        return out

    def submit(self, key):
        if key not in self.futures:
            kind, scenario, algorithm = key

            def job():
                t = time.perf_counter()
                r = getattr(self, "_" + kind)(scenario, algorithm)
                self.seconds[key] = time.perf_counter() - t
                return r

            self.futures[key] = self.pool.submit(job)
        return self.futures[key]

    def get(self, key):
        return self.submit(key).result()

    def orchestrator(self, scenario, algorithm):
        return self.get(("orchestrator", scenario, algorithm))

    def python(self, scenario, algorithm):
        return self.get(("python", scenario, algorithm))


@pytest.fixture(scope="session")
def runs(request, orchestrator, fmus, second_fmus, tmp_path_factory):
    r = Runs(orchestrator, {"paper": fmus["uav"].parent, "second": second_fmus["uav"].parent},
             tmp_path_factory.mktemp("runs"))
    # longest first: the Python master on the paper scenario
    wanted = getattr(request.config, "xval_wanted", [])
    for key in sorted(wanted, key=lambda k: (k[0] != "python", k[1] != "paper")):
        r.submit(key)
    request.config.xval_runs = r
    yield r
    r.pool.shutdown(wait=True, cancel_futures=True)


def pytest_terminal_summary(terminalreporter, config):
    r = getattr(config, "xval_runs", None)
    if r and r.seconds:
        terminalreporter.write_line("co-simulation runs (wall s, in parallel): " + ", ".join(
            f"{'/'.join(k)} {s:.1f}" for k, s in sorted(r.seconds.items())))


@pytest.fixture(scope="session", autouse=True)
def _start_runs_early(request):
    """Starts the runs the collected tests need at the beginning of the session."""
    if getattr(request.config, "xval_wanted", None):
        request.getfixturevalue("runs")
