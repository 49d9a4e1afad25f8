"""Student versions of the task scripts, generated from the reference solutions.

One source, no drift (the nbgrader idea): the code a student has to write
stands in the reference script ``solutions/taskNN_<name>.py`` between two
marker comments, indented like the code around them::

    # BEGIN SOLUTION (Problem 1.2.3) an example: the force of a linear spring
    # HINT: the force pulls the end back, in proportion to the stretch
    force = -stiffness * stretch
    # END SOLUTION

After ``BEGIN SOLUTION`` come an optional reference in parentheses,
``(Problem x.y.z)`` or ``(Task N)``, and a short description of what to
implement. :func:`make_exercise` replaces each block by its ``# HINT:`` lines
(those directly after the ``BEGIN`` line) and a ``raise NotImplementedError``
whose message names the task, the reference and the description, e.g.
``Task 5 (Problem 1.2.3): an example: the force of a linear spring``.
:func:`make_exercises` does this for every script in ``solutions/`` and writes
``exercises/`` (``planar3dof make-exercises``), never over a file a student has
edited: it records the digest of every file it
writes in ``exercises/.generated.json`` and rewrites only files that still match.

Markers are recognised only as comments on a line of their own (never inside
strings). Blocks may appear several times in a file but never nest.

Prose that gives an answer away (the explanation of what a blank computes, its
formula) is marked the same way inside a docstring or another string, with the
markers as lines of their own and without ``#``::

    How stiff is the spring of the example? Work it out from its period T.
    BEGIN SOLUTION
    k = 4 pi^2 m / T^2, from T = 2 pi sqrt(m / k).
    END SOLUTION

The exercise keeps the question and drops the marked lines with the markers
(:func:`text_solutions` finds them).
"""

from __future__ import annotations

import ast
import contextlib
import functools
import hashlib
import io
import json
import re
import tokenize
from dataclasses import dataclass
from pathlib import Path

from ..files import FileBatch, remove_leftovers
from .tasks import tasks_in

__all__ = ["SolutionBlock", "solution_blocks", "text_solutions", "make_exercise", "make_exercises",
           "ExerciseUpdate", "generated_exercises", "read_record", "digest", "RECORD_NAME"]

_BEGIN = re.compile(r"^#+\s*BEGIN SOLUTION\b(?P<rest>.*)$")
_END = re.compile(r"^#+\s*END SOLUTION\b")
_HINT = re.compile(r"^#\s*HINT:")
_TEXT_BEGIN = re.compile(r"^\s*BEGIN SOLUTION\s*$")
_TEXT_END = re.compile(r"^\s*END SOLUTION\s*$")
_REFERENCE = re.compile(r"^\(\s*(?P<ref>(?:Problems?|Tasks?)\b[^)]*?)\s*\)(?P<desc>.*)$")
_LINE_LENGTH = 100

# Lint codes that removing solution code can raise in an exercise: an import used only
# inside a block (F401), a name defined only inside a block and used after it (F821), a
# variable assigned before a block and used only inside it (F841).
_LINT_CODES = ("F401", "F821", "F841")


@dataclass(frozen=True)
class SolutionBlock:
    """One marked solution block of a script.

    Attributes
    ----------
    begin, end : int
        Line numbers (1-based) of the ``BEGIN SOLUTION`` and ``END SOLUTION`` markers.
    indent : str
        Indentation of the ``BEGIN`` line; the replacement is written at it.
    reference : str or None
        The reference in parentheses, e.g. ``"Problem 2.2.1"``, or ``None``.
    description : str
        What the student has to implement.
    hints : tuple of str
        The ``# HINT:`` comment lines directly after ``BEGIN``, without indentation.
    """

    begin: int
    end: int
    indent: str
    reference: str | None
    description: str
    hints: tuple[str, ...]

    def message(self, task_number: int) -> str:
        """The ``NotImplementedError`` message, e.g. ``"Task 5 (Problem 2.2.1): the PD law"``."""
        if self.reference is None or self.reference == f"Task {task_number}":
            return f"Task {task_number}: {self.description}"
        return f"Task {task_number} ({self.reference}): {self.description}"


