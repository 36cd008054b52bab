"""Comparison of result tables (CSV with a `time` column first), shared by the tests.

`first_difference(a, b, atol=..., rtol=...)` compares two tables value by value and returns
None when they agree, else a `Difference` naming the first differing variable and time:
the earliest row with a value out of tolerance and, in that row, the first such column
(in the column order of `a`). Two values x, y agree when |x - y| <= atol + rtol * max(|x|, |y|)
(NaN agrees only with NaN). Columns are matched by name; a table with other columns, other
times or another number of rows differs too (reported as such).

    python tests/xcheck.py A.csv B.csv [--atol 1e-9] [--rtol 0]   # exit 1 and a message if they differ
"""
import argparse
import csv
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass
class Table:
    names: list  # column names after `time`
    time: np.ndarray
    data: np.ndarray  # rows x len(names)
    source: str = ""

    def column(self, name):
        return self.data[:, self.names.index(name)]


def read_table(path):
    """Reads a results CSV (orchestrator, fmpy's write_csv or the Python master)."""
    path = Path(path)
    with open(path, newline="") as f:
        header = next(csv.reader(f))
    header = [h.strip().strip('"') for h in header]
    data = np.loadtxt(path, delimiter=",", skiprows=1, dtype=np.float64, ndmin=2)
    if data.shape[1] != len(header):
        raise ValueError(f"{path}: {data.shape[1]} values per row but {len(header)} header columns")
    return Table(names=header[1:], time=data[:, 0].copy(), data=data[:, 1:], source=str(path))


def write_table(table, path):
    """Writes a Table as CSV, values as repr (round-trip exact)."""
    with open(path, "w") as f:
        f.write(",".join(["time"] + table.names) + "\n")
        for t, row in zip(table.time, table.data):
            f.write(",".join(repr(float(x)) for x in (t, *row)) + "\n")


@dataclass
class Difference:
    variable: str  # the column ("time" for a time grid mismatch, "" for a layout mismatch)
    time: float  # time of the row in `a` (nan for a layout mismatch)
    row: int
    a: float
    b: float
    message: str

    def __str__(self):
        return self.message


def _as_table(x):
    return x if isinstance(x, Table) else read_table(x)


def first_difference(a, b, atol=0.0, rtol=0.0, time_rtol=1e-12):
    """None if tables a and b agree within atol/rtol, else the first Difference."""
    a, b = _as_table(a), _as_table(b)
    sa, sb = a.source or "a", b.source or "b"
    if set(a.names) != set(b.names):
        only_a = [n for n in a.names if n not in set(b.names)]
        only_b = [n for n in b.names if n not in set(a.names)]
        return Difference("", float("nan"), -1, float("nan"), float("nan"),
                          f"columns differ: only in {sa}: {only_a[:5]}{'...' if len(only_a) > 5 else ''}; "
                          f"only in {sb}: {only_b[:5]}{'...' if len(only_b) > 5 else ''}")
    n = min(len(a.time), len(b.time))
    tol_t = time_rtol * np.maximum(1.0, np.maximum(np.abs(a.time[:n]), np.abs(b.time[:n])))
    bad_t = np.flatnonzero(~(np.abs(a.time[:n] - b.time[:n]) <= tol_t))
    if bad_t.size:
        r = int(bad_t[0])
        return Difference("time", float(a.time[r]), r, float(a.time[r]), float(b.time[r]),
                          f"time grids differ at row {r}: t = {float(a.time[r])!r} in {sa}, {float(b.time[r])!r} in {sb}")
    if len(a.time) != len(b.time):
        longer, t_extra = (sa, a.time[n]) if len(a.time) > n else (sb, b.time[n])
        return Difference("time", float(t_extra), n, float("nan"), float("nan"),
                          f"row counts differ ({len(a.time)} in {sa}, {len(b.time)} in {sb}): "
                          f"{longer} goes on at t = {float(t_extra)!r}")
    B = b.data[:, [b.names.index(x) for x in a.names]]
    A = a.data
    with np.errstate(invalid="ignore"):
        ok = np.abs(A - B) <= atol + rtol * np.maximum(np.abs(A), np.abs(B))
    ok |= np.isnan(A) & np.isnan(B)
    ok |= (A == B)  # equal infinities
    bad_rows = np.flatnonzero(~ok.all(axis=1))
    if not bad_rows.size:
        return None
    r = int(bad_rows[0])
    c = int(np.flatnonzero(~ok[r])[0])
    x, y = float(A[r, c]), float(B[r, c])
    n_bad = int((~ok).sum())
    return Difference(a.names[c], float(a.time[r]), r, x, y,
                      f"first difference: {a.names[c]} at t = {float(a.time[r])!r} (row {r}): "
                      f"{x!r} in {sa} vs {y!r} in {sb} (|diff| = {abs(x - y):.3g}, atol = {atol:g}, "
                      f"rtol = {rtol:g}); {n_bad} values differ in all")


def assert_same(a, b, atol=0.0, rtol=0.0):
    d = first_difference(a, b, atol=atol, rtol=rtol)
    assert d is None, str(d)


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("a")
    p.add_argument("b")
    p.add_argument("--atol", type=float, default=0.0)
    p.add_argument("--rtol", type=float, default=0.0)
    args = p.parse_args()
    d = first_difference(args.a, args.b, atol=args.atol, rtol=args.rtol)
    print(d or "the tables agree")
    sys.exit(1 if d else 0)
