"""The exponents of the full-order terminal sliding manifold, Eq. (3).

$$\\alpha_n = \\alpha,\\quad \\alpha_{n+1} = 1,\\quad
\\alpha_{i-1} = \\frac{\\alpha_i\\,\\alpha_{i+1}}{2\\alpha_{i+1} - \\alpha_i},\\quad i = n, \\dots, 2$$

and $\\alpha_1 = \\alpha$ for $n = 1$. The recursion says that the reciprocals $1/\\alpha_i$ are
in arithmetic progression, $1/\\alpha_i = 1 + (n + 1 - i)(1/\\alpha - 1)$, so all exponents lie
in $(0, \\alpha]$ and increase with $i$. $\\alpha = 1$ gives $\\alpha_i = 1$: the linear
full-order manifold of Remark 6. The arithmetic is exact (rational): $n = 2$, $\\alpha = 9/16$
gives $9/23, 9/16$; $n = 3$, $\\alpha = 4/5$ gives $4/7, 2/3, 4/5$.
"""

from __future__ import annotations

from fractions import Fraction
from numbers import Rational, Real

from fotsm._validation import MAX_ORDER, positive_int
from fotsm.errors import ConfigurationError

AlphaLike = Fraction | int | float | str


def as_fraction(name: str, value: object) -> Fraction:
    """`value` as an exact fraction: a float is read as the simplest fraction that it rounds from.

    `0.8` gives `4/5` and `0.5625` gives `9/16`; strings such as `"4/5"` are accepted too.
    """
    try:
        if isinstance(value, bool):
            raise TypeError
        if isinstance(value, Rational | str):
            return Fraction(value)
        if isinstance(value, Real):
            number = float(value)
            simple = Fraction(number).limit_denominator(1_000_000)
            return simple if float(simple) == number else Fraction(number)
    except (TypeError, ValueError, ZeroDivisionError, OverflowError):
        pass
    raise ConfigurationError(f"{name} must be a number in (0, 1] (a float, a fraction or 'p/q'); got {value!r}")


def exponent_in_unit_interval(name: str, value: object) -> Fraction:
    """`value` as a fraction in (0, 1], the range allowed for every manifold exponent."""
    exponent = as_fraction(name, value)
    if not 0 < exponent <= 1:
        raise ConfigurationError(f"{name} must lie in (0, 1]; got {float(exponent):g}")
    return exponent


def exponents(order: int, alpha: AlphaLike) -> tuple[Fraction, ...]:
    """The exponents $(\\alpha_1, \\dots, \\alpha_n)$ of Eq. (3) for manifold order `order`.

    Raises `ConfigurationError` unless `order >= 1` and `alpha` lies in (0, 1].
    """
    n = positive_int("order", order, maximum=MAX_ORDER)
    a = exponent_in_unit_interval("alpha", alpha)
    alphas = [Fraction(0)] * (n + 2)  # alphas[i] is alpha_i; index 0 is unused
    alphas[n] = a
    alphas[n + 1] = Fraction(1)
    for i in range(n, 1, -1):  # Eq. (3)
        alphas[i - 1] = alphas[i] * alphas[i + 1] / (2 * alphas[i + 1] - alphas[i])
    return tuple(alphas[1 : n + 1])
