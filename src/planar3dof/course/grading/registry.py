"""The checks of every task, and the lab reference of each function's blank."""

from __future__ import annotations

import ast

from ..exercises import solution_blocks
from ..tasks import get_task
from . import (
    section_3_1,
    section_3_2,
    section_3_3,
    section_3_4,
    section_3_5,
    section_3_6,
    section_3_7,
)
from .checks import TaskChecks

__all__ = ["CHECKS", "checks_for", "block_hints"]

#: The checks of each task, by task number (every task with a solution block has an entry).
CHECKS: dict[int, TaskChecks] = {}
for _section in (section_3_1, section_3_2, section_3_3, section_3_4, section_3_5, section_3_6,
                 section_3_7):
    CHECKS.update(_section.CHECKS)


def checks_for(task: int) -> TaskChecks:
    """The checks of ``task``.

    Raises
    ------
    ValueError
        If ``task`` is not a task number, or the grader has no checks for it.
    """
    get_task(task)
    if task not in CHECKS:
        raise ValueError(f"the grader has no checks for task {task} yet")
    return CHECKS[task]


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
