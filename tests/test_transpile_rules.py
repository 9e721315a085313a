"""The rule table of `fotsm.transpile.semantics`, rule by rule: each rule's probe, compiled by
numba (with the kernels' options) and transpiled to C (host compiler, -ffp-contract=off), gives
the same bits on edge inputs: NaN of both signs, +-0, +-inf, subnormals, the largest and
smallest numbers, integers at the edges of their types, and random values."""

from __future__ import annotations

import hashlib
import importlib.util
import itertools
import math
import re
from pathlib import Path

import numpy as np
import pytest
from numba import njit

from fotsm.kernels.jit import KERNEL_OPTIONS
from fotsm.transpile import scalar
from fotsm.transpile.kinds import Kind
from fotsm.transpile.semantics import MATH_FUNCTIONS, RULES, Rule
from transpiled import FOLDER, Compiled

pytest.importorskip("cffi")

RANDOM = np.random.default_rng(19)
REALS = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    -0.5,
    2.0,
    -2.0,
    3.0,
    7.5,
    -7.5,
    0.1,
    1e16,
    -1e16,
    1e-300,
    5e-324,
    -5e-324,
    2.2250738585072014e-308,
    1.7976931348623157e308,
    -1.7976931348623157e308,
    math.inf,
    -math.inf,
    math.nan,
    -math.nan,
    *RANDOM.normal(0.0, 10.0, 24),
    *(RANDOM.normal(0.0, 1.0, 8) * 10.0 ** RANDOM.integers(-300, 300, 8)),
]
INTS = [
    0,
    1,
    -1,
    2,
    -2,
    3,
    -3,
    7,
    -7,
    63,
    64,
    -64,
    65537,
    2**31,
    -(2**31),
    2**62,
    2**63 - 1,
    -(2**63),
    *RANDOM.integers(-1000, 1000, 12),
]
UINTS = [0, 1, 2, 3, 7, 2**31, 2**32 - 1, 2**32, 2**63, 2**64 - 1, *RANDOM.integers(0, 2**63, 10, dtype=np.uint64)]
INPUTS = {Kind.REAL: REALS, Kind.INT: INTS, Kind.UINT64: UINTS}
#: Inputs outside a rule's domain, where numba's result is LLVM's poison or a Python exception
#: (the docs of the rule say so): left out of the comparison.
DOMAINS = {
    "int_of_float": lambda a: math.isfinite(a) and abs(a) < 2**62,
    "floor_ceil": lambda a: math.isfinite(a) and abs(a) < 2**62,
    "power_int_exponent": lambda a, n: abs(int(n)) <= 2**20 and not (n < 0 and underflows(a, -int(n))),
    "power_int": lambda m, n: abs(int(n)) <= 65536,
    "wrap_index": lambda i: -4 <= i < 4,
}


def underflows(a: float, n: int) -> bool:
    """Whether |a|**n is 0 in float64: then numba raises ZeroDivisionError for a**-n (its 1/r)."""
    with np.errstate(all="ignore"):
        return bool(np.float64(abs(a)) ** np.float64(min(n, 2000)) == 0.0)


