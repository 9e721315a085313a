"""Expressions of t and the state given as text (experiment files), checked against a whitelist.

An expression is parsed by Python's `ast` and then checked node by node: it may use numbers,
the states x1..xn, the time t, the constants pi and e, the parameters it is given, the
operators + - * / ** (and unary + -), parentheses, and calls of the functions in `FUNCTIONS`
with positional arguments. Anything else (other names, attributes, subscripts, calls of other
names, lambdas, comprehensions, strings, comparisons, keywords, ...) is refused with an error
that names the field, shows the expression and says what is allowed there. It is never
evaluated: `python_source` writes new source, token by token from these tables, which
`fotsm.systems.generated` compiles with numba.
"""

from __future__ import annotations

import ast
import keyword
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NoReturn

from fotsm.errors import ConfigurationError

MAX_LENGTH = 2000
MAX_DEPTH = 40
MAX_NODES = 1000

#: name: (number of arguments, the function in the generated module); numpy's, or fotsm's sig.
FUNCTIONS: dict[str, tuple[int, str]] = {
    "sin": (1, "np.sin"),
    "cos": (1, "np.cos"),
    "tan": (1, "np.tan"),
    "asin": (1, "np.arcsin"),
    "acos": (1, "np.arccos"),
    "atan": (1, "np.arctan"),
    "atan2": (2, "np.arctan2"),
    "sinh": (1, "np.sinh"),
    "cosh": (1, "np.cosh"),
    "tanh": (1, "np.tanh"),
    "exp": (1, "np.exp"),
    "log": (1, "np.log"),
    "log10": (1, "np.log10"),
    "sqrt": (1, "np.sqrt"),
    "abs": (1, "np.abs"),
    "sign": (1, "np.sign"),
    "min": (2, "min"),
    "max": (2, "max"),
    "sig": (2, "sig_power"),  # sig^a(v) = |v|^a sgn(v), the paper's notation
}
CONSTANTS: dict[str, float] = {"pi": math.pi, "e": math.e}
OPERATORS: dict[type, str] = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
UNARY: dict[type, str] = {ast.UAdd: "+", ast.USub: "-"}
#: Python's keywords and builtins a parameter must not shadow, beside the names above.
RESERVED = {"t", "x", "np", "params", "sig_power"} | set(FUNCTIONS) | set(CONSTANTS)
#: Raises the ConfigurationError of one expression, with the reason it is refused.
Refuse = Callable[[str], NoReturn]

_REFUSED: dict[type, str] = {
    ast.Attribute: "attributes (.name)",
    ast.Subscript: "subscripts ([...])",
    ast.Lambda: "lambdas",
    ast.ListComp: "comprehensions",
    ast.SetComp: "comprehensions",
    ast.DictComp: "comprehensions",
    ast.GeneratorExp: "comprehensions",
    ast.Compare: "comparisons",
    ast.BoolOp: "boolean operators (and, or)",
    ast.IfExp: "conditional expressions",
    ast.NamedExpr: "assignments (:=)",
    ast.Starred: "starred arguments",
    ast.List: "lists",
    ast.Tuple: "tuples",
    ast.Dict: "dicts",
    ast.Set: "sets",
    ast.JoinedStr: "strings",
    ast.Await: "await expressions",
    ast.Yield: "yield expressions",
    ast.YieldFrom: "yield expressions",
}


@dataclass(frozen=True)
class Expression:
    """A checked expression: the field it came from, its canonical text and its checked tree."""

    field: str
    text: str
    tree: ast.expr
    states: int
    parameters: tuple[str, ...]

    def python_source(self, parameter_values: Sequence[float] | None = None) -> str:
        """Python source of the expression over `t`, `x` (0-based) and `params`, or with the
        parameters replaced by `parameter_values` (a model frozen at its nominal values)."""
        return _Emitter(self.parameters, parameter_values).emit(self.tree)

    def uses(self, name: str) -> bool:
        """Whether the expression reads the state, time or parameter `name`."""
        return any(isinstance(node, ast.Name) and node.id == name for node in ast.walk(self.tree))


