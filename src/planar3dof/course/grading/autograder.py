"""The Gradescope autograder: one zip that grades a submission with ``planar3dof check``.

Gradescope unpacks the zip to ``/autograder/source``, runs its ``setup.sh``
once when it builds the image, and its ``run_autograder`` once per
submission, with the student's upload in ``/autograder/submission``; the
results are read from ``/autograder/results/results.json``. The zip that
:func:`build_autograder` writes holds, at its root:

* ``setup.sh``: installs planar3dof from the wheel in the zip (numpy, scipy
  and matplotlib come from the package index), and ``tomli`` on Python 3.10;
  then runs ``planar3dof check`` once on the untouched exercises, which fail,
  with the points of ``points.toml``, to compute and cache under
  ``build/grader/`` the reference's quick-run numbers and its function
  checks' cases for both seeds (every submission's container starts with them);
* ``run_autograder``: makes ``source/`` readable by root only (the
  student's code runs as an unprivileged user and must not read the
  reference solutions or the points file with its hidden seed), grades
  ``submission/`` with the points of ``points.toml`` (``--jobs`` the number of
  CPUs, at most 2) and publishes Gradescope's results; the exit status of
  ``check`` is ignored (a failing student is not a failing autograder), and if
  the grader wrote no results, a results file with score 0 and the grader's
  last lines of output is written instead. The grader writes its results to
  a private folder first and only they are copied to ``results/``, so that
  whatever a submission writes there is replaced;
* ``planar3dof-<version>-py3-none-any.whl``, built from the checkout with pip;
* ``pyproject.toml`` and ``solutions/taskNN_<name>.py`` (the checkout that
  ``planar3dof check --root`` grades against), ``exercises/`` (generated from
  the solutions, for the warm-up run) and ``points.toml``.

Try it without Gradescope: unpack the zip to ``/tmp/ag/source``, put task files
in ``/tmp/ag/submission`` and run ``AUTOGRADER_ROOT=/tmp/ag bash
/tmp/ag/source/run_autograder``.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

from ...files import atomic_write
from ..checkout import checkout_root
from ..exercises import generated_exercises
from ..tasks import find_tasks
from .checks import LOOP_LABEL
from .points import DEFAULT_TASK_POINTS, LOOP_ALIAS, PointsTable, load_points, points_table
from .registry import tasks_with_blanks

__all__ = ["ZIP_NAME", "build_autograder", "default_points_text"]

#: The file :func:`build_autograder` writes in its ``out`` folder.
ZIP_NAME = "autograder.zip"

_SETUP_SH = r"""#!/usr/bin/env bash
# Gradescope runs this once, as root, when it builds the autograder's image
# (written by `planar3dof autograder`).
set -euo pipefail
SOURCE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"

pip_install() {  # a newer Ubuntu marks its Python as externally managed
    python3 -m pip install --no-cache-dir "$@" \
        || python3 -m pip install --no-cache-dir --break-system-packages "$@"
}

# planar3dof; numpy, scipy and matplotlib come from the package index
pip_install "$SOURCE"/planar3dof-*.whl
if ! python3 -c "import tomllib" 2>/dev/null; then
    pip_install tomli  # Python 3.10 reads the points file with tomli
fi

JOBS="$(nproc 2>/dev/null || echo 1)"
if [ "$JOBS" -gt 2 ]; then JOBS=2; fi
# compute and cache the reference's numbers and its checks' cases, for the seeds of
# points.toml (build/grader/), once; the untouched exercises fail, as they should, so
# only a task that cannot be graded (a reference that failed) is shown
planar3dof check --root "$SOURCE" "$SOURCE/exercises" --points "$SOURCE/points.toml" \
    --jobs "$JOBS" | grep "cannot grade" || true
echo "setup.sh: $(planar3dof --version) installed; reference results cached:" \
     "$(ls "$SOURCE"/build/grader 2>/dev/null | wc -l)"
"""

_RUN_AUTOGRADER = r"""#!/usr/bin/env bash
# Gradescope runs this once per submission, as root (written by `planar3dof autograder`).
set -u
ROOT="$(cd "${AUTOGRADER_ROOT:-/autograder}" && pwd)" || exit 1
SOURCE="$ROOT/source"
RESULTS="$ROOT/results/results.json"
mkdir -p "$ROOT/results"
rm -rf "$RESULTS"
# the student's code runs as an unprivileged user: the reference solutions and the
# points file (with the hidden seed) are for root only
chmod -R go-rwx "$SOURCE"
JOBS="$(nproc 2>/dev/null || echo 1)"
if [ "$JOBS" -gt 2 ]; then JOBS=2; fi
static_failure() {  # the results of a failed grader, if even Python fails
    local text="The grader failed and wrote no results: please tell your instructor."
    printf '{"score": 0, "output": "%s", "tests": [{"name": "planar3dof grader",\n' "$text"
    printf ' "score": 0, "status": "failed", "output": "%s", "visibility": "visible"}]}\n' \
        "$text"
}
# the grader's results go to a folder of root's own first, so that only they are published
WORK="$(mktemp -d)"
LOG="$WORK/check.log"
cd "$ROOT" || exit 1
# exit status 1 means a check failed: that is the student's score, not an error
planar3dof check --root "$SOURCE" "$ROOT/submission" --points "$SOURCE/points.toml" \
    --gradescope "$WORK/results.json" --jobs "$JOBS" 2>&1 | tee "$LOG"
