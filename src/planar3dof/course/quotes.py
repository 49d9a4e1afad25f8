"""The numbers a task script's docstring quotes, checked against the numbers of a full run.

The module docstring of a task script explains what its figures and numbers
show and quotes the values of a full run next to the returned entry they
belong to, named in double backticks::

    The response is fast and well damped (2 % settling after 1.0 to 1.4 s,
    ``settling_time``), with up to about 8 % overshoot (``overshoot``).

:func:`docstring_quotes` finds each such quote and :func:`check_quote` compares
it with the recorded numbers (``figures/numbers.json``, written by
``planar3dof run``; see :mod:`planar3dof.course.numbers`). The rules, i.e.
what a docstring may state:

Keys
    Every name in double backticks is a key of the returned numbers, as
    :func:`~planar3dof.course.numbers.number_paths` names them: a dotted path
    (``regular.final_error``) whose parts step into nested dicts, and into
    every record of a sub-table (``cases.settling_time`` is the settling time
    of every case). A key that the run did not return is an error. Exempt are
    code references: a name written with parentheses (``simulate()``) and the
    name of a function or class the script defines (``cartesian_damping``).
    The header line and the ``BEGIN SOLUTION``/``END SOLUTION`` marker lines
    are not read.

Which number belongs to a key
    1. The number right after the key, if the key is followed directly by
       ``:``, ``=``, a comma or a space and then the number: (``Kp``: 180,
       46 and 5.3 N m/rad), (``gain`` = 20), (``gradient_optimal_gain``,
       0.454). After a comma the number must end the clause or the
       parenthesis: in (``a``, 3 s, ``b``) the 3 s belongs to ``b``.
    2. Otherwise the last number before the key in the same clause whose unit
       fits the key's unit, after the previous key. Clauses end at a full
       stop (not that of e.g., i.e., eq., Fig., cf., vs.), ``?``, ``!``,
       ``;``, ``:``, at a bullet (``*``, ``-`` or ``1.`` starting a line) and
       at the markers of a solution passage.
    3. Keys in a row, (``a``, ``b``) or (``a`` and ``b``), share the numbers
       before them one by one, in order, if the last group before them has as
       many numbers, as in "33 % and 28 % (``a``, ``b``)", or the last groups
       one number each, as in "from 68 J ... to 0.03 J, ``a``, ``b``", and
       each fits its key; otherwise the first key takes its number as in
       rule 2 and the others none.
    4. Otherwise the key is only checked to exist. A key may stand without a
       number, and a number without a key is not checked.

    A unit fits if it measures the same quantity as the key's unit in
    :mod:`planar3dof.course.units` (mm, cm and m for a length in m; deg and
    rad for an angle; ms and s; % for a pure number, 5 % = 0.05; see
    :data:`UNIT_SCALES`). A number without a unit fits only a key without
    one. A number followed by a noun (``20 samples``, ``7 iterations``)
    counts that thing: it fits a key without a unit whose name contains the
    noun (``cases.iterations``). Never a quote (rule 2 and 3) are numbers
    that refer to something (after Task, Problem, eq., lab, section, Fig.,
    figure, link, joint, target, iteration, step, case, mode: ``link 2``,
    ``Tasks 11 and 13``), a symbol's value (``zeta = 0.7``, ``K_I T = 0.02``:
    a parameter), numbers in a formula (next to ``+ - * /`` with an operand:
    ``sqrt(1 - zeta^2)``, ``1 / K_I``), in identifiers (``q2``, ``2x3``),
    exponents (``omega^2``), dotted numbers (``2.6.5``) and numbers written
    as words.

What a quote states
    * ``0.64``, ``about 0.64``: the value; a key with several values (an
      array, one per case) must have one that matches.
    * ``0.18, 0.26 and 0.35 rad`` (a list, also ``[0.60, 0.68] m``): with as
      many values as numbers, one by one in order; otherwise each number must
      match one of the values. A unit at the end applies to every number
      before it that has none.
    * ``1.0 to 1.4 s``, ``between 0.66 and 0.70``: every value in the range.
    * ``up to 8 %``, ``at most 10.3 deg``: the largest magnitude is that value.
    * ``below 1e-6 rad`` (also under, less than, within, ``<``): every
      magnitude is at most that value, exactly.
    * ``above 0.5`` (also more than, at least, ``>``): every value is at
      least that.

    A value matches within the rounding of the digits quoted: half a unit of
    the last digit written (``0.64``: 0.005; ``1.0``: 0.05; ``1e-10``: 0.5e-10;
    trailing zeros of a whole number are not digits, so ``200``: 50, ``0``:
    0.5). Values that are not numbers (texts, flags) cannot match a number
    written right after their key; a number before such a key is not its.
"""

