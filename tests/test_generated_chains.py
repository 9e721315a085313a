"""The paper's plants from a generated module, cached on disk: the same floats as the closures."""

import numpy as np
from numba import njit

from fotsm.kernels.functions import scalar_function
from fotsm.kernels.rk4 import stage_table_size
from fotsm.systems import generated
from fotsm.systems.base import sample_integrator
from fotsm.systems.chain import chain_rhs, shared_chain_integrator
from fotsm.systems.paper import cubic_velocity, paper_second_order, paper_third_order
from fotsm.systems.sinusoidal import SinusoidallyDisturbedChain, sinusoid


@njit(cache=False)
def users_f(t, x):  # type: ignore[no-untyped-def]
    return x[1] ** 3


def test_the_paper_plants_come_from_generated_modules_that_move_as_the_closures_do() -> None:
    rng = np.random.default_rng(4)
    for plant in (paper_second_order(), paper_third_order()):
        n = plant.n_states
        closure_rhs = chain_rhs(plant.f, plant.b, sinusoid)
        closure_advance = sample_integrator(closure_rhs)
        assert plant.rhs is not closure_rhs and plant.rhs.py_func.__module__.startswith(generated.PREFIX)
        for _ in range(20):
            x, u, t = rng.normal(size=n), rng.normal(size=1), float(rng.uniform(0, 10))
            mine, theirs = np.empty(n), np.empty(n)
            plant.rhs(t, x, u, plant.params, mine)
            closure_rhs(t, x, u, plant.params, theirs)
            assert np.array_equal(mine, theirs)
            moved, expected = x.copy(), x.copy()
            plant.advance(t, moved, u, plant.params, 1e-3, 2, np.empty((5, n)))
            closure_advance(t, expected, u, plant.params, 1e-3, 2, np.empty((5, n)))
            assert np.array_equal(moved, expected)


def test_the_generated_block_integrator_is_the_closures_bit_for_bit() -> None:
    plant = paper_second_order()
    X, U = np.random.default_rng(5).normal(size=(6, 2)), np.random.default_rng(6).normal(size=(6, 1))
    running = np.array([1.0, 0.0, 1.0, 1.0, 1.0, 1.0])
    closure = shared_chain_integrator(plant.f, plant.b, sinusoid)
    results = []
    for integrator in (plant.shared_advance, closure):
        moved = X.copy()
        table = np.zeros(stage_table_size(2, 3))
        integrator(0.7, moved, U, plant.params[None, :], 0, 1e-2, 3, np.empty((5, 2)), table, running)
        results.append(moved)
    assert plant.shared_advance is not closure and np.array_equal(results[0], results[1])


def test_only_constants_and_fotsm_kernels_are_written_into_generated_code() -> None:
    assert generated.library_kernel_import("f", cubic_velocity) == "from fotsm.systems.paper import cubic_velocity as f"
    assert generated.library_kernel_import("f", users_f) is None  # the user's: its edits would not reach the cache
    assert generated.function_chain_source(scalar_function("f", users_f), scalar_function("b", 1.0), sinusoid) is None
    plant = SinusoidallyDisturbedChain(2, users_f, 2.0)  # the closures then
    assert not plant.rhs.py_func.__module__.startswith(generated.PREFIX) and plant.shared_advance is not None
    source = generated.function_chain_source(scalar_function("f", cubic_velocity), scalar_function("b", 2.5), sinusoid)
    assert source is not None and "return 2.5" in source


def test_a_generated_module_carries_the_source_hash_of_what_it_calls(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv(generated.CACHE_ENVIRONMENT, str(tmp_path))
    monkeypatch.setattr(generated, "_LOADED", {})
    paper_second_order()
    written = "".join(path.read_text() for path in (tmp_path / "expressions").glob(f"{generated.PREFIX}*.py"))
    for module in ("fotsm.kernels.rk4", "fotsm.systems.paper", "fotsm.systems.sinusoidal"):
        assert f"{module} {generated.source_stamp(module)}" in written
