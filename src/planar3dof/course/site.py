"""The course site: theory, tasks, figures, numbers and notebooks as one static HTML site.

``planar3dof site --out DIR [--audience student|instructor]`` (see
:func:`build_site`) assembles a Sphinx source tree from the checkout in
``<root>/build/site-src/<audience>/`` (:func:`assemble_site`) and runs
Sphinx on it in a subprocess (``python -m sphinx -b html``). The tree holds

* ``conf.py`` and the static files of ``docs/site/`` (the theme's style, the
  vendored mermaid), and ``_site.json`` with the audience and version;
* ``tasks_src/lab-3-N/taskNN_<name>.py``: one script per task, grouped by lab
  section, for sphinx-gallery to turn into a page and a notebook (``.ipynb``)
  each: the **exercise** with its blanks for the student build
  (:func:`planar3dof.course.exercises.generated_exercises`, in memory; nothing
  is written to ``exercises/``), the reference solution for the instructor
  build. The scripts are not run: the title line of the docstring gets an
  underline, nothing else changes;
* ``_extras/taskNN_<name>.rst``: what goes on a task page after its text (the
  site's Sphinx extension, :mod:`planar3dof.course.site_sphinx`, puts it
  there): the figures of the last ``planar3dof run all`` (``figures/``), the
  numbers of ``figures/numbers.json`` as a table with the units of
  :mod:`planar3dof.course.units`, and the theory problems the task uses
  (the ``(Problem x.y.z)`` and ``(Task N)`` references of its solution
  blocks, the problems whose code pointers name its script, and the theory
  section of its lab section: lab 3.N goes with theory 2.N);
* ``theory/``: the worked answers (``solutions/theory/*.md``, MyST), with a
  target per problem (``problem-2.2.1``);
* ``guide.md`` (the library parts of the README), ``api/`` (a page per
  module, from the numpydoc docstrings), ``index.md``, ``figures/``.

Files are written only when their content changes and Sphinx keeps its
environment in ``<root>/build/site-src/<audience>-doctrees``, so a rebuild
with unchanged scripts, figures and theory reads nothing again (Sphinx's own
incremental build). The packages it needs are those of the ``docs`` extra
(:data:`SITE_PACKAGES`).
"""

from __future__ import annotations

import ast
import functools
import importlib
import importlib.util
import inspect
import json
import os
import re
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ..files import atomic_write, atomic_write_bytes
from .checkout import checkout_root
from .exercises import generated_exercises, solution_blocks
from .numbers import (
    NUMBERS_FILE,
    format_value,
    is_records,
    read_numbers,
    record_columns,
    walk_numbers,
)
from .tasks import Task, tasks_in
from .units import unit_of

__all__ = ["AUDIENCES", "SITE_PACKAGES", "SITE_SOURCE", "SiteBuild", "build_site",
           "assemble_site", "missing_site_packages", "problem_references", "task_references",
           "numbers_rst", "api_modules", "theory_section_of", "canonical_candidates", "POINTER",
           "figure_label"]

#: The two editions of the site: exercises with blanks, or the reference solutions.
AUDIENCES = ("student", "instructor")
#: Import name -> distribution of each package the site build needs (the ``docs`` extra).
SITE_PACKAGES = {"sphinx": "sphinx", "sphinx_gallery": "sphinx-gallery",
                 "myst_parser": "myst-parser", "numpydoc": "numpydoc",
                 "latex2mathml": "latex2mathml", "furo": "furo"}
#: Folder of the checkout with the assembled source trees (one per audience).
SITE_SOURCE = Path("build") / "site-src"

#: A code pointer to the library: ``planar3dof`` and dotted names below it.
POINTER = re.compile(r"planar3dof(?:\.[A-Za-z_]\w*)*")
_FIGURE_SUFFIXES = (".png", ".gif")
_PROBLEM = re.compile(r"\b(\d+\.\d+\.\d+)\b")
_TASK_REF = re.compile(r"\bTasks?\s+(\d+)")
_CODE_LINE = re.compile(r"^Code:(?P<pointers>.*)$", re.MULTILINE)
_PROBLEM_HEADING = re.compile(r"^#{2,4}\s+Problem\s+(?P<number>\d+\.\d+\.\d+)\b.*$",
                              re.MULTILINE)
_GUIDE_SECTIONS = ("Example", "The model", "Simulation", "Task space and orientation",
                   "Control, analysis and inverse kinematics")
_FALLBACK_SECTION_NAMES = {"3.1": "The arm and its model"}
# modules of the package without an API page: the command line, the grader, the site itself
_NOT_IN_API = re.compile(r"planar3dof\.(?:__main__|course\.(?:cli|grading|site|site_sphinx))\b")
_PACKAGE = Path(__file__).resolve().parents[1]  # src/planar3dof
# sphinx-gallery's outputs beside each task page
_GALLERY_OUTPUTS = (".rst", ".py", ".ipynb", ".zip", ".codeobj.json", ".py.md5", ".rst.md5")


