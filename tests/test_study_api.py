"""`fotsm.sweep()` and `fotsm.tune()`, the Python twins of the commands: they resume, start over
with `fresh=True` (removing only a sweep's files, after saying which), take overrides, fail in
one line; a sweep's rows go to pandas, Parquet and CSV, a tune's trials to pandas; the heat
map shows the gridded parameters."""

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import fotsm
from fotsm.errors import ConfigurationError
from fotsm.studies.sweep.run import prepare_sweep
from fotsm.studies.sweep.summary import heatmap_columns
from helpers import CASE2_FILE, fotsm_cli

SWEEP = (
    CASE2_FILE.replace("T = 3.0", "T = 1.5")
    + """
[sweep]
trajectories = 60
seed = 4
chunk_size = 20
tolerance = 5e-2
[sweep.system.x0]
distribution = "uniform"
low = -1.0
high = 1.0
[sweep.controller.k_eta]
distribution = "grid"
values = [20, 40]
"""
)
TUNE = (
    SWEEP.replace("trajectories = 60", "trajectories = 6").replace("chunk_size = 20\n", "").replace("T = 1.5", "T = 2.0")
    + """
[tune]
trials = 4
seed = 1
validation_scenarios = 8
[tune.constraints]
max_abs_u = 200.0
success_rate = 0.5
[tune.free.gamma]
low = 10.0
high = 80.0
"""
).replace('[sweep.controller.k_eta]\ndistribution = "grid"\nvalues = [20, 40]\n', "")


def write(folder: Path, text: str = SWEEP, name: str = "sweep.toml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


def test_a_sweep_from_python_resumes_and_exports_its_rows(tmp_path: Path, capsys) -> None:
    file, out = write(tmp_path), tmp_path / "out"
    result = fotsm.sweep(file, out, workers=0)
    assert isinstance(result, fotsm.SweepResult) and result.trajectories == 60 and 0 < result.success_rate <= 1
    assert "small: 60 trajectories in 3 chunks, in this process" in capsys.readouterr().err
    assert {k: v for k, v in result.summary.items() if k != "run"} == json.loads((out / "summary.json").read_text())
    frame = result.to_pandas()
    assert frame.shape[0] == 60 and list(frame["trajectory"]) == list(range(60))
    assert sorted(set(frame["controller.k_eta"])) == [20.0, 40.0]
    result.to_parquet(tmp_path / "rows.parquet")
    assert pq.read_table(tmp_path / "rows.parquet").equals(pq.read_table(out / "chunks"))
    result.to_csv(tmp_path / "rows.csv")
    assert (tmp_path / "rows.csv").read_text() == (out / "results.csv").read_text()
    again = fotsm.sweep(file, out, workers=0, progress=False)
    assert again.summary["run"]["trajectories_run_now"] == 0 and capsys.readouterr().err == ""


def test_fresh_starts_over_and_says_what_it_removes(tmp_path: Path, capsys, monkeypatch) -> None:
    file, out = write(tmp_path), tmp_path / "out"
    fotsm.sweep(file, out, workers=0, progress=False)
    before = sorted(p.relative_to(out) for p in out.rglob("*") if p.is_file())
    edited = {"sweep.tolerance": 1e-1}
    with pytest.raises(ConfigurationError, match=r"holds the results of another sweep .* or --fresh to start it over"):
        fotsm.sweep(file, out, overrides=edited, workers=0)
    (out / ".lock").write_text("")  # hidden files are not a sweep's results: left alone
    code, _, err = fotsm_cli(
        capsys, monkeypatch, "sweep", str(file), "--out", str(out), "--workers", "0", "--fresh", "--set", "sweep.tolerance=0.1"
    )
    assert (
        code == 0
        and f"starting over: removed the {len(before)} files of the earlier sweep in {out}: chunks/chunk-000000.parquet" in err
    )
    assert (out / ".lock").exists() and json.loads((out / "summary.json").read_text())["tolerance"] == 0.1
    assert (out / "experiment.toml").read_text().startswith("# sweep.toml with --set sweep.tolerance=0.1")
    (out / "notes.txt").write_text("mine")
    with pytest.raises(ConfigurationError, match=r"notes.txt' is not a file a sweep writes; .* \(nothing was removed\)"):
        fotsm.sweep(file, out, workers=0, fresh=True)
    assert (out / "summary.json").exists()


def test_fresh_removes_nothing_until_the_run_begins(tmp_path: Path) -> None:
    file, out = write(tmp_path), tmp_path / "out"
    fotsm.sweep(file, out, workers=0, progress=False)
    prepared = prepare_sweep(file, out, fresh=True)
    assert prepared.stale and all(path.exists() for path in prepared.stale)


def test_the_heat_map_shows_the_gridded_parameters(tmp_path: Path) -> None:
    study = prepare_sweep(write(tmp_path)).study
    assert study.columns[:2] == ("system.x0_1", "system.x0_2")  # the random ones come first in the file
    assert heatmap_columns(study) == ["controller.k_eta"]  # a curve over the grid
    two = SWEEP + '[sweep.system.parameters.amplitude]\ndistribution = "grid"\nvalues = [0.1, 0.5]\n'
    assert heatmap_columns(prepare_sweep(write(tmp_path, two, "two.toml")).study) == [
        "system.parameters.amplitude",
        "controller.k_eta",
    ]
    chosen = SWEEP.replace("chunk_size = 20", 'chunk_size = 20\nheatmap = ["system.x0_2"]')
    assert heatmap_columns(prepare_sweep(write(tmp_path, chosen, "chosen.toml")).study) == ["system.x0_2"]


def test_a_tune_from_python(tmp_path: Path) -> None:
    result = fotsm.tune(write(tmp_path, TUNE, "tune.toml"), tmp_path / "tune", workers=0, progress=False)
    assert isinstance(result, fotsm.TuneResult) and result.feasible
    assert set(result.design) == {"gamma"} and 10.0 <= result.design["gamma"] <= 80.0
    assert result.tuned_file == tmp_path / "tune" / "tuned.toml" and result.tuned_file.is_file()
    assert result.validation is not None and result.validation["scenarios"] == 8
    trials = result.to_pandas()
    assert len(trials) == 4 and np.all(trials["state"] == "COMPLETE")
    more = fotsm.tune(write(tmp_path, TUNE, "tune.toml"), tmp_path / "tune", trials=5, workers=0, progress=False)
    assert more.summary["run"]["resumed_from"] == 4 and more.summary["trials"] == 5
    with pytest.raises(
        ConfigurationError, match=r"^overrides\['tune.trials'\] = 0: tune.trials must be greater than or equal to 1"
    ):
        fotsm.tune(write(tmp_path, TUNE, "tune.toml"), tmp_path / "tune", overrides={"tune.trials": 0})