from __future__ import annotations

import ast
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass

from .numbers import values_at
from .units import unit_of

__all__ = ["Quote", "docstring_quotes", "check_quote", "quote_problems", "UNIT_SCALES"]

#: Units a docstring may quote: text -> (the quantity, as its SI unit; the factor to it).
UNIT_SCALES: dict[str, tuple[str, float]] = {
    "": ("", 1.0), "%": ("", 0.01),
    "m": ("m", 1.0), "mm": ("m", 1e-3), "cm": ("m", 1e-2), "um": ("m", 1e-6),
    "µm": ("m", 1e-6), "μm": ("m", 1e-6),
    "rad": ("rad", 1.0), "mrad": ("rad", 1e-3), "deg": ("rad", math.pi / 180.0),
    "°": ("rad", math.pi / 180.0),
    "s": ("s", 1.0), "ms": ("s", 1e-3), "min": ("s", 60.0),
    "1/s": ("1/s", 1.0), "Hz": ("Hz", 1.0),
    "rad/s": ("rad/s", 1.0), "deg/s": ("rad/s", math.pi / 180.0),
    "m/s": ("m/s", 1.0), "mm/s": ("m/s", 1e-3), "cm/s": ("m/s", 1e-2),
    "m/s^2": ("m/s^2", 1.0), "rad/s^2": ("rad/s^2", 1.0),
    "deg/s^2": ("rad/s^2", math.pi / 180.0),
    "N": ("N", 1.0), "N m": ("N m", 1.0), "Nm": ("N m", 1.0), "N/m": ("N/m", 1.0),
    "N s": ("N s", 1.0), "N s/m": ("N s/m", 1.0), "N m/rad": ("N m/rad", 1.0),
    "N m s/rad": ("N m s/rad", 1.0),
    "J": ("J", 1.0), "mJ": ("J", 1e-3),
    "kg": ("kg", 1.0), "kg m": ("kg m", 1.0), "kg m^2": ("kg m^2", 1.0),
    "m^2": ("m^2", 1.0), "m^4": ("m^4", 1.0),
}

_NUMBER = re.compile(r"(?<![\w.^/*\-−])[-−]?\d+(?:\.\d+)?(?:[eE][-+−]?\d+)?(?![\w/^]|\.\d|-\d)")
_UNIT = re.compile(r" ?(?P<unit>" + "|".join(
    re.escape(u) for u in sorted(UNIT_SCALES, key=len, reverse=True) if u) + r")(?![\w^/])")
_WORD = re.compile(r" (?P<word>[A-Za-z][A-Za-z-]*)")
_SEPARATOR = re.compile(r"(?P<sep>\s*,\s*(?:and\s+)?|\s+and\s+|\s+to\s+|\s+or\s+)"
                        r"(?:(?:about|approximately|roughly|around|nearly)\s+)?")
_QUALIFIER = re.compile(
    r"(?:(?P<max>\bup to|\bat most)|(?P<below>\bbelow|\bunder|\bless than|\blower than|"
    r"\bsmaller than|\bnot above|\bno more than|\bwithin|<=|<|≤)|(?P<above>\babove|"
    r"\bmore than|\bgreater than|\blarger than|\bat least|\bnot below|>=|>|≥)|"
    r"(?P<between>\bbetween))(?:\s+(?:about|approximately|roughly|around|nearly))?\s*$",
    re.IGNORECASE)