@dataclass(frozen=True)
class SiteBuild:
    """What :func:`build_site` made.

    Attributes
    ----------
    out : Path
        The site: open ``out/index.html``.
    audience : str
        ``"student"`` or ``"instructor"``.
    source : Path
        The assembled Sphinx source tree.
    seconds : float
        Wall time of assembling and building, in s.
    pages : int
        Number of HTML pages in ``out``.
    read : int
        Number of pages Sphinx read anew (added or changed): all of them in a
        first build, none in a rebuild where nothing changed.
    warnings : list of str
        Sphinx's warnings (empty for a clean build).
    """

    out: Path
    audience: str
    source: Path
    seconds: float
    pages: int
    read: int
    warnings: list[str] = field(default_factory=list)


def missing_site_packages() -> list[str]:
    """The distributions of :data:`SITE_PACKAGES` that are not installed (``pip`` names)."""
    return [dist for name, dist in SITE_PACKAGES.items()
            if importlib.util.find_spec(name) is None]


def build_site(root: str | Path | None = None, out: str | Path = "build/site",
               audience: str = "student", *, jobs: int = 2, work: str | Path | None = None,
               tasks: Sequence[int] | None = None, api: bool = True,
               progress: Callable[[str], None] | None = None) -> SiteBuild:
    """Build the course site of a checkout into ``out``.

    Parameters
    ----------
    root : str or Path, optional
        The checkout (default: found from the working directory).
    out : str or Path
        Folder of the site (created; its parent must exist). Relative paths
        are taken from the working directory.
    audience : {"student", "instructor"}
        The student edition (exercise scripts with blanks, no solution code
        anywhere) or the instructor edition (the reference solutions).
    jobs : int
        Worker processes for Sphinx (``-j``), 1 or more; two read and write
        the pages in about 2/3 of the time one takes.
    work : str or Path, optional
        Folder for the source tree (``<work>/<audience>``) and Sphinx's
        environment (``<work>/<audience>-doctrees``), kept between builds so
        that a rebuild reads only what changed. Default:
        ``<root>/build/site-src``.
    tasks : sequence of int, optional
        Only these tasks' pages (a quick preview); default: every task.
    api : bool
        Build the API pages (without them, a preview: code pointers stay text).
    progress : callable, optional
        Called with a line of text before each stage.

    Returns
    -------
    SiteBuild

    Raises
    ------
    ValueError
        For an unknown ``audience``, a bad ``jobs``, an ``out`` that is a
        file or whose parent does not exist, or a task script the registry
        or the exercise generator refuses.
    ModuleNotFoundError
        If a package of the ``docs`` extra is missing (named in the message).
    RuntimeError
        If Sphinx fails, with the end of its output.
    """
    if audience not in AUDIENCES:
        raise ValueError(f"audience must be one of {', '.join(AUDIENCES)}, got {audience!r}")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be a positive integer, got {jobs!r}")
    out = Path(out).expanduser().resolve()
    if out.exists() and not out.is_dir():
        raise ValueError(f"out {out} is a file, expected a folder")
    if not out.parent.is_dir():
        raise ValueError(f"out {out}: the folder {out.parent} does not exist")
    missing = missing_site_packages()
    if missing:
        raise ModuleNotFoundError(f"the site needs {', '.join(missing)}: install them with "
                                  f"pip install -e \".[docs]\"")
    say = progress or (lambda line: None)
    start = time.perf_counter()
    root = checkout_root(root)
    work = root / SITE_SOURCE if work is None else Path(work).expanduser().resolve()
    say(f"assembling the {audience} edition in {work / audience}")
    source = assemble_site(root, audience, work=work, tasks=tasks, api=api)
    doctrees = work / f"{audience}-doctrees"
    command = [sys.executable, "-m", "sphinx", "-b", "html", "-d", str(doctrees),
               "-j", str(jobs), str(source), str(out)]
    say(f"running sphinx -b html -j {jobs} (the scripts are not run)")
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONDONTWRITEBYTECODE": "1"}
    done = subprocess.run(command, capture_output=True, text=True, env=env, cwd=source,
                          check=False)
    warnings = [line for line in done.stderr.splitlines() if "WARNING" in line
                or "ERROR" in line]
    if done.returncode != 0:
        tail = "\n".join((done.stdout + done.stderr).strip().splitlines()[-25:])
        raise RuntimeError(f"sphinx failed (exit status {done.returncode}):\n{tail}")
    pages = sum(1 for _ in out.rglob("*.html"))
    counts = re.search(r"(\d+) added, (\d+) changed, (\d+) removed", done.stdout)
    read = int(counts[1]) + int(counts[2]) if counts else pages
    return SiteBuild(out, audience, source, time.perf_counter() - start, pages, read, warnings)


