"""The grader's worker process: runs the checks of one task file and reports as it goes.

Run as ``python -m planar3dof.course.grading.worker JOB.json`` by
:mod:`planar3dof.course.grading.runner`, never by hand. The job file names the
task, the reference script, the student's file (none for a reference run),
the file the events go to and a scratch folder. Each event is one JSON line,
written and flushed before the next step starts, so that the parent knows
which check was running when the process hung, exited or flooded the
terminal:

* ``{"event": "start", "check": ...}`` before each check;
* ``{"event": "result", ...}`` with a :class:`~planar3dof.course.grading.checks.CheckResult`
  (a function check judged again because a function it calls fails is reported twice:
  the later result counts);
* ``{"event": "numbers", "numbers": ...}`` the reference's quick-run numbers;
* ``{"event": "done"}`` at the end.

The student's code writes nothing next to itself: no bytecode cache, and
figures go to the scratch folder.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from ..numbers import jsonable

__all__ = ["main"]


class _Events:
    def __init__(self, path: Path):
        self._file = open(path, "a", encoding="utf-8")  # noqa: SIM115 (kept open on purpose)

    def send(self, event: str, **fields) -> None:
        self._file.write(json.dumps({"event": event, **jsonable(fields)}) + "\n")
        self._file.flush()


def main(argv: list[str] | None = None) -> int:
    sys.dont_write_bytecode = True
    argv = sys.argv[1:] if argv is None else argv
    job = json.loads(Path(argv[0]).read_text(encoding="utf-8"))
    events = _Events(Path(job["events"]))
    import matplotlib

    matplotlib.use("Agg")
    from ..runner import load_task
    from .checks import LOOP_LABEL, run_function_checks, run_loop_check
    from .points import with_cases
    from .registry import block_hints, checks_for

    task = int(job["task"])
    spec = checks_for(task)
    reference = load_task(job["reference"])
    if job.get("student") is None:  # reference run: the numbers to compare with
        from .checks import loop_numbers

        result = reference.main(out_dir=job["scratch"], quick=True)
        events.send("numbers", numbers=loop_numbers(result))
        events.send("done")
        return 0

    hints = block_hints(Path(job["reference"]).read_text(encoding="utf-8"))
    events.send("start", check="import")
    start = time.perf_counter()
    try:
        student = load_task(job["student"])
    except BaseException as exc:  # noqa: BLE001 - any failure at import is the student's
        from .checks import _error_line

        if isinstance(exc, SystemExit):
            detail = f"the file calls exit({exc.code!r}) when it is imported"
        elif isinstance(exc, KeyboardInterrupt):
            raise
        else:
            detail = f"importing the file fails: {_error_line(exc, job['student'])}"
        events.send("result", task=task, check="import", status="error", detail=detail,
                    hint="run the file with python to see the full error",
                    seconds=time.perf_counter() - start)
        events.send("done")
        return 0
    # a check that fails only because a function it calls fails is reported again, as
    # "depends" (the later result of a check counts)
    functions = with_cases(spec.functions, job.get("cases"))  # a hidden run's extra cases
    results = run_function_checks(
        functions, student, reference, task=task, seed=int(job.get("seed", 0)),
        hints=hints, started=lambda label: events.send("start", check=label),
        finished=lambda outcome: events.send("result", **outcome.as_dict()))
    functions_pass = all(r.passed for r in results)
    if spec.loop and job.get("loop", True):  # a hidden run has no loop check of its own
        events.send("start", check=LOOP_LABEL)
        start = time.perf_counter()
        expected = json.loads(Path(job["expected"]).read_text(encoding="utf-8"))["numbers"]
        outcome = run_loop_check(spec, student, expected, job["scratch"], task=task)
        outcome.seconds = time.perf_counter() - start
        if not functions_pass and outcome.status != "not implemented":
            outcome.hint = "main() runs the functions above: fix the checks that fail there first"
        events.send("result", **outcome.as_dict())
    events.send("done")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
