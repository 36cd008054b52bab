"""The FMI 3.0 FMUs cross-validated with fmpy: tests/fmpy_master.py on fmpy's FMU3Slave (it
picks the interface from each modelDescription's fmiVersion) reproduces `orchestrator run
--fmi-version 3` at every recorded time and in every column of results.csv, under
Gauss-Seidel and Jacobi, on the paper scenario (stopped at 6.001 s: the initial transient and
the leader's start at 5 s) and on scenarios/link-loss.toml stopped at 15.501 s, 0.5 s after
its first fault window (a21 lost on [10, 15) s: the onset, the whole window and the
recovery are inside the run). Both sides read the same scenario (the Python master a copy
with the shortened stop and the algorithm written in, the orchestrator the file itself with
--stop and --algorithm), the network packed from it with `orchestrator pack --scenario FILE
--fmi-version 3`.

Bit-identical is expected (the same model behind both, the same calls in the same order,
t_k = start + k*step on both sides); 1e-9 absolute is required, and the largest difference
measured is printed (`pytest -s`). The Python master runs with FMU2Slave removed, so an FMI
2.0 FMU in the way would fail the run rather than pass unnoticed; the orchestrator's run
must have packed FMI 3.0 archives and record `[builtin] fmi_version = 3`. The eight runs
start together when the module's first test asks for them, on all cores.
"""
import os
import re
import sys
import zipfile
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from conftest import ROOT, TESTS, sh
from xcheck import first_difference, read_table

ATOL = 1e-9
SCENARIO = {"paper": ROOT / "scenarios" / "paper.toml", "link-loss": ROOT / "scenarios" / "link-loss.toml"}
STOP = {"paper": 6.001, "link-loss": 15.501}
ALGORITHMS = ("gauss-seidel", "jacobi")
CASES = [(s, a) for s in SCENARIO for a in ALGORITHMS]


def fmi_version(fmu):
    with zipfile.ZipFile(fmu) as z:
        xml = z.read("modelDescription.xml").decode()
    return re.search(r'fmiVersion="([^"]+)"', xml).group(1)


def variant(name, tmp, algorithm):
    """The scenario with the shortened stop and the algorithm, for the Python master."""
    text = SCENARIO[name].read_text()
    text, n = re.subn(r"(?m)^stop = .*$", f"stop = {STOP[name]!r}", text, count=1)
    assert n == 1
    text, n = re.subn(r'(?m)^algorithm = ".*"$', f'algorithm = "{algorithm}"', text, count=1)
    assert n == 1
    path = tmp / f"{name}-{algorithm}.toml"
    path.write_text(text)
    return path


# The Python master with FMU2Slave taken away: every FMU must go through FMU3Slave.
PY_MASTER = "import sys, fmpy_master as m; m.FMU2Slave = None; m.run(sys.argv[1], sys.argv[2], sys.argv[3])"


@pytest.fixture(scope="module")
def fmi3_runs(orchestrator, tmp_path_factory):
    d = tmp_path_factory.mktemp("fmi3")
    fmus = {}
    for name, path in SCENARIO.items():
        fmus[name] = d / f"fmus-{name}"
        sh([orchestrator, "pack", "--scenario", path, "--fmi-version", "3", "--out", fmus[name], "--quiet"])
        for m in ("uav", "ugv", "network"):
            assert fmi_version(fmus[name] / f"{m}.fmu") == "3.0", f"pack --fmi-version 3 wrote {m}.fmu as FMI 2.0"

    def orchestrator_run(name, algorithm):
        out = d / f"orchestrator-{name}-{algorithm}"
        sh([orchestrator, "run", SCENARIO[name], "--fmi-version", "3", "--stop", STOP[name], "--algorithm",
            algorithm, "--out", out, "--no-plots", "--quiet"])
        return out

    def python_run(name, algorithm):
        out = d / f"python-{name}-{algorithm}.csv"
        sh([sys.executable, "-c", PY_MASTER, variant(name, d, algorithm), fmus[name], out], cwd=TESTS)
        return out

    pool = ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 2))
    # the Python master is the slow side: first
    py = {c: pool.submit(python_run, *c) for c in sorted(CASES, key=lambda c: -STOP[c[0]])}
    orch = {c: pool.submit(orchestrator_run, *c) for c in CASES}
    yield {c: (py[c], orch[c]) for c in CASES}
    pool.shutdown(wait=True, cancel_futures=True)


@pytest.mark.parametrize("name, algorithm", CASES, ids=[f"{s}-{a}" for s, a in CASES])
def test_fmpy_master_on_fmi3_fmus_matches_orchestrator_fmi3_run(fmi3_runs, name, algorithm):
    py, orch = (f.result() for f in fmi3_runs[(name, algorithm)])
    assert "fmi_version = 3" in (orch / "scenario.toml").read_text(), "the run does not record FMI 3.0"
    for m in ("uav", "ugv", "network"):
        assert fmi_version(orch / "fmus" / f"{m}.fmu") == "3.0"
    ours, theirs = read_table(py), read_table(orch / "results.csv")
    assert ours.names == theirs.names
    assert len(ours.time) == len(theirs.time) and abs(ours.time[-1] - STOP[name]) < 1e-9
    d = first_difference(ours, theirs, atol=ATOL)
    assert d is None, str(d)
    a, b = ours.data, theirs.data
    diff = np.abs(a - b)
    both_nan = np.isnan(a) & np.isnan(b)
    worst = float(np.max(np.where(both_nan, 0.0, diff)))
    identical = bool(np.array_equal(a, b, equal_nan=True) and np.array_equal(ours.time, theirs.time))
    print(f"\n{name} {algorithm}: {a.shape[0]} rows x {a.shape[1]} columns, max |difference| {worst:.3e}, "
          f"bit-identical {identical}")
    assert worst <= ATOL
    if name == "link-loss":
        # a21 is lost exactly on [10, 15) s, restored after: the window acted in both runs
        for t in (ours, theirs):
            w = t.column("network.w_1_2")
            inside = (t.time >= 10.0 - 1e-9) & (t.time < 15.0 - 1e-9)
            assert inside.any() and (w[inside] == 0.0).all() and (w[~inside] == 1.0).all()
            assert (t.time > 15.0).any()