def assemble_site(root: str | Path, audience: str = "student", *,
                  work: str | Path | None = None, tasks: Sequence[int] | None = None,
                  api: bool = True) -> Path:
    """Write the Sphinx source tree of the site into ``<work>/<audience>/``.

    ``work`` defaults to ``<root>/build/site-src``; ``tasks`` and ``api`` as
    for :func:`build_site`.

    Only files whose content changed are written (their times tell Sphinx
    what to read again); files left from an earlier assembly that are no
    longer part of the site are removed, with the pages sphinx-gallery made
    of tasks that are gone.

    Returns
    -------
    Path
        The source tree (it holds ``conf.py``).

    Raises
    ------
    ValueError
        For an unknown ``audience``, or a task script that the registry or
        the exercise generator refuses.
    FileNotFoundError
        If ``root`` is not a checkout, or ``docs/site/conf.py`` is missing.
    """
    if not isinstance(api, bool):
        raise ValueError(f"api must be True or False, got {api!r}")
    if audience not in AUDIENCES:
        raise ValueError(f"audience must be one of {', '.join(AUDIENCES)}, got {audience!r}")
    root = checkout_root(root)
    static = root / "docs" / "site"
    if not (static / "conf.py").is_file():
        raise FileNotFoundError(f"{static / 'conf.py'} is missing: the site's configuration")
    work = root / SITE_SOURCE if work is None else Path(work).expanduser().resolve()
    tree = _Tree(work / audience)
    tasks = _selected(tasks_in(root / "solutions"), tasks)
    scripts = ({t.path.name: t.path.read_text(encoding="utf-8") for t in tasks}
               if audience == "instructor" else generated_exercises(root / "solutions"))
    solutions = {t.number: t.path.read_text(encoding="utf-8") for t in tasks}
    theory = _theory_files(root)
    figures = _figures(root, tasks, solutions)
    numbers = _numbers(root)
    sections = _section_names(tasks, theory)

    for path in sorted(static.rglob("*")):
        if path.is_file() and "__pycache__" not in path.parts:
            tree.copy(path, path.relative_to(static))
    tree.write("_site.json", json.dumps({"audience": audience, "version": _version(root),
                                         "builder": _builder_digest()}, indent=1) + "\n")
    tree.write("index.md", _index_page(root, audience, tasks, sections))
    guide = _guide_page(root)
    if guide:
        tree.write("guide.md", guide)
    tree.write("tasks_src/GALLERY_HEADER.rst", _gallery_header(audience))
    pointers = _script_pointers(theory)
    for section in sorted({t.section for t in tasks}, key=_section_key):
        tree.write(f"tasks_src/{_folder(section)}/GALLERY_HEADER.rst",
                   _section_header(section, sections[section], theory))
    for task in tasks:
        stem = task.path.stem
        tree.write(f"tasks_src/{_folder(task.section)}/{task.path.name}",
                   _titled(scripts[task.path.name]))
        tree.write(f"_extras/{stem}.rst", _extras(
            task, audience, figures[task.number], numbers.get(task.number), theory,
            task_references(solutions[task.number], task.number), pointers.get(stem, []),
            {t.number: t for t in tasks}))
        for figure in figures[task.number]:
            tree.copy(figure, Path("figures") / figure.name)
        if figures[task.number]:
            tree.thumbnail(next((f for f in figures[task.number] if f.suffix == ".png"),
                                figures[task.number][0]), Path("_thumbs") / f"{stem}.png")
    for section, text in theory.items():
        tree.write(f"theory/section-{section}.md", _theory_page(text, section))
    tree.write("theory/index.md", _theory_index(root, theory))
    modules = api_modules(audience) if api else []
    tree.write("api/index.rst", _api_index(modules))
    for module in modules:
        tree.write(f"api/{module}.rst", _api_page(module))
    tree.prune(keep=("tasks",), managed=("_static", "_extras", "_thumbs", "tasks_src", "theory",
                                         "api", "figures"))
    _prune_gallery(tree.base / "tasks", {t.path.stem for t in tasks})
    return tree.base


# -- what a task page links to ----------------------------------------------------------------

def problem_references(reference: str | None) -> list[str]:
    """The theory problems a solution block's reference names, e.g. ``["2.2.1"]``.

    ``reference`` is :attr:`planar3dof.course.exercises.SolutionBlock.reference`,
    e.g. ``"Problem 2.2.1"``, ``"Problems 2.5.1, 2.5.3"`` or ``"Task 5"``
    (no problem); ``None`` gives ``[]``.
    """
    if reference is None:
        return []
    if not isinstance(reference, str):
        raise ValueError(f"reference must be a str or None, got {type(reference).__name__}")
    if not re.match(r"\s*Problems?\b", reference):
        return []
    return list(dict.fromkeys(_PROBLEM.findall(reference)))


def task_references(source_text: str, number: int) -> tuple[list[str], list[int]]:
    """The problems and the other tasks that the solution blocks of a script refer to.

    Parameters
    ----------
    source_text : str
        The reference script.
    number : int
        Its task (a reference to itself is left out).

    Returns
    -------
    problems : list of str
        ``"x.y.z"`` of the ``(Problem x.y.z)`` references, in order, once each.
    tasks : list of int
        The numbers of the ``(Task N)`` references to other tasks.
    """
    problems: list[str] = []
    tasks: list[int] = []
    for block in solution_blocks(source_text):
        problems += problem_references(block.reference)
        if block.reference and re.match(r"\s*Tasks?\b", block.reference):
            tasks += [int(n) for n in _TASK_REF.findall(block.reference) if int(n) != number]
    return list(dict.fromkeys(problems)), list(dict.fromkeys(tasks))