_REFERENCE = re.compile(r"(?:\b(?:eqs?\.?|equations?|figs?\.?|figures?)\s*\(?|\b(?:tasks?|"
                        r"problems?|lab|sections?|links?|joints?|targets?|iterations?|steps?|"
                        r"cases?|modes?))\s*$", re.IGNORECASE)
_KEY = re.compile(r"``(?P<key>[^`]+?)``")
_BOUNDARY = re.compile(r"(?<!\be\.g)(?<!\bi\.e)(?<!\beq)(?<!\beqs)(?<!\bFig)(?<!\bfig)"
                       r"(?<!\bcf)(?<!\bvs)[.?!](?=\s|$)|[;:]")
#: An operator with an operand next to a number: a formula (``sqrt(1 - zeta^2)``, ``2 / s``).
_FORMULA_AFTER = re.compile(r"\s*[-+*/]\s*[\w(]")
_FORMULA_BEFORE = re.compile(r"[\w)]\s*[-+*/]\s*$")
#: A symbol given a value in the prose (``zeta = 0.7``, ``K_I T = 0.02``): a parameter.
_ASSIGNED = re.compile(r"(?<![`\w])[A-Za-z_][\w^]*(?:\s+[A-Za-z_]\w*)?\s*(?:=|~|≈)\s*$")
_BULLET = re.compile(r"^(?P<indent>[ \t]*)(?P<mark>[*-]|\d+\.)[ \t]+", re.MULTILINE)
_MARKER = re.compile(r"^[ \t]*(?:BEGIN|END) SOLUTION[ \t]*$", re.MULTILINE)
#: Words after a number that do not make it a count of something (``7 here``, ``0.9 of``).
_PLAIN_WORDS = frozenset(
    "and or to of for at in on here there with than from by the a an is are was were be it "
    "its as so but then when while which that this these those per each up down instead "
    "against below above over under after before into if off out vs via both all only just "
    "about nearly almost roughly some more less most least too also still again not no nor "
    "between while whereas".split())


@dataclass(frozen=True)
class Quote:
    """One key a docstring names, and the number it quotes for it (if any).

    Attributes
    ----------
    key : str
        The key, as written between the double backticks.
    line : int
        Line of the script where the key stands (1-based).
    text : str
        The quote as written (``"about 1.0 to 1.4 s"``); ``""`` if none.
    kind : str
        ``"none"`` (the key is only checked to exist), ``"value"``,
        ``"list"``, ``"range"``, ``"max"``, ``"below"``, ``"above"``, or
        ``"misfit"`` (a number right after the key whose unit does not fit).
    numbers : tuple of float
        The quoted numbers, in the key's unit.
    tolerances : tuple of float
        Half a unit of the last quoted digit of each, in the key's unit.
    unit : str
        The key's unit (:mod:`planar3dof.course.units`), or ``None`` if it has none there.
    after : bool
        Whether the quote stands right after the key (rule 1), not before it.
    """

    key: str
    line: int
    text: str
    kind: str
    numbers: tuple[float, ...] = ()
    tolerances: tuple[float, ...] = ()
    unit: str | None = None
    after: bool = False


@dataclass
class _Item:
    start: int
    end: int
    text: str
    unit: str | None  # a key of UNIT_SCALES, "#noun" for a count, None if not written


@dataclass
class _Group:
    start: int  # of its qualifier, if any
    end: int
    items: list[_Item]
    kind: str  # "value", "list", "range", "max", "below", "above"
    text: str
    assigned: bool = False  # a parameter's value (``zeta = 0.7``): never a quote before a key


