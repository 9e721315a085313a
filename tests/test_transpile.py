"""The transpiler construct by construct: each kernel below, compiled by numba and transpiled to
C (host compiler, every warning an error), gives the same bits on the same inputs; and what is
outside the subset is refused in one line that names the function, the file:line, the
construct and why."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from numba import njit

from fotsm.errors import TranspileError
from fotsm.kernels.jit import KERNEL_OPTIONS
from fotsm.transpile import Program, array, function, group, scalar
from fotsm.transpile.kinds import Kind
from fotsm.transpile.precision import DOUBLE, SINGLE
from transpiled import Compiled, same_bits

pytest.importorskip("cffi")

jitted = njit(**{**KERNEL_OPTIONS, "cache": False})

OFFSET = 2
SCALE = 0.5
TABLE = (1.0, -2.0, 3.5)
MASK = np.uint64(0xFFFF)


@jitted
def arithmetic(a, b, n):  # type: ignore[no-untyped-def]
    """Ints, floats and bools mixed, as numba types them."""
    k = n * 3 + 1
    m = k // 2 - n % 3
    total = a * b - a / b + k  # int + float -> float
    flag = a > b and not (b > 10.0)
    total += flag  # a bool in arithmetic is 0 or 1
    count = 0
    count = count + 0.5  # unified to float
    return total + m + count + (1.0 if a < b < 2.0 * a else -1.0)


@jitted
def branches(x):  # type: ignore[no-untyped-def]
    """if/elif/else and early returns."""
    if x > 1.0:
        return 1.0
    elif x < -1.0:
        y = -1.0
    else:
        y = x * x
    return y


@jitted
def loops(v, start, stop):  # type: ignore[no-untyped-def]
    """range of one to three arguments, a loop over an array, while, break and continue."""
    total = 0.0
    for i in range(v.size):
        total += v[i]
    for i in range(start, stop):
        if i == 3:
            continue
        total += 0.5 * i
    for i in range(stop, start, -2):
        total -= i
    for value in v:
        if value > 5.0:
            break
        total += value
    k = 0
    while k < 4:
        k += 1
        total *= 1.0001
    return total


@jitted
def loop_variable_after_the_loop(n):  # type: ignore[no-untyped-def]
    """Python's loop variable keeps its last value after the loop (n - 1, not n)."""
    last = -1
    for i in range(n):
        last = i
    for j in range(n):
        j += 10  # assigning it does not change the iteration  # noqa: PLW2901
    return last + i + j


@jitted
def views(a, m):  # type: ignore[no-untyped-def]
    """Slices (views), rows of a matrix, .size, .shape, len, negative literal indices."""
    head = a[:2]
    tail = a[2:]
    middle = a[1 : a.size - 1]
    row = m[1]
    total = head[0] + tail[tail.size - 1] + middle[0] + a[-1] + m[0, 1]
    for j in range(m.shape[1]):
        total += row[j]
    row[0] = total  # a write through a view writes m
    return total + len(a) + m.shape[0]


@jitted
def swap_and_unpack(a, b):  # type: ignore[no-untyped-def]
    """Tuple packing and unpacking, with Python's evaluation of the whole right side first."""
    a, b = b, a + b
    c, (d, e) = a, (b, a - b)
    return a, b + c + d + e


@jitted
def minmax_pair(v):  # type: ignore[no-untyped-def]
    lo = v[0]
    hi = v[0]
    for x in v:
        lo = min(lo, x)
        hi = max(hi, x)
    return lo, hi


@jitted
def calls(v, out):  # type: ignore[no-untyped-def]
    """Calls of other kernels: a tuple returned, a view passed, an array written."""
    lo, hi = minmax_pair(v)
    spread = hi - lo
    first, second = swap_and_unpack(lo, hi)
    out[0] = spread
    out[1] = first
    return second + branches(spread)


