"""The design fields that several controller kinds share, each declared once with its checks and
its plain form (`controllers.design`): the sample period, the manifold of Eq. (2), the network
of Eq. (5), the estimator of x_n', the anti-windup, the model f and b, the relative-degree
surface of the conventional laws, per-joint gains, the reference and the nominal manipulator.

A kind's design writes, for example, `manifold: FOTSMManifold = manifold()`; the plain names
that give it (`alpha` or `alphas`, `beta` or `poles`, `regularization`), their types and what
they mean are declared here, once.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Literal

import numpy as np

from fotsm._validation import one_of, positive, positive_int, real_number, vector
from fotsm.controllers.anti_windup import METHODS, AntiWindup
from fotsm.controllers.derivative import (
    LEVANT_GAINS,
    BackwardDifference,
    FilteredDifference,
    LevantDifferentiator,
)
from fotsm.controllers.design import MISSING, REQUIRED, AsGiven, Check, Context, Group, Number, Plain, declared
from fotsm.controllers.discretization import DISCRETIZATIONS
from fotsm.errors import ConfigurationError
from fotsm.kernels.functions import ScalarFunction, scalar_function
from fotsm.manifold.hurwitz import beta_from_poles, closed_loop_poles, is_hurwitz
from fotsm.manifold.surface import FOTSMManifold
from fotsm.networks.rbf import RBFNetwork
from fotsm.signals import SignalVector, reference_from_spec
from fotsm.systems.manipulator import PlanarManipulator

#: The plain type of a gain given per joint: one number for every joint, or one each.
PerJoint = Number | list[Number]
#: The largest network a file may ask for (n_nodes).
MAX_NODES = 10_000
#: The estimators of x_n' by name, as `derivative` gives them.
DERIVATIVE_KINDS = ("backward", "filtered", "levant")


# --- checks -----------------------------------------------------------------------------


def instance_of(kind: type, what: str) -> Check:
    """A check that the value is a `kind` (`what` names it in the error)."""

    def check(name: str, value: Any) -> None:
        if not isinstance(value, kind):
            raise ConfigurationError(f"{name} must be {what}; got {value!r}")

    return check


def optional(check: Check) -> Check:
    """`check`, or None."""

    def optional_check(name: str, value: Any) -> None:
        if value is not None:
            check(name, value)

    return optional_check


def each(check: Check) -> Check:
    """`check` on a value, or on every entry of a list or tuple of them (one per joint)."""

    def check_each(name: str, value: Any) -> None:
        if isinstance(value, list | tuple | np.ndarray):
            for i, entry in enumerate(value):
                check(f"{name}[{i}]", entry)
        else:
            check(name, value)

    return check_each


def number(
    description: str, check: Check = positive, *, default: Any = REQUIRED, unit: str = "", positional: bool = False
) -> Any:
    """A number as given: a gain, a rate, an initial value (sweeps and tunes may vary it)."""
    return declared(description, default=default, check=check, unit=unit, form=AsGiven(Number), positional=positional)


def per_joint_number(description: str, check: Check = positive, *, default: Any = REQUIRED) -> Any:
    """A number for every joint, or one per joint (sweeps and tunes may vary it)."""
    return declared(description, default=default, check=each(check), form=AsGiven(PerJoint))


def discretization() -> Any:
    """How the law's sign is discretised (`controllers.discretization`): "explicit", the default,
    or "implicit" (docs/digital-sliding-mode.md). Not varied by sweeps: it changes the arrays."""
    return declared(
        "the sign of s: 'explicit' (of the measured s) or 'implicit' (of the predicted next s, backward Euler)",
        default=DISCRETIZATIONS[0],
        check=lambda name, value: one_of(name, value, DISCRETIZATIONS),
        form=AsGiven(Literal[DISCRETIZATIONS], runtime=False),
    )


def nominal_b(*, per_joint: bool = False) -> Any:
    """The nominal input gain b^ the implicit sign of the model-free law predicts with (None
    with the explicit sign), one for every joint or one per joint."""
    return declared(
        "a nominal input gain b^ > 0 for discretization = 'implicit' (an upper bound on b never overshoots)",
        default=None,
        check=each(optional(positive)) if per_joint else optional(positive),
        form=AsGiven(PerJoint if per_joint else Number, runtime=False),
    )


def sample_period() -> Any:
    """T_s: the experiment's, not a plain parameter of the kind."""
    return declared("the sample period T_s at which the law runs", check=positive, unit="s")


