"""Experiment files: the paper's cases as files, `fotsm run`, and one-line errors for bad files."""

import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.errors import ConfigurationError
from fotsm.files import toml_text as _toml
from fotsm.files.experiment_file import build_experiment, parse_config
from fotsm.metrics import summarize
from fotsm.studies.reproduce import TOLERANCES
from fotsm.studies.run_file import run_experiment_file
from helpers import CASE2_FILE, fotsm_cli

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

SMALL = CASE2_FILE


@pytest.mark.parametrize("case", [1, 2, 3, 4])
def test_each_example_file_gives_the_numbers_of_fotsm_reproduce(case: int, paper_results: dict, tmp_path: Path) -> None:
    run = run_experiment_file(EXAMPLES / f"paper_case{case}.toml", tmp_path)
    reproduced = summarize(paper_results[case], TOLERANCES).as_json()  # what `fotsm reproduce` measures
    assert run.stopped is None and run.result.engine == "compiled"
    assert run.metrics.as_json() == pytest.approx(reproduced, rel=1e-12)
    written = json.loads((tmp_path / "metrics.json").read_text())
    assert written["metrics"]["t_conv_0.001"] == pytest.approx(reproduced["t_conv_0.001"], rel=1e-12)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(written["files"])


def test_the_trajectory_csv_holds_every_sample(tmp_path: Path) -> None:
    source = tmp_path / "small.toml"
    source.write_text(SMALL)
    run = run_experiment_file(source, tmp_path / "out")
    table = np.loadtxt(tmp_path / "out" / "trajectory.csv", delimiter=",", skiprows=1)
    header = (tmp_path / "out" / "trajectory.csv").read_text().splitlines()[0]
    assert header == "t,x1,x2,u,s,network_output,weight_norm" and table.shape == (3001, 7)
    np.testing.assert_allclose(table[:, 1:3], run.result.x, rtol=1e-11, atol=1e-15)


def test_a_builtin_plant_and_a_controller_model_given_as_text() -> None:
    text = SMALL.replace('order = 2\nf = "x2**3"\nd = "amplitude*sin(frequency*t)"\nb = 1\n', 'builtin = "paper-2nd-order"\n')
    text = text.replace("[system.parameters]\namplitude = 0.1\nfrequency = 20.0\n", "")
    builtin = fotsm.simulate(load_experiment_from(text))
    paper = fotsm.simulate(fotsm.paper_case(2, Ts=1e-3).replace(T=3.0))
    np.testing.assert_array_equal(builtin.x, paper.x)
    model_based = SMALL.replace('kind = "model-free"', 'kind = "model-based"').replace("k_eta = 40", "k_eta = 3")
    wrong_model = model_based.replace("chi = 5", 'f = "0.5*x2**3 - amplitude"\nb = "1.2"')
    experiment = load_experiment_from(wrong_model)
    assert experiment.controller.model_f(0.0, np.array([0.0, 2.0])) == pytest.approx(0.5 * 8 - 0.1)
    assert experiment.controller.model_b(0.0, np.array([0.0, 2.0])) == pytest.approx(1.2)


def load_experiment_from(text: str) -> fotsm.Experiment:
    return build_experiment(parse_config(text))


def test_toml_written_by_fotsm_reads_back() -> None:
    document = {
        "name": 'quote " and \\ and\nnewline, ünïcode',
        "x": [1.0, -2.5e-7, math.inf],
        "n": 3,
        "flag": True,
        "table": {"a b": 1, "nested": {"deep": [[1, 2], [3]]}, "empty": {}},
    }
    assert tomllib.loads(_toml.dumps(document)) == {k: v for k, v in document.items()} | {
        "table": {"a b": 1, "nested": {"deep": [[1, 2], [3]]}}
    }


