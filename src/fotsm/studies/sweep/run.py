"""`fotsm sweep`: an experiment file's [sweep], run in chunks, resumable, summarised.

Everything that can be wrong with the input is found before anything is written: the file,
its distributions, the controller at the ends of each swept range, the results folder, and
the scheduler (the cluster is reached before the folder is created).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from fotsm import _io
from fotsm._validation import path_like
from fotsm.errors import RepairWarning
from fotsm.files.experiment_file import ExperimentFile, located, read_experiment_file, result_stem, where
from fotsm.files.overrides import Override
from fotsm.studies.sweep.execution import DaskExecutor, InlineExecutor, ThreadExecutor, worker_count
from fotsm.studies.sweep.fresh import remove as remove_stale
from fotsm.studies.sweep.fresh import sweep_files as fresh_files
from fotsm.studies.sweep.store import CHUNKS, MANIFEST, ResultStore
from fotsm.studies.sweep.study import CONTROLLER_SECTIONS, ChunkResult, Study
from fotsm.studies.sweep.summary import summarize_sweep

Executor = InlineExecutor | ThreadExecutor | DaskExecutor
#: A sweep that varies controller parameters builds a controller per trajectory in Python,
#: which threads run one at a time: beyond this size a local Dask cluster of processes is
#: worth its start (about 3 s).
LOCAL_CLUSTER_TRAJECTORIES = 10_000


@dataclass
class PreparedSweep:
    """A checked sweep and its results folder, ready to run; `stale` are the files of an
    earlier sweep there that the run removes first (`fresh`)."""

    file: ExperimentFile
    study: Study
    store: ResultStore
    stale: list[Path] = field(default_factory=list)

    @property
    def folder(self) -> Path:
        """Where the results go."""
        return self.store.folder


def default_folder(path: str | Path) -> Path:
    """results/<file name>-sweep (for a tune's tuned.toml: results/<tune>-tuned-sweep, `result_stem`)."""
    return Path("results") / f"{result_stem(path)}-sweep"


def prepare_sweep(
    path: str | Path,
    out_dir: str | Path | None = None,
    exact: bool = False,
    overrides: tuple[Override, ...] = (),
    fresh: bool = False,
) -> PreparedSweep:
    """Read and check the file's sweep, with `overrides` set, and open its results folder
    (writing nothing); `exact` runs the exact kernel whatever the file's `[sweep] exact`
    says. By default a folder of the same sweep resumes; `fresh` starts it over, the files
    of the earlier sweep there to be removed when the run begins (`PreparedSweep.stale`)."""
    loaded = read_experiment_file(path, overrides)
    sweep = loaded.config.sweep
    if exact and sweep is not None and not sweep.exact:
        loaded = replace(loaded, config=loaded.config.model_copy(update={"sweep": sweep.model_copy(update={"exact": True})}))
    with located(where(loaded)):
        study = Study(loaded.config, loaded.name)
        study.check()
    folder = Path(default_folder(path) if out_dir is None else path_like("out", out_dir))
    stale = fresh_files(folder) if fresh and (folder / MANIFEST).is_file() else []
    store = ResultStore(folder, study) if stale else ResultStore.open(folder, study)
    return PreparedSweep(loaded, study, store, stale)


def executor_for(study: Study, scheduler: str | None, workers: int | None) -> Executor:
    """Where to run: the Dask cluster at `scheduler`; else this process, one chunk after the
    other for `workers == 0`, else on `workers` threads (all cores by default), or on a local
    Dask cluster of `workers` processes for a sweep of more than `LOCAL_CLUSTER_TRAJECTORIES`
    that varies controller parameters."""
    workers = worker_count(workers)
    if scheduler is not None:
        return DaskExecutor(scheduler, workers)  # which refuses --workers with it
    if workers == 0:
        return InlineExecutor()
    builds_controllers = any(p.path.startswith(CONTROLLER_SECTIONS) for p in study.parameters)
    if builds_controllers and study.n_trajectories > LOCAL_CLUSTER_TRAJECTORIES:
        return DaskExecutor(workers=workers)
    return ThreadExecutor(workers)


def task_executor(scheduler: str | None, workers: int | None) -> InlineExecutor | DaskExecutor:
    """For tasks that need `map_unordered` (a tune's trials): this process for `workers == 0`,
    else Dask (a local cluster of `workers` processes, or the one at `scheduler`)."""
    workers = worker_count(workers)
    if workers == 0 and scheduler is None:
        return InlineExecutor()
    return DaskExecutor(scheduler, workers)


def repair_message(store: ResultStore, shown: int = 3) -> str:
    """One line: the chunks recorded as done whose files failed their check, and why."""
    repairs = sorted(store.repairs.items())
    listed = "; ".join(f"chunk {index}: {why}" for index, why in repairs[:shown])
    more = f"; and {len(repairs) - shown} more" if len(repairs) > shown else ""
    return f"{len(repairs)} chunk file(s) in {store.folder / CHUNKS} failed their check and run again ({listed}{more})"


def warn_removed(removed: list[Path], folder: Path, shown: int = 3) -> None:
    """Say, as a `RepairWarning`, which partial files left by a stopped run were removed from `folder`."""
    if removed:
        names = ", ".join(str(path.relative_to(folder)) for path in removed[:shown])
        more = f" and {len(removed) - shown} more" if len(removed) > shown else ""
        warnings.warn(
            f"removed {len(removed)} partial file(s) left by a stopped run in {folder}: {names}{more}",
            RepairWarning,
            stacklevel=3,
        )


def run_sweep(
    sweep: PreparedSweep,
    executor: Executor,
    on_chunk: Callable[[ChunkResult], None] | None = None,
    on_start: Callable[[], None] | None = None,
    csv: bool | None = None,
) -> dict[str, Any]:
    """Run the chunks not yet done, write the results and the summary; the summary.

    `on_start` is called once the executor is ready (the cluster reached), before the first
    chunk; `on_chunk` after each chunk is written. `csv` asks for results.csv or not (by
    default: for sweeps of at most `store.CSV_ROWS` trajectories).

    Interrupted (KeyboardInterrupt or a failed task), the folder keeps every chunk finished
    so far: running the same sweep again resumes from there. The folder is locked for the
    whole run (`fotsm._io.folder_lock`): a second run on it is refused at once. Chunks whose
    files fail their check run again, with a `RepairWarning` that says which.
    """
    store, study = sweep.store, sweep.study
    with _io.folder_lock(store.folder):
        if not sweep.stale:  # a fresh sweep's folder holds an earlier sweep, removed when the run begins
            store.reload()  # another run may have written the folder since it was opened
        if store.repairs:
            warnings.warn(repair_message(store), RepairWarning, stacklevel=2)
        warn_removed(_io.remove_partial_files(store.folder), store.folder)
        pending, started = store.pending, time.perf_counter()
        if pending:
            with executor:
                remove_stale(sweep.stale)
                store.begin(sweep.file)
                if on_start is not None:
                    on_start()
                for result in executor.run(study.config_json, pending):
                    store.write_chunk(result)
                    if on_chunk is not None:
                        on_chunk(result)
        elapsed = time.perf_counter() - started
        exported = store.finish(csv)
        summary = summarize_sweep(study, store, sweep.file.name, exported)
    ran = study.trajectories_in(pending)
    summary["run"] = {
        "where": executor.description if pending else "nothing left to run",
        "trajectories_run_now": ran,
        "resumed_from": study.n_trajectories - ran,
        "wall_time": elapsed,
        "trajectories_per_second": ran / elapsed if ran and elapsed > 0 else None,
        "loop": study.batch.loop_note,
    }
    return summary
