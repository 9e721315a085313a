"""The continuous twisting algorithm: samples by hand, finite-time convergence, the integral term
that takes over the disturbance, bounds on s and u, refused inputs, and every path a kind gets
from its declaration with no further edit (files, controller files, sweeps, tuning, compare)."""

import math
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.catalog.controllers import REGISTRY, build_controller
from fotsm.catalog.plants import builtin_plant
from fotsm.controllers import ContinuousTwistingController, LinearSlidingModeController, continuous_twisting_gains
from fotsm.errors import ConfigurationError, NonFiniteError, SingularInputGainError
from fotsm.files.controller_file import load_controller, save_controller
from fotsm.files.experiment_file import load_experiment
from fotsm.kernels.status import Status
from fotsm.manifold import sig_power
from fotsm.metrics import convergence_time, max_jump, reaching_time
from fotsm.simulation.batch import STATUS, T_CONV, BatchRun
from fotsm.studies.compare.design import comparison_plant, matched_design
from fotsm.studies.sweep.execution import InlineExecutor
from fotsm.studies.sweep.run import prepare_sweep, run_sweep
from fotsm.studies.sweep.store import read_results
from fotsm.studies.tune import prepare_tune, run_tune
from helpers import fotsm_cli

TS = 1e-3
GAINS = dict(zip(("k1", "k2", "k3", "k4"), continuous_twisting_gains(3.0), strict=True))


def cubic(t: float, x: np.ndarray) -> float:
    return x[-1] ** 3


def twisting(**changes: object) -> ContinuousTwistingController:
    design = dict(c=[], **GAINS, f=cubic, b=2.0, Ts=TS) | changes
    return ContinuousTwistingController(**design)  # type: ignore[arg-type]


def test_the_usual_gains() -> None:
    assert continuous_twisting_gains(8.0) == pytest.approx((7 * 4.0, 5 * math.sqrt(8.0), 2.3 * 8.0, 1.1 * 8.0))


def test_two_samples_by_hand_in_second_order() -> None:
    controller, x = twisting(), np.array([0.5, -0.4])
    k1, k2, k3, k4 = GAINS.values()
    eta = -TS * (k3 - k4)  # sgn(0.5) = 1, sgn(-0.4) = -1
    v = -k1 * 0.5 ** (1 / 3) + k2 * math.sqrt(0.4) + eta
    assert controller.step(0.0, x) == pytest.approx((0.4**3 + v) / 2.0, rel=1e-13)
    eta -= TS * (k3 - k4)
    assert controller.step(TS, x) == pytest.approx((0.4**3 - k1 * 0.5 ** (1 / 3) + k2 * math.sqrt(0.4) + eta) / 2.0, rel=1e-13)
    assert controller.s == 0.5 and controller.signal("eta") == pytest.approx(eta, rel=1e-13)
    assert controller.state_names == ("eta",) and controller.n_states == 2


def test_one_sample_by_hand_in_third_order() -> None:
    """sigma = x2 + c x1, sigma' = x3 + c x2, and u cancels f and c x3 (the state's part of sigma'')."""
    controller, x = twisting(c=[2.0]), np.array([0.3, -0.5, 0.2])
    k1, k2, k3, k4 = GAINS.values()
    sigma, rate = -0.5 + 2 * 0.3, 0.2 + 2 * -0.5
    eta = -TS * (k3 * np.sign(sigma) + k4 * np.sign(rate))
    v = -k1 * sig_power(sigma, 1 / 3) - k2 * sig_power(rate, 0.5) + eta
    assert controller.step(0.0, x) == pytest.approx((-(0.2**3) - 2 * 0.2 + v) / 2.0, rel=1e-13)
    assert controller.s == pytest.approx(sigma, rel=1e-15) and controller.n_states == 3


