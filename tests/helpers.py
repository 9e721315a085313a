"""Helpers of the tests of experiment files, sweeps, metrics and the C export: the command line
run in this process, a small experiment file (the paper's Case 2 at Ts = 1e-3, its disturbance
by parameters), the metrics of a stored run laid out as a batch kernel's row, and the check of
a bit-identical agreement of exported C with Python."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

import fotsm
from fotsm.cli.main import main
from fotsm.kernels.status import Status
from fotsm.metrics import summarize
from fotsm.simulation import batch


def fotsm_cli(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, *arguments: str) -> tuple[int, str, str]:
    monkeypatch.setattr(sys, "argv", ["fotsm", *arguments])
    with pytest.raises(SystemExit) as exited:
        main()
    captured = capsys.readouterr()
    return int(exited.value.code or 0), captured.out, captured.err


CASE2_FILE = """
name = "small"
[system]
order = 2
f = "x2**3"
d = "amplitude*sin(frequency*t)"
b = 1
x0 = [1.0, 0.0]
[system.parameters]
amplitude = 0.1
frequency = 20.0
[controller]
kind = "model-free"
alpha = "9/16"
beta = [10, 7]
k_eta = 40
gamma = 50
chi = 5
[simulation]
Ts = 1e-3
T = 3.0
"""


def stored_row(result: fotsm.SimulationResult, tol: float) -> list[float]:
    """What `BatchRun.execute` gives for the run, measured by `summarize` on the stored result."""
    m = summarize(result, (tol,))
    return [
        Status.OK,
        m.convergence_time(tol),
        m.residual_band,
        m.total_variation_rate,
        m.max_abs_u,
        float(result.t[-1]),
        m.control_energy,
    ]


def same_row(row: np.ndarray, stored: list[float]) -> bool:
    """A batch row equals a stored run's metrics: bit for bit, but for the control energy, which
    the batch sums sample by sample and `control_energy` pairwise (to 1e-12 then)."""
    energy = batch.ENERGY
    return row[:energy].tolist() == stored[:energy] and math.isclose(row[energy], stored[energy], rel_tol=1e-12)


def assert_identical(agreement: object) -> None:
    """Every good sample of a `fotsm.export.verify.Agreement` bit-identical, no flipped sign of
    s, every status the same."""
    assert agreement.status_mismatches == 0  # type: ignore[attr-defined]
    assert agreement.sign_flips == 0  # type: ignore[attr-defined]
    assert agreement.identical, agreement  # type: ignore[attr-defined]
