"""The switching functions of sliding mode laws: sgn, and the boundary layer's saturation."""

from __future__ import annotations

import numpy as np

from fotsm.kernels.jit import kernel


@kernel
def sgn(s):  # type: ignore[no-untyped-def]
    """$\\operatorname{sgn}(s)$: -1, 0 or 1 (the discontinuous switching of Eqs. 8 and 28)."""
    return np.sign(s)


@kernel
def switching(s, width):  # type: ignore[no-untyped-def]
    """$\\operatorname{sgn}(s)$ for width 0, else the saturation $\\operatorname{sat}(s / \\phi)$
    of a boundary layer $|s| \\le \\phi$ = width (Slotine and Sastry 1983)."""
    if width == 0.0:
        return sgn(s)
    return min(1.0, max(-1.0, s / width))
