"""Joint-space tracking (Remark 7): the controllers act on the tracking errors of every joint.

A plant of m joints and order r per joint has the state $x = [q, \\dot q, \\dots, q^{(r-1)}]$
(blocks of m; a manipulator has r = 2). A reference $q_d(t)$ (`fotsm.signals.SignalVector`)
gives its derivatives exactly. The controllers' `prepare` writes the errors joint by joint,

$$z_{r i + k} = e_i^{(k)} = q_i^{(k)} - q_{d,i}^{(k)}(t),\\qquad k = 0..r-1,$$

so that $z_{[ri, ri + r)}$ is joint i's chain state, the x of the paper's Eq. (1). A controller
with a nominal model $\\hat M, \\hat h = \\hat C\\dot q + \\hat G + \\hat F$ of a manipulator (a
`PlanarManipulator`, possibly wrong) also gets, after the 2m errors,

$$\\ddot q_d\\ (m),\\qquad \\hat g = \\hat h + \\hat M \\ddot q_d\\ (m),\\qquad \\hat M\\ (m^2,\\ \\text{row major}),$$

and maps a virtual control v (the errors' acceleration it asks for) to the torque
$\\tau = \\hat g + \\hat M v$: the error dynamics $\\ddot e = f + B\\tau$ of the model have
$B = \\hat M^{-1}$ and $f = -\\hat M^{-1}\\hat h - \\ddot q_d$, so $\\tau = B^{-1}(v - f)$.
"""

from __future__ import annotations

from typing import Any, TypeVar

import numpy as np

from fotsm._validation import format_array, positive_int
from fotsm.controllers.design import DeclaredController, Design
from fotsm.errors import ConfigurationError
from fotsm.kernels.jit import kernel
from fotsm.kernels.layout import Block, Layout
from fotsm.signals import SignalVector, signal_derivative
from fotsm.systems.manipulator import PlanarManipulator
from fotsm.systems.manipulator_kernels import bias_torques, mass_matrix

NO_MODEL = -1.0
#: The `prepare` parameters: m, the order r, the offset of the model's parameters (`NO_MODEL`
#: without one), then the packed reference and, with a model, the model's parameters.
TRACKING: Layout = Layout(
    "joints",
    "order",
    "model",
    blocks=(
        Block("reference", lambda h: None if h["model"] == NO_MODEL else int(h["model"]) - TRACKING.size),
        Block("model_params", lambda h: 0 if h["model"] == NO_MODEL else None),
    ),
)
T_JOINTS, T_ORDER, T_MODEL = TRACKING.offsets("joints", "order", "model")
T_HEADER = TRACKING.size


@kernel
def write_tracking_errors(t, x, params, z):  # type: ignore[no-untyped-def]
    """z[r i + k] = x[k m + i] - q_d,i^(k)(t) for every joint i and order k < r."""
    m = int(params[T_JOINTS])
    r = int(params[T_ORDER])
    reference = params[T_HEADER:]
    for i in range(m):
        for k in range(r):
            z[r * i + k] = x[k * m + i] - signal_derivative(t, reference, i, k)


@kernel
def track_errors(t, x, params, z):  # type: ignore[no-untyped-def]
    """`prepare` of the controllers that know only the measured state and the reference."""
    write_tracking_errors(t, x, params, z)


@kernel
def track_with_model(t, x, params, z):  # type: ignore[no-untyped-def]
    """`prepare` of the controllers with a nominal manipulator model: the errors, then
    q_d'', g = h + M q_d'' and M of the model at the measured state (see the module doc)."""
    write_tracking_errors(t, x, params, z)
    m = int(params[T_JOINTS])
    model = params[int(params[T_MODEL]) :]
    reference = params[T_HEADER:]
    acceleration = z[2 * m : 3 * m]
    feedforward = z[3 * m : 4 * m]
    inertia = z[4 * m : 4 * m + m * m]
    for i in range(m):
        acceleration[i] = signal_derivative(t, reference, i, 2)
    mass_matrix(model, t, x[:m], inertia)
    bias_torques(model, t, x[:m], x[m : 2 * m], feedforward)
    for i in range(m):
        for j in range(m):
            feedforward[i] += inertia[i * m + j] * acceleration[j]


@kernel
def torque_from_virtual_control(z, v, u):  # type: ignore[no-untyped-def]
    """$\\tau = \\hat g + \\hat M v$ with g and M as prepared in z (m = v.size joints)."""
    m = v.size
    for i in range(m):
        total = z[3 * m + i]
        for j in range(m):
            total += z[4 * m + i * m + j] * v[j]
        u[i] = total


def model_z_size(n_joints: int) -> int:
    """The size of z prepared by `track_with_model`."""
    return 4 * n_joints + n_joints * n_joints


def tracking_params(reference: SignalVector, order: int, model: PlanarManipulator | None = None) -> np.ndarray:
    """The `prepare` parameters (reference and model checked by the kind's declaration): header,
    the packed reference, then the model's parameters."""
    order = positive_int("order", order)
    packed = reference.packed()
    if model is None:
        return TRACKING.pack(joints=reference.size, order=order, model=NO_MODEL, reference=packed, model_params=[])
    if model.n_joints != reference.size:
        raise ConfigurationError(f"the model has {model.n_joints} joints but the reference has {reference.size} components")
    return TRACKING.pack(
        joints=reference.size, order=order, model=T_HEADER + packed.size, reference=packed, model_params=model.params
    )


def per_joint(name: str, value: Any, n_joints: int) -> list[Any]:
    """`value` for every joint: a sequence of n_joints values, or one value for all."""
    if isinstance(value, list | tuple | np.ndarray):
        values = list(value)
        if len(values) != n_joints:
            raise ConfigurationError(f"{name} must be one value or {n_joints} (one per joint); got {len(values)}")
        return values
    return [value] * n_joints


def order_per_joint(plant: Any) -> int:
    """The plant's order per joint: its states over its inputs."""
    if plant.n_states % plant.n_inputs:
        raise ConfigurationError(
            f"a joint-space controller needs the states in blocks of the {plant.n_inputs} inputs; the plant has {plant.n_states} states"
        )
    return int(plant.n_states // plant.n_inputs)


J = TypeVar("J", bound=Design)


class TrackingController(DeclaredController[J]):
    """Base of the joint-space controllers: a reference of m joints, an order r per joint."""

    reference: SignalVector
    n_joints: int
    order: int

    def _set_tracking(self, reference: SignalVector, order: int) -> None:
        self.reference = reference
        self.n_joints = reference.size
        self.order = order

    @property
    def s(self) -> np.ndarray:  # type: ignore[override]
        """Each joint's sliding variable s1, s2, ... at the last sample."""
        return np.array([self.signal(f"s{i}") for i in range(1, self.n_joints + 1)])

    def tracking_errors(self, t: float, x: Any) -> np.ndarray:
        """e = q - q_d (the first error of each joint) at time t for the state x."""
        state = np.asarray(x, dtype=np.float64)
        return state[: self.n_joints] - self.reference.evaluate(t)

    def _describe_knowledge(self, z: np.ndarray) -> str:
        errors = z[: self.n_joints * self.order]
        return f", tracking errors (per joint: e, e', ...) = {format_array(errors)}"


def tracking_reference(controller: object) -> SignalVector | None:
    """The reference $q_d(t)$ that `controller` tracks; None unless it is a `TrackingController`."""
    return controller.reference if isinstance(controller, TrackingController) else None
