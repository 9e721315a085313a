"""Compiled kernels of Eq. (2): the sign-preserving power and the sliding variable."""

from __future__ import annotations

import numpy as np

from fotsm.kernels.jit import kernel


@kernel
def sig_power(v, a):  # type: ignore[no-untyped-def]
    """The sign-preserving power $\\operatorname{sig}^a(v) = |v|^a \\operatorname{sgn}(v)$."""
    if a == 1.0:
        return v
    return np.sign(v) * np.abs(v) ** a


@kernel
def manifold_terms(x, beta, alphas):  # type: ignore[no-untyped-def]
    """$\\sum_i \\beta_i \\operatorname{sig}^{\\alpha_i}(x_i)$, the state part of Eq. (2)."""
    total = 0.0
    for i in range(x.size):
        total += beta[i] * sig_power(x[i], alphas[i])
    return total


@kernel
def sliding_variable(x, xn_dot, beta, alphas):  # type: ignore[no-untyped-def]
    """s of Eq. (2) from the state x and an estimate of $\\dot x_n$."""
    return xn_dot + manifold_terms(x, beta, alphas)
