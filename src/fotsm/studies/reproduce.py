"""`fotsm reproduce`: the paper's four cases, their figures, and a report set against the paper.

For each case: simulate, measure (convergence at 1e-2 and 1e-3, max |u|, chattering), judge the
paper's claim, and write the state and control figures (the paper's Figures 5-12) and its
record `case<N>.json` under the output folder, atomically. `report.md` is written from the
records in the folder: a run of one case updates that case's figures, record and rows, and
keeps the other cases of earlier runs as they were (the report says which run each is from).

A claim holds when the state converges (within the deadline where the paper gives one, at
tolerance 1e-3) and u is continuous: its largest step between samples stays below 5% of
max |u|, where a switching control steps by 2 (k + eta) at each sign change of s.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fotsm import _io
from fotsm._io import finite_or_none
from fotsm.catalog.paper import CASES, CONTROLLER_KINDS, DEFAULT_TS, paper_case
from fotsm.controllers.paper.adaptive import P_GAIN
from fotsm.metrics.convergence import convergence_time
from fotsm.metrics.online import DWELL_TEXT
from fotsm.metrics.report import format_time
from fotsm.metrics.summary import RunMetrics, summarize
from fotsm.simulation.engine import simulate
from fotsm.simulation.figures import control_figure, states_figure
from fotsm.simulation.result import SimulationResult
from fotsm.studies.claims import OPEN_CHOICES, PaperClaim, paper_claim

TOLERANCES = (1e-2, 1e-3)
REPORT = "report.md"
CONTINUITY_SHARE = 0.05
#: gamma of the ablation run: the weights then move by Ts s phi / 1e12, i.e. not at all.
FROZEN_NETWORK_GAMMA = 1e12


@dataclass(frozen=True)
class CaseOutcome:
    """One reproduced case: its metrics, its u range and the verdict on the paper's claim."""

    case: int
    controller: str
    claim: PaperClaim
    metrics: RunMetrics
    u_range: tuple[float, float]
    holds: bool
    verdict: str
    figures: tuple[str, str]
    network_peak: float
    t_conv_frozen_network: float
    Ts: float = DEFAULT_TS

    def as_json(self) -> dict[str, object]:
        """The record of `fotsm reproduce --json` and of `case<N>.json`; inf (did not
        converge) becomes null."""

        m = self.metrics
        return {
            "case": self.case,
            "controller": self.controller,
            "Ts": self.Ts,
            "t_conv_1e-2": finite_or_none(m.convergence_time(1e-2)),
            "t_conv_1e-3": finite_or_none(m.convergence_time(1e-3)),
            "max_abs_u": m.max_abs_u,
            "chattering": m.total_variation_rate,
            "high_frequency_share": m.high_frequency_share,
            "max_jump_u": m.max_jump_u,
            "u_min": self.u_range[0],
            "u_max": self.u_range[1],
            "claim": self.claim.text,
            "claim_holds": self.holds,
            "verdict": self.verdict,
            "max_abs_network_output": self.network_peak,
            "t_conv_1e-3_frozen_network": finite_or_none(self.t_conv_frozen_network),
            "figures": list(self.figures),
        }


def judge(claim: PaperClaim, metrics: RunMetrics) -> tuple[bool, str]:
    """Whether the measured run bears out the claim, with the reason in words."""
    t_conv = metrics.convergence_time(1e-3)
    reasons = []
    if math.isinf(t_conv):
        converged = False
        reasons.append("not within 1e-3 of the origin by the end of the run")
    elif claim.deadline is not None:
        converged = t_conv <= claim.deadline
        relation = "<=" if converged else ">"
        reasons.append(f"within 1e-3 from {t_conv:.3f} s {relation} {claim.deadline:g} s")
    else:
        converged = True
        reasons.append(f"within 1e-3 from {t_conv:.3f} s and staying there")
    share = metrics.max_jump_u / metrics.max_abs_u if metrics.max_abs_u > 0 else 0.0
    continuous = share <= CONTINUITY_SHARE
    reasons.append(
        f"largest step of u {metrics.max_jump_u:.3g} = {100 * share:.2g}% of max|u| ({'continuous' if continuous else 'a jump'})"
    )
    return converged and continuous, "; ".join(reasons)


def record_name(case: int) -> str:
    """The file name of Case `case`'s record."""
    return f"case{case}.json"


def figure_names(case: int) -> tuple[str, str]:
    """The file names of Case `case`'s state and control figures (the paper's figure numbers)."""
    state_figure, input_figure = paper_claim(case).figures
    return f"fig{state_figure:02d}_case{case}_states.png", f"fig{input_figure:02d}_case{case}_control.png"


