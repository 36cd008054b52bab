"""The worker side of a campaign on Dask: one long-lived `orchestrator campaign FILE --out
DIR --serve` process per worker thread, fed one case id at a time.

Why a serve process and not `orchestrator run` per task: the serve process packs and
unpacks the FMUs once and keeps them for every case it runs (the campaign contract), so a
task costs one line on a pipe instead of a process start and an FMU unpacking.

This module is shipped to the workers by value (see `shipped()`): a worker needs dask and
distributed, not this package. So it imports nothing of the package, and everything that
runs on a worker is defined here.
"""
from __future__ import annotations

import asyncio
import collections
import os
import socket
import subprocess
import sys
import threading

from distributed import get_worker
from distributed.diagnostics.plugin import WorkerPlugin

# How long a serve process may take to finish its current case after its stdin is closed
# (at the end of a campaign it is idle and exits at once); after that it is killed, which
# loses at most that case's row (rows are renamed into place whole, never half-written).
CLOSE_GRACE_S = 5.0
# Lines of a serve process's stderr kept to explain its death.
STDERR_TAIL = 40


class ServeDied(Exception):
    """The serve process exited (or its pipe broke) before answering for a case."""


class ServeProcess:
    """One `orchestrator campaign FILE --out DIR --serve` child and its line protocol.

    Not thread-safe on its own: `CampaignPlugin` hands each process to one task at a time.
    """

    def __init__(self, argv: list[str], cwd: str | None):
        self.argv = argv
        self.proc = subprocess.Popen(
            argv, cwd=cwd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
            text=True, bufsize=1)
        self.tail: collections.deque[str] = collections.deque(maxlen=STDERR_TAIL)
        # stderr is drained on a thread: a process that writes more than a pipe holds would
        # otherwise block, and its last lines are what explains a crash.
        self._stderr = threading.Thread(target=self._drain_stderr, daemon=True)
        self._stderr.start()

    def _drain_stderr(self) -> None:
        for line in self.proc.stderr:
            self.tail.append(line.rstrip("\n"))
            sys.stderr.write(line)

    def alive(self) -> bool:
        return self.proc.poll() is None

    def died(self, case_id: str) -> ServeDied:
        code = self.proc.poll()
        if code is None:
            self.proc.kill()
            code = self.proc.wait()
        self._stderr.join(timeout=1.0)
        last = "\n".join(self.tail) or "(no output on stderr)"
        return ServeDied(f"{' '.join(self.argv)} exited with {code} while running case {case_id}; "
                         f"its last lines on stderr:\n{last}")

    def run(self, case_id: str) -> tuple[str, str]:
        """Runs one case: ("done", "") or ("error", message), as the process answers."""
        try:
            self.proc.stdin.write(case_id + "\n")
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError):
            raise self.died(case_id) from None
        while True:
            line = self.proc.stdout.readline()
            if not line:
                raise self.died(case_id)
            word, _, rest = line.rstrip("\n").partition(" ")
            answered_id, _, message = rest.partition(" ")
            if word in ("done", "error") and answered_id == case_id:
                return word, message
            # Anything else on stdout is not an answer for this case: keep it for the log.
            self.tail.append(line.rstrip("\n"))

    def close(self, grace: float = CLOSE_GRACE_S) -> None:
        """Closes stdin (the process exits at EOF) and waits; kills it past `grace`."""
        try:
            self.proc.stdin.close()
        except OSError:
            pass
        try:
            self.proc.wait(timeout=grace)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self._stderr.join(timeout=1.0)


class CampaignPlugin(WorkerPlugin):
    """Per worker: a pool of serve processes for one campaign, at most one per running task.

    A task takes an idle process (or starts one), so a worker with n threads runs n cases at
    once on n processes, and no process is ever written to by two threads. A process that
    died is replaced, and its case is tried once more on the new one before the task fails
    (Dask's `retries` then decide).
    """

    def __init__(self, name: str, argv: list[str], cwd: str | None, campaign: str, out: str):
        self.name = name
        self.argv = list(argv)
        self.cwd = cwd
        self.campaign = campaign
        self.out = out

    def setup(self, worker) -> None:
        # What the worker must see at the client's paths, checked once before any case: a
        # DIR missing here would make the serve processes write rows the client never sees.
        where = f"on worker {worker.address} ({socket.gethostname()})"
        if not (os.path.isfile(self.argv[0]) and os.access(self.argv[0], os.X_OK)):
            raise FileNotFoundError(f"{where}: the orchestrator binary {self.argv[0]} does not exist; install it "
                                    "(with libuav.so, libugv.so, libnetwork.so next to it) at that path on every "
                                    "worker, or give its path there with --orchestrator")
        if not os.path.isfile(self.campaign):
            raise FileNotFoundError(f"{where}: the campaign file {self.campaign} does not exist; it must be at the "
                                    "same path on the workers (a shared file system)")
        if not os.path.isdir(self.out):
            raise FileNotFoundError(f"{where}: the output folder {self.out} does not exist; it must be on a file "
                                    "system shared by the client and the workers, at the same path (--out)")
        self._lock = threading.Lock()
        self._idle: list[ServeProcess] = []
        self._all: list[ServeProcess] = []
        self._closed = False

    def _take(self) -> ServeProcess:
        with self._lock:
            if self._closed:
                raise RuntimeError(f"the campaign plugin {self.name} was removed from this worker")
            while self._idle:
                proc = self._idle.pop()
                if proc.alive():
                    return proc
                self._all.remove(proc)
            cwd = self.cwd if self.cwd and os.path.isdir(self.cwd) else None
            proc = ServeProcess(self.argv, cwd)
            self._all.append(proc)
            return proc

    def _give_back(self, proc: ServeProcess) -> None:
        with self._lock:
            if self._closed:
                closing = True
            else:
                closing = False
                self._idle.append(proc)
        if closing:
            proc.close()

    def _discard(self, proc: ServeProcess) -> None:
        with self._lock:
            if proc in self._all:
                self._all.remove(proc)

    def run(self, case_id: str) -> tuple[str, str]:
        first_death = None
        for _attempt in range(2):
            proc = self._take()
            try:
                answer = proc.run(case_id)
            except ServeDied as death:
                self._discard(proc)
                if first_death is not None:
                    raise RuntimeError(f"case {case_id}: the serve process died twice\n"
                                       f"first: {first_death}\nthen: {death}") from None
                first_death = death
                continue
            self._give_back(proc)
            return answer
        raise AssertionError("unreachable")

    def _close_all(self) -> None:
        with self._lock:
            self._closed = True
            procs, self._all, self._idle = self._all, [], []
        for proc in procs:
            proc.close()

    async def teardown(self, worker) -> None:
        # Off the event loop: closing waits for the processes to exit.
        await asyncio.get_running_loop().run_in_executor(None, self._close_all)


def run_case(plugin_name: str, case_id: str) -> tuple[str, str, str]:
    """The Dask task: runs one case on this worker's serve processes of the campaign.

    Returns (case id, "done" | "error", message); a serve process's `error` answer (not
    even a row could be written) is returned, not raised, so that it is reported once and
    not retried (the case's rerun would fail the same way).
    """
    plugin = get_worker().plugins.get(plugin_name)
    if plugin is None:
        raise RuntimeError(f"this worker has no campaign plugin {plugin_name} (it was removed: "
                           "the driver that submitted this case has stopped)")
    status, message = plugin.run(case_id)
    return case_id, status, message
