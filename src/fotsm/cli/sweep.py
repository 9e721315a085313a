"""`fotsm sweep FILE.toml`: the Monte Carlo sweep of an experiment file's [sweep] table."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from fotsm.cli.app import app
from fotsm.cli.options import ExperimentFileArgument, JsonFlag, OutFolder, SetOption, overrides
from fotsm.cli.progress import show
from fotsm.studies.sweep.result import run_prepared
from fotsm.studies.sweep.run import LOCAL_CLUSTER_TRAJECTORIES, prepare_sweep
from fotsm.studies.sweep.store import CSV_ROWS
from fotsm.studies.sweep.summary import converged_within


@app.command("sweep")
def sweep_command(
    file: ExperimentFileArgument,
    scheduler: Annotated[
        str | None, typer.Option(help="Address of a running Dask scheduler, such as tcp://host:8786 (default: this machine).")
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(
            min=0,
            help="Local workers (default: all cores): threads of this process, or the processes of a local Dask cluster "
            f"for sweeps of over {LOCAL_CLUSTER_TRAJECTORIES:,} trajectories that vary controller parameters; "
            "0 runs one chunk at a time, in this process.",
        ),
    ] = None,
    csv: Annotated[
        bool | None,
        typer.Option(
            "--csv/--no-csv", help=f"Also write results.csv (default: for sweeps of at most {CSV_ROWS:,} trajectories)."
        ),
    ] = None,
    exact: Annotated[
        bool,
        typer.Option(
            "--exact",
            help="The exact kernel: every row equals fotsm.simulate() bit for bit (default: the fast kernel, "
            "which may differ in the last bits; the file's \\[sweep] exact = true does the same).",
        ),
    ] = False,
    fresh: Annotated[
        bool,
        typer.Option(
            "--fresh",
            help="Start over in --out: remove the files of the sweep there (another file's, or this one's before an edit), "
            "saying which, when the run begins (default: resume the same sweep).",
        ),
    ] = False,
    set_fields: SetOption = None,
    out: OutFolder = None,
    as_json: JsonFlag = False,
) -> None:
    """Run the \\[sweep] of an experiment file on all cores or on Dask, resumably.

    One row per trajectory in chunks/*.parquet (and results.csv), summary figures, worst cases.

    Writes into --out (default: results/<file name>-sweep). An interrupted sweep resumes where it stopped when run again with the same --out; --fresh starts over.
    """
    sweep = prepare_sweep(file, out, exact, overrides(set_fields), fresh)
    summary = run_prepared(sweep, workers, scheduler, csv)
    store = sweep.store
    if as_json:
        show(json.dumps(summary, indent=2))
        return
    show(
        f"{summary['converged']} of {summary['trajectories']} trajectories converged {converged_within(summary['tolerance'], summary['deadline'])} "
        f"({100 * summary['success_rate']:.1f}%), {summary['diverged']} diverged; results in {store.folder}"
    )
    for case in summary["worst_cases"]:
        show(f"  worst: trajectory {case['trajectory']} ({case['outcome']}): fotsm run {store.folder / case['file']}")
