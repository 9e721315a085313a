"""The classical fourth-order Runge-Kutta step, with the input held over the step (ZOH)."""

from __future__ import annotations

import numpy as np

from fotsm.kernels.jit import kernel


@kernel
def substep_start(t, Ts, substeps, j):  # type: ignore[no-untyped-def]
    """The start of RK4 step j of the sample [t, t + Ts], $t + T_s j / m$: computed afresh,
    not accumulated."""
    return t + Ts * j / substeps


@kernel
def stage_times(t, h):  # type: ignore[no-untyped-def]
    """The times at which an RK4 step from t evaluates the rhs: t, t + h/2 (twice), t + h."""
    return t, t + 0.5 * h, t + h


@kernel
def rk4_step(rhs, t, x, u, params, h, stages, out):  # type: ignore[no-untyped-def]
    """Advance $x' = \\mathrm{rhs}(t, x, u, \\mathrm{params})$ by one step `h`, u constant.

    `stages` is scratch of shape (5, n); `out` may be `x` itself.
    """
    n = x.size
    k1, k2, k3, k4, trial = stages[0], stages[1], stages[2], stages[3], stages[4]
    start, middle, end = stage_times(t, h)
    rhs(start, x, u, params, k1)
    for i in range(n):
        trial[i] = x[i] + 0.5 * h * k1[i]
    rhs(middle, trial, u, params, k2)
    for i in range(n):
        trial[i] = x[i] + 0.5 * h * k2[i]
    rhs(middle, trial, u, params, k3)
    for i in range(n):
        trial[i] = x[i] + h * k3[i]
    rhs(end, trial, u, params, k4)
    for i in range(n):
        out[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@kernel
def max_abs(x):  # type: ignore[no-untyped-def]
    """$\\max_i |x_i|$, or inf if any entry is not finite."""
    peak = 0.0
    for value in x:
        if not np.isfinite(value):
            return np.inf
        peak = max(peak, abs(value))
    return peak


@kernel
def rk4_sample(rhs, t, x, u, params, Ts, substeps, stages):  # type: ignore[no-untyped-def]
    """Advance x in place over one sample [t, t + Ts] in `substeps` RK4 steps, u held (ZOH).

    Substep times are $t + T_s j / m$, computed afresh rather than accumulated.
    """
    h = Ts / substeps
    for j in range(substeps):
        rk4_step(rhs, substep_start(t, Ts, substeps, j), x, u, params, h, stages, x)


#: Entries of a stage table per RK4 step (`tabulate_stages`): a (time, value) pair for each of
#: its three distinct stage times.
STAGE_TABLE_ENTRIES = 6


@kernel
def tabulate_stages(signal, t, x, params, Ts, substeps, table):  # type: ignore[no-untyped-def]
    """table = [count, t_1, v_1, ..., t_count, v_count]: `signal(t_i, x, params)` at every
    stage time of `rk4_sample` over [t, t + Ts], computed once and read back by
    `tabulated_value` at the very same (bit-identical) times."""
    h = Ts / substeps
    count = 0
    for j in range(substeps):
        for time in stage_times(substep_start(t, Ts, substeps, j), h):
            table[1 + 2 * count] = time
            table[2 + 2 * count] = signal(time, x, params)
            count += 1
    table[0] = count


@kernel
def tabulated_value(t, x, table):  # type: ignore[no-untyped-def]
    """The value `tabulate_stages` stored for time t (NaN for a time it did not tabulate)."""
    for i in range(int(table[0])):
        if table[1 + 2 * i] == t:
            return table[2 + 2 * i]
    return np.nan
