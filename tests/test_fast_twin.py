"""The fast flavour of the compiled laws (`fotsm.kernels.flavour`): its two primitives agree with
the exact kernels within stated bounds, and every kind's twin gives the exact law's control
from the same inputs, without disturbing the exact law."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import fotsm
from fotsm.catalog.controllers import build_controller
from fotsm.catalog.plants import builtin_plant
from fotsm.controllers.base import LawParts
from fotsm.kernels.flavour import FAST_SUFFIX, fast_twin
from fotsm.kernels.jit import F8, LAW_SIGNATURE, LAW_TYPE, MATRIX, VECTOR, compiled
from fotsm.kernels.power import sig_power, sig_power_fast
from fotsm.kernels.status import NONFINITE_INPUT
from fotsm.networks.rbf import RBFNetwork, gaussian_features, gaussian_features_fast
from kinds import KIND_EXAMPLES

EPS = float(np.finfo(np.float64).eps)
TINY = float(np.finfo(np.float64).tiny)
SOURCE = Path(__file__).resolve().parents[1] / "src"
#: The relative difference of u (and of the logged signals) between a twin and its law from the
#: same state and inputs, per sample: measured up to 2e-14 over every kind's run below.
CONTROL_RTOL = 1e-12
#: The number of samples of the closed-loop run that feeds both laws.
SAMPLES = 300


def test_sig_power_fast_is_within_its_bound() -> None:
    """Normal results within (|a ln|v|| + 2) eps of pow (measured: 0.9 of it), over v from
    1e-300 to 1e300 of both signs."""
    rng = np.random.default_rng(3)
    values = np.concatenate([rng.normal(0.0, 1.0, 2000), rng.choice([-1.0, 1.0], 2000) * 10.0 ** rng.uniform(-300, 300, 2000)])
    for a in (9 / 23, 9 / 16, 16 / 23, 0.5, 0.8, 1.5):
        for v in values:
            exact, fast = sig_power(v, a), sig_power_fast(v, a)
            if TINY <= abs(exact) < np.inf:
                assert abs(fast - exact) <= (abs(a * np.log(abs(v))) + 2.0) * EPS * abs(exact)


SPECIAL_VALUES = [0.0, -0.0, np.nan, np.inf, -np.inf]


@pytest.mark.parametrize(("v", "a"), [(v, a) for v in SPECIAL_VALUES for a in (9 / 16, 0.5, 1.5)] + [(3.5, 1.0), (-2.0, 1.0)])
def test_sig_power_fast_special_values_are_the_exact_ones(v: float, a: float) -> None:
    """v = 0, NaN, +-inf, and a = 1: the exact kernel's value, sign of zero included."""
    exact, fast = sig_power(v, a), sig_power_fast(v, a)
    assert np.array_equal([fast], [exact], equal_nan=True) and np.signbit(fast) == np.signbit(exact)


def features(kernel: Any, y: np.ndarray, network: RBFNetwork) -> np.ndarray:
    phi = np.empty(network.n_nodes)
    kernel(y, *network.packed(), phi)
    return phi


@pytest.mark.parametrize("nodes", [2, 3, 5, 9, 25])
@pytest.mark.parametrize("dim", [1, 3, 5])
def test_gaussian_features_fast_on_a_line(nodes: int, dim: int) -> None:
    """On evenly spaced layouts, for y near and far (up to 300 times the range away): a normal
    feature within 2 l (E + 1) eps of the exact one, E = max_i k|y - nu_i|^2 the largest
    exponent (measured: 1.2 l (E + 1) eps); a subnormal or zero one within the smallest normal
    float; never NaN."""
    rng = np.random.default_rng(nodes * 10 + dim)
    for bounds in [(-1.0, 1.0), (-3.0, 7.0), (-100.0, 3.0)]:
        network = RBFNetwork.evenly_spaced(dim, nodes, bounds)
        k = network.packed()[1][0]
        for _ in range(300):
            y = rng.normal(0.0, 1.0, dim) * (bounds[1] - bounds[0]) * 10.0 ** rng.uniform(-1.0, 2.5)
            exact, fast = features(gaussian_features, y, network), features(gaussian_features_fast, y, network)
            exponent = float(np.max(k * np.sum((y - network.centres) ** 2, axis=1)))
            normal = exact >= TINY
            bound = 2.0 * nodes * (exponent + 1.0) * EPS * exact
            assert np.all(np.abs(fast - exact)[normal] <= bound[normal])
            assert np.all(np.abs(fast - exact)[~normal] <= TINY)
            assert not np.any(np.isnan(fast))


