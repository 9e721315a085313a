"""numba's and LLVM's semantics of the kernel subset, written once: the one table the C follows.

A kernel runs as numba compiles it: the Python operators with numba's typing, LLVM's code for
them (no fast-math: no reassociation, no contraction), and the few libm calls LLVM replaces
by exact operations. The C must compute the same bits, so every operation whose C is not the
obvious one is a `Rule` below: what numba (and LLVM) really do, measured on numba 0.68 with
its LLVM, and the C that does the same (a static helper function, or an expression). The
tests (`tests/test_transpile_rules.py`) compile each rule's `probe` both ways - numba, and the
C the transpiler writes for the same function - and compare them bit for bit on edge inputs
(NaN, +-0, +-inf, subnormals, large and random values).

Typing: numba types a binary operation on integers as 64 bits at least, signed if either
operand is (`arithmetic`: int64 + uint64 is int64), but unifies two types (a variable assigned
both, the arms of a conditional, the arguments of min and max, the returns of a function) by
numpy's promotion (`unify`: int64 with uint64 is float64). Both rules are here.

Values known when the C is generated (constants, parameters baked into the C) are evaluated
by `evaluate`, with these same semantics, to decide branches and sizes.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fotsm.transpile.cir import Bin, Cast, Cond, Expr, Helper, Libm, Lit, Macro, Un
from fotsm.transpile.kinds import DTYPES, INTEGERS, Kind, wrap

Number = bool | int | float


class Unsupported(Exception):
    """An operation outside the subset: `construct` and `why` (the translator adds where)."""

    def __init__(self, construct: str, why: str) -> None:
        super().__init__(f"{construct}: {why}")
        self.construct = construct
        self.why = why


@dataclass(frozen=True)
class Operand:
    """A scalar in the C: its kind, its C expression, and its value when known at generation."""

    kind: Kind
    code: Expr
    const: Number | None = None


# --- typing ---------------------------------------------------------------------------------


def unify(a: Kind, b: Kind) -> Kind:
    """numba's unification of two scalar types (numpy's `promote_types`): the type of a
    variable assigned both, of a conditional's arms, of min/max's arguments, of a function's
    returns. int64 and uint64 unify to float64."""
    if a == b:
        return a
    promoted = np.promote_types(DTYPES[a], DTYPES[b])
    if promoted == np.float64:
        return Kind.REAL
    if promoted == np.bool_:
        return Kind.BOOL
    if promoted == np.uint64:
        return Kind.UINT64
    if promoted == np.uint32:
        return Kind.UINT32
    if promoted == np.int32:
        return Kind.INT32
    return Kind.INT64 if Kind.INT64 in (a, b) else Kind.INT


def arithmetic(a: Kind, b: Kind) -> Kind:
    """The type of a binary arithmetic operation (numba's `choose_result_int`): real if either
    operand is; else an integer of 64 bits, signed if either operand is (bool counts as a
    signed integer)."""
    if Kind.REAL in (a, b):
        return Kind.REAL
    if a.signed or b.signed:
        return Kind.INT64 if Kind.INT64 in (a, b) else Kind.INT
    return Kind.UINT64


def widened(kind: Kind) -> Kind:
    """An integer kind at numba's 64 bits at least (bool becomes int)."""
    if kind == Kind.UINT32:
        return Kind.UINT64
    if kind in (Kind.BOOL, Kind.INT32):
        return Kind.INT
    return kind


# --- literals -------------------------------------------------------------------------------


def integer_literal(value: int, kind: Kind) -> str:
    """An integer constant of `kind` as C."""
    value = wrap(int(value), kind)
    if kind == Kind.BOOL:
        return "1" if value else "0"
    if kind in (Kind.UINT32, Kind.UINT64):
        text = f"0x{value:X}" if value >= 0x10000 else str(value)
        return f"UINT{kind.bits}_C({text})"
    if kind == Kind.INT64 or abs(value) >= 2**31:
        if value == -(2**63):
            return "INT64_MIN"
        return f"INT64_C({value})"
    return str(value)


class Literals:
    """Number literals of one floating type (see `fotsm.transpile.precision`)."""

    def __init__(self, real: Callable[[float], str]) -> None:
        self._real = real

    def real(self, value: float) -> str:
        """A floating literal: finite values round-trip (repr), the others are <math.h>'s macros."""
        if math.isnan(value):
            return "NAN"
        if math.isinf(value):
            return "INFINITY" if value > 0 else "-INFINITY"
        return self._real(value)

    def of(self, value: Number, kind: Kind) -> Operand:
        """A constant operand."""
        if kind == Kind.REAL:
            return Operand(kind, Lit(self.real(float(value))), float(value))
        if kind == Kind.BOOL:
            return Operand(kind, Lit("1" if value else "0"), bool(value))
        return Operand(kind, Lit(integer_literal(int(value), kind)), wrap(int(value), kind))


# --- the rules ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Rule:
    """One operation as numba compiles it.

    `numba` says what numba and LLVM compute; `c` is the C helper that computes the same (a
    template of a static function, `$name` its name, `$real` the floating type, `$type` the
    kind's C type, `$f` the libm suffix, `$one`/`$zero`/`$half` literals), or "" when the rule
    is written as an expression at the call site. `probe` is an expression of `a` (and `b`)
    that exercises the rule, with `operands` their kinds, for its test.
    """

    name: str
    numba: str
    c: str
    probe: str
    operands: tuple[Kind, ...]
    needs: tuple[str, ...] = ()
    #: whether the rule decides the bits of a NaN result (it selects a NaN operand or sets its
    #: sign); elsewhere a NaN's sign and payload are unspecified (IEEE 754: numba's LLVM and the
    #: C compiler may commute operands or write x * -c as -(x * c)) and only NaN-ness is pinned
    nan_bits: bool = False


R, N, U = Kind.REAL, Kind.INT, Kind.UINT64

RULES: dict[str, Rule] = {
    rule.name: rule
    for rule in (
        Rule(
            "sign",
            "np.sign(v) of a float: 1.0 for v > 0, -1.0 for v < 0, else v itself (so +0, -0 and NaN, "
            "with its sign and payload, come back unchanged)",
            """static $real $name($real v)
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
            "np.sign(a)",
            (R,),
            nan_bits=True,
        ),
        Rule(
            "sign_int",
            "np.sign(n) of an integer: 0, 1 or -1 by a signed comparison (a uint64 >= 2**63 has sign -1)",
            """static $type $name($type n)
{
    if (n == 0) {
        return 0;
    }
    return (int64_t)n > 0 ? ($type)1 : ($type)-1;
}
""",
            "np.sign(a)",
            (N,),
        ),
        Rule(
            "min",
            "min(a, b): b if b < a else a (numba's select on Python's comparison), so min(0.0, -0.0) "
            "is 0.0, min(-0.0, 0.0) is -0.0, min(NaN, 1.0) is NaN and min(1.0, NaN) is 1.0; more "
            "arguments fold from the left, in their unified type",
            """static $type $name($type a, $type b)
{
    return b < a ? b : a;
}
""",
            "min(a, b)",
            (R, R),
            nan_bits=True,
        ),
        Rule(
            "max",
            "max(a, b): b if b > a else a, with the same treatment of NaN and signed zeros as min",
            """static $type $name($type a, $type b)
{
    return b > a ? b : a;
}
""",
            "max(a, b)",
            (R, R),
            nan_bits=True,
        ),
        Rule(
            "min_int",
            "min and max of integers: the same selects, on the arguments' unified type",
            "",
            "(max(a, b), min(a, b))",
            (N, N),
            ("min", "max"),
        ),
        Rule(
            "unify_mixed",
            "min/max (and any unification) of int64 and uint64 is float64, numpy's promotion, while their arithmetic is int64",
            "",
            "max(a, b)",
            (N, U),
            ("max",),
        ),
        Rule(
            "abs",
            "abs(v) and np.abs(v) of a float: fabs (the sign bit cleared, NaN too)",
            "",
            "(abs(a), np.abs(a))",
            (R,),
            nan_bits=True,
        ),
        Rule(
            "abs_int",
            "abs(n) of a signed integer: -n if n < 0 else n, wrapping at the most negative value",
            """static $type $name($type n)
{
    return n < 0 ? ($type)(0 - (uint64_t)n) : n;
}
""",
            "abs(a)",
            (N,),
        ),
        Rule(
            "power_int_exponent",
            "v ** n, v a float and n an integer (a variable or a literal): square-and-multiply from 1 "
            "(r *= v for each set bit, v *= v), then 1/r for n < 0; for abs(n) > 65536, pow(v, n); "
            "numba raises ZeroDivisionError for 0.0 ** -n where the C gives inf",
            """static $real $name($real v, int64_t n)
{
    $real result = $one;
    int64_t e = n < 0 ? -n : n;
    if (e > 65536) {
        return pow$f(v, ($real)n);
    }
    while (e != 0) {
        if ((e & 1) != 0) {
            result *= v;
        }
        e >>= 1;
        v *= v;
    }
    return n < 0 ? $one / result : result;
}
""",
            "a ** b",
            (R, N),
        ),
        Rule(
            "power_int",
            "m ** n of integers: the same loop in 64-bit integers, wrapping; for n < 0: 0 unless m is "
            "1 or -1, and INT64_MIN for 0 ** -n",
            """static $type $name($type m, $type n)
{
    uint64_t base = (uint64_t)m;
    uint64_t result = 1u;
    int64_t e = (int64_t)n;
    if (e < 0) {
        if (m == 0) {
            return ($type)INT64_MIN;
        }
        if (m != 1 && m != -1) {
            return 0;
        }
        e = -e;
    }
    if (e > 65536) {
        return ($type)pow((double)m, (double)n);
    }
    while (e != 0) {
        if ((e & 1) != 0) {
            result *= base;
        }
        e >>= 1;
        base *= base;
    }
    return ($type)(int64_t)result;
}
""",
            "a ** b",
            (N, N),
        ),
        Rule(
            "power",
            "v ** w of floats: libm's pow (LLVM's llvm.pow), unless LLVM folds a constant exponent or "
            "a constant base (the rules below); an integer base is converted to float first",
            "",
            "a ** b",
            (R, R),
        ),
        Rule(
            "power_zero",
            "v ** 0.0 (or -0.0), the exponent a constant: 1.0, whatever v (LLVM folds pow)",
            "",
            "(a ** 0.0, a ** -0.0)",
            (R,),
        ),
        Rule("power_one", "v ** 1.0: v itself (LLVM folds pow)", "", "a ** 1.0", (R,)),
        Rule("power_two", "v ** 2.0: v * v (LLVM folds pow)", "", "a ** 2.0", (R,)),
        Rule("power_minus_one", "v ** -1.0: 1.0 / v (LLVM folds pow)", "", "a ** -1.0", (R,)),
        Rule(
            "power_half",
            "v ** 0.5: fabs(sqrt(v)), and +inf for v = -inf (LLVM replaces pow by sqrt without "
            "fast-math so: sqrt(-0) is -0 and pow(-0, 0.5) is +0; the NaN of a negative v loses its sign)",
            """static $real $name($real v)
{
    if (v == -INFINITY) {
        return INFINITY;
    }
    return fabs$f(sqrt$f(v));
}
""",
            "a ** 0.5",
            (R,),
            nan_bits=True,
        ),
        Rule(
            "power_other_constant",
            "v ** c for any other constant c (3.0, 1.5, -0.5, 0.25, ...): pow, not folded",
            "",
            "(a ** 3.0, a ** -0.5, a ** 1.5, a ** 4.0)",
            (R,),
        ),
        Rule(
            "power_of_two_base",
            "2**k ** v and 2**-k ** v, the base a constant power of two (1 <= k <= 62): "
            "exp2(v * k) and exp2(-v * k) (LLVM's replacePowWithExp); exp2(v) for 2.0, exp2(-v) for 0.5; "
            "other constant bases (3.0, 2**63) call pow",
            "",
            "(2.0 ** a, 0.5 ** a, 8.0 ** a, 0.125 ** a, (2.0**62) ** a, (2.0**63) ** a, 3.0 ** a)",
            (R,),
        ),
        Rule(
            "constant_through_a_call",
            "a constant argument of an inlined kernel reaches the callee's pow, which LLVM then folds "
            "(numba inlines every @kernel): the callee is specialised on it",
            "",
            "(sig_power(a, 0.5), sig_power(a, 2.0), sig_power(a, 0.7))",
            (R,),
        ),
        Rule(
            "floor_divide",
            "a // b of floats: CPython's float_divmod (fmod, then the quotient snapped to an integer "
            "and the remainder given b's sign); b = 0 gives a / b (inf or NaN), as numpy",
            """static $real $name($real a, $real b, $real *remainder)
{
    $real mod;
    $real div;
    $real floordiv;
    if (b == $zero) {
        *remainder = fmod$f(a, b);
        return a / b;
    }
    mod = fmod$f(a, b);
    div = (a - mod) / b;
    if (mod != $zero) {
        if ((b < $zero) != (mod < $zero)) {
            mod += b;
            div -= $one;
        }
    } else {
        mod = b < $zero ? -$zero : $zero;
    }
    if (div != $zero) {
        floordiv = floor$f(div);
        if (div - floordiv > $half) {
            floordiv += $one;
        }
    } else {
        div *= div;
        floordiv = div * a / b;
    }
    *remainder = mod;
    return floordiv;
}
""",
            "a // b",
            (R, R),
        ),
        Rule(
            "modulo",
            "a % b of floats: the remainder of floor_divide (b's sign); b = 0 gives fmod(a, 0), NaN",
            """static $real $name($real a, $real b)
{
    $real remainder;
    (void)${floor_divide}(a, b, &remainder);
    return remainder;
}
""",
            "a % b",
            (R, R),
            ("floor_divide",),
        ),
        Rule(
            "floor_divide_int",
            "a // b of signed integers: the floor (C truncates, so the quotient is corrected when the "
            "remainder's sign differs from b's); b = 0 gives 0, and INT64_MIN // -1 gives 0",
            """static $type $name($type a, $type b)
{
    $type q;
    if (b == 0 || (b == -1 && a == ($type)INT64_MIN)) {
        return 0;
    }
    q = a / b;
    if (a % b != 0 && ((a % b < 0) != (b < 0))) {
        q -= 1;
    }
    return q;
}
""",
            "a // b",
            (N, N),
        ),
        Rule(
            "modulo_int",
            "a % b of signed integers: the remainder with b's sign; b = 0 gives 0",
            """static $type $name($type a, $type b)
{
    $type r;
    if (b == 0 || (b == -1 && a == ($type)INT64_MIN)) {
        return 0;
    }
    r = a % b;
    if (r != 0 && ((r < 0) != (b < 0))) {
        r += b;
    }
    return r;
}
""",
            "a % b",
            (N, N),
        ),
        Rule(
            "divide_unsigned",
            "a // b and a % b of uint64: C's unsigned division and remainder; b = 0 gives 0",
            """static $type $name($type a, $type b, $type *remainder)
{
    if (b == 0u) {
        *remainder = 0u;
        return 0u;
    }
    *remainder = a % b;
    return a / b;
}
""",
            "(a // b, a % b)",
            (U, U),
        ),
        Rule(
            "true_divide_int",
            "a / b of integers: both converted to float64, then divided (b = 0 gives inf or NaN)",
            "",
            "a / b",
            (N, N),
        ),
        Rule(
            "int_of_float",
            "int(v) of a float: truncation toward zero (fptosi); for NaN or beyond the 64-bit range "
            "numba's result is LLVM's poison (INT64_MIN on x86) and C's cast is undefined too",
            "",
            "int(a)",
            (R,),
        ),
        Rule(
            "wrap_index",
            "a[i] with a signed i not known to be >= 0 (numba wraps it around, as Python: a[-1] is "
            "the last element): i + n for i < 0; the C checks it too, except where the index is "
            ">= 0 for certain (constants, sizes, loop counters counting up from 0, sums, products "
            "and quotients of those); a slice's bounds alike. Out-of-range indices are not "
            "checked (numba does not check them either) and slices are not clipped",
            """static $type $name($type i, $type n)
{
    return i < 0 ? i + n : i;
}
""",
            "TUPLE[a]",
            (N,),
        ),
        Rule("float_of_int", "float(n): the integer converted to float64 (rounded to nearest)", "", "float(a)", (N,)),
        Rule(
            "floor_ceil",
            "math.floor(v) and math.ceil(v) return integers (floor, then truncation), np.floor and "
            "np.ceil floats; math.trunc an integer, np.trunc a float",
            "",
            "(math.floor(a), np.floor(a), math.ceil(a), np.ceil(a), math.trunc(a), np.trunc(a))",
            (R,),
        ),
        Rule(
            "finite",
            "np.isfinite, np.isnan, np.isinf (and math's): C's macros; of an integer: True, False, False",
            "",
            "(np.isfinite(a), np.isnan(a), np.isinf(a), math.isfinite(a), math.isnan(a), math.isinf(a))",
            (R,),
        ),
        Rule("copysign", "math.copysign(a, b): copysign, the NaN's sign too", "", "math.copysign(a, b)", (R, R), nan_bits=True),
        Rule(
            "log",
            "np.log and math.log: numba links libm through its helper library, whose log of a negative "
            "number or of -inf is a NaN with the sign bit clear (glibc's has it set); other libm "
            "functions are glibc's, bit for bit (measured on every rule's edge inputs)",
            """static $real $name($real v)
{
    if (v < $zero) {
        return NAN;
    }
    return log$f(v);
}
""",
            "np.log(a)",
            (R,),
            nan_bits=True,
        ),
        Rule(
            "constants",
            "np.nan, np.inf, np.pi, np.e and math's: NAN, INFINITY and the constants' shortest round-trip literals",
            "",
            "(np.pi, np.e, np.inf, -np.inf, np.nan, math.pi, math.tau, math.inf, math.nan, a)",
            (R,),
            nan_bits=True,
        ),
        Rule(
            "unsigned_wrap",
            "uint64 arithmetic wraps around modulo 2**64, as C's unsigned arithmetic; uint32 operands "
            "are widened to uint64 first; >> of an unsigned integer is logical",
            "",
            "(a * b + (a ^ b)) - ((a >> np.uint64(3)) & b) - np.uint64(1)",
            (U, U),
        ),
        Rule(
            "mixed_signedness",
            "arithmetic of int64 and uint64 is int64 (signed wins), but their comparison is in float64 "
            "(numpy's promotion): -1 < 2**64 - 1 is True, 2**62 + 1 < 2**62 + 2 is False",
            "",
            "(a + b) * (a < b)",
            (N, U),
        ),
        Rule(
            "bool_arithmetic",
            "bools in arithmetic are the integers 0 and 1; and, or and not of bools are C's logical operators (short-circuit)",
            "",
            "(a > 0.0) + (b > 0.0) * 2 - ((a > b) and not (a == b))",
            (R, R),
        ),
        Rule(
            "comparisons",
            "<, <=, >, >=, == are ordered comparisons (False with NaN) and != is unordered (True with "
            "NaN), as C's; a chain a < b < c evaluates b once",
            "",
            "(a < b) + 2 * (a <= b) + 4 * (a > b) + 8 * (a >= b) + 16 * (a == b) + 32 * (a != b) + 64 * (0.0 < a < b)",
            (R, R),
        ),
    )
}


# --- functions of numpy and math ------------------------------------------------------------


@dataclass(frozen=True)
class MathFunction:
    """A numpy or math function numba compiles to the libm function `c` (of the floating type),
    or to the helper of the rule `rule`."""

    c: str
    arity: int
    evaluate: Callable[..., object]
    rule: str = ""


#: numpy and math functions of floats that numba compiles to libm: name -> (C name, arity).
_MATH_NAMES: dict[str, tuple[str, int]] = {
    "exp": ("exp", 1),
    "expm1": ("expm1", 1),
    "log": ("log", 1),
    "log10": ("log10", 1),
    "log1p": ("log1p", 1),
    "sqrt": ("sqrt", 1),
    "sin": ("sin", 1),
    "cos": ("cos", 1),
    "tan": ("tan", 1),
    "arcsin": ("asin", 1),
    "asin": ("asin", 1),
    "arccos": ("acos", 1),
    "acos": ("acos", 1),
    "arctan": ("atan", 1),
    "atan": ("atan", 1),
    "arctan2": ("atan2", 2),
    "atan2": ("atan2", 2),
    "sinh": ("sinh", 1),
    "cosh": ("cosh", 1),
    "tanh": ("tanh", 1),
    "hypot": ("hypot", 2),
    "fabs": ("fabs", 1),
}
#: The numpy function that evaluates each libm function on known values (the same libm).
_EVALUATORS: dict[str, Callable[..., object]] = {"asin": np.arcsin, "acos": np.arccos, "atan": np.arctan, "atan2": np.arctan2}
#: id(function object) -> MathFunction, for numpy's and math's.


def _log(v: np.float64) -> float:
    """numba's log (rule log): NaN, sign clear, for v < 0."""
    return math.nan if v < 0 else float(np.log(v))


_EVALUATORS["log"] = _log
MATH_FUNCTIONS: dict[int, MathFunction] = {
    id(getattr(module, name)): MathFunction(
        c, arity, _EVALUATORS.get(c, getattr(np, c, None)) or getattr(np, name), "log" if c == "log" else ""
    )
    for name, (c, arity) in _MATH_NAMES.items()
    for module in (np, math)
    if hasattr(module, name)
}
#: The constants of numpy and math.
CONSTANTS = {"pi": math.pi, "e": math.e, "inf": math.inf, "nan": math.nan, "tau": math.tau}


# --- operations -----------------------------------------------------------------------------


def convert(value: Operand, kind: Kind) -> Operand:
    """`value` converted to `kind` (an explicit cast in the C where numba converts implicitly)."""
    if value.kind == kind:
        return value
    const = None if value.const is None else _converted(value.const, kind)
    if kind == Kind.BOOL:
        return Operand(kind, Bin("!=", value.code, Lit("0")), const)
    if value.kind == Kind.BOOL and kind in (Kind.INT, Kind.INT64):
        return Operand(kind, value.code, const)
    if isinstance(value.code, Lit) and const is not None and kind != Kind.REAL:
        return Operand(kind, Lit(integer_literal(int(const), kind)), const)  # a literal converted at generation
    return Operand(kind, Cast(kind, value.code), const)


def _converted(value: Number, kind: Kind) -> Number | None:
    if kind == Kind.REAL:
        return float(value)
    if kind == Kind.BOOL:
        return bool(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return None
        value = int(value)  # truncation toward zero
    return wrap(int(value), kind)


def truth(value: Operand) -> Operand:
    """`value` in a condition: a number is true when it is not 0 (NaN is true)."""
    if value.kind == Kind.BOOL:
        return value
    zero = "0.0" if value.kind == Kind.REAL else "0"
    const = None if value.const is None else bool(value.const)
    return Operand(Kind.BOOL, Bin("!=", value.code, Lit(zero)), const)


ARITHMETIC = {"+": operator.add, "-": operator.sub, "*": operator.mul}
BITWISE = {"&": operator.and_, "|": operator.or_, "^": operator.xor}
SHIFTS = {"<<": operator.lshift, ">>": operator.rshift}
COMPARISONS = {"<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge, "==": operator.eq, "!=": operator.ne}


def binary(op: str, a: Operand, b: Operand, literals: Literals) -> Operand:
    """`a op b` with numba's typing and semantics, for op in + - * / // % ** & | ^ << >>."""
    if op == "**":
        return power(a, b, literals)
    if op == "/":
        left, right = convert(a, Kind.REAL), convert(b, Kind.REAL)
        return Operand(Kind.REAL, Bin("/", left.code, right.code), _fold(np.true_divide, left.const, right.const))
    if op in BITWISE:
        if Kind.REAL in (a.kind, b.kind):
            raise Unsupported(f"the operator {op} on floats", "bitwise operators take integers or bools")
        if a.kind == b.kind == Kind.BOOL:
            const = None if a.const is None or b.const is None else bool(BITWISE[op](a.const, b.const))
            return Operand(Kind.BOOL, Bin(op, a.code, b.code), const)
    if op in SHIFTS:
        if not (a.kind.integer or a.kind == Kind.BOOL) or not (b.kind.integer or b.kind == Kind.BOOL):
            raise Unsupported(f"the operator {op}", "shifts take integers")
        kind = widened(a.kind)
        left = convert(a, kind)
        shifted = None if left.const is None or b.const is None else wrap(SHIFTS[op](int(left.const), int(b.const)), kind)
        return Operand(kind, Bin(op, left.code, b.code), shifted)
    kind = arithmetic(a.kind, b.kind)
    left, right = convert(a, kind), convert(b, kind)
    if op in ("//", "%"):
        return _floor_divide(op, left, right, kind)
    if op in ARITHMETIC or op in BITWISE:
        function = ARITHMETIC.get(op) or BITWISE[op]
        return Operand(kind, Bin(op, left.code, right.code), _fold_in(function, left.const, right.const, kind))
    raise Unsupported(f"the operator {op}", "not in the subset")


def _fold(function: Callable[..., object], *values: Number | None) -> float | None:
    """A float operation on known values, as float64 (numpy's errors ignored: inf and NaN)."""
    if any(v is None for v in values):
        return None
    with np.errstate(all="ignore"):
        return float(function(*(np.float64(v) for v in values)))  # type: ignore[arg-type]


def _fold_in(function: Callable[..., object], a: Number | None, b: Number | None, kind: Kind) -> Number | None:
    if a is None or b is None:
        return None
    if kind == Kind.REAL:
        return _fold(function, a, b)
    return wrap(int(function(int(a), int(b))), kind)  # type: ignore[call-overload]


def _floor_divide(op: str, a: Operand, b: Operand, kind: Kind) -> Operand:
    if kind == Kind.REAL:
        const = None
        if a.const is not None and b.const is not None:
            x, y = float(a.const), float(b.const)
            if y == 0.0:
                const = _fold(np.true_divide, x, y) if op == "//" else math.nan
            else:
                const = x // y if op == "//" else x % y  # CPython's float_divmod, as numba's
        rule = "floor_divide_quotient" if op == "//" else "modulo"
        return Operand(kind, Helper(rule, kind, (a.code, b.code)), const)
    if kind == Kind.UINT64:
        rule = "divide_unsigned_quotient" if op == "//" else "divide_unsigned_remainder"
    else:
        rule = "floor_divide_int" if op == "//" else "modulo_int"
    const = None
    if a.const is not None and b.const is not None:
        x, y = int(a.const), int(b.const)
        const = 0 if y == 0 else wrap(x // y if op == "//" else x % y, kind)
    return Operand(kind, Helper(rule, kind, (a.code, b.code)), const)


def unary(op: str, a: Operand) -> Operand:
    """`-a`, `+a`, `~a` and `not a`."""
    if op == "not":
        value = truth(a)
        return Operand(Kind.BOOL, Un("!", value.code), None if value.const is None else not value.const)
    if op == "~":
        if not a.kind.integer:
            raise Unsupported(
                "~ of a bool or a float", "numba's ~ of a bool is `not`, of a float undefined: write `not` or use integers"
            )
        kind = widened(a.kind)
        value = convert(a, kind)
        return Operand(kind, Un("~", value.code), None if value.const is None else wrap(~int(value.const), kind))
    kind = widened(a.kind) if a.kind != Kind.REAL else Kind.REAL
    value = convert(a, kind)
    if op == "+":
        return value
    if value.const is None:
        const = None
    elif kind == Kind.REAL:
        const = -float(value.const)
    else:
        const = wrap(-int(value.const), kind)
    return Operand(kind, Un("-", value.code), const)


def compare(op: str, a: Operand, b: Operand) -> Operand:
    """`a op b` of two numbers, in their unified type (`unify`: int64 with uint64 compares as
    float64, as numba does)."""
    kind = (
        Kind.BOOL
        if a.kind == b.kind == Kind.BOOL
        else widened(unify(a.kind, b.kind))
        if Kind.REAL not in (a.kind, b.kind)
        else Kind.REAL
    )
    left, right = convert(a, kind), convert(b, kind)
    const = None
    if left.const is not None and right.const is not None:
        const = bool(COMPARISONS[op](left.const, right.const))
    return Operand(Kind.BOOL, Bin(op, left.code, right.code), const)


def logical(op: str, values: list[Operand]) -> Operand:
    """`and`/`or` of bools (short-circuit, as C's && and ||)."""
    for value in values:
        if value.kind != Kind.BOOL:
            raise Unsupported(f"`{op}` of a {value.kind.value}", "`and`, `or` take bools here (Python's would return an operand)")
    code = values[0].code
    for value in values[1:]:
        code = Bin("&&" if op == "and" else "||", code, value.code)
    consts = [value.const for value in values]
    const: bool | None = None
    if op == "and":
        if any(c is False for c in consts):
            const = False
        elif all(c is True for c in consts):
            const = True
    elif any(c is True for c in consts):
        const = True
    elif all(c is False for c in consts):
        const = False
    return Operand(Kind.BOOL, code, const)


def select(test: Operand, then: Operand, other: Operand) -> Operand:
    """`then if test else other`, in the arms' unified type."""
    kind = unify(then.kind, other.kind)
    a, b = convert(then, kind), convert(other, kind)
    const = None
    if test.const is not None:
        const = a.const if test.const else b.const
    return Operand(kind, Cond(test.code, a.code, b.code), const)


#: Exponents whose constant value LLVM folds: value -> (rule, how)
FOLDED_EXPONENTS = {0.0: "power_zero", 1.0: "power_one", 2.0: "power_two", -1.0: "power_minus_one", 0.5: "power_half"}


def power(base: Operand, exponent: Operand, literals: Literals) -> Operand:
    """`base ** exponent` (the rules power*)."""
    if Kind.BOOL in (exponent.kind, base.kind):
        raise Unsupported("** of a bool", "give numbers")
    if exponent.kind.integer:
        if base.kind == Kind.REAL:
            n = convert(exponent, Kind.INT64)
            const = _fold(_python_int_power, base.const, exponent.const)
            return Operand(Kind.REAL, Helper("power_int_exponent", Kind.REAL, (base.code, n.code)), const)
        kind = arithmetic(base.kind, exponent.kind)
        if kind == Kind.UINT64:
            raise Unsupported("** of unsigned integers", "give signed integers or floats")
        m, n = convert(base, kind), convert(exponent, kind)
        const = None if m.const is None or n.const is None else _integer_power(int(m.const), int(n.const), kind)
        return Operand(kind, Helper("power_int", kind, (m.code, n.code)), const)
    v, w = convert(base, Kind.REAL), convert(exponent, Kind.REAL)
    const = _fold(_folded_power, v.const, w.const)
    if w.const is not None and float(w.const) in FOLDED_EXPONENTS:
        rule = FOLDED_EXPONENTS[float(w.const)]
        if rule == "power_zero":
            return Operand(Kind.REAL, literals.of(1.0, Kind.REAL).code, const)
        if rule == "power_one":
            return Operand(Kind.REAL, v.code, const)
        if rule == "power_two":
            return Operand(
                Kind.REAL, Bin("*", v.code, v.code) if _simple(v.code) else Helper("square", Kind.REAL, (v.code,)), const
            )
        if rule == "power_minus_one":
            return Operand(Kind.REAL, Bin("/", literals.of(1.0, Kind.REAL).code, v.code), const)
        return Operand(Kind.REAL, Helper("power_half", Kind.REAL, (v.code,)), const)
    if v.const is not None and w.const is None:
        steps = _power_of_two(float(v.const))
        if steps is not None:
            if steps == 1:
                argument: Expr = w.code
            elif steps == -1:
                argument = Un("-", w.code)
            elif steps > 0:
                argument = Bin("*", w.code, literals.of(float(steps), Kind.REAL).code)
            else:
                argument = Bin("*", Un("-", w.code), literals.of(float(-steps), Kind.REAL).code)
            return Operand(Kind.REAL, Libm("exp2", (argument,)), const)
    return Operand(Kind.REAL, Libm("pow", (v.code, w.code)), const)


def _simple(code: Expr) -> bool:
    """Whether an expression can be written twice (a name, a literal, an element)."""
    from fotsm.transpile.cir import Const, Index, Var

    return isinstance(code, Var | Lit | Const) or (
        isinstance(code, Index) and isinstance(code.base, Var) and isinstance(code.index, Var | Lit | Const)
    )


def _power_of_two(base: float) -> int | None:
    """k for a base 2**k or 2**-k with 1 <= k <= 62 (LLVM's pow -> exp2 fold), else None."""
    if not math.isfinite(base) or base <= 0.0:
        return None
    mantissa, exponent = math.frexp(base)
    if mantissa != 0.5:
        return None
    k = exponent - 1
    return k if 1 <= abs(k) <= 62 else None


def _folded_power(v: np.float64, w: np.float64) -> float:
    """`v ** w` of known floats as the C computes it (the folds, else pow)."""
    if float(w) in FOLDED_EXPONENTS:
        rule = FOLDED_EXPONENTS[float(w)]
        return {"power_zero": 1.0, "power_one": float(v), "power_two": float(v * v), "power_minus_one": float(1.0 / v)}.get(
            rule, math.inf if v == -math.inf else abs(float(np.sqrt(v)))
        )
    steps = _power_of_two(float(v))
    if steps is not None:
        return float(np.exp2(w * steps))
    return float(np.power(v, w))


def _python_int_power(v: np.float64, n: np.float64) -> float:
    result = np.float64(1.0)
    e = abs(int(n))
    if e > 65536:
        return float(np.power(v, np.float64(n)))
    while e:
        if e & 1:
            result *= v
        e >>= 1
        v = v * v
    return float(1.0 / result if n < 0 else result)


def _integer_power(m: int, n: int, kind: Kind) -> int:
    if n < 0:
        if m == 0:
            return -(2**63)
        if m not in (1, -1):
            return 0
        n = -n
    return wrap(pow(m, n, 2**64), kind)


def evaluate_math(function: MathFunction, values: list[Number | None]) -> float | None:
    """A math function of known values, evaluated by numpy (the same libm)."""
    return _fold(function.evaluate, *values)


def call_math(function: MathFunction, args: list[Operand]) -> Operand:
    """A numpy or math function of floats (`MATH_FUNCTIONS`)."""
    if len(args) != function.arity:
        raise Unsupported(f"{function.c} with {len(args)} arguments", f"it takes {function.arity}")
    values = [convert(a, Kind.REAL) for a in args]
    codes = tuple(v.code for v in values)
    call: Expr = Helper(function.rule, Kind.REAL, codes) if function.rule else Libm(function.c, codes)
    return Operand(Kind.REAL, call, evaluate_math(function, [v.const for v in values]))


def minmax(name: str, args: list[Operand]) -> Operand:
    """min(a, b, ...) or max(a, b, ...) of numbers (rules min, max)."""
    if len(args) < 2:
        raise Unsupported(f"{name} of {len(args)} argument", "give two or more numbers (not an array)")
    result = args[0]
    for value in args[1:]:
        kind = unify(result.kind, value.kind)
        a, b = convert(result, kind), convert(value, kind)
        const = None
        if a.const is not None and b.const is not None:
            const = (b.const if b.const < a.const else a.const) if name == "min" else (b.const if b.const > a.const else a.const)
        result = Operand(kind, Helper(name, kind, (a.code, b.code)), const)
    return result


def absolute(a: Operand) -> Operand:
    """abs(a) (rules abs, abs_int)."""
    if a.kind == Kind.REAL:
        return Operand(Kind.REAL, Libm("fabs", (a.code,)), None if a.const is None else abs(float(a.const)))
    kind = widened(a.kind)
    value = convert(a, kind)
    if kind == Kind.UINT64:
        return value
    return Operand(
        kind, Helper("abs_int", kind, (value.code,)), None if value.const is None else wrap(abs(int(value.const)), kind)
    )


def sign(a: Operand) -> Operand:
    """np.sign(a) (rules sign, sign_int)."""
    if a.kind == Kind.REAL:
        const = None
        if a.const is not None:
            v = float(a.const)
            const = 1.0 if v > 0 else (-1.0 if v < 0 else v)
        return Operand(Kind.REAL, Helper("sign", Kind.REAL, (a.code,)), const)
    kind = widened(a.kind)
    value = convert(a, kind)
    const = None
    if value.const is not None:
        signed = wrap(int(value.const), Kind.INT64)
        const = wrap((signed > 0) - (signed < 0), kind)
    return Operand(kind, Helper("sign_int", kind, (value.code,)), const)


def classify(name: str, a: Operand) -> Operand:
    """np.isfinite / isnan / isinf (and math's) of a number (rule finite)."""
    if a.kind != Kind.REAL:
        return Operand(Kind.BOOL, Lit("1" if name == "isfinite" else "0"), name == "isfinite")
    const = None
    if a.const is not None:
        const = {"isfinite": math.isfinite, "isnan": math.isnan, "isinf": math.isinf}[name](float(a.const))
    return Operand(Kind.BOOL, Bin("!=", Macro(name, (a.code,)), Lit("0")), const)  # glibc's isinf(-inf) is -1


def rounding(name: str, a: Operand, to_integer: bool) -> Operand:
    """math.floor/ceil/trunc (integers) and np.floor/ceil/trunc (floats) (rule floor_ceil)."""
    value = convert(a, Kind.REAL)
    functions: dict[str, Callable[[float], int]] = {"floor": math.floor, "ceil": math.ceil, "trunc": math.trunc}
    const = None if value.const is None or not math.isfinite(float(value.const)) else float(functions[name](float(value.const)))
    rounded = Operand(Kind.REAL, Libm(name, (value.code,)), const)
    return convert(rounded, Kind.INT) if to_integer else rounded


def copysign(a: Operand, b: Operand) -> Operand:
    """math.copysign(a, b) (rule copysign)."""
    x, y = convert(a, Kind.REAL), convert(b, Kind.REAL)
    const = None if x.const is None or y.const is None else math.copysign(float(x.const), float(y.const))
    return Operand(Kind.REAL, Libm("copysign", (x.code, y.code)), const)


#: The helpers of rules that are written as several functions, by the name the code calls.
HELPER_RULES = {
    "floor_divide_quotient": "floor_divide",
    "divide_unsigned_quotient": "divide_unsigned",
    "divide_unsigned_remainder": "divide_unsigned",
    "square": "power_two",
}

#: Small helpers the code calls that wrap a rule's function (name: (rule, template)).
WRAPPERS = {
    "floor_divide_quotient": """static $real $name($real a, $real b)
{
    $real remainder;
    return ${floor_divide}(a, b, &remainder);
}
""",
    "divide_unsigned_quotient": """static $type $name($type a, $type b)
{
    $type remainder;
    return ${divide_unsigned}(a, b, &remainder);
}
""",
    "divide_unsigned_remainder": """static $type $name($type a, $type b)
{
    $type remainder;
    (void)${divide_unsigned}(a, b, &remainder);
    return remainder;
}
""",
    "square": """static $real $name($real v)
{
    return v * v;
}
""",
}

#: What each helper calls (besides libm).
HELPER_NEEDS = {
    "modulo": ("floor_divide",),
    "floor_divide_quotient": ("floor_divide",),
    "divide_unsigned_quotient": ("divide_unsigned",),
    "divide_unsigned_remainder": ("divide_unsigned",),
}


def helper_template(name: str) -> str:
    """The C template of the helper `name` (a rule's function or a wrapper of one)."""
    if name in WRAPPERS:
        return WRAPPERS[name]
    template = RULES[name].c
    if not template:
        raise AssertionError(f"rule {name} is written inline")
    return template


INTEGER_KINDS = INTEGERS
