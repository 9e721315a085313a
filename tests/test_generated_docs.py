"""Numbers on the docs pages that come from commands too long for CI: the pages quote files that
the commands wrote (the robustness study's tables and JSON under docs/figures/robustness/, the
Case 2 tune's summary.json under docs/figures/tune_case2/), a fast test checks every quoted
number against those files, and a test marked `slow_command` reruns the command and checks
the files against it (`pytest --run-slow-commands`; the skip names the command)."""

from __future__ import annotations

import functools
import json
import re
from pathlib import Path
from typing import Any

import pytest

from quoted import assert_cells_match, assert_quoted

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
ROBUSTNESS = DOCS / "figures" / "robustness"
TUNE_CASE2 = DOCS / "figures" / "tune_case2" / "summary.json"
STUDIES = ("case1", "case2", "case3", "case4", "manipulator")


@functools.cache
def page(name: str) -> str:
    return (DOCS / name).read_text(encoding="utf-8")


def passage(pattern: str, name: str) -> tuple[str, ...]:
    """The groups of the one passage of docs/`name` that matches `pattern` (any whitespace)."""
    found = re.search(pattern.replace(" ", r"\s+"), page(name))
    assert found, f"docs/{name} no longer says {pattern!r}"
    return found.groups()


@functools.cache
def study(stem: str) -> dict[str, Any]:
    """The shipped JSON of `fotsm robustness --case ...`."""
    return json.loads((ROBUSTNESS / f"robustness_{stem}.json").read_text(encoding="utf-8"))


def summary_row(stem: str, controller: str) -> dict[str, Any]:
    return next(row for row in study(stem)["summary"] if row["controller"] == controller)


def point(stem: str, controller: str, axis: str, value: float, variant: str = "default") -> dict[str, Any]:
    return next(
        p
        for p in study(stem)["points"]
        if p["controller"] == controller and p["axis"] == axis and p["variant"] == variant and p["value"] == value
    )


# --- the robustness study: docs/figures/robustness/ against the command --------------------------


def case_of(stem: str) -> str:
    """The --case of a study's file name."""
    return stem.removeprefix("case")


def study_report(command: str, case: str) -> str:
    """The report `fotsm <command> --case <case>` writes (robustness or discretization)."""
    from fotsm.studies import discretization, robustness

    which = int(case) if case.isdigit() else case
    if command == "robustness":
        return robustness.render_report(robustness.robustness(which))
    return discretization.render_report(discretization.discretization_study(which))


@pytest.mark.parametrize(
    ("command", "stem"),
    [
        pytest.param(
            command,
            stem,
            marks=pytest.mark.slow_command(f"fotsm {command} --case {case_of(stem)} --out docs/figures/{command}"),
        )
        for command in ("robustness", "discretization")
        for stem in STUDIES
    ],
)
def test_the_shipped_tables_are_the_commands(command: str, stem: str) -> None:
    """`fotsm robustness --case N` and `fotsm discretization --case N` (1-4, manipulator) write
    the shipped <command>_<case>.md under docs/figures/<command>/, line by line, its numbers to
    the digits shown."""
    printed = study_report(command, case_of(stem)).splitlines()
    shipped = (DOCS / "figures" / command / f"{command}_{stem}.md").read_text(encoding="utf-8").splitlines()
    assert len(printed) == len(shipped)
    for number, (quoted, measured) in enumerate(zip(shipped, printed, strict=True), start=1):
        assert_cells_match(quoted, measured, f"{command}_{stem}.md:{number}")


@pytest.mark.parametrize("stem", STUDIES)
def test_the_shipped_tables_are_their_json(stem: str) -> None:
    """The shipped robustness_<case>.md and .json are of one run: every controller's ideal
    band and the derived slopes of the summary table are the JSON's."""
    lines = (ROBUSTNESS / f"robustness_{stem}.md").read_text(encoding="utf-8").splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("| controller | ideal band |"))
    for line in lines[header + 2 :]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        row = summary_row(stem, cells[0])
        for cell, key in ((cells[1], "ideal_band"), (cells[4], "noise_slope"), (cells[5], "ts_slope")):
            if cell == "-":
                assert row[key] is None, f"{stem} {cells[0]} {key}: '-' on the page, {row[key]} in the JSON"
            else:
                assert_quoted(cell, row[key], f"{stem} {cells[0]} {key}")


