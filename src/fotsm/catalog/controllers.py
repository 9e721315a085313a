"""Every controller kind by name, built from plain parameters: for comparisons, files and sweeps.

A kind is a controller class and what the kind fixes of it; its parameters are the plain names
of the class's declaration (`design_type`, see `controllers.design`): their types, defaults,
units and descriptions, which are runtime numbers that sweeps and tunes may vary, and how they
make the design. `ControllerKind.build(plant, Ts, **params)` refuses an unknown or missing one
with the names it allows. This module is the one place where kinds are registered: adding a
controller to the library is its module (law kernel, design, class) and one entry in `KINDS`;
`fotsm compare` (with a gain rule), experiment files, controller files, sweeps and tuning then
know it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from fotsm.controllers.baselines.continuous_twisting import ContinuousTwistingController
from fotsm.controllers.baselines.feng import FengFOTSMController
from fotsm.controllers.baselines.linear_smc import LinearSlidingModeController
from fotsm.controllers.baselines.ntsm import NonsingularTSMController
from fotsm.controllers.baselines.super_twisting import SuperTwistingController
from fotsm.controllers.design import DeclaredController, Plain
from fotsm.controllers.joint.baselines import ComputedTorquePD, JointLinearSMC
from fotsm.controllers.joint.multi_joint import (
    DecentralisedModelFreeController,
    MultiJointModelBasedController,
)
from fotsm.controllers.paper.model_based import ModelBasedController
from fotsm.controllers.paper.model_free import ModelFreeController
from fotsm.errors import ConfigurationError


@dataclass(frozen=True)
class ControllerKind:
    """A controller known by name: its class (whose `design_type` declares the parameters), a
    description, and what the kind changes of the class's plain parameters: names it also
    requires, names it withholds (with `why`, for the message) and values it fixes."""

    name: str
    controller: type[DeclaredController[Any]]
    description: str
    required: tuple[str, ...] = ()
    withheld: tuple[str, ...] = ()
    fixed: Mapping[str, Any] = field(default_factory=dict)
    why: str = ""

    @property
    def needs(self) -> tuple[str, ...]:
        """What the controller must know besides the measured state."""
        return self.controller.needs

    @cached_property
    def parameters(self) -> tuple[Plain, ...]:
        """The plain parameters this kind takes, in the declaration's order."""
        return tuple(p for p in self.controller.design_type.plain() if p.name not in self.withheld)

    @cached_property
    def allowed(self) -> frozenset[str]:
        """The names of its plain parameters."""
        return frozenset(p.name for p in self.parameters)

    @cached_property
    def file_names(self) -> frozenset[str]:
        """The names of its plain parameters that a file can give (not Python objects)."""
        return frozenset(p.name for p in self.parameters if p.annotation is not None)

    @cached_property
    def required_names(self) -> frozenset[str]:
        """The plain parameters it cannot do without."""
        return frozenset({p.name for p in self.parameters if p.required} | set(self.required))

    @cached_property
    def alternatives(self) -> dict[str, str]:
        """Each plain name that gives the same thing as another (poles for beta), and that other."""
        return {p.name: p.alternative for p in self.parameters if p.alternative}

    @cached_property
    def runtime(self) -> tuple[str, ...]:
        """The plain parameters laid into the law's packed rows: what sweeps and tunes vary."""
        return tuple(p.name for p in self.parameters if p.runtime)

    def build(self, plant: Any, Ts: float, **given: Any) -> DeclaredController[Any]:
        """The controller for `plant` at sample period Ts from plain parameters."""
        refuse_unknown(self, given)
        missing = self.required_names - set(given)
        if missing:
            raise ConfigurationError(f"controller {self.name!r} needs {', '.join(sorted(missing))}")
        values = self.controller.design_type.values_from_plain({**given, **self.fixed}, plant)
        return self.controller(**values, Ts=Ts)


