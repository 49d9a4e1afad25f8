"""Find the files to grade, run each in a guarded worker process, and report.

:func:`find_submissions` turns the paths of ``planar3dof check`` into
(student, task, file) triples; :func:`grade` runs every file in its own
process (:mod:`planar3dof.course.grading.worker`) with a time limit and a limit on
what it may print, and turns whatever happened into one
:class:`~planar3dof.course.grading.checks.CheckResult` per check; :func:`report`
prints the table and :func:`summary` gives the JSON for a learning-management
system.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections import deque
from collections.abc import Iterable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from ..checkout import display_path, task_file_number
from ..tasks import solution_path
from .checks import CheckResult
from .points import hidden_label, score_checks
from .registry import check_labels, checks_for, tasks_with_blanks

__all__ = ["Submission", "find_submissions", "grade", "report", "summary",
           "OUTPUT_LIMIT", "DEFAULT_TIMEOUT"]

#: Seconds one file may take for all its checks (``--timeout``).
DEFAULT_TIMEOUT = 120.0
#: Bytes a file may print to stdout and stderr before its process is stopped.
OUTPUT_LIMIT = 1_000_000


@dataclass(frozen=True)
class Submission:
    """One task file to grade.

    Attributes
    ----------
    student : str
        The student's folder name; empty for files not grouped by student.
    task : int
        The task number.
    path : Path or None
        The file; ``None`` if the student's folder has none for this task.
    problem : str
        Why the file cannot be graded (e.g. several files claim the task).
    """

    student: str
    task: int
    path: Path | None
    problem: str = ""


def _task_files(folder: Path) -> dict[int, list[Path]]:
    files: dict[int, list[Path]] = {}
    for path in sorted(folder.glob("task*.py")):
        number = task_file_number(path.name)
        if number is not None:
            files.setdefault(number, []).append(path)
    return files


def _submission_folder(folder: Path) -> Path:
    """The folder of a student's task files: ``folder``, or the one folder below it that
    holds them (a submission unpacked as ``alice/exercises/task05_...py``)."""
    if _task_files(folder):
        return folder
    below = {p.parent for p in folder.rglob("task*.py") if task_file_number(p.name)}
    return below.pop() if len(below) == 1 else folder


def _folder_submissions(folder: Path, student: str, tasks: Sequence[int],
                        root: Path) -> list[Submission]:
    folder = _submission_folder(folder)
    files = _task_files(folder)
    rows = []
    for number in tasks:
        found = files.get(number, [])
        reference = solution_path(number, root)
        if len(found) > 1 and reference is not None:  # prefer the reference's own name
            same = [p for p in found if p.name == reference.name]
            found = same or found
        if not found:
            rows.append(Submission(student, number, None,
                                   f"no task{number:02d}_*.py in {display_path(folder)}"))
        elif len(found) > 1:
            names = ", ".join(p.name for p in found)
            rows.append(Submission(student, number, None,
                                   f"several files for task {number} ({names}): keep one"))
        else:
            rows.append(Submission(student, number, found[0].resolve()))
    return rows


def find_submissions(paths: Sequence[str | Path], root: Path,
                     tasks: Sequence[int] | None = None) -> list[Submission]:
    """The files to grade, for the paths given to ``planar3dof check``.

    Only tasks whose reference script in ``root`` has blanks are graded
    (:func:`~planar3dof.course.grading.registry.tasks_with_blanks`), all of
    them or those of ``tasks``. Each path is a task file ``taskNN_<name>.py``
    (graded for its task), a folder of task files (e.g. ``exercises/``: graded
    for every such task; a task without a file is reported missing), or a
    folder of student folders (each subfolder is one student; its task files
    may also sit in the one folder below it that has any). A folder of task
    files is the student of its name; a file given alone has the student
    ``""``, and with several paths the name of its folder, so that their rows
    stay apart.

    Raises
    ------
    FileNotFoundError
        If a path does not exist.
    ValueError
        If a file is not a task script, a folder holds neither task files
        nor folders, or a reference script has a bad header or marker.
    """
    gradable = tasks_with_blanks(root)
    wanted = gradable if tasks is None else sorted(set(tasks) & set(gradable))
    rows: list[Submission] = []
    several = len(paths) > 1  # then name each file's folder, so that rows stay apart
    for given in paths:
        path = Path(given).expanduser()
        if not path.exists():
            raise FileNotFoundError(f"PATH {given} does not exist")
        if path.is_file():
            number = task_file_number(path.name)
            if number is None:
                raise ValueError(f"PATH {given} is not a task script: expected a file named "
                                 f"taskNN_<name>.py or a folder")
            if number in wanted:
                student = path.resolve().parent.name if several else ""
                rows.append(Submission(student, number, path.resolve()))
            continue
        if _task_files(path):  # one student's folder: named after it
            rows += _folder_submissions(path, path.resolve().name, wanted, root)
            continue
        students = sorted(p for p in path.iterdir() if p.is_dir() and not p.name.startswith("."))
        if not students:
            raise ValueError(f"PATH {given} has no task files (taskNN_<name>.py) and no "
                             f"student folders")
        for folder in students:
            rows += _folder_submissions(folder, folder.name, wanted, root)
    return rows


# --------------------------------------------------------------------------------------
# one guarded process


@dataclass
class _WorkerRun:
    """What one worker process reported, and how it ended."""

    events: list[dict] = field(default_factory=list)
    returncode: int | None = None
    timed_out: bool = False
    flooded: bool = False
    output_tail: str = ""
    seconds: float = 0.0


def _worker_env() -> dict[str, str]:
    env = dict(os.environ)
    env.update(MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1", PYTHONIOENCODING="utf-8",
               OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    return env


def _run_worker(job: dict, timeout: float, scratch: Path) -> _WorkerRun:
    """Run one worker process; stop it on timeout or when it prints more than OUTPUT_LIMIT."""
    job_file = scratch / "job.json"
    events_file = scratch / "events.jsonl"
    job = {**job, "events": str(events_file), "scratch": str(scratch)}
    job_file.write_text(json.dumps(job), encoding="utf-8")
    run = _WorkerRun()
    start = time.perf_counter()
    process = subprocess.Popen(
        [sys.executable, "-m", "planar3dof.course.grading.worker", str(job_file)],
        stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        cwd=scratch, env=_worker_env(), start_new_session=(os.name == "posix"))
    tail: deque[bytes] = deque(maxlen=8)
    total = 0

    def read() -> None:
        nonlocal total
        assert process.stdout is not None
        while chunk := process.stdout.read1(65536):
            total += len(chunk)
            tail.append(chunk[-1000:])
            if total > OUTPUT_LIMIT:
                run.flooded = True
                _kill(process)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        process.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        run.timed_out = not run.flooded
        _kill(process)
        process.wait()
    reader.join(timeout=5)
    run.seconds = time.perf_counter() - start
    run.returncode = process.returncode
    run.output_tail = b"".join(tail).decode("utf-8", "replace")[-1000:]
    if events_file.is_file():
        for line in events_file.read_text(encoding="utf-8", errors="replace").splitlines():
            try:
                run.events.append(json.loads(line))
            except ValueError:
                break  # a line cut short by a kill
    return run


def _kill(process: subprocess.Popen) -> None:
    try:
        if os.name == "posix":
            os.killpg(process.pid, signal.SIGKILL)
        else:
            process.kill()
    except (ProcessLookupError, PermissionError):
        pass


# --------------------------------------------------------------------------------------
# reference numbers, computed once per task and cached under build/


def _reference_key(script: Path) -> str:
    """Digest of the reference script and the package sources it runs on."""
    import numpy
    import scipy

    package = Path(__file__).resolve().parents[2]  # all of planar3dof, the library included
    digest = hashlib.sha256(script.read_bytes())
    for source in sorted(package.rglob("*.py")):
        digest.update(source.read_bytes())
    digest.update(f"{numpy.__version__} {scipy.__version__} {sys.version}".encode())
    return digest.hexdigest()


def _reference_numbers(task: int, root: Path, timeout: float) -> tuple[Path | None, str]:
    """The file with the reference's quick-run numbers of ``task`` (or None and why not)."""
    script = solution_path(task, root)
    if script is None:
        return None, f"there is no reference script for task {task} in {root / 'solutions'}"
    cache = root / "build" / "grader"
    key = _reference_key(script)
    target = cache / f"task{task:02d}-reference.json"
    try:
        if json.loads(target.read_text(encoding="utf-8"))["key"] == key:
            return target, ""
    except (OSError, ValueError, KeyError, TypeError):
        pass
    with tempfile.TemporaryDirectory(prefix="planar3dof-reference-") as scratch:
        run = _run_worker({"task": task, "reference": str(script), "student": None},
                          max(timeout, 300.0), Path(scratch))
    numbers = next((e["numbers"] for e in run.events if e.get("event") == "numbers"), None)
    if numbers is None:
        why = "timed out" if run.timed_out else f"failed: {run.output_tail.strip()[-300:]}"
        return None, f"the reference run of task {task} {why}"
    cache.mkdir(parents=True, exist_ok=True)
    target.write_text(json.dumps({"key": key, "numbers": numbers}), encoding="utf-8")
    return target, ""


