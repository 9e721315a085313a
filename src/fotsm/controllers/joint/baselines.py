"""Baselines for manipulator tracking, with the same nominal model as the model-based FOTSM:

- `ComputedTorquePD`: $\\tau = \\hat M(q)(\\ddot q_d - K_d\\dot e - K_p e) + \\hat C\\dot q + \\hat G + \\hat F$
  (inverse dynamics with PD feedback; Spong, Hutchinson, Vidyasagar, Robot Modeling and
  Control, Section 8.3);
- `JointLinearSMC`: the classical sliding mode on $s_i = \\dot e_i + \\lambda_i e_i$,
  $\\tau = \\hat M(\\ddot q_d - \\Lambda\\dot e - K\\operatorname{sgn}(s)) + \\hat C\\dot q + \\hat G + \\hat F$
  (Slotine and Li, Applied Nonlinear Control, Section 7.2), with an optional boundary layer
  $\\phi$ (sgn replaced by sat(s / phi)). With phi = 0 its torque switches at every sample once
  on s = 0: the chattering the paper's integrator and filter are there to remove.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from fotsm._validation import non_negative
from fotsm.controllers.base import LawParts
from fotsm.controllers.design import Design
from fotsm.controllers.fields import nominal_model, per_joint_number, reference, sample_period
from fotsm.controllers.joint.tracking import (
    TrackingController,
    model_z_size,
    per_joint,
    torque_from_virtual_control,
    track_with_model,
    tracking_params,
)
from fotsm.controllers.paper.adaptive import all_finite
from fotsm.kernels.jit import kernel
from fotsm.kernels.layout import Block, Layout
from fotsm.kernels.status import NONFINITE_CONTROL, NONFINITE_INPUT, OK
from fotsm.kernels.switching import switching
from fotsm.signals import SignalVector
from fotsm.systems.manipulator import PlanarManipulator

#: The computed-torque law's parameters: m, then kp and kd (m each).
PD_PARAMS = Layout("joints", blocks=(Block("kp", "joints"), Block("kd", "joints")))
#: The linear SMC law's parameters: m, then lambda, K and phi (m each).
SMC_PARAMS = Layout("joints", blocks=(Block("lam", "joints"), Block("k", "joints"), Block("boundary_layer", "joints")))
#: The header both share, [m]; the gains' blocks start after it.
B_JOINTS = PD_PARAMS.offset("joints")
B_HEADER = PD_PARAMS.size


@kernel
def finish_with_model(z, virtual, u):  # type: ignore[no-untyped-def]
    """tau = g + M v, and the status of the torque."""
    torque_from_virtual_control(z, virtual, u)
    for i in range(u.size):
        if not np.isfinite(u[i]):
            return NONFINITE_CONTROL
    return OK


@kernel
def computed_torque_law(t, z, params, state, work, u, log):  # type: ignore[no-untyped-def]
    """v_i = -kp_i e_i - kd_i e_i'; params = [m, kp (m), kd (m)]."""
    if not all_finite(z):
        return NONFINITE_INPUT
    m = int(params[B_JOINTS])
    for i in range(m):
        work[i] = -params[B_HEADER + i] * z[2 * i] - params[B_HEADER + m + i] * z[2 * i + 1]
    return finish_with_model(z, work[:m], u)


@kernel
def linear_smc_law(t, z, params, state, work, u, log):  # type: ignore[no-untyped-def]
    """s_i = e_i' + lambda_i e_i, v_i = -lambda_i e_i' - K_i sat(s_i / phi_i) (sgn for phi_i = 0);
    params = [m, lambda (m), K (m), phi (m)]; logs s_i."""
    if not all_finite(z):
        return NONFINITE_INPUT
    m = int(params[B_JOINTS])
    for i in range(m):
        slope = params[B_HEADER + i]
        gain = params[B_HEADER + m + i]
        layer = params[B_HEADER + 2 * m + i]
        s = z[2 * i + 1] + slope * z[2 * i]
        work[i] = -slope * z[2 * i + 1] - gain * switching(s, layer)
        log[i] = s
    return finish_with_model(z, work[:m], u)


