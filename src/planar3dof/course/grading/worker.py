"""The grader's worker: grades one task file against the reference, or runs one reference.

:mod:`~planar3dof.course.grading.pool` forks one worker per job from a
pre-imported process (or, where the platform cannot fork, starts
``python -m planar3dof.course.grading.worker JOB.json``). The job file names
the task, the student's file and the time limit; a second file, read only
once the student's process runs, names the reference script, the files of the
reference's numbers and of its checks' cases (computed once for a class by a
reference job, :func:`_book`), the hints of its solution blocks and the seeds.

For a task file the worker first starts the student's process
(:func:`~planar3dof.course.grading.sandbox.start_student`), and only then
reads the secret part of the job: the student's process is a copy of a worker
that has never seen it. The reference script itself is loaded only if a check
needs it (to stand in for a student's function, or to name the inputs of a
failing case). Every check then runs here, in the trusted process: the
inputs are sent from here, the student's process sends back what its
functions return (:class:`RemoteStudent`), and the comparison with the
reference and the verdict happen here. What happened goes to the job's
``events.jsonl``, one JSON line at a time, flushed, so that the grader knows
which check was running when something ended the job:

* ``{"event": "start", "check": ...}`` before each check;
* ``{"event": "result", ...}`` a :class:`~planar3dof.course.grading.checks.CheckResult`
  (a check judged again is reported twice: the later result counts);
* ``{"event": "numbers", "numbers": ...}`` the reference's quick-run numbers;
* ``{"event": "ended", "how": ...}`` the student's process ended a check: it
  ran out of time (``"timeout"``), printed too much (``"flood"``), died
  (``"crashed"``) or sent what the grader cannot read (``"garbled"``);
* ``{"event": "done"}`` at the end.
"""

from __future__ import annotations

import json
import os
import queue
import shutil
import signal
import sys
import threading
import time
from collections import deque
from pathlib import Path

from ..numbers import jsonable
from . import wire
from .checks import StudentRaised
from .sandbox import OUTPUT_LIMIT, Limits, StudentPipes, read_roots, start_student

__all__ = ["run_job", "RemoteStudent", "StudentProcess", "StudentEnded"]

#: What a student's process may report as the reason its code raised.
_KINDS = ("not implemented", "exit", "error", "wrong type", "unavailable")


class _Events:
    def __init__(self, path: Path):
        self._file = open(path, "a", encoding="utf-8")  # noqa: SIM115 (kept open on purpose)

    def send(self, event: str, **fields) -> None:
        self._file.write(json.dumps({"event": event, **jsonable(fields)}) + "\n")
        self._file.flush()


class StudentEnded(Exception):
    """The student's process stopped answering: ``how`` is ``"timeout"``, ``"flood"``,
    ``"crashed"`` or ``"garbled"``; ``detail`` says more."""

    def __init__(self, how: str, detail: str = ""):
        super().__init__(how, detail)
        self.how, self.detail = how, detail