def docstring_quotes(source: str, task: int | None = None) -> list[Quote]:
    """The keys a task script's module docstring names, each with the number it quotes.

    See the module docstring for the rules.

    Parameters
    ----------
    source : str
        The script's source.
    task : int, optional
        The task number, for the units a task gives a name of its own
        (:data:`planar3dof.course.units.TASK_UNITS`).

    Returns
    -------
    list of Quote
        In the order of the docstring; empty if there is no module docstring.

    Raises
    ------
    ValueError
        If ``source`` is not valid Python.
    """
    if not isinstance(source, str):
        raise ValueError(f"source must be the script's text, got {type(source).__name__}")
    try:
        tree = ast.parse(source)
    except SyntaxError as exc:
        raise ValueError(f"source is not valid Python (line {exc.lineno}): {exc.msg}") from None
    body = tree.body
    if not (body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
            and isinstance(body[0].value.value, str)):
        return []
    raw = body[0].value.value
    first_line = body[0].lineno
    code = {n.name for n in body
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))}
    text, boundaries = _prepare(raw)
    groups = _groups(text)
    keys = list(_KEY.finditer(text))
    quotes: list[Quote] = []
    previous_end = 0
    index = 0
    while index < len(keys):
        match = keys[index]
        key = match["key"].strip()
        if key.endswith(")") or key in code or not re.fullmatch(r"[A-Za-z_][\w.\-]*", key):
            previous_end = match.end()
            index += 1
            continue
        run = _run_of(keys, index, text, code)
        for position, later in enumerate(run[1:], start=1):  # it has a number of its own
            following = keys[index + position + 1].start() if index + position + 1 < len(keys) \
                else len(text)
            if _group_after(later.end(), text, groups, boundaries, following) is not None:
                run = run[:position]
                break
        line = first_line + raw.count("\n", 0, match.start())
        unit = unit_of(key, task)
        next_key = keys[index + 1].start() if index + 1 < len(keys) else len(text)
        group = _group_after(match.end(), text, groups, boundaries, next_key)
        if group is not None:
            previous_end = group.end
            quotes.append(_quote(key, line, unit, group, after=True))
            index += 1
            continue
        clause = max([b for b in boundaries if b <= match.start()] + [previous_end])
        window = [g for g in groups if clause <= g.start and g.end <= match.start()
                  and not g.assigned]
        shared = _respectively(window, run, task) if len(run) > 1 else None
        if shared is not None:  # "33 % and 28 % (``a``, ``b``)": one number per key
            for (item, kind, text_of), other in zip(shared, run):
                name = other["key"].strip()
                quotes.append(_quote(name, first_line + raw.count("\n", 0, other.start()),
                                     unit_of(name, task), _Group(0, 0, [item], kind, text_of)))
            previous_end = run[-1].end()
            index += len(run)
            continue
        group = next((g for g in reversed(window) if _fits(g, key, unit)), None)
        previous_end = match.end()
        quotes.append(_quote(key, line, unit, group))
        index += 1
    return quotes


def check_quote(quote: Quote, numbers: Mapping) -> str | None:
    """Whether the numbers of a run agree with a quote: ``None`` if they do, else why not.

    Parameters
    ----------
    quote : Quote
        From :func:`docstring_quotes`.
    numbers : mapping
        The numbers of the task's run (as recorded in ``numbers.json``).

    Returns
    -------
    str or None
        One line saying what the docstring states and what the run gave.
    """
    found = values_at(numbers, quote.key)
    if found is None:
        return f"``{quote.key}``: the run returned no such entry"
    if quote.kind == "none":
        return None
    if quote.kind == "misfit":
        return (f"``{quote.key}``: the docstring quotes {quote.text!r} right after it, which does "
                f"not fit its unit {quote.unit!r} (planar3dof.course.units)")
    values = _flat(found)
    unit = f" {quote.unit}" if quote.unit else ""
    got = _show(values) + unit
    if values is None and not quote.after:  # a flag or a text: a number before it is not its
        return None
    if values is None:
        return (f"``{quote.key}``: the docstring quotes {quote.text!r}, but the run returned "
                f"{_show_raw(found)}, not numbers")
    if not values:
        return (f"``{quote.key}``: the docstring quotes {quote.text!r}, but the run returned "
                f"no values")
    claim = _agrees(quote, values)
    if claim is None:
        return None
    return f"``{quote.key}``: the docstring says {quote.text!r} ({claim}), the run gave {got}"


