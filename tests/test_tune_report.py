"""What a tune's report and command say: how many trials met the constraints (a warning when
few did), what became of each validation scenario, "not reached" where a constraint's quantile
is infinite (not optuna's 1e3), the files of an earlier tune that a new result replaces, and
where the runs of a tuned file go."""

import json
from pathlib import Path

import numpy as np

from fotsm.files.experiment_file import TUNE_FILES, result_stem
from fotsm.files.experiment_schema import TuneConstraints
from fotsm.studies.run_file import default_folder as run_folder
from fotsm.studies.sweep.run import default_folder as sweep_folder
from fotsm.studies.tune.report import _constraint, feasible_text, few_feasible_warning, violations
from fotsm.studies.tune.run import LEAST_INFEASIBLE, START, TUNED, VALIDATION, default_folder
from fotsm.studies.tune.scoring import score
from helpers import fotsm_cli
from test_tune import TUNE, write

INFEASIBLE = TUNE.replace("trials = 8", "trials = 3").replace("max_abs_u = 100.0", "max_abs_u = 1.0")


def test_a_constraint_whose_quantile_is_infinite_is_not_reached_not_1e3() -> None:
    scenarios = {
        "t_conv": np.array([1.0, np.inf]),
        "residual_band": np.array([1e-4, np.inf]),
        "chattering": np.ones(2),
        "max_abs_u": np.array([5.0, np.inf]),
        "energy": np.ones(2),
        "ok": np.array([True, False]),
        "converged": np.array([True, False]),
    }
    limits = TuneConstraints(max_abs_u=10.0, deadline=2.0)
    scored = score(scenarios, limits, "mean", horizon=3.0)
    assert scored.unreached == ("max_abs_u", "deadline") and scored.constraints["max_abs_u"] == 1e3  # optuna's value
    record = scored.as_dict()
    assert _constraint(record, "max_abs_u") == "not reached" and _constraint(record, "success_rate") == "0.5"
    assert "the 100% quantile is not reached (more than 0% of the scenarios stopped early" in violations(scored, limits)[1]


def test_few_feasible_trials_are_counted_and_warned_of() -> None:
    assert feasible_text(13, 300) == "13 of 300 trials (4.3%) met every constraint"
    assert few_feasible_warning(15, 300) is None
    warning = few_feasible_warning(13, 300)
    assert warning is not None and warning.startswith("Few trials met the constraints (13 of 300, under 5%)")


def test_a_successful_tune_replaces_an_earlier_failed_ones_file_and_says_so(tmp_path: Path, capsys, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "out"
    code, _, err = fotsm_cli(capsys, monkeypatch, "tune", str(write(tmp_path, INFEASIBLE)), "--workers", "0", "--out", str(out))
    assert code == 1 and (out / LEAST_INFEASIBLE).is_file()
    assert "0 of 3 trials (0.0%) met every constraint" in err and "warning: Few trials met the constraints (0 of 3" in err
    report = (out / "report.md").read_text()
    assert "e+03" not in report and "1000" not in report
    code, out_text, err = fotsm_cli(capsys, monkeypatch, "tune", str(write(tmp_path)), "--workers", "0", "--out", str(out))
    assert code == 0, err
    assert not (out / LEAST_INFEASIBLE).exists() and (out / TUNED).is_file()
    assert f"removed {out / LEAST_INFEASIBLE}: an earlier tune's result in this folder, replaced by this tune's" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["removed"] == [LEAST_INFEASIBLE] and 0 < summary["feasible_trials"] <= summary["trials"] == 8
    counts = summary["validation"]["outcomes"]["tuned"]
    assert sum(counts.values()) == 16 and counts["converged"] == round(16 * summary["validation"]["tuned"]["success_rate"])
    assert f"validation: {counts['converged']} of 16 fresh scenarios converged by the deadline" in out_text
    report = (out / "report.md").read_text()
    assert f"- {summary['feasible_trials']} of 8 trials" in report and "- the tuned design, of the 16 scenarios: " in report
    code, _, err = fotsm_cli(
        capsys, monkeypatch, "tune", str(write(tmp_path, INFEASIBLE, "again.toml")), "--workers", "0", "--out", str(out)
    )
    assert code == 1 and (out / LEAST_INFEASIBLE).is_file()
    for name in (TUNED, START, f"{VALIDATION}/"):
        assert f"removed {out / name}" in err
    assert not (out / TUNED).exists() and not (out / VALIDATION).exists()


def test_the_runs_of_a_tuned_file_are_named_after_its_tune(tmp_path: Path) -> None:
    tuned = tmp_path / "results" / "tune_case2-tune" / "tuned.toml"
    assert result_stem(tuned) == "tune_case2-tuned" and run_folder(tuned) == Path("results/tune_case2-tuned")
    assert sweep_folder(tuned) == Path("results/tune_case2-tuned-sweep")
    assert result_stem(tmp_path / "mine" / "least-infeasible.toml") == "mine-least-infeasible"
    assert run_folder("examples/paper_case2.toml") == Path("results/paper_case2") and default_folder("x/tune_case2.toml") == Path(
        "results/tune_case2-tune"
    )
    assert {TUNED, LEAST_INFEASIBLE, START} == {f"{name}.toml" for name in TUNE_FILES}