def theory_section_of(lab_section: str) -> str | None:
    """The theory section of a lab section: ``"3.N"`` -> ``"2.N"`` (``None`` for others)."""
    if not isinstance(lab_section, str):
        raise ValueError(f"lab_section must be a str such as '3.2', got {lab_section!r}")
    match = re.fullmatch(r"3\.(\d+)", lab_section)
    return f"2.{match[1]}" if match else None


def numbers_rst(values: Mapping, task: int | None = None) -> str:
    """The numbers of a task's run as reStructuredText tables, with their units.

    One table of name, value and unit for the plain entries (nested dicts
    by dotted names), and one table per sub-table (a list of records, or a
    dict of records) with a column per record, as
    :func:`planar3dof.course.numbers.numbers_table` lays them out in the terminal.

    Parameters
    ----------
    values : mapping
        The numbers of one task, as ``figures/numbers.json`` records them.
    task : int, optional
        The task (for the units a task gives a name of its own).

    Returns
    -------
    str
        The tables (empty text for no numbers).
    """
    if not isinstance(values, Mapping):
        raise ValueError(f"values must be a dict of a task's numbers, got "
                         f"{type(values).__name__}")
    rows, tables = [], []
    for path, value in walk_numbers(values):
        if isinstance(value, list) and is_records(value):
            tables.append(_records_rst(path, value, task))
        else:
            rows.append([_literal(path), _literal(format_value(value)), unit_of(path, task) or ""])
    out = []
    if rows:
        out.append(_list_table(["quantity", "value", "unit"], rows, "task-numbers"))
    return "\n".join(out + tables)


