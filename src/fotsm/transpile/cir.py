"""The C that the transpiler writes, as a small tree: expressions, statements, and their printer.

The translator (`fotsm.transpile.translate`) builds these nodes from a kernel's Python syntax
tree; `Printer` writes them as C99 text, parenthesised by C's precedence (and always around
the operands of bitwise, shift, comparison and logical operators, and on the right of an
operator of the same precedence: floating-point arithmetic is not associative, so the tree's
grouping is the order of operations). Names that the printer cannot know while the tree is
built - a transpiled function's final C name, whether a pointer's target is `const`, the C type
of the floating type - are resolved through a `Names` object at printing time.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Protocol

from fotsm.transpile.kinds import Kind

#: C99's keywords.
C_KEYWORDS = frozenset(
    [
        "auto",
        "break",
        "case",
        "char",
        "const",
        "continue",
        "default",
        "do",
        "double",
        "else",
        "enum",
        "extern",
        "float",
        "for",
        "goto",
        "if",
        "inline",
        "int",
        "long",
        "register",
        "restrict",
        "return",
        "short",
        "signed",
        "sizeof",
        "static",
        "struct",
        "switch",
        "typedef",
        "union",
        "unsigned",
        "void",
        "volatile",
        "while",
    ]
)
#: The names of <math.h>, <stdint.h> and <stddef.h> that generated names must not take.
LIBRARY_NAMES = frozenset(
    [
        "_Bool",
        "_Complex",
        "_Imaginary",
        "acos",
        "acosh",
        "asin",
        "asinh",
        "atan",
        "atan2",
        "atanh",
        "cbrt",
        "ceil",
        "copysign",
        "cos",
        "cosh",
        "erf",
        "erfc",
        "exp",
        "exp2",
        "expm1",
        "fabs",
        "fdim",
        "floor",
        "fma",
        "fmax",
        "fmin",
        "fmod",
        "frexp",
        "hypot",
        "ilogb",
        "ldexp",
        "lgamma",
        "llrint",
        "llround",
        "log",
        "log10",
        "log1p",
        "log2",
        "logb",
        "lrint",
        "lround",
        "modf",
        "nan",
        "nearbyint",
        "nextafter",
        "nexttoward",
        "pow",
        "remainder",
        "remquo",
        "rint",
        "round",
        "scalbln",
        "scalbn",
        "sin",
        "sinh",
        "sqrt",
        "tan",
        "tanh",
        "tgamma",
        "trunc",
        "j0",
        "j1",
        "jn",
        "y0",
        "y1",
        "yn",
        "gamma",
        "isfinite",
        "isnan",
        "isinf",
        "isnormal",
        "signbit",
        "fpclassify",
        "isgreater",
        "isless",
        "NAN",
        "INFINITY",
        "HUGE_VAL",
        "HUGE_VALF",
        "FP_NAN",
        "FP_INFINITE",
        "FP_ZERO",
        "FP_NORMAL",
        "FP_SUBNORMAL",
        "M_PI",
        "M_E",
        "NULL",
        "ptrdiff_t",
        "size_t",
        "offsetof",
        "int8_t",
        "int16_t",
        "int32_t",
        "int64_t",
        "uint8_t",
        "uint16_t",
        "uint32_t",
        "uint64_t",
        "intptr_t",
        "uintptr_t",
        "wchar_t",
        "errno",
        "math",
        "INT64_MIN",
        "INT64_MAX",
        "UINT64_MAX",
        "PTRDIFF_MIN",
        "PTRDIFF_MAX",
    ]
)


class PointerNode:
    """One pointer of the C (a parameter, a local view, an out-parameter's target): writable
    when something is written through it, or through a pointer that takes its value; its C
    type is `const` otherwise. `implies` are the pointers that must be writable if this is."""

    __slots__ = ("implies", "label", "writable")

    def __init__(self, label: str) -> None:
        self.label = label
        self.writable = False
        self.implies: list[PointerNode] = []


@dataclass(frozen=True)
class Scalar:
    """A scalar C type."""

    kind: Kind


@dataclass(frozen=True)
class Pointer:
    """`T *` (or `const T *`): an array of scalars of `kind`, const unless its node is writable."""

    kind: Kind
    node: PointerNode


@dataclass(frozen=True)
class OutScalar:
    """`T *`: where a function writes a scalar it returns."""

    kind: Kind


@dataclass(frozen=True)
class OutPointer:
    """`T **` (or `const T **`): where a function writes a view it returns."""

    pointer: Pointer


CType = Scalar | Pointer | OutScalar | OutPointer


class Expr:
    """A C expression."""

    def children(self) -> tuple[Expr, ...]:
        return ()


@dataclass(frozen=True)
class Lit(Expr):
    """A literal, already written as C (`2`, `0.5`, `UINT64_C(0xFFFFFFFF)`)."""

    text: str


@dataclass(frozen=True)
class Var(Expr):
    """A local variable or a parameter."""

    name: str


@dataclass(frozen=True)
class Const(Expr):
    """A named constant of the translation unit (a module-level number or tuple of the kernels)."""

    name: str


@dataclass(frozen=True)
class Helper(Expr):
    """A call of a rule's helper function (`fotsm.transpile.semantics.RULES`) for `kind`."""

    rule: str
    kind: Kind | None
    args: tuple[Expr, ...]

    def children(self) -> tuple[Expr, ...]:
        return self.args


@dataclass(frozen=True)
class Libm(Expr):
    """A <math.h> function of the floating type (`exp`, `expf` in single precision)."""

    name: str
    args: tuple[Expr, ...]

    def children(self) -> tuple[Expr, ...]:
        return self.args


@dataclass(frozen=True)
class Macro(Expr):
    """A <math.h> or <stdint.h> macro called with arguments (`isfinite(v)`), no suffix."""

    name: str
    args: tuple[Expr, ...]

    def children(self) -> tuple[Expr, ...]:
        return self.args


@dataclass(frozen=True, eq=False)
class Call(Expr):
    """A call of a transpiled function (`function` is its specialisation; the name is given
    when the program is printed)."""

    function: object
    args: tuple[Expr, ...]

    def children(self) -> tuple[Expr, ...]:
        return self.args


@dataclass(frozen=True)
class Bin(Expr):
    op: str
    left: Expr
    right: Expr

    def children(self) -> tuple[Expr, ...]:
        return (self.left, self.right)


@dataclass(frozen=True)
class Un(Expr):
    op: str
    operand: Expr

    def children(self) -> tuple[Expr, ...]:
        return (self.operand,)


@dataclass(frozen=True)
class Cast(Expr):
    kind: Kind
    operand: Expr

    def children(self) -> tuple[Expr, ...]:
        return (self.operand,)


@dataclass(frozen=True)
class Cond(Expr):
    test: Expr
    then: Expr
    other: Expr

    def children(self) -> tuple[Expr, ...]:
        return (self.test, self.then, self.other)


@dataclass(frozen=True)
class Index(Expr):
    base: Expr
    index: Expr

    def children(self) -> tuple[Expr, ...]:
        return (self.base, self.index)


@dataclass(frozen=True)
class AddressOf(Expr):
    operand: Expr

    def children(self) -> tuple[Expr, ...]:
        return (self.operand,)


@dataclass(frozen=True)
class Deref(Expr):
    operand: Expr

    def children(self) -> tuple[Expr, ...]:
        return (self.operand,)


class Stmt:
    """A C statement; `comment` is written after it (the source line's comment)."""

    comment: str = ""

    def blocks(self) -> tuple[list[Stmt], ...]:
        return ()

    def exprs(self) -> tuple[Expr, ...]:
        return ()


@dataclass(eq=False)
class Decl(Stmt):
    name: str
    ctype: CType
    init: Expr | None = None
    comment: str = ""
    const: bool = False

    def exprs(self) -> tuple[Expr, ...]:
        return () if self.init is None else (self.init,)


@dataclass(eq=False)
class ArrayDecl(Stmt):
    """`T name[n] = {items};`: a local array (the items of a tuple a loop runs over)."""

    name: str
    kind: Kind
    items: tuple[Expr, ...]
    comment: str = ""

    def exprs(self) -> tuple[Expr, ...]:
        return self.items


@dataclass(eq=False)
class Assign(Stmt):
    target: Expr
    value: Expr
    op: str = "="
    comment: str = ""

    def exprs(self) -> tuple[Expr, ...]:
        return (self.target, self.value)


@dataclass(eq=False)
class Do(Stmt):
    expr: Expr
    comment: str = ""

    def exprs(self) -> tuple[Expr, ...]:
        return (self.expr,)


@dataclass(eq=False)
class If(Stmt):
    test: Expr
    body: list[Stmt]
    orelse: list[Stmt] = field(default_factory=list)
    comment: str = ""

    def blocks(self) -> tuple[list[Stmt], ...]:
        return (self.body, self.orelse)

    def exprs(self) -> tuple[Expr, ...]:
        return (self.test,)


@dataclass(eq=False)
class For(Stmt):
    """`for (init; test; step) body`; `init` declares the counter when `declares` is set."""

    counter: str
    kind: Kind
    start: Expr
    test: Expr
    step: Stmt
    body: list[Stmt]
    declares: bool = True
    comment: str = ""

    def blocks(self) -> tuple[list[Stmt], ...]:
        return (self.body,)

    def exprs(self) -> tuple[Expr, ...]:
        return (self.start, self.test, *self.step.exprs())


@dataclass(eq=False)
class While(Stmt):
    test: Expr
    body: list[Stmt]
    comment: str = ""

    def blocks(self) -> tuple[list[Stmt], ...]:
        return (self.body,)

    def exprs(self) -> tuple[Expr, ...]:
        return (self.test,)


@dataclass(eq=False)
class Jump(Stmt):
    """`break;` or `continue;`."""

    keyword: str
    comment: str = ""


@dataclass(eq=False)
class Return(Stmt):
    value: Expr | None = None
    comment: str = ""

    def exprs(self) -> tuple[Expr, ...]:
        return () if self.value is None else (self.value,)


@dataclass(eq=False)
class Comment(Stmt):
    text: str


@dataclass(eq=False)
class Block(Stmt):
    body: list[Stmt]
    comment: str = ""

    def blocks(self) -> tuple[list[Stmt], ...]:
        return (self.body,)


def walk_expr(expr: Expr) -> Iterator[Expr]:
    """`expr` and every expression inside it."""
    yield expr
    for child in expr.children():
        yield from walk_expr(child)


def walk(statements: Sequence[Stmt]) -> Iterator[Stmt]:
    """Every statement of `statements`, nested ones too, in order."""
    for statement in statements:
        yield statement
        for block in statement.blocks():
            yield from walk(block)


def expressions(statements: Sequence[Stmt]) -> Iterator[Expr]:
    """Every expression of every statement, nested ones too."""
    for statement in walk(statements):
        for expr in statement.exprs():
            yield from walk_expr(expr)


class Names(Protocol):
    """What the printer asks the program: the C names it decides once everything is known."""

    def function_name(self, function: object) -> str: ...

    def helper_name(self, rule: str, kind: Kind | None) -> str: ...

    def type_name(self, kind: Kind) -> str: ...

    def libm_name(self, name: str) -> str: ...


#: C's precedence of the binary operators (higher binds tighter).
PRECEDENCE = {
    "*": 13,
    "/": 13,
    "%": 13,
    "+": 12,
    "-": 12,
    "<<": 11,
    ">>": 11,
    "<": 10,
    "<=": 10,
    ">": 10,
    ">=": 10,
    "==": 9,
    "!=": 9,
    "&": 8,
    "^": 7,
    "|": 6,
    "&&": 5,
    "||": 4,
}
UNARY_PRECEDENCE = 15
POSTFIX_PRECEDENCE = 16
#: Operators whose operands are parenthesised whenever they are operations themselves.
GROUPED = {"<<", ">>", "<", "<=", ">", ">=", "==", "!=", "&", "^", "|", "&&", "||"}


class Printer:
    """C text of expressions and statements."""

    def __init__(self, names: Names) -> None:
        self.names = names

    def ctype(self, ctype: CType, name: str) -> str:
        """The declaration of `name` with type `ctype`."""
        if isinstance(ctype, Scalar):
            return f"{self.names.type_name(ctype.kind)} {name}"
        if isinstance(ctype, OutScalar):
            return f"{self.names.type_name(ctype.kind)} *{name}"
        pointer = ctype.pointer if isinstance(ctype, OutPointer) else ctype
        qualifier = "" if pointer.node.writable else "const "
        stars = "**" if isinstance(ctype, OutPointer) else "*"
        return f"{qualifier}{self.names.type_name(pointer.kind)} {stars}{name}"

    def expr(self, expr: Expr) -> str:
        return self._expr(expr)[0]

    def _expr(self, expr: Expr) -> tuple[str, int]:
        """(text, precedence) of `expr`."""
        if isinstance(expr, Lit):
            return expr.text, UNARY_PRECEDENCE if expr.text.startswith("-") else POSTFIX_PRECEDENCE
        if isinstance(expr, Var | Const):
            return expr.name, POSTFIX_PRECEDENCE
        if isinstance(expr, Helper):
            return f"{self.names.helper_name(expr.rule, expr.kind)}({self._arguments(expr.args)})", POSTFIX_PRECEDENCE
        if isinstance(expr, Libm):
            return f"{self.names.libm_name(expr.name)}({self._arguments(expr.args)})", POSTFIX_PRECEDENCE
        if isinstance(expr, Macro):
            return f"{expr.name}({self._arguments(expr.args)})", POSTFIX_PRECEDENCE
        if isinstance(expr, Call):
            return f"{self.names.function_name(expr.function)}({self._arguments(expr.args)})", POSTFIX_PRECEDENCE
        if isinstance(expr, Index):
            return f"{self._operand(expr.base, POSTFIX_PRECEDENCE)}[{self.expr(expr.index)}]", POSTFIX_PRECEDENCE
        if isinstance(expr, Bin):
            return self._binary(expr), PRECEDENCE[expr.op]
        if isinstance(expr, Un):
            inner, precedence = self._expr(expr.operand)
            nested = isinstance(expr.operand, Un) or inner.startswith(("-", "+"))
            if precedence < UNARY_PRECEDENCE or nested:
                inner = f"({inner})"
            return f"{expr.op}{inner}", UNARY_PRECEDENCE
        if isinstance(expr, Cast):
            return f"({self.names.type_name(expr.kind)}){self._operand(expr.operand, UNARY_PRECEDENCE)}", UNARY_PRECEDENCE
        if isinstance(expr, Cond):
            test = self._operand(expr.test, 4)
            return f"{test} ? {self._operand(expr.then, 4)} : {self._operand(expr.other, 4)}", 3
        if isinstance(expr, AddressOf):
            return f"&{self._operand(expr.operand, UNARY_PRECEDENCE)}", UNARY_PRECEDENCE
        if isinstance(expr, Deref):
            return f"*{self._operand(expr.operand, UNARY_PRECEDENCE)}", UNARY_PRECEDENCE
        raise AssertionError(f"unknown expression {expr!r}")

    def _arguments(self, args: Sequence[Expr]) -> str:
        return ", ".join(self.expr(arg) for arg in args)

    def _operand(self, expr: Expr, minimum: int) -> str:
        text, precedence = self._expr(expr)
        return f"({text})" if precedence < minimum else text

    def _binary(self, expr: Bin) -> str:
        mine = PRECEDENCE[expr.op]
        left, left_precedence = self._expr(expr.left)
        right, right_precedence = self._expr(expr.right)
        grouped = expr.op in GROUPED
        if left_precedence < mine or (grouped and _is_operation(expr.left) and _op(expr.left) != expr.op):
            left = f"({left})"
        if right_precedence <= mine or (grouped and _is_operation(expr.right)):
            right = f"({right})"
        return f"{left} {expr.op} {right}"

    def statements(self, statements: Sequence[Stmt], depth: int) -> list[str]:
        lines: list[str] = []
        for statement in statements:
            lines.extend(self.statement(statement, depth))
        return lines

    def statement(self, statement: Stmt, depth: int) -> list[str]:
        pad = "    " * depth
        note = f" /* {statement.comment} */" if statement.comment else ""
        if isinstance(statement, Decl):
            qualifier = "const " if statement.const else ""
            init = "" if statement.init is None else f" = {self.expr(statement.init)}"
            return [f"{pad}{qualifier}{self.ctype(statement.ctype, statement.name)}{init};{note}"]
        if isinstance(statement, ArrayDecl):
            items = ", ".join(self.expr(item) for item in statement.items)
            return [
                f"{pad}const {self.names.type_name(statement.kind)} {statement.name}[{len(statement.items)}] = {{{items}}};{note}"
            ]
        if isinstance(statement, Assign):
            return [f"{pad}{self.expr(statement.target)} {statement.op} {self.expr(statement.value)};{note}"]
        if isinstance(statement, Do):
            return [f"{pad}{self.expr(statement.expr)};{note}"]
        if isinstance(statement, Return):
            value = "" if statement.value is None else f" {self.expr(statement.value)}"
            return [f"{pad}return{value};{note}"]
        if isinstance(statement, Jump):
            return [f"{pad}{statement.keyword};{note}"]
        if isinstance(statement, Comment):
            return [f"{pad}/* {statement.text} */"]
        if isinstance(statement, Block):
            return [f"{pad}{{{note}", *self.statements(statement.body, depth + 1), f"{pad}}}"]
        if isinstance(statement, If):
            return self._if(statement, depth, note)
        if isinstance(statement, For):
            counter = statement.counter
            start = f"{self.names.type_name(statement.kind)} {counter} = " if statement.declares else f"{counter} = "
            step = self.statement(statement.step, 0)[0].rstrip(";")
            head = f"{pad}for ({start}{self.expr(statement.start)}; {self.expr(statement.test)}; {step}) {{{note}"
            return [head, *self.statements(statement.body, depth + 1), f"{pad}}}"]
        if isinstance(statement, While):
            return [f"{pad}while ({self.expr(statement.test)}) {{{note}", *self.statements(statement.body, depth + 1), f"{pad}}}"]
        raise AssertionError(f"unknown statement {statement!r}")

    def _if(self, statement: If, depth: int, note: str) -> list[str]:
        pad = "    " * depth
        lines = [f"{pad}if ({self.expr(statement.test)}) {{{note}", *self.statements(statement.body, depth + 1)]
        orelse = statement.orelse
        while len(orelse) == 1 and isinstance(orelse[0], If):
            chained = orelse[0]
            lines += [f"{pad}}} else if ({self.expr(chained.test)}) {{", *self.statements(chained.body, depth + 1)]
            orelse = chained.orelse
        if orelse:
            lines += [f"{pad}}} else {{", *self.statements(orelse, depth + 1)]
        return [*lines, f"{pad}}}"]


def _is_operation(expr: Expr) -> bool:
    return isinstance(expr, Bin | Cond)


def _op(expr: Expr) -> str:
    return expr.op if isinstance(expr, Bin) else "?:"