# --------------------------------------------------------------------------------------
# grading


def _results_of(submission: Submission, run: _WorkerRun, timeout: float) -> list[CheckResult]:
    """One result per check of the task, whatever the worker managed to report."""
    task, student = submission.task, submission.student
    file = display_path(submission.path) if submission.path else ""
    reported: dict[str, CheckResult] = {}
    running = None
    for event in run.events:
        if event.get("event") == "start":
            running = event.get("check")
        elif event.get("event") == "result":
            fields = {k: event.get(k) for k in ("check", "status", "worst_error", "detail",
                                                 "hint")}
            result = CheckResult(task, fields["check"], fields["status"],
                                 fields["worst_error"], fields["detail"] or "",
                                 fields["hint"] or "", student, file,
                                 float(event.get("seconds") or 0.0),
                                 tuple(event.get("depends_on") or ()),
                                 event.get("pattern") or "")
            reported[result.check] = result
            running = None
    done = any(e.get("event") == "done" for e in run.events)
    if running is not None and not done:
        excerpt = _last_line(run.output_tail)
        if run.timed_out:
            status, detail = "timeout", (f"still running after {timeout:g} s: an endless loop, "
                                         f"or a simulation that takes far too many steps?")
        elif run.flooded:
            status, detail = "flood", (f"printed more than {OUTPUT_LIMIT // 1000} kB, so it was "
                                       f"stopped: is there a print() in a loop?")
        else:
            status, detail = "crashed", (f"the process ended (exit status {run.returncode}) "
                                         f"during this check{': ' + excerpt if excerpt else ''}")
        reported[running] = CheckResult(task, running, status, None, detail,
                                        "run the file with python to see what happens",
                                        student, file, run.seconds)
    if "import" in reported:  # import failed, hung, crashed or flooded: nothing else ran
        first, *others = check_labels(task)
        failure = reported["import"]
        failure.check = first
        return [failure] + [CheckResult(task, label, "not run", None, "the file could not be "
                                        "imported", "", student, file) for label in others]
    rows = []
    for label in check_labels(task):
        if label in reported:
            rows.append(reported[label])
        else:
            why = ("an earlier check stopped the process" if not done
                   else "the grader did not get to it")
            rows.append(CheckResult(task, label, "not run", None, why, "", student, file))
    return rows


