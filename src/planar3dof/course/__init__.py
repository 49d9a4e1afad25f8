"""The course wing: everything that exists because planar3dof is also a lab course.

The physics library (:mod:`planar3dof` and its sub-packages) never imports
this package. Here live the task registry read from the scripts' headers, finding
the checkout, loading and running task scripts, the numbers table, generating
the exercises, grading them and the ``planar3dof`` command line.

A task script needs two names from here: :func:`output_dir` (where its figures
go) and :func:`run_script` (its command-line entry).
"""

from .tasks import output_dir, run_script

__all__ = ["output_dir", "run_script"]
