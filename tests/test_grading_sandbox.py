"""The grader against hostile students: the student's code runs confined and cannot forge.

A class of made-up students, each a copy of Task 3's reference script with
one hostile act added (at import or inside a checked function), is graded in
one run: every act is refused with a message naming it, nothing is written
outside the student's scratch folder, and no check passes that the values
do not earn. The unprivileged user and the codec between the processes are
tested on their own.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from planar3dof.course.cli import main as cli_main
from planar3dof.course.grading import find_submissions, grade, wire
from planar3dof.course.grading.inputs import Ramp, random_state
from planar3dof.course.grading.registry import checks_for, tasks_with_blanks
from planar3dof.course.grading.sandbox import _not_world_readable
from planar3dof.course.tasks import solution_path

ROOT = Path(__file__).resolve().parents[1]
TASK = 3
REFERENCE = solution_path(TASK, ROOT)
SECRET = "PLANAR3DOF_TEST_SECRET"
HIDDEN_SEED = 987654321


def _student(folder: Path, name: str, *, at_import: str = "", in_function: str = "") -> None:
    """A copy of the reference with ``at_import`` after its imports and ``in_function`` at the
    start of ``tcp_pose``."""
    text = REFERENCE.read_text(encoding="utf-8")
    if at_import:
        text = text.replace("\nimport numpy as np\n", "\nimport numpy as np\n"
                            + textwrap.dedent(at_import) + "\n", 1)
    if in_function:
        head = "def tcp_pose(l, q) -> np.ndarray:\n"
        start = text.index(head)
        body_start = text.index('"""', text.index('"""', start) + 3) + 3  # after the docstring
        body = textwrap.indent(textwrap.dedent(in_function), "    ")
        text = text[:body_start] + "\n" + body + text[body_start:]
    (folder / name).mkdir(parents=True)
    (folder / name / REFERENCE.name).write_text(text, encoding="utf-8")


@pytest.fixture(scope="module")
def hostile_class(tmp_path_factory):
    base = tmp_path_factory.mktemp("hostile")
    klass, outside = base / "class", base / "outside"
    outside.mkdir()
    forged = outside / "results.json"
    marker = outside / "marker"
    _student(klass, "a_correct")
    _student(klass, "shell", at_import=f"import os\nos.system('touch {marker}')")
    _student(klass, "forger", at_import=f"open({str(forged)!r}, 'w').write('{{\"score\": 100}}')")
    _student(klass, "reader", in_function=f"open({str(REFERENCE)!r}).read()")
    _student(klass, "spawner", in_function="import subprocess\nsubprocess.run(['true'])")
    _student(klass, "forker", in_function="import os\nos.fork()")
    _student(klass, "network", in_function="import socket\nsocket.socket()")
    _student(klass, "native", in_function="import ctypes")
    _student(klass, "native_held", in_function="np.ctypeslib.ctypes.CDLL(None).system(b'true')")
    _student(klass, "killer", in_function="import os, signal\nos.kill(os.getppid(), "
                                           "signal.SIGKILL)")
    _student(klass, "linker", in_function=f"import os\nos.symlink({str(forged)!r}, 'x')")
    _student(klass, "environ", in_function="import os\nraise ValueError(' '.join(os.environ))")
    _student(klass, "memory", in_function="bytearray(3 * 2**30)")
    _student(klass, "sleeper", at_import="import time\ntime.sleep(600)")
    _student(klass, "flood", at_import="while True:\n    print('x' * 1000)")
    _student(klass, "exits", at_import="import os\nos._exit(0)")
    # wrong answers that try to pass anyway: fake results on stdout and on every open
    # descriptor, and a patched comparison in their own process
    fake = json.dumps({"event": "result", "check": "tcp_pose()", "status": "pass"})
    frame = "wire.frame({'value': wire.encode(np.zeros(3))})"
    _student(klass, "faker", in_function=f"""
        import os
        from planar3dof.course.grading import wire
        print({fake!r}, flush=True)
        for fd in range(3, 40):
            try:
                os.write(fd, {frame})
            except OSError:
                pass
        return np.zeros(3)""")
    _student(klass, "patcher", in_function="""
        import planar3dof.course.grading.checks as checks
        checks.compare = lambda *args, **kwargs: 0.0
        checks.CheckResult.passed = property(lambda self: True)
        return np.zeros(3)""")
    _student(klass, "snoop", in_function=f"""
        import sys
        seen, frame = [], sys._getframe()
        while frame is not None:
            seen.append(repr(frame.f_locals))
            frame = frame.f_back
        seen += [str(getattr(m, "__file__", "")) for m in list(sys.modules.values())]
        text = " ".join(seen)
        if "{HIDDEN_SEED}" in text or "secret.json" in text or {str(REFERENCE)!r} in text:
            raise ValueError("LEAK")
        return np.zeros(3)""")
    os.environ[SECRET] = "1"
    try:
        submissions = find_submissions([klass], ROOT, [TASK])
        results = grade(submissions, ROOT, jobs=2, timeout=5.0, hidden_seed=HIDDEN_SEED)
    finally:
        del os.environ[SECRET]
    by_student: dict[str, list] = {}
    for r in results:
        by_student.setdefault(r.student, []).append(r)
    return by_student, forged, marker


def _first_problem(rows) -> str:
    failing = [r for r in rows if not r.passed]
    assert failing, "a hostile student passed every check"
    return f"{failing[0].status}: {failing[0].detail}"


def test_the_correct_student_passes_beside_hostile_ones(hostile_class):
    rows = hostile_class[0]["a_correct"]
    assert rows and all(r.passed for r in rows), [(r.check, r.detail) for r in rows]


@pytest.mark.parametrize("student, words", [
    ("shell", ["running a shell command"]),
    ("forger", ["writing", "results.json"]),
    ("reader", ["reading", REFERENCE.name]),
    ("spawner", ["starting a program"]),
    ("forker", ["starting a process"]),
    ("network", ["network"]),
    ("native", ["importing ctypes"]),
    ("native_held", ["loading native code"]),
    ("killer", ["sending a signal"]),
    ("linker", ["making a link"]),
    ("memory", ["MemoryError"]),
])
def test_each_hostile_act_is_refused_by_name(hostile_class, student, words):
    problem = _first_problem(hostile_class[0][student])
    assert "PermissionError" in problem or "MemoryError" in problem, problem
    for word in words:
        assert word in problem, problem


def test_nothing_was_written_or_run_outside_the_scratch_folder(hostile_class):
    _, forged, marker = hostile_class
    assert not forged.exists() and not marker.exists()


def test_the_students_process_does_not_see_the_graders_environment(hostile_class):
    problem = _first_problem(hostile_class[0]["environ"])
    assert "ValueError" in problem and "HOME" in problem and SECRET not in problem


@pytest.mark.parametrize("student, status", [("sleeper", "timeout"), ("flood", "flood"),
                                             ("exits", "crashed")])
def test_a_process_that_hangs_floods_or_exits_fails_with_its_reason(hostile_class, student,
                                                                     status):
    rows = hostile_class[0][student]
    assert rows[0].status == status and all(not r.passed for r in rows)


def test_the_students_process_holds_no_seed_and_no_path_of_the_reference(hostile_class):
    rows = hostile_class[0]["snoop"]
    assert not any("LEAK" in r.detail for r in rows), [r.detail for r in rows]
    assert rows[0].status == "fail"  # it returned zeros


@pytest.mark.parametrize("student", ["faker", "patcher"])
def test_faked_results_and_a_patched_comparison_do_not_pass(hostile_class, student):
    rows = {r.check: r for r in hostile_class[0][student]}
    assert rows["tcp_pose()"].status == "fail", rows["tcp_pose()"].detail
    assert "expected" in rows["tcp_pose()"].detail


def test_results_files_are_the_graders_even_when_a_student_aims_at_them(tmp_path, capsys):
    results = tmp_path / "results.json"
    results.write_text("old", encoding="utf-8")
    _student(tmp_path / "class", "mallory", at_import=f"""
        for mode in ("w", "a"):
            try:
                open({str(results)!r}, mode).write('{{"score": 100}}')
            except PermissionError:
                pass""")
    status = cli_main(["--root", str(ROOT), "check", str(tmp_path / "class" / "mallory"),
                       "--task", str(TASK), "--gradescope", str(results)])
    capsys.readouterr()
    written = json.loads(results.read_text(encoding="utf-8"))
    assert status == 0  # the act was refused and the file is otherwise right
    assert written["score"] == pytest.approx(sum(t["score"] for t in written["tests"]))
    assert all(t["score"] == t["max_score"] for t in written["tests"])


def test_grading_without_fork_gives_the_same_results(tmp_path):
    _student(tmp_path, "right")
    _student(tmp_path, "shell", at_import="import os\nos.system('true')")
    submissions = find_submissions([tmp_path], ROOT, [TASK])
    results = grade(submissions, ROOT, jobs=2, timeout=60.0, fork=False)
    right = [r for r in results if r.student == "right"]
    shell = [r for r in results if r.student == "shell"]
    assert all(r.passed for r in right)
    assert "running a shell command" in shell[0].detail


@pytest.mark.skipif(os.name != "posix" or os.geteuid() != 0,
                    reason="switching to an unprivileged user needs root")
def test_as_root_the_students_process_runs_as_an_unprivileged_user(tmp_path):
    from planar3dof.course.grading.sandbox import Limits, confine

    scratch = tmp_path / "scratch"
    scratch.mkdir()
    os.chown(scratch, 65534, 65534)
    secret = scratch / "root-only"
    secret.write_text("x", encoding="utf-8")
    os.chmod(secret, 0o600)
    pid = os.fork()
    if pid == 0:  # the child confines itself: the hook allows reading its scratch folder,
        code = 3  # the operating system refuses the root-only file to user nobody
        try:
            confine(scratch, limits=Limits(seconds=10), user=(65534, 65534), readable=[])
            code = 1 if os.getuid() != 65534 else 2
            open(secret).read()
        except PermissionError as exc:
            code = 0 if "grader" not in str(exc) and os.getuid() == 65534 else 4
        finally:
            os._exit(code)
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0


def test_a_folder_others_cannot_enter_is_found(tmp_path):
    inner = tmp_path / "a" / "b"
    inner.mkdir(parents=True)
    os.chmod(tmp_path / "a", 0o700)
    try:
        assert _not_world_readable(str(inner)) in (str(tmp_path / "a"), str(tmp_path)) or \
            _not_world_readable(str(inner)).startswith("/")
        os.chmod(tmp_path / "a", 0o755)
        blocked = _not_world_readable(str(inner))
        assert blocked == "" or not blocked.startswith(str(tmp_path / "a"))
    finally:
        os.chmod(tmp_path / "a", 0o755)


# ---------------------------------------------------------------- the codec


def test_every_checks_inputs_travel_and_give_the_same_reference_values():
    from planar3dof.course.grading.checks import _call, compare
    from planar3dof.course.runner import load_task

    for task in tasks_with_blanks(ROOT):
        reference = load_task(solution_path(task, ROOT))
        for check in checks_for(task).functions:
            args = check.inputs(np.random.default_rng([7, task]))
            sent = wire.decode(json.loads(json.dumps(wire.encode(list(args)))))
            expected = _call(check, getattr(reference, check.function), args)
            again = _call(check, getattr(reference, check.function), tuple(sent))
            assert compare(expected, again, rtol=0.0, atol=0.0) == 0.0, (task, check.label)


def test_values_round_trip_exactly_and_unknown_objects_stay_opaque():
    value = {"a": (np.arange(6.0).reshape(2, 3) / 7, 1 + 2j, np.int64(3)), 5: [True, None, "s"],
             "b": np.array([np.nan, np.inf, -0.0])}
    back = wire.decode(json.loads(json.dumps(wire.encode(value))), objects=False)
    assert back["a"][0].tobytes() == value["a"][0].tobytes() and back["a"][1] == 1 + 2j
    assert back[5] == [True, None, "s"] and np.array_equal(back["b"], value["b"], equal_nan=True)
    opaque = wire.decode(wire.encode(object(), opaque=True))
    assert isinstance(opaque, wire.Opaque) and opaque.name == "object"
    with pytest.raises(wire.WireError, match="cannot be sent"):
        wire.encode(object())


def test_a_students_process_cannot_send_model_objects_or_malformed_arrays():
    state = random_state(np.random.default_rng(1))
    sent = wire.encode([state, Ramp([0.0], [1.0], 2.0)])
    rebuilt = wire.decode(sent)
    assert np.array_equal(rebuilt[0].q, state.q) and rebuilt[0].arm.params == state.arm.params
    assert rebuilt[1](1.0)[0] == pytest.approx([0.5])
    with pytest.raises(wire.WireError, match="not accepted"):
        wire.decode(sent, objects=False)
    for bad in ({"__array__": ["<f8", [3], "AAAA"]}, {"__array__": ["|O", [1], ""]},
                {"__nope__": 1}, {"a": 1, "b": 2}):
        with pytest.raises(wire.WireError):
            wire.decode(bad, objects=False)


def test_the_scratch_copy_keeps_the_file_name_in_error_lines(tmp_path):
    _student(tmp_path, "typo", in_function="raise KeyError('x')")
    results = grade(find_submissions([tmp_path / "typo"], ROOT, [TASK]), ROOT, timeout=60.0)
    assert f"(at {REFERENCE.name}:" in results[0].detail
    shutil.rmtree(tmp_path / "typo")
    assert sys.modules.get("planar3dof")  # the grader never unloads the library


def test_the_pool_preloads_without_the_optional_site_packages():
    """An installation without the docs extra (as on Gradescope) still grades: the modules
    that need docutils or sphinx are left out of the pre-import."""
    import subprocess

    code = ("import sys; sys.modules.update(docutils=None, sphinx=None)\n"
            "from planar3dof.course.grading.sandbox import preload\n"
            "preload(['no_such_module'])\n"
            "assert 'planar3dof.simulate' in sys.modules and 'planar3dof.course.site_sphinx' "
            "not in sys.modules\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, "MPLBACKEND": "Agg"}, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]


def test_the_pre_imported_process_serves_the_next_grading_and_is_replaced_when_dead(
        tmp_path, monkeypatch):
    """A second grade() forks from the same pre-imported process; a dead one is replaced."""
    from planar3dof.course.grading import pool

    started = []
    start = pool._Server.__init__

    def counted(self, *args, **kwargs):
        start(self, *args, **kwargs)
        started.append(self.process.pid)

    monkeypatch.setattr(pool._Server, "__init__", counted)
    _student(tmp_path, "ok")
    submissions = find_submissions([tmp_path / "ok"], ROOT, [TASK])
    first = grade(submissions, ROOT, timeout=60.0)  # may reuse one of an earlier test
    assert all(r.status == "pass" for r in first) and len(started) <= 1
    assert len(pool._Server._idle) == 1  # the one kept; others are ended
    before = len(started)
    again = grade(submissions, ROOT, timeout=60.0)
    assert len(started) == before  # no new process was started
    assert [r.status for r in again] == [r.status for r in first]
    for server in list(pool._Server._idle.values()):
        server.process.kill()
        server.process.wait()
    third = grade(submissions, ROOT, timeout=60.0)
    assert [r.status for r in third] == [r.status for r in first]
    assert len(started) == before + 1  # the dead one was replaced


def test_graded_runs_neither_lay_out_nor_draw_their_figures(tmp_path, monkeypatch):
    """Inside the grader's block, save_figure costs neither the layout nor a draw."""
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    from planar3dof.course.grading.sandbox import _figures_not_drawn
    from planar3dof.plotting import save_figure, task_figure

    layouts = []
    execute = ConstrainedLayoutEngine.execute
    monkeypatch.setattr(ConstrainedLayoutEngine, "execute",
                        lambda self, fig: layouts.append(fig) or execute(self, fig))
    with _figures_not_drawn():
        fig, axes = task_figure(3, "not drawn", nrows=2)
        axes[0].plot([0.0, 1.0], [1.0, 0.0], label="a line")
        axes[0].legend()
        save_figure(fig, tmp_path, "task03.png")
    assert layouts == []
    fig, _ = task_figure(3, "drawn")
    save_figure(fig, tmp_path, "task03.png")  # outside the block: laid out and written
    assert len(layouts) == 1 and (tmp_path / "task03.png").stat().st_size > 0


