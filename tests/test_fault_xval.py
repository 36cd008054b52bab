"""The fault scenarios cross-validated with fmpy: scenarios/link-loss.toml (a21 lost on
[10, 15) s, b5 on [20, 25) s) and scenarios/harsh.toml (every link delayed, noisy and
dropping on [10, 30) s, uav3 at half effectiveness on [15, 25) s).

* The Python master (tests/fmpy_master.py on fmpy's FMU2Slave) reproduces `orchestrator
  run` to 1e-9 absolute at every recorded time and output, Gauss-Seidel, under the paper's
  law and (link-loss) the constant-gain baseline (`law = 1` on every agent), and both
  scenarios with Jacobi too (harsh: every fault kind with state, delay history, held
  dropouts, noise draws and the actuator window, under the other master algorithm). The runs stop
  1 s after the last window ends (26.001 s and 31.001 s instead of 40 s), so that every
  fault window, every onset and every recovery is inside them, at about half the time.
  The certified law's scenarios (scenarios/link-loss-law2.toml, harsh-law2.toml: law = 2,
  the network's certified bound) are reproduced the same way, under both algorithms.
* fmpy's SSP master (`fmpy.ssp.simulation.simulate_ssp`) runs the SSP export of each
  scenario (`orchestrator export-ssp`: the network FMU carries the fault schedule) and
  matches the orchestrator's Jacobi run to 1e-9, with the initial exchange of
  tests/test_ssp.py and one more wrapper of its `do_step`: fmpy accumulates its time
  (time += h) where the orchestrator computes t0 + k*h, and the FMUs seeing communication
  points an ulp apart is, as tests/test_ssp.py measured, all that separates the two; over
  10 s of the paper's dynamics it reaches 1.1e-9 in a UAV torque (measured), and after an
  observer has lost its prescribed performance (link-loss at 15 s) any difference grows by
  ~1e9. The wrapper passes fmpy's time rounded to the grid, t0 + round((t - t0)/h)*h. These
  runs stop at 15.501 s, fmpy's SSP master being the slowest part: link-loss's whole first
  window, a21's return and the first 0.5 s of the observers' divergence; harsh's first 5.5 s
  of network faults and the first 0.5 s of uav3's actuator fault.
"""
import json
import re
import tomllib

import pytest

import fmpy.ssp.simulation as ssp_sim
from fmpy.ssp.ssd import read_ssd

from conftest import ROOT, sh
from test_ssp import aligned, start_parameters, with_initial_exchange
from xcheck import first_difference, read_table

import fmpy_master

ATOL = 1e-9
SCENARIO = {"link-loss": ROOT / "scenarios" / "link-loss.toml", "harsh": ROOT / "scenarios" / "harsh.toml",
            "link-loss-law2": ROOT / "scenarios" / "link-loss-law2.toml",
            "harsh-law2": ROOT / "scenarios" / "harsh-law2.toml"}
STOP = {"link-loss": 26.001, "harsh": 31.001, "link-loss-law2": 26.001, "harsh-law2": 31.001}
SSP_STOP = {"link-loss": 15.501, "harsh": 15.501}
AGENTS = ["uav1", "uav2", "uav3", "uav4", "uav5", "ugv6", "ugv7", "ugv8", "ugv9"]


def variant(name, tmp, stop, law=0, algorithm="gauss-seidel"):
    """The scenario file with another stop time, algorithm and law (every agent's `start`
    table gets `law`), as the Python master reads it; the orchestrator gets the same through
    --stop, --algorithm and --set."""
    text = SCENARIO[name].read_text()
    text, n = re.subn(r"(?m)^stop = .*$", f"stop = {stop!r}", text, count=1)
    assert n == 1
    text, n = re.subn(r'(?m)^algorithm = ".*"$', f'algorithm = "{algorithm}"', text, count=1)
    assert n == 1
    if law:
        text, n = re.subn(r"(?m)^start = \{ ", f"start = {{ law = {law}, ", text)
        assert n == len(AGENTS)
    path = tmp / f"{name}-law{law}-{algorithm}.toml"
    path.write_text(text)
    return path


def orchestrator_run(orchestrator, name, out, stop, law=0, algorithm="gauss-seidel"):
    sets = [a for agent in AGENTS for a in ("--set", f"{agent}.law={law}")] if law else []
    sh([orchestrator, "run", SCENARIO[name], "--out", out, "--stop", stop, "--algorithm", algorithm,
        "--no-plots", "--quiet", *sets])
    return out


@pytest.fixture(scope="module")
def fault_fmus(orchestrator, tmp_path_factory):
    """The FMUs of each scenario (its [network] packed into network.fmu)."""
    dirs = {}
    for name, path in SCENARIO.items():
        d = tmp_path_factory.mktemp(f"fmus-{name}")
        sh([orchestrator, "pack", "--scenario", path, "--out", d])
        dirs[name] = d
    return dirs


