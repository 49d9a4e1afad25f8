"""Find the files to grade, grade each in a worker process of its own, and report.

:func:`find_submissions` turns the paths of ``planar3dof check`` into
(student, task, file) triples; :func:`grade` runs every file as a job of a
:class:`~planar3dof.course.grading.pool.Pool` (a fresh worker, whose checks
call the student's code in a confined process with a time limit and a limit
on what it may print) and turns whatever happened into one
:class:`~planar3dof.course.grading.checks.CheckResult` per check; :func:`report`
prints the table and :func:`summary` gives the JSON for a learning-management
system."""

from __future__ import annotations

import hashlib
import json
import os
import sys
import tempfile
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ..checkout import display_path, task_file_number
from ..tasks import find_tasks, solution_path
from .checks import CheckResult
from .points import hidden_label, score_checks
from .pool import Job, Pool
from .registry import block_hints, check_labels, checks_for, tasks_with_blanks
from .sandbox import OUTPUT_LIMIT

__all__ = ["Submission", "find_submissions", "grade", "report", "summary",
           "OUTPUT_LIMIT", "DEFAULT_TIMEOUT"]

#: Seconds one file may take for all its checks (``--timeout``).
DEFAULT_TIMEOUT = 120.0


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
# what a job reported


@dataclass
class _WorkerRun:
    """What one job's worker reported, and how the student's process ended."""

    events: list[dict] = field(default_factory=list)
    returncode: int | None = None
    timed_out: bool = False
    flooded: bool = False
    garbled: str = ""
    output_tail: str = ""
    seconds: float = 0.0


def _read_run(folder: Path, report: Mapping, seconds: float) -> _WorkerRun:
    """The events of the job in ``folder``; ``report`` is the pool's word on its worker."""
    run = _WorkerRun(seconds=seconds)
    events_file = folder / "events.jsonl"
    if events_file.is_file():
        for line in events_file.read_text(encoding="utf-8", errors="replace").splitlines():
            try:
                run.events.append(json.loads(line))
            except ValueError:
                break  # a line cut short by a kill
    ended = next((e for e in run.events if e.get("event") == "ended"), None)
    if ended is not None:
        how = ended.get("how")
        run.timed_out, run.flooded = how == "timeout", how == "flood"
        run.garbled = str(ended.get("detail") or "the process sent what the grader cannot read"
                          ) if how == "garbled" else ""
        run.returncode = ended.get("returncode")
        detail = str(ended.get("detail") or "")
        run.output_tail = str(ended.get("output_tail") or "") + (
            f"\n{detail}" if how == "crashed" and detail else "")
    elif not any(e.get("event") == "done" for e in run.events):  # the worker itself died
        run.timed_out = bool(report.get("killed"))
        run.returncode = report.get("status")
        log = folder / "worker.log"
        run.output_tail = log.read_text(encoding="utf-8", errors="replace")[-1000:] \
            if log.is_file() else ""
    return run


# --------------------------------------------------------------------------------------
# what the reference gives, computed once per task and cached under build/: the numbers
# of its quick run, and its function checks' cases for each seed ("books")


def _package_digest() -> str:
    """Digest of the package sources (the library included) and the versions they run on."""
    import numpy
    import scipy

    package = Path(__file__).resolve().parents[2]  # all of planar3dof
    digest = hashlib.sha256()
    for source in sorted(package.rglob("*.py")):
        digest.update(source.read_bytes())
    digest.update(f"{numpy.__version__} {scipy.__version__} {sys.version}".encode())
    return digest.hexdigest()


@dataclass
class _Reference:
    """Where one task's reference results are: ``numbers`` (the quick run's) and ``books``
    (seed name to the file of the cases), or ``problem``, why there are none; ``hints``,
    the :func:`~planar3dof.course.grading.registry.block_hints` of its script."""

    numbers: Path | None = None
    books: dict[str, Path] = field(default_factory=dict)
    problem: str = ""
    hints: dict[str, str] = field(default_factory=dict)


