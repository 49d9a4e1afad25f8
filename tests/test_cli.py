"""Tests of the ``planar3dof`` command (planar3dof.course.cli), in-process and as ``python -m``."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from checkouts import make_checkout, task_script
from planar3dof.course.cli import main
from planar3dof.course.numbers import read_numbers
from planar3dof.course.tasks import find_tasks

ENV = {**os.environ, "MPLBACKEND": "Agg"}


@pytest.fixture
def checkout(tmp_path):
    """A temporary checkout with one working task (1) and one failing task (4)."""
    return make_checkout(tmp_path / "checkout", {"task01_gravity_sweep.py": "task_gravity_sweep.py",
                                                 "task04_failing.py": "task_failing.py"})


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "planar3dof", *args], cwd=cwd, env=ENV,
                          capture_output=True, text=True, timeout=120)


def test_list_shows_the_tasks_of_the_headers_in_aligned_columns(checkout, capsys,
                                                                 monkeypatch):
    monkeypatch.chdir(checkout)
    assert main(["--root", str(checkout), "list"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split() == ["task", "title", "section", "script"]
    rows = [line for line in out if re.match(r"^\s*\d+\s", line)]
    tasks = find_tasks(checkout)
    assert [t.number for t in tasks] == [1, 4] and len(rows) == 2
    for task, row in zip(tasks, rows):
        assert row.split() == [str(task.number), *task.title.split(), task.section,
                               f"solutions/{task.path.name}"]
    assert len({row.index(f" {task.section} ") for task, row in zip(tasks, rows)}) == 1


def test_root_may_also_follow_the_command(checkout, capsys):
    assert main(["list", "--root", str(checkout)]) == 0
    assert sum(bool(re.match(r"^\s*\d+\s", line))
               for line in capsys.readouterr().out.splitlines()) == 2


@pytest.mark.parametrize("command", [["list"], ["run", "1"], ["run", "all"], ["make-exercises"],
                                     ["check"]])
def test_a_script_with_a_bad_header_stops_every_command_with_one_line(checkout, capsys,
                                                                      command):
    (checkout / "solutions" / "task07_bad.py").write_text('"""Task 7: no title here."""\n')
    assert main(["--root", str(checkout), *command]) == 2
    captured = capsys.readouterr()
    assert len(captured.err.splitlines()) == 1, captured.err
    assert "task07_bad.py" in captured.err and "does not parse" in captured.err
    assert "Traceback" not in captured.out + captured.err


def test_two_scripts_of_one_task_stop_the_command_naming_both(checkout, capsys):
    (checkout / "solutions" / "task01_again.py").write_text(task_script(1, "Again"))
    assert main(["--root", str(checkout), "list"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1
    assert "task01_again.py" in err and "task01_gravity_sweep.py" in err


@pytest.mark.parametrize(("args", "message"), [
    (["run", "99"], "there is no task 99"),
    (["run", "0"], "there is no task 0"),
    (["run", "two"], "'two' is not a task number"),
    (["run", "all", "1"], "'all' cannot be combined"),
    (["run", "3"], "there is no task 3"),
    (["run", "1", "3", "7"], "there is no task 3"),
])
def test_bad_task_requests_give_one_line_and_status_2(checkout, capsys, args, message):
    assert main(["--root", str(checkout), *args]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert len(captured.err.splitlines()) == 1 and message in captured.err
    assert not (checkout / "figures").exists()
    if "no task 3" in message:
        assert "(the tasks there: 1, 4)" in captured.err and "planar3dof list" in captured.err


def test_a_folder_that_is_no_checkout_gives_one_line_and_status_2(tmp_path, capsys):
    assert main(["--root", str(tmp_path), "run", "1"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "no solutions/ folder" in err


def test_run_writes_the_figure_and_prints_its_progress_line(checkout):
    out = cli("--root", str(checkout), "run", "1", cwd=checkout)
    assert out.returncode == 0, out.stderr
    figure = checkout / "figures" / "task01_gravity_sweep.png"
    assert figure.read_bytes().startswith(b"\x89PNG")
    lines = out.stdout.splitlines()
    assert re.fullmatch(r"task 01  ok\s+\d+\.\d\d s  figures/task01_gravity_sweep\.png", lines[0])
    assert lines[-2] == "recorded the numbers of 1 task in figures/numbers.json"
    assert lines[-1].startswith("1 task ok")
    table = lines[1:-2]  # the numbers main() returned, one indented row each
    assert table and all(line.startswith("  ") for line in table)
    brief = cli("--root", str(checkout), "run", "1", "--brief", cwd=checkout)
    assert len(brief.stdout.splitlines()) == 3


def test_a_full_run_records_its_numbers_next_to_the_figures(checkout, tmp_path, capsys):
    record = checkout / "figures" / "numbers.json"
    assert main(["--root", str(checkout), "run", "1", "--brief"]) == 0
    numbers = read_numbers(record)
    assert numbers == {1: {"samples": 91, "max_tau2": numbers[1]["max_tau2"]}}
    assert numbers[1]["max_tau2"] > 0  # the figure list is left out
    # a later run of another task adds to the record; a failing task leaves it as it was
    data = json.loads(record.read_text())
    data["tasks"]["3"] = {"kept": 1.0}
    record.write_text(json.dumps(data))
    assert main(["--root", str(checkout), "run", "1", "4", "--brief", "--jobs", "1"]) == 1
    assert read_numbers(record) == {1: numbers[1], 3: {"kept": 1.0}}
    assert not list(record.parent.glob(".numbers-*"))  # no temporary file left behind
    # --out: the record goes with the figures; --quick: no record at all
    assert main(["--root", str(checkout), "run", "1", "--brief", "--out",
                 str(tmp_path / "elsewhere")]) == 0
    assert set(read_numbers(tmp_path / "elsewhere" / "numbers.json")) == {1}
    assert main(["--root", str(checkout), "run", "1", "--brief", "--quick", "--out",
                 str(tmp_path / "quick")]) == 0
    assert not (tmp_path / "quick" / "numbers.json").exists()
    assert "recorded" not in capsys.readouterr().out.splitlines()[-1]


def test_a_quick_run_never_writes_the_reference_figures(checkout):
    out = cli("--root", str(checkout), "run", "1", "--quick", cwd=checkout)
    assert out.returncode == 0, out.stderr
    assert not (checkout / "figures").exists()
    assert (checkout / "build" / "quick-figures" / "task01_gravity_sweep.png").is_file()
    assert out.stdout.startswith("--quick: short runs, figures go to build/quick-figures/")


def test_run_all_in_parallel_reports_in_task_order_and_fails_for_a_failing_task(checkout):
    out = cli("run", "all", "--jobs", "2", "--brief", "--root", str(checkout), cwd=checkout)
    assert out.returncode == 1
    lines = out.stdout.splitlines()
    assert lines[0].startswith("task 01  ok")
    assert re.fullmatch(r"task 04  FAILED\s+\d+\.\d\d s  RuntimeError: the fixture task fails "
                        r"on purpose", lines[1])
    assert "1 of 2 tasks ok, failed: 4" in lines[3]
    assert "Traceback" not in out.stdout + out.stderr
    assert (checkout / "figures" / "task01_gravity_sweep.png").is_file()


def test_verbose_shows_the_traceback_and_out_chooses_the_folder(checkout, tmp_path, capsys):
    assert main(["--root", str(checkout), "run", "4", "1", "--jobs", "1", "--verbose",
                 "--quick", "--out", str(tmp_path / "elsewhere")]) == 1
    out = capsys.readouterr().out
    assert out.index("task 01  ok") < out.index("task 04  FAILED") < out.index("Traceback")
    assert 'raise RuntimeError("the fixture task fails on purpose")' in out
    assert (tmp_path / "elsewhere" / "task01_gravity_sweep.png").is_file()
    assert not (checkout / "figures" / "task01_gravity_sweep.png").exists()


def test_a_script_that_cannot_be_imported_or_returns_nonsense_fails_in_one_line(checkout,
                                                                                 capsys):
    (checkout / "solutions" / "task05_syntax.py").write_text(task_script(5, body="def main(:\n"))
    (checkout / "solutions" / "task06_nodict.py").write_text(task_script(
        6, body="def main(out_dir=None, quick=False):\n    return 42\n"))
    assert main(["--root", str(checkout), "run", "5", "6", "--jobs", "1"]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("task 05  FAILED") and "SyntaxError" in lines[0]
    assert lines[1].startswith("task 06  FAILED") and "must return a dict, got int" in lines[1]


def test_make_exercises_writes_the_student_versions(checkout, capsys):
    (checkout / "exercises").mkdir()
    (checkout / "exercises" / "task09_old.py").write_text("a file we did not write")
    assert main(["make-exercises", "--root", str(checkout)]) == 0
    out = capsys.readouterr().out
    assert "task01_gravity_sweep.py: 2 places to fill in" in out
    assert "task04_failing.py: 0 places to fill in" in out
    # a file the generator did not write is never deleted
    assert "kept" in out and "task09_old.py" in out and "removed" not in out
    assert sorted(p.name for p in (checkout / "exercises").glob("task*.py")) == \
        ["task01_gravity_sweep.py", "task04_failing.py", "task09_old.py"]
    assert "NotImplementedError" in (checkout / "exercises" / "task01_gravity_sweep.py").read_text()


def test_make_exercises_keeps_an_edited_exercise_unless_forced(checkout, capsys):
    assert main(["make-exercises", "--root", str(checkout)]) == 0
    mine = checkout / "exercises" / "task01_gravity_sweep.py"
    mine.write_text(mine.read_text() + "\n# my answer\n")
    capsys.readouterr()
    assert main(["make-exercises", "--root", str(checkout)]) == 0
    out = capsys.readouterr().out
    assert "kept" in out and "task01_gravity_sweep.py: you edited it" in out
    assert mine.read_text().endswith("# my answer\n")
    assert main(["make-exercises", "--force", "--root", str(checkout)]) == 0
    out = capsys.readouterr().out
    assert "replaced" in out and ".bak" in out
    assert not mine.read_text().endswith("# my answer\n")
    assert (checkout / "exercises" / "task01_gravity_sweep.py.bak").read_text().endswith(
        "# my answer\n")


def test_make_exercises_reports_a_marker_error_in_one_line(checkout, capsys):
    (checkout / "solutions" / "task02_bad.py").write_text(task_script(2, body="# END SOLUTION\n"))
    assert main(["--root", str(checkout), "make-exercises"]) == 1
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "task02_bad.py: line 5: END SOLUTION" in err


def test_python_m_planar3dof_lists_and_demo_prints_the_model(checkout):
    listed = cli("list", cwd=checkout)  # root found from the working directory
    assert listed.returncode == 0, listed.stderr
    assert sum(bool(re.match(r"^\s*\d+\s", line)) for line in listed.stdout.splitlines()) == 2
    assert listed.stdout.splitlines()[1].endswith("solutions/task01_gravity_sweep.py")
    demo = cli("demo", cwd=checkout)
    assert demo.returncode == 0 and "M(q) [kg m^2]" in demo.stdout
    assert "q = [-60. -30.  20.] deg" in demo.stdout


def test_without_a_command_the_demo_and_a_pointer_to_the_commands_are_printed(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    assert "M(q) [kg m^2]" in out
    assert "Commands: list, run, make-exercises, check, autograder, site, demo" in out
