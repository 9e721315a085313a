"""The sign-preserving fractional power of the paper's notation (Section 2), for every law."""

from __future__ import annotations

import numpy as np

from fotsm.kernels.jit import kernel


@kernel
def sig_power(v, a):  # type: ignore[no-untyped-def]
    """The sign-preserving power $\\operatorname{sig}^a(v) = |v|^a \\operatorname{sgn}(v)$ (Eq. 2);
    exactly v for a = 1."""
    if a == 1.0:
        return v
    return np.sign(v) * np.abs(v) ** a
