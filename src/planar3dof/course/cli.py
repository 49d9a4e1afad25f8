"""The ``planar3dof`` command: list, run and generate the lab's task scripts.

::

    planar3dof list                        the tasks, read from the headers of solutions/
    planar3dof run 2 5 7 [--quick]         run task scripts, figures to <root>/figures
    planar3dof run all [--jobs 2]          every task, in parallel
    planar3dof make-exercises              regenerate exercises/ from solutions/
    planar3dof check [PATH ...]            grade exercise files against the solutions
    planar3dof autograder --out DIR        the Gradescope autograder zip (DIR/autograder.zip)
    planar3dof site --out DIR              the course site (HTML; --audience student|instructor)
    planar3dof demo                        the model at the start pose of Task 2

``--root DIR`` names the project checkout (default: found from the working
directory, see :func:`planar3dof.course.checkout.find_root`). The tasks are
the scripts ``solutions/taskNN_<name>.py`` (:mod:`planar3dof.course.tasks`).
A full run (without ``--quick``) also records the numbers each task returned
in ``numbers.json`` next to the figures (``<root>/figures/numbers.json``, or
in the ``--out`` folder), see :func:`planar3dof.course.numbers.record_numbers`.
Tasks run in this process (one task, or ``--jobs 1``) show on a terminal the progress of
every simulation that takes more than 2 s, one line on stderr (simulated time, elapsed
time, time left); tasks run side by side in worker processes show none, and neither does
output that is not a terminal. ``PLANAR3DOF_PROGRESS=0`` (or ``1``) in the environment
turns it off (or on, also off a terminal) for tasks run in this process.
Without a command the model printout of ``demo`` is shown. Exit status: 0 on
success, 1 if a task or the generation failed, 2 for a usage error (unknown
task, a script with a bad header, no checkout).

Every file is written whole or not at all (:mod:`planar3dof.files`). A write
that fails (a full disk, a file-size limit) is reported in one line naming the
file, e.g. ``make-exercises: could not write exercises/task05_joint_pd.py:
[Errno 27] File too large; nothing was changed (...)``, with exit status 1;
the old file is as it was. ``make-exercises`` puts its files in place only
once all of them are written, the record last, so a failed or interrupted run
(Ctrl-C or SIGTERM: exit status 130) leaves ``exercises/`` exactly as it was.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import sys
import time
import traceback
from collections.abc import Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path

from ..files import WriteError
from .checkout import QUICK_FIGURES, checkout_root, display_path
from .numbers import NUMBERS_FILE, numbers_table, record_numbers, result_numbers
from .runner import figures_of, load_task, no_progress, progress_on_terminal, use_agg
from .tasks import TaskScriptError, find_tasks, get_task

__all__ = ["main", "build_parser", "TaskOutcome", "run_task"]

_PROG = "planar3dof"


class _UsageError(Exception):
    """A mistake on the command line: reported in one line, exit status 2."""


@dataclass
class TaskOutcome:
    """What running one task script gave (picklable, sent back by worker processes).

    Attributes
    ----------
    number : int
        The task.
    ok : bool
        Whether ``main`` returned a valid result.
    seconds : float
        Wall time of importing the script and running ``main``, in s.
    figures : list of str
        Paths of the figures written.
    error : str
        One-line description of the failure (empty if ``ok``).
    details : str
        The traceback of the failure (empty if ``ok``).
    numbers : str
        The returned numbers as a table (:func:`planar3dof.course.numbers.numbers_table`).
    values : dict
        The returned numbers as JSON data, figures left out
        (:func:`planar3dof.course.numbers.result_numbers`; empty if not ``ok``).
    """

    number: int
    ok: bool
    seconds: float
    figures: list[str] = field(default_factory=list)
    error: str = ""
    details: str = ""
    numbers: str = ""
    values: dict = field(default_factory=dict)


def run_task(number: int, script: str | Path, out_dir: str | Path, quick: bool) -> TaskOutcome:
    """Import a task script and run its ``main(out_dir=out_dir, quick=quick)``.

    Never raises for a failing script: the failure is described in the outcome.
    Figures left open by the script are closed afterwards.
    """
    start = time.perf_counter()
    try:
        module = load_task(script)
        result = module.main(out_dir=out_dir, quick=quick)
        figures = [str(p) for p in figures_of(result, Path(script).name)]
        numbers = numbers_table(result, task=number)
        return TaskOutcome(number, True, time.perf_counter() - start, figures, numbers=numbers,
                           values=result_numbers(result))
    except (Exception, SystemExit) as exc:
        return TaskOutcome(number, False, time.perf_counter() - start,
                           error=_one_line(exc), details=traceback.format_exc())
    finally:
        pyplot = sys.modules.get("matplotlib.pyplot")
        if pyplot is not None:
            pyplot.close("all")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``planar3dof`` command."""
    root_help = "the planar3dof checkout (default: searched from the working directory upwards)"
    parser = argparse.ArgumentParser(
        prog=_PROG,
        description="Dynamics and control of a 3-DOF planar arm: the lab's task scripts.",
        epilog="Without a command, the model at the start pose of Task 2 is printed.")
    parser.add_argument("--root", metavar="DIR", default=None, help=root_help)
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    # --root may also follow the command; SUPPRESS keeps a value given before it.
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--root", metavar="DIR", default=argparse.SUPPRESS, help=root_help)
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")

    commands.add_parser("list", parents=[common], help="list the tasks",
                        description="List the tasks: the scripts solutions/taskNN_<name>.py, "
                                    "with the title and lab section of their headers.")

    run = commands.add_parser(
        "run", parents=[common], help="run task scripts and save their figures",
        description="Run the solution scripts of the given tasks (or of 'all'); independent "
                    "tasks run in parallel worker processes. A full run (without --quick) also "
                    f"records the numbers each task returned in {NUMBERS_FILE} in the folder of "
                    "the figures. Tasks run in this process (one task, or --jobs 1) show the "
                    "progress of their long simulations on a terminal (stderr).")
    run.add_argument("tasks", nargs="+", metavar="N",
                     help="task numbers (see 'planar3dof list'), or 'all'")
    run.add_argument("--out", metavar="DIR", default=None,
                     help="folder for the figures and numbers.json (default: <root>/figures)")
    run.add_argument("--quick", action="store_true", help="short runs (fewer cases, shorter "
                     "simulations, integrated to plotting accuracy)")
    run.add_argument("--jobs", "-j", metavar="J", type=_positive_int, default=2,
                     help="number of worker processes (default: 2)")
    run.add_argument("--verbose", "-v", action="store_true",
                     help="print the traceback of a failing task")
    run.add_argument("--brief", action="store_true",
                     help="one line per task, without the table of its numbers")

    make = commands.add_parser(
        "make-exercises", parents=[common], help="regenerate exercises/ from solutions/",
        description="Write the student version of every solutions/task*.py to exercises/ "
                    "(solution blocks replaced by NotImplementedError). Files you edited are "
                    "never overwritten: they are left alone and listed, unless --force.")
    make.add_argument("--force", action="store_true",
                      help="also replace edited exercises (a copy of each is kept as .bak)")
    check = commands.add_parser(
        "check", parents=[common], help="grade exercise files against the reference solutions",
        description="Check task files against the reference solutions: each function with a "
                    "blank on seeded random inputs, then the task's quick closed-loop run. "
                    "Each file runs in its own confined process with a time limit (no programs, "
                    "network or writes outside its scratch folder); the files are only read. Exit "
                    "status 0 only if every check passed.",
        epilog="PATH is a task file (taskNN_<name>.py), a folder of them (default: exercises/ "
               "of the checkout), or a folder of student folders (one row per student and "
               "task).")
    check.add_argument("paths", nargs="*", metavar="PATH", help="files or folders to check")
    check.add_argument("--task", "-t", dest="tasks", action="append", metavar="N",
                       help="only these tasks: 5, 1-4 or 5,7 (may be repeated)")
    check.add_argument("--json", metavar="FILE", help="also write every result to FILE as JSON")
    check.add_argument("--jobs", "-j", metavar="J", type=_positive_int, default=2,
                       help="files checked at the same time (default: 2)")
    check.add_argument("--timeout", metavar="S", type=_positive_float, default=None,
                       help="seconds each file may take (default: 120)")
    check.add_argument("--seed", metavar="N", type=int, default=0,
                       help="seed of the random inputs (default: 0, the students' seed)")
    check.add_argument("--points", metavar="FILE", default=None,
                       help="TOML file of points per task and check, and the hidden seed "
                            "(default: 10 points per task, split equally over its checks)")
    check.add_argument("--gradebook", metavar="FILE", default=None,
                       help="write a CSV gradebook: one row per student, score, max_score and "
                            "one column per task")
    check.add_argument("--gradescope", metavar="PATH", default=None,
                       help="write Gradescope results: the results.json file for one student, "
                            "a folder with one <student>.json each for a class")
    autograder = commands.add_parser(
        "autograder", parents=[common], help="write the Gradescope autograder zip",
        description="Write DIR/autograder.zip for a Gradescope programming assignment: "
                    "setup.sh installs planar3dof from the wheel in the zip, run_autograder "
                    "grades a submission with 'planar3dof check' against the reference "
                    "solutions in the zip.")
    autograder.add_argument("--out", metavar="DIR", required=True,
                            help="folder for autograder.zip (created if its parent exists)")
    autograder.add_argument("--points", metavar="FILE", default=None,
                            help="TOML file of points and the hidden seed, as for 'check "
                                 "--points' (default: 10 points per task)")
    site = commands.add_parser(
        "site", parents=[common], help="build the course site (static HTML)",
        description="Build the course site from the checkout: a page per task (its text, "
                    "figures, numbers, theory links and script, with a notebook to download), "
                    "the theory answers and the API reference. The scripts are not run: the "
                    "figures and numbers are those of the last 'planar3dof run all'. Needs the "
                    "docs extra: pip install -e \".[docs]\".")
    site.add_argument("--out", metavar="DIR", required=True,
                      help="folder of the site (open DIR/index.html)")
    site.add_argument("--audience", choices=("student", "instructor"), default="student",
                      help="student: the exercises with their blanks, no solution code "
                           "(default); instructor: the reference solutions")
    site.add_argument("--jobs", "-j", metavar="J", type=_positive_int, default=2,
                      help="Sphinx worker processes (default: 2)")
    commands.add_parser("demo", parents=[common], help="print the model at the Task 2 start pose",
                        description="Print kinematics and dynamics of the default arm at the "
                                    "start pose of Task 2.")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``planar3dof`` command with ``argv`` (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 success, 1 a task or the generation failed or a file could not be
        written, 2 usage error, 130 interrupted.
    """
    args = build_parser().parse_args(argv)
    try:
        if args.command == "list":
            return _list(args)
        if args.command == "run":
            return _run(args)
        if args.command == "make-exercises":
            return _make_exercises(args)
        if args.command == "check":
            return _check(args)
        if args.command == "autograder":
            return _autograder(args)
        if args.command == "site":
            return _site(args)
        _demo()
        if args.command is None:
            print(f"\nCommands: list, run, make-exercises, check, autograder, site, demo "
                  f"(see '{_PROG} --help').")
        return 0
    except WriteError as exc:  # a full disk, say: one line, and the old file is as it was
        print(_write_failure(args.command, exc), file=sys.stderr)
        return 1
    except (_UsageError, FileNotFoundError, TaskScriptError) as exc:
        _error(str(exc))
        return 2
    except KeyboardInterrupt:
        _error("interrupted")
        return 130
    except BrokenPipeError:  # e.g. `planar3dof list | head`: stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1


def _list(args: argparse.Namespace) -> int:
    root = checkout_root(args.root)
    tasks = find_tasks(root)
    if not tasks:
        print(f"no tasks yet: {display_path(root / 'solutions')} has no taskNN_<name>.py script")
        return 0
    width = max(len(task.title) for task in tasks)
    print(f"{'task':>4}  {'title':<{width}}  section  script")
    for task in tasks:
        print(f"{task.number:>4}  {task.title:<{width}}  {task.section:<7}  "
              f"{display_path(task.path)}")
    return 0


def _run(args: argparse.Namespace) -> int:
    root = checkout_root(args.root)
    numbers = _task_numbers(args.tasks, root)
    scripts = {n: get_task(n, root).path for n in numbers}
    if args.out:
        out_dir = Path(args.out).expanduser().resolve()
    elif args.quick:  # a short run never replaces the reference figures
        out_dir = root / QUICK_FIGURES
        print(f"--quick: short runs, figures go to {display_path(out_dir)}/ (only a full run "
              f"writes the reference figures in figures/)")
    else:
        out_dir = root / "figures"
    if out_dir.exists() and not out_dir.is_dir():
        raise _UsageError(f"--out {args.out} exists and is not a folder")
    use_agg()  # before any task script imports pyplot
    total = time.perf_counter()
    outcomes = []
    record = None
    for outcome in _outcomes(numbers, scripts, out_dir, args.quick, args.jobs):
        print(_progress_line(outcome), flush=True)
        if outcome.numbers and not args.brief:
            print(outcome.numbers, flush=True)
        if not outcome.ok and args.verbose and outcome.details:
            print(outcome.details.rstrip(), flush=True)
        if outcome.ok and not args.quick:  # after each task: an interrupted run keeps its part
            record = record_numbers(out_dir, {outcome.number: outcome.values})
        outcomes.append(outcome)
    if record is not None:
        recorded = sum(o.ok for o in outcomes)
        print(f"recorded the numbers of {recorded} task{'s' if recorded != 1 else ''} in "
              f"{display_path(record)}")
    failed = [o.number for o in outcomes if not o.ok]
    seconds = time.perf_counter() - total
    if failed:
        names = ", ".join(str(n) for n in failed)
        hint = "" if args.verbose else "; --verbose shows the tracebacks"
        print(f"{len(outcomes) - len(failed)} of {len(outcomes)} tasks ok, failed: {names} "
              f"({seconds:.1f} s{hint})")
        return 1
    print(f"{len(outcomes)} task{'s' if len(outcomes) != 1 else ''} ok ({seconds:.1f} s)")
    return 0


def _task_numbers(tokens: Sequence[str], root: Path) -> list[int]:
    """Sorted, distinct task numbers from the command line; every one has a script."""
    if [t.lower() for t in tokens] == ["all"]:
        tasks = find_tasks(root)
        if not tasks:
            raise _UsageError(f"no tasks yet: {root / 'solutions'} has no taskNN_<name>.py "
                              f"script")
        return [t.number for t in tasks]
    numbers = set()
    for token in tokens:
        if token.lower() == "all":
            raise _UsageError("'all' cannot be combined with task numbers")
        try:
            number = int(token)
        except ValueError:
            raise _UsageError(f"'{token}' is not a task number or 'all' "
                              f"(see '{_PROG} list')") from None
        numbers.add(_known_task(number, root))
    return sorted(numbers)


def _known_task(number: int, root: Path) -> int:
    """``number`` if the checkout has that task, else a usage error naming the tasks it has."""
    try:
        return get_task(number, root).number
    except TaskScriptError:
        raise
    except ValueError as exc:
        raise _UsageError(f"{exc}; see '{_PROG} list'") from None


def _outcomes(numbers: list[int], scripts: dict, out_dir: Path, quick: bool, jobs: int):
    """Outcomes in task order; with ``jobs > 1`` the tasks run in parallel processes.

    Tasks run here one after the other show the progress of their long simulations on a
    terminal (:func:`~planar3dof.course.runner.progress_on_terminal`); tasks run side by
    side in worker processes show none, so that their lines do not interleave.
    """
    if jobs == 1 or len(numbers) == 1:
        with progress_on_terminal():
            for n in numbers:
                yield run_task(n, scripts[n], out_dir, quick)
        return
    workers = min(jobs, len(numbers))
    executor = ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"),
                                   initializer=_start_worker)
    try:
        futures: list[tuple[int, Future]] = [
            (n, executor.submit(run_task, n, str(scripts[n]), str(out_dir), quick))
            for n in numbers]
        for n, future in futures:
            try:
                yield future.result()
            except BrokenProcessPool as exc:
                yield TaskOutcome(n, False, 0.0, error=f"the worker process died ({exc}); "
                                  f"try '--jobs 1' to see the error")
    finally:
        executor.shutdown(wait=True, cancel_futures=True)


def _start_worker() -> None:
    """Start a worker process of ``run``: Agg backend, no progress lines of simulations."""
    use_agg()
    no_progress()


def _progress_line(outcome: TaskOutcome) -> str:
    status = "ok" if outcome.ok else "FAILED"
    head = f"task {outcome.number:02d}  {status:<6}  {outcome.seconds:6.2f} s  "
    if not outcome.ok:
        return head + outcome.error
    if not outcome.figures:
        return head + "(no figures)"
    return head + ", ".join(display_path(Path(p)) for p in outcome.figures)


def _make_exercises(args: argparse.Namespace) -> int:
    from .exercises import make_exercises, solution_blocks

    root = checkout_root(args.root)
    solutions, exercises = root / "solutions", root / "exercises"
    unchanged = "nothing was changed (the old files and the record are as they were)"
    try:
        with _terminate_as_interrupt():
            update = make_exercises(solutions, exercises, force=args.force)
    except TaskScriptError:  # the registry's rules: reported like a usage error
        raise
    except ValueError as exc:  # a marker error: the generation failed
        _error(str(exc))
        return 1
    except WriteError as exc:  # a full disk: every file is as it was, none half-written
        print(_write_failure("make-exercises", exc, unchanged), file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:  # before the files were put in place, or just after
        print(f"make-exercises: interrupted; {exc if exc.args else unchanged}", file=sys.stderr)
        return 130
    for path in update.written:
        count = len(solution_blocks((solutions / path.name).read_text(encoding="utf-8")))
        print(f"wrote {display_path(path)}: {count} place{'s' if count != 1 else ''} to fill in")
    for path, backup in update.replaced:
        print(f"replaced {display_path(path)}; your version is kept as {display_path(backup)}")
    for path in update.removed:
        print(f"removed {display_path(path)} (its solution is gone, and it was not edited)")
    for path in update.kept + update.kept_stale:
        print(f"kept {display_path(path)}: you edited it, so it was left alone "
              f"(--force replaces it and keeps a copy)")
    if update.unchanged and not (update.written or update.replaced or update.kept):
        print(f"{len(update.unchanged)} exercises already up to date")
    if not update.exercises:
        print(f"no task scripts in {display_path(solutions)} yet: no exercises to write")
    return 0


def _write_failure(command: str | None, exc: WriteError, unchanged: str = "") -> str:
    """One line for a failed write: the command, the file, the reason, and what became of it."""
    line = f"{command or _PROG}: could not write {display_path(exc.path)}: {exc.reason}"
    if exc.replaced:
        count = len(exc.replaced)
        return (f"{line}; {count} file{'s were' if count != 1 else ' was'} already replaced "
                f"and the rest are as they were: run it again to finish")
    return f"{line}; {unchanged}" if unchanged else line


@contextlib.contextmanager
def _terminate_as_interrupt():
    """Within the block, SIGTERM raises KeyboardInterrupt, so that a run stopped by a signal
    cleans up like one stopped by Ctrl-C (in the main thread, where signals can be set)."""
    def interrupt(signum, frame):
        raise KeyboardInterrupt

    number = getattr(signal, "SIGTERM", None)
    previous = None if number is None else signal.getsignal(number)
    try:
        if previous is not None:  # None: a handler not set from Python, left alone
            signal.signal(number, interrupt)
    except (ValueError, OSError):  # not the main thread
        previous = None
    try:
        yield
    finally:
        if previous is not None:
            signal.signal(number, previous)


def _demo() -> None:
    """The model printout at the start pose of Task 2."""
    import numpy as np

    from ..arm import Arm

    arm = Arm()
    q = np.deg2rad([-60.0, -30.0, 20.0])  # start pose of Task 2
    with np.printoptions(precision=4, suppress=True):
        print(arm)
        print(f"q = {np.rad2deg(q)} deg")
        print("x = f(q) [m, m, rad]:", arm.forward_kinematics(q))
        print("J(q):\n", arm.jacobian(q))
        print("M(q) [kg m^2]:\n", arm.mass_matrix(q))
        print("g(q) [N m]:", arm.gravity(q))
        print("ddq with tau = 0 [rad/s^2]:", arm.forward_dynamics(q, np.zeros(3), np.zeros(3)))


def _one_line(exc: BaseException) -> str:
    if isinstance(exc, SystemExit):
        return f"the script exited with sys.exit({exc.code!r}) instead of returning from main"
    message = " ".join(str(exc).split())
    if isinstance(exc, NotImplementedError):
        return message or "NotImplementedError"
    return f"{type(exc).__name__}: {message}" if message else type(exc).__name__


def _error(message: str) -> None:
    print(f"{_PROG}: error: {message}", file=sys.stderr)


def _check(args: argparse.Namespace) -> int:
    from .grading import (
        DEFAULT_TIMEOUT,
        find_submissions,
        grade,
        is_registered,
        report,
        tasks_with_blanks,
    )
    from .grading.sandbox import unprivileged_user

    root = checkout_root(args.root)
    paths = args.paths or [root / "exercises"]
    tasks = _task_filter(args.tasks, root)
    try:
        submissions = find_submissions(paths, root, tasks)
    except TaskScriptError:
        raise
    except ValueError as exc:
        raise _UsageError(str(exc)) from None
    if not submissions:
        gradable = tasks_with_blanks(root)
        without = [str(t) for t in (tasks or []) if t not in gradable]
        why = (f"task {', '.join(without)} has no blanks" if without
               else "no task file matches --task")
        raise _UsageError(f"nothing to check: {why}")
    for number in sorted({s.task for s in submissions if not is_registered(s.task)}):
        module = f"section_{get_task(number, root).section.replace('.', '_')}.py"
        print(f"no checks registered for task {number}: its functions are not checked one by "
              f"one, only its closed loop (the quick run of main) against the reference's; "
              f"register checks in planar3dof/course/grading/{module}")
    students = sorted({s.student for s in submissions})
    by_student = len(students) > 1
    table = _points_table(args, root)
    gradescope_folder = _check_outputs(args, students)
    count = len(submissions)
    print(f"checking {count} task file{'s' if count != 1 else ''} "
          f"({args.jobs} at a time)...", flush=True)
    _, why = unprivileged_user()
    if why:  # as root, but the switch to an unprivileged user is not possible here
        print(f"note: the students' code runs as root, confined by the grader alone: {why}",
              file=sys.stderr)
    timeout = DEFAULT_TIMEOUT if args.timeout is None else args.timeout
    progress = _class_progress(submissions, table, args.seed) if by_student else \
        _file_progress(count)
    results = grade(submissions, root, jobs=args.jobs, timeout=timeout, seed=args.seed,
                    progress=progress if count > 1 else None, hidden_seed=table.seed,
                    hidden_cases=table.cases)
    # every worker has ended: only now are results files written
    report(results, by_student=by_student)
    _write_results(args, results, table, gradescope_folder, by_student)
    return 0 if results and all(r.passed for r in results) else 1


def _points_table(args: argparse.Namespace, root: Path):
    """The points of the checks: the defaults, or those of ``--points FILE``."""
    from .grading import tasks_with_blanks
    from .grading.points import STUDENT_SEED, load_points, points_table

    if args.points is None:
        return points_table(tasks_with_blanks(root))
    try:
        table = load_points(args.points, root)
    except ValueError as exc:
        raise _UsageError(str(exc)) from None
    if table.seed is not None and args.seed != STUDENT_SEED:
        raise _UsageError(f"--seed {args.seed} and the hidden seed of --points {args.points}: "
                          f"give one of them")
    return table


def _check_outputs(args: argparse.Namespace, students: Sequence[str]) -> bool:
    """Refuse results paths that cannot be written, before grading; whether --gradescope is a
    folder (one ``<student>.json`` each) rather than one results file."""
    for option, value in (("--json", args.json), ("--gradebook", args.gradebook)):
        if value is None:
            continue
        target = Path(value).expanduser()
        if target.is_dir():
            raise _UsageError(f"{option} {value} is a folder, expected a file name")
        if not target.parent.is_dir():
            raise _UsageError(f"{option} {value}: the folder {target.parent} does not exist")
    if args.gradescope is None:
        return False
    target = Path(args.gradescope).expanduser()
    folder = target.is_dir() or len(students) > 1
    if folder and target.exists() and not target.is_dir():
        raise _UsageError(f"--gradescope {args.gradescope} is a file, but {len(students)} "
                          f"students are graded: give a folder (one <student>.json each)")
    if not target.parent.is_dir():
        raise _UsageError(f"--gradescope {args.gradescope}: the folder {target.parent} does "
                          f"not exist")
    return folder


def _file_progress(count: int):
    done = []

    def progress(submission, results) -> None:  # one line per file, to stderr
        done.append(submission)
        passed = sum(r.passed for r in results)
        who = f"{submission.student} " if submission.student else ""
        print(f"  [{len(done)}/{count}] {who}task {submission.task:02d}: {passed} of "
              f"{len(results)} checks passed", file=sys.stderr, flush=True)

    return progress


def _class_progress(submissions, table, seed: int):
    """One line per student on stderr, as the last of the student's files is done."""
    import threading

    from .grading.points import task_scores

    left: dict[str, int] = {}
    for s in submissions:
        left[s.student] = left.get(s.student, 0) + 1
    collected: dict[str, list] = {name: [] for name in left}
    finished: list[str] = []
    lock = threading.Lock()

    def progress(submission, results) -> None:
        with lock:
            name = submission.student
            collected[name] += results
            left[name] -= 1
            if left[name]:
                return
            finished.append(name)
            rows = collected[name]
            score = sum(task_scores(rows, table, seed=seed).get(name, {}).values())
            top = sum(table.task_points(t) for t in {r.task for r in rows})
            print(f"  [{len(finished)}/{len(left)}] {name}: {score:.2f} of {top:g} points, "
                  f"{sum(r.passed for r in rows)} of {len(rows)} checks passed",
                  file=sys.stderr, flush=True)

    return progress


def _write_results(args: argparse.Namespace, results, table, gradescope_folder: bool,
                   by_student: bool) -> None:
    from ..files import atomic_write_text
    from .grading import summary
    from .grading.gradebook import class_summary, write_gradebook, write_gradescope

    if by_student or args.gradebook:
        print()
        for line in class_summary(results, table, seed=args.seed):
            print(line)
    try:
        if args.json:
            text = json.dumps(summary(results, seed=args.seed, points=table), indent=1) + "\n"
            print(f"wrote {display_path(atomic_write_text(args.json, text))}")
        if args.gradebook:
            target = write_gradebook(args.gradebook, results, table, seed=args.seed)
            print(f"wrote {display_path(target)}")
        if args.gradescope:
            written = write_gradescope(args.gradescope, results, table, seed=args.seed,
                                       folder=gradescope_folder)
            where = display_path(written[0]) if not gradescope_folder else (
                f"{len(written)} results files to {display_path(Path(args.gradescope))}")
            print(f"wrote {where}")
    except ValueError as exc:  # the folder went away while grading
        raise _UsageError(str(exc)) from None


def _out_folder(value: str) -> Path:
    """``--out``: a folder, or a new one in a folder that exists."""
    out = Path(value).expanduser()
    if out.exists() and not out.is_dir():
        raise _UsageError(f"--out {value} is a file, expected a folder")
    if not out.exists() and not out.parent.is_dir():
        raise _UsageError(f"--out {value}: the folder {out.parent} does not exist")
    return out


def _autograder(args: argparse.Namespace) -> int:
    import zipfile

    from .grading.autograder import build_autograder

    root = checkout_root(args.root)
    out = _out_folder(args.out)
    print(f"building the autograder of {display_path(root)} (pip builds the wheel)...",
          flush=True)
    try:
        target = build_autograder(root, out, points=args.points)
    except ValueError as exc:
        raise _UsageError(str(exc)) from None
    except RuntimeError as exc:
        _error(str(exc))
        return 1
    with zipfile.ZipFile(target) as archive:
        names = archive.namelist()
    size = target.stat().st_size
    wheel = next(n for n in names if n.endswith(".whl"))
    count = {folder: sum(n.startswith(f"{folder}/") for n in names)
             for folder in ("solutions", "exercises")}
    points = f"from {args.points}" if args.points else "the defaults, 10 per task"
    print(f"wrote {display_path(target)} ({size / 1e6:.1f} MB): setup.sh, run_autograder, "
          f"{wheel}, {count['solutions']} solutions, {count['exercises']} exercises, "
          f"points.toml ({points})")
    print('1. Gradescope: create a Programming Assignment; under "Configure Autograder" choose '
          '"Zip file upload" and the Ubuntu base image')
    print(f"2. upload {target.name} and let Gradescope build the image (setup.sh runs once); "
          f"test it with a solution's files")
    print("3. students upload their task files (taskNN_<name>.py, as in exercises/), in any "
          "one folder: one test per check")
    return 0


def _site(args: argparse.Namespace) -> int:
    from .site import build_site

    root = checkout_root(args.root)
    out = _out_folder(args.out)
    try:
        built = build_site(root, out, args.audience, jobs=args.jobs,
                           progress=lambda line: print(line, flush=True))
    except ModuleNotFoundError as exc:
        raise _UsageError(str(exc)) from None
    except TaskScriptError:
        raise
    except ValueError as exc:
        raise _UsageError(str(exc)) from None
    except RuntimeError as exc:
        _error(str(exc))
        return 1
    for line in built.warnings:
        print(line, file=sys.stderr)
    warned = f", {len(built.warnings)} warnings" if built.warnings else ""
    print(f"wrote {display_path(built.out / 'index.html')}: the {built.audience} edition, "
          f"{built.pages} pages ({built.seconds:.1f} s{warned})")
    return 0


def _task_filter(tokens: Sequence[str] | None, root: Path) -> list[int] | None:
    """Task numbers from ``--task`` values such as ``5``, ``1-4`` or ``5,7``.

    The numbers given (a range's two ends) must be tasks of the checkout
    ``root``; a range stands for the tasks between them that it has.
    """
    if not tokens:
        return None
    numbers: set[int] = set()
    for token in (t for value in tokens for t in value.split(",") if t.strip()):
        first, _, last = token.strip().partition("-")
        try:
            low, high = int(first), int(last or first)
        except ValueError:
            raise _UsageError(f"--task {token!r}: expected a task number (5), a range (1-4) "
                              f"or a list (5,7)") from None
        for number in (low, high):
            try:
                get_task(number, root)
            except TaskScriptError:
                raise
            except ValueError as exc:
                raise _UsageError(f"--task {token}: {exc}") from None
        if low > high:
            raise _UsageError(f"--task {token}: a range goes from the lower number up, e.g. "
                              f"{high}-{low}")
        numbers.update(t.number for t in find_tasks(root) if low <= t.number <= high)
    return sorted(numbers)


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got '{text}'") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("planar3dof")
    except PackageNotFoundError:
        return "(not installed)"
