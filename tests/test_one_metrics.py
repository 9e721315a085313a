"""One metrics implementation: a trajectory measured after `fotsm.simulate` (the array functions of
`fotsm.metrics`) and online by the batch kernel (`BatchRun`) gives the same floats, bit for bit,
and one experiment gives one answer in every output that reports it."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.catalog.controllers import build_controller
from fotsm.errors import DivergenceError
from fotsm.kernels.status import Status
from fotsm.metrics import convergence_time, reaching_time, summarize
from fotsm.metrics.online import NOT_REACHED, required_dwell
from fotsm.metrics.tracking import angle_error_result
from fotsm.simulation import batch
from fotsm.simulation.batch import BatchRun
from fotsm.studies.manipulator import TOLERANCE, manipulator_experiment, run_one
from fotsm.systems.paper import paper_plant
from helpers import fotsm_cli, same_row, stored_row

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "manipulator_2link.toml"


def both_ways(experiment: fotsm.Experiment, tol: float) -> tuple[np.ndarray, list[float]]:
    """The batch row of `experiment`, and the same metrics of `simulate` + `summarize`."""
    controller = experiment.controller
    tracking = getattr(controller, "reference", None)
    row = BatchRun(experiment, tolerance=tol, reference=tracking).execute(experiment.x0[None, :])[0]
    result = fotsm.simulate(experiment)
    return row, stored_row(result if tracking is None else angle_error_result(result, tracking), tol)


def linear_smc_on_case_2() -> fotsm.Experiment:
    plant = paper_plant(2)
    controller = build_controller("linear-smc", plant, 1e-3, c=[2.0], q=5.0, K=40.0)
    return fotsm.Experiment(plant, controller, [1.0, 0.0], 4.0)


EXPERIMENTS = {
    "case 1, model-based": lambda: fotsm.paper_case(1, Ts=1e-3).replace(T=4.0),
    "case 2, model-free": lambda: fotsm.paper_case(2, Ts=1e-3).replace(T=4.0),
    "case 4, third order": lambda: fotsm.paper_case(4, Ts=1e-3).replace(T=5.0),
    "case 2, linear SMC": linear_smc_on_case_2,
    "arm, model-free tracking": lambda: manipulator_experiment("decentralised-model-free", T=3.0),
    "arm, model-based tracking": lambda: manipulator_experiment("multi-joint-model-based", T=3.0),
}


@pytest.mark.parametrize("name", EXPERIMENTS)
@pytest.mark.parametrize("tol", [1e-2, 1e-3])
def test_a_run_and_its_batch_row_give_identical_metrics(name: str, tol: float) -> None:
    row, stored = both_ways(EXPERIMENTS[name](), tol)
    assert same_row(row, stored)  # exact: the same compiled updates in both
    assert row[batch.STATUS] == Status.OK and row[batch.CHATTERING] > 0 and row[batch.MAX_U] > 0


def test_a_tolerance_below_the_band_is_not_reached_both_ways() -> None:
    experiment = fotsm.paper_case(2, Ts=1e-3).replace(T=3.0)
    row, stored = both_ways(experiment, 1e-7)  # the sampled loop rests in a band far above 1e-7
    assert row[batch.T_CONV] == stored[1] == NOT_REACHED and row[batch.BAND] == stored[2] > 1e-7


def test_a_diverging_run_is_not_reached_and_its_effort_matches_the_run_it_stopped() -> None:
    experiment = fotsm.paper_case(2, Ts=1e-3).replace(T=3.0, x0=[0.2, 2.2])
    row = BatchRun(experiment).execute(experiment.x0[None, :])[0]
    with pytest.raises(DivergenceError) as stopped:
        fotsm.simulate(experiment)
    partial = stopped.value.result  # type: ignore[attr-defined]
    assert row[batch.STATUS] == Status.DIVERGED and row[batch.T_CONV] == NOT_REACHED and row[batch.BAND] == np.inf
    assert row[batch.T_END] == partial.t[-1] and row[batch.MAX_U] == summarize(partial, (1e-3,)).max_abs_u


def test_reached_needs_the_dwell_at_the_end_of_the_run() -> None:
    t = np.arange(1001) * 1e-2  # 10 s, 1001 samples: the dwell is 51 samples (0.51 s)
    dwell = required_dwell(t.size)
    assert dwell == math.ceil(0.05 * t.size)
    for last_outside, reached in ((t.size - 1 - dwell, True), (t.size - dwell, False), (t.size - 2, False)):
        signal = np.where(np.arange(t.size) <= last_outside, 1.0, 0.0)
        expected = t[last_outside] if reached else NOT_REACHED
        assert convergence_time(t, signal, 0.5) == reaching_time(t, signal, 0.5) == expected
    assert required_dwell(20) == 10  # at least 10 samples on a short run
    assert convergence_time(t[:5], np.zeros(5), 0.5) == NOT_REACHED  # 5 samples cannot show 10


def test_the_manipulator_file_and_the_manipulator_study_give_one_answer_per_joint(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    code, out, _ = fotsm_cli(capsys, monkeypatch, "run", str(EXAMPLE), "--out", str(tmp_path / "file"), "--json")
    metrics = json.loads(out)["metrics"]
    study = run_one("decentralised-model-free", tmp_path / "study", payload_change=None, model_scale=1.0, Ts=1e-3, T=10.0)
    key = f"t_conv_{TOLERANCE:g}"
    assert code == 0 and metrics["measured"] == "angle error |q_i - q_d,i| (rad)"
    assert [joint[key] for joint in metrics["joints"]] == [joint.convergence_time for joint in study.joints]
    assert metrics[key] == max(joint.convergence_time for joint in study.joints) < 2.0


def test_the_interpreted_batch_kernel_measures_as_the_python_engine_runs() -> None:
    experiment = fotsm.paper_case(2, Ts=1e-3).replace(T=2.0)
    row = BatchRun(experiment, tolerance=0.1, engine="python").execute(experiment.x0[None, :])[0]
    stored = stored_row(fotsm.simulate(experiment, engine="python"), 0.1)
    assert same_row(row, stored) and stored[1] < 1.5
