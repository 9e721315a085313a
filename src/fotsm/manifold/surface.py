"""The full-order terminal sliding manifold, Eq. (2).

$$s = \\dot x_n + \\beta_n \\operatorname{sig}^{\\alpha_n}(x_n) + \\dots
      + \\beta_1 \\operatorname{sig}^{\\alpha_1}(x_1),
\\qquad \\operatorname{sig}^{a}(v) = |v|^{a} \\operatorname{sgn}(v)$$

Once s = 0 holds, the reduced dynamics $\\dot x_n = -\\sum_i \\beta_i \\operatorname{sig}^{\\alpha_i}(x_i)$
take x to the origin in finite time (Remark 1), provided alpha is admissible for beta
(see `admissibility`). With all exponents 1 the manifold is linear and convergence is
asymptotic (Remark 6).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from fractions import Fraction

import numpy as np

from fotsm._validation import positive, vector
from fotsm.errors import AdmissibilityWarning, ConfigurationError
from fotsm.manifold.admissibility import AlphaRange, admissible_alpha_range
from fotsm.manifold.exponents import AlphaLike, exponent_in_unit_interval, exponents
from fotsm.manifold.hurwitz import beta_from_poles, closed_loop_poles, require_hurwitz
from fotsm.manifold.kernels import regularised_terms


class FOTSMManifold:
    """The manifold of Eq. (2) with its gains (Hurwitz) and exponents (Eq. 3), for any order n.

    Give `alpha` for the exponents of Eq. (3), or all of `alphas = [alpha_1, ..., alpha_n]`
    directly (each in (0, 1]; the finite-time results then no longer apply). When
    `check_alpha` is true and n >= 3, the admissible range of alpha for this beta is found by
    simulating the reduced dynamics (cached per beta) and an `AdmissibilityWarning` names the
    range if alpha lies below it. `regularization` > 0 is the width within which each
    $\\operatorname{sig}^{\\alpha_i}$ is replaced by a finite-slope C1 cubic
    (`fotsm.manifold.kernels`); None keeps the exact powers.
    """

    def __init__(
        self,
        beta: Sequence[float] | np.ndarray,
        alpha: AlphaLike | None = None,
        *,
        alphas: Sequence[AlphaLike] | None = None,
        check_alpha: bool = True,
        regularization: float | None = None,
    ) -> None:
        gains = require_hurwitz(beta)
        self.regularization = None if regularization is None else positive("regularization", regularization)
        n = gains.size
        if (alpha is None) == (alphas is None):
            raise ConfigurationError("give exactly one of alpha (Eq. 3 recursion) or alphas (all n exponents)")
        if alpha is not None:
            exact = exponents(n, alpha)
            self.alpha: Fraction | None = exact[-1]
        else:
            given = list(alphas)  # type: ignore[arg-type]
            if len(given) != n:
                raise ConfigurationError(f"alphas must have {n} entries (one per beta_i); got {len(given)}")
            exact = tuple(exponent_in_unit_interval(f"alphas[{i}]", a) for i, a in enumerate(given))
            self.alpha = None
        self.exponents: tuple[Fraction, ...] = exact
        self._beta = gains
        self._alphas = np.array([float(a) for a in exact])
        self.beta = _read_only(gains)
        self.alphas = _read_only(self._alphas)
        if check_alpha and self.alpha is not None and self.alpha < 1 and n >= 3:
            self._warn_if_inadmissible()

    @classmethod
    def from_poles(
        cls,
        poles: Sequence[complex] | np.ndarray,
        alpha: AlphaLike | None = None,
        *,
        alphas: Sequence[AlphaLike] | None = None,
        check_alpha: bool = True,
        regularization: float | None = None,
    ) -> FOTSMManifold:
        """The manifold whose linear part has the given poles (see `beta_from_poles`)."""
        return cls(beta_from_poles(poles), alpha, alphas=alphas, check_alpha=check_alpha, regularization=regularization)

    @property
    def width(self) -> float:
        """The regularisation width for the kernels (0: the exact powers)."""
        return 0.0 if self.regularization is None else self.regularization

    @property
    def order(self) -> int:
        """n, the order of the plant and of the manifold."""
        return int(self.beta.size)

    @property
    def is_linear(self) -> bool:
        """True when every exponent is 1 (Remark 6): asymptotic, not finite-time, convergence."""
        return all(a == 1 for a in self.exponents)

    @property
    def poles(self) -> np.ndarray:
        """Roots of the Hurwitz polynomial of beta."""
        return closed_loop_poles(self.beta)

    def value(self, x: Sequence[float] | np.ndarray, xn_dot: float) -> float:
        """s of Eq. (2)."""
        state = vector("x", x, self.order)
        return float(xn_dot) + float(regularised_terms(state, self._beta, self._alphas, self.width))

    def reduced_dynamics(self, x: Sequence[float] | np.ndarray) -> float:
        """$\\dot x_n$ on s = 0: $-\\sum_i \\beta_i \\operatorname{sig}^{\\alpha_i}(x_i)$."""
        state = vector("x", x, self.order)
        return -float(regularised_terms(state, self._beta, self._alphas, self.width))

    def admissible_alpha_range(self) -> AlphaRange:
        """The alphas for which the reduced dynamics of this beta reach the origin."""
        return admissible_alpha_range(self.beta)

    def _warn_if_inadmissible(self) -> None:
        admissible = admissible_alpha_range(self.beta)
        if self.alpha not in admissible:
            warnings.warn(
                f"alpha = {float(self.alpha):.4g} lies outside the admissible range {admissible} found for "  # type: ignore[arg-type]
                f"beta = {self.beta.tolist()}: on s = 0 the reduced dynamics do not reach the origin "
                "from every tested initial state, so x may not converge",
                AdmissibilityWarning,
                stacklevel=3,
            )

    def __repr__(self) -> str:
        shown = ", ".join(str(a) for a in self.exponents)
        regularised = "" if self.regularization is None else f", regularization={self.regularization:g}"
        return f"FOTSMManifold(beta={self.beta.tolist()}, alphas=[{shown}]{regularised})"


def _read_only(array: np.ndarray) -> np.ndarray:
    """A read-only view for the public attribute; kernels get the writable original."""
    view = array.view()
    view.setflags(write=False)
    return view
