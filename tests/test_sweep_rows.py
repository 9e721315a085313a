"""What a sweep's rows hold: every refused row says why (plant, controller, loop model), integer
fields are not drawn from continuous distributions, grid sizes are counted before anything is
built, and a worst case reruns its own row, noise included."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.errors import ConfigurationError
from fotsm.files.experiment_file import build_experiment, parse_config, read_experiment_file
from fotsm.metrics import summarize
from fotsm.studies.sweep.execution import InlineExecutor
from fotsm.studies.sweep.run import prepare_sweep, run_sweep
from fotsm.studies.sweep.store import read_results
from helpers import CASE2_FILE, fotsm_cli
from test_sweeps import write

BASE = CASE2_FILE.replace("T = 3.0", "T = 1.0")
NOISY = (
    BASE
    + """
[sensor]
noise_std = 0.002
seed = 11
[sweep]
trajectories = 24
seed = 5
tolerance = 5e-2
worst_cases = 4
exact = true
[sweep.system.x0]
distribution = "uniform"
low = -1.5
high = 1.5
"""
)


def test_a_worst_case_of_a_noisy_sweep_reruns_its_row_bit_for_bit(tmp_path: Path) -> None:
    folder = tmp_path / "out"
    summary = run_sweep(prepare_sweep(write(tmp_path, NOISY), folder), InlineExecutor())
    rows = read_results(folder)
    assert len(summary["worst_cases"]) == 4
    for case in summary["worst_cases"]:
        loaded = read_experiment_file(folder / case["file"])
        assert loaded.config.sensor is not None and loaded.config.sensor.stream == case["trajectory"]
        result = fotsm.simulate(build_experiment(loaded.config))
        metrics = summarize(result, (5e-2,))
        row = int(np.flatnonzero(rows["trajectory"] == case["trajectory"])[0])
        found = [metrics.convergence_time(5e-2), metrics.residual_band, metrics.total_variation_rate, metrics.max_abs_u]
        assert found == [rows[name][row] for name in ("t_conv", "residual_band", "chattering", "max_abs_u")], case


def test_the_sensor_stream_keys_the_noise_of_a_run() -> None:
    experiment = build_experiment(parse_config(NOISY))
    runs = [fotsm.simulate(experiment.replace(sensor=dataclasses.replace(experiment.sensor, stream=j))) for j in (3, 3, 4)]
    assert np.array_equal(runs[0].x, runs[1].x) and not np.array_equal(runs[0].x, runs[2].x)
    with pytest.raises(ConfigurationError, match=r"sensor.stream must be an integer in 0..2\*\*53 - 1; got -1"):
        dataclasses.replace(experiment.sensor, stream=-1)


ARM = (Path(__file__).resolve().parent.parent / "examples" / "manipulator_2link.toml").read_text().replace(
    "T = 10.0", "T = 0.02"
) + (
    "[sweep]\ntrajectories = 600\n"
    "seed = 21  # draws m1 <= 0 five times: beyond mean - 3 std, which the check up front tries\n"
    '[sweep.system.parameters.m1]\ndistribution = "normal"\nmean = 1.0\nstd = 0.3333\n'
)


def test_drawn_plant_parameters_are_checked_per_row_and_refused_rows_say_why(tmp_path: Path) -> None:
    folder = tmp_path / "out"
    summary = run_sweep(prepare_sweep(write(tmp_path, ARM), folder), InlineExecutor())
    rows = read_results(folder)
    refused = rows["outcome"] == "invalid parameters"
    assert np.array_equal(refused, rows["system.parameters.m1"] <= 0) and refused.sum() == 5
    assert summary["invalid_parameters"] == int(refused.sum())
    assert all(reason.startswith("m1 = -") and "mass must be > 0" in reason for reason in rows["reason"][refused])
    assert set(rows["reason"][~refused]) == {""}
    first = int(np.flatnonzero(refused)[0])
    assert summary["first_invalid"] == {"trajectory": first, "reason": rows["reason"][first]}
    csv_rows = read_results(folder / "results.csv")  # reasons hold commas: quoted in the CSV
    assert csv_rows["reason"].tolist() == rows["reason"].tolist()


@pytest.mark.parametrize(
    ("table", "message"),
    [
        (
            '[sweep.sensor.delay]\ndistribution = "uniform"\nlow = 0\nhigh = 3',
            r"sweep.sensor.delay: delay takes whole numbers only \(delay = 1.5 is refused\); a uniform distribution",
        ),
        (
            '[sweep.sensor.seed]\ndistribution = "normal"\nmean = 10\nstd = 2',
            r"sweep.sensor.seed: seed takes whole numbers only .* a normal distribution draws fractions",
        ),
        (
            '[sweep.sensor.delay]\ndistribution = "grid"\nvalues = [0, 1.5, 2]',
            r"sweep.sensor.delay: at delay = 1.5 \(a value of its grid\): sensor.delay must be a whole number",
        ),
        (
            '[sweep.system.parameters.amplitude]\ndistribution = "uniform"\nlow = -0.5\nhigh = 0.5',
            r"sweep.system.parameters.amplitude: at amplitude = -0.5 \(the low end of its distribution\)",
        ),
    ],
)
def test_values_that_would_be_refused_in_rows_are_refused_up_front(tmp_path: Path, table: str, message: str) -> None:
    text = BASE + f"[sweep]\ntrajectories = 4\n{table}\n"
    if "amplitude" in table:
        text = text.replace('d = "amplitude*sin(frequency*t)"', 'builtin = "paper-2nd-order"')
        text = text.replace('order = 2\nf = "x2**3"\n', "").replace("b = 1\n", "").replace("frequency = 20.0\n", "")
    with pytest.raises(ConfigurationError, match=message):
        prepare_sweep(write(tmp_path, text), tmp_path / "out")
    assert not (tmp_path / "out").exists()


GRIDS = (
    BASE
    + "[sweep]\n"
    + "".join(
        f'[sweep.controller.{name}]\ndistribution = "grid"\nstart = 1\nstop = 2\nnum = 100000\n'
        for name in ("k_eta", "gamma", "chi")
    )
)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            GRIDS + '[sweep.system.x0]\ndistribution = "grid"\nstart = -1\nstop = 1\nnum = 100000\n',
            r"sweep: the grids cross to 10,000,000,000,000,000,000,000,000 points \(system.x0 \(10,000,000,000\) x "
            r"controller.k_eta \(100,000\) x .*\); a sweep runs at most 100,000,000 trajectories: give fewer grid values",
        ),
        (
            BASE + '[sweep]\n[sweep.system.x0]\ndistribution = "grid"\nstart = -1\nstop = 1\nnum = 100000\n',
            r"the grids cross to 10,000,000,000 points \(system.x0 \(10,000,000,000\)\)",
        ),
        (
            BASE + '[sweep]\ntrajectories = 3\n[sweep.controller.k_eta]\ndistribution = "grid"\nvalues = [10, 20, 30, 40]\n',
            r"sweep.trajectories = 3 is fewer than the 4 points the grids cross to .*give at least 4 trajectories",
        ),
    ],
)
def test_grid_sizes_are_counted_before_anything_is_built(tmp_path: Path, capsys, monkeypatch, text: str, message: str) -> None:
    with pytest.raises(ConfigurationError, match=message):
        prepare_sweep(write(tmp_path, text), tmp_path / "out")
    code, out, err = fotsm_cli(capsys, monkeypatch, "sweep", str(write(tmp_path, text)), "--out", str(tmp_path / "out"))
    assert (code, out, err.count("\n")) == (2, "", 1) and not (tmp_path / "out").exists()


def test_a_grid_of_vectors_is_drawn_without_building_its_points(tmp_path: Path) -> None:
    text = (
        BASE + '[sweep]\ntrajectories = 11\n[sweep.system.x0]\ndistribution = "grid"\nstart = [-1, 0]\nstop = [1, 2]\nnum = 3\n'
    )
    sweep = prepare_sweep(write(tmp_path, text), tmp_path / "out")
    values = sweep.study.sample(0, 11)
    crossed = [[a, b] for a in (-1, 0, 1) for b in (0, 1, 2)]
    assert values.tolist() == [*crossed, *crossed[:2]]  # the last component fastest; then around again


def test_the_cli_says_how_many_rows_were_refused_and_why(tmp_path: Path, capsys, monkeypatch) -> None:
    source = write(tmp_path, ARM)
    code, _, err = fotsm_cli(capsys, monkeypatch, "sweep", str(source), "--workers", "0", "--out", str(tmp_path / "out"))
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert code == 0 and summary["invalid_parameters"] >= 1
    line = next(line for line in err.splitlines() if "not simulated" in line)
    assert (
        line.startswith(f"{summary['invalid_parameters']} trajector") and "(column reason)" in line and "mass must be > 0" in line
    )