def test_the_real_loops_page_on_the_arm_quotes_the_shipped_study() -> None:
    """docs/real-loops.md's paragraph on the two-link arm (`fotsm robustness --case manipulator`)."""
    free = "decentralised-model-free"
    low, high, ideal, noisy, worst, noise_slope, ts_slope = passage(
        r"law keeps TV at (\S+)-(\S+) /s under every noise level \(its band: (\S+) ideal, (\S+) at noise 1e-5, (\S+) at 1e-2; "
        r"it grows as noise\^(\S+), and as Ts\^(\S+) in the ideal loop\)",
        "real-loops.md",
    )
    tv = [p["chattering"] for p in study("manipulator")["points"] if p["controller"] == free and p["axis"] == "noise_std"]
    assert_quoted(low, min(tv), "arm: least TV under noise")
    assert_quoted(high, max(tv), "arm: largest TV under noise")
    assert_quoted(ideal, summary_row("manipulator", free)["ideal_band"], "arm: ideal band")
    assert_quoted(noisy, point("manipulator", free, "noise_std", 1e-5)["band"], "arm: band at noise 1e-5")
    assert_quoted(worst, point("manipulator", free, "noise_std", 1e-2)["band"], "arm: band at noise 1e-2")
    assert_quoted(noise_slope, summary_row("manipulator", free)["noise_slope"], "arm: band slope against noise")
    assert_quoted(ts_slope, summary_row("manipulator", free)["ts_slope"], "arm: band slope against Ts")
    model_based, pd = passage(
        r"the multi-joint model-based law's TV grows tenfold at noise (\S+), the computed-torque PD's at (\S+)\.", "real-loops.md"
    )
    assert_quoted(
        model_based, summary_row("manipulator", "multi-joint-model-based")["tenfold_chattering_noise"], "arm: tenfold TV"
    )
    assert_quoted(pd, summary_row("manipulator", "computed-torque-pd")["tenfold_chattering_noise"], "arm: PD tenfold TV")
    low_band, high_band, smc_tv, smc_band = passage(
        r"leave the reference \(band (\S+)-(\S+) rad\); only the joint-space linear SMC, whose torque switches at every sample "
        r"\(TV (\S+) /s\), stays on it \(band (\S+)\)",
        "real-loops.md",
    )
    saturated = [
        point("manipulator", name, "saturation", 0.25)["band"] for name in (free, "multi-joint-model-based", "computed-torque-pd")
    ]
    assert_quoted(low_band, min(saturated), "arm at 25%: least band")
    assert_quoted(high_band, max(saturated), "arm at 25%: largest band")
    assert_quoted(smc_tv, summary_row("manipulator", "joint-linear-smc")["ideal_chattering"], "arm: the linear SMC's TV")
    assert_quoted(smc_band, point("manipulator", "joint-linear-smc", "saturation", 0.25)["band"], "arm: the linear SMC at 25%")


def test_the_real_loops_page_quotes_the_sample_period_slopes() -> None:
    quoted = passage(
        r"the band falls as Ts\^p with p = (\S+) \(model-based, Case 1\), (\S+) \(Case 3\), (\S+) \(model-free, Case 2\), (\S+) "
        r"\(Case 4\); (\S+) on the linear manifold, (\S+) for the linear SMC, (\S+) for the super-twisting algorithm \(Case 1\)",
        "real-loops.md",
    )
    measured = [
        summary_row("case1", "model-based (paper)")["ts_slope"],
        summary_row("case3", "model-based (paper)")["ts_slope"],
        summary_row("case2", "model-free (paper)")["ts_slope"],
        summary_row("case4", "model-free (paper)")["ts_slope"],
        summary_row("case1", "model-based, linear")["ts_slope"],
        summary_row("case1", "linear-smc")["ts_slope"],
        summary_row("case1", "super-twisting")["ts_slope"],
    ]
    for text, value in zip(quoted, measured, strict=True):
        assert_quoted(text, value, "accuracy order")


