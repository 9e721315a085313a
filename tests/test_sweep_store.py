"""The sweep's store and summary at scale: exact streamed percentiles, Parquet chunks read by
pandas, the CSV export, and summaries equal to those computed on all rows at once."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fotsm.errors import ConfigurationError
from fotsm.studies.sweep import quantiles
from fotsm.studies.sweep.execution import InlineExecutor, ThreadExecutor
from fotsm.studies.sweep.quantiles import StreamedPercentiles, sortable, unsortable
from fotsm.studies.sweep.run import executor_for, prepare_sweep, run_sweep
from fotsm.studies.sweep.store import RESULTS, read_results
from helpers import fotsm_cli
from test_sweeps import SWEEP, interrupt_after, write


def streamed(column: np.ndarray, chunk: int) -> tuple[list[float], int]:
    """The streamed percentiles of `column` read in chunks, and the passes they took."""
    found, passes = StreamedPercentiles((50, 90, 99)), 0
    while not found.done:
        for start in range(0, column.size, chunk):
            found.add(column[start : start + chunk])
        found.end_pass()
        passes += 1
    return found.values, passes


def test_keys_sort_as_the_numbers_do() -> None:
    numbers = np.array([-np.inf, -1e300, -2.5, -0.0, 0.0, 1e-310, 3.0, 1e300, np.inf])
    keys = sortable(numbers)
    assert np.all(np.diff(keys.astype(object)) >= 0) and keys[3] < keys[4]
    np.testing.assert_array_equal(unsortable(keys), numbers)


@pytest.mark.parametrize("kind", ["spread", "ties", "negative"])
def test_streamed_percentiles_equal_numpy_exactly(kind: str, monkeypatch) -> None:
    monkeypatch.setattr(quantiles, "COLLECT", 100)  # small bins: every level of the search runs
    rng = np.random.default_rng(3)
    columns = {
        "spread": rng.lognormal(0.0, 2.0, 20_011),
        "ties": np.round(rng.uniform(0, 10, 20_011), 2),  # 1001 values, each about 20 times
        "negative": rng.standard_normal(20_011) * 1e-3,
    }
    column = columns[kind]
    values, passes = streamed(column, 997)
    assert values == [*np.percentile(column, [50, 90, 99]).tolist(), float(column.max())]
    assert 2 <= passes <= 5


def test_small_columns_are_ranked_in_one_pass() -> None:
    column = np.random.default_rng(4).uniform(0, 1, 5000)
    assert streamed(column, 300) == ([*np.percentile(column, [50, 90, 99]).tolist(), float(column.max())], 1)
    assert streamed(np.empty(0), 10) == ([], 1)
    assert all(np.isnan(v) for v in streamed(np.array([1.0, np.nan, 2.0]), 2)[0])


def test_one_repeated_value_is_found_without_collecting_it(monkeypatch) -> None:
    monkeypatch.setattr(quantiles, "COLLECT", 10)
    values, passes = streamed(np.full(5000, 0.25), 128)
    assert values == [0.25] * 4 and passes <= 4


@pytest.fixture(scope="module")
def threaded(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:  # type: ignore[type-arg]
    """The sweep of test_sweeps on two threads, with the CSV export."""
    folder = tmp_path_factory.mktemp("threaded")
    summary = run_sweep(prepare_sweep(write(folder), folder / "out"), ThreadExecutor(2))
    return folder / "out", summary


def test_threads_give_the_rows_of_one_chunk_at_a_time(threaded, tmp_path: Path) -> None:
    folder, summary = threaded
    assert summary["run"]["where"] == "in this process, on 2 thread(s)"
    inline = run_sweep(prepare_sweep(write(tmp_path), tmp_path / "out"), InlineExecutor(), csv=True)
    assert (folder / RESULTS).read_bytes() == (tmp_path / "out" / RESULTS).read_bytes()
    assert {k: v for k, v in summary.items() if k != "run"} == {k: v for k, v in inline.items() if k != "run"}


def test_rows_are_stored_once_as_typed_parquet_that_pandas_reads(threaded) -> None:
    folder, _ = threaded
    frame = pd.read_parquet(folder / "chunks")
    assert len(frame) == 800 and frame["trajectory"].tolist() == list(range(800))
    assert frame["trajectory"].dtype == np.int64 and frame["converged"].dtype == bool and frame["t_conv"].dtype == np.float64
    assert set(frame["outcome"]) <= {"ok", "diverged", "invalid parameters", "non-finite state", "non-finite control"}
    from_csv = read_results(folder / RESULTS)
    for column, values in read_results(folder).items():
        np.testing.assert_array_equal(values, from_csv[column], err_msg=column)
    assert sorted(path.suffix for path in (folder / "chunks").iterdir()) == [".parquet"] * 16


def test_the_summary_streamed_equals_the_summary_of_all_rows(threaded) -> None:
    folder, summary = threaded
    table = read_results(folder)
    converged, ok = table["converged"], table["outcome"] == "ok"
    assert summary["trajectories"] == 800 and summary["converged"] == int(converged.sum())
    assert summary["diverged"] == int(table["diverged"].sum())
    for key, chosen in (("t_conv", converged), ("residual_band", converged), ("chattering", ok), ("max_abs_u", ok)):
        values = table[key][chosen]
        assert summary[key] == dict(
            zip(("median", "p90", "p99", "max"), [*np.percentile(values, [50, 90, 99]), values.max()], strict=True)
        )
    rank = np.where(table["diverged"], 0, np.where(~ok, 1, np.where(converged, 3, 2)))
    order = np.lexsort(
        (-np.nan_to_num(table["residual_band"], posinf=1e300), -np.nan_to_num(table["t_conv"], posinf=1e300), rank)
    )
    order = order[table["outcome"][order] != "invalid parameters"]
    assert [case["trajectory"] for case in summary["worst_cases"]] == table["trajectory"][order[:3]].tolist()
    assert json.loads((folder / "summary.json").read_text())["files"]["results"] == RESULTS


def test_results_csv_is_an_export_as_asked(tmp_path: Path, capsys, monkeypatch) -> None:
    source = write(tmp_path, SWEEP.replace("trajectories = 800", "trajectories = 100"))
    code, out, _ = fotsm_cli(capsys, monkeypatch, "sweep", str(source), "--no-csv", "--out", str(tmp_path / "out"), "--json")
    summary = json.loads(out)
    assert code == 0 and summary["run"]["where"].startswith("in this process, on ")
    assert not (tmp_path / "out" / RESULTS).exists() and "results" not in summary["files"]
    again = run_sweep(prepare_sweep(source, tmp_path / "out"), InlineExecutor(), csv=True)  # nothing rerun, exported
    assert again["run"]["trajectories_run_now"] == 0 and (tmp_path / "out" / RESULTS).is_file()
    assert read_results(tmp_path / "out" / RESULTS)["trajectory"].tolist() == list(range(100))


def test_an_interrupted_threaded_sweep_resumes_with_the_same_rows(threaded, tmp_path: Path) -> None:
    source, folder, seen = write(tmp_path), tmp_path / "out", []
    with pytest.raises(KeyboardInterrupt):
        run_sweep(prepare_sweep(source, folder), ThreadExecutor(2), on_chunk=interrupt_after(3, seen))
    assert prepare_sweep(source, folder).store.done == set(seen)
    summary = run_sweep(prepare_sweep(source, folder), ThreadExecutor(2))
    assert summary["run"]["resumed_from"] == 150 and summary["run"]["trajectories_run_now"] == 650
    assert (folder / RESULTS).read_bytes() == (threaded[0] / RESULTS).read_bytes()


def test_where_a_local_sweep_runs(tmp_path: Path) -> None:
    x0_only = SWEEP.split("[sweep.controller.k_eta]")[0]
    small = prepare_sweep(
        write(tmp_path, x0_only.replace("trajectories = 800", "trajectories = 20000"), "x0.toml"), tmp_path / "a"
    ).study
    large = prepare_sweep(
        write(tmp_path, SWEEP.replace("trajectories = 800", "trajectories = 20000"), "gains.toml"), tmp_path / "b"
    ).study
    assert isinstance(executor_for(small, None, None), ThreadExecutor) and executor_for(small, None, 3).threads == 3
    assert isinstance(executor_for(small, None, 0), InlineExecutor)
    assert executor_for(large, None, 2).description == "on a local Dask cluster of 2 worker process(es)"
    assert executor_for(large, "tcp://127.0.0.1:8786", None).description == "on the Dask cluster at tcp://127.0.0.1:8786"
    with pytest.raises(ConfigurationError, match="not both"):
        executor_for(small, "tcp://127.0.0.1:8786", 2)
