"""Starting a sweep's results folder over (`fotsm sweep --fresh`): the files a sweep writes,
and only those, are removed, and the caller says which.

A folder holding anything a sweep does not write is refused before anything is removed;
hidden files (a lock, say) are left alone. The removal happens when the new run begins
(`remove`), not when it is prepared, so a run refused on the way (a cluster that cannot be
reached) loses nothing.
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import NoReturn

from fotsm.errors import ConfigurationError
from fotsm.studies.sweep.store import CHUNKS, JOURNAL, MANIFEST, RESULTS, SOURCE
from fotsm.studies.sweep.summary import HEATMAP, HISTOGRAM, SUMMARY, WORST

#: The files of a sweep's folder, and the patterns of those in its subfolders.
TOP_FILES = (MANIFEST, JOURNAL, SOURCE, RESULTS, SUMMARY, HISTOGRAM, HEATMAP)
INNER_FILES = {CHUNKS: ("chunk-*.parquet", ".chunk-*.part"), WORST: ("trajectory-*.toml", ".trajectory-*.part")}
TEMPORARY = ".*.part"


def sweep_files(folder: Path) -> list[Path]:
    """The files of the sweep in `folder`, to remove before it starts over; a file there that
    no sweep writes is refused, naming it."""
    found: list[Path] = []
    for entry in sorted(folder.iterdir()):
        if entry.name in INNER_FILES and entry.is_dir():
            found += _inner(entry, INNER_FILES[entry.name])
        elif entry.name in TOP_FILES or entry.match(TEMPORARY):
            found.append(entry)
        elif not entry.name.startswith("."):
            _refuse(entry)
    return found


def _inner(folder: Path, patterns: tuple[str, ...]) -> list[Path]:
    found = []
    for entry in sorted(folder.iterdir()):
        if not any(entry.match(pattern) for pattern in patterns):
            _refuse(entry)
        found.append(entry)
    return found


def _refuse(entry: Path) -> NoReturn:
    raise ConfigurationError(
        f"--fresh: {str(entry)!r} is not a file a sweep writes; remove it or give another --out (nothing was removed)"
    )


def remove(files: list[Path]) -> None:
    """Remove the sweep's `files`, then its subfolders left empty."""
    for path in files:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
    for path in {p.parent for p in files if p.parent.name in INNER_FILES}:
        with contextlib.suppress(OSError):
            path.rmdir()
