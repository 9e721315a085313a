"""`fotsm discretization`: the explicit sign, the implicit one and the regularised power against
the sample period, ideal and under noise (Case N or the two-link arm); `--case siconos`: fotsm's
implicit linear SMC beside Siconos's."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from fotsm._validation import positive
from fotsm.catalog.paper import HORIZON
from fotsm.cli.app import app
from fotsm.cli.progress import show, show_study, with_progress
from fotsm.errors import ConfigurationError
from fotsm.studies.discretization import SEEDS, discretization_study, render_report, study_laws, write_study
from fotsm.studies.siconos.check import SiconosMissing, compare_with_siconos, render_siconos

SICONOS = "siconos"


@app.command("discretization")
def discretization_command(
    case: Annotated[
        str,
        typer.Option(help="The paper case, 1-4, 'manipulator' (the two-link arm), or 'siconos' (the check against Siconos)."),
    ],
    out: Annotated[Path, typer.Option(help="Folder for the figure, the report and the JSON.")] = Path("results/discretization"),
    seeds: Annotated[int, typer.Option(min=1, max=100, help="Noise seeds per point.")] = SEEDS,
    T: Annotated[float, typer.Option("--T", help="Horizon (s), > 0.")] = HORIZON,
    as_json: Annotated[bool, typer.Option("--json", help="Print the results as one JSON object.")] = False,
) -> None:
    """Explicit vs implicit (backward-Euler) sign vs the regularised power, against Ts (1e-4 .. 1e-2).

    Band, total variation of u and t_conv, in the ideal loop and with noise 1e-5, and their
    slopes against Ts; the implicit model-free law also with a wrong nominal b.
    """
    if case == SICONOS:
        try:
            agreements = compare_with_siconos()
        except SiconosMissing as missing:
            raise ConfigurationError(str(missing)) from None
        show(json.dumps({k: v.as_json() for k, v in agreements.items()}, indent=1) if as_json else render_siconos(agreements))
        return
    positive("--T", T)
    study_laws(case, T)  # a bad case is refused before any work
    study = with_progress(case, "discretizations", lambda progress: discretization_study(case, seeds, T, progress))
    paths = write_study(study, out)
    show_study(study.as_json() if as_json else None, render_report(study), f"figure and report: {', '.join(map(str, paths))}")
