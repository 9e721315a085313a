"""Every public constructor and call refuses a bad argument with a one-line `FotsmError` naming
it: each argument of each entry below, in turn, gets values of the wrong type or out of any
range (text, None, an object, a nested list, a mapping, NaN, infinity, a bool, -1, 10**30),
and the call either accepts it or raises a FotsmError, never numpy's, numba's or Python's own
TypeError, ValueError, AttributeError or OverflowError, and never hangs on a huge count."""

from __future__ import annotations

import inspect
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import fotsm
from fotsm.export import c_files, export_c, load_source
from fotsm.export.fmu import export_fmu
from fotsm.signals import reference_from_spec
from fotsm.studies.sweep.result import sweep
from fotsm.studies.tune.result import tune
from test_sweeps import SWEEP
from test_tune import TUNE

BAD: dict[str, Any] = {
    "text": "ab",
    "None": None,
    "an object": object(),
    "a nested list": [[1.0]],
    "an empty list": [],
    "a mapping": {"a": 1},
    "NaN": float("nan"),
    "infinity": float("inf"),
    "a bool": True,
    "-1": -1,
    "10**30": 10**30,
}
#: Model functions: a number is a valid constant (compiled anew for each), so only wrong types.
FUNCTION_ARGUMENTS = {"f", "b", "d"}


