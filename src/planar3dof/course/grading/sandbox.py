"""The process that runs a student's code: confined, and able only to compute.

The grader (:mod:`~planar3dof.course.grading.worker`) starts this process for
each task file, with :func:`start_student`, before it loads the reference
solution, so that nothing of the reference is in its memory. The process
then confines itself (:func:`confine`) and serves requests (:func:`serve`):
import the file, call one of its functions as a check does on the inputs
sent, run its ``main(quick=True)``. It replies with plain values (see
:mod:`~planar3dof.course.grading.wire`); the grader compares them with the
reference's and decides. Nothing the student's code returns, prints or
writes can make a check pass.

What the confinement refuses, each with a ``PermissionError`` that names it
(and so fails the check that ran into it with that message):

* starting processes (``os.system``, ``subprocess``, ``os.fork``, ``os.exec*``,
  ``pty``) and sending signals;
* the network (creating a socket);
* writing, renaming or deleting files outside its own scratch folder;
* reading files other than the Python installation, the packages it runs
  on and its scratch folder (so not the reference solutions, the cached
  reference numbers, the points file or any results file);
* native code (``ctypes``) and the introspection that would reach the
  guard itself (``gc.get_objects`` and the like).

It also runs with limits on CPU time, memory, file size and processes, an
environment without the grader's variables, and, where the grader runs as
root (as on Gradescope), as the unprivileged user ``nobody``.

This is defence in depth, not a security boundary: an audit hook in the same
interpreter can be got around by a determined attacker. The boundary is the
container the course runs the grader in (one per submission on Gradescope).
"""

from __future__ import annotations

import contextlib
import importlib
import json
import os
import sys
import types
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from . import wire

__all__ = ["Limits", "StudentPipes", "start_student", "preload", "stock_figures", "confine",
           "serve", "read_roots",
           "unprivileged_user", "UNPRIVILEGED_USER", "OUTPUT_LIMIT"]

#: The user the student's code runs as when the grader runs as root.
UNPRIVILEGED_USER = "nobody"
#: Bytes a student's process may print to stdout and stderr before it is stopped.
OUTPUT_LIMIT = 1_000_000


@dataclass(frozen=True)
class Limits:
    """What a student's process may use.

    Attributes
    ----------
    seconds : float
        CPU time in s (the grader also keeps to a wall-clock limit).
    memory : int
        Address space in bytes beyond what the process starts with.
    file_size : int
        Largest file it may write, in bytes.
    """

    seconds: float = 120.0
    memory: int = 2 * 2**30
    file_size: int = 64 * 2**20


# --------------------------------------------------------------------------------------
# the grader's side: start the process


@dataclass
class StudentPipes:
    """The grader's ends of a student process: ``requests`` (write), ``replies`` and
    ``output`` (read: what the student's code prints), and its pid or Popen."""

    pid: int
    requests: int
    replies: int
    output: int
    popen: object = None


def start_student(task: int, student_file: str | Path, scratch: str | Path, *,
                  limits: Limits, user: tuple[int, int] | None,
                  readable: Sequence[str], fork: bool | None = None,
                  modules: Sequence[str] = ()) -> StudentPipes:
    """Start the process that runs ``student_file`` of ``task``, confined to ``scratch``.

    Forks this (pre-imported) process where the platform can (``fork``,
    default: whether it can); otherwise starts a fresh interpreter
    (``python -m planar3dof.course.grading.sandbox``). Call it before loading
    anything the student must not see. A fresh interpreter first imports what
    :func:`preload` does, with ``modules``.
    """
    settings = {"task": int(task), "student": str(student_file), "scratch": str(scratch),
                "modules": list(modules),
                "limits": [limits.seconds, limits.memory, limits.file_size],
                "user": list(user) if user else None, "readable": list(readable)}
    if not (hasattr(os, "fork") if fork is None else fork):
        import subprocess

        popen = subprocess.Popen([sys.executable, "-m", __name__, json.dumps(settings)],
                                 stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, cwd=str(scratch))
        return StudentPipes(popen.pid, popen.stdin.fileno(), popen.stdout.fileno(),
                            popen.stderr.fileno(), popen)
    requests_r, requests_w = os.pipe()
    replies_r, replies_w = os.pipe()
    output_r, output_w = os.pipe()
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    pid = os.fork()
    if pid == 0:  # the student's process: never returns
        status = 70
        try:
            os.dup2(requests_r, 0)
            os.dup2(replies_w, 1)
            os.dup2(output_w, 2)
            for fd in (requests_r, requests_w, replies_r, replies_w, output_r, output_w):
                os.close(fd)  # the process keeps the library's open files (fonts), no others
            _run(settings)
            status = 0
        finally:
            os._exit(status)
    for fd in (requests_r, replies_w, output_w):
        os.close(fd)
    return StudentPipes(pid, requests_w, replies_r, output_r)