class StudentProcess:
    """The grader's side of a running student process: ask, and wait for the reply.

    Two threads read the process's pipes: its replies, and what its code
    prints (counted; past ``output_limit`` bytes the process is stopped, and
    the last lines are kept for the messages). Every wait ends at the
    ``deadline`` (a :func:`time.monotonic` time).
    """

    def __init__(self, pipes: StudentPipes, deadline: float, output_limit: int = OUTPUT_LIMIT):
        self.pipes, self.deadline, self.output_limit = pipes, deadline, output_limit
        self.flooded = False
        self.returncode: int | None = None
        self._printed = 0
        self._tail: deque[bytes] = deque(maxlen=8)
        self._replies: queue.Queue = queue.Queue()
        for target in (self._read_replies, self._read_output):
            threading.Thread(target=target, daemon=True).start()

    def _read_replies(self) -> None:
        while True:
            try:
                message = wire.read_frame(self.pipes.replies)
            except (wire.WireError, OSError) as exc:
                self._replies.put(("garbled", str(exc)))
                return
            if message is None:
                self._replies.put(("end", None))
                return
            self._replies.put(("reply", message))

    def _read_output(self) -> None:
        while True:
            try:
                chunk = os.read(self.pipes.output, 65536)
            except OSError:
                return
            if not chunk:
                return
            self._printed += len(chunk)
            self._tail.append(chunk[-1000:])
            if self._printed > self.output_limit and not self.flooded:
                self.flooded = True
                self.kill()

    def output_tail(self) -> str:
        """The last lines the student's code printed (at most 1000 characters)."""
        return b"".join(self._tail).decode("utf-8", "replace")[-1000:]

    def ask(self, message: dict, callback=None) -> dict:
        """Send ``message``, answer the process's callbacks with ``callback(message)``,
        and return its reply. Raises :class:`StudentEnded` if it ends or overruns."""
        self._send(message)
        while True:
            remaining = self.deadline - time.monotonic()
            try:
                kind, value = self._replies.get(timeout=max(remaining, 0.0))
            except queue.Empty:
                self.kill()
                raise StudentEnded("timeout") from None
            if kind == "end":
                self.wait(timeout=2.0)
                raise StudentEnded("flood" if self.flooded else "crashed", self._how_it_ended())
            if kind == "garbled":
                self.kill()
                raise StudentEnded("flood" if self.flooded else "garbled", value)
            if value.get("op") == "callback" and callback is not None:
                self._send(callback(value))
                continue
            return value

    def _send(self, message: dict) -> None:
        data = memoryview(wire.frame(message))
        try:
            while data:
                data = data[os.write(self.pipes.requests, data):]
        except OSError:  # the process has gone
            self.wait(timeout=2.0)
            raise StudentEnded("flood" if self.flooded else "crashed",
                               self._how_it_ended()) from None

    def _how_it_ended(self) -> str:
        code = self.returncode
        if code is None:
            return "the process stopped answering"
        if code < 0:
            name = signal.Signals(-code).name if -code in signal.Signals._value2member_map_ \
                else str(-code)
            if name == "SIGXCPU":
                return "it used up its CPU time"
            return f"the process was killed by {name}"
        return f"the process ended (exit status {code})"

    def kill(self) -> None:
        """Stop the process (and its process group, where it has one of its own)."""
        try:
            os.kill(self.pipes.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError, OSError):
            pass

    def wait(self, timeout: float) -> int | None:
        """Wait up to ``timeout`` s for the process to end; its exit status (negative: the
        signal that ended it), or None if it is still running."""
        if self.returncode is not None:
            return self.returncode
        popen = self.pipes.popen
        end = time.monotonic() + timeout
        while True:
            if popen is not None:
                self.returncode = popen.poll()
            else:
                try:
                    pid, status = os.waitpid(self.pipes.pid, os.WNOHANG)
                except ChildProcessError:
                    pid, status = self.pipes.pid, 0
                if pid:
                    self.returncode = os.waitstatus_to_exitcode(status)
            if self.returncode is not None or time.monotonic() > end:
                return self.returncode
            time.sleep(0.005)

    def stop(self) -> None:
        """End the process: close its requests (it exits), then kill it if it lingers."""
        try:
            if self.pipes.popen is not None:
                self.pipes.popen.stdin.close()
            else:
                os.close(self.pipes.requests)
        except OSError:
            pass
        if self.wait(timeout=1.0) is None:
            self.kill()
            self.wait(timeout=5.0)