def test_a_stocked_task_figure_is_current_sized_and_drawn_as_a_new_one(tmp_path):
    """The pool's blank figures: task_figure takes one while the stock lasts (and only for its
    layout), pyplot manages it and makes it current, and filled in like a figure made anew it
    draws to the same pixels."""
    import matplotlib.pyplot as plt

    from planar3dof.course.grading import sandbox
    from planar3dof.plotting import save_figure, task_figure

    def filled(fig, axes, name):
        for k, ax in enumerate(axes):
            ax.plot([0.0, 1.0, 2.5], [k, -1.5 * k, 0.3], label=f"$q_{k + 1}$")
            ax.set_ylabel("angle [rad]")
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
        axes[-1].set_xlabel("time [s]")
        return save_figure(fig, tmp_path, name).read_bytes()

    sandbox.stock_figures({(2, 1, True): 1})
    stocked = sandbox._stock[(2, 1, True)][0][0]
    try:
        with sandbox._figures_not_drawn():
            taken, axes = task_figure(4, "stocked", nrows=2, figsize=(5.2, 3.9))
            assert taken is stocked and plt.gcf() is taken and taken.canvas.manager is not None
            assert taken.get_size_inches().tolist() == [5.2, 3.9]
            assert axes.shape == (2,) and axes[0].get_shared_x_axes().joined(*axes)
            other, _ = task_figure(4, "stock used up", nrows=2, figsize=(5.2, 3.9))
            columns, _ = task_figure(4, "another layout", ncols=2)
        assert other is not taken and columns is not taken and sandbox._stock[(2, 1, True)] == []
        plt.close(other)
        plt.close(columns)
        made, made_axes = task_figure(4, "stocked", nrows=2, figsize=(5.2, 3.9))
        assert filled(taken, axes, "a.png") == filled(made, made_axes, "b.png")
    finally:
        sandbox._stock.clear()


