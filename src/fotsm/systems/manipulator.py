"""An n-link planar serial manipulator with revolute joints (Remark 7 of the paper):

$$M(q)\\ddot q + C(q, \\dot q)\\dot q + G(q) + F(\\dot q) = \\tau + d(t),\\qquad x = [q, \\dot q].$$

Each `Link` has a mass, a length, its centre of mass and inertia, a rotor inertia reflected to
its joint, and viscous and Coulomb friction; a point payload at the tip of the last link may
change during a run (a schedule of masses against time). The dynamics are the compiled kernels
of `manipulator_kernels`; `mass_matrix`, `coriolis_matrix` and `bias_torques` call the same
kernels from Python, for analysis and for the controllers' nominal models.

The two-link benchmark of the terminal-sliding-mode literature (Feng, Yu, Man, Automatica 38
(2002) 2159; Feng, Yu, Han, Automatica 49 (2013) 1715) is `feng_two_link_arm()`; see its
docstring for the model as published, its oddities and the model used here.
"""

from __future__ import annotations

import functools
import itertools
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from fotsm._validation import (
    Replaceable,
    check_changes,
    format_array,
    non_negative,
    positive,
    positive_int,
    real_number,
    vector,
)
from fotsm.errors import ConfigurationError
from fotsm.kernels.jit import RHS_SIGNATURE, compile_cached
from fotsm.signals import SignalVector, feng_disturbance
from fotsm.systems.base import Plant, require_parameters
from fotsm.systems.manipulator_kernels import (
    LINK_FIELDS,
    NO_DISTURBANCE,
    PARAMS,
    bias_torques,
    coriolis_gravity_torques,
    manipulator_dynamics,
    manipulator_rhs,
    mass_matrix,
    payload_mass,
)

DEFAULT_COULOMB_VELOCITY = 1e-2
#: A plain entry of a link: its field and its joint, `mass2`.
PLAIN_ENTRY = re.compile(rf"({'|'.join(LINK_FIELDS)})([0-9]+)")


@dataclass(frozen=True)
class Link(Replaceable):
    """A rigid link and its revolute joint.

    `com` is the distance of the centre of mass from the joint along the link (default: the
    middle), `inertia` the moment of inertia about the centre of mass (default: a uniform rod,
    m l^2 / 12), `rotor_inertia` the inertia of the joint's motor reflected to the joint (it adds
    to M_ii only), `viscous` (N m s/rad) and `coulomb` (N m) the joint's friction.
    """

    mass: float
    length: float
    com: float | None = None
    inertia: float | None = None
    rotor_inertia: float = 0.0
    viscous: float = 0.0
    coulomb: float = 0.0

    def __post_init__(self) -> None:
        mass = positive("mass", self.mass)
        length = positive("length", self.length)
        com = 0.5 * length if self.com is None else non_negative("com", self.com)
        if com > length:
            raise ConfigurationError(f"com must lie on the link, in [0, length = {length:g}]; got {com:g}")
        inertia = mass * length**2 / 12.0 if self.inertia is None else non_negative("inertia", self.inertia)
        for name, value in (("mass", mass), ("length", length), ("com", com), ("inertia", inertia)):
            object.__setattr__(self, name, value)
        for name in ("rotor_inertia", "viscous", "coulomb"):
            object.__setattr__(self, name, non_negative(name, getattr(self, name)))

    def values(self) -> tuple[float, ...]:
        """(mass, length, com, inertia, rotor, viscous, coulomb): the kernels' block order."""
        return (self.mass, self.length, self.com, self.inertia, self.rotor_inertia, self.viscous, self.coulomb)  # type: ignore[return-value]

    def scaled(self, factor: float) -> Link:
        """The link with mass, inertias and friction multiplied by `factor` (lengths kept)."""
        gain = positive("factor", factor)
        return self.replace(
            mass=gain * self.mass,
            inertia=gain * self.inertia,  # type: ignore[operator]
            rotor_inertia=gain * self.rotor_inertia,
            viscous=gain * self.viscous,
            coulomb=gain * self.coulomb,
        )


PayloadLike = float | Sequence[tuple[float, float]]


