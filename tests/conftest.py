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


#: The marker of a test that reruns a documented command taking minutes, beyond CI's budget:
#: `@pytest.mark.slow_command("fotsm robustness --case 1")`. Skipped unless pytest is given
#: --run-slow-commands; the skip names the command, so `pytest -ra` lists what to run.
SLOW_COMMAND = "slow_command"


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--run-slow-commands",
        action="store_true",
        default=False,
        help="also run the tests marked slow_command: they rerun documented commands that take minutes",
    )


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", f"{SLOW_COMMAND}(command): reruns a documented command that takes minutes; skipped unless --run-slow-commands"
    )


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if config.getoption("--run-slow-commands"):
        return
    for item in items:
        marker = item.get_closest_marker(SLOW_COMMAND)
        if marker is not None:
            command = marker.args[0] if marker.args else item.name
            item.add_marker(pytest.mark.skip(reason=f"reruns `{command}` (minutes): pytest --run-slow-commands {item.nodeid}"))
