"""A sweep's results on disk, written so that a sweep can stop anywhere and resume.

    OUT/manifest.json       the sweep's fingerprint, its size, the chunks done
    OUT/experiment.toml     the experiment file swept (a copy)
    OUT/chunks/chunk-N.csv  the rows of chunk N, one per trajectory
    OUT/results.csv         every row, in trajectory order, once all chunks are done

Each chunk file is written atomically and only then recorded in the manifest (atomically
too), so a chunk is either done and complete on disk or will be run again: a killed run
loses at most the chunks in flight and never leaves a half row. A chunk's file is named by
its number and its rows are the same whoever runs it, so a chunk run twice (a rerun task, a
resumed sweep) replaces its file with the same rows: none is duplicated.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from fotsm import _io
from fotsm.errors import ConfigurationError
from fotsm.kernels.status import Status
from fotsm.metrics.report import NOT_REACHED_TEXT
from fotsm.simulation.batch import BAND, CHATTERING, MAX_U, STATUS, T_CONV, T_END
from fotsm.studies.sweep.study import ChunkResult, Study

MANIFEST = "manifest.json"
RESULTS = "results.csv"
SOURCE = "experiment.toml"
CHUNKS = "chunks"
FORMAT = "fotsm-sweep/1"
METRIC_COLUMNS = ("t_conv", "residual_band", "chattering", "max_abs_u", "converged", "diverged", "outcome", "t_end")
TEXT_COLUMNS = ("converged", "diverged", "outcome")


def header(study: Study) -> tuple[str, ...]:
    """The columns of the results: trajectory, its parameters, its metrics."""
    return ("trajectory", *study.columns, *METRIC_COLUMNS)


def _number(value: float) -> str:
    return repr(float(value))  # the shortest text that reads back to the same float


def _time(value: float) -> str:
    """A time, or "not reached" (as every table shows it; `read_results` reads it back as inf)."""
    return NOT_REACHED_TEXT if _io.finite_or_none(value) is None else _number(value)


def format_rows(study: Study, result: ChunkResult) -> str:
    """The CSV lines (no header) of a chunk's trajectories."""
    converged = study.succeeded(result.metrics)
    lines = []
    for i, (values, metrics) in enumerate(zip(result.values, result.metrics, strict=True)):
        status = int(metrics[STATUS])
        fields = [str(result.start + i), *map(_number, values)]
        fields += [_time(metrics[T_CONV]), *(_number(metrics[k]) for k in (BAND, CHATTERING, MAX_U))]
        fields += ["true" if converged[i] else "false", "true" if Status(status).diverged else "false", Status(status).outcome]
        fields.append(_number(metrics[T_END]))
        lines.append(",".join(fields))
    return "\n".join(lines) + "\n"


class ResultStore:
    """The results folder of one sweep: which chunks are done, and their rows."""

    def __init__(self, folder: Path, study: Study, done: set[int]) -> None:
        self.folder, self.study, self.done = folder, study, done

    @classmethod
    def open(cls, folder: str | Path, study: Study) -> ResultStore:
        """The store in `folder`: the chunks already done there by the same sweep, or none.

        Writes nothing: a folder of another sweep, or a folder that is not a sweep's and not
        empty, is refused before any work starts.
        """
        path = Path(folder)
        manifest_path = path / MANIFEST
        if not manifest_path.exists():
            if path.exists() and (not path.is_dir() or any(path.iterdir())):
                raise ConfigurationError(f"--out {str(path)!r} exists and holds no sweep manifest; give a new or an empty folder")
            return cls(path, study, set())
        try:
            manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as error:
            raise ConfigurationError(f"cannot read the sweep manifest {str(manifest_path)!r}: {error}") from None
        if manifest.get("format") != FORMAT or manifest.get("fingerprint") != study.fingerprint:
            raise ConfigurationError(
                f"--out {str(path)!r} holds the results of another sweep (another file, seed, size or fotsm version); "
                "give another folder, or remove it to start again"
            )
        done = {int(i) for i in manifest.get("done", []) if (path / CHUNKS / _chunk_name(int(i))).is_file()}
        return cls(path, study, done)

    @property
    def pending(self) -> list[int]:
        """The chunks still to run, in order."""
        return [i for i in range(self.study.n_chunks) if i not in self.done]

    @property
    def complete(self) -> bool:
        """Whether every chunk is done."""
        return len(self.done) == self.study.n_chunks

    def begin(self, source: Path) -> None:
        """Create the folder with the manifest and a copy of the experiment file `source`."""
        (self.folder / CHUNKS).mkdir(parents=True, exist_ok=True)
        if not (self.folder / SOURCE).exists():
            _io.text_file_copy(source, self.folder / SOURCE)
        self._write_manifest()

    def write_chunk(self, result: ChunkResult) -> None:
        """Record a finished chunk: its rows, then the manifest."""
        _io.write_text(self.folder / CHUNKS / _chunk_name(result.index), format_rows(self.study, result))
        self.done.add(result.index)
        self._write_manifest()

    def finish(self) -> Path:
        """Write results.csv: the header and every chunk's rows in order."""
        def write(stream) -> None:  # type: ignore[no-untyped-def]
            stream.write(",".join(header(self.study)) + "\n")
            for index in range(self.study.n_chunks):
                stream.write((self.folder / CHUNKS / _chunk_name(index)).read_text(encoding="utf-8"))

        target = self.folder / RESULTS
        _io.write_with(target, write)
        self._write_manifest()
        return target

    def _write_manifest(self) -> None:
        study = self.study
        manifest = {
            "format": FORMAT,
            "fingerprint": study.fingerprint,
            "trajectories": study.n_trajectories,
            "chunk_size": study.chunk_size,
            "chunks": study.n_chunks,
            "columns": list(header(study)),
            "done": sorted(self.done),
            "complete": self.complete and (self.folder / RESULTS).exists(),
        }
        _io.write_text(self.folder / MANIFEST, json.dumps(manifest, indent=1) + "\n")


def _chunk_name(index: int) -> str:
    return f"chunk-{index:06d}.csv"


def read_results(path: str | Path) -> dict[str, np.ndarray]:
    """The columns of a results.csv: numbers as floats ("not reached" as inf), converged/diverged
    as bools, outcome as text (numpy's C reader: a million rows in seconds, in arrays rather
    than Python objects)."""
    with open(path, encoding="utf-8") as stream:
        names = stream.readline().rstrip("\n").split(",")
    text = [i for i, name in enumerate(names) if name in TEXT_COLUMNS]
    numbers = [i for i in range(len(names)) if i not in text]
    times: dict[int | str, Callable[[str], float]] = {i: _read_time for i, name in enumerate(names) if name == "t_conv"}
    values = np.loadtxt(path, delimiter=",", skiprows=1, usecols=numbers, ndmin=2, dtype=np.float64, converters=times)
    words = np.loadtxt(path, delimiter=",", skiprows=1, usecols=text, ndmin=2, dtype=str)
    table = {names[i]: values[:, k] for k, i in enumerate(numbers)}
    for k, i in enumerate(text):
        table[names[i]] = words[:, k] == "true" if names[i] in ("converged", "diverged") else words[:, k]
    return {name: table[name] for name in names}


def _read_time(text: str) -> float:
    return math.inf if text == NOT_REACHED_TEXT else float(text)
