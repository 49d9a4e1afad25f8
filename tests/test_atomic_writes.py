"""Nothing the project writes is left half-written (planar3dof.files and its callers).

Writes are made to fail part-way the way a full disk does: a file-size limit
(``RLIMIT_FSIZE``) on a subprocess, so that the operating system refuses the
rest of a file after its first bytes, or a writer that writes half its data
and then raises. Each time the old files must be as they were, no temporary
file may be left, and the error must name the file.
"""

from __future__ import annotations

import errno
import io
import os
import pickle
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from checkouts import make_checkout
from planar3dof.course.cli import main
from planar3dof.course.exercises import RECORD_NAME, digest, generated_exercises, make_exercises
from planar3dof.course.numbers import NUMBERS_FILE, read_numbers, record_numbers
from planar3dof.files import (
    FileBatch,
    WriteError,
    atomic_savefig,
    atomic_write,
    atomic_write_bytes,
    atomic_write_text,
    remove_leftovers,
)
from planar3dof.plotting import save_figure, task_figure

POSIX = pytest.mark.skipif(os.name != "posix", reason="file-size limits and signals are POSIX")
ENV = {**os.environ, "MPLBACKEND": "Agg"}


def snapshot(folder: Path) -> dict[str, bytes] | None:
    """Every file below ``folder`` (hidden ones too) with its bytes; None if there is no folder."""
    if not folder.exists():
        return None
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def limited(size: int | None):
    """A ``preexec_fn`` that caps the size of every file the child writes at ``size`` bytes."""
    import resource

    def cap() -> None:
        _, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
        resource.setrlimit(resource.RLIMIT_FSIZE, (size, hard))

    return None if size is None else cap


def make_exercises_cli(root: Path, size: int | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "planar3dof", "make-exercises", "--root",
                           str(root)], cwd=root, env=ENV, capture_output=True, text=True,
                          timeout=120, preexec_fn=limited(size))


def half_then(error: BaseException):
    """A writer for :func:`atomic_write` that writes half of a long text and then fails."""
    def write(stream) -> None:
        stream.write(b"new " * 5000)
        stream.flush()
        raise error
    return write


# ------------------------------------------------------------------------ make-exercises


