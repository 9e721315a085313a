"""Joint-space tracking: the paper's controllers on the two-link benchmark (Remark 7), the
baselines, references, the registry and `fotsm run manipulator`."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.catalog.controllers import REGISTRY, build_controller
from fotsm.errors import ConfigurationError
from fotsm.metrics import max_jump
from fotsm.metrics.tracking import joint_metrics
from fotsm.signals import Signal, SignalVector, feng_reference
from fotsm.studies.manipulator import (
    TOLERANCE,
    TRANSIENT,
    PayloadChange,
    initial_state,
    manipulator_experiment,
)
from fotsm.systems.manipulator import uniform_arm

HALF_OF_M2 = PayloadChange(0.75, 5.0)  # 50% of m2 = 1.5 kg, at t = 5 s


@pytest.fixture(scope="session")
def runs() -> dict[tuple[str, float, bool], tuple[fotsm.SimulationResult, tuple]]:
    """Each (controller, model scale, payload change) run once: 10 s at Ts = 1e-3."""
    cases = [
        ("decentralised-model-free", 1.0, False),
        ("decentralised-model-free", 1.0, True),
        ("multi-joint-model-based", 0.7, False),
        ("multi-joint-model-based", 1.3, False),
        ("joint-linear-smc", 1.0, False),
        ("computed-torque-pd", 1.0, False),
    ]
    out = {}
    for name, scale, change in cases:
        payload = HALF_OF_M2 if change else None
        experiment = manipulator_experiment(name, payload_change=payload, model_scale=scale)
        result = fotsm.simulate(experiment)
        metrics = joint_metrics(result, experiment.controller.reference, TRANSIENT, TOLERANCE, payload and payload.at)
        out[name, scale, change] = result, metrics
    return out


def test_model_free_tracks_within_a_milliradian_after_two_seconds(runs: dict) -> None:
    result, metrics = runs["decentralised-model-free", 1.0, False]
    assert result.engine == "compiled"
    for joint in metrics:
        assert joint.max_error < 1e-3
        assert joint.convergence_time < 2.0


def test_model_free_recovers_within_a_second_of_a_payload_of_half_m2(runs: dict) -> None:
    result, metrics = runs["decentralised-model-free", 1.0, True]
    errors = np.abs(result.x[:, :2] - feng_reference().sample(result.t))
    for joint in metrics:
        assert joint.recovery_time is not None and joint.recovery_time <= 1.0
        assert joint.max_error < 1e-3
    assert np.max(errors[result.t >= 6.0]) < 1e-3
    # the change is felt: the error after it is far above the error before it
    assert np.max(errors[result.t >= 5.0]) > 20 * np.max(errors[(result.t >= 2.0) & (result.t < 5.0)])


def test_model_free_torques_are_continuous_where_the_linear_smc_chatters(runs: dict) -> None:
    smooth_result, smooth = runs["decentralised-model-free", 1.0, False]
    switching_result, switching = runs["joint-linear-smc", 1.0, False]
    for ours, theirs in zip(smooth, switching, strict=True):
        assert ours.chattering < 0.01 * theirs.chattering
    assert max_jump(smooth_result.inputs) < 0.02 * np.max(np.abs(smooth_result.inputs))
    assert max_jump(switching_result.inputs) > 0.5 * np.max(np.abs(switching_result.inputs))


@pytest.mark.parametrize("scale", [0.7, 1.3])
def test_model_based_converges_with_a_model_thirty_percent_wrong(runs: dict, scale: float) -> None:
    _, metrics = runs["multi-joint-model-based", scale, False]
    for joint in metrics:
        assert joint.max_error < 1e-3 and joint.convergence_time < 2.0
        assert joint.chattering < 500.0


def test_computed_torque_pd_with_the_same_poles_does_not_reject_the_disturbance(runs: dict) -> None:
    _, metrics = runs["computed-torque-pd", 1.0, False]
    for joint in metrics:
        assert joint.max_error > 1e-2 and math.isinf(joint.convergence_time)


@pytest.mark.parametrize("name", ["decentralised-model-free", "multi-joint-model-based", "joint-linear-smc"])
def test_the_compiled_loop_runs_the_same_law_as_step(name: str) -> None:
    experiment = manipulator_experiment(name, T=0.5)
    result = fotsm.simulate(experiment)
    controller, plant = experiment.controller, experiment.plant
    controller.reset()
    x = experiment.x0.copy()
    for k in range(result.t.size):
        t = k * experiment.Ts
        np.testing.assert_allclose(x, result.x[k], rtol=1e-12, atol=1e-13)
        u = np.array(controller.step(t, x))
        np.testing.assert_allclose(u, result.inputs[k], rtol=1e-12, atol=1e-12)
        x = plant.integrate(t, x, u, experiment.Ts, experiment.substeps)
    assert controller.s.shape == (2,)


def test_decentralised_model_free_on_three_links_and_a_smooth_move() -> None:
    arm = uniform_arm(3, mass=1.0, length=0.5, rotor_inertia=0.5, viscous=0.2, coulomb=0.1)
    reference = SignalVector.point_to_point([0.0, 0.5, -0.5], [1.0, -0.5, 0.5], t0=0.5, duration=2.0)
    controller = build_controller(
        "decentralised-model-free", arm, 1e-3, reference=reference, alpha="9/16", poles=[-2, -5], k_eta=60, gamma=50, chi=5
    )
    result = fotsm.simulate(fotsm.Experiment(arm, controller, [0.0, 0.5, -0.5, 0, 0, 0], 5.0, substeps=2))
    errors = np.abs(result.x[:, :3] - reference.sample(result.t))
    assert np.max(errors) < 0.1  # the arm sags under gravity while the filtered torque builds up
    assert np.max(errors[result.t >= 3.5]) < 1e-3


def test_decentralised_model_free_on_third_order_joints() -> None:
    """Two decoupled chains of order 3 (state [q, q', q'']), Case 4's design per joint. Joint 2's
    input gain is 0.5, so c = 1/b and rho2 double: it needs twice the switching gain (Theorem 4,
    k > (|W~ phi| + eps_N)/chi); with Case 4's 50 it oscillates with a growing amplitude."""
    plant = TwoTripleIntegrators()
    reference = SignalVector.sinusoids(0.0, [0.5, 0.3], [1.0, 2.0])
    manifold = fotsm.FOTSMManifold([80, 66, 15], "4/5")
    controller = fotsm.DecentralisedModelFreeController(reference, manifold, k_eta=[50, 100], gamma=50, chi=5, Ts=1e-3)
    result = fotsm.simulate(fotsm.Experiment(plant, controller, np.zeros(6), 8.0))
    errors = np.abs(result.x[:, :2] - reference.sample(result.t))
    assert np.max(errors[result.t >= 4.0]) < 1e-3


class TwoTripleIntegrators(fotsm.Plant):
    def __init__(self) -> None:
        from fotsm.kernels.jit import RHS_SIGNATURE, try_compile

        def rhs(t, x, u, params, dx):  # type: ignore[no-untyped-def]
            for i in range(4):
                dx[i] = x[i + 2]
            dx[4] = u[0] + 0.2 * np.sin(3.0 * t)
            dx[5] = 0.5 * u[1] - 0.1 * x[3]

        super().__init__(
            rhs=try_compile(rhs, RHS_SIGNATURE, "triple integrators"),
            params=np.zeros(0),
            state_names=["q1", "q2", "dq1", "dq2", "ddq1", "ddq2"],
            input_names=["u1", "u2"],
            name="two triple integrators",
        )


def test_signals_give_exact_derivatives() -> None:
    signal = Signal.move(0.2, 1.0, 0.5, 1.5) + Signal.sinusoid(0.3, 2.0, 0.4) + Signal.exponential(-0.7, -3.0) + 0.1
    h = 1e-5
    for t in (0.0, 0.7, 1.3, 2.5):
        for order in range(3):
            numeric = (signal(t + h, order) - signal(t - h, order)) / (2 * h)
            assert numeric == pytest.approx(signal(t, order + 1), rel=1e-6, abs=1e-6)
    move = Signal.move(0.2, 1.0, 0.5, 1.5)
    assert move(0.0) == 0.2 and move(2.0) == pytest.approx(1.0) and move(1.25) == pytest.approx(0.6)
    assert move(0.5, 1) == 0.0 and move(2.0, 1) == 0.0 and move(2.0, 2) == 0.0


def test_the_benchmark_reference_and_disturbance_are_the_published_ones() -> None:
    t = np.linspace(0.0, 10.0, 11)
    sampled = feng_reference().sample(t)
    np.testing.assert_allclose(sampled[:, 0], 1.25 - 1.4 * np.exp(-t) + 0.35 * np.exp(-4 * t), rtol=1e-14)
    np.testing.assert_allclose(sampled[:, 1], 1.25 + np.exp(-t) - 0.25 * np.exp(-4 * t), rtol=1e-14)
    np.testing.assert_allclose(feng_reference().evaluate(0.0, order=1), [0.0, 0.0], atol=1e-15)


def test_the_joint_controllers_are_registered_with_what_they_need() -> None:
    for name in ("decentralised-model-free", "multi-joint-model-based", "computed-torque-pd", "joint-linear-smc"):
        assert name in REGISTRY and "reference q_d and its derivatives" in REGISTRY[name].needs
    assert "nominal model M, C, G, F" not in REGISTRY["decentralised-model-free"].needs


@pytest.mark.parametrize(
    ("name", "params", "message"),
    [
        ("joint-linear-smc", {"lam": 5, "k": 5}, "needs reference"),
        ("joint-linear-smc", {"reference": "feng-2003", "lam": 5, "k": 5}, "reference must be one of feng-2002"),
        ("joint-linear-smc", {"reference": {"kind": "spline"}, "lam": 5, "k": 5}, "reference kind must be one of"),
        ("joint-linear-smc", {"reference": "feng-2002", "lam": [1, 2, 3], "k": 5}, "lam must be one value or 2"),
        ("joint-linear-smc", {"reference": "feng-2002", "lam": 5, "k": -5}, "k must be > 0; got -5"),
        ("computed-torque-pd", {"reference": "feng-2002", "kp": 1, "kd": 1, "model_scale": 0}, "factor must be > 0"),
        (
            "decentralised-model-free",
            {"reference": "feng-2002", "alpha": 0.8, "beta": [1, 3, 3], "k_eta": 1, "gamma": 1, "chi": 1},
            "need a manifold of order 2",
        ),
        (
            "decentralised-model-free",
            {"reference": SignalVector.zeros(3), "alpha": 0.8, "beta": [10, 7], "k_eta": 1, "gamma": 1, "chi": 1},
            "the reference has 3 components but the plant has 2 joints",
        ),
    ],
)
def test_bad_joint_controller_parameters_are_named(name: str, params: dict, message: str) -> None:
    from fotsm.catalog.plants import builtin_plant

    with pytest.raises(ConfigurationError, match=message):
        build_controller(name, builtin_plant("manipulator-2link"), 1e-3, **params)


def test_a_model_based_controller_refuses_a_plant_without_a_manipulator_model() -> None:
    with pytest.raises(ConfigurationError, match="needs a nominal model: a PlanarManipulator"):
        build_controller("joint-linear-smc", fotsm.paper_second_order(), 1e-3, reference="feng-2002", lam=5, k=5)


def fotsm_cli(*arguments: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", "from fotsm.cli.main import main; main()", *arguments],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )


def test_run_manipulator_writes_figures_report_and_json(tmp_path: Path) -> None:
    run = fotsm_cli(
        "run",
        "manipulator",
        "--controller",
        "decentralised-model-free",
        "--controller",
        "joint-linear-smc",
        "--payload-change",
        "0.75@5",
        "--out",
        str(tmp_path),
        "--json",
    )
    assert run.returncode == 0, run.stderr
    record = json.loads(run.stdout)
    assert record["payload_change"] == {"mass": 0.75, "at": 5.0}
    free, smc = record["controllers"]
    assert free["controller"] == "decentralised-model-free" and [j["joint"] for j in free["joints"]] == [1, 2]
    for joint, baseline in zip(free["joints"], smc["joints"], strict=True):
        assert joint["max_error_after_transient"] < 1e-3 and joint["recovery_time"] <= 1.0
        assert {"rms_error_after_transient", "convergence_time", "chattering_after_transient", "max_torque"} <= set(joint)
        assert joint["chattering_after_transient"] < 0.01 * baseline["chattering_after_transient"]
    assert free["transient_s"] == 2.0 and free["setting"]["payload_change"] == {"mass": 0.75, "at": 5.0}
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "manipulator_decentralised-model-free.json",
        "manipulator_decentralised-model-free.png",
        "manipulator_joint-linear-smc.json",
        "manipulator_joint-linear-smc.png",
        "report.md",
    ]
    assert json.loads((tmp_path / "manipulator_joint-linear-smc.json").read_text()) == smc
    assert "| decentralised-model-free | 1 |" in (tmp_path / "report.md").read_text()


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (("run", "pendulum"), "TARGET must be an experiment file (.toml) or one of manipulator; got 'pendulum'"),
        (("run", "manipulator", "--controller", "pid"), "--controller must be one of decentralised-model-free"),
        (("run", "manipulator", "--payload-change", "heavy"), "--payload-change must be KG@T"),
        (("run", "manipulator", "--payload-change", "-1@5"), "--payload-change must be KG@T"),
        (("run", "manipulator", "--Ts", "0"), "--Ts must be > 0; got 0"),
        (("run", "manipulator", "--Ts", "1", "--T", "0.5"), "--T must be at least one sample period --Ts = 1; got 0.5"),
        (("run", "manipulator", "--model-scale", "-0.7"), "--model-scale must be > 0; got -0.7"),
    ],
)
def test_bad_run_arguments_print_one_line_and_exit_2(arguments: tuple[str, ...], message: str) -> None:
    run = fotsm_cli(*arguments)
    assert run.returncode == 2 and run.stdout == ""
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0]


