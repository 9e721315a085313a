"""The one closed loop (`fotsm.simulation.loop`) and its compiled entries: the engine's
`closed_loop`, the batch's `batch_loop` and python-control's `controller_sample` are called at
their compiled entry point, without numba's dispatch (`fotsm.kernels.jit.compiled`), so the
arguments the library builds must have the signature's types exactly (an array of another
dtype or layout would be read as if it had them): checked here for every group, with the loop
models off and on. And the loop has one definition: the entries and the python-control system
run it, the batch's rows are the engine's trajectories."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from numba import typeof, types

import fotsm
from fotsm.interop import control as interop
from fotsm.kernels.jit import is_compiled
from fotsm.metrics import summarize
from fotsm.simulation import batch as batch_module
from fotsm.simulation.batch import BatchRun, batch_loop
from fotsm.simulation.engine import PreparedRun, closed_loop
from fotsm.simulation.loop import controller_sample


def fits(value: Any, expected: Any, where: str = "argument") -> list[str]:
    """Where `value` does not have the numba type `expected` (a function type: a compiled
    function; a tuple: each item)."""
    if isinstance(expected, types.BaseTuple):
        if not isinstance(value, tuple) or len(value) != len(expected.types):
            return [f"{where}: a tuple of {len(expected.types)} expected, got {type(value).__name__}"]
        return [problem for i, item in enumerate(expected.types) for problem in fits(value[i], item, f"{where}[{i}]")]
    if isinstance(expected, types.FunctionType):
        return [] if is_compiled(value) else [f"{where}: a compiled function expected, got {value!r}"]
    found = typeof(value)
    return [] if found == expected else [f"{where}: {expected} expected, got {found}"]


def signature_problems(entry: Any, arguments: tuple[Any, ...]) -> list[str]:
    expected = entry.signature.args
    assert len(arguments) == len(expected)
    return [
        problem for i, (value, kind) in enumerate(zip(arguments, expected, strict=True)) for problem in fits(value, kind, f"#{i}")
    ]


def real_loop(run: fotsm.Experiment) -> fotsm.Experiment:
    n, m = run.plant.n_states, run.plant.n_inputs
    return run.replace(
        sensor=fotsm.SensorModel(noise_std=[1e-3] * n, resolution=[1e-3] * n, delay=2),
        actuator=fotsm.ActuatorModel(u_max=[30.0] * m, rate_limit=[1e4] * m, computation_delay=True),
    )


RUNS = {
    "case2": fotsm.paper_case(2).replace(T=0.02),
    "case1-real-loop": real_loop(fotsm.paper_case(1).replace(T=0.02)),
    "arm-real-loop": real_loop(fotsm.load_experiment("examples/manipulator_2link.toml")[1].replace(T=0.02)),
}


@pytest.mark.parametrize("name", list(RUNS))
def test_the_engines_arguments_have_the_signatures_types(name: str) -> None:
    prepared = PreparedRun(RUNS[name])
    groups = (prepared.plant, prepared.controller, prepared.models, prepared.clock, prepared.scratch.group, prepared.outputs)
    assert signature_problems(closed_loop, groups) == []


@pytest.mark.parametrize("name", list(RUNS))
def test_the_batchs_arguments_have_the_signatures_types(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    run = RUNS[name]
    seen: list[tuple[Any, ...]] = []
    batch = BatchRun(run, block=2)
    monkeypatch.setattr(batch, "loop", lambda *groups: seen.append(groups))
    batch.execute(np.tile(run.x0, (3, 1)))
    assert signature_problems(batch_loop, seen[0]) == []
    assert batch_module.batch_loop is batch_loop


def test_python_controls_sample_has_the_signatures_types(monkeypatch: pytest.MonkeyPatch) -> None:
    run = RUNS["case1-real-loop"]
    seen: list[tuple[Any, ...]] = []

    def recording(*arguments: Any) -> int:
        seen.append(arguments)
        return int(controller_sample(*arguments))

    monkeypatch.setattr(interop, "controller_sample", recording)
    system = interop.sampled_loop_system(run.plant, run.controller, sensor=run.sensor, actuator=run.actuator)
    system.updfcn(0.0, np.zeros(system.nstates) + 0.1, np.zeros(system.ninputs), {})
    assert signature_problems(controller_sample, seen[0]) == []


@pytest.mark.parametrize("name", list(RUNS))
def test_a_batch_row_is_the_engines_trajectory(name: str) -> None:
    run = RUNS[name]
    result = fotsm.simulate(run)
    row = BatchRun(run, tolerance=1e-2).execute(run.x0, trajectories=np.array([0]))[0]
    metrics = summarize(result, tols=(1e-2,))
    assert row[batch_module.CHATTERING] == metrics.total_variation_rate
    assert row[batch_module.MAX_U] == metrics.max_abs_u
    assert row[batch_module.BAND] == metrics.residual_band
