"""C export of the real-loop options: Levant's differentiator, the filtered difference, the
regularised power and anti-windup (clamping, back-calculation), alone and combined, for every
law that takes them (the paper's four kinds; the joint-space laws, which take the estimators and
the regularisation; Feng's law, which takes the filtered difference).

Each runs a closed loop with a noisy sensor and a saturating actuator (`fotsm.Sensor`,
`fotsm.Actuator`), Python's `step()` driving the plant and the C step fed the same
measurements: in double precision u and the whole state (Levant's z, the estimator's memory,
the limited integrator or filter, W) are bit-identical at every sample, and `closed_loop` (the
C controller in its own loop) is the engine's run to the last bit; random excursions around
the origin (inside the regularisation width) are bit-identical too. In single precision the C
keeps its own float state, so it is held to the stated tolerances instead.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.catalog.controllers import build_controller
from fotsm.controllers.paper.linear_case import with_linear_manifold
from fotsm.export import c_files, toolchains
from fotsm.export.verify import closed_loop, compare, load_c_controller, random_excursions, trajectory_samples
from fotsm.kernels.status import Status
from fotsm.studies.compare.design import comparison_plant, matched_design
from helpers import CASE2_FILE, assert_identical, fotsm_cli

pytest.importorskip("cffi")

#: Samples of each closed loop, at Ts = 1e-3.
SAMPLES = 500
#: The regularisation width of the manifolds' powers, and the scale of the random excursions
#: around the origin that exercise its cubic inside.
WIDTH = 0.05
#: The sensor: Gaussian noise on every state.
NOISE = fotsm.SensorModel(noise_std=1e-3, seed=7)


@dataclass(frozen=True)
class Options:
    """A set of real-loop options (None: off)."""

    derivative: object = None
    width: float | None = None
    anti_windup: str | None = None

    def applied(self, controller: fotsm.SampledController, limit: float) -> fotsm.SampledController:
        """`controller` with these options, the anti-windup at the actuator's limit."""
        changes: dict[str, object] = {}
        if self.derivative is not None:
            changes["derivative"] = self.derivative
        if self.width is not None:
            joints = getattr(controller, "manifolds", None)
            if joints is None:
                changes["manifold"] = regularised_manifold(controller.manifold, self.width)  # type: ignore[attr-defined]
            else:
                changes["manifold"] = [regularised_manifold(m, self.width) for m in joints]
        if self.anti_windup is not None:
            changes["anti_windup"] = fotsm.AntiWindup(u_max=limit, method=self.anti_windup, tracking_time=0.02)
        return controller.replace(**changes)


def regularised_manifold(manifold: fotsm.FOTSMManifold, width: float) -> fotsm.FOTSMManifold:
    return fotsm.FOTSMManifold(manifold.beta, alphas=manifold.alphas, regularization=width)


LEVANT = fotsm.LevantDifferentiator(lipschitz=200.0, order=2)
FILTERED = fotsm.FilteredDifference(time_constant=0.004)
ESTIMATORS = {"levant": Options(derivative=LEVANT), "filtered": Options(derivative=FILTERED)}
SURFACE = {"regularised": Options(width=WIDTH), **ESTIMATORS}
SURFACE["levant+regularised"] = Options(derivative=LEVANT, width=WIDTH)
EVERY = {
    **SURFACE,
    "clamping": Options(anti_windup="clamping"),
    "back-calculation": Options(anti_windup="back-calculation"),
    "levant+regularised+back-calculation": Options(derivative=LEVANT, width=WIDTH, anti_windup="back-calculation"),
    "filtered+regularised+clamping": Options(derivative=FILTERED, width=WIDTH, anti_windup="clamping"),
    "levant+clamping": Options(derivative=LEVANT, anti_windup="clamping"),
}


def paper_loop(case: int, limit: float, linear: bool = False) -> Callable[[Options], fotsm.Experiment]:
    """The paper's Case `case` at Ts = 1e-3 (on the linear manifold: Remark 6), the actuator
    saturating at `limit`, with the options given."""

    def experiment(options: Options) -> fotsm.Experiment:
        run = fotsm.paper_case(case, Ts=1e-3)
        law = with_linear_manifold(run.controller) if linear else run.controller
        return run.replace(
            controller=options.applied(law, limit),
            T=SAMPLES * 1e-3,
            sensor=NOISE,
            actuator=fotsm.ActuatorModel(u_max=limit),
        )

    return experiment


def arm_loop(kind: str) -> Callable[[Options], fotsm.Experiment]:
    """The two-link arm under a joint-space law, the torques saturating at 12 N m."""

    def experiment(options: Options) -> fotsm.Experiment:
        run = fotsm.manipulator_experiment(kind, T=SAMPLES * 1e-3)
        return run.replace(
            controller=options.applied(run.controller, 12.0), sensor=NOISE, actuator=fotsm.ActuatorModel(u_max=12.0)
        )

    return experiment


