"""The shape of the package: layers without import circles, a course wing the library never
imports, and the public import paths that users' code relies on."""

from __future__ import annotations

import ast
import functools
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

import planar3dof

PACKAGE = Path(planar3dof.__file__).resolve().parent
COURSE = "planar3dof.course"


def _modules() -> dict[str, Path]:
    found = {}
    for path in PACKAGE.rglob("*.py"):
        parts = ["planar3dof", *path.relative_to(PACKAGE).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts.pop()
        found[".".join(parts)] = path
    return found


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The package's modules that ``name`` imports, also inside functions; not those under
    ``if TYPE_CHECKING:`` (annotations only), not its own parents (a package's __init__)."""
    tree = ast.parse(path.read_text())
    skipped = {id(node) for branch in ast.walk(tree)
               if isinstance(branch, ast.If) and "TYPE_CHECKING" in ast.unparse(branch.test)
               for statement in branch.body for node in ast.walk(statement)}
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.ImportFrom):
            base = package.split(".")[: len(package.split(".")) - node.level + 1] \
                if node.level else []
            target = ".".join([*base, *([node.module] if node.module else [])])
            candidates = [f"{target}.{alias.name}" for alias in node.names] + [target]
            hit = [c for c in candidates if c in modules]
            while not hit and "." in target:  # `from pkg.mod import name`: the module
                target = target.rpartition(".")[0]
                hit = [target] if target in modules else []
            found.update(hit)
        elif isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names if alias.name in modules)
    return {m for m in found if m != name and not name.startswith(m + ".")}


@functools.cache  # read, never changed, by the tests of this file: parsed once
def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return found


def test_the_import_graph_sees_imports_inside_functions():
    """The graph is not blind: a known import inside a function is an edge."""
    graph = _graph()
    assert "planar3dof.course.tasks" in graph["planar3dof.course.cli"]
    assert "planar3dof.arm" in graph["planar3dof.simulate"]
    assert _circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_circle_in_the_package():
    assert _circles(_graph()) == []


def test_the_library_never_imports_the_course_wing():
    offenders = {name: sorted(m for m in imported if m.startswith(COURSE))
                 for name, imported in _graph().items()
                 if not name.startswith(COURSE) and name != "planar3dof.__main__"}
    assert {name: found for name, found in offenders.items() if found} == {}


def test_the_model_is_built_bottom_up():
    graph = _graph()
    for low, high in [("planar3dof.params", "planar3dof.kinematics"),
                      ("planar3dof.kinematics", "planar3dof.dynamics"),
                      ("planar3dof.dynamics", "planar3dof.arm"),
                      ("planar3dof.validation", "planar3dof.arm")]:
        assert high not in graph[low], f"{low} imports {high}, which stands above it"


@pytest.mark.parametrize("path", [
    "planar3dof.control", "planar3dof.observer", "planar3dof.collision",
    "planar3dof.disturbances", "planar3dof.ik", "planar3dof.orientation",
    "planar3dof.trajectory", "planar3dof.analysis", "planar3dof.plotting",
    "planar3dof.simulate", "planar3dof.blocks", "planar3dof.taskspace", "planar3dof.params",
    "planar3dof.arm", "planar3dof.state", "planar3dof.animation",
])
def test_public_import_paths_keep_working(path):
    module = importlib.import_module(path)
    for name in getattr(module, "__all__", ()):
        assert hasattr(module, name), f"{path}.__all__ names {name!r}, which it lacks"


def test_the_top_level_names_and_the_simulation_result_stay_where_users_find_them():
    from planar3dof.plotting import save_figure, task_figure  # noqa: F401
    from planar3dof.simulate import SimulationResult, simulate  # noqa: F401

    for name in planar3dof.__all__:
        assert hasattr(planar3dof, name), name
    assert SimulationResult is planar3dof.SimulationResult


def test_the_library_works_without_a_checkout(tmp_path):
    """From a folder outside the project: import every library module, simulate, and the
    course wing was never imported."""
    library = sorted(m for m in _modules() if not m.startswith(COURSE)
                     and m != "planar3dof.__main__")
    code = (
        "import importlib, sys\n"
        f"for name in {library!r}:\n"
        "    importlib.import_module(name)\n"
        "from planar3dof import Arm, simulate\n"
        "from planar3dof.control import gravity_compensation\n"
        "r = simulate(Arm(), gravity_compensation, [0.1, 0.2, 0.3], t_final=0.05)\n"
        "assert r.success, r.message\n"
        f"assert not [m for m in sys.modules if m.startswith({COURSE!r})]\n"
        "print('ok')\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120, env={"MPLBACKEND": "Agg", "PATH": ""})
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "ok"


def test_one_run_class_in_the_code_base():
    """``_Run`` names the simulation's run and nothing else (the grader has its own name)."""
    holders = [path.relative_to(PACKAGE).as_posix() for path in PACKAGE.rglob("*.py")
               if "class _Run:" in path.read_text() or "class _Run(" in path.read_text()]
    assert holders == ["simulate.py"]


def test_the_package_names_load_on_first_use_and_the_command_line_starts_without_scipy(
        tmp_path):
    """``import planar3dof`` and the ``planar3dof`` command import neither SciPy nor
    Matplotlib; each public name is the object of its own module, and ``simulate`` stays the
    function when the submodule of that name is imported."""
    code = (
        "import sys, importlib\n"
        "import planar3dof\n"
        "import planar3dof.course.cli\n"
        "heavy = [m for m in ('scipy', 'matplotlib') if m in sys.modules]\n"
        "assert not heavy, heavy\n"
        "import planar3dof.simulate\n"
        "from planar3dof import simulate\n"
        "assert callable(simulate) and simulate is planar3dof.simulate\n"
        "assert simulate is sys.modules['planar3dof.simulate'].simulate\n"
        "for name in planar3dof.__all__:\n"
        "    value = getattr(planar3dof, name)\n"
        "    module = sys.modules[f'planar3dof.{planar3dof._HOME[name]}']\n"
        "    assert getattr(module, name) is value, name\n"
        "assert set(planar3dof.__all__) == set(planar3dof._HOME) <= set(dir(planar3dof))\n"
        "try:\n"
        "    planar3dof.simulat\n"
        "except AttributeError as exc:\n"
        "    assert 'simulat' in str(exc)\n"
        "else:\n"
        "    raise AssertionError('no AttributeError')\n"
        "print('ok')\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120, env={"MPLBACKEND": "Agg", "PATH": ""})
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "ok"