def refuse_unknown(kind: ControllerKind, names: Iterable[str], *, file_only: bool = False) -> None:
    """Refuse the names that are not plain parameters of `kind` (those a file can give, when
    `file_only`), in one line that lists the allowed ones."""
    given = set(names)
    if given & set(kind.withheld) and kind.why:
        raise ConfigurationError(f"controller {kind.name!r} has {kind.why}")
    allowed = kind.file_names if file_only else kind.allowed
    unknown = given - allowed
    if unknown:
        raise ConfigurationError(
            f"unknown parameter(s) {', '.join(sorted(unknown))} for controller {kind.name!r}; allowed: {', '.join(sorted(allowed))}"
        )


def on_linear_manifold(name: str, controller: type[DeclaredController[Any]]) -> ControllerKind:
    """The paper's law `name` on the linear full-order manifold of Remark 6: every alpha_i = 1."""
    return ControllerKind(
        f"{name}-linear",
        controller,
        f"the paper's {name} law on the linear full-order manifold (Remark 6)",
        withheld=("alpha", "alphas"),
        fixed={"alpha": 1},
        why="every alpha_i = 1 (Remark 6): give beta or poles, not alpha",
    )


KINDS: tuple[ControllerKind, ...] = (
    ControllerKind("model-based", ModelBasedController, "the paper's Eqs. (6)-(9)"),
    ControllerKind("model-free", ModelFreeController, "the paper's Eqs. (23), (28), (29)"),
    ControllerKind(
        "decentralised-model-free",
        DecentralisedModelFreeController,
        "the paper's Eqs. (23), (28), (29) on each joint's tracking errors",
    ),
    ControllerKind(
        "multi-joint-model-based",
        MultiJointModelBasedController,
        "the paper's Eqs. (6)-(9) vectorised over the joints, with a nominal manipulator model",
    ),
    ControllerKind("computed-torque-pd", ComputedTorquePD, "inverse dynamics with PD feedback (baseline)"),
    ControllerKind("joint-linear-smc", JointLinearSMC, "linear sliding mode with the nominal model (baseline)"),
    ControllerKind(
        "feng-2014",
        FengFOTSMController,
        "Feng, Han and Yu (2014): the paper's [20], model and disturbance bounds known",
    ),
    on_linear_manifold("model-based", ModelBasedController),
    on_linear_manifold("model-free", ModelFreeController),
    ControllerKind(
        "linear-smc",
        LinearSlidingModeController,
        "conventional sliding mode, s = x_n + c^T x, sgn switching",
        withheld=("boundary_layer",),
    ),
    ControllerKind(
        "linear-smc-sat",
        LinearSlidingModeController,
        "conventional sliding mode with a boundary layer sat(s / phi)",
        required=("boundary_layer",),
    ),
    ControllerKind(
        "ntsm",
        NonsingularTSMController,
        "Feng, Yu and Man (2002) nonsingular terminal sliding mode, second-order plants",
    ),
    ControllerKind(
        "super-twisting",
        SuperTwistingController,
        "Levant (1993) super-twisting on s = x_n + c^T x, model known",
    ),
    ControllerKind(
        "continuous-twisting",
        ContinuousTwistingController,
        "Torres-Gonzalez, Fridman and Moreno (2015) continuous twisting on sigma = x_(n-1) + c^T x, model known",
    ),
)
#: The kinds by name.
REGISTRY: dict[str, ControllerKind] = {kind.name: kind for kind in KINDS}


def controller_kind(name: str) -> ControllerKind:
    """The kind called `name`, or an error that lists the known kinds."""
    if name not in REGISTRY:
        raise ConfigurationError(f"controller kind must be one of {', '.join(sorted(REGISTRY))}; got {name!r}")
    return REGISTRY[name]


def build_controller(name: str, plant: Any, Ts: float, **params: Any) -> DeclaredController[Any]:
    """Build the controller `name` for `plant` at sample period Ts from plain parameters."""
    return controller_kind(name).build(plant, Ts, **params)