class RemoteStudent:
    """The checks' view of a student's script that runs in a :class:`StudentProcess`.

    The same methods as :class:`~planar3dof.course.grading.checks.LocalStudent`;
    values come back as plain data (:func:`~planar3dof.course.grading.wire.decode`
    with ``objects=False``). When a check runs with the reference's version of
    some of the script's functions, the student's process calls back for each
    call of them, and the reference's function runs here.
    """

    def __init__(self, process: StudentProcess, reference):
        self.process, self.reference = process, reference
        self._functions: frozenset[str] = frozenset()
        self._stand_ins: frozenset[str] = frozenset()

    def load(self) -> None:
        """Import the script in its process (raises :class:`StudentRaised` if that fails)."""
        reply = self.process.ask({"op": "import"})
        self._raise(reply)
        self._functions = frozenset(str(n) for n in reply.get("functions", ()))

    def has(self, name: str) -> bool:
        return name in self._functions

    def call(self, check, args: tuple, reference_for=()):
        self._stand_ins = frozenset(reference_for)
        try:
            payload = wire.encode(list(args))
        except wire.WireError as exc:  # a check's inputs are the grader's own
            raise TypeError(f"the inputs of {check.label} cannot be sent: {exc}") from None
        reply = self.process.ask({"op": "call", "check": check.label, "args": payload,
                                  "reference_for": sorted(self._stand_ins)},
                                 callback=self._callback)
        return self._value(reply)

    def calls_of(self, name: str) -> set[str]:
        value = self._value(self.process.ask({"op": "calls", "function": name}))
        return {v for v in value if isinstance(v, str)} if isinstance(value, list) else set()

    def main_numbers(self, out_dir) -> dict:
        value = self._value(self.process.ask({"op": "main"}))
        if not isinstance(value, dict):
            raise StudentRaised("wrong type", "a value that is not the dict of numbers")
        return value

    def _raise(self, reply: dict) -> None:
        raised = reply.get("raised")
        if raised is None:
            return
        kind, text = (list(raised) + ["", ""])[:2] if isinstance(raised, list) else ("", "")
        kind = kind if kind in _KINDS else "error"
        raise StudentRaised(kind, str(text)[:2000])

    def _value(self, reply: dict):
        self._raise(reply)
        try:
            return wire.decode(reply.get("value"), objects=False)
        except wire.WireError as exc:
            self.process.kill()
            raise StudentEnded("garbled", str(exc)) from None

    def _callback(self, message: dict) -> dict:
        name = message.get("function")
        if name not in self._stand_ins or not hasattr(self.reference, name):
            return {"raised": f"no reference function {name!r} stands in here"}
        try:
            args, kwargs = wire.decode(message.get("args"), objects=True)
            kwargs = {str(k): v for k, v in dict(kwargs).items()}
        except (wire.WireError, TypeError, ValueError) as exc:
            return {"unavailable": f"{name}() was called with {exc}"}
        try:
            value = getattr(self.reference, name)(*args, **kwargs)
        except Exception as exc:  # noqa: BLE001 - called on the student's arguments
            return {"raised": f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}"}
        try:
            return {"value": wire.encode(value)}
        except wire.WireError as exc:
            return {"unavailable": f"{name}() returns {exc}"}


# --------------------------------------------------------------------------------------
# the jobs


def run_job(job_file: str | Path) -> int:
    """Run the job of ``job_file``; its outcome goes to the job's events file."""
    sys.dont_write_bytecode = True
    job_file = Path(job_file)
    job = json.loads(job_file.read_text(encoding="utf-8"))
    import matplotlib

    matplotlib.use("Agg")
    if job.get("student") is None:
        return _reference_run(job, job_file.parent)
    return _grade_file(job, job_file.parent)


def _reference_run(job: dict, folder: Path) -> int:
    """The reference's quick-run numbers (if ``job["numbers"]``) and, for each
    ``[name, seed, cases]`` of ``job["books"]``, its function checks' cases."""
    from ..runner import load_task
    from .checks import loop_numbers

    events = _Events(folder / "events.jsonl")
    reference = load_task(job["reference"])
    if job.get("numbers", True):
        result = reference.main(out_dir=str(folder / "figures"), quick=True)
        events.send("numbers", numbers=loop_numbers(result))
    for name, seed, cases in job.get("books", ()):
        events.send("book", name=name, book=_book(int(job["task"]), reference, int(seed), cases))
    events.send("done")
    return 0


def _book(task: int, reference, seed: int, cases) -> list:
    """``[[label, cases], ...]``: :func:`~planar3dof.course.grading.checks.reference_cases`
    of every function check of ``task``, wire-encoded. A check whose inputs or outputs
    cannot be encoded is left out (its students' checks draw their own cases)."""
    from .checks import reference_cases
    from .points import with_cases
    from .registry import checks_for

    book = []
    for check in with_cases(checks_for(task).functions, cases):
        found = reference_cases(check, reference, task=task, seed=seed)
        try:
            book.append([check.label, wire.encode((found.names, found.inputs, found.expected))])
        except wire.WireError:
            continue
    return book


def _read_book(path: str | None) -> dict:
    """The book of ``path`` (see :func:`_book`) as ``{label: Cases}``; empty without one."""
    from .checks import Cases

    if not path:
        return {}
    entries = json.loads(Path(path).read_text(encoding="utf-8"))["book"]
    return {label: Cases(*wire.decode(value, objects=True)) for label, value in entries}


