"""The report of a comparison: its markdown table and report, and the files it writes (the
overlay figures of `compare.figures` and the report, atomically).
"""

from __future__ import annotations

import functools
from pathlib import Path

from fotsm import _io
from fotsm.metrics.online import DWELL_TEXT
from fotsm.metrics.report import format_time
from fotsm.studies.compare.design import PAPER_PLANT, format_vector
from fotsm.studies.compare.figures import overlay_figures
from fotsm.studies.compare.run import DIVERGENCE_BOUND, S_TOLERANCE, Comparison, Outcome


def output_stem(study: str, case: int, plant_name: str) -> str:
    """`<study>_case<N>`, with `_<plant>` unless the plant is the paper's."""
    suffix = "" if plant_name == PAPER_PLANT else f"_{plant_name}"
    return f"{study}_case{case}{suffix}"


def needs_text(needs: tuple[str, ...]) -> str:
    """What a controller must know, in words, for a markdown table cell."""
    return markdown_cell("; ".join(needs) if needs else "nothing (x only)")


def markdown_cell(text: str) -> str:
    """`text` with its pipes escaped, so that it stays in its table cell."""
    return text.replace("|", "\\|")


def stopped_text(outcome: Outcome) -> str:
    """When and why a run stopped, e.g. "stopped at t = 4.37 s: the state diverged"."""
    reason = (outcome.failure or "").split(":")[0]
    return markdown_cell(f"stopped at t = {outcome.result.t[-1]:.3g} s: {reason}")


def render_table(comparison: Comparison) -> str:
    """The markdown table of the outcomes."""
    lines = [
        "| controller | needs | t_conv 1e-2 (s) | t_conv 1e-3 (s) | reaching (s) | chattering TV (1/s) | HF share | max abs u | energy | band |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for o in comparison.outcomes:
        m = o.metrics
        if m is None:
            lines.append(f"| {o.contender.label} | {needs_text(o.contender.needs)} | {stopped_text(o)} | | | | | | | |")
            continue
        lines.append(
            f"| {o.contender.label} | {needs_text(o.contender.needs)} | {format_time(m.convergence_time(1e-2), '')} | "
            f"{format_time(m.convergence_time(1e-3), '')} | {format_time(m.reaching_time, '')} | {m.total_variation_rate:.3g} | "
            f"{m.high_frequency_share:.2g} | {m.max_abs_u:.3g} | {m.control_energy:.3g} | {m.residual_band:.2g} |"
        )
    return "\n".join(lines)


def render_report(comparison: Comparison, figures: list[str]) -> str:
    """The comparison's markdown report: the rule, the table, the figures."""
    design = comparison.design
    lines = [
        f"# Case {design.case}: the paper's controllers against the baselines",
        "",
        f"Plant: {comparison.plant_description}; x(0) = {format_vector(comparison.x0)}, "
        f"Ts = {comparison.Ts:g} s, T = {comparison.T:g} s, the same compiled engine for every controller.",
        "",
        "## Gain rule",
        "",
        *[f"- {line}" for line in design.rule],
        "",
        "## Results",
        "",
        render_table(comparison),
        "",
        "t_conv (tol): the last time max_i |x_i| >= tol; reaching: the last time |s| >= "
        f"{S_TOLERANCE:g} (each controller's own s); both 'not reached' unless the signal then stays within for at least "
        f"{DWELL_TEXT}; chattering TV: total variation of u per second; HF share: energy of "
        "u - mean(u) above 50 Hz; energy: integral of u^2; band: max_i |x_i| over the last 20% of the run. "
        f"A run whose state leaves |x| < {DIVERGENCE_BOUND:g} is stopped.",
        "",
        "## Designs",
        "",
        *[f"- {c.label}: {c.design}" for c in design.contenders],
        "",
        "## Figures",
        "",
        *[f"![{name}]({name})" for name in figures],
        "",
    ]
    return "\n".join(lines)


def write_comparison(comparison: Comparison, out_dir: str | Path) -> list[Path]:
    """The overlay figures of x, u and s and the markdown report, atomically; their paths."""
    folder = Path(out_dir)
    stem = output_stem("compare", comparison.design.case, comparison.plant_name)
    paths = []
    names = []
    runs = [(o.contender.label, o.result) for o in comparison.outcomes]
    title = f"Case {comparison.design.case} ({comparison.plant_description})"
    figures = overlay_figures(runs, title)
    for suffix in figures:
        path = folder / f"{stem}_{suffix}.png"
        if _io.draw_figure(functools.partial(figures.__getitem__, suffix), path, dpi=110):
            paths.append(path)
            names.append(path.name)
    report = folder / f"{stem}.md"
    _io.write_text(report, render_report(comparison, names))
    return [*paths, report]