@dataclass(frozen=True)
class ModelBaselineDesign(Design):
    """What the designs of the baselines with a nominal manipulator model share: the reference
    and the model, their first fields."""

    reference: SignalVector = reference()
    model: PlanarManipulator = nominal_model()


B = TypeVar("B", bound=ModelBaselineDesign)


class ModelBaseline(TrackingController[B]):
    """A baseline with a nominal manipulator model: its parts from per-joint gains."""

    needs = ("reference q_d and its derivatives", "nominal model M, C, G, F")

    def _model_parts(
        self, law: object, design: B, layout: Layout, gains: dict[str, list[float]], log_names: tuple[str, ...]
    ) -> tuple[LawParts, int]:
        """The parts of `law` on the errors and the model (`track_with_model`), its `layout`
        packed with the gains of every joint (`per_joint`)."""
        reference, model = design.reference, design.model
        m = reference.size
        params = layout.pack(joints=m, **{name: per_joint(name, value, m) for name, value in gains.items()})
        parts = LawParts(
            law=law,  # type: ignore[arg-type]
            params=params,
            initial_state=np.zeros(0),
            work_size=m,
            log_names=log_names,
            n_inputs=m,
            prepare=track_with_model,
            prepare_params=tracking_params(reference, 2, model),
            z_size=model_z_size(m),
            param_names=layout.names(params),
        )
        self.model = model
        self._set_tracking(reference, 2)
        return parts, 2 * m


@dataclass(frozen=True)
class ComputedTorqueDesign(ModelBaselineDesign):
    """The design of computed torque with PD feedback on the tracking errors."""

    kp: float | Sequence[float] = per_joint_number("kp > 0 of e'' + kd e' + kp e = 0 (one number, or one per joint)")
    kd: float | Sequence[float] = per_joint_number("kd > 0 of e'' + kd e' + kp e = 0 (one number, or one per joint)")
    Ts: float = sample_period()


class ComputedTorquePD(ModelBaseline[ComputedTorqueDesign]):
    """Computed torque with PD feedback on the tracking errors; `kp`, `kd` > 0 (numbers or one
    per joint): the error dynamics of an exact model are e'' + kd e' + kp e = 0 per joint."""

    design_type = ComputedTorqueDesign

    def _assemble(self, design: ComputedTorqueDesign) -> tuple[LawParts, int]:
        return self._model_parts(computed_torque_law, design, PD_PARAMS, {"kp": design.kp, "kd": design.kd}, ())  # type: ignore[dict-item]


@dataclass(frozen=True)
class JointLinearSMCDesign(ModelBaselineDesign):
    """The design of the classical sliding mode on s_i = e_i' + lambda_i e_i with the nominal model."""

    lam: float | Sequence[float] = per_joint_number("the slope lambda > 0 of s = e' + lambda e (one number, or one per joint)")
    k: float | Sequence[float] = per_joint_number("the switching gain K > 0 (one number, or one per joint)")
    Ts: float = sample_period()
    boundary_layer: float | Sequence[float] = per_joint_number(
        "the boundary layer phi >= 0 of sat(s / phi) (0: sgn; one number, or one per joint)", non_negative, default=0.0
    )


class JointLinearSMC(ModelBaseline[JointLinearSMCDesign]):
    """The linear sliding mode controller: slope `lam` > 0, switching gain `k` > 0 and boundary
    layer `boundary_layer` >= 0 (numbers or one per joint; 0 is the discontinuous sgn)."""

    design_type = JointLinearSMCDesign

    def _assemble(self, design: JointLinearSMCDesign) -> tuple[LawParts, int]:
        gains = {"lam": design.lam, "k": design.k, "boundary_layer": design.boundary_layer}
        log_names = tuple(f"s{i}" for i in range(1, design.reference.size + 1))
        return self._model_parts(linear_smc_law, design, SMC_PARAMS, gains, log_names)  # type: ignore[arg-type]
