"""Shared fixtures: the paper's experiments, built once per session."""

from __future__ import annotations

import os

import matplotlib
import pytest

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")

import fotsm


@pytest.fixture(scope="session")
def paper_results() -> dict[int, fotsm.SimulationResult]:
    """Each paper case simulated once, at the default Ts = 1e-4 over 10 s."""
    return {case: fotsm.simulate(fotsm.paper_case(case)) for case in (1, 2, 3, 4)}
