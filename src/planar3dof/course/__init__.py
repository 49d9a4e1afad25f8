"""The course wing: everything that exists because planar3dof is also a lab course.

The physics library (:mod:`planar3dof` and its sub-packages) never imports
this package. One module per concept:

* :mod:`~planar3dof.course.checkout`: finding the checkout, where figures go;
* :mod:`~planar3dof.course.tasks`: the task registry, read from the scripts' headers;
* :mod:`~planar3dof.course.runner`: loading and running a task script;
* :mod:`~planar3dof.course.numbers`: the numbers a script returns (table, record);
* :mod:`~planar3dof.course.units`: the unit of every returned quantity;
* :mod:`~planar3dof.course.quotes`: the numbers a script's docstring quotes;
* :mod:`~planar3dof.course.exercises`: generating the student versions;
* :mod:`~planar3dof.course.grading`: grading them (``planar3dof check``);
* :mod:`~planar3dof.course.cli`: the ``planar3dof`` command line.

A task script needs two names from here: :func:`output_dir` (where its figures
go) and :func:`run_script` (its command-line entry).
"""

from .checkout import output_dir
from .runner import run_script

__all__ = ["output_dir", "run_script"]