def quote_problems(source: str, numbers: Mapping, task: int | None = None) -> list[str]:
    """Every disagreement between a script's docstring and the numbers of its run.

    Each entry reads ``line N: <what check_quote says>``.
    """
    return [f"line {q.line}: {problem}" for q in docstring_quotes(source, task)
            if (problem := check_quote(q, numbers)) is not None]


# ------------------------------------------------------------------------------------------
# reading the docstring


def _prepare(raw: str) -> tuple[str, list[int]]:
    """The docstring as one line (same positions), and where its clauses begin."""
    chars = list(raw)

    def blank(start: int, end: int) -> None:
        for i in range(start, end):
            if chars[i] != "\n":
                chars[i] = " "

    first_end = raw.find("\n")
    blank(0, len(raw) if first_end < 0 else first_end)  # the header line
    boundaries = [0]
    for marker in _MARKER.finditer(raw):
        blank(marker.start(), marker.end())
        boundaries.append(marker.start())
    for bullet in _BULLET.finditer(raw):
        start = bullet.start("mark")
        blank(start, bullet.end())
        boundaries.append(start)
    text = "".join(chars).replace("\n", " ")
    boundaries += [m.end() for m in _BOUNDARY.finditer(text)]
    return text, sorted(boundaries)


def _groups(text: str) -> list[_Group]:
    """The number groups of the text, in order (references left out)."""
    numbers = list(_NUMBER.finditer(text))
    groups: list[_Group] = []
    index = 0
    while index < len(numbers):
        first = numbers[index]
        opening = re.search(r"\[\s*$", text[:first.start()])
        bracket = opening is not None
        begin = opening.start() if opening else first.start()
        items = [_item(first, text)]
        separators: list[str] = []
        index += 1
        while index < len(numbers):
            between = text[items[-1].end:numbers[index].start()]
            sep = _SEPARATOR.fullmatch(between)
            if sep is None or (bracket and "," not in sep["sep"]):
                break
            if sep["sep"].strip() == "to" and len(items) > 1:
                break
            separators.append(sep["sep"].strip().split()[0] if sep["sep"].strip() else ",")
            items.append(_item(numbers[index], text))
            index += 1
            if separators[-1] == "to":
                break
        end = items[-1].end
        if bracket:
            close = re.match(r"\s*\](?:" + _UNIT.pattern + r")?", text[end:])
            if close is not None:
                if close["unit"] is not None and items[-1].unit is None:
                    items[-1].unit = close["unit"]
                end += close.end()
        before = text[:begin]
        if _REFERENCE.search(before) or _FORMULA_BEFORE.search(before) \
                or _FORMULA_AFTER.match(text, items[-1].end):
            continue
        qualifier = _QUALIFIER.search(before)
        start = qualifier.start() if qualifier else begin
        kind = _kind(qualifier, separators, len(items))
        _share_units(items)
        groups.append(_Group(start, end, items, kind, text[start:end].strip(),
                             assigned=_ASSIGNED.search(before) is not None))
    return groups


def _item(number: re.Match, text: str) -> _Item:
    end = number.end()
    unit = _UNIT.match(text, end)
    if unit is not None:
        return _Item(number.start(), unit.end(), number.group(), unit["unit"])
    word = _WORD.match(text, end)
    if word is not None and word["word"].lower() not in _PLAIN_WORDS:
        return _Item(number.start(), end, number.group(), "#" + word["word"].lower())
    return _Item(number.start(), end, number.group(), None)


def _kind(qualifier: re.Match | None, separators: list[str], count: int) -> str:
    if count == 2 and separators == ["to"]:
        return "range"
    if qualifier is not None and qualifier["between"] and count == 2:
        return "range"
    if qualifier is not None:
        for kind in ("max", "below", "above"):
            if qualifier[kind]:
                return kind
    return "list" if count > 1 else "value"


def _share_units(items: list[_Item]) -> None:
    """An item without a unit takes the next later unit in its group, else the last earlier one."""
    for i, item in enumerate(items):
        if item.unit is None:
            later = next((x.unit for x in items[i + 1:] if x.unit is not None), None)
            earlier = next((x.unit for x in reversed(items[:i]) if x.unit is not None), None)
            item.unit = later if later is not None else earlier


