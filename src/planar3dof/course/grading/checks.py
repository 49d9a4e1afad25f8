"""What the grader checks in one task script, and how one check is judged.

A task's checks (:class:`TaskChecks`) are of two kinds:

* a :class:`FunctionCheck` calls one function of the student's script and
  the same function of the reference script on the same seeded random inputs
  and compares what they return (types, shapes, values, symmetry);
* the loop check runs the student's ``main(quick=True)`` and compares the
  numbers it returns with those of the reference's quick run.

Both run in the process of :mod:`planar3dof.course.grading.worker`; the functions
here never catch what the student's code does to the process (a hang, an
``os._exit``), only exceptions, including ``SystemExit``.
"""

from __future__ import annotations

import sys
import traceback
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np

from ..numbers import LABELS, is_records, walk_numbers

__all__ = ["FunctionCheck", "TaskChecks", "CheckResult", "STATUSES", "LOOP_LABEL", "compare",
           "run_function_check", "run_loop_check", "loop_numbers"]

#: Name of the loop check in the table.
LOOP_LABEL = "closed loop (quick run of main)"
#: Every status a check can end with; only ``"pass"`` passes.
STATUSES = ("pass", "fail", "not implemented", "error", "timeout", "crashed", "flood",
            "missing", "not run")


@dataclass(frozen=True)
class FunctionCheck:
    """Compare one function of the student's script with the reference's.

    Attributes
    ----------
    function : str
        Name of a top-level function of the task script.
    inputs : callable ``inputs(rng) -> tuple``
        One random case: the positional arguments, drawn from the seeded
        ``numpy.random.Generator``. Each case is drawn twice from the same
        generator state, once for each call, so that neither function can
        change the other's inputs (and the inputs need not be copyable).
    call : callable ``call(function, *args) -> output``, optional
        How to call it, e.g. build a controller and evaluate it at a state;
        default ``function(*args)``.
    name : str, optional
        Name of the check in the table (default: ``function()``).
    cases : int
        Number of random cases.
    rtol, atol : float
        A value passes if ``|got - expected| <= atol + rtol * |expected|``.
    symmetric : bool
        Every square matrix returned must be symmetric (Problem 2.2.3 asks
        for a symmetric damping matrix, for instance).
    hint : str
        What a failure most often means, in one sentence; the table adds the
        lab problem of the function's solution block.
    """

    function: str
    inputs: Callable[[np.random.Generator], tuple]
    call: Callable | None = None
    name: str | None = None
    cases: int = 6
    rtol: float = 1e-6
    atol: float = 1e-9
    symmetric: bool = False
    hint: str = ""

    @property
    def label(self) -> str:
        return self.name or f"{self.function}()"


@dataclass(frozen=True)
class TaskChecks:
    """Everything the grader checks in one task.

    Attributes
    ----------
    functions : tuple of FunctionCheck
        One or more per function that holds a solution block.
    loop_keys : tuple of str, optional
        Returned numbers (dotted paths as in :func:`loop_numbers`) the loop
        check compares; default all. Leave out numbers that depend on choices
        a right answer may make differently (solver tolerances, sampling).
    loop_ignore : tuple of str
        Paths never compared (prefixes match: ``"cases"`` ignores all of it).
    loop_rtol, loop_atol : float
        A number passes if ``|got - expected| <= loop_atol + loop_rtol * s``,
        where ``s`` is the largest magnitude of that returned entry.
    loop_hint : str
        What a failing loop check most often means.
    loop : bool
        Whether to run the loop check at all.
    """

    functions: tuple[FunctionCheck, ...]
    loop_keys: tuple[str, ...] | None = None
    loop_ignore: tuple[str, ...] = ()
    loop_rtol: float = 2e-2
    loop_atol: float = 1e-6
    loop_hint: str = ("the functions pass on their own: look at how main() uses them, and at "
                      "anything you changed in main()")
    loop: bool = True