# --- the manifold of Eq. (2) ------------------------------------------------------------

_ALPHA = Plain(
    "alpha",
    Number | str,
    "alpha of Eq. (3), from which every exponent alpha_i follows ('9/16' or 0.5625)",
    True,
    alternative="alphas",
)
_ALPHAS = Plain(
    "alphas", list[Number | str], "the n exponents alpha_1..alpha_n of Eq. (2) instead of alpha", True, alternative="alpha"
)
_BETA = Plain(
    "beta", list[Number], "beta_1..beta_n of Eq. (2), the coefficients of a Hurwitz polynomial", True, alternative="poles"
)
_POLES = Plain(
    "poles", list[Number], "the n poles of p^n + beta_n p^(n-1) + ... + beta_1 (Eq. 2), instead of beta", True, alternative="beta"
)
_WIDTH = Plain("regularization", Number, "the width within which each sig^alpha_i of Eq. (2) is a finite-slope cubic", True)


def _manifold_of(given: dict[str, Any], context: Context) -> FOTSMManifold:
    """The manifold of `alpha` or `alphas`, `beta` or `poles`, and `regularization`, of the
    context's order."""
    if ("beta" in given) == ("poles" in given):
        raise ConfigurationError("give exactly one of beta or poles for the manifold")
    beta = given["beta"] if "beta" in given else beta_from_poles(given["poles"])
    manifold = FOTSMManifold(beta, given.get("alpha"), alphas=given.get("alphas"), regularization=given.get("regularization"))
    if manifold.order != context.order:
        if context.what is None:
            raise ConfigurationError(f"the manifold has order {manifold.order} but the plant has {context.order} states")
        raise ConfigurationError(
            f"{context.what} need a manifold of order {context.order} (give {context.order} beta or poles); "
            f"got order {manifold.order}"
        )
    return manifold


def _exact(check: Check) -> Check:
    """`check`, refusing a regularised manifold (for a law that runs the exact powers)."""

    def exact(name: str, value: Any) -> None:
        check(name, value)
        for manifold in value if isinstance(value, list | tuple) else [value]:
            if manifold.regularization is not None:
                raise ConfigurationError(
                    f"{name}: this law runs the exact powers of Eq. (2); give a manifold without regularization"
                )

    return exact


def manifold(*, regularised: bool = True, per_joint: bool = False) -> Any:
    """The manifold of Eq. (2) (positional): from alpha or alphas, beta or poles, and, for a law
    that regularises its powers, regularization; one for every joint or one per joint."""
    one = instance_of(FOTSMManifold, "a FOTSMManifold")
    check = each(one) if per_joint else one
    names = (_ALPHA, _ALPHAS, _BETA, _POLES, _WIDTH) if regularised else (_ALPHA, _ALPHAS, _BETA, _POLES)
    return declared(
        "the full-order manifold s of Eq. (2): beta (or its poles) and alpha (Eq. 3)",
        check=check if regularised else _exact(check),
        form=Group(names, _manifold_of),
        positional=True,
    )


# --- the network of Eq. (5) -------------------------------------------------------------

_NODES = Plain("n_nodes", int, f"the number l of Gaussian nodes of Eq. (5), at most {MAX_NODES}", default=5)
_RANGE = Plain(
    "node_range",
    list[Number] | list[list[Number]],
    "(lo, hi) of the line of centres through [lo, hi]^(n+1), or one pair per input of Eq. (5)",
    True,
    default=[-1.0, 1.0],
)
_SPREAD = Plain("width", Number, "the width omega of every Gaussian of Eq. (5) (default: the centres' spacing)", True)


