"""The paper's claims measured against the baselines, on the paper's plants at Ts = 1e-4."""

import numpy as np
import pytest

import fotsm
from fotsm.catalog.paper import INITIAL_STATES
from fotsm.controllers import with_linear_manifold
from fotsm.errors import ConfigurationError
from fotsm.metrics import convergence_time, total_variation_rate
from fotsm.studies.compare.design import comparison_plant, matched_design
from fotsm.studies.compare.disturbance_sweep import disturbance_sweep
from fotsm.studies.compare.run import run_contender
from fotsm.systems.sinusoidal import SinusoidallyDisturbedChain

TS = 1e-4


def run(case: int, label: str, plant_name: str = "paper") -> fotsm.metrics.RunMetrics | None:
    plant = comparison_plant(case, plant_name)
    contender = next(c for c in matched_design(case, plant).contenders if c.label == label)
    return run_contender(contender, plant, INITIAL_STATES[plant.n_states], TS, 10.0).metrics


def test_the_sinusoidal_plant_is_the_papers_plant() -> None:
    experiment = fotsm.paper_case(3)
    reference = fotsm.simulate(experiment, T=1.0)
    ours = fotsm.simulate(experiment.replace(plant=comparison_plant(3)), T=1.0)
    np.testing.assert_allclose(ours.x, reference.x, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("case", [1, 2, 3, 4])
def test_the_papers_controllers_chatter_at_least_10x_less_than_linear_smc_with_sgn(case: int, paper_results: dict) -> None:
    paper = paper_results[case]
    linear_smc = run(case, "linear-smc")
    assert linear_smc is not None
    assert linear_smc.total_variation_rate >= 10 * total_variation_rate(paper.t, paper.u)


@pytest.mark.parametrize(("case", "deadline"), [(1, 1.8), (3, 2.1)])
def test_feng_with_the_true_bounds_converges_within_the_papers_deadlines(case: int, deadline: float) -> None:
    metrics = run(case, "feng-2014")
    assert metrics is not None
    assert metrics.convergence_time(1e-3) < deadline and metrics.residual_band < 1e-5


@pytest.mark.parametrize("case", [1, 3])
def test_the_linear_full_order_manifold_converges_only_asymptotically(case: int, paper_results: dict) -> None:
    """Each decade of tolerance costs the linear manifold ln(10)/2 = 1.15 s (slowest pole -2);
    the terminal manifold's cost per decade falls towards 0."""
    experiment = fotsm.paper_case(case)
    linear = fotsm.simulate(experiment.replace(controller=with_linear_manifold(experiment.controller)))
    fotsm_times = np.diff(
        [convergence_time(paper_results[case].t, paper_results[case].x, tol) for tol in (1e-2, 1e-3, 1e-4, 1e-5)]
    )
    linear_times = np.diff([convergence_time(linear.t, linear.x, tol) for tol in (1e-2, 1e-3, 1e-4)])
    assert np.all((0.9 < linear_times) & (linear_times < 1.4))
    assert np.all(fotsm_times < 0.3) and fotsm_times[-1] < 0.1 and np.all(np.diff(fotsm_times) < 0)


def test_the_model_free_law_needs_no_model_where_the_wrong_model_fails_the_others() -> None:
    model_free = run(2, "model-free (paper)", "mismatch-2nd-order")
    model_based = run(2, "model-based (paper)", "mismatch-2nd-order")
    feng_small_gain = run(1, "feng-2014", "mismatch-2nd-order")
    feng_same_gain = run(2, "feng-2014", "mismatch-2nd-order")
    assert model_free is not None and model_free.convergence_time(1e-3) < 2.0
    assert model_based is not None and model_based.residual_band > 0.1
    assert feng_small_gain is not None and feng_small_gain.residual_band > 0.1
    assert feng_same_gain is not None and feng_same_gain.convergence_time(1e-3) > model_free.convergence_time(1e-3) + 0.5


def test_the_sweep_shows_the_model_based_law_needs_k_eta_above_sup_d_rate() -> None:
    sweep = disturbance_sweep(1, amplitudes=(0.1, 3.0), frequencies=(20.0,), Ts=1e-3, T=6.0)
    rows = {row.contender.label: row for row in sweep.rows}
    nominal, strong = rows["model-based (paper)"].points  # A omega = 2 < k + eta = 3, then 60
    assert nominal.converged and nominal.admitted and nominal.residual_band < 1e-4
    assert not strong.converged and not strong.admitted and strong.residual_band > 10 * sweep.tol
    assert all(abs(p.network_share) < 0.01 for p in rows["model-based (paper)"].points)
    record = sweep.as_json()["controllers"][0]
    assert set(record) == {"name", "needs", "theory_bound", "points"} and len(record["points"]) == 2


def test_a_disturbed_chain_states_its_bounds() -> None:
    plant = SinusoidallyDisturbedChain(2, amplitude=0.5, frequency=4.0).with_disturbance(0.2, 30.0)
    assert (plant.disturbance_bound, plant.disturbance_rate_bound) == (0.2, pytest.approx(6.0))
    assert plant.params.tolist() == [0.2, 30.0]
    t = np.linspace(0, 1, 5)
    np.testing.assert_allclose(plant.disturbance_rate(t), 6.0 * np.cos(30.0 * t))
    with pytest.raises(ConfigurationError, match="amplitude must be >= 0; got -1"):
        plant.with_disturbance(-1.0, 30.0)
