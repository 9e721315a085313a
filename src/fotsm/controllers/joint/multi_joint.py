"""The paper's two controllers on a multi-joint plant (Remark 7), one FOTSM loop per joint.

Each joint i has its own manifold (Eq. 2) on its tracking errors $e_i, \\dot e_i, \\dots$, its own
RBF network (Eq. 5) and adapted weights (Eqs. 9, 29), and runs the paper's law kernel itself,
`model_free_law` or `model_based_law`, on its block of the arrays: the same compiled code as
the single-input controllers, not a copy.

- `DecentralisedModelFreeController` (Eqs. 23, 28, 29 per joint): torque i comes from joint i's
  measured angle and velocity (and the reference) only; the coupling between joints, gravity and
  the payload are left to each joint's network and its switching gain.
- `MultiJointModelBasedController` (Eqs. 6-9 vectorised): per joint the law of Eqs. (7)-(9) for
  the decoupled chain $\\ddot e_i = v_i$ (f = 0, b = 1) gives the virtual control
  $v_i = -\\sum_k \\beta_k \\operatorname{sig}^{\\alpha_k}(e_i^{(k-1)}) + u_{2,i}$, and the nominal
  model maps it to the torque $\\tau = \\hat M(q)(\\ddot q_d + v) + \\hat C\\dot q + \\hat G + \\hat F$:
  Eq. (6), $u = b^{-1}(u_1 + u_2)$, with $b^{-1} = \\hat M$ and $f = -\\hat M^{-1}\\hat h - \\ddot q_d$.
  The networks estimate the derivative of what the model misses (Eq. 8).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, TypeVar

import numpy as np

from fotsm._validation import real_number
from fotsm.controllers.base import LawParts
from fotsm.controllers.derivative import DerivativeEstimator
from fotsm.controllers.design import Context, Design
from fotsm.controllers.fields import (
    derivative,
    discretization,
    manifold,
    network,
    nominal_b,
    nominal_model,
    per_joint_number,
    reference,
    sample_period,
)
from fotsm.controllers.joint.tracking import (
    TrackingController,
    model_z_size,
    order_per_joint,
    per_joint,
    torque_from_virtual_control,
    track_errors,
    track_with_model,
    tracking_params,
)
from fotsm.controllers.paper.adaptive import (
    LOG_NAMES,
    S_WEIGHTS,
    adaptive_law_parts,
    all_finite,
)
from fotsm.controllers.paper.model_based import model_based_law, model_based_switching_step
from fotsm.controllers.paper.model_free import model_free_law, model_free_switching_step
from fotsm.errors import ConfigurationError
from fotsm.kernels.jit import kernel
from fotsm.kernels.layout import Block, Layout
from fotsm.kernels.status import NONFINITE_CONTROL, NONFINITE_INPUT, OK
from fotsm.manifold.surface import FOTSMManifold
from fotsm.networks.rbf import RBFNetwork
from fotsm.signals import SignalVector
from fotsm.systems.manipulator import PlanarManipulator

#: The stacked law parameters: m, the order r per joint, three tables of m + 1 offsets (where
#: each joint's block starts in the parameters, the state and the work array, and where the
#: last ends), then the joints' own law parameters.
JOINTS = Layout(
    "joints",
    "order",
    blocks=(
        Block("params_table", lambda h: int(h["joints"]) + 1),
        Block("state_table", lambda h: int(h["joints"]) + 1),
        Block("work_table", lambda h: int(h["joints"]) + 1),
        Block("joint_params"),
    ),
)
J_JOINTS, J_ORDER = JOINTS.offsets("joints", "order")
J_HEADER = JOINTS.size
#: The tables of `JOINTS`, in order (the index `joint_block` takes).
PARAMS_TABLE, STATE_TABLE, WORK_TABLE = range(3)
JOINT_LOGS = len(LOG_NAMES)
#: What has a joint-space manifold's order, in messages.
JOINT_ERRORS = "each joint's tracking errors (e, e', ...)"


@kernel
def joint_block(params, table, i):  # type: ignore[no-untyped-def]
    """(start, stop) of joint i's block of the parameters, state or work (`table`): the one
    reading of the `JOINTS` tables, for the kernels and for Python."""
    at = J_HEADER + table * (int(params[J_JOINTS]) + 1) + i
    return int(params[at]), int(params[at + 1])


@kernel
def joint_views(params, state, work, i):  # type: ignore[no-untyped-def]
    """Joint i's blocks of the stacked law parameters, state and work arrays."""
    p0, p1 = joint_block(params, PARAMS_TABLE, i)
    s0, s1 = joint_block(params, STATE_TABLE, i)
    w0, w1 = joint_block(params, WORK_TABLE, i)
    return params[p0:p1], state[s0:s1], work[w0:w1]


