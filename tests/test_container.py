"""The whole formation as one FMU (`orchestrator export-fmu`): fmpy validates formation.fmu
with no problem, and fmpy's simulate_fmu of it reproduces `orchestrator run` of the paper
bit for bit at the exposed outputs, at every container step (10 ms), the run's claims
included; a state saved and restored by fmpy replays bit for bit."""
import csv
import re

import numpy as np
import pytest
from fmpy import simulate_fmu, read_model_description, extract
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from conftest import sh


@pytest.fixture(scope="session")
def formation_fmu(orchestrator, tmp_path_factory):
    out = tmp_path_factory.mktemp("container") / "formation.fmu"
    sh([orchestrator, "export-fmu", "--out", out])
    return out


def test_validate_fmu_finds_no_problem(formation_fmu):
    assert validate_fmu(str(formation_fmu)) == []


def _source(name):
    """The results.csv column a copying output reads (uav1_pos_x -> uav1.pos_x)."""
    m = re.match(r"((?:uav|ugv)\d+)_(pos|form_err)_([xyz])$", name)
    if m:
        return f"{m.group(1)}.{m.group(2)}_{m.group(3)}"
    if name.startswith("leader_p_"):
        return "network." + name
    return None


@pytest.mark.runs(("orchestrator", "paper", "gauss-seidel"))
def test_simulate_fmu_reproduces_the_paper_run_bit_for_bit_with_its_claims(formation_fmu, runs):
    # the DefaultExperiment (0.001 to 40 s); fmpy picks its own output interval unless given
    r = simulate_fmu(str(formation_fmu), output_interval=0.01)
    run = runs.orchestrator("paper", "gauss-seidel")
    with open(run / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(r) == 4001
    names = [n for n in r.dtype.names if _source(n)]
    assert len(names) == 3 + 2 * (5 * 3 + 4 * 2)
    differ = 0
    for k, row in enumerate(rows):
        assert abs(float(row["time"]) - r["time"][k]) <= 1e-12 * max(1.0, r["time"][k])
        for n in names:
            differ += float(row[_source(n)]) != r[n][k]
    assert differ == 0, f"{differ} values differ from the run"
    import json
    metrics = json.loads((run / "metrics.json").read_text())
    assert r["observer_max_ratio"][-1] == metrics["observer_max_ratio"]
    assert r["vppb_violations"][-1] == metrics["vppb_violations"] == 0
    assert (np.diff(r["observer_max_ratio"]) >= 0).all(), "a claim so far never decreases"


def test_fmpy_state_round_trip_replays_bit_for_bit(formation_fmu, tmp_path):
    md = read_model_description(str(formation_fmu))
    unzipped = extract(str(formation_fmu), unzipdir=str(tmp_path / "x"))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outs = [vr["uav1_pos_x"], vr["ugv9_pos_y"], vr["observer_max_ratio"]]
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="c")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.001, stopTime=2.001)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    t, h = 0.001, 0.01
    for _ in range(50):
        fmu.doStep(t, h)
        t += h
    state = fmu.getFMUstate()
    saved = fmu.serializeFMUstate(state)
    t0 = t
    first = []
    for _ in range(30):
        fmu.doStep(t, h)
        t += h
        first.append(fmu.getReal(outs))
    fmu.setFMUstate(state)
    t = t0
    again = []
    for _ in range(30):
        fmu.doStep(t, h)
        t += h
        again.append(fmu.getReal(outs))
    assert first == again
    # deserialized into a fresh instance, not initialized
    other = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="d")
    other.instantiate()
    other.setFMUstate(other.deSerializeFMUstate(saved))
    t = t0
    fresh = []
    for _ in range(30):
        other.doStep(t, h)
        t += h
        fresh.append(other.getReal(outs))
    assert fresh == first
    fmu.freeFMUstate(state)
    for f in (fmu, other):
        f.terminate()
        f.freeInstance()
