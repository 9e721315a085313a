"""The optimisation: an optuna study, its sampler, and trials asked, scored and told.

- Samplers: TPE (the default for one objective), CMA-ES (one objective), NSGA-II (the default
  for several objectives, a Pareto front), random. Each trial is asked of a sampler seeded
  afresh from ([tune] seed, the trial's position): its candidate is a function of the seed,
  its position and the trials before it, never of how the run went (when trials finished, where
  a run stopped).
- Constraints go to TPE and NSGA-II as each trial's constraints (`Trial.set_constraint`,
  c <= 0 when met, see `scoring`). CMA-ES takes none: it minimises the objective plus
  `PENALTY` times the total violation.
- The study lives in a database (SQLite under the output folder by default, any optuna storage
  URL to share one between machines) under a name made from the file's hash, [tune] trials
  excluded: running the same file again resumes it, and raising `trials` continues it.
- Trials are asked in batches of [tune] `batch` (default: the executor's workers): the trials
  at positions kB .. (k + 1)B - 1 are asked one after the other (TPE counts those in flight as
  its constant liar), scored as tasks on the executor and told as they finish; batch k + 1 is
  asked once batch k is told. So the trials, and the design chosen, depend on the file alone
  (seed and batch), not on the number of workers or their timing.
- A run that stops (Ctrl-C, kill -9, a lost machine) leaves its trials in flight RUNNING; the
  next run on the study scores them again under their own numbers, with the same parameters
  (`stale_trials`), and a trial it stopped while asking (its parameters incomplete) is marked
  failed and asked again at the same position. The resumed study so holds what an
  uninterrupted one holds, and chooses the same design. Ctrl-C is held off while a trial is
  asked or told, so none is left half told.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import signal
import socket
import threading
import warnings
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from functools import partial
from typing import Any, Literal

import numpy as np
import optuna
from optuna.trial import FrozenTrial, TrialState

from fotsm._io import process_alive
from fotsm.errors import ConfigurationError, OutputError, RepairWarning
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
    """The study in `storage` (created, or loaded to resume); each trial is asked of a sampler
    seeded for its position (`run_trials`)."""
    tune = problem.tune
    directions: list[Literal["minimize", "maximize"]] = ["minimize"] * (len(tune.objectives) if tune.pareto else 1)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            study = optuna.create_study(storage=storage, study_name=name, directions=directions, load_if_exists=True)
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


def positioned(study: optuna.Study) -> list[FrozenTrial]:
    """The trials that hold a position, in order: all but the failed ones (and those waiting)."""
    return study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.RUNNING, TrialState.PRUNED))


def trial_seed(seed: int, position: int) -> int:
    """The seed of the sampler that asks the trial at `position` (0, 1, ...) of a study of `seed`."""
    return int(np.random.SeedSequence([seed, position]).generate_state(1)[0])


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


RUNNER = "runner"


def runner() -> str:
    """Who runs a trial: host and process, recorded on each trial asked (`RUNNER`)."""
    return f"{socket.gethostname()}:{os.getpid()}"


def stale_trials(study: optuna.Study, sole: bool) -> list[FrozenTrial]:
    """The RUNNING trials no run is scoring: all of them when this run is the study's `sole`
    user (its own storage, in a locked folder); on a shared storage, those whose runner was a
    process of this host that has ended (or is this one: no trial is in flight here yet)."""
    running = study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
    if sole:
        return running
    host = socket.gethostname()
    found = []
    for trial in running:
        name, _, pid = str(trial.user_attrs.get(RUNNER, "")).rpartition(":")
        if name == host and pid.isdecimal() and (int(pid) == os.getpid() or not process_alive(int(pid))):
            found.append(trial)
    return found


def adopt_stale(study: optuna.Study, problem: TuneProblem, sole: bool) -> dict[int, optuna.Trial]:
    """The stale trials (`stale_trials`) with all their parameters, to be scored again; one
    stopped while it was asked is marked failed (its fixed parameters, the starting design,
    queued again), so that its position is asked again. Says what it did (`RepairWarning`)."""
    names = set(problem.space.distributions())
    adopted: dict[int, optuna.Trial] = {}
    failed = []
    for frozen in stale_trials(study, sole):
        if set(frozen.params) == names:
            adopted[frozen.number] = optuna.trial.Trial(study, frozen._trial_id)
            continue
        fixed = frozen.system_attrs.get("fixed_params")
        if fixed:
            study.enqueue_trial(fixed)
        study.tell(frozen.number, state=TrialState.FAIL)
        failed.append(frozen.number)
    if adopted or failed:
        parts = []
        if adopted:
            parts.append(f"{len(adopted)} trial(s) left running by a stopped run are scored again ({_numbers(adopted)})")
        if failed:
            parts.append(f"{len(failed)} stopped while being asked are marked failed and asked again ({_numbers(failed)})")
        warnings.warn(f"the study {study.study_name!r}: {'; '.join(parts)}", RepairWarning, stacklevel=3)
    return adopted


def _numbers(numbers: Iterable[int]) -> str:
    listed = sorted(numbers)
    return "trial " + ", ".join(map(str, listed[:5])) + (f" and {len(listed) - 5} more" if len(listed) > 5 else "")


def run_trials(
    study: optuna.Study,
    problem: TuneProblem,
    executor: InlineExecutor | DaskExecutor,
    total: int,
    on_trial: Callable[[FrozenTrial], None] | None = None,
    sole: bool = True,
) -> int:
    """Ask, score and tell trials until `total` are complete, in batches (see the module);
    the number scored now. `sole`: this run is the study's only user (see `stale_trials`)."""
    space, tune = problem.space, problem.tune
    batch = tune.batch or executor.slots
    with recording(study):
        in_flight = adopt_stale(study, problem, sole)
    ran = 0
    while True:
        with recording(study):
            if len(completed(study)) >= total:
                return ran
            position = len(positioned(study))
            boundary = -(-position // batch) * batch  # the end of the batch that holds `position`
            if boundary == position and not in_flight:
                boundary += batch
            for at in range(position, min(boundary, total)):
                study.sampler = make_sampler(tune, trial_seed(tune.seed, at))
                trial = study.ask(space.distributions())
                if not sole:  # on a shared storage, who runs it (see `stale_trials`)
                    trial.set_user_attr(RUNNER, runner())
                in_flight[trial.number] = trial
        if not in_flight:
            return ran  # the positions left are in flight elsewhere (a shared storage)
        candidates = [Candidate(number, space.overrides(trial.params)) for number, trial in sorted(in_flight.items())]
        for candidate, metrics in executor.map_unordered(partial(_score_task, problem.config_json), iter(candidates)):
            result = problem.score(metrics)
            with recording(study):
                trial = in_flight[candidate.number]
                trial.set_user_attr(SCORE, result.as_dict())
                trial.set_user_attr(DESIGN, candidate.design)
                for name, value in result.constraints.items():
                    trial.set_constraint(name, value)
                frozen = study.tell(trial, objective(tune, result))
                del in_flight[candidate.number]
            ran += 1
            if on_trial is not None:
                on_trial(frozen)


@contextlib.contextmanager
def recording(study: optuna.Study) -> Iterator[None]:
    """A block of writes to the study's storage: Ctrl-C held off until it is done
    (`interrupts_deferred`), and a storage that fails (a database that cannot be written) one
    `OutputError` naming it and the reason."""
    try:
        with interrupts_deferred(), warnings.catch_warnings():
            # a trial scored again after a stopped run may hold its constraints already: the same values
            warnings.filterwarnings("ignore", "The constraint value is ignored", UserWarning)
            yield
    except (optuna.exceptions.StorageInternalError, OSError) as error:
        raise storage_error(study, error) from None
    except Exception as error:
        if type(error).__module__.startswith("sqlalchemy"):
            raise storage_error(study, error) from None
        raise


def storage_error(study: optuna.Study, error: BaseException) -> OutputError:
    """A storage that failed during the trials, as one line naming it and the first cause
    (the database's own words, such as "database or disk is full")."""
    storage = study._storage
    url = getattr(getattr(storage, "_backend", storage), "url", None) or type(storage).__name__
    cause = error
    while cause.__cause__ is not None:
        cause = cause.__cause__
    reason = str(getattr(cause, "orig", None) or cause).splitlines()[0]
    return OutputError(f"cannot write the study storage {str(url)!r}: {reason}; the trials told so far are kept")


@contextlib.contextmanager
def interrupts_deferred() -> Iterator[None]:
    """Hold off Ctrl-C (SIGINT) until the block is done, then raise it: a trial is asked, or
    told, as a whole, so none is left half recorded in the storage. (Only the main thread
    receives signals; elsewhere the block runs as it is.)"""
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