@kernel
def decentralised_model_free_law(t, z, params, state, work, u, log):  # type: ignore[no-untyped-def]
    """Eqs. (23), (28), (29) for each joint i on its errors z[r i : r i + r], giving tau_i."""
    m = int(params[J_JOINTS])
    r = int(params[J_ORDER])
    for i in range(m):
        joint_params, joint_state, joint_work = joint_views(params, state, work, i)
        status = model_free_law(
            t,
            z[r * i : r * (i + 1)],
            joint_params,
            joint_state,
            joint_work,
            u[i : i + 1],
            log[JOINT_LOGS * i : JOINT_LOGS * (i + 1)],
        )
        if status != OK:
            return status
    return OK


@kernel
def multi_joint_model_based_law(t, z, params, state, work, u, log):  # type: ignore[no-untyped-def]
    """Eqs. (7)-(9) for each joint on the chain e_i'' = v_i, then Eq. (6): tau = g + M v.

    work holds v (m), then each joint's law input [e_i, e_i', 0, 1] (f = 0, b = 1), then the
    joints' own work blocks."""
    if not all_finite(z):
        return NONFINITE_INPUT
    m = int(params[J_JOINTS])
    r = int(params[J_ORDER])
    virtual = work[:m]
    for i in range(m):
        chain = work[m + (r + 2) * i : m + (r + 2) * (i + 1)]
        for k in range(r):
            chain[k] = z[r * i + k]
        chain[r] = 0.0
        chain[r + 1] = 1.0
        joint_params, joint_state, joint_work = joint_views(params, state, work, i)
        status = model_based_law(
            t,
            chain,
            joint_params,
            joint_state,
            joint_work,
            virtual[i : i + 1],
            log[JOINT_LOGS * i : JOINT_LOGS * (i + 1)],
        )
        if status != OK:
            return status
    torque_from_virtual_control(z, virtual, u)
    for i in range(m):
        if not np.isfinite(u[i]):
            return NONFINITE_CONTROL
    return OK


def joint_param_names(params: np.ndarray, joints: Sequence[LawParts]) -> tuple[str, ...]:
    """The names of the stacked parameters: the header and tables, then `joint<i>.<name>`."""
    header = params.size - sum(p.params.size for p in joints)
    own = JOINTS.names(params)[:header]
    return (
        *own,
        *(
            f"joint{i}.{name}"
            for i, p in enumerate(joints, start=1)
            for name in (p.param_names or (f"param{k}" for k in range(p.params.size)))
        ),
    )


def stack_joint_laws(joints: Sequence[LawParts], order: int, leading_work: int) -> tuple[np.ndarray, np.ndarray, int]:
    """The stacked law parameters, initial state and work size of per-joint law parts: a
    header, the tables of each joint's block offsets, then the blocks in joint order."""
    m = len(joints)

    def offsets(sizes: list[int], start: int) -> np.ndarray:
        return start + np.concatenate([[0], np.cumsum(sizes)])

    work_table = offsets([p.work_size for p in joints], leading_work)
    params = JOINTS.pack(
        joints=m,
        order=order,
        params_table=offsets([p.params.size for p in joints], JOINTS.start("joint_params", joints=m, order=order)),
        state_table=offsets([p.initial_state.size for p in joints], 0),
        work_table=work_table,
        joint_params=np.concatenate([p.params for p in joints]),
    )
    state = np.concatenate([p.initial_state for p in joints])
    return params, state, int(work_table[-1])


