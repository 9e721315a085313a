"""The documentation as written: the example file (docs/experiment-files.md) and the sweep block
(docs/sweeping.md) run, and each measured number that docs/claims.md quotes is what the command
that measures it prints. (The README, a short front page, quotes only numbers of claims.md:
tests/test_docs.py.)

Tolerance: a quoted number must equal the measured one to the digits it shows (half a unit of
its last digit, so "1.462" admits 1.4615 to 1.4625 and "7.9e-06" 7.85e-06 to 7.95e-06).

Checked: the tables of the reproduction, of the Case 2 comparison and of the manipulator, and
the passages on the reproduction, finite-time convergence, the mismatched plants, the torque
ratios, the arm from q(0) = (3, 2.5) and Case 4 at Ts = 1e-3; the outcome of the sweep of
docs/sweeping.md. Not checked: the Performance table (wall-clock times of one
machine, printed by the scripts it names), and the chattering, network and disturbance-sweep
passages of the comparison section.
"""

from __future__ import annotations

import functools
import math
import re
from pathlib import Path

import numpy as np
import pytest

import fotsm
from fotsm.metrics.convergence import convergence_time, residual_band
from fotsm.studies.compare.report import render_table as render_comparison_table
from fotsm.studies.compare.run import Comparison, Outcome, compare
from fotsm.studies.manipulator import PayloadChange, initial_state, run_manipulator
from fotsm.studies.manipulator import render_table as render_manipulator_table
from fotsm.studies.reproduce import run_case
from fotsm.studies.run_file import run_experiment_file
from fotsm.studies.sweep.execution import InlineExecutor
from fotsm.studies.sweep.run import prepare_sweep, run_sweep
from fotsm.studies.sweep.sampling import sample
from quoted import NUMBER, assert_cells_match, assert_quoted

DOCS = Path(__file__).resolve().parents[1] / "docs"
CLAIMS = "claims.md"


@functools.cache
def page(name: str) -> str:
    """The text of docs/`name`."""
    return (DOCS / name).read_text(encoding="utf-8")


def toml_block(name: str, first_line: str) -> str:
    """The ```toml block of docs/`name` whose first line is `first_line`."""
    found = [
        block for block in re.findall(r"```toml\n(.*?)```", page(name), flags=re.DOTALL) if block.startswith(first_line + "\n")
    ]
    assert len(found) == 1, f"docs/{name} has {len(found)} toml blocks that start with {first_line!r}"
    return found[0]


def page_table(header: str, name: str = CLAIMS) -> list[list[str]]:
    """The rows (cells) of the markdown table of docs/`name` whose header line starts with `header`."""
    lines = page(name).splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(header))
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        rows.append(cells(line))
    return rows


def cells(line: str) -> list[str]:
    """The cells of a markdown table row (escaped pipes kept inside their cell)."""
    return [cell.strip() for cell in re.split(r"(?<!\\)\|", line.strip())[1:-1]]


def assert_tables_match(header: str, printed: list[str]) -> None:
    quoted = page_table(header)
    rows = [cells(line) for line in printed[2:]]
    assert len(quoted) == len(rows), f"the table of docs/{CLAIMS} has {len(quoted)} rows; the command prints {len(rows)}"
    for quoted_row, printed_row in zip(quoted, rows, strict=True):
        for quoted_cell, printed_cell in zip(quoted_row, printed_row, strict=True):
            assert_cells_match(quoted_cell, printed_cell, f"{quoted_row[0]} {quoted_row[1]}")


def sentence(pattern: str, name: str = CLAIMS) -> tuple[str, ...]:
    """The groups of the one passage of docs/`name` that matches `pattern` (whitespace-insensitive)."""
    found = re.search(pattern.replace(" ", r"\s+"), page(name))
    assert found, f"docs/{name} no longer says {pattern!r}"
    return found.groups()


# --- the example files and sweep blocks, as written ---------------------------------------------


