"""A sweep of an experiment file: its trajectories, their parameters, and chunks of them run by
the batch kernel.

A `Study` is built from the file's validated configuration alone, so a Dask worker rebuilds it
from that configuration (`run_chunk`) rather than receiving compiled functions, which do not
pickle. What a trajectory varies lands where the batch kernel reads it: x0 in its row of x0s,
a system parameter (of [system.parameters], or a builtin plant's named one) in its entries of
the row of the plant's parameters, a controller or network parameter in
the law's parameters and initial state of a controller built for that row (by the registry,
memoised per distinct value). The controller's model (model-based) stays at the file's
nominal parameters: a sweep of the plant's parameters studies robustness to model error.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import math
import threading
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from fotsm._version import __version__
from fotsm.catalog.controllers import controller_kind
from fotsm.controllers.base import LawParts
from fotsm.controllers.design import Plain
from fotsm.controllers.fields import NETWORK
from fotsm.controllers.joint.tracking import tracking_reference
from fotsm.errors import AdmissibilityWarning, ConfigurationError
from fotsm.files.experiment_file import (
    MODEL_PARAMETERS,
    actuator_model,
    build_experiment,
    controller_parameters,
    located,
    make_controller,
    sensor_model,
)
from fotsm.files.experiment_schema import ExperimentConfig, Grid, not_a_controller_parameter
from fotsm.kernels.status import Status
from fotsm.simulation.batch import BAND, METRICS, STATUS, T_CONV, BatchRun
from fotsm.studies.sweep.sampling import (
    SweptParameter,
    check_samplable,
    grid_size,
    range_end_names,
    sample,
    sample_range,
)
from fotsm.systems.base import parameter_entries

#: About this many samples per task (0.3 s at 150 ns a sample): far more than scheduling costs.
SAMPLES_PER_CHUNK = 2_000_000
MAX_CHUNK = 10_000
#: The controllers built per distinct parameter values that a study keeps (a tuner meets many).
MEMO_LIMIT = 100_000
CONTROLLER_SECTIONS = ("controller.", "network.")
#: `warnings.catch_warnings` changes the process's filters: one thread at a time.
_WARNING_FILTERS = threading.Lock()
LOOP_SECTIONS = ("sensor.", "actuator.")


@dataclass(frozen=True)
class ChunkResult:
    """Trajectories start .. start + len(values) - 1: their parameters and metrics (`METRICS`)."""

    index: int
    start: int
    values: np.ndarray
    metrics: np.ndarray


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _numeric_base(section: str, name: str, value: Any) -> Any:
    """The file's value of a swept controller parameter, as a number or a list of numbers."""
    if isinstance(value, str) and name not in MODEL_PARAMETERS:
        with contextlib.suppress(ValueError, ZeroDivisionError):
            return float(Fraction(value))
    if value is None or _is_number(value) or (isinstance(value, list) and all(_is_number(v) for v in value)):
        return value
    raise ConfigurationError(
        f"sweep.{section}.{name}: the file's {section}.{name} = {value!r} is not a number or a list of numbers"
    )


def controller_address(config: ExperimentConfig, section: str, name: str) -> Plain:
    """The plain parameter `name` of the file's controller that [sweep.controller.NAME] (or
    [sweep.network.NAME], [tune.free.NAME]) varies: one of the kind's runtime parameters, the
    numbers laid into its law's packed rows (`ControllerKind.runtime`); anything else is
    refused naming the ones it may vary."""
    kind = controller_kind(config.controller.kind)
    hint = not_a_controller_parameter(name)
    if hint is not None:
        raise ConfigurationError(hint)
    network = {plain.name for plain in NETWORK.names}
    varied = [plain for plain in kind.parameters if plain.runtime and (section != "network" or plain.name in network)]
    found = next((plain for plain in varied if plain.name == name), None)
    if found is not None:
        return found
    if section == "network" and not network & kind.allowed:
        raise ConfigurationError(f"controller {kind.name!r} has no network (Eq. 5) to vary")
    why = (
        f"{name} is not a number laid into the law's packed parameters (varying it changes the law or its sizes)"
        if name in kind.allowed
        else f"{name} is not a parameter of controller {kind.name!r}"
    )
    where = "[network]" if section == "network" else "[controller]"
    raise ConfigurationError(f"{why}; the {where} numbers it may vary are {', '.join(p.name for p in varied)}")