def _joint_parts(
    law: object,
    n_joints: int,
    manifold: FOTSMManifold | Sequence[FOTSMManifold],
    network: RBFNetwork | Sequence[RBFNetwork] | None,
    initial: tuple[str, float | Sequence[float]],
    **design: Any,
) -> tuple[list[LawParts], list[FOTSMManifold], list[RBFNetwork]]:
    """The paper's law parts of every joint; each design value, and the `initial` integrator
    or filter value (its name, its value), is one for all or one per joint."""
    name, value = initial
    design["initial_integral"] = [float(v) for v in per_joint(name, value, n_joints)]
    manifolds = per_joint("manifold", manifold, n_joints)
    networks = per_joint("network", network, n_joints)
    orders = {m.order for m in manifolds}
    if len(orders) > 1:
        raise ConfigurationError(f"every joint's manifold must have the same order; got orders {sorted(orders)}")
    values = {key: per_joint(key, given, n_joints) for key, given in design.items()}
    parts, nets = [], []
    for i in range(n_joints):
        joint, net = adaptive_law_parts(law, manifolds[i], networks[i], **{k: v[i] for k, v in values.items()})
        parts.append(joint)
        nets.append(net)
    return parts, manifolds, nets


def joint_state_names(joints: list[LawParts]) -> tuple[str, ...]:
    """Each joint's state names with the joint's number: xn_seen1, ..., W51, xn_seen2, ..."""
    return tuple(f"{name}{i}" for i, joint in enumerate(joints, start=1) for name in joint.state_names)


def adaptive_log_names(n_joints: int) -> tuple[str, ...]:
    """s, W^T phi and |W| of each joint: s1, network_output1, weight_norm1, s2, ..."""
    return tuple(f"{name}{i}" for i in range(1, n_joints + 1) for name in LOG_NAMES)


class JointFOTSMDesign(Design):
    """What the designs of the two multi-joint FOTSM controllers share (annotations, not
    fields): per-joint manifolds of the plant's order per joint, networks and gains."""

    reference: SignalVector
    manifold: FOTSMManifold | Sequence[FOTSMManifold]
    network: RBFNetwork | Sequence[RBFNetwork] | None
    k_eta: float | Sequence[float]
    gamma: float | Sequence[float]
    Ts: float
    derivative: DerivativeEstimator | Sequence[DerivativeEstimator]

    @classmethod
    def context(cls, plant: Any) -> Context:
        return Context(plant, order_per_joint(plant), JOINT_ERRORS)


F = TypeVar("F", bound=JointFOTSMDesign)


