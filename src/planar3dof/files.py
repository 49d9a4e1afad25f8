"""Files written whole or not at all: a temporary file in the same folder, then :func:`os.replace`.

Every file planar3dof produces (figures, animations, the exercises and their
record, the numbers tables, the grading reports) goes through this module.
The new content is written to a temporary file next to the target, named
``.<name>.<pid>.<random>.tmp``, flushed and synced to the disk
(:func:`os.fsync`), and only then put in the target's place with
:func:`os.replace`, which swaps the directory entry in one step. A reader
sees the old file or the new one, never part of one. If anything fails on the
way (a full disk, a file-size limit, an interrupt), the temporary file is
removed, the old file stays as it was, and a :class:`WriteError` names the
file and the reason in one sentence.

* :func:`atomic_write_bytes`, :func:`atomic_write_text`: one file from its content.
* :func:`atomic_write`: one file from a function that writes to a binary stream
  (a zip archive, an image from Pillow).
* :func:`atomic_savefig`: a Matplotlib figure, in the format of the file's suffix.
* :class:`FileBatch`: several files that replace their targets together, in the
  order they were staged, only once every one of them is written; the last one
  staged (a record of the others, say) is the last one replaced. Interrupts
  (SIGINT, SIGTERM) that arrive while the targets are being replaced are held
  until the last one is in place.
* :func:`remove_leftovers`: temporary files that a killed process left behind.

A new file gets the permissions of a file created the usual way (``0o666``
less the umask); a file that is replaced keeps its permission bits, unless a
``mode`` is given.
"""

from __future__ import annotations

import os
import re
import secrets
import signal
import stat
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

__all__ = ["WriteError", "FileBatch", "atomic_write", "atomic_write_bytes", "atomic_write_text",
           "atomic_savefig", "remove_leftovers"]

_LEFTOVER = re.compile(r"^\..+\.(?P<pid>\d+)\.[0-9a-f]{8}\.tmp$")
_NAME_ROOM = 200  # characters of the target's name kept in the temporary file's name


class WriteError(OSError):
    """A file could not be written; the old file (if any) is as it was.

    ``str(error)`` reads ``"could not write <path>: <reason>"``, e.g. ``could
    not write exercises/task05_joint_pd.py: [Errno 27] File too large``.

    Attributes
    ----------
    path : Path
        The file that could not be written (never the temporary file).
    reason : str
        What went wrong, e.g. ``"[Errno 28] No space left on device"``.
    replaced : tuple of Path
        For a :class:`FileBatch` whose replacing step failed part-way: the
        targets already replaced (or removed) before the failure; empty when
        nothing was changed, which is the case for every failure while the
        files are being written.
    errno : int or None
        The error number of the failure, if it had one.
    """

    def __init__(self, path: str | os.PathLike, reason: str,
                 replaced: tuple[Path, ...] | list[Path] = (), errno: int | None = None) -> None:
        self.path = Path(path)
        self.reason = str(reason)
        self.replaced = tuple(Path(p) for p in replaced)
        super().__init__(f"could not write {self.path}: {self.reason}")
        self.errno = errno
        self.filename = str(self.path)

    def __str__(self) -> str:
        return f"could not write {self.path}: {self.reason}"

    def __reduce__(self):
        return type(self), (self.path, self.reason, self.replaced, self.errno)


