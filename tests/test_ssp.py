"""SSP 1.0 export (`orchestrator export-ssp`) checked with fmpy's SSP support.

* The exported SystemStructure.ssd validates against the SSP 1.0 schemas fmpy ships
  (fmpy/ssp/schema/) with `fmpy.ssp.ssd.read_ssd(..., validate=True)`; its inline
  parameter sets validate against SystemStructureParameterValues.xsd; it holds what
  scenarios/paper.toml says.
* `fmpy.ssp.simulation.simulate_ssp` runs the exported .ssp of the default scenario and its
  trajectories match the orchestrator's `jacobi` run to 1e-9.

How fmpy's SSP master differs from the orchestrator's Jacobi master, and how the comparison
takes care of it (fmpy 0.3.32, fmpy/ssp/simulation.py):
* SSD parameter bindings are parsed but not applied: the instances' start values are passed
  through `parameter_set`, built here from the bindings fmpy parsed (names prefixed with the
  component name, values converted to numbers: fmpy would apply the XML strings).
* Every connector starts at 0.0 and keeps that value until the connections are first copied,
  after the first step: fmpy's first step runs with all inputs 0, where the orchestrator
  reads every output after initialization and does an initial exchange (the direct-
  feedthrough network gets the agents' outputs and is read again) before its first step.
  `test_fmpy_connectors_start_at_zero` shows the difference; the comparison gives fmpy's
  master the same start by wrapping its `do_step` (the function simulate_ssp calls per
  component and step) so that the initial exchange happens once, just before the first
  step. Nothing else of simulate_ssp changes.
* A row stamped t holds the connector values after the step from t to t + h (outputs read
  after the step, then copied to the inputs): fmpy's row k-1 is compared with the
  orchestrator's row of t_k = t0 + k*h, which for Jacobi holds the outputs read after the
  step that ended at t_k.
* fmpy advances its time by accumulation (time += step_size) and passes that time to
  doStep, where the orchestrator passes t0 + k*h: the FMUs see communication points that
  differ in the last bits, which is all that separates the two (with the points recomputed
  as t0 + k*h the runs agree bit for bit); over 5 s it stays below 1e-10.
"""
import io
import tomllib
import zipfile

import numpy as np
import pytest
from lxml import etree

import fmpy.ssp.simulation as ssp_sim
from fmpy.ssp.ssd import ParameterSet, Parameter, find_components, get_connections, read_ssd, validate_tree

from conftest import SCENARIOS, sh
from xcheck import Table, first_difference, read_table

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}
ATOL = 1e-9
STOP = 5.001  # 5000 steps of the paper scenario (t0 = 0.001, h = 0.001)


@pytest.fixture(scope="session")
def paper_ssp(orchestrator, tmp_path_factory):
    path = tmp_path_factory.mktemp("ssp") / "paper.ssp"
    sh([orchestrator, "export-ssp", "--out", path, "--quiet"])
    assert path.is_file()
    return path


@pytest.fixture(scope="session")
def paper():
    return tomllib.loads(SCENARIOS["paper"].read_text())


def ssd_tree(path):
    with zipfile.ZipFile(path) as z:
        return etree.fromstring(z.read("SystemStructure.ssd"))


def start_parameters(ssd):
    """fmpy's parameter_set from the bindings fmpy parsed: component.name = typed value."""
    convert = {"Real": float, "Integer": int, "Boolean": lambda v: v in ("true", "1"), "String": str}
    params = []
    for c in ssd.system.elements:
        for b in c.parameterBindings:
            for ps in b.parameterValues:
                for p in ps.parameters:
                    params.append(Parameter(name=f"{c.name}.{p.name}", type=p.type, value=convert[p.type](p.value)))
    return ParameterSet(name="start values", parameters=params)


def feedthrough(ssp_path, source):
    """Whether the FMU `source` of the SSP has an output with direct feedthrough (its
    ModelStructure dependencies absent or not empty), as the orchestrator decides."""
    with zipfile.ZipFile(ssp_path) as z, zipfile.ZipFile(io.BytesIO(z.read(source))) as fmu:
        md = etree.fromstring(fmu.read("modelDescription.xml"))
    return any(u.get("dependencies") is None or u.get("dependencies").strip()
               for u in md.findall("ModelStructure/Outputs/Unknown"))


def with_initial_exchange(ssp_path, monkeypatch):
    """Wraps simulate_ssp's do_step: before the first step, every component's outputs are
    read, each feedthrough component (in system order) gets its connected inputs and is read
    again, and the connections are copied: the orchestrator's initialization."""
    original = ssp_sim.do_step
    state = {"done": False}

    def do_step(component, time, step_size):
        if not state["done"]:
            state["done"] = True
            system = component.parent
            components = find_components(system)
            connections = get_connections(system)
            source = {id(end): start for start, end in connections}
            for c in components:
                for k in c.connectors:
                    if k.kind == "output":
                        k.value = ssp_sim.get_value(c, k.name)
            for c in components:
                if feedthrough(ssp_path, c.source):
                    for k in c.connectors:
                        if k.kind == "input" and id(k) in source:
                            ssp_sim.set_value(c, k.name, source[id(k)].value)
                    for k in c.connectors:
                        if k.kind == "output":
                            k.value = ssp_sim.get_value(c, k.name)
            for start, end in connections:
                end.value = start.value
        original(component, time, step_size)

    monkeypatch.setattr(ssp_sim, "do_step", do_step)