@jitted
def constants(x, i):  # type: ignore[no-untyped-def]
    """Module constants, a module-level tuple indexed at run time, numpy and math functions."""
    value = TABLE[i] * SCALE + OFFSET
    value += np.exp(-x) + math.sqrt(abs(x)) + np.tanh(x) + np.arctan2(x, 2.0) + math.copysign(1.0, x)
    value += np.pi + np.sign(x) + math.floor(x) + np.floor(x)
    return value if np.isfinite(value) else np.nan


@jitted
def unsigned(a, b):  # type: ignore[no-untyped-def]
    """uint64 arithmetic wraps around, as numba's."""
    x = np.uint64(a) * np.uint64(b) + MASK
    y = (x >> np.uint64(7)) ^ (x & MASK)
    for _ in range(3):
        x, y = y * np.uint64(0x9E3779B9), x ^ y
    return float(x >> np.uint64(11)) + float(y & MASK)


def make_closure(gain):  # type: ignore[no-untyped-def]
    def scaled(x):  # type: ignore[no-untyped-def]
        return gain * x + branches(x)

    return jitted(scaled)


SCALED = make_closure(2.5)


@jitted
def apply(f, x, twice):  # type: ignore[no-untyped-def]
    """A function argument, bound when the C is generated (called directly)."""
    y = f(x)
    if twice:
        y = f(y)
    return y


@jitted
def defaults(x, scale=2.0, shift=1):  # type: ignore[no-untyped-def]
    return x * scale + shift


@jitted
def keywords(x):  # type: ignore[no-untyped-def]
    return defaults(x, shift=3) + defaults(scale=0.5, x=x)


@jitted
def tuple_argument(pair, x):  # type: ignore[no-untyped-def]
    """A tuple of an array, a number and a function as one argument (flattened in C)."""
    values, weight, f = pair
    return f(values[0] * weight + x)


@jitted
def tuple_loop(t):  # type: ignore[no-untyped-def]
    total = 0.0
    for time in (t, t + 0.5, t + 1.0):
        total += time * time
    return total


@jitted
def matrix_sum(m):  # type: ignore[no-untyped-def]
    total = 0.0
    for row in m:
        for value in row:
            total += value
    return total


RANDOM = np.random.default_rng(5)
EDGES = [0.0, -0.0, 0.3, -0.7, 1.5, -2.5, 12.0, 1e-310, math.inf, -math.inf, math.nan]


def check(kernel: object, arguments: list[object], samples: list[tuple[object, ...]], precision: object = DOUBLE) -> Compiled:
    compiled = Compiled(kernel, arguments, precision)  # type: ignore[arg-type]
    for sample in samples:
        copies_numba = [np.array(s) if isinstance(s, np.ndarray) else s for s in sample]
        copies_c = [np.array(s) if isinstance(s, np.ndarray) else s for s in sample]
        with np.errstate(all="ignore"):
            expected = kernel(*copies_numba)  # type: ignore[operator]
        got = compiled(*copies_c)
        assert same_bits(np.asarray(got, dtype=np.float64), np.asarray(expected, dtype=np.float64)), (
            sample,
            expected,
            got,
            compiled.source,
        )
        for a, b in zip(copies_numba, copies_c, strict=True):
            if isinstance(a, np.ndarray):
                assert same_bits(a, b), (sample, compiled.source)
    return compiled


def test_scalar_arithmetic_comparisons_and_conditionals() -> None:
    check(
        arithmetic,
        [scalar(), scalar(), scalar(Kind.INT)],
        [(a, b, n) for a in EDGES for b in (0.5, -3.0, 2.0) for n in (0, 5, -7)],
    )


def test_if_elif_else_and_early_returns() -> None:
    check(branches, [scalar()], [(x,) for x in EDGES])


@pytest.mark.parametrize("static", [True, False])
def test_loops_of_every_kind(static: bool) -> None:
    v = np.array([0.5, 1.5, 6.0, -1.0])
    check(
        loops, [array(4 if static else None), scalar(Kind.INT), scalar(Kind.INT)], [(v, s, e) for s in (0, 2) for e in (0, 5, 9)]
    )


