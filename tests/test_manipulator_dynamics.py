"""The manipulator's dynamics, checked independently of their own code: structure of M and C,
energy conservation measured from the bodies' kinematics, and a symbolic Lagrangian."""

from __future__ import annotations

import functools

import numpy as np
import pytest
import sympy as sp

from fotsm.errors import ConfigurationError
from fotsm.signals import SignalVector
from fotsm.systems.manipulator import Link, PlanarManipulator, feng_two_link_arm

RNG = np.random.default_rng(7)
G = 9.81


def random_arm(n: int, seed: int, *, gravity: float = G, friction: bool = True, payload: float = 0.4) -> PlanarManipulator:
    """An arm of n links with every parameter random (centres of mass anywhere on the links)."""
    rng = np.random.default_rng(seed)
    links = []
    for _ in range(n):
        length = rng.uniform(0.3, 1.2)
        links.append(
            Link(
                mass=rng.uniform(0.3, 3.0),
                length=length,
                com=rng.uniform(0.0, length),
                inertia=rng.uniform(0.0, 0.3),
                rotor_inertia=rng.uniform(0.0, 0.5),
                viscous=rng.uniform(0.1, 1.0) if friction else 0.0,
                coulomb=rng.uniform(0.1, 0.8) if friction else 0.0,
            )
        )
    return PlanarManipulator(links, gravity=gravity, payload=payload, coulomb_velocity=0.05)


# --- an independent model: the bodies' positions and velocities, by plain kinematics ----------


def body_kinematics(
    arm: PlanarManipulator, q: np.ndarray, qd: np.ndarray
) -> list[tuple[float, np.ndarray, np.ndarray, float, float, float]]:
    """(mass, position, velocity, inertia, angular rate) of every link's centre, and the payload."""
    bodies = []
    joint, joint_velocity = np.zeros(2), np.zeros(2)
    angle = rate = 0.0
    for link, qi, qdi in zip(arm.links, q, qd, strict=True):
        angle, rate = angle + qi, rate + qdi
        direction = np.array([np.cos(angle), np.sin(angle)])
        normal = np.array([-np.sin(angle), np.cos(angle)])
        bodies.append((link.mass, joint + link.com * direction, joint_velocity + link.com * rate * normal, link.inertia, rate))
        joint, joint_velocity = joint + link.length * direction, joint_velocity + link.length * rate * normal
    bodies.append((arm.payload_at(0.0), joint, joint_velocity, 0.0, 0.0))
    return bodies


def total_energy(arm: PlanarManipulator, x: np.ndarray) -> float:
    n = arm.n_joints
    q, qd = x[:n], x[n:]
    energy = sum(0.5 * link.rotor_inertia * rate**2 for link, rate in zip(arm.links, qd, strict=True))
    for mass, position, velocity, inertia, rate in body_kinematics(arm, q, qd):
        energy += 0.5 * mass * velocity @ velocity + 0.5 * inertia * rate**2 + mass * arm.gravity * position[1]
    return float(energy)


@pytest.mark.parametrize("n", [1, 2, 3, 5])
def test_mass_matrix_is_symmetric_positive_definite(n: int) -> None:
    arm = random_arm(n, seed=n)
    for _ in range(20):
        matrix = arm.mass_matrix(RNG.uniform(-np.pi, np.pi, n))
        np.testing.assert_allclose(matrix, matrix.T, rtol=0, atol=1e-13)
        assert np.min(np.linalg.eigvalsh(matrix)) > 0.0


@pytest.mark.parametrize("n", [2, 3, 4])
def test_mass_matrix_derivative_minus_twice_coriolis_is_skew_symmetric(n: int) -> None:
    arm = random_arm(n, seed=10 + n)
    h = 1e-6
    for _ in range(10):
        q, qd = RNG.uniform(-np.pi, np.pi, n), RNG.uniform(-2.0, 2.0, n)
        rate = (arm.mass_matrix(q + h * qd) - arm.mass_matrix(q - h * qd)) / (2 * h)
        skew = rate - 2.0 * arm.coriolis_matrix(q, qd)
        assert np.max(np.abs(skew + skew.T)) < 1e-7 * max(1.0, np.max(np.abs(rate)))


