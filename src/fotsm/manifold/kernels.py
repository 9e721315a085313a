"""Compiled kernels of Eq. (2): the state part of the manifold and the sliding variable, on the
sign-preserving power `fotsm.kernels.power.sig_power`."""

from __future__ import annotations

from fotsm.kernels.jit import kernel
from fotsm.kernels.power import sig_power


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
