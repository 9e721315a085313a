"""Controller files: exact round trips (in another process too) and the files that are refused."""

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.errors import ControllerFileError
from fotsm.files.controller_file import load_controller, load_controller_state, save_controller

SAMPLES = 300


def closed_loop(experiment: fotsm.Experiment, controller: fotsm.SampledController, start: int, x: np.ndarray) -> list[str]:
    """u over SAMPLES samples from sample `start` and state x, as exact hex strings."""
    plant, Ts = experiment.plant, experiment.Ts
    inputs = []
    for k in range(start, start + SAMPLES):
        u = controller.step(k * Ts, x)
        inputs.append(float(u).hex())
        x = plant.integrate(k * Ts, x, u, Ts)
    return inputs


def learned(case: int) -> tuple[fotsm.Experiment, np.ndarray]:
    """Case `case` at Ts = 1e-3 after SAMPLES samples of learning, and the plant state then."""
    experiment = fotsm.paper_case(case, Ts=1e-3)
    x = experiment.x0.copy()
    for k in range(SAMPLES):
        u = experiment.controller.step(k * 1e-3, x)
        x = experiment.plant.integrate(k * 1e-3, x, u, 1e-3)
    return experiment, x


CONTINUE_IN_ANOTHER_PROCESS = """
import json, sys
import numpy as np
import fotsm
from fotsm.files.controller_file import load_controller
sys.path.insert(0, {tests!r})
from test_persistence import closed_loop
experiment = fotsm.paper_case({case}, Ts=1e-3)
controller = load_controller({path!r})
print(json.dumps(closed_loop(experiment, controller, {start}, np.array({x!r}))))
"""


@pytest.mark.parametrize("case", [1, 2])
def test_a_restored_controller_continues_bit_identically_in_another_process(case: int, tmp_path: Path) -> None:
    experiment, x = learned(case)
    path = tmp_path / "controller.json"
    save_controller(experiment.controller, path)
    script = CONTINUE_IN_ANOTHER_PROCESS.format(
        tests=str(Path(__file__).parent), case=case, path=str(path), start=SAMPLES, x=x.tolist()
    )
    elsewhere = subprocess.run([sys.executable, "-c", textwrap.dedent(script)], capture_output=True, text=True, check=True)
    here = closed_loop(experiment, experiment.controller, SAMPLES, x)
    assert json.loads(elsewhere.stdout) == here


def test_model_functions_are_given_again_and_checked(tmp_path: Path) -> None:
    manifold = fotsm.FOTSMManifold([10, 7], alphas=["9/23", "9/16"])
    network = fotsm.RBFNetwork.evenly_spaced(3, 4, (-2.0, 2.0), width=0.7)
    original = fotsm.ModelBasedController(
        manifold,
        network,
        f=lambda t, x: x[1] ** 3,
        b=lambda x, t: 2.0 + np.cos(x[0]),
        k_eta=3.0,
        gamma=50.0,
        Ts=1e-3,
        derivative=fotsm.FilteredDifference(0.01),
        initial_u2=0.1,
        initial_weights=[0.1, 0.0, -0.1, 0.2],
    )
    for k in range(50):
        original.step(k * 1e-3, [1.0 - k * 1e-3, -0.1])
    path = tmp_path / "model_based.json"
    save_controller(original, path)
    with pytest.raises(ControllerFileError, match=r"saved with b = .*<lambda>, a function, which a file cannot hold"):
        load_controller(path, f=lambda t, x: x[1] ** 3)
    with pytest.raises(ControllerFileError, match="the model function\\(s\\) f, b differ from the saved ones"):
        load_controller(path, f=lambda t, x: 1.01 * x[1] ** 3, b=lambda x, t: 2.0 + np.cos(x[0]))
    with pytest.raises(ControllerFileError, match="no model function g to give for this controller; it asks for: b, f"):
        load_controller(path, g=np.sin)
    restored = load_controller(path, fotsm.ModelBasedController, f=lambda t, x: x[1] ** 3, b=lambda x, t: 2.0 + np.cos(x[0]))
    np.testing.assert_array_equal(restored.state, original.state)
    for k in range(50, 100):
        x = [1.0 - k * 1e-3, -0.1 + k * 1e-4]
        assert restored.step(k * 1e-3, x) == original.step(k * 1e-3, x)
    restored.reset()
    original.reset()
    np.testing.assert_array_equal(restored.state, original.state)


