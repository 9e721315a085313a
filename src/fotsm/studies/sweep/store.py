"""A sweep's results on disk, written so that a sweep can stop anywhere and resume.

    OUT/manifest.json              the sweep's fingerprint, its size, the chunks done when it was written
    OUT/chunks-done.log            the chunks finished since then, one number a line (a journal)
    OUT/experiment.toml            the experiment file swept (a copy)
    OUT/chunks/chunk-N.parquet     the rows of chunk N, one per trajectory: the only copy
    OUT/results.csv                every row in trajectory order, as text (an export, see below)

The rows are stored once, as Parquet (typed columns: the trajectory an int64, parameters and
metrics float64, converged and diverged booleans, the outcome a string), one file per chunk,
so that pandas, polars, dask and pyarrow read the folder `OUT/chunks` as one table, and so
that the summary reads them a chunk at a time in memory that does not grow with the sweep.
`results.csv` is written from them once every chunk is done, for sweeps of at most
`CSV_ROWS` trajectories unless asked otherwise (`--csv`, `--no-csv`): a CSV of 1e7 rows
would hold 2.4 GB of text.

Each chunk file is written atomically and only then recorded: its number appended as one line
to the journal, in one write call, so that recording a chunk costs the same whether 10 or 1e6
chunks are done (the manifest is rewritten only when a run begins and when the sweep is
complete). A chunk is either done and complete on disk or will be run again: a killed run
loses at most the chunks in flight and the chunk it was recording, whose torn line (no
newline) is ignored, and never leaves a half row. The chunks done are those of the manifest's
list and of the journal's complete lines whose file exists; `begin` folds the journal into the
manifest, so a run appends only to a journal of its own. A folder of the manifest alone (as
written before the journal, rewritten after every chunk) resumes the same way. A chunk's file
is named by its number and its rows are the same whoever runs it, so a chunk run twice (a
rerun task, a resumed sweep) replaces its file with the same rows: none is duplicated.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import IO

import numpy as np
import pyarrow as pa  # type: ignore[import-untyped]
import pyarrow.parquet as pq  # type: ignore[import-untyped]

from fotsm import _io
from fotsm.errors import ConfigurationError
from fotsm.files.experiment_file import ExperimentFile
from fotsm.kernels.status import Status
from fotsm.metrics.report import NOT_REACHED_TEXT
from fotsm.simulation.batch import BAND, CHATTERING, MAX_U, STATUS, T_CONV, T_END
from fotsm.studies.sweep.study import ChunkResult, Study

MANIFEST = "manifest.json"
JOURNAL = "chunks-done.log"
RESULTS = "results.csv"
SOURCE = "experiment.toml"
CHUNKS = "chunks"
FORMAT = "fotsm-sweep/2"
#: Sweeps of at most this many trajectories also get results.csv by default (25 MB of text).
CSV_ROWS = 100_000
FLOAT_METRICS = {"t_conv": T_CONV, "residual_band": BAND, "chattering": CHATTERING, "max_abs_u": MAX_U}
METRIC_COLUMNS = ("t_conv", "residual_band", "chattering", "max_abs_u", "converged", "diverged", "outcome", "t_end")
FLAG_COLUMNS = ("converged", "diverged")
TEXT_COLUMNS = (*FLAG_COLUMNS, "outcome")
DIVERGED = [int(status) for status in Status if status.diverged]


def header(study: Study) -> tuple[str, ...]:
    """The columns of the results: trajectory, its parameters, its metrics."""
    return ("trajectory", *study.columns, *METRIC_COLUMNS)


def schema(study: Study) -> pa.Schema:
    """The typed columns of every chunk file."""
    kinds = {"trajectory": pa.int64(), "outcome": pa.string(), **dict.fromkeys(FLAG_COLUMNS, pa.bool_())}
    return pa.schema([(name, kinds.get(name, pa.float64())) for name in header(study)])


def chunk_columns(study: Study, result: ChunkResult) -> dict[str, np.ndarray]:
    """A chunk's rows as columns (the names of `header`)."""
    metrics = result.metrics
    status = metrics[:, STATUS].astype(np.int64)
    outcome = np.empty(status.size, dtype=object)
    for code in np.unique(status):
        outcome[status == code] = Status(int(code)).outcome
    columns: dict[str, np.ndarray] = {"trajectory": np.arange(result.start, result.start + status.size, dtype=np.int64)}
    columns.update({name: result.values[:, k] for k, name in enumerate(study.columns)})
    columns.update({name: metrics[:, k] for name, k in FLOAT_METRICS.items()})
    columns.update(
        converged=study.succeeded(metrics), diverged=np.isin(status, DIVERGED), outcome=outcome, t_end=metrics[:, T_END]
    )
    return columns


