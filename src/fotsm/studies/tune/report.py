"""report.md of a tune: the chosen design beside the starting design on every objective and
constraint, over the tuning scenarios and over fresh validation scenarios, with the figures;
how many trials met the constraints (a warning below `FEW_FEASIBLE`), and what became of each
validation scenario (converged by the deadline, not, diverged, stopped early)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fotsm import _io
from fotsm.files.experiment_schema import TuneConstraints
from fotsm.studies.tune.scoring import CLIP, OBJECTIVES, Score

REPORT = "report.md"
#: Below this share of feasible trials the report warns that the choice rests on few candidates.
FEW_FEASIBLE = 0.05
#: The outcomes of a validation sweep's scenarios that the report counts, in words.
OUTCOMES = {
    "converged": "converged by the deadline",
    "not_converged": "ran to the end without converging by it",
    "diverged": "diverged",
    "stopped_early": "stopped early (a non-finite value)",
}
LIMIT_NAMES = {"max_abs_u": "max |u| <= {:g}", "residual_band": "residual band <= {:g}", "deadline": "converged by t = {:g} s"}


@dataclass(frozen=True)
class Validation:
    """The tuned and the starting design over fresh scenarios (another seed of the [sweep])."""

    scenarios: int
    seed: int
    tuned: Score
    start: Score
    outcomes: dict[str, dict[str, int]] | None = None

    def as_dict(self) -> dict[str, Any]:
        """Plain values, for JSON."""
        return {
            "scenarios": self.scenarios,
            "seed": self.seed,
            "tuned": self.tuned.as_dict(),
            "start": self.start.as_dict(),
            "outcomes": self.outcomes,
        }


def scenario_outcomes(summary: Mapping[str, Any]) -> dict[str, int]:
    """How a sweep's scenarios ended (`OUTCOMES`), from its summary."""
    ended = summary["trajectories"] - summary["converged"] - summary["diverged"] - summary["stopped_early"]
    return {
        "converged": summary["converged"],
        "not_converged": ended - summary.get("invalid_parameters", 0),
        "diverged": summary["diverged"],
        "stopped_early": summary["stopped_early"],
    }


def violations(score: Score, limits: TuneConstraints) -> list[str]:
    """What a design violates, in words (nothing when it meets every constraint)."""
    found = []
    for name, value in score.constraints.items():
        if value <= 0:
            continue
        if name == "success_rate":
            found.append(f"success rate {score.success_rate:.1%} < the required {limits.success_rate:.1%}")
            continue
        limit = LIMIT_NAMES[name].format(getattr(limits, name))
        if name in score.unreached:
            found.append(f"{limit}: the {limits.success_rate:.0%} quantile is not reached ({_unreached(limits.success_rate)})")
        else:
            found.append(f"{limit}: the {limits.success_rate:.0%} quantile is {value:.0%} over the limit")
    return found


def _unreached(share: float) -> str:
    return f"more than {1 - share:.0%} of the scenarios stopped early or, for the deadline, never converged"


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
        rows.append(f"| constraint {name} (<= 0 met) | " + " | ".join(_constraint(c, name) for c in columns) + " |")
    return rows


def _constraint(score: Mapping[str, Any], name: str) -> str:
    """A constraint's value for the table; "not reached" where its quantile is infinite (the
    value optuna was given, `CLIP`, is not a measurement)."""
    unreached = name in score.get("unreached", ()) or (name != "success_rate" and score["constraints"][name] >= CLIP)
    return "not reached" if unreached else f"{score['constraints'][name]:.3g}"


def _unreached_note(columns: list[Mapping[str, Any]], share: float) -> list[str]:
    if not any(_constraint(c, name) == "not reached" for c in columns for name in c["constraints"]):
        return []
    return ["", f"not reached: the {share:.0%} quantile of the metric is infinite: {_unreached(share)}."]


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
        *_unreached_note([validation["start"], validation["tuned"]], required),
        "",
        "(Control energy is not in a sweep's results, so validation does not show it.)",
        "",
    ]
    outcomes = validation.get("outcomes")
    if outcomes:
        for design in ("tuned", "start"):
            counts = ", ".join(f"{outcomes[design][key]} {text}" for key, text in OUTCOMES.items())
            lines.append(f"- the {design} design, of the {validation['scenarios']} scenarios: {counts}")
        lines.append("")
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


def feasible_text(feasible: int, trials: int) -> str:
    """How many trials met every constraint, in words."""
    return f"{feasible} of {trials} trials ({feasible / trials:.1%}) met every constraint" if trials else "no trial ran"


def few_feasible_warning(feasible: int, trials: int) -> str | None:
    """The warning when fewer than `FEW_FEASIBLE` of the trials met the constraints."""
    if trials == 0 or feasible >= FEW_FEASIBLE * trials:
        return None
    return (
        f"Few trials met the constraints ({feasible} of {trials}, under {FEW_FEASIBLE:.0%}): the choice rests on few "
        "candidates and may be far from the best; run more trials, or ease the constraints or the bounds."
    )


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
        f"- {feasible_text(summary['feasible_trials'], summary['trials'])}",
        "",
    ]
    warning = few_feasible_warning(summary["feasible_trials"], summary["trials"])
    if warning:
        lines += [f"**{warning}**", ""]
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
        *_unreached_note([start, chosen], summary["constraints"]["success_rate"]),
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