def read_roots() -> list[str]:
    """The folders a student's process may read: the Python installation, its
    site-packages and the packages the grader runs on (not the checkout)."""
    import site

    import matplotlib
    import numpy
    import scipy

    roots = {sys.prefix, sys.base_prefix, sys.exec_prefix, sys.base_exec_prefix,
             *site.getsitepackages(), matplotlib.get_data_path()}
    for module in (numpy, scipy, matplotlib, sys.modules["planar3dof"]):
        roots.add(str(Path(module.__file__).parent))
    return sorted({os.path.realpath(r) for r in roots if r and os.path.isdir(r)})


def unprivileged_user() -> tuple[tuple[int, int] | None, str]:
    """``((uid, gid), "")`` of :data:`UNPRIVILEGED_USER` if the grader runs as root and
    that user can read the Python installation; else ``(None, why not)``."""
    if os.name != "posix" or os.geteuid() != 0:
        return None, ""
    import pwd

    try:
        entry = pwd.getpwnam(UNPRIVILEGED_USER)
    except KeyError:
        return None, f"there is no user {UNPRIVILEGED_USER!r}"
    for root in read_roots():
        blocked = _not_world_readable(root)
        if blocked:
            return None, (f"user {UNPRIVILEGED_USER} cannot read {blocked}, where Python "
                          f"or its packages are installed")
    return (entry.pw_uid, entry.pw_gid), ""


def _not_world_readable(path: str) -> str:
    """The first folder on the way to ``path`` that others cannot enter or read, or ''."""
    current = Path(path)
    for folder in [*reversed(current.parents), current]:
        try:
            mode = folder.stat().st_mode
        except OSError:
            return str(folder)
        if not mode & 0o001 or (folder == current and not mode & 0o004):
            return str(folder)
    return ""


# --------------------------------------------------------------------------------------
# the student's side


#: The course site's builders: no task script uses them, and Sphinx alone costs about a
#: tenth of the pre-import.
_NOT_PRELOADED = frozenset({"planar3dof.course.site", "planar3dof.course.site_sphinx"})


def preload(modules: Sequence[str] = ()) -> None:
    """Import the library (but the site builders), the grader and ``modules``.

    A module whose optional dependencies are not installed is left out, as is
    one of ``modules`` that is not there. Nothing is drawn: a graded run never
    draws (:func:`_figures_not_drawn`), and the reference's runs, which do, are
    cached.
    """
    import pkgutil

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401 (pre-imported for the forked processes)

    import planar3dof

    library = [i.name for i in pkgutil.walk_packages(planar3dof.__path__, "planar3dof.")
               if not i.name.endswith("__main__") and i.name not in _NOT_PRELOADED]
    for name in [*library, *modules]:
        try:
            importlib.import_module(name)
        except ImportError:  # an optional dependency, or a module that is not here
            pass


#: The layouts ``(nrows, ncols, sharex)`` of the task scripts' figures, each with the number
#: of figures one script makes of it at most (see :func:`stock_figures`). Only a cache: a
#: layout that is not here, or one asked for more often, is built when it is asked for.
STOCKED_LAYOUTS = {(3, 1, True): 2, (2, 1, True): 2, (1, 2, False): 2, (2, 1, False): 2,
                   (1, 1, True): 1, (2, 2, False): 1, (4, 1, True): 1, (4, 2, True): 1,
                   (3, 1, False): 1, (1, 3, False): 1}

_stock: dict[tuple[int, int, bool], list] = {}  # the blank figures of stock_figures()