def _network_of(given: dict[str, Any], context: Context) -> RBFNetwork:
    nodes = positive_int("n_nodes", given.get("n_nodes", _NODES.default))
    if nodes > MAX_NODES:
        raise ConfigurationError(f"n_nodes must be at most {MAX_NODES}; got {nodes}")
    return RBFNetwork.evenly_spaced(context.order + 1, nodes, given.get("node_range", tuple(_RANGE.default)), given.get("width"))


#: The network of Eq. (5) from plain values: the default layout's size, range and width.
NETWORK = Group((_NODES, _RANGE, _SPREAD), _network_of)


def network(*, per_joint: bool = False) -> Any:
    """The RBF network of Eq. (5) on y = [x, x_n'] (positional; None: the default layout): the
    default layout from n_nodes, node_range and width."""
    one = optional(instance_of(RBFNetwork, "an RBFNetwork"))
    return declared(
        "the RBF network of Eq. (5) on y = [x_1..x_n, x_n'] (None: RBFNetwork.evenly_spaced(n + 1))",
        default=None,
        check=each(one) if per_joint else one,
        form=NETWORK,
        positional=True,
    )


def initial_weights() -> Any:
    """W(0), from Python only (a file starts from zeros)."""
    return declared("W(0), one weight per node of Eq. (5) (None: zeros)", default=None)


# --- the estimator of x_n' --------------------------------------------------------------

_TIME_CONSTANT = Plain("derivative_time_constant", Number, "the filtered difference's time constant tau", True, unit="s")
_LIPSCHITZ = Plain("levant_lipschitz", Number, "L >= |x_n^(r+1)| of Levant's differentiator", True)
_LEVANT_ORDER = Plain("levant_order", int, "the order r of Levant's differentiator", default=2)


def _derivative_of(kinds: tuple[str, ...]) -> Callable[[dict[str, Any], Context], Any]:
    """The estimator of `derivative` (one of `kinds`; "backward" by default) from the parameters of that one."""

    def make(given: dict[str, Any], context: Context) -> Any:
        kind = given.get("derivative", DERIVATIVE_KINDS[0])
        if kind not in kinds:
            raise ConfigurationError(f"derivative must be one of {', '.join(map(repr, kinds))}; got {kind!r}")
        return _estimator(kind, given)

    return make


def _estimator(kind: str, given: dict[str, Any]) -> Any:
    """The estimator `kind` from its parameters in `given` (MISSING for the default, backward)."""
    needed = {"backward": (), "filtered": ("derivative_time_constant",), "levant": ("levant_lipschitz",)}[kind]
    optional_names = ("levant_order",) if kind == "levant" else ()
    stray = [name for name in given if name != "derivative" and name not in needed + optional_names]
    if stray:
        raise ConfigurationError(f"{', '.join(stray)} is not a parameter of derivative = {kind!r}")
    missing = [name for name in needed if name not in given]
    if missing:
        raise ConfigurationError(f"derivative = {kind!r} needs {', '.join(missing)}")
    if kind == "filtered":
        return FilteredDifference(positive("derivative_time_constant", given["derivative_time_constant"]))
    if kind == "levant":
        order = positive_int("levant_order", given.get("levant_order", _LEVANT_ORDER.default))
        if order >= len(LEVANT_GAINS):
            raise ConfigurationError(
                f"levant_order must be at most {len(LEVANT_GAINS) - 1} (Levant's gains go that far); got {order}"
            )
        return LevantDifferentiator(positive("levant_lipschitz", given["levant_lipschitz"]), order)
    return MISSING


