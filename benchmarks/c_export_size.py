"""Cortex-M4F code size of the exported C: text, data and bss in bytes of NAME.o.

The paper's laws (Case 1 model-based, Case 2 model-free, at Ts = 1e-3), as designed and with
the real-loop options (Levant's differentiator of order 2, the regularised power, anti-windup),
and the two joint-space laws on the two-link arm, each in double and single precision, built
by arm-none-eabi-gcc at -O2 and at -Os (Cortex-M4F, hard float). The code-size goal of issue
19 is at most 1.5x the text of the hand-written emitters for the paper's laws.

Run: .venv/bin/python benchmarks/c_export_size.py
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from pathlib import Path

import fotsm
from fotsm.export import c_files
from fotsm.export.toolchains import CORTEX_M4, object_sizes, run, tool, warning_flags, write_sources


def with_options(law: fotsm.SampledController, limit: float, derivative: object) -> fotsm.SampledController:
    """`law` with a real-loop estimator, the regularised power (width 0.05) and anti-windup."""
    manifold = law.manifold  # type: ignore[attr-defined]
    return law.replace(
        derivative=derivative,
        manifold=fotsm.FOTSMManifold(manifold.beta, alphas=manifold.alphas, regularization=0.05),
        anti_windup=fotsm.AntiWindup(u_max=limit, method="back-calculation"),
    )


LAWS: dict[str, Callable[[], fotsm.SampledController]] = {
    "Case 1 model-based": lambda: fotsm.paper_case(1, Ts=1e-3).controller,
    "Case 1 model-based, filtered + regularised + back-calculation": lambda: with_options(
        fotsm.paper_case(1, Ts=1e-3).controller, 2.5, fotsm.FilteredDifference(0.004)
    ),
    "Case 2 model-free": lambda: fotsm.paper_case(2, Ts=1e-3).controller,
    "Case 2 model-free, Levant + regularised + back-calculation": lambda: with_options(
        fotsm.paper_case(2, Ts=1e-3).controller, 2.0, fotsm.LevantDifferentiator(lipschitz=200.0, order=2)
    ),
    "arm, decentralised model-free": lambda: fotsm.manipulator_experiment("decentralised-model-free").controller,
    "arm, multi-joint model-based": lambda: fotsm.manipulator_experiment("multi-joint-model-based").controller,
}


def sizes(controller: fotsm.SampledController, precision: str, optimisation: str, folder: Path) -> tuple[int, int, int]:
    """(text, data, bss) of the controller's NAME.o for a Cortex-M4F."""
    files = c_files(controller, "ctrl", precision)
    source = write_sources(files, folder)
    target = folder / "ctrl.o"
    flags = [flag for flag in CORTEX_M4 if flag != "-O2"]
    run([tool("arm-none-eabi-gcc"), *warning_flags(files), *flags, optimisation, "-c", str(source), "-o", str(target)], "build")
    measured = object_sizes(target)
    return measured.text, measured.data, measured.bss


def main() -> None:
    print("Cortex-M4F text / data / bss in bytes (arm-none-eabi-gcc)")
    print(f"{'law':62s} {'-O2 double':>16s} {'-O2 single':>16s} {'-Os double':>16s} {'-Os single':>16s}")
    for label, build in LAWS.items():
        controller = build()
        cells = []
        for optimisation in ("-O2", "-Os"):
            for precision in ("double", "single"):
                with tempfile.TemporaryDirectory(prefix="fotsm-size-") as folder:
                    cells.append("{} / {} / {}".format(*sizes(controller, precision, optimisation, Path(folder))))
        print(f"{label:62s} " + " ".join(f"{cell:>16s}" for cell in cells))


if __name__ == "__main__":
    main()
