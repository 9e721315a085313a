"""fotsm's implicit linear SMC beside Siconos's (`siconos.control.controller.LinearSMC`), and
both explicit laws, on one plant, gains and sample period: an independent check of the implicit
discretization (docs/digital-sliding-mode.md).

The plant is a double integrator with a matched disturbance, $\\dot x_1 = x_2$,
$\\dot x_2 = u + d(t)$, $d(t) = d_0 + a\\sin(\\omega t)$; the surface $s = c x_1 + x_2$; the gain K.
Siconos runs in the system python3 (Debian's `python3-siconos`; `run_siconos.py`, JSON in and
out), the plant integrated by its zero-order hold at a step h = Ts / 100; fotsm by RK4 with 100
substeps a sample.

What the two implicit laws are. fotsm's (`linear_smc`, q = 0) predicts s by Euler from the
cancelled model: $u_k = -c x_{2,k} - \\operatorname{proj}_{[-K,K]}(s_k / T_s)$. Siconos's computes
its equivalent control with a theta = 1/2 method and predicts by the exact zero-order hold,
$C B_d = T_s(1 + cT_s/2)$: for this plant that is (`siconos_implicit_law`, checked against
Siconos's own samples)

$$u_k = -\\frac{c x_{2,k}}{1 + \\varepsilon} - \\operatorname{proj}_{[-K,K]}\\Big(\\frac{s_k}{T_s(1 + \\varepsilon)}\\Big),
\\qquad \\varepsilon = cT_s/2.$$

So on the same state the two differ by at most
$\\frac{\\varepsilon}{1 + \\varepsilon}\\big(c|x_2| + \\min(|s|/T_s, K)\\big)$ (`law_difference_bound`; proj is
1-Lipschitz): first order in T_s, and the closed loops agree to first order in T_s.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from fotsm.controllers.baselines.linear_smc import LinearSlidingModeController
from fotsm.simulation.engine import simulate
from fotsm.simulation.experiment import Experiment
from fotsm.systems.chain import ChainSystem

#: The python that has Siconos (Debian's python3-siconos is built for it).
SICONOS_PYTHON = "/usr/bin/python3"
SCRIPT = Path(__file__).with_name("run_siconos.py")
#: fotsm's RK4 steps per sample, and Siconos's plant steps per sample.
SUBSTEPS = 100
DISCRETIZATIONS = ("implicit", "explicit")


class SiconosMissing(RuntimeError):
    """Siconos cannot be run here; the message says why."""


@dataclass(frozen=True)
class Setup:
    """The shared plant, gains and sample period (the defaults: Ts = 10 ms, 2 s from x = (1, 0))."""

    c: float = 1.0
    K: float = 2.0
    Ts: float = 1e-2
    T: float = 2.0
    x0: tuple[float, float] = (1.0, 0.0)
    #: d(t) = bias + amplitude sin(omega t)
    disturbance: tuple[float, float, float] = (0.0, 0.5, 3.0)

    def as_spec(self) -> dict[str, object]:
        """The JSON object `run_siconos.py` reads."""
        return {**asdict(self), "h": self.Ts / SUBSTEPS}


@dataclass(frozen=True)
class Run:
    """One closed loop sampled at t_k: the states, s = c x1 + x2 and the u computed at t_k."""

    t: np.ndarray
    x1: np.ndarray
    x2: np.ndarray
    u: np.ndarray
    s: np.ndarray

    @property
    def sign_flips(self) -> int:
        """How many times u changes sign from one sample to the next."""
        return int(np.count_nonzero(np.diff(np.sign(self.u)) != 0))

    def reaching_sample(self, layer: float) -> int | None:
        """The first sample with |s| <= layer, or None."""
        inside = np.flatnonzero(np.abs(self.s) <= layer)
        return int(inside[0]) if inside.size else None


@dataclass(frozen=True)
class Agreement:
    """fotsm beside Siconos for one discretization."""

    discretization: str
    fotsm: Run
    siconos: Run
    max_s_difference: float = field(init=False)
    max_u_difference: float = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "max_s_difference", float(np.max(np.abs(self.fotsm.s - self.siconos.s))))
        object.__setattr__(self, "max_u_difference", float(np.max(np.abs(self.fotsm.u - self.siconos.u))))

    def as_json(self) -> dict[str, object]:
        return {
            "discretization": self.discretization,
            "sign_flips": {"fotsm": self.fotsm.sign_flips, "siconos": self.siconos.sign_flips},
            "max_s_difference": self.max_s_difference,
            "max_u_difference": self.max_u_difference,
        }


def siconos_available() -> str | None:
    """None when Siconos runs here, else the reason it does not."""
    if shutil.which(SICONOS_PYTHON) is None:
        return f"{SICONOS_PYTHON} is missing (Siconos is installed for the system python: apt-get install python3-siconos)"
    probe = subprocess.run([SICONOS_PYTHON, "-c", "import siconos.control"], capture_output=True, text=True, check=False)
    if probe.returncode != 0:
        last = (probe.stderr.strip().splitlines() or ["no output"])[-1]
        return f"{SICONOS_PYTHON} cannot import siconos.control ({last}): apt-get install python3-siconos"
    return None


def run_siconos(setup: Setup) -> dict[str, Run]:
    """Siconos's implicit and explicit linear SMC on `setup`, by discretization."""
    reason = siconos_available()
    if reason is not None:
        raise SiconosMissing(reason)
    done = subprocess.run(
        [SICONOS_PYTHON, str(SCRIPT)], input=json.dumps(setup.as_spec()), capture_output=True, text=True, check=False
    )
    if done.returncode != 0:
        raise SiconosMissing(f"Siconos's run failed: {(done.stderr.strip().splitlines() or ['no output'])[-1]}")
    runs = json.loads(done.stdout)
    return {name: _run(setup, {key: np.asarray(values) for key, values in runs[name].items()}) for name in DISCRETIZATIONS}


