"""`--set section.key=value` (and `overrides=` in Python): read as TOML values, set before the
file is validated, validated like the file, named in every error they cause, kept in the copy
of the file a results folder holds; at run, sweep, tune and export-c."""

from pathlib import Path

import pytest

from fotsm.errors import ConfigurationError
from fotsm.files.experiment_file import load_experiment, parse_config, read_experiment_file
from fotsm.files.overrides import as_overrides, parse_override
from helpers import CASE2_FILE, fotsm_cli


def write(folder: Path, text: str = CASE2_FILE) -> Path:
    path = folder / "case2.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("text", "path", "value"),
    [
        ("simulation.Ts=1e-4", "simulation.Ts", 1e-4),
        ("sensor.seed=3", "sensor.seed", 3),
        ("system.x0=[2, 0]", "system.x0", [2, 0]),
        ("actuator.computation_delay=true", "actuator.computation_delay", True),
        ("controller.kind=model-based", "controller.kind", "model-based"),  # not TOML: the text itself
        ("controller.alpha=9/16", "controller.alpha", "9/16"),
        ('name="a b"', "name", "a b"),
        (
            "sweep.system.x0={distribution='uniform', low=-1, high=1}",
            "sweep.system.x0",
            {"distribution": "uniform", "low": -1, "high": 1},
        ),
    ],
)
def test_values_are_read_as_toml(text: str, path: str, value: object) -> None:
    override = parse_override(text)
    assert (override.path, override.value) == (path, value)
    assert override.text == f"--set {text}"


@pytest.mark.parametrize("text", ["simulation.Ts", "=1", "simulation.Ts=", "simulation..Ts=1", " .Ts=1"])
def test_a_malformed_override_is_refused_in_one_line(text: str) -> None:
    with pytest.raises(ConfigurationError, match=r"^--set "):
        parse_override(text)


def test_overrides_are_validated_like_the_file(tmp_path: Path) -> None:
    file = write(tmp_path)
    loaded, experiment = load_experiment(file, as_overrides(["simulation.Ts=1e-4", "sensor.seed=3", "system.x0=[2,0]"]))
    assert loaded.config.simulation.Ts == 1e-4 and loaded.config.sensor.seed == 3 and list(experiment.x0) == [2.0, 0.0]
    assert experiment.Ts == 1e-4  # the controller is built at the overridden sample period
    copy = parse_config(loaded.text)  # what a results folder keeps reruns the same experiment
    assert copy == loaded.config
    assert loaded.text.startswith("# case2.toml with --set simulation.Ts=1e-4 --set sensor.seed=3 --set system.x0=[2,0]\n")
    assert read_experiment_file(file).text == file.read_text()  # without overrides, the file's own text


@pytest.mark.parametrize(
    ("given", "message"),
    [
        (["simulation.Ts=-1"], "--set simulation.Ts=-1: simulation.Ts must be greater than 0; got -1"),
        (
            ["simulaton.Ts=1"],
            "--set simulaton.Ts=1: an experiment file has no 'simulaton'; its tables and keys: name, description",
        ),
        (["simulation.Tss=1"], "--set simulation.Tss=1: simulation: unknown field 'Tss'; allowed: Ts, T, t0"),
        (["simulation.Ts.x=1"], "--set simulation.Ts.x=1: simulation.Ts is a value (0.001), not a table"),
        (["sensor.delay=1.5"], "--set sensor.delay=1.5: sensor.delay must be a valid integer"),
        (["controller.k_eta=-1"], "case2.toml with --set controller.k_eta=-1: controller: k_eta must be > 0; got -1"),
        (["controller.kind=nope"], "--set controller.kind=nope: controller.kind must be one of"),
    ],
)
def test_an_error_an_override_causes_names_it(tmp_path: Path, given: list[str], message: str) -> None:
    with pytest.raises(ConfigurationError) as error:
        load_experiment(write(tmp_path), as_overrides(given))
    assert message in str(error.value) and "\n" not in str(error.value)


def test_the_files_own_error_still_names_the_file(tmp_path: Path) -> None:
    file = write(tmp_path, CASE2_FILE.replace("Ts = 1e-3", "Ts = -1e-3"))
    with pytest.raises(ConfigurationError, match=r"case2.toml: simulation.Ts must be greater than 0"):
        read_experiment_file(file, as_overrides(["sensor.seed=3"]))
    assert (
        read_experiment_file(file, as_overrides(["simulation.Ts=1e-3"])).config.simulation.Ts == 1e-3
    )  # an override may mend it


def test_a_mapping_of_overrides_is_named_as_python_gives_it(tmp_path: Path) -> None:
    with pytest.raises(ConfigurationError, match=r"^overrides\['simulation.T'\] = -2: simulation.T must be greater than 0"):
        read_experiment_file(write(tmp_path), as_overrides({"simulation.T": -2}))
    with pytest.raises(ConfigurationError, match=r"a list of 'section\.key=value' texts or a mapping"):
        as_overrides("simulation.T=2")  # type: ignore[arg-type]


def test_run_sweep_tune_and_export_c_take_set(tmp_path: Path, capsys, monkeypatch) -> None:
    file = write(tmp_path)
    code, out, _ = fotsm_cli(
        capsys, monkeypatch, "run", str(file), "--out", str(tmp_path / "run"), "--set", "simulation.T=1", "--json"
    )
    assert code == 0 and '"t_end": 1.0' in out
    assert (tmp_path / "run" / "experiment.toml").read_text().startswith("# case2.toml with --set simulation.T=1")
    for command in (["sweep"], ["tune"], ["export-c", "--out", str(tmp_path / "c")]):
        code, out, err = fotsm_cli(capsys, monkeypatch, *command, str(file), "--set", "simulation.Ts=0")
        assert code == 2 and out == "" and err == "error: --set simulation.Ts=0: simulation.Ts must be greater than 0; got 0\n", (
            command
        )
    code, _, err = fotsm_cli(capsys, monkeypatch, "run", "manipulator", "--set", "simulation.T=1")
    assert code == 2 and err == "error: --set applies to an experiment file, not to the built-in 'manipulator'\n"
