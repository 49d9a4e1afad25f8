"""A class's grades: the gradebook CSV, Gradescope's results.json, and the class summary.

All three are built from the grader's
:class:`~planar3dof.course.grading.checks.CheckResult` list and a
:class:`~planar3dof.course.grading.points.PointsTable`, after every worker
process has ended; files are written atomically (a temporary file in the
same folder, then :func:`os.replace`), so that a reader never sees half a
file and an interrupted run leaves the old file as it was.

* :func:`write_gradebook`: one row per student, sorted, with the columns
  ``student, score, max_score, task01, task02, ...`` (one per graded task).
* :func:`gradescope_results` / :func:`write_gradescope`: Gradescope's
  results format, a top-level ``score`` and one entry of ``tests`` per check
  (``name``, ``score``, ``max_score``, ``status``, ``output``,
  ``visibility``, ``execution_time``); the tests' scores add up to
  ``score``. Hidden checks (:func:`~planar3dof.course.grading.points.score_checks`)
  are ``"after_due_date"``, the others ``"visible"``.
* :func:`class_summary`: mean and median score and each task's pass rate.
"""

from __future__ import annotations

import csv
import io
import json
import statistics
from collections.abc import Iterable
from pathlib import Path

from ...files import atomic_write_text
from .checks import CheckResult
from .points import STUDENT_SEED, PointsTable, ScoredCheck, score_checks

__all__ = ["atomic_write_text", "gradebook_rows", "write_gradebook", "gradescope_results",
           "write_gradescope", "class_summary"]


def _text(points: float) -> str:
    """Points for a file: ``10``, ``3.33``, ``2.5``."""
    text = f"{points:.2f}".rstrip("0").rstrip(".")
    return "0" if text == "-0" else text


def _by_student(scored: Iterable[ScoredCheck]) -> dict[str, list[ScoredCheck]]:
    groups: dict[str, list[ScoredCheck]] = {}
    for s in scored:
        groups.setdefault(s.result.student, []).append(s)
    return dict(sorted(groups.items()))


def gradebook_rows(results: Iterable[CheckResult], table: PointsTable, *,
                   seed: int = STUDENT_SEED) -> list[dict[str, str]]:
    """The gradebook: one dict per student (sorted), with the columns of :func:`write_gradebook`.

    The task columns are the tasks found in ``results`` (every student's
    folder is graded for the same tasks, so a student without a file for a
    task has its checks as ``missing``, scoring 0); ``max_score`` is the sum
    of those tasks' points.
    """
    scored = score_checks(results, table, seed=seed)
    tasks = sorted({s.result.task for s in scored})
    max_score = sum(round(table.task_points(t) * 100) for t in tasks) / 100
    rows = []
    for student, checks in _by_student(scored).items():
        per_task = dict.fromkeys(tasks, 0)
        for s in checks:
            per_task[s.result.task] += round(s.score * 100)
        row = {"student": student, "score": _text(sum(per_task.values()) / 100),
               "max_score": _text(max_score)}
        row.update({f"task{t:02d}": _text(v / 100) for t, v in per_task.items()})
        rows.append(row)
    return rows


def write_gradebook(path: str | Path, results: Iterable[CheckResult], table: PointsTable, *,
                    seed: int = STUDENT_SEED) -> Path:
    """Write :func:`gradebook_rows` to the CSV file ``path`` (atomically)."""
    rows = gradebook_rows(results, table, seed=seed)
    columns = list(rows[0]) if rows else ["student", "score", "max_score"]
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return atomic_write_text(path, buffer.getvalue())


def _output(result: CheckResult) -> str:
    lines = ["passed" if result.passed else result.status.upper()]
    if result.detail:
        lines.append(result.detail)
    if result.hint and not result.passed:
        lines.append(f"hint: {result.hint}")
    if result.file:
        lines.append(f"file: {result.file}")
    return "\n".join(lines)