@pytest.mark.parametrize("stem", STUDIES)
def test_the_shipped_json_is_strict_json(stem: str) -> None:
    """No Infinity or NaN (which JSON does not have): a value not reached is null."""

    def refuse(constant: str) -> None:
        raise AssertionError(f"robustness_{stem}.json holds {constant}")

    json.loads((ROBUSTNESS / f"robustness_{stem}.json").read_text(encoding="utf-8"), parse_constant=refuse)


def test_the_real_loop_example_of_the_arm_tracks_in_the_quoted_band(tmp_path: Path) -> None:
    """`fotsm run examples/manipulator_real_loop.toml`: the residual band docs/real-loops.md quotes."""
    from fotsm.studies.run_file import run_experiment_file

    (band,) = passage(r"tracks at the torque limit with a band of (\S+) rad over the last 2 s", "real-loops.md")
    run = run_experiment_file(ROOT / "examples" / "manipulator_real_loop.toml", tmp_path)
    assert_quoted(band, run.as_json()["metrics"]["residual_band"], "the arm's real loop: band")


# --- the tunes: docs/tuning.md against the summaries that `fotsm tune ... --workers 0` wrote ----


@functools.cache
def tune_file(folder: str, name: str = "summary.json") -> dict[str, Any]:
    return json.loads((DOCS / "figures" / folder / name).read_text(encoding="utf-8"))


def table_row(name: str, first_cell: str) -> list[str]:
    """The cells of the row of a table of docs/`name` whose first cell starts with `first_cell`."""
    for line in page(name).splitlines():
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
        if cells and cells[0].startswith(first_cell):
            return cells
    raise AssertionError(f"docs/{name} has no row {first_cell!r}")


def numbers(cell: str) -> list[str]:
    return re.findall(r"-?\d+(?:\.\d+)?", cell)


def assert_percent(cell: str, share: float, what: str) -> None:
    assert_quoted(cell.rstrip("%"), 100 * share, what)


def test_the_case_2_tune_table_is_the_shipped_summary() -> None:
    summary, tuned, start = (
        tune_file("tune_case2"),
        tune_file("tune_case2", "validation-summary.json"),
        tune_file("tune_case2", "validation-start-summary.json"),
    )
    validation = summary["validation"]
    for label, key, sweep in (
        ("paper, Table 2", "start", start),
        (f"tuned (trial {summary['chosen']['trial']})", "chosen", tuned),
    ):
        row, record = table_row("tuning.md", label), summary[key]
        design = record["design"]
        for quoted, value in zip(numbers(row[1]), sorted(design["poles"], reverse=True), strict=True):
            assert_quoted(quoted, value, f"{label}: pole")
        for cell, name in zip(row[2:6], ("alpha", "k_eta", "chi", "gamma"), strict=True):
            assert_quoted(cell, design[name], f"{label}: {name}")
        objectives = validation["tuned" if key == "chosen" else "start"]["objectives"]
        assert_quoted(row[6], objectives["t_conv"], f"{label}: t_conv mean")
        assert_quoted(row[7], objectives["chattering"], f"{label}: chattering")
        mean, worst = numbers(row[8])
        assert_quoted(mean, objectives["max_abs_u"], f"{label}: mean max|u|")
        assert_quoted(worst, sweep["max_abs_u"]["max"], f"{label}: worst max|u|")
        assert_percent(row[9], record["success_rate"], f"{label}: tuning success")
        assert_percent(row[10], validation["tuned" if key == "chosen" else "start"]["success_rate"], f"{label}: validation")
    assert f"tuned (trial {summary['chosen']['trial']})" in page("tuning.md")
    feasible, trials, share = passage(r"Only (\d+) of the (\d+) trials \((\S+)%\) met every constraint", "tuning.md")
    assert (int(feasible), int(trials)) == (summary["feasible_trials"], summary["trials"])
    assert_quoted(share, 100 * summary["feasible_trials"] / summary["trials"], "share of feasible trials")
    converged, diverged = passage(
        r"converges by 3 s in (\d+) of them:[\s\S]*?None of the 2000 diverges; the other (\d+) run", "tuning.md"
    )
    outcomes = validation["outcomes"]["tuned"]
    assert (int(converged), int(diverged), outcomes["diverged"]) == (outcomes["converged"], outcomes["not_converged"], 0)


