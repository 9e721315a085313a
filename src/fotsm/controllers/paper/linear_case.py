"""The linear full-order sliding mode of Remark 6: the paper's laws on the manifold with every
$\\alpha_i = 1$,

$$s = \\dot x_n + \\beta_n x_n + \\dots + \\beta_1 x_1,$$

on which x decays exponentially with the poles of beta (asymptotically, not in finite time),
while the integrator or filter still keeps u continuous. This is a choice of manifold, not a
new law: the controllers here are the paper's own, rebuilt with `FOTSMManifold(beta, 1)`.
"""

from __future__ import annotations

from fotsm.controllers.base import SampledController
from fotsm.errors import ConfigurationError
from fotsm.manifold.surface import FOTSMManifold


def linear_manifold(manifold: FOTSMManifold) -> FOTSMManifold:
    """The manifold with the same beta and every exponent 1 (Remark 6)."""
    return FOTSMManifold(manifold.beta, 1, regularization=manifold.regularization)


def with_linear_manifold(controller: SampledController) -> SampledController:
    """The same controller, same gains, on the linear full-order manifold of its beta."""
    manifold = getattr(controller, "manifold", None)
    if not isinstance(manifold, FOTSMManifold):
        raise ConfigurationError(f"the controller must have a full-order manifold; got {type(controller).__name__}")
    return controller.replace(manifold=linear_manifold(manifold))
