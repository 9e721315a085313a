"""`fotsm tune`: an experiment file's [tune], optimised over its [sweep] scenarios, then validated.

Everything that can be wrong with the input is found before any trial: the file, the free
parameters (built at both ends of each range), the output folder and the study's storage.
Into the output folder:

    study.db             the optuna study (unless --storage names another)
    tuned.toml           the chosen design: the file with the tuned parameters and a [sweep]
                         of fresh scenarios (the validation seed), ready for run, sweep, export
    validation/          that sweep of the tuned design (results.csv, summary.json, figures)
    start.toml           the file's own design with the same [sweep] of fresh scenarios
    validation-start/    its sweep
    report.md            the chosen design beside the starting design, figures, validation
    front.png, history.png, importances.png, summary.json

or, when no design meets the constraints, least-infeasible.toml instead of tuned.toml and the
validation. What an earlier tune left in the folder that this one's result replaces (its
least-infeasible.toml, or its tuned.toml and validation, or a validation sweep of another
design) is removed, and the summary lists it (`removed`), for the command to say so.
"""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import optuna
from optuna.trial import FrozenTrial

from fotsm import _io
from fotsm.errors import ConfigurationError
from fotsm.files.experiment_file import (
    TUNE_FILES,
    TUNE_FOLDER_SUFFIX,
    ExperimentFile,
    config_toml,
    located,
    read_experiment_file,
    result_stem,
    where,
)
from fotsm.files.overrides import Override
from fotsm.kernels.status import Status
from fotsm.studies.sweep.execution import DaskExecutor, InlineExecutor
from fotsm.studies.sweep.run import prepare_sweep, run_sweep
from fotsm.studies.sweep.store import MANIFEST, read_results
from fotsm.studies.sweep.study import Study
from fotsm.studies.tune.figures import (
    front_figure,
    history_figure,
    importance_figure,
    importances,
)
from fotsm.studies.tune.problem import TuneProblem, design_config, starting_values
from fotsm.studies.tune.report import Validation, scenario_outcomes, write_report
from fotsm.studies.tune.scoring import Score, score
from fotsm.studies.tune.search import (
    completed,
    open_study,
    run_trials,
    sampler_name,
    seed_start,
    study_name,
)
from fotsm.studies.tune.selection import DESIGN, Choice, choose, score_of

TUNED, LEAST_INFEASIBLE, START = (f"{name}.toml" for name in TUNE_FILES)
VALIDATION = "validation"
VALIDATION_START = "validation-start"
DATABASE = "study.db"


@dataclass
class PreparedTune:
    """A checked tune, its output folder and its study's storage, ready to run."""

    file: ExperimentFile
    problem: TuneProblem
    folder: Path
    storage: str

    @property
    def study_name(self) -> str:
        """The optuna study's name in the storage."""
        return study_name(self.problem.config, self.file.path.stem)

    @property
    def validation_sweep(self) -> dict[str, Any]:
        """The [sweep] of the tuned file: the scenarios' distributions, fresh draws."""
        tune, sweep = self.problem.tune, self.problem.sweep
        return {
            **sweep,
            "trajectories": tune.validation_scenarios or 10 * self.problem.n_scenarios,
            "seed": sweep.get("seed", 0) + 1 if tune.validation_seed is None else tune.validation_seed,
        }


@dataclass(frozen=True)
class TuneOutcome:
    """What a tune found: the choice, the starting design's score, validation, the summary."""

    choice: Choice
    start: Score
    validation: Validation | None
    summary: dict[str, Any]


def default_folder(path: str | Path) -> Path:
    """results/<file name>-tune."""
    return Path("results") / f"{result_stem(path)}{TUNE_FOLDER_SUFFIX}"


