"""Tests of the checkout, the task registry and the script runner (planar3dof.course)."""

from __future__ import annotations

import builtins
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from checkouts import FIXTURES, make_checkout, task_script
from planar3dof.course import checkout
from planar3dof.course.checkout import (
    QUICK_FIGURES,
    checkout_root,
    find_root,
    output_dir,
    task_file_number,
)
from planar3dof.course.runner import figures_of, load_task, run_script
from planar3dof.course.tasks import (
    TaskScriptError,
    find_tasks,
    get_task,
    read_header,
    solution_path,
    tasks_in,
)

ROOT = Path(__file__).resolve().parents[1]

# The lab's sections by task range, written out independently of the scripts' headers.
SECTION_RANGES = {"3.1": (1, 3), "3.2": (4, 9), "3.3": (10, 12), "3.4": (13, 14),
                  "3.5": (15, 17), "3.6": (18, 21), "3.7": (22, 25)}


def test_the_registry_of_this_checkout_holds_the_lab_tasks_with_their_sections():
    tasks = find_tasks(ROOT)
    assert [t.number for t in tasks] == list(range(1, 26))
    for section, (first, last) in SECTION_RANGES.items():
        assert [t.number for t in tasks if t.section == section] == list(range(first, last + 1))
    titles = [t.title for t in tasks]
    assert len(set(titles)) == len(tasks) and all(t.strip() == t and t for t in titles)
    assert tasks[1].title == "Free motion from the start pose"
    assert tasks[24].title == "Observer behaviour for several gains"
    assert get_task(7, ROOT) == tasks[6] and get_task(7, ROOT).prefix == "task07"
    assert all(t.path == ROOT / "solutions" / t.path.name for t in tasks)
    assert tasks[4].load().main.__name__ == "main"


@pytest.mark.parametrize("bad", [0, 26, -1, "3", 2.0, True, None])
def test_get_task_rejects_numbers_without_a_task(bad):
    with pytest.raises(ValueError, match="task"):
        get_task(bad, ROOT)


def test_a_task_is_its_script_and_its_header(tmp_path):
    root = make_checkout(tmp_path, {"task01_gravity_sweep.py": "task_gravity_sweep.py",
                                    "task26_reach.py": "task_new.py"})
    solutions = root / "solutions"
    (solutions / "task100_extra.py").write_text(task_script(100, "Task one hundred", "4.2"))
    (solutions / "notes.txt").write_text("not a script")
    (solutions / "helpers.py").write_text("x = 1\n")  # not task*.py: not the registry's
    tasks = find_tasks(root)
    assert [(t.number, t.section) for t in tasks] == [(1, "3.1"), (26, "3.1"), (100, "4.2")]
    assert tasks[1].title == "Reach of the stretched arm" and tasks[1].prefix == "task26"
    assert tasks[2].title == "Task one hundred" and tasks[2].prefix == "task100"
    assert get_task(26, root).path == solutions / "task26_reach.py"
    with pytest.raises(ValueError, match=r"there is no task 2: .* \(the tasks there: 1, 26, 100\)"):
        get_task(2, root)
    # the registry follows the folder: a script added later is found at once
    (solutions / "task27_later.py").write_text(task_script(27, "Added later"))
    assert [t.number for t in find_tasks(root)] == [1, 26, 27, 100]
    assert find_tasks(root) is find_tasks(root)  # read once while nothing changes


def test_only_the_header_line_is_read_not_the_code(tmp_path):
    script = tmp_path / "task05_broken.py"
    script.write_text("# a comment first\n" + task_script(5, "Broken code", "3.2",
                                                         "def main(:\n"))
    task = read_header(script)
    assert (task.number, task.title, task.section) == (5, "Broken code", "3.2")