def stock_figures(layouts: dict[tuple[int, int, bool], int] | None = None) -> None:
    """Build blank task figures, to be handed out by the ``main()`` runs of the processes
    forked from this one (:data:`STOCKED_LAYOUTS` by default).

    Making a figure and its axes is about a tenth of a quick run; a forked
    process that takes a blank one from this stock pays only for the memory
    it changes. The grader never draws a quick run's figures, but a stocked
    figure is the same as a new one: :func:`_figures_not_drawn` hands it to
    :func:`~planar3dof.plotting.task_figure` sized, current and managed by
    pyplot, and it draws to the same pixels (``tests/test_grading_sandbox.py``).
    Worth it only in a process that forks many times: the forking pool calls it.
    """
    from matplotlib.figure import Figure

    for (nrows, ncols, sharex), count in (STOCKED_LAYOUTS if layouts is None
                                          else layouts).items():
        blanks = _stock.setdefault((nrows, ncols, sharex), [])
        for _ in range(count):
            figure = Figure(layout="constrained")
            blanks.append((figure, figure.subplots(nrows, ncols, sharex=sharex)))


def _stocked(make):
    """:func:`~planar3dof.plotting.figures._new_figure` taking from the stock, else ``make``."""
    import matplotlib.pyplot as plt

    def new_figure(nrows, ncols, figsize, sharex):
        blanks = _stock.get((nrows, ncols, sharex)) if type(sharex) is bool else None
        if not blanks:
            return make(nrows, ncols, figsize, sharex)
        figure, axes = blanks.pop()
        figure.set_size_inches(figsize)
        plt.figure(figure)  # now managed by pyplot and current, as a new figure is
        return figure, axes

    return new_figure


def _run(settings: dict) -> None:
    """In the new process: move the pipes out of the way, confine, serve."""
    requests, replies = os.dup(0), os.dup(1)
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    os.dup2(2, 1)  # what the student's code prints goes to the output pipe
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.reconfigure(line_buffering=True)
        except (AttributeError, ValueError):
            pass
    seconds, memory, file_size = settings["limits"]
    user = tuple(settings["user"]) if settings["user"] else None
    confine(settings["scratch"], limits=Limits(seconds, memory, file_size), user=user,
            readable=settings["readable"])
    serve(requests, replies, settings["task"], settings["student"], settings["scratch"])


