"""fotsm's own kernels transpiled, compiled and compared bit for bit in double precision with the
numba kernels on the same inputs, sample after sample (their state carried along): every
controller kind's law and prepare step (the model f, b or the manipulator model, the reference)
with and without the real-loop options, generically (run-time sizes, nothing known) and as C
export generates them (static sizes, structural parameters baked); the plants' right-hand
sides (built-in, from expressions, the manipulator's with its scratch from the caller), the RK4
sample integrator and the block integrator; the loop models (the sensor's Philox noise,
quantization and delay line, the actuator); the online metrics."""

from __future__ import annotations

import numpy as np
import pytest

import fotsm
from fotsm.catalog.controllers import build_controller
from fotsm.catalog.plants import BUILTIN_PLANTS, builtin_plant
from fotsm.kernels.rk4 import rk4_sample
from fotsm.metrics import online
from fotsm.simulation.loop_models import ActuatorModel, SensorModel, actuate, actuator_state_size, measure
from fotsm.systems.paper import cubic_velocity
from fotsm.transpile import Argument, array, function, scalar
from fotsm.transpile.kinds import Kind
from kinds import KIND_EXAMPLES
from test_c_export_options import LOOPS, experiment_of
from transpiled import Compiled, same_bits

pytest.importorskip("cffi")

RANDOM = np.random.default_rng(23)


def law_arguments(parts: fotsm.controllers.base.LawParts, baked: bool, n_states: int) -> list[Argument]:  # type: ignore[name-defined]
    """The law's arguments: as C export gives them (static sizes, params known) or generic."""
    z = parts.z_size if parts.prepare is not None else n_states

    def vector(size: int, contents: np.ndarray | None = None) -> Argument:
        return array(size if baked else None, contents if baked else None)

    return [
        scalar(),
        vector(z),
        vector(parts.params.size, parts.params),
        vector(parts.initial_state.size),
        vector(parts.work_size),
        vector(parts.n_inputs),
        vector(len(parts.log_names)),
    ]


def lockstep(controller: fotsm.SampledController, baked: bool, samples: int = 600) -> None:
    """The law (and prepare) of `controller`, numba and C, on the same measurements."""
    parts = controller.law_parts()
    n = controller.n_states
    law = Compiled(parts.law, law_arguments(parts, baked, n))
    prepare = None
    if parts.prepare is not None:
        size = parts.prepare_params.size
        prepare = Compiled(
            parts.prepare,
            [scalar(), array(n), array(size if baked else None, parts.prepare_params if baked else None), array(parts.z_size)],
        )
    numba_arrays = [
        parts.initial_state.copy(),
        np.zeros(parts.work_size),
        np.zeros(parts.n_inputs),
        np.zeros(len(parts.log_names)),
    ]
    c_arrays = [a.copy() for a in numba_arrays]
    z_numba, z_c = np.zeros(parts.z_size), np.zeros(parts.z_size)
    for k in range(samples):
        x = RANDOM.normal(0.0, 1.0, n) * (10.0 if k % 13 == 0 else 1.0)
        if k % 97 == 96:
            x[k % n] = np.nan if k % 2 else np.inf
        t = k * controller.Ts
        if prepare is not None:
            parts.prepare(t, x, parts.prepare_params, z_numba)
            prepare(t, x, parts.prepare_params, z_c)
            assert same_bits(z_numba, z_c), (k, z_numba, z_c)
            inputs = (z_numba, z_c)
        else:
            inputs = (x, x.copy())
        expected = parts.law(t, inputs[0], parts.params, *numba_arrays)
        got = law(t, inputs[1], parts.params, *c_arrays)
        assert got == expected, (k, expected, got)
        for a, b in zip(numba_arrays, c_arrays, strict=True):
            assert same_bits(a, b), (k, a, b)


@pytest.mark.parametrize("baked", [True, False], ids=["as-exported", "generic"])
@pytest.mark.parametrize("kind", list(KIND_EXAMPLES))
def test_every_kinds_law_and_prepare_are_numba_bit_for_bit(kind: str, baked: bool) -> None:
    plant_name, params = KIND_EXAMPLES[kind]
    lockstep(build_controller(kind, builtin_plant(plant_name), 1e-3, **params), baked)


OPTIONS = [
    (kind, name)
    for kind, (_, options) in LOOPS.items()
    for name in options
    if kind in ("model-free", "model-based", "multi-joint-model-based")
]


@pytest.mark.parametrize(("kind", "options"), OPTIONS)
def test_the_real_loop_options_are_numba_bit_for_bit(kind: str, options: str) -> None:
    lockstep(experiment_of(kind, options).controller, baked=True, samples=400)


def plants() -> list[tuple[str, fotsm.Plant]]:
    expression = fotsm.ExpressionSystem(
        3,
        f="a*sin(x1)*x3 - x2*abs(x2) + sig(x1, 0.7) + x3**2 + exp(-x1**2)",
        d="0.2*cos(3*t)",
        b="2 + cos(x1)",
        parameters={"a": 1.5},
    )
    user = fotsm.ChainSystem(2, f=cubic_velocity, d=0.1, b=2.0)
    return [*((name, BUILTIN_PLANTS[name]()) for name in BUILTIN_PLANTS), ("expression", expression), ("chain", user)]