class MultiJointFOTSM(TrackingController[F]):
    """What the two multi-joint FOTSM controllers share: per-joint manifolds and networks, each
    joint running the paper's `joint_law` (`integral`: the design field of its integrator's or
    filter's initial value, and its state entry's name)."""

    joint_law: ClassVar[Callable[..., int]]
    integral: ClassVar[tuple[str, str]]
    manifolds: list[FOTSMManifold]
    networks: list[RBFNetwork]

    def _stacked(
        self,
        law: object,
        design: F,
        *,
        chi: Any,
        switching_step: list[float],
        leading_work: int,
        prepare: object,
        prepare_params: np.ndarray,
        z_size: int,
    ) -> tuple[LawParts, int]:
        """Every joint's law parts (`_joint_parts`) stacked under `law`; `switching_step` is each
        joint's implicit sign's h (0.0: explicit)."""
        initial, name = self.integral
        reference = design.reference
        m = reference.size
        parts, self.manifolds, self.networks = _joint_parts(
            self.joint_law,
            m,
            design.manifold,
            design.network,
            (initial, getattr(design, initial)),
            Ts=design.Ts,
            k_eta=design.k_eta,
            gamma=design.gamma,
            chi=chi,
            derivative=design.derivative,
            initial_weights=None,
            integral_name=name,
            switching_step=switching_step,
        )
        order = self.manifolds[0].order
        params, state, work_size = stack_joint_laws(parts, order, leading_work)
        stacked = LawParts(
            law=law,  # type: ignore[arg-type]
            params=params,
            initial_state=state,
            work_size=work_size,
            log_names=adaptive_log_names(m),
            n_inputs=m,
            prepare=prepare,  # type: ignore[arg-type]
            prepare_params=prepare_params,
            z_size=z_size,
            state_names=joint_state_names(parts),
            param_names=joint_param_names(params, parts),
        )
        self._set_tracking(reference, order)
        return stacked, m * order

    def weights(self, joint: int) -> np.ndarray:
        """A copy of joint `joint`'s weights W (joints numbered from 1)."""
        if not 1 <= joint <= self.n_joints:
            raise ConfigurationError(f"joint must be in 1..{self.n_joints}; got {joint!r}")
        start = joint_block(self._parts.params, STATE_TABLE, joint - 1)[0] + S_WEIGHTS
        return self._state[start : start + self.networks[joint - 1].n_nodes].copy()


@dataclass(frozen=True)
class DecentralisedModelFreeDesign(JointFOTSMDesign):
    """The design of the paper's model-free law on each joint's tracking errors (Eqs. 23, 28, 29)."""

    reference: SignalVector = reference()
    manifold: FOTSMManifold | Sequence[FOTSMManifold] = manifold(per_joint=True)
    network: RBFNetwork | Sequence[RBFNetwork] | None = network(per_joint=True)
    k_eta: float | Sequence[float] = per_joint_number("k + eta > 0 of Eq. (28) (one number, or one per joint)")
    gamma: float | Sequence[float] = per_joint_number("gamma_2 > 0 of Eq. (29) (one number, or one per joint)")
    chi: float | Sequence[float] = per_joint_number("chi > 0, the filter's pole of Eq. (23) (one number, or one per joint)")
    Ts: float = sample_period()
    derivative: DerivativeEstimator | Sequence[DerivativeEstimator] = derivative(per_joint=True)
    initial_u: float | Sequence[float] = per_joint_number(
        "u(0) of each joint's filter (Eq. 23; one number, or one per joint)", real_number, default=0.0
    )
    discretization: str = discretization()
    nominal_b: float | Sequence[float] | None = nominal_b(per_joint=True)


class DecentralisedModelFreeController(MultiJointFOTSM[DecentralisedModelFreeDesign]):
    """The paper's model-free controller (Eqs. 23, 28, 29) on each joint of a multi-joint
    plant: tau_i from joint i's tracking errors only (decentralised).

    Its parameters are the fields of `DecentralisedModelFreeDesign`: the `reference` q_d (a
    `SignalVector`, one component per joint), the `manifold` of each joint's errors (one for
    all joints, or one per joint; its order r is the plant's order per joint, 2 for a
    manipulator), the `network` (likewise; by default `RBFNetwork.evenly_spaced(r + 1)`), and
    `k_eta`, `gamma`, `chi`, `initial_u` (numbers or one per joint) as in
    `ModelFreeController`, and the `discretization` of the sign with, for "implicit",
    `nominal_b` (one for all joints or one per joint: joint i's input gain is (M^-1)_ii, which
    varies with the configuration; an upper bound never overshoots). The plant's state must be
    [q, q', ...] (blocks).
    """

    design_type = DecentralisedModelFreeDesign
    needs = ("reference q_d and its derivatives",)
    joint_law = staticmethod(model_free_law)
    integral = ("initial_u", "u_filter")

    def _assemble(self, design: DecentralisedModelFreeDesign) -> tuple[LawParts, int]:
        m = design.reference.size
        order = per_joint("manifold", design.manifold, m)[0].order
        steps = [
            model_free_switching_step(design.discretization, b, chi=c, Ts=design.Ts, k_eta=k)
            for b, c, k in zip(
                per_joint("nominal_b", design.nominal_b, m),
                per_joint("chi", design.chi, m),
                per_joint("k_eta", design.k_eta, m),
                strict=True,
            )
        ]
        return self._stacked(
            decentralised_model_free_law,
            design,
            chi=design.chi,
            switching_step=steps,
            leading_work=0,
            prepare=track_errors,
            prepare_params=tracking_params(design.reference, order),
            z_size=m * order,
        )


