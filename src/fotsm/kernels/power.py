"""The sign-preserving fractional power of the paper's notation (Section 2), for every law, and
its fast flavour for the batch kernel (`kernels.flavour`)."""

from __future__ import annotations

import math

import numpy as np

from fotsm.kernels.flavour import fast_version_of
from fotsm.kernels.jit import kernel


@kernel
def sig_power(v, a):  # type: ignore[no-untyped-def]
    """The sign-preserving power $\\operatorname{sig}^a(v) = |v|^a \\operatorname{sgn}(v)$ (Eq. 2);
    exactly v for a = 1."""
    if a == 1.0:
        return v
    return np.sign(v) * np.abs(v) ** a


@fast_version_of(sig_power)
@kernel
def sig_power_fast(v, a):  # type: ignore[no-untyped-def]
    """$\\operatorname{sig}^a(v) = \\operatorname{sgn}(v)\\, e^{a \\ln|v|}$ (Eq. 2): an exponential
    and a logarithm instead of pow, within $(|a \\ln|v|| + 2)$ ulps of `sig_power`, and
    $\\operatorname{sgn}(v)\\sqrt{|v|}$ for a = 1/2 (super-twisting's power, where pow of a
    constant 1/2 already is a square root); exactly `sig_power` for a = 1 (v) and v = 0, NaN
    for NaN."""
    if a == 1.0 or v == 0.0:
        return sig_power(v, a)
    if a == 0.5:
        return math.copysign(math.sqrt(abs(v)), v)
    return math.copysign(math.exp(a * math.log(abs(v))), v)
