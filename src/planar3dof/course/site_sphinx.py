"""The Sphinx extension of the course site (``planar3dof site``, :mod:`planar3dof.course.site`).

It gives the site what Sphinx, sphinx-gallery and MyST do not, without any
file from another host:

* **Math as MathML**, converted at build time from the TeX of every math node
  (``$...$`` and ``$$...$$`` of the theory pages, ``:math:`` and
  ``.. math::`` of the docstrings) with :mod:`latex2mathml`: the pages carry
  ``<math>`` elements, which browsers draw natively (no MathJax, no fonts to
  fetch). :func:`tex_to_mathml` is the conversion.
* **Mermaid diagrams**: a ``mermaid`` directive (MyST's mermaid code fences
  become it) writes ``<pre class="mermaid">`` with the diagram's source, and
  the pages that have one load the vendored ``mermaid.min.js`` from
  ``_static/vendor/mermaid/`` to draw it in the browser.
* **Code pointers as links**: an inline literal that names a library object,
  such as ``planar3dof.observer.torque_from_measurements``, becomes a link to
  its API page when that object is documented (by its own name, so that
  ``planar3dof.control.JointPD`` finds ``planar3dof.control.joint.JointPD``);
  ``solutions/taskNN_<name>.py`` links to the task's page and
  ``figures/taskNN_<name>.png`` to the figure on it.
* **Task pages**: the page that sphinx-gallery makes of a task script gets the
  task's figures, its numbers and its theory links (the file
  ``_extras/<script>.rst`` the site builder wrote) after the task text; in
  the instructor build the marked explanations of the docstring
  (``BEGIN SOLUTION`` ... ``END SOLUTION``) become a box headed "Solution";
  the titles of the ``# %%`` cells (which sphinx-gallery drops) head their
  code, ``|x|`` in the prose stays text, and the gallery's thumbnails are
  replaced by the task's first figure.
* **numpydoc's template compiled once per build**, not once per docstring.

Enabled by the site's ``conf.py`` (``extensions = [..., "planar3dof.course.site_sphinx"]``).
Needs Sphinx and latex2mathml (the ``docs`` extra); nothing else in the
package imports it.
"""

from __future__ import annotations

import html
import re
import shutil
from pathlib import Path

from docutils import nodes
from sphinx import addnodes
from sphinx.application import Sphinx
from sphinx.transforms.post_transforms import SphinxPostTransform
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

from .site import POINTER, canonical_candidates, figure_label

__all__ = ["tex_to_mathml", "mermaid", "setup"]

logger = logging.getLogger(__name__)

#: Folder of the site's source tree with the extra text of each task page.
EXTRAS_DIR = "_extras"
#: Folder of the site's source tree with the thumbnail of each task.
THUMBS_DIR = "_thumbs"
#: The vendored mermaid script and the script that starts it, below ``_static/``.
MERMAID_JS = ("vendor/mermaid/mermaid.min.js", "planar3dof-mermaid.js")

# environments latex2mathml does not know, as the array it does know
_ENVIRONMENTS = {"aligned": "rl", "align": "rl", "align*": "rl", "split": "rl",
                 "gathered": "c", "gather": "c", "gather*": "c"}
_SCRIPT_POINTER = re.compile(r"(?:\.\./)*solutions/(?P<stem>task\d{2,}_\w+)\.py")
_FIGURE_POINTER = re.compile(r"(?:\.\./)*figures/(?P<name>task\d{2,}_[\w-]+\.(?:png|gif))")
_TITLE = re.compile(r"(?P<task>Task \d+) - (?P<title>[^\n<>\"]+?) \(lab \d+(?:\.\d+)*\)\.")
_GENERATED = re.compile(r"^\.\. GENERATED FROM PYTHON SOURCE LINES.*$", re.MULTILINE)
_SOLUTION_PROSE = re.compile(r"^BEGIN SOLUTION[ \t]*\n(?P<body>.*?)^END SOLUTION[ \t]*\n",
                             re.MULTILINE | re.DOTALL)