def payload_schedule(payload: PayloadLike) -> tuple[tuple[float, float], ...]:
    """A payload as ((time, mass), ...): a number is a constant mass; in a schedule each mass
    holds from its time on (the first one from the start), times strictly increasing."""
    if isinstance(payload, int | float | np.floating | np.integer) and not isinstance(payload, bool):
        return ((0.0, non_negative("payload", payload)),)
    try:
        entries = [(float(time), float(mass)) for time, mass in payload]  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise ConfigurationError(f"payload must be a mass (kg) or a sequence of (time, mass) pairs; got {payload!r}") from None
    if not entries:
        raise ConfigurationError("payload schedule must not be empty")
    for time, mass in entries:
        real_number("payload time", time)
        non_negative("payload mass", mass)
    times = [time for time, _ in entries]
    if any(later <= earlier for earlier, later in itertools.pairwise(times)):
        raise ConfigurationError(f"payload schedule times must increase strictly; got {times}")
    return tuple(entries)


@functools.cache
def compiled_manipulator_rhs() -> Any:
    """The rhs compiled once and cached on disk (see `manipulator_rhs` for why not as a kernel)."""
    return compile_cached(manipulator_rhs, RHS_SIGNATURE)


def link_parameter_columns(header: Mapping[str, float]) -> dict[str, tuple[int, ...]]:
    """The entries of a manipulator's params (`PARAMS`, with this header) by their plain names:
    `gravity`, `<field><i>` for each link field of `LINK_FIELDS` and link i = 1..n (`mass1`,
    `com2`, ...), and `payload`, the tip mass from the start (the schedule's first mass)."""
    n = int(header["joints"])
    columns: dict[str, tuple[int, ...]] = {"gravity": (PARAMS.offset("gravity"),)}
    for field in LINK_FIELDS:
        start = PARAMS.start(field, **header)
        columns.update({f"{field}{i + 1}": (start + i,) for i in range(n)})
    columns["payload"] = (PARAMS.start("payload_masses", **header),)
    return columns


