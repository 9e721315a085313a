"""The batch kernel generated as C for the experiment (`loop="c"`) against numba's batch kernel:
the same rows, bit for bit, exact and fast, with the loop models on, rows that stop early,
parameter rows of their own; a loop serves every batch of the same structure; the disk cache;
threads; what is refused."""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.catalog.controllers import build_controller
from fotsm.catalog.plants import builtin_plant
from fotsm.errors import ConfigurationError
from fotsm.kernels.status import Status
from fotsm.simulation import batch as batch_module
from fotsm.simulation import generated_loop
from fotsm.simulation.batch import STATUS, BatchRun
from kinds import KIND_EXAMPLES
from test_batch_blocks import X0S, real_loop

pytest.importorskip("cffi")

CASE2 = fotsm.paper_case(2, Ts=1e-3).replace(T=2.0)


def same_rows(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.array_equal(a.view(np.uint64), b.view(np.uint64)))


@pytest.mark.parametrize("exact", [True, False], ids=["exact", "fast"])
@pytest.mark.parametrize("loop", ["ideal", "real"])
def test_the_generated_loop_gives_numbas_rows_bit_for_bit(loop: str, exact: bool) -> None:
    experiment = real_loop(CASE2) if loop == "real" else CASE2
    numba_rows = BatchRun(experiment, exact=exact).execute(X0S)
    generated = BatchRun(experiment, exact=exact, loop="c")
    rows = generated.execute(X0S)
    assert 0 < np.sum(rows[:, STATUS] != Status.OK) < len(X0S)  # rows that stop early too
    assert same_rows(rows, numba_rows)
    assert generated.loop_note == "the batch loop runs as C generated for the experiment"


def test_swept_gains_and_plant_parameters_are_run_time_rows_of_one_loop() -> None:
    parts = CASE2.controller.law_parts()
    gain = parts.param_names.index("gain")
    law_rows = np.tile(parts.params, (len(X0S), 1))
    law_rows[:, gain] = np.linspace(20.0, 60.0, len(X0S))
    plant_rows = np.tile(CASE2.plant.params, (len(X0S), 1))
    plant_rows[:, 0] *= np.linspace(0.5, 2.0, len(X0S))
    generated = BatchRun(CASE2, loop="c")
    for rows in ((law_rows, plant_rows), (law_rows[::-1].copy(), plant_rows[::-1].copy())):
        expected = BatchRun(CASE2).execute(X0S, plant_params=rows[1], law_params=rows[0])
        assert same_rows(generated.execute(X0S, plant_params=rows[1], law_params=rows[0]), expected)
    assert generated.generated is not None and len(generated.generated.loops) == 1  # no batch compiled again
    baked = {index for _, index, _ in generated.generated.loops[0].baked}
    assert gain not in baked and len(baked) > 0  # the structure (order, nodes, ...) is fixed in the C


def test_a_batch_of_another_structure_gets_a_loop_of_its_own() -> None:
    other = CASE2.replace(sensor=fotsm.SensorModel(noise_std=1e-4, seed=3))
    generated = BatchRun(other, loop="c")
    ideal_sensor = np.zeros_like(generated.prepared.models[0])
    expected = BatchRun(other).execute(X0S[:4]), BatchRun(other).execute(X0S[:4], sensor_params=ideal_sensor)
    assert same_rows(generated.execute(X0S[:4]), expected[0])
    assert same_rows(generated.execute(X0S[:4], sensor_params=ideal_sensor), expected[1])
    assert generated.generated is not None and len(generated.generated.loops) == 2


@pytest.mark.parametrize("kind", [k for k, (plant, _) in KIND_EXAMPLES.items() if not plant.startswith("manipulator")])
def test_every_kind_on_its_plant_gives_numbas_rows(kind: str) -> None:
    plant_name, params = KIND_EXAMPLES[kind]
    plant = builtin_plant(plant_name)
    controller = build_controller(kind, plant, 1e-3, **params)
    experiment = fotsm.Experiment(plant, controller, np.full(plant.n_states, 0.5), T=0.5)
    x0s = np.random.default_rng(5).uniform(-1.0, 1.0, (5, plant.n_states))
    assert same_rows(BatchRun(experiment, loop="c").execute(x0s), BatchRun(experiment).execute(x0s))


