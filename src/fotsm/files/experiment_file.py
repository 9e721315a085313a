"""Experiment files: read the TOML, validate it, and build the experiment it describes.

The plant is a chain of integrators whose f, d, b are checked expressions
(`fotsm.systems.expression_system`), or a built-in plant of `fotsm.catalog.plants`; the
controller comes from `fotsm.catalog.controllers` by its `kind`, so every controller the
library registers can be used in a file. Errors name the file and the field.
"""

from __future__ import annotations

import contextlib
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from fotsm import _io
from fotsm.catalog.controllers import build_controller
from fotsm.catalog.plants import builtin_plant
from fotsm.controllers.base import SampledController
from fotsm.errors import ConfigurationError
from fotsm.files import toml_text as _toml
from fotsm.files.experiment_schema import (
    ExperimentConfig,
    SystemTable,
    describe_validation_error,
    error_field,
)
from fotsm.files.overrides import Override, apply_overrides, related
from fotsm.simulation.experiment import Experiment
from fotsm.simulation.loop_models import ActuatorModel, SensorModel
from fotsm.systems.expression_system import ExpressionSystem
from fotsm.systems.expressions import parse_expression
from fotsm.systems.generated import compile_scalar

#: Controller parameters that are models of the plant: given as text, they are expressions.
MODEL_PARAMETERS = ("f", "b")


@dataclass(frozen=True)
class ExperimentFile:
    """A validated experiment file, with the overrides applied to it (`fotsm.files.overrides`);
    `text` is what it says: the file's own text, or, overridden, the TOML of its data with the
    overrides set (what a results folder keeps, so that its copy reruns the same experiment)."""

    path: Path
    config: ExperimentConfig
    text: str
    overrides: tuple[Override, ...] = ()

    @property
    def name(self) -> str:
        """The file's `name`, else the file name without its suffix."""
        return self.config.name or self.path.stem

    def write_copy(self, target: str | Path) -> None:
        """Write `text` to `target` atomically."""
        _io.write_text(target, self.text if self.text.endswith("\n") else self.text + "\n")


#: The experiment files `fotsm tune` writes into its folder (their names without .toml).
TUNE_FILES = ("tuned", "least-infeasible", "start")
#: The suffix of a tune's default folder (results/<file name>-tune).
TUNE_FOLDER_SUFFIX = "-tune"


def result_stem(path: str | Path) -> str:
    """The name by which a file's results are filed under results/: its file name, but for a
    file a tune wrote, the tune's and the file's (results/tune_case2-tune/tuned.toml:
    "tune_case2-tuned"), so that the runs and sweeps of different tunes' designs do not share
    results/tuned."""
    file = Path(path)
    if file.stem not in TUNE_FILES:
        return file.stem
    tune = file.resolve().parent.name
    return f"{tune.removesuffix(TUNE_FOLDER_SUFFIX) or tune}-{file.stem}"


@contextlib.contextmanager
def located(where: str) -> Iterator[None]:
    """Prefix any `ConfigurationError` raised inside with `where` (a file, a field)."""
    try:
        yield
    except ConfigurationError as error:
        raise ConfigurationError(f"{where}: {error}") from None


def parse_document(text: str) -> dict[str, Any]:
    """The data of an experiment file's text (not yet validated)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ConfigurationError(f"not valid TOML: {error}") from None


def validate_config(document: Mapping[str, Any]) -> ExperimentConfig:
    """The validated configuration of an experiment file's data."""
    try:
        return ExperimentConfig.model_validate(document)
    except ValidationError as error:
        raise ConfigurationError(describe_validation_error(error)) from None


def parse_config(text: str) -> ExperimentConfig:
    """The validated configuration of an experiment file's text."""
    return validate_config(parse_document(text))


def overridden_config(document: Mapping[str, Any], overrides: tuple[Override, ...], where: str) -> ExperimentConfig:
    """The configuration of `document` with `overrides` set, validated. An error that an
    override causes names it (`--set simulation.Ts=-1: simulation.Ts must be ...`); one of the
    file's own names the file (`where`)."""
    merged = apply_overrides(document, overrides, ExperimentConfig.model_fields)
    try:
        return ExperimentConfig.model_validate(merged)
    except ValidationError as error:
        message = describe_validation_error(error)
        blamed = related(overrides, error_field(error))
        if not blamed:
            try:
                ExperimentConfig.model_validate(document)
            except ValidationError:
                raise ConfigurationError(f"{where}: {message}") from None
            blamed = overrides  # the file alone is valid: the overrides together are not
        raise ConfigurationError(f"{', '.join(o.text for o in blamed)}: {message}") from None


