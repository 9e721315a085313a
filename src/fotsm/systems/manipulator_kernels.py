"""Compiled dynamics of an n-link planar serial manipulator with revolute joints.

$$M(q)\\ddot q + C(q, \\dot q)\\dot q + G(q) + F(\\dot q) = \\tau + d(t).$$

Joint angles are relative (q_i is link i against link i - 1); link i points at the absolute
angle $\\theta_i = q_1 + \\dots + q_i$ from the horizontal x axis, gravity acts along -y. With
the absolute rates $\\omega = L\\dot q$ ($L$ lower triangular of ones) the kinetic energy is
$\\tfrac12\\omega^T H(\\theta)\\omega + \\tfrac12\\sum_i J_i \\dot q_i^2$ with
$H_{jk} = a_{jk}\\cos(\\theta_j - \\theta_k)$ and the constants

$$a_{jj} = I_j + m_j c_j^2 + B_j l_j^2,\\qquad a_{jk} = l_j s_k\\ (j < k),\\qquad
s_k = m_k c_k + B_k l_k,\\qquad B_k = \\textstyle\\sum_{i > k} m_i + m_p,$$

(m mass, l length, c distance of the centre of mass from the joint, I inertia about the centre
of mass, J rotor inertia reflected to the joint, m_p the payload at the tip of link n). Then

$$M = L^T H L + \\operatorname{diag}(J),\\qquad C\\dot q = L^T c_\\theta,\\
(c_\\theta)_j = \\textstyle\\sum_k a_{jk}\\sin(\\theta_j - \\theta_k)\\,\\omega_k^2,\\qquad
G = L^T g_\\theta,\\ (g_\\theta)_j = g\\, s_j \\cos\\theta_j,$$

and $F_i = b_i\\dot q_i + f_{c,i}\\tanh(\\dot q_i / v_c)$ (viscous and Coulomb friction; $v_c = 0$
gives sgn). $L^T A L$ is a double suffix sum, done in place: O(n^2) without scratch. The
right-hand side factors M by Cholesky in a scratch area that its caller provides. C itself is
not needed by the dynamics: `PlanarManipulator.coriolis_matrix` obtains it from $C\\dot q + G$.

The parameter vector, `PARAMS`: a header, seven blocks of n link values (`link_blocks`), the
payload schedule (times, then masses; the first mass holds before the second time) and, when
there is one, the packed disturbance (`fotsm.signals.SignalVector`) at the offset the header gives.
"""

from __future__ import annotations

import numpy as np

from fotsm.kernels.jit import kernel
from fotsm.kernels.layout import Block, Layout
from fotsm.signals import signal_derivative

#: The link blocks, n values each, in the order of `Link.values()`.
LINK_FIELDS = ("mass", "length", "com", "inertia", "rotor_inertia", "viscous", "coulomb")
LINK_BLOCKS = len(LINK_FIELDS)
NO_DISTURBANCE = -1.0  # the "disturbance" field when there is none
PARAMS = Layout(
    "joints",
    "gravity",
    "coulomb_velocity",
    "payload_entries",
    "disturbance",
    blocks=(
        *(Block(name, "joints") for name in LINK_FIELDS),
        Block("payload_times", "payload_entries"),
        Block("payload_masses", "payload_entries"),
        Block("disturbance_signal"),
    ),
)
P_JOINTS, P_GRAVITY, P_COULOMB_VELOCITY, P_PAYLOAD_ENTRIES, P_DISTURBANCE = PARAMS.offsets(
    "joints", "gravity", "coulomb_velocity", "payload_entries", "disturbance"
)
HEADER = PARAMS.size


@kernel
def link_blocks(params):  # type: ignore[no-untyped-def]
    """Views of the seven link blocks: mass, length, com, inertia, rotor, viscous, coulomb."""
    n = int(params[P_JOINTS])
    at = HEADER
    return (
        params[at : at + n],
        params[at + n : at + 2 * n],
        params[at + 2 * n : at + 3 * n],
        params[at + 3 * n : at + 4 * n],
        params[at + 4 * n : at + 5 * n],
        params[at + 5 * n : at + 6 * n],
        params[at + 6 * n : at + 7 * n],
    )