def _last_line(text: str) -> str:
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    return lines[-1][:200] if lines else ""


def _grade_hidden(submission: Submission, reference: tuple[Path | None, str], root: Path,
                  timeout: float, seed: int, cases: dict[str, int]) -> list[CheckResult]:
    """The function checks of one file run again with the instructor's hidden seed, each
    labelled as its hidden run (the loop check takes no random inputs: not run again)."""
    functions = {c.label for c in checks_for(submission.task).functions}
    if not functions:
        return []
    rows = _grade_one(submission, reference, root, timeout, seed, cases=cases, loop=False)
    hidden = []
    for result in rows:
        if result.check in functions:
            result.check = hidden_label(result.check)
            hidden.append(result)
    return hidden


def _grade_one(submission: Submission, reference: tuple[Path | None, str], root: Path,
               timeout: float, seed: int, *, cases: dict[str, int] | None = None,
               loop: bool = True) -> list[CheckResult]:
    task, student = submission.task, submission.student
    if submission.path is None:
        return [CheckResult(task, label, "missing", None, submission.problem,
                            "name the file as in exercises/ (taskNN_<name>.py)", student)
                for label in check_labels(task)]
    expected, problem = reference
    if expected is None:
        file = display_path(submission.path)
        return [CheckResult(task, label, "error", None, f"cannot grade: {problem}",
                            "a problem of the grader's installation, not of the student",
                            student, file) for label in check_labels(task)]
    with tempfile.TemporaryDirectory(prefix="planar3dof-check-") as scratch:
        run = _run_worker({"task": task, "reference": str(solution_path(task, root)),
                           "student": str(submission.path), "expected": str(expected),
                           "seed": seed, "cases": cases or {}, "loop": loop}, timeout,
                          Path(scratch))
    return _results_of(submission, run, timeout)