@POSIX
def test_make_exercises_on_a_full_disk_changes_nothing_and_a_rerun_writes_everything(tmp_path):
    root = make_checkout(tmp_path / "checkout", {"task01_gravity_sweep.py": "task_gravity_sweep.py",
                                                 "task04_failing.py": "task_failing.py",
                                                 "task26_reach.py": "task_new.py"})
    solutions, exercises = root / "solutions", root / "exercises"
    # a first run that cannot write a single exercise leaves no exercises folder behind
    failed = make_exercises_cli(root, size=200)
    assert failed.returncode == 1 and snapshot(exercises) is None
    assert failed.stderr.startswith("make-exercises: could not write exercises/task01_")
    assert make_exercises_cli(root).returncode == 0
    # two solutions change; the exercise of the second one outgrows the file-size limit
    for name, extra in (("task01_gravity_sweep.py", "# one more comment\n"),
                        ("task26_reach.py", "# padding the exercise\n" * 200)):
        (solutions / name).write_text((solutions / name).read_text() + extra)
    sizes = {name: len(text.encode()) for name, text in generated_exercises(solutions).items()}
    small = max(size for name, size in sizes.items() if name != "task26_reach.py")
    assert small < sizes["task26_reach.py"]
    before = snapshot(exercises)

    failed = make_exercises_cli(root, size=(small + sizes["task26_reach.py"]) // 2)
    assert failed.returncode == 1
    (line,) = failed.stderr.splitlines()  # one line, no traceback
    assert line.startswith("make-exercises: could not write exercises/task26_reach.py: ")
    assert f"[Errno {errno.EFBIG}]" in line and "nothing was changed" in line
    assert "Traceback" not in failed.stdout + failed.stderr
    assert snapshot(exercises) == before  # same files, same bytes, no temporary file

    rerun = make_exercises_cli(root)
    assert rerun.returncode == 0, rerun.stderr
    assert "wrote exercises/task01_gravity_sweep.py" in rerun.stdout
    assert "wrote exercises/task26_reach.py" in rerun.stdout
    assert "you edited it" not in rerun.stdout
    written = snapshot(exercises)
    record = written.pop(RECORD_NAME)
    assert written == {name: text.encode() for name, text in generated_exercises(solutions).items()}
    assert all(digest(data) in record.decode() for data in written.values())
    third = make_exercises_cli(root)
    assert third.returncode == 0 and third.stdout == "3 exercises already up to date\n"


def exercises_checkout(tmp_path: Path) -> tuple[Path, Path, Path]:
    """A checkout with two tasks whose exercises were generated, and both solutions changed."""
    root = make_checkout(tmp_path / "checkout", {"task01_gravity_sweep.py": "task_gravity_sweep.py",
                                                 "task26_reach.py": "task_new.py"})
    solutions, exercises = root / "solutions", root / "exercises"
    make_exercises(solutions, exercises)
    for script in solutions.glob("task*.py"):
        script.write_text(script.read_text() + "# changed upstream\n")
    return root, solutions, exercises


def test_an_interrupt_while_the_exercises_are_written_leaves_the_folder_as_it_was(tmp_path,
                                                                                   monkeypatch):
    root, solutions, exercises = exercises_checkout(tmp_path)
    before = snapshot(exercises)
    real_fsync, calls = os.fsync, []

    def fsync(handle):  # the second file is being written when Ctrl-C comes
        calls.append(handle)
        if len(calls) == 2:
            raise KeyboardInterrupt
        real_fsync(handle)

    monkeypatch.setattr(os, "fsync", fsync)
    with pytest.raises(KeyboardInterrupt):
        make_exercises(solutions, exercises)
    assert snapshot(exercises) == before
    calls.clear()
    assert main(["make-exercises", "--root", str(root)]) == 130
    assert snapshot(exercises) == before
    monkeypatch.undo()
    assert len(make_exercises(solutions, exercises).written) == 2


@POSIX
def test_an_interrupt_while_the_files_are_put_in_place_is_held_until_all_are(tmp_path,
                                                                             monkeypatch, capsys,
                                                                             request):
    root, solutions, exercises = exercises_checkout(tmp_path)
    real_replace = os.replace

    def replace(source, destination):  # Ctrl-C between the first and the second replacement
        if not replaced:
            signal.raise_signal(signal.SIGINT)
        replaced.append(Path(destination).name)
        real_replace(source, destination)

    replaced: list[str] = []
    # Ctrl-C as in a terminal: pytest-xdist starts its workers with SIGINT ignored
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    request.addfinalizer(lambda: signal.signal(signal.SIGINT, previous))
    handler = signal.getsignal(signal.SIGINT)
    monkeypatch.setattr(os, "replace", replace)
    assert main(["make-exercises", "--root", str(root)]) == 130
    assert capsys.readouterr().err == ("make-exercises: interrupted; every file was written "
                                       "before the interrupt took effect\n")
    assert replaced == ["task01_gravity_sweep.py", "task26_reach.py", RECORD_NAME]
    assert snapshot(exercises) == {**{n: t.encode() for n, t in
                                      generated_exercises(solutions).items()},
                                   RECORD_NAME: (exercises / RECORD_NAME).read_bytes()}
    assert signal.getsignal(signal.SIGINT) is handler
    monkeypatch.undo()
    assert len(make_exercises(solutions, exercises).unchanged) == 2


@POSIX
def test_sigterm_during_make_exercises_cleans_up_like_ctrl_c(tmp_path, monkeypatch, capsys):
    root, solutions, exercises = exercises_checkout(tmp_path)
    before = snapshot(exercises)
    handler = signal.getsignal(signal.SIGTERM)
    real_fsync = os.fsync

    def fsync(handle):
        signal.raise_signal(signal.SIGTERM)
        real_fsync(handle)

    monkeypatch.setattr(os, "fsync", fsync)
    assert main(["make-exercises", "--root", str(root)]) == 130
    assert capsys.readouterr().err == ("make-exercises: interrupted; nothing was changed (the old "
                                       "files and the record are as they were)\n")
    assert snapshot(exercises) == before
    assert signal.getsignal(signal.SIGTERM) is handler


@POSIX
def test_a_killed_runs_temporary_files_are_removed_by_the_next_run(tmp_path):
    root, solutions, exercises = exercises_checkout(tmp_path)
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    pid = int(dead.stdout)
    leftover = exercises / f".task01_gravity_sweep.py.{pid}.0123abcd.tmp"
    leftover.write_text("half an exerc")
    alive = exercises / f".task26_reach.py.{os.getpid()}.0123abcd.tmp"
    alive.write_text("being written right now")
    other = exercises / ".notes.tmp"
    other.write_text("not ours")
    assert remove_leftovers(exercises) == [leftover]
    assert alive.exists() and other.exists()
    leftover.write_text("half an exerc")
    alive.unlink()
    make_exercises(solutions, exercises)
    assert not leftover.exists() and other.exists()


# ------------------------------------------------------------------- figures and numbers


def test_a_figure_that_fails_part_way_keeps_the_old_png_and_stays_open(tmp_path):
    fig, ax = task_figure(7, "first")
    path = save_figure(fig, tmp_path, "task07.png")
    before = path.read_bytes()
    fig, ax = task_figure(7, "second")
    ax.plot([0.0, 1.0], [0.3, -0.2])
    real_savefig = fig.savefig

    def savefig(stream, **kwargs):  # half the PNG gets to the disk, then the disk is full
        png = io.BytesIO()
        real_savefig(png, **kwargs)
        stream.write(png.getvalue()[: len(png.getvalue()) // 2])
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    fig.savefig = savefig
    with pytest.raises(WriteError) as caught:
        save_figure(fig, tmp_path, "task07.png")
    assert str(caught.value) == f"could not write {path}: [Errno {errno.ENOSPC}] " \
                                f"{os.strerror(errno.ENOSPC)}"
    assert caught.value.path == path and caught.value.errno == errno.ENOSPC
    assert path.read_bytes() == before and sorted(tmp_path.iterdir()) == [path]
    assert plt.fignum_exists(fig.number)  # not lost: it can be saved elsewhere
    del fig.savefig
    assert save_figure(fig, tmp_path, "task07.png").read_bytes() != before


def test_savefig_writes_the_format_of_the_suffix(tmp_path):
    fig, ax = plt.subplots(figsize=(2, 1.5))
    ax.plot([0.0, 1.0], [1.0, 0.4])
    heads = {".png": b"\x89PNG", ".pdf": b"%PDF", ".svg": b"<?xml"}
    for suffix, head in heads.items():
        assert atomic_savefig(fig, tmp_path / f"f{suffix}").read_bytes().startswith(head)
    assert atomic_savefig(fig, tmp_path / "f.dat", format="png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(ValueError, match="suffix"):
        atomic_savefig(fig, tmp_path / "noformat")
    with pytest.raises(ValueError, match="[Ff]ormat"):
        atomic_savefig(fig, tmp_path / "f.nothing")
    plt.close(fig)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.dat", "f.pdf", "f.png", "f.svg"]


@POSIX
def test_numbers_json_on_a_full_disk_keeps_the_old_record(tmp_path):
    record = record_numbers(tmp_path, {5: {"a": 1.5}})
    assert record == tmp_path / NUMBERS_FILE
    before = record.read_bytes()
    code = textwrap.dedent(f"""\
        from planar3dof.course.numbers import record_numbers
        record_numbers({str(tmp_path)!r}, {{7: {{"samples": list(range(5000))}}}})
        """)
    done = subprocess.run([sys.executable, "-c", code], env=ENV, capture_output=True, text=True,
                          timeout=60, preexec_fn=limited(4 * len(before)))
    assert done.returncode == 1
    assert f"WriteError: could not write {record}: [Errno {errno.EFBIG}]" in done.stderr
    assert record.read_bytes() == before and sorted(tmp_path.iterdir()) == [record]
    assert read_numbers(record) == {5: {"a": 1.5}}


def test_a_gif_that_cannot_be_written_keeps_the_old_one(tmp_path, monkeypatch):
    from PIL import Image

    from planar3dof import Arm
    from planar3dof.animation import animate_motion

    t = np.linspace(0.0, 0.1, 11)
    q = np.column_stack([0.3 * t, -0.7 * t, 1.1 * t])
    path = animate_motion(Arm(), t, q, tmp_path / "arm.gif", max_frames=3)
    before = path.read_bytes()

    def save(image, stream, **kwargs):
        stream.write(b"GIF89a" + b"\0" * 100)
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(Image.Image, "save", save)
    with pytest.raises(WriteError, match=r"arm\.gif: \[Errno"):
        animate_motion(Arm(), t, 2 * q, path, max_frames=3)
    assert path.read_bytes() == before and sorted(tmp_path.iterdir()) == [path]


# ------------------------------------------------------------------------- the helper


@pytest.mark.parametrize("error", [KeyboardInterrupt(), OSError(errno.EFBIG, "File too large"),
                                   RuntimeError("the writer broke")])
def test_a_write_that_fails_or_is_interrupted_leaves_the_old_file_and_no_temporary(tmp_path,
                                                                                   error):
    target = atomic_write_text(tmp_path / "a.txt", "old\n")
    with pytest.raises(type(error)) as caught:
        atomic_write(target, half_then(error))
    if isinstance(error, OSError):
        assert isinstance(caught.value, WriteError)
        assert str(caught.value) == f"could not write {target}: [Errno 27] File too large"
        assert caught.value.__cause__ is error
    else:
        assert caught.value is error  # not a write failure: passed on as it came
    assert target.read_text() == "old\n" and sorted(tmp_path.iterdir()) == [target]


@settings(max_examples=25, deadline=None)
@given(contents=st.lists(st.binary(max_size=300), min_size=1, max_size=6),
       failing=st.integers(0, 6), data=st.data())
def test_a_batch_is_put_in_place_whole_or_not_at_all(tmp_path_factory, contents, failing, data):
    folder = tmp_path_factory.mktemp("batch")
    old = {f"f{i}.bin": data.draw(st.binary(max_size=50)) for i in range(len(contents))
           if data.draw(st.booleans())}
    for name, value in old.items():
        (folder / name).write_bytes(value)
    fails = failing < len(contents)
    try:
        with FileBatch() as batch:
            for i, value in enumerate(contents):
                if i == failing:
                    batch.write(folder / f"f{i}.bin", half_then(OSError(errno.ENOSPC, "full")))
                batch.write_bytes(folder / f"f{i}.bin", value)
    except WriteError as exc:
        assert fails and exc.path == folder / f"f{failing}.bin" and exc.replaced == ()
        assert snapshot(folder) == old
    else:
        assert not fails
        assert snapshot(folder) == {f"f{i}.bin": value for i, value in enumerate(contents)}


def test_a_replacement_that_fails_part_way_says_which_files_were_replaced(tmp_path,
                                                                          monkeypatch):
    real_replace = os.replace

    def replace(source, destination):
        if Path(destination).name == "b.txt":
            raise PermissionError(errno.EACCES, "Permission denied")
        real_replace(source, destination)

    batch = FileBatch()
    for name in "abc":
        batch.write_text(tmp_path / f"{name}.txt", name * 3)
    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(WriteError) as caught:
        batch.commit()
    assert caught.value.path == tmp_path / "b.txt"
    assert caught.value.replaced == (tmp_path / "a.txt",)
    assert snapshot(tmp_path) == {"a.txt": b"aaa"}
    with pytest.raises(ValueError, match="committed or discarded"):
        batch.write_text(tmp_path / "d.txt", "d")


def test_files_get_the_usual_permissions_and_replaced_files_keep_theirs(tmp_path):
    mask = os.umask(0)
    os.umask(mask)
    new = atomic_write_bytes(tmp_path / "new.bin", b"\x00\x01")
    if os.name == "posix":
        assert new.stat().st_mode & 0o777 == 0o666 & ~mask
        os.chmod(new, 0o750)
        atomic_write_bytes(new, b"\x02")
        assert new.stat().st_mode & 0o777 == 0o750
        assert atomic_write_bytes(new, b"\x03", mode=0o604).stat().st_mode & 0o777 == 0o604
    assert new.read_bytes() == b"\x03"
    text = atomic_write_text(tmp_path / "t.txt", "line 1\r\nline 2\n\u00e9", encoding="latin-1")
    assert text.read_bytes() == b"line 1\r\nline 2\n\xe9"  # newlines as given


def test_bad_arguments_are_refused_before_anything_is_written(tmp_path):
    (tmp_path / "file").write_text("x")
    cases = [
        (lambda: atomic_write_text(tmp_path, "x"), "is a folder"),
        (lambda: atomic_write_text(tmp_path / "nowhere" / "a.txt", "x"), "does not exist"),
        (lambda: atomic_write_text(tmp_path / "file" / "a.txt", "x", parents=True), "is a file"),
        (lambda: atomic_write_text(tmp_path / "a.txt", b"bytes"), "text must be a str"),
        (lambda: atomic_write_text(tmp_path / "a.txt", "x", encoding="nope"), "encoding"),
        (lambda: atomic_write_text(tmp_path / "a.txt", "\u20ac", encoding="ascii"), "ascii"),
        (lambda: atomic_write_bytes(tmp_path / "a.txt", "text"), "data must be bytes"),
        (lambda: atomic_write_bytes(tmp_path / "a.txt", b"x", mode=0o10000), "mode"),
        (lambda: atomic_write_bytes(tmp_path / "a.txt", b"x", mode=True), "mode"),
        (lambda: atomic_write_bytes(None, b"x"), "path must be a file path"),
        (lambda: atomic_write_bytes("", b"x"), "path must be a file path"),
        (lambda: atomic_write(tmp_path / "a.txt", b"not a function"), "write must be"),
        (lambda: atomic_savefig("not a figure", tmp_path / "a.png"), "fig must be"),
    ]
    for call, message in cases:
        with pytest.raises(ValueError, match=message):
            call()
    batch = FileBatch()
    batch.write_text(tmp_path / "a.txt", "first")
    with pytest.raises(ValueError, match="staged twice"):
        batch.remove(tmp_path / "a.txt")
    batch.discard()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]
    made = atomic_write_text(tmp_path / "new" / "deeper" / "a.txt", "x", parents=True)
    assert made.read_text() == "x"


def test_write_error_reads_as_one_sentence_and_survives_pickling():
    error = WriteError(Path("out") / "a.png", "[Errno 28] No space left on device",
                       [Path("out") / "b.png"], errno.ENOSPC)
    assert isinstance(error, OSError)
    assert str(error) == f"could not write {Path('out') / 'a.png'}: [Errno 28] No space left on " \
                         f"device"
    again = pickle.loads(pickle.dumps(error))
    assert (type(again), str(again), again.replaced, again.errno) == \
        (WriteError, str(error), (Path("out") / "b.png",), errno.ENOSPC)


def test_the_cli_reports_a_failed_write_in_one_line(tmp_path, monkeypatch, capsys):
    root = make_checkout(tmp_path / "checkout", {"task01_x.py": "task_new.py"})
    (root / "solutions" / "task01_x.py").write_text(
        (root / "solutions" / "task01_x.py").read_text().replace("Task 26", "Task 1"))

    def full(path, *args, **kwargs):
        raise WriteError(path, "[Errno 28] No space left on device", errno=errno.ENOSPC)

    monkeypatch.setattr("planar3dof.course.exercises.FileBatch.write_bytes",
                        lambda self, path, *a, **k: full(path))
    monkeypatch.chdir(root)
    assert main(["make-exercises"]) == 1
    err = capsys.readouterr().err
    assert err == ("make-exercises: could not write exercises/task01_x.py: [Errno 28] No space "
                   "left on device; nothing was changed (the old files and the record are as "
                   "they were)\n")