def test_the_manipulator_tune_table_is_the_shipped_summary() -> None:
    summary = tune_file("tune_manipulator")
    validation = summary["validation"]
    for label, key, sweep_name in (
        ("start", "start", "validation-start-summary.json"),
        ("tuned, 100 trials", "chosen", "validation-summary.json"),
    ):
        row, record, sweep = table_row("tuning.md", label), summary[key], tune_file("tune_manipulator", sweep_name)
        scored = validation["tuned" if key == "chosen" else "start"]
        for quoted, value in zip(numbers(row[1]), sorted(record["design"]["poles"], reverse=True), strict=True):
            assert_quoted(quoted, value, f"{label}: pole")
        k_eta = record["design"]["k_eta"]
        for quoted, value in zip(numbers(row[2]), k_eta if isinstance(k_eta, list) else [k_eta, k_eta], strict=True):
            assert_quoted(quoted, value, f"{label}: k_eta")
        assert_quoted(row[3], record["design"]["chi"], f"{label}: chi")
        assert_percent(row[4], record["success_rate"], f"{label}: tuning success")
        assert_percent(row[5], scored["success_rate"], f"{label}: validation success")
        assert_quoted(row[6], scored["objectives"]["t_conv"], f"{label}: t_conv")
        assert_quoted(row[7], scored["objectives"]["chattering"], f"{label}: chattering")
        mean, worst = numbers(row[8])
        assert_quoted(mean, scored["objectives"]["max_abs_u"], f"{label}: mean max|tau|")
        assert_quoted(worst, sweep["max_abs_u"]["max"], f"{label}: worst max|tau|")
    (feasible,) = passage(r"(\d+) of the 100 trials met every constraint", "tuning.md")
    assert int(feasible) == summary["feasible_trials"]


@pytest.mark.parametrize(
    ("example", "folder"),
    [
        pytest.param(name, folder, marks=pytest.mark.slow_command(f"fotsm tune examples/{name}.toml --workers 0"))
        for name, folder in (("tune_case2", "tune_case2"), ("tune_case3", "tune_case3"), ("tune_manipulator", "tune_manipulator"))
    ],
)
def test_the_shipped_tune_summaries_are_the_commands(example: str, folder: str, tmp_path: Path) -> None:
    """`fotsm tune examples/<file> --workers 0` (reproducible in this process) chooses the
    shipped summary's trial and design, with its scores."""
    from fotsm.studies.sweep.execution import InlineExecutor
    from fotsm.studies.tune.run import prepare_tune, run_tune

    summary = run_tune(prepare_tune(ROOT / "examples" / f"{example}.toml", tmp_path / "out"), InlineExecutor()).summary
    shipped = tune_file(folder)
    assert (summary["chosen"]["trial"], summary["feasible_trials"]) == (shipped["chosen"]["trial"], shipped["feasible_trials"])
    for key in ("start", "chosen"):
        for name, value in shipped[key]["design"].items():
            assert summary[key]["design"][name] == pytest.approx(value, rel=1e-9)
        assert summary[key]["success_rate"] == shipped[key]["success_rate"]
    assert summary["validation"]["outcomes"] == shipped["validation"]["outcomes"]


# --- the C export: docs/c-export.md against the builds and --verify -----------------------------


def test_the_cortex_m4_sizes_of_the_paper_cases_are_the_builds(tmp_path: Path) -> None:
    """The -O2 double / single columns of docs/c-export.md's Cortex-M4F size table (text /
    data / bss in bytes, `arm-none-eabi-gcc -O2`), built from the paper's controllers."""
    import fotsm
    from fotsm.export import c_files
    from fotsm.export.toolchains import ToolchainMissing, build_cortex_m4

    for case, law in ((1, "model-based"), (2, "model-free")):
        row = table_row("c-export.md", f"Case {case} {law}")
        assert row[0] == f"Case {case} {law}", row
        controller = fotsm.paper_case(case).controller
        for cell, precision in zip(row[1:3], ("double", "single"), strict=True):
            try:
                sizes = build_cortex_m4(c_files(controller, f"m4_{case}_{precision}", precision), tmp_path / f"{case}{precision}")
            except ToolchainMissing as missing:
                pytest.skip(str(missing))
            assert cell == f"{sizes.text} / {sizes.data} / {sizes.bss}", f"Case {case} {precision}: the page says {cell}"