@pytest.mark.parametrize("name, law, algorithm",
                         [("link-loss", 0, "gauss-seidel"), ("link-loss", 1, "gauss-seidel"),
                          ("link-loss", 0, "jacobi"), ("harsh", 0, "gauss-seidel"), ("harsh", 0, "jacobi"),
                          ("link-loss-law2", 0, "gauss-seidel"), ("link-loss-law2", 0, "jacobi"),
                          ("harsh-law2", 0, "gauss-seidel"), ("harsh-law2", 0, "jacobi")],
                         ids=["link-loss-paper-law", "link-loss-baseline", "link-loss-paper-law-jacobi",
                              "harsh-paper-law", "harsh-paper-law-jacobi", "link-loss-certified-law",
                              "link-loss-certified-law-jacobi", "harsh-certified-law", "harsh-certified-law-jacobi"])
def test_python_master_matches_orchestrator_on_the_fault_scenarios(orchestrator, fault_fmus, tmp_path, name, law,
                                                                   algorithm):
    stop = STOP[name]
    out = orchestrator_run(orchestrator, name, tmp_path / "orchestrator", stop, law, algorithm)
    py = tmp_path / "python.csv"
    fmpy_master.run(variant(name, tmp_path, stop, law, algorithm), fault_fmus[name], py)
    ours, theirs = read_table(py), read_table(out / "results.csv")
    assert ours.names == theirs.names
    assert abs(ours.time[-1] - stop) < 1e-9 and len(ours.time) == len(theirs.time)
    d = first_difference(ours, theirs, atol=ATOL)
    assert d is None, str(d)
    # The faults acted inside the compared span: a21 is 0 exactly on [10, 15) (link-loss);
    # every window has its metrics (harsh: its dropouts hold values rather than zero weights).
    if name.startswith("link-loss"):
        w = theirs.column("network.w_1_2")
        inside = (theirs.time >= 10.0 - 1e-9) & (theirs.time < 15.0 - 1e-9)
        assert (w[inside] == 0.0).all() and (w[~inside] == 1.0).all()
    metrics = json.loads((out / "metrics.json").read_text())
    windows = [(f["source"], f["start_s"], f["end_s"]) for f in metrics["fault_metrics"]]
    want = {"link-loss": [("network", 10.0, 15.0), ("network", 20.0, 25.0)],
            "harsh": [("network", 10.0, 30.0), ("actuator", 15.0, 25.0)]}[name.removesuffix("-law2")]
    assert windows == want
    assert all(f["formation_peak_in_m"] is not None for f in metrics["fault_metrics"])
    if name.endswith("-law2"):
        # The certified law ran: the network's bounds are columns, and they were computed.
        assert "network.a2_zeta_bound_x" in theirs.names
        assert metrics["certified_bound_violations"] is not None


@pytest.mark.parametrize("name", ["link-loss", "harsh"])
def test_fmpy_simulate_ssp_matches_orchestrator_jacobi_on_the_fault_scenarios(orchestrator, tmp_path, monkeypatch, name):
    ssp = tmp_path / f"{name}.ssp"
    sh([orchestrator, "export-ssp", SCENARIO[name], "--out", ssp, "--quiet"])
    stop = SSP_STOP[name]
    out = orchestrator_run(orchestrator, name, tmp_path / "orchestrator", stop, algorithm="jacobi")
    sc = tomllib.loads(SCENARIO[name].read_text())
    t0, h = sc["experiment"]["start"], sc["experiment"]["step"]
    ssd = read_ssd(str(ssp))
    with_initial_exchange(ssp, monkeypatch)
    exchange_then_step = ssp_sim.do_step

    def do_step_on_the_grid(component, time, step_size):
        exchange_then_step(component, t0 + round((time - t0) / h) * h, step_size)

    monkeypatch.setattr(ssp_sim, "do_step", do_step_on_the_grid)
    result = ssp_sim.simulate_ssp(str(ssp), start_time=t0, stop_time=stop, step_size=h,
                                  parameter_set=start_parameters(ssd))
    n = round((stop - t0) / h)
    ours, theirs = aligned(result, out / "results.csv", t0, h, n)
    assert len(ours.time) == n // round(sc["record"]["interval"] / h), "every recorded time up to the stop"
    d = first_difference(ours, theirs, atol=ATOL)
    assert d is None, str(d)
    if name == "link-loss":
        # fmpy's network FMU lost a21 on [10, 15) and restored it
        w, t = ours.column("network.w_1_2"), ours.time
        inside = (t >= 10.0 - 1e-9) & (t < 15.0 - 1e-9)
        assert (w[inside] == 0.0).all() and (w[~inside] == 1.0).all() and (~inside & (t > 15)).any()
