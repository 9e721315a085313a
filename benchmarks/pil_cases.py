"""Processor in the loop on the paper's Cases 1-4 and the two-link arm (both joint-space laws),
in double and single precision: the agreement of the emulated Cortex-M4F with the host and the
cost per step, one row per run (`fotsm.export.pil.run_pil`, the check of `fotsm pil`).

Columns: samples; statuses equal to the host C's; u bit-identical to the host C's (share of
samples); the largest |u_target - u_host| as a share of the largest |u|; the same against
Python's step(); t_conv(1e-3) of the target's closed loop, of the host C's and of the engine
("never": not reached within the run);
the band of the target and of the host C; instructions per step (mean); passed.

Run: .venv/bin/python benchmarks/pil_cases.py [--T 2]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

import fotsm
from fotsm.export import c_files
from fotsm.export.pil import run_pil


def runs(T: float) -> dict[str, fotsm.Experiment]:
    found = {f"Case {case}": fotsm.paper_case(case).replace(T=T) for case in (1, 2, 3, 4)}
    for kind in ("decentralised-model-free", "multi-joint-model-based"):
        found[f"arm, {kind}"] = fotsm.manipulator_experiment(kind, T=T)
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--T", type=float, default=2.0, help="seconds of each run")
    T = parser.parse_args().T
    print(
        f"{'run':<31}{'prec':<7}{'samples':>8}{'status =':>9}{'u = host':>9}{'u vs host':>11}{'u vs Python':>12}"
        f"{'t_conv target/host/engine':>28}{'band target/host':>21}{'instr.':>8}  passed"
    )
    with tempfile.TemporaryDirectory(prefix="fotsm-pil-") as scratch:
        for label, run in runs(T).items():
            for precision in ("double", "single"):
                folder = Path(scratch) / f"{label}-{precision}".replace(" ", "_").replace(",", "")
                report = run_pil(run, c_files(run.controller, "ctrl", precision), folder)
                host, loop, host_loop = report.host, report.loop, report.host_loop
                good = host.samples - host.failed_samples
                print(
                    f"{label:<31}{precision:<7}{host.samples:>8}{host.samples - host.status_mismatches:>9}"
                    f"{report.same_u / max(good, 1):>9.1%}{report.u_share:>11.2e}{report.python_u_share:>12.2e}"
                    f"{'/'.join(reached(v) for v in (loop.t_conv, host_loop.t_conv, loop.engine_t_conv)):>28}"
                    f"{loop.band:>11.3g}/{host_loop.band:<9.3g}{float(np.mean(report.cost.instructions)):>8.0f}  {report.passed}"
                )


def reached(t_conv: float) -> str:
    """A convergence time to the millisecond, or "never" (not reached within the run)."""
    return f"{t_conv:.3f}" if np.isfinite(t_conv) else "never"


if __name__ == "__main__":
    main()