def plant_parameter_entries(config: ExperimentConfig, plant: Any, name: str) -> tuple[int, ...]:
    """The entries of the plant's params that `[sweep.system.parameters.NAME]` sets: the named
    parameters of [system.parameters], or of the builtin plant (`NamedParameters`)."""
    builtin = config.system.builtin
    where = "[system.parameters]" if builtin is None else f"the builtin plant {builtin!r}"
    with located(f"sweep.system.parameters.{name}"):
        return parameter_entries(plant, name, where)


def swept_parameters(config: ExperimentConfig, plant: Any) -> list[SweptParameter]:
    """What the [sweep] table varies, in the file's order, each checked against the file and
    its plant (built from it); a plant parameter's nominal value is the plant's."""
    spec, system = config.sweep, config.system
    assert spec is not None
    found: list[SweptParameter] = []
    if spec.system.x0 is not None:
        found.append(SweptParameter("system.x0", list(system.x0), len(system.x0), spec.system.x0))
    for name, distribution in spec.system.parameters.items():
        nominal = float(plant.params[plant_parameter_entries(config, plant, name)[0]])
        found.append(SweptParameter(f"system.parameters.{name}", nominal, 1, distribution))
    sections = (
        ("controller", spec.controller, config.controller.parameters()),
        ("network", spec.network, config.network.parameters() if config.network else {}),
        ("sensor", spec.sensor, sensor_model(config).__dict__),
        ("actuator", spec.actuator, actuator_model(config).__dict__),
    )
    for section, table, given in sections:
        for name, distribution in table.items():
            if section in ("sensor", "actuator") and name not in given:
                raise ConfigurationError(
                    f"sweep.{section}.{name}: [{section}] has no field {name!r}; its fields: {', '.join(given)}"
                )
            if section in ("controller", "network"):
                with located(f"sweep.{section}.{name}"):
                    _check_integer(controller_address(config, section, name), distribution)
            base = _numeric_base(section, name, _listed(given.get(name)))
            size = len(base) if isinstance(base, list) else 1 if base is not None else _widest(distribution)
            found.append(SweptParameter(f"{section}.{name}", base, size, distribution))
    for parameter in found:
        try:
            check_samplable(parameter)
        except ValueError as error:
            raise ConfigurationError(f"sweep.{parameter.path}: {error}") from None
    return found


def _check_integer(plain: Plain, distribution: Any) -> None:
    """Refuse draws that are not whole numbers for an integer parameter (the exponents p, q)."""
    if plain.annotation is not int:
        return
    if isinstance(distribution, Grid):
        rows = distribution.values or [
            np.linspace(a, b, distribution.num).tolist()  # type: ignore[arg-type]
            for a, b in zip(distribution.start, distribution.stop, strict=True)  # type: ignore[arg-type]
        ]
        if all(float(v).is_integer() for row in rows for v in row):
            return
    raise ConfigurationError(f"{plain.name} is an integer: give a grid of whole numbers")


def _listed(value: Any) -> Any:
    """A loop model's tuple of per-entry values as the list a file gives."""
    return list(value) if isinstance(value, tuple) else value


def _widest(distribution: Any) -> int:
    """The number of components a distribution gives when the file has no value to follow."""
    if isinstance(distribution, Grid) and distribution.values is not None:
        return len(distribution.values)
    return max((len(v) for v in distribution.model_dump().values() if isinstance(v, list)), default=1)


def _chunk_size(spec_size: int | None, n_samples: int, n_trajectories: int) -> int:
    size = spec_size or max(1, min(MAX_CHUNK, math.ceil(SAMPLES_PER_CHUNK / n_samples)))
    return min(size, n_trajectories)


