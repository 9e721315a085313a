"""fotsm tune: the [tune] schema and its errors, scoring and constraints, resuming an interrupted
study, the tuned file, and that trials change runtime parameters only (nothing recompiles)."""

import json
from pathlib import Path

import numpy as np
import optuna
import pytest
from numba.core import event

import fotsm
from fotsm.errors import ConfigurationError
from fotsm.files.experiment_file import load_experiment, read_experiment_file
from fotsm.files.experiment_schema import TuneConstraints
from fotsm.studies.sweep.execution import DaskExecutor, InlineExecutor
from fotsm.studies.sweep.run import prepare_sweep
from fotsm.studies.sweep.study import Study
from fotsm.studies.tune import prepare_tune, run_tune
from fotsm.studies.tune.problem import TuneProblem, design_config
from fotsm.studies.tune.run import LEAST_INFEASIBLE, TUNED
from fotsm.studies.tune.scoring import score
from fotsm.studies.tune.search import completed, open_study
from fotsm.studies.tune.selection import pareto_front, score_of
from helpers import CASE2_FILE, fotsm_cli

TUNE = (
    CASE2_FILE.replace("T = 3.0", "T = 2.0")
    + """
[sweep]
trajectories = 8
seed = 3
tolerance = 5e-2
[sweep.system.x0]
distribution = "uniform"
low = -1.0
high = 1.0
[tune]
trials = 8
seed = 2
objectives = ["t_conv", "chattering"]
weights = [1.0, 0.001]
validation_scenarios = 16
[tune.constraints]
max_abs_u = 100.0
deadline = 1.9
[tune.free.poles]
low = -6.0
high = -1.5
[tune.free.k_eta]
low = 10.0
high = 60.0
scale = "log"
[tune.free.alpha]
low = 0.5
high = 0.9
"""
)


def write(tmp_path: Path, text: str = TUNE, name: str = "tiny.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def tuned(tmp_path_factory: pytest.TempPathFactory):
    folder = tmp_path_factory.mktemp("tune")
    prepared = prepare_tune(write(folder), folder / "out")
    return prepared, run_tune(prepared, InlineExecutor())


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            ("[tune.free.alpha]", "[tune.free.zeta]"),
            r"tune.free.zeta: zeta is not a parameter of controller 'model-free'; the \[controller\] numbers it may vary are alpha, .*k_eta",
        ),
        (("low = 10.0\nhigh = 60.0", "low = 60.0\nhigh = 10.0"), r"tune.free.k_eta: bounds \[60, 10\] are in the wrong order"),
        (("low = 10.0\nhigh = 60.0", "low = 0.0\nhigh = 60.0"), r"tune.free.k_eta: a log scale needs bounds > 0; got low = 0"),
        (
            ('"t_conv", "chattering"]', '"t_conv", "wobble"]'),
            r"tune.objectives.1 must be 't_conv', 'chattering', 'energy' or 'max_abs_u'; got 'wobble'",
        ),
        (
            ("max_abs_u = 100.0", "max_u = 100.0"),
            r"tune.constraints: unknown field 'max_u'; allowed: max_abs_u, residual_band, deadline",
        ),
        (("weights = [1.0, 0.001]", "weights = [1.0]"), r"tune: weights has 1 entries for 2 objective\(s\)"),
        (("weights = [1.0, 0.001]", 'sampler = "cmaes"'), r"tune: sampler 'cmaes' minimises one objective"),
        (
            ("low = -6.0\nhigh = -1.5", "low = [-6.0, -5.0, -4.0]\nhigh = -1.5"),
            r"tune.free.poles.low has 3 entries; poles has 2 component\(s\)",
        ),
        (
            ("[tune]\n", "[sweep.controller.k_eta]\ndistribution = 'grid'\nvalues = [20, 40]\n[tune]\n"),
            r"tune.free.k_eta: k_eta is also swept",
        ),
        (
            ("low = -6.0\nhigh = -1.5", "low = -6.0\nhigh = 1.5"),
            r"tune.free.poles: at poles = \[1.5, 1.5\] \(the high end of its range\).*negative real parts",
        ),
    ],
)
def test_bad_tune_tables_are_refused_in_one_line(change: tuple[str, str], message: str, tmp_path: Path) -> None:
    assert change[0] in TUNE
    with pytest.raises(ConfigurationError, match=message) as refused:
        prepare_tune(write(tmp_path, TUNE.replace(*change)), tmp_path / "out")
    assert "\n" not in str(refused.value)


def test_a_tune_needs_scenarios_and_a_storage_it_can_open(tmp_path: Path) -> None:
    without_sweep = TUNE[: TUNE.index("[sweep]")] + TUNE[TUNE.index("[tune]") :]
    with pytest.raises(ConfigurationError, match=r"a \[tune\] table needs a \[sweep\] table"):
        prepare_tune(write(tmp_path, without_sweep), tmp_path / "out")
    prepared = prepare_tune(write(tmp_path), tmp_path / "out", storage=f"sqlite:///{tmp_path}/missing/folder/study.db")
    with pytest.raises(ConfigurationError, match=r"cannot open the study storage 'sqlite:///.*': .*unable to open database file"):
        run_tune(prepared, InlineExecutor())