def confine(scratch: str | Path, *, limits: Limits, user: tuple[int, int] | None,
            readable: Sequence[str]) -> None:
    """Confine this process to computing, for good (see the module's docstring).

    ``scratch`` becomes the working folder, the home and the only place it
    may write; ``readable`` are the folders it may read besides; ``user`` is
    the ``(uid, gid)`` to switch to (only as root).
    """
    scratch = os.path.realpath(str(scratch))
    os.chdir(scratch)
    sys.dont_write_bytecode = True
    os.environ.clear()  # none of the grader's variables
    os.environ.update(HOME=scratch, TMPDIR=scratch, MPLBACKEND="Agg", LANG="C.UTF-8",
                      PATH="/usr/bin:/bin", OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    import tempfile

    tempfile.tempdir = scratch
    _limit_resources(limits)
    if user is not None and os.name == "posix" and os.geteuid() == 0:
        os.setgroups([])
        os.setgid(user[1])
        os.setuid(user[0])
    _set_limit("RLIMIT_NPROC", 0)  # no new processes (not enforced for root)
    readable = [os.path.realpath(r) for r in readable]
    sys.path[:] = [p for p in sys.path if p and any(
        os.path.realpath(p) == r or os.path.realpath(p).startswith(r + os.sep) for r in readable)]
    sys.path_importer_cache.clear()  # imports look only where the process may read
    for name in [m for m in sys.modules if m.split(".")[0] in _REFUSED_IMPORTS]:
        del sys.modules[name]  # so that importing them again asks the hook
    posix_subprocess = sys.modules.get("_posixsubprocess")
    if posix_subprocess is not None:  # forks without an audit event of its own
        posix_subprocess.fork_exec = _refused_fork_exec
    sys.addaudithook(_audit_hook(scratch, readable))


def _refused_fork_exec(*args, **kwargs):
    raise PermissionError("the grader does not let a student's code start programs")


def _set_limit(name: str, soft: int, hard: int | None = None) -> None:
    try:
        import resource
    except ImportError:
        return
    which = getattr(resource, name, None)
    if which is None:
        return
    hard = soft if hard is None else hard
    try:
        current = resource.getrlimit(which)[1]
        if current != resource.RLIM_INFINITY:
            soft, hard = min(soft, current), min(hard, current)
        resource.setrlimit(which, (soft, hard))
    except (ValueError, OSError):
        pass


def _limit_resources(limits: Limits) -> None:
    import signal

    seconds = int(limits.seconds) + 2
    _set_limit("RLIMIT_CPU", seconds, seconds + 5)
    _set_limit("RLIMIT_FSIZE", int(limits.file_size))
    _set_limit("RLIMIT_CORE", 0)
    try:
        with open("/proc/self/statm", encoding="ascii") as statm:
            start = int(statm.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
        _set_limit("RLIMIT_AS", start + int(limits.memory))
    except (OSError, ValueError, AttributeError):
        pass  # no /proc (macOS): no memory limit
    if hasattr(signal, "SIGXFSZ"):  # a file too large fails the write instead of the process
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)


#: Audit events refused outright, with what they would do.
_REFUSED = types.MappingProxyType({
    "os.system": "running a shell command", "os.exec": "starting a program",
    "os.posix_spawn": "starting a program", "os.spawn": "starting a program",
    "os.fork": "starting a process", "os.forkpty": "starting a process",
    "subprocess.Popen": "starting a program", "os.startfile": "starting a program",
    "os.kill": "sending a signal to a process", "os.killpg": "sending a signal to a process",
    "signal.pthread_kill": "sending a signal",
    "socket.__new__": "opening a network connection", "socket.connect": "using the network",
    "socket.bind": "using the network", "socket.getaddrinfo": "using the network",
    "socket.gethostbyname": "using the network", "socket.sendto": "using the network",
    "ctypes.dlopen": "loading native code", "ctypes.dlsym": "loading native code",
    "ctypes.cdata": "reading memory with ctypes", "ctypes.addressof": "reading memory",
    "ctypes.call_function": "calling native code",
    "gc.get_objects": "inspecting the grader's objects",
    "gc.get_referrers": "inspecting the grader's objects",
    "gc.get_referents": "inspecting the grader's objects",
    "sys._current_frames": "inspecting the grader's frames",
    "os.symlink": "making a link", "os.link": "making a link",
    "os.chown": "changing a file's owner", "os.chflags": "changing a file's flags",
    "os.lchflags": "changing a file's flags",
    "mmap.__new__": "mapping memory from a file",
})
#: Modules that may not be imported (a way around the hook, or around the limits).
_REFUSED_IMPORTS = types.MappingProxyType({
    "ctypes": "native code", "_ctypes": "native code", "cffi": "native code",
    "_cffi_backend": "native code", "_posixsubprocess": "starting programs",
    "multiprocessing": "starting processes", "_multiprocessing": "starting processes",
    "pty": "starting programs", "socket": "the network", "_socket": "the network",
    "ssl": "the network", "_ssl": "the network"})
#: Events that change a file system path (checked: inside the scratch folder only).
_WRITES = frozenset({"os.remove", "os.rmdir", "os.mkdir", "os.rename", "os.chmod",
                     "os.truncate", "os.utime", "shutil.rmtree", "shutil.move",
                     "shutil.copyfile", "shutil.copytree", "shutil.make_archive"})
#: Events that read a folder's listing.
_LISTINGS = frozenset({"os.listdir", "os.scandir", "glob.glob", "os.chdir"})


def _audit_hook(scratch: str, readable: Sequence[str]):
    """The audit hook of the student's process (see :func:`confine`).

    Everything it uses is bound here, at creation: the student's code cannot
    reach this closure, and rebinding ``os.lstat`` or ``builtins.isinstance``
    later does not change what the hook calls.
    """
    lstat, readlink, getcwd, fspath = os.lstat, os.readlink, os.getcwd, os.fspath
    realpath = os.path.realpath
    is_instance, to_str, to_int = isinstance, str, int
    refused, refused_imports, writes, listings = _REFUSED, _REFUSED_IMPORTS, _WRITES, _LISTINGS
    write_flags = os.O_WRONLY | os.O_RDWR | os.O_APPEND | os.O_CREAT | os.O_TRUNC
    posix = os.name == "posix"
    only_scratch = (scratch,)
    may_read = (scratch, *readable)
    devices = frozenset({"/dev/null", "/dev/urandom", "/dev/random", "/dev/zero"})

    def deny(what: str):
        raise PermissionError(f"the grader does not let a student's code do this: {what}")

    def resolve(path) -> str:
        name = fspath(path)
        if is_instance(name, bytes):
            name = name.decode("utf-8", "surrogateescape")
        if not posix:
            return realpath(name)
        if not name.startswith("/"):
            name = getcwd() + "/" + name
        parts: list[str] = []
        todo = name.split("/")
        hops = 0
        while todo:
            part = todo.pop(0)
            if part in ("", "."):
                continue
            if part == "..":
                if parts:
                    parts.pop()
                continue
            candidate = "/" + "/".join(parts) + ("/" if parts else "") + part
            try:
                mode = lstat(candidate).st_mode
            except OSError:
                parts.append(part)
                continue
            if mode & 0o170000 == 0o120000:  # a symbolic link: follow it
                hops += 1
                if hops > 40:
                    deny(f"following the links of {name}")
                target = readlink(candidate)
                if target.startswith("/"):
                    parts = []
                todo = target.split("/") + todo
                continue
            parts.append(part)
        return "/" + "/".join(parts)

    def inside(path: str, roots) -> bool:
        for root in roots:
            if path == root or path.startswith(root + "/" if root != "/" else "/"):
                return True
        return False

    def is_folder(path: str) -> bool:
        try:
            return lstat(path).st_mode & 0o170000 == 0o040000
        except OSError:
            return False

    def hook(event: str, args: tuple) -> None:
        if event == "open":
            path, mode, flags = (tuple(args) + (None, None, 0))[:3]
            if path is None or is_instance(path, to_int):
                return
            where = resolve(path)
            writing = (is_instance(mode, to_str) and any(c in mode for c in "wax+")) or \
                bool(to_int(flags or 0) & write_flags)
            if writing:
                if not inside(where, only_scratch):
                    deny(f"writing {where} (only the scratch folder is writable)")
            elif where not in devices:
                if not inside(where, may_read):
                    deny(f"reading {where}")
                if is_folder(where) and not inside(where, only_scratch):
                    deny(f"opening the folder {where}")
        elif event in refused:
            deny(refused[event])
        elif event == "import":
            name = to_str(args[0]) if args else ""
            top = name.split(".")[0]
            if top in refused_imports:
                deny(f"importing {name} ({refused_imports[top]})")
        elif event in writes:
            for value in args:
                if is_instance(value, (str, bytes)) or hasattr(value, "__fspath__"):
                    where = resolve(value)
                    if not inside(where, only_scratch):
                        deny(f"{event} on {where} (only the scratch folder is writable)")
        elif event in listings:
            for value in args[:1]:
                if is_instance(value, (str, bytes)) or hasattr(value, "__fspath__"):
                    where = resolve(value)
                    if event != "os.chdir" and not inside(where, may_read):
                        deny(f"listing {where}")
        elif event == "object.__setattr__" and len(args) > 1 and args[1] == "__code__":
            deny("replacing a function's code")

    return hook


def serve(requests: int, replies: int, task: int, student_file: str,
          scratch: str | Path = ".") -> None:
    """Answer the grader's requests until it closes ``requests`` (see the module)."""
    from ..runner import load_task
    from .checks import LocalStudent, StudentRaised, _error_line
    from .registry import checks_for

    checks = {c.label: c for c in checks_for(task).functions}
    stand_in = _ReferenceStandIn(requests, replies)
    student = None

    def reply(message: dict) -> None:
        _write_all(replies, wire.frame(message))

    while True:
        message = wire.read_frame(requests)
        if message is None:
            return
        op = message.get("op")
        try:
            if op == "import":
                try:
                    module = load_task(student_file)
                except SystemExit as exc:
                    reply({"raised": ["exit", repr(exc.code)]})
                    continue
                except BaseException as exc:  # noqa: BLE001 - any failure at import
                    reply({"raised": ["error", _error_line(exc, student_file)]})
                    continue
                student = LocalStudent(module, stand_in, copy_inputs=False)  # decoded
                reply({"functions": sorted(n for n, v in vars(module).items()
                                           if callable(v) and isinstance(n, str))})
            elif op == "call":
                check = checks[message["check"]]
                args = tuple(wire.decode(message["args"], objects=True))
                stand_in.unavailable = ""
                value = student.call(check, args, tuple(message.get("reference_for", ())))
                reply({"value": _sendable(value)})
            elif op == "calls":
                reply({"value": sorted(student.calls_of(str(message["function"])))})
            elif op == "main":
                with _figures_not_drawn():
                    numbers = student.main_numbers(Path(scratch) / "figures")
                reply({"value": _sendable(numbers)})
            else:
                reply({"raised": ["error", f"the grader asked for {op!r}"]})
        except StudentRaised as raised:
            reply({"raised": [raised.kind, raised.text]})


@contextlib.contextmanager
def _figures_not_drawn():
    """``Figure.savefig`` and the GIFs of :func:`~planar3dof.animation.animate_motion`
    write nothing for the time of the block.

    The grader compares the numbers ``main()`` returns; drawing its figures
    would cost about half of a quick run. The code that builds them still
    runs, up to the drawing (the student sees them by running the script):
    an animation still moves its artists through every frame.
    :func:`~planar3dof.plotting.save_figure` also leaves out the layout it
    runs before saving, and :func:`~planar3dof.plotting.task_figure` takes
    its blank figure from :func:`stock_figures`' stock while there is one.
    """
    from matplotlib.figure import Figure

    from ... import animation
    from ...plotting import figures

    saved = (Figure.savefig, figures._laid_out_for_saving, animation._write_gif,
             figures._new_figure)
    (Figure.savefig, figures._laid_out_for_saving, animation._write_gif,
     figures._new_figure) = (_not_drawn, _not_laid_out, _gif_not_drawn,
                             _stocked(figures._new_figure))
    try:
        yield
    finally:
        (Figure.savefig, figures._laid_out_for_saving, animation._write_gif,
         figures._new_figure) = saved


def _not_drawn(self, *args, **kwargs) -> None:
    return None


def _not_laid_out(fig, dpi):
    return contextlib.nullcontext()


def _gif_not_drawn(path, ax, moving, frames, fps) -> None:
    """Step through ``frames`` (each step moves the artists); draw and write nothing."""
    for _ in frames:
        pass


def _sendable(value):
    try:
        return wire.encode(value, opaque=True)
    except RecursionError:
        return {"__opaque__": "value that contains itself"}
    except Exception:  # noqa: BLE001 - a strange value of the student's
        return {"__opaque__": type(value).__name__}


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


class _ReferenceStandIn:
    """In the student's process, the reference's functions: each call asks the grader,
    which runs the reference's function on the arguments and sends back the value.

    ``unavailable`` says why the last call could not be made (arguments or value
    that cannot travel); the check then gives no verdict on its own code.
    """

    def __init__(self, requests: int, replies: int):
        self._requests, self._replies = requests, replies
        self.unavailable = ""

    def __getattr__(self, name: str):
        if name.startswith("_"):
            raise AttributeError(name)

        def stand_in(*args, **kwargs):
            try:
                payload = wire.encode([list(args), dict(kwargs)])
            except wire.WireError as exc:
                self.unavailable = f"{name}() takes {exc}"
                raise RuntimeError(self.unavailable) from None
            _write_all(self._replies, wire.frame({"op": "callback", "function": name,
                                                  "args": payload}))
            answer = wire.read_frame(self._requests) or {}
            if "value" in answer:
                return wire.decode(answer["value"], objects=True)
            if "unavailable" in answer:
                self.unavailable = str(answer["unavailable"])
                raise RuntimeError(self.unavailable)
            raise RuntimeError(f"the reference's {name}() raised {answer.get('raised', '')}")

        stand_in.__name__ = name
        return stand_in


if __name__ == "__main__":  # a fresh interpreter, where the platform cannot fork
    _settings = json.loads(sys.argv[1])
    preload(_settings["modules"])  # before the confinement, as in the forking pool
    _run(_settings)
