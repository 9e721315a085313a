"""The single-precision criterion of `fotsm export-c --verify` (`fotsm.export.rounding`): it
holds for the C of every kind of law on plants in and outside the paper, and it fails, naming
the worst sample, for a C that computes another law; a check of no sample fails too."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.cli.export_c import loop_text
from fotsm.export import c_files, export_c
from fotsm.export.rounding import ROUNDINGS, UNIT_ROUNDOFF, compare_rounded, rounding_allowances, to_float
from fotsm.export.toolchains import ToolchainMissing, host_compiler
from fotsm.export.verify import LoopOutcome, Verification, compare, load_c_controller, random_excursions, verify_export
from fotsm.studies.manipulator import manipulator_experiment
from helpers import fotsm_cli

pytest.importorskip("cffi")
try:
    host_compiler()
except ToolchainMissing as missing:  # pragma: no cover - CI installs gcc
    pytest.skip(str(missing), allow_module_level=True)

#: An expression plant of order 3 outside the paper, with a state-dependent b and a reference of
#: its own: the model-based law knows f and b, the model-free one nothing.
THIRD_ORDER = """
name = "third order"
[system]
order = 3
f = "-2*sin(x1) - x2*x3 + 0.5*x3**3"
d = "0.3*cos(2*t) + 0.1*x1"
b = "1.5 + 0.5*cos(x2)"
x0 = [0.8, -0.4, 0.3]
[controller]
kind = "{kind}"
poles = [-2, -3, -4]
alpha = 0.7
k_eta = 20
gamma = 10
{extra}
[simulation]
Ts = 1e-3
T = 3.0
"""


def third_order(tmp_path: Path, kind: str, extra: str = "") -> fotsm.Experiment:
    path = tmp_path / f"{kind}.toml"
    path.write_text(THIRD_ORDER.format(kind=kind, extra=extra))
    return fotsm.load_experiment(path)[1]


def single(experiment: fotsm.Experiment, controller: fotsm.SampledController | None = None) -> Verification:
    """`--verify` in single precision of the C of `controller` (default: the experiment's own)
    against the experiment's controller."""
    source = experiment.controller if controller is None else controller
    return verify_export(experiment.controller, c_files(source, "single", "single"), experiment)


@pytest.mark.parametrize(
    "make",
    [
        lambda tmp: fotsm.paper_case(1).replace(T=3.0),
        lambda tmp: fotsm.paper_case(4).replace(T=3.0),
        lambda tmp: manipulator_experiment("decentralised-model-free", T=3.0),
        lambda tmp: manipulator_experiment("multi-joint-model-based", T=3.0, model_scale=0.7),
        lambda tmp: third_order(tmp, "model-based"),
        lambda tmp: third_order(
            tmp, "model-free", 'chi = 5.0\nderivative = "levant"\nlevant_lipschitz = 500.0\nregularization = 1e-3'
        ),
    ],
    ids=["case1", "case4", "arm-model-free", "arm-model-based-light", "order3-model-based", "order3-model-free-levant"],
)
def test_the_criterion_holds_for_the_single_precision_c(make, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    verification = single(make(tmp_path))
    assert verification.passed, verification.failures
    for agreement in (verification.trajectory, verification.excursions):
        assert agreement is not None and agreement.checked > 0.9 * agreement.samples
        assert agreement.worst is not None and agreement.worst.ratio <= 1.0


def slower_manifold(controller: fotsm.SampledController) -> fotsm.SampledController:
    manifold = controller.manifold  # type: ignore[attr-defined]
    return controller.replace(manifold=fotsm.FOTSMManifold(manifold.beta * (1 + 1e-4), manifold.alpha))


@pytest.mark.parametrize(
    ("case", "other"),
    [
        (2, lambda c: c.replace(k_eta=40.0 * (1 + 1e-4))),
        (1, lambda c: c.replace(gamma=50.0 * 1.01)),
        (3, slower_manifold),
    ],
    ids=["gain-1e-4-off", "adaptation-1%-off", "beta-1e-4-off"],
)
def test_the_criterion_fails_for_a_c_of_another_law(case: int, other) -> None:  # type: ignore[no-untyped-def]
    """A C exported from a design a little off the controller's (a gain off by 1e-4 relative:
    1700 times float's rounding) is refused, the worst sample named."""
    experiment = fotsm.paper_case(case).replace(T=2.0)
    verification = single(experiment, other(experiment.controller))
    assert not verification.passed
    trajectory = verification.trajectory
    assert trajectory is not None and trajectory.beyond > 0 and trajectory.worst is not None and trajectory.worst.ratio > 1.0
    assert any(f"sample {trajectory.worst.index} " in failure for failure in verification.failures)


def test_the_allowance_is_the_stated_formula_away_from_the_switch() -> None:
    """Where s is far from 0 the allowance of each output is the module's formula: the sum over
    the inputs (t, x, the state) of the larger one-sided change for a perturbation of kappa u
    times the input (the time: at least 1 s), plus kappa u |o| and kappa FLT_MIN."""
    controller = fotsm.paper_case(1).controller
    parts = controller.law_parts()
    t, x, state = to_float([0.25])[0], to_float([0.7, -0.3]), controller.state
    out, allowance, status = rounding_allowances(controller, np.array([t]), x[None, :], state[None, :])
    s_index = parts.n_inputs + state.size + parts.log_names.index("s")
    assert status[0] == 0 and abs(out[0, s_index]) > 100 * allowance[0, s_index]
    h = ROUNDINGS * UNIT_ROUNDOFF

    def outputs(w: np.ndarray) -> np.ndarray:
        z, work, u, log = np.zeros(parts.z_size), np.zeros(parts.work_size), np.zeros(1), np.zeros(len(parts.log_names))
        advanced = w[3:].copy()
        assert parts.prepare is not None
        parts.prepare(w[0], w[1:3], to_float(parts.prepare_params), z)
        assert parts.law(w[0], z, to_float(parts.params), advanced, work, u, log) == 0
        return np.concatenate([u, advanced, log])

    inputs = np.concatenate([[t], x, state])
    reference = outputs(inputs)
    expected = np.zeros_like(reference)
    for j, value in enumerate(inputs):
        step = h * (max(abs(value), 1.0) if j == 0 else abs(value))
        changes = [np.abs(outputs(inputs + sign * step * np.eye(inputs.size)[j]) - reference) for sign in (1.0, -1.0)]
        expected += np.maximum(*changes)
    expected += h * np.abs(reference) + ROUNDINGS * float(np.finfo(np.float32).tiny)
    assert np.array_equal(out[0], reference)
    np.testing.assert_allclose(allowance[0], expected, rtol=1e-12, atol=0.0)


@pytest.mark.parametrize("precision", ["double", "single"])
def test_a_check_of_no_sample_checks_nothing_and_fails(precision: str) -> None:
    controller = fotsm.paper_case(2).controller
    c = load_c_controller(c_files(controller, f"empty_{precision}", precision))
    agreement = compare_rounded(controller, c, iter([])) if precision == "single" else compare(controller, c, iter([]))
    nonfinite = compare_rounded(controller, load_c_controller(c_files(controller, "nan", precision)), [(0.0, np.full(2, np.nan))])
    for checked in (agreement, nonfinite):
        verification = Verification(None, checked, None)
        assert not verification.passed and "checked nothing" in verification.failures[0]


def test_a_convergence_time_not_reached_reads_so() -> None:
    text = loop_text(LoopOutcome(0.5, math.inf, 0.4, 1.2, 0.1, -1).as_dict())
    assert "t_conv(1e-3) not reached (engine 1.200 s)" in text and "inf" not in text
    assert LoopOutcome(0.5, math.inf, 0.4, math.inf, 0.1, -1).as_dict()["t_conv_1e-3"] is None


def test_the_command_fails_with_exit_1_naming_the_worst_sample(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """`fotsm export-c FILE --precision single --verify` of a C that is not the file's law
    (the export swapped for one of a gain 1e-4 off) exits with 1 and says which sample."""
    import fotsm.cli.export_c as command

    def off_export(controller, name, folder, precision, frozen):  # type: ignore[no-untyped-def]
        return export_c(controller.replace(k_eta=float(controller.config["k_eta"]) * (1 + 1e-4)), name, folder, precision, frozen)

    file = tmp_path / "case2.toml"
    file.write_text(Path("examples/paper_case2.toml").read_text().replace("T = 10.0", "T = 1.0"))
    monkeypatch.setattr(command, "export_c", off_export)
    code, out, _ = fotsm_cli(
        capsys, monkeypatch, "export-c", str(file), "--precision", "single", "--verify", "--out", str(tmp_path / "c")
    )
    assert code == 1
    assert "verification FAILED:" in out and "beyond the rounding allowance; the worst, sample " in out
    monkeypatch.undo()
    code, out, _ = fotsm_cli(
        capsys, monkeypatch, "export-c", str(file), "--precision", "single", "--verify", "--json", "--out", str(tmp_path / "c")
    )
    verification = json.loads(out)["verification"]
    assert code == 0 and verification["passed"] and verification["failures"] == []
    assert verification["trajectory"]["worst"]["ratio"] <= 1.0 and verification["trajectory"]["beyond_allowance"] == 0


def test_random_excursions_keep_the_criterion_far_from_the_origin() -> None:
    controller = fotsm.paper_case(3).controller
    agreement = compare_rounded(controller, load_c_controller(c_files(controller, "far", "single")), random_excursions(3, 5.0))
    assert agreement.passed and agreement.refused_by_both > 0