@dataclass
class CheckResult:
    """The outcome of one check (JSON-able with :meth:`as_dict`).

    Attributes
    ----------
    task : int
        The task number.
    check : str
        Name of the check, e.g. ``"joint_gains()"`` or ``"closed loop"``.
    status : str
        One of :data:`STATUSES`.
    worst_error : float or None
        Largest deviation from the reference, where values were compared.
    detail : str
        What was wrong, in one line.
    hint : str
        Where to look, naming the lab problem.
    student : str
        The student (folder name), empty for a single file.
    file : str
        The file checked.
    seconds : float
        Wall time of the check, in s.
    """

    task: int
    check: str
    status: str
    worst_error: float | None = None
    detail: str = ""
    hint: str = ""
    student: str = ""
    file: str = ""
    seconds: float = 0.0

    @property
    def passed(self) -> bool:
        return self.status == "pass"

    def as_dict(self) -> dict:
        return {"student": self.student, "task": self.task, "file": self.file,
                "check": self.check, "status": self.status, "passed": self.passed,
                "worst_error": self.worst_error, "detail": self.detail, "hint": self.hint,
                "seconds": round(self.seconds, 3)}


class _Mismatch(Exception):
    """The student's output differs from the reference's (message says how)."""


def compare(expected, got, *, rtol: float = 1e-6, atol: float = 1e-9,
            symmetric: bool = False, where: str = "the result") -> float:
    """Compare a returned value with the reference's, recursively.

    Tuples, lists and dicts are compared entry by entry; numbers and arrays by
    shape and value (NaN and inf must match); strings, flags and ``None`` by
    equality. Anything else is the grader's own error (``TypeError``): a
    check's ``call`` reduces objects to these types first.

    Returns
    -------
    float
        The largest absolute deviation of a compared number (0 if none).

    Raises
    ------
    _Mismatch
        Naming the entry and what is wrong with it.
    """
    if isinstance(expected, (str, bool, type(None))):
        if type(got) is not type(expected) and not (isinstance(expected, bool)
                                                    and isinstance(got, np.bool_)):
            raise _Mismatch(f"{where} is a {type(got).__name__}, expected a "
                            f"{type(expected).__name__} ({expected!r})")
        if got != expected:
            raise _Mismatch(f"{where} is {got!r}, expected {expected!r}")
        return 0.0
    if isinstance(expected, Mapping):
        if not isinstance(got, Mapping):
            raise _Mismatch(f"{where} is a {type(got).__name__}, expected a dict")
        missing = [k for k in expected if k not in got]
        if missing:
            raise _Mismatch(f"{where} has no entry {missing[0]!r}")
        return max([compare(expected[k], got[k], rtol=rtol, atol=atol, symmetric=symmetric,
                            where=f"{where}[{k!r}]") for k in expected], default=0.0)
    if isinstance(expected, (tuple, list)) and not _numeric(expected):
        if not isinstance(got, (tuple, list)):
            raise _Mismatch(f"{where} is a {type(got).__name__}, expected a "
                            f"{type(expected).__name__} of {len(expected)}")
        if len(got) != len(expected):
            raise _Mismatch(f"{where} has {len(got)} entr{'y' if len(got) == 1 else 'ies'}, "
                            f"expected {len(expected)}")
        return max([compare(e, g, rtol=rtol, atol=atol, symmetric=symmetric,
                            where=f"{where}[{i}]") for i, (e, g) in enumerate(zip(expected, got))],
                   default=0.0)
    if not _numeric(expected):  # a check's `call` must reduce objects to these types
        raise TypeError(f"the reference returned a {type(expected).__name__}, which the "
                        f"grader cannot compare")
    return _compare_numbers(np.asarray(expected, dtype=float), got, rtol, atol, symmetric, where)


def _numeric(value) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return True
    if isinstance(value, (int, float, np.number, np.ndarray)):
        return True
    if isinstance(value, tuple) and not all(isinstance(v, (int, float, np.number))
                                            for v in value):
        return False  # several return values: compared one by one
    if isinstance(value, (tuple, list)):
        try:
            return np.asarray(value).dtype.kind in "biuf"
        except (ValueError, TypeError):
            return False
    return False


