"""Cost of grading: one student, and a class, as ``planar3dof check`` grades them.

Run from a checkout:  python benchmarks/bench_grading.py [--students 20] [--jobs 2]

Every student hands in the reference solutions of every graded task (the
most expensive case: every check runs to the end, the closed loop included).
The reference's results (its quick-run numbers and its function checks'
cases) are computed once first (the grader caches them) and not counted. Printed:

* one student, graded alone with ``--jobs 1``: wall time, and the CPU time of
  the grader and all the processes it started (``RUSAGE_CHILDREN`` counts a
  process once it has been waited for, which the grader does for each);
* a class of N students with ``--jobs J``: wall time, CPU time, and the
  bound the grader aims at, ``1.2 N t_1 / J + 5 s`` with ``t_1`` the one
  student's wall time.
"""

from __future__ import annotations

import argparse
import resource
import shutil
import tempfile
import time
from pathlib import Path

from planar3dof.course.grading import find_submissions, grade, tasks_with_blanks
from planar3dof.course.grading.pool import close_idle_servers
from planar3dof.course.tasks import solution_path

ROOT = Path(__file__).resolve().parents[1]


def _cpu() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _class(folder: Path, students: int) -> None:
    for i in range(students):
        student = folder / f"student{i + 1:03d}"
        student.mkdir(parents=True)
        for task in tasks_with_blanks(ROOT):
            shutil.copy(solution_path(task, ROOT), student)


def _timed(folder: Path, jobs: int) -> tuple[float, float, int, int]:
    """Grade as ``planar3dof check`` does, from a fresh pre-imported process, and count the
    CPU time of that process and its workers (it is waited for at the end)."""
    submissions = find_submissions([folder], ROOT)
    close_idle_servers()
    cpu, wall = _cpu(), time.perf_counter()
    results = grade(submissions, ROOT, jobs=jobs)
    close_idle_servers()
    passed = sum(r.passed for r in results)
    return time.perf_counter() - wall, _cpu() - cpu, passed, len(results)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--students", type=int, default=20)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        one, many = Path(tmp) / "one", Path(tmp) / "class"
        _class(one, 1)
        _class(many, args.students)
        warm = time.perf_counter()
        _timed(one, args.jobs)  # computes and caches the reference's results
        print(f"reference results, if not cached yet: {time.perf_counter() - warm:.1f} s wall")
        wall1, cpu1, passed, total = _timed(one, 1)
        print(f"one student, --jobs 1: {wall1:.1f} s wall, {cpu1:.1f} CPU-s "
              f"({passed} of {total} checks passed)")
        wall, cpu, passed, total = _timed(many, args.jobs)
        bound = 1.2 * args.students * wall1 / args.jobs + 5.0
        print(f"{args.students} students, --jobs {args.jobs}: {wall:.1f} s wall, {cpu:.1f} "
              f"CPU-s ({cpu / args.students:.1f} per student; {passed} of {total} checks "
              f"passed); bound 1.2 N t_1 / J + 5 s = {bound:.1f} s")


if __name__ == "__main__":
    main()