class PlanarManipulator(Plant):
    """An n-link planar arm in a vertical plane (gravity `gravity` along -y; 0 for a horizontal
    plane), joint angles relative, measured from the x axis for the first joint.

    Parameters: the `links` (base to tip), `payload` (kg at the tip: a number, or a schedule
    ((t, mass), ...)), the `disturbance` torque d(t) (a `SignalVector` of n components, or
    None), `coulomb_velocity`, the joint speed (rad/s) over which the Coulomb friction's
    sign is smoothed by tanh (0: the exact sign), and `named_parameters`, the names a sweep
    varies (`parameter_columns`): each name sets the plain entries it lists together (see
    `link_parameter_columns`; `{"r2": ("length2", "com2")}` moves a mass at the tip with the
    length); None names every plain entry by its plain name. The names are the plant's, for
    sweeps: `replace` keeps them, `config` (what a controller file saves of a model) leaves them out.

    A point payload $m_p$ at the tip of link n is link n made heavier: with the parallel-axis
    theorem about the joint, the link of mass $m' = m + m_p$, centre of mass
    $c' = (m c + m_p l)/m'$ and inertia about it $I' = I + m c^2 + m_p l^2 - m' c'^2$ has the
    same $a_{nn} = I + m c^2 + m_p l^2$ and $s_n = m c + m_p l$ (`manipulator_kernels`), hence
    the same M, C, G; the kernels carry $m_p$ in $B_k$, so a sweep of `payload` changes one
    entry of params (a mass that is itself at the tip, c = l and I = 0, just becomes $m'$).
    """

    def __init__(
        self,
        links: Sequence[Link],
        *,
        gravity: float = 9.81,
        payload: PayloadLike = 0.0,
        disturbance: SignalVector | None = None,
        coulomb_velocity: float = DEFAULT_COULOMB_VELOCITY,
        named_parameters: Mapping[str, Sequence[str]] | None = None,
        name: str = "planar manipulator",
    ) -> None:
        chain = tuple(links)
        if not chain or not all(isinstance(link, Link) for link in chain):
            raise ConfigurationError(f"links must be a non-empty sequence of Link; got {links!r}")
        n = len(chain)
        if disturbance is not None and (not isinstance(disturbance, SignalVector) or disturbance.size != n):
            raise ConfigurationError(f"disturbance must be a SignalVector of {n} components or None; got {disturbance!r}")
        self.links = chain
        self.gravity = real_number("gravity", gravity)
        self.payload = payload_schedule(payload)
        self.disturbance = disturbance
        self.coulomb_velocity = non_negative("coulomb_velocity", coulomb_velocity)
        self.named_parameters = None if named_parameters is None else {k: tuple(v) for k, v in named_parameters.items()}
        super().__init__(
            rhs=compiled_manipulator_rhs(),
            params=self._pack(),
            state_names=[f"q{i}" for i in range(1, n + 1)] + [f"dq{i}" for i in range(1, n + 1)],
            input_names=[f"tau{i}" for i in range(1, n + 1)],
            name=name,
        )
        self._require_positive_definite()
        self._columns = self._named_columns()

    def _named_columns(self) -> dict[str, tuple[int, ...]]:
        plain = link_parameter_columns(PARAMS.header(self.params))
        if self.named_parameters is None:
            return plain
        for name, entries in self.named_parameters.items():
            unknown = [entry for entry in entries if entry not in plain]
            if not entries or unknown:
                raise ConfigurationError(
                    f"named_parameters[{name!r}] must list entries among {', '.join(plain)}; got {list(entries)}"
                )
        return {name: tuple(c for entry in entries for c in plain[entry]) for name, entries in self.named_parameters.items()}

    @property
    def parameter_columns(self) -> Mapping[str, tuple[int, ...]]:
        """The entries of params a sweep varies by name (`named_parameters`, else the plain names)."""
        return self._columns

    @property
    def rhs_kernel(self) -> tuple[Any, int]:
        """`manipulator_dynamics` with its n*n scratch from the caller (`rhs` allocates it)."""
        return manipulator_dynamics, self.n_joints * self.n_joints

    def with_parameters(self, values: Mapping[str, float]) -> PlanarManipulator:
        """The arm with these named parameters (`parameter_columns`), each setting its plain
        entries: a link's field, `gravity`, or `payload` (the schedule's first mass)."""
        require_parameters(self, values, f"the plant {self.name!r}")
        plain: dict[str, float] = {}
        for name, value in values.items():
            entries = (name,) if self.named_parameters is None else self.named_parameters[name]
            plain.update(dict.fromkeys(entries, value))
        fields: list[dict[str, float]] = [{} for _ in self.links]
        for entry, value in plain.items():
            link = PLAIN_ENTRY.fullmatch(entry)
            if link is not None:
                fields[int(link.group(2)) - 1][link.group(1)] = value
        changes: dict[str, Any] = {"links": tuple(link.replace(**given) for link, given in zip(self.links, fields, strict=True))}
        if "gravity" in plain:
            changes["gravity"] = plain["gravity"]
        if "payload" in plain:
            changes["payload"] = ((self.payload[0][0], plain["payload"]), *self.payload[1:])
        return self.replace(**changes)

    def _pack(self) -> np.ndarray:
        header = dict(
            joints=len(self.links),
            gravity=self.gravity,
            coulomb_velocity=self.coulomb_velocity,
            payload_entries=len(self.payload),
            disturbance=NO_DISTURBANCE,
        )
        if self.disturbance is not None:
            header["disturbance"] = PARAMS.start("disturbance_signal", **header)
        times, masses = np.array(self.payload).T
        links = dict(zip(LINK_FIELDS, np.array([link.values() for link in self.links]).T, strict=True))
        signal = np.zeros(0) if self.disturbance is None else self.disturbance.packed()
        return PARAMS.pack(**header, **links, payload_times=times, payload_masses=masses, disturbance_signal=signal)

    def _require_positive_definite(self) -> None:
        matrix = self.mass_matrix(np.zeros(self.n_joints))
        if np.min(np.linalg.eigvalsh(matrix)) <= 1e-12 * max(1.0, float(np.max(np.abs(matrix)))):
            raise ConfigurationError(
                f"the mass matrix is singular at q = 0 (eigenvalues {format_array(np.linalg.eigvalsh(matrix))}): "
                "every joint must move some inertia (a link inertia, a rotor inertia, or a mass off its axis)"
            )

    @property
    def n_joints(self) -> int:
        """n, the number of links and joints."""
        return len(self.links)

    @property
    def config(self) -> dict[str, Any]:
        """The constructor's arguments but `named_parameters`: links, gravity, payload,
        disturbance, coulomb_velocity, name."""
        return {
            "links": self.links,
            "gravity": self.gravity,
            "payload": self.payload,
            "disturbance": self.disturbance,
            "coulomb_velocity": self.coulomb_velocity,
            "name": self.name,
        }

    def replace(self, **changes: Any) -> PlanarManipulator:
        """A copy with some of links, gravity, payload, disturbance, coulomb_velocity, name
        changed (and the same `named_parameters`)."""
        config = self.config
        check_changes("manipulator", changes, config)
        return PlanarManipulator(**{**config, **changes}, named_parameters=self.named_parameters)

    def with_payload_change(self, mass: float, at: float) -> PlanarManipulator:
        """The arm whose tip payload steps to `mass` (kg) at time `at` (s) (the schedule extended)."""
        time = real_number("payload change time", at)
        kept = tuple(entry for entry in self.payload if entry[0] < time)
        return self.replace(payload=(*kept, (time, non_negative("payload mass", mass))))

    def scaled(self, factor: float, name: str | None = None) -> PlanarManipulator:
        """The arm with every mass, inertia, friction coefficient and payload times `factor`:
        a wrong nominal model for a controller (0.7 underestimates them by 30%)."""
        gain = positive("factor", factor)
        return self.replace(
            links=tuple(link.scaled(gain) for link in self.links),
            payload=tuple((time, gain * mass) for time, mass in self.payload),
            name=name or f"{self.name} (parameters x {gain:g})",
        )

    def payload_at(self, t: float) -> float:
        """The tip payload (kg) at time t."""
        return float(payload_mass(self.params, real_number("t", t)))

    def _joints(self, name: str, values: object) -> np.ndarray:
        return vector(name, values, self.n_joints)

    def mass_matrix(self, q: object, t: float = 0.0) -> np.ndarray:
        """M(q), symmetric positive definite (n x n), with the payload at time t."""
        out = np.empty(self.n_joints**2)
        mass_matrix(self.params, real_number("t", t), self._joints("q", q), out)
        return out.reshape(self.n_joints, self.n_joints)

    def coriolis_matrix(self, q: object, qd: object, t: float = 0.0) -> np.ndarray:
        """C(q, q') (n x n) by the Christoffel symbols, for which M' - 2C is skew-symmetric.

        It is taken from the dynamics' own $c(\\dot q) = C(q, \\dot q)\\dot q + G(q)$, quadratic in
        $\\dot q$ but for G, which cancels: column j is $(c(\\dot q + e_j) - c(\\dot q - e_j))/4$."""
        angles, rates, time = self._joints("q", q), self._joints("qd", qd), real_number("t", t)
        columns = []
        for step in np.eye(self.n_joints):
            ahead, behind = np.empty(self.n_joints), np.empty(self.n_joints)
            coriolis_gravity_torques(self.params, time, angles, rates + step, ahead)
            coriolis_gravity_torques(self.params, time, angles, rates - step, behind)
            columns.append(0.25 * (ahead - behind))
        return np.column_stack(columns)

    def bias_torques(self, q: object, qd: object, t: float = 0.0) -> np.ndarray:
        """C(q, q') q' + G(q) + F(q'): the torque that holds the arm at zero acceleration."""
        out = np.empty(self.n_joints)
        bias_torques(self.params, real_number("t", t), self._joints("q", q), self._joints("qd", qd), out)
        return out

    def gravity_torques(self, q: object, t: float = 0.0) -> np.ndarray:
        """G(q)."""
        out = np.empty(self.n_joints)
        coriolis_gravity_torques(self.params, real_number("t", t), self._joints("q", q), np.zeros(self.n_joints), out)
        return out

    def kinetic_energy(self, x: object, t: float = 0.0) -> float:
        """$\\tfrac12 \\dot q^T M(q) \\dot q$."""
        state = vector("x", x, self.n_states)
        q, qd = state[: self.n_joints], state[self.n_joints :]
        return 0.5 * float(qd @ self.mass_matrix(q, t) @ qd)

    def check(self, t: float, x: np.ndarray) -> None:
        state = vector("x", x, self.n_states)
        matrix = self.mass_matrix(state[: self.n_joints], t)
        if not np.all(np.isfinite(matrix)) or np.min(np.linalg.eigvalsh(matrix)) <= 0.0:
            raise ConfigurationError(
                f"the mass matrix is not positive definite at t = {t:g}, q = {format_array(state[: self.n_joints])}"
            )

    def __repr__(self) -> str:
        masses = ", ".join(f"{link.mass:g}" for link in self.links)
        return f"PlanarManipulator({self.name!r}, n={self.n_joints}, masses=[{masses}], payload={self.payload})"


