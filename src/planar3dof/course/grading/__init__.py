"""The grader behind ``planar3dof check``: does a student's task script do what the reference does?

For every task file it grades, :func:`grade` starts a worker process
(:mod:`~planar3dof.course.grading.worker`) with a time limit and a limit on what
it may print. The worker imports the student's file next to the reference
script ``solutions/taskNN_<name>.py`` and runs the task's checks
(:data:`CHECKS`, one module per lab section, ``section_3_1`` ...
``section_3_7``):

* each function that holds a blank is called with seeded random inputs (an
  arm with unequal links and masses, random poses and gains), the same for
  the student's and the reference's function, and their results are
  compared: type, shape, value, symmetry where the lab asks for it
  (:class:`FunctionCheck`);
* the student's ``main(quick=True)`` runs the task's closed loop, and the
  numbers it returns are compared with those of the reference's quick run
  (computed once and cached under ``build/grader/``).

A file that raises, hangs, exits, floods the terminal, returns the wrong
shape or is missing gets its own clear result, and the grader goes on with
the next. The student's file is only read, never written.
"""

from .checks import STATUSES, CheckResult, FunctionCheck, TaskChecks, compare
from .registry import CHECKS, block_hints, checks_for
from .runner import (
           DEFAULT_TIMEOUT,
           OUTPUT_LIMIT,
           Submission,
           find_submissions,
           grade,
           report,
           summary,
)

__all__ = ["CHECKS", "STATUSES", "CheckResult", "FunctionCheck", "TaskChecks", "Submission",
           "DEFAULT_TIMEOUT", "OUTPUT_LIMIT", "block_hints", "checks_for", "compare",
           "find_submissions", "grade", "report", "summary"]
