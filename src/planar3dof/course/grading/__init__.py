"""The grader behind ``planar3dof check``: does a student's task script do what the reference does?

:func:`grade` grades every task file in a fresh worker process forked from a
pre-imported one (:mod:`~planar3dof.course.grading.pool`). The worker starts
the student's code in a confined process of its own
(:mod:`~planar3dof.course.grading.sandbox`), and only then loads the reference
script ``solutions/taskNN_<name>.py``; it runs the task's checks
(:data:`CHECKS`, one module per lab section, ``section_3_1`` ...
``section_3_7``), sending inputs and receiving values
(:mod:`~planar3dof.course.grading.wire`), and compares them itself
(:mod:`~planar3dof.course.grading.worker`):

* each function that holds a blank is called with seeded random inputs (an
  arm with unequal links and masses, random poses and gains), the same for
  the student's and the reference's function, and their results are
  compared: type, shape, value, symmetry where the lab asks for it
  (:class:`FunctionCheck`);
* the student's ``main(quick=True)`` runs the task's closed loop (its figures
  are built but not drawn), and the numbers it returns are compared with
  those of the reference's quick run (computed once and cached under
  ``build/grader/``).

A file that raises, hangs, exits, floods the terminal, returns the wrong
shape or is missing gets its own clear result, and the grader goes on with
the next. The student's file is only read, never written; the student's code
can neither reach the reference nor write the results.

Only tasks whose reference script has blanks are graded. A new task that
has blanks but no entry in :data:`CHECKS` yet is graded with
:data:`UNREGISTERED`: the loop check alone, with the default tolerances of
:class:`TaskChecks`, and ``planar3dof check`` says so in one line ("no checks
registered for task N"). Its functions are checked one by one once the task
registers :class:`FunctionCheck` entries in the module of its lab section.
"""

from .checks import STATUSES, CheckResult, FunctionCheck, TaskChecks, compare
from .registry import (
    CHECKS,
    UNREGISTERED,
    block_hints,
    checks_for,
    is_registered,
    tasks_with_blanks,
)
from .runner import (
           DEFAULT_TIMEOUT,
           OUTPUT_LIMIT,
           Submission,
           find_submissions,
           grade,
           report,
           summary,
)

__all__ = ["CHECKS", "UNREGISTERED", "STATUSES", "CheckResult", "FunctionCheck", "TaskChecks",
           "Submission", "DEFAULT_TIMEOUT", "OUTPUT_LIMIT", "block_hints", "checks_for",
           "is_registered", "tasks_with_blanks", "compare", "find_submissions", "grade",
           "report", "summary"]
