"""The model-based controller on random orders, gains, exponents and initial states."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fotsm
from fotsm.errors import DivergenceError
from fotsm.metrics import convergence_time

TS = 1e-3


@st.composite
def designs(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    """n in 1..5, Hurwitz beta from real poles in [-4, -1], alpha inside the admissible range."""
    n = draw(st.integers(1, 5))
    poles = -np.array(draw(st.lists(st.floats(1.0, 4.0), min_size=n, max_size=n)))
    beta = fotsm.beta_from_poles(poles)
    admissible = fotsm.admissible_alpha_range(beta)
    lowest = max(admissible.lower + 0.05, 0.5)
    alpha = draw(st.floats(lowest, 0.98)) if lowest < 0.98 else 0.99
    x0 = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n)))
    return poles, beta, alpha, x0


def _model_based(beta: np.ndarray, alpha: float) -> fotsm.ModelBasedController:
    manifold = fotsm.FOTSMManifold(beta, alpha)
    return fotsm.ModelBasedController(manifold, f=lambda t, x: 0.5 * np.sin(x[0]), b=1.5, k_eta=1.0, gamma=50.0, Ts=TS)


PLANTS = {
    n: fotsm.ChainSystem(n, f=lambda t, x: 0.5 * np.sin(x[0]), d=lambda t, x: 0.1 * np.sin(2 * t), b=1.5) for n in range(1, 6)
}


@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(designs())
def test_model_based_converges_for_admissible_designs(design: tuple) -> None:
    poles, beta, alpha, x0 = design
    horizon = 25.0 / float(np.min(np.abs(poles))) + 5.0
    result = fotsm.simulate(fotsm.Experiment(PLANTS[beta.size], _model_based(beta, alpha), x0, horizon))
    assert convergence_time(result.t, result.x, 1e-2) < horizon - 1.0
    # The sampled sliding mode rests in a band that widens as the exponents shrink: 1.4e-3 at
    # Ts = 1e-3 for n = 3, alpha = 0.5, beta = [22.5, 25.125, 8.875] (found by hypothesis).
    assert np.max(np.abs(result.x[-100:])) < 5e-3


@pytest.mark.parametrize(("n", "alpha"), [(4, 0.6), (5, 0.7)])
def test_divergence_outside_the_range_is_reported(n: int, alpha: float) -> None:
    beta = fotsm.beta_from_poles(-np.arange(2.0, n + 2.0))
    with pytest.warns(fotsm.errors.AdmissibilityWarning):
        controller = _model_based(beta, alpha)
    x0 = np.zeros(n)
    x0[0] = 0.5
    with pytest.raises(DivergenceError, match=r"the state diverged: .* at t = [0-9.]+ s \(x = \[") as error:
        fotsm.simulate(fotsm.Experiment(PLANTS[n], controller, x0, 60.0))
    assert error.value.t > 1.0