class Study:
    """The sweep of a validated configuration (which must have a [sweep] table)."""

    def __init__(self, config: ExperimentConfig, name: str = "sweep") -> None:
        if config.sweep is None:
            raise ConfigurationError("the file has no [sweep] table: add one (trajectories, seed, distributions) to sweep it")
        self.config, self.spec = config, config.sweep
        self.experiment = build_experiment(config, name)
        self.plant = self.experiment.plant
        self.parameters = swept_parameters(config, self.plant)
        if not self.parameters:
            raise ConfigurationError(
                "[sweep] varies nothing: give a distribution in [sweep.system.x0], [sweep.system.parameters.NAME], "
                "[sweep.controller.NAME], [sweep.network.NAME], [sweep.sensor.NAME] or [sweep.actuator.NAME]"
            )
        self.base_params = controller_parameters(config, self.plant)
        self.base_parts = self.experiment.controller.law_parts()
        self.n_trajectories = self._count()
        self.batch = BatchRun(
            self.experiment,
            self.spec.tolerance,
            divergence_bound=config.simulation.divergence_bound,
            reference=tracking_reference(self.experiment.controller),
            exact=self.spec.exact,
        )
        self.chunk_size = _chunk_size(self.spec.chunk_size, self.batch.n_samples, self.n_trajectories)
        self.n_chunks = math.ceil(self.n_trajectories / self.chunk_size)
        self.columns = tuple(column for parameter in self.parameters for column in parameter.columns)
        for column in self.spec.heatmap or ():
            if column not in self.columns:
                raise ConfigurationError(
                    f"sweep.heatmap: {column!r} is not a swept column; the swept columns are {', '.join(self.columns)}"
                )
        self.config_json = config.model_dump_json(exclude={"tune"})  # a sweep does not depend on [tune]
        identity = f"{self.config_json}|{__version__}|{self.n_trajectories}|{self.chunk_size}"
        self.fingerprint = hashlib.sha256(identity.encode("utf-8")).hexdigest()
        self._parts_memo: dict[tuple[tuple[str, Any], ...], LawParts | str] = {}
        self._loop_memo: dict[tuple[str, tuple[float, ...]], np.ndarray | str] = {}

    def _count(self) -> int:
        points = grid_size(self.parameters)
        randomised = any(p.distribution.distribution != "grid" for p in self.parameters)
        given = self.spec.trajectories
        if given is None:
            if randomised:
                raise ConfigurationError("sweep.trajectories is required when a distribution is random (uniform, normal)")
            return points
        return given

    def bounds(self, index: int) -> tuple[int, int]:
        """The trajectories of chunk `index`: start, stop."""
        start = index * self.chunk_size
        return start, min(start + self.chunk_size, self.n_trajectories)

    def trajectories_in(self, indices: list[int]) -> int:
        """How many trajectories these chunks hold."""
        return sum(stop - start for start, stop in map(self.bounds, indices))

    def succeeded(self, metrics: np.ndarray) -> np.ndarray:
        """Converged: ran to the end, and within the tolerance by the deadline (else the end) for good."""
        deadline = math.inf if self.spec.deadline is None else self.spec.deadline
        t_conv = metrics[:, T_CONV]
        return (metrics[:, STATUS] == Status.OK) & np.isfinite(t_conv) & (t_conv <= deadline)

    def check(self) -> None:
        """Build the controller at both ends of each swept controller parameter's range, and run
        one trajectory: a value the controller refuses is reported now, before any result."""
        for parameter in self._controller_parameters():
            for end, bound in zip(range_end_names(parameter), sample_range(parameter), strict=True):
                name = parameter.path.split(".", 1)[1]
                value = parameter.plain(bound)
                with located(f"sweep.{parameter.path}: at {name} = {value} ({end})"):
                    self.parts_for({name: value})
        for parameter in self._loop_parameters():
            for end, bound in zip(("low", "high"), sample_range(parameter), strict=True):
                section, name = parameter.path.split(".", 1)
                value = parameter.plain(bound)
                with located(f"sweep.{parameter.path}: at {name} = {value} (the {end} end of its distribution)"):
                    self._loop_row(section, {name: value})
        self.batch.execute(self.experiment.x0)

    def _controller_parameters(self) -> list[SweptParameter]:
        return [p for p in self.parameters if p.path.startswith(CONTROLLER_SECTIONS)]

    def _loop_parameters(self) -> list[SweptParameter]:
        return [p for p in self.parameters if p.path.startswith(LOOP_SECTIONS)]

    def _loop_row(self, section: str, overrides: dict[str, Any]) -> np.ndarray:
        """The packed sensor or actuator of the file with some fields replaced."""
        if section == "sensor":
            return sensor_model(self.config, overrides).packed(self.plant.n_states)
        return actuator_model(self.config, overrides).packed(self.plant.n_inputs, self.experiment.Ts)

    def _loop_rows(self, values: np.ndarray, valid: np.ndarray) -> dict[str, np.ndarray]:
        """The batch kernel's rows of sensor and actuator parameters; rows refused turn invalid."""
        rows: dict[str, np.ndarray] = {}
        for section in ("sensor", "actuator"):
            swept = [(p, c) for p, c in self._columns() if p.path.startswith(section + ".")]
            if not swept:
                continue
            matrix = []
            for j in range(values.shape[0]):
                key = (section, tuple(v for _, c in swept for v in values[j, c]))
                if key not in self._loop_memo:
                    overrides = {p.path.split(".", 1)[1]: p.plain(values[j, c]) for p, c in swept}
                    try:
                        self._loop_memo[key] = self._loop_row(section, overrides)
                    except ConfigurationError as error:
                        self._loop_memo[key] = str(error)
                packed = self._loop_memo[key]
                if isinstance(packed, str):
                    valid[j] = False
                    packed = self._loop_row(section, {})
                matrix.append(packed)
            rows[f"{section}_params"] = np.array(matrix)
        return rows

    def _columns(self) -> list[tuple[SweptParameter, slice]]:
        """Each swept parameter with its columns in the sampled values."""
        found, column = [], 0
        for parameter in self.parameters:
            found.append((parameter, slice(column, column + len(parameter.columns))))
            column += len(parameter.columns)
        return found

    def parts_for(self, overrides: dict[str, Any]) -> LawParts:
        with _WARNING_FILTERS, warnings.catch_warnings():
            warnings.simplefilter("ignore", AdmissibilityWarning)
            parts = make_controller(self.config, self.plant, self.base_params, overrides).law_parts()
        base = self.base_parts
        if parts.law is not base.law or parts.prepare is not base.prepare:
            raise ConfigurationError(
                f"varying {', '.join(overrides)} changes the controller's law; a sweep can only vary its values"
            )
        for name in ("params", "initial_state", "prepare_params"):
            if getattr(parts, name).size != getattr(base, name).size:
                raise ConfigurationError(
                    f"varying {', '.join(overrides)} changes the size of the controller's {name} "
                    f"({getattr(base, name).size} -> {getattr(parts, name).size}); a sweep can only vary values that keep it"
                )
        return parts

    def _row_parts(self, overrides: dict[str, Any]) -> LawParts | str:
        """The law's parts for one trajectory, or the reason the controller refused its values."""
        key = tuple((name, tuple(value) if isinstance(value, list) else value) for name, value in overrides.items())
        if key not in self._parts_memo:
            if len(self._parts_memo) >= MEMO_LIMIT:
                self._parts_memo.clear()
            try:
                self._parts_memo[key] = self.parts_for(overrides)
            except ConfigurationError as error:
                self._parts_memo[key] = str(error)
        return self._parts_memo[key]

    def arrays(self, values: np.ndarray, fixed: Mapping[str, Any] | None = None) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """The batch kernel's per-trajectory rows for these values, and which rows are valid.

        `fixed` replaces controller parameters in every row (a tuner's candidate); the rows'
        own swept controller parameters are applied on top of it.
        """
        rows = values.shape[0]
        x0s = np.tile(self.experiment.x0, (rows, 1))
        plant_params = self.plant.params[None, :]
        controller: list[tuple[SweptParameter, slice]] = []
        for parameter, columns in self._columns():
            if parameter.path.startswith(LOOP_SECTIONS):
                continue
            if parameter.path == "system.x0":
                x0s[:] = values[:, columns]
            elif parameter.path.startswith("system.parameters."):
                if plant_params.shape[0] == 1:
                    plant_params = np.tile(plant_params, (rows, 1))
                for entry in plant_parameter_entries(self.config, self.plant, parameter.path.rsplit(".", 1)[1]):
                    plant_params[:, entry] = values[:, columns.start]
            else:
                controller.append((parameter, columns))
        fixed = dict(fixed or {})
        base = self._row_parts(fixed) if fixed else self.base_parts
        valid = np.full(rows, not isinstance(base, str))
        if isinstance(base, str):
            base = self.base_parts
        law = {
            "law_params": base.params[None, :],
            "initial_states": base.initial_state[None, :],
            "prepare_params": base.prepare_params[None, :],
        }
        if controller and valid.any():
            law = {key: np.empty((rows, matrix.shape[1])) for key, matrix in law.items()}
            for j in range(rows):
                overrides = {**fixed, **{p.path.split(".", 1)[1]: p.plain(values[j, c]) for p, c in controller}}
                parts = self._row_parts(overrides)
                if isinstance(parts, str):
                    valid[j] = False
                    parts = base
                law["law_params"][j], law["initial_states"][j], law["prepare_params"][j] = (
                    parts.params,
                    parts.initial_state,
                    parts.prepare_params,
                )
        loop = self._loop_rows(values, valid)
        return {"x0s": x0s, "plant_params": np.ascontiguousarray(plant_params), **law, **loop}, valid

    def run_values(self, values: np.ndarray, fixed: Mapping[str, Any] | None = None, first: int = 0) -> np.ndarray:
        """The metrics (`METRICS`) of the trajectories of these sampled values, with the
        controller parameters `fixed` in every row; invalid rows get status `Status.INVALID_PARAMETERS`.
        The rows are trajectories first, first + 1, ...: the index keys a row's sensor noise."""
        arrays, valid = self.arrays(values, fixed)
        metrics = np.full((values.shape[0], len(METRICS)), np.nan)
        metrics[:, STATUS] = Status.INVALID_PARAMETERS
        metrics[:, T_CONV] = metrics[:, BAND] = np.inf
        if valid.any():
            picked = {key: matrix if matrix.shape[0] == 1 else matrix[valid] for key, matrix in arrays.items()}
            trajectories = np.arange(first, first + values.shape[0], dtype=np.int64)[valid]
            metrics[valid] = self.batch.execute(**picked, trajectories=trajectories)
        return metrics

    def sample(self, start: int, stop: int) -> np.ndarray:
        """The swept values of trajectories start..stop-1 (one column per component)."""
        return sample(self.parameters, self.spec.seed, start, stop)

    def run_chunk(self, index: int) -> ChunkResult:
        """Sample, build and run chunk `index` (see `run_values`)."""
        start, stop = self.bounds(index)
        values = self.sample(start, stop)
        return ChunkResult(index, start, values, self.run_values(values, first=start))


@functools.lru_cache(maxsize=4)
def study_for(config_json: str) -> Study:
    """The study of a configuration, built once per process (a worker's cache)."""
    return Study(ExperimentConfig.model_validate_json(config_json))


def run_chunk(config_json: str, index: int) -> ChunkResult:
    """Chunk `index` of the sweep of `config_json`: the task a Dask worker runs."""
    return study_for(config_json).run_chunk(index)
