"""fmpy.simulate_fmu and `orchestrator simulate` on one FMU with the same input table, start
values and step give the same CSV (1e-12 relative; in practice bit for bit).

Conventions that make the two comparable (tests/README.md explains them):
* a dyadic time grid, t0 = 2^-7 s and h = 2^-10 s: fmpy passes doStep the step
  t_{k+1} - t_k computed from t_k = t0 + k*h, the orchestrator passes h itself; on a dyadic
  grid the two are the same number (with h = 1e-3 they differ in the last bits and the
  high-gain outputs drift apart by ~1e-12 relative within 10 steps);
* the inputs are piecewise constant and change only at communication points; a change at
  t_b is written as two samples one step apart, (t_{b-1}, old) and (t_b, new), so that every
  communication point is either a sample time or lies between two equal values, and no
  time is repeated: linear interpolation and sample-and-hold give the same values there;
* the row of t_k holds the outputs read after the step that ended at t_k (fmpy's recorder).
`test_step_written_as_repeated_time` also checks fmpy's own way of writing a step, a repeated
time t_b: fmpy's simulate_fmu applies the value *after* the discontinuity at t_b
(Input.apply(t_b, after_event=True)) to the step [t_b, t_b + h).
"""
import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.util import write_csv

from conftest import sh
from xcheck import first_difference

T0 = 2.0 ** -7
H = 2.0 ** -10
N = 1024  # steps: t_N = T0 + 1 s
SWITCHES = [100, 333, 600, 601, 900]  # steps k at which the inputs change

START_VALUES = {
    "uav": {"x0": 0.5, "z0": 0.25, "k_s_x": 4.0, "omega_att": 30.0, "reference": "leader"},
    "ugv": {"heading0": 0.3, "torque_max": 0.08, "h_radius": 1.5, "reference": "observer_naive"},
    "network": {"seed": 3, "fault1_start": 0.25, "fault1_end": 0.75, "fault2_start": 0.5,
                "fault2_end": 0.9, "fault2_amplitude": 0.3, "leader_t0": 0.4},
}


def grid(k):
    return T0 + k * H


def levels(model, inputs):
    """One random value per input and constant segment (deterministic)."""
    rng = np.random.default_rng({"uav": 1, "ugv": 2, "network": 3}[model])
    # small enough that the UAV and the UGV (2.5 m/s^2) can follow the observer they drive
    scale = np.array([2.0 if "zeta_p" in n else 0.5 if n.startswith("leader_p") else
                      0.1 if n.startswith(("leader", "a")) else 0.02 for n in inputs])
    return rng.normal(size=(len(SWITCHES) + 1, len(inputs))) * scale


def table_rows(lv, repeated_time=False):
    rows = [(grid(0), *lv[0])]
    for j, k in enumerate(SWITCHES):
        before = grid(k) if repeated_time else grid(k - 1)
        rows += [(before, *lv[j]), (grid(k), *lv[j + 1])]
    rows.append((grid(N), *lv[-1]))
    return rows


def write_input_csv(path, names, rows):
    with open(path, "w") as f:
        f.write(",".join(["time"] + names) + "\n")
        for r in rows:
            f.write(",".join(repr(float(x)) for x in r) + "\n")


def simulate_both(orchestrator, fmu, model, tmp_path, repeated_time=False):
    md = read_model_description(str(fmu))
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    rows = table_rows(levels(model, inputs), repeated_time)
    write_input_csv(tmp_path / "input.csv", inputs, rows)
    signals = np.array(rows, dtype=[("time", np.float64)] + [(n, np.float64) for n in inputs])
    sv = START_VALUES[model]

    r = simulate_fmu(str(fmu), fmi_type="CoSimulation", start_time=T0, stop_time=grid(N), output_interval=H,
                     start_values=sv, input=signals, output=outputs)
    write_csv(tmp_path / "fmpy.csv", r)
    sh([orchestrator, "simulate", fmu, "--start-time", repr(T0), "--stop", repr(grid(N)), "--step", repr(H),
        "--input", tmp_path / "input.csv", "--out", tmp_path / "orchestrator.csv", "--quiet",
        "--start-values", *[f"{k}={v}" for k, v in sv.items()]])
    return tmp_path / "fmpy.csv", tmp_path / "orchestrator.csv"


@pytest.mark.parametrize("model", ["uav", "ugv", "network"])
def test_simulate_matches_fmpy(orchestrator, fmus, model, tmp_path):
    a, b = simulate_both(orchestrator, fmus[model], model, tmp_path)
    d = first_difference(a, b, rtol=1e-12)
    assert d is None, str(d)


def test_step_written_as_repeated_time(orchestrator, fmus, tmp_path):
    """A step written fmpy's way, (t_b, old), (t_b, new): fmpy applies `new` from t_b on."""
    a, b = simulate_both(orchestrator, fmus["uav"], "uav", tmp_path, repeated_time=True)
    d = first_difference(a, b, rtol=1e-12)
    assert d is None, (f"{d}\n(the first switch is at t = {grid(SWITCHES[0])!r}; fmpy applies the value after a "
                       "repeated time to the step that starts there)")
