"""Controllers and plants by name, built from plain parameters."""

import numpy as np
import pytest

import fotsm
from fotsm.catalog.controllers import REGISTRY, build_controller
from fotsm.catalog.plants import builtin_plant
from fotsm.errors import ConfigurationError


def test_registry_builds_the_papers_case_2() -> None:
    plant = builtin_plant("paper-2nd-order")
    built = build_controller("model-free", plant, 1e-4, alpha="9/16", beta=[10, 7], k_eta=40, gamma=50, chi=5)
    reference = fotsm.paper_case(2).controller
    np.testing.assert_array_equal(built.law_parts().params, reference.law_parts().params)


def test_model_based_takes_the_plants_model_by_default() -> None:
    plant = builtin_plant("paper-3rd-order")
    built = build_controller("model-based", plant, 1e-4, alpha=0.8, poles=[-2, -5, -8], k_eta=3, gamma=50)
    assert built.model_f.source is plant.f.source


@pytest.mark.parametrize(
    ("name", "params", "message"),
    [
        ("pid", {}, "controller kind must be one of"),
        ("model-free", {"alpha": 0.5, "beta": [10, 7], "k_eta": 1, "gamma": 1}, "needs chi"),
        ("model-free", {"alpha": 0.5, "beta": [10, 7], "k_eta": 1, "gamma": 1, "chi": 1, "kp": 2}, "unknown parameter"),
        ("model-free", {"alpha": 0.5, "k_eta": 1, "gamma": 1, "chi": 1}, "exactly one of beta or poles"),
        ("model-free", {"alpha": 0.5, "beta": [1, 2, 3], "k_eta": 1, "gamma": 1, "chi": 1}, "order 3 but the plant has 2"),
    ],
)
def test_bad_parameters_are_named(name: str, params: dict, message: str) -> None:
    with pytest.raises(ConfigurationError, match=message):
        build_controller(name, builtin_plant("paper-2nd-order"), 1e-3, **params)


def test_unknown_builtin_plant_lists_the_known_ones() -> None:
    with pytest.raises(ConfigurationError, match="paper-2nd-order, paper-3rd-order"):
        builtin_plant("pendulum")


def test_every_registered_kind_documents_what_it_needs() -> None:
    assert REGISTRY["model-free"].needs == () and REGISTRY["model-based"].needs == ("model f, b",)
