"""`fotsm run FILE.toml`: simulate an experiment file and write what it gives.

Into the output folder, atomically: the figures of the states (a tracking experiment's angle
errors), of the sliding variable s and of the control (with the law's command and the
actuator's limits when an actuator model is on), `metrics.json` (the
metrics of `fotsm.metrics.summarize`, as `fotsm reproduce` measures them; for a tracking
experiment, of the angle errors |q_i - q_d,i|, overall and per joint, as `fotsm run
manipulator` measures them: `fotsm.metrics.tracking`), the trajectory (t, the states, a
tracking experiment's q_d and errors, the inputs and the controller's logged signals at every
sample: `SimulationResult.columns`) as `trajectory.csv`, `trajectory.parquet` or not at all,
and a copy of the file (with the overrides set, if any). A run that stops early (the state
diverges, a value becomes non-finite) still writes all of these for the samples it reached,
and says why it stopped.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fotsm import _io
from fotsm._io import finite_or_none, finite_record
from fotsm._validation import one_of
from fotsm.errors import SimulationError
from fotsm.files.experiment_file import load_experiment, result_stem
from fotsm.files.overrides import Override
from fotsm.metrics.summary import RunMetrics, summarize
from fotsm.metrics.tracking import MEASURED, angle_error_result, joint_convergence_times
from fotsm.simulation.engine import simulate
from fotsm.simulation.figures import control_figure, sliding_figure, states_figure
from fotsm.simulation.result import SimulationResult

STATES_FIGURE = "states.png"
SLIDING_FIGURE = "sliding.png"
CONTROL_FIGURE = "control.png"
METRICS_FILE = "metrics.json"
SOURCE_FILE = "experiment.toml"
#: How the trajectory is written: its file, or None for not at all.
TRAJECTORY_FILES: dict[str, str | None] = {"csv": "trajectory.csv", "parquet": "trajectory.parquet", "none": None}


@dataclass(frozen=True)
class FileRun:
    """One experiment file simulated: its metrics, and why it stopped if it stopped early."""

    name: str
    file: Path
    folder: Path
    result: SimulationResult
    metrics: RunMetrics
    stopped: str | None
    joints: list[dict[float, float]] | None = None
    trajectory_file: str | None = TRAJECTORY_FILES["csv"]
    removed: tuple[str, ...] = ()

    @property
    def tracking(self) -> bool:
        """Whether the metrics are of a tracking experiment's angle errors."""
        return self.joints is not None

    def as_json(self) -> dict[str, Any]:
        """The record of metrics.json and `fotsm run --json` (inf and nan become null)."""
        record = self.metrics.as_json()
        if self.stopped is not None:  # it did not converge, whatever its last samples say
            record.update({key: None for key in record if key.startswith("t_conv_")})
        u = self.result.u
        record.update(u_min=float(np.min(u)), u_max=float(np.max(u)))
        record = finite_record(record)
        if self.joints is not None:
            record["measured"] = MEASURED
            record["joints"] = [
                {"joint": i + 1, **{f"t_conv_{tol:g}": None if self.stopped else finite_or_none(v) for tol, v in times.items()}}
                for i, times in enumerate(self.joints)
            ]
        return {
            "name": self.name,
            "file": str(self.file),
            "stopped": self.stopped,
            "t_end": float(self.result.t[-1]),
            "samples": int(self.result.t.size),
            "Ts": self.result.Ts,
            "metrics": record,
            "files": [STATES_FIGURE, SLIDING_FIGURE, CONTROL_FIGURE, METRICS_FILE, *self.written_trajectory, SOURCE_FILE],
        }

    @property
    def written_trajectory(self) -> list[str]:
        """The trajectory's file, if one was written."""
        return [] if self.trajectory_file is None else [self.trajectory_file]


def default_folder(path: str | Path) -> Path:
    """results/<file name> (for a tune's tuned.toml: results/<tune>-tuned, `result_stem`)."""
    return Path("results") / result_stem(path)


def run_experiment_file(
    path: str | Path, out_dir: str | Path | None = None, trajectory: str = "csv", overrides: tuple[Override, ...] = ()
) -> FileRun:
    """Simulate the experiment file at `path` with `overrides` set; write its outputs into
    `out_dir`, the trajectory as `trajectory` says ("csv", "parquet" or "none")."""
    trajectory_file = TRAJECTORY_FILES[one_of("trajectory", trajectory, tuple(TRAJECTORY_FILES))]
    loaded, experiment = load_experiment(path, overrides)
    config = loaded.config
    try:
        result = simulate(experiment, divergence_bound=config.simulation.divergence_bound)
        stopped = None
    except SimulationError as error:
        result, stopped = error.result, str(error)  # type: ignore[attr-defined]
    folder = default_folder(path) if out_dir is None else Path(out_dir)
    tolerances = tuple(config.metrics.tolerances)
    if result.reference is not None:
        measured = angle_error_result(result, result.reference)
        joints = joint_convergence_times(result, result.reference, tolerances)
    else:
        measured, joints = result, None
    metrics = summarize(measured, tolerances)
    stale = tuple(name for name in TRAJECTORY_FILES.values() if name not in (None, trajectory_file) and (folder / name).exists())
    run = FileRun(loaded.name, loaded.path, folder, result, metrics, stopped, joints, trajectory_file, stale)
    label = f"{run.name}" + (" (stopped early)" if stopped else "")
    title = f"{label}: angle errors q_i - q_d,i" if run.tracking else f"{label}: states"
    _io.save_figure(states_figure(result, title, config.metrics.tolerances), folder / STATES_FIGURE, dpi=120)
    _io.save_figure(sliding_figure(result, f"{label}: sliding variable"), folder / SLIDING_FIGURE, dpi=120)
    _io.save_figure(control_figure(result, f"{label}: control"), folder / CONTROL_FIGURE, dpi=120)
    if trajectory_file is not None:
        (result.to_parquet if trajectory == "parquet" else result.to_csv)(folder / trajectory_file)
    _io.remove_files(folder, stale)  # an earlier run's trajectory, which this run's would contradict (said by the CLI)
    _io.write_text(folder / METRICS_FILE, json.dumps(run.as_json(), indent=2) + "\n")
    loaded.write_copy(folder / SOURCE_FILE)
    return run