def test_the_cli_reports_bad_input_in_one_line_and_exits_2(tmp_path: Path, capsys, monkeypatch) -> None:
    bad = write(tmp_path, TUNE.replace('scale = "log"', 'scale = "log"\nstep = 2'))
    code, out, err = fotsm_cli(capsys, monkeypatch, "tune", str(bad), "--workers", "0", "--out", str(tmp_path / "out"))
    assert (code, out) == (2, "")
    assert err.strip().count("\n") == 0 and "tune.free.k_eta: unknown field 'step'; allowed: low, high, scale" in err


def test_scores_count_the_scenarios_that_meet_every_constraint() -> None:
    scenarios = {
        "t_conv": np.array([1.0, 2.0, np.inf, 0.5]),
        "residual_band": np.array([1e-3, 1e-3, np.inf, 1e-2]),
        "chattering": np.array([10.0, 20.0, 5.0, 30.0]),
        "max_abs_u": np.array([5.0, 12.0, 50.0, 8.0]),
        "energy": np.ones(4),
        "ok": np.array([True, True, False, True]),
        "converged": np.array([True, True, False, True]),
    }
    limits = TuneConstraints(max_abs_u=10.0, residual_band=5e-3, success_rate=0.25)
    result = score(scenarios, limits, "mean", horizon=4.0)
    assert result.success_rate == 0.25 and result.feasible  # only the first scenario meets all of them
    assert result.objectives["t_conv"] == pytest.approx((1.0 + 2.0 + 4.0 + 0.5) / 4)  # not converged counts as T
    assert result.missed == {"convergence": 0.25, "max_abs_u": 0.5, "residual_band": 0.5}
    strict = score(scenarios, TuneConstraints(max_abs_u=10.0, success_rate=0.75), "max", horizon=4.0)
    assert not strict.feasible and strict.constraints["success_rate"] == pytest.approx(0.25)
    assert strict.constraints["max_abs_u"] == pytest.approx(12.0 / 10.0 - 1.0)  # the 75% quantile of max|u|: 12
    assert strict.objectives["chattering"] == 30.0
    every = score(scenarios, TuneConstraints(max_abs_u=10.0), "mean", horizon=4.0)
    assert every.constraints["max_abs_u"] == 1e3  # the largest max|u| is a diverged run's: clipped


def test_the_tuned_file_meets_the_constraints_loads_and_runs(tuned) -> None:
    prepared, outcome = tuned
    assert outcome.choice.feasible and outcome.validation is not None
    assert len(completed(open_study(prepared.problem, prepared.storage, prepared.study_name))) == 8
    loaded, experiment = load_experiment(prepared.folder / TUNED)
    design = outcome.choice.trial.user_attrs["design"]
    assert (
        loaded.config.controller.parameters()["k_eta"] == design["k_eta"] and "beta" not in loaded.config.controller.parameters()
    )
    np.testing.assert_allclose(np.sort(experiment.controller.manifold.poles.real), np.sort(design["poles"]), rtol=1e-9)
    assert loaded.config.sweep.seed == 4 and loaded.config.sweep.trajectories == 16 and loaded.config.sweep.deadline == 1.9
    assert loaded.config.tune is None
    result = fotsm.simulate(experiment)
    assert np.max(np.abs(result.u)) <= 100.0
    assert prepare_sweep(prepared.folder / TUNED, prepared.folder / "again").study.n_trajectories == 16
    report = (prepared.folder / "report.md").read_text(encoding="utf-8")
    assert "| parameter | start | tuned |" in report and "Validation" in report and "k_eta" in report
    for figure in ("front.png", "history.png", "importances.png"):
        assert (prepared.folder / figure).stat().st_size > 1000
    summary = json.loads((prepared.folder / "summary.json").read_text(encoding="utf-8"))
    assert summary["validation"]["tuned"]["success_rate"] == outcome.validation.tuned.success_rate
    assert summary["chosen"]["objectives"]["t_conv"] <= summary["start"]["objectives"]["t_conv"] + 0.001 * (
        summary["start"]["objectives"]["chattering"] - summary["chosen"]["objectives"]["chattering"]
    )  # the weighted objective is no worse than the start's: the start is trial 0


def test_an_interrupted_tune_resumes_to_the_total(tmp_path: Path) -> None:
    prepared = prepare_tune(write(tmp_path), tmp_path / "out")
    told = []

    def stop_after_three(trial: optuna.trial.FrozenTrial) -> None:
        told.append((trial.number, trial.params))
        if len(told) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_tune(prepared, InlineExecutor(), on_trial=stop_after_three)
    study = open_study(prepared.problem, prepared.storage, prepared.study_name)
    assert [(t.number, t.params) for t in completed(study)] == told
    again = run_tune(prepare_tune(write(tmp_path), tmp_path / "out"), InlineExecutor())
    assert again.summary["run"]["resumed_from"] == 3 and again.summary["run"]["trials_run_now"] == 5
    trials = completed(open_study(prepared.problem, prepared.storage, prepared.study_name))
    assert len(trials) == 8 and [(t.number, t.params) for t in trials[:3]] == told
    more = run_tune(prepared, InlineExecutor(), trials=10)  # raising the total continues the same study
    assert more.summary["run"]["resumed_from"] == 8 and more.summary["trials"] == 10


