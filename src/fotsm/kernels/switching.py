"""The switching functions of sliding mode laws: sgn, the boundary layer's saturation, and the
implicit (backward-Euler) selection of the set-valued sign."""

from __future__ import annotations

import numpy as np

from fotsm.kernels.jit import kernel


@kernel
def sgn(s):  # type: ignore[no-untyped-def]
    """$\\operatorname{sgn}(s)$: -1, 0 or 1 (the discontinuous switching of Eqs. 8 and 28)."""
    return np.sign(s)


@kernel
def unit_projection(v):  # type: ignore[no-untyped-def]
    """$\\operatorname{proj}_{[-1,1]}(v)$: v clipped to [-1, 1]."""
    return min(1.0, max(-1.0, v))


@kernel
def switching(s, width):  # type: ignore[no-untyped-def]
    """$\\operatorname{sgn}(s)$ for width 0, else the saturation $\\operatorname{sat}(s / \\phi)$
    of a boundary layer $|s| \\le \\phi$ = width (Slotine and Sastry 1983)."""
    if width == 0.0:
        return sgn(s)
    return unit_projection(s / width)


@kernel
def implicit_sgn(s, step):  # type: ignore[no-untyped-def]
    """The implicit selection $\\zeta \\in \\operatorname{Sgn}(s - h\\zeta)$ of the set-valued sign,
    $h$ = step > 0: $\\zeta = \\operatorname{proj}_{[-1,1]}(s / h)$, the one solution (Acary and
    Brogliato 2010). $s - h\\zeta$ is the next value of s predicted from a sliding variable
    that moves by $-h\\zeta$ over one sample; it is 0 when $|s| \\le h$."""
    return unit_projection(s / step)
