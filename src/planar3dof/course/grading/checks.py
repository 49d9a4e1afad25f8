"""What the grader checks in one task script, and how one check is judged.

A task's checks (:class:`TaskChecks`) are of two kinds:

* a :class:`FunctionCheck` calls one function of the student's script and
  the same function of the reference script on the same seeded random inputs
  and compares what they return (types, shapes, values, symmetry);
* the loop check runs the student's ``main(quick=True)`` and compares the
  numbers it returns with those of the reference's quick run.

The checks reach a student's script only through the methods of
:class:`LocalStudent`: a module loaded in this process (as in the tests), or,
when grading, :class:`~planar3dof.course.grading.worker.RemoteStudent`, a
script that runs in a confined process of its own
(:mod:`~planar3dof.course.grading.sandbox`) and returns plain values. The
reference's functions, the comparison and the verdict stay on this side.
The functions here never catch what the student's code does to a process
(a hang, an ``os._exit``), only exceptions, including ``SystemExit``.
"""

from __future__ import annotations

import ast
import contextlib
import inspect
import re
import sys
import textwrap
import time
import traceback
import zlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import ModuleType

import numpy as np

from ..numbers import LABELS, is_records, walk_numbers
from . import wire
from .wire import Opaque

__all__ = ["FunctionCheck", "TaskChecks", "CheckResult", "Cases", "STATUSES", "PATTERNS",
           "LOOP_LABEL", "StudentRaised", "LocalStudent", "student_of", "compare",
           "reference_cases", "run_function_check", "run_function_checks", "blame_dependencies",
           "calls_of", "output_names", "short_value", "run_loop_check", "loop_numbers"]

#: Name of the loop check in the table.
LOOP_LABEL = "closed loop (quick run of main)"
#: Every status a check can end with; only ``"pass"`` passes.
STATUSES = ("pass", "fail", "depends", "not implemented", "error", "timeout", "crashed",
            "flood", "missing", "not run")
