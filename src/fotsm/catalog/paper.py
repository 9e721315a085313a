"""The paper's four simulation cases (Section 5, Tables 1-3): plants, initial states and the
designs of Tables 1-3 as the controller catalog's plain parameters.

`paper_case` builds each case's controller through `catalog.controllers.build_controller`, the
path that comparisons, experiment files and sweeps take too. What the paper reports, and the
choices it leaves open, are the reproduction's (`studies.claims`).
"""

from __future__ import annotations

from fractions import Fraction
from typing import NotRequired, TypedDict

from fotsm.catalog.controllers import build_controller
from fotsm.errors import ConfigurationError
from fotsm.simulation.experiment import Experiment
from fotsm.systems.paper import paper_plant

CASES = (1, 2, 3, 4)
DEFAULT_TS = 1e-4
HORIZON = 10.0
#: The RBF layout the paper leaves open: 5 nodes along the diagonal of [-1, 1]^(n+1).
N_NODES = 5
NODE_RANGE = (-1.0, 1.0)

CONTROLLER_KINDS = {1: "model-based", 2: "model-free", 3: "model-based", 4: "model-free"}


class PaperDesign(TypedDict):
    """One case of Tables 1-3: the manifold (alpha, beta), the switching gain k + eta, the
    adaptation rate gamma and, for the model-free law (Cases 2, 4), the filter pole chi."""

    alpha: Fraction
    beta: list[float]
    k_eta: float
    gamma: float
    chi: NotRequired[float]


#: Tables 1-3 as the controller catalog's plain parameters (`catalog.controllers`): the
#: manifold (Tables 1, 2: alpha = 9/23, 9/16; Table 3: alpha = 4/7, 2/3, 4/5) and the gains.
PAPER_DESIGNS: dict[int, PaperDesign] = {
    1: {"alpha": Fraction(9, 16), "beta": [10.0, 7.0], "k_eta": 3.0, "gamma": 50.0},
    2: {"alpha": Fraction(9, 16), "beta": [10.0, 7.0], "k_eta": 40.0, "gamma": 50.0, "chi": 5.0},
    3: {"alpha": Fraction(4, 5), "beta": [80.0, 66.0, 15.0], "k_eta": 3.0, "gamma": 50.0},
    4: {"alpha": Fraction(4, 5), "beta": [80.0, 66.0, 15.0], "k_eta": 50.0, "gamma": 50.0, "chi": 5.0},
}
INITIAL_STATES = {2: [1.0, 0.0], 3: [1.0, -1.0, 0.0]}


def check_case(case: int) -> int:
    """`case`, if it is one of the paper's four."""
    if case not in CASES:
        raise ConfigurationError(f"case must be one of 1, 2, 3, 4 (the paper's Section 5); got {case!r}")
    return case


def paper_design(case: int) -> PaperDesign:
    """The manifold and gains of Case `case` as plain parameters (a copy)."""
    return PAPER_DESIGNS[check_case(case)].copy()


def case_order(case: int) -> int:
    """The order n of the plant of Case `case`: 2 (Cases 1, 2) or 3 (Cases 3, 4)."""
    return len(paper_design(case)["beta"])


def paper_case(case: int, Ts: float = DEFAULT_TS) -> Experiment:
    """The experiment of Case `case` (1-4) with the parameters of Tables 1-3; a model-based
    controller gets the plant's own f and b."""
    order = case_order(case)
    plant = paper_plant(order)
    kind = CONTROLLER_KINDS[case]
    controller = build_controller(kind, plant, Ts, **paper_design(case), n_nodes=N_NODES, node_range=NODE_RANGE)
    return Experiment(
        plant,
        controller,
        INITIAL_STATES[order],
        HORIZON,
        name=f"case {case}",
        description=f"Case {case}: {kind} controller on the {plant.name}",
    )
