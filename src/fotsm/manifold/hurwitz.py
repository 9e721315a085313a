"""The Hurwitz condition on the manifold gains beta (Eq. 2), and beta from chosen poles.

The gains are ordered as in the paper, `beta = [beta_1, ..., beta_n]`, and must make

$$p^n + \\beta_n p^{n-1} + \\dots + \\beta_2 p + \\beta_1$$

Hurwitz (all roots in the open left half-plane). With every exponent equal to 1 (Remark 6)
these roots are the poles of the sliding dynamics.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fotsm._validation import vector
from fotsm.errors import ConfigurationError, NotHurwitzError


def characteristic_polynomial(beta: Sequence[float] | np.ndarray) -> np.ndarray:
    """Coefficients `[1, beta_n, ..., beta_1]` of the polynomial that must be Hurwitz."""
    gains = vector("beta", beta)
    return np.concatenate(([1.0], gains[::-1]))


def closed_loop_poles(beta: Sequence[float] | np.ndarray) -> np.ndarray:
    """Roots of `p^n + beta_n p^{n-1} + ... + beta_1`, sorted by real part."""
    roots = np.roots(characteristic_polynomial(beta))
    return roots[np.argsort(roots.real)]


def _format_polynomial(beta: np.ndarray) -> str:
    n = beta.size
    terms = [f"p^{n}" if n > 1 else "p"]
    for power in range(n - 1, -1, -1):
        coefficient = beta[power]
        sign = "-" if coefficient < 0 else "+"
        monomial = "" if power == 0 else ("p" if power == 1 else f"p^{power}")
        terms.append(f"{sign} {abs(coefficient):g}{monomial}")
    return " ".join(terms)


def is_hurwitz(beta: Sequence[float] | np.ndarray) -> bool:
    """Whether every root has a negative real part (with a relative margin of 1e-9)."""
    roots = closed_loop_poles(beta)
    scale = max(1.0, float(np.max(np.abs(roots))))
    return bool(np.all(roots.real < -1e-9 * scale))


def require_hurwitz(beta: Sequence[float] | np.ndarray) -> np.ndarray:
    """`beta` as a float vector, or `NotHurwitzError` showing the polynomial and its roots."""
    gains = vector("beta", beta)
    if not is_hurwitz(gains):
        roots = np.array2string(closed_loop_poles(gains), precision=4, separator=", ")
        raise NotHurwitzError(
            f"beta = {gains.tolist()} is not Hurwitz: {_format_polynomial(gains)} has roots "
            f"{roots}; every root needs a negative real part (beta_from_poles gives beta from chosen poles)"
        )
    return gains


def beta_from_poles(poles: Sequence[complex] | np.ndarray) -> np.ndarray:
    """The gains `[beta_1, ..., beta_n]` whose polynomial has exactly the roots `poles`.

    Complex poles must come in conjugate pairs and every pole needs a negative real part:
    `beta_from_poles([-2, -5])` gives `[10, 7]`, the paper's second-order gains.
    """
    try:
        roots = np.atleast_1d(np.asarray(poles, dtype=np.complex128))
    except (TypeError, ValueError):
        raise ConfigurationError(f"poles must be a non-empty sequence of finite numbers; got {poles!r}") from None
    if roots.ndim != 1 or roots.size == 0 or not np.all(np.isfinite(roots)):
        raise ConfigurationError(f"poles must be a non-empty sequence of finite numbers; got {poles!r}")
    if np.any(roots.real >= 0):
        raise ConfigurationError(f"poles must all have negative real parts; got {roots.tolist()}")
    coefficients = np.poly(roots)
    if np.max(np.abs(coefficients.imag)) > 1e-9 * np.max(np.abs(coefficients)):
        raise ConfigurationError(f"complex poles must come in conjugate pairs so that beta is real; got {roots.tolist()}")
    return np.ascontiguousarray(coefficients.real[1:][::-1])
