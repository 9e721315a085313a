"""Every controller kind by name, built from plain parameters: for comparisons, files and sweeps.

Each kind is a builder `build(plant, Ts, **params) -> SampledController`: the parameters are
plain values (numbers, lists, strings), as an experiment file gives them, and every builder
refuses an unknown or missing one with the names it allows (`catalog.params`). This module is
the one place where kinds are registered: adding a controller to the library is one entry in
`KINDS`; `fotsm compare`, experiment files and sweeps then know it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from fotsm.catalog.params import (
    LOOP_OPTION_PARAMS,
    MANIFOLD_PARAMS,
    MODEL_PARAMS,
    NETWORK_PARAMS,
    joint_manifold,
    loop_options,
    manifold_from_params,
    model_from_params,
    network_from_params,
    nominal_model,
    order_per_joint,
    surface_from_params,
    take,
)
from fotsm.catalog.references import reference_from_spec
from fotsm.controllers.base import SampledController
from fotsm.controllers.baselines.feng import FengFOTSMController
from fotsm.controllers.baselines.linear_smc import LinearSlidingModeController
from fotsm.controllers.baselines.ntsm import NonsingularTSMController
from fotsm.controllers.baselines.super_twisting import SuperTwistingController
from fotsm.controllers.joint.baselines import ComputedTorquePD, JointLinearSMC
from fotsm.controllers.joint.multi_joint import (
    DecentralisedModelFreeController,
    MultiJointModelBasedController,
)
from fotsm.controllers.paper.model_based import ModelBasedController
from fotsm.controllers.paper.model_free import ModelFreeController
from fotsm.errors import ConfigurationError

Builder = Callable[..., SampledController]


@dataclass(frozen=True)
class ControllerKind:
    """A controller known by name: how to build it, and what it must know of the plant."""

    name: str
    build: Builder
    needs: tuple[str, ...]
    description: str


def _model_based(plant: Any, Ts: float, **given: Any) -> SampledController:
    allowed = MANIFOLD_PARAMS | NETWORK_PARAMS | LOOP_OPTION_PARAMS | {"k_eta", "gamma", "f", "b", "initial_u2", "discretization"}
    params = take(given, allowed, {"k_eta", "gamma"}, "model-based")
    manifold = manifold_from_params(params, plant.n_states)
    network = network_from_params(params, plant.n_states + 1)
    options = loop_options(params)
    return ModelBasedController(manifold, network, Ts=Ts, **model_from_params(plant, params), **options, **params)


def _model_free(plant: Any, Ts: float, **given: Any) -> SampledController:
    allowed = (
        MANIFOLD_PARAMS
        | NETWORK_PARAMS
        | LOOP_OPTION_PARAMS
        | {"k_eta", "gamma", "chi", "initial_u", "discretization", "nominal_b"}
    )
    params = take(given, allowed, {"k_eta", "gamma", "chi"}, "model-free")
    manifold = manifold_from_params(params, plant.n_states)
    network = network_from_params(params, plant.n_states + 1)
    options = loop_options(params)
    return ModelFreeController(manifold, network, Ts=Ts, **options, **params)


def _on_linear_manifold(kind: str, build: Builder) -> Builder:
    """`build` with every alpha_i = 1: the linear full-order case of Remark 6."""

    def linear(plant: Any, Ts: float, **given: Any) -> SampledController:
        if "alpha" in given or "alphas" in given:
            raise ConfigurationError(
                f"controller '{kind}-linear' has every alpha_i = 1 (Remark 6): give beta or poles, not alpha"
            )
        return build(plant, Ts, alpha=1, **given)

    return linear


def _decentralised_model_free(plant: Any, Ts: float, **given: Any) -> SampledController:
    allowed = (
        MANIFOLD_PARAMS | NETWORK_PARAMS | {"reference", "k_eta", "gamma", "chi", "initial_u", "discretization", "nominal_b"}
    )
    params = take(given, allowed, {"reference", "k_eta", "gamma", "chi"}, "decentralised-model-free")
    order = order_per_joint(plant)
    reference = reference_from_spec(params.pop("reference"), plant.n_inputs)
    manifold = joint_manifold(params, order)
    network = network_from_params(params, order + 1)
    return DecentralisedModelFreeController(reference, manifold, network, Ts=Ts, **params)


def _multi_joint_model_based(plant: Any, Ts: float, **given: Any) -> SampledController:
    allowed = MANIFOLD_PARAMS | NETWORK_PARAMS | MODEL_PARAMS | {"reference", "k_eta", "gamma", "initial_u2", "discretization"}
    params = take(given, allowed, {"reference", "k_eta", "gamma"}, "multi-joint-model-based")
    model = nominal_model(plant, params)
    reference = reference_from_spec(params.pop("reference"), model.n_joints)
    manifold = joint_manifold(params, 2)
    network = network_from_params(params, 3)
    return MultiJointModelBasedController(reference, model, manifold, network, Ts=Ts, **params)


def _computed_torque(plant: Any, Ts: float, **given: Any) -> SampledController:
    params = take(given, MODEL_PARAMS | {"reference", "kp", "kd"}, {"reference", "kp", "kd"}, "computed-torque-pd")
    model = nominal_model(plant, params)
    return ComputedTorquePD(reference_from_spec(params.pop("reference"), model.n_joints), model, Ts=Ts, **params)


def _joint_linear_smc(plant: Any, Ts: float, **given: Any) -> SampledController:
    allowed = MODEL_PARAMS | {"reference", "lam", "k", "boundary_layer"}
    params = take(given, allowed, {"reference", "lam", "k"}, "joint-linear-smc")
    model = nominal_model(plant, params)
    return JointLinearSMC(reference_from_spec(params.pop("reference"), model.n_joints), model, Ts=Ts, **params)


def _feng(plant: Any, Ts: float, **given: Any) -> SampledController:
    allowed = MANIFOLD_PARAMS | {"T", "k_d", "k_T", "eta", "f", "b", "initial_un"}
    params = take(given, allowed, {"T", "k_d", "k_T", "eta"}, "feng-2014")
    manifold = manifold_from_params(params, plant.n_states)
    return FengFOTSMController(manifold, Ts=Ts, **model_from_params(plant, params), **params)


def _linear_smc(kind: str, boundary_layer: bool) -> Builder:
    def build(plant: Any, Ts: float, **given: Any) -> SampledController:
        allowed = {"c", "poles", "K", "q", "f", "b"} | ({"boundary_layer"} if boundary_layer else {"discretization"})
        params = take(given, allowed, {"K", "boundary_layer"} if boundary_layer else {"K"}, kind)
        c = surface_from_params(params, plant.n_states)
        return LinearSlidingModeController(c, Ts=Ts, **model_from_params(plant, params), **params)

    return build


def _ntsm(plant: Any, Ts: float, **given: Any) -> SampledController:
    params = take(given, {"beta", "p", "q", "K", "f", "b"}, {"beta", "p", "q", "K"}, "ntsm")
    if plant.n_states != 2:
        raise ConfigurationError(
            f"controller 'ntsm' (Feng, Yu and Man 2002) is for second-order plants; the plant has {plant.n_states} states"
        )
    return NonsingularTSMController(Ts=Ts, **model_from_params(plant, params), **params)


def _super_twisting(plant: Any, Ts: float, **given: Any) -> SampledController:
    params = take(given, {"c", "poles", "k1", "k2", "f", "b", "initial_w", "discretization"}, {"k1", "k2"}, "super-twisting")
    c = surface_from_params(params, plant.n_states)
    return SuperTwistingController(c, Ts=Ts, **model_from_params(plant, params), **params)


KINDS: tuple[ControllerKind, ...] = (
    ControllerKind("model-based", _model_based, ModelBasedController.needs, "the paper's Eqs. (6)-(9)"),
    ControllerKind("model-free", _model_free, ModelFreeController.needs, "the paper's Eqs. (23), (28), (29)"),
    ControllerKind(
        "decentralised-model-free",
        _decentralised_model_free,
        DecentralisedModelFreeController.needs,
        "the paper's Eqs. (23), (28), (29) on each joint's tracking errors",
    ),
    ControllerKind(
        "multi-joint-model-based",
        _multi_joint_model_based,
        MultiJointModelBasedController.needs,
        "the paper's Eqs. (6)-(9) vectorised over the joints, with a nominal manipulator model",
    ),
    ControllerKind(
        "computed-torque-pd", _computed_torque, ComputedTorquePD.needs, "inverse dynamics with PD feedback (baseline)"
    ),
    ControllerKind(
        "joint-linear-smc", _joint_linear_smc, JointLinearSMC.needs, "linear sliding mode with the nominal model (baseline)"
    ),
    ControllerKind(
        "feng-2014",
        _feng,
        FengFOTSMController.needs,
        "Feng, Han and Yu (2014): the paper's [20], model and disturbance bounds known",
    ),
    ControllerKind(
        "model-based-linear",
        _on_linear_manifold("model-based", _model_based),
        ModelBasedController.needs,
        "the paper's model-based law on the linear full-order manifold (Remark 6)",
    ),
    ControllerKind(
        "model-free-linear",
        _on_linear_manifold("model-free", _model_free),
        ModelFreeController.needs,
        "the paper's model-free law on the linear full-order manifold (Remark 6)",
    ),
    ControllerKind(
        "linear-smc",
        _linear_smc("linear-smc", False),
        LinearSlidingModeController.needs,
        "conventional sliding mode, s = x_n + c^T x, sgn switching",
    ),
    ControllerKind(
        "linear-smc-sat",
        _linear_smc("linear-smc-sat", True),
        LinearSlidingModeController.needs,
        "conventional sliding mode with a boundary layer sat(s / phi)",
    ),
    ControllerKind(
        "ntsm",
        _ntsm,
        NonsingularTSMController.needs,
        "Feng, Yu and Man (2002) nonsingular terminal sliding mode, second-order plants",
    ),
    ControllerKind(
        "super-twisting",
        _super_twisting,
        SuperTwistingController.needs,
        "Levant (1993) super-twisting on s = x_n + c^T x, model known",
    ),
)
#: The kinds by name.
REGISTRY: dict[str, ControllerKind] = {kind.name: kind for kind in KINDS}


def controller_kind(name: str) -> ControllerKind:
    """The kind called `name`, or an error that lists the known kinds."""
    if name not in REGISTRY:
        raise ConfigurationError(f"controller kind must be one of {', '.join(sorted(REGISTRY))}; got {name!r}")
    return REGISTRY[name]


def build_controller(name: str, plant: Any, Ts: float, **params: Any) -> SampledController:
    """Build the controller `name` for `plant` at sample period Ts from plain parameters."""
    return controller_kind(name).build(plant, Ts, **params)
