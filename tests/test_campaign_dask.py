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

# Twelve cases of the paper scenario (about 0.5 s each on this machine): long enough that a
# kill or an interrupt lands while cases run, short enough for a test.
CAMPAIGN = """\
base = "builtin:paper"

[experiment]
stop = 20.0

[design]
kind = "factorial"

[[factor]]
name = "seed"
network = "seed"
levels = [1, 2]

[[factor]]
name = "varsigma1"
start = "u*.varsigma1"
levels = [0.005, 0.01, 0.02]

[[factor]]
name = "k1"
start = "u*.k1"
levels = [1.0, 2.0]
"""
CASES = 12
OUTPUTS = ("campaign.csv", "summary.md", "summary.html")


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
        while len(self.alive_workers()) < n:
            self.start_worker(f"w{len(self.workers) + 1}")
        from distributed import Client
        deadline = time.monotonic() + timeout
        with Client(self.address, timeout="20s") as c:
            # The scheduler's count: a killed worker is dropped at once (its connection
            # closes), a new one once it has registered.
            while len(c.nthreads()) != n:
                assert time.monotonic() < deadline, f"the scheduler does not have {n} workers: " + \
                    "".join(self.log(name) for name in self.alive_workers())
                time.sleep(0.2)

    def stop(self):
        # Workers first, then the scheduler: a worker closing gracefully talks to it.
        leaders = {p.pid: p for p in [self.scheduler, *self.workers.values()]}
        workers = [g for g in self.groups if g != self.scheduler.pid]
        self._stop_groups(workers, leaders)
        self._stop_groups([self.scheduler.pid], leaders)
        for p in leaders.values():
            p.wait(timeout=10)

    @staticmethod
    def _stop_groups(groups, leaders):
        for pgid in groups:
            try:
                os.killpg(pgid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        # The group leaders are our children: reaped here, or a zombie keeps its group alive.
        deadline = time.monotonic() + 20
        for pgid in groups:
            while group_alive(pgid, leaders.get(pgid)) and time.monotonic() < deadline:
                time.sleep(0.05)
            if group_alive(pgid, leaders.get(pgid)):
                os.killpg(pgid, signal.SIGKILL)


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


# ----------------------------------------------------------------------------------------
# The real orchestrator: the driver's output is the local command's, byte for byte

@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """(campaign file, DIR, the local command's output files' bytes). Every run of the module
    writes to the same DIR: the summary names it (each worst case's rerun command)."""
    folder = tmp_path_factory.mktemp("campaign")
    path = folder / "small.toml"
    path.write_text(CAMPAIGN)
    out = folder / "out"
    return path, out


@pytest.fixture(scope="module")
def local_bytes(orchestrator, campaign):
    path, out = campaign
    sh([orchestrator, "campaign", path, "--out", out, "--jobs", "2", "--quiet"], timeout=300)
    assert len(rows(out)) == CASES
    result = outputs(out)
    assert any(name.startswith("figures/") for name in result), "the local command drew no figure"
    shutil.rmtree(out)
    return result


@pytest.fixture
def fresh_out(campaign):
    path, out = campaign
    shutil.rmtree(out, ignore_errors=True)
    return path, out


def outputs(out):
    """campaign.csv, the summary and its figures: {relative path: bytes}."""
    files = {name: (out / name).read_bytes() for name in OUTPUTS}
    files.update({f"figures/{p.name}": p.read_bytes() for p in sorted((out / "figures").glob("*"))})
    return files


def assert_same_bytes(out, local_bytes):
    got = outputs(out)
    assert sorted(got) == sorted(local_bytes), "not the local command's set of files"
    for name, data in local_bytes.items():
        assert got[name] == data, f"{name} differs from the local command's"


def children(pid):
    """Pids of the live processes whose parent is pid (from /proc: no procps needed)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            found.append(int(stat.parent.name))
    return found


def serve_children(cluster):
    """The serve processes the live workers have started."""
    return [kid for proc in cluster.alive_workers().values() for kid in children(proc.pid)]


def test_driver_on_a_scheduler_writes_the_local_commands_bytes(cluster, orchestrator, fresh_out, local_bytes):
    path, out = fresh_out
    cluster.ensure_workers(2)
    code, stdout, err = finish(driver([path, "--scheduler", cluster.address, "--out", out,
                                       "--orchestrator", orchestrator]))
    assert code == 0, err
    assert f"{CASES} cases, {CASES} to run" in err
    assert_same_bytes(out, local_bytes)
    assert not serve_children(cluster), "the workers kept their serve processes after the campaign"


def test_driver_on_a_local_cluster_writes_the_local_commands_bytes(orchestrator, fresh_out, local_bytes):
    path, out = fresh_out
    code, _, err = finish(driver([path, "--workers", "2", "--out", out, "--orchestrator", orchestrator]))
    assert code == 0, err
    assert_same_bytes(out, local_bytes)


def test_a_worker_killed_mid_campaign_loses_nothing_and_counts_nothing_twice(cluster, orchestrator, fresh_out,
                                                                             local_bytes):
    path, out = fresh_out
    cluster.ensure_workers(2)
    proc = driver([path, "--scheduler", cluster.address, "--out", out, "--orchestrator", orchestrator])
    wait_for_rows(out, 3, proc)
    busy = {n: p for n, p in cluster.alive_workers().items() if children(p.pid)}
    assert busy, "no worker was running a case"
    name, victim = sorted(busy.items())[0]
    victim.send_signal(signal.SIGKILL)
    victim.wait(timeout=10)
    done_at_kill = len(rows(out))
    code, _, err = finish(proc)
    assert done_at_kill < CASES, "the campaign had ended before the kill: the test proves nothing"
    assert code == 0, err
    assert rows(out) == sorted(rows(out)) and len(rows(out)) == CASES
    assert_same_bytes(out, local_bytes)
    cluster.ensure_workers(2)


def test_an_interrupted_client_resumes_to_the_same_bytes(cluster, orchestrator, fresh_out, local_bytes):
    path, out = fresh_out
    cluster.ensure_workers(2)
    args = [path, "--scheduler", cluster.address, "--out", out, "--orchestrator", orchestrator]
    proc = driver(args)
    wait_for_rows(out, 3, proc)
    proc.send_signal(signal.SIGINT)
    code, _, err = finish(proc, timeout=60)
    assert code == 128 + signal.SIGINT, err
    assert "interrupted:" in err and "--resume" in err, err
    kept = len(rows(out))
    assert kept < CASES, "the campaign had ended before the interrupt: the test proves nothing"
    assert not (out / "campaign.csv").exists(), "an interrupted campaign wrote campaign.csv"
    assert not serve_children(cluster), "the interrupted campaign left serve processes on the workers"
    code, _, err = finish(driver(args + ["--resume"]))
    assert code == 0, err
    assert f"{CASES} cases, {CASES - kept} to run" in err, err
    assert_same_bytes(out, local_bytes)


BAD_CAMPAIGNS = {
    "unknown field": 'base = "builtin:paper"\n[design]\nkind = "factorial"\ncolour = 3\n',
    "no such variable": 'base = "builtin:paper"\n[design]\nkind = "factorial"\n[[factor]]\nname = "x"\n'
                        'start = "u*.nosuchvar"\nlevels = [1]\n',
    "TOML syntax": 'base = "builtin:paper"\n[design\n',
    "no file": None,
}


@pytest.mark.parametrize("kind", sorted(BAD_CAMPAIGNS))
def test_a_bad_campaign_file_exits_2_with_the_orchestrators_message(orchestrator, tmp_path, kind):
    path = tmp_path / "bad.toml"
    if BAD_CAMPAIGNS[kind] is not None:
        path.write_text(BAD_CAMPAIGNS[kind])
    expected = subprocess.run([orchestrator, "campaign", path.name, "--list", "--json"], cwd=tmp_path,
                              capture_output=True, text=True)
    assert expected.returncode == 2 and expected.stderr.strip()
    out = tmp_path / "out"
    # No scheduler runs at this address: the file is rejected before any connection.
    code, stdout, err = finish(driver([path.name, "--scheduler", f"tcp://127.0.0.1:{free_port()}", "--out", out,
                                       "--orchestrator", orchestrator], cwd=tmp_path), timeout=60)
    assert code == 2, err
    assert err.strip() == expected.stderr.strip()
    assert not out.exists(), "a rejected campaign created its output folder"


def test_an_output_folder_that_cannot_be_written_exits_2_before_anything_runs(orchestrator, campaign, tmp_path):
    path, _ = campaign
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    code, _, err = finish(driver([path, "--scheduler", f"tcp://127.0.0.1:{free_port()}", "--out", blocker / "out",
                                  "--orchestrator", orchestrator]), timeout=60)
    assert code == 2, err
    assert f"the output folder {blocker / 'out'} cannot be created" in err and "--out" in err, err


@pytest.mark.parametrize("missing", ["orchestrator", "campaign", "out"])
def test_a_worker_that_does_not_see_the_clients_paths_refuses_the_campaign(orchestrator, campaign, tmp_path, missing):
    """The plugin's check on each worker: without it, a worker that does not share DIR would
    write rows that the client never sees."""
    sys.path.insert(0, str(ROOT / "python"))
    try:
        from formation_campaign.driver import shipped_worker_module
    finally:
        sys.path.pop(0)
    path, _ = campaign
    paths = {"orchestrator": str(orchestrator), "campaign": str(path), "out": str(tmp_path)}
    paths[missing] = str(tmp_path / "not-here")
    module = shipped_worker_module()
    plugin = module.CampaignPlugin("p", [paths["orchestrator"], "-q", "campaign", paths["campaign"], "--out",
                                         paths["out"], "--serve"], None, paths["campaign"], paths["out"])
    worker = type("Worker", (), {"address": "tcp://127.0.0.1:1"})()
    with pytest.raises(FileNotFoundError, match="not-here does not exist.*(same path|--orchestrator)"):
        plugin.setup(worker)


def test_a_worker_that_does_not_share_the_output_folder_stops_the_campaign_with_exit_2(tmp_path):
    """A worker in a mount namespace of its own, where DIR is hidden under an empty tmpfs:
    the campaign stops before any case (rows written there would never reach the client)."""
    if shutil.which("unshare") is None or subprocess.run(["unshare", "-m", "true"],
                                                          capture_output=True).returncode != 0:
        pytest.skip("no mount namespace can be made here (unshare -m needs root and util-linux)")
    shared = tmp_path / "shared"
    shared.mkdir()
    c = Cluster(tmp_path)
    try:
        c.workers["private"] = c._start("private", [
            "unshare", "-m", "sh", "-c", f'mount -t tmpfs none "{shared}" && exec "{DASK}" worker {c.address} '
            "--nthreads 1 --no-nanny --no-dashboard --host 127.0.0.1"])
        c.ensure_workers(1)
        campaign = fake_campaign(tmp_path, cases=4)
        code, _, err = finish(driver([campaign, "--scheduler", c.address, "--out", shared / "out",
                                      "--orchestrator", FAKE]), timeout=120)
    finally:
        c.stop()
    assert code == 2, err
    assert f"the output folder {shared / 'out'} does not exist; it must be on a file system shared" in err, err
    assert not list((shared / "out" / "cases").glob("*/row.json"))
    assert not [g for g in c.groups if group_alive(g)]