class FileBatch:
    """Files written to temporary files first, then put in place together.

    Each ``write*`` call writes one file completely to a temporary file in the
    target's folder; :meth:`commit` then replaces the targets (and deletes the
    files given to :meth:`remove`) in the order they were staged. If any write
    fails, every temporary file of the batch is removed, no target has been
    touched, and a :class:`WriteError` (or the interrupt) is raised. Used as a
    context manager, the batch commits when the block ends normally and
    discards everything when it ends with an exception::

        with FileBatch() as batch:
            batch.write_text(folder / "a.txt", "first")
            batch.write_text(folder / "record.json", record)  # replaced last

    While the targets are replaced, SIGINT and SIGTERM are held (in the main
    thread) and delivered once the last target is in place; a
    ``KeyboardInterrupt`` raised then says that every file was written.
    """

    def __init__(self) -> None:
        self._steps: list[tuple[Path, Path | None]] = []  # (target, temporary or None: remove)
        self._closed = False

    def __enter__(self) -> FileBatch:
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is None:
            if not self._closed:
                self.commit()
        else:
            self.discard()

    @property
    def targets(self) -> list[Path]:
        """The files staged so far (written or removed on :meth:`commit`), in order."""
        return [target for target, _ in self._steps]

    def write(self, path: str | os.PathLike, write: Callable[[IO[bytes]], Any], *,
              mode: int | None = None, parents: bool = False) -> Path:
        """Stage ``path`` with the content that ``write(stream)`` writes to a binary stream.

        Parameters
        ----------
        path : str or path-like
            The file to write.
        write : callable
            Called once with a binary file object opened on the temporary file.
        mode : int, optional
            Permission bits of the new file, e.g. ``0o644``; by default those of
            the file it replaces, or ``0o666`` less the umask for a new file.
        parents : bool, default False
            Create the missing folders of ``path`` first.

        Returns
        -------
        Path
            ``path``, as the file it will be after :meth:`commit`.

        Raises
        ------
        ValueError
            If ``path`` is not a file path, is a folder, its folder does not
            exist (without ``parents``), it is staged already, ``mode`` is not
            permission bits, or ``write`` is not callable.
        WriteError
            If the temporary file could not be written (the batch is then discarded).
        """
        self._check_open()
        if not callable(write):
            raise ValueError(f"write must be a function of a binary stream, got {write!r}")
        mode = _mode(mode)
        target = _target(path, parents)
        if target in self.targets:
            raise ValueError(f"{target} is staged twice in one batch")
        temporary = target.with_name(
            f".{target.name[:_NAME_ROOM]}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
        self._steps.append((target, temporary))  # before it exists: discard() removes it
        try:
            if parents:
                target.parent.mkdir(parents=True, exist_ok=True)
            handle = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL
                             | getattr(os, "O_BINARY", 0), 0o666)
            with os.fdopen(handle, "wb") as stream:
                write(stream)
                stream.flush()
                os.fsync(stream.fileno())
            if mode is None and target.is_file():
                mode = stat.S_IMODE(target.stat().st_mode)
            if mode is not None:
                os.chmod(temporary, mode)
        except OSError as exc:
            self.discard()
            raise WriteError(target, _reason(exc), errno=exc.errno) from exc
        except BaseException:
            self.discard()
            raise
        return target

    def write_bytes(self, path: str | os.PathLike, data: bytes, *, mode: int | None = None,
                    parents: bool = False) -> Path:
        """Stage ``path`` with the bytes ``data`` (see :meth:`write`)."""
        if not isinstance(data, (bytes, bytearray, memoryview)):
            raise ValueError(f"data must be bytes, got {type(data).__name__}")
        return self.write(path, lambda stream: stream.write(data), mode=mode, parents=parents)

    def write_text(self, path: str | os.PathLike, text: str, *, encoding: str = "utf-8",
                   mode: int | None = None, parents: bool = False) -> Path:
        """Stage ``path`` with ``text`` in ``encoding``, newlines untranslated (:meth:`write`)."""
        if not isinstance(text, str):
            raise ValueError(f"text must be a str, got {type(text).__name__}")
        try:
            data = text.encode(encoding)
        except LookupError:
            raise ValueError(f"encoding must be a text encoding, got {encoding!r}") from None
        except UnicodeEncodeError as exc:
            raise ValueError(f"text cannot be written in {encoding}: {exc}") from None
        return self.write_bytes(path, data, mode=mode, parents=parents)

    def savefig(self, fig, path: str | os.PathLike, *, parents: bool = False,
                **savefig_kwargs) -> Path:
        """Stage the Matplotlib figure ``fig`` as ``path``, in the format of its suffix.

        ``savefig_kwargs`` go to :meth:`matplotlib.figure.Figure.savefig`; the
        format is that of the suffix of ``path`` (``.png``, ``.pdf``, ``.svg``)
        unless ``format=`` is given.

        Raises
        ------
        ValueError
            If ``fig`` has no ``savefig``, or ``path`` has no suffix and no
            ``format`` is given; and as :meth:`write`.
        """
        if not callable(getattr(fig, "savefig", None)):
            raise ValueError(f"fig must be a matplotlib Figure, got {type(fig).__name__}")
        if savefig_kwargs.get("format") is None:
            suffix = _target(path, parents=True).suffix
            if not suffix[1:]:
                raise ValueError(f"path must end in the suffix of an image format such as "
                                 f"'.png', or give format=, got {path!r}")
            savefig_kwargs["format"] = suffix[1:].lower()
        return self.write(path, lambda stream: fig.savefig(stream, **savefig_kwargs),
                          parents=parents)

    def remove(self, path: str | os.PathLike) -> Path:
        """Delete the file ``path`` on :meth:`commit`, in the order of the staged files."""
        self._check_open()
        target = _target(path, parents=False)
        if target in self.targets:
            raise ValueError(f"{target} is staged twice in one batch")
        self._steps.append((target, None))
        return target

    def commit(self) -> list[Path]:
        """Replace the targets by their temporary files (and delete those to remove), in order.

        Returns
        -------
        list of Path
            The targets, in the order they were staged.

        Raises
        ------
        WriteError
            If a replacement fails (rare: the content is already on disk): it
            names the target, and its ``replaced`` lists the targets put in
            place before; the remaining temporary files are removed.
        """
        self._check_open()
        self._closed = True
        done: list[Path] = []
        with _signals_held() as held:
            for index, (target, temporary) in enumerate(self._steps):
                try:
                    if temporary is None:
                        target.unlink(missing_ok=True)
                    else:
                        os.replace(temporary, target)
                except OSError as exc:
                    _unlink(temporary for _, temporary in self._steps[index:])
                    held.clear()  # the failure is reported; a held interrupt must not hide it
                    raise WriteError(target, _reason(exc), done, exc.errno) from exc
                done.append(target)
            for folder in dict.fromkeys(target.parent for target in done):
                _sync_folder(folder)
        return done

    def discard(self) -> None:
        """Remove every temporary file of the batch; no target is touched."""
        self._closed = True
        _unlink(temporary for _, temporary in self._steps)

    def _check_open(self) -> None:
        if self._closed:
            raise ValueError("this FileBatch is committed or discarded already; start a new one")


