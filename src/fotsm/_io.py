"""Atomic writes: a result file is either complete or absent, never half written (or, for a
journal of lines, complete but for a torn last line); and the one rule by which results
become JSON numbers (`finite_or_none`)."""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any

from fotsm.errors import OutputError


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside `path`; on success it replaces `path` in one rename."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=target.parent)
    os.close(handle)
    try:
        yield Path(temporary)
        os.chmod(temporary, 0o666 & ~_umask())  # mkstemp makes 0600; results are for everyone
        os.replace(temporary, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
        raise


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


def read_json_object(path: str | os.PathLike[str]) -> dict[str, Any] | None:
    """The JSON object in the file `path`; None when the file is missing, unreadable or holds
    something else (a record of an earlier run that cannot be used is left alone)."""
    try:
        value = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return value if isinstance(value, dict) else None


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