def test_step_and_the_compiled_engine_run_the_same_law() -> None:
    plant = fotsm.ChainSystem(2, f=cubic, b=2.0)
    controller = twisting()
    result = fotsm.simulate(fotsm.Experiment(plant, controller, [1.0, 0.0], 0.2))
    controller.reset()
    x = np.array([1.0, 0.0])
    for k in range(20):
        u = controller.step(k * TS, x)
        assert u == result.u[k]
        x = plant.integrate(k * TS, x, u, TS)


def tolerance_times(experiment: fotsm.Experiment) -> list[float]:
    result = fotsm.simulate(experiment)
    return [convergence_time(result.t, result.x, tol) for tol in (1e-2, 1e-3, 1e-4, 1e-5)]


def test_finite_time_convergence_against_a_lipschitz_disturbance() -> None:
    """On the paper's plant (d = 0.1 sin 20 t, |d'| <= 2 < L = 3) x reaches every tolerance down to
    1e-5 within 0.15 s of reaching 1e-2: the times level off, where the super-twisting law on a
    linear surface pays ln(10)/2 s per decade for the surface's pole -2."""
    plant = builtin_plant("paper-2nd-order")
    twisting_times = tolerance_times(
        fotsm.Experiment(plant, build_controller("continuous-twisting", plant, 1e-4, **GAINS), [1.0, 0.0], 6.0)
    )
    assert all(math.isfinite(t) for t in twisting_times) and twisting_times[-1] - twisting_times[0] < 0.15
    surface = build_controller("super-twisting", plant, 1e-4, poles=[-2], k1=2.5, k2=3.3)
    surface_times = tolerance_times(fotsm.Experiment(plant, surface, [1.0, 0.0], 6.0))
    assert surface_times[2] - surface_times[1] == pytest.approx(math.log(10) / 2, rel=0.05)


def test_the_integral_term_takes_over_the_disturbance_and_u_stays_continuous() -> None:
    """With a constant d = 0.7 and no model error, eta tends to -d (within its step per sample); |u| is bounded by the gains
    and x(0), and u moves by far less per sample than a sgn law at the same gain, which switches
    by 2 k4 at every sample."""
    plant = fotsm.ChainSystem(2, d=0.7)
    controller = build_controller("continuous-twisting", plant, 1e-4, **GAINS, f=0.0, b=1.0)
    result = fotsm.simulate(fotsm.Experiment(plant, controller, [0.5, 0.0], 4.0))
    tail = result.t >= 3.0
    eta, step = result.signal("eta")[tail], 1e-4 * (GAINS["k3"] + GAINS["k4"])  # eta moves by up to Ts (k3 + k4) a sample
    assert abs(np.mean(eta) + 0.7) < step and np.max(np.abs(eta + 0.7)) < 2 * step
    assert np.max(np.abs(result.s[tail])) < 1e-6 and reaching_time(result.t, result.s, 1e-3) < 2.0
    k1, k2 = GAINS["k1"], GAINS["k2"]
    assert np.max(np.abs(result.u)) < k1 * 0.5 ** (1 / 3) + k2 + 0.7 + 1.0
    sgn_law = LinearSlidingModeController([], K=GAINS["k4"], f=0.0, b=1.0, Ts=1e-4)
    switching = fotsm.simulate(fotsm.Experiment(fotsm.ChainSystem(1, d=0.7), sgn_law, [0.0], 1.0))
    assert max_jump(result.u[tail]) < 0.05 * max_jump(switching.u[switching.t >= 0.5])


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"k1": 0.0}, "k1 must be > 0; got 0"),
        ({"k4": -1.0}, "k4 must be > 0; got -1"),
        ({"initial_eta": math.nan}, "initial_eta must be finite"),
        ({"c": [-2.0]}, r"c = \[-2.0\] is not Hurwitz"),
        ({"Ts": 0.0}, "Ts must be > 0"),
        ({"k5": 1.0}, "ContinuousTwistingController: got an unexpected keyword argument 'k5'; it takes c, k1, k2, k3, k4"),
    ],
)
def test_bad_parameters_are_named(changes: dict, message: str) -> None:
    with pytest.raises(ConfigurationError, match=message):
        twisting(**changes)


