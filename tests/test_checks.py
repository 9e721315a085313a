"""The conformance checks pass the library's own parts and catch broken ones."""

import numpy as np
import pytest

import fotsm
from fotsm.catalog.controllers import KINDS, build_controller
from fotsm.catalog.plants import BUILTIN_PLANTS, builtin_plant
from fotsm.controllers.base import ControllerLike, LawParts, SampledController
from fotsm.errors import ConfigurationError
from fotsm.simulation.checks import check_controller, check_plant
from fotsm.simulation.experiment import Experiment
from fotsm.systems.base import Plant, PlantLike
from kinds import IMPLICIT_EXAMPLES, KIND_EXAMPLES


@pytest.mark.parametrize("case", [1, 2, 3, 4])
def test_the_papers_parts_conform(case: int) -> None:
    experiment = fotsm.paper_case(case)
    check_plant(experiment.plant, experiment.x0, 0.5)
    check_controller(experiment.controller.with_sample_period(1e-3), experiment.x0)


def test_every_registered_kind_has_an_example() -> None:
    assert sorted(KIND_EXAMPLES) == sorted(kind.name for kind in KINDS)


@pytest.mark.parametrize("kind", sorted(KIND_EXAMPLES))
def test_every_registered_kind_conforms(kind: str) -> None:
    """step(), reset() and the engine agree for every kind, on a plant it is made for (the
    joint-space, multi-input kinds on the two-link arm)."""
    plant_name, params = KIND_EXAMPLES[kind]
    plant = builtin_plant(plant_name)
    controller = build_controller(kind, plant, 1e-3, **params)
    assert isinstance(controller, ControllerLike)
    x0 = np.linspace(0.2, 0.5, plant.n_states)
    check_controller(controller, x0, plant=plant)


@pytest.mark.parametrize("label", sorted(IMPLICIT_EXAMPLES))
def test_every_implicit_law_conforms(label: str) -> None:
    """step(), reset() and the engine agree with discretization = "implicit" too."""
    kind, plant_name, params = IMPLICIT_EXAMPLES[label]
    plant = builtin_plant(plant_name)
    controller = build_controller(kind, plant, 1e-3, **params)
    check_controller(controller, np.linspace(0.2, 0.5, plant.n_states), plant=plant)


@pytest.mark.parametrize("name", sorted(BUILTIN_PLANTS))
def test_every_builtin_plant_conforms(name: str) -> None:
    plant = builtin_plant(name)
    assert isinstance(plant, PlantLike)
    check_plant(plant, np.linspace(0.2, 0.5, plant.n_states), 0.5 * np.ones(plant.n_inputs), t=0.3)


def test_an_object_missing_a_member_is_named() -> None:
    class NoDynamics:
        rhs = advance = params = state_names = input_names = name = n_states = n_inputs = check = integrate = None

    with pytest.raises(ConfigurationError, match=r"must subclass fotsm.Plant \(it has no 'dynamics'\)"):
        check_plant(NoDynamics())
    with pytest.raises(ConfigurationError, match="controller must be a fotsm SampledController \\(it has no 'Ts'\\)"):
        Experiment(builtin_plant("paper-2nd-order"), object(), [0.0, 0.0], T=1.0)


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


class Delegating:
    """A controller that is not a SampledController: only ControllerLike's members."""

    def __init__(self, inner: SampledController) -> None:
        self.inner, self.Ts, self.n_states = inner, inner.Ts, inner.n_states

    @property
    def n_inputs(self) -> int:
        return self.inner.n_inputs

    def law_parts(self) -> LawParts:
        return self.inner.law_parts()

    def step(self, t: float, x: np.ndarray) -> np.ndarray:
        return self.inner.step(t, x)

    def reset(self) -> None:
        self.inner.reset()

    def replace(self, **changes: object) -> "Delegating":
        return Delegating(self.inner.replace(**changes))

    def explain(self, status: int, t: float, x: np.ndarray, z: np.ndarray) -> fotsm.FotsmError:
        return self.inner.explain(status, t, x, z)


def test_simulate_at_another_sample_period_takes_any_controller_like() -> None:
    """simulate(..., Ts=) uses only ControllerLike's members: it once called
    SampledController.with_sample_period, and its memory check SampledController.log_names,
    each an AttributeError for any other controller."""
    experiment = fotsm.paper_case(2)
    wrapped = experiment.replace(controller=Delegating(experiment.controller))
    assert isinstance(wrapped.controller, ControllerLike)
    coarse = fotsm.simulate(wrapped, Ts=1e-3, T=2.0)
    direct = fotsm.simulate(experiment, Ts=1e-3, T=2.0)
    assert coarse.t[1] == pytest.approx(1e-3)
    np.testing.assert_array_equal(coarse.x, direct.x)