@pytest.fixture(scope="module")
def my_plant(tmp_path_factory: pytest.TempPathFactory) -> Path:
    experiment = toml_block("experiment-files.md", 'name = "my plant"')
    path = tmp_path_factory.mktemp("docs") / "my_plant.toml"
    path.write_text(experiment)
    return path


def test_the_example_experiment_file_runs(my_plant: Path) -> None:
    run = run_experiment_file(my_plant, my_plant.parent / "out")
    assert run.stopped is None
    assert run.as_json()["metrics"]["t_conv_0.01"] is not None
    assert {path.name for path in (my_plant.parent / "out").iterdir()} >= {
        "states.png",
        "control.png",
        "metrics.json",
        "trajectory.csv",
    }


def test_the_example_sweep_block_runs_appended_to_the_example_file(my_plant: Path) -> None:
    """The [sweep] block of docs/sweeping.md as written: 10000 trajectories spread over the 3
    values of k_eta, as the page says; its first chunk is run (the whole sweep is the same kernel
    on more rows)."""
    block = toml_block("sweeping.md", "[sweep]")
    quoted = sentence(r"The (\d+) trajectories are spread over the 3 values of k_eta: (\d+), (\d+) and (\d+)\.", "sweeping.md")
    path = my_plant.parent / "my_plant_sweep.toml"
    path.write_text(my_plant.read_text() + block)
    sweep = prepare_sweep(path, my_plant.parent / "sweep")
    study = sweep.study
    assert study.n_trajectories == int(quoted[0]) == 10000
    k_eta = sample(study.parameters, study.spec.seed, 0, 10000)[:, study.columns.index("controller.k_eta")]
    assert [int(np.sum(k_eta == k)) for k in (10, 20, 40)] == [int(n) for n in quoted[1:]] == [3334, 3333, 3333]
    chunk = study.run_chunk(0)
    assert len(chunk.metrics) == study.bounds(0)[1] and np.all(np.isfinite(chunk.values))


# --- the measured numbers ----------------------------------------------------------------------


@pytest.mark.parametrize("case", [1, 2, 3, 4])
def test_the_reproduction_table(case: int) -> None:
    """`fotsm reproduce` at Ts = 1e-4: times, max |u|, u range and whether the claim holds."""
    row = next(r for r in page_table("| case | controller | the paper reports |") if r[0] == str(case))
    _result, outcome = run_case(case)
    m = outcome.metrics
    assert_quoted(row[3].removesuffix(" s"), m.convergence_time(1e-2), f"case {case} t_conv 1e-2")
    assert_quoted(row[4].removesuffix(" s"), m.convergence_time(1e-3), f"case {case} t_conv 1e-3")
    assert_quoted(row[5], m.max_abs_u, f"case {case} max abs u")
    low, high = NUMBER.findall(row[6])
    assert_quoted(low, outcome.u_range[0], f"case {case} min u")
    assert_quoted(high, outcome.u_range[1], f"case {case} max u")
    assert row[7] == ("yes" if outcome.holds else "no")


def test_the_reproduction_passage(paper_results: dict[int, fotsm.SimulationResult]) -> None:
    """ "Case 1 is within 1e-3 of the origin from ... s", and the early values of u."""
    for case, text in zip(
        (1, 3), sentence(r"Case 1 is within 1e-3 of the origin from (\S+) s \(paper: 1.8 s\), Case 3 from (\S+) s"), strict=True
    ):
        result = paper_results[case]
        assert_quoted(text, convergence_time(result.t, result.x, 1e-3), f"Case {case} t_conv(1e-3)")
    for case, text in zip((2, 4), sentence(r"the model-free u dips to (\S+) \(Case 2\) and (\S+)"), strict=True):
        assert_quoted(text, float(np.min(paper_results[case].u)), f"Case {case} min u")


def test_case_4_at_a_coarser_sample_period_rests_in_the_quoted_band() -> None:
    (band,) = sentence(r"at Ts = 1e-3, Case 4 rests in a band of (\S+) and never meets")
    result = fotsm.simulate(fotsm.paper_case(4, Ts=1e-3))
    assert_quoted(band, residual_band(result.t, result.x), "Case 4 band at Ts = 1e-3")


