"""The comparison catches a wrong result: a value perturbed in a copy of results.csv, or one
connection delayed by one step, is reported as the first differing variable and time."""
import numpy as np
import pytest

from xcheck import Table, first_difference, read_table, write_table

ATOL = 1e-9
PAPER_GS = [("orchestrator", "paper", "gauss-seidel"), ("python", "paper", "gauss-seidel")]


def perturb_cell(src, dst, variable, time, delta):
    """Copies the CSV src to dst with one cell changed by delta, as text; returns the row's time."""
    lines = src.read_text().splitlines(keepends=True)
    col = lines[0].rstrip("\n").split(",").index(variable)
    times = np.array([float(l.split(",", 1)[0]) for l in lines[1:]])
    r = int(np.argmin(np.abs(times - time)))
    cells = lines[r + 1].rstrip("\n").split(",")
    cells[col] = repr(float(cells[col]) + delta)
    lines[r + 1] = ",".join(cells) + "\n"
    dst.write_text("".join(lines))
    return times[r]


@pytest.mark.runs(*PAPER_GS)
@pytest.mark.parametrize("variable, time, delta", [
    ("uav3.pos_y", 12.34, 1e-8),          # just above the tolerance
    ("network.a7_lt_w_x", 0.001, -2e-9),  # the first row
    ("ugv9.T2", 40.0, 1.0),               # the last row
])
def test_perturbed_value_is_reported(runs, tmp_path, variable, time, delta):
    results = runs.orchestrator("paper", "gauss-seidel") / "results.csv"
    t = perturb_cell(results, tmp_path / "results.csv", variable, time, delta)
    d = first_difference(results, tmp_path / "results.csv", atol=ATOL)
    assert d is not None and (d.variable, d.time) == (variable, t), str(d)
    # the cross-validation against the Python master fails the same way
    d = first_difference(runs.python("paper", "gauss-seidel"), tmp_path / "results.csv", atol=ATOL)
    assert d is not None and (d.variable, d.time) == (variable, t), str(d)


@pytest.mark.runs(*PAPER_GS)
def test_one_step_shift_of_a_connection_is_reported(runs, tmp_path):
    """A master that delivers uav2.zeta_p_x (to network.a2_zeta_p_x) one recorded step late from t = 10 s on."""
    results = runs.orchestrator("paper", "gauss-seidel") / "results.csv"
    good = read_table(results)
    c, start = good.names.index("uav2.zeta_p_x"), int(np.searchsorted(good.time, 10.0))
    data = good.data.copy()
    data[start + 1:, c] = good.data[start:-1, c]
    write_table(Table(good.names, good.time, data), tmp_path / "shifted.csv")
    d = first_difference(runs.python("paper", "gauss-seidel"), tmp_path / "shifted.csv", atol=ATOL)
    first = start + 1 + int(np.flatnonzero(np.abs(np.diff(good.data[start:, c])) > ATOL)[0])
    assert d is not None and (d.variable, d.time) == ("uav2.zeta_p_x", good.time[first]), str(d)


def table(names, rows):
    rows = np.array(rows, dtype=float)
    return Table(list(names), rows[:, 0], rows[:, 1:])


def test_earliest_row_wins_then_column_order():
    a = table(["x", "y"], [[0, 1, 1], [1, 1, 1], [2, 1, 1]])
    b = table(["y", "x"], [[0, 1, 1], [1, 5, 1], [2, 1, 9]])  # y differs at t=1, x at t=2
    d = first_difference(a, b)
    assert (d.variable, d.time, d.a, d.b) == ("y", 1.0, 1.0, 5.0)
    b = table(["y", "x"], [[0, 1, 1], [1, 5, 7], [2, 1, 9]])  # both differ at t=1: x comes first in a
    assert first_difference(a, b).variable == "x"


def test_tolerances_and_nan():
    a = table(["x"], [[0, 1.0], [1, np.nan], [2, np.inf]])
    assert first_difference(a, table(["x"], [[0, 1.0 + 1e-9], [1, np.nan], [2, np.inf]]), atol=1.5e-9) is None
    assert first_difference(a, table(["x"], [[0, 1.0 + 1e-9], [1, np.nan], [2, np.inf]]), atol=0.5e-9).time == 0
    assert first_difference(a, table(["x"], [[0, 1.0], [1, 0.0], [2, np.inf]]), atol=1).time == 1
    assert first_difference(a, table(["x"], [[0, 1.0 + 1e-12], [1, np.nan], [2, np.inf]]), rtol=2e-12) is None


def test_layout_differences():
    a = table(["x", "y"], [[0, 1, 2], [1, 1, 2]])
    assert "columns differ" in str(first_difference(a, table(["x", "z"], [[0, 1, 2], [1, 1, 2]])))
    d = first_difference(a, table(["x", "y"], [[0, 1, 2]]))
    assert d.variable == "time" and "row counts differ" in str(d)
    d = first_difference(a, table(["x", "y"], [[0, 1, 2], [1.5, 1, 2]]))
    assert (d.variable, d.time) == ("time", 1.0)