def read_experiment_file(path: str | Path, overrides: tuple[Override, ...] = ()) -> ExperimentFile:
    """Read and validate the experiment file at `path`, with `overrides` set (see
    `fotsm.files.overrides`)."""
    source = Path(path)
    if source.suffix != ".toml":
        raise ConfigurationError(f"an experiment file must be a .toml file; got {str(path)!r}")
    try:
        text = source.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigurationError(f"no experiment file {str(path)!r}") from None
    except (OSError, UnicodeDecodeError) as error:
        raise ConfigurationError(f"cannot read {str(path)!r}: {error}") from None
    if not overrides:
        with located(str(path)):
            return ExperimentFile(source, parse_config(text), text)
    with located(str(path)):
        document = parse_document(text)
    config = overridden_config(document, overrides, str(path))
    header = f"# {source.name} with {' '.join(o.text for o in overrides)}\n"
    return ExperimentFile(
        source, config, header + _toml.dumps(apply_overrides(document, overrides, ExperimentConfig.model_fields)), overrides
    )


def build_plant(system: SystemTable) -> Any:
    """The plant of [system]: a chain of expressions, or the built-in plant it names with
    [system.parameters] replacing some of its named parameters (`NamedParameters`)."""
    if system.builtin is not None:
        with located("system.builtin"):
            plant = builtin_plant(system.builtin)
        with located("system.parameters"):
            return plant.with_parameters(system.parameters) if system.parameters else plant
    return ExpressionSystem(
        system.order,  # type: ignore[arg-type]
        f=0.0 if system.f is None else system.f,
        d=0.0 if system.d is None else system.d,
        b=1.0 if system.b is None else system.b,
        parameters=system.parameters,
    )


def controller_parameters(config: ExperimentConfig, plant: Any) -> dict[str, Any]:
    """The controller's parameters: [controller] besides `kind`, then [network]; a model f or b
    given as text is compiled as an expression of the plant's states (and parameters, at their
    nominal values)."""
    params = config.controller.parameters()
    if config.network is not None:
        params.update(config.network.parameters())
    names = plant.parameter_names if isinstance(plant, ExpressionSystem) else ()
    values = [float(v) for v in plant.params] if names else []
    for key in MODEL_PARAMETERS:
        if isinstance(params.get(key), str):
            expression = parse_expression(f"controller.{key}", params[key], plant.n_states, names)
            params[key] = compile_scalar(expression, values)
    return params


def make_controller(
    config: ExperimentConfig, plant: Any, params: Mapping[str, Any], overrides: Mapping[str, Any] | None = None
) -> SampledController:
    """The controller of `kind` for `plant` from `params`, with some of them replaced."""
    merged = {**params, **(overrides or {})}
    with located("controller"):
        return build_controller(config.controller.kind, plant, config.simulation.Ts, **merged)


def sensor_model(config: ExperimentConfig, overrides: Mapping[str, Any] | None = None) -> SensorModel:
    """The [sensor] table's model (ideal without one), with some fields replaced."""
    given = config.sensor.model_dump() if config.sensor is not None else {}
    return SensorModel(**{**given, **(overrides or {})})


def actuator_model(config: ExperimentConfig, overrides: Mapping[str, Any] | None = None) -> ActuatorModel:
    """The [actuator] table's model (ideal without one), with some fields replaced."""
    given = config.actuator.model_dump() if config.actuator is not None else {}
    return ActuatorModel(**{**given, **(overrides or {})})


def build_experiment(config: ExperimentConfig, name: str = "experiment") -> Experiment:
    """The experiment a validated configuration describes."""
    plant = build_plant(config.system)
    controller = make_controller(config, plant, controller_parameters(config, plant))
    sensor, actuator = sensor_model(config), actuator_model(config)
    sensor.packed(plant.n_states)  # per-state and per-input values must fit the plant
    actuator.packed(plant.n_inputs, config.simulation.Ts)
    with located("system"):
        return Experiment(
            plant,
            controller,
            config.system.x0,
            config.simulation.T,
            t0=config.simulation.t0,
            substeps=config.simulation.substeps,
            name=name,
            description=config.description,
            sensor=sensor,
            actuator=actuator,
        )


def load_experiment(path: str | Path, overrides: tuple[Override, ...] = ()) -> tuple[ExperimentFile, Experiment]:
    """Read, validate and build the experiment file at `path` with `overrides` set; errors
    name the file (and the overrides, when there are some)."""
    loaded = read_experiment_file(path, overrides)
    with located(where(loaded)):
        return loaded, build_experiment(loaded.config, loaded.name)


def where(loaded: ExperimentFile) -> str:
    """The file, and its overrides if any, as errors in building its experiment name them."""
    return str(loaded.path) + (f" with {' '.join(o.text for o in loaded.overrides)}" if loaded.overrides else "")


def config_document(config: ExperimentConfig) -> dict[str, Any]:
    """The configuration as plain TOML values, without its [sweep] and [tune] tables."""
    return config.model_dump(exclude_none=True, exclude={"sweep", "tune"})


def config_toml(document: Mapping[str, Any]) -> str:
    """An experiment file's text for a configuration document (see `config_document`)."""
    return _toml.dumps(document)