def _compare_numbers(expected: np.ndarray, got, rtol, atol, symmetric, where) -> float:
    if got is None or isinstance(got, (str, Mapping)):
        raise _Mismatch(f"{where} is {_kind(got)}, expected {_shape_text(expected)}")
    try:
        value = np.asarray(got, dtype=float)
    except (TypeError, ValueError):
        raise _Mismatch(f"{where} is {_kind(got)}, expected {_shape_text(expected)}") from None
    if value.shape != expected.shape:
        squeezed = value.squeeze().shape == expected.squeeze().shape
        extra = " (the same numbers in another layout: reshape or flatten it)" if squeezed else ""
        raise _Mismatch(f"{where} has shape {value.shape}, expected {expected.shape}{extra}")
    same_nan = np.isnan(expected) == np.isnan(value)
    if not same_nan.all():
        raise _Mismatch(f"{where} contains NaN where the reference has a number"
                        if np.isnan(value).any() else f"{where} has a number where the "
                        f"reference has NaN")
    finite = np.isfinite(expected)
    if not np.array_equal(np.isinf(value), np.isinf(expected)) or \
            (np.isinf(expected) & (np.sign(expected) != np.sign(value))).any():
        raise _Mismatch(f"{where} is infinite where the reference is not, or the other way "
                        f"round")
    deviation = np.abs(value - expected)[finite & ~np.isnan(expected)]
    worst = float(deviation.max()) if deviation.size else 0.0
    if symmetric and value.ndim >= 2 and value.shape[-1] == value.shape[-2] \
            and np.isfinite(value).all():  # the more telling message comes first
        asymmetry = float(np.abs(value - np.swapaxes(value, -1, -2)).max())
        if asymmetry > atol + rtol * float(np.abs(value).max()):
            raise _Mismatch(f"{where} is not symmetric (largest |A - A^T| = {asymmetry:.3g})",
                            worst)
    allowed = atol + rtol * np.abs(expected[finite & ~np.isnan(expected)])
    if deviation.size and (deviation > allowed).any():
        index = int(np.argmax(deviation - allowed))
        at = np.argwhere(finite & ~np.isnan(expected))[index]
        position = "" if expected.ndim == 0 else f"[{', '.join(str(int(i)) for i in at)}]"
        raise _Mismatch(f"{where}{position} is {value[tuple(at)]:.6g}, expected "
                        f"{expected[tuple(at)]:.6g}", worst)
    return worst


def _kind(value) -> str:
    if value is None:
        return "None (did the function return anything?)"
    return f"a {type(value).__name__}"


def _shape_text(expected: np.ndarray) -> str:
    return "a number" if expected.ndim == 0 else f"an array of shape {expected.shape}"


def run_function_check(check: FunctionCheck, student: ModuleType, reference: ModuleType, *,
                       task: int, seed: int = 0, hint: str = "") -> CheckResult:
    """Call ``check.function`` of both scripts on ``check.cases`` seeded random inputs.

    Never raises for what the student's code does (exceptions, ``SystemExit``);
    an error of the reference or of the inputs is the grader's own and raises.
    """
    label = check.label
    where = hint  # the lab problem and what the blank computes
    hint = "; ".join(h for h in (hint, check.hint) if h)
    mine = getattr(student, check.function, None)
    if not callable(mine):
        return CheckResult(task, label, "missing", detail=f"the script has no function "
                           f"{check.function}() (renamed or deleted?)", hint=hint)
    theirs = getattr(reference, check.function)
    rng = np.random.default_rng([seed, task, _stable_hash(check.label)])
    worst = 0.0
    for case in range(check.cases):
        expected = _call(check, theirs, _draw(check, rng, again=True))
        try:
            got = _call(check, mine, _draw(check, rng))
        except NotImplementedError:
            return CheckResult(task, label, "not implemented",
                               detail="the blank still raises NotImplementedError", hint=where)
        except SystemExit as exc:
            return CheckResult(task, label, "error", detail=f"called exit({exc.code!r}); "
                               f"a function should return its result", hint=hint)
        except Exception as exc:  # the student's code failed: report it, go on
            return CheckResult(task, label, "error", detail=_error_line(exc, student),
                               hint=hint)
        try:
            worst = max(worst, compare(expected, got, rtol=check.rtol, atol=check.atol,
                                       symmetric=check.symmetric, where="the result"))
        except _Mismatch as exc:
            error = exc.args[1] if len(exc.args) > 1 else None
            return CheckResult(task, label, "fail", error,
                               detail=f"case {case + 1} of {check.cases}: {exc.args[0]}",
                               hint=hint)
    return CheckResult(task, label, "pass", worst)


def _draw(check: FunctionCheck, rng: np.random.Generator, *, again: bool = False) -> tuple:
    """One case of ``check.inputs``; with ``again`` the generator is set back, so that the
    next draw gives the same case afresh."""
    state = rng.bit_generator.state
    args = check.inputs(rng)
    if again:
        rng.bit_generator.state = state
    return args


