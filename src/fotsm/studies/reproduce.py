"""`fotsm reproduce`: the paper's four cases, their figures, and a report set against the paper.

For each case: simulate, measure (convergence at 1e-2 and 1e-3, max |u|, chattering), judge the
paper's claim, and write the state and control figures (the paper's Figures 5-12) and
`report.md` under the output folder, atomically.

A claim holds when the state converges (within the deadline where the paper gives one, at
tolerance 1e-3) and u is continuous: its largest step between samples stays below 5% of
max |u|, where a switching control steps by 2 (k + eta) at each sign change of s.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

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

    def as_json(self) -> dict[str, object]:
        """The record of `fotsm reproduce --json`; inf (did not converge) becomes null."""

        m = self.metrics
        return {
            "case": self.case,
            "controller": self.controller,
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


def _axis_note(outcome: CaseOutcome) -> str | None:
    low, high = outcome.claim.figure_u_axis
    u_min, u_max = outcome.u_range
    figure = outcome.claim.figures[1]
    notes = []
    if u_min < low:
        notes.append(f"u reaches {u_min:.2f}, below the lower end ({low:g}) of the paper's Figure {figure} axis")
    if u_max > high:
        notes.append(f"u reaches {u_max:.2f}, above the upper end ({high:g}) of the paper's Figure {figure} axis")
    return "; ".join(notes) or None


def render_report(outcomes: Iterable[CaseOutcome], Ts: float) -> str:
    """report.md: the table of claims against measurements, the notes, the open choices."""
    rows = list(outcomes)
    lines = [
        "# The paper's four cases, reproduced",
        "",
        "Cao, Cao, Wang, Liu, Sun, *Robust Adaptive Full-Order TSM Control Based on Neural Network*,",
        "Symmetry 10 (2018) 726, Section 5. Every case runs 0-10 s with the parameters of Tables 1-3.",
        "",
        "| case | controller | the paper reports | t_conv (1e-2) | t_conv (1e-3) | max abs u | chattering: TV (1/s) / HF share | u range | claim holds |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for o in rows:
        m = o.metrics
        lines.append(
            f"| {o.case} | {o.controller} | {o.claim.text} | {format_time(m.convergence_time(1e-2))} | "
            f"{format_time(m.convergence_time(1e-3))} | {m.max_abs_u:.3f} | {m.total_variation_rate:.3g} / "
            f"{m.high_frequency_share:.2g} | [{o.u_range[0]:.2f}, {o.u_range[1]:.2f}] | "
            f"{'yes' if o.holds else '**no**'} |"
        )
    lines += ["", "## Verdicts", ""]
    for o in rows:
        lines.append(f"- Case {o.case}: {'holds' if o.holds else 'does not hold'}: {o.verdict}.")
        note = _axis_note(o)
        if note:
            lines.append(f"  Against the figure: {note}.")
    lines += [
        "",
        "## What the network contributes",
        "",
        "| case | max abs W^T phi | switching gain k + eta | t_conv (1e-3) | t_conv (1e-3), network frozen |",
        "|---|---|---|---|---|",
    ]
    for o in rows:
        gain = float(paper_case(o.case).controller.law_parts().params[P_GAIN])
        lines.append(
            f"| {o.case} | {o.network_peak:.2g} | {gain:g} | {format_time(o.metrics.convergence_time(1e-3))} | "
            f"{format_time(o.t_conv_frozen_network)} |"
        )
    largest_change = max(abs(o.t_conv_frozen_network - o.metrics.convergence_time(1e-3)) for o in rows)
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
    choices = dict(OPEN_CHOICES, **{"sample period Ts": f"{Ts:g} s (u held between samples: zero-order hold)"})
    lines += [f"- {name}: {value}" for name, value in choices.items()]
    lines += ["", "## Figures", ""]
    for o in rows:
        lines += [f"![Case {o.case} states]({o.figures[0]})", f"![Case {o.case} control]({o.figures[1]})", ""]
    return "\n".join(lines)


def reproduce(
    cases: Iterable[int] = CASES,
    out_dir: str | Path = "results/paper",
    Ts: float = DEFAULT_TS,
    on_case_done: Callable[[CaseOutcome], None] | None = None,
) -> list[CaseOutcome]:
    """Run the cases, write their figures and `report.md` under `out_dir`; the outcomes.

    The run owns what it writes there: the figures of the cases it did not run (left by an
    earlier run) are removed, so that every figure in the folder is of this run."""
    folder = Path(out_dir)
    outcomes = []
    for case in cases:
        result, outcome = run_case(case, Ts)
        write_figures(result, outcome, folder)
        outcomes.append(outcome)
        if on_case_done is not None:
            on_case_done(outcome)
    ran = {outcome.case for outcome in outcomes}
    _io.remove_files(folder, [name for case in CASES if case not in ran for name in figure_names(case)])
    _io.write_text(folder / "report.md", render_report(outcomes, Ts))
    return outcomes
