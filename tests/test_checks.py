"""The conformance checks pass the library's own parts and catch broken ones."""

import numpy as np
import pytest

import fotsm
from fotsm.controllers.base import LawParts, SampledController
from fotsm.errors import ConfigurationError
from fotsm.simulation.checks import check_controller, check_plant
from fotsm.systems.base import Plant


@pytest.mark.parametrize("case", [1, 2, 3, 4])
def test_the_papers_parts_conform(case: int) -> None:
    experiment = fotsm.paper_case(case)
    check_plant(experiment.plant, experiment.x0, 0.5)
    check_controller(experiment.controller.with_sample_period(1e-3), experiment.x0)


def test_a_plant_that_forgets_an_entry_of_dx_is_caught() -> None:
    def rhs(t, x, u, params, dx):  # type: ignore[no-untyped-def]
        dx[0] = x[1]

    plant = Plant(rhs=rhs, params=np.zeros(0), state_names=["a", "b"], input_names=["u"], name="leaky")
    with pytest.raises(ConfigurationError, match="unwritten entries"):
        check_plant(plant)


def test_a_controller_that_ignores_reset_is_caught() -> None:
    class Drifting(SampledController):
        calls = 0

        def __init__(self, Ts: float = 1e-3) -> None:
            parts = LawParts(_counting_law, np.zeros(1), np.zeros(1), 0, ("s",), 1, None, np.zeros(0), 2)
            super().__init__(Ts=Ts, n_states=2, parts=parts, config={"Ts": Ts})

        def reset(self) -> None:  # forgets to restore the state
            pass

    with pytest.raises(ConfigurationError, match="reset"):
        check_controller(Drifting())


def _counting_law(t, z, params, state, work, u, log):  # type: ignore[no-untyped-def]
    state[0] += 1.0
    u[0] = state[0]
    log[0] = 0.0
    return 0
