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

Each chunk file is written atomically and only then recorded: a line appended to the journal,
in one write call, with the chunk's number, the trajectories it holds (start, stop) and the
SHA-256 of its file, so that recording a chunk costs the same whether 10 or 1e6 chunks are
done (the manifest is rewritten only when a run begins and when the sweep is complete). A
chunk is either done and complete on disk or will be run again: a killed run loses at most the
chunks in flight and the chunk it was recording, whose torn line (no newline) is ignored, and
never leaves a half row. The chunks done are those of the manifest's list and of the journal's
complete lines whose file is still the one recorded: opening the folder checks each file's
SHA-256 and range against its record, and a file that is missing, truncated, altered or
another chunk's is run again (`ResultStore.repairs` says which, and why). `begin` folds the
journal into the manifest, so a run appends only to a journal of its own. A chunk's file is
named by its number and its rows are the same whoever runs it, so a chunk run twice (a rerun
task, a resumed sweep) replaces its file with the same rows: none is duplicated.

One run at a time writes a folder: `fotsm._io.folder_lock`, held by `run_sweep` from before
the cluster starts until the summary is written; `open` refuses a folder another run holds.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
import math
import re
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO, Any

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
FORMAT = "fotsm-sweep/3"
#: Sweeps of at most this many trajectories also get results.csv by default (25 MB of text).
CSV_ROWS = 100_000
FLOAT_METRICS = {"t_conv": T_CONV, "residual_band": BAND, "chattering": CHATTERING, "max_abs_u": MAX_U}
METRIC_COLUMNS = (
    "t_conv",
    "residual_band",
    "chattering",
    "max_abs_u",
    "converged",
    "diverged",
    "outcome",
    "t_end",
    "reason",
)
FLAG_COLUMNS = ("converged", "diverged")
#: Text: why a row with invalid parameters was not simulated (empty for the rows simulated).
WORD_COLUMNS = ("outcome", "reason")
TEXT_COLUMNS = (*FLAG_COLUMNS, *WORD_COLUMNS)
DIVERGED = [int(status) for status in Status if status.diverged]
SHA256 = re.compile("[0-9a-f]{64}")


@dataclasses.dataclass(frozen=True)
class ChunkRecord:
    """What the journal and the manifest record of a finished chunk: its number, the
    trajectories its file holds (start .. stop - 1) and the SHA-256 of the file."""

    index: int
    start: int
    stop: int
    sha256: str

    def line(self) -> str:
        """The journal's line: `index start stop sha256`."""
        return f"{self.index} {self.start} {self.stop} {self.sha256}"

    @classmethod
    def parse(cls, fields: object) -> ChunkRecord | None:
        """The record of a journal line's fields or a manifest entry ([index, start, stop,
        sha256]); None for anything else (a garbled line is a chunk that runs again)."""
        if not isinstance(fields, list | tuple) or len(fields) != 4:
            return None
        *numbers, digest = (str(field) for field in fields)
        if not all(number.isdecimal() for number in numbers) or not SHA256.fullmatch(digest):
            return None
        index, start, stop = map(int, numbers)
        return cls(index, start, stop, digest)


def header(study: Study) -> tuple[str, ...]:
    """The columns of the results: trajectory, its parameters, its metrics."""
    return ("trajectory", *study.columns, *METRIC_COLUMNS)


def schema(study: Study) -> pa.Schema:
    """The typed columns of every chunk file."""
    kinds = {"trajectory": pa.int64(), **dict.fromkeys(WORD_COLUMNS, pa.string()), **dict.fromkeys(FLAG_COLUMNS, pa.bool_())}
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
    columns["reason"] = np.array(["" if reason is None else reason for reason in result.reasons], dtype=object)
    return columns


def csv_text(columns: dict[str, np.ndarray], names: Iterable[str]) -> str:
    """CSV lines (no header) of the rows: integers as such, floats as the shortest text that
    reads back to the same float (`repr`), a convergence time never reached as "not reached"
    (as every table shows it; `read_results` reads it back as inf), flags as true/false, a
    reason in double quotes when it holds a comma or a quote (RFC 4180)."""
    fields = []
    for name in names:
        values = columns[name].tolist()
        if name in FLAG_COLUMNS:
            fields.append(["true" if value else "false" for value in values])
        elif name == "reason":
            fields.append([_quoted(str(value)) for value in values])
        elif name in ("trajectory", "outcome"):
            fields.append([str(value) for value in values])
        elif name == "t_conv":
            fields.append([repr(value) if math.isfinite(value) else NOT_REACHED_TEXT for value in values])
        else:
            fields.append([repr(float(value)) for value in values])
    return "".join(",".join(row) + "\n" for row in zip(*fields, strict=True))