def solution_blocks(source_text: str) -> list[SolutionBlock]:
    """The solution blocks of a script, in order.

    Parameters
    ----------
    source_text : str
        Python source of a reference script.

    Returns
    -------
    list of SolutionBlock

    Raises
    ------
    ValueError
        With the line number, if the source is not valid Python, a marker does
        not stand on a line of its own, an ``END`` has no ``BEGIN``, a ``BEGIN``
        is never closed, a ``BEGIN`` opens inside another block, or a block has
        no description.
    """
    if not isinstance(source_text, str):
        raise ValueError(f"source_text must be a str, got {type(source_text).__name__}")
    _check_python(source_text, "source_text")
    lines = source_text.splitlines()
    blocks: list[SolutionBlock] = []
    open_line = 0
    open_rest = ""
    for number, comment in _own_line_comments(source_text, lines):
        begin, end = _BEGIN.match(comment), _END.match(comment)
        if begin:
            if open_line:
                raise ValueError(f"line {number}: BEGIN SOLUTION inside the block opened at "
                                 f"line {open_line}; solution blocks cannot nest")
            open_line, open_rest = number, begin.group("rest")
        elif end:
            if not open_line:
                raise ValueError(f"line {number}: END SOLUTION without a BEGIN SOLUTION "
                                 f"before it")
            blocks.append(_block(lines, open_line, number, open_rest))
            open_line = 0
    if open_line:
        raise ValueError(f"line {open_line}: BEGIN SOLUTION is never closed by END SOLUTION")
    return blocks


def text_solutions(source_text: str) -> list[tuple[int, int]]:
    """The marked passages inside strings (docstrings): ``(begin, end)`` marker line numbers.

    A passage starts at a line of a string literal that reads only ``BEGIN
    SOLUTION`` and ends at the next such line ``END SOLUTION`` in the same
    string; both are 1-based line numbers of the source.

    Raises
    ------
    ValueError
        With the line number, if the source is not valid Python, or a passage
        is not closed within its string, nests, or ends without a start.
    """
    if not isinstance(source_text, str):
        raise ValueError(f"source_text must be a str, got {type(source_text).__name__}")
    _check_python(source_text, "source_text")
    passages: list[tuple[int, int]] = []
    tokens = tokenize.generate_tokens(io.StringIO(source_text).readline)
    for token in tokens:
        if token.type != tokenize.STRING:
            continue
        first = token.start[0]
        open_line = 0
        for offset, line in enumerate(token.string.splitlines()):
            number = first + offset
            if _TEXT_BEGIN.match(line):
                if open_line:
                    raise ValueError(f"line {number}: BEGIN SOLUTION inside the passage opened "
                                     f"at line {open_line}; passages cannot nest")
                open_line = number
            elif _TEXT_END.match(line):
                if not open_line:
                    raise ValueError(f"line {number}: END SOLUTION without a BEGIN SOLUTION "
                                     f"before it in the same string")
                passages.append((open_line, number))
                open_line = 0
        if open_line:
            raise ValueError(f"line {open_line}: BEGIN SOLUTION is not closed by END SOLUTION "
                             f"within its string")
    return passages


def make_exercise(source_text: str, task_number: int, *, source_name: str | None = None) -> str:
    """The student version of a reference script.

    Every marked passage of a string (:func:`text_solutions`) is dropped with
    its markers, and every solution block becomes its hint lines followed by

    ``raise NotImplementedError("Task N (Problem x.y.z): <description>")``

    (``"Task N: <description>"`` without a reference) at the indentation of the
    ``BEGIN`` line, and a header comment after the module docstring says that
    the file is generated and what to fill in. A message too long for one line
    is split into adjacent string literals, so the file keeps to 100 columns.

    Parameters
    ----------
    source_text : str
        Python source of the reference script.
    task_number : int
        The task (a positive integer), named in the messages.
    source_name : str, optional
        The script's file name, e.g. ``"task05_joint_pd.py"``, named in the header.

    Returns
    -------
    str
        The exercise's source, ending with a newline; the same input always
        gives the same output.

    Raises
    ------
    ValueError
        For a bad ``task_number``, a ``source_text`` or ``source_name`` that is
        not a string, the marker errors of :func:`solution_blocks` (with line
        numbers), or if the exercise would not be valid Python.

    Notes
    -----
    The function is pure, so the last 128 results are kept: the site, the
    autograder and a test suite that each generate the exercises of one
    checkout in one process convert each script once (about 35 ms of
    tokenizing and parsing per script).
    """
    if isinstance(task_number, bool) or not isinstance(task_number, int) or task_number < 1:
        raise ValueError(f"task_number must be a positive integer, got {task_number!r}")
    if not isinstance(source_text, str):
        raise ValueError(f"source_text must be the script's text (str), got "
                         f"{type(source_text).__name__}")
    if source_name is not None and not isinstance(source_name, str):
        raise ValueError(f"source_name must be a file name (str) or None, got {source_name!r}")
    return _exercise(source_text, task_number, source_name)