@pytest.mark.slow_command("fotsm export-c examples/paper_case2.toml --precision single --verify")
def test_the_single_precision_verification_of_case_2_is_as_quoted(tmp_path: Path) -> None:
    import fotsm
    from fotsm.export import c_files
    from fotsm.export.verify import verify_export

    checked, total, trajectory, excursions = passage(
        r"gives, along the 10 s run, (\d+) of (\d+) samples within it, the nearest at (\S+) of its allowance, and on the random "
        r"excursions (\S+)\.",
        "c-export.md",
    )
    experiment = fotsm.load_experiment(ROOT / "examples" / "paper_case2.toml")[1]
    verification = verify_export(experiment.controller, c_files(experiment.controller, "quoted", "single"), experiment)
    assert verification.passed and verification.trajectory is not None
    assert (verification.trajectory.checked, verification.trajectory.samples) == (int(checked), int(total))
    assert_quoted(trajectory, verification.trajectory.worst.ratio, "Case 2 single: nearest the allowance")  # type: ignore[union-attr]
    assert_quoted(excursions, verification.excursions.worst.ratio, "Case 2 single: excursions")  # type: ignore[union-attr]


def test_the_case_3_tune_table_is_the_shipped_summary() -> None:
    summary = tune_file("tune_case3")
    validation = summary["validation"]
    for label, key, sweep_name in (
        ("paper, Table 3", "start", "validation-start-summary.json"),
        (f"tuned (trial {summary['chosen']['trial']})", "chosen", "validation-summary.json"),
    ):
        row, record, sweep = table_row("tuning.md", label), summary[key], tune_file("tune_case3", sweep_name)
        scored = validation["tuned" if key == "chosen" else "start"]
        for quoted, value in zip(numbers(row[1]), sorted(record["design"]["poles"], reverse=True), strict=True):
            assert_quoted(quoted, value, f"{label}: pole")
        for cell, name in zip(row[2:5], ("alpha", "k_eta", "gamma"), strict=True):
            assert_quoted(cell, record["design"][name], f"{label}: {name}")
        mean, worst = numbers(row[5])
        assert_quoted(mean, scored["objectives"]["t_conv"], f"{label}: t_conv mean")
        assert_quoted(worst, sweep["t_conv"]["max"], f"{label}: t_conv max")
        assert_quoted(row[6], scored["objectives"]["chattering"], f"{label}: chattering")
        mean, worst = numbers(row[7])
        assert_quoted(mean, scored["objectives"]["max_abs_u"], f"{label}: mean max|u|")
        assert_quoted(worst, sweep["max_abs_u"]["max"], f"{label}: worst max|u|")
        assert_percent(row[8], scored["success_rate"], f"{label}: validation success")
    assert f"tuned (trial {summary['chosen']['trial']})" in page("tuning.md")
    feasible, fresh, tuning = passage(
        r"(\d+) of the 200 trials met every constraint; at 95% the tuned design meets the constraints in (\S+)% of the fresh "
        r"scenarios \((\S+)% of the tuning ones\)",
        "tuning.md",
    )
    assert int(feasible) == summary["feasible_trials"]
    assert_percent(fresh, validation["tuned"]["success_rate"], "Case 3 validation")
    assert_percent(tuning, summary["chosen"]["success_rate"], "Case 3 tuning")


# --- the discretization study: docs/figures/discretization/ against the command -------------------

DISCRETIZATION = DOCS / "figures" / "discretization"
DIGITAL = "digital-sliding-mode.md"
TARGETS = {"Case 1": "case1", "Case 2": "case2", "Case 3": "case3", "Case 4": "case4", "arm": "manipulator"}


@functools.cache
def discretization(stem: str) -> dict[str, Any]:
    """The shipped JSON of `fotsm discretization --case ...`."""
    return json.loads((DISCRETIZATION / f"discretization_{stem}.json").read_text(encoding="utf-8"))


def discretization_values(stem: str) -> list[float]:
    """Every number of a shipped discretization study: its points' metrics and its slopes."""
    study = discretization(stem)
    values = [p[key] for p in study["points"] for key in ("band", "chattering", "t_conv")]
    values += [s[key] for s in study["slopes"] for key in ("band_slope", "tv_slope")]
    return [v for v in values if v is not None]


