"""A run too large to hold is refused before anything is allocated, with what fits instead."""

import os
import re

import pytest

import fotsm
from fotsm.errors import ConfigurationError
from fotsm.simulation.memory import check_result_fits, physical_memory, result_bytes


def test_a_run_too_large_to_hold_is_refused_in_one_line() -> None:
    with pytest.raises(ConfigurationError) as refused:
        fotsm.simulate(fotsm.paper_case(2), Ts=1e-9, T=1e6)
    message = str(refused.value)
    assert "\n" not in message and message.startswith("a run of T = 1e+06 s at Ts = 1e-09 s stores 1e+15 samples of 7 values")
    assert message.endswith("or a sweep (fotsm sweep), which stores no trajectory")


def test_the_estimate_is_what_a_run_allocates() -> None:
    experiment = fotsm.paper_case(1).replace(T=0.05)
    result = fotsm.simulate(experiment)
    assert result_bytes(experiment) == sum(a.nbytes for a in (result.t, result.x, result.inputs, result.logs))


def test_the_suggested_sample_period_and_horizon_fit() -> None:
    experiment = fotsm.paper_case(2)  # 100001 samples of 7 values: 5.6 MB
    memory = 4_000_000  # a result may take 1 MB
    with pytest.raises(ConfigurationError, match="more than the 977 KiB a result may take") as refused:
        check_result_fits(experiment, memory)
    found = re.search(r"a larger Ts \(>= (\S+) s\), a shorter T \(<= (\S+) s\)", str(refused.value))
    assert found is not None
    Ts, T = float(found.group(1)), float(found.group(2))
    assert Ts > experiment.Ts and T < experiment.T
    check_result_fits(experiment.replace(controller=experiment.controller.with_sample_period(Ts)), memory)
    check_result_fits(experiment.replace(T=T), memory)


@pytest.mark.skipif(not hasattr(os, "sysconf"), reason="the physical memory comes from os.sysconf")
def test_the_physical_memory_is_known_here() -> None:
    memory = physical_memory()
    assert memory is not None and memory > 2**28
