"""C source of checked expressions (`fotsm.systems.expressions`), printed from the syntax tree.

The tree is the one the whitelist checker accepted; it is walked node by node exactly as the
Python emitter walks it (`Expression.python_source`), so the C evaluates the same operations in
the same order as the numba function fotsm compiles: every binary operation parenthesised, a
constant integer power multiplied out by the square-and-multiply loop that numba uses
(`${p}_ipow`), any other power by `pow`, `sign`, `min` and `max` with numba's semantics, `sig`
the sign-preserving power of Eq. (2). The text of the expression is never used.
"""

from __future__ import annotations

import ast
from collections.abc import Sequence
from dataclasses import dataclass, field

from fotsm.transpile.precision import Precision
from fotsm.systems.expressions import CONSTANTS, OPERATORS, UNARY, Expression

#: Functions of the expression language that are <math.h> functions of the same name.
MATH = {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp", "log", "log10", "sqrt"}
#: Functions of the expression language that are helpers of the emitted file (see `helpers`).
HELPERS = {"sign": "sign", "min": "min", "max": "max", "sig": "sig"}
#: The largest integer exponent multiplied out (as the Python emitter does).
INTEGER_POWERS = 2**31
#: Constant float exponents that LLVM folds in numba's code without fast-math (x^0.5 is
#: `sqrt_power`); every other float power calls pow, as numba's does.
FOLDED_POWERS = {0.0: "{one}", 1.0: "{base}", 2.0: "({base} * {base})", -1.0: "({one} / {base})"}


@dataclass
class CExpression:
    """An expression printed as C over `t` and `x` (0-based), the helpers it calls and which
    of t and x it reads."""

    text: str
    helpers: set[str] = field(default_factory=set)
    reads: set[str] = field(default_factory=set)


def c_expression(expression: Expression, parameter_values: Sequence[float], precision: Precision, prefix: str) -> CExpression:
    """C source of `expression` with its parameters fixed at `parameter_values`."""
    printer = _Printer(expression.parameters, [float(v) for v in parameter_values], precision, prefix)
    return CExpression(printer.emit(expression.tree), printer.helpers, printer.reads)


class _Printer:
    def __init__(self, parameters: tuple[str, ...], values: list[float], precision: Precision, prefix: str) -> None:
        self.parameters = parameters
        self.values = values
        self.precision = precision
        self.prefix = prefix
        self.helpers: set[str] = set()
        self.reads: set[str] = set()

    def emit(self, node: ast.AST) -> str:
        if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
            return self.precision.literal(float(node.value))
        if isinstance(node, ast.Name):
            return self._name(node.id)
        if isinstance(node, ast.BinOp):
            operator = OPERATORS[type(node.op)]
            if operator == "**":
                return self._power(node.left, node.right)
            return f"({self.emit(node.left)} {operator} {self.emit(node.right)})"
        if isinstance(node, ast.UnaryOp):
            return f"({UNARY[type(node.op)]}{self.emit(node.operand)})"
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            name = node.func.id
            arguments = ", ".join(self.emit(a) for a in node.args)
            if name == "abs":
                return f"{self.precision.function('fabs')}({arguments})"
            if name in MATH:
                return f"{self.precision.function(name)}({arguments})"
            self.helpers.add(HELPERS[name])
            return f"{self.prefix}_{HELPERS[name]}({arguments})"
        raise AssertionError(f"unchecked node {type(node).__name__}")

    def _power(self, base: ast.AST, exponent: ast.AST) -> str:
        if isinstance(exponent, ast.Constant) and isinstance(exponent.value, int) and 0 <= exponent.value < INTEGER_POWERS:
            self.helpers.add("ipow")
            return f"{self.prefix}_ipow({self.emit(base)}, {exponent.value}u)"
        constant = _constant_value(exponent)
        if constant == 0.5:
            self.helpers.add("sqrt_power")
            return f"{self.prefix}_sqrt_power({self.emit(base)})"
        if constant in FOLDED_POWERS:
            return FOLDED_POWERS[constant].format(base=self.emit(base), one=self.precision.literal(1.0))
        return f"{self.precision.function('pow')}({self.emit(base)}, {self.emit(exponent)})"

    def _name(self, name: str) -> str:
        if name == "t":
            self.reads.add("t")
            return "t"
        if name in CONSTANTS:
            return self.precision.literal(CONSTANTS[name])
        if name in self.parameters:
            return self.precision.literal(self.values[self.parameters.index(name)])
        self.reads.add("x")
        return f"x[{int(name[1:]) - 1}]"


def _constant_value(node: ast.AST) -> float | None:
    """The value of a numeric constant, or of a negated one; None for anything else."""
    if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
        return float(node.value)
    if isinstance(node, ast.UnaryOp) and isinstance(node.operand, ast.Constant) and isinstance(node.operand.value, int | float):
        value = float(node.operand.value)
        return -value if isinstance(node.op, ast.USub) else value
    return None