@pytest.mark.parametrize(("name", "plant"), plants(), ids=[name for name, _ in plants()])
def test_every_plants_rhs_and_sample_integrator_are_numba_bit_for_bit(name: str, plant: fotsm.Plant) -> None:
    n, m = plant.n_states, plant.n_inputs
    kernel, scratch = plant.rhs_kernel
    arguments = [scalar(), array(n), array(m), array(plant.params.size), array(n)] + ([array(scratch)] if scratch else [])
    rhs = Compiled(kernel, arguments)
    stages = np.zeros((5, n))
    integrator = None
    if not scratch:
        integrator = Compiled(
            rk4_sample,
            [
                function(plant.rhs),
                scalar(),
                array(n),
                array(m),
                array(plant.params.size),
                scalar(),
                scalar(Kind.INT),
                array((5, n)),
            ],
        )
    for k in range(40):
        x = RANDOM.normal(0.0, 1.0, n)
        u = RANDOM.normal(0.0, 2.0, m)
        t = 0.013 * k
        expected, got = np.zeros(n), np.zeros(n)
        plant.rhs(t, x, u, plant.params, expected)
        rhs(t, x, u, plant.params, got, *([np.zeros(scratch)] if scratch else []))
        assert same_bits(expected, got), (name, k)
        if integrator is not None:
            moved_numba, moved_c = x.copy(), x.copy()
            plant.advance(t, moved_numba, u, plant.params, 1e-3, 4, stages)
            integrator(plant.rhs, t, moved_c, u, plant.params, 1e-3, 4, np.zeros((5, n)))
            assert same_bits(moved_numba, moved_c), (name, k)


def test_the_block_integrator_sharing_a_disturbance_is_numba_bit_for_bit() -> None:
    plant = builtin_plant("paper-2nd-order")
    shared = plant.shared_advance
    rows = 3
    X, U = RANDOM.normal(size=(rows, 2)), RANDOM.normal(size=(rows, 1))
    P = plant.params[None, :].copy()
    table = np.zeros(plant.params.size + 6 * 2 + 1)
    running = np.array([1.0, 0.0, 1.0])
    arguments = [
        scalar(),
        array((rows, 2)),
        array((rows, 1)),
        array((1, 2)),
        scalar(Kind.INT),
        scalar(),
        scalar(Kind.INT),
        array((5, 2)),
        array(table.size),
        array(rows),
    ]
    c = Compiled(shared, arguments)
    X_c = X.copy()
    shared(0.1, X, U, P, 0, 1e-3, 2, np.zeros((5, 2)), table.copy(), running)
    c(0.1, X_c, U, P, 0, 1e-3, 2, np.zeros((5, 2)), table.copy(), running)
    assert same_bits(X, X_c)


def test_the_loop_models_are_numba_bit_for_bit() -> None:
    n, m, samples = 3, 2, 400
    sensor = SensorModel(noise_std=(1e-2, 2e-3, 0.0), resolution=(1e-3, 0.0, 1e-2), delay=2, seed=2**40 + 17)
    uniform = SensorModel(noise_half_width=0.05, seed=3)
    actuator = ActuatorModel(
        u_max=(1.0, 2.0), u_min=(-1.5, -0.5), rate_limit=30.0, resolution=1e-3, time_constant=(0.02, 0.0), computation_delay=True
    )
    for model in (sensor, uniform):
        params = model.packed(n)
        c = Compiled(
            measure,
            [
                scalar(Kind.INT),
                scalar(Kind.INT),
                array(n),
                array(params.size, params),
                array(max(model.buffer_size(n), 1)),
                array(n),
            ],
        )
        buffers = [np.zeros(max(model.buffer_size(n), 1)) for _ in range(2)]
        y_numba, y_c = np.zeros(n), np.zeros(n)
        for k in range(samples):
            x = RANDOM.normal(size=n)
            ready = measure(k, 5, x, params, buffers[0], y_numba)
            assert c(k, 5, x, params, buffers[1], y_c) == ready
            assert same_bits(y_numba, y_c) and same_bits(buffers[0], buffers[1]), k
    params = actuator.packed(m, 1e-3)
    c = Compiled(actuate, [array(m), array(params.size, params), array(actuator_state_size(m)), array(m)])
    states = [np.zeros(actuator_state_size(m)) for _ in range(2)]
    v_numba, v_c = np.zeros(m), np.zeros(m)
    for _ in range(samples):
        command = RANDOM.normal(0.0, 2.0, m)
        actuate(command, params, states[0], v_numba)
        c(command, params, states[1], v_c)
        assert same_bits(v_numba, v_c) and same_bits(states[0], states[1])


def test_the_online_metrics_are_numba_bit_for_bit() -> None:
    n = 500
    t = np.arange(n) * 1e-3
    magnitudes = np.abs(RANDOM.normal(size=n)) * np.exp(-np.arange(n) / 60.0)
    u = RANDOM.normal(size=(n, 2))
    last = Compiled(online.last_outside, [array(None), scalar()])
    tail = Compiled(online.tail_peak, [array(None), array(None), scalar()])
    totals = Compiled(online.input_totals, [array((None, 2)), array(2)])
    settled = Compiled(online.settled_sample, [scalar(Kind.INT), scalar(Kind.INT)])
    per_second = Compiled(online.per_second, [scalar(), scalar()])
    for tol in (1e-3, 0.05, 0.5, 10.0):
        found = online.last_outside(magnitudes, tol)
        assert last(magnitudes, tol) == found
        assert settled(found, n) == online.settled_sample(found, n)
        assert same_bits(tail(t, magnitudes, 0.3), online.tail_peak(t, magnitudes, 0.3))
    assert same_bits(np.array(totals(u, np.zeros(2))), np.array(online.input_totals(u, np.zeros(2))))
    for total, duration in ((3.0, 0.5), (1.0, 0.0)):
        assert same_bits(per_second(total, duration), online.per_second(total, duration))