def run_case(case: int, Ts: float = DEFAULT_TS) -> tuple[SimulationResult, CaseOutcome]:
    """Simulate Case `case`, judge the paper's claim, and rerun it with the network frozen
    (W stays 0) to measure what the adaptation contributes."""
    claim = paper_claim(case)
    experiment = paper_case(case, Ts)
    result = simulate(experiment)
    frozen = simulate(experiment.replace(controller=experiment.controller.replace(gamma=FROZEN_NETWORK_GAMMA)))
    metrics = summarize(result, TOLERANCES)
    holds, verdict = judge(claim, metrics)
    outcome = CaseOutcome(
        case=case,
        controller=CONTROLLER_KINDS[case],
        claim=claim,
        metrics=metrics,
        u_range=(float(np.min(result.u)), float(np.max(result.u))),
        holds=holds,
        verdict=verdict,
        figures=figure_names(case),
        network_peak=float(np.max(np.abs(result.network_output))),
        t_conv_frozen_network=convergence_time(frozen.t, frozen.x, 1e-3),
        Ts=Ts,
    )
    return result, outcome


def write_figures(result: SimulationResult, outcome: CaseOutcome, out_dir: Path) -> None:
    """The case's state and control figures (the paper's figure numbers in the names)."""
    state_number, control_number = outcome.claim.figures
    label = f"Case {outcome.case} ({outcome.controller})"
    _io.save_figure(
        states_figure(result, f"{label}: states (paper Fig. {state_number})", TOLERANCES),
        out_dir / outcome.figures[0],
        dpi=120,
    )
    _io.save_figure(
        control_figure(result, f"{label}: control (paper Fig. {control_number})", outcome.claim.figure_u_axis),
        out_dir / outcome.figures[1],
        dpi=120,
    )


def _axis_note(record: Mapping[str, Any]) -> str | None:
    claim = paper_claim(record["case"])
    low, high = claim.figure_u_axis
    notes = []
    if record["u_min"] < low:
        notes.append(
            f"u reaches {record['u_min']:.2f}, below the lower end ({low:g}) of the paper's Figure {claim.figures[1]} axis"
        )
    if record["u_max"] > high:
        notes.append(
            f"u reaches {record['u_max']:.2f}, above the upper end ({high:g}) of the paper's Figure {claim.figures[1]} axis"
        )
    return "; ".join(notes) or None


def _time(value: float | None) -> str:
    """A record's time (null: not reached) for a table."""
    return format_time(None if value is None else float(value))


def _cases(cases: Sequence[int]) -> str:
    """ "Case 1" or "Cases 2, 3, 4"."""
    return f"Case{'s' if len(cases) > 1 else ''} {', '.join(map(str, cases))}"


def _sample_periods(records: Sequence[Mapping[str, Any]]) -> str:
    """The sample period of the records: one value, or each with its cases when they differ."""
    cases_by_period: dict[float, list[str]] = {}
    for r in records:
        cases_by_period.setdefault(float(r["Ts"]), []).append(str(r["case"]))
    if len(cases_by_period) == 1:
        periods = f"{next(iter(cases_by_period)):g} s"
    else:
        periods = ", ".join(
            f"{Ts:g} s (Case{'s' if len(c) > 1 else ''} {', '.join(c)})" for Ts, c in sorted(cases_by_period.items())
        )
    return f"{periods} (u held between samples: zero-order hold)"