def test_infeasible_constraints_report_the_least_infeasible_design_and_exit_1(tmp_path: Path, capsys, monkeypatch) -> None:
    path = write(tmp_path, TUNE.replace("trials = 8", "trials = 3").replace("max_abs_u = 100.0", "max_abs_u = 1.0"))
    code, out, err = fotsm_cli(capsys, monkeypatch, "tune", str(path), "--workers", "0", "--out", str(tmp_path / "out"))
    assert (code, out) == (1, "")
    assert "no design meets the constraints; the least infeasible" in err and "max |u| <= 1: the 100% quantile is" in err
    assert (tmp_path / "out" / LEAST_INFEASIBLE).is_file() and not (tmp_path / "out" / TUNED).exists()
    report = (tmp_path / "out" / "report.md").read_text(encoding="utf-8")
    assert "**No design met the constraints.**" in report and "success rate" in report


def test_trials_change_runtime_parameters_only(tmp_path: Path) -> None:
    problem = TuneProblem(read_experiment_file(write(tmp_path)).config)
    designs = [{"poles": [-2.0, -5.0], "k_eta": 40.0, "alpha": 0.5625}, {"poles": [-3.0, -1.5], "k_eta": 12.0, "alpha": 0.8}]
    problem.metrics(designs[0])  # compiles, or loads from numba's cache, once
    with event.install_recorder("numba:compile") as compiling:
        first, second = (problem.metrics(design) for design in designs)
    assert compiling.buffer == []
    assert len({problem.study.parts_for(design).law for design in designs}) == 1  # one law kernel: gains are its parameters
    assert not np.array_equal(first, second)


def test_a_pareto_front_on_two_dask_workers(tmp_path: Path) -> None:
    pareto = TUNE.replace("weights = [1.0, 0.001]", 'sampler = "nsga2"').replace("trials = 8", "trials = 6")
    prepared = prepare_tune(write(tmp_path, pareto), tmp_path / "out")
    outcome = run_tune(prepared, DaskExecutor(workers=2))
    assert outcome.summary["run"]["where"] == "on a local Dask cluster of 2 worker process(es)"
    trials = completed(open_study(prepared.problem, prepared.storage, prepared.study_name))
    assert len(trials) == 6 and all(len(t.values) == 2 for t in trials)
    feasible = [t for t in trials if score_of(t).feasible]
    assert outcome.choice.trial in pareto_front(feasible)
    assert outcome.validation is not None and outcome.validation.scenarios == 16


def test_any_swept_field_is_a_scenario_dimension(tmp_path: Path) -> None:
    swept = TUNE.replace(
        "[tune]\n",
        """[sweep.system.parameters.amplitude]
distribution = "uniform"
low = 0.0
high = 2.0
[sweep.controller.gamma]
distribution = "grid"
values = [5.0, 50.0]
[tune]
""",
    )
    problem = TuneProblem(read_experiment_file(write(tmp_path, swept)).config)
    assert problem.study.columns == ("system.x0_1", "system.x0_2", "system.parameters.amplitude", "controller.gamma")
    assert set(problem.values[:, 3]) == {5.0, 50.0}
    design = {"poles": [-3.0, -4.0], "k_eta": 20.0, "alpha": 0.7}
    alone = Study(design_config(problem.config, problem.sweep, design, problem.space.replaced))
    np.testing.assert_array_equal(
        problem.metrics(design), alone.run_values(problem.values)
    )  # the design, then each row's own draws


@pytest.mark.parametrize(
    ("example", "scenarios", "replaced"),
    [
        ("tune_case2.toml", 300, ("beta", "alphas")),
        ("tune_case3.toml", 150, ("beta", "alphas")),
        ("tune_manipulator.toml", 40, ("beta",)),
    ],
)
def test_the_example_tune_files_are_valid(example: str, scenarios: int, replaced: tuple[str, ...]) -> None:
    path = Path(__file__).resolve().parents[1] / "examples" / example
    problem = TuneProblem(read_experiment_file(path).config)
    problem.check()
    assert problem.n_scenarios == scenarios and "poles" in problem.tune.free and problem.space.replaced == replaced


def test_the_manipulator_example_draws_payloads_the_controller_does_not_know() -> None:
    path = Path(__file__).resolve().parents[1] / "examples" / "tune_manipulator.toml"
    problem = TuneProblem(read_experiment_file(path).config)
    payloads = problem.values[:, problem.study.columns.index("system.parameters.payload")]
    assert 0.0 <= payloads.min() < 0.2 and 1.8 < payloads.max() <= 2.0
    arrays, valid = problem.study.arrays(problem.values, {"k_eta": [20.0, 30.0]})
    assert valid.all() and arrays["prepare_params"].shape[0] == 1 and arrays["plant_params"].shape[0] == problem.n_scenarios
