"""The course site (``planar3dof site``): its pages, links, math, notebooks, and no leaks.

The student edition is built once for the module (into a temporary folder, from
the checkout's scripts, theory and committed figures); the tests read the built
files. One test runs a notebook of a small instructor build with nbclient, one
opens pages in headless Chromium (skipped where playwright or Chromium is
missing). The whole module is skipped where the site's packages (the ``docs``
extra) are not installed.
"""

from __future__ import annotations

import html
import importlib
import inspect
import json
import os
import re
import shutil
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
import zipfile
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import numpy as np
import pytest

from planar3dof.course.exercises import generated_exercises, solution_blocks, text_solutions
from planar3dof.course.numbers import number_paths, read_numbers
from planar3dof.course.site import (
    api_modules,
    build_site,
    canonical_candidates,
    figure_label,
    missing_site_packages,
    numbers_rst,
    problem_references,
    task_references,
    theory_section_of,
)
from planar3dof.course.tasks import tasks_in
from planar3dof.course.units import unit_of
from planar3dof.simulate import simulate

ROOT = Path(__file__).resolve().parents[1]
MISSING = missing_site_packages()
pytestmark = pytest.mark.skipif(
    bool(MISSING), reason=f"the course site needs {', '.join(MISSING)} (pip install -e '.[docs]')")

CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if Path("/usr/bin/chromium").exists()
                                        else None)
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync"]
# Sphinx processes for the builds of the student site: one. The suite keeps both cores busy
# with its two workers, so a second Sphinx process gains no time here and costs CPU: forking,
# and sending the doctrees back (a cold build: about 5 CPU-s more with -j 2). The small
# instructor build keeps the default -j 2, which so stays tested.
_JOBS = 1
# elements whose src or href the browser loads by itself (an <a> is only followed on a click)
LOADED = {"script": "src", "img": "src", "link": "href", "source": "src", "iframe": "src",
          "video": "src", "audio": "src", "embed": "src", "object": "data", "track": "src"}


@pytest.fixture(scope="module")
def student_site(tmp_path_factory):
    work = tmp_path_factory.mktemp("site-work")
    out = tmp_path_factory.mktemp("site") / "student"
    start = time.perf_counter()
    started = time.time()
    built = build_site(ROOT, out, "student", work=work, jobs=_JOBS)
    print(f"\ncold build of the student site: {time.perf_counter() - start:.1f} s")
    return built, work, started


@pytest.fixture(scope="module")
def site(student_site) -> Path:
    return student_site[0].out


@pytest.fixture(scope="module")
def parsed_pages(site) -> dict[Path, _Page]:
    """Every HTML page of the student site, parsed once for the tests that read them all."""
    return {path.resolve(): _parse(path) for path in _pages(site)}