def test_the_loop_variable_after_the_loop_is_pythons() -> None:
    compiled = check(loop_variable_after_the_loop, [scalar(Kind.INT)], [(n,) for n in (1, 2, 7)])
    assert "i_counter" in compiled.source


@pytest.mark.parametrize("static", [True, False])
def test_views_rows_sizes_and_negative_indices(static: bool) -> None:
    a, m = RANDOM.normal(size=5), RANDOM.normal(size=(3, 4))
    shapes = [array(5), array((3, 4))] if static else [array(None), array((None, None))]
    check(views, shapes, [(a, m)])


def test_tuples_packed_unpacked_and_returned() -> None:
    check(swap_and_unpack, [scalar(), scalar()], [(a, b) for a in EDGES for b in (1.0, -2.0)])


def test_calls_of_kernels_returning_tuples_and_writing_arrays() -> None:
    compiled = check(calls, [array(None), array(2)], [(RANDOM.normal(size=6), np.zeros(2)) for _ in range(5)])
    assert "static void t_minmax_pair(" in compiled.source and "&lo, &hi" in compiled.source


def test_constants_closures_and_math_functions() -> None:
    compiled = check(constants, [scalar(), scalar(Kind.INT)], [(x, i) for x in EDGES for i in (0, 2, -1)])
    assert "TABLE[3] = {1.0, -2.0, 3.5}" in compiled.source and "OFFSET = 2" in compiled.source
    check(SCALED, [scalar()], [(x,) for x in EDGES])


def test_unsigned_integers_wrap_as_numbas() -> None:
    check(unsigned, [scalar(Kind.INT), scalar(Kind.INT)], [(a, b) for a in (0, 3, 2**40 + 7, -5) for b in (1, 2**33, -(2**62))])


def test_function_arguments_are_bound_at_generation() -> None:
    compiled = check(
        apply, [function(SCALED), scalar(), scalar(Kind.BOOL)], [(SCALED, x, t) for x in EDGES[:6] for t in (True, False)]
    )
    assert "t_scaled(x)" in compiled.source and "(*" not in compiled.source  # a direct call, no pointer


def test_defaults_keywords_and_tuple_arguments() -> None:
    check(keywords, [scalar()], [(x,) for x in EDGES])
    values = np.array([2.0, 3.0])
    check(
        tuple_argument,
        [group(array(2), scalar(), function(branches)), scalar()],
        [((values, w, branches), x) for w in (0.5, -4.0) for x in (0.1, 3.0)],
    )


def test_loops_over_tuples_and_matrix_rows() -> None:
    check(tuple_loop, [scalar()], [(t,) for t in EDGES])
    check(matrix_sum, [array((None, None))], [(RANDOM.normal(size=(3, 2)),)])


def test_single_precision_compiles_without_double_promotion() -> None:
    for kernel, arguments in (
        (arithmetic, [scalar(), scalar(), scalar(Kind.INT)]),
        (constants, [scalar(), scalar(Kind.INT)]),
        (views, [array(5), array((3, 4))]),
    ):
        source = Compiled(kernel, arguments, SINGLE).source  # compiled with -Wdouble-promotion -Werror
        assert "float" in source and "exp(" not in source.replace("expf(", "")


def test_the_c_is_readable() -> None:
    source = Compiled(constants, [scalar(), scalar(Kind.INT)]).source
    assert "/* constants: Module constants, a module-level tuple indexed at run time, numpy and math functions." in source
    assert re.search(r"test_transpile\.py:\d+", source)  # where the kernel is
    import fotsm
    from fotsm.controllers.paper.model_free import model_free_law

    parts = fotsm.paper_case(2).controller.law_parts()
    law = Compiled(model_free_law, [scalar(), array(2), array(parts.params.size), array(9), array(8), array(1), array(3)]).source
    assert "params[P_GAIN]" in law and "/* Eq. (28) */" in law and "state[S_INTEGRAL]" in law
    assert "static ptrdiff_t t_root(" in law and "t_adaptive_fotsm_update(" in law