@kernel
def payload_mass(params, t):  # type: ignore[no-untyped-def]
    """The tip payload at time t: the mass of the last schedule entry whose time is <= t."""
    entries = int(params[P_PAYLOAD_ENTRIES])
    start = HEADER + LINK_BLOCKS * int(params[P_JOINTS])
    mass = params[start + entries]
    for i in range(1, entries):
        if t >= params[start + i]:
            mass = params[start + entries + i]
    return mass


@kernel
def absolute_angle(q, j):  # type: ignore[no-untyped-def]
    """$\\theta_j = q_1 + \\dots + q_j$ (also the absolute rate from the joint rates)."""
    total = 0.0
    for i in range(j + 1):
        total += q[i]
    return total


@kernel
def sum_over_outer_joints(matrix, n):  # type: ignore[no-untyped-def]
    """$A \\leftarrow L^T A L$ in place for a flat row-major n x n matrix: each entry becomes
    the sum of the entries below and to its right."""
    for j in range(n):
        for k in range(n - 2, -1, -1):
            matrix[j * n + k] += matrix[j * n + k + 1]
    for k in range(n):
        for j in range(n - 2, -1, -1):
            matrix[j * n + k] += matrix[(j + 1) * n + k]


@kernel
def mass_matrix(params, t, q, out):  # type: ignore[no-untyped-def]
    """M(q) at time t (the payload then), written row-major into the flat n*n array out.

    Links are visited from the tip, carrying the mass beyond: $s_k$ and $a_{kk}$ of link k,
    then $a_{jk} = l_j s_k$ for the links j < k before it."""
    n = int(params[P_JOINTS])
    mass, length, com, inertia, rotor, _viscous, _coulomb = link_blocks(params)
    beyond = payload_mass(params, t)
    for k in range(n - 1, -1, -1):
        moment = mass[k] * com[k] + beyond * length[k]
        out[k * n + k] = inertia[k] + mass[k] * com[k] * com[k] + beyond * length[k] * length[k]
        theta_k = absolute_angle(q, k)
        theta_j = 0.0
        for j in range(k):
            theta_j += q[j]
            entry = length[j] * moment * np.cos(theta_k - theta_j)
            out[j * n + k] = entry
            out[k * n + j] = entry
        beyond += mass[k]
    sum_over_outer_joints(out, n)
    for j in range(n):
        out[j * n + j] += rotor[j]


@kernel
def coriolis_gravity_torques(params, t, q, qd, out):  # type: ignore[no-untyped-def]
    """$C(q, \\dot q)\\dot q + G(q)$ into out (length n). In absolute angles link k's terms are
    $g\\,s_k\\cos\\theta_k + \\sum_j a_{kj}\\sin(\\theta_k - \\theta_j)\\,\\omega_j^2$, summed pair by
    pair from the tip, then $L^T$."""
    n = int(params[P_JOINTS])
    mass, length, com, _inertia, _rotor, _viscous, _coulomb = link_blocks(params)
    beyond = payload_mass(params, t)
    for j in range(n):
        out[j] = 0.0
    for k in range(n - 1, -1, -1):
        moment = mass[k] * com[k] + beyond * length[k]
        theta_k = absolute_angle(q, k)
        omega_k = absolute_angle(qd, k)
        out[k] += params[P_GRAVITY] * moment * np.cos(theta_k)
        theta_j = 0.0
        omega_j = 0.0
        for j in range(k):
            theta_j += q[j]
            omega_j += qd[j]
            lever = length[j] * moment * np.sin(theta_k - theta_j)  # a_jk sin(theta_k - theta_j)
            out[k] += lever * omega_j * omega_j
            out[j] -= lever * omega_k * omega_k
        beyond += mass[k]
    for j in range(n - 2, -1, -1):
        out[j] += out[j + 1]


