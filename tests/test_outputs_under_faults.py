"""Outputs under faults and refusals: an export written as one unit (a failure leaves the files as
they were, a killed export's leftovers are removed, saying so), nothing written by a run that is
refused, data written whatever its figures do, checks that cannot pass when they checked
nothing, and errors that name the file's own fields."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import optuna
import pytest

import fotsm
from fotsm import _io
from fotsm.errors import ConfigurationError, FigureWarning, FotsmError, OutputError, RepairWarning
from fotsm.export import emit, export_c
from fotsm.files.experiment_file import load_experiment
from fotsm.studies.run_file import run_experiment_file
from fotsm.studies.sweep.execution import InlineExecutor
from fotsm.studies.tune import prepare_tune
from helpers import CASE2_FILE, fotsm_cli
from test_tune import TUNE

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def write(folder: Path, text: str, name: str = "file.toml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


def test_a_failed_export_leaves_the_files_it_replaces_as_they_were(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    export_c(fotsm.paper_case(2).controller, "ctrl", tmp_path)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    original = os.replace

    def fail_at_the_source(source: str, target: str) -> None:
        if str(target).endswith("ctrl.c") and _io.STAGING_PREFIX in str(source):
            raise OSError(28, "No space left on device", str(target))
        original(source, target)

    monkeypatch.setattr(os, "replace", fail_at_the_source)
    with pytest.raises(OSError, match="No space left"):
        export_c(fotsm.paper_case(3).controller, "ctrl", tmp_path)  # 3 states: another header, renamed first
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before  # the header put back: a matching pair


def test_a_failure_while_staging_changes_no_file(tmp_path: Path) -> None:
    _io.write_files(tmp_path, {"a.h": "old a\n", "a.c": "old c\n"})
    with pytest.raises(TypeError):
        _io.write_files(tmp_path, {"a.h": "new a\n", "a.c": 1})  # type: ignore[dict-item]
    assert (tmp_path / "a.h").read_text() == "old a\n" and (tmp_path / "a.c").read_text() == "old c\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.c", "a.h"]


def test_what_a_killed_export_left_is_removed_saying_so(tmp_path: Path) -> None:
    export_c(fotsm.paper_case(2).controller, "ctrl", tmp_path)
    dead = 2**22 + 12345  # beyond Linux's default pid_max: no such process
    leftover = tmp_path / f"{_io.STAGING_PREFIX}{dead}-x1y2z3"
    leftover.mkdir()
    (leftover / "ctrl.h").write_text("half")
    alive = tmp_path / f"{_io.STAGING_PREFIX}{os.getpid()}-busy"  # another export of this process at work
    alive.mkdir()
    with pytest.warns(RepairWarning, match=r"removed what a stopped export left in .*: \.fotsm-staging-"):
        export_c(fotsm.paper_case(2).controller, "ctrl", tmp_path)
    assert not leftover.exists() and alive.exists()


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("stddef", r"stddef.h would shadow <stddef.h>"),
        ("stdint", r"stdint.h would shadow <stdint.h>"),
        ("Math", r"Math.h would shadow <math.h>"),
        ("int", r"must not be a C or Python keyword"),
        ("class", r"must not be a C or Python keyword"),
        ("2bad", r"must be a C identifier"),
    ],
)
def test_export_names_that_would_clash_are_refused(name: str, message: str) -> None:
    with pytest.raises(ConfigurationError, match=message):
        emit.check_name(name)


def test_names_c_allows_are_accepted() -> None:
    for name in ("Int", "INT", "Double", "ctrl", "stdint2", "my_law"):
        assert emit.check_name(name) == name


B_ZERO = (
    CASE2_FILE.replace("b = 1", "b = 0")
    .replace('kind = "model-free"', 'kind = "model-based"')
    .replace("chi = 5\n", "")
    .replace("k_eta = 40", "k_eta = 3")
    .replace("T = 3.0", "T = 0.05")
)


def test_a_verification_that_compared_nothing_fails(tmp_path: Path, capsys, monkeypatch) -> None:
    source = write(tmp_path, B_ZERO)
    code, out, err = fotsm_cli(capsys, monkeypatch, "export-c", str(source), "--out", str(tmp_path / "c"), "--verify")
    assert code == 1, err
    assert "verification FAILED:" in out and "excursions: checked nothing: of " in out
    code, out, _ = fotsm_cli(capsys, monkeypatch, "export-c", str(source), "--out", str(tmp_path / "c"), "--verify", "--json")
    report = json.loads(out)["verification"]
    assert code == 1 and not report["passed"] and report["excursions"]["checked"] == 0
    assert any(failure.startswith("trajectory: checked nothing") for failure in report["failures"])


@pytest.mark.parametrize("command", [("export-c", "--verify"), ("export-fmu", "--check"), ("pil",)], ids=lambda c: c[0])
def test_a_verification_too_large_to_hold_writes_no_file(tmp_path: Path, capsys, monkeypatch, command: tuple[str, ...]) -> None:
    source = write(tmp_path, CASE2_FILE.replace("Ts = 1e-3", "Ts = 1e-9").replace("T = 3.0", "T = 1e4"))
    code, _, err = fotsm_cli(capsys, monkeypatch, command[0], str(source), "--out", str(tmp_path / "c"), *command[1:])
    assert code == 2 and err.count("\n") == 1 and "stores" in err, err
    assert not (tmp_path / "c").exists()


def test_huge_horizons_are_one_line_everywhere(tmp_path: Path, capsys, monkeypatch) -> None:
    source = write(tmp_path, CASE2_FILE.replace("Ts = 1e-3", "Ts = 1e-9").replace("T = 3.0", "T = 1e308"))
    for command in ("run", "export-c", "sweep", "tune"):
        code, out, err = fotsm_cli(capsys, monkeypatch, command, str(source), "--out", str(tmp_path / command))
        assert (code, out) == (2, "") and err.count("\n") == 1, (command, err)
        assert "simulation: T = 1e+308 s at Ts = 1e-09 s from t0 = 0 s makes inf samples; at most 9.01e+15" in err
    with pytest.raises(ConfigurationError, match=r"T = 1e\+308 s at Ts = 0.0001 s .* makes inf samples"):
        fotsm.simulate(fotsm.paper_case(2), T=1e308)


def test_a_run_of_huge_states_writes_its_data_whatever_its_figures_do(tmp_path: Path) -> None:
    text = CASE2_FILE.replace("x0 = [1.0, 0.0]", "x0 = [1e300, 0.0]").replace("T = 3.0", "T = 0.01")
    source = write(tmp_path, text + "divergence_bound = 1e308\n")
    with pytest.warns(FigureWarning, match=r"states.png was not drawn \(OverflowError: .*\); the data files are written"):
        run = run_experiment_file(source, tmp_path / "out")
    written = {p.name for p in (tmp_path / "out").iterdir()}
    assert {"experiment.toml", "metrics.json", "trajectory.csv"} <= written and "states.png" not in written
    assert json.loads((tmp_path / "out" / "metrics.json").read_text())["samples"] == run.result.t.size


def test_a_refused_tune_leaves_nothing_behind(tmp_path: Path, capsys, monkeypatch) -> None:
    grid = '[sweep.system.parameters.amplitude]\ndistribution = "grid"\nvalues = [0.1, 0.2]\n[tune]\n'
    refusals = (
        ("validation_scenarios = 16", "validation_scenarios = 1"),  # refused once the tune was checked: by the validation sweep
        ("deadline = 1.9", "deadline = 9.0"),
    )
    for change in refusals:
        source = write(tmp_path, TUNE.replace("[tune]\n", grid).replace(*change))
        code, _, err = fotsm_cli(capsys, monkeypatch, "tune", str(source), "--workers", "0", "--out", str(tmp_path / "out"))
        assert code == 2 and err.count("\n") == 1, err
        assert not (tmp_path / "out").exists()
    assert "tune.constraints.deadline = 9 s is after the run ends at t0 + T = 2 s" in err


def test_a_tune_whose_storage_fails_stops_in_one_line(tmp_path: Path, capsys, monkeypatch) -> None:
    told = []
    tell = optuna.Study.tell

    def full_after_two(self, *arguments, **options):  # type: ignore[no-untyped-def]
        told.append(1)
        if len(told) > 2:
            import sqlalchemy.exc

            raise optuna.exceptions.StorageInternalError("An exception is raised during the commit.") from (
                sqlalchemy.exc.OperationalError("INSERT", {}, Exception("database or disk is full"))
            )
        return tell(self, *arguments, **options)

    monkeypatch.setattr(optuna.Study, "tell", full_after_two)
    source = write(tmp_path, TUNE)
    code, out, err = fotsm_cli(capsys, monkeypatch, "tune", str(source), "--workers", "0", "--out", str(tmp_path / "out"))
    assert (code, out) == (2, ""), err
    lines = [line for line in err.splitlines() if line.startswith("error:")]
    assert len(lines) == 1 and "Traceback" not in err
    assert lines[0].startswith("error: cannot write the study storage 'sqlite:///") and "database or disk is full" in lines[0]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            'derivative = "levant"\nlevant_lipschitz = 10.0\nlevant_order = 10',
            r"levant_order must be at most 5 \(Levant's gains go that far\); got 10$",
        ),
        ('derivative = "levant"\nlevant_lipschitz = -1.0', r"levant_lipschitz must be > 0; got -1"),
        ('derivative = "filtered"\nderivative_time_constant = 0', r"derivative_time_constant must be > 0; got 0"),
    ],
)
def test_errors_name_the_files_own_fields(tmp_path: Path, change: str, message: str) -> None:
    source = write(tmp_path, CASE2_FILE.replace("chi = 5", f"chi = 5\n{change}"))
    with pytest.raises(ConfigurationError, match=message) as refused:
        load_experiment(source)
    assert "derivative.order" not in str(refused.value) and "derivative.lipschitz" not in str(refused.value)
    assert "gains = [" not in str(refused.value)  # no advice a file cannot follow


def test_a_damaged_parquet_chunk_names_its_file_and_the_remedy(tmp_path: Path) -> None:
    from fotsm.studies.sweep.run import prepare_sweep, run_sweep
    from test_sweeps import SWEEP

    source = write(tmp_path, SWEEP.replace("trajectories = 800", "trajectories = 100"))
    sweep = prepare_sweep(source, tmp_path / "out")
    run_sweep(sweep, InlineExecutor())
    chunk = sweep.store.chunk_path(1)
    chunk.write_bytes(chunk.read_bytes()[:-20])
    with pytest.raises(ConfigurationError, match=r"chunk file '.*chunk-000001.parquet' cannot be read .*run the same sweep"):
        sweep.store.read_chunk(1)


JOINT = (EXAMPLES / "manipulator_2link.toml").read_text().replace("T = 10.0", "T = 0.2")


@pytest.mark.parametrize(
    "options",
    [
        'derivative = "levant"\nlevant_lipschitz = 200.0\nlevant_order = 1',
        'derivative = "filtered"\nderivative_time_constant = 0.005',
        "regularization = 1e-3",
    ],
)
def test_the_joint_laws_take_the_loop_options_in_files(tmp_path: Path, options: str) -> None:
    for kind in ("decentralised-model-free", "multi-joint-model-based"):
        text = JOINT.replace('kind = "decentralised-model-free"', f'kind = "{kind}"').replace(
            "chi = 5\n", "chi = 5\n" + options + "\n"
        )
        if kind == "multi-joint-model-based":
            text = text.replace("chi = 5\n", "").replace("k_eta = 40", "k_eta = [20, 10]")
        _, experiment = load_experiment(write(tmp_path, text))
        plain = load_experiment(write(tmp_path, text.replace(options + "\n", ""), "plain.toml"))[1]
        assert np.all(np.isfinite(fotsm.simulate(experiment).x)), kind
        parts, without = experiment.controller.law_parts(), plain.controller.law_parts()
        assert parts.law is without.law and not np.array_equal(parts.params, without.params), kind  # the option is in the law


def test_anti_windup_stays_a_paper_law_option(tmp_path: Path) -> None:
    text = JOINT.replace("chi = 5\n", 'chi = 5\nanti_windup = "clamping"\nu_max = 30.0\n')
    with pytest.raises(FotsmError, match=r"unknown parameter\(s\) anti_windup, u_max for controller 'decentralised-model-free'"):
        load_experiment(write(tmp_path, text))


def test_a_tune_of_an_unwritable_output_is_refused_before_any_work(tmp_path: Path) -> None:
    blocked = tmp_path / "file"
    blocked.write_text("")
    with pytest.raises(OutputError, match="cannot write there"):
        prepare_tune(write(tmp_path, TUNE), blocked / "out")
