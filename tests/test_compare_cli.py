"""`fotsm compare`: figures, table and JSON; the sweep; one-line errors with exit code 2.

The command runs in-process through the entry point (`main()` reads sys.argv), so the numba
functions compiled by one test serve the next.
"""

import json
from pathlib import Path

import pytest

from fotsm.cli.main import main


def fotsm(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], *arguments: str) -> tuple[int, str, str]:
    monkeypatch.setattr("sys.argv", ["fotsm", *arguments])
    with pytest.raises(SystemExit) as stop:
        main()
    captured = capsys.readouterr()
    return int(stop.value.code or 0), captured.out, captured.err


def test_compare_case_2_writes_the_figures_the_table_and_json(tmp_path: Path, monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    code, out, err = fotsm(monkeypatch, capsys, "compare", "--case", "2", "--out", str(tmp_path), "--json")
    assert code == 0, err
    record = json.loads(out)
    assert record["case"] == 2 and record["switching_gain"] == 40.0 and len(record["gain_rule"]) >= 5
    rows = {row["name"]: row for row in record["controllers"]}
    assert {
        "model-free (paper)",
        "model-based (paper)",
        "feng-2014",
        "linear-smc",
        "linear-smc-sat",
        "ntsm",
        "super-twisting",
        "model-free, linear",
        "model-based, linear",
    } <= set(rows)
    paper = rows["model-free (paper)"]
    assert paper["needs"] == [] and paper["t_conv_1e-3"] < 2.0 and paper["failure"] is None
    assert {"t_conv_1e-3", "chattering", "max_abs_u", "needs", "reaching_time", "control_energy"} <= set(paper)
    assert rows["linear-smc"]["chattering"] > 100 * paper["chattering"]
    assert rows["feng-2014"]["needs"] == ["model f, b", "bound on |d'|", "bound on |d|"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "compare_case2.md",
        "compare_case2_control.png",
        "compare_case2_sliding.png",
        "compare_case2_states.png",
    ]
    report = (tmp_path / "compare_case2.md").read_text()
    assert "## Gain rule" in report and "| model-free (paper) | nothing (x only) |" in report
    assert "| feng-2014 | model f, b; bound on \\|d'\\|; bound on \\|d\\| |" in report


def test_compare_case_4_prints_the_rule_and_the_table(tmp_path: Path, monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    code, out, err = fotsm(monkeypatch, capsys, "compare", "--case", "4", "--out", str(tmp_path))
    assert code == 0, err
    assert out.startswith("- K = 50: the switching gain") and "| super-twisting |" in out and "ntsm" not in out
    assert (tmp_path / "compare_case4_states.png").stat().st_size > 10_000
    assert (tmp_path / "compare_case4.md").exists() and "figures and report" in err


def test_compare_on_a_mismatched_plant(tmp_path: Path, monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    code, out, err = fotsm(
        monkeypatch,
        capsys,
        "compare",
        "--case",
        "1",
        "--plant",
        "mismatch-2nd-order",
        "--Ts",
        "1e-3",
        "--T",
        "4",
        "--out",
        str(tmp_path),
        "--json",
    )
    assert code == 0, err
    record = json.loads(out)
    assert record["plant"] == "mismatch-2nd-order"
    rows = {row["name"]: row for row in record["controllers"]}
    assert rows["model-free (paper)"]["t_conv_1e-3"] < 2.0 and rows["model-based (paper)"]["residual_band"] > 0.1
    weak = rows["model-free, k+eta = 3"]
    assert weak["failure"].startswith("the state diverged") and weak["t_conv_1e-3"] is None
    report = (tmp_path / "compare_case1_mismatch-2nd-order.md").read_text()
    row = next(line for line in report.splitlines() if line.startswith("| model-free, k+eta = 3 |"))
    assert row.startswith("| model-free, k+eta = 3 | nothing (x only) | stopped at t = 0.4") and "s: the state diverged |" in row


def test_disturbance_sweep_writes_its_map_and_table(tmp_path: Path, monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    code, out, err = fotsm(
        monkeypatch,
        capsys,
        "compare",
        "--case",
        "2",
        "--disturbance-sweep",
        "--amplitudes",
        "0.1,3",
        "--frequencies",
        "20,200",
        "--Ts",
        "1e-3",
        "--T",
        "5",
        "--out",
        str(tmp_path),
        "--json",
    )
    assert code == 0, err
    record = json.loads(out)
    assert record["sweep"]["amplitudes"] == [0.1, 3.0] and record["sweep"]["frequencies_rad_s"] == [20.0, 200.0]
    points = {row["name"]: row["points"] for row in record["controllers"]}
    assert len(points["model-free (paper)"]) == 4 and "model-based, gamma1 = 0.005" in points
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep_case2.md", "sweep_case2.png"]


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (("compare",), "Missing option '--case'"),
        (("compare", "--case", "5"), "Invalid value for '--case'"),
        (("compare", "--case", "2", "--Ts", "0"), "--Ts must be > 0; got 0"),
        (("compare", "--case", "2", "--T", "-1"), "--T must be > 0; got -1"),
        (
            ("compare", "--case", "2", "--plant", "pendulum"),
            "plant must be 'paper' or one of mismatch-2nd-order, paper-2nd-order for Case 2; got 'pendulum'",
        ),
        (("compare", "--case", "2", "--plant", "manipulator-2link"), "states no disturbance bounds"),
        (("compare", "--case", "3", "--plant", "mismatch-2nd-order"), "has 2 states, but Case 3 is of order 3"),
        (("compare", "--case", "2", "--amplitudes", "1"), "--amplitudes and --frequencies need --disturbance-sweep"),
        (("compare", "--case", "2", "--disturbance-sweep", "--amplitudes", "1;2"), "--amplitudes must be a comma-separated list"),
        (("compare", "--case", "2", "--disturbance-sweep", "--frequencies", "-20"), "--frequencies must be > 0; got -20"),
        (("compare", "--case", "2", "--disturbance-sweep", "--tol", "0"), "--tol must be > 0; got 0"),
    ],
)
def test_bad_input_prints_one_line_and_exits_2(
    arguments: tuple[str, ...], message: str, tmp_path: Path, monkeypatch, capsys
) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.chdir(tmp_path)
    code, out, err = fotsm(monkeypatch, capsys, *arguments)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0]
    assert not (tmp_path / "results").exists()
