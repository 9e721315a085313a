"""The baseline controllers: one sample by hand, the engine running the same law, refused inputs."""

import math

import numpy as np
import pytest

import fotsm
from fotsm.catalog.controllers import REGISTRY, build_controller
from fotsm.catalog.plants import builtin_plant
from fotsm.controllers import (
    FengFOTSMController,
    LinearSlidingModeController,
    NonsingularTSMController,
    SuperTwistingController,
    levant_gains,
    linear_manifold,
    with_linear_manifold,
)
from fotsm.errors import (
    ConfigurationError,
    NonFiniteError,
    NotHurwitzError,
    SingularInputGainError,
)
from fotsm.manifold import sig_power

MANIFOLD = fotsm.FOTSMManifold([10, 7], 9 / 16)
TS = 1e-3
X = np.array([0.5, -0.4])


def cubic(t: float, x: np.ndarray) -> float:
    return x[1] ** 3


def feng(**changes: object) -> FengFOTSMController:
    design = dict(f=cubic, b=2.0, T=5.0, k_d=2.0, k_T=0.5, eta=0.5, Ts=TS) | changes
    return FengFOTSMController(MANIFOLD, **design)  # type: ignore[arg-type]


def linear_smc(**changes: object) -> LinearSlidingModeController:
    design = dict(c=[2.0], K=3.0, q=5.0, f=cubic, b=2.0, Ts=TS) | changes
    return LinearSlidingModeController(**design)  # type: ignore[arg-type]


def ntsm(**changes: object) -> NonsingularTSMController:
    design = dict(beta=2.0, p=23, q=16, K=3.0, f=cubic, b=2.0, Ts=TS) | changes
    return NonsingularTSMController(**design)  # type: ignore[arg-type]


def super_twisting(**changes: object) -> SuperTwistingController:
    design = dict(c=[2.0], k1=2.5, k2=3.0, f=cubic, b=2.0, Ts=TS) | changes
    return SuperTwistingController(**design)  # type: ignore[arg-type]


def test_feng_two_samples_by_hand() -> None:
    controller = feng()
    terms = 10 * sig_power(0.5, 9 / 23) + 7 * sig_power(-0.4, 9 / 16)
    a, gain = math.exp(-5 * TS), (1 - math.exp(-5 * TS)) / 5
    u_n = gain * -3.0 * np.sign(terms)  # x_n' = 0 at the first sample, so s = terms
    assert controller.step(0.0, X) == pytest.approx((-((-0.4) ** 3) - terms + u_n) / 2.0, rel=1e-13)
    x1 = np.array([0.499, -0.41])
    terms1 = 10 * sig_power(0.499, 9 / 23) + 7 * sig_power(-0.41, 9 / 16)
    s1 = (-0.41 + 0.4) / TS + terms1
    u_n = a * u_n + gain * -3.0 * np.sign(s1)
    assert controller.step(TS, x1) == pytest.approx((-((-0.41) ** 3) - terms1 + u_n) / 2.0, rel=1e-13)
    assert controller.s == pytest.approx(s1, rel=1e-13) and controller.signal("u_n") == pytest.approx(u_n, rel=1e-13)
    assert controller.switching_gain == 3.0


