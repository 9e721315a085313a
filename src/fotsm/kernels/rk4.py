"""The classical fourth-order Runge-Kutta step, with the input held over the step (ZOH)."""

from __future__ import annotations

import numpy as np

from fotsm.kernels.jit import kernel


@kernel
def rk4_step(rhs, t, x, u, params, h, stages, out):  # type: ignore[no-untyped-def]
    """Advance $x' = \\mathrm{rhs}(t, x, u, \\mathrm{params})$ by one step `h`, u constant.

    `stages` is scratch of shape (5, n); `out` may be `x` itself.
    """
    n = x.size
    k1, k2, k3, k4, trial = stages[0], stages[1], stages[2], stages[3], stages[4]
    rhs(t, x, u, params, k1)
    for i in range(n):
        trial[i] = x[i] + 0.5 * h * k1[i]
    rhs(t + 0.5 * h, trial, u, params, k2)
    for i in range(n):
        trial[i] = x[i] + 0.5 * h * k2[i]
    rhs(t + 0.5 * h, trial, u, params, k3)
    for i in range(n):
        trial[i] = x[i] + h * k3[i]
    rhs(t + h, trial, u, params, k4)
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
        rk4_step(rhs, t + Ts * j / substeps, x, u, params, h, stages, x)