def test_load_state_refuses_another_controller_network_size_or_tuning(tmp_path: Path) -> None:
    experiment, _ = learned(2)
    path = tmp_path / "model_free.json"
    save_controller(experiment.controller, path)
    manifold = experiment.controller.manifold
    with pytest.raises(ControllerFileError, match="holds a ModelFreeController, not a ModelBasedController"):
        load_controller(path, fotsm.ModelBasedController)
    with pytest.raises(ControllerFileError, match="holds a ModelFreeController, not a ModelBasedController"):
        load_controller_state(fotsm.paper_case(1, Ts=1e-3).controller, path)
    bigger = fotsm.ModelFreeController(manifold, fotsm.RBFNetwork.evenly_spaced(3, 7), k_eta=40, gamma=50, chi=5, Ts=1e-3)
    with pytest.raises(
        ControllerFileError, match=r"saved state \(9 entries: .*W5\) does not fit .*\(11 entries: .*W7\); .*another network size"
    ):
        load_controller_state(bigger, path)
    retuned = experiment.controller.replace(gamma=20.0)
    with pytest.raises(ControllerFileError, match=r"gamma: 50\.0 in the file, 20\.0 here"):
        load_controller_state(retuned, path)
    fresh = experiment.controller.replace()
    load_controller_state(fresh, path)
    np.testing.assert_array_equal(fresh.state, experiment.controller.state)


def test_corrupt_edited_newer_and_foreign_files_are_refused(tmp_path: Path) -> None:
    experiment, _ = learned(2)
    path = tmp_path / "controller.json"
    save_controller(experiment.controller, path)
    text = path.read_text()
    document = json.loads(text)

    def refused(content: str, message: str) -> None:
        bad = tmp_path / "bad.json"
        bad.write_text(content)
        with pytest.raises(ControllerFileError, match=message):
            load_controller(bad)

    refused(text[: len(text) // 2], "is not a complete controller file \\(truncated")
    refused(text.replace('"k_eta": 40.0', '"k_eta": 41.0'), "checksum does not match the contents: the file was edited")
    refused(json.dumps({**document, "version": 2}), "format version 2, written by a newer fotsm; this one reads version 1")
    refused(json.dumps({"format": "something else"}), "is not a fotsm controller file")
    refused(json.dumps({key: value for key, value in document.items() if key != "probes"}), "lacks probes")
    with pytest.raises(ControllerFileError, match=r"cannot read the controller file .*missing\.json"):
        load_controller(tmp_path / "missing.json")


class Opaque(fotsm.SampledController):
    """A user's controller with a parameter that a file cannot hold."""

    def __init__(self, base: fotsm.SampledController, tag: object) -> None:
        super().__init__(Ts=base.Ts, n_states=base.n_states, parts=base.law_parts(), config={"Ts": base.Ts, "tag": tag})


def test_a_parameter_that_no_file_can_hold_is_named(tmp_path: Path) -> None:
    opaque = Opaque(fotsm.paper_case(2, Ts=1e-3).controller, object())
    with pytest.raises(ControllerFileError, match="Opaque: its parameter 'tag' is a object, which a controller file cannot hold"):
        save_controller(opaque, tmp_path / "opaque.json")
    assert not (tmp_path / "opaque.json").exists()


def test_a_learned_joint_space_controller_round_trips(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """References and the nominal manipulator model are saved as numbers and rebuilt."""
    from fotsm.studies.manipulator import manipulator_experiment

    experiment = manipulator_experiment("multi-joint-model-based", model_scale=0.7)
    controller, plant, x = experiment.controller, experiment.plant, experiment.x0.copy()
    for k in range(100):
        u = np.array(controller.step(k * controller.Ts, x)).copy()
        x = plant.integrate(k * controller.Ts, x, u, controller.Ts)
    path = tmp_path / "arm.json"
    save_controller(controller, path)
    restored = fotsm.load_controller(path)
    np.testing.assert_array_equal(restored.state, controller.state)
    np.testing.assert_array_equal(np.array(restored.step(0.1, x)), np.array(controller.step(0.1, x)))


V1_FILES = sorted((Path(__file__).parent / "data" / "controller_files_v1").glob("*.json"))


@pytest.mark.parametrize("path", V1_FILES, ids=lambda path: path.stem)
def test_files_written_before_the_codec_table_still_load(path: Path, tmp_path: Path) -> None:
    """Files saved by the isinstance-ladder encoder (format version 1) load, pass their probes,
    and are written again unchanged."""
    restored = fotsm.load_controller(path)
    again = tmp_path / path.name
    save_controller(restored, again)
    assert json.loads(again.read_text()) == json.loads(path.read_text())


KIND_FILES = sorted((Path(__file__).parent / "data" / "controller_files_kinds").glob("*.json"))


@pytest.mark.parametrize("path", KIND_FILES, ids=lambda path: path.stem)
def test_files_of_every_kind_written_before_declarations_still_load(path: Path, tmp_path: Path) -> None:
    """A file of every kind (`tests/kinds.py`, and two with real-loop options) as fotsm wrote it
    before each kind's parameters were declared once: it loads, passes its probes, and is
    written again byte for byte."""
    restored = fotsm.load_controller(path)
    again = tmp_path / path.name
    save_controller(restored, again)
    assert again.read_text() == path.read_text()