def derivative(*, levant: bool = True, per_joint: bool = False) -> Any:
    """The estimator of x_n' (the backward difference by default): from derivative and its
    parameters; `levant` for a law that runs Levant's differentiator; one for every joint or
    one per joint."""
    kinds = DERIVATIVE_KINDS if levant else DERIVATIVE_KINDS[:2]
    estimators: tuple[type, ...] = (BackwardDifference, FilteredDifference, LevantDifferentiator)
    names = [Plain("derivative", Literal[kinds], "the estimator of x_n'", default=DERIVATIVE_KINDS[0]), _TIME_CONSTANT]
    if levant:
        names += [_LIPSCHITZ, _LEVANT_ORDER]
    else:
        estimators = estimators[:2]
    one = instance_of(estimators, " or ".join(kind.__name__ for kind in estimators))  # type: ignore[arg-type]
    return declared(
        "the estimator of x_n' (Section 3: the backward difference)",
        default=BackwardDifference(),
        check=each(one) if per_joint else one,
        form=Group(tuple(names), _derivative_of(kinds)),
    )


# --- the anti-windup --------------------------------------------------------------------

_SCHEME = Plain(
    "anti_windup", Literal[tuple(METHODS)], "how the integrator is kept from winding up: 'clamping' or 'back-calculation'"
)
_U_MAX = Plain("u_max", Number, "the actuator's upper limit (and -u_max the lower one, without u_min)", True)
_U_MIN = Plain("u_min", Number, "the actuator's lower limit", True)
_TRACKING = Plain("tracking_time", Number, "back-calculation's tracking time constant T_t", True, unit="s")


def _anti_windup_of(given: dict[str, Any], context: Context) -> Any:
    limits = {name: given[name] for name in ("u_max", "u_min", "tracking_time") if name in given}
    scheme = given.get("anti_windup")
    if scheme is None:
        if limits:
            raise ConfigurationError(f"{', '.join(limits)} need anti_windup = 'clamping' or 'back-calculation'")
        return MISSING
    if "u_max" not in limits:
        raise ConfigurationError(f"anti_windup = {scheme!r} needs u_max (the actuator's limit)")
    for name, value in limits.items():  # named as a file names them (AntiWindup says anti_windup.u_max)
        check = positive if name == "tracking_time" or (name == "u_max" and "u_min" not in limits) else real_number
        check(name, value)
    return AntiWindup(method=scheme, **limits)


def anti_windup(description: str) -> Any:
    """The actuator's limits known to the law and its anti-windup (None: no limit)."""
    return declared(
        description,
        default=None,
        check=optional(instance_of(AntiWindup, "a fotsm.AntiWindup or None")),
        form=Group((_SCHEME, _U_MAX, _U_MIN, _TRACKING), _anti_windup_of),
    )


# --- the model f, b ---------------------------------------------------------------------


def _check_function(name: str, value: Any) -> None:
    scalar_function(name, value)


def _plant_model(name: str) -> Callable[[dict[str, Any], Context], Any]:
    def model(given: dict[str, Any], context: Context) -> Any:
        if name in given:
            return given[name]
        own = getattr(context.plant, name, None)  # a chain's f or b (`ModelledChain`)
        if not isinstance(own, ScalarFunction):
            raise ConfigurationError("a model-based controller needs f and b: give them, or use a chain system")
        return own.source

    return model


def model_function(name: str, description: str, *, default: Any = REQUIRED) -> Any:
    """The model's f or b (Eq. 1): a number or a function of (t, x); a file gives a number or
    an expression of x1..xn and t, and the plant's own by default (a chain system's)."""
    plain = Plain(name, Number | str, f"{description}: a number or an expression of x1..xn and t (the plant's own by default)")
    return declared(description, default=default, check=_check_function, form=Group((plain,), _plant_model(name)))


# --- the surface s = x_m + c^T x of the conventional laws -------------------------------


def surface_vector(c: Sequence[float] | np.ndarray) -> np.ndarray:
    """`c = [c_1, ..., c_{m-1}]` of $s = x_m + \\sum_{i<m} c_i x_i$ as a vector (empty for m = 1)."""
    if isinstance(c, list | tuple | np.ndarray) and len(c) == 0:
        return np.zeros(0)
    return vector("c", c)


