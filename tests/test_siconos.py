"""fotsm's implicit linear SMC against Siconos's `LinearSMC` (and both explicit laws), on a
double integrator with a matched disturbance: the same plant, gains and sample period
(`fotsm.studies.siconos.check`, whose docstring derives the tolerances)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from fotsm.studies.siconos.check import (
    Setup,
    compare_with_siconos,
    fotsm_implicit_law,
    law_difference_bound,
    render_siconos,
    siconos_available,
    siconos_implicit_law,
)
from quoted import assert_cells_match

REASON = siconos_available()
pytestmark = pytest.mark.skipif(REASON is not None, reason=f"Siconos is not available: {REASON}")

SETUP = Setup()
DOCS = Path(__file__).resolve().parents[1] / "docs"


@pytest.fixture(scope="module")
def runs() -> dict[float, dict]:
    """Both tools at Ts and Ts / 2."""
    return {Ts: compare_with_siconos(dataclasses.replace(SETUP, Ts=Ts)) for Ts in (SETUP.Ts, SETUP.Ts / 2)}


def test_siconos_implicit_law_is_the_derived_closed_form(runs: dict[float, dict]) -> None:
    """Siconos's u_k on its own samples is -c x2/(1 + eps) - proj_[-K,K](s/(Ts(1 + eps))), eps = c Ts/2
    (its theta = 1/2 equivalent control and zero-order-hold prediction), to its relay solver's precision."""
    for Ts, agreement in runs.items():
        run = agreement["implicit"].siconos
        setup = dataclasses.replace(SETUP, Ts=Ts)
        assert np.max(np.abs(siconos_implicit_law(setup, run.x1, run.x2) - run.u)) <= 1e-9 * SETUP.K


def test_fotsm_law_on_siconos_states_is_within_the_first_order_bound(runs: dict[float, dict]) -> None:
    """On the same states the two implicit laws differ by at most eps/(1 + eps) (c|x2| + min(|s|/Ts, K)),
    and that bound is reached at some sample (it is the whole difference, not a loose allowance)."""
    run = runs[SETUP.Ts]["implicit"].siconos
    difference = np.abs(fotsm_implicit_law(SETUP, run.t, run.x1, run.x2) - run.u)
    bound = law_difference_bound(SETUP, run.x2, run.s)
    assert np.all(difference <= bound + 1e-12)
    assert np.max(difference / np.maximum(bound, 1e-300)) >= 0.99


def test_the_closed_loops_agree_per_sample_to_first_order_in_ts(runs: dict[float, dict]) -> None:
    """s and u per sample: |s_fotsm - s_siconos| <= eps/(1 + eps) c max|x2| T (the reaching phase integrates
    the law difference; the sliding phase is deadbeat in both), both reach |s| <= Ts K at the same sample,
    and halving Ts halves the differences of s and of u once sliding."""
    s_differences, u_differences = [], []
    for Ts, agreement in runs.items():
        implicit = agreement["implicit"]
        setup = dataclasses.replace(SETUP, Ts=Ts)
        epsilon = setup.c * Ts / 2
        bound = epsilon / (1 + epsilon) * setup.c * np.max(np.abs(implicit.siconos.x2)) * setup.T
        assert implicit.max_s_difference <= bound
        layer = Ts * setup.K
        reached = implicit.fotsm.reaching_sample(layer)
        assert reached is not None and abs(reached - (implicit.siconos.reaching_sample(layer) or -10)) <= 1
        sliding = slice(reached + 2, None)
        s_differences.append(implicit.max_s_difference)
        u_differences.append(np.max(np.abs(implicit.fotsm.u[sliding] - implicit.siconos.u[sliding])))
        assert np.max(np.abs(implicit.fotsm.s[sliding])) <= 1.05 * Ts * sum(abs(v) for v in setup.disturbance[:2])
    for differences in (s_differences, u_differences):
        assert 1.5 <= differences[0] / differences[1] <= 2.5


def test_implicit_u_barely_changes_sign_and_explicit_u_chatters_in_both_tools(runs: dict[float, dict]) -> None:
    for agreement in runs.values():
        implicit, explicit = agreement["implicit"], agreement["explicit"]
        assert implicit.fotsm.sign_flips == implicit.siconos.sign_flips <= 2
        assert min(explicit.fotsm.sign_flips, explicit.siconos.sign_flips) >= 50
        assert abs(explicit.fotsm.sign_flips - explicit.siconos.sign_flips) <= 0.1 * explicit.siconos.sign_flips


def test_the_digital_sliding_mode_page_quotes_the_command(runs: dict[float, dict]) -> None:
    """docs/digital-sliding-mode.md's table is what `fotsm discretization --case siconos` prints."""
    printed = render_siconos(runs[SETUP.Ts]).splitlines()
    header = next(i for i, line in enumerate(printed) if line.startswith("| discretization |"))
    lines = (DOCS / "digital-sliding-mode.md").read_text(encoding="utf-8").splitlines()
    start = lines.index(printed[header])
    for quoted, measured in zip(lines[start : start + 4], printed[header : header + 4], strict=True):
        assert_cells_match(quoted, measured, "docs/digital-sliding-mode.md, the Siconos table")