def csv_text(columns: dict[str, np.ndarray], names: Iterable[str]) -> str:
    """CSV lines (no header) of the rows: integers as such, floats as the shortest text that
    reads back to the same float (`repr`), a convergence time never reached as "not reached"
    (as every table shows it; `read_results` reads it back as inf), flags as true/false."""
    fields = []
    for name in names:
        values = columns[name].tolist()
        if name in FLAG_COLUMNS:
            fields.append(["true" if value else "false" for value in values])
        elif name in ("trajectory", "outcome"):
            fields.append([str(value) for value in values])
        elif name == "t_conv":
            fields.append([repr(value) if math.isfinite(value) else NOT_REACHED_TEXT for value in values])
        else:
            fields.append([repr(float(value)) for value in values])
    return "".join(",".join(row) + "\n" for row in zip(*fields, strict=True))


class ResultStore:
    """The results folder of one sweep: which chunks are done, and their rows."""

    def __init__(self, folder: Path, study: Study, done: set[int]) -> None:
        self.folder, self.study, self.done = folder, study, done
        self.schema = schema(study)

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
                f"--out {str(path)!r} holds the results of another sweep (another file, seed, size, fotsm version or "
                "results format); give another folder, or --fresh to start it over"
            )
        store = cls(path, study, set())
        recorded = {int(i) for i in manifest.get("done", [])} | journal_chunks(path / JOURNAL, study.n_chunks)
        store.done = {i for i in recorded if store.chunk_path(i).is_file()}
        return store

    @property
    def pending(self) -> list[int]:
        """The chunks still to run, in order."""
        return [i for i in range(self.study.n_chunks) if i not in self.done]

    @property
    def complete(self) -> bool:
        """Whether every chunk is done."""
        return len(self.done) == self.study.n_chunks

    @property
    def csv_path(self) -> Path:
        """Where the CSV export goes."""
        return self.folder / RESULTS

    def chunk_path(self, index: int) -> Path:
        """The Parquet file of chunk `index`."""
        return self.folder / CHUNKS / f"chunk-{index:06d}.parquet"

    def begin(self, source: ExperimentFile) -> None:
        """Create the folder with a copy of the experiment file `source` (with its overrides
        set) and the manifest of the chunks done so far, into which the journal is folded
        (then removed)."""
        (self.folder / CHUNKS).mkdir(parents=True, exist_ok=True)
        if not (self.folder / SOURCE).exists():
            source.write_copy(self.folder / SOURCE)
        self._write_manifest()

    def write_chunk(self, result: ChunkResult) -> None:
        """Record a finished chunk: its rows, then its line in the journal (O(1))."""
        table = pa.Table.from_pydict(chunk_columns(self.study, result), schema=self.schema)
        with _io.atomic_path(self.chunk_path(result.index)) as temporary:
            pq.write_table(table, temporary, use_dictionary=["outcome"])  # floats rarely repeat: 4x faster
        self.done.add(result.index)
        _io.append_line(self.folder / JOURNAL, str(result.index))

    def read_chunk(self, index: int, columns: Iterable[str] | None = None) -> dict[str, np.ndarray]:
        """Columns of chunk `index` (all by default) as numpy arrays (the outcome as objects)."""
        names = list(header(self.study) if columns is None else columns)
        with pq.ParquetFile(self.chunk_path(index)) as file:
            table = file.read(columns=names)
        return {name: table.column(name).to_numpy() for name in names}

    def chunks(self, columns: Iterable[str] | None = None) -> Iterator[dict[str, np.ndarray]]:
        """Every chunk's columns, one chunk at a time, in trajectory order."""
        names = list(header(self.study) if columns is None else columns)
        for index in range(self.study.n_chunks):
            yield self.read_chunk(index, names)

    def wants_csv(self, csv: bool | None) -> bool:
        """Whether to export results.csv: as asked, else for sweeps of at most `CSV_ROWS` rows."""
        return self.study.n_trajectories <= CSV_ROWS if csv is None else csv

    def finish(self, csv: bool | None = None) -> Path | None:
        """Mark the sweep complete; export results.csv if `wants_csv(csv)` (its path)."""
        exported = None
        if self.wants_csv(csv):
            names = header(self.study)

            def write(stream: IO[str]) -> None:
                stream.write(",".join(names) + "\n")
                for columns in self.chunks(names):
                    stream.write(csv_text(columns, names))

            _io.write_with(self.csv_path, write)
            exported = self.csv_path
        self._write_manifest()
        return exported

    def _write_manifest(self) -> None:
        study = self.study
        manifest = {
            "format": FORMAT,
            "fingerprint": study.fingerprint,
            "trajectories": study.n_trajectories,
            "chunk_size": study.chunk_size,
            "chunks": study.n_chunks,
            "columns": list(header(study)),
            "rows": f"{CHUNKS}/chunk-NNNNNN.parquet",
            "done": sorted(self.done),
            "complete": self.complete,
            "journal": JOURNAL,
        }
        _io.write_text(self.folder / MANIFEST, json.dumps(manifest, indent=1) + "\n")
        _io.remove_files(self.folder, [JOURNAL])  # all in the manifest now: a crash before this only repeats it