@pytest.mark.parametrize(("name", "text", "words"), [
    ("task5_short.py", task_script(5), ["taskNN_<name>.py"]),
    ("task005_long.py", task_script(5), ["taskNN_<name>.py"]),
    ("task00_zero.py", task_script(0), ["taskNN_<name>.py"]),
    ("task-1_x.py", task_script(1), ["taskNN_<name>.py"]),
    ("task05_x.py", "x = 1\n", ["task05_x.py", "no module docstring", "'Task 5 - <title>"]),
    ("task05_x.py", '"""Joint PD regulation."""\n', ["task05_x.py", "does not parse",
                                                     "'Joint PD regulation.'"]),
    ("task05_x.py", '"""Task 5: Joint PD (lab 3.2)."""\n', ["does not parse"]),
    ("task05_x.py", '"""Task 5 - Joint PD (lab 3.2)"""\n', ["does not parse"]),
    ("task05_x.py", '"""Task 5 - Joint PD (section 3.2)."""\n', ["does not parse"]),
    ("task05_x.py", '"""Task 5 -  (lab 3.2)."""\n', ["does not parse"]),
    ("task05_x.py", task_script(6), ["file name says task 5", "header says 'Task 6'"]),
    ("task05_x.py", '"""Task 5 - never closed (lab 3.2).\n', ["no module docstring"]),
])
def test_a_header_that_does_not_parse_is_reported_with_the_file_name(tmp_path, name, text,
                                                                     words):
    script = tmp_path / name
    script.write_text(text)
    with pytest.raises(TaskScriptError) as info:
        read_header(script)
    for word in words:
        assert word in str(info.value), str(info.value)
    (tmp_path / "solutions").mkdir()
    shutil.move(script, tmp_path / "solutions" / name)
    with pytest.raises(TaskScriptError, match=name.replace(".", r"\.")):
        tasks_in(tmp_path / "solutions")


def test_two_scripts_of_one_task_are_an_error_naming_both(tmp_path):
    root = make_checkout(tmp_path, {"task01_gravity_sweep.py": "task_gravity_sweep.py"})
    (root / "solutions" / "task01_other.py").write_text(task_script(1, "Another one"))
    with pytest.raises(TaskScriptError) as info:
        find_tasks(root)
    assert "task 1 has two scripts" in str(info.value)
    assert "task01_gravity_sweep.py" in str(info.value) and "task01_other.py" in str(info.value)


@pytest.mark.parametrize(("name", "number"), [
    ("task01_x.py", 1), ("task26_new_task.py", 26), ("task100_x.py", 100), ("task05_a1_b.py", 5),
    ("task5_x.py", None), ("task005_x.py", None), ("task00_x.py", None), ("task05.py", None),
    ("task05_x.txt", None), ("task05_.py", None), ("xtask05_x.py", None), ("task05_x-y.py", None),
])
def test_task_file_numbers_follow_the_naming_rule(name, number):
    assert task_file_number(name) == number
    assert task_file_number(Path("some") / "folder" / name) == number


def test_find_root_searches_upwards_from_start(tmp_path):
    root = make_checkout(tmp_path / "checkout")
    deep = root / "solutions" / "a" / "b"
    deep.mkdir(parents=True)
    assert find_root(deep) == root.resolve()
    assert find_root(root / "pyproject.toml") == root.resolve()


def test_find_root_defaults_to_the_working_directory(tmp_path, monkeypatch):
    root = make_checkout(tmp_path / "checkout")
    monkeypatch.chdir(root / "solutions")
    assert find_root() == root.resolve()


def test_find_root_falls_back_to_the_package_location(tmp_path):
    if ROOT not in Path(checkout.__file__).resolve().parents:
        pytest.skip("planar3dof is not installed in editable mode from this checkout")
    assert find_root(tmp_path) == ROOT  # tmp_path itself is outside any checkout


def test_find_root_ignores_other_projects_and_says_what_to_do(tmp_path, monkeypatch):
    other = tmp_path / "other"
    (other / "solutions").mkdir(parents=True)
    (other / "pyproject.toml").write_text('[project]\nname = "not-planar3dof"\n')
    monkeypatch.setattr(checkout, "__file__",
                        str(tmp_path / "site" / "planar3dof" / "course" / "checkout.py"))
    with pytest.raises(FileNotFoundError, match="--root"):
        find_root(other / "solutions")