@pytest.mark.parametrize(
    "network",
    [
        RBFNetwork([[0.0, 0.0], [1.0, 0.0], [2.0, 0.1], [3.0, 0.0]], 0.8),  # off the line
        RBFNetwork([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]], [0.8, 0.8, 0.9, 0.8]),  # unequal widths
        RBFNetwork([[0.0, 0.0], [1.0, 1.0], [3.0, 3.0], [4.0, 4.0]], 0.8),  # on a line, not evenly
        RBFNetwork([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]], 0.01),  # on a line, q^2 underflows
        RBFNetwork.evenly_spaced(2, 3),  # 3 nodes: no exponential to save
        RBFNetwork([[0.5, -0.5]], 0.8),  # one node
    ],
)
def test_gaussian_features_fast_elsewhere_is_the_exact_kernel(network: RBFNetwork) -> None:
    """Bit for bit, at y spread widely and at y near the first centre (where phi_0 is normal)."""
    rng = np.random.default_rng(5)
    for _ in range(200):
        for y in (rng.normal(0.0, 3.0, 2), network.centres[0] + rng.normal(0.0, 0.01, 2)):
            assert np.array_equal(features(gaussian_features_fast, y, network), features(gaussian_features, y, network))


def test_gaussian_features_fast_falls_back_where_the_recursion_underflows() -> None:
    """y far beyond the last centre: phi_0 underflows while the last features do not."""
    network = RBFNetwork.evenly_spaced(3, 9, (-1.0, 1.0), width=0.05)
    y = np.full(3, 1.02)
    exact = features(gaussian_features, y, network)
    assert exact[0] == 0.0 and exact[-1] > 0.5
    assert np.array_equal(features(gaussian_features_fast, y, network), exact)


def kind_parts(kind: str) -> tuple[Any, LawParts, np.ndarray, np.ndarray]:
    """The plant, law parts, sample times and law inputs z of a short closed-loop run of `kind`."""
    plant_name, params = KIND_EXAMPLES[kind]
    plant = builtin_plant(plant_name)
    controller = build_controller(kind, plant, 1e-3, **params)
    run = fotsm.simulate(fotsm.Experiment(plant, controller, np.linspace(0.2, 0.5, plant.n_states), T=(SAMPLES - 1) * 1e-3))
    parts = controller.law_parts()
    zs = np.empty((run.t.size, parts.z_size))
    for k, (t, x) in enumerate(zip(run.t, run.x, strict=True)):
        if parts.prepare is None:
            zs[k] = x
        else:
            parts.prepare(t, np.ascontiguousarray(x), parts.prepare_params, zs[k])
    return plant, parts, run.t, zs


def one_sample(
    law: Any, parts: LawParts, t: float, z: np.ndarray, state: np.ndarray
) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """(status, u, log, next state) of one call of `law` on a copy of `state`."""
    after, work = state.copy(), np.zeros(parts.work_size)
    u, log = np.zeros(parts.n_inputs), np.zeros(len(parts.log_names))
    status = law(t, z, parts.params, after, work, u, log)
    return status, u, log, after


def exact_run(parts: LawParts, times: np.ndarray, zs: np.ndarray) -> np.ndarray:
    """The exact law's u along the run."""
    state, controls = parts.initial_state.copy(), np.empty((times.size, parts.n_inputs))
    for k in range(times.size):
        _, controls[k], _, state = one_sample(parts.law, parts, times[k], zs[k], state)
    return controls


def close(fast: list[np.ndarray], exact: list[np.ndarray]) -> bool:
    """Whether each signal of `fast` is within CONTROL_RTOL of the largest |value| the same
    signal of `exact` takes along the run."""
    difference, size = np.abs(np.array(fast) - np.array(exact)), np.max(np.abs(np.array(exact)), axis=0)
    return bool(np.all(difference <= CONTROL_RTOL * size))


@pytest.mark.parametrize("kind", sorted(KIND_EXAMPLES))
def test_every_twin_gives_the_laws_control_from_the_same_inputs(kind: str) -> None:
    """At every sample of a closed-loop run, from the exact law's state and the same z: the same
    status, and u, the logs and the next state within CONTROL_RTOL of their size along the run."""
    _, parts, times, zs = kind_parts(kind)
    twin = fast_twin(parts.law)
    twin.compile(LAW_SIGNATURE)
    state = parts.initial_state.copy()
    exact: list[tuple[np.ndarray, ...]] = []
    fast: list[tuple[np.ndarray, ...]] = []
    for k in range(times.size):
        status, *outputs = one_sample(parts.law, parts, times[k], zs[k], state)
        fast_status, *fast_outputs = one_sample(twin, parts, times[k], zs[k], state)
        assert fast_status == status == 0
        exact.append(tuple(outputs))
        fast.append(tuple(fast_outputs))
        state = outputs[2]
    for signal in range(3):  # u, the logs, the next state
        assert close([sample[signal] for sample in fast], [sample[signal] for sample in exact])


