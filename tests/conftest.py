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
