"""numba's private `_nrt=False` behind one switch, and the check of numba's version at import."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.errors import FotsmWarning
from fotsm.kernels.jit import (
    JIT_OPTIONS,
    NRT_VARIABLE,
    TESTED_NUMBA,
    numba_version_problem,
    reference_counting,
)

SOURCE = Path(__file__).resolve().parents[1] / "src"


def test_kernels_run_without_reference_counting_by_default() -> None:
    assert os.environ.get(NRT_VARIABLE) in (None, "", "0")
    assert JIT_OPTIONS["_nrt"] is False and JIT_OPTIONS["cache"] is True


@pytest.mark.parametrize(("value", "on"), [(None, False), ("", False), ("0", False), (" 1 ", True), ("1", True)])
def test_the_switch_reads_0_or_1(value: str | None, on: bool) -> None:
    assert reference_counting(value) is on


def test_another_value_is_named_and_leaves_reference_counting_off() -> None:
    with pytest.warns(FotsmWarning, match="FOTSM_NUMBA_NRT must be 0 or 1; got 'yes'"):
        assert reference_counting("yes") is False


def test_the_tested_numba_versions_pass_and_others_say_what_to_do() -> None:
    (low_major, low_minor), (high_major, high_minor) = TESTED_NUMBA
    assert numba_version_problem(f"{low_major}.{low_minor}.0") is None
    assert numba_version_problem(f"{high_major}.{high_minor}.3rc1") is None
    newer = numba_version_problem(f"{high_major}.{high_minor + 1}.0")
    assert newer is not None and "untested" in newer and f"{NRT_VARIABLE}=1" in newer and "\n" not in newer
    assert numba_version_problem("0.50.1") is not None


def test_reference_counting_on_gives_the_same_control() -> None:
    """A law compiled with FOTSM_NUMBA_NRT=1 (in a fresh process: options are read at import)
    computes the very same u as the default build."""
    script = (
        "import json, fotsm; from fotsm.kernels.jit import JIT_OPTIONS; c = fotsm.paper_case(2).controller;"
        "print(json.dumps([JIT_OPTIONS, [c.step(0.001 * k, [1.0 - 0.01 * k, 0.0]) for k in range(5)]]))"
    )
    environment = {**os.environ, NRT_VARIABLE: "1", "PYTHONPATH": str(SOURCE)}
    done = subprocess.run([sys.executable, "-c", script], env=environment, capture_output=True, text=True, check=True)
    options, controls = json.loads(done.stdout)
    assert "_nrt" not in options and options["cache"] is False
    controller = fotsm.paper_case(2).controller
    np.testing.assert_array_equal(controls, [controller.step(0.001 * k, [1.0 - 0.01 * k, 0.0]) for k in range(5)])


def test_a_slow_compile_is_announced_once_and_a_quick_one_or_a_cache_load_not_at_all() -> None:
    import numba

    from fotsm.kernels.jit import compile_notice

    told: list[str] = []

    def plus_one(x):  # type: ignore[no-untyped-def]
        return x + 1

    with compile_notice(told.append, delay=0.0):
        numba.njit(plus_one)(1)
        numba.njit(plus_one)(2.0)  # another compile, but the notice was given
    assert told == ["test_a_slow_compile_is_announced_once_and_a_quick_one_or_a_cache_load_not_at_all.<locals>.plus_one"]
    with compile_notice(told.append, delay=30.0):
        numba.njit(plus_one)(3)  # quicker than the delay
        fotsm.simulate(fotsm.paper_case(2), T=0.01)  # the library's kernels: loaded from numba's cache
    assert len(told) == 1