def _quoted(text: str) -> str:
    return '"' + text.replace('"', '""') + '"' if any(c in text for c in ',"\n\r') else text


class ResultStore:
    """The results folder of one sweep: which chunks are done (their records), and their rows."""

    def __init__(self, folder: Path, study: Study) -> None:
        self.folder, self.study = folder, study
        self.schema = schema(study)
        self.records: dict[int, ChunkRecord] = {}
        #: The chunks recorded as done whose file fails its check, and why: they run again.
        self.repairs: dict[int, str] = {}

    @classmethod
    def open(cls, folder: str | Path, study: Study) -> ResultStore:
        """The store in `folder`: the chunks already done there by the same sweep, or none.

        Writes nothing: a folder of another sweep, a folder that is not a sweep's and not
        empty, and a folder another run is writing are refused before any work starts.
        """
        store = cls(Path(folder), study)
        store.reload()
        return store

    def reload(self) -> None:
        """Read again which chunks are done (as `open`; `run_sweep` calls it once it holds the
        folder's lock, since another run may have written it meanwhile)."""
        path = self.folder
        _io.check_not_locked(path)
        manifest_path = path / MANIFEST
        if not manifest_path.exists():
            if path.exists() and (not path.is_dir() or any(p.name != _io.LOCK_FILE for p in path.iterdir())):
                raise ConfigurationError(f"--out {str(path)!r} exists and holds no sweep manifest; give a new or an empty folder")
            self.records, self.repairs = {}, {}
            return
        manifest = read_manifest(path)
        if manifest.get("format") != FORMAT or manifest.get("fingerprint") != self.study.fingerprint:
            raise ConfigurationError(
                f"--out {str(path)!r} holds the results of another sweep (another file, seed, size, fotsm version or "
                "results format); give another folder, or --fresh to start it over"
            )
        self.records, self.repairs = {}, {}
        for index, record in recorded_chunks(path, manifest).items():
            if index >= self.study.n_chunks:
                continue
            start, stop = self.study.bounds(index)
            problem = chunk_problem(self.chunk_path(index), record, (start, stop))
            if problem is None:
                self.records[index] = record
            else:
                self.repairs[index] = problem

    @property
    def done(self) -> set[int]:
        """The chunks done."""
        return set(self.records)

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
        """Record a finished chunk: its rows, then its line in the journal (O(1)), with the
        SHA-256 of the bytes written."""
        columns = {
            name: values.tolist() if values.dtype == object else values
            for name, values in chunk_columns(self.study, result).items()
        }
        table = pa.Table.from_pydict(columns, schema=self.schema)  # text as lists: object arrays would load pandas
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink, use_dictionary=list(WORD_COLUMNS))  # floats rarely repeat: 4x faster
        data = sink.getvalue().to_pybytes()
        with _io.atomic_path(self.chunk_path(result.index)) as temporary:
            temporary.write_bytes(data)
        record = ChunkRecord(result.index, result.start, result.start + len(result.values), hashlib.sha256(data).hexdigest())
        self.records[result.index] = record
        self.repairs.pop(result.index, None)
        _io.append_line(self.folder / JOURNAL, record.line())

    def read_chunk(self, index: int, columns: Iterable[str] | None = None) -> dict[str, np.ndarray]:
        """Columns of chunk `index` (all by default) as numpy arrays (the outcome as objects)."""
        names = list(header(self.study) if columns is None else columns)
        path = self.chunk_path(index)
        try:
            with pq.ParquetFile(path) as file:
                table = file.read(columns=names)
        except (OSError, pa.ArrowException) as error:
            raise ConfigurationError(
                f"the sweep's chunk file {str(path)!r} cannot be read ({' '.join(str(error).split())}); run the same sweep with the same "
                "--out again: it checks every chunk and runs a damaged one again"
            ) from None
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
            "done": [list(dataclasses.astuple(self.records[i])) for i in sorted(self.records)],
            "complete": self.complete,
            "journal": JOURNAL,
        }
        _io.write_text(self.folder / MANIFEST, json.dumps(manifest, indent=1) + "\n")
        _io.remove_files(self.folder, [JOURNAL])  # all in the manifest now: a crash before this only repeats it


