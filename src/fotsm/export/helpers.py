"""The small C functions every exported law may call, each the mirror of a fotsm kernel.

A law's emitter asks for them by name; the file holds only those asked for (directly or by
another helper), in a fixed order, as `static` functions of the emitted `.c`.
"""

from __future__ import annotations

from collections.abc import Iterable

from fotsm.transpile.precision import Precision

#: name: (the helpers it calls, its template)
HELPERS: dict[str, tuple[tuple[str, ...], str]] = {
    "sign": (
        (),
        """
/* np.sign as numba computes it: 1 for v > 0, -1 for v < 0, else v itself (0, -0 or NaN). */
static $real ${p}_sign($real v)
{
    if (v > $zero) {
        return $one;
    }
    if (v < $zero) {
        return -$one;
    }
    return v;
}
""",
    ),
    "sig": (
        ("sign",),
        """
/* The sign-preserving power sig^a(v) = |v|^a sgn(v) of Eq. (2). */
static $real ${p}_sig($real v, $real a)
{
    if (a == $one) {
        return v;
    }
    return ${p}_sign(v) * $pow($fabs(v), a);
}
""",
    ),
    "ipow": (
        (),
        """
/* v^n for a whole n, by the square-and-multiply loop that numba uses for an integer power. */
static $real ${p}_ipow($real v, unsigned int n)
{
    $real result = $one;
    while (n != 0u) {
        if ((n & 1u) != 0u) {
            result *= v;
        }
        n >>= 1;
        v *= v;
    }
    return result;
}
""",
    ),
    "sqrt_power": (
        (),
        """
/* v^0.5 as LLVM computes a constant power 0.5 in numba's code: |sqrt(v)|, and +inf at -inf. */
static $real ${p}_sqrt_power($real v)
{
    if (isinf(v) && v < $zero) {
        return -v;
    }
    return $fabs($sqrt(v));
}
""",
    ),
    "min": (
        (),
        """
/* Python's min(a, b) as numba computes it: b if b < a, else a. */
static $real ${p}_min($real a, $real b)
{
    return (b < a) ? b : a;
}
""",
    ),
    "max": (
        (),
        """
/* Python's max(a, b) as numba computes it: b if b > a, else a. */
static $real ${p}_max($real a, $real b)
{
    return (b > a) ? b : a;
}
""",
    ),
    "all_finite": (
        (),
        """
/* Whether the n values v[0..n-1] are all finite (neither NaN nor infinite). */
static int ${p}_all_finite(const $real *v, size_t n)
{
    size_t i;
    for (i = 0; i < n; ++i) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}
""",
    ),
}


def helper_source(names: Iterable[str], precision: Precision, prefix: str) -> str:
    """The C source of the helpers `names` and of those they call, in the table's order."""
    wanted: set[str] = set()
    pending = list(names)
    while pending:
        name = pending.pop()
        if name not in wanted:
            wanted.add(name)
            pending.extend(HELPERS[name][0])
    return "".join(precision.render(HELPERS[name][1], prefix) for name in HELPERS if name in wanted)