def tex_to_mathml(tex: str, display: bool = False) -> str:
    """The MathML element of a TeX formula, as HTML text.

    The conversion is :func:`latex2mathml.converter.convert`; the alignment
    environments it lacks (``aligned``, ``align``, ``split``, ``gathered``)
    are first rewritten as the ``array`` it has, ``equation`` wrappers
    dropped, and a stray ``&`` escaped.

    Parameters
    ----------
    tex : str
        The formula, without ``$`` delimiters, e.g. ``r"\\tau = J^T F"``.
    display : bool
        A displayed (block) formula instead of one in the text.

    Returns
    -------
    str
        ``<math xmlns=... display="inline|block">...</math>``.

    Raises
    ------
    ValueError
        If ``tex`` is not a text, or latex2mathml cannot convert it (the
        message quotes the formula).
    """
    from latex2mathml.converter import convert

    if not isinstance(tex, str):
        raise ValueError(f"tex must be a str, got {type(tex).__name__}")
    source = re.sub(r"\\(?:begin|end)\{equation\*?\}", "", tex)
    for name, columns in _ENVIRONMENTS.items():
        escaped = re.escape(name)
        source = re.sub(rf"\\begin\{{{escaped}\}}", rf"\\begin{{array}}{{{columns}}}", source)
        source = re.sub(rf"\\end\{{{escaped}\}}", r"\\end{array}", source)
    try:
        markup = convert(source.strip(), display="block" if display else "inline")
    except Exception as exc:  # latex2mathml raises its own types, and IndexError etc.
        raise ValueError(f"latex2mathml cannot convert {tex!r}: {type(exc).__name__}: "
                         f"{exc}") from None
    return markup.replace(">&<", ">&amp;<")


# -- math -------------------------------------------------------------------------------------

def _visit_math(self, node) -> None:
    self.body.append(_math_markup(node.astext(), False, node))
    raise nodes.SkipNode


def _visit_displaymath(self, node) -> None:
    from sphinx.util.math import get_node_equation_number

    parts = [p for p in node.astext().split("\n\n") if p.strip()] if not node.get("nowrap") \
        else [node.astext()]
    self.body.append(self.starttag(node, "div", CLASS="math notranslate nohighlight"))
    if node.get("number"):
        number = get_node_equation_number(self, node)
        self.body.append(f'<span class="eqno">({number})')
        self.add_permalink_ref(node, "Link to this equation")
        self.body.append("</span>")
    for part in parts:
        self.body.append(_math_markup(part, True, node))
    self.body.append("</div>\n")
    raise nodes.SkipNode


def _math_markup(tex: str, display: bool, node) -> str:
    try:
        return tex_to_mathml(tex, display)
    except ValueError as exc:
        logger.warning(str(exc), location=node)
        return f'<code class="math-error">{html.escape(tex)}</code>'


# -- mermaid ----------------------------------------------------------------------------------

class mermaid(nodes.General, nodes.Element):  # noqa: N801 (a docutils node class)
    """A mermaid diagram: its source in ``node["code"]``, drawn in the browser."""


class MermaidDirective(SphinxDirective):
    """``.. mermaid::`` (or a MyST `````mermaid`` fence): the diagram's source as content."""

    has_content = True
    optional_arguments = 1
    final_argument_whitespace = True
    option_spec = {"caption": lambda text: text or "", "alt": lambda text: text or ""}

    def run(self) -> list[nodes.Node]:
        code = "\n".join(self.content).strip()
        if self.arguments:  # a fence's first line may hold the diagram's kind
            code = f"{self.arguments[0]}\n{code}"
        if not code:
            raise self.error("a mermaid diagram needs its source as content")
        node = mermaid(code=code, caption=self.options.get("caption", ""),
                       alt=self.options.get("alt", ""))
        self.set_source_info(node)
        return [node]


def _visit_mermaid_html(self, node) -> None:
    label = html.escape(node["alt"] or "diagram", quote=True)
    self.body.append(f'<figure class="mermaid-diagram" role="img" aria-label="{label}">'
                     f'<pre class="mermaid">{html.escape(node["code"])}</pre>')
    if node["caption"]:
        self.body.append(f"<figcaption>{html.escape(node['caption'])}</figcaption>")
    self.body.append("</figure>\n")
    raise nodes.SkipNode


def _visit_mermaid_text(self, node) -> None:
    self.add_text(node["code"])
    raise nodes.SkipNode


def _page_scripts(app: Sphinx, pagename: str, templatename: str, context: dict,
                  doctree) -> None:
    """Load mermaid on the pages that have a diagram (and only there: 3.5 MB)."""
    if doctree is not None and any(doctree.findall(mermaid)):
        for script in MERMAID_JS:
            app.add_js_file(script)


# -- code pointers ----------------------------------------------------------------------------