def render_report(records: Iterable[Mapping[str, Any]], ran: Iterable[int] | None = None) -> str:
    """report.md from the cases' records (`CaseOutcome.as_json`): the table of claims against
    measurements, the verdicts, the network's part, the open choices. `ran`: the cases of this
    run, when the others are of earlier runs (the report then says which are which)."""
    rows = sorted(records, key=lambda r: int(r["case"]))
    lines = [
        "# The paper's four cases, reproduced",
        "",
        "Cao, Cao, Wang, Liu, Sun, *Robust Adaptive Full-Order TSM Control Based on Neural Network*,",
        "Symmetry 10 (2018) 726, Section 5. Every case runs 0-10 s with the parameters of Tables 1-3.",
        "",
        "| case | controller | the paper reports | t_conv (1e-2) | t_conv (1e-3) | max abs u | chattering: TV (1/s) / HF share | u range | claim holds |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['case']} | {r['controller']} | {r['claim']} | {_time(r['t_conv_1e-2'])} | "
            f"{_time(r['t_conv_1e-3'])} | {r['max_abs_u']:.3f} | {r['chattering']:.3g} / "
            f"{r['high_frequency_share']:.2g} | [{r['u_min']:.2f}, {r['u_max']:.2f}] | "
            f"{'yes' if r['claim_holds'] else '**no**'} |"
        )
    cases = [int(r["case"]) for r in rows]
    now = set(cases) if ran is None else set(ran)
    earlier = [case for case in cases if case not in now]
    if earlier:
        lines += [
            "",
            f"From this run: {_cases(sorted(now))}. From earlier runs, kept with their records "
            f"({', '.join(record_name(case) for case in earlier)}): {_cases(earlier)}.",
        ]
    lines += ["", "## Verdicts", ""]
    for r in rows:
        lines.append(f"- Case {r['case']}: {'holds' if r['claim_holds'] else 'does not hold'}: {r['verdict']}.")
        note = _axis_note(r)
        if note:
            lines.append(f"  Against the figure: {note}.")
    lines += [
        "",
        "## What the network contributes",
        "",
        "| case | max abs W^T phi | switching gain k + eta | t_conv (1e-3) | t_conv (1e-3), network frozen |",
        "|---|---|---|---|---|",
    ]
    changes = []
    for r in rows:
        gain = float(paper_case(r["case"]).controller.law_parts().params[P_GAIN])
        lines.append(
            f"| {r['case']} | {r['max_abs_network_output']:.2g} | {gain:g} | {_time(r['t_conv_1e-3'])} | "
            f"{_time(r['t_conv_1e-3_frozen_network'])} |"
        )
        measured, frozen = (math.inf if v is None else float(v) for v in (r["t_conv_1e-3"], r["t_conv_1e-3_frozen_network"]))
        changes.append(0.0 if measured == frozen else abs(frozen - measured))
    largest_change = max(changes)
    lines += [
        "",
        f"Frozen: the same run with gamma = {FROZEN_NETWORK_GAMMA:g}, so that W stays 0. Freezing the network",
        f"changes t_conv (1e-3) by at most {largest_change:.2g} s over these cases.",
    ]
    if largest_change < 1e-2:
        lines += [
            "The network's output stays orders of magnitude below the switching gain: the switching term",
            "alone makes these results (k + eta = 3 above |d'| <= 2 in Cases 1 and 3). In the model-based law",
            "s = d + u2 in continuous time, 0 at t = 0 with u2(0) = 0; sampled, s is within a few tenths of 0",
            "from the second sample on, too small for W' = s phi / gamma1 to move W.",
        ]
    lines += [
        "",
        f"t_conv (tol) is the last time max_i |x_i| >= tol, if the state then stays within for at least {DWELL_TEXT}",
        "(else: not reached). Chattering: TV is the total variation of u per",
        "second; HF share the fraction of the energy of u - mean(u) above 50 Hz. A claim holds when the",
        "state converges (before the paper's deadline, at 1e-3) and u is continuous: its largest step between",
        f"samples is below {100 * CONTINUITY_SHARE:g}% of max |u|.",
        "",
        "## Choices the paper leaves open",
        "",
    ]
    choices = dict(OPEN_CHOICES, **{"sample period Ts": _sample_periods(rows)})
    lines += [f"- {name}: {value}" for name, value in choices.items()]
    lines += ["", "## Figures", ""]
    for r in rows:
        states, control = figure_names(r["case"])
        lines += [f"![Case {r['case']} states]({states})", f"![Case {r['case']} control]({control})", ""]
    return "\n".join(lines)


def read_records(folder: Path) -> dict[int, dict[str, Any]]:
    """The case records in `folder`, by case (a missing or unreadable one is left out)."""
    found = {case: _io.read_json_object(folder / record_name(case)) for case in CASES}
    return {case: record for case, record in found.items() if record is not None and record.get("case") == case}


@dataclass(frozen=True)
class Reproduction:
    """A run of `reproduce`: the outcomes of the cases it ran, and the cases of earlier runs
    that the folder's report.md keeps (their records in the folder, untouched)."""

    outcomes: list[CaseOutcome]
    kept: tuple[int, ...]
    folder: Path


def reproduce(
    cases: Iterable[int] = CASES,
    out_dir: str | Path = "results/paper",
    Ts: float = DEFAULT_TS,
    on_case_done: Callable[[CaseOutcome], None] | None = None,
) -> Reproduction:
    """Run the cases, write their figures and records under `out_dir`, then `report.md` from
    every record there: the cases run now, and those of earlier runs it keeps."""
    folder = Path(out_dir)
    outcomes = []
    for case in cases:
        result, outcome = run_case(case, Ts)
        write_figures(result, outcome, folder)
        _io.write_text(folder / record_name(case), json.dumps(outcome.as_json(), indent=2) + "\n")
        outcomes.append(outcome)
        if on_case_done is not None:
            on_case_done(outcome)
    ran = {outcome.case for outcome in outcomes}
    records = read_records(folder)
    _io.write_text(folder / REPORT, render_report(records.values(), ran))
    return Reproduction(outcomes, tuple(sorted(set(records) - ran)), folder)