if [ -s "$WORK/results.json" ]; then
    rm -rf "$RESULTS" && cp "$WORK/results.json" "$RESULTS"
else
    python3 - "$LOG" "$RESULTS" <<'PY' || static_failure > "$RESULTS"
import json
import sys

log, target = sys.argv[1], sys.argv[2]
try:
    with open(log, encoding="utf-8", errors="replace") as stream:
        lines = stream.read().splitlines()
except OSError:
    lines = []
tail = "\n".join(lines[-20:])[-3000:] or "(it printed nothing)"
text = ("The grader failed and wrote no results, so this submission has no score yet: "
        "please tell your instructor. The grader's last lines of output:\n" + tail)
results = {"score": 0, "output": text,
           "tests": [{"name": "planar3dof grader", "score": 0, "status": "failed",
                      "output": text, "visibility": "visible"}]}
with open(target, "w", encoding="utf-8") as stream:
    json.dump(results, stream, indent=1)
    stream.write("\n")
PY
    echo "run_autograder: the grader wrote no results; wrote a results file with score 0"
fi
rm -rf "$WORK"
exit 0
"""

_EXECUTABLE = 0o755
_REGULAR = 0o644


def default_points_text(root: str | Path) -> str:
    """The default points file of the checkout ``root``, in the TOML format of ``--points``.

    Every task with blanks is listed with :data:`DEFAULT_TASK_POINTS` and its
    checks at weight 1 (``"closed loop"`` for the loop check), as
    :func:`~planar3dof.course.grading.points.points_table` splits them by
    default, so that :func:`~planar3dof.course.grading.points.load_points` reads
    it back to that table; the hidden seed is left out, as a comment to edit.

    Parameters
    ----------
    root : str or Path
        The checkout.

    Returns
    -------
    str
        The TOML text.
    """
    return _points_text(points_table(tasks_with_blanks(root)))


def _points_text(table: PointsTable) -> str:
    """The TOML text of the default ``table``: every task's points, its checks at weight 1."""
    lines = ["# Points of every task and check (planar3dof autograder wrote the defaults).",
             "# Edit, then rebuild with: planar3dof autograder --out DIR --points FILE",
             f"points = {DEFAULT_TASK_POINTS:g}  # every task not listed below",
             "# seed = 12345      # a hidden seed (not 0): the function checks run once more",
             "# hidden_share = 0.5  # the hidden run's share of a function check's points"]
    for task, checks in table.checks.items():
        lines += ["", f"[task{task:02d}]", f"points = {table.task_points(task):g}", "",
                  f"[task{task:02d}.checks]  # relative weights of the checks"]
        for label in checks:
            name = LOOP_ALIAS if label == LOOP_LABEL else label
            lines.append(f"{json.dumps(name)} = 1")
    return "\n".join(lines) + "\n"