@functools.lru_cache(maxsize=128)
def _exercise(source_text: str, task_number: int, source_name: str | None) -> str:
    """:func:`make_exercise` for checked arguments."""
    blocks = solution_blocks(source_text)
    lines = source_text.splitlines()
    header_at = _docstring_end(source_text, lines)
    if blocks and blocks[0].begin <= header_at:
        raise ValueError(f"line {blocks[0].begin}: solution blocks must come after the "
                         f"module docstring")
    dropped = {n for begin, end in text_solutions(source_text) for n in range(begin, end + 1)}

    def kept(start: int, stop: int) -> list[str]:  # lines start+1 ... stop (1-based), unmarked
        return [lines[i] for i in range(start, stop) if i + 1 not in dropped]

    header = _header(source_name, task_number, bool(blocks))
    out = kept(0, header_at) + ([""] if header_at else []) + header
    position = header_at
    for block in blocks:
        out += kept(position, block.begin - 1)
        out += [block.indent + hint for hint in block.hints]
        out += _raise_lines(block.indent, block.message(task_number))
        position = block.end
    out += kept(position, len(lines))
    text = "\n".join(out) + "\n"
    _check_python(text, "the generated exercise")
    return text


#: File in the exercises folder that records what the generator last wrote there.
RECORD_NAME = ".generated.json"


@dataclass(frozen=True)
class ExerciseUpdate:
    """What :func:`make_exercises` did to each file of the exercises folder.

    Attributes
    ----------
    written : list of Path
        New files, and files regenerated because they were still exactly what
        the generator wrote last time.
    unchanged : list of Path
        Files that already had the new content.
    kept : list of Path
        Files edited since they were generated (or of unknown origin): left alone.
    replaced : list of (Path, Path)
        With ``force``: edited files overwritten, and the copy of the edited
        version kept next to each (``taskNN_<name>.py.bak``, numbered if taken).
    removed : list of Path
        Generated files whose solution is gone, untouched since: deleted.
    kept_stale : list of Path
        Files whose solution is gone but that were edited: left alone.
    """

    written: list[Path]
    unchanged: list[Path]
    kept: list[Path]
    replaced: list[tuple[Path, Path]]
    removed: list[Path]
    kept_stale: list[Path]

    @property
    def exercises(self) -> list[Path]:
        """Every exercise file that has a solution, sorted by name."""
        files = self.written + self.unchanged + self.kept + [f for f, _ in self.replaced]
        return sorted(files, key=lambda p: p.name)


def generated_exercises(solutions_dir: str | Path) -> dict[str, str]:
    """The student version of every task script in ``solutions_dir``, by file name, in memory.

    The scripts are those of the task registry
    (:func:`planar3dof.course.tasks.tasks_in`): every ``task*.py`` must be
    named ``taskNN_<name>.py`` and begin with its header line.

    Raises
    ------
    FileNotFoundError
        If ``solutions_dir`` is not a folder.
    ValueError
        Naming the file, for a bad script name or header, two scripts of one
        task, or any error of :func:`make_exercise`.
    """
    solutions_dir = Path(solutions_dir)
    if not solutions_dir.is_dir():
        raise FileNotFoundError(f"solutions_dir {solutions_dir} is not a folder")
    generated: dict[str, str] = {}
    for task in tasks_in(solutions_dir):
        try:
            generated[task.path.name] = make_exercise(
                task.path.read_text(encoding="utf-8"), task.number, source_name=task.path.name)
        except ValueError as exc:
            raise ValueError(f"{task.path}: {exc}") from None
    return generated


def digest(text: str | bytes) -> str:
    """SHA-256 of a file's text (UTF-8), as recorded in :data:`RECORD_NAME`."""
    data = text.encode("utf-8") if isinstance(text, str) else text
    return hashlib.sha256(data).hexdigest()