def grade(submissions: Sequence[Submission], root: Path, *, jobs: int = 2,
          timeout: float = DEFAULT_TIMEOUT, seed: int = 0,
          progress=None, hidden_seed: int | None = None,
          hidden_cases: Mapping[int, Mapping[str, int]] | None = None) -> list[CheckResult]:
    """Grade every submission in its own process; results in submission order.

    With ``hidden_seed``, every file's function checks run a second time, in
    a process of their own, with that seed (and ``hidden_cases``): these
    results follow the file's others, labelled
    :func:`~planar3dof.course.grading.points.hidden_label`.

    Parameters
    ----------
    submissions : sequence of Submission
        From :func:`find_submissions`.
    root : Path
        The checkout (its ``solutions/`` holds the reference scripts).
    jobs : int
        Worker processes run at the same time.
    timeout : float
        Seconds each file may take for all its checks.
    seed : int
        Seed of the random inputs (the same for every student).
    progress : callable ``progress(submission, results)``, optional
        Called as each file is done (from worker threads, in any order).
    hidden_seed : int, optional
        The instructor's hidden seed (:class:`~planar3dof.course.grading.points.PointsTable`).
    hidden_cases : dict ``{task: {check label: cases}}``, optional
        Cases per function check in the hidden run.
    """
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs}")
    if not timeout > 0:
        raise ValueError(f"timeout must be a positive number of seconds, got {timeout}")
    tasks = sorted({s.task for s in submissions if s.path is not None})
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        references = dict(zip(tasks, pool.map(lambda n: _reference_numbers(n, root, timeout),
                                              tasks)))

        def one(submission: Submission) -> list[CheckResult]:
            reference = references.get(submission.task, (None, ""))
            results = _grade_one(submission, reference, root, timeout, seed)
            if hidden_seed is not None:
                cases = dict((hidden_cases or {}).get(submission.task, {}))
                results += _grade_hidden(submission, reference, root, timeout, hidden_seed,
                                         cases)
            if progress is not None:
                progress(submission, results)
            return results

        return [r for results in pool.map(one, submissions) for r in results]


# --------------------------------------------------------------------------------------
# output


def _brief(results: list[CheckResult]) -> list[CheckResult]:
    """Results with runs of the same unsuccessful status in one task folded into one row."""
    groups: list[list[CheckResult]] = []
    for result in results:
        last = groups[-1][-1] if groups else None
        if (last is not None and result.status == last.status
                and result.status in ("not implemented", "missing", "not run")
                and (last.student, last.task) == (result.student, result.task)):
            groups[-1].append(result)
        else:
            groups.append([result])
    return [group[0] if len(group) == 1 else
            CheckResult(group[0].task, f"{len(group)} checks", group[0].status, None,
                        "; ".join(dict.fromkeys(r.detail for r in group if r.detail)),
                        group[0].hint, group[0].student, group[0].file)
            for group in groups]