def _cache_file(task: int, root: Path, what: str) -> Path:
    return root / "build" / "grader" / f"task{task:02d}-{what}.json"


def _cached(target: Path, key: str) -> bool:
    try:
        return json.loads(target.read_text(encoding="utf-8"))["key"] == key
    except (OSError, ValueError, KeyError, TypeError):
        return False


def _remembered(target: Path, key: str, name: str, compute, *args):
    """``compute(*args)``, stored in ``target`` with ``key`` (see :func:`_store`); read from
    there while the key is the same. For what parsing the task scripts would cost every
    grading command (about half a second for all of them); where ``target`` cannot be
    written, computed every time."""
    try:
        stored = json.loads(target.read_text(encoding="utf-8"))
        if stored["key"] == key:
            return stored[name]
    except (OSError, ValueError, KeyError, TypeError):
        pass
    value = compute(*args)
    try:
        _store(target, key, name, value)
    except OSError:  # a read-only checkout: only slower
        pass
    return value


def _store(target: Path, key: str, name: str, value) -> None:
    """Write ``{"key": key, name: value}`` to ``target`` whole (a temporary file, renamed)."""
    target.parent.mkdir(parents=True, exist_ok=True)
    temporary = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    temporary.write_text(json.dumps({"key": key, name: value}), encoding="utf-8")
    os.replace(temporary, target)


def _book_file(task: int, root: Path, key: str, seed: int,
               cases: Mapping[str, int]) -> tuple[Path, str]:
    """``(file, key)`` of the cached cases of one seed (and numbers of cases per check):
    one file per seed, its content's key that of the reference as well."""
    seeded = json.dumps([int(seed), sorted(dict(cases).items())])
    name = hashlib.sha256(seeded.encode()).hexdigest()[:16]
    return (_cache_file(task, root, f"cases-{name}"),
            hashlib.sha256(f"{key} {seeded}".encode()).hexdigest())


def _references(tasks: Sequence[int], root: Path, timeout: float, pool: Pool, base: Path,
                seeds: Mapping[str, tuple[int, Mapping[int, Mapping[str, int]]]],
                ) -> dict[int, _Reference]:
    """Every task's reference results: from the cache, or computed now (in parallel).

    ``seeds`` maps a name (``"seed"``, ``"hidden"``) to the seed and, per task,
    the numbers of cases of the checks that have other than their own.
    """
    package = _package_digest()
    found: dict[int, _Reference] = {}
    work = []
    for task in tasks:
        script = solution_path(task, root)
        if script is None:
            found[task] = _Reference(problem=f"there is no reference script for task {task} "
                                             f"in {root / 'solutions'}")
            continue
        key = hashlib.sha256(script.read_bytes() + package.encode()).hexdigest()
        found[task] = reference = _Reference(hints=_remembered(
            _cache_file(task, root, "hints"), key, "hints", block_hints,
            script.read_text(encoding="utf-8")))
        numbers = _cache_file(task, root, "reference")
        if _cached(numbers, key):
            reference.numbers = numbers
        books = []
        for name, (seed, cases) in seeds.items():
            target, book_key = _book_file(task, root, key, seed, cases.get(task, {}))
            if _cached(target, book_key):
                reference.books[name] = target
            else:
                books.append([name, seed, dict(cases.get(task, {})), str(target), book_key])
        if reference.numbers is None or books:
            job = {"task": task, "student": None, "reference": str(script),
                   "numbers": reference.numbers is None,
                   "books": [[name, seed, cases] for name, seed, cases, _, _ in books]}
            folder = _job_folder(base, 90000 + task, job)
            work.append(Job(folder / "job.json", max(timeout, 300.0),
                            (task, key, books, time.monotonic())))

    def finished(job: Job, report: Mapping) -> None:
        task, key, books, started = job.tag
        run = _read_run(job.file.parent, report, time.monotonic() - started)
        reference = found[task]
        for event in run.events:
            if event.get("event") == "numbers":
                reference.numbers = _cache_file(task, root, "reference")
                _store(reference.numbers, key, "numbers", event["numbers"])
            elif event.get("event") == "book":
                name, _, _, target, book_key = next(b for b in books if b[0] == event["name"])
                _store(Path(target), book_key, "book", event["book"])
                reference.books[name] = Path(target)
        if reference.numbers is None or len(reference.books) < len(seeds):
            why = "timed out" if run.timed_out else f"failed: {_last_line(run.output_tail)}"
            reference.problem = f"the reference run of task {task} {why}"

    pool.run(work, finished)
    return found