def atomic_write(path: str | os.PathLike, write: Callable[[IO[bytes]], Any], *,
                 mode: int | None = None, parents: bool = False) -> Path:
    """Write ``path`` whole or not at all, with what ``write(stream)`` writes to a binary stream.

    Parameters and errors as :meth:`FileBatch.write`; on any failure the old
    file is left as it was and no temporary file remains.

    Returns
    -------
    Path
        The written file.

    Examples
    --------
    >>> import zipfile
    >>> def archive(stream):  # doctest: +SKIP
    ...     with zipfile.ZipFile(stream, "w") as zipped:
    ...         zipped.writestr("a.txt", "first")
    >>> atomic_write("out.zip", archive)  # doctest: +SKIP
    """
    with FileBatch() as batch:
        target = batch.write(path, write, mode=mode, parents=parents)
    return target


def atomic_write_bytes(path: str | os.PathLike, data: bytes, *, mode: int | None = None,
                       parents: bool = False) -> Path:
    """Write the bytes ``data`` to ``path`` whole or not at all (see :func:`atomic_write`)."""
    with FileBatch() as batch:
        target = batch.write_bytes(path, data, mode=mode, parents=parents)
    return target


def atomic_write_text(path: str | os.PathLike, text: str, *, encoding: str = "utf-8",
                      mode: int | None = None, parents: bool = False) -> Path:
    """Write ``text`` to ``path`` whole or not at all (see :func:`atomic_write`).

    The text is encoded with ``encoding`` and its newlines are written as they
    are (no translation to the platform's line ending).

    Raises
    ------
    ValueError
        If ``path`` is a folder or its folder does not exist (without
        ``parents``), or ``text`` is not a str.
    WriteError
        If the file could not be written; the old file is as it was.
    """
    with FileBatch() as batch:
        target = batch.write_text(path, text, encoding=encoding, mode=mode, parents=parents)
    return target


