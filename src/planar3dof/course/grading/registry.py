"""The checks of every task, and the lab reference of each function's blank.

The lab's tasks register their checks in :data:`CHECKS`, one module per lab
section (``section_3_1`` ... ``section_3_7``, each with a dict ``CHECKS``
merged here). A task with blanks that registered nothing (a task just added
to ``solutions/``) is graded with :data:`UNREGISTERED`: its quick run of
``main`` against the reference's, and no function checks.
"""

from __future__ import annotations

import ast
from pathlib import Path

from ..exercises import solution_blocks
from ..tasks import find_tasks
from . import (
    section_3_1,
    section_3_2,
    section_3_3,
    section_3_4,
    section_3_5,
    section_3_6,
    section_3_7,
)
from .checks import LOOP_LABEL, TaskChecks

__all__ = ["CHECKS", "UNREGISTERED", "checks_for", "check_labels", "is_registered",
           "tasks_with_blanks", "block_hints"]

#: The checks of each task, by task number (each of the lab's tasks with a solution block has
#: an entry; a test fails otherwise).
CHECKS: dict[int, TaskChecks] = {}
for _section in (section_3_1, section_3_2, section_3_3, section_3_4, section_3_5, section_3_6,
                 section_3_7):
    CHECKS.update(_section.CHECKS)


#: The checks of a task that registered none: the loop check alone, with default tolerances.
UNREGISTERED = TaskChecks(functions=())


def checks_for(task: int) -> TaskChecks:
    """The checks of ``task``: its entry in :data:`CHECKS`, else :data:`UNREGISTERED`.

    Raises
    ------
    ValueError
        If ``task`` is not a positive integer.
    """
    if isinstance(task, bool) or not isinstance(task, int) or task < 1:
        raise ValueError(f"task must be a positive integer, got {task!r}")
    return CHECKS.get(task, UNREGISTERED)


def is_registered(task: int) -> bool:
    """Whether the grader has checks registered for ``task`` in :data:`CHECKS`."""
    return task in CHECKS


def tasks_with_blanks(root: str | Path) -> list[int]:
    """The tasks of the checkout ``root`` whose reference script has solution blocks.

    These are the tasks ``planar3dof check`` grades: a task without blanks has
    nothing for a student to fill in.

    Raises
    ------
    ValueError
        For a bad script name, header or marker, naming the file.
    """
    numbers = []
    for task in find_tasks(root):
        try:
            blocks = solution_blocks(task.path.read_text(encoding="utf-8"))
        except ValueError as exc:
            raise ValueError(f"{task.path}: {exc}") from None
        if blocks:
            numbers.append(task.number)
    return numbers


def check_labels(task: int) -> list[str]:
    """The labels of ``task``'s checks in report order: its function checks, then the loop."""
    spec = checks_for(task)
    return [c.label for c in spec.functions] + ([LOOP_LABEL] if spec.loop else [])


def block_hints(source_text: str) -> dict[str, str]:
    """For each top-level function holding solution blocks: its lab reference and description.

    E.g. ``{"joint_gains": "Task 5: per-joint stiffness and damping ..."}``; a
    function with several blocks gets them joined by ``"; "``.
    """
    tree = ast.parse(source_text)
    functions = [n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))]
    hints: dict[str, list[str]] = {}
    for block in solution_blocks(source_text):
        for function in functions:
            if function.lineno <= block.begin <= (function.end_lineno or function.lineno):
                text = f"{block.reference}: {block.description}" if block.reference \
                    else block.description
                hints.setdefault(function.name, []).append(text)
    return {name: "; ".join(texts) for name, texts in hints.items()}
