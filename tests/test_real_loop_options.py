"""What the paper's laws need in a real loop: anti-windup, Levant's differentiator, the
regularised power; through step(), the engine, the batch kernel and controller files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.controllers.derivative import LevantDifferentiator, differentiate, levant_step
from fotsm.manifold.kernels import regularised_power, sig_power
from fotsm.metrics import convergence_time, total_variation_rate
from fotsm.simulation.batch import BatchRun
from helpers import CASE2_FILE, fotsm_cli


def regularised(controller: fotsm.SampledController, width: float) -> fotsm.SampledController:
    manifold = controller.manifold
    return controller.replace(manifold=fotsm.FOTSMManifold(manifold.beta, manifold.alpha, regularization=width))


def test_the_regularised_power_is_c1_odd_and_of_finite_slope() -> None:
    a, width = 9 / 16, 1e-2
    v = np.linspace(-3 * width, 3 * width, 6001)
    values = np.array([regularised_power(x, a, width) for x in v])
    assert np.allclose(values, -values[::-1]) and np.all(np.diff(values) > 0)
    outside = np.abs(v) >= width
    assert np.array_equal(values[outside], [sig_power(x, a) for x in v[outside]])
    slope = np.gradient(values, v)
    near_edge = np.abs(np.abs(v) - width) < 2 * (v[1] - v[0])
    assert np.allclose(slope[near_edge], a * width ** (a - 1), rtol=1e-2)  # the slopes meet at the edge
    assert slope[3000] == pytest.approx((3 - a) / 2 * width ** (a - 1), rel=1e-4)  # finite at 0
    assert regularised_power(0.3, a, 0.0) == sig_power(0.3, a)


def test_levant_differentiates_a_smooth_signal_and_rejects_noise_better_than_a_difference() -> None:
    Ts, rng = 1e-3, np.random.default_rng(1)
    t = np.arange(0, 4, Ts)
    signal, derivative = np.sin(2 * t), 2 * np.cos(2 * t)
    for order in (1, 2, 3):
        stages = LevantDifferentiator(8.0 * 2, order).stages()  # |f^(r+1)| <= 2^(r+1) <= 16
        z = np.zeros(order + 1)
        memory = np.zeros(3)
        estimator = np.array([2.0, 0.0, 2.0])  # Levant, initial estimate 2 = f'(0)
        estimates = np.array([differentiate(f, memory, Ts, estimator, stages, z) for f in signal])
        assert np.max(np.abs(estimates[2000:] - derivative[2000:])) < 0.05
    noisy = signal + 1e-4 * rng.standard_normal(t.size)
    z, stages = np.zeros(3), LevantDifferentiator(16.0, 2).stages()
    z[0], z[1] = noisy[0], 2.0
    levant = []
    for f in noisy:
        levant_step(f, z, stages, Ts)
        levant.append(z[1])
    levant_error = np.sqrt(np.mean((np.array(levant[2000:]) - derivative[2000:]) ** 2))
    difference_error = np.sqrt(np.mean((np.diff(noisy)[1999:] / Ts - derivative[2000:]) ** 2))
    assert levant_error < difference_error / 5


def test_clamping_limits_the_model_based_output_and_shortens_the_recovery() -> None:
    experiment = fotsm.paper_case(1, Ts=1e-3).replace(T=6.0)  # unconstrained max|u| = 10
    limit = 2.5
    plain = fotsm.simulate(experiment.replace(actuator=fotsm.ActuatorModel(u_max=limit)))
    controller = experiment.controller.replace(anti_windup=fotsm.AntiWindup(u_max=limit, method="clamping"))
    guarded = fotsm.simulate(experiment.replace(controller=controller))
    assert np.max(np.abs(guarded.u)) <= limit  # the law limits its own output: no actuator model here
    assert convergence_time(guarded.t, guarded.x, 1e-2) < 0.75 * convergence_time(plain.t, plain.x, 1e-2)
    controller.reset()
    outputs = [controller.step(t, x) for t, x in zip(guarded.t, guarded.x, strict=True)]
    assert np.array_equal(outputs, guarded.u)  # step() is the engine's law


@pytest.mark.parametrize("method", ["clamping", "back-calculation"])
def test_anti_windup_of_the_model_free_filter_keeps_the_loop_from_diverging(method: str) -> None:
    experiment = fotsm.paper_case(2, Ts=1e-3).replace(T=8.0)  # unconstrained max|u| = 7.6
    actuator = fotsm.ActuatorModel(u_max=1.9)
    with pytest.raises(fotsm.DivergenceError):
        fotsm.simulate(experiment.replace(actuator=actuator))
    controller = experiment.controller.replace(anti_windup=fotsm.AntiWindup(u_max=1.9, method=method))
    result = fotsm.simulate(experiment.replace(controller=controller, actuator=actuator))
    assert convergence_time(result.t, result.x, 1e-2) < 5.0


def test_regularisation_cuts_the_noise_driven_variation_of_the_model_based_law() -> None:
    experiment = fotsm.paper_case(1).replace(T=3.0, sensor=fotsm.SensorModel(noise_std=1e-5, seed=2))
    exact = fotsm.simulate(experiment)
    smooth = fotsm.simulate(experiment.replace(controller=regularised(experiment.controller, 1e-3)))
    ideal = fotsm.simulate(experiment.replace(sensor=fotsm.SensorModel()))
    assert total_variation_rate(exact.t, exact.u) > 30 * total_variation_rate(ideal.t, ideal.u)
    assert total_variation_rate(smooth.t, smooth.u) < total_variation_rate(exact.t, exact.u) / 4


def test_the_options_run_alike_in_the_engine_and_the_batch_kernel() -> None:
    experiment = fotsm.paper_case(2, Ts=1e-3).replace(T=2.0)
    controller = regularised(experiment.controller, 1e-3).replace(
        derivative=LevantDifferentiator(1000.0, 1), anti_windup=fotsm.AntiWindup(u_max=5.0, method="back-calculation")
    )
    run = experiment.replace(controller=controller)
    result = fotsm.simulate(run)
    row = BatchRun(run).execute(run.x0)[0]
    assert row[4] == np.max(np.abs(result.u)) <= 5.0
    assert controller.state_names[-2:] == ("levant_z0", "levant_z1")


def test_controller_files_hold_the_options(tmp_path: Path) -> None:
    controller = regularised(fotsm.paper_case(1).controller, 2e-3).replace(
        derivative=LevantDifferentiator(50.0, 3, gains=(1.1, 1.5, 2.0, 3.0)),
        anti_windup=fotsm.AntiWindup(u_max=4.0, u_min=-6.0, method="clamping"),
    )
    controller.step(0.0, np.array([0.4, -0.1]))
    fotsm.save_controller(controller, tmp_path / "c.json")
    loaded = fotsm.load_controller(tmp_path / "c.json")
    assert loaded.manifold.regularization == 2e-3 and loaded._config["derivative"] == controller._config["derivative"]
    assert np.array_equal(loaded.state, controller.state)
    assert loaded.step(0.001, np.array([0.39, -0.1])) == controller.step(0.001, np.array([0.39, -0.1]))


def test_an_experiment_file_gives_the_options(tmp_path: Path, capsys, monkeypatch) -> None:
    path = tmp_path / "options.toml"
    path.write_text(
        CASE2_FILE.replace(
            "chi = 5",
            'chi = 5\nregularization = 1e-3\nderivative = "levant"\nlevant_lipschitz = 1000.0\n'
            'levant_order = 1\nanti_windup = "clamping"\nu_max = 6.0',
        )
    )
    code, out, err = fotsm_cli(capsys, monkeypatch, "run", str(path), "--json", "--out", str(tmp_path / "out"))
    assert code == 0, err
    metrics = json.loads(out)["metrics"]
    assert metrics["max_abs_u"] <= 6.0 and metrics["t_conv_0.01"] < 3.0