def feng_loop(options: Options) -> fotsm.Experiment:
    """Feng, Han and Yu's law of `fotsm compare --case 1`, the actuator saturating at 2.5."""
    plant = comparison_plant(1)
    feng = next(c for c in matched_design(1, plant).contenders if c.kind == "feng-2014")
    law = build_controller(feng.kind, plant, 1e-3, **feng.params)
    run = fotsm.paper_case(1, Ts=1e-3)
    return fotsm.Experiment(
        plant, options.applied(law, 2.5), run.x0, SAMPLES * 1e-3, sensor=NOISE, actuator=fotsm.ActuatorModel(u_max=2.5)
    )


LOOPS: dict[str, tuple[Callable[[Options], fotsm.Experiment], dict[str, Options]]] = {
    "model-based": (paper_loop(1, 2.5), EVERY),
    "model-free": (paper_loop(2, 2.0), EVERY),
    "model-based-linear": (paper_loop(1, 2.5, linear=True), EVERY),
    "model-free-linear": (paper_loop(2, 2.0, linear=True), EVERY),
    "decentralised-model-free": (arm_loop("decentralised-model-free"), SURFACE),
    "multi-joint-model-based": (arm_loop("multi-joint-model-based"), SURFACE),
    "feng-2014": (feng_loop, {"filtered": ESTIMATORS["filtered"]}),
}
CASES = [(kind, name) for kind, (_, options) in LOOPS.items() for name in options]


def experiment_of(kind: str, name: str) -> fotsm.Experiment:
    build, options = LOOPS[kind]
    return build(options[name])


@dataclass(frozen=True)
class Lockstep:
    """Python's step() and the C step side by side in one closed loop driven by Python's u."""

    identical: int
    saturated: int
    max_u_difference: float
    max_state_difference: float


def lockstep(experiment: fotsm.Experiment, precision: str = "double") -> Lockstep:
    """Run the experiment's loop (sensor, Python's step(), actuator, plant) and step the C
    code on the same measurements; count the samples where u and the whole state are
    bit-identical and those where u is at 90% of the actuator's limit or beyond (clamping holds
    the model-free filter just below the limit)."""
    controller, plant, Ts = experiment.controller, experiment.plant, experiment.Ts
    controller.reset()
    c = load_c_controller(c_files(controller, "options", precision))
    sensor = fotsm.Sensor(experiment.sensor, plant.n_states)
    actuator = fotsm.Actuator(experiment.actuator, plant.n_inputs, Ts)
    _, high = experiment.actuator.limits(plant.n_inputs)
    x = experiment.x0.copy()
    identical = saturated = 0
    u_difference = state_difference = 0.0
    for k in range(SAMPLES):
        t = k * Ts
        measured = sensor.measure(x)
        assert c.step(t, measured) == Status.OK
        u = np.atleast_1d(controller.step(t, measured))
        identical += bool(np.array_equal(c.u, u) and np.array_equal(c.flat_state(), controller.state))
        u_difference = max(u_difference, float(np.max(np.abs(c.u - u))))
        state_difference = max(state_difference, float(np.max(np.abs(c.flat_state() - controller.state))))
        saturated += bool(np.any(np.abs(u) >= 0.9 * high))
        x = plant.integrate(t, x, actuator.apply(u), Ts)
    return Lockstep(identical, saturated, u_difference, state_difference)


@pytest.mark.parametrize(("kind", "options"), CASES)
def test_every_real_loop_option_is_bit_identical_in_a_noisy_saturated_closed_loop(kind: str, options: str) -> None:
    experiment = experiment_of(kind, options)
    run = lockstep(experiment)
    assert run.identical == SAMPLES, run
    assert run.saturated >= SAMPLES // 10, run  # the actuator's limit is reached: anti-windup acts
    exported = experiment.controller.state  # after the run: Levant's z, the filters, W have moved
    files = c_files(experiment.controller, "loop")
    loop = closed_loop(experiment, load_c_controller(files))
    assert loop.stopped < 0 and loop.max_state_difference == 0.0
    excursions = random_excursions(experiment.plant.n_states, WIDTH, Ts=experiment.Ts)
    assert_identical(compare(experiment.controller, load_c_controller(files), excursions, exported))


def test_the_option_states_are_in_the_c_state_and_move() -> None:
    experiment = experiment_of("model-free", "levant+regularised+back-calculation")
    files = c_files(experiment.controller, "named")
    names = experiment.controller.state_names
    assert names[-3:] == ("levant_z0", "levant_z1", "levant_z2")
    assert f"NAMED_S_LEVANT_Z = {len(names) - 3}," in files.header and "NAMED_S_LEVANT_Z_SIZE = 3," in files.header
    lockstep(experiment)
    moved = experiment.controller.state[-3:]
    assert np.all(moved != 0.0)
    resumed = load_c_controller(c_files(experiment.controller, "resumed"))
    assert np.array_equal(resumed.flat_state(), experiment.controller.state)  # init: the state at export


def test_without_options_the_emitted_c_has_no_option_code() -> None:
    source = c_files(fotsm.paper_case(2).controller, "plain").source
    for option in ("levant", "regularised", "limit_integrator", "anti_windup"):
        assert option not in source