def test_per_joint_state_is_kept_and_reset() -> None:
    controller = manipulator_experiment("decentralised-model-free").controller.replace(k_eta=[40.0, 60.0])
    x = np.array([1.0, 1.5, 0.0, 0.0])
    for k in range(50):
        controller.step(k * 1e-3, x)
    assert np.all(np.abs(controller.weights(1)) > 0) and np.all(np.abs(controller.weights(2)) > 0)
    assert controller.s.shape == (2,) and np.all(np.isfinite(controller.s))
    controller.reset()
    assert np.all(controller.weights(2) == 0)
    with pytest.raises(ConfigurationError, match=r"joint must be in 1..2; got 3"):
        controller.weights(3)


def test_a_non_finite_measurement_is_reported_with_the_tracking_errors() -> None:
    controller = manipulator_experiment("multi-joint-model-based").controller
    with pytest.raises(fotsm.NonFiniteError, match=r"controller's input is not finite at t = 0 s.*tracking errors"):
        controller.step(0.0, np.array([np.nan, 1.5, 0.0, 0.0]))


def test_manipulator_options_are_refused_for_an_experiment_file(tmp_path) -> None:  # type: ignore[no-untyped-def]
    source = tmp_path / "case.toml"
    source.write_text("")
    run = subprocess.run(
        [sys.executable, "-c", "from fotsm.cli.main import main; main()", "run", str(source), "--payload-change", "1@2"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert run.returncode == 2
    assert run.stderr.strip() == "error: --payload-change applies only to the built-in manipulator experiment, not to a file"


def test_a_run_of_one_controller_keeps_the_others_results_and_says_so(tmp_path: Path) -> None:
    """A run of one controller from another start rewrites that controller's figure, record and
    table, and keeps an earlier run's other controllers, their files untouched and their rows
    in report.md under their own setting; stderr names them."""
    first = fotsm_cli("run", "manipulator", "--controller", "joint-linear-smc", "--T", "3", "--out", str(tmp_path))
    assert first.returncode == 0, first.stderr
    kept = {
        name: (tmp_path / name).read_bytes() for name in ("manipulator_joint-linear-smc.png", "manipulator_joint-linear-smc.json")
    }
    run = fotsm_cli(
        "run",
        "manipulator",
        "--controller",
        "decentralised-model-free",
        "--x0",
        "3,2.5",
        "--T",
        "5",
        "--out",
        str(tmp_path),
        "--json",
    )
    assert run.returncode == 0, run.stderr
    record = json.loads(run.stdout)
    assert record["x0"] == [3.0, 2.5, 0.0, 0.0]
    first_joint, second_joint = record["controllers"][0]["joints"]
    assert (
        2.3 < first_joint["convergence_time"] < 2.6 and second_joint["convergence_time"] < first_joint["convergence_time"]
    )  # docs/claims.md: 2.46 s
    assert {name: (tmp_path / name).read_bytes() for name in kept} == kept
    assert "keeps the results of earlier runs of joint-linear-smc (manipulator_joint-linear-smc.json), untouched" in run.stderr
    report = (tmp_path / "report.md").read_text()
    assert "## This run: decentralised-model-free" in report and "q(0) = (3, 2.5) rad at rest" in report
    assert "## An earlier run: joint-linear-smc" in report and "q(0) = (1, 1.5) rad at rest" in report
    assert "| joint-linear-smc | 1 |" in report and "![joint-linear-smc](manipulator_joint-linear-smc.png)" in report


def test_the_text_output_names_the_window_of_the_errors(tmp_path: Path) -> None:
    run = fotsm_cli(
        "run", "manipulator", "--controller", "decentralised-model-free", "--x0", "3,2.5", "--T", "4", "--out", str(tmp_path)
    )
    assert run.returncode == 0, run.stderr
    assert re.fullmatch(
        r"decentralised-model-free: max tracking error over t >= 2 s \S+ rad; t_conv of each joint's error < 0.001 rad: 2\.4\d\d s, 1\.\d+ s\n",
        run.stdout,
    ), run.stdout


def test_the_initial_state_is_angles_or_angles_and_velocities() -> None:
    assert initial_state([3, 2.5]) == (3.0, 2.5, 0.0, 0.0)
    assert initial_state([3, 2.5, 0.1, -0.1]) == (3.0, 2.5, 0.1, -0.1)
    with pytest.raises(
        ConfigurationError, match=r"x0 must give the 2 joint angles \(at rest\) or the 2 angles and 2 velocities; got 3 values"
    ):
        initial_state([1, 2, 3])