def aligned(result, orchestrator_csv, t0, h, n):
    """(fmpy, orchestrator) tables on the orchestrator's recorded times t_k, 1 <= k <= n:
    fmpy's row k-1 (stamped t_{k-1}, values at t_k) re-stamped t_k."""
    theirs = read_table(orchestrator_csv)
    k = np.rint((theirs.time - t0) / h).astype(int)
    keep = (k >= 1) & (k <= min(n, len(result)))
    k = k[keep]
    stamps = result["time"][k - 1]
    assert np.all(np.abs(stamps - (t0 + (k - 1) * h)) < 1e-9), "fmpy stamps row k-1 with t0 + (k-1)h"
    ours = Table(names=theirs.names, time=theirs.time[keep],
                 data=np.column_stack([result[n][k - 1] for n in theirs.names]), source="fmpy simulate_ssp")
    return ours, Table(names=theirs.names, time=theirs.time[keep], data=theirs.data[keep], source=str(orchestrator_csv))


def test_exported_ssd_validates_against_the_ssp_schemas(paper_ssp, paper):
    ssd = read_ssd(str(paper_ssp), validate=True)
    assert ssd.version == "1.0" and ssd.name == "paper"
    root = ssd_tree(paper_ssp)
    # inline parameter sets: valid SSV
    sets = root.findall(".//ssd:ParameterBinding/ssd:ParameterValues/ssv:ParameterSet", NS)
    assert len(sets) == 9
    for s in sets:
        validate_tree(s, "SystemStructureParameterValues.xsd")

    # one component per instance, the FMUs inside the archive
    instances = paper["instances"]
    comps = ssd.system.elements
    assert [c.name for c in comps] == [i["name"] for i in instances]
    with zipfile.ZipFile(paper_ssp) as z:
        names = set(z.namelist())
    for c, i in zip(comps, instances):
        assert c.type == "application/x-fmu-sharedlibrary"
        assert c.source == f"resources/{i['fmu']}.fmu" and c.source in names
    # every connection, output to input
    conns = {f"{c.startElement}.{c.startConnector} -> {c.endElement}.{c.endConnector}" for c in ssd.system.connections}
    assert conns == set(paper["connections"]) and len(ssd.system.connections) == 230
    kinds = {(c.name, k.name): k.kind for c in comps for k in c.connectors}
    for line in paper["connections"]:
        a, b = (s.strip().split(".", 1) for s in line.split("->"))
        assert kinds[tuple(a)] == "output" and kinds[tuple(b)] == "input"
    # connector types
    for conn in root.iterfind(".//ssd:Component/ssd:Connectors/ssd:Connector", NS):
        assert len(conn) == 1 and conn[0].tag in {f"{{{NS['ssc']}}}{t}" for t in ("Real", "Integer", "Boolean", "String")}
    # start values, as in the scenario (exact: shortest round-trip decimals)
    for c, i in zip(comps, instances):
        got = {p.name: float(p.value) for b in c.parameterBindings for ps in b.parameterValues for p in ps.parameters}
        assert got == {k: float(v) for k, v in i.get("start", {}).items()}, c.name
    # experiment and our annotation
    de = root.find("ssd:DefaultExperiment", NS)
    e = paper["experiment"]
    assert float(de.get("startTime")) == e["start"] and float(de.get("stopTime")) == e["stop"]
    ann = de.find("ssd:Annotations/ssc:Annotation", NS)
    assert ann.get("type") == "org.formation-fmu.cosim"
    cosim = ann[0]
    assert float(cosim.get("stepSize")) == e["step"]
    assert cosim.get("algorithm") == e["algorithm"]
    assert float(cosim.get("recordInterval")) == paper["record"]["interval"]


@pytest.mark.runs(("orchestrator", "paper", "jacobi"))
def test_fmpy_simulate_ssp_matches_orchestrator_jacobi(paper_ssp, paper, runs, monkeypatch):
    e = paper["experiment"]
    t0, h = e["start"], e["step"]
    ssd = read_ssd(str(paper_ssp))
    with_initial_exchange(paper_ssp, monkeypatch)
    result = ssp_sim.simulate_ssp(str(paper_ssp), start_time=t0, stop_time=STOP, step_size=h,
                                  parameter_set=start_parameters(ssd))
    n = round((STOP - t0) / h)
    assert len(result) in (n, n + 1), "one row per step (the accumulated time may add one)"
    ours, theirs = aligned(result, runs.orchestrator("paper", "jacobi") / "results.csv", t0, h, n)
    assert len(ours.time) == n // round(paper["record"]["interval"] / h), "every recorded time up to STOP"
    assert len(ours.names) == 471, "every output of every instance"
    d = first_difference(ours, theirs, atol=ATOL)
    assert d is None, str(d)
    # fmpy's input connectors hold their sources' values (the connections)
    for c in ssd.system.connections[:20]:
        np.testing.assert_array_equal(result[f"{c.startElement}.{c.startConnector}"],
                                      result[f"{c.endElement}.{c.endConnector}"])


@pytest.mark.runs(("orchestrator", "paper", "jacobi"))
def test_fmpy_connectors_start_at_zero(paper_ssp, paper, runs):
    """Without the initial exchange, fmpy's first step sees every input at 0.0: the
    trajectories differ from the first step on (why the comparison above adds it)."""
    e = paper["experiment"]
    t0, h = e["start"], e["step"]
    result = ssp_sim.simulate_ssp(str(paper_ssp), start_time=t0, stop_time=t0 + 10 * h, step_size=h,
                                  parameter_set=start_parameters(read_ssd(str(paper_ssp))))
    ours, theirs = aligned(result, runs.orchestrator("paper", "jacobi") / "results.csv", t0, h, 10)
    assert len(ours.time) == 1  # t0 + 10h
    assert first_difference(ours, theirs, atol=1e-6) is not None