def atomic_savefig(fig, path: str | os.PathLike, *, parents: bool = False,
                   **savefig_kwargs) -> Path:
    """Save the Matplotlib figure ``fig`` as ``path`` whole or not at all.

    The format is that of the suffix of ``path`` unless ``format=`` is given;
    the other keywords go to ``fig.savefig`` (``dpi=``, ``bbox_inches=``).
    The figure is not closed.

    Raises
    ------
    ValueError
        As :meth:`FileBatch.savefig`, or for a format Matplotlib does not know.
    WriteError
        If the file could not be written; the old file is as it was.
    """
    with FileBatch() as batch:
        target = batch.savefig(fig, path, parents=parents, **savefig_kwargs)
    return target


def remove_leftovers(folder: str | os.PathLike) -> list[Path]:
    """Delete the temporary files that processes no longer running left in ``folder``.

    A process killed while it writes (``SIGKILL``, a power cut) cannot remove
    its temporary file. Such a file is recognised by its name
    (``.<name>.<pid>.<random>.tmp``) and removed if no process with that id
    runs; files of running processes are kept. Where process ids cannot be
    checked (not POSIX), nothing is removed.

    Returns
    -------
    list of Path
        The files removed, sorted.
    """
    folder = Path(folder)
    if os.name != "posix" or not folder.is_dir():
        return []
    removed = []
    for entry in sorted(folder.iterdir()):
        match = _LEFTOVER.match(entry.name)
        if match and entry.is_file() and not _running(int(match["pid"])):
            try:
                entry.unlink()
            except OSError:
                continue
            removed.append(entry)
    return removed


def _target(path, parents: bool) -> Path:
    raw = os.fspath(path) if isinstance(path, (str, os.PathLike)) else None
    if not isinstance(raw, str) or not raw or "\0" in raw:
        raise ValueError(f"path must be a file path (str or Path), got {path!r}")
    target = Path(raw).expanduser()
    if target.name in ("", ".", ".."):
        raise ValueError(f"path must name a file, got {path!r}")
    if target.is_dir():
        raise ValueError(f"{target} is a folder, expected a file name")
    if target.parent.is_dir():
        return target
    if not parents:
        raise ValueError(f"the folder {target.parent} of {target.name} does not exist")
    for above in target.parents:
        if above.exists():
            if not above.is_dir():
                raise ValueError(f"{above} is a file, so the folder {target.parent} of "
                                 f"{target.name} cannot be made")
            break
    return target


def _mode(mode) -> int | None:
    if mode is None:
        return None
    if isinstance(mode, bool) or not isinstance(mode, int) or not 0 <= mode <= 0o7777:
        raise ValueError(f"mode must be permission bits such as 0o644, got {mode!r}")
    return mode


def _reason(exc: OSError) -> str:
    """``[Errno 28] No space left on device``: without the temporary file's name."""
    if exc.errno is not None and exc.strerror:
        return f"[Errno {exc.errno}] {exc.strerror}"
    return str(exc) or type(exc).__name__


def _unlink(paths: Iterator[Path | None]) -> None:
    for path in paths:
        if path is not None:
            try:
                path.unlink(missing_ok=True)
            except OSError:
                pass


def _sync_folder(folder: Path) -> None:
    """Make the new directory entries durable (POSIX; ignored where folders cannot be synced)."""
    if os.name != "posix":
        return
    try:
        handle = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(handle)
    except OSError:
        pass
    finally:
        os.close(handle)


def _running(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # exists but belongs to someone else, or cannot be asked: keep its file
        return True
    return True


@contextmanager
def _signals_held() -> Iterator[list[int]]:
    """Hold SIGINT and SIGTERM inside the block and deliver them after it (main thread only).

    The list yielded collects the held signals; clear it to drop them. Each
    held signal is raised again after the block, to the handler it had; a
    ``KeyboardInterrupt`` that handler raises says that the files were written.
    """
    held: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield held
        return
    previous = {}
    for number in (signal.SIGINT, getattr(signal, "SIGTERM", None)):
        if number is None:
            continue
        if signal.getsignal(number) is None:  # a handler not set from Python: leave it
            continue
        try:
            previous[number] = signal.signal(number, lambda signum, frame: held.append(signum))
        except (ValueError, OSError):  # not settable here
            continue
    try:
        yield held
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
    for number in dict.fromkeys(held):
        try:
            signal.raise_signal(number)  # its handler runs here
        except KeyboardInterrupt as exc:
            if exc.args:
                raise
            raise KeyboardInterrupt("every file was written before the interrupt took effect") \
                from None