def gradescope_results(results: Iterable[CheckResult], table: PointsTable, *,
                       seed: int = STUDENT_SEED) -> dict:
    """Gradescope's results for the checks of one student.

    Returns
    -------
    dict
        ``{"score", "execution_time", "output", "tests": [...]}``, one test
        per check named ``"Task NN: <check>"``; ``score`` is the sum of the
        tests' scores (both rounded to hundredths of a point).
    """
    scored = score_checks(results, table, seed=seed)
    students = {s.result.student for s in scored}
    if len(students) > 1:
        raise ValueError(f"results must be of one student, got {len(students)}: "
                         f"{', '.join(sorted(students))}")
    tests = [{"name": f"Task {s.result.task:02d}: {s.result.check}",
              "score": round(s.score, 2), "max_score": round(s.max_score, 2),
              "status": "passed" if s.result.passed else "failed",
              "output": _output(s.result),
              "visibility": "after_due_date" if s.hidden else "visible",
              "execution_time": round(s.result.seconds, 3)} for s in scored]
    score = round(sum(round(t["score"] * 100) for t in tests) / 100, 2)
    visible = [t for t in tests if t["visibility"] == "visible"]
    passed = sum(t["status"] == "passed" for t in visible)
    hidden = len(tests) - len(visible)
    output = f"{passed} of {len(visible)} checks passed"
    if hidden:
        output += f"; {hidden} hidden check{'s' if hidden != 1 else ''} shown after the due date"
    return {"score": score, "execution_time": round(sum(s.result.seconds for s in scored), 3),
            "output": output, "tests": tests}


def write_gradescope(path: str | Path, results: Iterable[CheckResult], table: PointsTable, *,
                     seed: int = STUDENT_SEED, folder: bool = False) -> list[Path]:
    """Write Gradescope's results: to the file ``path``, or with ``folder`` one
    ``<student>.json`` per student into the folder ``path`` (created if its parent exists).

    Raises
    ------
    ValueError
        If ``path`` is a folder where a file is needed or the other way round,
        or, without ``folder``, the results are of several students.
    """
    path = Path(path).expanduser()
    groups: dict[str, list[CheckResult]] = {}
    for r in results:
        groups.setdefault(r.student, []).append(r)
    if not folder:
        results_json = gradescope_results([r for g in groups.values() for r in g], table,
                                          seed=seed)
        return [atomic_write_text(path, json.dumps(results_json, indent=1) + "\n")]
    if path.exists() and not path.is_dir():
        raise ValueError(f"{path} is a file; for a class it must be a folder (one "
                         f"<student>.json each)")
    if not path.parent.is_dir():
        raise ValueError(f"the folder {path.parent} of {path.name} does not exist")
    path.mkdir(exist_ok=True)
    written = []
    for student, rows in sorted(groups.items()):
        name = student or "submission"
        results_json = gradescope_results(rows, table, seed=seed)
        written.append(atomic_write_text(path / f"{name}.json",
                                         json.dumps(results_json, indent=1) + "\n"))
    return written


def class_summary(results: Iterable[CheckResult], table: PointsTable, *,
                  seed: int = STUDENT_SEED) -> list[str]:
    """Lines that sum up a class: mean and median score, and each task's pass rate.

    A student passes a task if every check of it passed (hidden ones included).
    """
    results = list(results)
    rows = gradebook_rows(results, table, seed=seed)
    if not rows:
        return ["no students graded"]
    scores = [float(r["score"]) for r in rows]
    lines = [f"{len(rows)} student{'s' if len(rows) != 1 else ''}: mean "
             f"{statistics.fmean(scores):.2f}, median {statistics.median(scores):.2f} of "
             f"{rows[0]['max_score']} points"]
    passed: dict[int, dict[str, bool]] = {}
    for r in results:
        by_student = passed.setdefault(r.task, {})
        by_student[r.student] = by_student.get(r.student, True) and r.passed
    for task, by_student in sorted(passed.items()):
        count = sum(by_student.values())
        mean = statistics.fmean(float(r[f"task{task:02d}"]) for r in rows)
        lines.append(f"  task {task:02d}: {count} of {len(by_student)} pass every check "
                     f"({100 * count / len(by_student):.0f}%), mean {mean:.2f} of "
                     f"{_text(table.task_points(task))}")
    return lines