#: q(0) = (1.0, 1.5) rad at rest (q_d(0) = (0.2, 2.0)): Feng, Yu, Man (2002) as recalled, not
#: checked against the paper here; a public reproduction of Feng, Yu, Han (2013) starts at (3, 2.5).
FENG_INITIAL_STATE = (1.0, 1.5, 0.0, 0.0)


#: The two-link arm's parameters as its model names them, each with the entries it sets.
FENG_PARAMETERS = {
    "m1": ("mass1",),
    "m2": ("mass2",),
    "r1": ("length1", "com1"),
    "r2": ("length2", "com2"),
    "J1": ("rotor_inertia1",),
    "J2": ("rotor_inertia2",),
    "g": ("gravity",),
    "payload": ("payload",),
}


def feng_two_link_arm() -> PlanarManipulator:
    """The two-link benchmark arm of Feng, Yu, Man (2002) and Feng, Yu, Han (2013).

    The values, r1 = 1 m, r2 = 0.8 m, J1 = J2 = 5 kg m^2, m1 = 0.5 kg, m2 = 1.5 kg, g = 9.81,
    the reference of `fotsm.signals.feng_reference` and d = [2 sin t + 0.5 sin 200t,
    cos 2t + 0.5 sin 200t] N m, are those of a public reproduction of Feng, Yu, Han (2013) (the
    papers themselves were not reachable here; other copies write sin(200 pi t)). Its model:

        M11 = (m1 + m2) r1^2 + m2 r2^2 + 2 m2 r1 r2 cos q2 + J1,  M12 = m2 r2^2 + m2 r1 r2 cos q2,
        M22 = m2 r2^2 + J2,
        C q' = [-m2 r1 r2 sin q2 (q2'^2 + 2 q1' q2'),  m2 r1 r2 sin q2 q1'^2],
        G = [(m1 + m2) r1 g cos q1 + m2 r2 g cos(q1 + q2),  m2 r2 g cos(q1 + q2)].

    M and C are those of point masses m1, m2 at the ends of massless links r1, r2 with rotor
    inertias J1, J2 at the joints (J2 appears in M22 only, so it cannot be link 2's own inertia,
    which would enter M11 and M12 too): that is the model here, `Link(com=length, inertia=0,
    rotor_inertia=J)`, checked against a symbolic Lagrangian in the tests. The oddities in
    circulation: the reproduction's C has its coefficient garbled to "-m2 r2^2 + m2 r1 r2 sin q2";
    the widely copied textbook code for this arm has cos q2 in G1 (not the gradient of any
    potential: dG1/dq2 != dG2/dq1), m2 r1 sin q2 for the Coriolis coefficient (r2 dropped), q1
    for q1' in C21, sometimes no g, and no J. The payload, at the tip, adds to m2's point mass.

    Its parameters by name (`FENG_PARAMETERS`, what `[sweep.system.parameters.NAME]` varies):
    m1, m2 (kg), r1, r2 (m; each moves its point mass with it: length and com), J1, J2
    (kg m^2), g (m/s^2) and payload (kg at the tip: the model with m2 + payload in place of m2).
    """
    links = (
        Link(mass=0.5, length=1.0, com=1.0, inertia=0.0, rotor_inertia=5.0),
        Link(mass=1.5, length=0.8, com=0.8, inertia=0.0, rotor_inertia=5.0),
    )
    return PlanarManipulator(
        links,
        gravity=9.81,
        disturbance=feng_disturbance(),
        named_parameters=FENG_PARAMETERS,
        name="two-link arm (Feng, Yu, Man 2002)",
    )


def uniform_arm(
    n: int, *, mass: float = 1.0, length: float = 0.5, gravity: float = 9.81, **link_options: Any
) -> PlanarManipulator:
    """n equal uniform links (rods of `mass` and `length`), for examples and tests."""
    count = positive_int("n", n)
    links = tuple(Link(mass=mass, length=length, **link_options) for _ in range(count))
    return PlanarManipulator(links, gravity=gravity, name=f"{count}-link uniform arm")