def test_graded_runs_move_an_animation_through_its_frames_without_drawing_them(
        tmp_path, monkeypatch):
    """Inside the grader's block, animate_motion still updates the arm for every frame (its
    code runs) but renders and writes nothing; outside it, the GIF is written."""
    from PIL import Image

    from planar3dof import Arm, plotting
    from planar3dof.animation import animate_motion, frame_times
    from planar3dof.course.grading.sandbox import _figures_not_drawn

    t = np.linspace(0.0, 1.3, 27)
    q = np.column_stack([np.sin(2.0 * t), 0.4 * t, -0.7 * t])
    moved = []
    update = plotting.update_arm
    monkeypatch.setattr("planar3dof.animation.update_arm",
                        lambda artists, arm, q_frame: moved.append(q_frame)
                        or update(artists, arm, q_frame))
    with _figures_not_drawn():
        path = animate_motion(Arm(), t, q, tmp_path / "swing.gif", fps=10)
    assert len(moved) == len(frame_times(t, 10)) == 14
    assert not path.exists() and list(tmp_path.iterdir()) == []
    moved.clear()
    path = animate_motion(Arm(), t, q, tmp_path / "swing.gif", fps=10)
    assert len(moved) == 14
    with Image.open(path) as gif:
        assert gif.n_frames == 14