def test_checkout_root_checks_an_explicit_root(tmp_path):
    root = make_checkout(tmp_path / "checkout")
    assert checkout_root(root) == root.resolve()
    with pytest.raises(FileNotFoundError, match="no solutions/ folder"):
        checkout_root(tmp_path)


def test_solution_path_finds_the_script_of_a_task(tmp_path):
    root = make_checkout(tmp_path, {"task01_gravity_sweep.py": "task_gravity_sweep.py"})
    (root / "solutions" / "task10_notes.txt").write_text("not a script")
    assert solution_path(1, root) == (root / "solutions" / "task01_gravity_sweep.py").resolve()
    assert solution_path(10, root) is None
    assert solution_path(26, root) is None
    for bad in (0, -3, "1", 1.0, True):
        with pytest.raises(ValueError, match="positive integer"):
            solution_path(bad, root)
    shutil.copy(FIXTURES / "task_failing.py", root / "solutions" / "task01_other.py")
    with pytest.raises(TaskScriptError, match="task01_other.py"):  # its header says Task 4
        solution_path(1, root)


def test_load_task_imports_without_running_main_block_and_keeps_copies_apart(tmp_path):
    script = tmp_path / "task03_probe.py"
    script.write_text(
        "COUNTER = []\n"
        "def main(out_dir=None, quick=False):\n"
        "    COUNTER.append(1)\n"
        "    return {'figures': [], 'calls': len(COUNTER)}\n"
        "if __name__ == '__main__':\n"
        "    open(__file__ + '.ran', 'w').close()\n")
    first, second = load_task(script), load_task(script)
    assert first is not second and first.__name__ != second.__name__
    assert first.main() == {"figures": [], "calls": 1}
    assert first.main()["calls"] == 2
    assert second.main()["calls"] == 1  # a fresh module, not the cached one
    assert not Path(str(script) + ".ran").exists()