def test_a_missing_gain_is_named() -> None:
    with pytest.raises(ConfigurationError, match="missing a required argument: 'k4'"):
        ContinuousTwistingController([], k1=1.0, k2=1.0, k3=1.0, f=0.0, Ts=TS)


@pytest.mark.parametrize(
    ("plant", "params", "message"),
    [
        (fotsm.ChainSystem(1), {}, "needs a plant of order >= 2 .* the plant has 1 state"),
        ("paper-3rd-order", {"c": [1.0, 2.0]}, r"sigma = x_\(n-1\) \+ c\^T x of a plant with 3 states needs 1 gains"),
        ("paper-3rd-order", {}, "give exactly one of c or poles"),
        ("paper-2nd-order", {"alpha": 0.5}, "unknown parameter.* alpha for controller 'continuous-twisting'; allowed: b, c, f"),
        ("paper-2nd-order", {"k1": None}, "k1 must be a real number"),
    ],
)
def test_the_catalog_refuses_what_does_not_fit(plant: object, params: dict, message: str) -> None:
    target = builtin_plant(plant) if isinstance(plant, str) else plant
    with pytest.raises(ConfigurationError, match=message):
        build_controller("continuous-twisting", target, TS, **(GAINS | params))


def test_a_vanishing_input_gain_and_a_non_finite_state_are_reported() -> None:
    with pytest.raises(SingularInputGainError, match="continuous twisting law divides by b"):
        twisting(b=0.0).step(0.0, [0.1, 0.2])
    with pytest.raises(NonFiniteError, match="input is not finite"):
        twisting().step(0.0, [math.nan, 0.2])


FILE = """
[system]
builtin = "paper-2nd-order"
x0 = [1.0, 0.0]
[controller]
kind = "continuous-twisting"
k1 = 13.7
k2 = 8.3
k3 = 6.3
k4 = 3.0
[simulation]
Ts = 1e-3
T = 3.0
"""

SWEPT = (
    FILE
    + """
[sweep]
trajectories = 6
seed = 1
tolerance = 1e-2
exact = true
[sweep.controller.k3]
distribution = "uniform"
low = 5.0
high = 8.0
[sweep.system.x0]
distribution = "uniform"
low = -1.0
high = 1.0
"""
)


def test_an_experiment_file_runs_it_and_refuses_a_bad_key(tmp_path: Path, capsys, monkeypatch) -> None:
    path = tmp_path / "twisting.toml"
    path.write_text(FILE)
    _, experiment = load_experiment(path)
    assert isinstance(experiment.controller, ContinuousTwistingController)
    result = fotsm.simulate(experiment)
    assert convergence_time(result.t, result.x, 1e-3) < 2.0
    path.write_text(FILE.replace("k4 = 3.0", 'k4 = "three"'))
    code, _, err = fotsm_cli(capsys, monkeypatch, "run", str(path), "--out", str(tmp_path / "out"))
    assert code == 2 and "controller.k4 must be a valid number; got 'three'" in err
    path.write_text(FILE.replace("k4 = 3.0", "k4 = 3.0\nbeta = [1, 2]"))
    code, _, err = fotsm_cli(capsys, monkeypatch, "run", str(path), "--out", str(tmp_path / "out"))
    assert (
        code == 2 and "unknown parameter(s) beta for controller 'continuous-twisting'; allowed: b, c, f, initial_eta, k1" in err
    )


def test_a_controller_file_restores_it_exactly(tmp_path: Path) -> None:
    controller = build_controller("continuous-twisting", builtin_plant("paper-3rd-order"), TS, poles=[-2], **GAINS)
    x = np.array([0.4, -0.2, 0.1])
    for k in range(30):
        controller.step(k * TS, x)
    save_controller(controller, tmp_path / "twisting.json")
    restored = load_controller(tmp_path / "twisting.json", ContinuousTwistingController)
    np.testing.assert_array_equal(restored.state, controller.state)
    assert restored.step(0.5, x) == controller.step(0.5, x)


