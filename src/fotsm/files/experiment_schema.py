"""The experiment file (TOML), validated: what `fotsm run` and `fotsm sweep` read.

```toml
name = "case 2"                  # optional, as is description
[system]                         # Eq. (1): x_n' = f + d + b u, expressions of x1..xn and t
order = 2
f = "x2**3"
d = "amplitude*sin(frequency*t)"
b = 1
x0 = [1.0, 0.0]
[system.parameters]              # optional named constants for f, d, b (a sweep can vary them)
amplitude = 0.1
frequency = 20.0
# or: builtin = "paper-2nd-order" (any plant of fotsm.catalog.plants), x0 and optionally
#   [system.parameters] of its named ones (NamedParameters: amplitude, frequency; the arm's m2,
#   payload, ...), which a sweep varies too
[controller]
kind = "model-free"              # any kind of fotsm.catalog.controllers
alpha = 0.5625                   # then the kind's own parameters (its declaration's plain names)
beta = [10, 7]
k_eta = 40
gamma = 50
chi = 5
[network]                        # optional: n_nodes, node_range, width (the default layout otherwise)
[simulation]
Ts = 1e-4
T = 10.0
[metrics]                        # optional: the tolerances of the convergence times
[sensor]                         # optional: noise_std or noise_half_width, resolution, delay, seed
[actuator]                       # optional: u_max (u_min), rate_limit, resolution, time_constant,
                                 #   computation_delay (see fotsm.simulation.loop_models)
[sweep]                          # for fotsm sweep: see SweepTable
[tune]                           # for fotsm tune: see TuneTable (its scenarios are [sweep]'s)
```

Every table refuses unknown fields, and a bad value is reported in one line that names the
field, the value and what is allowed (`describe_validation_error`). `[controller]` is typed per
`kind`: each kind's table is generated from its declaration (`controller_table`), so a kind's
parameters, their types and which are required are written once, in its module.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Any, Literal, Union

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ModelWrapValidatorHandler,
    PrivateAttr,
    SerializerFunctionWrapHandler,
    ValidationError,
    create_model,
    model_serializer,
    model_validator,
)
from pydantic_core import ErrorDetails

from fotsm.catalog.controllers import KINDS, REGISTRY, ControllerKind, refuse_unknown
from fotsm.controllers.fields import NETWORK

MAX_ORDER = 50
DISTRIBUTIONS = ("uniform", "normal", "grid")
Objective = Literal["t_conv", "chattering", "energy", "max_abs_u"]


class Table(BaseModel):
    """A TOML table: strict types, finite numbers, unknown fields refused with the allowed ones."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _refuse_unknown_fields(cls, data: Any) -> Any:
        if isinstance(data, dict) and cls.model_config.get("extra") == "forbid":
            unknown = [key for key in data if key not in cls.model_fields]
            if unknown:
                raise ValueError(f"unknown field {unknown[0]!r}; allowed: {', '.join(cls.model_fields)}")
        return data


def _as_list(value: Any) -> Any:
    """A number stands for a list of one (broadcast to every component)."""
    return [value] if isinstance(value, int | float) and not isinstance(value, bool) else value


def _as_rows(value: Any) -> Any:
    """A flat list of grid values stands for one row (the same grid for every component)."""
    if isinstance(value, list) and value and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
        return [value]
    return value


Numbers = Annotated[list[float], BeforeValidator(_as_list), Field(min_length=1)]
Expression = str | float


class SystemTable(Table):
    """[system]: a chain of integrators by its expressions, or a built-in plant by name."""

    builtin: str | None = None
    order: int | None = Field(None, ge=1, le=MAX_ORDER)
    f: Expression | None = None
    d: Expression | None = None
    b: Expression | None = None
    x0: list[float] = Field(min_length=1)
    parameters: dict[str, float] = {}

    @model_validator(mode="after")
    def _one_description(self) -> SystemTable:
        if self.builtin is None:
            if self.order is None:
                raise ValueError("give order (with f, d, b) for a chain of integrators, or builtin = a plant's name")
            if len(self.x0) != self.order:
                raise ValueError(f"x0 = {self.x0} has {len(self.x0)} entries; order = {self.order} needs {self.order}")
            return self
        given = [name for name in ("order", "f", "d", "b") if getattr(self, name) is not None]
        if given:
            raise ValueError(f"builtin = {self.builtin!r} takes only x0 and parameters; remove {', '.join(given)}")
        return self


#: Names a file gives elsewhere, not in [controller].
NOT_CONTROLLER_PARAMETERS = {
    "Ts": "the sample period is [simulation] Ts",
    "plant": "the plant is [system]",
    "name": "the experiment's name is the top-level name",
}