BAD_FILES = [
    ("", "system is required"),
    ("[system\norder = 2", "not valid TOML"),
    (
        SMALL + "\n[bogus]\nx = 1\n",
        "unknown field 'bogus'; allowed: name, description, system, controller, network, simulation, metrics, sensor, actuator, sweep",
    ),
    (
        SMALL.replace("order = 2", "order = 2\nmass = 3"),
        "system: unknown field 'mass'; allowed: builtin, order, f, d, b, x0, parameters",
    ),
    (SMALL.replace("Ts = 1e-3", "Ts = -1e-3"), "simulation.Ts must be greater than 0; got -0.001"),
    (SMALL.replace("Ts = 1e-3", 'Ts = "fast"'), "simulation.Ts must be a valid number; got 'fast'"),
    (SMALL.replace("T = 3.0", "T = inf"), "simulation.T must be a finite number; got inf"),
    (SMALL.replace("x0 = [1.0, 0.0]", "x0 = [1.0]"), "system: x0 = [1.0] has 1 entries; order = 2 needs 2"),
    (SMALL.replace('kind = "model-free"', 'kind = "pid"'), "controller.kind must be one of"),
    (SMALL.replace("chi = 5", "chi = 5\nkp = 2"), "controller: unknown parameter(s) kp for controller 'model-free'"),
    (
        SMALL.replace("chi = 5", "chi = 5\nTs = 0.1"),
        "controller: Ts is not a controller parameter: the sample period is [simulation] Ts",
    ),
    (SMALL.replace("beta = [10, 7]", "beta = [10, -7]"), "is not Hurwitz"),
    (SMALL.replace("chi = 5", "chi = true"), "controller.chi must be a valid number; got True"),
    (SMALL.replace("chi = 5", "chi = 5\nlevant_order = 2.5"), "controller.levant_order must be a valid integer; got 2.5"),
    (
        SMALL.replace("chi = 5", 'chi = 5\nderivative = "kalman"'),
        "controller.derivative must be 'backward', 'filtered' or 'levant'; got 'kalman'",
    ),
    (
        SMALL.replace("chi = 5", 'chi = 5\nderivative = "levant"\nlevant_lipschitz = 3\nlevant_order = 9'),
        "controller: levant_order must be at most 5",
    ),
    (SMALL.replace("k_eta = 40\n", ""), "controller.k_eta is required"),
    (SMALL.replace("chi = 5", 'chi = 5\nanti_windup = "clamping"\nu_max = -1'), "controller: u_max must be > 0; got -1"),
    (SMALL.replace("chi = 5", "chi = 5\nmodel = 3"), "unknown parameter(s) model for controller 'model-free'; allowed: alpha,"),
    (
        SMALL.replace('f = "x2**3"', "f = \"__import__('os').system('echo hi')\""),
        "system.f = \"__import__('os').system('echo hi')\" is not allowed",
    ),
    (SMALL.replace('f = "x2**3"', 'f = "x2.__class__"'), "system.f = 'x2.__class__' is not allowed: attributes"),
    (SMALL.replace("amplitude = 0.1", "amplitude = 0.1\nunused = 2"), "system.parameters.unused is not used by f, d or b"),
    (
        SMALL.replace('order = 2\nf = "x2**3"\nd = "amplitude*sin(frequency*t)"\nb = 1\n', 'builtin = "pendulum"\n').replace(
            "[system.parameters]\namplitude = 0.1\nfrequency = 20.0\n", ""
        ),
        "system.builtin: builtin plant must be one of",
    ),
]


@pytest.mark.parametrize(("text", "message"), BAD_FILES)
def test_a_bad_file_gives_one_line_exit_2_and_no_results(text: str, message: str, tmp_path: Path, capsys, monkeypatch) -> None:
    source = tmp_path / "bad.toml"
    source.write_text(text)
    code, out, err = fotsm_cli(capsys, monkeypatch, "run", str(source), "--out", str(tmp_path / "out"))
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {source}: ") and message in lines[0], lines
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("target", "message"),
    [
        ("missing.toml", "no experiment file 'missing.toml'"),
        ("case.yaml", "TARGET must be an experiment file (.toml) or one of manipulator"),
    ],
)
def test_a_missing_or_foreign_target_is_refused(target: str, message: str, capsys, monkeypatch) -> None:
    code, _, err = fotsm_cli(capsys, monkeypatch, "run", target)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1


def test_fotsm_run_json_and_a_run_that_stops_early(tmp_path: Path, capsys, monkeypatch) -> None:
    source = tmp_path / "small.toml"
    source.write_text(SMALL.rstrip("\n"))  # the copy in the results ends with a newline all the same
    code, out, _ = fotsm_cli(capsys, monkeypatch, "run", str(source), "--out", str(tmp_path / "ok"), "--json")
    record = json.loads(out)
    assert code == 0 and record["stopped"] is None and 1.0 < record["metrics"]["t_conv_0.01"] < 2.0
    assert (tmp_path / "ok" / "experiment.toml").read_text() == SMALL.rstrip("\n") + "\n"
    source.write_text(SMALL.replace("x0 = [1.0, 0.0]", "x0 = [0.2, 2.2]"))
    code, out, err = fotsm_cli(capsys, monkeypatch, "run", str(source), "--out", str(tmp_path / "diverged"), "--json")
    record = json.loads(out)
    assert code == 1 and "the state diverged" in record["stopped"] and record["metrics"]["t_conv_0.001"] is None
    assert (tmp_path / "diverged" / "states.png").exists() and "stopped early" in err


def test_parse_errors_are_configuration_errors() -> None:
    with pytest.raises(ConfigurationError, match=r"^sweep\.system\.x0: cannot sample uniform on \[3, 2\]"):
        parse_config(SMALL + '[sweep]\ntrajectories = 4\n[sweep.system.x0]\ndistribution = "uniform"\nlow = 3\nhigh = 2\n')


def test_the_manipulator_example_file_measures_the_tracking_errors(tmp_path: Path, capsys, monkeypatch) -> None:
    example = Path(__file__).resolve().parents[1] / "examples" / "manipulator_2link.toml"
    code, out, _ = fotsm_cli(capsys, monkeypatch, "run", str(example), "--out", str(tmp_path / "arm"), "--json")
    metrics = json.loads(out)["metrics"]
    assert code == 0 and 1.0 < metrics["t_conv_0.001"] < 2.0
    assert metrics["residual_band"] < 1e-3
