"""Checks on the project itself: README and CI agree, no run-time use of private files."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def quick_start_commands() -> list[str]:
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    return [block.strip() for block in re.findall(r"```bash\n(.*?)```", section, re.S)]


def test_readme_has_exactly_two_quick_start_commands():
    commands = quick_start_commands()
    assert len(commands) == 2
    assert all("\n" not in c for c in commands)
    assert "pytest" in commands[1]


def test_ci_runs_the_readme_test_command_verbatim():
    ci_lines = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert quick_start_commands()[1] in ci_lines
    assert any("MPLBACKEND=Agg" in line for line in ci_lines)


def test_project_never_reads_the_private_shared_folder():
    pattern = re.compile(r"shared[/\\]|lab-document|ERRATA\.md")
    offenders = []
    for folder in ("src", "solutions", "exercises", "tests", "benchmarks", ".ci"):
        for path in (ROOT / folder).rglob("*"):
            if path.is_file() and path.suffix in {".py", ".sh", ""} and path.name != "README.md":
                text = path.read_text(errors="ignore")
                if path != Path(__file__) and pattern.search(text):
                    offenders.append(str(path.relative_to(ROOT)))
    assert offenders == []


def test_package_demo_runs():
    out = subprocess.run([sys.executable, "-m", "planar3dof"], capture_output=True, text=True,
                         check=True, timeout=60)
    assert "M(q)" in out.stdout


def test_ruff_is_clean():
    out = subprocess.run([sys.executable, "-m", "ruff", "check", str(ROOT)], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr


def test_readme_links_only_to_committed_figures():
    links = re.findall(r"\((figures/[^)]+)\)", (ROOT / "README.md").read_text())
    assert links, "the README gallery links the reference figures"
    missing = [link for link in links if not (ROOT / link).is_file()]
    assert missing == []


def _library_modules():
    import importlib
    import pkgutil

    import planar3dof

    names = [m.name for m in pkgutil.walk_packages(planar3dof.__path__, "planar3dof.")]
    return [importlib.import_module(name) for name in sorted(names)]


def test_the_examples_in_the_docstrings_run():
    import doctest

    import matplotlib

    matplotlib.use("Agg")
    failed, attempted = {}, 0
    for module in _library_modules():
        result = doctest.testmod(module, optionflags=doctest.ELLIPSIS, verbose=False,
                                 report=False)
        attempted += result.attempted
        if result.failed:
            failed[module.__name__] = result.failed
    assert not failed, f"docstring examples fail (run pytest --doctest-modules): {failed}"
    assert attempted >= 30  # the examples were found and run