# --- refusals -----------------------------------------------------------------------------


@jitted
def allocates(n):  # type: ignore[no-untyped-def]
    buffer = np.empty(n)
    return buffer[0]


@jitted
def array_expression(a, b):  # type: ignore[no-untyped-def]
    c = a * b
    return c[0]


@jitted
def strided(a):  # type: ignore[no-untyped-def]
    return a[::2][0]


@jitted
def fancy(a, idx):  # type: ignore[no-untyped-def]
    return a[idx][0]


@jitted
def slice_assignment(a, b):  # type: ignore[no-untyped-def]
    a[:] = b[0]
    return 0.0


@jitted
def recursive(n):  # type: ignore[no-untyped-def]
    if n <= 0:
        return 0.0
    return recursive(n - 1) + 1.0


def plain(x):  # type: ignore[no-untyped-def]
    return x + 1.0


@jitted
def calls_python(x):  # type: ignore[no-untyped-def]
    return plain(x)


def tries(x):  # type: ignore[no-untyped-def]
    try:
        return 1.0 / x
    except ZeroDivisionError:
        return 0.0


def prints(x):  # type: ignore[no-untyped-def]
    print(x)
    return x


def generator(v):  # type: ignore[no-untyped-def]
    values = (value for value in v)
    return values


def lambda_inside(x):  # type: ignore[no-untyped-def]
    f = lambda y: y + 1.0  # noqa: E731
    return f(x)


def optional(x):  # type: ignore[no-untyped-def]
    if x > 0.0:
        return x


REFUSALS = [
    (allocates, [scalar(Kind.INT)], "numpy.empty", "allocates"),
    (array_expression, [array(3), array(3)], "a 1-D array where a number is needed", "array expressions allocate"),
    (strided, [array(4)], "a slice with a step", "unit steps"),
    (fancy, [array(4), array(2)], "fancy indexing", "allocates"),
    (slice_assignment, [array(3), array(3)], "slice assignment", "element loop"),
    (recursive, [scalar(Kind.INT)], "a recursive call of recursive", "do not recurse"),
    (calls_python, [scalar()], "calling the Python function plain", "not compiled by numba"),
    (jitted(tries), [scalar()], "try", "cannot catch"),
    (jitted(prints), [scalar()], "print", "no output"),
    (jitted(generator), [array(3)], "a generator expression", "generators"),
    (jitted(lambda_inside), [scalar()], "a lambda", "module-level kernel"),
    (jitted(optional), [scalar()], "can reach its end without returning", "optional"),
]


@pytest.mark.parametrize(("kernel", "arguments", "construct", "why"), REFUSALS, ids=[r[0].py_func.__name__ for r in REFUSALS])  # type: ignore[attr-defined]
def test_what_is_outside_the_subset_is_refused_in_one_line(
    kernel: object, arguments: list[object], construct: str, why: str
) -> None:
    program = Program(DOUBLE, "t")
    program.root(kernel, arguments)  # type: ignore[arg-type]
    with pytest.raises(TranspileError) as refused:
        program.build()
    message = str(refused.value)
    name = kernel.py_func.__name__  # type: ignore[attr-defined]
    assert (
        "\n" not in message and f"cannot transpile tests.test_transpile.{name}" in message
    ) or f"test_transpile.{name}" in message, message
    assert re.search(r"test_transpile\.py:\d+", message), message
    assert construct in message and why in message, message


def test_a_lambda_given_as_a_function_is_refused_with_its_place() -> None:
    program = Program(DOUBLE, "t")
    program.root(apply, [function(jitted(lambda x: x + 1.0)), scalar(), scalar(Kind.BOOL)])
    with pytest.raises(TranspileError, match=r"the lambda at test_transpile\.py:\d+: .*write it as a def"):
        program.build()