def prepare_tune(
    path: str | Path, out_dir: str | Path | None = None, storage: str | None = None, overrides: tuple[Override, ...] = ()
) -> PreparedTune:
    """Read and check the file's tune, with `overrides` set, and make its output folder."""
    loaded = read_experiment_file(path, overrides)
    with located(where(loaded)):
        problem = TuneProblem(loaded.config, loaded.name)
        problem.check()
    folder = _io.check_writable_folder(default_folder(path) if out_dir is None else out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    prepared = PreparedTune(loaded, problem, folder, storage or f"sqlite:///{(folder / DATABASE).resolve()}")
    with located(f"{path}: tune.validation_scenarios"):
        Study(design_config(loaded.config, prepared.validation_sweep))  # the validation sweep can be drawn
    return prepared


def _targets(problem: TuneProblem) -> dict[str, Callable[[FrozenTrial], float]]:
    """What the history and the importances show: each objective (Pareto), or the one value."""
    tune = problem.tune
    if tune.pareto:
        return {name: _value(i) for i, name in enumerate(tune.objectives)}
    label = (
        tune.objectives[0]
        if tune.weights is None
        else " + ".join(f"{w:g} {n}" for w, n in zip(tune.weights, tune.objectives, strict=True))
    )
    return {label: _value(0)}


def _value(index: int) -> Callable[[FrozenTrial], float]:
    """A trial's value number `index`."""
    return lambda trial: float(trial.values[index])


def _write_design(prepared: PreparedTune, choice: Choice, file: str) -> Path:
    problem = prepared.problem
    config = design_config(problem.config, prepared.validation_sweep, choice.trial.user_attrs[DESIGN], problem.space.replaced)
    document = config.model_dump(exclude_none=True)
    document["name"] = f"{prepared.file.name}, tuned"
    document["description"] = (
        f"tuned by fotsm tune from {prepared.file.path.name} (trial {choice.trial.number}); "
        f"[sweep] holds fresh scenarios (seed {document['sweep']['seed']}) to validate it"
    )
    target = prepared.folder / file
    _io.write_text(target, config_toml(document))
    return target


def _sweep_folder(path: Path, folder: Path, removed: list[str]) -> Any:
    """The sweep of `path` into `folder`; a folder holding another design's sweep is emptied
    (its name added to `removed`)."""
    try:
        return prepare_sweep(path, folder)
    except ConfigurationError:
        if not (folder / MANIFEST).is_file():
            raise
        shutil.rmtree(folder)
        removed.append(f"{folder.name}/ (the validation sweep of another design)")
        return prepare_sweep(path, folder)


def remove_earlier(folder: Path, names: list[str], removed: list[str]) -> None:
    """Remove the files and folders `names` of an earlier tune's other outcome from `folder`,
    adding each one removed to `removed`."""
    for name in names:
        path = folder / name
        if path.is_dir() and (path / MANIFEST).is_file():
            shutil.rmtree(path)
            removed.append(f"{name}/")
        elif path.is_file():
            path.unlink()
            removed.append(name)


def validate(
    prepared: PreparedTune, tuned: Path, executor: InlineExecutor | DaskExecutor, removed: list[str] | None = None
) -> Validation:
    """Sweep the tuned design and the starting design over the validation scenarios; score both."""
    problem = prepared.problem
    start_file = prepared.folder / START
    start_config = design_config(problem.config, prepared.validation_sweep)
    scores = {}
    for name, path, folder in (
        (VALIDATION, tuned, prepared.folder / VALIDATION),
        (VALIDATION_START, start_file, prepared.folder / VALIDATION_START),
    ):
        if path is start_file:
            _io.write_text(path, config_toml(start_config.model_dump(exclude_none=True)))
        sweep = _sweep_folder(path, folder, [] if removed is None else removed)
        summary = run_sweep(sweep, executor)
        table = read_results(folder / "results.csv")
        scenarios = {**table, "ok": table["outcome"] == Status.OK.outcome}
        scores[name] = (score(scenarios, problem.tune.constraints, problem.tune.statistic, problem.horizon), summary)
    (tuned_score, summary), (start_score, start_summary) = scores[VALIDATION], scores[VALIDATION_START]
    outcomes = {"tuned": scenario_outcomes(summary), "start": scenario_outcomes(start_summary)}
    return Validation(summary["trajectories"], summary["seed"], tuned_score, start_score, outcomes)


def run_tune(
    prepared: PreparedTune,
    executor: InlineExecutor | DaskExecutor,
    trials: int | None = None,
    on_trial: Callable[[FrozenTrial], None] | None = None,
    on_start: Callable[[int], None] | None = None,
) -> TuneOutcome:
    """Run the trials still missing (to [tune] trials, or `trials`), choose, validate, report.

    `on_start(done)` is called once the executor is ready, with the trials already complete;
    `on_trial` after each trial is told. Interrupted, the study keeps every trial told so far:
    running the same tune again resumes from there.
    """
    problem, tune = prepared.problem, prepared.problem.tune
    total = tune.trials if trials is None else trials
    study = open_study(problem, prepared.storage, prepared.study_name)
    start = problem.score(problem.starting_metrics())
    seed_start(study, problem, starting_values(problem.config))
    done_before = len(completed(study))
    started = time.perf_counter()
    with executor:
        if on_start is not None:
            on_start(done_before)
        ran = run_trials(study, problem, executor, total, on_trial)
        elapsed = time.perf_counter() - started
        trials_done = completed(study)
        choice = choose(trials_done, tune.pareto)
        validation = None
        removed: list[str] = []
        if choice.feasible:
            remove_earlier(prepared.folder, [LEAST_INFEASIBLE], removed)
            validation = validate(prepared, _write_design(prepared, choice, TUNED), executor, removed)
        else:
            remove_earlier(prepared.folder, [TUNED, START, VALIDATION, VALIDATION_START], removed)
            _write_design(prepared, choice, LEAST_INFEASIBLE)
    figures = _write_figures(prepared, study, trials_done, choice, start)
    timing = {
        "where": executor.description if ran else "nothing left to run",
        "trials_run_now": ran,
        "resumed_from": done_before,
        "wall_time": elapsed,
        "trials_per_second": ran / elapsed if ran and elapsed > 0 else None,
    }
    feasible = sum(score_of(trial).feasible for trial in trials_done)
    summary = _summary(prepared, choice, start, validation, len(trials_done), timing, figures, feasible)
    summary["removed"] = removed
    write_report(prepared.folder, summary, tune.constraints)
    _io.write_text(prepared.folder / "summary.json", json.dumps(summary, indent=2, default=_plain) + "\n")
    return TuneOutcome(choice, start, validation, summary)


def _write_figures(
    prepared: PreparedTune, study: optuna.Study, trials: list[FrozenTrial], choice: Choice, start: Score
) -> dict[str, str]:
    title = f"{prepared.file.name}: {len(trials)} trials"
    targets = _targets(prepared.problem)
    files = {"front": "front.png", "history": "history.png", "importances": "importances.png"}
    _io.save_figure(front_figure(trials, choice.trial, start, title), prepared.folder / files["front"], dpi=110)
    _io.save_figure(history_figure(trials, targets, title), prepared.folder / files["history"], dpi=110)
    found = {label: importances(study, target) for label, target in targets.items()}
    _io.save_figure(importance_figure(found, title), prepared.folder / files["importances"], dpi=110)
    return files


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"cannot write {type(value).__name__} to JSON")