def read_record(exercises_dir: str | Path) -> dict[str, str]:
    """The digests the generator recorded in ``exercises_dir`` (empty if there is no record)."""
    path = Path(exercises_dir) / RECORD_NAME
    try:
        files = json.loads(path.read_text(encoding="utf-8"))["files"]
    except (OSError, ValueError, KeyError, TypeError):
        return {}
    return {str(k): str(v) for k, v in files.items()} if isinstance(files, dict) else {}


def make_exercises(solutions_dir: str | Path, exercises_dir: str | Path, *,
                   force: bool = False) -> ExerciseUpdate:
    """Write the student version of every ``task*.py`` in ``solutions_dir`` to ``exercises_dir``.

    A student's work is never lost. The folder keeps a record
    (:data:`RECORD_NAME`) of the digest of every file as the generator wrote it.
    A file is (re)written only if it is missing or still exactly what the
    generator wrote last time; a file that was edited since, or whose origin is
    unknown (no record), is left alone and listed in ``kept``. With ``force``
    such a file is replaced too, after its content has been copied to
    ``<name>.bak`` (``.bak1``, ``.bak2``, ... if taken). Files whose solution is
    gone are deleted only if untouched. Files other than ``task*.py`` are never
    touched. All scripts are converted before anything is written, so a marker
    error leaves ``exercises_dir`` as it was.

    Nothing is ever half-written (:class:`planar3dof.files.FileBatch`): every
    new file goes to a temporary file in ``exercises_dir`` first; only when all
    of them are complete do they replace the old files, and the record comes
    last, so it never lists a file that is not in place. A failed write (a full
    disk) or an interrupt before that point removes the temporary files and
    leaves the folder exactly as it was; temporary files of a run that was
    killed are removed by the next run.

    Parameters
    ----------
    solutions_dir, exercises_dir : str or Path
        The two folders; ``exercises_dir`` is created if needed.
    force : bool
        Also replace edited files (keeping a copy of each).

    Returns
    -------
    ExerciseUpdate

    Raises
    ------
    FileNotFoundError, ValueError
        As :func:`generated_exercises`.
    planar3dof.files.WriteError
        If a file could not be written, naming it; nothing was changed then
        (unless its ``replaced`` lists files already put in place).
    """
    generated = generated_exercises(solutions_dir)
    exercises_dir = Path(exercises_dir)
    created = not exercises_dir.exists()
    exercises_dir.mkdir(parents=True, exist_ok=True)
    remove_leftovers(exercises_dir)  # of a run that was killed while it wrote
    try:
        with FileBatch() as batch:  # every file written first, then all put in place
            update = _stage_exercises(batch, generated, exercises_dir, force)
    except BaseException:
        if created:
            with contextlib.suppress(OSError):
                exercises_dir.rmdir()  # made for this run, and still empty
        raise
    return update


def _stage_exercises(batch: FileBatch, generated: dict[str, str], exercises_dir: Path,
                     force: bool) -> ExerciseUpdate:
    """Stage the files of :func:`make_exercises` in ``batch``; the record is staged last."""
    record = read_record(exercises_dir)
    new_record: dict[str, str] = {}
    update = ExerciseUpdate([], [], [], [], [], [])
    for name, text in generated.items():
        target = exercises_dir / name
        data = text.encode("utf-8")
        if target.is_file():
            current = target.read_bytes()
            if current == data:
                update.unchanged.append(target)
            elif record.get(name) == digest(current):
                batch.write_bytes(target, data)
                update.written.append(target)
            elif force:
                backup = _free_backup(target)
                batch.write_bytes(backup, current)  # put in place before the new version
                batch.write_bytes(target, data)
                update.replaced.append((target, backup))
            else:
                update.kept.append(target)
                if name in record:
                    new_record[name] = record[name]
                continue
        else:
            batch.write_bytes(target, data)
            update.written.append(target)
        new_record[name] = digest(data)
    for stale in sorted(exercises_dir.glob("task*.py")):
        if stale.name in generated:
            continue
        if record.get(stale.name) == digest(stale.read_bytes()):
            batch.remove(stale)
            update.removed.append(stale)
        else:
            update.kept_stale.append(stale)
    text = json.dumps({"about": "written by planar3dof make-exercises: the digest of each file "
                                "as generated, so that edited files are never overwritten",
                       "files": dict(sorted(new_record.items()))}, indent=1) + "\n"
    record_path = exercises_dir / RECORD_NAME
    if not record_path.is_file() or record_path.read_text(encoding="utf-8") != text:
        batch.write_text(record_path, text)  # last: it never names a file not yet in place
    return update


