"""Processor in the loop: the exported C on an emulated Cortex-M4F (qemu-system-arm -M
mps2-an386) in closed loop with the host's plant, against the host sample by sample.

newlib's elementary functions are not glibc's, so the target is held to the tolerance of
`fotsm.export.pil.TOLERANCES` (docs/c-export.md), not to bit-identity; the statuses must agree
at every sample. The tests skip, naming the package, where the toolchain or QEMU is missing.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.export import c_files
from fotsm.export.pil import build_counter, build_firmware, emulated, run_pil
from fotsm.export.toolchains import build_cortex_m4
from fotsm.kernels.status import Status
from helpers import CASE2_FILE, fotsm_cli

for needed, package in (
    ("qemu-system-arm", "qemu-system-arm"),
    ("arm-none-eabi-gcc", "gcc-arm-none-eabi and libnewlib-arm-none-eabi"),
):
    if shutil.which(needed) is None:
        pytest.skip(f"{needed} is not installed (Debian package {package})", allow_module_level=True)


def short_run(case: int | str) -> fotsm.Experiment:
    if isinstance(case, str):
        return fotsm.manipulator_experiment(case, T=0.3)
    return fotsm.paper_case(case).replace(T=0.15)


@pytest.mark.parametrize("precision", ["double", "single"])
@pytest.mark.parametrize("case", [1, 2, 3, 4, "decentralised-model-free", "multi-joint-model-based"])
def test_the_target_follows_the_host_within_the_tolerance(case: int | str, precision: str, tmp_path: Path) -> None:
    run = short_run(case)
    report = run_pil(run, c_files(run.controller, "ctrl", precision), tmp_path)
    assert report.passed, report.failures
    samples = round(run.T / run.controller.Ts)
    assert report.host.samples == report.python.samples == samples
    assert report.host.status_mismatches == report.python.status_mismatches == 0
    assert report.loop.stopped < 0
    if precision == "double":
        assert report.python.max_relative <= 1e-9 and report.python.sign_flips == 0
        assert report.loop.max_state_difference <= 1e-9
    else:
        assert report.loop.max_state_difference <= 1e-4


def test_a_converging_loop_on_the_target_keeps_the_engine_convergence_time(tmp_path: Path) -> None:
    file = tmp_path / "case2.toml"
    file.write_text(CASE2_FILE, encoding="utf-8")
    _, run = fotsm.load_experiment(file)
    report = run_pil(run, c_files(run.controller, "ctrl"), tmp_path / "pil")
    loop = report.loop
    assert math.isfinite(loop.engine_t_conv) and 1.0 < loop.engine_t_conv < 2.5
    assert abs(loop.t_conv - loop.engine_t_conv) <= 1e-3 + 1e-9
    assert report.passed


def test_the_cost_is_counted_per_step_and_the_sizes_are_those_of_the_cortex_m4_build(tmp_path: Path) -> None:
    run = fotsm.paper_case(2).replace(T=0.05)
    costs = {}
    for precision in ("double", "single"):
        files = c_files(run.controller, "ctrl", precision)
        cost = run_pil(run, files, tmp_path / precision).cost
        assert cost.instructions.size == 500 and cost.instructions.min() > 100
        assert cost.controller == build_cortex_m4(files, tmp_path / f"{precision}-object")
        assert cost.image.text > cost.controller.text
        # ctrl_step tail-calls the sample function (with the default parameters folded in):
        # the deepest frame is that function's, and the stack measured holds at least it.
        assert "ctrl_step" in cost.frames and max(cost.frames.values()) > 0
        assert cost.stack.max() >= max(cost.frames.values())
        costs[precision] = cost
    # The Cortex-M4F has a single-precision FPU: double arithmetic runs in software.
    assert np.median(costs["double"].instructions) > 10 * np.median(costs["single"].instructions)


def test_the_instruction_counts_repeat_exactly_and_a_refused_sample_costs_less(tmp_path: Path) -> None:
    files = c_files(fotsm.paper_case(1).controller, "ctrl")
    firmware = build_firmware(files, tmp_path)
    counter = build_counter(tmp_path)
    samples = [(0.0, np.array([0.5, 0.1])), (1e-4, np.array([math.nan, 0.1])), (2e-4, np.array([0.49, 0.09]))]
    runs = []
    for _ in range(2):
        with emulated(files, firmware, tmp_path, counter) as target:
            statuses = [target.step(t, x) for t, x in samples]
            u_after_good = target.recording.u[0]
            runs.append((statuses, target.recording, target.finish()))
    (statuses, recording, counts), (_, _, again) = runs
    assert statuses == [Status.OK, Status.NONFINITE_INPUT, Status.OK]
    assert np.array_equal(recording.u[1], u_after_good) and np.array_equal(recording.state[1], recording.state[0])
    assert np.array_equal(counts, again)
    assert counts[1] < counts[0] / 4


def test_fotsm_pil_writes_its_report_and_refuses_a_controller_file_without_a_plant(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    file = tmp_path / "case2.toml"
    file.write_text(CASE2_FILE, encoding="utf-8")
    out = tmp_path / "pil"
    code, stdout, _ = fotsm_cli(
        capsys, monkeypatch, "pil", str(file), "--precision", "single", "--duration", "0.2", "--out", str(out), "--frozen"
    )
    assert code == 0, stdout
    assert "instructions per step" in stdout and "PIL passed" in stdout
    report = json.loads((out / "pil.json").read_text(encoding="utf-8"))
    assert report["passed"] and report["frozen"] and report["against_host_c"]["samples"] == 200
    assert (out / "controller-pil.elf").is_file() and not (out / "pil.in").exists() and not (out / "pil.out").exists()
    saved = tmp_path / "law.json"
    fotsm.save_controller(fotsm.paper_case(2).controller, saved)
    code, _, stderr = fotsm_cli(capsys, monkeypatch, "pil", str(saved), "--out", str(tmp_path / "x"))
    assert code == 2 and "--experiment" in stderr and len(stderr.strip().splitlines()) == 1


def test_the_check_fails_when_the_target_runs_another_design(tmp_path: Path) -> None:
    run = fotsm.paper_case(1).replace(T=0.05)
    other = c_files(run.controller.replace(k_eta=3.3), "ctrl")
    report = run_pil(run, other, tmp_path)
    assert not report.passed
    assert any("Python's step()" in failure for failure in report.failures)


def test_each_condition_of_the_tolerance_can_fail() -> None:
    from fotsm.export.pil import TOLERANCES
    from fotsm.export.verify import Agreement, LoopOutcome

    good = Agreement("double", 100, 100, 0.0, 0, 0, 0)
    host_loop = LoopOutcome(1e-4, 1.5, 1e-4, 1.5, 0.0, -1)
    tolerance = TOLERANCES["double"]
    assert tolerance.check(good, {"the host C": 0.0}, host_loop, host_loop, 1e-4) == []
    cases = [
        (Agreement("double", 100, 90, 0.0, 0, 3, 0), {"the host C": 0.0}, host_loop, "3 samples with another status"),
        (good, {"the host C": 1e-6}, host_loop, "u apart from the host C's by 1e-06"),
        (good, {"the host C": 0.0}, LoopOutcome(1e-4, 1.5, 1e-4, 1.5, 0.0, 7), "stopped at sample 7"),
        (good, {"the host C": 0.0}, LoopOutcome(1e-4, 1.5003, 1e-4, 1.5, 0.0, -1), "t_conv 1.5003 s"),
        (good, {"the host C": 0.0}, LoopOutcome(5e-4, 1.5, 1e-4, 1.5, 0.0, -1), "band 0.0005"),
        (good, {"the host C": 0.0}, LoopOutcome(1e-4, math.inf, 1e-4, 1.5, 0.0, -1), "t_conv inf s"),
    ]
    for agreement, shares, loop, expected in cases:
        failures = tolerance.check(agreement, shares, loop, host_loop, 1e-4)
        assert len(failures) == 1 and expected in failures[0], (expected, failures)


def test_the_how_to_quotes_what_its_command_prints(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """docs/pil.md's example, run as shown: the lines of the cost and of the agreement with the
    host C are what the page quotes (they are exact for a given toolchain and libm)."""
    root = Path(__file__).resolve().parents[1]
    page = (root / "docs" / "pil.md").read_text(encoding="utf-8")
    quoted = page.split("```text\n", 1)[1].split("```", 1)[0].splitlines()
    monkeypatch.chdir(tmp_path)
    example = str(root / "examples" / "embedded" / "case2_1khz.toml")
    code, stdout, _ = fotsm_cli(
        capsys, monkeypatch, "pil", example, "--name", "controller", "--precision", "single", "--out", "pil"
    )
    assert code == 0
    printed = stdout.splitlines()
    for start in ("against host C:", "instructions per step:", "sizes:", "stack:", "PIL passed"):
        assert [line for line in printed if line.startswith(start)] == [line for line in quoted if line.startswith(start)]


def test_frozen_weights_on_the_target_follow_the_frozen_controller_and_not_the_adapting_one(tmp_path: Path) -> None:
    run = fotsm.paper_case(2).replace(T=0.1)
    report = run_pil(run, c_files(run.controller, "ctrl", frozen=True), tmp_path / "frozen")
    assert report.frozen and report.passed, report.failures
    assert report.python.max_relative <= 1e-9 and report.python.status_mismatches == 0
    assert report.as_dict()["frozen"] is True
    adapting = run_pil(run, c_files(run.controller, "ctrl"), tmp_path / "adapting")
    assert not adapting.frozen and adapting.passed
    # the frozen target's weights stay where they were: its closed loop is not the adapting one's
    assert report.loop.band != adapting.loop.band