def api_modules(audience: str = "instructor") -> list[str]:
    """The modules with an API page: the library's and the course wing's public modules.

    Every module of :mod:`planar3dof` whose name has no part starting with
    ``_``, except the command line, the grader and the site itself, the same
    in both editions (no docstring shows a task's solution: the leak test of
    the student site reads the API pages too).
    """
    if audience not in AUDIENCES:
        raise ValueError(f"audience must be one of {', '.join(AUDIENCES)}, got {audience!r}")
    names = []
    for path in sorted(_PACKAGE.rglob("*.py")):
        parts = path.relative_to(_PACKAGE.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        name = ".".join(parts)
        if any(part.startswith("_") for part in parts) or _NOT_IN_API.match(name):
            continue
        names.append(name)
    return sorted(names)


def canonical_candidates(dotted: str) -> list[str]:
    """The names under which the API pages may document the object ``dotted`` names.

    ``dotted`` is a name as the code pointers write it, through the package
    that re-exports the object (``"planar3dof.control.JointPD"``,
    ``"planar3dof.Arm.forward_dynamics"``). The object is imported; the
    candidates are its defining module and qualified name
    (``"planar3dof.control.joint.JointPD"``), then the canonical name of its
    owner (module or class) with the last part of ``dotted``
    (``"planar3dof.arm.Arm.forward_dynamics"``, for a method inherited from a
    mixin), then ``dotted`` itself.

    Returns
    -------
    list of str
        Distinct names, most specific first; ``[]`` if ``dotted`` does not
        name an importable object of planar3dof.
    """
    if not isinstance(dotted, str) or not POINTER.fullmatch(dotted):
        return []
    parts = dotted.split(".")
    owner = None
    for size in range(len(parts), 0, -1):
        try:
            owner = importlib.import_module(".".join(parts[:size]))
        except ImportError:
            continue
        break
    if owner is None:
        return []
    chain = [owner]
    for attribute in parts[size:]:
        # a module's names through getattr (the package loads them on first use), a class's
        # statically (the descriptor, not what it gives)
        lookup = getattr if inspect.ismodule(chain[-1]) else inspect.getattr_static
        try:
            chain.append(lookup(chain[-1], attribute))
        except AttributeError:
            return []
    names = []
    own = _own_name(chain[-1])
    if own:
        names.append(own)
    if len(chain) > 1:
        if inspect.ismodule(chain[-2]) and not own:  # module data: where it is defined
            names += [f"{m}.{parts[-1]}" for m in _modules_holding(chain[-1], parts[-1])]
        parent = _own_name(chain[-2])
        if parent:
            names.append(f"{parent}.{parts[-1]}")
    names.append(dotted)
    return list(dict.fromkeys(names))


def _modules_holding(value, name: str) -> list[str]:
    """The loaded planar3dof modules that bind ``name`` to ``value``, deepest first."""
    import sys

    found = [module_name for module_name, module in list(sys.modules.items())
             if (module_name == "planar3dof" or module_name.startswith("planar3dof."))
             and getattr(module, "__dict__", {}).get(name, _MISSING) is value]
    return sorted(found, key=lambda m: (-m.count("."), m))


_MISSING = object()


def _own_name(obj) -> str | None:
    """``module.qualname`` of a module, class or function of planar3dof, else ``None``."""
    if inspect.ismodule(obj):
        name = obj.__name__
    else:
        target = obj.fget if isinstance(obj, property) else obj
        target = getattr(target, "__func__", target)  # staticmethod, classmethod
        if isinstance(target, functools.cached_property):
            target = target.func
        module, qualname = getattr(target, "__module__", None), getattr(target, "__qualname__",
                                                                         None)
        if not (isinstance(module, str) and isinstance(qualname, str)) or "<" in qualname:
            return None
        name = f"{module}.{qualname}"
    return name if name == "planar3dof" or name.startswith("planar3dof.") else None


# -- the source tree --------------------------------------------------------------------------

class _Tree:
    """The files of one source tree, written only when their content changes."""

    def __init__(self, base: Path) -> None:
        self.base = base
        self.written: set[Path] = set()
        base.mkdir(parents=True, exist_ok=True)

    def write(self, relative: str | Path, content: str | bytes) -> None:
        target = self.base / relative
        data = content.encode("utf-8") if isinstance(content, str) else content
        self.written.add(target)
        if target.is_file() and target.read_bytes() == data:
            return
        atomic_write_bytes(target, data, parents=True)

    def copy(self, source: Path, relative: str | Path) -> None:
        target = self.base / relative
        self.written.add(target)
        if target.is_file() and target.stat().st_size == source.stat().st_size and \
                target.read_bytes() == source.read_bytes():
            return
        atomic_write_bytes(target, source.read_bytes(), parents=True)

    def thumbnail(self, figure: Path, relative: str | Path) -> None:
        """A 400 x 280 px thumbnail of ``figure`` (remade only when the figure is newer)."""
        target = self.base / relative
        self.written.add(target)
        if target.is_file() and target.stat().st_mtime_ns >= figure.stat().st_mtime_ns:
            return
        target.parent.mkdir(parents=True, exist_ok=True)
        _draw_thumbnail(figure, target)

    def prune(self, keep: tuple[str, ...], managed: tuple[str, ...]) -> None:
        """Remove files below ``managed`` folders, and top-level files, not written this time."""
        for path in sorted(self.base.rglob("*"), reverse=True):
            relative = path.relative_to(self.base)
            top = relative.parts[0]
            if top in keep or top.endswith("-doctrees"):
                continue
            if path.is_file() and path not in self.written and \
                    (top in managed or len(relative.parts) == 1):
                path.unlink()
            elif path.is_dir() and top in managed and not any(path.iterdir()):
                path.rmdir()


def _draw_thumbnail(figure: Path, target: Path) -> None:
    from PIL import Image  # a dependency of matplotlib

    with Image.open(figure) as image:
        image.seek(0)
        pixels = image.convert("RGB")
        pixels.thumbnail((400, 280))
        canvas = Image.new("RGB", (400, 280), "white")
        canvas.paste(pixels, ((400 - pixels.width) // 2, (280 - pixels.height) // 2))
        atomic_write(target, lambda stream: canvas.save(stream, format="PNG", optimize=True),
                     parents=True)


def _prune_gallery(gallery: Path, stems: set[str]) -> None:
    """Remove what sphinx-gallery made of task scripts that are gone."""
    if not gallery.is_dir():
        return
    for path in gallery.rglob("task*"):
        if not path.is_file():
            continue
        stem = next((path.name[:-len(s)] for s in _GALLERY_OUTPUTS if path.name.endswith(s)),
                    None)
        if stem is not None and re.fullmatch(r"task\d{2,}_\w+", stem) and stem not in stems:
            path.unlink()


# -- pieces of the tree -----------------------------------------------------------------------

def _selected(tasks: tuple[Task, ...], numbers: Sequence[int] | None) -> tuple[Task, ...]:
    """The tasks ``numbers`` names (all for ``None``); a number without a task is an error."""
    if numbers is None:
        return tasks
    if isinstance(numbers, (str, bytes)) or not all(
            isinstance(n, int) and not isinstance(n, bool) for n in numbers):
        raise ValueError(f"tasks must be a sequence of task numbers, got {numbers!r}")
    have = {t.number for t in tasks}
    unknown = sorted(set(numbers) - have)
    if unknown:
        raise ValueError(f"tasks: the checkout has no task {', '.join(map(str, unknown))}")
    return tuple(t for t in tasks if t.number in set(numbers))


def _builder_digest() -> str:
    """A digest of the site's own code: a new version of it makes Sphinx read everything anew."""
    import hashlib

    here = Path(__file__).parent
    data = b"".join((here / name).read_bytes() for name in ("site.py", "site_sphinx.py"))
    return hashlib.sha256(data).hexdigest()[:16]


def _version(root: Path) -> str:
    match = re.search(r'^version\s*=\s*"([^"]+)"', (root / "pyproject.toml").read_text(
        encoding="utf-8"), re.MULTILINE)
    return match[1] if match else "0"


def _theory_files(root: Path) -> dict[str, str]:
    """``{"2.2": text, ...}`` of ``solutions/theory/section-2.N.md``."""
    folder = root / "solutions" / "theory"
    found = {}
    for path in sorted(folder.glob("section-*.md")) if folder.is_dir() else []:
        match = re.fullmatch(r"section-(\d+\.\d+)\.md", path.name)
        if match:
            found[match[1]] = path.read_text(encoding="utf-8")
    return dict(sorted(found.items(), key=lambda kv: _section_key(kv[0])))


def _figures(root: Path, tasks, solutions: Mapping[int, str]) -> dict[int, list[Path]]:
    """Each task's figures in ``figures/``, in the order its script names them."""
    folder = root / "figures"
    files = sorted(p for p in folder.glob("task*") if p.suffix in _FIGURE_SUFFIXES) \
        if folder.is_dir() else []
    found = {}
    for task in tasks:
        own = [p for p in files if p.name.startswith(task.prefix + "_")]
        text = solutions[task.number]

        def order(path: Path, text: str = text) -> tuple[int, str]:
            at = text.find(path.name)
            return (at if at >= 0 else len(text), path.name)

        found[task.number] = sorted(own, key=order)
    return found


def _numbers(root: Path) -> dict[int, dict]:
    try:
        return read_numbers(root / "figures" / NUMBERS_FILE)
    except (FileNotFoundError, ValueError):
        return {}


def _section_key(section: str) -> tuple[int, ...]:
    return tuple(int(p) for p in section.split("."))


def _folder(section: str) -> str:
    return "lab-" + section.replace(".", "-")


def _section_names(tasks, theory: Mapping[str, str]) -> dict[str, str]:
    """The name of each lab section: the title of its theory section, e.g. ``"Joint control"``."""
    names = {}
    for section in {t.section for t in tasks}:
        text = theory.get(theory_section_of(section) or "", "")
        heading = re.search(r"^#\s+Section\s+[\d.]+\s*[–—-]\s*(?P<name>.+?)\s*$", text,
                            re.MULTILINE)
        names[section] = heading["name"] if heading else _FALLBACK_SECTION_NAMES.get(
            section, f"Lab section {section}")
    return names


def _script_pointers(theory: Mapping[str, str]) -> dict[str, list[str]]:
    """Task script stem -> the problems whose ``Code:`` line names ``solutions/<stem>.py``."""
    found: dict[str, list[str]] = {}
    for text in theory.values():
        headings = list(_PROBLEM_HEADING.finditer(text))
        for code in _CODE_LINE.finditer(text):
            problem = next((h["number"] for h in reversed(headings)
                            if h.start() < code.start()), None)
            if problem is None:
                continue
            for stem in re.findall(r"solutions/(task\d{2,}_\w+)\.py", code["pointers"]):
                found.setdefault(stem, [])
                if problem not in found[stem]:
                    found[stem].append(problem)
    return found


def _titled(script: str) -> str:
    """The script with its docstring's first line underlined (the page title for sphinx-gallery).

    The first line stays as it is, so the downloaded script keeps its header.
    """
    match = re.match(r'(?P<open>[rRuU]?"""|[rRuU]?\'\'\')(?P<title>[^\n]*)\n', script)
    if match is None:
        return script
    underline = "=" * max(len(match["title"].strip()), 3)
    return script[:match.end()] + underline + "\n" + script[match.end():]


def _gallery_header(audience: str) -> str:
    edition = ("Each page shows the task's text, the figures and numbers of the reference run, "
               "the theory problems it uses and the exercise script with its blanks "
               "(``raise NotImplementedError``), with downloads of the script and of a Jupyter "
               "notebook of it at the end." if audience == "student" else
               "Each page shows the task's text with its explanations, the figures and numbers "
               "of the reference run, the theory problems it uses and the reference solution, "
               "with downloads of the script and of a Jupyter notebook of it at the end.")
    return f"""\
.. _tasks:

The tasks
=========

The lab's simulation tasks, by lab section. {edition}
The figures and numbers are those of the last ``planar3dof run all`` of the checkout the
site was built from; the scripts were not run to build it.
"""


def _section_header(section: str, name: str, theory: Mapping[str, str]) -> str:
    title = f"Lab {section}: {name}"
    theory_section = theory_section_of(section)
    text = (f"Theory: :doc:`Section {theory_section} </theory/section-{theory_section}>`."
            if theory_section in theory else "")
    return f"{title}\n{'-' * len(title)}\n\n{text}\n"


def _extras(task: Task, audience: str, figures: list[Path], values, theory: Mapping[str, str],
            references: tuple[list[str], list[int]], pointed: list[str],
            tasks: Mapping[int, Task]) -> str:
    """The part of a task page between its text and its script (reStructuredText)."""
    stem = task.path.stem
    download = f"sphx_glr_download_tasks_{_folder(task.section)}_{stem}.py"
    if audience == "student":
        intro = (f".. note::\n\n   This is the exercise: the places to fill in raise "
                 f"``NotImplementedError`` with a hint. Work in ``exercises/{task.path.name}`` "
                 f"of the checkout (or the :ref:`notebook <{download}>`), run it with "
                 f"``python exercises/{task.path.name}`` and check your functions with "
                 f"``planar3dof check exercises/{task.path.name}``.\n")
    else:
        intro = (f".. note::\n\n   Instructor edition: the reference solution "
                 f"``solutions/{task.path.name}``, which produced the figures and numbers "
                 f"below (``planar3dof run {task.number}``). The students' edition shows the "
                 f"exercise with its blanks instead.\n")
    parts = [intro]
    parts.append(_heading("Figures"))
    if figures:
        for figure in figures:
            parts.append(f".. _{figure_label(figure.name)}:\n\n"
                         f".. figure:: /figures/{figure.name}\n"
                         f"   :alt: {figure.stem.replace('_', ' ')}\n"
                         f"   :class: task-figure\n\n"
                         f"   ``figures/{figure.name}``\n")
    else:
        parts.append("No figures yet: ``planar3dof run all`` makes them.\n")
    parts.append(_heading("Numbers"))
    if values:
        parts.append(f"What ``main()`` returned in the last full run "
                     f"(``figures/{NUMBERS_FILE}``), with the units of "
                     f"``planar3dof.course.units``.\n")
        parts.append(numbers_rst(values, task.number))
    else:
        parts.append(f"No numbers recorded yet: ``planar3dof run {task.number}`` (a full run) "
                     f"writes them to ``figures/{NUMBERS_FILE}``.\n")
    parts.append(_heading("Theory"))
    problems, others = references
    lines = []
    section = theory_section_of(task.section)
    if section in theory:
        lines.append(f"* Lab section {task.section} goes with theory "
                     f":doc:`Section {section} </theory/section-{section}>`.")
    for number in problems:
        lines.append(f"* :ref:`Problem {number} <problem-{number}>`: "
                     f"the blanks of this script that implement it.")
    for number in pointed:
        if number not in problems:
            lines.append(f"* :ref:`Problem {number} <problem-{number}>`: its answer points to "
                         f"this script.")
    for number in others:
        if number in tasks:
            other = tasks[number]
            lines.append(f"* Builds on :doc:`Task {number} "
                         f"</tasks/{_folder(other.section)}/{other.path.stem}>`.")
    if section not in theory:
        lines.append(f"* Lab section {task.section} has no theory section of its own: the "
                     f"model is summed up in the :doc:`library guide </guide>`.")
    parts.append("\n".join(lines) + "\n")
    parts.append(_heading("The script"))
    what = "exercise" if audience == "student" else "reference solution"
    parts.append(f"The {what}, cell by cell (the ``# %%`` cells of the script). Run it "
                 f"from the checkout with ``python "
                 f"{'exercises' if audience == 'student' else 'solutions'}/{task.path.name}"
                 f"`` (``--quick`` for a short run, ``--show`` to see the figures).\n")
    return "\n".join(parts)


def figure_label(name: str) -> str:
    """The target of a figure on its task page: ``"task02_free_motion.gif"`` ->
    ``"figure-task02_free_motion-gif"``."""
    stem, _, suffix = name.rpartition(".")
    return f"figure-{stem}-{suffix}".lower()


def _heading(title: str) -> str:
    return f"{title}\n{'-' * len(title)}\n"


def _records_rst(name: str, records: list, task: int | None) -> str:
    heads, fields = record_columns(records)
    rows = [[_literal(f), unit_of(f"{name}.{f}", task) or ""]
            + [_literal(format_value(r.get(f), digits=3)) if f in r else "" for r in records]
            for f in fields]
    return f"``{name}``:\n\n" + _list_table(["quantity", "unit"] + [_escape(h) for h in heads],
                                           rows, "task-numbers")


def _list_table(head: list[str], rows: list[list[str]], css: str) -> str:
    lines = [".. list-table::", "   :header-rows: 1", f"   :class: {css}", ""]
    for row in [head] + rows:
        lines.append(f"   * - {row[0] or ' '}")
        lines += [f"     - {cell or ' '}" for cell in row[1:]]
    return "\n".join(lines) + "\n"





def _literal(text: str) -> str:
    text = " ".join(str(text).split())
    return f"``{text}``" if text and "``" not in text else _escape(text)


def _escape(text: str) -> str:
    return re.sub(r"([\\`*_|])", r"\\\1", " ".join(str(text).split()))


def _index_page(root: Path, audience: str, tasks, sections: Mapping[str, str]) -> str:
    readme = (root / "README.md").read_text(encoding="utf-8") if (root / "README.md").is_file() \
        else ""
    intro = re.search(r"^# [^\n]*\n+(?P<text>.*?)\n\n", readme, re.DOTALL)
    about = intro["text"] if intro else "Dynamics and control of a 3-DOF planar arm."
    if audience == "student":
        edition = ("This is the **student edition**: the task pages show the exercise scripts "
                   "with the places to fill in (``NotImplementedError``), and their notebooks "
                   "have the same blanks. Work on the exercises in ``exercises/`` of the "
                   "checkout and check them with ``planar3dof check``.")
    else:
        edition = ("This is the **instructor edition**: the task pages show the reference "
                   "solutions with their explanations, and their notebooks run the solutions.")
    by_section = []
    for section in sorted({t.section for t in tasks}, key=_section_key):
        numbers = [t.number for t in tasks if t.section == section]
        span = f"{numbers[0]}" if len(numbers) == 1 else f"{numbers[0]}–{numbers[-1]}"
        by_section.append(f"| {section} | {sections[section]} | {{doc}}`Tasks {span} "
                          f"<tasks/{_folder(section)}/index>` |")
    table = "\n".join(["| lab | topic | tasks |", "|---|---|---|", *by_section])
    guide = "guide\n" if (root / "README.md").is_file() else ""
    return f"""\
# planar3dof course

{about}

{edition}

- {{doc}}`The tasks <tasks/index>`: {len(tasks)} simulation tasks by lab section, each with its
  text, its figures and numbers, the theory it uses, the script and a Jupyter notebook to
  download.
- {{doc}}`Theory <theory/index>`: worked answers to the theory problems, one page per section,
  with the formulas and block diagrams.
- {{doc}}`Library guide <guide>`: the model, the simulation and the controllers in short.
- {{doc}}`API reference <api/index>`: every module, class and function of the library.

{table}

The site works offline: everything it shows is in its folder.

```{{toctree}}
:hidden:
:maxdepth: 2

tasks/index
theory/index
{guide}api/index
```
"""


def _guide_page(root: Path) -> str:
    """The library parts of the README (:data:`_GUIDE_SECTIONS`), as one page."""
    path = root / "README.md"
    if not path.is_file():
        return ""
    text = path.read_text(encoding="utf-8")
    headings = [(m.start(), m[1]) for m in re.finditer(r"^## (.+?)\s*$", text, re.MULTILINE)]
    parts = []
    for index, (start, title) in enumerate(headings):
        if title in _GUIDE_SECTIONS:
            end = headings[index + 1][0] if index + 1 < len(headings) else len(text)
            parts.append(text[start:end].rstrip() + "\n")
    if not parts:
        return ""
    return ("# Library guide\n\nThe library in short, from the project's README: the model, the "
            "simulation, the task space and the controllers. The "
            "{doc}`API reference <api/index>` has every function.\n\n" + "\n".join(parts))


def _theory_page(text: str, section: str) -> str:
    """A theory section with a target before each problem's heading (``problem-2.2.1``)."""
    del section
    return _PROBLEM_HEADING.sub(lambda m: f"(problem-{m['number']})=\n{m[0]}", text)


def _theory_index(root: Path, theory: Mapping[str, str]) -> str:
    """The theory README (the table of one-line answers), with the sections in its toctree."""
    path = root / "solutions" / "theory" / "README.md"
    text = path.read_text(encoding="utf-8") if path.is_file() else "# Theory\n"
    entries = "\n".join(f"section-{section}" for section in theory)
    return f"{text.rstrip()}\n\n```{{toctree}}\n:hidden:\n\n{entries}\n```\n"


def _api_index(modules: list[str]) -> str:
    """The API index: a table of the modules with the first line of their docstrings.

    The module pages are not in the navigation tree (``:orphan:``): with them
    there, every page of the site would carry 40 more entries, which costs the
    theme a third of the build.
    """
    lines = ["API reference", "=============", "",
             "Every public module of the package, from its numpydoc docstrings. Angles are in "
             "rad and all quantities in SI units.", ""]
    if not modules:
        lines.append("This preview was built without the API pages "
                     "(``build_site(..., api=False)``).")
        return "\n".join(lines) + "\n"
    rows = [[f":doc:`{module} <{module}>`", _escape(_summary(module))] for module in modules]
    lines.append(_list_table(["module", "what it holds"], rows, "api-modules"))
    return "\n".join(lines) + "\n"


def _summary(module: str) -> str:
    """The first paragraph of a module's docstring, as plain text (read, not imported)."""
    doc = ast.get_docstring(_module_tree(module)) or ""
    first = doc.strip().split("\n\n")[0]
    return re.sub(r":\w+:`~?([^`]+)`", r"\1", " ".join(first.split())).replace("``", "")


def _module_tree(module: str) -> ast.Module:
    path = _PACKAGE.parent.joinpath(*module.split("."))
    path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
    try:
        return ast.parse(path.read_text(encoding="utf-8"))
    except (OSError, SyntaxError, UnicodeDecodeError):
        return ast.Module(body=[], type_ignores=[])


def _exports(tree: ast.Module) -> list[str]:
    """The names of a module's ``__all__``, if it is a literal list or tuple."""
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets):
            try:
                value = ast.literal_eval(node.value)
            except ValueError:
                return []
            return [v for v in value if isinstance(v, str)]
    return []


def _api_page(module: str) -> str:
    """The page of one module: its docstring and members; a package also lists its names.

    The module is read, not imported (Sphinx imports it); the names a package
    exports link to their own module's page (the site's extension finds it).
    """
    title = f"``{module}``"
    lines = [":orphan:", "", title, "=" * len(title), "", f".. automodule:: {module}"]
    package = _PACKAGE.parent.joinpath(*module.split(".")).is_dir()
    # a package's __all__ re-exports its modules' names: they are documented there, once
    lines += [] if package else ["   :members:", "   :show-inheritance:"]
    if module == "planar3dof.arm":  # the methods come from the kinematics and dynamics mixins
        lines.append("   :inherited-members:")
    lines.append("")
    exported = _exports(_module_tree(module))
    if package and exported:
        lines += ["Names it exports", "----------------", ""]
        lines += [f"* :py:obj:`{name} <{module}.{name}>`" for name in exported]
        lines.append("")
    return "\n".join(lines) + "\n"