def _call(check: FunctionCheck, function, args: tuple):
    if check.call is None:
        return function(*args)
    return check.call(function, *args)


def _stable_hash(text: str) -> int:
    """The same number for the same text in every process (``hash`` is salted)."""
    return zlib.crc32(text.encode("utf-8"))


def _error_line(exc: BaseException, where: ModuleType | str | Path | None = None) -> str:
    """``ValueError: message (at file.py:12)``: the innermost frame in the student's file.

    ``where`` is the student's module or the path of the file.
    """
    message = " ".join(str(exc).split())
    if len(message) > 300:
        message = message[:297] + "..."
    text = f"{type(exc).__name__}: {message}" if message else type(exc).__name__
    target = where if isinstance(where, (str, Path)) else getattr(where, "__file__", None)
    frames = traceback.extract_tb(exc.__traceback__)
    if target:
        mine = [f for f in frames if Path(f.filename).resolve() == Path(target).resolve()]
        if mine:
            return f"{text} (at {Path(target).name}:{mine[-1].lineno})"
    return text


def loop_numbers(result: Mapping) -> dict[str, object]:
    """The comparable entries of a ``main`` result, by dotted path.

    The rows of :func:`planar3dof.course.numbers.numbers_table`, with each element of
    a sub-table under its own name (``"cases.soft.overshoot"``, or
    ``"cases.0.overshoot"`` for unnamed elements); numbers, arrays, flags and
    strings are kept as they are.
    """
    numbers: dict[str, object] = {}
    for path, value in walk_numbers(result):
        if not (isinstance(value, list) and is_records(value)):
            numbers[path] = value
            continue
        labels = [next((str(r[k]) for k in LABELS if k in r), str(i))
                  for i, r in enumerate(value)]
        if len(set(labels)) < len(labels):  # names repeat: count instead
            labels = [str(i) for i in range(len(value))]
        for label, record in zip(labels, value):
            fields = {k: v for k, v in record.items() if k not in LABELS}
            numbers.update({f"{path}.{label}.{key}": item
                            for key, item in loop_numbers(fields).items()})
    return numbers


def run_loop_check(spec: TaskChecks, student: ModuleType, expected: Mapping, out_dir: str | Path,
                   *, task: int) -> CheckResult:
    """Run the student's ``main(out_dir=..., quick=True)`` and compare its numbers.

    ``expected`` is :func:`loop_numbers` of the reference's quick run.
    """
    label = LOOP_LABEL
    hint = spec.loop_hint
    try:
        result = student.main(out_dir=str(out_dir), quick=True)
    except NotImplementedError:
        return CheckResult(task, label, "not implemented",
                           detail="main() reached a blank that still raises NotImplementedError",
                           hint="fill in the blanks above first")
    except SystemExit as exc:
        return CheckResult(task, label, "error", detail=f"main() called exit({exc.code!r})",
                           hint=hint)
    except Exception as exc:
        return CheckResult(task, label, "error", detail=_error_line(exc, student), hint=hint)
    finally:
        pyplot = sys.modules.get("matplotlib.pyplot")
        if pyplot is not None:
            pyplot.close("all")
    if not isinstance(result, Mapping):
        return CheckResult(task, label, "fail", detail=f"main() returned {_kind(result)}, "
                           f"expected the dict of the task's numbers", hint=hint)
    got = loop_numbers(result)
    worst = 0.0
    for path, value in expected.items():
        if spec.loop_keys is not None and not _matches(path, spec.loop_keys):
            continue
        if _matches(path, spec.loop_ignore):
            continue
        if path not in got:
            return CheckResult(task, label, "fail", detail=f"main() returned no {path!r}",
                               hint=hint)
        scale = _scale(value)
        try:
            worst = max(worst, compare(value, got[path], rtol=0.0,
                                       atol=spec.loop_atol + spec.loop_rtol * scale,
                                       where=path))
        except _Mismatch as exc:
            error = exc.args[1] if len(exc.args) > 1 else None
            return CheckResult(task, label, "fail", error, detail=exc.args[0], hint=hint)
    return CheckResult(task, label, "pass", worst)


def _matches(path: str, patterns: Sequence[str]) -> bool:
    return any(path == p or path.startswith(p + ".") for p in patterns)


def _scale(value) -> float:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return 0.0
    finite = array[np.isfinite(array)]
    return float(np.abs(finite).max()) if finite.size else 0.0
