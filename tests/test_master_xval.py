"""The Python master (tests/fmpy_master.py on fmpy's FMU2Slave) and `orchestrator run` give the
same trajectories, to 1e-9 absolute at every recorded time and variable, for the paper
scenario and a second scenario (other graph, fault windows, seed, leader), under both
Gauss-Seidel and Jacobi."""
import json
import tomllib

import pytest

from conftest import SCENARIOS
from xcheck import first_difference, read_table

ATOL = 1e-9
CASES = [pytest.param(s, a, id=f"{s}-{a}", marks=pytest.mark.runs(("orchestrator", s, a), ("python", s, a)))
         for s in ("paper", "second") for a in ("gauss-seidel", "jacobi")]


def expected_times(scenario):
    sc = tomllib.loads(SCENARIOS[scenario].read_text())
    e = sc["experiment"]
    n = round((e["stop"] - e["start"]) / e["step"])
    every = round(sc.get("record", {}).get("interval", e["step"]) / e["step"])
    return [e["start"] + k * e["step"] for k in range(n + 1) if k % every == 0 or k == n]


@pytest.mark.parametrize("scenario, algorithm", CASES)
def test_python_master_matches_orchestrator(runs, scenario, algorithm):
    out = runs.orchestrator(scenario, algorithm)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["complete"], f"the orchestrator's run is incomplete: {metrics.get('reason')}"
    ours, theirs = read_table(runs.python(scenario, algorithm)), read_table(out / "results.csv")
    # both cover the whole run, every recorded point, every output of every instance
    assert list(ours.time) == expected_times(scenario)
    assert ours.names == theirs.names
    d = first_difference(ours, theirs, atol=ATOL)
    assert d is None, str(d)
