"""Test-wide settings: CI runs the property tests on a fixed sequence of examples.

Locally, hypothesis draws new examples on every run (and keeps failing ones in its
database), which is how it finds edge cases; in CI (the ``CI`` environment variable
set) the examples are derived from each test's name, so that a run is reproducible
and a red run points at a change, not at the luck of the draw.
"""

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, database=None, deadline=None,
                          print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


def pytest_collection_modifyitems(items):
    """Under pytest-xdist (``-n 2 --dist loadgroup``, the project's default): each test file
    runs in one worker, so that its module fixtures (a site build, a graded class) are built
    once; the tests of ``tests/solutions`` share one worker and so one quick run per task
    (the ``run_task`` fixture)."""
    import pytest

    for item in items:
        if not any(m.name == "xdist_group" for m in item.iter_markers()):
            path = item.path
            group = "solutions" if path.parent.name == "solutions" else path.name
            item.add_marker(pytest.mark.xdist_group(group))