#: Single precision against Python's double step(), fed the same measurements over the SAMPLES
#: samples of the transient (s mostly far from 0): the largest |u_C - u_Python| relative to the
#: actuator's limit (measured: at most 4.4e-5, the model-free law with Levant's differentiator),
#: and the largest state difference of the C controller's own closed loop from the engine's run
#: (measured: at most 4.7e-6, the model-free law with clamping).
SINGLE_U_TOLERANCE = 1e-4
SINGLE_LOOP_TOLERANCE = 1e-5


@pytest.mark.parametrize(("kind", "options"), CASES)
def test_single_precision_keeps_u_and_the_closed_loop_near_python(kind: str, options: str) -> None:
    experiment = experiment_of(kind, options)
    high = float(np.max(experiment.actuator.limits(experiment.plant.n_inputs)[1]))
    run = lockstep(experiment, "single")
    assert run.max_u_difference <= SINGLE_U_TOLERANCE * high, run
    loop = closed_loop(experiment, load_c_controller(c_files(experiment.controller, "single_loop", "single")))
    assert loop.stopped < 0
    assert loop.max_state_difference <= SINGLE_LOOP_TOLERANCE, loop


def test_joints_with_different_estimators_export_bit_identical() -> None:
    experiment = arm_loop("decentralised-model-free")(Options())
    mixed = experiment.replace(controller=experiment.controller.replace(derivative=[LEVANT, FILTERED]))
    run = lockstep(mixed)
    assert run.identical == SAMPLES, run


REAL_LOOP_FILE = CASE2_FILE.replace(
    "chi = 5\n",
    'chi = 5\nregularization = 0.05\nderivative = "levant"\nlevant_lipschitz = 200.0\nlevant_order = 2\n'
    'anti_windup = "back-calculation"\nu_max = 2.0\n',
).replace(
    "T = 3.0", "T = 1.0\n[sensor]\nnoise_std = 1e-3\ndelay = 1\nseed = 3\n[actuator]\nu_max = 2.0\ncomputation_delay = true"
)


def test_export_c_verifies_a_real_loop_experiment_file_through_its_sensor_and_actuator(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    source = tmp_path / "real_loop.toml"
    source.write_text(REAL_LOOP_FILE)
    code, out, err = fotsm_cli(capsys, monkeypatch, "export-c", str(source), "--out", str(tmp_path / "c"), "--verify", "--json")
    assert code == 0, err
    verification = json.loads(out)["verification"]
    trajectory = verification["trajectory"]
    assert verification["passed"] and trajectory["samples"] == 999  # the delayed sensor's first sample is empty
    assert trajectory["bit_identical"] == trajectory["samples"] and verification["closed_loop"]["max_state_difference"] == 0.0


#: The options all on, for the builds with other compilers and targets.
COMBINED = [
    ("model-free", "levant+regularised+back-calculation"),
    ("model-based", "filtered+regularised+clamping"),
    ("decentralised-model-free", "levant+regularised"),
    ("multi-joint-model-based", "levant+regularised"),
]


def installed(name: str) -> str:
    found = shutil.which(name)
    if found is None:
        pytest.skip(f"{name} is not installed (Debian packages clang, gcc-arm-none-eabi, gcc-arm-linux-gnueabihf, qemu-user)")
    return found


@pytest.mark.parametrize("precision", ["double", "single"])
def test_clang_compiles_the_options_without_warnings(precision: str, tmp_path: Path) -> None:
    clang = installed("clang")
    for i, (kind, options) in enumerate(COMBINED):
        files = c_files(experiment_of(kind, options).controller, f"clang{i}", precision)
        assert toolchains.build_shared(files, tmp_path / str(i), clang).is_file()


def test_the_options_build_for_a_cortex_m4_and_run_on_emulated_arm_as_on_the_host(tmp_path: Path) -> None:
    installed("arm-none-eabi-gcc")
    installed("arm-linux-gnueabihf-gcc")
    installed("qemu-arm")
    for i, (kind, options) in enumerate(COMBINED):
        experiment = experiment_of(kind, options)
        files = c_files(experiment.controller, f"arm{i}", "single")
        sizes = toolchains.build_cortex_m4(files, tmp_path / f"m4_{i}")
        assert 0 < sizes.text < 8192 and sizes.bss == 0
        samples = np.array([[t, *x] for t, x in trajectory_samples(experiment)])
        n_inputs = experiment.plant.n_inputs
        host = toolchains.run_driver(
            toolchains.build_driver(files, tmp_path / f"host{i}", toolchains.host_compiler()), samples, n_inputs
        )
        binary, qemu = toolchains.emulated_arm_driver(files, tmp_path / f"emulated{i}")
        emulated = toolchains.run_driver(binary, samples, n_inputs, qemu)
        assert host.shape == (samples.shape[0], 1 + n_inputs) and np.all(host[:, 0] == 0)
        assert np.array_equal(emulated, host)