@pytest.mark.parametrize("kind", sorted(KIND_EXAMPLES))
def test_a_twin_is_named_apart_and_is_the_law_when_nothing_is_fast(kind: str) -> None:
    law = build_controller(kind, builtin_plant(KIND_EXAMPLES[kind][0]), 1e-3, **KIND_EXAMPLES[kind][1]).law_parts().law
    twin = fast_twin(law)
    assert fast_twin(law) is twin
    if kind in ("linear-smc", "linear-smc-sat", "joint-linear-smc", "computed-torque-pd"):
        assert twin is law  # they call neither sig^a nor the features
    else:
        assert twin is not law and twin.py_func.__code__ is law.py_func.__code__
        assert twin.py_func.__qualname__ == law.py_func.__qualname__ + FAST_SUFFIX


def test_a_function_numba_did_not_compile_is_its_own_twin() -> None:
    def law(t, z, params, state, work, u, log):  # type: ignore[no-untyped-def]
        return sig_power(z[0], 0.5)

    assert fast_twin(law) is law


@pytest.mark.parametrize("kind", sorted(KIND_EXAMPLES))
def test_a_nan_input_gives_the_twin_the_laws_status(kind: str) -> None:
    _, parts, times, zs = kind_parts(kind)
    z = zs[10].copy()
    z[0] = np.nan
    status = one_sample(parts.law, parts, times[10], z, parts.initial_state)[0]
    assert status == NONFINITE_INPUT
    assert one_sample(fast_twin(parts.law), parts, times[10], z, parts.initial_state)[0] == status


def test_the_exact_law_is_bit_identical_after_its_twins_ran() -> None:
    _, parts, times, zs = kind_parts("model-free")
    before = exact_run(parts, times, zs)
    twin = fast_twin(parts.law)
    state = parts.initial_state.copy()
    for k in range(times.size):
        state = one_sample(twin, parts, times[k], zs[k], state)[3]
    assert np.array_equal(exact_run(parts, times, zs), before)


@compiled(F8(LAW_TYPE, VECTOR, MATRIX, VECTOR, VECTOR, VECTOR, VECTOR, VECTOR))
def run_through_law_type(law, times, zs, params, state, work, u, log):  # type: ignore[no-untyped-def]
    """Every sample of `law`, called through the engine's function type; the last status."""
    status = 0
    for k in range(times.size):
        status = law(times[k], zs[k], params, state, work, u, log)
    return status


def test_a_twin_passes_as_the_engines_law_type() -> None:
    """Through `LAW_TYPE` from compiled code, the twin computes what it computes from Python:
    the same last u and final state, bit for bit."""
    _, parts, times, zs = kind_parts("model-free")
    twin = fast_twin(parts.law)
    state, u = parts.initial_state.copy(), np.zeros(1)
    assert run_through_law_type(twin, times, zs, parts.params, state, np.zeros(parts.work_size), u, np.zeros(3)) == 0
    expected_state = parts.initial_state.copy()
    for k in range(times.size):
        _, expected_u, _, expected_state = one_sample(twin, parts, times[k], zs[k], expected_state)
    assert np.array_equal(u, expected_u) and np.array_equal(state, expected_state)


CACHE_SCRIPT = """
import json, sys
import numpy as np
import fotsm
from fotsm.kernels.flavour import fast_twin
controller = fotsm.paper_case(2, Ts=1e-3).controller
parts = controller.law_parts()
laws = {"exact": parts.law, "fast": fast_twin(parts.law)}
controls = {}
for name in sys.argv[1:]:
    law, state, work, u, log = laws[name], parts.initial_state.copy(), np.zeros(parts.work_size), np.zeros(1), np.zeros(3)
    controls[name] = []
    for k in range(200):
        law(1e-3 * k, np.array([1.0 - 0.004 * k, -0.3 + 0.001 * k]), parts.params, state, work, u, log)
        controls[name].append([value.hex() for value in (*u.tolist(), *log.tolist(), *work.tolist())])
hits = {name: sum(law.stats.cache_hits.values()) for name, law in laws.items()}
print(json.dumps([controls, hits]))
"""


def test_the_disk_cache_keeps_exact_and_fast_code_apart(tmp_path: Path) -> None:
    """Compiled in one process (exact, then fast) and loaded from numba's cache in another
    (fast, then exact): each law computes its own floats (u, the logs and the features phi in
    its work array), bit for bit, in both."""
    environment = {**os.environ, "PYTHONPATH": str(SOURCE), "NUMBA_CACHE_DIR": str(tmp_path)}

    def run(*order: str) -> tuple[dict[str, list[list[str]]], dict[str, int]]:
        done = subprocess.run(
            [sys.executable, "-c", CACHE_SCRIPT, *order], env=environment, capture_output=True, text=True, check=True
        )
        controls, hits = json.loads(done.stdout)
        return controls, hits

    compiled_run, compiled_hits = run("exact", "fast")
    loaded_run, loaded_hits = run("fast", "exact")
    assert compiled_hits == {"exact": 0, "fast": 0} and loaded_hits == {"exact": 1, "fast": 1}
    assert compiled_run == loaded_run
    assert compiled_run["exact"] != compiled_run["fast"]
