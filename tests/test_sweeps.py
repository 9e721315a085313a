"""Sweeps: sampling, the same rows inline and on Dask, a killed worker, interrupt and resume."""

import csv
import json
import logging
import os
import signal
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.errors import ConfigurationError
from fotsm.files.experiment_file import (
    build_experiment,
    parse_config,
    read_experiment_file,
)
from fotsm.metrics import convergence_time
from fotsm.studies.sweep.execution import DaskExecutor, InlineExecutor
from fotsm.studies.sweep.run import prepare_sweep, run_sweep
from fotsm.studies.sweep.sampling import sample
from fotsm.studies.sweep.store import JOURNAL, MANIFEST, read_results
from fotsm.studies.sweep.study import Study
from helpers import CASE2_FILE, fotsm_cli

SWEEP = (
    CASE2_FILE.replace("T = 3.0", "T = 2.0").replace('name = "small"', 'name = "small sweep"')
    + """
[sweep]
trajectories = 800
seed = 7
chunk_size = 50
tolerance = 1e-2
worst_cases = 3
[sweep.system.x0]
distribution = "uniform"
low = -2.2
high = 2.2
[sweep.controller.k_eta]
distribution = "uniform"
low = 10
high = 60
[sweep.system.parameters.amplitude]
distribution = "grid"
values = [0.1, 1.0]
[sweep.system.parameters.frequency]
distribution = "normal"
mean = 20
std = 4
"""
)