def test_feng_with_T_0_is_the_papers_integrator_without_the_network() -> None:
    plant = builtin_plant("paper-2nd-order")
    integrator = feng(T=0.0, k_d=2.5, k_T=0.0, eta=0.5, b=1.0, Ts=1e-4)
    unlearning = fotsm.ModelBasedController(MANIFOLD, f=cubic, b=1.0, k_eta=3.0, gamma=1e300, Ts=1e-4)
    runs = [fotsm.simulate(fotsm.Experiment(plant, c, [1.0, 0.0], 2.0)) for c in (integrator, unlearning)]
    np.testing.assert_allclose(runs[0].u, runs[1].u, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize(("layer", "switch"), [(None, -1.0), (0.5, None)])
def test_linear_smc_one_sample_by_hand(layer: float | None, switch: float | None) -> None:
    s = -0.4 + 2 * 0.5
    switched = np.sign(s) if switch is not None else min(1.0, s / 0.5)
    expected = (-((-0.4) ** 3) - 2 * -0.4 - 5 * s - 3 * switched) / 2.0
    assert linear_smc(boundary_layer=layer).step(0.0, X) == pytest.approx(expected, rel=1e-13)


def test_ntsm_one_sample_by_hand() -> None:
    r = 23 / 16
    s = 0.5 + sig_power(-0.4, r) / 2.0
    expected = -(-(0.4**3) + 2.0 / r * sig_power(-0.4, 2 - r) + 3.0 * np.sign(s)) / 2.0
    controller = ntsm()
    assert controller.step(0.0, X) == pytest.approx(expected, rel=1e-13)
    assert controller.s == pytest.approx(s, rel=1e-13)


def test_super_twisting_two_samples_by_hand() -> None:
    controller = super_twisting()
    s = -0.4 + 2 * 0.5
    w = -TS * 3.0 * np.sign(s)
    assert controller.step(0.0, X) == pytest.approx((0.4**3 + 0.8 - 2.5 * math.sqrt(s) + w) / 2.0, rel=1e-13)
    w -= TS * 3.0 * np.sign(s)
    assert controller.step(TS, X) == pytest.approx((0.4**3 + 0.8 - 2.5 * math.sqrt(s) + w) / 2.0, rel=1e-13)
    assert levant_gains(2.0) == pytest.approx((1.5 * math.sqrt(2.0), 2.2))


def test_the_linear_full_order_laws_are_the_papers_laws_on_the_linear_manifold() -> None:
    paper = fotsm.paper_case(2).controller
    linear = with_linear_manifold(paper)
    assert type(linear) is type(paper) and linear.manifold.is_linear
    assert linear.manifold.beta.tolist() == paper.manifold.beta.tolist() and linear_manifold(MANIFOLD).is_linear
    built = build_controller("model-free-linear", builtin_plant("paper-2nd-order"), 1e-4, beta=[10, 7], k_eta=40, gamma=50, chi=5)
    np.testing.assert_array_equal(built.law_parts().params, linear.law_parts().params)


@pytest.mark.parametrize("make", [feng, linear_smc, ntsm, super_twisting])
def test_step_and_the_compiled_engine_run_the_same_law(make) -> None:  # type: ignore[no-untyped-def]
    plant = fotsm.ChainSystem(2, f=cubic, b=2.0)
    controller = make()
    result = fotsm.simulate(fotsm.Experiment(plant, controller, [1.0, 0.0], 0.2))
    assert result.engine == "compiled"
    controller.reset()
    x = np.array([1.0, 0.0])
    for k in range(result.t.size):
        u = controller.step(k * TS, x)
        assert u == pytest.approx(result.u[k], rel=1e-12, abs=1e-14)
        x = plant.integrate(k * TS, x, u, TS)


@pytest.mark.parametrize(
    ("make", "changes", "message"),
    [
        (feng, {"eta": 0.0}, "eta must be > 0; got 0"),
        (feng, {"k_d": -1.0}, "k_d must be >= 0; got -1"),
        (feng, {"k_T": float("nan")}, "k_T must be finite"),
        (feng, {"T": -5.0}, "T must be >= 0; got -5"),
        (feng, {"Ts": 0.0}, "Ts must be > 0"),
        (feng, {"derivative": 0.1}, "derivative must be BackwardDifference or FilteredDifference"),
        (feng, {"f": "x2^3"}, "f must be a number or a function"),
        (linear_smc, {"K": 0.0}, "K must be > 0; got 0"),
        (linear_smc, {"q": -1.0}, "q must be >= 0; got -1"),
        (linear_smc, {"boundary_layer": 0.0}, "boundary_layer must be > 0; got 0"),
        (linear_smc, {"c": [-2.0]}, r"c = \[-2.0\] is not Hurwitz"),
        (linear_smc, {"c": [[1.0, 2.0]]}, "c must be a flat sequence"),
        (ntsm, {"p": 2, "q": 1}, r"p/q must lie in \(1, 2\) for a nonsingular terminal sliding mode; got p/q = 2/1"),
        (ntsm, {"p": 1, "q": 3}, r"p/q must lie in \(1, 2\) for a nonsingular terminal sliding mode; got p/q = 1/3"),
        (ntsm, {"p": 1.5}, "p must be an integer >= 1; got 1.5"),
        (ntsm, {"q": 0}, "q must be an integer >= 1; got 0"),
        (ntsm, {"beta": -2.0}, "beta must be > 0; got -2"),
        (ntsm, {"K": "big"}, "K must be a real number; got 'big'"),
        (super_twisting, {"k1": 0.0}, "k1 must be > 0; got 0"),
        (super_twisting, {"k2": -3.0}, "k2 must be > 0; got -3"),
        (super_twisting, {"initial_w": float("inf")}, "initial_w must be finite"),
        (super_twisting, {"c": [1.0, -1.0]}, "is not Hurwitz"),
        (linear_smc, {"c": 5.0}, "c must be a flat sequence of numbers; got a scalar"),
        (feng, {"derivative": fotsm.LevantDifferentiator(10.0)}, "derivative must be BackwardDifference or FilteredDifference"),
        (feng, {"bogus": 1.0}, "FengFOTSMController: got an unexpected keyword argument 'bogus'; it takes manifold, f, b, T"),
    ],
)
def test_bad_design_parameters_are_refused(make, changes: dict, message: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ConfigurationError, match=message):
        make(**changes)


def test_feng_refuses_a_manifold_that_is_not_one() -> None:
    with pytest.raises(ConfigurationError, match="manifold must be a FOTSMManifold; got"):
        FengFOTSMController([10, 7], f=cubic, T=1, k_d=1, k_T=1, eta=1, Ts=TS)  # type: ignore[arg-type]
    regularised = fotsm.FOTSMManifold([10, 7], 9 / 16, regularization=0.01)
    with pytest.raises(ConfigurationError, match=r"this law runs the exact powers of Eq\. \(2\)"):
        FengFOTSMController(regularised, f=cubic, T=1, k_d=1, k_T=1, eta=1, Ts=TS)


@pytest.mark.parametrize(
    ("kind", "params", "error", "message"),
    [
        ("ntsm", {"beta": 2, "p": 23, "q": 16, "K": 3}, ConfigurationError, "is for second-order plants; the plant has 3 states"),
        (
            "model-based-linear",
            {"alpha": 0.5, "beta": [80, 66, 15], "k_eta": 3, "gamma": 50},
            ConfigurationError,
            "every alpha_i = 1",
        ),
        ("linear-smc", {"poles": [-2], "K": 3}, ConfigurationError, "needs 2 gains \\(or poles\\); got 1"),
        ("linear-smc", {"c": [10, 7], "poles": [-2, -5], "K": 3}, ConfigurationError, "exactly one of c or poles"),
        ("linear-smc-sat", {"poles": [-2, -5], "K": 3}, ConfigurationError, "needs boundary_layer"),
        ("super-twisting", {"poles": [-2, -5], "k1": 1, "k2": 1, "k3": 1}, ConfigurationError, "unknown parameter\\(s\\) k3"),
        (
            "feng-2014",
            {"alpha": 0.8, "beta": [1, 1, 1], "T": 5, "k_d": 2, "k_T": 0.5, "eta": 1},
            NotHurwitzError,
            "is not Hurwitz",
        ),
    ],
)
def test_the_registry_refuses_bad_parameters_by_name(kind: str, params: dict, error: type, message: str) -> None:
    with pytest.raises(error, match=message):
        build_controller(kind, builtin_plant("paper-3rd-order"), 1e-3, **params)


def test_every_baseline_is_registered_with_what_it_needs() -> None:
    assert REGISTRY["feng-2014"].needs == ("model f, b", "bound on |d'|", "bound on |d|")
    assert REGISTRY["linear-smc"].needs == REGISTRY["ntsm"].needs == ("model f, b", "bound on |d|")
    assert REGISTRY["super-twisting"].needs == ("model f, b", "bound on |d'|")
    assert REGISTRY["model-free-linear"].needs == () and REGISTRY["model-based-linear"].needs == ("model f, b",)


def test_b_zero_and_a_non_finite_model_are_named_with_the_law() -> None:
    with pytest.raises(SingularInputGainError, match="Feng, Han and Yu's law u = b\\^-1 \\(u_eq \\+ u_n\\) divides by b"):
        feng(b=0.0).step(0.0, X)
    with pytest.raises(SingularInputGainError, match="the super-twisting law divides by b"):
        super_twisting(b=lambda t, x: x[0] - 0.5).step(0.0, X)
    with pytest.raises(NonFiniteError, match=r"f\(t, x\) = nan"):
        ntsm(f=lambda t, x: np.sqrt(x[1])).step(0.0, X)
