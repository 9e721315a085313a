"""Atomic writes: a result file is either complete or absent, never half written (or, for a
journal of lines, complete but for a torn last line); a set of files written as one unit
(`write_files`); the lock that keeps one run at a time in a results folder (`folder_lock`);
and the one rule by which results become JSON numbers (`finite_or_none`)."""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import shutil
import tempfile
import threading
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any

from fotsm._validation import path_like
from fotsm.errors import FigureWarning, OutputError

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


STAGING_PREFIX = ".fotsm-staging-"


def write_files(folder: str | os.PathLike[str], texts: Mapping[str, str]) -> tuple[list[Path], list[Path]]:
    """Write the text files `texts` ({name: text}) into `folder` as one unit: all of them into a
    staging folder inside it first, then each renamed into place, the files they replace kept
    (hard links) until every rename is done and put back if one fails; so that a failure
    leaves the files as they were (never a new header beside an old source), and a reader sees
    each file old or new, never missing. The staging folders that killed runs left in `folder`
    are removed first. Returns the paths written, and the leftovers removed (to say so)."""
    target = Path(folder)
    target.mkdir(parents=True, exist_ok=True)
    removed = remove_stale_staging(target)
    staging = Path(tempfile.mkdtemp(prefix=f"{STAGING_PREFIX}{os.getpid()}-", dir=target))
    replaced: list[tuple[Path, Path | None]] = []  # (target, its former version kept in staging)
    try:
        for name, text in texts.items():
            (staging / name).write_text(text, encoding="utf-8")
            os.chmod(staging / name, 0o666 & ~_umask())
        for name in texts:
            kept = _keep(target / name, staging / f".former.{name}")
            os.replace(staging / name, target / name)
            replaced.append((target / name, kept))
    except BaseException:
        for path, kept in reversed(replaced):  # back as it was
            with contextlib.suppress(OSError):
                if kept is None:
                    path.unlink()
                else:
                    os.replace(kept, path)
        raise
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return [target / name for name in texts], removed


def _keep(path: Path, keep: Path) -> Path | None:
    """A second name (a hard link, else a copy) for the file at `path`, if there is one."""
    if not path.is_file():
        return None
    try:
        os.link(path, keep)
    except OSError:
        shutil.copy2(path, keep)
    return keep


def remove_stale_staging(folder: Path) -> list[Path]:
    """Remove the staging folders of `write_files` in `folder` whose process has ended."""
    removed = []
    for path in folder.glob(f"{STAGING_PREFIX}*"):
        pid = path.name.removeprefix(STAGING_PREFIX).split("-", 1)[0]
        if path.is_dir() and pid.isdecimal() and not process_alive(int(pid)):
            shutil.rmtree(path, ignore_errors=True)
            removed.append(path)
    return removed


def process_alive(pid: int) -> bool:
    """Whether a process of this id runs on this machine."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's
        return True
    return True


def check_writable_folder(folder: str | os.PathLike[str], what: str = "--out") -> Path:
    """`folder`, once a file could be written in it; else an `OutputError` that names the folder
    and the operating system's reason. Leaves nothing behind: the folders it had to create
    to try are removed again."""
    target = Path(path_like(what, folder))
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


def read_json_object(path: str | os.PathLike[str]) -> dict[str, Any] | None:
    """The JSON object in the file `path`; None when the file is missing, unreadable or holds
    something else (a record of an earlier run that cannot be used is left alone)."""
    try:
        value = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return value if isinstance(value, dict) else None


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


def draw_figure(build: Callable[[], Any], path: str | os.PathLike[str], **options: Any) -> bool:
    """Build a matplotlib figure by `build()` and save it atomically at `path`; whether it was
    drawn. A figure never decides whether data is saved: if matplotlib cannot draw it (values
    its tickers or layout refuse), a `FigureWarning` says so and nothing is written; an
    `OSError` (the folder cannot be written) is raised as for any other file."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # numpy's overflow inside matplotlib: said below if it fails
            save_figure(build(), path, **options)
    except OSError:
        raise
    except Exception as error:  # matplotlib's refusals have no common class
        reason = " ".join(f"{type(error).__name__}: {error}".split())
        warnings.warn(
            f"{Path(path).name} was not drawn ({reason[:200]}); the data files are written", FigureWarning, stacklevel=2
        )
        return False
    return True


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
