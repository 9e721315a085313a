"""Compiled kernels of Eq. (2): the state part of the manifold and the sliding variable, on the
sign-preserving power `fotsm.kernels.power.sig_power`, and its regularisation.

The regularised power replaces $\\operatorname{sig}^a(v)$, whose slope $a|v|^{a-1}$ is
infinite at 0 for a < 1, by the odd cubic that meets it with the same value and slope at
$|v| = \\varepsilon$ (the width):

$$\\operatorname{sig}^a_\\varepsilon(v) = \\varepsilon^{a-1}\\Big(\\frac{3-a}{2} v
  - \\frac{1-a}{2}\\frac{v^3}{\\varepsilon^2}\\Big),\\quad |v| < \\varepsilon,$$

and $\\operatorname{sig}^a(v)$ beyond: continuous with a continuous derivative, increasing,
with the finite slope $\\frac{3-a}{2}\\varepsilon^{a-1}$ at 0. Inside the width the
reduced dynamics on s = 0 are linear-like rather than terminal, so the state rests in a band
of about the width instead of reaching the origin in finite time; in return, noise near the
origin is amplified by a bounded gain.
"""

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


@kernel
def regularised_power(v, a, width):  # type: ignore[no-untyped-def]
    """$\\operatorname{sig}^a_\\varepsilon(v)$ (see the module); the exact power when width = 0."""
    if width == 0.0 or a == 1.0 or abs(v) >= width:
        return sig_power(v, a)
    return width ** (a - 1.0) * (0.5 * (3.0 - a) * v - 0.5 * (1.0 - a) * v * v * v / (width * width))


@kernel
def regularised_terms(x, beta, alphas, width):  # type: ignore[no-untyped-def]
    """$\\sum_i \\beta_i \\operatorname{sig}^{\\alpha_i}_\\varepsilon(x_i)$; `manifold_terms` when width = 0."""
    if width == 0.0:
        return manifold_terms(x, beta, alphas)
    total = 0.0
    for i in range(x.size):
        total += beta[i] * regularised_power(x[i], alphas[i], width)
    return total
