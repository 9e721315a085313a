"""`fotsm discretization`: the explicit sign, the implicit one and the regularised power against Ts
(a small grid here; the shipped tables under docs/figures/discretization/ are checked against
their JSON and the docs' quotes in tests/test_generated_docs.py)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fotsm.studies.discretization import LOOPS, Study, discretization_study, render_report, write_study
from helpers import fotsm_cli

PERIODS = (1e-3, 1e-2)


@pytest.fixture(scope="module")
def case2() -> Study:
    return discretization_study(2, seeds=1, T=4.0, sample_periods=PERIODS)


def test_every_law_runs_every_variant_loop_and_period(case2: Study) -> None:
    assert case2.series() == [
        ("model-based (paper)", "explicit"),
        ("model-based (paper)", "implicit"),
        ("model-based (paper)", "regularised"),
        ("model-free (paper)", "explicit"),
        ("model-free (paper)", "implicit"),
        ("model-free (paper)", "regularised"),
        ("linear-smc", "explicit"),
        ("linear-smc", "implicit"),
        ("super-twisting", "explicit"),
        ("super-twisting", "implicit"),
    ]
    for law, variant in case2.series():
        for loop in LOOPS:
            assert [p.Ts for p in case2.select(law, variant, loop)] == list(PERIODS)
    wrong_b = [p.variant for p in case2.points if p.variant.startswith("implicit, b^")]
    assert wrong_b == [f"implicit, b^ = {f} b" for f in ("0.4", "0.6", "2") for _ in LOOPS]


def test_the_implicit_sign_removes_the_switching_where_the_sign_sets_it(case2: Study) -> None:
    """Linear SMC: TV independent of Ts (slope ~0) and far below the explicit one's, which grows as 1/Ts."""
    implicit, explicit = case2.select("linear-smc", "implicit", "ideal"), case2.select("linear-smc", "explicit", "ideal")
    for i, e in zip(implicit, explicit, strict=True):
        assert i.chattering < 1e-2 * e.chattering and i.band < e.band
    assert abs(case2.slope("linear-smc", "implicit", "ideal", "chattering")) < 0.1
    assert case2.slope("linear-smc", "explicit", "ideal", "chattering") < -0.8
    free = {v: case2.select("model-free (paper)", v, "ideal")[0] for v in ("explicit", "implicit")}
    assert free["implicit"].chattering < 0.2 * free["explicit"].chattering


def test_the_report_json_and_figure(case2: Study, tmp_path: Path) -> None:
    paths = write_study(case2, tmp_path)
    assert [p.name for p in paths] == ["discretization_case2.png", "discretization_case2.md", "discretization_case2.json"]
    document = json.loads(paths[2].read_text())
    assert document["study"] == "Case 2" and len(document["slopes"]) == 2 * len(case2.series())
    assert "**The implicit model-free law with a wrong nominal b**" in render_report(case2)


def test_the_command_refuses_a_bad_case(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    code, out, err = fotsm_cli(capsys, monkeypatch, "discretization", "--case", "5")
    assert code == 2 and out == "" and err == "error: case must be 1, 2, 3, 4 or 'manipulator'; got '5'\n"