def journal_chunks(path: Path, n_chunks: int) -> set[int]:
    """The chunks of the journal at `path`: its complete lines that are a chunk's number (a
    torn or garbled line is a chunk that will run again)."""
    return {int(line) for line in _io.complete_lines(path) if line.isdecimal() and int(line) < n_chunks}


def read_results(path: str | Path) -> dict[str, np.ndarray]:
    """Every row of a sweep as columns, from its folder (the Parquet chunks) or its results.csv:
    numbers as floats (the trajectory as an integer from Parquet, "not reached" as inf),
    converged/diverged as bools, the outcome as text. For sweeps that fit in memory; pandas or polars read
    `OUT/chunks` too."""
    source = Path(path)
    if source.is_dir():
        table = pq.read_table(source / CHUNKS)
        return {name: table.column(name).to_numpy() for name in table.column_names}
    with open(source, encoding="utf-8") as stream:
        names = stream.readline().rstrip("\n").split(",")
    text = [i for i, name in enumerate(names) if name in TEXT_COLUMNS]
    numbers = [i for i in range(len(names)) if i not in text]
    times: dict[int | str, Callable[[str], float]] = {i: _read_time for i, name in enumerate(names) if name == "t_conv"}
    values = np.loadtxt(source, delimiter=",", skiprows=1, usecols=numbers, ndmin=2, dtype=np.float64, converters=times)
    words = np.loadtxt(source, delimiter=",", skiprows=1, usecols=text, ndmin=2, dtype=str)
    columns = {names[i]: values[:, k] for k, i in enumerate(numbers)}
    for k, i in enumerate(text):
        columns[names[i]] = words[:, k] == "true" if names[i] in FLAG_COLUMNS else words[:, k]
    return {name: columns[name] for name in names}


def _read_time(text: str) -> float:
    return math.inf if text == NOT_REACHED_TEXT else float(text)