#: What :func:`compare` can recognise in a mismatch (the keys of ``FunctionCheck.hints_for``):
#: ``sign`` (-1 times the expected value), ``factor`` (a constant factor, e.g. 2 or 1/2),
#: ``degrees`` (180/pi or pi/180), ``transpose`` (the transposed matrix or shape), ``zero``
#: (all zeros), ``close`` (equal to a relative 1e-6, but a check asks for more), ``shape``
#: (another shape), ``symmetry`` (not symmetric), ``none`` (no value).
PATTERNS = ("sign", "factor", "degrees", "transpose", "zero", "close", "shape", "symmetry",
            "none")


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
        generator state, once for the reference's call and once for the
        student's (:func:`reference_cases`), so that neither function can
        change the other's inputs. The student's function gets them through
        :mod:`~planar3dof.course.grading.wire` (a copy), so they must be
        values it can send.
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
        Where to look, in one sentence: the ingredients of a right answer, not
        a guess at the cause (the evidence of a failure may rule a cause out);
        the table adds the lab problem of the function's solution block.
    hints_for : mapping of str to str
        Hints shown only when :func:`compare` recognises that pattern in the
        mismatch (keys from :data:`PATTERNS`), e.g. ``{"sign": "the spring pulls
        towards x_d"}``; shown in place of ``hint``.
    output : str or tuple of str, optional
        Names of what the function returns, for the messages (``"tau"`` gives
        ``tau[2] is ...``; a tuple names the entries of a returned tuple).
        Default: the names in the "Returns" section of the reference
        function's docstring, else those of its ``return`` statements; with a
        ``call``, "the result".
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
    hints_for: Mapping[str, str] = field(default_factory=dict)
    output: str | tuple[str, ...] | None = None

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


@dataclass(frozen=True)
class Cases:
    """The cases of one function check as drawn, with the reference's outputs on them.

    They depend only on the check, the task, the seed and the reference script,
    so the grader computes them once per class (:func:`reference_cases`) and
    every student's check compares with the same ones.

    Attributes
    ----------
    names : str or tuple of str
        What the outputs are called in the messages (:func:`output_names`).
    inputs : tuple of tuple
        The positional arguments of each case.
    expected : tuple
        The reference's output for each case.
    """

    names: str | tuple[str, ...]
    inputs: tuple[tuple, ...]
    expected: tuple


def reference_cases(check: FunctionCheck, reference: ModuleType, *, task: int,
                    seed: int = 0) -> Cases:
    """The seeded cases of ``check`` and what the reference's function returns for them.

    The generator is seeded with ``[seed, task, crc32(check.label)]``: the same
    cases in every process and for every student.
    """
    rng = np.random.default_rng([seed, task, _stable_hash(check.label)])
    function = getattr(reference, check.function)
    inputs, expected = [], []
    for _ in range(check.cases):
        expected.append(_call(check, function, _draw(check, rng, again=True)))
        inputs.append(_draw(check, rng))
    return Cases(output_names(check, reference), tuple(inputs), tuple(expected))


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
    depends_on : tuple of str
        For status ``"depends"``: the functions of the same script that fail
        their own checks and make this one fail (with the reference's versions
        of them in their place, this check passes).
    pattern : str
        What the mismatch looks like (a key of :data:`PATTERNS`), or ``""``.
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
    depends_on: tuple[str, ...] = ()
    pattern: str = ""

    @property
    def passed(self) -> bool:
        return self.status == "pass"

    def as_dict(self) -> dict:
        return {"student": self.student, "task": self.task, "file": self.file,
                "check": self.check, "status": self.status, "passed": self.passed,
                "worst_error": self.worst_error, "detail": self.detail, "hint": self.hint,
                "seconds": round(self.seconds, 3), "depends_on": list(self.depends_on),
                "pattern": self.pattern}


class _Mismatch(Exception):
    """The student's output differs from the reference's (message says how).

    ``args`` are the message and, where values were compared, the largest
    deviation; ``pattern`` is what the mismatch looks like (see :data:`PATTERNS`).
    """

    def __init__(self, *args, pattern: str = ""):
        super().__init__(*args)
        self.pattern = pattern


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
            raise _Mismatch(f"{where} is a {_type_name(got)}, expected a "
                            f"{type(expected).__name__} ({expected!r})")
        if got != expected:
            raise _Mismatch(f"{where} is {got!r}, expected {expected!r}")
        return 0.0
    if isinstance(expected, Mapping):
        if not isinstance(got, Mapping):
            raise _Mismatch(f"{where} is a {_type_name(got)}, expected a dict")
        missing = [k for k in expected if k not in got]
        if missing:
            raise _Mismatch(f"{where} has no entry {missing[0]!r}")
        return max([compare(expected[k], got[k], rtol=rtol, atol=atol, symmetric=symmetric,
                            where=f"{where}[{k!r}]") for k in expected], default=0.0)
    if isinstance(expected, (tuple, list)) and not _numeric(expected):
        if not isinstance(got, (tuple, list)):
            raise _Mismatch(f"{where} is a {_type_name(got)}, expected a "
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
        raise _Mismatch(f"{where} is {_kind(got)}, expected {_shape_text(expected)}",
                        pattern="none" if got is None else "")
    try:
        value = np.asarray(got, dtype=float)
    except (TypeError, ValueError):
        raise _Mismatch(f"{where} is {_kind(got)}, expected {_shape_text(expected)}") from None
    if value.shape != expected.shape:
        extra, pattern = _shape_difference(value.shape, expected.shape)
        raise _Mismatch(f"{where} has shape {value.shape}, expected {expected.shape}{extra}",
                        pattern=pattern)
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
    compared = finite & ~np.isnan(expected)
    deviation = np.abs(value[compared] - expected[compared])
    worst = float(deviation.max()) if deviation.size else 0.0
    if symmetric and value.ndim >= 2 and value.shape[-1] == value.shape[-2] \
            and np.isfinite(value).all():  # the more telling message comes first
        asymmetry = float(np.abs(value - np.swapaxes(value, -1, -2)).max())
        if asymmetry > atol + rtol * float(np.abs(value).max()):
            raise _Mismatch(f"{where} is not symmetric (largest |A - A^T| = {asymmetry:.3g})",
                            worst, pattern="symmetry")
    allowed = atol + rtol * np.abs(expected[compared])
    if deviation.size and (deviation > allowed).any():
        index = int(np.argmax(deviation - allowed))
        at = np.argwhere(compared)[index]
        position = "" if expected.ndim == 0 else f"[{', '.join(str(int(i)) for i in at)}]"
        pattern, seen = _value_pattern(expected, value, rtol, atol)
        seen = f" ({where} {seen})" if seen else ""
        shown, wanted = _distinct(float(value[tuple(at)]), float(expected[tuple(at)]))
        raise _Mismatch(f"{where}{position} is {shown}, expected {wanted}{seen}", worst,
                        pattern=pattern)
    return worst


def _distinct(value: float, expected: float, digits: int = 6) -> tuple[str, str]:
    """Both numbers with ``digits`` significant digits, or with as many more as it takes
    to tell them apart (a value just beyond a tight tolerance, a factor of 1.0003)."""
    for shown_digits in range(digits, 18):
        shown, wanted = f"{value:.{shown_digits}g}", f"{expected:.{shown_digits}g}"
        if shown != wanted:
            break
    return shown, wanted


def _shape_difference(got: tuple, expected: tuple) -> tuple[str, str]:
    """How a returned shape differs from the expected one: (text for the message, pattern)."""
    if len(got) == len(expected) == 2 and got == expected[::-1]:
        return " (the transposed shape: rows and columns swapped)", "transpose"
    if int(np.prod(got)) == int(np.prod(expected)) and \
            tuple(n for n in got if n != 1) == tuple(n for n in expected if n != 1):
        return " (the same numbers in another layout: reshape or flatten it)", "shape"
    if len(got) != len(expected):
        return (f" ({len(got)} ax{'is' if len(got) == 1 else 'es'} where "
                f"{len(expected)} {'is' if len(expected) == 1 else 'are'} expected)"), "shape"
    axes = [f"axis {i} has length {g}, expected {e}" for i, (g, e) in
            enumerate(zip(got, expected)) if g != e]
    return f" ({'; '.join(axes)})", "shape"


def _value_pattern(expected: np.ndarray, value: np.ndarray, rtol: float,
                   atol: float) -> tuple[str, str]:
    """What a mismatch of two arrays of the same shape looks like: (pattern, text) or ("", "").

    Tested on the finite entries: ``value`` equal (to the check's tolerance, at
    least a relative 1e-6) to -1, 2, 1/2, 180/pi or pi/180 times ``expected``,
    to ``expected`` itself (a check with a tighter tolerance: ``close``), to
    some other constant times it, to its transpose, or all zero.
    """
    finite = np.isfinite(expected) & np.isfinite(value)
    e, v = expected[finite], value[finite]
    scale = float(np.abs(e).max()) if e.size else 0.0
    if scale <= 10.0 * atol:
        return "", ""
    tolerance = max(rtol, 1e-6)

    def near(target: np.ndarray) -> bool:
        return bool(np.all(np.abs(v - target) <= atol + tolerance * np.abs(target)
                           + 1e-12 * scale))

    if not np.any(v):
        return "zero", "is zero" if v.size == 1 else "is all zeros"
    if near(-e):
        return "sign", "is -1 times the expected value: a sign"
    if expected.ndim >= 2 and expected.shape[-1] == expected.shape[-2]:
        transposed = np.swapaxes(expected, -1, -2)
        if not np.allclose(transposed, expected, rtol=tolerance, atol=atol) and \
                near(transposed[finite]):
            return "transpose", "is the transpose of the expected matrix"
    for factor, text, pattern in ((2.0, "2 times the expected value: a factor 2", "factor"),
                                  (0.5, "1/2 times the expected value: a factor 1/2", "factor"),
                                  (180.0 / np.pi, "180/pi times the expected value: degrees "
                                   "where radians belong", "degrees"),
                                  (np.pi / 180.0, "pi/180 times the expected value: radians "
                                   "where degrees belong", "degrees")):
        if near(factor * e):
            return pattern, f"is {text}"
    if near(e):  # only where the check asks for more than a relative 1e-6
        relative = float(np.abs(v - e).max()) / scale
        return "close", (f"agrees with the expected value to a relative {relative:.1g}, but "
                         "not to the check's tolerance: an approximation (a finite difference, "
                         "a rounded constant) where the exact value is expected")
    if e.size > 1:
        factor = float(np.dot(v, e) / np.dot(e, e))
        if abs(factor) > 1e-9 and near(factor * e):
            shown = _distinct(factor, 1.0, digits=4)[0]  # 1.0003, not 1
            return "factor", f"is {shown} times the expected value: a constant factor"
    return "", ""


def _kind(value) -> str:
    if value is None:
        return "None (did the function return anything?)"
    return f"a {_type_name(value)}"


def _type_name(value) -> str:
    return value.name if isinstance(value, Opaque) else type(value).__name__


def _shape_text(expected: np.ndarray) -> str:
    return "a number" if expected.ndim == 0 else f"an array of shape {expected.shape}"


class StudentRaised(Exception):
    """The student's code raised or exited, as the grader reports it.

    Attributes
    ----------
    kind : str
        ``"not implemented"`` (``text``: the function whose blank raised),
        ``"exit"`` (``text``: the exit code), ``"error"`` (``text``: the error
        and the line of the student's file, :func:`_error_line`), ``"wrong
        type"`` (``main()`` returned no dict; ``text``: what it returned) or
        ``"unavailable"`` (the reference's functions could not stand in for the
        student's; see :func:`blame_dependencies`).
    text : str
    """

    def __init__(self, kind: str, text: str = ""):
        super().__init__(kind, text)
        self.kind, self.text = kind, text


class LocalStudent:
    """A student's script loaded in this process, seen as the checks see it.

    The checks use only these methods, which return plain values and turn
    whatever the student's code raises into :class:`StudentRaised`; the
    grader's remote view of a script in another process has the same ones.

    Parameters
    ----------
    module : module or namespace
        The student's script.
    reference : module or namespace, optional
        Where the functions named by ``reference_for`` come from. It may flag
        a stand-in that could not work by setting its ``unavailable`` to a
        text.
    copy_inputs : bool
        Call the function on a copy of the inputs (sent through
        :mod:`~planar3dof.course.grading.wire` and back, as they reach a
        student's process), so that what it does to them stays with it.
        The student's process, which gets them from the wire already, passes
        False.
    """

    def __init__(self, module, reference=None, *, copy_inputs: bool = True):
        self.module, self.reference, self.copy_inputs = module, reference, copy_inputs

    def has(self, name: str) -> bool:
        """Whether the script has a function ``name``."""
        return callable(getattr(self.module, name, None))

    def call(self, check: FunctionCheck, args: tuple, reference_for: Sequence[str] = ()):
        """``check.function`` called as the check calls it, on a copy of ``args``; with the
        reference's versions of the functions ``reference_for`` in the script."""
        if self.copy_inputs:  # what the student's code does to them stays with it
            args = wire.decode(wire.encode(list(args)))
        with _patched(self.module, self.reference, reference_for):
            try:
                value = _call(check, getattr(self.module, check.function), args)
            except NotImplementedError as exc:
                raise StudentRaised("not implemented",
                                    _raising_function(exc, self.module) or check.function) from None
            except SystemExit as exc:
                raise StudentRaised("exit", repr(exc.code)) from None
            except Exception as exc:  # noqa: BLE001 - whatever the student's code raises
                unavailable = reference_for and getattr(self.reference, "unavailable", "")
                if unavailable:
                    raise StudentRaised("unavailable", unavailable) from None
                raise StudentRaised("error", _error_line(exc, self.module)) from None
            unavailable = reference_for and getattr(self.reference, "unavailable", "")
            if unavailable:  # the student's code caught the stand-in's error
                raise StudentRaised("unavailable", unavailable)
            return value

    def calls_of(self, name: str) -> set[str]:
        """:func:`calls_of` in the script."""
        return calls_of(name, self.module)

    def main_numbers(self, out_dir: str | Path) -> dict:
        """:func:`loop_numbers` of the script's ``main(out_dir=out_dir, quick=True)``."""
        try:
            result = self.module.main(out_dir=str(out_dir), quick=True)
        except NotImplementedError:
            raise StudentRaised("not implemented", "main") from None
        except SystemExit as exc:
            raise StudentRaised("exit", repr(exc.code)) from None
        except Exception as exc:  # noqa: BLE001 - whatever the student's code raises
            raise StudentRaised("error", _error_line(exc, self.module)) from None
        finally:
            pyplot = sys.modules.get("matplotlib.pyplot")
            if pyplot is not None:
                pyplot.close("all")
        if not isinstance(result, Mapping):
            raise StudentRaised("wrong type", _kind(result))
        return loop_numbers(result)


def student_of(student, reference=None):
    """``student`` as the checks use it: a view with ``has``, ``call``, ``calls_of`` and
    ``main_numbers`` (given one, it is returned as it is), or a module wrapped in a
    :class:`LocalStudent`."""
    if all(callable(getattr(student, n, None)) for n in ("has", "call", "calls_of",
                                                          "main_numbers")):
        return student
    return LocalStudent(student, reference)


def run_function_check(check: FunctionCheck, student, reference: ModuleType, *,
                       task: int, seed: int = 0, hint: str = "",
                       reference_for: Sequence[str] = (),
                       cases: Cases | None = None) -> CheckResult:
    """Call ``check.function`` of both scripts on ``check.cases`` seeded random inputs.

    ``hint`` is the lab problem and description of the function's blank
    (:func:`~planar3dof.course.grading.registry.block_hints`). The first failing
    case is reported with its inputs (shortened, :func:`short_value`) and the
    output named as :func:`output_names` says, e.g. ``tau[2] is 1.5, expected
    -1.5 (tau is -1 times the expected value: a sign)``.

    ``student`` is a module or a :class:`LocalStudent`-like view of one;
    ``reference_for`` names functions of the student's script that the
    reference's versions replace for the time of the check (see
    :func:`blame_dependencies`). ``cases`` are the check's
    :func:`reference_cases` for ``seed``, if the caller has them already; the
    reference is then only used to name the inputs of a failing case and to
    stand in for the student's functions.

    Never raises for what the student's code does (exceptions, ``SystemExit``);
    an error of the reference or of the inputs is the grader's own and raises.
    """
    label = check.label
    where = hint  # the lab problem and what the blank computes
    student = student_of(student, reference)
    if not student.has(check.function):
        return CheckResult(task, label, "missing", detail=f"the script has no function "
                           f"{check.function}() (renamed or deleted?)",
                           hint=_joined(where, check.hint))
    if cases is None:
        cases = reference_cases(check, reference, task=task, seed=seed)
    worst = 0.0
    for case, (args, expected) in enumerate(zip(cases.inputs, cases.expected)):
        try:
            got = student.call(check, args, reference_for)
        except StudentRaised as raised:
            if raised.kind == "unavailable":
                raise
            if raised.kind == "not implemented":
                blank = raised.text or check.function
                if blank == check.function:
                    detail = (f"{check.function}() still raises NotImplementedError: fill in "
                              f"its blank")
                else:
                    detail = (f"{blank}(), which {check.function}() calls, still raises "
                              f"NotImplementedError: fill in its blank")
                return CheckResult(task, label, "not implemented", detail=detail, hint=where,
                                   depends_on=() if blank == check.function else (blank,))
            if raised.kind == "exit":
                return CheckResult(task, label, "error", detail=f"called exit({raised.text}); "
                                   f"a function should return its result",
                                   hint=_joined(where, check.hint))
            shown = _inputs_text(check, getattr(reference, check.function), args)
            return CheckResult(task, label, "error",
                               detail=f"case {case + 1} of {len(cases.inputs)}: {raised.text}; "
                                      f"{shown}",
                               hint=_joined(where, check.hint))
        try:
            worst = max(worst, _compare_output(expected, got, cases.names, check))
        except _Mismatch as exc:
            error = exc.args[1] if len(exc.args) > 1 else None
            shown = _inputs_text(check, getattr(reference, check.function), args)
            specific = check.hints_for.get(exc.pattern, "") if exc.pattern else ""
            return CheckResult(task, label, "fail", error,
                               detail=f"case {case + 1} of {len(cases.inputs)}: {exc.args[0]}; "
                                      f"{shown}",
                               hint=_joined(where, specific or check.hint), pattern=exc.pattern)
    return CheckResult(task, label, "pass", worst)


def _joined(*parts: str) -> str:
    return "; ".join(p for p in parts if p)


def _compare_output(expected, got, names, check: FunctionCheck) -> float:
    """:func:`compare`, with the output (or each entry of a returned tuple) named."""
    options = {"rtol": check.rtol, "atol": check.atol, "symmetric": check.symmetric}
    if isinstance(names, tuple) and isinstance(expected, tuple) and len(names) == len(expected) \
            and isinstance(got, (tuple, list)) and len(got) == len(expected):
        return max([compare(e, g, where=n, **options) for e, g, n in zip(expected, got, names)],
                   default=0.0)
    return compare(expected, got, where=names if isinstance(names, str) else "the result",
                   **options)


def output_names(check: FunctionCheck, reference: ModuleType) -> str | tuple[str, ...]:
    """Names for what ``check`` compares: ``check.output``, or else found in the reference.

    Without a ``call``, the names in the "Returns" section of the reference
    function's numpydoc docstring (``p_hat, r : ndarray``) or else those of its
    ``return`` statements, if all of those that return names return the same
    name (``return tau``) or the same tuple of names (``return m, gradient``);
    otherwise, and for a
    check with a ``call``, ``"the result"``.
    """
    if check.output is not None:
        return check.output
    function = getattr(reference, check.function, None)
    if check.call is not None or function is None:
        return "the result"
    return _docstring_returns(inspect.getdoc(function) or "") or _returned_names(function) \
        or "the result"


def _docstring_returns(doc: str) -> str | tuple[str, ...] | None:
    lines = doc.splitlines()
    for i, line in enumerate(lines[:-1]):
        if line.strip() == "Returns" and set(lines[i + 1].strip()) == {"-"}:
            names: list[str] = []
            for entry in lines[i + 2:]:
                if not entry.strip() or (entry.strip() and set(entry.strip()) == {"-"}):
                    break
                if entry.startswith((" ", "\t")):
                    continue  # a description line
                head = entry.split(":")[0] if ":" in entry else ""
                parts = [n.strip() for n in head.split(",")]
                if not head or not all(n.isidentifier() for n in parts):
                    return None  # a type without a name: nothing to go by
                names += parts
            if names:
                return names[0] if len(names) == 1 else tuple(names)
    return None


def _returned_names(function) -> str | tuple[str, ...] | None:
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(function)))
    except (OSError, TypeError, SyntaxError):
        return None
    node = tree.body[0] if tree.body else None
    if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
        return None
    found = set()
    stack = list(node.body)
    while stack:  # the function's own returns, not those of nested functions
        item = stack.pop()
        if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
            continue
        if isinstance(item, ast.Return):
            value = item.value
            if isinstance(value, ast.Name):
                found.add(value.id)
            elif isinstance(value, ast.Tuple) and all(isinstance(e, ast.Name)
                                                      for e in value.elts):
                found.add(tuple(e.id for e in value.elts))
        stack.extend(ast.iter_child_nodes(item))
    return found.pop() if len(found) == 1 else None