@functools.cache
def run_comparison(case: int, plant: str) -> Comparison:
    """`fotsm compare --case N --plant NAME` (run once per session)."""
    return compare(case, plant)


def comparison(case: int, plant: str = "paper") -> dict[str, Outcome]:
    """The outcomes of `fotsm compare --case N --plant NAME` by contender label."""
    return {o.contender.label: o for o in run_comparison(case, plant).outcomes}


def t_conv(outcome: Outcome) -> float:
    assert outcome.metrics is not None, f"{outcome.contender.label} stopped: {outcome.failure}"
    return outcome.metrics.convergence_time(1e-3)


def test_the_comparison_table_of_case_2() -> None:
    """`fotsm compare --case 2` at Ts = 1e-4, every cell."""
    printed = render_comparison_table(run_comparison(2, "paper"))
    assert_tables_match("| controller | needs | t_conv 1e-2 (s) |", printed.splitlines())


def test_the_continuous_twisting_paragraph() -> None:
    """The paragraph on the law added to show one declaration per kind, from `fotsm compare
    --case N` (N = 1, 2, 3)."""
    (fastest, model_based, peak, paper_peak, variation, k1, case1, case1_peak, case3, super_twisting) = sentence(
        r"converges fastest in Case 2, t_conv\(1e-3\) = (\S+) s against (\S+) s for the model-based law, with a "
        r"continuous u, at the price of the largest control: max \|u\| = (\S+) against (\S+), and a total variation of "
        r"(\S+) /s, for its u still moves at every sample in sliding \(the zoom above: the sampled sig\^\(1/3\) of "
        r"sigma near 0, times k1 = (\S+)\)\. At Case 1's K = 3 it takes (\S+) s with max \|u\| = (\S+)\. In third "
        r"order its output x2 \+ 2 x1 leaves the slowest pole, -2, to decay exponentially: (\S+) s in "
        r"Case 3, like the super-twisting's (\S+) s\."
    )
    case2, case1_outcomes, case3_outcomes = comparison(2), comparison(1), comparison(3)
    twisting = case2["continuous-twisting"]
    assert twisting.metrics is not None and case2["model-based, k+eta = 40"].metrics is not None
    assert_quoted(fastest, t_conv(twisting), "continuous twisting, Case 2")
    assert all(t_conv(twisting) < t_conv(o) for o in case2.values() if o is not twisting and o.metrics)
    assert_quoted(model_based, t_conv(case2["model-based (paper)"]), "the model-based law, Case 2")
    assert_quoted(peak, twisting.metrics.max_abs_u, "continuous twisting, Case 2: max |u|")
    assert_quoted(paper_peak, case2["model-based (paper)"].metrics.max_abs_u, "the model-based law: max |u|")  # type: ignore[union-attr]
    assert twisting.metrics.max_abs_u == max(o.metrics.max_abs_u for o in case2.values() if o.metrics and o.failure is None)
    assert_quoted(variation, twisting.metrics.total_variation_rate, "continuous twisting, Case 2: TV")
    assert_quoted(k1, twisting.contender.params["k1"], "continuous twisting, Case 2: k1")
    one = case1_outcomes["continuous-twisting"]
    assert_quoted(case1, t_conv(one), "continuous twisting, Case 1")
    assert_quoted(case1_peak, one.metrics.max_abs_u, "continuous twisting, Case 1: max |u|")  # type: ignore[union-attr]
    assert_quoted(case3, t_conv(case3_outcomes["continuous-twisting"]), "continuous twisting, Case 3")
    assert_quoted(super_twisting, t_conv(case3_outcomes["super-twisting"]), "super-twisting, Case 3")


