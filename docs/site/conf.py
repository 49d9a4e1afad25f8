"""Sphinx configuration of the course site, copied into the source tree by ``planar3dof site``.

The builder (``src/planar3dof/course/site.py``) assembles the source tree in
``<root>/build/site-src/<audience>/`` and writes ``_site.json`` beside this
file: the audience (student or instructor) and the project's version. Nothing
here loads a file from another host: math is MathML made at build time and
mermaid is vendored (``planar3dof.course.site_sphinx``).
"""

import json
from pathlib import Path

_site = json.loads((Path(__file__).parent / "_site.json").read_text(encoding="utf-8"))

project = "planar3dof"
author = "the planar3dof authors"
copyright = "the planar3dof authors, MIT licence"  # noqa: A001 (Sphinx's name)
version = release = _site["version"]
language = "en"

extensions = [
    "sphinx.ext.autodoc",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "myst_parser",
    "planar3dof.course.site_sphinx",
]
planar3dof_audience = _site["audience"]
planar3dof_builder = _site["builder"]  # the site code's digest: a new one reads all anew

exclude_patterns = ["_extras", "_thumbs", "tasks_src", "_site.json", "**/GALLERY_HEADER.rst",
                    "**/*.md5", "**/*.codeobj.json"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
html_static_path = ["_static"]
html_css_files = ["planar3dof.css"]
html_theme = "furo"
html_title = f"planar3dof course ({_site['audience']} edition)"
html_copy_source = False
html_show_sourcelink = False
html_last_updated_fmt = None
html_show_search_summary = False  # the summaries are fetched, which file:// pages may not do
html_math_renderer = "mathml"
suppress_warnings = ["config.cache", "myst.header"]

# MyST: $...$ and $$...$$ become math nodes, ```mermaid fences the mermaid directive
myst_enable_extensions = ["dollarmath", "amsmath"]
myst_fence_as_directive = ["mermaid"]
myst_dmath_double_inline = True  # $$...$$ inside a paragraph (a list item) is math too
myst_heading_anchors = 3

# API pages from the numpydoc docstrings
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_xref_param_type = False
numpydoc_validation_checks = set()

# task pages: the scripts are not run; their figures are those of the last `planar3dof run all`
sphinx_gallery_conf = {
    "examples_dirs": "tasks_src",
    "gallery_dirs": "tasks",
    "plot_gallery": "False",
    "download_all_examples": False,
    "within_subsection_order": "FileNameSortKey",
    "image_scrapers": (),
    "reset_modules": (),
    "show_memory": False,
    "show_signature": False,
    "write_computation_times": False,
    "inspect_global_variables": False,
    "remove_config_comments": True,
    "min_reported_time": float("inf"),
    # A notebook has no __file__: the script's output_dir(__file__) then puts the figures in
    # figures/ beside the notebook.
    "first_notebook_cell": ("%matplotlib inline\n"
                            "__file__ = \"notebook.py\"  # figures go to figures/ beside the "
                            "notebook"),
}
