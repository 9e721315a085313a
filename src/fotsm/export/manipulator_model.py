"""The nominal model of an n-link planar manipulator in C: M(q) and C(q, q')q' + G(q) + F(q'),
statement by statement as `fotsm.systems.manipulator_kernels` computes them (`mass_matrix`,
`coriolis_gravity_torques`, `add_friction_torques`), from the model's links, gravity, Coulomb
smoothing velocity and payload schedule.
"""

from __future__ import annotations

from fotsm.export.laws.shared import const_array
from fotsm.transpile.precision import Precision
from fotsm.systems.manipulator import PlanarManipulator

LINK_VALUES = ("mass", "length", "com", "inertia", "rotor", "viscous", "coulomb")

MODEL = """
static const $real ${p}_gravity = $gravity;
static const $real ${p}_coulomb_velocity = $coulomb_velocity;

/* The tip payload at time t: the mass of the last schedule entry whose time is <= t. */
static $real ${p}_payload_mass($real t)
{
    $real mass = ${p}_payload_masses[0];
    size_t i;
    for (i = 1; i < $payload_entries; ++i) {
        if (t >= ${p}_payload_times[i]) {
            mass = ${p}_payload_masses[i];
        }
    }
    return mass;
}

/* theta_j = q_1 + ... + q_j (also the absolute rate from the joint rates). */
static $real ${p}_absolute_angle(const $real *q, size_t j)
{
    $real total = $zero;
    size_t i;
    for (i = 0; i <= j; ++i) {
        total += q[i];
    }
    return total;
}

/* A <- L^T A L in place for a row-major n x n matrix: each entry becomes the sum of the entries
 * below and to its right. */
static void ${p}_sum_over_outer_joints($real *matrix)
{
    size_t n = ${P}_JOINTS;
    size_t j;
    size_t k;
    for (j = 0; j < n; ++j) {
        for (k = n - 1; k-- > 0;) {
            matrix[j * n + k] += matrix[j * n + k + 1];
        }
    }
    for (k = 0; k < n; ++k) {
        for (j = n - 1; j-- > 0;) {
            matrix[j * n + k] += matrix[(j + 1) * n + k];
        }
    }
}

/* M(q) at time t, row-major into out (n x n): links from the tip, carrying the mass beyond. */
static void ${p}_mass_matrix($real t, const $real *q, $real *out)
{
    size_t n = ${P}_JOINTS;
    size_t j;
    size_t k;
    $real beyond = ${p}_payload_mass(t);
    for (k = n; k-- > 0;) {
        $real moment = ${p}_mass[k] * ${p}_com[k] + beyond * ${p}_length[k];
        $real theta_k;
        $real theta_j = $zero;
        out[k * n + k] = ${p}_inertia[k] + ${p}_mass[k] * ${p}_com[k] * ${p}_com[k] + beyond * ${p}_length[k] * ${p}_length[k];
        theta_k = ${p}_absolute_angle(q, k);
        for (j = 0; j < k; ++j) {
            $real entry;
            theta_j += q[j];
            entry = ${p}_length[j] * moment * $cos(theta_k - theta_j);
            out[j * n + k] = entry;
            out[k * n + j] = entry;
        }
        beyond += ${p}_mass[k];
    }
    ${p}_sum_over_outer_joints(out);
    for (j = 0; j < n; ++j) {
        out[j * n + j] += ${p}_rotor[j];
    }
}

/* C(q, q')q' + G(q) + F(q') into out (n): gravity and the pairs' terms from the tip, then L^T,
 * then viscous and Coulomb friction. */
static void ${p}_bias_torques($real t, const $real *q, const $real *qd, $real *out)
{
    size_t n = ${P}_JOINTS;
    size_t j;
    size_t k;
    $real beyond = ${p}_payload_mass(t);
    for (j = 0; j < n; ++j) {
        out[j] = $zero;
    }
    for (k = n; k-- > 0;) {
        $real moment = ${p}_mass[k] * ${p}_com[k] + beyond * ${p}_length[k];
        $real theta_k = ${p}_absolute_angle(q, k);
        $real omega_k = ${p}_absolute_angle(qd, k);
        $real theta_j = $zero;
        $real omega_j = $zero;
        out[k] += ${p}_gravity * moment * $cos(theta_k);
        for (j = 0; j < k; ++j) {
            $real lever;
            theta_j += q[j];
            omega_j += qd[j];
            lever = ${p}_length[j] * moment * $sin(theta_k - theta_j); /* a_jk sin(theta_k - theta_j) */
            out[k] += lever * omega_j * omega_j;
            out[j] -= lever * omega_k * omega_k;
        }
        beyond += ${p}_mass[k];
    }
    for (j = n - 1; j-- > 0;) {
        out[j] += out[j + 1];
    }
    for (j = 0; j < n; ++j) {
        out[j] += ${p}_viscous[j] * qd[j];
        if (${p}_coulomb[j] != $zero) {
            out[j] += ${p}_coulomb[j] * (${p}_coulomb_velocity > $zero ? $tanh(qd[j] / ${p}_coulomb_velocity) : ${p}_sign(qd[j]));
        }
    }
}
"""


def manipulator_model_code(model: PlanarManipulator, precision: Precision, prefix: str) -> str:
    """The C of `model`'s M(q) and C q' + G + F (needs the `sign` helper)."""
    columns = list(zip(*(link.values() for link in model.links), strict=True))
    data = "".join(
        const_array(f"{prefix}_{name}", values, precision, f"the nominal model's link {name} (one per link)")
        for name, values in zip(LINK_VALUES, columns, strict=True)
    )
    data += const_array(f"{prefix}_payload_times", [time for time, _ in model.payload], precision, "payload schedule: times (s)")
    data += const_array(
        f"{prefix}_payload_masses", [mass for _, mass in model.payload], precision, "payload schedule: masses (kg)"
    )
    return data + precision.render(
        MODEL,
        prefix,
        P=prefix.upper(),
        gravity=precision.literal(model.gravity),
        coulomb_velocity=precision.literal(model.coulomb_velocity),
        payload_entries=f"{len(model.payload)}u",
    )
