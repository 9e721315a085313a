"""Loop models: the sensor and the actuator of a real loop, in the engine, the batch kernel and
sample by sample; all off, the ideal loop bit for bit."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.controllers.derivative import LevantDifferentiator
from fotsm.errors import ConfigurationError
from fotsm.simulation.batch import BAND, MAX_U, STATUS, BatchRun
from fotsm.simulation.engine import PreparedRun
from fotsm.simulation.loop_models import philox4x32
from helpers import CASE2_FILE, fotsm_cli

#: Philox4x32-10 known answers of Random123's kat_vectors (counter, key, output).
RANDOM123 = [
    ((0, 0, 0, 0), (0, 0), (0x6627E8D5, 0xE169C58D, 0xBC57AC4C, 0x9B00DBD8)),
    ((0xFFFFFFFF,) * 4, (0xFFFFFFFF,) * 2, (0x408F276D, 0x41C83B0E, 0xA20BC7C6, 0x6D5451FD)),
    (
        (0x243F6A88, 0x85A308D3, 0x13198A2E, 0x03707344),
        (0xA4093822, 0x299F31D0),
        (0xD16CFE09, 0x94FDCCEB, 0x5001E420, 0x24126EA1),
    ),
]


def case2(T: float = 2.0, Ts: float = 1e-3, **models: object) -> fotsm.Experiment:
    return fotsm.paper_case(2, Ts=Ts).replace(T=T, **models)


def step_loop(experiment: fotsm.Experiment) -> tuple[np.ndarray, np.ndarray]:
    """What a user writes around step(): the sensor, the controller, the actuator, the plant."""
    controller, plant, Ts = experiment.controller, experiment.plant, experiment.Ts
    controller.reset()
    sensor = fotsm.Sensor(experiment.sensor, plant.n_states)
    actuator = fotsm.Actuator(experiment.actuator, plant.n_inputs, Ts)
    x = experiment.x0.copy()
    n = experiment.n_samples()
    states, inputs = np.empty((n, plant.n_states)), np.empty(n)
    for k in range(n):
        t = k * Ts
        states[k] = x
        measured = sensor.measure(x)
        u = 0.0 if measured is None else controller.step(t, measured)
        inputs[k] = actuator.apply(u)
        x = plant.integrate(t, x, inputs[k], Ts)
    return states, inputs


@pytest.mark.parametrize("counter, key, expected", RANDOM123)
def test_philox_gives_the_known_answers_compiled_and_interpreted(counter, key, expected) -> None:
    words = [np.uint64(v) for v in (*counter, *key)]
    assert tuple(int(v) for v in philox4x32(*words)) == expected
    assert tuple(int(v) for v in philox4x32.py_func(*words)) == expected


def test_with_every_model_off_the_loop_is_the_ideal_loop_bit_for_bit() -> None:
    experiment = case2()
    ideal = fotsm.simulate(experiment)
    explicit = fotsm.simulate(experiment.replace(sensor=fotsm.SensorModel(), actuator=fotsm.ActuatorModel(time_constant=0.0)))
    states, inputs = step_loop(experiment)
    for result in (ideal, explicit):
        assert np.array_equal(result.x, states) and np.array_equal(result.u, inputs)
        assert result.log_names == ("s", "network_output", "weight_norm")
    rows = BatchRun(experiment).execute(experiment.x0)
    assert rows[0, MAX_U] == np.max(np.abs(inputs))


def test_the_engine_and_a_loop_of_step_calls_run_the_same_models() -> None:
    experiment = case2(
        sensor=fotsm.SensorModel(noise_std=[1e-4, 1e-3], resolution=1e-4, delay=2, seed=7),
        actuator=fotsm.ActuatorModel(u_max=6.0, rate_limit=2e3, resolution=1e-3, time_constant=2e-3, computation_delay=True),
    )
    result = fotsm.simulate(experiment)
    states, inputs = step_loop(experiment)
    assert np.array_equal(result.x, states) and np.array_equal(result.u, inputs)
    assert result.log_names[-1] == "u_command"


@pytest.mark.parametrize("limits", [{"u_max": 3.0}, {"u_min": -1.5, "u_max": 4.0}])
def test_saturation_holds_at_every_sample(limits: dict[str, float]) -> None:
    experiment = case2(actuator=fotsm.ActuatorModel(**limits, time_constant=1e-3))
    low, high = limits.get("u_min", -limits["u_max"]), limits["u_max"]
    result = fotsm.simulate(experiment)
    command = result.signal("u_command")
    assert np.all(result.u <= high) and np.all(result.u >= low)
    assert command.min() < low or command.max() > high  # the law asked for more
    assert np.isclose(result.u.min(), low) or np.isclose(result.u.max(), high)
    _, inputs = step_loop(experiment)
    assert np.all(inputs <= high) and np.all(inputs >= low)
    assert BatchRun(experiment).execute(experiment.x0)[0, MAX_U] <= max(abs(low), abs(high))


def test_a_rate_limit_bounds_every_step_of_u() -> None:
    rate = 500.0
    result = fotsm.simulate(case2(actuator=fotsm.ActuatorModel(rate_limit=rate)))
    assert np.max(np.abs(np.diff(result.u))) <= rate * 1e-3 * (1 + 1e-12)
    assert abs(result.u[0]) <= rate * 1e-3  # the actuator starts at rest


def test_a_dac_puts_u_on_its_grid() -> None:
    result = fotsm.simulate(case2(actuator=fotsm.ActuatorModel(resolution=0.01)))
    steps = result.u / 0.01
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-9)


def uncontrolled_oscillator() -> fotsm.Experiment:
    """A plant that u does not move (b = 0): its state is the same whatever the loop does."""
    plant = fotsm.ExpressionSystem(2, f="-4*x1", b=0.0)
    controller = fotsm.paper_case(2, Ts=1e-3).controller
    return fotsm.Experiment(plant, controller, [1.0, 0.0], 1.0)


@pytest.mark.parametrize("d", [1, 3])
def test_a_measurement_delay_shifts_the_undelayed_run_by_d_samples(d: int) -> None:
    experiment = uncontrolled_oscillator()
    for noise in ({}, {"noise_std": 1e-3, "seed": 4}):
        undelayed = fotsm.simulate(experiment.replace(sensor=fotsm.SensorModel(**noise)))
        delayed = fotsm.simulate(experiment.replace(sensor=fotsm.SensorModel(delay=d, **noise)))
        assert np.array_equal(delayed.x, undelayed.x)
        assert np.array_equal(delayed.u[d:], undelayed.u[:-d]) and np.all(delayed.u[:d] == 0.0)
        assert np.array_equal(delayed.logs[d:], undelayed.logs[:-d]) and np.all(np.isnan(delayed.logs[:d]))


def test_a_computation_delay_applies_u_one_sample_later() -> None:
    experiment = uncontrolled_oscillator()
    now = fotsm.simulate(experiment)
    later = fotsm.simulate(experiment.replace(actuator=fotsm.ActuatorModel(computation_delay=True)))
    assert later.u[0] == 0.0 and np.array_equal(later.u[1:], now.u[:-1])
    assert np.array_equal(later.signal("u_command"), now.u)


def test_the_same_seed_gives_the_same_run_and_another_seed_another() -> None:
    runs = [fotsm.simulate(case2(sensor=fotsm.SensorModel(noise_std=1e-4, seed=seed))) for seed in (1, 1, 2)]
    assert np.array_equal(runs[0].u, runs[1].u) and np.array_equal(runs[0].x, runs[1].x)
    assert not np.array_equal(runs[0].u, runs[2].u)


def test_noise_streams_are_per_trajectory_and_do_not_depend_on_the_batch() -> None:
    experiment = case2(T=0.5, sensor=fotsm.SensorModel(noise_half_width=1e-3, seed=9))
    batch = BatchRun(experiment)
    starts = np.tile(experiment.x0, (4, 1))
    together = batch.execute(starts)
    apart = batch.execute(starts[2:], trajectories=np.array([2, 3]))
    assert np.array_equal(together[2:], apart)
    assert len(set(together[:, BAND])) == 4  # four trajectories, four noise streams
    prepared = PreparedRun(experiment)
    prepared.execute(trajectory=3)
    assert np.max(np.abs(prepared.u_out)) == together[3, MAX_U]  # the engine's trajectory 3 is the batch's


@pytest.mark.parametrize("noise", ["noise_std", "noise_half_width"])
def test_the_noise_has_the_stated_distribution(noise: str) -> None:
    sensor = fotsm.Sensor(fotsm.SensorModel(**{noise: 0.5}, seed=11), 3)
    draws = np.array([sensor.measure(np.zeros(3)).copy() for _ in range(20_000)])
    assert abs(draws.mean()) < 0.01
    if noise == "noise_std":
        assert draws.std() == pytest.approx(0.5, rel=0.01)
        assert np.mean(np.abs(draws) > 1.0) == pytest.approx(0.0455, abs=0.004)  # 2 sigma tails
    else:
        assert draws.min() >= -0.5 and draws.max() <= 0.5 and draws.std() == pytest.approx(0.5 / np.sqrt(3), rel=0.01)
    assert abs(np.corrcoef(draws[:, 0], draws[:, 1])[0, 1]) < 0.03  # independent across states
    assert abs(np.corrcoef(draws[:-1, 0], draws[1:, 0])[0, 1]) < 0.03  # and across samples


def test_quantization_rounds_to_the_nearest_level() -> None:
    sensor = fotsm.Sensor(fotsm.SensorModel(resolution=[0.1, 2 * np.pi / 4096]), 2)
    measured = sensor.measure(np.array([0.26, 1.0]))
    assert measured[0] == pytest.approx(0.3) and abs(measured[1] - 1.0) <= np.pi / 4096


def test_the_residual_band_grows_with_the_noise() -> None:
    experiment = case2(T=3.0)
    batch = BatchRun(experiment)
    starts = np.tile(experiment.x0, (6, 1))
    bands = []
    for std in (1e-6, 1e-5, 1e-4, 1e-3):
        rows = batch.execute(starts, sensor_params=fotsm.SensorModel(noise_std=std).packed(2)[None, :])
        assert np.all(rows[:, STATUS] == 0)
        bands.append(np.median(rows[:, BAND]))
    assert all(later > 1.2 * earlier for earlier, later in itertools.pairwise(bands))
    assert bands[-1] > 10 * bands[0]


def test_the_manipulator_takes_models_per_joint() -> None:
    from fotsm.studies.manipulator import manipulator_experiment

    experiment = manipulator_experiment(T=0.5)
    limits = [60.0, 20.0]
    noisy = experiment.replace(
        sensor=fotsm.SensorModel(resolution=[2 * np.pi / 4096] * 2 + [1e-3] * 2, delay=1),
        actuator=fotsm.ActuatorModel(u_max=limits, computation_delay=True),
    )
    result = fotsm.simulate(noisy)
    assert np.all(np.abs(result.inputs) <= limits)
    assert result.log_names[-2:] == tuple(f"{name}_command" for name in experiment.plant.input_names)


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: fotsm.SensorModel(noise_std=-0.1), r"sensor.noise_std must be >= 0; got -0.1"),
        (lambda: fotsm.SensorModel(noise_half_width=[0.1, -1]), r"sensor.noise_half_width\[1\] must be >= 0; got -1"),
        (lambda: fotsm.SensorModel(delay=1.5), r"sensor.delay must be a whole number of samples in 0..10000; got 1.5"),
        (lambda: fotsm.SensorModel(delay=-1), r"sensor.delay must be a whole number of samples in 0..10000; got -1"),
        (lambda: fotsm.SensorModel(resolution=0), r"sensor.resolution must be > 0; got 0"),
        (lambda: fotsm.SensorModel(noise_std=1, noise_half_width=1), r"give noise_std \(Gaussian\) or noise_half_width"),
        (lambda: fotsm.ActuatorModel(u_max=0), r"actuator.u_max must be > 0; got 0"),
        (
            lambda: fotsm.ActuatorModel(u_min=2, u_max=1),
            r"actuator limits must be ordered u_min < u_max; got u_min = 2., u_max = 1.",
        ),
        (lambda: fotsm.ActuatorModel(resolution=-1e-3), r"actuator.resolution must be > 0; got -0.001"),
        (lambda: fotsm.ActuatorModel(time_constant=-1), r"actuator.time_constant must be >= 0; got -1"),
        (lambda: fotsm.ActuatorModel(rate_limit=0), r"actuator.rate_limit must be > 0; got 0"),
        (
            lambda: case2(sensor=fotsm.SensorModel(resolution=[1, 2, 3])),
            r"sensor.resolution has 3 entries; the plant has 2 states",
        ),
        (lambda: LevantDifferentiator(10.0, 0), "derivative.order must be an integer >= 1; got 0"),
        (lambda: LevantDifferentiator(-1.0), "derivative.lipschitz must be > 0; got -1"),
        (lambda: LevantDifferentiator(1.0, 6), "derivative.order = 6 has no default gains"),
        (lambda: LevantDifferentiator(1.0, 2, gains=(1.1, 1.5)), r"derivative.gains must have order \+ 1 = 3 entries"),
        (lambda: fotsm.FOTSMManifold([10, 7], 0.5, regularization=0.0), "regularization must be > 0; got 0"),
        (lambda: fotsm.FOTSMManifold([10, 7], 0.5, regularization=-1e-3), "regularization must be > 0; got -0.001"),
        (lambda: fotsm.AntiWindup(u_max=-1.0), "anti_windup.u_max must be > 0; got -1"),
        (lambda: fotsm.AntiWindup(u_max=1.0, u_min=2.0), "anti_windup limits must be ordered u_min < u_max"),
        (lambda: fotsm.AntiWindup(u_max=1.0, method="reset"), "anti_windup.method must be one of 'clamping', 'back-calculation'"),
    ],
)
def test_bad_loop_models_and_options_are_refused_in_one_line(make, message: str) -> None:
    with pytest.raises(ConfigurationError, match=message) as refused:
        make()
    assert "\n" not in str(refused.value)


@pytest.mark.parametrize(
    "table, message",
    [
        ("[sensor]\nnoise_std = -1.0", "sensor.noise_std must be >= 0; got -1"),
        ("[sensor]\ndelay = 2.5", "sensor.delay must be a valid integer"),
        ("[actuator]\nu_max = 0.0", "actuator.u_max must be > 0; got 0"),
        ("[actuator]\nu_min = 3.0\nu_max = 1.0", "actuator limits must be ordered u_min < u_max"),
        ("[actuator]\nrate_limit = -5.0", "actuator.rate_limit must be > 0; got -5"),
        ("[actuator]\ntime_constant = -0.1", "actuator.time_constant must be >= 0; got -0.1"),
        ("[sensor]\ngain = 2.0", "sensor: unknown field 'gain'"),
        (
            CASE2_FILE.replace("chi = 5", "chi = 5\n" + 'derivative = "levant"\nlevant_lipschitz = 100.0\nlevant_order = 0'),
            "levant_order must be an integer >= 1; got 0",  # named as the file names it
        ),
        (CASE2_FILE.replace("chi = 5", "chi = 5\n" + "regularization = -0.01"), "regularization must be > 0; got -0.01"),
        (CASE2_FILE.replace("chi = 5", "chi = 5\n" + 'derivative = "levant"'), "derivative = 'levant' needs levant_lipschitz"),
        (CASE2_FILE.replace("chi = 5", "chi = 5\n" + "u_max = 3.0"), "u_max need anti_windup = 'clamping' or 'back-calculation'"),
    ],
)
def test_bad_tables_and_options_exit_2_with_one_line(table: str, message: str, tmp_path: Path, capsys, monkeypatch) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(table if table.startswith(CASE2_FILE[:20]) else CASE2_FILE + table + "\n")
    code, out, err = fotsm_cli(capsys, monkeypatch, "run", str(path), "--out", str(tmp_path / "out"))
    assert code == 2 and out == ""
    assert err.startswith("error: ") and message in err and err.count("\n") == 1


def test_a_file_with_loop_models_runs_and_sweeps_them(tmp_path: Path) -> None:
    from fotsm.files.experiment_file import parse_config
    from fotsm.studies.sweep.study import Study

    text = CASE2_FILE + (
        "[sensor]\nnoise_std = 1e-4\nseed = 3\n[actuator]\nu_max = 8.0\n"
        '[sweep]\ntrajectories = 6\n[sweep.sensor.noise_std]\ndistribution = "grid"\nvalues = [1e-5, 1e-3]\n'
        '[sweep.actuator.u_max]\ndistribution = "grid"\nvalues = [4.0, 8.0, 0.0]\n'
    )
    study = Study(parse_config(text))
    chunk = study.run_chunk(0)
    assert study.columns == ("sensor.noise_std", "actuator.u_max")
    refused = chunk.values[:, 1] == 0.0
    assert np.all(chunk.metrics[refused, STATUS] == -1) and np.all(chunk.metrics[~refused, STATUS] == 0)
    for values, row in zip(chunk.values[~refused], chunk.metrics[~refused], strict=True):
        assert row[MAX_U] <= values[1]
