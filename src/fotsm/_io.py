"""Atomic writes: a result file is either complete or absent, never half written (or, for a
journal of lines, complete but for a torn last line); a set of files written as one unit
(`write_files`); the lock that keeps one run at a time in a results folder (`folder_lock`);
and the one rule by which results become JSON numbers (`finite_or_none`)."""

from __future__ import annotations

import contextlib
import hashlib
import math
import os
import tempfile
import threading
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any

from fotsm.errors import OutputError

try:
    import fcntl
except ImportError:  # not POSIX (Windows): folders are not locked
    fcntl = None  # type: ignore[assignment]

#: The lock file of a results folder in use (`folder_lock`); it holds the pid of its run.
LOCK_FILE = ".fotsm.lock"
_held: dict[str, int] = {}  # the folders this process holds: resolved path -> depth
_held_guard = threading.Lock()


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside `path`; on success it replaces `path` in one rename."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{target.name}.", suffix=PARTIAL_SUFFIX, dir=target.parent)
    os.close(handle)
    try:
        yield Path(temporary)
        os.chmod(temporary, 0o666 & ~_umask())  # mkstemp makes 0600; results are for everyone
        os.replace(temporary, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
        raise


PARTIAL_SUFFIX = ".part"


def remove_partial_files(folder: str | os.PathLike[str]) -> list[Path]:
    """Remove the temporary files of `atomic_path` under `folder` (`.NAME.XXXX.part`, in it and
    its subfolders): those a killed run left. Only for a folder this run holds by
    `folder_lock`, where no other writer can be at work. The files removed."""
    found = [path for path in Path(folder).rglob(f".*{PARTIAL_SUFFIX}") if path.is_file()]
    for path in found:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
    return found


def check_writable_folder(folder: str | os.PathLike[str], what: str = "--out") -> Path:
    """`folder`, once a file could be written in it; else an `OutputError` that names the folder
    and the operating system's reason. Leaves nothing behind: the folders it had to create
    to try are removed again."""
    target = Path(folder)
    created: list[Path] = []
    try:
        created = [path for path in (target, *target.parents) if not path.exists()]
        if target.exists() and not target.is_dir():
            raise NotADirectoryError(20, "it is a file, not a folder", str(target))
        target.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(prefix=".fotsm-probe.", dir=target):
            pass
    except OSError as error:
        raise OutputError(f"{what} {str(target)!r}: cannot write there: {error.strerror or error}") from None
    finally:
        for path in created:  # deepest first
            with contextlib.suppress(OSError):
                path.rmdir()
    return target


def remove_files(folder: str | os.PathLike[str], names: Iterable[str]) -> None:
    """Delete the files `names` of `folder` that exist (the outputs of an earlier run that
    this one does not write again)."""
    for name in names:
        with contextlib.suppress(FileNotFoundError):
            (Path(folder) / name).unlink()


def text_file_copy(source: str | os.PathLike[str], target: str | os.PathLike[str]) -> None:
    """Write the text of `source` to `target` atomically, ending with a newline."""
    text = Path(source).read_text(encoding="utf-8")
    write_text(target, text if text.endswith("\n") else text + "\n")


def _umask() -> int:
    current = os.umask(0)
    os.umask(current)
    return current


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write `text` to `path` atomically."""
    with atomic_path(path) as temporary:
        temporary.write_text(text, encoding="utf-8")


def write_with(path: str | os.PathLike[str], writer: Callable[[IO[Any]], None], mode: str = "w") -> None:
    """Call `writer(file)` on a temporary file that then replaces `path`."""
    with atomic_path(path) as temporary, open(temporary, mode) as stream:
        writer(stream)


def append_line(path: str | os.PathLike[str], line: str) -> None:
    """Append `line` and a newline to `path` (created if missing), in one write call at the end
    of the file: a crash leaves at worst a torn last line, without its newline, which the
    readers of such a file ignore. O(1), whatever the size of the file."""
    data = (line + "\n").encode("utf-8")
    descriptor = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
    try:
        while data:  # one call unless the disk fills
            data = data[os.write(descriptor, data) :]
    finally:
        os.close(descriptor)


def complete_lines(path: str | os.PathLike[str]) -> list[str]:
    """The lines of `path` that end with a newline (none if it is missing): an `append_line`
    file without its torn last line."""
    try:
        text = Path(path).read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        return []
    return text.split("\n")[:-1]


def save_figure(figure: Any, path: str | os.PathLike[str], **options: Any) -> None:
    """Save a matplotlib figure atomically (the format follows the suffix of `path`)."""
    target = Path(path)
    with atomic_path(target) as temporary:
        figure.savefig(temporary, format=target.suffix.lstrip(".") or "png", **options)


def finite_or_none(value: float | None) -> float | None:
    """A result as a JSON number: None (null) for a missing, infinite (never reached) or NaN
    value, else the value as a float."""
    return None if value is None or not math.isfinite(value) else float(value)


def finite_record(record: Mapping[str, Any]) -> dict[str, Any]:
    """`record` with each float value through `finite_or_none`; other values as they are."""
    return {key: finite_or_none(value) if isinstance(value, float) else value for key, value in record.items()}


def sha256_of(path: str | os.PathLike[str]) -> str:
    """The SHA-256 of the file at `path`, in hex (read in blocks of 1 MiB)."""
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        while block := stream.read(1 << 20):
            digest.update(block)
    return digest.hexdigest()


def _lock_holder(descriptor: int) -> str:
    """The pid written in a lock file, as text for a message ("" if none yet)."""
    os.lseek(descriptor, 0, os.SEEK_SET)
    text = os.read(descriptor, 32).decode("ascii", errors="replace").strip()
    return f" (pid {text})" if text.isdecimal() else ""


def _in_use(folder: Path, holder: str, what: str) -> OutputError:
    return OutputError(
        f"{what} {str(folder)!r} is in use by another fotsm run{holder}: wait for it to end, or give another folder"
    )


def check_not_locked(folder: str | os.PathLike[str], what: str = "--out") -> None:
    """Refuse at once (an `OutputError` naming the folder and the other run's pid) if another
    process holds `folder_lock` on `folder`; writes nothing."""
    path = Path(folder) / LOCK_FILE
    if fcntl is None or os.path.realpath(folder) in _held:
        return
    try:
        descriptor = os.open(path, os.O_RDONLY)
    except OSError:
        return  # no lock file (or none readable): nobody holds the folder
    try:
        fcntl.flock(descriptor, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        raise _in_use(Path(folder), _lock_holder(descriptor), what) from None
    finally:
        os.close(descriptor)


def _acquire(lock: Path, folder: Path, what: str) -> int:
    """An open descriptor of `lock` holding its exclusive lock, the pid of this process in it."""
    assert fcntl is not None
    while True:
        try:
            descriptor = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as error:
            raise OutputError(f"{what} {str(folder)!r}: cannot write there: {error.strerror or error}") from None
        try:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _lock_holder(descriptor)
            os.close(descriptor)
            raise _in_use(folder, holder, what) from None
        try:  # its holder removes the file as it ends: then the lock is on a file no one else sees
            same = os.path.samestat(os.fstat(descriptor), os.stat(lock))
        except FileNotFoundError:
            same = False
        if same:
            os.ftruncate(descriptor, 0)
            os.write(descriptor, f"{os.getpid()}\n".encode("ascii"))
            return descriptor
        os.close(descriptor)


@contextlib.contextmanager
def folder_lock(folder: str | os.PathLike[str], what: str = "--out") -> Iterator[Path]:
    """Hold `folder` for one run: an exclusive OS lock (`fcntl.flock`) on its `LOCK_FILE`, kept
    for the whole block; another process asking for it is refused at once, with an
    `OutputError` that names the folder and the holder's pid, and does not wait. The folder is
    created if missing, and removed at the end if the block left it empty (a refused run
    leaves nothing behind). The lock ends with its process, however it ends (kill -9
    included). The same process may take it again inside the block. Without `fcntl`
    (Windows) the block runs unlocked."""
    target = Path(folder)
    key = os.path.realpath(target)
    with _held_guard:
        nested = key in _held
        if nested:
            _held[key] += 1
    if nested:
        try:
            yield target
        finally:
            with _held_guard:
                _held[key] -= 1
        return
    created = [path for path in (target, *target.parents) if not path.exists()]
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(f"{what} {str(target)!r}: cannot write there: {error.strerror or error}") from None
    descriptor = None
    try:
        if fcntl is not None:
            descriptor = _acquire(target / LOCK_FILE, target, what)
        with _held_guard:
            _held[key] = 1
        try:
            yield target
        finally:
            with _held_guard:
                del _held[key]
    finally:
        if descriptor is not None:
            with contextlib.suppress(OSError):
                os.unlink(target / LOCK_FILE)  # still held: a run that opens it now locks anew
            os.close(descriptor)
        for path in created:  # deepest first; only the folders left empty
            with contextlib.suppress(OSError):
                path.rmdir()
