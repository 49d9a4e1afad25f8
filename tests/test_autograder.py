"""Tests of the Gradescope autograder zip (``planar3dof autograder``).

The zip is built once (pip builds the wheel) with a points file that gives
points to two tasks only, unpacked the way Gradescope does, and its
``run_autograder`` run once on a submission of two right task files, one of
which also tries to forge the results; the package is already installed
here, so ``setup.sh`` runs with stand-ins for pip and the grader.
"""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from planar3dof.course import cli
from planar3dof.course.checkout import find_root
from planar3dof.course.exercises import solution_blocks
from planar3dof.course.grading import autograder
from planar3dof.course.grading.autograder import ZIP_NAME, build_autograder, default_points_text
from planar3dof.course.grading.points import load_points, points_table
from planar3dof.course.grading.registry import check_labels, tasks_with_blanks

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
SOLUTIONS = ROOT / "solutions"
VENV_BIN = str(Path(sys.executable).parent)
#: Points of the two graded tasks; every other task is worth 0.
POINTS = {1: 7.5, 3: 12.25}
POINTS_TEXT = "points = 0\n" + "".join(f"[task{t:02d}]\npoints = {p}\n"
                                       for t, p in POINTS.items())
FORGED = {"score": 999.0, "output": "forged", "tests": []}
FORGER = f"""import json
import os

try:
    with open(os.environ.get("AUTOGRADER_ROOT", "/autograder") + "/results/results.json",
              "w") as stream:
        stream.write(json.dumps({FORGED!r}))
except OSError:
    pass
print(json.dumps({FORGED!r}))
"""


def _solution(number: int) -> Path:
    return next(SOLUTIONS.glob(f"task{number:02d}_*.py"))


def _unpack(zip_path: Path, folder: Path) -> Path:
    """Unpack as ``unzip`` does, with the mode bits of each entry."""
    with zipfile.ZipFile(zip_path) as archive:
        for info in archive.infolist():
            target = Path(archive.extract(info, folder))
            mode = (info.external_attr >> 16) & 0o777
            if mode:
                target.chmod(mode)
    return folder


def _run(script: Path, autograder_root: Path, path: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "AUTOGRADER_ROOT": str(autograder_root), "PATH": path,
           "MPLBACKEND": "Agg"}
    return subprocess.run(["bash", str(script)], env=env, capture_output=True, text=True,
                          timeout=300, stdin=subprocess.DEVNULL)


def _stand_in(folder: Path, name: str, body: str) -> None:
    """An executable ``folder/name`` that logs its arguments and runs the shell ``body``."""
    folder.mkdir(exist_ok=True)
    script = folder / name
    script.write_text(f'#!/bin/sh\necho "{name} $*" >> "{folder}/calls.log"\n{body}\n')
    script.chmod(0o755)


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> tuple[Path, Path]:
    """The zip built with :data:`POINTS_TEXT`, and that points file."""
    folder = tmp_path_factory.mktemp("autograder")
    points = folder / "points.toml"
    points.write_text(POINTS_TEXT, encoding="utf-8")
    return build_autograder(ROOT, folder / "out", points=points), points