def test_a_sweep_varies_its_gains_and_equals_simulate_row_by_row(tmp_path: Path) -> None:
    path = tmp_path / "sweep.toml"
    path.write_text(SWEPT)
    prepared = prepare_sweep(path, tmp_path / "out")
    run_sweep(prepared, InlineExecutor())
    rows = read_results(tmp_path / "out")
    assert len(rows["t_conv"]) == 6 and np.all(np.isfinite(rows["t_conv"]))
    _, experiment = load_experiment(path)
    for k3, x1, x2, t_conv in zip(rows["controller.k3"], rows["system.x0_1"], rows["system.x0_2"], rows["t_conv"], strict=True):
        controller = experiment.controller.replace(k3=float(k3))
        result = fotsm.simulate(experiment.replace(controller=controller, x0=[x1, x2]))
        assert t_conv == convergence_time(result.t, result.x, 1e-2)
    with pytest.raises(
        ConfigurationError, match=r"sweep.controller.f: f is not a number .* may vary are c, poles, k1, k2, k3, k4"
    ):
        prepare_sweep(_written(tmp_path, SWEPT.replace("sweep.controller.k3]", "sweep.controller.f]")), tmp_path / "f")
    with pytest.raises(ConfigurationError, match=r"sweep\.network\.width: controller 'continuous-twisting' has no network"):
        prepare_sweep(_written(tmp_path, SWEPT.replace("sweep.controller.k3]", "sweep.network.width]")), tmp_path / "w")


def _written(folder: Path, text: str) -> Path:
    path = folder / "changed.toml"
    path.write_text(text)
    return path


def test_a_tune_chooses_its_gains(tmp_path: Path) -> None:
    tune = SWEPT.replace("exact = true\n", "").replace(
        '[sweep.controller.k3]\ndistribution = "uniform"\nlow = 5.0\nhigh = 8.0\n', ""
    ) + (
        '\n[tune]\ntrials = 3\nseed = 1\nobjectives = ["t_conv"]\nvalidation_scenarios = 6\n'
        "[tune.free.k1]\nlow = 5.0\nhigh = 30.0\n[tune.free.k3]\nlow = 4.0\nhigh = 12.0\n"
    )
    outcome = run_tune(prepare_tune(_written(tmp_path, tune), tmp_path / "tuned"), InlineExecutor())
    design = outcome.choice.trial.user_attrs["design"]
    assert set(design) == {"k1", "k3"} and 5.0 <= design["k1"] <= 30.0 and outcome.validation is not None


def test_compare_runs_it_on_every_case_with_k4_the_switching_gain() -> None:
    for case in (1, 2, 3, 4):
        design = matched_design(case, comparison_plant(case))
        (twisting_row,) = [c for c in design.contenders if c.kind == "continuous-twisting"]
        assert twisting_row.params["k4"] == pytest.approx(design.switching_gain)
        assert len(twisting_row.params["c"]) == len(fotsm.catalog.paper.paper_design(case)["beta"]) - 2
        assert REGISTRY["continuous-twisting"].needs == ("model f, b", "bound on |d'|")
    plant = comparison_plant(1)
    row = next(c for c in matched_design(1, plant).contenders if c.kind == "continuous-twisting")
    result = fotsm.simulate(fotsm.Experiment(plant, build_controller(row.kind, plant, 1e-4, **row.params), [1.0, 0.0], 3.0))
    assert convergence_time(result.t, result.x, 1e-3) < 2.0


def test_a_batch_row_converges_as_simulate_does() -> None:
    """The sweep's batch kernel runs the new law with no edit: the exact kernel's row is simulate's."""
    plant = builtin_plant("paper-2nd-order")
    experiment = fotsm.Experiment(plant, build_controller("continuous-twisting", plant, TS, **GAINS), [1.0, 0.0], 3.0)
    row = BatchRun(experiment, 1e-2, exact=True).execute(experiment.x0)[0]
    result = fotsm.simulate(experiment)
    assert row[STATUS] == Status.OK and row[T_CONV] == convergence_time(result.t, result.x, 1e-2)