def surface_gains(c: Sequence[float] | np.ndarray) -> np.ndarray:
    """`c` as a vector (`surface_vector`), checked: on s = 0 the state obeys
    $p^{m-1} + c_{m-1} p^{m-2} + \\dots + c_1$, which must be Hurwitz."""
    gains = surface_vector(c)
    if gains.size and not is_hurwitz(gains):
        roots = np.array2string(closed_loop_poles(gains), precision=4, separator=", ")
        raise ConfigurationError(
            f"c = {gains.tolist()} is not Hurwitz: on s = 0 the state has the poles {roots}; every pole needs "
            "a negative real part (give the surface's poles instead)"
        )
    return gains


def _surface_of(relative_degree: int) -> Callable[[dict[str, Any], Context], Any]:
    def surface(given: dict[str, Any], context: Context) -> Any:
        count = context.order - relative_degree
        if count == 0 and not given:
            return np.zeros(0)
        if ("c" in given) == ("poles" in given):
            raise ConfigurationError(f"give exactly one of c or poles for the sliding surface {_surface_text(relative_degree)}")
        gains = surface_gains(given["c"]) if "c" in given else beta_from_poles(given["poles"])
        if gains.size != count:
            raise ConfigurationError(
                f"the surface {_surface_text(relative_degree)} of a plant with {context.order} states needs {count} gains "
                f"(or poles); got {gains.size}"
            )
        return gains

    return surface


def _surface_text(relative_degree: int) -> str:
    return "s = x_n + c^T x" if relative_degree == 1 else f"sigma = x_(n-{relative_degree - 1}) + c^T x"


def surface(relative_degree: int = 1) -> Any:
    """The gains c (positional) of the linear surface of relative degree `relative_degree` in u:
    $s = x_{n-r+1} + \\sum_{i \\le n-r} c_i x_i$; from c, or from its poles."""
    names = (
        Plain(
            "c", list[Number], "c_1..c_(n-r) of the surface: the coefficients of a Hurwitz polynomial", True, alternative="poles"
        ),
        Plain("poles", list[Number], "the poles of the surface's polynomial, instead of c", True, alternative="c"),
    )

    def check(name: str, value: Any) -> None:
        surface_gains(value)

    return declared(
        "the surface's gains c = [c_1, ..., c_(n-r)] (Hurwitz; empty when r = n)",
        check=check,
        form=Group(names, _surface_of(relative_degree)),
        positional=True,
    )


# --- joint space: the reference and the nominal model -----------------------------------


def _reference_of(given: dict[str, Any], context: Context) -> SignalVector:
    return reference_from_spec(given["reference"], context.plant.n_inputs)


def reference() -> Any:
    """q_d(t), one component per joint (positional)."""
    plain = Plain(
        "reference",
        str | dict[str, Any],
        "q_d(t): a built-in name ('feng-2002') or a mapping {kind = 'sinusoids' or 'point-to-point', ...}",
        required=True,
    )
    return declared(
        "the reference q_d(t) and its derivatives, one component per joint (Remark 7)",
        check=instance_of(SignalVector, "a SignalVector (one signal per joint)"),
        form=Group((plain,), _reference_of),
        positional=True,
    )


_MODEL = Plain("model", None, "the nominal PlanarManipulator (the plant by default)")
_SCALE = Plain(
    "model_scale", Number, "the nominal model's masses, inertias and friction times this (1: exact)", True, default=1.0
)


def _nominal_model_of(given: dict[str, Any], context: Context) -> PlanarManipulator:
    model = given.get("model", context.plant)
    if not isinstance(model, PlanarManipulator):
        raise ConfigurationError(
            f"this controller needs a nominal model: a PlanarManipulator plant, or give model; got {model!r}"
        )
    scale = given.get("model_scale", _SCALE.default)
    return model if scale == 1.0 else model.scaled(real_number("model_scale", scale))


def nominal_model() -> Any:
    """The nominal manipulator M, C, G, F (positional): the plant, or `model`, times model_scale."""
    return declared(
        "the nominal manipulator model M, C, G, F (possibly wrong)",
        check=instance_of(PlanarManipulator, "a PlanarManipulator (the nominal model)"),
        form=Group((_MODEL, _SCALE), _nominal_model_of, first=True),
        positional=True,
    )
