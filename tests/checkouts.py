"""Temporary checkouts for the tests of the course wing (``planar3dof.course``).

A checkout is a folder with a ``pyproject.toml`` that names the project and a
``solutions/`` folder of task scripts; the fixture scripts in
``tests/fixtures/`` are copied into it under the names the tests choose.
"""

from __future__ import annotations

import shutil
from pathlib import Path

FIXTURES = Path(__file__).resolve().parent / "fixtures"


def make_checkout(folder: Path, scripts: dict[str, str] | None = None) -> Path:
    """A minimal checkout in ``folder``: ``{name in solutions/: fixture file}`` copied in."""
    (folder / "solutions").mkdir(parents=True)
    (folder / "pyproject.toml").write_text('[project]\nname = "planar3dof"\n')
    for name, fixture in (scripts or {}).items():
        shutil.copy(FIXTURES / fixture, folder / "solutions" / name)
    return folder


def task_script(number: int, title: str = "A made-up task", section: str = "3.1",
                body: str = "") -> str:
    """The text of a script with the header of task ``number`` and ``body`` after it."""
    return f'"""Task {number} - {title} (lab {section}).\n\nMade up for a test.\n"""\n{body}'