def test_a_pendulum_written_in_an_experiment_file_gives_numbas_rows() -> None:
    plant = fotsm.ExpressionSystem(2, f="-9.81*sin(x1) - 0.1*x2", d="0.2*sin(3*t)", b="1")
    controller = build_controller("model-free", plant, 1e-3, **KIND_EXAMPLES["model-free"][1])
    experiment = fotsm.Experiment(plant, controller, np.array([1.0, 0.0]), T=1.0)
    x0s = np.random.default_rng(6).uniform(-2.0, 2.0, (9, 2))
    for exact in (True, False):
        expected = BatchRun(experiment, exact=exact).execute(x0s)
        assert same_rows(BatchRun(experiment, exact=exact, loop="c").execute(x0s), expected)


def test_a_warm_start_compiles_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("FOTSM_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(generated_loop, "_GENERATED", {})  # as in a new process
    run = BatchRun(CASE2, loop="c")
    run.execute(X0S[:2])
    assert run.generated is not None
    cold = run.generated.loops[0]
    assert cold.library.built and cold.library.path.parent == tmp_path
    monkeypatch.setattr(generated_loop, "_GENERATED", {})
    again = BatchRun(CASE2, loop="c")
    again.execute(X0S[:2])
    assert again.generated is not None
    warm = again.generated.loops[0]
    assert not warm.library.built and warm.timing.compile == 0.0 and warm.library.path == cold.library.path


def test_threads_run_generated_loopes_side_by_side() -> None:
    expected = BatchRun(CASE2).execute(X0S)
    results: list[np.ndarray] = []

    def work() -> None:
        results.append(BatchRun(CASE2, loop="c").execute(X0S))

    threads = [threading.Thread(target=work) for _ in range(3)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert len(results) == 3 and all(same_rows(rows, expected) for rows in results)


def test_without_a_compiler_auto_runs_numba_and_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(batch_module, "compiler_available", lambda: False)
    run = BatchRun(CASE2, loop="auto")
    assert run.generated is None and run.loop_note == "the batch loop runs on numba (no C compiler found)"
    assert same_rows(run.execute(X0S[:3]), BatchRun(CASE2).execute(X0S[:3]))
    with pytest.raises(ConfigurationError, match="loop='c' needs a C compiler"):
        BatchRun(CASE2, loop="c")


def test_a_loop_outside_the_subset_runs_numba_under_auto_and_is_refused_under_c() -> None:
    plant = builtin_plant("manipulator-2link")  # its rhs allocates the scratch of its mass matrix
    controller = build_controller("computed-torque-pd", plant, 1e-3, **KIND_EXAMPLES["computed-torque-pd"][1])
    arm = fotsm.Experiment(plant, controller, np.zeros(plant.n_states), T=0.05)
    auto = BatchRun(arm, loop="auto")
    rows = auto.execute(arm.x0)
    assert auto.loop_note.startswith("the batch loop runs on numba, not as generated C: ")
    assert same_rows(rows, BatchRun(arm).execute(arm.x0))
    with pytest.raises(ConfigurationError, match="the loop cannot be generated as C"):
        BatchRun(arm, loop="c").execute(arm.x0)


def test_a_loop_not_a_name_is_refused() -> None:
    with pytest.raises(ConfigurationError, match="loop"):
        BatchRun(CASE2, loop="gpu")


@pytest.mark.parametrize("loop", ["ideal", "real"])
def test_simulate_on_the_generated_loop_gives_the_same_result_bit_for_bit(loop: str) -> None:
    experiment = real_loop(CASE2) if loop == "real" else CASE2
    expected, result = fotsm.simulate(experiment), fotsm.simulate(experiment, loop="c")
    for name in ("t", "x", "inputs", "logs"):
        assert same_rows(getattr(result, name), getattr(expected, name)), name


def test_a_diverging_simulation_on_the_generated_loop_stops_as_numbas_does() -> None:
    experiment = CASE2.replace(x0=np.array([2.5, 2.5]))
    errors = []
    for loop in ("numba", "c"):
        with pytest.raises(fotsm.errors.FotsmError) as caught:
            fotsm.simulate(experiment, loop=loop)
        errors.append(caught.value)
    assert type(errors[0]) is type(errors[1]) and str(errors[0]) == str(errors[1])
    assert same_rows(errors[0].result.x, errors[1].result.x)  # type: ignore[attr-defined]
