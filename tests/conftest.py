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


#: The groups that take longest, longest first (seconds on 2 cores, late 2026): they are
#: handed out first, so that the two workers finish at about the same time (the rest follow
#: in collection order). A missing or renamed file here only costs balance, not a test.
_LONGEST_FIRST = ("test_site.py", "solutions", "test_grading_sandbox.py", "test_grading.py",
                  "test_autograder.py", "test_grading_points.py", "test_cli.py",
                  "test_atomic_writes.py", "test_tasks.py", "test_exercises.py",
                  "test_plotting.py", "test_observer.py", "test_architecture.py",
                  "test_animation.py", "test_simulate.py")


def pytest_collection_modifyitems(items):
    """Under pytest-xdist (``-n 2 --dist loadgroup --no-loadscope-reorder``, the project's
    default): each test file runs in one worker, so that its module fixtures (a site build, a
    graded class) are built once; the tests of ``tests/solutions`` share one worker and so one
    quick run per task (the ``run_task`` fixture). The groups go out longest first
    (``_LONGEST_FIRST``)."""
    import pytest

    rank = {name: place for place, name in enumerate(_LONGEST_FIRST)}
    groups = {}
    for item in items:
        if not any(m.name == "xdist_group" for m in item.iter_markers()):
            path = item.path
            group = "solutions" if path.parent.name == "solutions" else path.name
            item.add_marker(pytest.mark.xdist_group(group))
        groups[item] = next(m.args[0] for m in item.iter_markers() if m.name == "xdist_group")
    items.sort(key=lambda item: rank.get(groups[item], len(rank)))  # stable: else as collected