def _free_backup(target: Path) -> Path:
    candidate = target.with_name(target.name + ".bak")
    number = 1
    while candidate.exists():
        candidate = target.with_name(f"{target.name}.bak{number}")
        number += 1
    return candidate


def _check_python(text: str, what: str) -> None:
    try:
        ast.parse(text)
    except SyntaxError as exc:
        raise ValueError(f"line {exc.lineno}: {what} is not valid Python: {exc.msg}") from None


def _own_line_comments(source_text: str, lines: list[str]):
    """``(line number, comment)`` for every comment that stands on a line of its own."""
    tokens = tokenize.generate_tokens(io.StringIO(source_text).readline)
    for token in tokens:
        if token.type != tokenize.COMMENT:
            continue
        number, column = token.start
        marker = _BEGIN.match(token.string) or _END.match(token.string)
        if lines[number - 1][:column].strip():
            if marker:
                raise ValueError(f"line {number}: a solution marker must stand on a line "
                                 f"of its own")
            continue
        yield number, token.string


def _block(lines: list[str], begin: int, end: int, rest: str) -> SolutionBlock:
    begin_line = lines[begin - 1]
    indent = begin_line[:len(begin_line) - len(begin_line.lstrip())]
    rest = rest.strip()
    reference = None
    match = _REFERENCE.match(rest)
    if match:
        reference = " ".join(match.group("ref").split())
        rest = match.group("desc")
    description = rest.strip().lstrip(":-\u2013 ").strip()
    if not description:
        raise ValueError(f"line {begin}: BEGIN SOLUTION needs a short description of what to "
                         f"implement, e.g. '# BEGIN SOLUTION (Problem 2.2.1) the PD law'")
    hints = []
    for line in lines[begin:end - 1]:
        stripped = line.strip()
        if not _HINT.match(stripped):
            break
        hints.append(stripped)
    return SolutionBlock(begin, end, indent, reference, description, tuple(hints))


def _docstring_end(source_text: str, lines: list[str]) -> int:
    """Number of lines before the header: through the module docstring, or a shebang/coding line."""
    body = ast.parse(source_text).body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
            and isinstance(body[0].value.value, str):
        return body[0].end_lineno or 0
    count = 0
    for line in lines[:2]:
        if line.startswith("#!") or re.match(r"^#.*coding[:=]", line):
            count += 1
        else:
            break
    return count


def _header(source_name: str | None, task_number: int, has_blocks: bool) -> list[str]:
    source = f"solutions/{source_name}" if source_name else f"the Task {task_number} solution"
    lines = [
        f"# Student version, generated from {source}",
        "# by `planar3dof make-exercises`: fill in the places that raise NotImplementedError,",
        "# then run this file. `planar3dof make-exercises` never overwrites a file you edited.",
    ] if has_blocks else [
        f"# Student version, generated from {source}",
        "# by `planar3dof make-exercises`. Nothing to fill in: change the parameters and run it.",
        "# `planar3dof make-exercises` never overwrites a file you edited.",
    ]
    if has_blocks:
        lines += [
            "# The removed solution code leaves names unused or undefined until you fill it in:",
            f"# ruff: noqa: {', '.join(_LINT_CODES)}",
        ]
    return lines


def _quote(text: str) -> str:
    escaped = text.replace("\\", "\\\\").replace('"', '\\"').replace("\t", "\\t")
    return f'"{escaped}"'


def _raise_lines(indent: str, message: str) -> list[str]:
    single = f"{indent}raise NotImplementedError({_quote(message)})"
    if len(single.expandtabs()) <= _LINE_LENGTH:
        return [single]
    inner = indent + "    "
    room = _LINE_LENGTH - len(inner.expandtabs())
    pieces: list[str] = []
    for word in re.findall(r"\S+\s*", message):
        if pieces and len(_quote(pieces[-1] + word)) <= room:
            pieces[-1] += word
        else:
            pieces.append(word)
    return [f"{indent}raise NotImplementedError(",
            *(inner + _quote(piece) for piece in pieces),
            f"{indent})"]
