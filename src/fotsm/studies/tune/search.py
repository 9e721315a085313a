"""The optimisation: an optuna study, its sampler, and trials asked, scored and told.

- Samplers: TPE (the default for one objective), CMA-ES (one objective), NSGA-II (the default
  for several objectives, a Pareto front), random; each seeded by [tune] seed plus the number
  of trials the study already holds, so a resumed study does not draw its first candidates again.
- Constraints go to TPE and NSGA-II as each trial's constraints (`Trial.set_constraint`,
  c <= 0 when met, see `scoring`). CMA-ES takes none: it minimises the objective plus
  `PENALTY` times the total violation.
- The study lives in a database (SQLite under the output folder by default, any optuna storage
  URL to share one between machines) under a name made from the file's hash, [tune] trials
  excluded: running the same file again resumes it, and raising `trials` continues it.
- Trials are asked one at a time and scored as tasks on the executor, as many in flight as it
  has workers; each is told as soon as it is scored. Interrupted, the trials in flight are told
  FAIL (they do not count), so a resumed study runs exactly the trials still missing; Ctrl-C
  is held off while a trial is asked or told, so none is left half recorded.
"""

from __future__ import annotations

import contextlib
import hashlib
import signal
import threading
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import partial
from typing import Any, Literal

import numpy as np
import optuna
from optuna.trial import FrozenTrial, TrialState

from fotsm.errors import ConfigurationError
from fotsm.files.experiment_schema import ExperimentConfig, TuneTable
from fotsm.studies.sweep.execution import DaskExecutor, InlineExecutor
from fotsm.studies.tune.problem import TuneProblem, evaluate
from fotsm.studies.tune.scoring import Score
from fotsm.studies.tune.selection import DESIGN, SCORE

PENALTY = 1e3


def objective(tune: TuneTable, result: Score) -> list[float]:
    """What optuna minimises: each objective (a Pareto front), or their weighted sum."""
    values = [result.objectives[name] for name in tune.objectives]
    if tune.pareto:
        return values
    weights = tune.weights or [1.0]
    total = float(np.dot(weights, values))
    return [total + PENALTY * result.violation if sampler_name(tune) == "cmaes" else total]


def sampler_name(tune: TuneTable) -> str:
    """The sampler [tune] names, else TPE for one objective and NSGA-II for a Pareto front."""
    return tune.sampler or ("nsga2" if tune.pareto else "tpe")


def make_sampler(tune: TuneTable, seed: int) -> optuna.samplers.BaseSampler:
    """The seeded sampler of [tune]."""
    name = sampler_name(tune)
    if name == "tpe":
        return optuna.samplers.TPESampler(seed=seed, multivariate=True, constant_liar=True)
    if name == "nsga2":
        return optuna.samplers.NSGAIISampler(seed=seed)
    if name == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    return optuna.samplers.RandomSampler(seed=seed)


def study_name(config: ExperimentConfig, name: str) -> str:
    """The study's name: the file's name and a hash of everything but [tune] trials."""
    identity = config.model_dump_json(exclude={"tune": {"trials"}})
    return f"{name}-{hashlib.sha256(identity.encode('utf-8')).hexdigest()[:12]}"


def open_study(problem: TuneProblem, storage: str, name: str) -> optuna.Study:
    """The study in `storage` (created, or loaded to resume), its sampler seeded afresh."""
    tune = problem.tune
    directions: list[Literal["minimize", "maximize"]] = ["minimize"] * (len(tune.objectives) if tune.pareto else 1)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            study = optuna.create_study(storage=storage, study_name=name, directions=directions, load_if_exists=True)
            study.sampler = make_sampler(tune, tune.seed + len(study.trials))
    except (optuna.exceptions.OptunaError, ImportError, ValueError, OSError) as error:
        raise ConfigurationError(f"cannot open the study storage {storage!r}: {str(error).splitlines()[0]}") from None
    except Exception as error:  # sqlalchemy's errors for an unwritable or unreachable database
        if type(error).__module__.startswith("sqlalchemy"):
            raise ConfigurationError(f"cannot open the study storage {storage!r}: {str(error).splitlines()[0]}") from None
        raise
    return study


def completed(study: optuna.Study) -> list[FrozenTrial]:
    """The trials scored and told (those that count towards [tune] trials)."""
    return study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))


@dataclass(frozen=True)
class Candidate:
    """A trial in flight: its number and the controller parameters it tries."""

    number: int
    design: dict[str, Any]


def _score_task(config_json: str, candidate: Candidate) -> np.ndarray:
    return evaluate(config_json, candidate.design)


def seed_start(study: optuna.Study, problem: TuneProblem, start: dict[str, Any]) -> None:
    """A new study tries the starting design first, when it lies within the bounds."""
    params = problem.space.params_of(start)
    if not study.trials and params is not None:
        study.enqueue_trial(params)


def run_trials(
    study: optuna.Study,
    problem: TuneProblem,
    executor: InlineExecutor | DaskExecutor,
    total: int,
    on_trial: Callable[[FrozenTrial], None] | None = None,
) -> int:
    """Ask, score and tell trials until `total` are complete; the number run now."""
    space, tune = problem.space, problem.tune
    missing = total - len(completed(study))
    in_flight: dict[int, optuna.Trial] = {}

    def candidates() -> Iterator[Candidate]:
        for _ in range(missing):
            with interrupts_deferred():
                trial = study.ask(space.distributions())
                in_flight[trial.number] = trial
            yield Candidate(trial.number, space.overrides(trial.params))

    ran = 0
    try:
        for candidate, metrics in executor.map_unordered(partial(_score_task, problem.config_json), candidates()):
            result = problem.score(metrics)
            with interrupts_deferred():
                trial = in_flight.pop(candidate.number)
                trial.set_user_attr(SCORE, result.as_dict())
                trial.set_user_attr(DESIGN, candidate.design)
                for name, value in result.constraints.items():
                    trial.set_constraint(name, value)
                frozen = study.tell(trial, objective(tune, result))
            ran += 1
            if on_trial is not None:
                on_trial(frozen)
    finally:
        with interrupts_deferred():
            for trial in in_flight.values():
                study.tell(trial, state=TrialState.FAIL)
    return ran


@contextlib.contextmanager
def interrupts_deferred() -> Iterator[None]:
    """Hold off Ctrl-C (SIGINT) until the block is done, then raise it: a trial is asked and
    recorded as in flight, or told, as a whole, so none is left RUNNING in the storage.
    (Only the main thread receives signals; elsewhere the block runs as it is.)"""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda number, frame: received.append(number))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if received:
        raise KeyboardInterrupt
