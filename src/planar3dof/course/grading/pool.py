"""Pre-imported grader processes: one fresh process per job, forked, not started.

Starting an interpreter that imports NumPy, SciPy and Matplotlib costs about
a second; a task file's checks often cost less. :class:`Pool` therefore
starts one process (``python -m planar3dof.course.grading.pool MODULES``)
that imports the library, the grader and the modules the task scripts use,
draws one figure (so that fonts and the Agg renderer are loaded), builds the
blank task figures the quick runs take
(:func:`~planar3dof.course.grading.sandbox.stock_figures`), and then forks a
fresh worker (:func:`~planar3dof.course.grading.worker.run_job`)
for every job it is sent. That process never reads a reference solution,
so neither do the copies of it that run students' code.

That process is kept for the next :meth:`Pool.run` with the same modules
(see :class:`_Server`). Each worker runs in a process group of its own and
is killed with it when it overruns its job's limit. Where the platform cannot fork, each job
runs in a fresh interpreter instead (slower, the same results).
"""

from __future__ import annotations

import atexit
import gc
import json
import os
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Job", "Pool", "close_idle_servers"]


@dataclass
class Job:
    """One job: the worker's job file and the seconds after which it is killed."""

    file: Path
    limit: float
    tag: object = None


def worker_env() -> dict[str, str]:
    """The environment of the grader's processes: one thread per numerical library."""
    env = dict(os.environ)
    env.update(MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1", PYTHONIOENCODING="utf-8",
               OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    return env


class Pool:
    """Run jobs, ``jobs`` at a time, each in a fresh process of a pre-imported one.

    Parameters
    ----------
    jobs : int
        Jobs running at the same time.
    modules : sequence of str
        Modules to import before forking (those the task scripts import).
    workdir : Path
        The working folder of the processes (not the checkout).
    fork : bool, optional
        Fork from a pre-imported process (default where the platform can).
    """

    def __init__(self, jobs: int, modules: Sequence[str], workdir: Path, *,
                 fork: bool | None = None):
        self.jobs, self.modules, self.workdir = jobs, list(modules), Path(workdir)
        self.fork = hasattr(os, "fork") if fork is None else fork

    def run(self, jobs: Sequence[Job], done: Callable[[Job, dict], None]) -> None:
        """Run every job; ``done(job, report)`` as each ends, with ``report`` holding
        ``status`` (the exit status, negative for a signal) and ``killed`` (overran)."""
        if not jobs:
            return
        if self.fork:
            self._run_forked(list(jobs), done)
        else:
            self._run_spawned(list(jobs), done)

    def _run_forked(self, jobs: list[Job], done) -> None:
        server = _Server.take(self.modules)
        try:
            pending, active = deque(enumerate(jobs)), {}
            while pending or active:
                while pending and len(active) < self.jobs:
                    number, job = pending.popleft()
                    server.send({"id": number, "job": str(job.file), "limit": job.limit})
                    active[number] = job
                report = server.receive()
                done(active.pop(report["id"]), report)
        except BaseException:  # Ctrl-C or an error here: stop every worker now
            server.stop()
            raise
        server.give_back()

    def _run_spawned(self, jobs: list[Job], done) -> None:
        from concurrent.futures import ThreadPoolExecutor

        def one(job: Job) -> tuple[Job, dict]:
            command = [sys.executable, "-m", "planar3dof.course.grading.worker", str(job.file)]
            with open(job.file.parent / "worker.log", "wb") as log:
                try:
                    status = subprocess.run(command, stdin=subprocess.DEVNULL, stdout=log,
                                            stderr=log, cwd=self.workdir, env=worker_env(),
                                            timeout=job.limit).returncode
                    return job, {"status": status, "killed": False}
                except subprocess.TimeoutExpired:
                    return job, {"status": -9, "killed": True}

        with ThreadPoolExecutor(max_workers=self.jobs) as pool:
            for job, report in pool.map(one, jobs):
                done(job, report)


#: Variables that change between two runs of one grader but that nothing in the
#: pre-imported process reads: pytest names the running test in ``PYTEST_CURRENT_TEST``.
_NOT_KEYED = frozenset({"PYTEST_CURRENT_TEST"})


class _Server:
    """One pre-imported process (:func:`_serve`), kept for the next :meth:`Pool.run`.

    Starting it costs about as much as grading a task file, so a grader that
    calls :func:`~planar3dof.course.grading.grade` several times (a test suite,
    a notebook grading one student after another) starts it once. It is reused
    only for the same modules and the same environment (``_NOT_KEYED`` aside),
    and only between runs: while one run uses it, another starts its own. At
    most one is kept. It never runs students' code itself (each job is a forked
    copy), so nothing of one run reaches the next. It ends when the grader does
    (its stdin closes).
    """

    _idle: dict[tuple, _Server] = {}
    _lock = threading.Lock()

    def __init__(self, key: tuple, modules: Sequence[str], env: dict[str, str]) -> None:
        self.key = key
        self.folder = Path(tempfile.mkdtemp(prefix="planar3dof-pool-"))
        self.log = self.folder / "pool.log"
        with open(self.log, "wb") as errors:
            self.process = subprocess.Popen(
                [sys.executable, "-m", __name__, *modules], stdin=subprocess.PIPE,
                stdout=subprocess.PIPE, stderr=errors, cwd=self.folder, env=env)
        atexit.register(self.close)

    @classmethod
    def take(cls, modules: Sequence[str]) -> _Server:
        """An idle server for ``modules`` and the current environment, or a new one."""
        env = worker_env()
        key = (tuple(modules), tuple(sorted((name, value) for name, value in env.items()
                                            if name not in _NOT_KEYED)))
        with cls._lock:
            server = cls._idle.pop(key, None)
        if server is not None and server.process.poll() is None:
            return server
        if server is not None:
            server.close()
        return cls(key, modules, env)

    def give_back(self) -> None:
        """Keep this server for the next run, as the only one kept: a server kept for
        other modules or another environment (which a later run is unlikely to have
        again) is ended, and so is this one if another for its key is kept already."""
        with self._lock:
            kept = self._idle.setdefault(self.key, self)
            others = [self._idle.pop(key) for key in list(self._idle) if key != self.key]
        for server in others + ([self] if kept is not self else []):
            server.close()

    def send(self, request: dict) -> None:
        self.process.stdin.write(json.dumps(request).encode() + b"\n")
        self.process.stdin.flush()

    def receive(self) -> dict:
        answer = self.process.stdout.readline()
        if not answer:
            tail = self.log.read_text(encoding="utf-8", errors="replace")[-2000:]
            raise RuntimeError(f"the grader's process pool ended unexpectedly:\n{tail}")
        return json.loads(answer)

    def stop(self) -> None:
        """End the server and every worker of it now."""
        self.process.terminate()
        self.close()

    def close(self) -> None:
        """End the server once its workers are done (EOF on its stdin), and remove its folder."""
        if self.process.stdin and not self.process.stdin.closed:
            try:
                self.process.stdin.close()
            except OSError:
                pass
        try:
            self.process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        self.process.stdout.close()
        shutil.rmtree(self.folder, ignore_errors=True)
        atexit.unregister(self.close)


def close_idle_servers() -> None:
    """End the pre-imported processes kept for the next run (each after its workers).

    For a caller that wants the next :func:`~planar3dof.course.grading.grade` to
    start afresh, or the processes' CPU time counted (a benchmark).
    """
    with _Server._lock:
        idle = list(_Server._idle.values())
        _Server._idle.clear()
    for server in idle:
        server.close()


def _fork_worker(job_file: str) -> int:
    pid = os.fork()
    if pid:
        try:
            os.setpgid(pid, pid)
        except OSError:
            pass
        return pid
    code = 70
    try:
        os.setpgid(0, 0)
        log = os.open(Path(job_file).parent / "worker.log", os.O_WRONLY | os.O_CREAT | os.O_TRUNC,
                      0o600)
        devnull = os.open(os.devnull, os.O_RDONLY)
        for target, source in ((0, devnull), (1, log), (2, log)):
            os.dup2(source, target)  # the pool's pipes are gone from this process
        os.close(log)
        os.close(devnull)
        for which in (signal.SIGINT, signal.SIGTERM):
            signal.signal(which, signal.SIG_DFL)
        from .worker import run_job

        code = run_job(job_file)
    except BaseException:  # noqa: BLE001 - reported in the job's log
        import traceback

        traceback.print_exc()
        code = 1
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(code)


def _serve(modules: Sequence[str]) -> None:
    """The pre-imported process: fork a worker per job line on stdin, report each end."""
    from .sandbox import preload, stock_figures

    preload(modules)
    stock_figures()  # blank task figures, for every fork to take from
    gc.freeze()  # the forked copies' garbage collector leaves the pre-imported objects alone
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the grader in front stops it by EOF
    running: dict[int, list] = {}

    def stop(signum, frame) -> None:  # SIGTERM: the grader gives up, and so do the workers
        for pid in running:
            try:
                os.killpg(pid, signal.SIGKILL)
            except OSError:
                pass
        os._exit(1)

    signal.signal(signal.SIGTERM, stop)
    buffer = b""
    reading = True
    while reading or running:
        if reading and select.select([0], [], [], 0.02)[0]:
            data = os.read(0, 65536)
            reading = bool(data)
            buffer += data
            while b"\n" in buffer:
                line, buffer = buffer.split(b"\n", 1)
                request = json.loads(line)
                pid = _fork_worker(request["job"])
                running[pid] = [request["id"], time.monotonic() + float(request["limit"]),
                                False]
        elif not reading:
            time.sleep(0.02)
        now = time.monotonic()
        for pid, entry in running.items():
            if not entry[2] and now > entry[1]:
                entry[2] = True
                try:
                    os.killpg(pid, signal.SIGKILL)
                except OSError:
                    pass
        while running:
            pid, status = os.waitpid(-1, os.WNOHANG)
            if not pid:
                break
            number, _, killed = running.pop(pid)
            report = {"id": number, "status": os.waitstatus_to_exitcode(status),
                      "killed": killed}
            os.write(1, json.dumps(report).encode() + b"\n")


if __name__ == "__main__":
    _serve(sys.argv[1:])
