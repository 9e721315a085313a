"""How large a stored trajectory may be.

A run (`simulate`, `fotsm run`) stores t, the states, the inputs and the controller's logged
signals at every sample, $8 (1 + n + m + l)$ bytes a sample, allocated before the loop starts.
A result may take at most `MEMORY_FRACTION` of the machine's physical memory (`os.sysconf`):
a quarter, so that the result, one copy of it (writing trajectory.csv stacks its columns) and
everything else fit. A run that would need more is refused before anything is allocated, with
what fits and what to do instead: a larger Ts, a shorter T, or a sweep, which keeps only each
trajectory's metrics. Where the physical memory is unknown (no `os.sysconf`), nothing is refused.
"""

from __future__ import annotations

import math
import os

from fotsm.errors import ConfigurationError
from fotsm.simulation.experiment import Experiment

MEMORY_FRACTION = 0.25
BYTES_PER_VALUE = 8


def physical_memory() -> int | None:
    """The machine's physical memory in bytes, or None where the system does not tell."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return None


def result_bytes(run: Experiment) -> int:
    """The bytes of the arrays a run of `run` stores: every stored value at every sample."""
    return BYTES_PER_VALUE * run.n_samples() * _values_per_sample(run)


def check_result_fits(run: Experiment, memory: int | None = None) -> None:
    """Refuse a run whose result would take more than `MEMORY_FRACTION` of `memory` (default:
    the physical memory), in one line that says what fits and what to do instead."""
    total = physical_memory() if memory is None else memory
    if total is None:
        return
    limit = int(MEMORY_FRACTION * total)
    need = result_bytes(run)
    if need <= limit:
        return
    values = _values_per_sample(run)
    fit = limit // (BYTES_PER_VALUE * values)
    raise ConfigurationError(
        f"a run of T = {run.T:g} s at Ts = {run.Ts:g} s stores {run.n_samples():.3g} samples of {values} values "
        f"(t, states, inputs, logged signals): {_size(need)}, more than the {_size(limit)} a result may take "
        f"({MEMORY_FRACTION:.0%} of this machine's {_size(total)} of memory); {fit:.3g} samples fit: use a larger Ts "
        f"(>= {_round(run.T / max(fit - 1, 1), math.ceil):.3g} s), a shorter T (<= {_round((fit - 1) * run.Ts, math.floor):.3g} s), "
        "or a sweep (fotsm sweep), which stores no trajectory"
    )


def _values_per_sample(run: Experiment) -> int:
    """t, x, u and the logs, with an actuator model the law's command too."""
    commands = 0 if run.actuator.ideal else run.plant.n_inputs
    return 1 + run.plant.n_states + run.plant.n_inputs + len(run.controller.law_parts().log_names) + commands


def _round(value: float, direction: object, digits: int = 3) -> float:
    """`value` rounded to `digits` significant digits by `direction` (math.ceil or math.floor)."""
    if value <= 0:
        return value
    scale = 10.0 ** (math.floor(math.log10(value)) - digits + 1)
    return direction(value / scale) * scale  # type: ignore[operator]


def _size(count: int) -> str:
    """Bytes in binary units: "7.11 PiB"."""
    size, unit = float(count), "B"
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"):
        if size < 1024 or unit == "EiB":
            break
        size /= 1024
    return f"{size:.3g} {unit}"
