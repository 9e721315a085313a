"""report.md of a tune: the chosen design beside the starting design on every objective and
constraint, over the tuning scenarios and over fresh validation scenarios, with the figures."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fotsm import _io
from fotsm.files.experiment_schema import TuneConstraints
from fotsm.studies.tune.scoring import OBJECTIVES, Score

REPORT = "report.md"
LIMIT_NAMES = {"max_abs_u": "max |u| <= {:g}", "residual_band": "residual band <= {:g}", "deadline": "converged by t = {:g} s"}


@dataclass(frozen=True)
class Validation:
    """The tuned and the starting design over fresh scenarios (another seed of the [sweep])."""

    scenarios: int
    seed: int
    tuned: Score
    start: Score

    def as_dict(self) -> dict[str, Any]:
        """Plain values, for JSON."""
        return {"scenarios": self.scenarios, "seed": self.seed, "tuned": self.tuned.as_dict(), "start": self.start.as_dict()}


def violations(score: Score, limits: TuneConstraints) -> list[str]:
    """What a design violates, in words (nothing when it meets every constraint)."""
    found = []
    for name, value in score.constraints.items():
        if value <= 0:
            continue
        if name == "success_rate":
            found.append(f"success rate {score.success_rate:.1%} < the required {limits.success_rate:.1%}")
        else:
            limit = LIMIT_NAMES[name].format(getattr(limits, name))
            found.append(f"{limit}: the {limits.success_rate:.0%} quantile is {value:.0%} over the limit")
    return found


def _number(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, list):
        return "[" + ", ".join(_number(v) for v in value) + "]"
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _score_rows(columns: list[Mapping[str, Any]], statistic: str) -> list[str]:
    rows = []
    for name, label in OBJECTIVES.items():
        rows.append(
            f"| {label.replace('|', chr(92) + '|')}, {statistic} | "
            + " | ".join(_number(c["objectives"].get(name)) for c in columns)
            + " |"
        )
    rows.append("| success rate (all constraints met) | " + " | ".join(f"{c['success_rate']:.2%}" for c in columns) + " |")
    for name in columns[0]["missed"]:
        rows.append(f"| scenarios missing: {name} | " + " | ".join(f"{c['missed'][name]:.1%}" for c in columns) + " |")
    for name in columns[0]["constraints"]:
        rows.append(f"| constraint {name} (<= 0 met) | " + " | ".join(f"{c['constraints'][name]:.3g}" for c in columns) + " |")
    return rows


def _requirements(summary: Mapping[str, Any]) -> str:
    limits = summary["constraints"]
    parts = [LIMIT_NAMES[name].format(limits[name]) for name in LIMIT_NAMES if name in limits]
    parts.append("converged within [sweep] tolerance")
    return f"{', '.join(parts)}, in at least {limits['success_rate']:.1%} of the scenarios"


def _validation_lines(summary: Mapping[str, Any]) -> list[str]:
    validation, chosen = summary["validation"], summary["chosen"]
    required = summary["constraints"]["success_rate"]
    lines = [
        "",
        f"## Validation: {validation['scenarios']} fresh scenarios (seed {validation['seed']})",
        "",
        "| | start | tuned |",
        "|---|---|---|",
        *_score_rows([validation["start"], validation["tuned"]], summary["statistic"]),
        "",
        "(Control energy is not in a sweep's results, so validation does not show it.)",
        "",
    ]
    return [*lines, verdict(validation["tuned"]["success_rate"], chosen["success_rate"], required)]


def verdict(rate: float, tuning_rate: float, required: float) -> str:
    """What validation says of the design: it holds, it meets the requirement below the tuning
    score, or it falls short of the requirement (fitted to the tuning scenarios)."""
    shares = f"{rate:.2%} of the fresh scenarios meet the constraints, against {tuning_rate:.2%} of the tuning scenarios (required: {required:.2%})"
    if rate < required:
        return f"**Validation falls short of the tuning score:** {shares}. The design is fitted to the tuning scenarios: raise [sweep] trajectories, or add margin to the constraints."
    if rate < tuning_rate:
        return f"Validation meets the requirement below the tuning score: {shares}."
    return f"Validation holds: {shares}."


def report_text(summary: Mapping[str, Any], limits: TuneConstraints) -> str:
    """The report's Markdown."""
    chosen, start = summary["chosen"], summary["start"]
    weights, objectives = summary["weights"], summary["objectives"]
    objective = " + ".join(f"{w:g} {n}" for w, n in zip(weights, objectives, strict=True)) if weights else ", ".join(objectives)
    form = "a Pareto front" if len(objectives) > 1 and not weights else "one value"
    lines = [
        f"# Tune of {summary['name']}",
        "",
        (
            f"- {summary['scenarios']} scenarios (the [sweep] of `{summary['file']}`), {summary['trials']} trials, "
            f"sampler {summary['sampler']} (seed {summary['seed']}), optuna study `{summary['study']}` in `{summary['storage']}`"
        ),
        f"- minimised: {objective} ({form}), each the {summary['statistic']} over the scenarios",
        f"- required: {_requirements(summary)}",
        "",
    ]
    if chosen["feasible"]:
        lines.append(f"The chosen design is trial {chosen['trial']}, written to `{summary['tuned_file']}`.")
    else:
        lines.append(
            f"**No design met the constraints.** The least infeasible is trial {chosen['trial']} (`{summary['tuned_file']}`); it violates:"
        )
        lines += [f"- {text}" for text in violations(Score.from_dict(chosen), limits)]
    lines += ["", "## The design", "", "| parameter | start | tuned | bounds | scale |", "|---|---|---|---|---|"]
    for name, bounds in summary["free"].items():
        shown = bounds[0] if len(bounds) == 1 else [list(b) for b in zip(*bounds, strict=True)]
        lines.append(
            f"| {name} | {_number(start['design'].get(name))} | {_number(chosen['design'][name])} | {_number(shown)} | {summary['scale'][name]} |"
        )
    lines += [
        "",
        f"## On the {summary['scenarios']} tuning scenarios",
        "",
        "| | start | tuned |",
        "|---|---|---|",
        *_score_rows([start, chosen], summary["statistic"]),
    ]
    if summary["validation"] is not None:
        lines += _validation_lines(summary)
    run = summary["run"]
    speed = f", {run['trials_per_second']:.2f} trials/s" if run["trials_per_second"] else ""
    lines += [
        "",
        "## Figures",
        "",
        "![trials: t_conv against chattering, coloured by max |u|](front.png)",
        "",
        "![optimisation history](history.png)",
        "",
        "![parameter importances](importances.png)",
        "",
        "## Run",
        "",
        f"{run['trials_run_now']} trials run now ({run['where']}) in {run['wall_time']:.1f} s{speed}; {run['resumed_from']} were in the study before.",
    ]
    return "\n".join(lines) + "\n"


def write_report(folder: Path, summary: Mapping[str, Any], limits: TuneConstraints) -> None:
    """Write report.md into `folder`."""
    _io.write_text(folder / REPORT, report_text(summary, limits))