def _finite_number(field: str, number: int | float) -> float:
    """`number` as a finite float, or a `ConfigurationError` naming it."""
    try:
        value = float(number)
    except OverflowError:
        digits = len(str(abs(int(number))))
        raise ConfigurationError(
            f"{field} is an integer of {digits} digits, too large for a 64-bit float (at most about 1.8e308)"
        ) from None
    if not math.isfinite(value):
        raise ConfigurationError(f"{field} must be finite; got {value}")
    return value


def parse_expression(field: str, source: object, n_states: int, parameters: Sequence[str] = ()) -> Expression:
    """Check `source` (text, or a number) as an expression of t, x1..x_{n_states} and
    `parameters`; a `ConfigurationError` pointing at the expression otherwise."""
    if isinstance(source, bool) or not isinstance(source, str | int | float):
        raise ConfigurationError(f"{field} must be an expression (text) or a number; got {source!r}")
    text = source if isinstance(source, str) else repr(_finite_number(field, source))
    refuse = _refuser(field, text)
    if len(text) > MAX_LENGTH:
        refuse(f"it is {len(text)} characters long; at most {MAX_LENGTH} are allowed")
    if not text.strip():
        refuse("it is empty")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as error:
        refuse(f"it is not a valid expression ({error.msg})")
    except (RecursionError, MemoryError, ValueError):
        refuse(f"it is nested too deeply (at most {MAX_DEPTH} levels)")
    count = sum(1 for _ in ast.walk(tree))
    if count > MAX_NODES:
        refuse(f"it has {count} syntax nodes; at most {MAX_NODES} are allowed")
    names = _Names(n_states, tuple(parameters))
    _check(tree.body, 0, names, refuse)
    return Expression(field, ast.unparse(tree.body), tree.body, n_states, tuple(parameters))


def check_parameter_name(field: str, name: str, n_states: int) -> str:
    """`name` if it can name a parameter in expressions: an identifier that is not a state,
    t, a function, a constant, a Python keyword or a dunder name."""

    if (
        not name.isidentifier()
        or keyword.iskeyword(name)
        or name.startswith("_")
        or name in RESERVED
        or _state_index(name, n_states) is not None
    ):
        raise ConfigurationError(
            f"{field}: {name!r} cannot name a parameter; use an identifier (letters, digits, _, not first) "
            f"that is not a state (x1..x{n_states}), t, a function or constant ({', '.join(sorted(RESERVED - {'x', 'np', 'params', 'sig_power'}))})"
        )
    return name


@dataclass(frozen=True)
class _Names:
    n_states: int
    parameters: tuple[str, ...]

    def allowed(self) -> str:
        states = ", ".join(f"x{i}" for i in range(1, self.n_states + 1)) if self.n_states <= 3 else f"x1..x{self.n_states}"
        extra = f", the parameters {', '.join(self.parameters)}" if self.parameters else ""
        return f"{states}, t, pi, e{extra}"


def _refuser(field: str, text: str) -> Refuse:
    shown = text if len(text) <= 80 else text[:77] + "..."

    def refuse(reason: str) -> NoReturn:
        raise ConfigurationError(f"{field} = {shown!r} is not allowed: {reason}")

    return refuse


def _state_index(name: str, n_states: int) -> int | None:
    """0-based index of a state name x1..xn (None for other names)."""
    if len(name) > 1 and name[0] == "x" and name[1:].isdigit() and name[1] != "0":
        index = int(name[1:]) - 1
        return index if index < n_states else None
    return None


