"""The paper's four simulation cases (Section 5, Tables 1-3), with what the paper reports.

The choices the paper leaves open are made here once, and stated in every report
(`OPEN_CHOICES`): the sample period, the integration, the RBF layout, W(0), u2(0), u(0) and
the estimate of x_n' at the first sample.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from fotsm.controllers.paper.model_based import ModelBasedController
from fotsm.controllers.paper.model_free import ModelFreeController
from fotsm.errors import ConfigurationError
from fotsm.manifold.surface import FOTSMManifold
from fotsm.networks.rbf import RBFNetwork
from fotsm.simulation.experiment import Experiment
from fotsm.systems.paper import paper_second_order, paper_third_order

CASES = (1, 2, 3, 4)
DEFAULT_TS = 1e-4
HORIZON = 10.0
N_NODES = 5
NODE_RANGE = (-1.0, 1.0)

OPEN_CHOICES = {
    "sample period Ts": f"{DEFAULT_TS:g} s (u held between samples: zero-order hold)",
    "integration": "classical RK4, one step per sample",
    "RBF layout": (
        f"{N_NODES} Gaussian nodes, centres evenly spaced along the diagonal of [{NODE_RANGE[0]:g}, {NODE_RANGE[1]:g}]^(n+1), "
        "one shared width equal to the distance between neighbouring centres"
    ),
    "initial weights W(0)": "0",
    "u2(0) (model based)": "0, so u(0) = u1(0)/b",
    "u(0) (model free)": "0",
    "x_n' at the first sample": "0 (backward difference afterwards)",
    "discretisation": "W, then u2 by Euler; the low-pass filter exactly; each sample uses its own measurement",
}


@dataclass(frozen=True)
class PaperClaim:
    """What the paper reports for a case, and the u axis of its control figure."""

    text: str
    deadline: float | None
    figure_u_axis: tuple[float, float]
    figures: tuple[int, int]


CLAIMS = {
    1: PaperClaim("x at the origin within 1.8 s; no chattering, no singularity (Figs 5, 6)", 1.8, (-8.0, 6.0), (5, 6)),
    2: PaperClaim("finite-time convergence (Figs 7, 8)", None, (-6.0, 6.0), (7, 8)),
    3: PaperClaim("x at the origin within 2.1 s; chattering free, nonsingular (Figs 9, 10)", 2.1, (-14.0, 6.0), (9, 10)),
    4: PaperClaim("finite-time convergence, chattering attenuated (Figs 11, 12)", None, (-8.0, 12.0), (11, 12)),
}

CONTROLLER_KINDS = {1: "model-based", 2: "model-free", 3: "model-based", 4: "model-free"}

#: Tables 1-3 as the controller registry's plain parameters (`controllers.registry`): the
#: manifold (Tables 1, 2: alpha = 9/23, 9/16; Table 3: alpha = 4/7, 2/3, 4/5) and the gains.
PAPER_DESIGNS: dict[int, dict[str, object]] = {
    1: {"alpha": Fraction(9, 16), "beta": [10.0, 7.0], "k_eta": 3.0, "gamma": 50.0},
    2: {"alpha": Fraction(9, 16), "beta": [10.0, 7.0], "k_eta": 40.0, "gamma": 50.0, "chi": 5.0},
    3: {"alpha": Fraction(4, 5), "beta": [80.0, 66.0, 15.0], "k_eta": 3.0, "gamma": 50.0},
    4: {"alpha": Fraction(4, 5), "beta": [80.0, 66.0, 15.0], "k_eta": 50.0, "gamma": 50.0, "chi": 5.0},
}
INITIAL_STATES = {2: [1.0, 0.0], 3: [1.0, -1.0, 0.0]}


def _check_case(case: int) -> int:
    if case not in CASES:
        raise ConfigurationError(f"case must be one of 1, 2, 3, 4 (the paper's Section 5); got {case!r}")
    return case


def paper_design(case: int) -> dict[str, object]:
    """The manifold and gains of Case `case` as plain parameters (a copy)."""
    return dict(PAPER_DESIGNS[_check_case(case)])


def paper_claim(case: int) -> PaperClaim:
    """What the paper reports for Case `case`."""
    return CLAIMS[_check_case(case)]


def paper_case(case: int, Ts: float = DEFAULT_TS) -> Experiment:
    """The experiment of Case `case` (1-4) with the parameters of Tables 1-3."""
    design = paper_design(case)
    plant = paper_second_order() if case in (1, 2) else paper_third_order()
    manifold = FOTSMManifold(design["beta"], design["alpha"])
    network = RBFNetwork.evenly_spaced(manifold.order + 1, N_NODES, NODE_RANGE)
    gains = {name: design[name] for name in ("k_eta", "gamma", "chi") if name in design}
    if CONTROLLER_KINDS[case] == "model-based":
        controller: ModelBasedController | ModelFreeController = ModelBasedController(
            manifold, network, f=plant.f.source, b=plant.b.source, Ts=Ts, **gains
        )
    else:
        controller = ModelFreeController(manifold, network, Ts=Ts, **gains)
    return Experiment(
        plant, controller, INITIAL_STATES[manifold.order], HORIZON,
        name=f"case {case}",
        description=f"Case {case}: {CONTROLLER_KINDS[case]} controller on the {plant.name}",
    )
