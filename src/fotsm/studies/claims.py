"""What the paper reports for its four cases (Section 5), and the choices it leaves open, made
here once and stated in every report: the sample period, the integration, the RBF layout, W(0),
u2(0), u(0) and the estimate of x_n' at the first sample.
"""

from __future__ import annotations

from dataclasses import dataclass

from fotsm.catalog.paper import DEFAULT_TS, N_NODES, NODE_RANGE, check_case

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


def paper_claim(case: int) -> PaperClaim:
    """What the paper reports for Case `case`."""
    return CLAIMS[check_case(case)]