def entries(folder: Path) -> Iterator[tuple[str, Callable[..., Any], dict[str, Any]]]:
    """(name, callable, valid keyword arguments) of the public API."""
    case = fotsm.paper_case(2)
    plant, controller = case.plant, case.controller
    manifold = controller.manifold
    arm = fotsm.feng_two_link_arm()
    reference = reference_from_spec("feng-2002", 2)
    saved = folder / "controller.json"
    fotsm.save_controller(controller, saved)
    yield "FOTSMManifold", fotsm.FOTSMManifold, {"alpha": 0.5625, "beta": [10, 7]}
    yield "RBFNetwork.evenly_spaced", fotsm.RBFNetwork.evenly_spaced, {"dim": 3, "n_nodes": 5}
    yield "ModelFreeController", fotsm.ModelFreeController, {"manifold": manifold, "k_eta": 40, "gamma": 50, "chi": 5, "Ts": 1e-3}
    yield (
        "ModelBasedController",
        fotsm.ModelBasedController,
        {"manifold": manifold, "f": 0.0, "k_eta": 3, "gamma": 50, "Ts": 1e-3},
    )
    yield (
        "FengFOTSMController",
        fotsm.FengFOTSMController,
        {"manifold": manifold, "f": 0.0, "b": 1.0, "T": 1.0, "k_d": 2.0, "k_T": 0.1, "eta": 0.5, "Ts": 1e-3},
    )
    yield "LinearSlidingModeController", fotsm.LinearSlidingModeController, {"c": [3.0], "f": 0.0, "K": 1.0, "Ts": 1e-3}
    yield (
        "NonsingularTSMController",
        fotsm.NonsingularTSMController,
        {"beta": 2.0, "p": 5, "q": 3, "K": 1.0, "f": 0.0, "Ts": 1e-3},
    )
    yield "SuperTwistingController", fotsm.SuperTwistingController, {"c": [3.0], "k1": 3.0, "k2": 4.4, "f": 0.0, "Ts": 1e-3}
    yield (
        "DecentralisedModelFreeController",
        fotsm.DecentralisedModelFreeController,
        {"reference": reference, "manifold": manifold, "k_eta": 40, "gamma": 50, "chi": 5, "Ts": 1e-3},
    )
    yield (
        "MultiJointModelBasedController",
        fotsm.MultiJointModelBasedController,
        {"reference": reference, "model": arm, "manifold": manifold, "k_eta": [20, 10], "gamma": 50, "Ts": 1e-3},
    )
    yield "ComputedTorquePD", fotsm.ComputedTorquePD, {"reference": reference, "model": arm, "kp": 100.0, "kd": 20.0, "Ts": 1e-3}
    yield "JointLinearSMC", fotsm.JointLinearSMC, {"reference": reference, "model": arm, "lam": 5.0, "k": 10.0, "Ts": 1e-3}
    yield "SensorModel", fotsm.SensorModel, {"noise_std": 0.01, "resolution": 0.001, "delay": 1, "seed": 2, "stream": 0}
    yield "ActuatorModel", fotsm.ActuatorModel, {"u_max": 10.0, "rate_limit": 100.0, "resolution": 0.01, "time_constant": 0.01}
    yield "Sensor", fotsm.Sensor, {"model": fotsm.SensorModel(noise_std=0.01), "n_states": 2}
    yield "Actuator", fotsm.Actuator, {"model": fotsm.ActuatorModel(u_max=1.0), "n_inputs": 1, "Ts": 1e-3}
    yield "AntiWindup", fotsm.AntiWindup, {"u_max": 1.0}
    yield "BackwardDifference", fotsm.BackwardDifference, {}
    yield "FilteredDifference", fotsm.FilteredDifference, {"time_constant": 0.01}
    yield "LevantDifferentiator", fotsm.LevantDifferentiator, {"lipschitz": 10.0}
    yield "Experiment", fotsm.Experiment, {"plant": plant, "controller": controller, "x0": [1.0, 0.0], "T": 1.0}
    yield "Link", fotsm.Link, {"mass": 1.0, "length": 1.0}
    yield "PlanarManipulator", fotsm.PlanarManipulator, {"links": list(arm.links)}
    yield "ExpressionSystem", fotsm.ExpressionSystem, {"order": 2, "f": "x2", "d": "0", "b": "1"}
    yield "SinusoidallyDisturbedChain", fotsm.SinusoidallyDisturbedChain, {"order": 2}
    yield "ChainSystem", fotsm.ChainSystem, {"order": 2}
    yield "simulate", fotsm.simulate, {"experiment": case, "T": 0.01}
    yield "paper_case", fotsm.paper_case, {"case": 2}
    yield "paper_claim", fotsm.paper_claim, {"case": 2}
    yield "beta_from_poles", fotsm.beta_from_poles, {"poles": [-2, -5]}
    yield "admissible_alpha_range", fotsm.admissible_alpha_range, {"beta": [10, 7]}
    yield "manipulator_experiment", fotsm.manipulator_experiment, {"controller": "decentralised-model-free"}
    yield "check_plant", fotsm.check_plant, {"plant": plant}
    yield "check_controller", fotsm.check_controller, {"controller": controller, "plant": plant}
    yield "save_controller", fotsm.save_controller, {"controller": controller, "path": folder / "again.json"}
    yield "load_controller", fotsm.load_controller, {"path": saved}
    yield "load_controller_state", fotsm.load_controller_state, {"controller": controller.replace(), "path": saved}
    yield "load_experiment", fotsm.load_experiment, {"path": Path(__file__).parent.parent / "examples" / "paper_case2.toml"}
    yield "SampledController.step", controller.replace().step, {"t": 0.0, "x": [1.0, 0.0]}
    yield "SampledController.evaluate", controller.evaluate, {"t": 0.0, "x": [1.0, 0.0], "state": controller.state}
    yield "SampledController.signal", controller.signal, {"name": "s"}
    yield "SampledController.replace", controller.replace, {"Ts": 1e-3}
    yield "Plant.integrate", plant.integrate, {"t": 0.0, "x": [1.0, 0.0], "u": [0.0], "Ts": 1e-3, "substeps": 1}
    yield "Plant.dynamics", plant.dynamics, {"t": 0.0, "x": [1.0, 0.0], "u": [0.0]}
    yield "PlanarManipulator.mass_matrix", arm.mass_matrix, {"q": [0.1, 0.2]}
    yield "PlanarManipulator.with_parameters", arm.with_parameters, {"values": {"m1": 1.0}}
    yield "PlanarManipulator.check_parameters", arm.check_parameters, {"values": {"m1": 1.0}}
    yield "PlanarManipulator.with_payload_change", arm.with_payload_change, {"mass": 0.5, "at": 1.0}
    yield "PlanarManipulator.scaled", arm.scaled, {"factor": 0.7}
    yield "Experiment.replace", case.replace, {"T": 2.0}
    yield "export_c", export_c, {"controller": controller, "name": "ctrl", "folder": folder / "c"}
    yield "c_files", c_files, {"controller": controller, "name": "ctrl", "precision": "single"}
    yield "load_source", load_source, {"path": saved}
    yield "export_fmu", export_fmu, {"controller": controller, "name": "ctrl", "folder": folder / "fmu", "stop_time": 1.0}