def read_manifest(folder: Path) -> dict[str, Any]:
    """The manifest of the sweep folder `folder` (which has one), or an error naming it."""
    path = folder / MANIFEST
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise ConfigurationError(
            f"cannot read the sweep manifest {str(path)!r}: {error}; remove the folder to start the sweep again"
        ) from None
    if not isinstance(manifest, dict):
        raise ConfigurationError(
            f"the sweep manifest {str(path)!r} is not a JSON object; remove the folder to start the sweep again"
        )
    return manifest


def recorded_chunks(folder: Path, manifest: dict[str, Any]) -> dict[int, ChunkRecord]:
    """The chunks recorded as done: the manifest's list, then the journal's complete lines (a
    later record of a chunk, a rerun, replaces an earlier one)."""
    entries = manifest.get("done", [])
    records = [ChunkRecord.parse(entry) for entry in entries] if isinstance(entries, list) else []
    return {record.index: record for record in records + journal_records(folder / JOURNAL) if record is not None}


def chunk_problem(path: Path, record: ChunkRecord, bounds: tuple[int, int]) -> str | None:
    """Why the chunk file at `path` is not the one `record` describes (trajectories `bounds`,
    start and stop, and its SHA-256), or None if it is."""
    start, stop = bounds
    if (record.start, record.stop) != (start, stop):
        return f"recorded with trajectories {record.start}..{record.stop - 1}, not {start}..{stop - 1}"
    try:
        digest = _io.sha256_of(path)
    except FileNotFoundError:
        return "its file is missing"
    except OSError as error:
        return f"its file cannot be read ({error.strerror or error})"
    return None if digest == record.sha256 else "its file is not the one written (its SHA-256 differs)"


def journal_records(path: Path) -> list[ChunkRecord | None]:
    """The records of the journal at `path`, in order: its complete lines (a torn or garbled
    line is None, a chunk that will run again)."""
    return [ChunkRecord.parse(line.split()) for line in _io.complete_lines(path)]


def read_results(path: str | Path) -> dict[str, np.ndarray]:
    """Every row of a sweep as columns, from its folder (the Parquet chunks it records as done,
    each checked against its SHA-256: a damaged one is an error that says how to repair it) or
    its results.csv: numbers as floats (the trajectory as an integer from Parquet, "not
    reached" as inf), converged/diverged as bools, the outcome as text. For sweeps that fit in
    memory; pandas or polars read `OUT/chunks` too."""
    source = Path(path)
    if source.is_dir():
        return _read_chunks(source)
    with open(source, encoding="utf-8", newline="") as stream:
        reader = csv.reader(stream)
        names = next(reader)
        rows = list(reader)
    text = {name: [row[i] for row in rows] for i, name in enumerate(names) if name in TEXT_COLUMNS}
    numbers = [i for i, name in enumerate(names) if name not in TEXT_COLUMNS]
    values = np.array([[_read_number(names[i], row[i]) for i in numbers] for row in rows], dtype=np.float64)
    columns = {names[i]: values[:, k] if rows else np.empty(0) for k, i in enumerate(numbers)}
    for name, words in text.items():
        columns[name] = np.array([word == "true" for word in words]) if name in FLAG_COLUMNS else np.array(words, dtype=str)
    return {name: columns[name] for name in names}


def _read_chunks(folder: Path) -> dict[str, np.ndarray]:
    """The rows of the chunks a sweep folder records as done, each checked against its record."""
    manifest = read_manifest(folder)
    size = manifest.get("chunk_size")
    records = recorded_chunks(folder, manifest)
    files = []
    for index in sorted(records):
        record, file = records[index], folder / CHUNKS / f"chunk-{index:06d}.parquet"
        bounds = (index * size, record.stop) if isinstance(size, int) else (record.start, record.stop)
        problem = chunk_problem(file, record, bounds)
        if problem is not None:
            raise ConfigurationError(
                f"the sweep's chunk {index} ({str(file)!r}) failed its check: {problem}; run the same sweep with "
                f"--out {str(folder)!r} again to repair it"
            )
        files.append(file)
    tables = [pq.read_table(file) for file in files]
    if not tables:
        raise ConfigurationError(f"the sweep folder {str(folder)!r} holds no finished chunk yet")
    table = pa.concat_tables(tables)
    return {name: table.column(name).to_numpy() for name in table.column_names}


def _read_number(name: str, text: str) -> float:
    return math.inf if name == "t_conv" and text == NOT_REACHED_TEXT else float(text)
