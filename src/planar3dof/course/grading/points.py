"""Points of every check: the one place that says what a task and each of its checks is worth.

Defaults: every task that has checks is worth :data:`DEFAULT_TASK_POINTS`, split
equally over its checks (its function checks and the closed-loop check). An
instructor overrides this with a TOML file (``planar3dof check --points FILE``)::

    points = 10            # every task not listed below (optional)
    seed = 48213           # the instructor's hidden seed (optional, not 0)
    hidden_share = 0.5     # share of a function check's points on its hidden cases

    [task05]
    points = 20            # this task's weight
    cases = 20             # cases per function check in the hidden run (or a table by check)

    [task05.checks]        # relative weights of the checks within the task (default 1 each)
    "joint_gains()" = 2
    "closed loop" = 1      # the loop check, by its short name or as the report shows it

Scores are whole hundredths of a point: a task's points are split over its
checks by largest remainder, so that the checks' points add up to the task's
exactly (10 over three checks: 3.34, 3.33, 3.33). A check scores its points if
it passes and 0 otherwise: a check stops at its first failing case, so there
is no count of cases passed to give partial credit for.

Hidden checks. Students run ``planar3dof check`` with the seed
:data:`STUDENT_SEED` (0). With ``seed = N`` in the points file, the grader
runs every function check a second time with seed ``N`` (and ``cases``, if
given): these results are the hidden checks, named ``<check> (hidden cases)``
(:func:`hidden_label`). A function check's points are then split between its
visible seed-0 run and its hidden run (``hidden_share``, default one half);
the closed-loop check takes no random inputs, so it has no hidden run. In
Gradescope's results the hidden checks, and every function check graded with
a seed other than 0, are shown ``after_due_date``: students see their seed-0
results at once and the hidden ones after the due date.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from .checks import LOOP_LABEL, CheckResult, FunctionCheck
from .registry import check_labels, checks_for, tasks_with_blanks

__all__ = ["DEFAULT_TASK_POINTS", "STUDENT_SEED", "HIDDEN_SUFFIX", "PointsTable",
           "ScoredCheck", "load_points", "points_table", "hidden_label", "base_label",
           "is_hidden", "score_checks", "task_scores", "with_cases"]

#: Points of every task unless the points file says otherwise.
DEFAULT_TASK_POINTS = 10.0
#: The seed students grade their own files with (``planar3dof check`` without ``--seed``).
STUDENT_SEED = 0
#: Appended to a check's label for its run with the instructor's hidden seed.
HIDDEN_SUFFIX = " (hidden cases)"
#: Short name of the loop check accepted in a points file.
LOOP_ALIAS = "closed loop"
_DEFAULT_SHARE = 0.5


def hidden_label(label: str) -> str:
    """The label of the run of ``label`` with the hidden seed: ``"f() (hidden cases)"``."""
    return label + HIDDEN_SUFFIX


def is_hidden(label: str) -> bool:
    """Whether ``label`` names a check's hidden run (see :func:`hidden_label`)."""
    return label.endswith(HIDDEN_SUFFIX)


def base_label(label: str) -> str:
    """The check's own label, without the mark of a hidden run."""
    return label[:-len(HIDDEN_SUFFIX)] if is_hidden(label) else label


def with_cases(functions: Iterable[FunctionCheck],
               cases: Mapping[str, int] | None) -> tuple[FunctionCheck, ...]:
    """``functions`` with the number of cases of each check named in ``cases`` (by label)
    replaced: the hidden run's extra cases (:attr:`PointsTable.cases`)."""
    cases = dict(cases or {})
    return tuple(replace(c, cases=int(cases[c.label])) if c.label in cases else c
                 for c in functions)


def _split(total: int, weights: Sequence[float]) -> list[int]:
    """``total`` hundredths split in proportion to ``weights`` (largest remainder, ties to
    the earlier check), so that the parts add up to ``total`` exactly."""
    weight_sum = float(sum(weights))
    if total == 0 or weight_sum == 0:
        return [0] * len(weights)
    exact = [total * w / weight_sum for w in weights]
    parts = [math.floor(x) for x in exact]
    order = sorted(range(len(weights)), key=lambda i: (-(exact[i] - parts[i]), i))
    for i in order[:total - sum(parts)]:
        parts[i] += 1
    return parts


