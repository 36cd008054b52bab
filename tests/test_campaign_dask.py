"""Campaigns on Dask (python/formation_campaign) against a real `dask scheduler` and two
`dask worker` processes (one thread each) on 127.0.0.1, started and stopped here.

The driver's campaign.csv and summary.md must be the local command's byte for byte: on a
plain run, with a worker killed (SIGKILL) mid-campaign, and with the client interrupted
(SIGINT) and resumed. A bad campaign file is the orchestrator's input error (exit 2).
A stand-in orchestrator (campaign_fake_orchestrator.py, same stdin/stdout contract) covers
what the real one cannot be made to do on purpose: a serve process that dies.

The workers run in a folder of their own without this package on their path: the driver
ships its worker code by value, so a cluster needs dask and distributed only.
"""
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import ROOT, sh

PYTHON = sys.executable
DASK = Path(PYTHON).with_name("dask")
FAKE = ROOT / "tests" / "campaign_fake_orchestrator.py"
DRIVER_ENV = {**os.environ, "PYTHONPATH": str(ROOT / "python")}

# Twelve cases of the paper scenario, short enough for a test and long enough (about 0.3 s
# each) that a kill or an interrupt lands while cases are running.
CAMPAIGN = """\
[campaign]
name = "dask-test"
scenario = "paper"

[experiment]
stop = 15.0

[[factors]]
name = "seed"
field = "network.seed"
values = [1, 2, 3]

[[factors]]
name = "amplitude"
field = "network.faults.amplitude"
values = [0.3, 0.6, 0.9, 1.2]
"""


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """A scheduler and its workers, each in a process group of its own so that teardown also
    reaches the serve processes a worker started (and those a killed worker left behind)."""

    def __init__(self, workdir: Path):
        self.workdir = workdir
        self.port = free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.groups = []
        self.workers = {}
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        self.env = env
        self.scheduler = self._start("scheduler", [DASK, "scheduler", "--host", "127.0.0.1", "--port",
                                                   str(self.port), "--no-dashboard"])
        self._wait_listening()

    def _start(self, name, argv):
        log = open(self.workdir / f"{name}.log", "ab")
        proc = subprocess.Popen([str(a) for a in argv], cwd=self.workdir, env=self.env, stdin=subprocess.DEVNULL,
                                stdout=log, stderr=log, start_new_session=True)
        log.close()
        self.groups.append(proc.pid)
        return proc

    def _wait_listening(self, timeout=60):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            assert self.scheduler.poll() is None, f"dask scheduler exited: {self.log('scheduler')}"
            try:
                socket.create_connection(("127.0.0.1", self.port), timeout=1).close()
                return
            except OSError:
                time.sleep(0.2)
        raise AssertionError(f"the scheduler did not listen on {self.port}: {self.log('scheduler')}")

    def log(self, name):
        return (self.workdir / f"{name}.log").read_text(errors="replace")[-3000:]

    def start_worker(self, name):
        self.workers[name] = self._start(name, [DASK, "worker", self.address, "--nthreads", "1", "--no-nanny",
                                                "--no-dashboard", "--host", "127.0.0.1", "--name", name])

    def alive_workers(self):
        return {n: p for n, p in self.workers.items() if p.poll() is None}

    def ensure_workers(self, n=2, timeout=60):
        """n live workers, all registered with the scheduler."""
        i = 0
        while len(self.alive_workers()) < n:
            i += 1
            name = f"w{len(self.workers) + i}"
            if name not in self.workers:
                self.start_worker(name)
        names = sorted(self.alive_workers())
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if all(f"Registered to:" in self.log(name) for name in names):
                from distributed import Client
                with Client(self.address, timeout="20s") as c:
                    c.wait_for_workers(n, timeout=timeout)
                    if len(c.nthreads()) == n:
                        return
            time.sleep(0.2)
        raise AssertionError(f"workers {names} did not register: " + "".join(self.log(n) for n in names))

    def stop(self):
        for pgid in reversed(self.groups):
            try:
                os.killpg(pgid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        # The group leaders are our children: reaped here, or a zombie keeps its group alive.
        leaders = {p.pid: p for p in [self.scheduler, *self.workers.values()]}
        deadline = time.monotonic() + 20
        for pgid in self.groups:
            while group_alive(pgid, leaders.get(pgid)) and time.monotonic() < deadline:
                time.sleep(0.05)
            if group_alive(pgid, leaders.get(pgid)):
                os.killpg(pgid, signal.SIGKILL)
        for p in leaders.values():
            p.wait(timeout=10)


def group_alive(pgid, leader=None):
    if leader is not None:
        leader.poll()
    try:
        os.killpg(pgid, 0)
        return True
    except ProcessLookupError:
        return False


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    c = Cluster(tmp_path_factory.mktemp("dask"))
    try:
        c.ensure_workers(2)
        yield c
    finally:
        c.stop()
    leaked = [pgid for pgid in c.groups if group_alive(pgid)]
    assert not leaked, f"process groups still alive after teardown: {leaked}"


def driver(args, **kw):
    return subprocess.Popen([PYTHON, "-m", "formation_campaign", *map(str, args)], cwd=kw.pop("cwd", ROOT),
                            env=DRIVER_ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def finish(proc, timeout=180):
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        raise AssertionError(f"the driver did not finish in {timeout} s:\n{out[-3000:]}\n{err[-3000:]}")
    return proc.returncode, out, err


def rows(out: Path):
    return sorted(p.parent.name for p in (out / "cases").glob("*/row.json"))


def wait_for_rows(out: Path, n: int, proc, timeout=120):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, f"the driver exited early: {finish(proc)}"
        if len(rows(out)) >= n:
            return
        time.sleep(0.05)
    raise AssertionError(f"fewer than {n} rows after {timeout} s")


# ----------------------------------------------------------------------------------------
# Plumbing, with the stand-in orchestrator

def fake_campaign(tmp_path, **fields):
    text = "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in fields.items())
    path = tmp_path / "fake.toml"
    path.write_text(text)
    return path


def test_a_serve_process_that_dies_is_restarted_and_its_case_rerun(cluster, tmp_path):
    campaign = fake_campaign(tmp_path, cases=8, seconds=0.05, die_on="c00002")
    out = tmp_path / "out"
    code, _, err = finish(driver([campaign, "--scheduler", cluster.address, "--out", out, "--orchestrator", FAKE]))
    assert code == 0, err
    assert (out / "died-c00002").exists(), "the serve process was not told to die: the test proves nothing"
    assert rows(out) == [f"c{i:05d}" for i in range(8)]
    assert (out / "campaign.csv").read_text().count("\n") == 8


def test_a_case_that_kills_every_serve_process_is_reported_and_the_others_complete(cluster, tmp_path):
    campaign = fake_campaign(tmp_path, cases=6, die_always="c00004")
    out = tmp_path / "out"
    code, _, err = finish(driver([campaign, "--scheduler", cluster.address, "--out", out, "--orchestrator", FAKE]))
    assert code == 1, err
    assert rows(out) == ["c00000", "c00001", "c00002", "c00003", "c00005"]
    assert "1 cases have no row" in err and "c00004" in err and "dying on c00004, as always" in err, err