def _summary(
    prepared: PreparedTune,
    choice: Choice,
    start: Score,
    validation: Validation | None,
    n_trials: int,
    timing: dict[str, Any],
    figures: dict[str, str],
    n_feasible: int = 0,
) -> dict[str, Any]:
    problem, tune = prepared.problem, prepared.problem.tune
    return {
        "name": prepared.file.name,
        "file": str(prepared.file.path),
        "folder": str(prepared.folder),
        "storage": prepared.storage,
        "study": prepared.study_name,
        "scenarios": problem.n_scenarios,
        "trials": n_trials,
        "feasible_trials": n_feasible,
        "sampler": sampler_name(tune),
        "seed": tune.seed,
        "objectives": list(tune.objectives),
        "weights": tune.weights,
        "statistic": tune.statistic,
        "constraints": tune.constraints.model_dump(exclude_none=True),
        "free": {f.name: [[d.low, d.high] for d in f.dimensions] for f in problem.space.free},
        "scale": {name: table.scale for name, table in tune.free.items()},
        "start": {"design": {f.name: starting_values(problem.config).get(f.name) for f in problem.space.free}, **start.as_dict()},
        "chosen": {
            "trial": choice.trial.number,
            "feasible": choice.feasible,
            "design": choice.trial.user_attrs[DESIGN],
            "value": list(choice.trial.values),
            **score_of(choice.trial).as_dict(),
        },
        "validation": None if validation is None else validation.as_dict(),
        "tuned_file": TUNED if choice.feasible else LEAST_INFEASIBLE,
        "figures": figures,
        "run": timing,
    }