def not_a_controller_parameter(name: str) -> str | None:
    """Why `name` is not a controller parameter, for a name a file gives elsewhere (else None)."""
    where = NOT_CONTROLLER_PARAMETERS.get(name)
    return None if where is None else f"{name} is not a controller parameter: {where}"


class ControllerTable(Table):
    """[controller]: `kind` and the kind's own parameters; each kind's table is generated from
    its declaration (`controller_table`). It is written back as the file gave it: the keys in
    the file's order, none that the file left out."""

    kind: str
    _order: tuple[str, ...] = PrivateAttr(default=())

    @model_validator(mode="wrap")
    @classmethod
    def _keep_order(cls, data: Any, handler: ModelWrapValidatorHandler[ControllerTable]) -> ControllerTable:
        table = handler(data)
        if isinstance(data, dict):
            table._order = tuple(data)
        return table

    @model_serializer(mode="wrap")
    def _as_given(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        values: dict[str, Any] = handler(self)
        order = self._order or tuple(values)
        return {key: values[key] for key in order if values.get(key) is not None}

    @model_validator(mode="before")
    @classmethod
    def _refuse_unknown_fields(cls, data: Any) -> Any:
        if isinstance(data, dict) and "kind" in cls.model_fields and data.get("kind") in REGISTRY:
            for name in data:
                hint = not_a_controller_parameter(name)
                if hint is not None:
                    raise ValueError(hint)
            refuse_unknown(REGISTRY[data["kind"]], [key for key in data if key != "kind"], file_only=True)
        return data

    def parameters(self) -> dict[str, Any]:
        """The parameters besides `kind`, as the file gives them."""
        return {name: value for name, value in self.model_dump().items() if name != "kind"}


def controller_table(kind: ControllerKind) -> type[ControllerTable]:
    """The [controller] table of `kind`: one optional field per plain parameter a file can give
    (its declared type), those the kind cannot do without required."""
    fields: dict[str, Any] = {"kind": (Literal[kind.name], ...)}
    for plain in kind.parameters:
        if plain.annotation is not None:
            required = plain.name in kind.required_names
            fields[plain.name] = (plain.annotation, ...) if required else (plain.annotation | None, None)
    table = create_model(f"Controller[{kind.name}]", __base__=ControllerTable, **fields)
    table.__doc__ = f"[controller] of kind {kind.name!r}: {kind.description}."
    return table


class NetworkTableBase(Table):
    """[network]: the default RBF layout's size, range and width (Eq. 5), as the network field
    of the paper's laws declares them (`controllers.fields.NETWORK`)."""

    def parameters(self) -> dict[str, Any]:
        """The fields given, as controller parameters."""
        return self.model_dump(exclude_none=True)


if TYPE_CHECKING:
    ControllerTables = ControllerTable
    NetworkTable = NetworkTableBase
else:
    #: [controller] as one table per kind, told apart by `kind`.
    ControllerTables = Annotated[Union[tuple(controller_table(kind) for kind in KINDS)], Field(discriminator="kind")]  # noqa: UP007
    NetworkTable = create_model(
        "NetworkTable",
        __base__=NetworkTableBase,
        __doc__=NetworkTableBase.__doc__,
        **{plain.name: (plain.annotation | None, None) for plain in NETWORK.names},
    )


class SimulationTable(Table):
    """[simulation]: sample period, horizon, start time, RK4 steps per sample, divergence bound."""

    Ts: float = Field(gt=0)
    T: float = Field(gt=0)
    t0: float = 0.0
    substeps: int = Field(1, ge=1, le=1000)
    divergence_bound: float = Field(1e6, gt=0)


class MetricsTable(Table):
    """[metrics]: the tolerances of the convergence times that `fotsm run` reports."""

    tolerances: list[Annotated[float, Field(gt=0)]] = Field([1e-2, 1e-3], min_length=1)


PerEntry = float | list[float]


class SensorTable(Table):
    """[sensor]: the loop's measurement (`fotsm.SensorModel`; a number, or one per state)."""

    noise_std: PerEntry = 0.0
    noise_half_width: PerEntry = 0.0
    resolution: PerEntry | None = None
    delay: int = 0
    seed: int = 0


class ActuatorTable(Table):
    """[actuator]: the loop's actuation (`fotsm.ActuatorModel`; a number, or one per input)."""

    u_max: PerEntry | None = None
    u_min: PerEntry | None = None
    rate_limit: PerEntry | None = None
    resolution: PerEntry | None = None
    time_constant: PerEntry | None = None
    computation_delay: bool = False


class Uniform(Table):
    """Uniform on [low, high] (per component for a vector)."""

    distribution: Literal["uniform"]
    low: Numbers
    high: Numbers

    @model_validator(mode="after")
    def _ordered(self) -> Uniform:
        _same_length("low", self.low, "high", self.high)
        for low, high in zip(_broadcast(self.low, self.high), _broadcast(self.high, self.low), strict=True):
            if low > high:
                raise ValueError(f"cannot sample uniform on [{low:g}, {high:g}]: low must not exceed high")
        return self


class Normal(Table):
    """Normal with mean and standard deviation (per component for a vector)."""

    distribution: Literal["normal"]
    mean: Numbers
    std: Annotated[list[Annotated[float, Field(ge=0)]], BeforeValidator(_as_list), Field(min_length=1)]

    @model_validator(mode="after")
    def _matching(self) -> Normal:
        _same_length("mean", self.mean, "std", self.std)
        return self


class Grid(Table):
    """Every value of a grid: `values` (a list, or one list per component), or `start`, `stop`
    and `num` (evenly spaced, ends included). Grids of several parameters are crossed."""

    distribution: Literal["grid"]
    values: Annotated[list[list[float]], BeforeValidator(_as_rows)] | None = None
    start: Numbers | None = None
    stop: Numbers | None = None
    num: int | None = Field(None, ge=1, le=100_000)

    @model_validator(mode="after")
    def _one_form(self) -> Grid:
        spaced = (self.start, self.stop, self.num)
        if (self.values is None) == all(v is None for v in spaced):
            raise ValueError("give either values, or start, stop and num")
        if self.values is None and any(v is None for v in spaced):
            raise ValueError("an evenly spaced grid needs all of start, stop and num")
        if self.values is not None and (not self.values or any(len(row) == 0 for row in self.values)):
            raise ValueError("cannot sample an empty grid: values must not be empty")
        if self.start is not None and self.stop is not None:
            _same_length("start", self.start, "stop", self.stop)
        return self


Distribution = Annotated[Uniform | Normal | Grid, Field(discriminator="distribution")]


class SweepSystemTable(Table):
    """[sweep.system]: distributions of x0 and of the system's named parameters (those of
    [system.parameters], or a builtin plant's `parameter_columns`)."""

    x0: Distribution | None = None
    parameters: dict[str, Distribution] = {}


class SweepTable(Table):
    """[sweep]: how many trajectories, the seed, and what varies (`[sweep.system.x0]`,
    `[sweep.system.parameters.NAME]`, `[sweep.controller.NAME]`, `[sweep.network.NAME]`,
    `[sweep.sensor.NAME]`, `[sweep.actuator.NAME]`, each a distribution), with the convergence tolerance and optional deadline that decide
    success, how many worst cases to write, and which one or two columns the heat map shows.
    `exact = true` runs the exact batch kernel (every row equals `fotsm.simulate` bit for bit)
    instead of the fast one (`fotsm.simulation.batch.BatchRun`)."""

    trajectories: int | None = Field(None, ge=1, le=100_000_000)
    seed: int = Field(0, ge=0)
    chunk_size: int | None = Field(None, ge=1, le=1_000_000)
    tolerance: float = Field(1e-3, gt=0)
    deadline: float | None = Field(None, gt=0)
    worst_cases: int = Field(5, ge=0, le=1000)
    exact: bool = False
    heatmap: list[str] | None = Field(None, min_length=1, max_length=2)
    system: SweepSystemTable = SweepSystemTable()
    controller: dict[str, Distribution] = {}
    network: dict[str, Distribution] = {}
    sensor: dict[str, Distribution] = {}
    actuator: dict[str, Distribution] = {}


class FreeParameter(Table):
    """[tune.free.NAME]: a controller parameter the tuner chooses, within [low, high] (one pair,
    or one per component of a vector such as poles), searched on a linear or a log scale."""

    low: Numbers
    high: Numbers
    scale: Literal["linear", "log"] = "linear"

    @model_validator(mode="after")
    def _ordered(self) -> FreeParameter:
        _same_length("low", self.low, "high", self.high)
        for low, high in zip(_broadcast(self.low, self.high), _broadcast(self.high, self.low), strict=True):
            if low >= high:
                raise ValueError(f"bounds [{low:g}, {high:g}] are in the wrong order: low must be below high")
            if self.scale == "log" and low <= 0:
                raise ValueError(f"a log scale needs bounds > 0; got low = {low:g}")
        return self


class TuneConstraints(Table):
    """[tune.constraints]: what every scenario must meet (max|u|, residual band, convergence
    by a deadline), and the share of scenarios that must meet it."""

    max_abs_u: float | None = Field(None, gt=0)
    residual_band: float | None = Field(None, gt=0)
    deadline: float | None = Field(None, gt=0)
    success_rate: float = Field(1.0, gt=0, le=1)


class TuneTable(Table):
    """[tune]: the free parameters (`[tune.free.NAME]`), the objectives (one, several weighted
    into one by `weights`, or several for a Pareto front), the statistic over the scenarios
    that each objective takes, the constraints, the optuna sampler, the number of trials and
    the seed, and the validation sweep (scenarios and seed; default 10x [sweep]'s, seed + 1)."""

    free: dict[str, FreeParameter] = Field(min_length=1)
    objectives: list[Objective] = Field(["t_conv"], min_length=1)
    weights: list[Annotated[float, Field(gt=0)]] | None = None
    statistic: Literal["mean", "median", "p90", "max"] = "mean"
    constraints: TuneConstraints = TuneConstraints()
    sampler: Literal["tpe", "cmaes", "nsga2", "random"] | None = None
    trials: int = Field(100, ge=1, le=1_000_000)
    seed: int = Field(0, ge=0)
    validation_scenarios: int | None = Field(None, ge=1, le=100_000_000)
    validation_seed: int | None = Field(None, ge=0)

    @model_validator(mode="after")
    def _consistent(self) -> TuneTable:
        if len(set(self.objectives)) != len(self.objectives):
            raise ValueError(f"objectives = {self.objectives} names one twice; give each once")
        if self.weights is not None and len(self.weights) != len(self.objectives):
            raise ValueError(
                f"weights has {len(self.weights)} entries for {len(self.objectives)} objective(s): give one per objective"
            )
        if self.sampler == "cmaes" and self.pareto:
            raise ValueError("sampler 'cmaes' minimises one objective: give weights, or use 'nsga2' or 'tpe' for a Pareto front")
        return self

    @property
    def pareto(self) -> bool:
        """Several objectives without weights: a Pareto front."""
        return len(self.objectives) > 1 and self.weights is None


class ExperimentConfig(Table):
    """A whole experiment file."""

    name: str | None = None
    description: str = ""
    system: SystemTable
    controller: ControllerTables
    network: NetworkTable | None = None
    simulation: SimulationTable
    metrics: MetricsTable = MetricsTable()
    sensor: SensorTable | None = None
    actuator: ActuatorTable | None = None
    sweep: SweepTable | None = None
    tune: TuneTable | None = None


def _same_length(name_a: str, a: list[float], name_b: str, b: list[float]) -> None:
    if len(a) != len(b) and 1 not in (len(a), len(b)):
        raise ValueError(f"{name_a} has {len(a)} entries and {name_b} {len(b)}: give one number, or as many as each other")


def _broadcast(values: list[float], other: list[float]) -> list[float]:
    return values * len(other) if len(values) == 1 else values


def _is_label(part: object) -> bool:
    """Whether a location part is pydantic's label of a union member (a type, a distribution,
    a controller kind), not a field or key."""
    text = str(part)
    return "[" in text or text in {"str", "float", "int", "list", "dict", "bool"} or text in DISTRIBUTIONS or text in REGISTRY


def error_field(error: ValidationError) -> str:
    """The dotted field of the first problem of `error` ("" for the file as a whole)."""
    return ".".join(str(part) for part in error.errors(include_url=False)[0]["loc"] if not _is_label(part))


def describe_validation_error(error: ValidationError) -> str:
    """The first problem of `error` in one line: the field, what it must be, the bad value."""
    problems = error.errors(include_url=False)
    located = [(".".join(str(p) for p in problem["loc"] if not _is_label(p)), problem) for problem in problems]
    field, _ = located[0]
    same = [problem for where, problem in located if where == field]
    others = len({where for where, _ in located} - {field})
    message = _describe(field, same)
    return message + (f" (and {others} more problem{'s' if others > 1 else ''})" if others else "")


def _describe(field: str, problems: list[ErrorDetails]) -> str:
    first = problems[0]
    if first["type"] == "missing":
        return f"{field} is required"
    if first["type"] in ("union_tag_invalid", "union_tag_not_found"):
        context = first.get("ctx") or {}
        tag = str(context.get("discriminator", "'distribution'")).strip("'")
        tags = DISTRIBUTIONS if tag == "distribution" else tuple(sorted(REGISTRY))
        return f"{field}.{tag} must be one of {', '.join(map(repr, tags))}; got {context.get('tag', 'nothing')!r}"
    messages = [str(p["msg"]).removeprefix("Value error, ") for p in problems]
    if all(m.startswith("Input should be ") for m in messages):
        wanted_all = [m.removeprefix("Input should be ") for m in messages]
        if "a valid number" in wanted_all:  # an integer or a float: a number
            wanted_all = [w for w in wanted_all if w != "a valid integer"]
        wanted = " or ".join(dict.fromkeys(wanted_all))
        shown = repr(first["input"])
        shown = shown if len(shown) <= 60 else shown[:57] + "..."
        return f"{field} must be {wanted}; got {shown}"
    return f"{field}: {messages[0]}" if field else messages[0]