def test_the_digital_sliding_mode_table_quotes_the_shipped_studies() -> None:
    """Each row of docs/digital-sliding-mode.md's table: the default Ts's points and the ideal slopes."""
    lines = page(DIGITAL).splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("| target | law | variant | band, ideal"))
    rows = 0
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        target, law, variant, *numbers = (c.strip() for c in line.strip("|").split("|"))
        study = discretization(TARGETS[target])
        Ts = 1e-3 if target == "arm" else 1e-4

        def at(
            loop: str, law: str = law, variant: str = variant, study: dict[str, Any] = study, Ts: float = Ts
        ) -> dict[str, Any]:
            return next(p for p in study["points"] if (p["law"], p["variant"], p["loop"], p["Ts"]) == (law, variant, loop, Ts))

        slopes = next(s for s in study["slopes"] if (s["law"], s["variant"], s["loop"]) == (law, variant, "ideal"))
        ideal, noisy = at("ideal"), at("noise 1e-05")
        measured = [
            ideal["band"],
            noisy["band"],
            ideal["chattering"],
            noisy["chattering"],
            slopes["band_slope"],
            slopes["tv_slope"],
        ]
        for cell, value in zip(numbers[:6], measured, strict=True):
            assert_quoted(cell, value, f"{target} {law} {variant}")
        if numbers[6] == "not reached":
            assert ideal["t_conv"] is None
        else:
            assert_quoted(numbers[6], ideal["t_conv"], f"{target} {law} {variant} t_conv")
        rows += 1
    assert rows >= 30


def test_the_digital_sliding_mode_passages_quote_numbers_of_the_shipped_studies() -> None:
    """Every number of the page's measured passages (after its table), and of docs/claims.md's
    summary of them, is a value of one of the shipped studies, to the digits shown."""
    text, claims = page(DIGITAL), page("claims.md")
    passages = text[text.index('**Does "chattering-free" hold') : text.index("The same implicit laws are one more variant")]
    passages += claims[claims.index("## Digital sliding mode") : claims.index("fotsm's implicit linear SMC agrees with Siconos")]
    values = [v for stem in TARGETS.values() for v in discretization_values(stem)]
    #: the grid's noise and periods, gains, the derivation's factors and orders: words, not measurements
    words_not_measured = {"1e-5", "1e-2", "1e-4", "2010", "0.14", "0.01", "30", "400", "40", "3", "4", "2", "1", "0.6", "0.4"}
    for quoted in re.findall(r"(?<![\w.^/-])-?\d+(?:\.\d+)?(?:e[+-]?\d+)?(?![\w.])", passages):
        if quoted in words_not_measured:
            continue
        assert any(abs(float(quoted) - v) <= 0.5 * 10.0 ** _exponent(quoted) * (1 + 1e-9) for v in values), (
            f"docs/{DIGITAL} quotes {quoted}, which no shipped discretization study measured"
        )


def _exponent(quoted: str) -> int:
    from decimal import Decimal

    return int(Decimal(quoted).as_tuple().exponent)  # type: ignore[arg-type]


def test_the_real_loops_page_on_the_implicit_sign_quotes_the_shipped_case_1_study() -> None:
    """docs/real-loops.md's passage on the implicit sign: every number is a point of the shipped
    robustness_case1.json (to the digits shown), but the grid's axes and the delay's polynomial."""
    text = page("real-loops.md")
    passage = text[text.index("### The implicit sign in the real-loop study") : text.index("### The benchmark")]
    values = [p[key] for p in study("case1")["points"] for key in ("band", "chattering") if p[key] is not None]
    axes = {"1", "2", "4", "25", "1e-7", "1e-5", "1e-2", "1e-6"}
    for quoted in re.findall(r"(?<![\w.^/-])-?\d+(?:\.\d+)?(?:e[+-]?\d+)?(?![\w.])", passage):
        if quoted in axes:
            continue
        assert any(abs(float(quoted) - v) <= 0.5 * 10.0 ** _exponent(quoted) * (1 + 1e-9) for v in values), (
            f"docs/real-loops.md quotes {quoted}, which the shipped Case 1 robustness study did not measure"
        )
