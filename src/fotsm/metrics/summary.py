"""All the metrics of a run, in one record."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

from fotsm._io import finite_record
from fotsm.metrics.chattering import (
    control_energy,
    high_frequency_share,
    max_abs_control,
    max_jump,
    total_variation_rate,
)
from fotsm.metrics.convergence import convergence_time, reaching_time, residual_band

if TYPE_CHECKING:
    from fotsm.simulation.result import SimulationResult


@dataclass(frozen=True)
class RunMetrics:
    """Metrics of one run; times are inf (`NOT_REACHED`) unless the signal stays within its
    tolerance over the dwell of `fotsm.metrics.online`."""

    convergence_times: dict[float, float]
    reaching_time: float
    residual_band: float
    max_abs_u: float
    max_jump_u: float
    total_variation_rate: float
    high_frequency_share: float
    control_energy: float

    def convergence_time(self, tol: float) -> float:
        """The convergence time at one of the summarised tolerances."""
        return self.convergence_times[tol]

    def as_json(self) -> dict[str, object]:
        """JSON-ready: tolerances become `t_conv_<tol>` keys, inf (not reached) becomes None."""
        record = asdict(self)
        times = record.pop("convergence_times")
        flat = {f"t_conv_{tol:g}": value for tol, value in times.items()} | record
        return finite_record(flat)


def summarize(
    result: SimulationResult,
    tols: Sequence[float] = (1e-2, 1e-3),
    s_tol: float = 5e-2,
    cutoff_hz: float = 50.0,
) -> RunMetrics:
    """The metrics of `result`: convergence at each tolerance, reaching of |s| < s_tol, ...

    `s_tol` sits above the band in which a discrete sliding mode keeps s: about
    chi (k + eta) Ts for the model-free law (0.02 in Case 2 at Ts = 1e-4).
    """
    return RunMetrics(
        convergence_times={float(tol): convergence_time(result.t, result.x, tol) for tol in tols},
        reaching_time=reaching_time(result.t, result.s, s_tol) if "s" in result.log_names else math.nan,
        residual_band=residual_band(result.t, result.x),
        max_abs_u=max_abs_control(result.inputs),
        max_jump_u=max_jump(result.inputs),
        total_variation_rate=total_variation_rate(result.t, result.inputs),
        high_frequency_share=high_frequency_share(result.inputs, result.Ts, cutoff_hz),
        control_energy=control_energy(result.t, result.inputs),
    )