def write(folder: Path, text: str = SWEEP, name: str = "sweep.toml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def inline_results(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """The sweep run inline, in this process: the reference rows."""
    folder = tmp_path_factory.mktemp("inline")
    summary = run_sweep(prepare_sweep(write(folder), folder / "out"), InlineExecutor())
    assert summary["trajectories"] == 800
    return folder / "out", (folder / "out" / "results.csv").read_text()


@pytest.fixture(scope="module")
def cluster():  # type: ignore[no-untyped-def]
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=logging.ERROR
        ) as local,
        Client(local, set_as_default=False) as client,
    ):
        yield local, client


def rows_of(text: str) -> list[str]:
    lines = text.splitlines()
    trajectories = [int(line.split(",", 1)[0]) for line in lines[1:]]
    assert trajectories == list(range(800)), "every trajectory once, in order"
    return lines


def test_sampling_does_not_depend_on_how_trajectories_are_split() -> None:
    study = Study(parse_config(SWEEP))
    whole = sample(study.parameters, 7, 0, 3000)
    parts = np.vstack([sample(study.parameters, 7, a, b) for a, b in ((0, 37), (37, 1500), (1500, 3000))])
    np.testing.assert_array_equal(whole, parts)
    amplitude = whole[:, study.columns.index("system.parameters.amplitude")]
    assert set(amplitude) == {0.1, 1.0} and np.sum(amplitude == 0.1) == 1500
    x0 = whole[:, :2]
    assert -2.2 <= x0.min() < -2.1 and 2.1 < x0.max() <= 2.2
    frequency = whole[:, study.columns.index("system.parameters.frequency")]
    assert abs(frequency.mean() - 20) < 0.3 and abs(frequency.std() - 4) < 0.3
    assert not np.array_equal(whole, sample(study.parameters, 8, 0, 3000))  # another seed


def test_grids_are_crossed_and_counted() -> None:
    text = SWEEP.replace("trajectories = 800", "").split("[sweep.system.x0]")[0] + (
        '[sweep.controller.chi]\ndistribution = "grid"\nstart = 1\nstop = 5\nnum = 3\n'
        '[sweep.controller.beta]\ndistribution = "grid"\nvalues = [[10, 12], [7]]\n'
    )
    study = Study(parse_config(text))
    assert study.n_trajectories == 6 and study.columns == ("controller.chi", "controller.beta_1", "controller.beta_2")
    values = sample(study.parameters, 0, 0, 6)
    assert {tuple(row) for row in values} == {(c, b, 7.0) for c in (1.0, 3.0, 5.0) for b in (10.0, 12.0)}


def test_trajectories_are_spread_over_the_grid_as_evenly_as_possible() -> None:
    """801 trajectories over 2 grid points: 401 and 400, alternating, whatever the split."""
    study = Study(parse_config(SWEEP.replace("trajectories = 800", "trajectories = 801")))
    assert study.n_trajectories == 801
    column = study.columns.index("system.parameters.amplitude")
    amplitudes = sample(study.parameters, 7, 0, 801)[:, column]
    assert (np.sum(amplitudes == 0.1), np.sum(amplitudes == 1.0)) == (401, 400)
    np.testing.assert_array_equal(sample(study.parameters, 7, 333, 801)[:, column], amplitudes[333:])


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("trajectories = 800", ""), "sweep.trajectories is required when a distribution is random"),
        (
            ("low = -2.2\nhigh = 2.2", "low = [-2, -2, -2]\nhigh = 2"),
            "sweep.system.x0: low has 3 entries; the value has 2 component(s)",
        ),
        (
            ("[sweep.system.parameters.frequency]", "[sweep.system.parameters.mass]"),
            "sweep.system.parameters.mass: [system.parameters] has no parameter 'mass'; its parameters: amplitude, frequency",
        ),
        (
            (
                '[sweep.controller.k_eta]\ndistribution = "uniform"\nlow = 10',
                '[sweep.controller.gamma]\ndistribution = "uniform"\nlow = -10',
            ),
            "sweep.controller.gamma: at gamma = -10 (the low end of its distribution): controller: gamma must be > 0",
        ),
        (
            (
                '[sweep.controller.k_eta]\ndistribution = "uniform"\nlow = 10\nhigh = 60',
                '[sweep.controller.gamma]\ndistribution = "grid"\nvalues = [-10, 50]',
            ),
            "sweep.controller.gamma: at gamma = -10 (the smallest value of its grid): controller: gamma must be > 0",
        ),
        (
            ("[sweep.controller.k_eta]", "[sweep.controller.kp]"),
            "sweep.controller.kp: kp is not a parameter of controller 'model-free'; the [controller] numbers it may vary are alpha, alphas, beta,",
        ),
        (
            (
                '[sweep.controller.k_eta]\ndistribution = "uniform"\nlow = 10\nhigh = 60',
                '[sweep.controller.n_nodes]\ndistribution = "grid"\nvalues = [3, 5]',
            ),
            "sweep.controller.n_nodes: n_nodes is not a number laid into the law's packed parameters",
        ),
        (("worst_cases = 3", 'heatmap = ["controller.chi"]'), "sweep.heatmap: 'controller.chi' is not a swept column"),
        (("std = 4", "std = -4"), "sweep.system.parameters.frequency.std.0 must be greater than or equal to 0"),
        (
            ('distribution = "normal"', 'distribution = "lognormal"'),
            "distribution must be one of 'uniform', 'normal', 'grid'; got 'lognormal'",
        ),
        (("seed = 7", "seed = 7\nsamples = 3"), "sweep: unknown field 'samples'"),
    ],
)
def test_a_sweep_that_cannot_be_sampled_is_refused(change: tuple[str, str], message: str, tmp_path: Path) -> None:
    text = SWEEP.replace(*change)
    assert text != SWEEP
    with pytest.raises(ConfigurationError) as refused:
        prepare_sweep(write(tmp_path, text), tmp_path / "out")
    assert message in str(refused.value) and "\n" not in str(refused.value)
    assert not (tmp_path / "out").exists()


def test_a_sweep_on_a_local_dask_cluster_gives_the_rows_of_the_inline_sweep(inline_results, tmp_path: Path) -> None:
    _, reference = inline_results
    summary = run_sweep(prepare_sweep(write(tmp_path), tmp_path / "out"), DaskExecutor(workers=2))
    assert summary["run"]["where"] == "on a local Dask cluster of 2 worker process(es)"
    assert rows_of((tmp_path / "out" / "results.csv").read_text()) == rows_of(reference)
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["converged"] == summary["converged"]


def test_killing_a_worker_mid_sweep_loses_and_duplicates_nothing(inline_results, cluster, tmp_path: Path) -> None:
    local, client = cluster
    killed = []

    def kill_a_busy_worker(result) -> None:  # type: ignore[no-untyped-def]
        if killed:
            return
        busy = [address for address, keys in client.processing().items() if keys]
        pids = client.run(os.getpid, workers=busy[:1])
        for pid in pids.values():
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    sweep = prepare_sweep(write(tmp_path), tmp_path / "out")
    run_sweep(sweep, DaskExecutor(scheduler=local.scheduler_address), on_chunk=kill_a_busy_worker)
    assert len(killed) == 1
    assert rows_of((tmp_path / "out" / "results.csv").read_text()) == rows_of(inline_results[1])


def interrupt_after(count: int, seen: list[int]):  # type: ignore[no-untyped-def]
    """A chunk callback that records each chunk's index in `seen`, then interrupts at the `count`th."""

    def record(result) -> None:  # type: ignore[no-untyped-def]
        seen.append(result.index)
        if len(seen) == count:
            raise KeyboardInterrupt

    return record


def test_an_interrupted_sweep_resumes_where_it_stopped(inline_results, tmp_path: Path) -> None:
    source, folder = write(tmp_path), tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(prepare_sweep(source, folder), InlineExecutor(), on_chunk=interrupt_after(5, []))
    assert (folder / JOURNAL).read_text() == "0\n1\n2\n3\n4\n" and not (folder / "results.csv").exists()
    assert json.loads((folder / MANIFEST).read_text())["done"] == []  # written when the run began
    (folder / JOURNAL).write_text("0\n1\n2\n3\n4")  # as if killed while recording chunk 4: a torn last line
    resumed = prepare_sweep(source, folder)
    assert resumed.store.pending == list(range(4, 16))
    summary = run_sweep(resumed, InlineExecutor())
    assert summary["run"]["resumed_from"] == 200 and summary["run"]["trajectories_run_now"] == 600
    assert rows_of((folder / "results.csv").read_text()) == rows_of(inline_results[1])
    manifest = json.loads((folder / MANIFEST).read_text())
    assert manifest["done"] == list(range(16)) and manifest["complete"] and not (folder / JOURNAL).exists()
    again = run_sweep(prepare_sweep(source, folder), InlineExecutor())  # all done: nothing is rerun
    assert again["run"]["trajectories_run_now"] == 0


def test_a_folder_of_the_manifest_alone_resumes(inline_results, tmp_path: Path) -> None:
    """Before the journal, manifest.json listed the chunks done and was rewritten after each."""
    source, folder = write(tmp_path), tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(prepare_sweep(source, folder), InlineExecutor(), on_chunk=interrupt_after(6, []))
    manifest = json.loads((folder / MANIFEST).read_text())
    del manifest["journal"]
    (folder / MANIFEST).write_text(json.dumps({**manifest, "done": [0, 1, 2, 3, 4, 5]}, indent=1) + "\n")
    (folder / JOURNAL).unlink()
    resumed = prepare_sweep(source, folder)
    assert resumed.store.pending == list(range(6, 16))
    (folder / JOURNAL).write_text("5\n")  # a journal may repeat the manifest: a crash between the two writes
    assert prepare_sweep(source, folder).store.pending == list(range(6, 16))
    summary = run_sweep(resumed, InlineExecutor())
    assert summary["run"]["resumed_from"] == 300 and summary["run"]["trajectories_run_now"] == 500
    assert rows_of((folder / "results.csv").read_text()) == rows_of(inline_results[1])


def test_results_of_another_sweep_are_not_mixed_in(inline_results, tmp_path: Path) -> None:
    folder, _ = inline_results
    with pytest.raises(ConfigurationError, match="holds the results of another sweep"):
        prepare_sweep(write(tmp_path, SWEEP.replace("seed = 7", "seed = 8")), folder)
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    with pytest.raises(ConfigurationError, match="exists and holds no sweep manifest"):
        prepare_sweep(write(tmp_path), tmp_path / "busy")


def test_worst_cases_rerun_alone_with_their_parameters(inline_results) -> None:
    folder, _ = inline_results
    summary = json.loads((folder / "summary.json").read_text())
    table = read_results(folder / "results.csv")
    assert len(summary["worst_cases"]) == 3 and summary["worst_cases"][0]["outcome"] == "diverged"
    assert summary["diverged"] == int(table["diverged"].sum()) > 0
    assert np.all(np.isinf(table["t_conv"][table["diverged"]]))  # written "not reached", read back as inf
    assert ",not reached," in (folder / "results.csv").read_text()
    for case in summary["worst_cases"]:
        loaded = read_experiment_file(folder / case["file"])
        assert loaded.config.sweep is None
        experiment = build_experiment(loaded.config)
        row = int(np.flatnonzero(table["trajectory"] == case["trajectory"])[0])
        np.testing.assert_allclose(experiment.x0, [table["system.x0_1"][row], table["system.x0_2"][row]], rtol=0)
        assert experiment.plant.params.tolist() == [
            table["system.parameters.amplitude"][row],
            table["system.parameters.frequency"][row],
        ]
        try:
            result = fotsm.simulate(experiment)
        except fotsm.SimulationError:
            assert case["outcome"] != "ok"
            continue
        assert case["outcome"] == "ok" and convergence_time(result.t, result.x, 1e-2) == pytest.approx(table["t_conv"][row])
    assert (folder / "convergence_times.png").stat().st_size > 0 and (folder / "success_rate.png").stat().st_size > 0


def test_fotsm_sweep_bad_input_and_an_unreachable_scheduler(tmp_path: Path, capsys, monkeypatch) -> None:
    bad = write(tmp_path, SWEEP.replace("high = 2.2", "high = -3"), "bad.toml")
    code, out, err = fotsm_cli(capsys, monkeypatch, "sweep", str(bad), "--out", str(tmp_path / "a"))
    assert (
        code == 2
        and out == ""
        and err.strip() == f"error: {bad}: sweep.system.x0: cannot sample uniform on [-2.2, -3]: low must not exceed high"
    )
    no_sweep = write(tmp_path, CASE2_FILE, "plain.toml")
    code, _, err = fotsm_cli(capsys, monkeypatch, "sweep", str(no_sweep), "--out", str(tmp_path / "b"))
    assert code == 2 and "has no [sweep] table" in err
    for arguments, message in [
        (("--scheduler", "tcp://127.0.0.1:9"), "error: cannot reach the Dask scheduler at 'tcp://127.0.0.1:9'"),
        (("--scheduler", "http://127.0.0.1"), "error: --scheduler 'http://127.0.0.1' is not a scheduler address"),
        (("--scheduler", "tcp://127.0.0.1:9", "--workers", "2"), "error: give --scheduler (an existing cluster) or --workers"),
    ]:
        code, out, err = fotsm_cli(capsys, monkeypatch, "sweep", str(write(tmp_path)), *arguments, "--out", str(tmp_path / "c"))
        assert code == 2 and out == "" and err.splitlines() == [err.strip()] and err.startswith(message), err
    assert not any((tmp_path / name).exists() for name in "abc")


def test_fotsm_sweep_without_dask_prints_a_summary(tmp_path: Path, capsys, monkeypatch) -> None:
    source = write(tmp_path, SWEEP.replace("trajectories = 800", "trajectories = 100"))
    code, out, _ = fotsm_cli(
        capsys, monkeypatch, "sweep", str(source), "--workers", "0", "--out", str(tmp_path / "out"), "--json"
    )
    summary = json.loads(out)
    assert code == 0 and summary["trajectories"] == 100 and summary["run"]["where"] == "in this process"
    with open(tmp_path / "out" / "results.csv", newline="") as rows:
        table = list(csv.DictReader(rows))
    assert summary["converged"] == sum(row["converged"] == "true" for row in table) > 0
    assert summary["stopped_early"] == sum(row["outcome"] != "ok" for row in table)
    assert summary["t_conv"]["median"] < 2.0 and summary["worst_cases"][0]["file"].startswith("worst/")


def test_fotsm_sweep_prints_its_summary_on_stdout_and_progress_on_stderr(tmp_path: Path, capsys, monkeypatch) -> None:
    text = SWEEP.replace("trajectories = 800", "trajectories = 50").rstrip("\n")
    source = write(tmp_path, text)
    code, out, err = fotsm_cli(capsys, monkeypatch, "sweep", str(source), "--workers", "0", "--out", str(tmp_path / "out"))
    assert code == 0 and "small sweep: 50 trajectories in 1 chunk, in this process" in err.splitlines()
    summary, *worst = out.splitlines()
    assert summary.endswith(f"diverged; results in {tmp_path / 'out'}") and " of 50 trajectories converged within " in summary
    converged_means = json.loads((tmp_path / "out" / "summary.json").read_text())["converged_means"]
    assert f" converged {converged_means} (" in summary and converged_means.startswith("within ")
    assert converged_means.endswith(("by the end of the run", " s"))
    assert len(worst) == 3 and all(line.startswith("  worst: trajectory ") for line in worst)
    assert (tmp_path / "out" / "experiment.toml").read_text() == text + "\n"


def test_the_example_sweep_file_is_valid(tmp_path: Path) -> None:
    example = Path(__file__).resolve().parent.parent / "examples" / "sweep_case2.toml"
    sweep = prepare_sweep(example, tmp_path / "out")
    assert sweep.study.n_trajectories == 2000 and sweep.store.pending == list(range(sweep.study.n_chunks))
    assert sweep.study.columns == (
        "system.x0_1",
        "system.x0_2",
        "system.parameters.amplitude",
        "system.parameters.frequency",
        "controller.k_eta",
    )