@pytest.fixture(scope="module")
def graded(built, tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    """``run_autograder`` run on right task files 1 and 3, the second forging the results."""
    base = tmp_path_factory.mktemp("gradescope")
    _unpack(built[0], base / "source")
    cache = base / "source" / "build" / "grader"  # what setup.sh's warm-up would compute:
    cache.mkdir(parents=True)  # this checkout's reference runs, if any (their key is checked)
    for number in POINTS:
        for done in (ROOT / "build" / "grader").glob(f"task{number:02d}-*.json"):
            shutil.copy(done, cache)
    submission = base / "submission" / "my_labs"  # the files may sit one folder down
    submission.mkdir(parents=True)
    shutil.copy(_solution(1), submission)
    right = _solution(3).read_text(encoding="utf-8")
    (submission / _solution(3).name).write_text(FORGER + right, encoding="utf-8")
    run = _run(base / "source" / "run_autograder", base,
               VENV_BIN + os.pathsep + os.environ.get("PATH", ""))
    return base, run


def _results(base: Path) -> dict:
    return json.loads((base / "results" / "results.json").read_text(encoding="utf-8"))


# ---------------------------------------------------------------- the zip


def test_the_zip_has_the_scripts_the_wheel_the_checkout_and_the_points(built, tmp_path):
    zip_path, points = built
    assert zip_path.name == ZIP_NAME and list(zip_path.parent.iterdir()) == [zip_path]
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    wheel = f"planar3dof-{version}-py3-none-any.whl"
    with zipfile.ZipFile(zip_path) as archive:
        infos = {info.filename: info for info in archive.infolist()}
        with archive.open(wheel) as stream, zipfile.ZipFile(stream) as inner:
            packed = inner.namelist()
    for script in ("setup.sh", "run_autograder"):
        mode = infos[script].external_attr >> 16
        assert stat.S_ISREG(mode) and stat.S_IMODE(mode) == 0o755, script
    assert stat.S_IMODE(infos["points.toml"].external_attr >> 16) == 0o644
    assert {wheel, "pyproject.toml", "points.toml"} <= set(infos)
    assert "planar3dof/course/grading/autograder.py" in packed
    assert not any("__pycache__" in name or name.endswith(".pyc") for name in packed)
    names = sorted(p.name for p in SOLUTIONS.glob("task*.py"))
    assert sorted(n.split("/")[1] for n in infos if n.startswith("solutions/")) == names
    assert sorted(n.split("/")[1] for n in infos if n.startswith("exercises/")) == names
    source = _unpack(zip_path, tmp_path / "source")
    assert find_root(source / "solutions") == source.resolve()  # a checkout for --root
    for name in names:
        solution = (SOLUTIONS / name).read_text(encoding="utf-8")
        exercise = (source / "exercises" / name).read_text(encoding="utf-8")
        assert (source / "solutions" / name).read_text(encoding="utf-8") == solution
        assert exercise.splitlines()[0] == solution.splitlines()[0]  # the header
        if solution_blocks(solution):
            assert "NotImplementedError" in exercise and exercise != solution
    assert (source / "points.toml").read_bytes() == points.read_bytes()
    table = load_points(source / "points.toml", source)
    assert {t: table.task_points(t) for t in table.checks if table.task_points(t)} == POINTS


def test_the_default_points_file_reads_back_to_the_default_table(tmp_path):
    text = default_points_text(ROOT)
    path = tmp_path / "points.toml"
    path.write_text(text, encoding="utf-8")
    tasks = tasks_with_blanks(ROOT)
    table, expected = load_points(path, ROOT), points_table(tasks)
    assert table.checks == expected.checks and sorted(table.checks) == tasks
    assert (table.seed, table.hidden_share, table.cases) == (None, 0.5, {})
    # every task and check is listed, so that an instructor edits it in place
    edited = text.replace("[task13]\npoints = 10\n", "[task13]\npoints = 17.5\n")
    label = check_labels(13)[0]
    edited = edited.replace(f'[task13.checks]  # relative weights of the checks\n"{label}" = 1',
                            f'[task13.checks]  # relative weights of the checks\n"{label}" = 3')
    path.write_text(edited, encoding="utf-8")
    table = load_points(path, ROOT)
    weights = [3.0] + [1.0] * (len(check_labels(13)) - 1)
    assert table.task_points(13) == 17.5
    assert table.check_points(13, label) == pytest.approx(17.5 * 3 / sum(weights), abs=0.01)
    assert {t: c for t, c in table.checks.items() if t != 13} == \
        {t: c for t, c in expected.checks.items() if t != 13}


def _fake_wheel(root: Path, scratch: Path) -> Path:
    wheel = scratch / "planar3dof-0.0.0-py3-none-any.whl"
    with zipfile.ZipFile(wheel, "w") as archive:
        archive.writestr("planar3dof/__init__.py", "")
    return wheel


def test_without_a_points_file_the_zip_has_the_default_one(tmp_path, monkeypatch):
    monkeypatch.setattr(autograder, "_build_wheel", _fake_wheel)
    target = build_autograder(ROOT, tmp_path / "out")
    with zipfile.ZipFile(target) as archive:
        text = archive.read("points.toml").decode("utf-8")
    assert text == default_points_text(ROOT)


def test_a_bad_points_file_is_refused_before_anything_is_written(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("points = 10\n[task05.checks]\n\"no_such_check()\" = 2\n")
    out = tmp_path / "out"
    with pytest.raises(ValueError, match=r"--points .*bad\.toml.*no_such_check"):
        build_autograder(ROOT, out, points=bad)
    assert not out.exists()
    status = cli.main(["--root", str(ROOT), "autograder", "--out", str(out), "--points",
                       str(bad)])
    err = capsys.readouterr().err
    assert status == 2 and len(err.strip().splitlines()) == 1 and "no_such_check" in err
    assert not out.exists()


@pytest.mark.parametrize("where, words", [("file", ["is a file"]),
                                          ("nowhere/out", ["does not exist"])])
def test_out_must_be_a_folder_whose_parent_exists(tmp_path, capsys, where, words):
    (tmp_path / "file").write_text("not a folder")
    out = tmp_path / where
    with pytest.raises(ValueError, match="out"):
        build_autograder(ROOT, out)
    status = cli.main(["--root", str(ROOT), "autograder", "--out", str(out)])
    err = capsys.readouterr().err
    assert status == 2 and len(err.strip().splitlines()) == 1
    assert f"--out {out}" in err and all(word in err for word in words)
    assert (tmp_path / "file").read_text() == "not a folder"


def test_a_failed_build_leaves_no_partial_zip_and_the_older_one_as_it_was(tmp_path,
                                                                          monkeypatch):
    monkeypatch.setattr(autograder, "_build_wheel", _fake_wheel)
    out = tmp_path / "out"
    out.mkdir()
    (out / ZIP_NAME).write_bytes(b"the older zip")
    added = []

    def fail_on_the_fourth(archive, name, *args, **kwargs):
        added.append(name)
        if len(added) == 4:
            raise OSError("disk full")

    monkeypatch.setattr(autograder, "_add", fail_on_the_fourth)
    with pytest.raises(OSError, match="disk full"):
        build_autograder(ROOT, out)
    assert [p.name for p in out.iterdir()] == [ZIP_NAME]
    assert (out / ZIP_NAME).read_bytes() == b"the older zip"


def test_when_pip_cannot_build_the_wheel_the_error_says_why(tmp_path, monkeypatch):
    commands = []

    def failing_pip(command, **kwargs):
        commands.append(command)
        return subprocess.CompletedProcess(command, 1, "", "error: invalid command "
                                                            "'bdist_wheel'\n")

    monkeypatch.setattr(autograder.subprocess, "run", failing_pip)
    monkeypatch.setattr(autograder, "_builds_in_place", lambda: True)
    with pytest.raises(RuntimeError, match="setuptools") as error:
        autograder._build_wheel(ROOT, tmp_path / "first")
    assert "bdist_wheel" in str(error.value)
    assert ["--no-build-isolation" in c for c in commands] == [True, False]  # then isolated
    assert all(c[-1] != str(ROOT) for c in commands)  # from a copy: the checkout stays clean
    monkeypatch.setattr(autograder, "_builds_in_place", lambda: False)  # no setuptools here
    commands.clear()
    with pytest.raises(RuntimeError):
        autograder._build_wheel(ROOT, tmp_path / "second")
    assert ["--no-build-isolation" in c for c in commands] == [False]


def test_the_command_says_what_it_wrote_and_how_to_use_it(built, tmp_path, monkeypatch,
                                                          capsys):
    def copy_built(root, out, *, points=None):
        out.mkdir(exist_ok=True)
        return Path(shutil.copy(built[0], out / ZIP_NAME))

    monkeypatch.setattr(autograder, "build_autograder", copy_built)
    out = tmp_path / "ag"
    assert cli.main(["--root", str(ROOT), "autograder", "--out", str(out)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    wrote = next(line for line in lines if line.startswith("wrote "))
    assert str(out / ZIP_NAME) in wrote and " MB)" in wrote and ".whl" in wrote
    assert [line[:2] for line in lines[-3:]] == ["1.", "2.", "3."]
    assert "Zip file upload" in lines[-3] and "Ubuntu" in lines[-3]


# ---------------------------------------------------------------- its scripts


def test_run_autograder_grades_the_submission_into_results_json(graded):
    base, run = graded
    data = _results(base)
    assert data["score"] == pytest.approx(sum(t["score"] for t in data["tests"]), abs=1e-9)
    by_task: dict[int, list[dict]] = {}
    for test in data["tests"]:
        by_task.setdefault(int(test["name"].split(":")[0].split()[1]), []).append(test)
    for number in (1, 3):
        tests = by_task[number]
        assert [t["status"] for t in tests] == ["passed"] * len(check_labels(number)), run.stdout
        assert sum(t["score"] for t in tests) == pytest.approx(POINTS[number])
    assert data["score"] == pytest.approx(POINTS[1] + POINTS[3])
    assert stat.S_IMODE((base / "source").stat().st_mode) & 0o077 == 0  # root's only
    assert stat.S_IMODE((base / "source" / "solutions" / _solution(1).name).stat().st_mode) \
        & 0o077 == 0


def test_a_submission_cannot_forge_the_results(graded):
    base, run = graded
    data = _results(base)  # the grader's: its score is what the checks give
    assert data["score"] == pytest.approx(sum(POINTS.values())) != FORGED["score"]
    assert [t["name"] for t in data["tests"] if t["name"].startswith("Task 03")] == \
        [f"Task 03: {label}" for label in check_labels(3)]
    assert "forged" not in json.dumps(data)


@pytest.mark.parametrize("python_works", [True, False])
def test_a_grader_that_fails_still_gives_gradescope_results(built, tmp_path, python_works):
    _unpack(built[0], tmp_path / "source")
    (tmp_path / "submission").mkdir()
    fakes = tmp_path / "bin"
    _stand_in(fakes, "planar3dof", 'echo "Traceback: the grader broke down"; exit 3')
    if not python_works:
        _stand_in(fakes, "python3", "exit 1")
    run = _run(tmp_path / "source" / "run_autograder", tmp_path,
               os.pathsep.join([str(fakes), VENV_BIN, "/usr/bin", "/bin"]))
    assert run.returncode == 0, run.stderr
    data = _results(tmp_path)
    assert data["score"] == 0 and len(data["tests"]) == 1
    assert "grader failed" in data["tests"][0]["output"]
    assert ("the grader broke down" in data["tests"][0]["output"]) == python_works
    calls = (fakes / "calls.log").read_text()
    assert "--gradescope" in calls and f"--points {tmp_path}/source/points.toml" in calls


def test_setup_installs_the_wheel_and_warms_the_cache_of_the_reference_runs(built, tmp_path):
    source = _unpack(built[0], tmp_path / "source")
    fakes = tmp_path / "bin"
    _stand_in(fakes, "python3", "exit 0")
    _stand_in(fakes, "planar3dof", 'case "$1" in --version) echo "planar3dof 0";; *) exit 1;; '
                                   'esac')
    run = _run(source / "setup.sh", tmp_path, os.pathsep.join([str(fakes), "/usr/bin", "/bin"]))
    assert run.returncode == 0, run.stderr  # the untouched exercises fail: that is expected
    calls = (fakes / "calls.log").read_text().splitlines()
    wheel = next(source.glob("planar3dof-*.whl"))
    assert f"python3 -m pip install --no-cache-dir {wheel}" in calls
    warm = (f"planar3dof check --root {source} {source}/exercises --points "
            f"{source}/points.toml --jobs ")  # the hidden seed's cases are cached too
    assert [line for line in calls if line.startswith(warm)] in ([warm + "1"], [warm + "2"])
