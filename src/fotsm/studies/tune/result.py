"""`fotsm.tune()`: an experiment file's [tune] from Python, as `fotsm tune` runs it, and its
`TuneResult`: the chosen design, whether it meets the constraints, its validation, and the
trials as a pandas DataFrame.

    >>> result = fotsm.tune("examples/tune_case2.toml", "results/case2-tune", workers=0)
    >>> result.feasible, result.design, result.tuned_file

It resumes as the command does (the study is stored: only the trials still missing run) and
fails with the command's one-line `FotsmError`s. A tune whose best design meets no constraint
is no error: `feasible` is False (the command exits with 1) and `tuned_file` is the least
infeasible design. Progress and notes go to stderr unless `progress=False`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import optuna
from optuna.trial import FrozenTrial

from fotsm._tables import require_pandas
from fotsm.files.overrides import as_overrides
from fotsm.studies.progress import progress_bar, quiet, say
from fotsm.studies.sweep.run import task_executor
from fotsm.studies.tune.run import PreparedTune, TuneOutcome, prepare_tune, run_tune


@dataclass(frozen=True)
class TuneResult:
    """A finished tune: its output `folder`, its `summary` (summary.json's record) and its
    `outcome` (the choice and the scores behind the summary)."""

    folder: Path
    summary: dict[str, Any]
    outcome: TuneOutcome

    @property
    def feasible(self) -> bool:
        """Whether the chosen design meets the constraints on the tuning scenarios."""
        return bool(self.summary["chosen"]["feasible"])

    @property
    def design(self) -> dict[str, Any]:
        """The chosen values of the free parameters."""
        return dict(self.summary["chosen"]["design"])

    @property
    def tuned_file(self) -> Path:
        """The experiment file of the chosen design (tuned.toml, or least-infeasible.toml)."""
        return self.folder / self.summary["tuned_file"]

    @property
    def validation(self) -> dict[str, Any] | None:
        """The chosen and the starting designs scored on fresh scenarios (None if infeasible)."""
        return self.summary["validation"]

    def to_pandas(self) -> Any:
        """Every trial of the study as a pandas DataFrame (optuna's `trials_dataframe`; pandas
        must be installed)."""
        require_pandas()
        return optuna.load_study(study_name=self.summary["study"], storage=self.summary["storage"]).trials_dataframe()


def tune(
    file: str | Path,
    out: str | Path | None = None,
    *,
    overrides: Mapping[str, Any] | Iterable[str] | None = None,
    trials: int | None = None,
    storage: str | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
) -> TuneResult:
    """Tune the controller of the experiment file `file` against its [tune] table into `out`
    (default: results/<file name>-tune), as `fotsm tune` does, and return its result.

    `overrides` set fields of the file before it is validated, as `--set` does (`{"tune.trials":
    40}`). `trials` is the trials in all (more continues a finished study); `storage` an optuna
    storage URL (default: SQLite in `out`); `workers` and `scheduler` the command's `--workers`
    (0: in this process) and `--scheduler`. Interrupted, the trials told so far are kept in the
    storage, and the same call resumes.
    """
    prepared = prepare_tune(file, out, storage, as_overrides(overrides))
    outcome = run_prepared(prepared, trials, workers, scheduler, say if progress else quiet)
    return TuneResult(prepared.folder, outcome.summary, outcome)


def run_prepared(
    prepared: PreparedTune, trials: int | None, workers: int | None, scheduler: str | None, note: Callable[[str], None] = say
) -> TuneOutcome:
    """Run a prepared tune with a progress bar and `note`s (stderr by default); its outcome."""
    executor = task_executor(scheduler, workers)
    problem = prepared.problem
    total = problem.tune.trials if trials is None else trials
    bar = progress_bar(disable=note is quiet)
    task = bar.add_task("trials", total=total)

    def start(done: int) -> None:
        if done:
            note(f"resuming: {done} of {total} trials are already in the study {prepared.study_name}")
        note(f"{prepared.file.name}: {total} trials of {problem.n_scenarios} scenarios each, {executor.description}")
        bar.update(task, completed=min(done, total))
        bar.start()

    def advance(trial: FrozenTrial) -> None:
        bar.advance(task, 1)

    try:
        return run_tune(prepared, executor, trials, on_trial=advance, on_start=start)
    except KeyboardInterrupt:
        note(f"the trials told so far are saved in {prepared.storage}; run the same tune to resume")
        raise
    finally:
        if bar.live.is_started:
            bar.stop()