class CodePointers(SphinxPostTransform):
    """Link the inline literals that name a documented object, a task script or a figure.

    Each becomes a cross-reference for Sphinx's resolver, which runs after
    this: to the object's own (documented) name, the task's page, or the
    figure's target on its task page. A cross-reference that goes through a
    package re-exporting an object (``:class:`planar3dof.control.JointPD```)
    is pointed at the object's own name the same way.
    """

    default_priority = 5  # before Sphinx's ReferencesResolver (10)

    def run(self, **kwargs) -> None:
        objects = self.env.get_domain("py").objects
        labels = self.env.get_domain("std").labels
        tasks = {Path(doc).name: doc for doc in self.env.found_docs
                 if re.fullmatch(r"tasks/.*task\d{2,}_\w+", doc)}
        for pending in self.document.findall(addnodes.pending_xref):
            target = pending.get("reftarget", "")
            if pending.get("refdomain") == "py" and target not in objects and \
                    POINTER.fullmatch(target):
                found = next((n for n in canonical_candidates(target) if n in objects), None)
                if found:
                    pending["reftarget"] = found
        for literal in list(self.document.findall(nodes.literal)):
            if isinstance(literal.parent, (nodes.reference, addnodes.pending_xref)):
                continue
            target = _pointer_target(literal.astext().strip(), objects, labels, tasks)
            if target is None:
                continue
            domain, kind, name = target
            content = literal.deepcopy()
            content["classes"] += ["xref", "code-pointer"]
            reference = addnodes.pending_xref("", content, refdomain=domain, reftype=kind,
                                              reftarget=name, refexplicit=True,
                                              refwarn=False, refdoc=self.env.docname)
            literal.replace_self(reference)


def _pointer_target(text: str, objects, labels, tasks) -> tuple[str, str, str] | None:
    """``(domain, type, target)`` of the cross-reference a code pointer stands for, or ``None``."""
    if POINTER.fullmatch(text):
        found = next((n for n in canonical_candidates(text) if n in objects), None)
        return ("py", "obj", found) if found else None
    script = _SCRIPT_POINTER.fullmatch(text)
    if script and script["stem"] in tasks:
        return "std", "doc", "/" + tasks[script["stem"]]
    figure = _FIGURE_POINTER.fullmatch(text)
    if figure and figure_label(figure["name"]) in labels:
        return "std", "ref", figure_label(figure["name"])
    return None


# -- task pages -------------------------------------------------------------------------------

def _task_page_source(app: Sphinx, docname: str, source: list[str]) -> None:
    """Put the task's extras after its text, title its cells and box the marked explanations."""
    if docname.startswith("tasks/"):  # page titles and thumbnails: "Task 5: Joint PD regulation"
        source[0] = _TITLE.sub(r"\g<task>: \g<title>", source[0])
    if not re.fullmatch(r"tasks/(?:.*/)?task\d{2,}_\w+", docname):
        return
    text = _cell_titles(_plain_bars(source[0]), Path(app.srcdir) / f"{docname}.py")
    if app.config.planar3dof_audience == "instructor":
        text = _SOLUTION_PROSE.sub(_solution_box, text)
    stem = docname.rsplit("/", 1)[-1]
    extras = Path(app.srcdir) / EXTRAS_DIR / f"{stem}.rst"
    if extras.is_file():
        include = f"\n.. include:: /{EXTRAS_DIR}/{stem}.rst\n\n"
        # sphinx-gallery writes the docstring, then a marker before each following block
        first = _GENERATED.search(text)
        at = first.start() if first else len(text)
        text = text[:at] + include + text[at:]
    source[0] = text


def _plain_bars(text: str) -> str:
    """Escape ``|`` in the prose of a gallery page: the scripts write ``|x|`` for a norm.

    sphinx-gallery puts the script's docstring and text cells into the page as
    reStructuredText, where ``|x|`` is a substitution. Code blocks (after
    ``.. code-block::``), directives and inline literals are left alone.
    """
    pieces = _GENERATED.split(text)
    markers = _GENERATED.findall(text)
    out = [_escape_bars(pieces[0])]
    for marker, piece in zip(markers, pieces[1:]):
        code = re.match(r"\s*\.\. code-block::", piece) is not None
        out += [marker, piece if code else _escape_bars(piece)]
    return "".join(out)


def _escape_bars(prose: str) -> str:
    lines = []
    for line in prose.split("\n"):
        if "|" not in line or line.lstrip().startswith(".. "):
            lines.append(line)
            continue
        parts = re.split(r"(``.*?``)", line)
        lines.append("".join(p if p.startswith("``") else re.sub(r"(?<!\\)\|", r"\\|", p)
                             for p in parts))
    return "\n".join(lines)