def test_the_model_free_claim_on_the_mismatched_plants(paper_results: dict[int, fotsm.SimulationResult]) -> None:
    """The bullet "The model-free law needs no model", from `fotsm compare --case N --plant
    mismatch-...` (N = 1 to 4) and `fotsm compare --case 3`."""
    second, third = comparison(1, "mismatch-2nd-order"), comparison(3, "mismatch-3rd-order")
    quoted = sentence(
        r"the unchanged model-free law converges: t_conv\(1e-3\) = (\S+) s, against (\S+) s on the "
        r"paper's plant; on `mismatch-3rd-order` (\S+) s against (\S+) s"
    )
    measured = (
        t_conv(second["model-free (paper)"]),
        convergence_time(paper_results[2].t, paper_results[2].x, 1e-3),
        t_conv(third["model-free (paper)"]),
        convergence_time(paper_results[4].t, paper_results[4].x, 1e-3),
    )
    for text, value in zip(quoted, measured, strict=True):
        assert_quoted(text, value, "model-free law on the mismatched plants")
    bands = sentence(r"does not converge \(band (\S+); third order (\S+)\)")
    for text, outcome in zip(bands, (second["model-based (paper)"], third["model-based (paper)"]), strict=True):
        assert outcome.metrics is not None
        assert_quoted(text, outcome.metrics.residual_band, "model-based law on the mismatched plants: band")
    model_users = [o for o in second.values() if "model f, b" in o.contender.needs and o.contender.kind != "continuous-twisting"]
    assert all(not o.metrics or math.isinf(t_conv(o)) for o in model_users)
    (twisting,) = sentence(r"except the continuous twisting algorithm \(t_conv\(1e-3\) = (\S+) s\)")
    assert_quoted(twisting, t_conv(second["continuous-twisting"]), "continuous-twisting on mismatch-2nd-order")
    feng, smc, twisting = sentence(
        r"In third order Feng's law converges \(t_conv\(1e-3\) = (\S+) s\) and so do the linear SMC \((\S+) s\) "
        r"and the continuous twisting \((\S+) s\)"
    )
    assert_quoted(feng, t_conv(third["feng-2014"]), "feng-2014 on mismatch-3rd-order")
    assert_quoted(smc, t_conv(third["linear-smc"]), "linear-smc on mismatch-3rd-order")
    assert_quoted(twisting, t_conv(third["continuous-twisting"]), "continuous-twisting on mismatch-3rd-order")
    assert all(math.isinf(t_conv(third[label])) for label in ("linear-smc-sat", "super-twisting", "model-based (paper)"))
    own_gain = sentence(
        r"K = 40, the model-based law converges \((\S+) s\) and so does Feng's \((\S+) s\); at K = 50 in "
        r"third order they take (\S+) s and (\S+) s"
    )
    k40, k50 = comparison(2, "mismatch-2nd-order"), comparison(4, "mismatch-3rd-order")
    measured = (
        t_conv(k40["model-based, k+eta = 40"]),
        t_conv(k40["feng-2014"]),
        t_conv(k50["model-based, k+eta = 50"]),
        t_conv(k50["feng-2014"]),
    )
    for text, value in zip(own_gain, measured, strict=True):
        assert_quoted(text, value, "model-using laws at the model-free law's gain")
    stops = sentence(
        r"k \+ eta = 3 diverges on the mismatched plant \(at (\S+) s\), and on the paper's own third-order "
        r"plant too \(at (\S+) s\)"
    )
    for text, outcome in zip(stops, (second["model-free, k+eta = 3"], comparison(3)["model-free, k+eta = 3"]), strict=True):
        assert outcome.failure is not None
        assert_quoted(text, float(outcome.result.t[-1]), "model-free law at k + eta = 3: stopped")