class _Page(HTMLParser):
    """The links, ids and visible text of one HTML page."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.links: list[tuple[str, str, str]] = []  # (tag, attribute, value)
        self.ids: set[str] = set()
        self.text: list[str] = []
        self._skip = 0  # inside <script>, <style>, <math>, <pre>, <code>

    def handle_starttag(self, tag, attrs):
        attributes = dict(attrs)
        if "id" in attributes:
            self.ids.add(attributes["id"])
        for name in ("href", "src", "data"):
            if attributes.get(name) is not None:
                self.links.append((tag, name, attributes[name]))
        if tag in {"script", "style", "math", "pre", "code", "textarea"}:
            self._skip += 1

    def handle_endtag(self, tag):
        if tag in {"script", "style", "math", "pre", "code", "textarea"}:
            self._skip = max(self._skip - 1, 0)

    def handle_data(self, data):
        if not self._skip:
            self.text.append(data)


def _parse(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    return page


def _pages(site: Path) -> list[Path]:
    return sorted(site.rglob("*.html"))


def _normal(text: str) -> str:
    return " ".join(text.split())


# -- the parts, each by a route of its own ----------------------------------------------------

def test_tex_to_mathml_builds_the_structure_of_the_formula():
    from planar3dof.course.site_sphinx import tex_to_mathml

    rng = np.random.default_rng(19)
    ns = "{http://www.w3.org/1998/Math/MathML}"
    for _ in range(20):
        letters = [chr(c) for c in rng.choice(np.arange(ord("a"), ord("z") + 1), size=3)]
        power = int(rng.integers(2, 9))
        tex = rf"\frac{{{letters[0]}}}{{{letters[1]}^{power}}} + {letters[2]}"
        display = bool(rng.integers(0, 2))
        root = ET.fromstring(tex_to_mathml(tex, display))
        assert root.tag == f"{ns}math"
        assert root.get("display") == ("block" if display else "inline")
        fraction = next(root.iter(f"{ns}mfrac"))
        numerator, denominator = list(fraction)
        assert "".join(numerator.itertext()) == letters[0]
        assert [e.text for e in denominator.iter() if e.text] == [letters[1], str(power)]
        assert letters[2] in [e.text for e in root.iter(f"{ns}mi")]
    # the alignment environments become a table of rows, and the text stays well-formed XML
    rows = ET.fromstring(tex_to_mathml(r"\begin{aligned} a &= b \\ c &= d + e \end{aligned}",
                                       True)).iter(f"{ns}mtr")
    assert len(list(rows)) == 2
    with pytest.raises(ValueError, match="tex must be a str"):
        tex_to_mathml(None)


def test_canonical_candidates_name_where_the_object_is_defined():
    import planar3dof.control as control

    checked = 0
    for name in control.__all__:
        obj = getattr(control, name)
        first = canonical_candidates(f"planar3dof.control.{name}")[0]
        module_name, _, attribute = first.rpartition(".")
        module = importlib.import_module(module_name)
        assert getattr(module, attribute) is obj, first
        source = Path(module.__file__).read_text(encoding="utf-8")
        # defined there, not imported: a def, a class or an assignment of the name
        assert re.search(rf"^(?:def|class) {attribute}\b|^{attribute}\s*[:=]", source,
                         re.MULTILINE), first
        checked += 1
    assert checked > 10
    # a method inherited from a mixin: the mixin's own name, then the class that offers it
    names = canonical_candidates("planar3dof.Arm.forward_dynamics")
    assert "planar3dof.arm.Arm.forward_dynamics" in names
    assert canonical_candidates("planar3dof.no_such_thing") == []
    assert canonical_candidates("numpy.linalg") == []


def test_canonical_candidates_load_the_packages_names_on_first_use():
    """In a fresh interpreter (``import planar3dof`` loads its names on first use), a name
    the package has not loaded yet still resolves."""
    code = ("from planar3dof.course.site import canonical_candidates as c; "
            "print(c('planar3dof.Arm.forward_dynamics'))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert "'planar3dof.arm.Arm.forward_dynamics'" in out


def test_problem_and_task_references_of_the_solution_blocks():
    assert problem_references("Problem 2.2.1") == ["2.2.1"]
    assert problem_references("Problems 2.5.1, 2.5.3 and 2.5.1") == ["2.5.1", "2.5.3"]
    assert problem_references("Task 5") == []
    assert problem_references(None) == []
    script = '''"""Task 9 - x (lab 3.2)."""


def f():
    # BEGIN SOLUTION (Problem 2.2.3) one
    a = 1
    # END SOLUTION
    # BEGIN SOLUTION (Task 5) two
    b = 2
    # END SOLUTION
    # BEGIN SOLUTION (Task 9) itself
    c = 3
    # END SOLUTION
    # BEGIN SOLUTION no reference
    d = 4
    # END SOLUTION
    return a, b, c, d
'''
    assert task_references(script, 9) == (["2.2.3"], [5])
    assert theory_section_of("3.4") == "2.4"
    assert theory_section_of("2.4") is None


def test_numbers_rst_is_a_table_of_the_values_with_their_units():
    from docutils.core import publish_doctree
    from docutils.nodes import entry, row

    rng = np.random.default_rng(5)
    values = {"settling_time": float(rng.uniform(0.5, 2.0)), "Kp": rng.uniform(1, 9, 3).tolist(),
              "detected": True, "cases": [{"name": "soft", "overshoot": 0.25},
                                          {"name": "stiff", "overshoot": 0.0625}]}
    tree = publish_doctree(numbers_rst(values, task=5),
                           settings_overrides={"report_level": 5})
    rows = [[_normal(cell.astext()) for cell in r.findall(entry)] for r in tree.findall(row)]
    by_name = {r[0]: r for r in rows}
    assert by_name["settling_time"][1] == f"{values['settling_time']:.4g}"
    assert by_name["settling_time"][2] == unit_of("settling_time", 5) == "s"
    assert by_name["Kp"][2] == "N m/rad"
    assert by_name["detected"][1] == "True"
    assert by_name["overshoot"][2:] == ["0.25", "0.0625"]  # a column per case
    assert ["quantity", "unit", "soft", "stiff"] in rows
    assert set(by_name) >= {p.rsplit(".", 1)[-1] for p in number_paths(values)}
    with pytest.raises(ValueError, match="values must be a dict"):
        numbers_rst([1, 2])


def test_figure_labels_tell_a_png_from_a_gif_of_the_same_name():
    assert figure_label("task02_free_motion.png") != figure_label("task02_free_motion.gif")
    assert figure_label("Task02_X.png") == "figure-task02_x-png"


def test_bars_in_the_prose_are_not_substitutions():
    from docutils.core import publish_doctree

    from planar3dof.course.site_sphinx import _escape_bars

    prose = "The rate |1 - K| and ``|x|`` stay, |e_k| too.\n"
    tree = publish_doctree(_escape_bars(prose), settings_overrides={"report_level": 5})
    text = tree.astext()
    assert "|1 - K|" in text and "|x|" in text and "|e_k|" in text
    assert not list(tree.findall(lambda n: n.tagname == "problematic"))
    assert list(publish_doctree(prose, settings_overrides={"report_level": 5}).findall(
        lambda n: n.tagname == "problematic")), "unescaped, the bars are substitutions"
    assert _escape_bars(".. |x| replace:: y") == ".. |x| replace:: y"  # directives stay


def test_marked_explanations_become_a_solution_box_where_they_stand():
    from docutils.core import publish_doctree
    from docutils.nodes import admonition, list_item

    from planar3dof.course.site_sphinx import _SOLUTION_PROSE, _solution_box

    text = ("Intro.\nBEGIN SOLUTION\nThe law.\nEND SOLUTION\n\n* a question\n"
            "BEGIN SOLUTION\n  its answer\nEND SOLUTION\n  more of the item\n* next\n")
    tree = publish_doctree(_SOLUTION_PROSE.sub(_solution_box, text),
                           settings_overrides={"report_level": 2, "halt_level": 2})
    boxes = list(tree.findall(admonition))
    assert [b.astext() for b in boxes] == ["Solution\n\nThe law.", "Solution\n\nits answer"]
    assert isinstance(boxes[1].parent, list_item)  # inside the list item it answers
    assert "BEGIN SOLUTION" not in tree.astext()


def test_the_numpydoc_hook_renders_as_numpydoc_does_with_one_template_compiled(monkeypatch):
    """The site's numpydoc hook gives the text numpydoc's own get_doc_object gives, and
    compiles the docstring template once for all the docstrings, not once for each."""
    from types import SimpleNamespace

    import numpydoc.numpydoc as numpydoc_sphinx
    from jinja2.sandbox import SandboxedEnvironment
    from numpydoc.docscrape_sphinx import get_doc_object

    from planar3dof.arm import Arm
    from planar3dof.course import site_sphinx
    from planar3dof.observer import MomentumObserver

    monkeypatch.setattr(numpydoc_sphinx, "get_doc_object", get_doc_object)  # put back after
    site_sphinx._numpydoc_template_once(SimpleNamespace(setup_extension=lambda name: None))
    hooked = numpydoc_sphinx.get_doc_object
    assert hooked is not get_doc_object
    objects = [simulate, Arm, MomentumObserver, MomentumObserver.update]
    config = {"show_class_members": False}
    expected = [str(get_doc_object(obj, config=dict(config))) for obj in objects]
    assert all("Parameters" in text for text in expected[:2])
    compiled = []
    get_template = SandboxedEnvironment.get_template
    monkeypatch.setattr(SandboxedEnvironment, "get_template",
                        lambda self, *a, **k: compiled.append(a) or get_template(self, *a, **k))
    assert [str(hooked(obj, config=dict(config))) for obj in objects] == expected
    assert [str(hooked(obj, config=dict(config))) for obj in objects] == expected
    assert compiled == [("numpydoc_docstring.rst",)]


def test_api_modules_are_the_public_modules_without_the_grader():
    modules = api_modules()
    assert "planar3dof" in modules and "planar3dof.control.joint" in modules
    assert not [m for m in modules if "grading" in m or ".cli" in m or "._" in m]
    assert "planar3dof.course.exercises" in modules
    assert api_modules("student") == modules  # no docstring shows a task's solution


def test_bad_requests_are_refused_before_anything_is_built(tmp_path, monkeypatch, capsys):
    from planar3dof.course import site as site_module
    from planar3dof.course.cli import main

    with pytest.raises(ValueError, match="audience must be one of student, instructor"):
        build_site(ROOT, tmp_path / "out", "teacher")
    with pytest.raises(ValueError, match="no task 99"):
        site_module.assemble_site(ROOT, "student", work=tmp_path / "work", tasks=[99])
    with pytest.raises(ValueError, match="jobs must be a positive integer"):
        build_site(ROOT, tmp_path / "out", jobs=0)
    assert main(["site", "--root", str(ROOT), "--out", str(tmp_path / "no" / "site")]) == 2
    assert "does not exist" in capsys.readouterr().err
    monkeypatch.setattr(site_module, "missing_site_packages", lambda: ["sphinx-gallery"])
    assert main(["site", "--root", str(ROOT), "--out", str(tmp_path / "site")]) == 2
    assert 'the site needs sphinx-gallery: install them with pip install -e ".[docs]"' in \
        capsys.readouterr().err
    assert not (tmp_path / "site").exists()


# -- the built site ---------------------------------------------------------------------------

def test_the_site_has_a_page_per_task_and_theory_section_and_the_api(site, student_site):
    tasks = tasks_in(ROOT / "solutions")
    pages = {p.stem for p in site.glob("tasks/lab-*/task*.html")}
    assert pages == {t.path.stem for t in tasks}
    assert len(pages) == 25
    theory = sorted(p.name for p in (site / "theory").glob("section-*.html"))
    assert theory == [f"section-2.{n}.html" for n in range(2, 8)]
    assert (site / "api" / "index.html").is_file()
    api = (site / "api" / "planar3dof.simulate.html").read_text(encoding="utf-8")
    for section in ("Parameters", "Returns", "Raises"):  # numpydoc's sections, as field lists
        assert re.search(rf'<dt class="field-(odd|even)">{section}', api), section
    named = {name.strip("* ") for group in re.findall(r"<dt><strong>([^<]+)</strong>", api)
             for name in group.split(",")}  # each parameter, named in bold
    assert set(inspect.signature(simulate).parameters) <= named
    assert (site / "index.html").is_file() and (site / "search.html").is_file()
    assert not [w for w in student_site[0].warnings if "planar3dof" in w or "math" in w]


def test_every_local_link_and_image_resolves(site, parsed_pages):
    broken = []
    for path, page in parsed_pages.items():
        for tag, attribute, value in page.links:
            parts = urlsplit(value)
            if parts.scheme or value.startswith("//") or value.startswith("#") and not value[1:]:
                continue
            target = (path.parent / unquote(parts.path)).resolve() if parts.path else path
            if not target.exists():
                broken.append(f"{path.relative_to(site.resolve())}: <{tag} {attribute}={value}>")
                continue
            if parts.fragment and target in parsed_pages and \
                    unquote(parts.fragment) not in parsed_pages[target].ids:
                broken.append(f"{path.relative_to(site.resolve())}: {value} (no such id)")
    assert not broken, "\n".join(broken[:20])


def test_nothing_is_loaded_from_another_host(site, parsed_pages):
    remote = []
    external_pages = set()
    for path, page in parsed_pages.items():
        for tag, attribute, value in page.links:
            if not (urlsplit(value).scheme in {"http", "https"} or value.startswith("//")):
                continue
            if tag == "a":
                external_pages.add(value)
            elif LOADED.get(tag) == attribute or tag == "link":
                remote.append(f"{path.relative_to(site.resolve())}: <{tag} {attribute}={value}>")
    for css in site.rglob("*.css"):
        for found in re.findall(r"@import\s+(?:url\()?['\"]?(https?:)?//|url\(['\"]?(https?://)",
                                css.read_text(encoding="utf-8", errors="replace")):
            remote.append(f"{css.relative_to(site)}: {found}")
    assert not remote, "\n".join(remote[:20])
    assert len(external_pages) <= 10, sorted(external_pages)  # links to docs pages: a few


def test_no_raw_tex_in_the_visible_text(site, parsed_pages):
    raw = []
    for path, page in parsed_pages.items():
        text = _normal(" ".join(page.text))
        for token in ("$$", r"\frac", r"\mathbf", r"\begin{", r"\tilde"):
            if token in text:
                at, name = text.index(token), path.relative_to(site.resolve())
                raw.append(f"{name}: ...{text[max(at - 40, 0):at + 40]}...")
    assert not raw, "\n".join(raw[:20])
    theory = (site / "theory" / "section-2.2.html").read_text(encoding="utf-8")
    assert theory.count("<math") > 50 and 'display="block"' in theory


def _site_texts(site: Path):
    """``(name, text)`` of every text the site serves, zips opened, HTML as its text."""
    for path in sorted(site.rglob("*")):
        if not path.is_file():
            continue
        name = str(path.relative_to(site))
        if path.suffix == ".zip":
            with zipfile.ZipFile(path) as archive:
                for member in archive.namelist():
                    data = archive.read(member).decode("utf-8", errors="replace")
                    yield f"{name}:{member}", _readable(member, data)
        elif path.suffix in {".html", ".ipynb", ".py", ".txt", ".js", ".json", ".md", ".rst"}:
            yield name, _readable(name, path.read_text(encoding="utf-8", errors="replace"))


def _readable(name: str, data: str) -> str:
    if name.endswith(".html"):  # the text, then the markup with its attributes (tooltips)
        data = html.unescape(re.sub(r"<[^>]+>", "", data)) + "\n" + html.unescape(data)
    elif name.endswith(".ipynb"):
        cells = json.loads(data)["cells"]
        data = "\n".join("".join(c["source"]) if isinstance(c["source"], list) else c["source"]
                         for c in cells)
    return _normal(data)


def test_the_student_site_has_no_solution_code_or_explanation(site):
    exercises = generated_exercises(ROOT / "solutions")
    every_exercise = _normal("\n".join(exercises.values()))
    needles = set()
    for task in tasks_in(ROOT / "solutions"):
        source = task.path.read_text(encoding="utf-8")
        lines = source.splitlines()
        for block in solution_blocks(source):
            for line in lines[block.begin:block.end - 1]:
                code = _normal(line)
                if len(code) >= 12 and not code.startswith("# HINT:") and \
                        code not in every_exercise:
                    needles.add(code)
        for begin, end in text_solutions(source):
            for line in lines[begin:end - 1]:
                prose = _normal(line)
                if len(prose) >= 24 and prose not in every_exercise:
                    needles.add(prose)
    assert len(needles) > 100
    leaks = []
    seen_blank = False
    for name, text in _site_texts(site):
        seen_blank = seen_blank or "raise NotImplementedError" in text
        leaks += [f"{name}: {needle}" for needle in needles if needle in text]
    assert seen_blank, "the reader found no exercise code: the test would find nothing"
    assert not leaks, "\n".join(sorted(leaks)[:20])


def test_notebooks_are_valid_and_have_the_blanks(site):
    import nbformat

    notebooks = sorted(site.rglob("*.ipynb"))
    assert {p.stem for p in notebooks} == {t.path.stem for t in tasks_in(ROOT / "solutions")}
    for path in notebooks:
        notebook = nbformat.read(path, as_version=nbformat.NO_CONVERT)
        assert notebook.nbformat == 4
        nbformat.validate(notebook)
        code = "\n".join(c.source for c in notebook.cells if c.cell_type == "code")
        assert "def main(" in code
        script = ROOT / "solutions" / f"{path.stem}.py"
        if solution_blocks(script.read_text(encoding="utf-8")):
            assert "raise NotImplementedError" in code, path.name
    page = next(site.glob("tasks/lab-3-2/task05_joint_pd.html")).read_text(encoding="utf-8")
    assert re.search(r'href="[^"]*task05_joint_pd\.ipynb"', page), "offered on the page"


def test_a_task_page_shows_figures_numbers_and_theory_links(site):
    page = (site / "tasks" / "lab-3-2" / "task05_joint_pd.html").read_text(encoding="utf-8")
    parsed = _parse(site / "tasks" / "lab-3-2" / "task05_joint_pd.html")
    images = [v for t, a, v in parsed.links if t == "img"]
    assert any("task05_joint_pd.png" in v for v in images)
    assert any("task05_stroboscopic.png" in v for v in images)
    assert re.search(r'href="\.\./\.\./theory/section-2\.2\.html#problem-2-2-1"', page)
    text = _normal(" ".join(parsed.text))
    numbers = read_numbers(ROOT / "figures" / "numbers.json")[5]
    for path in number_paths(numbers):
        assert path.rsplit(".", 1)[-1] in page, path
    assert "N m/rad" in text  # the unit of Kp


def test_code_pointers_of_the_theory_link_to_the_api(site):
    page = (site / "theory" / "section-2.2.html").read_text(encoding="utf-8")
    assert re.search(r'<a [^>]*href="\.\./api/planar3dof\.control\.joint\.html#'
                     r'planar3dof\.control\.joint\.JointPD"', page)
    assert re.search(r'<a [^>]*href="\.\./tasks/lab-3-2/task05_joint_pd\.html"', page)
    assert (site / "theory" / "section-2.3.html").read_text(encoding="utf-8").count(
        '<pre class="mermaid">') == 2


def test_a_rebuild_with_nothing_changed_reads_nothing(student_site):
    built, work, started = student_site
    inputs = [p for folder in ("solutions", "figures", "docs", "src/planar3dof")
              for p in (ROOT / folder).rglob("*") if p.is_file() and "__pycache__" not in p.parts]
    changed = [p for p in inputs + [ROOT / "README.md"] if p.stat().st_mtime > started]
    if changed:  # someone works in this checkout: the rebuild rightly reads those pages
        pytest.skip(f"{len(changed)} files of the checkout changed since the first build, "
                    f"e.g. {changed[0].relative_to(ROOT)}")
    again = build_site(ROOT, built.out, "student", work=work, jobs=_JOBS)
    assert again.read == 0
    assert again.pages == built.pages
    assert again.seconds < built.seconds


def test_an_instructor_notebook_runs_end_to_end(tmp_path):
    import nbclient
    import nbformat

    built = build_site(ROOT, tmp_path / "instructor", "instructor", work=tmp_path / "work",
                       tasks=[3], api=False)  # Sphinx's default -j 2: its parallel path
    page = (built.out / "tasks" / "lab-3-1" / "task03_cartesian_pose.html").read_text(
        encoding="utf-8")
    assert "np.cos(a1)" in html.unescape(re.sub(r"<[^>]+>", "", page))  # the solution's code
    path = next(built.out.rglob("task03_cartesian_pose.ipynb"))
    notebook = nbformat.read(path, as_version=4)
    run_in = tmp_path / "run"
    run_in.mkdir()
    env_backend = os.environ.get("MPLBACKEND")
    os.environ["MPLBACKEND"] = "Agg"
    try:
        nbclient.NotebookClient(notebook, timeout=300, kernel_name="python3",
                                resources={"metadata": {"path": str(run_in)}}).execute()
    finally:
        if env_backend is None:
            os.environ.pop("MPLBACKEND", None)
        else:
            os.environ["MPLBACKEND"] = env_backend
    outputs = "".join(o.get("text", "") for c in notebook.cells if c.cell_type == "code"
                      for o in c.get("outputs", []))
    assert "max_tcp_speed" in outputs  # the numbers table that run_script prints
    assert (run_in / "figures" / "task03_cartesian_pose.png").is_file()


@pytest.mark.skipif(CHROMIUM is None, reason="no Chromium here (apt-get install chromium)")
def test_pages_work_in_headless_chromium(site, tmp_path):
    sync_api = pytest.importorskip("playwright.sync_api",
                                   reason="playwright is not installed (pip install playwright)")
    pages = {"task": site / "tasks" / "lab-3-2" / "task05_joint_pd.html",
             "theory": site / "theory" / "section-2.3.html"}
    with sync_api.sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            str(tmp_path / "profile"), executable_path=CHROMIUM, args=CHROMIUM_ARGS,
            headless=True)
        try:
            for kind, path in pages.items():
                page = context.new_page()
                errors: list[str] = []
                page.on("pageerror", lambda exc, errors=errors: errors.append(str(exc)))
                page.on("console", lambda m, errors=errors: errors.append(m.text)
                        if m.type == "error" else None)
                page.goto(path.as_uri(), wait_until="load")
                if kind == "theory":
                    page.wait_for_selector("pre.mermaid svg", timeout=30_000)
                    assert page.locator("pre.mermaid svg").count() == 2
                    assert page.locator("math").count() > 50
                widths = page.evaluate("Array.from(document.images, i => i.complete ? "
                                       "i.naturalWidth : 0)")
                if kind == "task":
                    assert len(widths) >= 2
                assert all(w > 0 for w in widths), widths
                text = page.evaluate("document.body.innerText")
                assert "$$" not in text and "\\frac" not in text
                assert not errors, f"{kind}: {errors}"
                page.close()
        finally:
            context.close()