def test_coriolis_matrix_gives_the_bias_of_the_dynamics() -> None:
    arm = random_arm(3, seed=3, gravity=0.0, friction=False)
    q, qd = RNG.uniform(-1, 1, 3), RNG.uniform(-2, 2, 3)
    np.testing.assert_allclose(arm.coriolis_matrix(q, qd) @ qd, arm.bias_torques(q, qd), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(
    ("arm", "x0"),
    [
        (feng_two_link_arm().replace(gravity=0.0, disturbance=None), [1.0, 1.5, 2.0, -3.0]),
        (random_arm(3, seed=21, gravity=0.0, friction=False), [0.3, -0.8, 1.2, 1.5, -2.0, 2.5]),
        (random_arm(3, seed=22, gravity=G, friction=False), [0.3, -0.8, 1.2, 1.5, -2.0, 2.5]),
    ],
)
def test_total_energy_is_conserved_without_input_and_friction(arm: PlanarManipulator, x0: list[float]) -> None:
    """Kinetic (and potential) energy measured from the bodies' motion, not from M."""
    x = np.array(x0)
    start = total_energy(arm, x)
    Ts, u = 1e-3, np.zeros(arm.n_joints)
    drift = 0.0
    for k in range(10_000):  # 10 s
        x = arm.integrate(k * Ts, x, u, Ts, substeps=2)
        if k % 500 == 0:
            drift = max(drift, abs(total_energy(arm, x) - start))
    drift = max(drift, abs(total_energy(arm, x) - start))
    assert np.max(np.abs(x[arm.n_joints :])) > 0.5  # it moved
    assert drift / abs(start) < 1e-6


# --- a second derivation: the Euler-Lagrange equations by sympy ---------------------------------


@functools.cache
def lagrangian_dynamics(n: int) -> tuple[object, object]:
    """M(q, params) and h(q, qd, params) (so that M qdd + h = tau) from T - V, symbolically,
    as numeric functions of (q, qd, masses, lengths, coms, inertias, rotors, payload, g)."""
    q = sp.symbols(f"q1:{n + 1}")
    qd = sp.symbols(f"qd1:{n + 1}")
    m, length, c, inertia, rotor = (sp.symbols(f"{name}1:{n + 1}") for name in ("m", "length", "c", "I", "J"))
    payload, g = sp.symbols("m_p g")
    t = sp.Symbol("t")
    angles = [sp.Function(f"q{i + 1}")(t) for i in range(n)]
    kinetic, potential = 0, 0
    joint = sp.Matrix([0, 0])
    angle = 0
    for i in range(n):
        angle = angle + angles[i]
        direction = sp.Matrix([sp.cos(angle), sp.sin(angle)])
        centre = joint + c[i] * direction
        velocity = centre.diff(t)
        kinetic += m[i] * (velocity.T * velocity)[0] / 2 + inertia[i] * angle.diff(t) ** 2 / 2
        kinetic += rotor[i] * angles[i].diff(t) ** 2 / 2
        potential += m[i] * g * centre[1]
        joint = joint + length[i] * direction
    tip_velocity = joint.diff(t)
    kinetic += payload * (tip_velocity.T * tip_velocity)[0] / 2
    potential += payload * g * joint[1]
    lagrangian = kinetic - potential
    accelerations = sp.symbols(f"qdd1:{n + 1}")
    replacements = {}
    for i in range(n):
        replacements[angles[i].diff(t, 2)] = accelerations[i]
    for i in range(n):
        replacements[angles[i].diff(t)] = qd[i]
    for i in range(n):
        replacements[angles[i]] = q[i]
    equations = []
    for i in range(n):
        euler_lagrange = lagrangian.diff(angles[i].diff(t)).diff(t) - lagrangian.diff(angles[i])
        equations.append(sp.expand(euler_lagrange.subs(replacements)))
    mass = sp.Matrix(n, n, lambda i, j: equations[i].coeff(accelerations[j]))
    rest = sp.Matrix([equations[i].subs({a: 0 for a in accelerations}) for i in range(n)])
    arguments = (q, qd, m, length, c, inertia, rotor, payload, g)
    return sp.lambdify(arguments, mass, "numpy"), sp.lambdify(arguments, rest, "numpy")


def parameters_of(arm: PlanarManipulator) -> tuple:
    columns = list(zip(*[(lk.mass, lk.length, lk.com, lk.inertia, lk.rotor_inertia) for lk in arm.links], strict=True))
    return (*columns, arm.payload_at(0.0), arm.gravity)


@pytest.mark.parametrize("n", [2, 3])
def test_equations_agree_with_a_symbolic_lagrangian(n: int) -> None:
    arm = random_arm(n, seed=30 + n)
    mass_function, rest_function = lagrangian_dynamics(n)
    parameters = parameters_of(arm)
    for _ in range(10):
        q, qd, tau = RNG.uniform(-np.pi, np.pi, n), RNG.uniform(-3, 3, n), RNG.uniform(-5, 5, n)
        mass = np.array(mass_function(q, qd, *parameters), dtype=float)
        rest = np.array(rest_function(q, qd, *parameters), dtype=float).ravel()
        friction = np.array([lk.viscous * v + lk.coulomb * np.tanh(v / 0.05) for lk, v in zip(arm.links, qd, strict=True)])
        expected = np.linalg.solve(mass, tau - rest - friction)
        np.testing.assert_allclose(arm.mass_matrix(q), mass, rtol=1e-12, atol=1e-12)
        derivative = arm.dynamics(0.0, np.concatenate([q, qd]), tau)
        np.testing.assert_allclose(derivative[:n], qd, rtol=0, atol=0)
        np.testing.assert_allclose(derivative[n:], expected, rtol=1e-10, atol=1e-10)


def test_the_benchmark_is_the_published_model_with_gravity_on_cos_q1() -> None:
    """M and C q' as printed by Feng, Yu, Man (2002); G with cos q1 (the Lagrangian's)."""
    arm = feng_two_link_arm()
    m1, m2, r1, r2, j1, j2 = 0.5, 1.5, 1.0, 0.8, 5.0, 5.0
    for _ in range(10):
        q, qd = RNG.uniform(-np.pi, np.pi, 2), RNG.uniform(-3, 3, 2)
        c2, h = np.cos(q[1]), m2 * r1 * r2 * np.sin(q[1])
        published = np.array(
            [
                [(m1 + m2) * r1**2 + m2 * r2**2 + 2 * m2 * r1 * r2 * c2 + j1, m2 * r2**2 + m2 * r1 * r2 * c2],
                [m2 * r2**2 + m2 * r1 * r2 * c2, m2 * r2**2 + j2],
            ]
        )
        coriolis = np.array([-h * (qd[1] ** 2 + 2 * qd[0] * qd[1]), h * qd[0] ** 2])
        gravity = G * np.array([(m1 + m2) * r1 * np.cos(q[0]) + m2 * r2 * np.cos(q.sum()), m2 * r2 * np.cos(q.sum())])
        np.testing.assert_allclose(arm.mass_matrix(q), published, rtol=1e-13)
        np.testing.assert_allclose(arm.bias_torques(q, qd), coriolis + gravity, rtol=1e-12, atol=1e-12)


def test_a_payload_change_adds_a_point_mass_at_the_tip_at_its_time() -> None:
    arm = feng_two_link_arm().with_payload_change(0.75, 5.0)
    heavier = feng_two_link_arm().replace(
        links=(arm.links[0], Link(mass=2.25, length=0.8, com=0.8, inertia=0.0, rotor_inertia=5.0))
    )
    q = np.array([0.4, 1.1])
    assert arm.payload_at(4.999) == 0.0 and arm.payload_at(5.0) == 0.75
    np.testing.assert_allclose(arm.mass_matrix(q, t=4.999), feng_two_link_arm().mass_matrix(q), rtol=1e-14)
    np.testing.assert_allclose(arm.mass_matrix(q, t=5.0), heavier.mass_matrix(q), rtol=1e-14)
    np.testing.assert_allclose(arm.gravity_torques(q, t=6.0), heavier.gravity_torques(q), rtol=1e-14)


def test_the_disturbance_enters_as_a_joint_torque() -> None:
    arm = feng_two_link_arm()
    calm = arm.replace(disturbance=None)
    x, t = np.array([0.2, 0.3, 0.5, -0.4]), 0.37
    d = np.array([2 * np.sin(t) + 0.5 * np.sin(200 * t), np.cos(2 * t) + 0.5 * np.sin(200 * t)])
    np.testing.assert_allclose(arm.dynamics(t, x, [1.0, 2.0]), calm.dynamics(t, x, np.array([1.0, 2.0]) + d), rtol=1e-12)


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: Link(mass=-1.0, length=1.0), "mass must be > 0; got -1"),
        (lambda: Link(mass=1.0, length=0.5, com=0.7), r"com must lie on the link, in \[0, length = 0.5\]; got 0.7"),
        (lambda: Link(mass=1.0, length=1.0, viscous=-0.1), "viscous must be >= 0; got -0.1"),
        (lambda: PlanarManipulator([]), "links must be a non-empty sequence of Link"),
        (lambda: PlanarManipulator([Link(1.0, 1.0)], payload=[(0.0, 0.0), (0.0, 1.0)]), "times must increase strictly"),
        (lambda: PlanarManipulator([Link(1.0, 1.0)], payload=-2.0), "payload must be >= 0; got -2"),
        (
            lambda: PlanarManipulator([Link(1.0, 1.0)], disturbance=SignalVector.zeros(2)),
            "disturbance must be a SignalVector of 1 components",
        ),
        (lambda: PlanarManipulator([Link(1.0, 1.0, com=0.0, inertia=0.0)]), "the mass matrix is singular at q = 0"),
        (lambda: feng_two_link_arm().replace(mass=3.0), "unknown manipulator field"),
    ],
)
def test_bad_parameters_are_named(build: object, message: str) -> None:
    with pytest.raises(ConfigurationError, match=message):
        build()  # type: ignore[operator]


def test_the_builtin_benchmark_is_registered() -> None:
    from fotsm.catalog.plants import builtin_plant

    arm = builtin_plant("manipulator-2link")
    assert isinstance(arm, PlanarManipulator) and arm.n_states == 4 and arm.input_names == ("tau1", "tau2")
