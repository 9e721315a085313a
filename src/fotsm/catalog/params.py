"""Design objects from plain parameters (numbers, lists, strings), as experiment files give them.

Every function pops the names it reads from `params`, so that the builder that calls it can
hand what is left to the controller's constructor. Parameters shared by the FOTSM controllers:
the manifold as `alpha` (Eq. 3) or `alphas`, and `beta` or `poles`; the network as `n_nodes`,
`node_range` (one (lo, hi) pair or one per input) and `width` (the default layout otherwise).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from fotsm._validation import positive, positive_int
from fotsm.controllers.anti_windup import AntiWindup
from fotsm.controllers.baselines.known_model import surface_gains
from fotsm.controllers.derivative import LEVANT_GAINS, FilteredDifference, LevantDifferentiator
from fotsm.errors import ConfigurationError
from fotsm.manifold.hurwitz import beta_from_poles
from fotsm.manifold.surface import FOTSMManifold
from fotsm.networks.rbf import RBFNetwork
from fotsm.systems.chain import ModelledChain
from fotsm.systems.manipulator import PlanarManipulator

MANIFOLD_PARAMS = frozenset({"alpha", "alphas", "beta", "poles"})
#: The estimator of x_n' as plain numbers and names (see `derivative_option`), and the
#: regularised power of the manifold: the options every FOTSM law takes, the joint laws too.
DERIVATIVE_PARAMS = frozenset({"regularization", "derivative", "derivative_time_constant", "levant_lipschitz", "levant_order"})
#: The paper's laws' real-loop options (see `loop_options`): those, and the anti-windup.
LOOP_OPTION_PARAMS = DERIVATIVE_PARAMS | {"anti_windup", "u_max", "u_min", "tracking_time"}
DERIVATIVE_KINDS = ("backward", "filtered", "levant")
NETWORK_PARAMS = frozenset({"n_nodes", "node_range", "width"})
MODEL_PARAMS = frozenset({"model", "model_scale"})


def take(params: Mapping[str, Any], allowed: set[str] | frozenset[str], required: set[str], kind: str) -> dict[str, Any]:
    """`params` checked against the names a kind allows and requires (a copy)."""
    unknown = set(params) - allowed
    if unknown:
        raise ConfigurationError(
            f"unknown parameter(s) {', '.join(sorted(unknown))} for controller {kind!r}; allowed: {', '.join(sorted(allowed))}"
        )
    missing = required - set(params)
    if missing:
        raise ConfigurationError(f"controller {kind!r} needs {', '.join(sorted(missing))}")
    return dict(params)


def manifold_from_params(params: dict[str, Any], order: int, what: str | None = None) -> FOTSMManifold:
    """The manifold of `alpha` or `alphas`, and `beta` or `poles`, of order `order`.

    `what` names what needs that order, for the error when the manifold does not have it
    (the plant's states by default).
    """
    if ("beta" in params) == ("poles" in params):
        raise ConfigurationError("give exactly one of beta or poles for the manifold")
    beta = params.pop("beta") if "beta" in params else beta_from_poles(params.pop("poles"))
    manifold = FOTSMManifold(
        beta, params.pop("alpha", None), alphas=params.pop("alphas", None), regularization=params.pop("regularization", None)
    )
    if manifold.order != order:
        if what is None:
            raise ConfigurationError(f"the manifold has order {manifold.order} but the plant has {order} states")
        raise ConfigurationError(
            f"{what} need a manifold of order {order} (give {order} beta or poles); got order {manifold.order}"
        )
    return manifold


def loop_options(params: dict[str, Any]) -> dict[str, Any]:
    """The estimator of x_n' and the anti-windup of the paper's laws from plain parameters:
    `derivative_option`, and `anti_windup` = "clamping" or "back-calculation" (with `u_max`,
    optional `u_min`, and `tracking_time`)."""
    options = derivative_option(params)
    limits = {name: params.pop(name) for name in ("u_max", "u_min", "tracking_time") if name in params}
    scheme = params.pop("anti_windup", None)
    if scheme is None and limits:
        raise ConfigurationError(f"{', '.join(limits)} need anti_windup = 'clamping' or 'back-calculation'")
    if scheme is not None:
        if "u_max" not in limits:
            raise ConfigurationError(f"anti_windup = {scheme!r} needs u_max (the actuator's limit)")
        options["anti_windup"] = AntiWindup(method=scheme, **limits)
    return options


def derivative_option(params: dict[str, Any]) -> dict[str, Any]:
    """{"derivative": the estimator of x_n'} from plain parameters (empty for the default):
    `derivative` = "backward" (default), "filtered" (with `derivative_time_constant`) or
    "levant" (with `levant_lipschitz` and `levant_order`, 2 by default); errors name these
    fields, as a file gives them."""
    kind = params.pop("derivative", "backward")
    if kind not in DERIVATIVE_KINDS:
        raise ConfigurationError(f"derivative must be one of {', '.join(map(repr, DERIVATIVE_KINDS))}; got {kind!r}")
    constant, lipschitz, order = (
        params.pop(name, None) for name in ("derivative_time_constant", "levant_lipschitz", "levant_order")
    )
    given = {"derivative_time_constant": constant, "levant_lipschitz": lipschitz, "levant_order": order}
    needed = {"backward": (), "filtered": ("derivative_time_constant",), "levant": ("levant_lipschitz",)}[kind]
    optional = {"levant": ("levant_order",)}.get(kind, ())
    stray = [name for name, value in given.items() if value is not None and name not in needed + optional]
    if stray:
        raise ConfigurationError(f"{', '.join(stray)} is not a parameter of derivative = {kind!r}")
    missing = [name for name in needed if given[name] is None]
    if missing:
        raise ConfigurationError(f"derivative = {kind!r} needs {', '.join(missing)}")
    if kind == "filtered":
        return {"derivative": FilteredDifference(positive("derivative_time_constant", constant))}
    if kind == "levant":
        highest = len(LEVANT_GAINS) - 1
        levels = 2 if order is None else positive_int("levant_order", order)
        if levels > highest:
            raise ConfigurationError(
                f"levant_order must be at most {highest} (the orders with Levant's gains); got {levels}: a higher order "
                "needs its own gains, which an experiment file cannot give (fotsm.LevantDifferentiator(lipschitz, order, "
                "gains=[...]) in Python)"
            )
        return {"derivative": LevantDifferentiator(positive("levant_lipschitz", lipschitz), levels)}
    return {}


def network_from_params(params: dict[str, Any], dim: int) -> RBFNetwork:
    """The default network layout with `n_nodes`, `node_range`, `width`."""
    return RBFNetwork.evenly_spaced(
        dim, params.pop("n_nodes", 5), params.pop("node_range", (-1.0, 1.0)), params.pop("width", None)
    )


def model_from_params(plant: Any, params: dict[str, Any]) -> dict[str, Any]:
    """The model f, b: as given, else the plant's own (a chain system's f and b)."""
    if "f" in params and "b" in params:
        return {"f": params.pop("f"), "b": params.pop("b")}
    if not isinstance(plant, ModelledChain):
        raise ConfigurationError("a model-based controller needs f and b: give them, or use a chain system")
    return {"f": params.pop("f", plant.f.source), "b": params.pop("b", plant.b.source)}


def surface_from_params(params: dict[str, Any], order: int) -> np.ndarray:
    """The gains c of the surface $s = x_n + c^T x$ from `c` or `poles` (n - 1 of them)."""
    if ("c" in params) == ("poles" in params):
        raise ConfigurationError("give exactly one of c or poles for the sliding surface s = x_n + c^T x")
    gains = surface_gains(params.pop("c")) if "c" in params else beta_from_poles(params.pop("poles"))
    if gains.size != order - 1:
        raise ConfigurationError(
            f"the surface s = x_n + c^T x of a plant with {order} states needs {order - 1} gains (or poles); got {gains.size}"
        )
    return gains


def order_per_joint(plant: Any) -> int:
    """The plant's order per joint: its states over its inputs."""
    if plant.n_states % plant.n_inputs:
        raise ConfigurationError(
            f"a joint-space controller needs the states in blocks of the {plant.n_inputs} inputs; the plant has {plant.n_states} states"
        )
    return int(plant.n_states // plant.n_inputs)


def joint_manifold(params: dict[str, Any], order: int) -> FOTSMManifold:
    """The manifold of each joint's tracking errors (e, e', ...), of order `order`."""
    return manifold_from_params(params, order, "each joint's tracking errors (e, e', ...)")


def nominal_model(plant: Any, params: dict[str, Any]) -> PlanarManipulator:
    """`model`, or the plant, with its masses, inertias and friction times `model_scale`."""
    model = params.pop("model", plant)
    if not isinstance(model, PlanarManipulator):
        raise ConfigurationError(
            f"this controller needs a nominal model: a PlanarManipulator plant, or give model; got {model!r}"
        )
    scale = params.pop("model_scale", 1.0)
    return model if scale == 1.0 else model.scaled(scale)