def _cell_titles(text: str, script: Path) -> str:
    """A rubric with the title of each ``# %% <title>`` cell, which sphinx-gallery drops.

    The page source names the script lines of each block
    (``.. GENERATED FROM PYTHON SOURCE LINES a-b``); the line before ``a``
    is the cell's ``# %%`` line.
    """
    try:
        lines = script.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError):
        return text

    def titled(match: re.Match) -> str:
        found = re.search(r"LINES (\d+)-", match[0])
        number = int(found[1]) if found else 0
        before = [line for line in lines[max(number - 3, 0):number - 1]]
        cell = next((re.match(r"#\s*%%\s*(.+?)\s*$", line) for line in reversed(before)
                     if re.match(r"#\s*%%\s*\S", line)), None)
        if cell is None or number < 1:
            return match[0]
        return f".. rubric:: {cell[1]}\n   :class: cell-title\n\n{match[0]}"

    return _GENERATED.sub(titled, text)


def _solution_box(match: re.Match) -> str:
    """The marked passage as an admonition, at the indentation of its text (a list item's)."""
    lines = match["body"].splitlines()
    indent = min((len(line) - len(line.lstrip()) for line in lines if line.strip()), default=0)
    pad = " " * indent
    body = "\n".join(f"{pad}   {line[indent:]}" if line.strip() else "" for line in lines)
    return f"\n{pad}.. admonition:: Solution\n{pad}   :class: solution\n\n{body}\n\n"


def _thumbnails(app: Sphinx) -> None:
    """Replace sphinx-gallery's placeholder thumbnails by the ones the site builder made."""
    source = Path(app.srcdir) / THUMBS_DIR
    if not source.is_dir():
        return
    for thumb in Path(app.srcdir).glob("tasks/**/images/thumb/sphx_glr_*_thumb.png"):
        stem = thumb.name[len("sphx_glr_"):-len("_thumb.png")]
        mine = source / f"{stem}.png"
        if mine.is_file() and mine.read_bytes() != thumb.read_bytes():
            shutil.copyfile(mine, thumb)


def _numpydoc_template_once(app: Sphinx) -> None:
    """Have numpydoc compile its docstring template once per build, not once per docstring.

    numpydoc's ``get_doc_object`` makes a Jinja environment and compiles the
    template ``numpydoc_docstring.rst`` anew for every docstring and every
    signature it renders, about 700 times for the API pages. numpydoc's own
    ``setup`` takes the function that makes its docstring objects (the
    argument ``get_doc_object_``, kept in the module ``numpydoc.numpydoc``);
    this puts there one that does the same with one template per builder.
    A cold build of the student site with ``-j 1``, this and numpydoc's own
    way alternated on one source tree: 20.3 and 21.6 CPU-s against 23.1 and
    25.6; the pages are the same byte for byte.
    """
    import numpydoc
    import numpydoc.numpydoc as numpydoc_sphinx
    from jinja2 import FileSystemLoader
    from jinja2.sandbox import SandboxedEnvironment
    from numpydoc import docscrape, docscrape_sphinx
    from sphinx.jinja2glue import BuiltinTemplateLoader

    app.setup_extension("numpydoc")  # first, so that its setup does not undo this one
    folder = str(Path(numpydoc.__file__).parent / "templates")
    templates: dict = {}  # builder (None for the signatures) -> the compiled template

    def doc_object(obj, what=None, doc=None, config=None, builder=None):
        if builder not in templates:
            if builder is None:
                loader = FileSystemLoader([folder])
            else:
                loader = BuiltinTemplateLoader()
                loader.init(builder, dirs=[folder])
            templates[builder] = SandboxedEnvironment(loader=loader).get_template(
                "numpydoc_docstring.rst")
        config = {} if config is None else config
        config["template"] = templates[builder]
        return docscrape.get_doc_object(obj, what=what, doc=doc, config=config,
                                        class_doc=docscrape_sphinx.SphinxClassDoc,
                                        func_doc=docscrape_sphinx.SphinxFunctionDoc,
                                        obj_doc=docscrape_sphinx.SphinxObjDoc)

    numpydoc_sphinx.get_doc_object = doc_object


def setup(app: Sphinx) -> dict:
    """Register the math renderer, the mermaid directive, the code pointers and the task pages."""
    _numpydoc_template_once(app)
    app.add_config_value("planar3dof_audience", "student", "env", types=[str])
    app.add_config_value("planar3dof_builder", "", "env", types=[str])
    app.add_html_math_renderer("mathml", inline_renderers=(_visit_math, None),
                               block_renderers=(_visit_displaymath, None))
    app.add_node(mermaid, html=(_visit_mermaid_html, None), text=(_visit_mermaid_text, None))
    app.add_directive("mermaid", MermaidDirective)
    app.add_post_transform(CodePointers)
    app.connect("source-read", _task_page_source)
    app.connect("builder-inited", _thumbnails, priority=900)  # after sphinx-gallery's
    app.connect("html-page-context", _page_scripts)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