@kernel
def add_friction_torques(params, qd, out):  # type: ignore[no-untyped-def]
    """out += F(q'): viscous plus Coulomb friction, the sign smoothed over v_c."""
    n = int(params[P_JOINTS])
    _mass, _length, _com, _inertia, _rotor, viscous, coulomb = link_blocks(params)
    smoothing = params[P_COULOMB_VELOCITY]
    for j in range(n):
        out[j] += viscous[j] * qd[j]
        if coulomb[j] != 0.0:
            out[j] += coulomb[j] * (np.tanh(qd[j] / smoothing) if smoothing > 0.0 else np.sign(qd[j]))


@kernel
def bias_torques(params, t, q, qd, out):  # type: ignore[no-untyped-def]
    """$C(q, \\dot q)\\dot q + G(q) + F(\\dot q)$ into out (length n)."""
    coriolis_gravity_torques(params, t, q, qd, out)
    add_friction_torques(params, qd, out)


@kernel
def cholesky_solve(matrix, rhs, n):  # type: ignore[no-untyped-def]
    """Solve A y = rhs in place (rhs becomes y) for a symmetric positive definite flat A,
    overwritten by its Cholesky factor; False if A is not positive definite."""
    for j in range(n):
        diagonal = matrix[j * n + j]
        for k in range(j):
            diagonal -= matrix[j * n + k] * matrix[j * n + k]
        if not diagonal > 0.0:
            return False
        root = np.sqrt(diagonal)
        matrix[j * n + j] = root
        for i in range(j + 1, n):
            entry = matrix[i * n + j]
            for k in range(j):
                entry -= matrix[i * n + k] * matrix[j * n + k]
            matrix[i * n + j] = entry / root
    for i in range(n):
        value = rhs[i]
        for k in range(i):
            value -= matrix[i * n + k] * rhs[k]
        rhs[i] = value / matrix[i * n + i]
    for i in range(n - 1, -1, -1):
        value = rhs[i]
        for k in range(i + 1, n):
            value -= matrix[k * n + i] * rhs[k]
        rhs[i] = value / matrix[i * n + i]
    return True


@kernel
def manipulator_dynamics(t, x, u, params, dx, scratch):  # type: ignore[no-untyped-def]
    """$\\dot x$ for x = [q, q']: q'' = M^{-1}(tau + d - C q' - G - F); `scratch` holds n*n
    numbers (M, then its Cholesky factor). A mass matrix that is not positive definite gives NaN."""
    n = int(params[P_JOINTS])
    q = x[:n]
    qd = x[n : 2 * n]
    acceleration = dx[n : 2 * n]
    bias_torques(params, t, q, qd, acceleration)
    start = int(params[P_DISTURBANCE])
    for j in range(n):
        dx[j] = qd[j]
        disturbance = 0.0 if start < 0 else signal_derivative(t, params[start:], j, 0)
        acceleration[j] = u[j] + disturbance - acceleration[j]
    mass_matrix(params, t, q, scratch)
    if not cholesky_solve(scratch, acceleration, n):
        for j in range(n):
            acceleration[j] = np.nan


def manipulator_rhs(t, x, u, params, dx):  # type: ignore[no-untyped-def]
    """`rhs(t, x, u, params, dx)` of the manipulator (RHS_SIGNATURE).

    Not a kernel: it allocates the n*n scratch of the Cholesky factor at each call, so it is
    compiled by `kernels.jit.compile_cached` (reference counting on, cached on disk). Measured against a scratch area in the
    parameter vector (a kernel): the same run time (34 ms against 32 ms for 10 s of the two-link
    arm at Ts = 1e-3 with 4 RK4 substeps), a seventh of the compile time (3 s against 22 s: a
    kernel is inlined into each of the four RK4 stages), and no mutable scratch shared by the
    runs of one plant.
    """
    n = int(params[P_JOINTS])
    manipulator_dynamics(t, x, u, params, dx, np.empty(n * n))
