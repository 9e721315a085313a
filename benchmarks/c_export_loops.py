"""The exported C in closed loop beside the engine, and along the engine's run, in double and
single precision: the table of docs/c-export.md.

For the paper's Cases 1-4 (10 s at Ts = 1e-4) and the two-link arm under its two joint-space
laws (10 s at 1e-3, and the model-based one with a model 30% light): the residual band (max |x|
over the last 2 s; of the angle errors on the arm) and t_conv (the last time it is > 1e-3) of
the engine's run and of the C controller's own closed loop (`fotsm.export.verify.closed_loop`),
how far the C double states went from the engine's, the largest state difference in single,
and, open loop along the engine's run (`compare`), the share of samples where single
precision's s has another sign than Python's.

Run: .venv/bin/python benchmarks/c_export_loops.py
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

import fotsm
from fotsm.export import c_files
from fotsm.export.verify import closed_loop, compare, load_c_controller, trajectory_samples

RUNS: dict[str, Callable[[], fotsm.Experiment]] = {
    "Case 1, model-based": lambda: fotsm.paper_case(1),
    "Case 2, model-free": lambda: fotsm.paper_case(2),
    "Case 3, model-based": lambda: fotsm.paper_case(3),
    "Case 4, model-free": lambda: fotsm.paper_case(4),
    "arm, decentralised model-free": lambda: fotsm.manipulator_experiment("decentralised-model-free"),
    "arm, multi-joint model-based": lambda: fotsm.manipulator_experiment("multi-joint-model-based"),
    "arm, multi-joint model-based, model 30% light": lambda: fotsm.manipulator_experiment(
        "multi-joint-model-based", model_scale=0.7
    ),
}


def main() -> None:
    print(
        f"{'run':48s} {'band engine':>12s} {'C double':>10s} {'C single':>10s} {'t_conv engine':>14s} {'C double':>9s} "
        f"{'C single':>9s} {'|dx| double':>12s} {'|dx| single':>12s} {'sign flips single':>18s}"
    )
    for label, make in RUNS.items():
        run = make()
        double = closed_loop(run, load_c_controller(c_files(run.controller, "d")))
        single = closed_loop(run, load_c_controller(c_files(run.controller, "s", "single")))
        run.controller.reset()
        along = compare(run.controller, load_c_controller(c_files(run.controller, "a", "single")), trajectory_samples(run))
        flips = 100.0 * along.sign_flips / max(along.samples, 1)
        assert np.isfinite(double.band)
        print(
            f"{label:48s} {double.engine_band:12.3g} {double.band:10.3g} {single.band:10.3g} {double.engine_t_conv:14.4g} "
            f"{double.t_conv:9.4g} {single.t_conv:9.4g} {double.max_state_difference:12.3g} {single.max_state_difference:12.3g} "
            f"{flips:17.2f}%"
        )


if __name__ == "__main__":
    main()