# --------------------------------------------------------------------------------------
# grading


def _results_of(submission: Submission, run: _WorkerRun, timeout: float,
                labels: Sequence[str]) -> list[CheckResult]:
    """One result per check of ``labels``, whatever the worker managed to report."""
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
        elif run.garbled:
            status, detail = "crashed", (f"the file's process sent the grader something it "
                                         f"cannot read ({run.garbled[:200]})")
        else:
            code = "" if run.returncode is None else f" (exit status {run.returncode})"
            status, detail = "crashed", (f"the process ended{code} during this check"
                                         f"{': ' + excerpt if excerpt else ''}")
        reported[running] = CheckResult(task, running, status, None, detail,
                                        "run the file with python to see what happens",
                                        student, file, run.seconds)
    if "import" in reported:  # import failed, hung, crashed or flooded: nothing else ran
        first, *others = labels
        failure = reported["import"]
        failure.check = first
        return [failure] + [CheckResult(task, label, "not run", None, "the file could not be "
                                        "imported", "", student, file) for label in others]
    rows = []
    for label in labels:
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


def _labels(task: int, hidden: bool) -> list[str]:
    """The checks of a task file, the hidden runs of its function checks last."""
    labels = check_labels(task)
    if hidden:
        labels += [hidden_label(c.label) for c in checks_for(task).functions]
    return labels


def _script_imports(root: Path, tasks: Sequence[int]) -> list[str]:
    """The modules the reference scripts of ``tasks`` import (for the pool to pre-import),
    cached under ``build/grader/`` with the scripts' digest."""
    sources = [path.read_text(encoding="utf-8") for path in
               (solution_path(task, root) for task in tasks) if path is not None]
    key = hashlib.sha256("\0".join(sources).encode()).hexdigest()
    return _remembered(root / "build" / "grader" / "imports.json", key, "modules",
                       _imported_modules, sources)


def _imported_modules(sources: Sequence[str]) -> list[str]:
    """The modules the Python ``sources`` import, sorted."""
    import ast

    modules: set[str] = set()
    for source in sources:
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, ast.Import):
                modules.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                modules.add(node.module)
                modules.update(f"{node.module}.{alias.name}" for alias in node.names)
    return sorted(m for m in modules if m.split(".")[0] != "__future__")


def _job_folder(base: Path, number: int, job: dict, secret: dict | None = None) -> Path:
    """A job's folder: ``job.json`` (what the student's process may know: it is a copy of
    the worker as it was when reading it) and ``secret.json`` (the reference, the
    expected numbers, the seeds), both readable by the grader only."""
    folder = base / f"job{number:05d}"
    folder.mkdir(mode=0o711)  # the student's scratch folder inside it, nothing else, is theirs
    for name, content in (("job.json", job), ("secret.json", secret or {})):
        (folder / name).write_text(json.dumps(content), encoding="utf-8")
        os.chmod(folder / name, 0o600)
    return folder