def test_load_task_reports_missing_files_and_missing_main(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_task(tmp_path / "task05_missing.py")
    script = tmp_path / "task05_nomain.py"
    script.write_text("x = 1\n")
    with pytest.raises(ValueError, match="must define main"):
        load_task(script)


def test_output_dir_keeps_exercises_away_from_reference_figures(tmp_path):
    root = make_checkout(tmp_path)
    solution = root / "solutions" / "task02_x.py"
    exercise = root / "exercises" / "task02_x.py"
    assert output_dir(solution) == root / "figures"
    assert output_dir(exercise) == root / "exercises" / "figures"
    assert output_dir(tmp_path / "mine" / "script.py") == tmp_path / "mine" / "figures"
    assert output_dir(solution, tmp_path / "out" / "deep") == tmp_path / "out" / "deep"
    for folder in ("figures", "exercises/figures", "mine/figures", "out/deep"):
        assert (root / folder).is_dir()
    (tmp_path / "blocked").write_text("")
    with pytest.raises(ValueError, match="out_dir"):
        output_dir(solution, tmp_path / "blocked")


def test_figures_of_checks_the_returned_dict(tmp_path):
    png = tmp_path / "task01_a.png"
    png.write_bytes(b"")
    assert figures_of({"figures": [png, str(png)], "rms": 1.0}) == [png, png]
    assert figures_of({"rms": 1.0}) == []
    for bad in (None, [png], {"figures": str(png)}, {"figures": [1]},
                {"figures": [tmp_path / "never_written.png"]}):
        with pytest.raises(ValueError, match="main"):
            figures_of(bad)


def test_run_script_passes_options_and_prints_one_line_per_figure(tmp_path, capsys):
    calls = []

    def main(out_dir=None, quick=False):
        calls.append((out_dir, quick))
        paths = [Path(out_dir) / f"task04_{k}.png" for k in "ab"]
        for path in paths:
            path.write_bytes(b"png")
        return {"figures": paths}

    run_script(main, ["--out", str(tmp_path), "--quick"])
    assert calls == [(str(tmp_path), True)]
    lines = capsys.readouterr().out.splitlines()
    assert lines == [f"wrote {tmp_path / 'task04_a.png'}", f"wrote {tmp_path / 'task04_b.png'}"]


def test_run_script_prints_the_numbers_with_their_units_after_the_figures(tmp_path, capsys):
    script = tmp_path / "exercises" / "task05_joint_pd.py"
    script.parent.mkdir()
    script.write_text(
        "from pathlib import Path\n"
        "def main(out_dir=None, quick=False):\n"
        "    path = Path(out_dir) / 'task05_a.png'\n"
        "    path.write_bytes(b'png')\n"
        "    return {'overshoot': [0.0245, 0.08], 'settling_time': 1.184, 'figures': [path]}\n")
    module = load_task(script)
    run_script(module.main, ["--out", str(tmp_path)])
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("wrote ")
    assert lines[1] == "numbers returned by main() of task05_joint_pd.py:"
    assert lines[2].split() == ["overshoot", "[0.0245,", "0.08]"]
    assert lines[3].split() == ["settling_time", "1.184", "s"]
    assert lines[4].startswith("check your answers: planar3dof check ")
    assert lines[4].endswith("task05_joint_pd.py")


def test_run_script_reports_not_implemented_as_one_line_and_status_1(capsys):
    def main(out_dir=None, quick=False):
        raise NotImplementedError("a plain message,\n  over two lines")

    with pytest.raises(SystemExit) as exit_info:
        run_script(main, [])
    assert exit_info.value.code == 1
    captured = capsys.readouterr()
    assert captured.err == "a plain message, over two lines\n"
    assert captured.out == ""


BLANK_SCRIPT = (
    "def joint_gains(inertias):\n"
    "    helper = 1\n"
    "    raise NotImplementedError(\n"
    "        \"Task 5 (Problem 2.2.1): per-joint stiffness \"\n"
    "        \"and damping\"\n"
    "    )\n"
    "def pd_law():\n"
    "    raise NotImplementedError(\"Task 5: the PD law\")\n"
    "def main(out_dir=None, quick=False):\n"
    "    pd_law() if quick else joint_gains([1.0])\n"
    "    return {'figures': []}\n"
    "if __name__ == '__main__':\n"
    "    from planar3dof.course import run_script\n"
    "    run_script(main)\n"
)


def test_an_exercise_blank_is_reported_with_its_function_and_line(tmp_path):
    script = tmp_path / "exercises" / "task05_joint_pd.py"
    script.parent.mkdir()
    script.write_text(BLANK_SCRIPT)
    env = {**os.environ, "MPLBACKEND": "Agg"}
    for options, expected in [
        ([], "Task 5: not implemented yet — fill in joint_gains() at "
             "exercises/task05_joint_pd.py:3 (Problem 2.2.1): per-joint stiffness and damping"),
        (["--quick"], "Task 5: not implemented yet — fill in pd_law() at "
                      "exercises/task05_joint_pd.py:8: the PD law"),
    ]:
        out = subprocess.run([sys.executable, str(script), *options], cwd=tmp_path, env=env,
                             capture_output=True, text=True, encoding="utf-8", timeout=60)
        assert out.returncode == 1
        assert out.stderr == expected + "\n"  # one line, no traceback
        assert out.stdout == ""


def test_run_script_names_the_innermost_place_in_the_script_file(tmp_path, capsys):
    script = tmp_path / "task05_blank.py"
    script.write_text(BLANK_SCRIPT)
    module = load_task(script)
    with pytest.raises(SystemExit) as exit_info:
        run_script(module.main, [])
    assert exit_info.value.code == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("Task 5: not implemented yet — fill in joint_gains() at ")
    assert err.endswith("task05_blank.py:3 (Problem 2.2.1): per-joint stiffness and damping\n")


def test_run_script_ignores_the_kernel_arguments_inside_jupyter(tmp_path, monkeypatch, capsys):
    calls = []

    def main(out_dir=None, quick=False):
        calls.append((out_dir, quick))
        return {"figures": []}

    kernel_argv = ["ipykernel_launcher.py", "-f", "/run/user/1000/jupyter/kernel-1a2b.json",
                   "--HistoryManager.hist_file=:memory:", "--s=1"]
    monkeypatch.setattr(sys, "argv", kernel_argv)
    monkeypatch.delitem(sys.modules, "ipykernel", raising=False)  # another test may import it
    with pytest.raises(SystemExit) as exit_info:  # a real command line: refused
        run_script(main)
    assert exit_info.value.code == 2
    assert "error:" in capsys.readouterr().err
    monkeypatch.setitem(sys.modules, "ipykernel", sys.modules["pytest"])
    run_script(main)
    monkeypatch.setattr(sys, "argv", [*kernel_argv, "--quick", "--out", str(tmp_path)])
    run_script(main)  # known options still count (e.g. %run script.py --quick)
    assert calls == [(None, False), (str(tmp_path), True)]
    with pytest.raises(SystemExit):  # an explicit argv is always checked
        run_script(main, ["--bogus"])


def test_run_script_ignores_unknown_arguments_in_ipython(monkeypatch):
    calls = []
    monkeypatch.delitem(sys.modules, "ipykernel", raising=False)
    monkeypatch.setattr(builtins, "get_ipython", lambda: None, raising=False)
    monkeypatch.setattr(sys, "argv", ["script.py", "--f=/tmp/kernel.json"])
    run_script(lambda out_dir=None, quick=False: calls.append(quick) or {"figures": []})
    assert calls == [False]


def test_a_solution_script_run_directly_writes_the_reference_figures(tmp_path):
    root = make_checkout(tmp_path, {"task01_gravity_sweep.py": "task_gravity_sweep.py"})
    env = {**os.environ, "MPLBACKEND": "Agg"}
    out = subprocess.run([sys.executable, "solutions/task01_gravity_sweep.py"],
                         cwd=root, env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines()[0] == "wrote figures/task01_gravity_sweep.png"
    assert out.stdout.splitlines()[1].startswith("numbers returned by main()")
    png = (root / "figures" / "task01_gravity_sweep.png").read_bytes()
    assert png.startswith(b"\x89PNG\r\n\x1a\n")


def test_a_quick_run_of_a_solution_script_leaves_the_reference_figures_alone(tmp_path):
    root = make_checkout(tmp_path, {"task01_gravity_sweep.py": "task_gravity_sweep.py"})
    (root / "figures").mkdir()
    reference = root / "figures" / "task01_gravity_sweep.png"
    reference.write_bytes(b"the reference figure")
    env = {**os.environ, "MPLBACKEND": "Agg"}
    out = subprocess.run([sys.executable, "solutions/task01_gravity_sweep.py", "--quick"],
                         cwd=root, env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    quick = Path("build") / "quick-figures"
    assert out.stdout.splitlines()[:2] == [
        f"--quick: short run, figures go to {quick}/ "
        "(only a full run writes the reference figures in figures/)",
        f"wrote {quick / 'task01_gravity_sweep.png'}",
    ]
    assert reference.read_bytes() == b"the reference figure"
    assert sorted(p.name for p in (root / "figures").iterdir()) == ["task01_gravity_sweep.png"]
    assert (root / quick / "task01_gravity_sweep.png").read_bytes().startswith(b"\x89PNG")
    explicit = subprocess.run([sys.executable, "solutions/task01_gravity_sweep.py", "--quick",
                               "--out", "mine"], cwd=root, env=env, capture_output=True,
                              text=True, timeout=60)  # an explicit --out still wins
    assert explicit.stdout.splitlines()[0] == f"wrote {Path('mine', 'task01_gravity_sweep.png')}"
    assert reference.read_bytes() == b"the reference figure"


def test_the_quick_figure_folder_of_the_checkout_is_git_ignored():
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    probe = (QUICK_FIGURES / "task01_x.png").as_posix()
    out = subprocess.run(["git", "check-ignore", "-q", "--no-index", probe], cwd=ROOT)
    assert out.returncode == 0, f"{probe} is not git-ignored"


def test_show_displays_the_saved_figures_when_a_display_is_there(tmp_path, monkeypatch, capsys):
    import matplotlib
    import matplotlib.pyplot as plt

    def main(out_dir=None, quick=False):
        fig, ax = plt.subplots(figsize=(2, 1))
        ax.plot([0, 1], [1, 0])
        path = Path(out_dir) / "task07_a.png"
        fig.savefig(path, dpi=50)
        plt.close(fig)  # task scripts close what they save
        return {"figures": [path]}

    shown = []

    def fake_show():
        shown.append([plt.figure(n).axes[0].images[0].get_array().shape
                      for n in plt.get_fignums()])
        plt.close("all")

    monkeypatch.setattr(matplotlib, "get_backend", lambda: "TkAgg")
    monkeypatch.setattr(plt, "show", fake_show)
    run_script(main, ["--show", "--out", str(tmp_path)])
    assert [shape[:2] for shape in shown[0]] == [(50, 100)]  # the PNG, 2 x 1 in at 50 dpi
    assert capsys.readouterr().out == f"wrote {tmp_path / 'task07_a.png'}\n"


SCRIPT_BOTTOM = ('if __name__ == "__main__":\n'
                 "    from planar3dof.course import run_script\n"
                 "    run_script(main)\n")


@pytest.mark.parametrize("folder", ["solutions", "exercises"])
def test_repository_task_scripts_follow_the_conventions(folder):
    import ast

    scripts = sorted((ROOT / folder).glob("task*.py"))
    if not scripts:
        pytest.skip(f"{folder}/ has no task scripts yet")
    headers = {t.path.name: t for t in tasks_in(ROOT / folder)}  # every header parses
    assert sorted(headers) == [s.name for s in scripts]
    if folder == "exercises":  # an exercise keeps the header of its solution
        solutions = {t.path.name: t for t in find_tasks(ROOT)}
        for name, task in headers.items():
            if name in solutions:
                assert (task.number, task.title, task.section) == (
                    solutions[name].number, solutions[name].title, solutions[name].section)
    for script in scripts:
        text = script.read_text(encoding="utf-8")
        tree = ast.parse(text)
        tail = [line for line in text.splitlines() if line.strip()][-3:]
        assert tail == SCRIPT_BOTTOM.splitlines(), f"{script.name} must end with run_script(main)"
        (main,) = [node for node in tree.body
                   if isinstance(node, ast.FunctionDef) and node.name == "main"]
        arguments = [(a.arg, ast.literal_eval(d))
                     for a, d in zip(main.args.args, main.args.defaults)]
        assert arguments == [("out_dir", None), ("quick", False)], script.name


def test_numbers_table_shows_names_values_and_units():
    from planar3dof.course.numbers import number_paths, numbers_table

    result = {
        "Kp": [181.3456, 45.9, 5.3],
        "final_error": 0.0012845,
        "success": True,
        "long": list(range(50)),
        "noise": {"observer": 0.09, "eq. 18a": 1.2},
        "cases": {"soft": {"overshoot": 0.09, "peak_torque": 59.0},
                  "stiff": {"overshoot": 0.1, "peak_torque": 436.0}},
        "figures": ["a.png"],
    }
    units = {"Kp": "N m/rad", "final_error": "rad", "success": "", "long": "",
             "noise.observer": "N m", "noise.eq. 18a": "N m", "cases.overshoot": "",
             "cases.peak_torque": "N m"}
    assert number_paths(result) == list(units)
    table = numbers_table(result, units, title="numbers:")
    lines = table.splitlines()
    assert lines[0] == "numbers:"
    assert any(line.split()[:1] == ["Kp"] and "[181.3, 45.9, 5.3]" in line
               and line.endswith("N m/rad") for line in lines)
    assert any("final_error" in line and "0.001285" in line and line.endswith("rad")
               for line in lines)
    assert any("[0, 1, ..., 49] (50 values)" in line for line in lines)
    assert any("noise.eq. 18a" in line and line.endswith("N m") for line in lines)
    header = next(line for line in lines if line.strip().startswith("cases:"))
    assert header.split()[1:] == ["soft", "stiff"]
    peak = next(line for line in lines if line.strip().startswith("peak_torque"))
    assert peak.split() == ["peak_torque", "N", "m", "59", "436"]
    assert "a.png" not in table
    with pytest.raises(ValueError, match="result must be a dict"):
        numbers_table([1, 2])


def test_run_script_reports_the_scripts_own_runtime_error_in_one_line(tmp_path, capsys):
    script = tmp_path / "task05_joint_pd.py"
    script.write_text(
        "def helper():\n"
        "    return {}['missing']\n"
        "def main(out_dir=None, quick=False):\n"
        "    if quick:\n"
        "        helper()\n"
        "    raise RuntimeError('diverged at t = 0.6 s: a joint speed\\n exceeded max_speed')\n")
    module = load_task(script)
    with pytest.raises(SystemExit) as info:
        run_script(module.main, ["--out", str(tmp_path)])
    assert info.value.code == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err
    assert err.startswith("task05_joint_pd.py: the run failed (reported at ")
    assert err.endswith(":6): diverged at t = 0.6 s: a joint speed exceeded max_speed")
    with pytest.raises(KeyError):  # any other error keeps its traceback
        run_script(module.main, ["--out", str(tmp_path), "--quick"])


def test_a_failed_simulation_from_ensure_success_is_one_line_at_the_scripts_call(tmp_path,
                                                                              capsys):
    script = tmp_path / "task05_joint_pd.py"
    script.write_text(
        "from planar3dof import Arm, simulate\n"
        "from planar3dof.control import JointPD\n"
        "def main(out_dir=None, quick=False):\n"
        "    pd = JointPD(2000.0, 200.0, [0, 0, 0])\n"
        "    r = simulate(Arm(), pd, [0.1, 0.2, 0.3], t_final=2.0, sample_rate=100.0)\n"
        "    r.ensure_success()\n")
    module = load_task(script)
    with pytest.raises(SystemExit) as info:
        run_script(module.main, ["--out", str(tmp_path)])
    assert info.value.code == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err
    assert err.startswith("task05_joint_pd.py: the run failed (reported at ")
    assert ":6): diverged at t = " in err and "sign error" in err


def test_in_a_notebook_the_figures_show_inline_and_a_blank_ends_the_cell(tmp_path, monkeypatch,
                                                                         capsys):
    import types

    shown = []
    display = types.ModuleType("IPython.display")
    display.Image = lambda filename: ("image", filename)
    display.display = shown.append
    monkeypatch.setitem(sys.modules, "IPython", types.ModuleType("IPython"))
    monkeypatch.setitem(sys.modules, "IPython.display", display)
    monkeypatch.setitem(sys.modules, "ipykernel", sys.modules["pytest"])
    monkeypatch.setattr(sys, "argv", ["ipykernel_launcher.py", "-f", "kernel.json"])
    png = tmp_path / "task05_a.png"
    png.write_bytes(b"png")
    run_script(lambda out_dir=None, quick=False: {"figures": [png]})
    assert shown == [("image", str(png))]

    def blank(out_dir=None, quick=False):
        raise NotImplementedError("Task 5: per-joint gains")

    run_script(blank)  # no SystemExit: the notebook's cell just ends, with the one line
    err = capsys.readouterr().err.strip()
    assert err.startswith("Task 5: not implemented yet") and err.count("\n") == 0
