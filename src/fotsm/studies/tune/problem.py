"""The tuning problem: the scenarios every candidate is scored on, and scoring one candidate.

The scenarios are the trajectories of the file's [sweep] table, drawn by the sweep's own
sampler (`fotsm.sweeps.sampling`, through `Study`): x0, the plant's parameters, the
disturbance, and any other field a sweep can vary, so every candidate meets the same N
scenarios. A candidate is a set of controller parameters; `Study.run_values` builds its law's
parameters and runs all N scenarios in one call of the compiled batch kernel. The law kernel
itself is the same for every candidate (`Study` refuses a parameter that would change it),
so gains are runtime parameters and no trial compiles anything.

A Dask worker rebuilds the problem from the validated configuration once per process
(`problem_for`), as sweep tasks do.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from fractions import Fraction
from typing import Any

import numpy as np

from fotsm.catalog.controllers import controller_kind
from fotsm.errors import ConfigurationError
from fotsm.files.experiment_file import located
from fotsm.files.experiment_schema import ExperimentConfig, TuneTable
from fotsm.kernels.status import Status
from fotsm.manifold.hurwitz import closed_loop_poles
from fotsm.simulation.batch import BAND, CHATTERING, ENERGY, MAX_U, STATUS, T_CONV
from fotsm.studies.sweep.study import Study, controller_address
from fotsm.studies.tune.scoring import Scenarios, Score, score
from fotsm.studies.tune.space import SearchSpace


def given_parameters(config: ExperimentConfig) -> dict[str, Any]:
    """The controller parameters the file gives: [controller] besides `kind`, then [network]."""
    return {**config.controller.parameters(), **(config.network.parameters() if config.network else {})}


def _number(value: Any) -> Any:
    """A file's value as a float (a fraction given as text too), or a list of floats."""
    if isinstance(value, list):
        return [_number(v) for v in value]
    if isinstance(value, str):
        try:
            return float(Fraction(value))
        except (ValueError, ZeroDivisionError):
            return value
    return float(value) if isinstance(value, int | float) and not isinstance(value, bool) else value


def starting_values(config: ExperimentConfig) -> dict[str, Any]:
    """The file's own values of the controller parameters (as numbers), with the poles of its
    beta (Eq. 2), or of a surface's c, when they are real."""
    values = {name: _number(value) for name, value in given_parameters(config).items()}
    gains = values.get(controller_kind(config.controller.kind).alternatives.get("poles", ""))
    if "poles" not in values and isinstance(gains, list):
        roots = closed_loop_poles(gains)
        if np.all(np.abs(roots.imag) <= 1e-9 * max(1.0, float(np.max(np.abs(roots))))):
            values["poles"] = [float(r) for r in np.sort(roots.real)]
    return values


def _sweep_of(config: ExperimentConfig, tune: TuneTable) -> dict[str, Any]:
    if config.sweep is None:
        raise ConfigurationError("a [tune] table needs a [sweep] table: its trajectories and distributions are the scenarios")
    sweep = config.sweep.model_dump(exclude_none=True)
    if tune.constraints.deadline is not None:
        sweep["deadline"] = tune.constraints.deadline
    for name in tune.free:
        if name in config.sweep.controller or name in config.sweep.network:
            raise ConfigurationError(f"tune.free.{name}: {name} is also swept in [sweep]; tune it or sweep it, not both")
    return sweep


def design_config(
    config: ExperimentConfig,
    sweep: Mapping[str, Any] | None,
    design: Mapping[str, Any] | None = None,
    replaced: tuple[str, ...] = (),
) -> ExperimentConfig:
    """The file with the controller parameters `design` (the names `replaced` removed first;
    the file's own controller if None), the [sweep] table `sweep` (none if None), no [tune]."""
    document = config.model_dump(exclude_none=True, exclude={"tune", "sweep"})
    for name in replaced:
        document["controller"].pop(name, None)
    network = document.get("network", {})
    for name, value in (design or {}).items():
        document["network" if name in network else "controller"][name] = value
    if sweep is not None:
        document["sweep"] = dict(sweep)
    return ExperimentConfig.model_validate(document)


class TuneProblem:
    """The scenarios of a file with [tune] and [sweep] tables, and the scoring of candidates."""

    def __init__(self, config: ExperimentConfig, name: str = "tune") -> None:
        if config.tune is None:
            raise ConfigurationError(
                "the file has no [tune] table: add one (free parameters, objectives, constraints) to tune it"
            )
        self.config, self.tune = config, config.tune
        self.sweep = _sweep_of(config, self.tune)
        for free in self.tune.free:
            with located(f"tune.free.{free}"):
                if controller_address(config, "controller", free).annotation is int:
                    raise ConfigurationError(f"{free} is an integer; a tune searches real numbers (sweep it on a grid)")
        self.space = SearchSpace(self.tune, starting_values(config), controller_kind(config.controller.kind).alternatives)
        with located("tune.free"):
            self.study = Study(design_config(config, self.sweep, self.space.midpoint(), self.space.replaced), name)
        self.horizon = self.study.experiment.T
        self.values = self.study.sample(0, self.study.n_trajectories)
        self.config_json = config.model_dump_json()

    @property
    def n_scenarios(self) -> int:
        """N: the scenarios every candidate runs."""
        return self.study.n_trajectories

    def check(self) -> None:
        """Build the controller at both ends of every free parameter's range (the others at
        their midpoints) and run one scenario: a parameter the controller does not have, or a
        value it refuses, is reported now."""
        for name, end, design in self.space.ends():
            shown = design[name]
            with located(f"tune.free.{name}: at {name} = {shown} (the {end} end of its range)"):
                self.study.parts_for(design)
        self.study.check()

    def metrics(self, design: Mapping[str, Any]) -> np.ndarray:
        """The batch kernel's metrics (`METRICS`) of every scenario under `design`."""
        return self.study.run_values(self.values, design)

    def starting_metrics(self) -> np.ndarray:
        """The metrics of every scenario under the file's own controller (the starting design)."""
        return Study(design_config(self.config, self.sweep), "start").run_values(self.values)

    def scenarios(self, metrics: np.ndarray) -> Scenarios:
        """The per-scenario columns that scoring reads."""
        return scenario_columns(metrics, self.study.succeeded(metrics))

    def score(self, metrics: np.ndarray) -> Score:
        """The score of a design from its scenarios' metrics."""
        return score(self.scenarios(metrics), self.tune.constraints, self.tune.statistic, self.horizon)


def scenario_columns(metrics: np.ndarray, converged: np.ndarray) -> Scenarios:
    """The scoring columns of batch-kernel metrics."""
    return {
        "t_conv": metrics[:, T_CONV],
        "residual_band": metrics[:, BAND],
        "chattering": metrics[:, CHATTERING],
        "max_abs_u": metrics[:, MAX_U],
        "energy": metrics[:, ENERGY],
        "ok": metrics[:, STATUS] == Status.OK,
        "converged": converged,
    }


@functools.lru_cache(maxsize=4)
def problem_for(config_json: str) -> TuneProblem:
    """The problem of a configuration, built once per process (a worker's cache)."""
    return TuneProblem(ExperimentConfig.model_validate_json(config_json))


def evaluate(config_json: str, design: Mapping[str, Any]) -> np.ndarray:
    """The metrics of every scenario under `design`: the task a Dask worker runs."""
    return problem_for(config_json).metrics(design)
