"""The robustness study: its grid on the batch kernel, what it derives, and its command."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from fotsm.controllers.derivative import BackwardDifference, LevantDifferentiator
from fotsm.studies.robustness import Grid, Robustness, robustness, write_robustness
from helpers import fotsm_cli

#: A small grid, so that the test runs in seconds.
GRID = Grid(
    noise_stds=(1e-7, 1e-6, 1e-5, 1e-4, 1e-3),
    resolutions=(1e-4,),
    delays=(1, 3),
    sample_periods=(1e-4, 1e-3, 1e-2),
    estimators=(("backward", BackwardDifference()), ("levant", LevantDifferentiator(1000.0, 1))),
    widths=(None, 1e-3),
)


@pytest.fixture(scope="module")
def case2() -> Robustness:
    return robustness(2, seeds=2, T=3.0, grid=GRID)


def test_the_grid_covers_every_controller_and_axis(case2: Robustness) -> None:
    assert case2.controllers[:2] == ["model-free (paper)", "model-free, linear"] and "super-twisting" in case2.controllers
    for name in case2.controllers:
        assert [p.value for p in case2.select(name, "noise_std")] == list(GRID.noise_stds)
        assert [p.value for p in case2.select(name, "delay")] == [1, 3]
        assert len(case2.select(name, "saturation")) == 3 and len(case2.select(name, "Ts")) == 3
    assert case2.variants == ["backward", "backward, regularised 0.001", "levant", "levant, regularised 0.001"]


def test_the_band_grows_with_noise_and_with_ts(case2: Robustness) -> None:
    for name in ("model-based (paper)", "model-free (paper)"):
        bands = [p.band for p in case2.select(name, "noise_std") if p.diverged == 0]
        assert bands[-1] > 30 * bands[0]
        assert 1.5 < case2.ts_slope(name) < 2.5  # the band falls with Ts faster than Ts itself
    assert case2.ts_slope("model-based, linear") < 1.3  # the linear manifold: first order


def test_the_model_based_chattering_grows_tenfold_at_tiny_noise_unless_regularised(case2: Robustness) -> None:
    exact = case2.tenfold_noise("model-based (paper)")
    assert exact < 1e-6
    assert case2.tenfold_noise("model-based (paper)", "backward, regularised 0.001") > 3 * max(exact, GRID.noise_stds[0])
    assert case2.tenfold_noise("model-based, linear") > 1e-5  # finite slope everywhere
    tv = {
        v: p.chattering
        for v in ("backward", "backward, regularised 0.001")
        for p in case2.select("model-based (paper)", "noise_std", v)
        if p.value == 1e-5
    }
    assert tv["backward, regularised 0.001"] < tv["backward"] / 4


def test_saturation_caps_max_u(case2: Robustness) -> None:
    for name in case2.controllers:
        full, half, quarter = sorted(case2.select(name, "saturation"), key=lambda p: -p.value)
        for point in (half, quarter):
            if point.diverged == 0:
                assert point.max_abs_u <= point.value * full.max_abs_u * (1 + 1e-9)


def test_the_report_json_and_figures(case2: Robustness, tmp_path: Path) -> None:
    paths = write_robustness(case2, tmp_path)
    assert {p.suffix for p in paths} == {".png", ".md", ".json"} and all(p.stat().st_size > 0 for p in paths)
    document = json.loads((tmp_path / "robustness_case2.json").read_text())
    assert document["study"] == "Case 2" and len(document["summary"]) == len(case2.controllers)
    assert all(
        value is None or math.isfinite(value)
        for row in document["summary"]
        for value in row.values()
        if not isinstance(value, str)
    )
    assert "noise at 10x TV" in (tmp_path / "robustness_case2.md").read_text()
    assert np.isfinite([p["band"] for p in document["points"] if p["band"] is not None]).all()


def test_the_command_refuses_a_bad_case(capsys, monkeypatch) -> None:
    code, out, err = fotsm_cli(capsys, monkeypatch, "robustness", "--case", "7")
    assert code == 2 and out == "" and err == "error: case must be 1, 2, 3, 4 or 'manipulator'; got '7'\n"


def test_the_command_runs_the_arm(tmp_path: Path, capsys, monkeypatch) -> None:
    code, out, err = fotsm_cli(
        capsys, monkeypatch, "robustness", "--case", "manipulator", "--seeds", "1", "--T", "0.5", "--json", "--out", str(tmp_path)
    )
    assert code == 0, err
    document = json.loads(out)
    assert (
        document["study"] == "the two-link arm"
        and next(row["controller"] for row in document["summary"]) == "decentralised-model-free"
    )


def test_the_numbers_of_the_real_loops_page() -> None:
    """docs/real-loops.md: Case 1's model-based TV 7.6 /s ideal and 144 /s at noise 1e-7
    (median of the study's three seeds), cut about tenfold at noise 1e-5 by a width of 1e-3."""
    from fotsm.simulation.loop_models import SensorModel
    from fotsm.studies.robustness import Row, case_target, run_rows

    target = case_target(1, 10.0)
    experiment = target.make("model-based (paper)", target.Ts)
    rows = [
        Row("ideal", 0.0),
        Row("noise_std", 1e-7, SensorModel(noise_std=1e-7)),
        Row("noise_std", 1e-5, SensorModel(noise_std=1e-5)),
    ]
    ideal, tiny, noisy = run_rows(experiment, rows, 3, "model-based (paper)", "default")
    assert f"{ideal.chattering:.2g}" == "7.6" and f"{tiny.chattering:.3g}" == "144"
    manifold = experiment.controller.manifold
    regularised = experiment.controller.replace(manifold=type(manifold)(manifold.beta, manifold.alpha, regularization=1e-3))
    smooth = run_rows(experiment.replace(controller=regularised), rows[2:], 3, "model-based (paper)", "width 1e-3")[0]
    assert 7 < noisy.chattering / smooth.chattering < 13


def test_the_implicit_sign_is_one_more_variant(case2: Robustness) -> None:
    """The laws with the implicit sign run the whole grid beside the explicit ones; in the ideal
    loop the implicit linear SMC's u is the equivalent control, the model-free law's no longer
    switches at every sample."""
    for name in ("model-based (paper)", "model-free (paper)", "linear-smc", "super-twisting"):
        assert f"{name}, implicit" in case2.controllers
        assert len(case2.select(f"{name}, implicit", "Ts")) == 3
    assert case2.ideal("linear-smc, implicit").chattering < 0.01 * case2.ideal("linear-smc").chattering
    assert case2.ideal("model-free (paper), implicit").chattering < 0.2 * case2.ideal("model-free (paper)").chattering