class _LazyReference:
    """The reference script, loaded on first use: a student whose checks pass needs only
    the cases of the book, not the reference's functions."""

    def __init__(self, path: str):
        self._path, self._module = path, None

    def __getattr__(self, name: str):
        if name.startswith("__"):
            raise AttributeError(name)
        if self._module is None:
            from ..runner import load_task

            self._module = load_task(self._path)
        return getattr(self._module, name)


def _grade_file(job: dict, folder: Path) -> int:
    from .sandbox import unprivileged_user

    task, timeout = int(job["task"]), float(job["timeout"])
    start = time.monotonic()
    scratch = folder / "student"
    scratch.mkdir(mode=0o700)
    student_file = scratch / Path(job["student"]).name
    shutil.copyfile(job["student"], student_file)
    user, _ = unprivileged_user()
    if user is not None:
        for path in (scratch, student_file):
            os.chown(path, *user)
    pipes = start_student(task, student_file, scratch, limits=Limits(seconds=timeout),
                          user=user, readable=read_roots(), fork=job.get("fork"),
                          modules=job.get("modules", ()))
    # only now, in this process alone: the reference, the seeds, the expected numbers
    process = StudentProcess(pipes, deadline=start + timeout)
    events = _Events(folder / "events.jsonl")
    secret = json.loads((folder / "secret.json").read_text(encoding="utf-8"))
    try:
        _run_checks(secret, task, RemoteStudent(process, None), events)
    except StudentEnded as ended:
        process.wait(timeout=0.5)
        events.send("ended", how=ended.how, detail=ended.detail,
                    returncode=process.returncode, output_tail=process.output_tail())
    finally:
        process.stop()
    return 0


def _run_checks(job: dict, task: int, student: RemoteStudent, events: _Events) -> None:
    """The checks of one file; ``job`` is the secret part of the job (reference, hints,
    seeds)."""
    from .checks import LOOP_LABEL, run_function_checks, run_loop_check
    from .points import hidden_label, with_cases
    from .registry import checks_for

    spec = checks_for(task)
    reference = _LazyReference(job["reference"])
    books = job.get("books", {})
    student.reference = reference
    hints = job["hints"]  # read from the reference by the grader, once per task
    events.send("start", check="import")
    started = time.perf_counter()
    try:
        student.load()
    except StudentRaised as raised:
        detail = (f"the file calls exit({raised.text}) when it is imported"
                  if raised.kind == "exit" else f"importing the file fails: {raised.text}")
        events.send("result", task=task, check="import", status="error", detail=detail,
                    hint="run the file with python to see the full error",
                    seconds=time.perf_counter() - started)
        events.send("done")
        return
    results = run_function_checks(
        spec.functions, student, reference, task=task, seed=int(job.get("seed", 0)),
        hints=hints, started=lambda label: events.send("start", check=label),
        finished=lambda outcome: events.send("result", **outcome.as_dict()),
        book=_read_book(books.get("seed")))
    if job.get("hidden_seed") is not None and spec.functions:  # the instructor's cases
        run_function_checks(
            with_cases(spec.functions, job.get("cases")), student, reference, task=task,
            seed=int(job["hidden_seed"]), hints=hints,
            started=lambda label: events.send("start", check=hidden_label(label)),
            finished=lambda outcome: events.send(
                "result", **{**outcome.as_dict(), "check": hidden_label(outcome.check)}),
            book=_read_book(books.get("hidden")))
    if spec.loop:
        events.send("start", check=LOOP_LABEL)
        started = time.perf_counter()
        expected = json.loads(Path(job["expected"]).read_text(encoding="utf-8"))["numbers"]
        outcome = run_loop_check(spec, student, expected, "", task=task)
        outcome.seconds = time.perf_counter() - started
        if not all(r.passed for r in results) and outcome.status != "not implemented":
            outcome.hint = "main() runs the functions above: fix the checks that fail there first"
        events.send("result", **outcome.as_dict())
    events.send("done")


if __name__ == "__main__":  # a fresh interpreter, where the platform cannot fork
    raise SystemExit(run_job(sys.argv[1]))
