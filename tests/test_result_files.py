"""What a run gives to look at and to keep: `SimulationResult.plot()`, `.to_pandas()`,
`.to_parquet()`, `.to_csv()`; a tracking run's q_d and error columns; the command beside the
applied u and the actuator's limits; `fotsm run`'s sliding.png and its trajectory choice."""

import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import fotsm
from fotsm.errors import ConfigurationError
from fotsm.simulation.figures import control_figure, sliding_figure, states_figure
from helpers import CASE2_FILE, fotsm_cli

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def case2() -> fotsm.SimulationResult:
    return fotsm.simulate(fotsm.paper_case(2), T=2.0)


@pytest.fixture(scope="module")
def limited() -> fotsm.SimulationResult:
    experiment = fotsm.paper_case(2).replace(actuator=fotsm.ActuatorModel(u_max=3.0, rate_limit=200.0))
    return fotsm.simulate(experiment, T=2.0)


@pytest.fixture(scope="module")
def tracking() -> fotsm.SimulationResult:
    return fotsm.simulate(fotsm.manipulator_experiment("decentralised-model-free"), T=2.0)


def test_the_files_hold_every_column(case2: fotsm.SimulationResult, tmp_path: Path) -> None:
    case2.to_parquet(tmp_path / "run.parquet")
    case2.to_csv(tmp_path / "run.csv")
    table = pq.read_table(tmp_path / "run.parquet")
    assert table.column_names == list(case2.columns()) == ["t", "x1", "x2", "u", "s", "network_output", "weight_norm"]
    for name, values in case2.columns().items():
        assert np.array_equal(table.column(name).to_numpy(), values), name  # Parquet keeps every bit
    assert table.schema.metadata[b"Ts"] == repr(case2.Ts).encode()
    text = np.loadtxt(tmp_path / "run.csv", delimiter=",", skiprows=1)
    assert text.shape == (case2.t.size, 7) and np.allclose(text[:, 3], case2.u, rtol=1e-11, atol=1e-300)


def test_to_pandas_is_indexed_by_time(case2: fotsm.SimulationResult, monkeypatch: pytest.MonkeyPatch) -> None:
    frame = case2.to_pandas()
    assert frame.index.name == "t" and list(frame.columns) == ["x1", "x2", "u", "s", "network_output", "weight_norm"]
    assert np.array_equal(frame["s"].to_numpy(), case2.s)
    monkeypatch.setitem(sys.modules, "pandas", None)  # as if pandas were not installed
    with pytest.raises(ConfigurationError, match=r"^to_pandas\(\) needs pandas, which is not installed: pip install pandas$"):
        case2.to_pandas()


def test_a_tracking_run_has_the_reference_and_the_errors(tracking: fotsm.SimulationResult) -> None:
    columns = tracking.columns()
    assert list(columns)[:9] == ["t", "q1", "q2", "dq1", "dq2", "q1_d", "q2_d", "e_q1", "e_q2"]
    reference = tracking.reference.sample(tracking.t)
    assert np.array_equal(columns["q2_d"], reference[:, 1])
    assert np.array_equal(columns["e_q1"], tracking.x[:, 0] - reference[:, 0])
    figure = states_figure(tracking, "arm")
    top, bottom = figure.axes
    assert top.get_ylabel() == "angle error (rad)" and [line.get_label() for line in top.lines[:2]] == ["e_q1", "e_q2"]
    assert bottom.get_ylabel() == r"$\max_i |e_i|$"
    with pytest.raises(ConfigurationError, match="tracks no reference"):
        _ = fotsm.simulate(fotsm.paper_case(2), T=0.1).errors


def test_the_control_figure_shows_the_command_and_the_limits(limited: fotsm.SimulationResult, case2) -> None:
    assert np.array_equal(limited.input_limits, [[-3.0], [3.0]]) and case2.input_limits is None
    command = limited.signal("u_command")
    assert np.max(np.abs(command)) > 3.0 >= np.max(np.abs(limited.u))  # the law asks for more than the actuator gives
    axis = control_figure(limited, "limited").axes[0]
    labels = [line.get_label() for line in axis.lines]
    assert labels[:2] == ["u applied", "u commanded"] and labels.count("actuator limits") == 1
    levels = sorted(line.get_ydata()[0] for line in axis.lines if line.get_linestyle() == "-.")
    assert levels == [-3.0, 3.0]
    assert [line.get_label() for line in control_figure(case2, "ideal").axes[0].lines] == ["u"]


def test_the_sliding_figure_and_plot(case2: fotsm.SimulationResult, tracking: fotsm.SimulationResult) -> None:
    top, bottom = sliding_figure(case2, "s").axes
    assert np.array_equal(top.lines[0].get_ydata(), case2.s) and bottom.get_yscale() == "log"
    assert [line.get_label() for line in sliding_figure(tracking, "s").axes[0].lines[:2]] == ["s1", "s2"]
    figure = case2.plot()
    assert len(figure.axes) == 4 and figure.axes[0].get_title() == case2.name


def test_fotsm_run_writes_the_trajectory_as_asked(tmp_path: Path, capsys, monkeypatch) -> None:
    file = tmp_path / "case2.toml"
    file.write_text(CASE2_FILE)
    out = tmp_path / "out"
    code, _, err = fotsm_cli(capsys, monkeypatch, "run", str(file), "--out", str(out))
    assert code == 0 and {"states.png", "sliding.png", "control.png", "trajectory.csv"} <= {p.name for p in out.iterdir()}
    code, _, err = fotsm_cli(capsys, monkeypatch, "run", str(file), "--out", str(out), "--trajectory", "parquet")
    assert code == 0 and f"removed {out / 'trajectory.csv'}: an earlier run's trajectory" in err
    assert not (out / "trajectory.csv").exists() and pq.read_table(out / "trajectory.parquet").num_rows == 3001
    code, _, err = fotsm_cli(capsys, monkeypatch, "run", str(file), "--out", str(out), "--trajectory", "none")
    assert code == 0 and not any(p.name.startswith("trajectory") for p in out.iterdir())
    code, _, err = fotsm_cli(capsys, monkeypatch, "run", str(file), "--trajectory", "hdf5")
    assert code == 2 and err == "error: trajectory must be one of 'csv', 'parquet', 'none'; got 'hdf5'\n"