def _arguments(function: Callable[..., Any]) -> list[str]:
    kinds = (inspect.Parameter.VAR_KEYWORD, inspect.Parameter.VAR_POSITIONAL)
    return [name for name, p in inspect.signature(function).parameters.items() if p.kind not in kinds]


def test_every_bad_argument_is_refused_by_a_fotsm_error(tmp_path: Path) -> None:
    raw = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a callable numba cannot compile is a warning, and fine
        for name, function, valid in entries(tmp_path):
            function(**valid)
            for argument in _arguments(function):
                for label, value in BAD.items():
                    if argument in FUNCTION_ARGUMENTS and isinstance(value, int | float) and not isinstance(value, bool):
                        continue
                    try:
                        function(**{**valid, argument: value})
                    except fotsm.FotsmError as error:
                        if "\n" in str(error):
                            raw.append(f"{name}({argument}={label}): a message of several lines")
                    except Exception as error:
                        raw.append(f"{name}({argument}={label}): {type(error).__name__}: {str(error)[:120]}")
    assert raw == [], "\n".join(raw)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: fotsm.Sensor(fotsm.SensorModel(), -1), r"n_states must be an integer >= 1; got -1"),
        (lambda: fotsm.Sensor(fotsm.SensorModel(), 0), r"n_states must be an integer >= 1; got 0"),
        (lambda: fotsm.Sensor(None, 2), r"model must be a fotsm.SensorModel; got None"),
        (lambda: fotsm.ActuatorModel(u_min=[-1, -1, -1], u_max=[1, 1]), r"actuator.u_min has 3 entries and u_max 2"),
        (
            lambda: fotsm.paper_case(2).controller.step(0, "ab"),
            r"x must be an array of shape \(2,\) \(the plant's measured states\) of real numbers; got 'ab'",
        ),
        (lambda: fotsm.paper_case(2).plant.integrate(0.0, [1.0, 0.0], [0.0], Ts="1e-3"), r"Ts must be a real number; got '1e-3'"),
        (lambda: fotsm.ChainSystem(10**30), r"order must be an integer in 1..50; got 1,000"),
    ],
)
def test_the_review_cases_name_their_argument(call: Callable[[], Any], message: str) -> None:
    with pytest.raises(fotsm.FotsmError, match=message):
        call()


def test_a_plants_own_part_is_a_model_a_controller_takes() -> None:
    _, experiment = fotsm.load_experiment(Path(__file__).parent.parent / "examples" / "sweep_case2.toml")
    manifold = fotsm.FOTSMManifold(alpha=0.5625, beta=[10, 7])
    law = fotsm.ModelBasedController(manifold, f=experiment.plant.f, b=experiment.plant.b, k_eta=3, gamma=50, Ts=1e-3)
    given = fotsm.ModelBasedController(manifold, f=lambda t, x: x[1] ** 3, k_eta=3, gamma=50, Ts=1e-3)
    x = np.array([0.5, -0.2])
    assert law.evaluate(0.1, x, law.state).u == given.evaluate(0.1, x, given.state).u


@pytest.mark.parametrize(
    ("call", "arguments", "message"),
    [
        ("sweep", {"workers": float("nan")}, r"--workers must be an integer >= 0; got nan"),
        ("sweep", {"workers": 10**30}, r"--workers must be an integer in 0..1,024"),
        ("sweep", {"scheduler": object()}, r"--scheduler must be an address such as tcp://host:8786"),
        ("sweep", {"out": object()}, r"out must be a file path"),
        ("tune", {"trials": float("nan")}, r"--trials must be an integer >= 1; got nan"),
        ("tune", {"trials": 10**30}, r"--trials must be an integer in 1..1,000,000"),
        ("tune", {"storage": object()}, r"--storage must be an optuna storage URL"),
        ("tune", {"out": [[1.0]]}, r"out must be a file path"),
    ],
)
def test_the_study_apis_refuse_bad_run_options_before_any_work(
    tmp_path: Path, call: str, arguments: dict[str, Any], message: str
) -> None:
    source = tmp_path / f"{call}.toml"
    source.write_text(SWEEP if call == "sweep" else TUNE)
    run = sweep if call == "sweep" else tune
    with pytest.raises(fotsm.FotsmError, match=message):
        run(source, **{"out": tmp_path / "out", "progress": False, **arguments})
    assert list(tmp_path.iterdir()) == [source]  # nothing written
