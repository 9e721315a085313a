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


def stage_table_size(n_params: int, substeps: int) -> int:
    """The length of the table `tabulate_stages` fills for `n_params` parameters."""
    return n_params + STAGE_TABLE_ENTRIES * substeps + 1


@kernel
def tabulate_stages(signal, t, x, params, Ts, substeps, table):  # type: ignore[no-untyped-def]
    """Fill `table` (at least `stage_table_size` long) with the parameters, then the values
    `signal(t_i, x, params)` at every stage time t_i of `rk4_sample` over [t, t + Ts]:
    [params | ... | t_1, v_1, ..., t_c, v_c | c]. A right-hand side given the table as its
    parameters reads them as before (they lead), and the values by `tabulated_value` at the
    very same (bit-identical) times: the signal is computed once for many rows."""
    for i in range(params.size):
        table[i] = params[i]
    h = Ts / substeps
    count = 3 * substeps
    start = table.size - 1 - 2 * count
    i = 0
    for j in range(substeps):
        for time in stage_times(substep_start(t, Ts, substeps, j), h):
            table[start + 2 * i] = time
            table[start + 2 * i + 1] = signal(time, x, params)
            i += 1
    table[table.size - 1] = count


@kernel
def tabulated_value(t, x, table):  # type: ignore[no-untyped-def]
    """The value `tabulate_stages` stored for time t (NaN for a time it did not tabulate)."""
    count = int(table[table.size - 1])
    start = table.size - 1 - 2 * count
    for i in range(count):
        if table[start + 2 * i] == t:
            return table[start + 2 * i + 1]
    return np.nan


@kernel
def advance_rows_sharing(signal, tabulated_rhs, t, X, U, P, first, Ts, substeps, stages, table, running):  # type: ignore[no-untyped-def]
    """`SHARED_ADVANCE_SIGNATURE` for a plant whose rhs adds a `signal(t, x, params)` of time
    and parameters alone: each running row r of X over one sample by `rk4_sample` of
    `tabulated_rhs` (the plant's rhs reading the signal by `tabulated_value`), the signal
    tabulated once for the block when the rows share their parameters (P has one row), else
    once per row."""
    shared = P.shape[0] == 1
    if shared:
        tabulate_stages(signal, t, X[0], P[0], Ts, substeps, table)
    for r in range(X.shape[0]):
        if running[r] != 0.0:
            if not shared:
                tabulate_stages(signal, t, X[r], P[first + r], Ts, substeps, table)
            rk4_sample(tabulated_rhs, t, X[r], U[r], table, Ts, substeps, stages)