def _run(setup: Setup, columns: dict[str, np.ndarray]) -> Run:
    x1, x2 = columns["x1"], columns["x2"]
    return Run(columns["t"], x1, x2, columns["u"], setup.c * x1 + x2)


def run_fotsm(setup: Setup, discretization: str) -> Run:
    """fotsm's linear SMC (q = 0, f = 0, b = 1) on `setup`'s plant."""
    bias, amplitude, omega = setup.disturbance

    def disturbance(t: float, x: np.ndarray) -> float:
        return bias + amplitude * np.sin(omega * t)

    plant = ChainSystem(2, d=disturbance, name="disturbed double integrator")
    controller = LinearSlidingModeController([setup.c], K=setup.K, f=0.0, b=1.0, Ts=setup.Ts, discretization=discretization)
    columns = simulate(Experiment(plant, controller, list(setup.x0), setup.T, substeps=SUBSTEPS)).columns()
    return Run(*(np.asarray(columns[name]) for name in ("t", "x1", "x2", "u", "s")))


def siconos_implicit_law(setup: Setup, x1: np.ndarray, x2: np.ndarray) -> np.ndarray:
    """Siconos's implicit u_k for this plant in closed form (the module's formula)."""
    epsilon = setup.c * setup.Ts / 2
    s = setup.c * x1 + x2
    return -setup.c * x2 / (1 + epsilon) - np.clip(s / (setup.Ts * (1 + epsilon)), -setup.K, setup.K)


def fotsm_implicit_law(setup: Setup, t: np.ndarray, x1: np.ndarray, x2: np.ndarray) -> np.ndarray:
    """fotsm's implicit u_k, by `step()`, at the given samples (the law has no state)."""
    controller = LinearSlidingModeController([setup.c], K=setup.K, f=0.0, b=1.0, Ts=setup.Ts, discretization="implicit")
    return np.array([float(controller.step(tk, [a, b])) for tk, a, b in zip(t, x1, x2, strict=True)])


def law_difference_bound(setup: Setup, x2: np.ndarray, s: np.ndarray) -> np.ndarray:
    """The bound on |fotsm's u - Siconos's u| on the same state (the module's formula)."""
    epsilon = setup.c * setup.Ts / 2
    return epsilon / (1 + epsilon) * (setup.c * np.abs(x2) + np.minimum(np.abs(s) / setup.Ts, setup.K))


def compare_with_siconos(setup: Setup = Setup()) -> dict[str, Agreement]:
    """Both tools' implicit and explicit closed loops on `setup`, by discretization."""
    siconos = run_siconos(setup)
    return {name: Agreement(name, run_fotsm(setup, name), siconos[name]) for name in DISCRETIZATIONS}


def render_siconos(agreements: dict[str, Agreement], setup: Setup = Setup()) -> str:
    """The comparison of `setup` as a line and a Markdown table."""
    bias, amplitude, omega = setup.disturbance
    lines = [
        f"x1' = x2, x2' = u + {bias:g} + {amplitude:g} sin({omega:g} t) from x = {list(setup.x0)}; s = {setup.c:g} x1 + x2, "
        f"K = {setup.K:g}, Ts = {setup.Ts:g} s, T = {setup.T:g} s (Siconos: ZOH at Ts/{SUBSTEPS}; fotsm: RK4, {SUBSTEPS} substeps)",
        "",
        "| discretization | sign flips of u, fotsm | sign flips of u, Siconos | max abs s difference | max abs u difference |",
        "|---|---|---|---|---|",
    ]
    for agreement in agreements.values():
        lines.append(
            f"| {agreement.discretization} | {agreement.fotsm.sign_flips} | {agreement.siconos.sign_flips} "
            f"| {agreement.max_s_difference:.3g} | {agreement.max_u_difference:.3g} |"
        )
    return "\n".join(lines) + "\n"
