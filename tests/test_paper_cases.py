"""The paper's four cases at Ts = 1e-4: convergence as reported, u continuous and bounded."""

import numpy as np
import pytest

import fotsm
from fotsm.errors import ConfigurationError
from fotsm.metrics import convergence_time, max_jump, residual_band


def test_case_1_reaches_the_origin_before_1_8_s(paper_results: dict) -> None:
    result = paper_results[1]
    assert 1.3 < convergence_time(result.t, result.x, 1e-3) < 1.8


def test_case_3_reaches_the_origin_before_2_1_s(paper_results: dict) -> None:
    result = paper_results[3]
    assert 1.8 < convergence_time(result.t, result.x, 1e-3) < 2.1


@pytest.mark.parametrize("case", [2, 4])
def test_model_free_cases_converge_in_finite_time(case: int, paper_results: dict) -> None:
    result = paper_results[case]
    assert convergence_time(result.t, result.x, 1e-3) < 2.5
    assert residual_band(result.t, result.x) < 3e-4


@pytest.mark.parametrize("case", [1, 2, 3, 4])
def test_u_is_continuous(case: int, paper_results: dict) -> None:
    u = paper_results[case].u
    assert max_jump(u) < 0.05 * np.max(np.abs(u))


# The u axes of the paper's Figures 6, 8, 10 and 12, and the range measured here. Where the
# measured u leaves the figure's axis it is by a margin that the report states: in Case 1
# u(0) = u1(0) = -10 follows from Eq. (7) with u2(0) = 0, below the axis end at -8.
U_RANGES = {1: (-10.0, 6.0), 2: (-8.0, 6.0), 3: (-14.0, 6.0), 4: (-9.0, 12.0)}


@pytest.mark.parametrize("case", [1, 2, 3, 4])
def test_u_stays_within_the_ranges_of_the_papers_figures(case: int, paper_results: dict) -> None:
    low, high = U_RANGES[case]
    u = paper_results[case].u
    assert low - 1e-3 <= np.min(u) and np.max(u) <= high


def test_model_based_u_starts_at_u1() -> None:
    assert fotsm.simulate(fotsm.paper_case(3), T=0.01).u[0] == pytest.approx(-13.8, abs=1e-3)
    assert fotsm.simulate(fotsm.paper_case(1), T=0.01).u[0] == pytest.approx(-10.0, abs=1e-3)


def test_paper_case_numbers_are_checked() -> None:
    with pytest.raises(ConfigurationError, match="case must be one of 1, 2, 3, 4"):
        fotsm.paper_case(5)


def test_the_paper_parameters_are_used() -> None:
    case4 = fotsm.paper_case(4)
    assert case4.controller.manifold.beta.tolist() == [80, 66, 15]
    assert [str(a) for a in case4.controller.manifold.exponents] == ["4/7", "2/3", "4/5"]
    assert case4.x0.tolist() == [1.0, -1.0, 0.0] and case4.T == 10.0 and case4.Ts == 1e-4


def test_the_network_contributes_nothing_measurable_in_case_1(paper_results: dict) -> None:
    """Freezing W (gamma = 1e12) leaves the convergence time of Case 1 unchanged."""
    experiment = fotsm.paper_case(1)
    frozen = fotsm.simulate(experiment.replace(controller=experiment.controller.replace(gamma=1e12)))
    learned = paper_results[1]
    assert np.max(np.abs(learned.network_output)) < 1e-3
    assert abs(convergence_time(frozen.t, frozen.x, 1e-3) - convergence_time(learned.t, learned.x, 1e-3)) < 1e-3