def test_the_finite_time_convergence_bullet(paper_results: dict[int, fotsm.SimulationResult]) -> None:
    """Convergence times over the tolerances 1e-2 to 1e-5 (`fotsm reproduce`), and on the linear
    manifold (`fotsm compare --case 1`, "model-based, linear")."""
    tolerances = (1e-2, 1e-3, 1e-4, 1e-5)
    for case in (1, 3):
        quoted = sentence(rf"Case {case}: (\S+), (\S+), (\S+), (\S+) s[;)]")
        result = paper_results[case]
        for text, tol in zip(quoted, tolerances, strict=True):
            assert_quoted(text.rstrip(","), convergence_time(result.t, result.x, tol), f"Case {case} t_conv({tol:g})")
    linear = comparison(1)["model-based, linear"].result
    for text, tol in zip(sentence(r"\(Case 1: (\S+), (\S+), (\S+) s\)"), tolerances, strict=False):
        assert_quoted(text, convergence_time(linear.t, linear.x, tol), f"Case 1, linear manifold, t_conv({tol:g})")


@pytest.fixture(scope="module")
def manipulator_outcomes(tmp_path_factory: pytest.TempPathFactory) -> list:  # type: ignore[type-arg]
    """`fotsm run manipulator --payload-change 0.75@5`."""
    return run_manipulator(out_dir=tmp_path_factory.mktemp("manipulator"), payload_change=PayloadChange.parse("0.75@5"))


def test_the_manipulator_table(manipulator_outcomes: list) -> None:  # type: ignore[type-arg]
    printed = render_manipulator_table([o.as_json() for o in manipulator_outcomes], payload_change=True)
    assert_tables_match("| controller | joint | RMS error after", printed)


def test_the_manipulator_torque_ratios(manipulator_outcomes: list) -> None:  # type: ignore[type-arg]
    """How many times smoother each FOTSM law's torques are than the linear SMC's, per joint."""
    quoted = sentence(r"torques (\d+) to (\d+) times \(model free\) and (\d+) to (\d+) times \(model based\) smoother")
    chattering = {o.controller: [j.chattering for j in o.joints] for o in manipulator_outcomes}
    smc = np.array(chattering["joint-linear-smc"])
    for (low, high), law in zip((quoted[:2], quoted[2:]), ("decentralised-model-free", "multi-joint-model-based"), strict=True):
        ratios = smc / np.array(chattering[law])  # joint by joint
        assert_quoted(low, float(ratios.min()), f"{law}: least ratio")
        assert_quoted(high, float(ratios.max()), f"{law}: largest ratio")


def test_the_manipulator_from_a_farther_start(tmp_path: Path) -> None:
    """`fotsm run manipulator --controller decentralised-model-free --x0 3,2.5`: joint 1's t_conv."""
    claims = sentence(r"the model-free law with these gains settles on joint 1 only at (\S+) s")
    cli = sentence(r"--x0 3,2.5 # joint 1 settles at (\S+) s", "cli.md")
    (outcome,) = run_manipulator(["decentralised-model-free"], tmp_path, x0=initial_state((3.0, 2.5)))
    for quoted in claims + cli:
        assert_quoted(quoted, outcome.joints[0].convergence_time, "the arm from q(0) = (3, 2.5): joint 1's t_conv")


def test_the_outcome_of_the_sweep_how_to(tmp_path: Path) -> None:
    """docs/sweeping.md's `my_sweep.toml`: how many converge, and where the two worst start."""
    converged, total = sentence(r"Here (\d+) of the (\d+) trajectories converge; the two worst diverge", "sweeping.md")
    x2 = sentence(r"Both start with x2 near 2 \((\S+) and (\S+)\) at the smallest gain, k \+ eta = (\d+):", "sweeping.md")
    path = tmp_path / "my_sweep.toml"
    path.write_text(toml_block("sweeping.md", 'name = "my sweep"'))
    summary = run_sweep(prepare_sweep(path, tmp_path / "out"), InlineExecutor())
    assert (summary["converged"], summary["trajectories"], summary["diverged"]) == (int(converged), int(total), 2)
    worst = sorted((case["parameters"] for case in summary["worst_cases"][:2]), key=lambda p: p["system.x0_2"])
    for quoted, parameters in zip(x2[:2], worst, strict=True):
        assert_quoted(quoted, parameters["system.x0_2"], "a worst trajectory's x2(0)")
        assert parameters["controller.k_eta"] == float(x2[2])