@dataclass(frozen=True)
class PointsTable:
    """Points of every check of every task, in hundredths of a point.

    Attributes
    ----------
    checks : dict ``{task: {label: hundredths}}``
        Each task's checks (labels as the report shows them, in check
        order) and their points; a task's points are the sum.
    seed : int or None
        The instructor's hidden seed (never :data:`STUDENT_SEED`); ``None``
        for no hidden run.
    hidden_share : float
        Share of a function check's points on its hidden run, in [0, 1].
    cases : dict ``{task: {label: int}}``
        Cases per function check in the hidden run, where the file sets them.
    source : str
        The points file, or ``""`` for the defaults.
    """

    checks: dict[int, dict[str, int]]
    seed: int | None = None
    hidden_share: float = _DEFAULT_SHARE
    cases: dict[int, dict[str, int]] = field(default_factory=dict)
    source: str = ""

    def task_points(self, task: int) -> float:
        """Points of ``task``, in points."""
        return sum(self._task(task).values()) / 100

    def check_points(self, task: int, label: str) -> float:
        """Points of the check ``label`` of ``task`` (visible and hidden runs together)."""
        checks = self._task(task)
        base = base_label(label)
        if base not in checks:
            raise ValueError(f"task {task} has no check {base!r}; its checks are "
                             f"{', '.join(map(repr, checks))}")
        return checks[base] / 100

    def _task(self, task: int) -> dict[str, int]:
        if task not in self.checks:
            raise ValueError(f"no points for task {task}: the tasks with checks are "
                             f"{_numbers(self.checks)}")
        return self.checks[task]


def _numbers(tasks: Iterable[int]) -> str:
    return ", ".join(str(t) for t in sorted(tasks))


def points_table(tasks: Iterable[int], *, default: float = DEFAULT_TASK_POINTS,
                 task_points: Mapping[int, float] | None = None,
                 weights: Mapping[int, Mapping[str, float]] | None = None,
                 seed: int | None = None, hidden_share: float = _DEFAULT_SHARE,
                 cases: Mapping[int, Mapping[str, int]] | None = None,
                 source: str = "") -> PointsTable:
    """The points of the checks of ``tasks``: each task's points split by its checks' weights.

    Parameters
    ----------
    tasks : iterable of int
        The tasks with checks (e.g. :func:`~planar3dof.course.grading.tasks_with_blanks`).
    default : float
        Points of a task not in ``task_points``.
    task_points : dict ``{task: points}``, optional
    weights : dict ``{task: {label: weight}}``, optional
        Relative weights of a task's checks (labels as :func:`load_points`
        resolves them); a check not named weighs 1.

    Raises
    ------
    ValueError
        For a negative or non-finite number of points or weight, or a task
        with points whose checks all weigh 0.
    """
    task_points, weights = dict(task_points or {}), dict(weights or {})
    table: dict[int, dict[str, int]] = {}
    for task in sorted(set(tasks)):
        points = task_points.get(task, default)
        if not (math.isfinite(points) and points >= 0):
            raise ValueError(f"task {task}: points must be a number >= 0, got {points!r}")
        labels = check_labels(task)
        given = weights.get(task, {})
        share = [float(given.get(label, 1.0)) for label in labels]
        if any(not (math.isfinite(w) and w >= 0) for w in share):
            raise ValueError(f"task {task}: check weights must be numbers >= 0, got {given}")
        if points > 0 and sum(share) == 0:
            raise ValueError(f"task {task} has {points:g} points but every check weighs 0")
        table[task] = dict(zip(labels, _split(round(points * 100), share)))
    if not (0.0 <= hidden_share <= 1.0):
        raise ValueError(f"hidden_share must be between 0 and 1, got {hidden_share!r}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)
                             or seed == STUDENT_SEED):
        raise ValueError(f"seed must be an integer other than {STUDENT_SEED} (the students' "
                         f"seed), got {seed!r}")
    return PointsTable(table, seed, float(hidden_share),
                       {t: dict(c) for t, c in (cases or {}).items()}, source)


def _read_toml(path: Path) -> dict:
    try:
        import tomllib
    except ImportError:  # Python 3.10
        try:
            import tomli as tomllib
        except ImportError:
            raise ValueError(f"--points {path}: reading TOML needs Python 3.11 or the package "
                             f"tomli (pip install tomli)") from None
    try:
        with open(path, "rb") as handle:
            return tomllib.load(handle)
    except FileNotFoundError:
        raise ValueError(f"--points {path}: no such file") from None
    except IsADirectoryError:
        raise ValueError(f"--points {path}: is a folder, expected a TOML file") from None
    except tomllib.TOMLDecodeError as exc:  # the message names line and column
        raise ValueError(f"--points {path}: not valid TOML: {exc}") from None


_TOP_KEYS = ("points", "seed", "hidden_share")
_TASK_KEYS = ("points", "checks", "cases")


