"""The fast batch kernel (the laws' fast twins) against the exact one, whose rows are simulate()'s."""

import json
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.simulation.batch import BAND, CHATTERING, MAX_U, STATUS, T_CONV, BatchRun
from fotsm.studies.sweep.run import prepare_sweep
from fotsm.studies.sweep.store import read_results
from helpers import CASE2_FILE, fotsm_cli, same_row, stored_row

TS = 1e-3


@pytest.fixture(scope="module")
def rows() -> tuple[np.ndarray, np.ndarray]:
    """Case 2 at Ts = 1e-3 over 10 s from 300 x0 uniform in [-2, 2]^2: (exact, fast) rows."""
    experiment = fotsm.paper_case(2, Ts=TS)
    x0s = np.random.default_rng(11).uniform(-2.0, 2.0, (300, 2))
    return BatchRun(experiment).execute(x0s), BatchRun(experiment, exact=False).execute(x0s)


def test_the_fast_kernel_differs_in_the_last_bits_only(rows: tuple[np.ndarray, np.ndarray]) -> None:
    exact, fast = rows
    assert not np.array_equal(exact, fast), "the fast twins run: some row differs"
    assert np.array_equal(exact[:, STATUS], fast[:, STATUS])
    ok = exact[:, STATUS] == 0
    assert np.allclose(fast[ok, MAX_U], exact[ok, MAX_U], rtol=1e-6) and np.allclose(
        fast[ok, CHATTERING], exact[ok, CHATTERING], rtol=1e-2
    )


def test_convergence_times_agree_within_one_sample_and_bands_within_ten_percent(rows: tuple[np.ndarray, np.ndarray]) -> None:
    exact, fast = rows
    both_inf = np.isinf(exact[:, T_CONV]) & np.isinf(fast[:, T_CONV])
    same_time = both_inf | (np.abs(fast[:, T_CONV] - exact[:, T_CONV]) <= 1.000001 * TS)
    assert np.mean(same_time) >= 0.99
    ok = exact[:, STATUS] == 0
    same_band = np.abs(fast[ok, BAND] - exact[ok, BAND]) <= 0.1 * exact[ok, BAND]
    assert np.mean(same_band) >= 0.97  # 99.35% measured on 2,000 (benchmarks/agreement.py): the band is a chattering peak


def test_the_exact_kernel_is_simulate_bit_for_bit() -> None:
    experiment = fotsm.paper_case(2, Ts=TS).replace(T=2.0)
    x0s = np.array([[1.0, 0.0], [-1.2, 0.4]])
    for x0, row in zip(x0s, BatchRun(experiment, exact=True).execute(x0s), strict=True):
        assert same_row(row, stored_row(fotsm.simulate(experiment.replace(x0=x0)), 1e-3))


SWEEP = (
    CASE2_FILE
    + """
[sweep]
trajectories = 40
seed = 3
[sweep.system.x0]
distribution = "uniform"
low = -2.0
high = 2.0
"""
)


def test_fotsm_sweep_runs_fast_unless_exact(tmp_path: Path, capsys, monkeypatch) -> None:
    source, in_file = tmp_path / "sweep.toml", tmp_path / "exact.toml"
    source.write_text(SWEEP)
    in_file.write_text(SWEEP.replace("seed = 3", "seed = 3\nexact = true"))
    assert not prepare_sweep(source, tmp_path / "a").study.batch.exact
    assert prepare_sweep(source, tmp_path / "b", exact=True).study.batch.exact
    assert prepare_sweep(in_file, tmp_path / "c").study.batch.exact
    out = tmp_path / "exact"
    code, printed, _ = fotsm_cli(
        capsys, monkeypatch, "sweep", str(source), "--exact", "--workers", "0", "--out", str(out), "--json"
    )
    assert code == 0 and json.loads(printed)["trajectories"] == 40
    table = read_results(out)
    experiment = prepare_sweep(source, tmp_path / "d").study.experiment
    rows = BatchRun(experiment).execute(np.column_stack([table["system.x0_1"], table["system.x0_2"]]))
    assert np.array_equal(table["chattering"], rows[:, CHATTERING]) and np.array_equal(table["max_abs_u"], rows[:, MAX_U])
