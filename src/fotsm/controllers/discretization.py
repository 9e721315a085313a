"""How a law's set-valued sign is discretised at the sample period: `explicit` or `implicit`.

The paper's laws are continuous-time. **Explicit** (the default, and what fotsm always did): the
sign is taken of the measured $s_k$, so $\\operatorname{sgn}$ switches at every sample once s is
within one sample's reach of 0 (chattering of amplitude set by the gain). **Implicit**
(backward Euler, Acary and Brogliato 2010; Acary, Brogliato and Orlov 2012; Huber, Acary and
Brogliato 2016): the sign is taken of the *predicted next* value of s. When the law moves s by
$-h\\zeta$ over one sample, $\\zeta \\in \\operatorname{Sgn}(s_k - h\\zeta)$ has the one solution
$\\zeta = \\operatorname{proj}_{[-1,1]}(s_k / h)$ (`kernels.switching.implicit_sgn`): the same
law outside $|s_k| \\le h$, and inside it the control that would put s at 0 in one sample.
Each law's h is derived in docs/digital-sliding-mode.md.
"""

from __future__ import annotations

from fotsm._validation import one_of

#: The discretizations of a law's sign, the default first.
DISCRETIZATIONS = ("explicit", "implicit")


def is_implicit(discretization: object) -> bool:
    """Whether `discretization` (one of `DISCRETIZATIONS`, checked) is the implicit one."""
    return one_of("discretization", discretization, DISCRETIZATIONS) == "implicit"