def _check(node: ast.AST, depth: int, names: _Names, refuse: Refuse) -> None:
    """Refuse any node outside the whitelist; recursion bounded by MAX_DEPTH."""
    where = f" (column {getattr(node, 'col_offset', 0) + 1})"
    if depth > MAX_DEPTH:
        refuse(f"it is nested too deeply (at most {MAX_DEPTH} levels)")
    if isinstance(node, ast.Constant):
        value = node.value
        if isinstance(value, str | bytes):
            refuse(f"strings are not allowed, only numbers{where}")
        if isinstance(value, bool) or not isinstance(value, int | float):
            refuse(f"{value!r} is not a number{where}")
        try:
            number = float(value)
        except OverflowError:
            number = math.inf
        if not math.isfinite(number):
            refuse(f"the number {str(value)[:20]} is not finite{where}")
    elif isinstance(node, ast.Name):
        if node.id.startswith("__"):
            refuse(f"dunder names such as {node.id!r} are not allowed{where}")
        if node.id in FUNCTIONS:
            refuse(f"the function {node.id!r} must be called, as {node.id}(...){where}")
        if (
            node.id not in CONSTANTS
            and node.id != "t"
            and node.id not in names.parameters
            and _state_index(node.id, names.n_states) is None
        ):
            refuse(f"unknown name {node.id!r}{where}; allowed: {names.allowed()}")
    elif isinstance(node, ast.BinOp):
        if type(node.op) not in OPERATORS:
            refuse(f"the operator {type(node.op).__name__} is not allowed, only + - * / **{where}")
        _check(node.left, depth + 1, names, refuse)
        _check(node.right, depth + 1, names, refuse)
    elif isinstance(node, ast.UnaryOp):
        if type(node.op) not in UNARY:
            refuse(f"the operator {type(node.op).__name__} is not allowed, only unary + and -{where}")
        _check(node.operand, depth + 1, names, refuse)
    elif isinstance(node, ast.Call):
        _check_call(node, depth, names, refuse, where)
    else:
        refuse(f"{_REFUSED.get(type(node), type(node).__name__ + ' nodes')} are not allowed{where}")


def _check_call(node: ast.Call, depth: int, names: _Names, refuse: Refuse, where: str) -> None:
    allowed = ", ".join(sorted(FUNCTIONS))
    if not isinstance(node.func, ast.Name):
        refuse(f"only the named functions may be called, not {ast.unparse(node.func)[:40]!r}{where}; functions: {allowed}")
    name = node.func.id
    if name not in FUNCTIONS:
        refuse(f"{name!r} is not a known function{where}; functions: {allowed}")
    if node.keywords:
        refuse(f"keyword arguments are not allowed{where}")
    arity = FUNCTIONS[name][0]
    if len(node.args) != arity:
        refuse(f"{name} takes {arity} argument{'s' if arity > 1 else ''}, got {len(node.args)}{where}")
    for argument in node.args:
        _check(argument, depth + 1, names, refuse)


class _Emitter:
    """Source text from a checked tree: every token comes from the tables of this module."""

    def __init__(self, parameters: tuple[str, ...], values: Sequence[float] | None) -> None:
        self.parameters = parameters
        self.values = None if values is None else [float(v) for v in values]

    def emit(self, node: ast.AST, exponent: bool = False) -> str:
        if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
            value = node.value
            if exponent and isinstance(value, int) and 0 <= value < 2**31:
                return str(value)  # x**3 multiplies, as numba does for an integer power
            return repr(float(value))
        if isinstance(node, ast.Name):
            return self._name(node.id)
        if isinstance(node, ast.BinOp):
            operator = OPERATORS[type(node.op)]
            right = self.emit(node.right, exponent=operator == "**")
            return f"({self.emit(node.left)} {operator} {right})"
        if isinstance(node, ast.UnaryOp):
            return f"({UNARY[type(node.op)]}{self.emit(node.operand)})"
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            target = FUNCTIONS[node.func.id][1]
            return f"{target}({', '.join(self.emit(a) for a in node.args)})"
        raise AssertionError(f"unchecked node {type(node).__name__}")

    def _name(self, name: str) -> str:
        if name == "t":
            return "t"
        if name in CONSTANTS:
            return repr(CONSTANTS[name])
        if name in self.parameters:
            index = self.parameters.index(name)
            return f"params[{index}]" if self.values is None else repr(self.values[index])
        return f"x[{int(name[1:]) - 1}]"
