"""`fotsm.sweep()`: an experiment file's [sweep] from Python, as `fotsm sweep` runs it, and
its `SweepResult`: the summary, and the rows as a pandas DataFrame, a Parquet or a CSV file.

    >>> result = fotsm.sweep("examples/sweep_case2.toml", "results/case2-sweep", workers=0)
    >>> result.success_rate, result.to_pandas().groupby("controller.k_eta")["converged"].mean()

It resumes as the command does (the same folder, the same sweep: only the chunks not yet done
run), starts over with `fresh=True`, and fails with the command's one-line `FotsmError`s.
Progress and notes go to stderr unless `progress=False`.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fotsm import _io, _tables
from fotsm.files.overrides import as_overrides
from fotsm.studies.progress import counted, progress_bar, quiet, say
from fotsm.studies.sweep.run import PreparedSweep, executor_for, prepare_sweep, run_sweep
from fotsm.studies.sweep.store import CHUNKS, csv_text, read_results
from fotsm.studies.sweep.study import ChunkResult


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep: its results `folder` and its `summary` (summary.json's record)."""

    folder: Path
    summary: dict[str, Any]

    @property
    def trajectories(self) -> int:
        """How many trajectories the sweep has."""
        return int(self.summary["trajectories"])

    @property
    def success_rate(self) -> float:
        """The share of trajectories that converged (within the tolerance, by the deadline)."""
        return float(self.summary["success_rate"])

    @property
    def worst_cases(self) -> list[dict[str, Any]]:
        """The worst trajectories, each with the experiment file that reruns it alone."""
        return list(self.summary["worst_cases"])

    def rows(self) -> dict[str, np.ndarray]:
        """Every row as columns of numpy arrays (`fotsm.studies.sweep.store.read_results`)."""
        return read_results(self.folder)

    def to_pandas(self) -> Any:
        """Every row as a pandas DataFrame, one row per trajectory (pandas must be installed)."""
        return _tables.data_frame(self.rows())

    def to_parquet(self, path: str | os.PathLike[str]) -> None:
        """Every row as one Parquet file, copied a chunk at a time (memory stays flat)."""
        import pyarrow.parquet as pq  # type: ignore[import-untyped]

        chunks = sorted((self.folder / CHUNKS).glob("chunk-*.parquet"))
        with _io.atomic_path(path) as temporary, pq.ParquetWriter(temporary, pq.read_schema(chunks[0])) as writer:
            for chunk in chunks:
                writer.write_table(pq.read_table(chunk))

    def to_csv(self, path: str | os.PathLike[str]) -> None:
        """Every row as CSV, as results.csv writes them ("not reached", true/false), a chunk at a time."""
        import pyarrow.parquet as pq

        chunks = sorted((self.folder / CHUNKS).glob("chunk-*.parquet"))
        names = pq.read_schema(chunks[0]).names

        def write(stream: Any) -> None:
            stream.write(",".join(names) + "\n")
            for chunk in chunks:
                table = pq.read_table(chunk)
                stream.write(csv_text({name: table.column(name).to_numpy() for name in names}, names))

        _io.write_with(path, write)


def sweep(
    file: str | Path,
    out: str | Path | None = None,
    *,
    overrides: Mapping[str, Any] | Iterable[str] | None = None,
    exact: bool = False,
    fresh: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    csv: bool | None = None,
    progress: bool = True,
) -> SweepResult:
    """Run the [sweep] of the experiment file `file` into `out` (default:
    results/<file name>-sweep), as `fotsm sweep` does, and return its result.

    `overrides` set fields of the file before it is validated, as `--set` does
    (`{"sweep.trajectories": 500, "sensor.seed": 3}`, or texts `"sweep.seed=2"`). `exact`
    runs the exact kernel (rows equal to `fotsm.simulate` bit for bit). A folder holding the
    same sweep resumes it; `fresh` starts over, removing the earlier sweep's files there.
    `workers`, `scheduler` and `csv` are the command's `--workers` (0: one chunk at a time, in
    this process), `--scheduler` (a Dask address) and `--csv`. Interrupted, the chunks done so
    far are kept, and the same call resumes.
    """
    prepared = prepare_sweep(file, out, exact, as_overrides(overrides), fresh)
    return SweepResult(prepared.folder, run_prepared(prepared, workers, scheduler, csv, say if progress else quiet))


def run_prepared(
    prepared: PreparedSweep, workers: int | None, scheduler: str | None, csv: bool | None, note: Callable[[str], None] = say
) -> dict[str, Any]:
    """Run a prepared sweep with a progress bar and `note`s (stderr by default); its summary."""
    executor = executor_for(prepared.study, scheduler, workers)
    study, store = prepared.study, prepared.store
    if store.done:
        note(f"resuming: {len(store.done)} of {counted(study.n_chunks, 'chunk')} are already done in {store.folder}")
    bar = progress_bar(disable=note is quiet)
    task = bar.add_task(
        "trajectories", total=study.n_trajectories, completed=study.n_trajectories - study.trajectories_in(store.pending)
    )

    def start() -> None:
        if prepared.stale:
            note(
                f"starting over: removed the {counted(len(prepared.stale), 'file')} of the earlier sweep in {store.folder}: {_listed(prepared.stale, store.folder)}"
            )
        note(
            f"{prepared.file.name}: {counted(study.n_trajectories, 'trajectory', 'trajectories')} in {counted(study.n_chunks, 'chunk')}, {executor.description}"
        )
        note(study.batch.loop_note)
        bar.start()

    def advance(result: ChunkResult) -> None:
        bar.advance(task, len(result.values))

    try:
        summary = run_sweep(prepared, executor, on_chunk=advance, on_start=start, csv=csv)
    except KeyboardInterrupt:
        note(f"{len(store.done)} of {counted(study.n_chunks, 'chunk')} are saved in {store.folder}; run the same sweep to resume")
        raise
    finally:
        if bar.live.is_started:
            bar.stop()
    first = summary["first_invalid"]
    if first is not None:
        note(
            f"{counted(summary['invalid_parameters'], 'trajectory', 'trajectories')} not simulated: their parameters were "
            f"refused (column reason), the first, trajectory {first['trajectory']}, for {first['reason']}"
        )
    return summary


def _listed(paths: list[Path], folder: Path, shown: int = 8) -> str:
    """The paths relative to `folder`, the first `shown` of them and how many more."""
    names = [str(path.relative_to(folder)) for path in paths]
    return ", ".join(names[:shown]) + (f" and {len(names) - shown} more" if len(names) > shown else "")