def build_autograder(root: str | Path, out: str | Path, *,
                     points: str | Path | None = None) -> Path:
    """Write Gradescope's autograder zip ``out/autograder.zip`` for the checkout ``root``.

    The layout of the zip is in the module's docstring. The points file is
    checked, and every input read, before anything is written; the zip is
    written to a temporary file in ``out`` and moved into place, so that a
    failed build leaves no partial zip (and an older one as it was).

    Parameters
    ----------
    root : str or Path
        The checkout: ``solutions/``, and the ``pyproject.toml`` and ``src/``
        the wheel is built from.
    out : str or Path
        The folder for the zip; created if its parent exists.
    points : str or Path, optional
        The instructor's points file (the format of ``planar3dof check
        --points``); default: :func:`default_points_text`.

    Returns
    -------
    Path
        The zip.

    Raises
    ------
    FileNotFoundError
        If ``root`` has no ``solutions/`` folder.
    ValueError
        If ``out`` is a file or its parent folder does not exist, ``root`` has
        no ``pyproject.toml`` or ``src/planar3dof/``, or no task with blanks, or
        the points file is bad (naming it and what is wrong).
    RuntimeError
        If pip cannot build the wheel (with the last lines pip printed).
    """
    root = checkout_root(root)
    out = Path(out).expanduser()
    if out.exists() and not out.is_dir():
        raise ValueError(f"out {out} is a file, expected a folder")
    if not out.exists() and not out.parent.is_dir():
        raise ValueError(f"out {out}: the folder {out.parent} does not exist")
    for needed in ("pyproject.toml", "src/planar3dof/__init__.py"):
        if not (root / needed).is_file():
            raise ValueError(f"root {root} has no {needed} to build the planar3dof wheel from")
    tasks = tasks_with_blanks(root)
    if not tasks:
        raise ValueError(f"root {root}: no task script in solutions/ has blanks, so there is "
                         f"nothing to grade")
    if points is None:
        points_bytes = _points_text(points_table(tasks)).encode("utf-8")
    else:
        load_points(points, root)  # a bad file is refused here, naming it
        points_bytes = Path(points).expanduser().read_bytes()
    members = [("setup.sh", _SETUP_SH.encode("utf-8"), _EXECUTABLE),
               ("run_autograder", _RUN_AUTOGRADER.encode("utf-8"), _EXECUTABLE),
               ("pyproject.toml", (root / "pyproject.toml").read_bytes(), _REGULAR),
               ("points.toml", points_bytes, _REGULAR)]
    members += [(f"solutions/{task.path.name}", task.path.read_bytes(), _REGULAR)
                for task in find_tasks(root)]
    members += [(f"exercises/{name}", text.encode("utf-8"), _REGULAR)
                for name, text in sorted(generated_exercises(root / "solutions").items())]
    with tempfile.TemporaryDirectory(prefix="planar3dof-autograder-") as scratch:
        wheel = _build_wheel(root, Path(scratch))
        out.mkdir(exist_ok=True)

        def write_zip(stream) -> None:
            with zipfile.ZipFile(stream, "w", zipfile.ZIP_DEFLATED) as archive:
                for name, data, mode in members[:2]:
                    _add(archive, name, data, mode)
                _add(archive, wheel.name, wheel.read_bytes(), _REGULAR, zipfile.ZIP_STORED)
                for name, data, mode in members[2:]:
                    _add(archive, name, data, mode)

        return atomic_write(out / ZIP_NAME, write_zip, mode=_REGULAR)


def _add(archive: zipfile.ZipFile, name: str, data: bytes, mode: int,
         compression: int = zipfile.ZIP_DEFLATED) -> None:
    """Add the file ``name`` with the permission bits ``mode`` (kept by ``unzip``)."""
    info = zipfile.ZipInfo(name, date_time=time.localtime()[:6])
    info.compress_type = compression
    info.create_system = 3  # Unix, so that unpacking honours the mode bits
    info.external_attr = (0o100000 | mode) << 16  # a regular file
    archive.writestr(info, data)


def _build_wheel(root: Path, scratch: Path) -> Path:
    """The planar3dof wheel, built by pip from a copy of the project's sources in ``scratch``.

    The copy (``pyproject.toml``, the README and licence files, ``src/`` without
    caches) keeps setuptools from writing ``build/`` and ``*.egg-info`` into the
    checkout, and stale files in ``build/lib`` out of the wheel. Without build
    isolation the installed setuptools builds it offline; where it cannot (no
    setuptools >= 64 with ``bdist_wheel``), pip builds it in an isolated
    environment with setuptools from the package index.
    """
    project = scratch / "project"
    project.mkdir(parents=True)
    for path in root.iterdir():
        if path.is_file() and (path.name == "pyproject.toml"
                               or re.match(r"(README|LICEN[CS]E|COPYING)", path.name)):
            shutil.copy2(path, project / path.name)
    shutil.copytree(root / "src", project / "src",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info"))
    wheels = scratch / "wheels"
    attempts = [["--no-build-isolation"], []] if _builds_in_place() else [[]]
    failures = []
    for extra in attempts:
        command = [sys.executable, "-m", "pip", "wheel", "--no-deps", *extra, "-w",
                   str(wheels), str(project)]
        try:
            done = subprocess.run(command, stdin=subprocess.DEVNULL, capture_output=True,
                                  text=True, timeout=600)
        except subprocess.TimeoutExpired:
            failures.append(f"{' '.join(command[1:])}: no wheel after 600 s")
            continue
        found = sorted(wheels.glob("planar3dof-*-py3-none-any.whl"))
        if done.returncode == 0 and len(found) == 1:
            return found[0]
        tail = "\n".join((done.stdout + done.stderr).strip().splitlines()[-8:])
        failures.append(f"{' '.join(command[1:])} (exit status {done.returncode}):\n{tail}")
    raise RuntimeError("pip could not build the planar3dof wheel: install setuptools>=64 "
                       "(and the package wheel for setuptools older than 70.1), or let pip "
                       "reach the package index.\n" + "\n".join(failures))


def _builds_in_place() -> bool:
    """Whether this Python has setuptools >= 64 that can build a wheel (``bdist_wheel`` is
    part of setuptools from 70.1, before that it comes with the package ``wheel``)."""
    from importlib.metadata import PackageNotFoundError, version
    from importlib.util import find_spec

    try:
        numbers = re.findall(r"\d+", version("setuptools"))[:2]
    except PackageNotFoundError:
        return False
    release = tuple(int(n) for n in numbers) + (0,) * (2 - len(numbers))
    return release >= (64, 0) and (release >= (70, 1) or find_spec("wheel") is not None)