def _run_of(keys: list[re.Match], index: int, text: str, code: set[str]) -> list[re.Match]:
    """The keys from ``index`` on that follow each other with only a comma or "and" between."""
    run = [keys[index]]
    for following in keys[index + 1:]:
        name = following["key"].strip()
        between = text[run[-1].end():following.start()]
        if not re.fullmatch(r"\s*(?:,\s*(?:and\s+)?|and\s+)", between) or name in code \
                or name.endswith(")"):
            break
        run.append(following)
    return run


def _respectively(window: list[_Group], run: list[re.Match], task: int | None):
    """One number for each key of a run: from the last group before it, if it has as many,
    or from the last groups of one number each; ``None`` if neither fits."""
    names = [m["key"].strip() for m in run]
    units = [unit_of(name, task) for name in names]
    if not window:
        return None
    last = window[-1]
    kind = last.kind if last.kind in ("max", "below", "above") else "value"
    if len(last.items) == len(run):
        pieces = [(item, kind, item.text + (f" {item.unit}" if item.unit else ""))
                  for item in last.items]
    elif len(window) >= len(run) and all(len(g.items) == 1 for g in window[-len(run):]):
        pieces = [(g.items[0], g.kind, g.text) for g in window[-len(run):]]
    else:
        return None
    fits = all(_scale(item.unit, name, unit) is not None
               for (item, _, _), name, unit in zip(pieces, names, units))
    return pieces if fits else None


def _group_after(position: int, text: str, groups: list[_Group], boundaries: list[int],
                 next_key: int) -> _Group | None:
    """The group written right after a key (``key: 0.18 rad``, ``key = 2``, ``key, 0.454``)."""
    lead = re.match(r"(?P<sep>\s*[:=,]\s*|\s+)(?:(?:about|approximately|roughly|around|"
                    r"nearly|only)\s+)*", text[position:])
    if lead is None:
        return None
    start = position + lead.end()
    group = next((g for g in groups if g.start == start), None)
    if group is None:
        return None
    if lead["sep"].strip() == ",":
        stop = min([b for b in boundaries if b > group.end] + [len(text)])
        closing = text.find(")", group.end)
        if closing >= 0:
            stop = min(stop, closing)
        if next_key < stop:  # the number leads up to the next key: it is that key's
            return None
    return group


def _options(unit: str | None) -> list[tuple[str, float]]:
    """The quantities a key's unit text stands for (``"m, m, rad"``: length and angle)."""
    if unit is None:
        return []
    parts = [p.strip() for p in re.split(r",| or ", unit)] if unit else [""]
    return [UNIT_SCALES.get(p, (p, 1.0)) for p in parts]


def _fits(group: _Group, key: str, unit: str | None) -> bool:
    return all(_scale(item.unit, key, unit) is not None for item in group.items)


def _scale(quoted: str | None, key: str, unit: str | None) -> float | None:
    """Factor from a quoted unit to the key's unit, or ``None`` if it does not fit."""
    if unit is None:
        return None
    if quoted is not None and quoted.startswith("#"):
        noun = quoted[1:].lower().rstrip("s")
        return 1.0 if unit == "" and noun and noun in key.rsplit(".", 1)[-1].lower() else None
    dimension, factor = UNIT_SCALES[quoted or ""]
    for key_dimension, key_factor in _options(unit):
        if key_dimension == dimension:
            return factor / key_factor
    return None


def _quote(key: str, line: int, unit: str | None, group: _Group | None, *,
           after: bool = False) -> Quote:
    if group is None:
        return Quote(key, line, "", "none", unit=unit)
    if not _fits(group, key, unit):  # only a number right after the key can be a misfit
        return Quote(key, line, group.text, "misfit", unit=unit, after=after)
    numbers, tolerances = [], []
    for item in group.items:
        scale = _scale(item.unit, key, unit)
        numbers.append(float(item.text.replace("−", "-")) * scale)
        tolerances.append(_rounding(item.text) * scale)
    return Quote(key, line, group.text, group.kind, tuple(numbers), tuple(tolerances), unit,
                 after)