def grade(submissions: Sequence[Submission], root: Path, *, jobs: int = 2,
          timeout: float = DEFAULT_TIMEOUT, seed: int = 0,
          progress=None, hidden_seed: int | None = None,
          hidden_cases: Mapping[int, Mapping[str, int]] | None = None,
          fork: bool | None = None) -> list[CheckResult]:
    """Grade every submission; results in submission order.

    Each file is graded by a fresh worker process (:mod:`~planar3dof.course.grading.pool`)
    whose checks call the student's code in a confined process of its own
    (:mod:`~planar3dof.course.grading.sandbox`) with a time limit and a limit
    on what it may print. Every process has ended when this returns.

    With ``hidden_seed``, every file's function checks run a second time with
    that seed (and ``hidden_cases``): these results follow the file's others,
    labelled :func:`~planar3dof.course.grading.points.hidden_label`.

    Parameters
    ----------
    submissions : sequence of Submission
        From :func:`find_submissions`.
    root : Path
        The checkout (its ``solutions/`` holds the reference scripts).
    jobs : int
        Files graded at the same time.
    timeout : float
        Seconds each file may take for all its checks.
    seed : int
        Seed of the random inputs (the same for every student).
    progress : callable ``progress(submission, results)``, optional
        Called as each file is done, in the order they finish.
    hidden_seed : int, optional
        The instructor's hidden seed (:class:`~planar3dof.course.grading.points.PointsTable`).
    hidden_cases : dict ``{task: {check label: cases}}``, optional
        Cases per function check in the hidden run.
    fork : bool, optional
        Fork workers from a pre-imported process (default where the platform
        can); ``False`` starts a fresh interpreter per process.
    """
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs}")
    if not timeout > 0:
        raise ValueError(f"timeout must be a positive number of seconds, got {timeout}")
    tasks = sorted({s.task for s in submissions if s.path is not None})
    results: dict[int, list[CheckResult]] = {}
    with tempfile.TemporaryDirectory(prefix="planar3dof-grade-") as base:
        base = Path(base)
        os.chmod(base, 0o711)
        # the imports of every task's script, not only these: one pre-imported process
        # then serves every call of grade() (see pool._Server)
        pool = Pool(jobs, _script_imports(root, [t.number for t in find_tasks(root)]), base,
                    fork=fork)
        seeds = {"seed": (seed, {})}
        if hidden_seed is not None:
            seeds["hidden"] = (hidden_seed, dict(hidden_cases or {}))
        references = _references(tasks, root, timeout, pool, base, seeds)
        work = []
        for i, submission in enumerate(submissions):
            labels = _labels(submission.task, hidden_seed is not None)
            found = references.get(submission.task, _Reference())
            if submission.path is None or found.problem:
                results[i] = _not_graded(submission, labels, found.problem)
                continue
            job = {"task": submission.task, "student": str(submission.path),
                   "timeout": timeout, "fork": pool.fork, "modules": pool.modules}
            reference = solution_path(submission.task, root)
            secret = {"reference": str(reference), "hints": found.hints,
                      "expected": str(found.numbers), "seed": seed, "hidden_seed": hidden_seed,
                      "cases": dict((hidden_cases or {}).get(submission.task, {})),
                      "books": {name: str(path) for name, path in found.books.items()}}
            folder = _job_folder(base, i, job, secret)
            work.append(Job(folder / "job.json", timeout + 60.0, (i, labels, time.monotonic())))

        def finished(job: Job, report: Mapping) -> None:
            i, labels, started = job.tag
            run = _read_run(job.file.parent, report, time.monotonic() - started)
            results[i] = _results_of(submissions[i], run, timeout, labels)
            if progress is not None:
                progress(submissions[i], results[i])

        for i, rows in list(results.items()):  # nothing to run: reported first
            if progress is not None:
                progress(submissions[i], rows)
        pool.run(work, finished)
    return [r for i in range(len(submissions)) for r in results[i]]


def _not_graded(submission: Submission, labels: Sequence[str], problem: str) -> list[CheckResult]:
    task, student = submission.task, submission.student
    if submission.path is None:
        return [CheckResult(task, label, "missing", None, submission.problem,
                            "name the file as in exercises/ (taskNN_<name>.py)", student)
                for label in labels]
    return [CheckResult(task, label, "error", None, f"cannot grade: {problem}",
                        "a problem of the grader's installation, not of the student", student,
                        display_path(submission.path)) for label in labels]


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