def _number(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{where} must be a number, got {value!r}")
    return float(value)


def load_points(path: str | Path, root: str | Path) -> PointsTable:
    """The points table of a TOML points file (see the module's docstring for the format).

    Parameters
    ----------
    path : str or Path
        The points file.
    root : str or Path
        The checkout: its tasks with blanks are the tasks a file may name.

    Raises
    ------
    ValueError
        Naming the file: a missing file, bad TOML (with its line), an
        unknown key, task or check (listing the valid ones), a bad value.
    """
    path = Path(path).expanduser()
    data = _read_toml(path)
    where = f"--points {path}"
    valid = tasks_with_blanks(root)
    task_points: dict[int, float] = {}
    weights: dict[int, dict[str, float]] = {}
    cases: dict[int, dict[str, int]] = {}
    try:
        for key, value in data.items():
            match = re.fullmatch(r"task(\d+)", key)
            if match is None:
                if key not in _TOP_KEYS:
                    raise ValueError(f"unknown key {key!r}: expected {', '.join(_TOP_KEYS)} "
                                     f"or a table [taskNN]")
                continue
            task = int(match.group(1))
            if task not in valid:
                raise ValueError(f"unknown task [{key}]: the tasks with checks are "
                                 f"{_numbers(valid)}")
            if not isinstance(value, dict):
                raise ValueError(f"{key} must be a table [{key}], got {value!r}")
            _task_entry(task, key, value, task_points, weights, cases)
        default = _number(data.get("points", DEFAULT_TASK_POINTS), "points")
        share = _number(data.get("hidden_share", _DEFAULT_SHARE), "hidden_share")
        return points_table(valid, default=default, task_points=task_points, weights=weights,
                            seed=data.get("seed"), hidden_share=share, cases=cases,
                            source=str(path))
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None


def _task_entry(task: int, key: str, entry: dict, task_points: dict, weights: dict,
                cases: dict) -> None:
    unknown = [k for k in entry if k not in _TASK_KEYS]
    if unknown:
        raise ValueError(f"[{key}] has an unknown key {unknown[0]!r}: expected "
                         f"{', '.join(_TASK_KEYS)}")
    if "points" in entry:
        task_points[task] = _number(entry["points"], f"[{key}] points")
    labels = check_labels(task)
    functions = [c.label for c in checks_for(task).functions]
    if "checks" in entry:
        if not isinstance(entry["checks"], dict):
            raise ValueError(f"[{key}] checks must be a table of weights by check name")
        weights[task] = {_resolve(name, labels, f"{key}.checks"):
                         _number(w, f"[{key}.checks] {name!r}")
                         for name, w in entry["checks"].items()}
    if "cases" in entry:
        given = entry["cases"]
        table = given if isinstance(given, dict) else {label: given for label in functions}
        cases[task] = {}
        for name, count in table.items():
            label = _resolve(name, functions, f"{key}.cases")
            if isinstance(count, bool) or not isinstance(count, int) or count < 1:
                raise ValueError(f"[{key}] cases must be a positive integer, got {count!r}")
            cases[task][label] = count


def _resolve(name: str, labels: Sequence[str], key: str) -> str:
    """The label a points file means by ``name`` (``"closed loop"`` for the loop check)."""
    if name == LOOP_ALIAS and LOOP_LABEL in labels:
        return LOOP_LABEL
    if name in labels:
        return name
    shown = [LOOP_ALIAS if label == LOOP_LABEL else label for label in labels]
    raise ValueError(f"[{key}] has no check {name!r}; the checks are "
                     f"{', '.join(map(repr, shown)) or '(none)'}")


@dataclass(frozen=True)
class ScoredCheck:
    """One check's result with its points.

    Attributes
    ----------
    result : CheckResult
    max_score, score : float
        Its points, and what it scored (its points if it passed, else 0).
    hidden : bool
        Whether it is a hidden check (a run with a seed other than the students').
    """

    result: CheckResult
    max_score: float
    score: float
    hidden: bool


def score_checks(results: Iterable[CheckResult], table: PointsTable, *,
                 seed: int = STUDENT_SEED) -> list[ScoredCheck]:
    """The points of every result, in the order given.

    A check's points go to its one run; where a student's task has both the
    visible run and the hidden run (:func:`hidden_label`) of a check,
    ``table.hidden_share`` of them go to the hidden run and the rest to the
    visible one. ``seed`` is the seed of the visible run: if it is not
    :data:`STUDENT_SEED`, every function check of that run is hidden too.
    """
    results = list(results)
    runs: dict[tuple[str, int, str], int] = {}
    for r in results:
        key = (r.student, r.task, base_label(r.check))
        runs[key] = runs.get(key, 0) + 1
    scored = []
    for r in results:
        total = round(table.check_points(r.task, r.check) * 100)
        if runs[(r.student, r.task, base_label(r.check))] > 1:
            hidden_part = round(total * table.hidden_share)
            total = hidden_part if is_hidden(r.check) else total - hidden_part
        hidden = is_hidden(r.check) or (seed != STUDENT_SEED and r.check != LOOP_LABEL)
        scored.append(ScoredCheck(r, total / 100, total / 100 if r.passed else 0.0, hidden))
    return scored


def task_scores(results: Iterable[CheckResult], table: PointsTable, *,
                seed: int = STUDENT_SEED) -> dict[str, dict[int, float]]:
    """``{student: {task: score}}`` for every student and task in ``results``, in points."""
    scores: dict[str, dict[int, float]] = {}
    for s in score_checks(results, table, seed=seed):
        tasks = scores.setdefault(s.result.student, {})
        tasks[s.result.task] = round(tasks.get(s.result.task, 0.0) + s.score, 2)
    return scores