def _rounding(text: str) -> float:
    """Half a unit of the last digit written: ``"0.64"`` 0.005, ``"200"`` 50, ``"1e-10"`` 5e-11."""
    match = re.fullmatch(r"[-−]?(?P<whole>\d+)(?:\.(?P<decimals>\d+))?(?:[eE](?P<exp>[-+−]?\d+))?",
                         text)
    if match is None:
        raise ValueError(f"not a number: {text!r}")
    exponent = int(match["exp"].replace("−", "-")) if match["exp"] else 0
    if match["decimals"]:
        step = -len(match["decimals"])
    else:
        whole = match["whole"]
        step = len(whole) - len(whole.rstrip("0")) if whole.strip("0") else 0
    return 0.5 * 10.0 ** (step + exponent)


# ------------------------------------------------------------------------------------------
# comparing


def _flat(found: list) -> list[float] | None:
    """The numbers of the values found, in order; ``None`` if some value is not a number."""
    out: list[float] = []

    def walk(value) -> bool:
        if value is None:
            out.append(math.nan)
            return True
        if isinstance(value, bool):  # a flag is not a number
            return False
        if isinstance(value, (int, float)):
            out.append(float(value))
            return True
        if isinstance(value, Mapping):
            return all(walk(v) for v in value.values())
        if isinstance(value, (list, tuple)):
            return all(walk(v) for v in value)
        if hasattr(value, "tolist"):
            return walk(value.tolist())
        return False

    return out if all(walk(v) for v in found) else None


def _agrees(quote: Quote, values: list[float]) -> str | None:
    """``None`` if ``values`` agree with the quote, else what the quote requires."""
    q, t = quote.numbers, quote.tolerances

    def near(v: float, i: int) -> bool:
        return abs(v - q[i]) <= t[i] * (1 + 1e-9)

    if quote.kind == "value":
        ok = near(values[0], 0) if len(values) == 1 else any(near(v, 0) for v in values)
        return None if ok else (f"{_number(q[0])} ± {_number(t[0])}" if len(values) == 1 else
                                f"some value {_number(q[0])} ± {_number(t[0])}")
    if quote.kind == "list":
        if len(values) == len(q):
            ok = all(near(v, i) for i, v in enumerate(values))
            return None if ok else "these values in this order, each ± its last digit"
        ok = all(any(near(v, i) for v in values) for i in range(len(q)))
        return None if ok else "each of these among the values, ± its last digit"
    if quote.kind == "range":
        low, high = sorted([(q[0] - t[0]), (q[1] + t[1])])
        ok = all(low <= v <= high for v in values)
        return None if ok else f"every value from {_number(low)} to {_number(high)}"
    if quote.kind == "max":
        i = max(range(len(q)), key=lambda k: abs(q[k]))
        ok = abs(max(abs(v) for v in values) - abs(q[i])) <= t[i] * (1 + 1e-9)
        return None if ok else f"largest magnitude {_number(abs(q[i]))} ± {_number(t[i])}"
    if len(q) == len(values):  # one bound per value
        pairs = list(zip(values, q))
    else:
        bound = max(q) if quote.kind == "below" else min(q)
        pairs = [(v, bound) for v in values]
    if quote.kind == "below":
        ok = all(abs(v) <= b for v, b in pairs)
        return None if ok else "every magnitude at most " + ", ".join(_number(b) for b in q)
    ok = all(v >= b for v, b in pairs)
    return None if ok else "every value at least " + ", ".join(_number(b) for b in q)


def _number(value: float) -> str:
    return f"{value:.4g}"


def _show(values: list[float] | None) -> str:
    if values is None:
        return "?"
    shown = ", ".join(_number(v) for v in values[:8])
    more = f", ... ({len(values)} values)" if len(values) > 8 else ""
    return shown + more if len(values) == 1 else f"[{shown}{more}]"


def _show_raw(found: list) -> str:
    text = ", ".join(repr(v) for v in found[:4])
    return text[:120]
