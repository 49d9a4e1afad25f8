"""``python -m planar3dof``: the ``planar3dof`` command (see :mod:`planar3dof.course.cli`)."""

import sys

from planar3dof.course.cli import main

if __name__ == "__main__":
    sys.exit(main())