def _raising_function(exc: BaseException, module: ModuleType) -> str | None:
    """The name of the innermost function of ``module``'s file that raised ``exc``."""
    target = getattr(module, "__file__", None)
    if not target:
        return None
    for frame in reversed(traceback.extract_tb(exc.__traceback__)):
        try:
            if Path(frame.filename).resolve() == Path(target).resolve():
                return None if frame.name.startswith("<") else frame.name
        except (OSError, ValueError):
            continue
    return None


def _inputs_text(check: FunctionCheck, function, args: tuple) -> str:
    """``inputs: J_t = [[0.1, ...]], F = [3.2, -1.1]``, each value shortened."""
    names = _parameter_names(check, function, args)
    text = ", ".join(f"{n} = {short_value(a)}" for n, a in zip(names, args))
    if len(text) > 600:
        text = text[:597] + "..."
    return f"inputs: {text}" if text else "no inputs"


def _parameter_names(check: FunctionCheck, function, args: tuple) -> list[str]:
    """Names of the inputs ``args``: the parameters of ``check.call`` after the function,
    else those of the function itself, then, for inputs past them (a ``call`` that
    builds a controller from the first ones and evaluates it at the last), ``state``
    for an arm state and ``arg3``, ``arg4`` ... for anything else."""
    def positional(target, skip: int) -> list[str] | None:
        try:
            parameters = list(inspect.signature(target).parameters.values())[skip:]
        except (TypeError, ValueError):
            return None
        if any(p.kind is p.VAR_POSITIONAL for p in parameters):
            return None
        return [p.name for p in parameters if p.kind in (p.POSITIONAL_ONLY,
                                                          p.POSITIONAL_OR_KEYWORD)]

    found = positional(check.call, 1) if check.call is not None else None
    if found is None or len(found) < len(args):
        found = positional(function, 0) or []
    names = found[:len(args)]
    return names + ["state" if _is_state(a) else f"arg{i}"
                    for i, a in enumerate(args[len(names):], len(names) + 1)]