def probe_module(functions: dict[str, tuple[str, str]]) -> object:
    """A module (a file: the transpiler reads sources) of functions `name(params): return body`."""
    text = "import math\n\nimport numpy as np\n\nfrom fotsm.kernels.power import sig_power\n\nTUPLE = (1.5, -2.5, 4.0, 8.0)\n"
    for name, (params, body) in functions.items():
        text += f"\n\ndef {name}({params}):\n    return {body}\n"
    digest = hashlib.sha256(text.encode()).hexdigest()[:12]
    path = FOLDER / f"probes_{digest}.py"
    path.write_text(text)
    spec = importlib.util.spec_from_file_location(f"probes_{digest}", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


PROBES = probe_module({f"probe_{name}": ("a, b" if len(rule.operands) == 2 else "a", rule.probe) for name, rule in RULES.items()})
OPTIONS = {**KERNEL_OPTIONS, "cache": False}


def probe(rule: Rule) -> object:
    """The rule's probe as a function of a (and b), compiled by numba."""
    return njit(**OPTIONS)(getattr(PROBES, f"probe_{rule.name}"))


def numba_value(kind: Kind, value: object) -> object:
    return np.uint64(value) if kind == Kind.UINT64 else (int(value) if kind == Kind.INT else float(value))  # type: ignore[call-overload]


def outcome(value: object, nan_bits: bool = True) -> object:
    """A result as comparable bits: floats by their pattern (a NaN as NaN only, unless its bits
    are the rule's business), integers and bools as integers."""
    if isinstance(value, tuple):
        return tuple(outcome(item, nan_bits) for item in value)
    if isinstance(value, float | np.floating):
        if math.isnan(value) and not nan_bits:
            return ("float", "nan")
        return ("float", np.float64(value).view(np.uint64).item())
    return ("int", int(value))  # type: ignore[call-overload]


def cases(rule: Rule) -> list[tuple[object, ...]]:
    inputs = [INPUTS[kind] for kind in rule.operands]
    pairs = list(itertools.product(*inputs))
    if len(rule.operands) == 2 and len(pairs) > 1500:
        pairs = pairs[::3]
    domain = DOMAINS.get(rule.name)
    return [p for p in pairs if domain is None or domain(*p)]


@pytest.mark.parametrize("name", list(RULES))
def test_each_rule_is_numba_bit_for_bit(name: str) -> None:
    rule = RULES[name]
    kernel = probe(rule)
    compiled = Compiled(kernel, [scalar(kind) for kind in rule.operands])
    checked = 0
    for values in cases(rule):
        args = [numba_value(kind, v) for kind, v in zip(rule.operands, values, strict=True)]
        with np.errstate(all="ignore"):
            expected = outcome(kernel(*args), rule.nan_bits)
        got = outcome(compiled(*args), rule.nan_bits)
        assert got == expected, f"{name}{tuple(values)}: numba {expected}, C {got}\n{compiled.source}"
        checked += 1
    assert checked >= 5


@pytest.mark.parametrize("function", sorted({(f.c, f.arity) for f in MATH_FUNCTIONS.values()}))
def test_each_libm_function_is_numba_bit_for_bit(function: tuple[str, int]) -> None:
    c_name, arity = function
    numpy_name = {"asin": "arcsin", "acos": "arccos", "atan": "arctan", "atan2": "arctan2"}.get(c_name, c_name)
    names = "a, b" if arity == 2 else "a"
    kernel = njit(**OPTIONS)(getattr(probe_module({f"probe_{c_name}": (names, f"np.{numpy_name}({names})")}), f"probe_{c_name}"))
    compiled = Compiled(kernel, [scalar(Kind.REAL)] * arity)
    values = REALS if arity == 1 else [(a, b) for a, b in itertools.product(REALS[:30], REALS[:30])]
    for value in values:
        args = value if arity == 2 else (value,)
        with np.errstate(all="ignore"):
            expected = outcome(kernel(*args), False)
        assert outcome(compiled(*args), False) == expected, f"{c_name}{args}"


def test_a_folded_constant_reaches_a_callee_only_where_llvm_would_fold() -> None:
    compiled = Compiled(probe(RULES["constant_through_a_call"]), [scalar()])
    assert "sqrt" in compiled.source and "pow(" in compiled.source  # 0.5 folded, 0.7 not
    assert compiled.source.count("static double t_sig_power") == 3  # a = 0.5, 2.0 and 0.7 each


def test_the_docs_list_every_rule() -> None:
    page = (Path(__file__).resolve().parents[1] / "docs" / "c-export.md").read_text()
    listed = set(re.findall(r"^\| `([a-z_]+)` \|", page, flags=re.MULTILINE))
    assert listed == set(RULES), (
        f"docs/c-export.md's rule table lacks {sorted(set(RULES) - listed)}, has extra {sorted(listed - set(RULES))}"
    )