def report(results: Sequence[CheckResult], stream=None, *, by_student: bool = False) -> None:
    """Print the grading table: one row per check, or one per student and task."""
    stream = sys.stdout if stream is None else stream
    results = list(results)
    if not results:
        print("nothing to check", file=stream)
        return
    if by_student:
        _report_by_student(results, stream)
    else:
        _report_checks(results, stream)
    passed = sum(r.passed for r in results)
    files = {(r.student, r.task) for r in results}
    complete = sum(all(r.passed for r in results if (r.student, r.task) == f) for f in files)
    print(f"\n{passed} of {len(results)} checks passed; {complete} of {len(files)} "
          f"task file{'s pass' if len(files) != 1 else ' passes'} every check", file=stream)


def _status_text(result: CheckResult) -> str:
    return "pass" if result.passed else result.status.upper()


def _report_checks(results: list[CheckResult], stream) -> None:
    rows = _brief(results)
    check_width = max(len(r.check) for r in rows)  # names are never cut off
    print(f"{'task':>4}  {'check':<{check_width}}  {'result':<15}  {'worst error':>11}  detail",
          file=stream)
    indent = " " * (4 + 2 + check_width + 2 + 15 + 2 + 11 + 2)
    for r in rows:
        error = "" if r.worst_error is None else f"{r.worst_error:.2g}"
        line = (f"{r.task:>4}  {r.check[:check_width]:<{check_width}}  {_status_text(r):<15}  "
                f"{error:>11}  {r.detail}")
        print(line.rstrip(), file=stream)
        if not r.passed and r.hint:
            print(f"{indent}hint: {r.hint}", file=stream)


def _report_by_student(results: list[CheckResult], stream) -> None:
    groups: dict[tuple[str, int], list[CheckResult]] = {}
    for r in results:
        groups.setdefault((r.student, r.task), []).append(r)
    width = max(len(s or "-") for s, _ in groups)
    print(f"{'student':<{width}}  {'task':>4}  {'passed':>6}  first problem", file=stream)
    for (student, task), rows in groups.items():
        passed = sum(r.passed for r in rows)
        failing = next((r for r in rows if not r.passed), None)
        problem = "" if failing is None else (f"{failing.check}: {failing.status} - "
                                              f"{failing.detail}")
        print(f"{student or '-':<{width}}  {task:>4}  {passed:>3}/{len(rows):<2}  "
              f"{problem[:140]}".rstrip(), file=stream)


def summary(results: Iterable[CheckResult], *, seed: int = 0, points=None) -> dict:
    """The results as a JSON-able dict: every check, and totals per student and task.

    With ``points`` (a :class:`~planar3dof.course.grading.points.PointsTable`)
    every result also has its ``score``, ``max_score`` and ``hidden``, and
    every student and task its ``score`` and ``max_score``.
    """
    from ... import __version__

    results = list(results)
    scored = None if points is None else score_checks(results, points, seed=seed)
    students: dict[str, dict] = {}
    rows = []
    for i, r in enumerate(results):
        entry = students.setdefault(r.student, {"passed": 0, "checks": 0, "tasks": {}})
        task = entry["tasks"].setdefault(str(r.task), {"passed": 0, "checks": 0})
        row = r.as_dict()
        for counts in (entry, task):
            counts["checks"] += 1
            counts["passed"] += r.passed
            if scored is not None:
                for key in ("score", "max_score"):
                    counts[key] = round(counts.get(key, 0.0) + getattr(scored[i], key), 2)
        if scored is not None:
            row.update(score=scored[i].score, max_score=scored[i].max_score,
                       hidden=scored[i].hidden)
        rows.append(row)
    extra = {} if points is None else {"points": points.source or "defaults",
                                       "hidden_seed": points.seed is not None}
    return {"planar3dof": __version__, "seed": seed, **extra,
            "passed": all(r.passed for r in results) and bool(results),
            "students": students, "results": rows}