@dataclass(frozen=True)
class MultiJointModelBasedDesign(JointFOTSMDesign):
    """The design of the paper's model-based law vectorised over a manipulator's joints, with a
    nominal model in place of f and b (Eqs. 6-9)."""

    reference: SignalVector = reference()
    model: PlanarManipulator = nominal_model()
    manifold: FOTSMManifold | Sequence[FOTSMManifold] = manifold(per_joint=True)
    network: RBFNetwork | Sequence[RBFNetwork] | None = network(per_joint=True)
    k_eta: float | Sequence[float] = per_joint_number("k + eta > 0 of Eq. (8) (one number, or one per joint)")
    gamma: float | Sequence[float] = per_joint_number("gamma_1 > 0 of Eq. (9) (one number, or one per joint)")
    Ts: float = sample_period()
    derivative: DerivativeEstimator | Sequence[DerivativeEstimator] = derivative(per_joint=True)
    initial_u2: float | Sequence[float] = per_joint_number(
        "u_2(0) of each joint's integrator (Eq. 8; one number, or one per joint)", real_number, default=0.0
    )
    discretization: str = discretization()

    @classmethod
    def context(cls, plant: Any) -> Context:
        return Context(plant, 2, JOINT_ERRORS)


class MultiJointModelBasedController(MultiJointFOTSM[MultiJointModelBasedDesign]):
    """The paper's model-based controller (Eqs. 6-9) vectorised over the joints of a
    manipulator, with a nominal `model` (a `PlanarManipulator`, which may be wrong) in place of
    f and b: tau = M(q)(q_d'' + v) + C q' + G + F of the model, v from Eqs. (7)-(9) per joint.

    Its parameters are the fields of `MultiJointModelBasedDesign`: the `reference`, the
    `model`, the `manifold` of order 2 and the `network` (one for all joints or one per joint),
    `k_eta`, `gamma`, `initial_u2` (numbers or one per joint) as in `ModelBasedController`,
    and the `discretization` of the sign (each joint's chain e_i'' = v_i has b = 1 when the
    nominal model is the plant's).
    """

    design_type = MultiJointModelBasedDesign
    needs = ("reference q_d and its derivatives", "nominal model M, C, G, F")
    joint_law = staticmethod(model_based_law)
    integral = ("initial_u2", "u2")

    def _assemble(self, design: MultiJointModelBasedDesign) -> tuple[LawParts, int]:
        m = design.reference.size
        order = per_joint("manifold", design.manifold, m)[0].order
        if order != 2:
            raise ConfigurationError(f"a manipulator's joints have order 2; the manifold has order {order}")
        self.model = design.model
        steps = [
            model_based_switching_step(design.discretization, Ts=design.Ts, k_eta=k) for k in per_joint("k_eta", design.k_eta, m)
        ]
        return self._stacked(
            multi_joint_model_based_law,
            design,
            chi=0.0,
            switching_step=steps,
            leading_work=m + 4 * m,  # v, then each [e, e', 0, 1]
            prepare=track_with_model,
            prepare_params=tracking_params(design.reference, 2, design.model),
            z_size=model_z_size(m),
        )