def short_value(value, limit: int = 160) -> str:
    """A short text for a value in a message: arrays rounded to 3 digits, long ones elided.

    Numbers as ``%.4g``; arrays and lists of numbers with
    :func:`numpy.array2string` (at most 10 entries shown, the shape given for
    more); an arm state as its ``q`` and ``dq``; an arm as its link lengths and
    masses; a callable object with a ``repr`` of its own (a controller, a damping
    design) by it; other objects by their type. At most ``limit`` characters.
    """
    text = _short(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _is_state(value) -> bool:
    """Whether ``value`` is an arm state (a ``RobotState``, or its copy from the wire)."""
    return hasattr(value, "q") and hasattr(value, "dq")


_FLOAT_TEXT = re.compile(r"-?\d+\.\d*(?:e[-+]?\d+)?")  # a float as repr writes it


def _short(value) -> str:
    if value is None or isinstance(value, (bool, np.bool_)):
        return repr(bool(value)) if isinstance(value, np.bool_) else repr(value)
    if isinstance(value, str):
        return repr(value) if len(value) <= 40 else repr(value[:37]) + "..."
    if isinstance(value, (int, float, np.number)):
        return f"{float(value):.4g}" if isinstance(value, (float, np.floating)) else str(value)
    if isinstance(value, (np.ndarray, list, tuple)) and _numeric(value):
        array = np.asarray(value, dtype=float)
        text = " ".join(np.array2string(array, precision=3, threshold=10, edgeitems=2, sign="-",
                                        separator=", ", max_line_width=10**6).split())
        return text if array.size <= 10 else f"{text} (shape {array.shape})"
    if isinstance(value, (list, tuple)):
        inner = ", ".join(_short(v) for v in value[:4]) + (", ..." if len(value) > 4 else "")
        return f"({inner})" if isinstance(value, tuple) else f"[{inner}]"
    if _is_state(value):
        return f"state(q={_short(value.q)} rad, dq={_short(value.dq)} rad/s)"
    params = getattr(value, "params", None)
    if params is not None and hasattr(params, "l") and hasattr(params, "m"):
        return (f"{type(value).__name__}(l={_short(tuple(params.l))} m, "
                f"m={_short(tuple(params.m))} kg)")
    if callable(value):
        if not inspect.isroutine(value) and type(value).__repr__ is not object.__repr__:
            # a library block with its parameters, rounded: DampingDesign(K=[[149.4, 0, ...
            return _FLOAT_TEXT.sub(lambda m: f"{float(m[0]):.4g}", repr(value))
        return f"a function {getattr(value, '__name__', '')}".rstrip()
    return f"a {type(value).__name__}"


def calls_of(function: str, module: ModuleType) -> set[str]:
    """The top-level functions of ``module`` that ``function`` may call, directly or not.

    Read from the compiled code: every global name used in the function, in
    the functions and lambdas defined inside it, and so on through the
    module's own functions it names. A name is no proof of a call; the
    evidence comes from :func:`blame_dependencies`.
    """
    namespace = vars(module)
    seen: set[str] = set()
    todo = [function]
    while todo:
        name = todo.pop()
        target = namespace.get(name)
        code = getattr(target, "__code__", None)
        if code is None or getattr(target, "__globals__", None) is not namespace:
            continue
        codes = [code]
        while codes:
            current = codes.pop()
            for used in current.co_names:
                if used not in seen and used != function and callable(namespace.get(used)):
                    seen.add(used)
                    todo.append(used)
            codes += [c for c in current.co_consts if inspect.iscode(c)]
    return {n for n in seen if getattr(namespace[n], "__globals__", None) is namespace}


@contextlib.contextmanager
def _patched(student: ModuleType, reference: ModuleType, names: Sequence[str]) -> Iterator[None]:
    """The reference's versions of ``names`` in the student's module, for the time of the block."""
    saved = {n: vars(student)[n] for n in names}
    try:
        for n in names:
            setattr(student, n, getattr(reference, n))
        yield
    finally:
        for n, value in saved.items():
            setattr(student, n, value)


#: Statuses of a check whose function may be right and only blocked by one it calls.
_BLAMABLE = ("fail", "error", "not implemented")


def blame_dependencies(check: FunctionCheck, result: CheckResult, failing: Sequence[str],
                       student, reference: ModuleType, *, task: int, seed: int = 0,
                       hint: str = "", cases: Cases | None = None) -> CheckResult | None:
    """Whether ``check`` fails only because a function it calls fails its own check.

    ``failing`` names the functions of the script whose checks did not pass.
    Those of them that ``check.function`` may call (:func:`calls_of`) are
    replaced by the reference's versions in the student's module, and the
    check runs again on the same cases. If it then passes, the student's
    function is right: the result has status ``"depends"`` and names the
    fewest of those functions that are needed to make it pass (dropping
    first those that come first in ``failing``: list the functions whose
    checks fail only because of others first, so that the one to blame is
    where the mistake is). If it still
    fails, the result is that of the run with the reference's functions in
    place, which shows the function's own mistake. ``None`` if ``check``
    passed, calls none of ``failing``, or raised in its own blank. If the
    reference's functions cannot stand in (a value they take or return cannot
    be sent to the student's process), the result says that the function
    calls ones that fail, without a verdict on its own code. ``cases`` as for
    :func:`run_function_check`.
    """
    if result.passed or result.status not in _BLAMABLE:
        return None
    if result.status == "not implemented" and not result.depends_on:
        return None  # its own blank is still empty
    student = student_of(student, reference)
    calls = student.calls_of(check.function)
    suspects = [n for n in failing if n != check.function and n in calls
                and hasattr(reference, n)]
    if not suspects:
        return None

    def run(names: Sequence[str]) -> CheckResult:
        return run_function_check(check, student, reference, task=task, seed=seed, hint=hint,
                                  reference_for=names, cases=cases)

    try:
        outcome = run(suspects)
    except StudentRaised:  # the reference's functions cannot stand in for the student's
        listed = ", ".join(f"{n}()" for n in suspects)
        return replace(result, hint=f"it calls {listed}, which fail{'s' * (len(suspects) == 1)} "
                                    f"its own check: fix that first; {result.hint}")
    listed = ", ".join(f"{n}()" for n in suspects)
    if not outcome.passed:
        if outcome.status == "not implemented" and not outcome.depends_on:
            return None
        note = (f"with the reference's {listed} in place of yours it still fails, so "
                f"{check.function}() has a mistake of its own")
        return replace(outcome, detail=f"{outcome.detail} ({note})")
    needed = list(suspects)
    for name in suspects:  # keep only those without which it fails
        if len(needed) > 1 and _passes(run, [n for n in needed if n != name]):
            needed.remove(name)
    listed = ", ".join(f"{n}()" for n in needed)
    which = "fails" if len(needed) == 1 else "fail"
    return CheckResult(task, check.label, "depends",
                       detail=f"depends on {listed}, which {which} its own check: with the "
                              f"reference's {listed} in place of yours, {check.function}() "
                              f"passes",
                       hint=f"fix {listed} first; {check.function}() itself looks right",
                       depends_on=tuple(needed))


def _passes(run: Callable[[Sequence[str]], CheckResult], names: Sequence[str]) -> bool:
    try:
        return run(names).passed
    except StudentRaised:
        return False


def run_function_checks(checks: Sequence[FunctionCheck], student,
                        reference: ModuleType, *, task: int, seed: int = 0,
                        hints: Mapping[str, str] | None = None,
                        started: Callable[[str], None] | None = None,
                        finished: Callable[[CheckResult], None] | None = None,
                        book: Mapping[str, Cases] | None = None,
                        ) -> list[CheckResult]:
    """Run every function check of a task, then blame the right function.

    Each check runs as :func:`run_function_check` does; then every failing
    check whose function calls another one that fails is judged again by
    :func:`blame_dependencies`, which replaces its result. ``started(label)``
    and ``finished(result)`` are called around every run (a check judged
    again is reported twice: the second result counts); ``hints`` maps a
    function name to its lab reference. ``book`` maps a check's label to its
    :func:`reference_cases` for ``seed``, computed once for a class; a check
    it lacks (or holds with another number of cases) draws its own.
    """
    hints = {} if hints is None else hints
    book = {} if book is None else book

    def cases_of(check: FunctionCheck) -> Cases | None:
        found = book.get(check.label)
        return found if found is not None and len(found.inputs) == check.cases else None

    student = student_of(student, reference)
    started = started or (lambda label: None)
    finished = finished or (lambda result: None)
    results = []
    for check in checks:
        started(check.label)
        start = time.perf_counter()
        result = run_function_check(check, student, reference, task=task, seed=seed,
                                    hint=hints.get(check.function, ""), cases=cases_of(check))
        result.seconds = time.perf_counter() - start
        finished(result)
        results.append(result)
    failing = list(dict.fromkeys(c.function for c, r in zip(checks, results) if not r.passed))
    if len(failing) < 2:  # nothing else fails that could be to blame
        return results
    for i, (check, result) in enumerate(zip(checks, results)):
        if result.passed or result.status not in _BLAMABLE or \
                not student.calls_of(check.function) & set(failing):
            continue
        blocked = {c.function for c, r in zip(checks, results) if r.status == "depends"}
        order = sorted(failing, key=lambda name: name not in blocked)  # blocked ones first
        started(check.label)
        start = time.perf_counter()
        judged = blame_dependencies(check, result, order, student, reference, task=task,
                                    seed=seed, hint=hints.get(check.function, ""),
                                    cases=cases_of(check))
        if judged is not None:
            judged.seconds = result.seconds + time.perf_counter() - start
            results[i] = judged
        finished(results[i])  # the same result again if nothing changed
    return results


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


def run_loop_check(spec: TaskChecks, student, expected: Mapping, out_dir: str | Path,
                   *, task: int) -> CheckResult:
    """Run the student's ``main(out_dir=..., quick=True)`` and compare its numbers.

    ``student`` is a module or a :class:`LocalStudent`-like view of one;
    ``expected`` is :func:`loop_numbers` of the reference's quick run.
    """
    label = LOOP_LABEL
    hint = spec.loop_hint
    try:
        got = student_of(student, None).main_numbers(out_dir)
    except StudentRaised as raised:
        if raised.kind == "not implemented":
            return CheckResult(task, label, "not implemented",
                               detail="main() reached a blank that still raises "
                                      "NotImplementedError", hint="fill in the blanks above first")
        if raised.kind == "exit":
            return CheckResult(task, label, "error", detail=f"main() called exit({raised.text})",
                               hint=hint)
        if raised.kind == "wrong type":
            return CheckResult(task, label, "fail", detail=f"main() returned {raised.text}, "
                               f"expected the dict of the task's numbers", hint=hint)
        return CheckResult(task, label, "error", detail=raised.text, hint=hint)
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
