"""One kernel translated to one C function, for one specialisation of its arguments.

`Translator` walks the kernel's syntax tree statement by statement and builds the C tree
(`fotsm.transpile.cir`): scalars become C variables of their numba type (a variable's type is
the unification of everything assigned to it: the body is translated again until the types
stop changing), arrays become pointers and extents, calls of other kernels become calls of
their own specialisations (`Program.call`), and what is known at generation time (constants,
specialised arguments, baked parameters, static sizes) decides branches and sizes, as LLVM
decides them in numba's code after inlining. Anything outside the subset is refused with a
`TranspileError` that names the function, the file:line and the construct.
"""

from __future__ import annotations

import ast
import builtins
import copy
import functools
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from fotsm.errors import TranspileError
from fotsm.transpile import semantics
from fotsm.transpile.cir import (
    C_KEYWORDS,
    LIBRARY_NAMES,
    AddressOf,
    ArrayDecl,
    Assign,
    Bin,
    Call,
    Comment,
    Cond,
    Const,
    CType,
    Decl,
    Deref,
    Do,
    Expr,
    For,
    Helper,
    If,
    Index,
    Jump,
    Lit,
    OutPointer,
    OutScalar,
    Pointer,
    PointerNode,
    Return,
    Scalar,
    Stmt,
    Un,
    Var,
    While,
    walk_expr,
)
from fotsm.transpile.kinds import Kind, kind_of_value
from fotsm.transpile.semantics import Literals, Number, Operand, Unsupported
from fotsm.transpile.source import KernelSource, comment_text, python_function
from fotsm.transpile.values import (
    ArrayValue,
    BuiltinValue,
    ConstArrayValue,
    Contents,
    Entry,
    Extent,
    FunctionValue,
    Known,
    ModuleValue,
    NoneValue,
    ScalarValue,
    TupleValue,
    Value,
)

#: C99's keywords and the names of <math.h>, <stdint.h> and <stddef.h>: no variable takes one.
RESERVED = C_KEYWORDS | LIBRARY_NAMES

Refuse = Callable[[str, str], TranspileError]
#: The most iterations of a loop the translation unrolls (`Translator.unrolls`).
UNROLLED = 8


class ProgramLike(Protocol):
    """What a function's translation asks of the program it belongs to (`Program`)."""

    literals: Literals
    prefix: str

    def call(self, target: object, arguments: list[Value], refuse: Refuse) -> Specialisation: ...

    requests: set[Entry]

    def bake(self, known: Known) -> bool: ...

    def baked_value(self, known: Known) -> Number | None: ...

    def edge(self, writable: PointerNode, implies: PointerNode) -> None: ...

    def node(self, label: str) -> PointerNode: ...

    def global_value(self, name: str, obj: object, source: KernelSource, refuse: Refuse) -> Value: ...


@dataclass
class CParam:
    """One C parameter of a specialisation: where it comes from among the arguments (`path`:
    the argument's index, tuple indices, then "data" or ("extent", d) for an array)."""

    path: tuple[object, ...]
    name: str
    ctype: CType


@dataclass(frozen=True)
class ScalarReturn:
    kind: Kind
    const: Number | None = None
    known: Known | None = None


@dataclass(frozen=True)
class ArrayReturn:
    ndim: int
    kind: Kind
    static: tuple[int | None, ...]
    #: (the argument path of the parameter it views, its static offset) when fixed
    provenance: tuple[tuple[object, ...], int] | None
    #: its known contents, when every return has the same (a row of a matrix of rows alike)
    contents: Contents | None = None


@dataclass(frozen=True)
class TupleReturn:
    items: tuple[ReturnShape, ...]


ReturnShape = ScalarReturn | ArrayReturn | TupleReturn


@dataclass
class Output:
    """An out-parameter of a function that returns a tuple or an array: one leaf of the return
    (`leaf`: its tuple indices) and which part ("value"; an array's "data" or ("extent", d))."""

    name: str
    ctype: CType
    leaf: tuple[int, ...]
    part: object


@dataclass
class Plan:
    """What one translation pass learns of the function, for the next one: the unified kinds
    of its scalar variables, its array variables, and the unified shape of its return."""

    kinds: dict[str, Kind] = field(default_factory=dict)
    arrays: dict[str, tuple[int, Kind]] = field(default_factory=dict)
    returns: ReturnShape | None = None
    returns_value: bool = False
    returns_nothing: bool = False
    return_names: tuple[str, ...] = ()
    #: whether every value assigned to a variable is >= 0 for certain (`ScalarValue.nonneg`)
    nonneg: dict[str, bool] = field(default_factory=dict)

    def same(self, other: Plan) -> bool:
        return (self.kinds, self.arrays, self.returns, self.returns_value, self.returns_nothing, self.nonneg) == (
            other.kinds,
            other.arrays,
            other.returns,
            other.returns_value,
            other.returns_nothing,
            other.nonneg,
        )


class Specialisation:
    """One kernel for one signature of its arguments: its C parameters, outputs and body."""

    def __init__(self, source: KernelSource, arguments: list[Value], key: tuple[object, ...]) -> None:
        self.source = source
        self.arguments = arguments
        self.key = key
        self.params: list[CParam] = []
        self.outputs: list[Output] = []
        self.body: list[Stmt] = []
        self.returns: ReturnShape | None = None
        self.writes = False  # writes through a pointer, itself or by a callee
        self.param_nodes: dict[tuple[object, ...], PointerNode] = {}
        self.output_nodes: dict[tuple[int, ...], PointerNode] = {}
        self.specialised: list[str] = []  # "a = 0.5", "rhs = chain_rhs", for the comment
        #: the entries of known vectors the function (and its callees) uses as static values
        self.requests: frozenset[Entry] = frozenset()
        self.done = False

    @property
    def return_kind(self) -> Kind | None:
        """The C return type: the kind of a single returned scalar (else the function is void)."""
        return self.returns.kind if isinstance(self.returns, ScalarReturn) else None

    def folded(self) -> list[ScalarReturn] | None:
        """The returned constants, when a pure function's results are all known without calling it."""
        if self.writes or self.returns is None:
            return None
        leaves = [leaf for _, leaf in leaves_of(self.returns)]
        if all(isinstance(leaf, ScalarReturn) and leaf.const is not None for leaf in leaves):
            return leaves  # type: ignore[return-value]
        return None


def leaves_of(shape: ReturnShape, at: tuple[int, ...] = ()) -> list[tuple[tuple[int, ...], ReturnShape]]:
    """(tuple indices, shape) of every scalar or array of a return."""
    if isinstance(shape, TupleReturn):
        found: list[tuple[tuple[int, ...], ReturnShape]] = []
        for i, item in enumerate(shape.items):
            found += leaves_of(item, (*at, i))
        return found
    return [(at, shape)]


def component(arguments: Sequence[Value], path: tuple[object, ...]) -> Value:
    """The argument value at `path` (through tuples)."""
    value: Value = arguments[int(path[0])]  # type: ignore[call-overload]
    for part in path[1:]:
        if isinstance(part, int) and isinstance(value, TupleValue):
            value = value.items[part]
        else:
            break
    return value


def argument_code(arguments: Sequence[Value], path: tuple[object, ...]) -> Expr:
    """The C expression of the argument part at `path`."""
    value = component(arguments, path)
    if isinstance(value, ScalarValue):
        return value.code
    assert isinstance(value, ArrayValue)
    part = path[-1]
    if part == "data":
        return value.data
    assert isinstance(part, tuple)
    return value.shape[part[1]].code


class SourceFacts:
    """What the translation needs to know of a function's names before translating it: how
    often each is assigned, and which are loop counters only (declared by their loops)."""

    def __init__(self, tree: ast.FunctionDef) -> None:
        params = [a.arg for a in tree.args.posonlyargs + tree.args.args]
        self.stores: dict[str, int] = dict.fromkeys(params, 1)
        for_targets: set[str] = set()
        other_stores: set[str] = set()
        outside_reads: set[str] = set()

        def visit(node: ast.AST, loops: tuple[str, ...]) -> None:
            child: ast.AST
            if isinstance(node, ast.For):
                visit(node.iter, loops)
                targets = [t.id for t in ast.walk(node.target) if isinstance(t, ast.Name)]
                for name in targets:
                    self.stores[name] = self.stores.get(name, 0) + 1
                    for_targets.add(name)
                for child in node.body + node.orelse:
                    visit(child, loops + tuple(targets))
                return
            if isinstance(node, ast.AugAssign) and isinstance(node.target, ast.Name):
                name = node.target.id
                self.stores[name] = self.stores.get(name, 0) + 1
                other_stores.add(name)
                visit(node.value, loops)
                return
            if isinstance(node, ast.Name):
                if isinstance(node.ctx, ast.Store):
                    self.stores[node.id] = self.stores.get(node.id, 0) + 1
                    other_stores.add(node.id)
                elif node.id not in loops:
                    outside_reads.add(node.id)
            for child in ast.iter_child_nodes(node):
                visit(child, loops)

        for statement in tree.body:
            visit(statement, ())
        self.loop_only = frozenset(for_targets - other_stores - outside_reads - set(params))

    def copy(self) -> SourceFacts:
        """A copy whose counts a translation may add to (the names of a tuple's items)."""
        twin = copy.copy(self)
        twin.stores = dict(self.stores)
        return twin

    def once(self, name: str) -> bool:
        """Whether `name` is assigned at most once (a parameter: by the call)."""
        return self.stores.get(name, 0) <= 1


@functools.lru_cache(maxsize=4096)
def source_facts(tree: ast.FunctionDef) -> SourceFacts:
    """The `SourceFacts` of a function's tree (the same for each of its translations)."""
    return SourceFacts(tree)


@dataclass
class Local:
    """A name of the function: a C scalar or pointer variable (with its extents' variables),
    or a value fixed at generation (a function, a module, a tuple of them)."""

    value: Value
    cname: str | None = None
    sizes: tuple[str | None, ...] = ()
    node: PointerNode | None = None


class Names:
    """The C names taken in one function."""

    def __init__(self, prefix: str) -> None:
        self.taken: set[str] = set()
        self.prefix = prefix

    def fresh(self, base: str) -> str:
        name = base.lstrip("_") + "_" if base.startswith("__") else base
        name = name or "v"
        if name[0].isdigit():
            name = f"v_{name}"
        if name in RESERVED or name.lower().startswith(self.prefix.lower() + "_"):
            name += "_"
        candidate, n = name, 2
        while candidate in self.taken:
            candidate = f"{name}_{n}"
            n += 1
        self.taken.add(candidate)
        return candidate


@dataclass
class Received:
    """The variables that receive an array a call returns: its data pointer and run-time extents."""

    data: str
    node: PointerNode
    extents: dict[int, str]


class Claimed:
    """A call's result written straight into its target variable (no temporary to copy)."""

    def __init__(self, value: Value) -> None:
        self.value = value


class Translator:
    """One translation pass of one specialisation (see the module)."""

    def __init__(self, program: ProgramLike, spec: Specialisation, plan: Plan) -> None:
        self.program = program
        self.spec = spec
        self.source = spec.source
        self.facts = source_facts(spec.source.tree).copy()
        self.plan = plan
        self.learned = Plan()
        self.names = Names(program.prefix)
        self.scope: dict[str, Local] = {}
        self.out: list[Stmt] = []
        self.preamble: list[Stmt] = []
        self.declared: dict[str, CType] = {}
        self.terminated = False
        self.last_line = spec.source.line(spec.source.tree)
        self.lazy = 0
        self.reads_before = False
        self.params: list[CParam] = []
        self.outputs: list[Output] = []
        self.specialised: list[str] = []
        self.writes = False

    # --- errors ---------------------------------------------------------------------------

    def refuse(self, node: ast.AST, construct: str, why: str) -> TranspileError:
        return self.source.refuse(node, construct, why)

    @contextmanager
    def located(self, node: ast.AST) -> Iterator[None]:
        try:
            yield
        except Unsupported as unsupported:
            raise self.refuse(node, unsupported.construct, unsupported.why) from None

    # --- the function ---------------------------------------------------------------------

    def run(self) -> list[Stmt]:
        """Translate the body; its C statements (the declarations not yet placed: `declared`)."""
        tree = self.source.tree
        args = tree.args
        if args.vararg or args.kwarg or args.kwonlyargs:
            raise self.refuse(tree, "*args, **kwargs or keyword-only parameters", "kernels take positional parameters")
        names = [a.arg for a in args.posonlyargs + args.args]
        for index, (name, value) in enumerate(zip(names, self.spec.arguments, strict=True)):
            self.scope[name] = self.parameter(name, value, (index,))
        body = tree.body
        if (
            body
            and isinstance(body[0], ast.Expr)
            and isinstance(body[0].value, ast.Constant)
            and isinstance(body[0].value.value, str)
        ):
            self.last_line = self.source.offset + (body[0].end_lineno or body[0].lineno) - 1
            body = body[1:]
        self.block(body)
        if self.learned.returns_value and not self.terminated:
            raise self.refuse(
                tree,
                "a function that can reach its end without returning a value",
                "numba would make its result optional; return on every path",
            )
        return self.preamble + self.out

    def parameter(self, name: str, value: Value, path: tuple[object, ...]) -> Local:
        if isinstance(value, ScalarValue):
            kind = self.plan.kinds.get(name, value.kind)
            cname = self.names.fresh(name)
            once = self.facts.once(name)
            if value.const is not None:
                self.specialised.append(f"{name} = {shown(value.const)}")
                literal = semantics.convert(self.program.literals.of(value.const, value.kind), kind)
                self.preamble.append(Decl(cname, Scalar(kind), literal.code, const=once))
                return Local(ScalarValue(kind, Var(cname), literal.const if once else None), cname)
            self.params.append(CParam(path, cname, Scalar(kind)))
            known = value.known if once and kind == value.kind else None
            if known is not None and (baked := self.program.baked_value(known)) is not None:
                return Local(ScalarValue(kind, Var(cname), baked), cname)
            return Local(ScalarValue(kind, Var(cname), None, known, once and value.non_negative), cname)
        if isinstance(value, ArrayValue):
            cname = self.names.fresh(name)
            node = self.spec.param_nodes.get(path) or self.program.node(f"{self.source.name}.{name}")
            self.spec.param_nodes[path] = node
            self.params.append(CParam((*path, "data"), cname, Pointer(value.kind, node)))
            shape: list[Extent] = []
            suffixes = ("size",) if value.ndim == 1 else ("rows", "cols")
            for d, extent in enumerate(value.shape):
                if extent.static is not None:
                    shape.append(Extent.fixed(extent.static))
                else:
                    size = self.names.fresh(f"{cname}_{suffixes[d]}")
                    self.params.append(CParam((*path, ("extent", d)), size, Scalar(Kind.INT)))
                    shape.append(Extent(Var(size)))
            return Local(
                ArrayValue(value.ndim, Var(cname), tuple(shape), node, value.contents, value.kind, (node, 0)), cname, (), node
            )
        if isinstance(value, TupleValue):
            items = tuple(self.parameter(f"{name}_{i}", item, (*path, i)).value for i, item in enumerate(value.items))
            return Local(TupleValue(items))
        if isinstance(value, FunctionValue):
            target = getattr(value.target, "py_func", value.target)
            self.specialised.append(f"{name} = {getattr(target, '__qualname__', repr(target))}")
        return Local(value)

    # --- statements -----------------------------------------------------------------------

    @contextmanager
    def nested(self) -> Iterator[list[Stmt]]:
        saved, terminated = self.out, self.terminated
        body: list[Stmt] = []
        self.out, self.terminated = body, False
        try:
            yield body
        finally:
            self.out = saved
            self.terminated = terminated

    def block(self, statements: Sequence[ast.stmt]) -> None:
        for statement in statements:
            if self.terminated:
                break
            self.comments_before(statement)
            with self.located(statement):
                self.statement(statement)

    def comments_before(self, node: ast.stmt) -> None:
        first = self.source.line(node)
        for line in range(self.last_line + 1, first):
            if line in self.source.comment_lines:
                self.out.append(Comment(comment_text(self.source.comments[line])))
        self.last_line = max(self.last_line, first - 1)

    def trailing(self, node: ast.stmt, last: int | None = None) -> str:
        """The comments at the end of the lines of a simple statement (or a compound one's header)."""
        first = self.source.line(node)
        end = self.source.offset + (last if last is not None else (node.end_lineno or node.lineno)) - 1
        texts = [
            self.source.comments[n]
            for n in range(first, end + 1)
            if n in self.source.comments and n not in self.source.comment_lines
        ]
        self.last_line = max(self.last_line, end)
        return comment_text("; ".join(texts))

    def emit(self, statement: Stmt) -> None:
        self.out.append(statement)

    def statement(self, node: ast.stmt) -> None:
        self.reads_before = False
        if isinstance(node, ast.Assign | ast.AugAssign | ast.Expr | ast.Return | ast.Break | ast.Continue | ast.Pass):
            comment = self.trailing(node)
            before = len(self.out)
            self.simple(node)
            if comment and len(self.out) > before:
                last = self.out[-1]
                last.comment = f"{last.comment}; {comment}" if last.comment else comment
            elif comment:
                self.out.append(Comment(comment))
        elif isinstance(node, ast.If):
            self.if_(node)
        elif isinstance(node, ast.For):
            self.for_(node)
        elif isinstance(node, ast.While):
            self.while_(node)
        elif isinstance(node, ast.AnnAssign):
            raise self.refuse(node, "an annotated assignment", "numba infers the types: assign without annotation")
        else:
            raise self.refuse(node, construct(node), why(node))

    def simple(self, node: ast.stmt) -> None:
        if isinstance(node, ast.Assign):
            if len(node.targets) == 1 and isinstance(node.value, ast.Call):
                value = self.call(node.value, destination=node.targets[0], outermost=True)
            else:
                value = self.expr(node.value)
            for target in node.targets:
                self.assign(target, value, node)
        elif isinstance(node, ast.AugAssign):
            self.augmented(node)
        elif isinstance(node, ast.Expr):
            if isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
                return
            value = (
                self.call(node.value, outermost=True, statement=True)
                if isinstance(node.value, ast.Call)
                else self.expr(node.value)
            )
            if isinstance(value, ScalarValue) and has_effect(value.code):
                self.emit(Do(value.code))
        elif isinstance(node, ast.Return):
            self.return_(node)
            self.terminated = True
        elif isinstance(node, ast.Break | ast.Continue):
            self.emit(Jump("break" if isinstance(node, ast.Break) else "continue"))
            self.terminated = True

    # --- assignment -----------------------------------------------------------------------

    def assign(self, target: ast.expr, value: Value | Claimed, node: ast.AST) -> None:
        if isinstance(value, Claimed):
            return  # the call wrote it already
        if isinstance(target, ast.Name):
            self.bind(target.id, value, node)
        elif isinstance(target, ast.Subscript):
            self.store(target, value)
        elif isinstance(target, ast.Tuple | ast.List):
            if any(isinstance(e, ast.Starred) for e in target.elts):
                raise self.refuse(target, "a starred assignment", "unpack every element by name")
            if not isinstance(value, TupleValue) or len(value.items) != len(target.elts):
                raise self.refuse(
                    target,
                    f"unpacking {len(target.elts)} names from {describe(value)}",
                    "the value must be a tuple of as many items",
                )
            items = self.detached(target.elts, value.items)
            for element, item in zip(target.elts, items, strict=True):
                self.assign(element, item, node)
        elif isinstance(target, ast.Attribute):
            raise self.refuse(target, "assigning an attribute", "kernels write arrays and local variables only")
        else:
            raise self.refuse(target, f"assigning to {type(target).__name__}", "assign names, array elements or tuples of them")

    def detached(self, targets: list[ast.expr], items: tuple[Value, ...]) -> tuple[Value, ...]:
        """The items of a tuple assignment, copied into temporaries when a target is read by an
        item (`a, b = b, a`): Python evaluates the whole right side before assigning."""
        written = {self.scope[t.id].cname for t in targets if isinstance(t, ast.Name) and t.id in self.scope}
        stores_elements = any(isinstance(t, ast.Subscript) for t in targets)

        def reads_target(item: Value) -> bool:
            if not isinstance(item, ScalarValue):
                return False
            codes = list(walk_expr(item.code))
            return any(isinstance(e, Var) and e.name in written for e in codes) or (
                stores_elements and any(isinstance(e, Index) for e in codes)
            )

        if not any(reads_target(item) for item in items):
            return items
        detached: list[Value] = []
        for target, item in zip(targets, items, strict=True):
            if isinstance(item, ScalarValue) and item.const is None and not isinstance(item.code, Var):
                base = target.id if isinstance(target, ast.Name) else "value"
                name = self.names.fresh(f"{base}_next")
                self.emit(Decl(name, Scalar(item.kind), item.code, const=True))
                detached.append(ScalarValue(item.kind, Var(name), None, item.known))
            elif isinstance(item, ScalarValue) and isinstance(item.code, Var) and item.code.name in written:
                name = self.names.fresh(f"{item.code.name}_was")
                self.emit(Decl(name, Scalar(item.kind), item.code, const=True))
                detached.append(ScalarValue(item.kind, Var(name), item.const, item.known))
            else:
                detached.append(item)
        return tuple(detached)

    def bind(self, name: str, value: Value, node: ast.AST) -> None:
        local = self.scope.get(name)
        if isinstance(value, ScalarValue):
            self.bind_scalar(name, value, node)
        elif isinstance(value, ArrayValue):
            self.bind_array(name, value, node)
        elif isinstance(value, TupleValue):
            if local is not None:
                raise self.refuse(node, f"assigning the tuple {name} again", "a tuple is bound to a name once")
            items = []
            for i, item in enumerate(value.items):
                if isinstance(item, ScalarValue | ArrayValue):
                    part = f"{name}_{i}"
                    self.facts.stores[part] = 1
                    self.bind(part, item, node)
                    items.append(self.scope.pop(part).value)
                else:
                    items.append(item)
            self.scope[name] = Local(TupleValue(tuple(items)))
        elif isinstance(value, NoneValue):
            raise self.refuse(node, f"assigning None to {name}", "kernels compute numbers and arrays")
        else:
            if local is not None and local.value != value:
                raise self.refuse(node, f"assigning {name} two different functions", "such a name is bound once")
            self.scope[name] = Local(value)

    def bind_scalar(self, name: str, value: ScalarValue, node: ast.AST) -> str:
        local = self.scope.get(name)
        if local is not None and not isinstance(local.value, ScalarValue):
            raise self.refuse(node, f"assigning a number to {name}, which holds {describe(local.value)}", "a name keeps one type")
        self.learned.kinds[name] = semantics.unify(self.learned.kinds.get(name, value.kind), value.kind)
        self.learned.nonneg[name] = self.learned.nonneg.get(name, True) and value.non_negative
        kind = self.plan.kinds.get(name, self.learned.kinds[name])
        converted = semantics.convert(value.operand, kind)
        if local is None:
            once = self.facts.once(name)
            cname = self.names.fresh(name)
            self.declared[cname] = Scalar(kind)
            known = value.known if once and kind == value.kind else None
            nonneg = value.non_negative if once else self.plan.nonneg.get(name, True)
            self.scope[name] = Local(ScalarValue(kind, Var(cname), converted.const if once else None, known, nonneg), cname)
        else:
            cname = local.cname  # type: ignore[assignment]
        self.emit(Assign(Var(cname), converted.code))
        return cname

    def bind_array(self, name: str, value: ArrayValue, node: ast.AST) -> None:
        local = self.scope.get(name)
        if local is not None and not isinstance(local.value, ArrayValue):
            raise self.refuse(node, f"assigning an array to {name}, which holds {describe(local.value)}", "a name keeps one type")
        previous = self.learned.arrays.get(name)
        if previous is not None and previous != (value.ndim, value.kind):
            raise self.refuse(
                node, f"assigning arrays of {previous[0]} and {value.ndim} dimensions to {name}", "a name keeps one type"
            )
        self.learned.arrays[name] = (value.ndim, value.kind)
        if local is None:
            once = self.facts.once(name)
            cname = self.names.fresh(name)
            pointer = self.program.node(f"{self.source.name}.{name}")
            self.declared[cname] = Pointer(value.kind, pointer)
            suffixes = ("size",) if value.ndim == 1 else ("rows", "cols")
            sizes: list[str | None] = []
            shape: list[Extent] = []
            for d, extent in enumerate(value.shape):
                if once and extent.static is not None:
                    sizes.append(None)
                    shape.append(extent)
                else:
                    size = self.names.fresh(f"{cname}_{suffixes[d]}")
                    self.declared[size] = Scalar(Kind.INT)
                    sizes.append(size)
                    shape.append(Extent(Var(size)))
            contents = value.contents if once else None
            origin = value.origin if once else None
            local = Local(
                ArrayValue(value.ndim, Var(cname), tuple(shape), pointer, contents, value.kind, origin),
                cname,
                tuple(sizes),
                pointer,
            )
            self.scope[name] = local
        assert local.node is not None and local.cname is not None
        self.program.edge(local.node, value.node)
        self.emit(Assign(Var(local.cname), value.data))
        for size_name, extent in zip(local.sizes, value.shape, strict=True):
            if size_name is not None:
                self.emit(Assign(Var(size_name), extent.code))

    def store(self, target: ast.Subscript, value: Value) -> None:
        array, index, _ = self.element(target)
        if not isinstance(value, ScalarValue):
            raise self.refuse(
                target,
                f"storing {describe(value)} in an array element",
                "an element holds a number (no slice assignment: write an element loop)",
            )
        self.write(array)
        self.emit(Assign(Index(array.data, index), semantics.convert(value.operand, array.kind).code))

    def write(self, array: ArrayValue) -> None:
        array.node.writable = True
        self.writes = True

    def augmented(self, node: ast.AugAssign) -> None:
        op = OPERATORS.get(type(node.op))
        if op is None:
            raise self.refuse(node, f"the operator {type(node.op).__name__}=", "not in the subset")
        if isinstance(node.target, ast.Name):
            name = node.target.id
            current = self.name_value(name, node.target)
            if not isinstance(current, ScalarValue):
                raise self.refuse(
                    node, f"{op}= on {describe(current)}", "augmented assignment takes numbers (array expressions allocate)"
                )
            right = self.scalar(node.value)
            with self.located(node):
                result = semantics.binary(op, current.operand, right.operand, self.program.literals)
            cname = self.scope[name].cname
            self.learned.kinds[name] = semantics.unify(self.learned.kinds.get(name, current.kind), result.kind)
            kind = self.plan.kinds.get(name, self.learned.kinds[name])
            self.emit(self.compound(Var(cname), current.code, result, kind))  # type: ignore[arg-type]
            return
        if isinstance(node.target, ast.Subscript):
            array, index, _ = self.element(node.target)
            current = ScalarValue(array.kind, Index(array.data, index))
            right = self.scalar(node.value)
            with self.located(node):
                result = semantics.binary(op, current.operand, right.operand, self.program.literals)
            self.write(array)
            self.emit(self.compound(Index(array.data, index), current.code, result, array.kind))
            return
        raise self.refuse(node, "an augmented assignment to this target", "assign a name or an array element")

    @staticmethod
    def compound(target: Expr, current: Expr, result: Operand, kind: Kind) -> Assign:
        """`target op= right` when the result is `current op right` of the target's own kind,
        else `target = result`."""
        code = result.code
        if result.kind == kind and isinstance(code, Bin) and code.left == current and code.op in "+-*/&|^<<>>":
            return Assign(target, code.right, f"{code.op}=")
        return Assign(target, semantics.convert(result, kind).code)

    # --- return ---------------------------------------------------------------------------

    def return_(self, node: ast.Return) -> None:
        if node.value is None:
            if self.learned.returns_value:
                raise self.refuse(node, "a bare return in a function that returns values", "numba would make the result optional")
            self.learned.returns_nothing = True
            self.emit(Return())
            return
        if isinstance(node.value, ast.Constant) and node.value.value is None:
            raise self.refuse(node, "return None", "return nothing (a bare return) or a number")
        if self.learned.returns_nothing:
            raise self.refuse(node, "a function that returns a value on some paths and nothing on others", "return on every path")
        value = self.call(node.value, outermost=True) if isinstance(node.value, ast.Call) else self.expr(node.value)
        if isinstance(value, Claimed):
            value = value.value
        shape = self.shape_of(value, node)
        if not self.learned.returns_value and isinstance(node.value, ast.Tuple):
            self.learned.return_names = tuple(e.id if isinstance(e, ast.Name) else "" for e in node.value.elts)
        self.learned.returns = (
            shape
            if self.learned.returns is None
            else unify_shapes(self.learned.returns, shape, lambda c, w: self.refuse(node, c, w))
        )
        self.learned.returns_value = True
        planned = self.plan.returns or shape
        if isinstance(planned, ScalarReturn):
            assert isinstance(value, ScalarValue)
            self.emit(Return(semantics.convert(value.operand, planned.kind).code))
            return
        for output in self.output_parameters(planned):
            leaf = leaf_of(value, output.leaf)
            if output.part == "value":
                assert isinstance(leaf, ScalarValue) and isinstance(output.ctype, OutScalar)
                self.emit(Assign(Deref(Var(output.name)), semantics.convert(leaf.operand, output.ctype.kind).code))
            elif output.part == "data":
                assert isinstance(leaf, ArrayValue) and isinstance(output.ctype, OutPointer)
                self.program.edge(output.ctype.pointer.node, leaf.node)
                self.emit(Assign(Deref(Var(output.name)), leaf.data))
            else:
                assert isinstance(leaf, ArrayValue) and isinstance(output.part, tuple)
                self.emit(Assign(Deref(Var(output.name)), leaf.shape[output.part[1]].code))
        self.emit(Return())

    def shape_of(self, value: Value, node: ast.AST) -> ReturnShape:
        if isinstance(value, ScalarValue):
            return ScalarReturn(value.kind, value.const, value.known)
        if isinstance(value, ArrayValue):
            provenance = None
            if value.origin is not None:
                for path, param_node in self.spec.param_nodes.items():
                    if param_node is value.origin[0]:
                        provenance = (path, value.origin[1])
            return ArrayReturn(value.ndim, value.kind, tuple(e.static for e in value.shape), provenance, value.contents)
        if isinstance(value, TupleValue):
            return TupleReturn(tuple(self.shape_of(item, node) for item in value.items))
        raise self.refuse(node, f"returning {describe(value)}", "a kernel returns numbers, arrays or tuples of them")

    def output_parameters(self, shape: ReturnShape) -> list[Output]:
        """The out-parameters of a function that returns a tuple or an array."""
        if self.outputs:
            return self.outputs
        names = self.plan.return_names or self.learned.return_names
        for leaf, item in leaves_of(shape):
            given = names[leaf[0]] if len(leaf) == 1 and leaf[0] < len(names) else ""
            base = f"{given or 'result' + ''.join(str(i) for i in leaf)}_out"
            if isinstance(item, ScalarReturn):
                self.outputs.append(Output(self.names.fresh(base), OutScalar(item.kind), leaf, "value"))
                continue
            assert isinstance(item, ArrayReturn)
            node = self.spec.output_nodes.get(leaf) or self.program.node(f"{self.source.name}.{base}")
            self.spec.output_nodes[leaf] = node
            self.outputs.append(Output(self.names.fresh(base), OutPointer(Pointer(item.kind, node)), leaf, "data"))
            for d, static in enumerate(item.static):
                if static is None:
                    self.outputs.append(Output(self.names.fresh(f"{base}_extent{d}"), OutScalar(Kind.INT), leaf, ("extent", d)))
        return self.outputs

    # --- control flow ---------------------------------------------------------------------

    def if_(self, node: ast.If) -> None:
        comment = self.trailing(node, node.body[0].lineno - 1)
        test = self.condition(node.test)
        if test.const is not None:
            self.block(node.body if test.const else node.orelse)
            return
        with self.nested() as body:
            self.block(node.body)
            body_ends = self.terminated
        with self.nested() as orelse:
            self.block(node.orelse)
            else_ends = self.terminated
        self.emit(If(test.code, body, orelse, comment))
        self.terminated = body_ends and else_ends

    def condition(self, node: ast.expr) -> ScalarValue:
        """A condition: its truth, fixed when it is known (the branch not taken is not translated)."""
        value = self.call(node, outermost=True) if isinstance(node, ast.Call) else self.expr(node)
        if isinstance(value, Claimed):
            value = value.value
        if not isinstance(value, ScalarValue):
            raise self.refuse(node, f"the truth of {describe(value)}", "conditions are numbers or bools")
        truth = semantics.truth(value.operand)
        known = None if value.known is None else Known(bool(value.known.value), value.known.entries)
        return ScalarValue(Kind.BOOL, truth.code, self.static(ScalarValue(Kind.BOOL, truth.code, truth.const, known)))

    def static(self, value: ScalarValue) -> Number | None:
        """The value of `value` if it is fixed: a constant, or a known value, baked into the C now."""
        if value.const is not None:
            if value.known is not None:
                self.program.requests |= value.known.entries  # baked before: still a static use
            return value.const
        if value.known is not None and self.program.bake(value.known):
            return value.known.value
        return None

    def while_(self, node: ast.While) -> None:
        if node.orelse:
            raise self.refuse(node, "while ... else", "write the else part after the loop, with a flag")
        comment = self.trailing(node, node.body[0].lineno - 1)
        self.lazy += 1
        try:
            test = self.condition(node.test)
        finally:
            self.lazy -= 1
        if test.const is False:
            return
        with self.nested() as body:
            self.block(node.body)
        self.emit(While(test.code, body, comment))

    def for_(self, node: ast.For) -> None:
        if node.orelse:
            raise self.refuse(node, "for ... else", "write the else part after the loop, with a flag")
        if not isinstance(node.target, ast.Name):
            raise self.refuse(
                node.target, "a for loop over several names", "loop over range(), an array or a tuple, with one name"
            )
        comment = self.trailing(node, node.body[0].lineno - 1)
        iterable = node.iter
        if isinstance(iterable, ast.Call) and isinstance(iterable.func, ast.Name):
            for name in ("enumerate", "zip", "reversed"):
                if self.builtin_named(iterable.func, name):
                    raise self.refuse(iterable, f"a loop over {name}()", "loop over range() and index the arrays")
            if self.builtin_named(iterable.func, "range"):
                self.for_range(node, iterable, comment)
                return
        value = self.expr(iterable)
        if isinstance(value, ArrayValue):
            self.for_elements(node, value, comment)
        elif isinstance(value, TupleValue):
            self.for_items(node, value, comment)
        else:
            raise self.refuse(iterable, f"a loop over {describe(value)}", "loop over range(), an array or a tuple of numbers")

    def builtin_named(self, name: ast.Name, builtin: str) -> bool:
        if name.id in self.scope:
            return False
        where, value = self.source.lookup(name.id)
        return bool(where) and value is getattr(builtins, builtin)

    def loop_counter(self, node: ast.For, kind: Kind, nonneg: bool = False) -> tuple[str, list[Stmt]]:
        """(the C counter, the statements that copy it into the Python name at each iteration):
        a name used only as this loop's counter is the C loop's own; any other (read after the
        loop, or assigned in its body) gets a counter of its own, as Python's loops do."""
        name = node.target.id  # type: ignore[attr-defined]
        if name in self.facts.loop_only:
            counter = self.names.fresh(name)
            self.scope[name] = Local(ScalarValue(kind, Var(counter), nonneg=nonneg), counter)
            return counter, []
        counter = self.names.fresh(f"{name}_counter")
        with self.nested() as copy:
            self.bind_scalar(name, ScalarValue(kind, Var(counter), nonneg=nonneg), node)
        return counter, copy

    def for_range(self, node: ast.For, call: ast.Call, comment: str) -> None:
        if call.keywords or not 1 <= len(call.args) <= 3:
            raise self.refuse(call, "range() with these arguments", "range(stop), range(start, stop) or range(start, stop, step)")
        args = [self.scalar(a) for a in call.args]
        for arg, arg_node in zip(args, call.args, strict=True):
            if not (arg.kind.integer or arg.kind == Kind.BOOL):
                raise self.refuse(arg_node, f"range() of a {arg.kind.value}", "range takes integers")
        literals = self.program.literals
        start = args[0] if len(args) > 1 else ScalarValue(Kind.INT, Lit("0"), 0)
        stop = args[1] if len(args) > 1 else args[0]
        step = self.static(args[2]) if len(args) == 3 else 1
        if step is None or step == 0:
            raise self.refuse(call, "range() with a step that is not a constant", "give a constant step, not 0")
        unsigned = all(a.kind in (Kind.UINT32, Kind.UINT64) for a in args)
        kind = Kind.UINT64 if unsigned else (Kind.INT64 if any(a.kind == Kind.INT64 for a in args) else Kind.INT)
        first = semantics.convert(start.operand, kind)
        last = semantics.convert(stop.operand, kind)
        fixed = self.static(stop)
        stop_code = last.code if fixed is None or is_named(last.code) else literals.of(fixed, kind).code
        if fixed is None:
            stop_code = self.invariant(stop_code, node, "stop", kind)
        counting_up = step > 0 and start.non_negative
        counting_down = step < 0 and fixed is not None and fixed >= -1
        if fixed is not None and start.const is not None and stop.known is not None:
            values = range(int(start.const), int(fixed), int(step))
            introduced = self.introduced(node)
            if 0 < len(values) <= UNROLLED and self.unrolls(node, kind, values[0], introduced):
                for value in values:
                    self.iteration(node, kind, value, introduced)
                return
        counter, copy = self.loop_counter(node, kind, counting_up or counting_down)
        step_statement: Stmt
        if step == 1:
            step_statement = Do(Un("++", Var(counter)))
        elif step == -1:
            step_statement = Do(Un("--", Var(counter)))
        else:
            step_statement = Assign(Var(counter), literals.of(abs(int(step)), kind).code, "+=" if step > 0 else "-=")
        with self.nested() as body:
            body.extend(copy)
            self.block(node.body)
        test = Bin("<" if step > 0 else ">", Var(counter), stop_code)
        self.emit(For(counter, kind, first.code, test, step_statement, body, True, comment))

    def iteration(self, node: ast.For, kind: Kind, value: int, introduced: set[str]) -> None:
        """One iteration of an unrolled loop, the counter the constant `value`: the names the
        body introduces are new in each iteration (what is known of one is not of the next)."""
        name = node.target.id  # type: ignore[attr-defined]
        for fresh in introduced:
            self.scope.pop(fresh, None)
        counter = ScalarValue(kind, self.program.literals.of(value, kind).code, value, nonneg=value >= 0)
        if name in self.facts.loop_only:
            self.scope[name] = Local(counter)
        else:
            self.bind_scalar(name, counter, node)
        self.block(node.body)

    def introduced(self, node: ast.For) -> set[str]:
        """The names a loop's body assigns that were not bound before the loop."""
        return {n.id for s in node.body for n in ast.walk(s) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)} - set(
            self.scope
        )

    def unrolls(self, node: ast.For, kind: Kind, first: int, introduced: set[str]) -> bool:
        """Whether to unroll a loop whose trip count comes from known parameters (a law's loop
        over the joints): when its first iteration, the counter a constant, fixes entries of
        known parameters that the loop with a run-time counter does not (each joint's own
        structure: then each iteration's calls are specialised, as the joint's law)."""
        if any(isinstance(n, ast.Break | ast.Continue) for s in node.body for n in ast.walk(s)):
            return False

        def trial(value: int | None) -> set[Entry]:
            saved = (
                dict(self.scope),
                set(self.names.taken),
                copy.deepcopy(self.learned),
                dict(self.declared),
                self.writes,
                self.terminated,
                list(self.outputs),
                list(self.specialised),
                self.last_line,
            )
            requested = set(self.program.requests)
            self.program.requests = set()
            try:
                with self.nested():
                    if value is None:
                        counter = self.names.fresh("trial")
                        name = node.target.id  # type: ignore[attr-defined]
                        for n in introduced:
                            self.scope.pop(n, None)
                        self.scope[name] = Local(ScalarValue(kind, Var(counter), nonneg=True), counter)
                        self.block(node.body)
                    else:
                        self.iteration(node, kind, value, introduced)
                return set(self.program.requests)
            finally:
                self.program.requests |= requested
                (
                    self.scope,
                    self.names.taken,
                    self.learned,
                    self.declared,
                    self.writes,
                    self.terminated,
                    self.outputs,
                    self.specialised,
                    self.last_line,
                ) = saved

        return bool(trial(first) - trial(None))

    def invariant(self, code: Expr, node: ast.For, role: str, kind: Kind = Kind.INT) -> Expr:
        """`code` if the loop's body cannot change it, else a constant holding it (Python
        evaluates the bounds of a loop once)."""
        stored = {n.id for s in node.body for n in ast.walk(s) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)}
        stored |= {
            a.target.id for s in node.body for a in ast.walk(s) if isinstance(a, ast.AugAssign) and isinstance(a.target, ast.Name)
        }
        changed = {self.scope[n].cname for n in stored if n in self.scope}
        codes = list(walk_expr(code))
        if not any(isinstance(e, Var) and e.name in changed for e in codes) and not any(
            isinstance(e, Index | Call) for e in codes
        ):
            return code
        name = self.names.fresh(f"{node.target.id}_{role}")  # type: ignore[attr-defined]
        self.emit(Decl(name, Scalar(kind), code, const=True))
        return Var(name)

    def for_elements(self, node: ast.For, array: ArrayValue, comment: str) -> None:
        name = node.target.id  # type: ignore[attr-defined]
        index = self.names.fresh(f"{name}_index")
        element: Value
        if array.ndim == 1:
            element = ScalarValue(array.kind, Index(array.data, Var(index)))  # the index counts from 0 up
        else:
            cols = array.shape[1]
            element = array.view(Bin("+", array.data, Bin("*", Var(index), cols.code)), (cols,), None, row=True)
        extent = array.shape[0]
        stop = extent.code if extent.static is not None or is_named(extent.code) else self.invariant(extent.code, node, "count")
        with self.nested() as body:
            self.element_variable(name, element, node, body)
            self.block(node.body)
        self.emit(For(index, Kind.INT, Lit("0"), Bin("<", Var(index), stop), Do(Un("++", Var(index))), body, True, comment))

    def element_variable(self, name: str, element: Value, node: ast.For, body: list[Stmt]) -> None:
        if name in self.facts.loop_only and isinstance(element, ScalarValue):
            cname = self.names.fresh(name)
            self.scope[name] = Local(ScalarValue(element.kind, Var(cname)), cname)
            body.append(Decl(cname, Scalar(element.kind), element.code, const=True))
        else:
            self.bind(name, element, node)

    def for_items(self, node: ast.For, value: TupleValue, comment: str) -> None:
        items = value.items
        if not items or not all(isinstance(item, ScalarValue) for item in items):
            raise self.refuse(
                node.iter,
                "a loop over a tuple that is not of numbers",
                "numba needs literal_unroll for that: write the items out",
            )
        kind = items[0].kind  # type: ignore[union-attr]
        for item in items[1:]:
            kind = semantics.unify(kind, item.kind)  # type: ignore[union-attr]
        name = node.target.id  # type: ignore[attr-defined]
        holder = self.names.fresh(f"{name}_items")
        self.emit(ArrayDecl(holder, kind, tuple(semantics.convert(item.operand, kind).code for item in items)))  # type: ignore[union-attr]
        index = self.names.fresh(f"{name}_index")
        with self.nested() as body:
            self.element_variable(name, ScalarValue(kind, Index(Var(holder), Var(index))), node, body)
            self.block(node.body)
        self.emit(
            For(
                index,
                Kind.INT,
                Lit("0"),
                Bin("<", Var(index), Lit(str(len(items)))),
                Do(Un("++", Var(index))),
                body,
                True,
                comment,
            )
        )

    # --- expressions ----------------------------------------------------------------------

    def scalar(self, node: ast.expr) -> ScalarValue:
        return self.as_scalar(self.expr(node), node)

    def as_scalar(self, value: Value, node: ast.expr) -> ScalarValue:
        if not isinstance(value, ScalarValue):
            raise self.refuse(
                node, f"{describe(value)} where a number is needed", "array expressions allocate: write an element loop"
            )
        return value

    def expr(self, node: ast.expr) -> Value:
        with self.located(node):
            value = self.expression(node)
        if isinstance(value, Claimed):
            return value.value
        return value

    def expression(self, node: ast.expr) -> Value:
        if isinstance(node, ast.Constant):
            return self.constant(node)
        if isinstance(node, ast.Name):
            return self.name_value(node.id, node)
        if isinstance(node, ast.BinOp):
            op = OPERATORS.get(type(node.op))
            if op is None:
                raise self.refuse(node, f"the operator {type(node.op).__name__}", "not in the subset")
            left, right = self.scalar(node.left), self.scalar(node.right)
            result = semantics.binary(op, left.operand, right.operand, self.program.literals)
            operator_ = op
            known = refolded(left, right, result, lambda a, b: semantics.binary(operator_, a, b, self.program.literals))
            both = left.non_negative and right.non_negative
            nonneg = (op in ("+", "*", "//", "%", ">>", "|", "^") and both) or (
                op == "&" and (left.non_negative or right.non_negative)
            )
            return ScalarValue(result.kind, result.code, result.const, known, nonneg and result.kind != Kind.REAL)
        if isinstance(node, ast.UnaryOp):
            operand = self.scalar(node.operand)
            op = UNARY[type(node.op)]
            result = semantics.unary(op, operand.operand)
            known = refolded(operand, None, result, lambda a, _: semantics.unary(op, a))
            return ScalarValue(result.kind, result.code, result.const, known)
        if isinstance(node, ast.Compare):
            return self.comparison(node)
        if isinstance(node, ast.BoolOp):
            return self.boolean(node)
        if isinstance(node, ast.IfExp):
            test = self.condition(node.test)
            if test.const is not None:
                return self.expr(node.body if test.const else node.orelse)
            self.lazy += 1
            try:
                then_value, other_value = self.expr(node.body), self.expr(node.orelse)
            finally:
                self.lazy -= 1
            if isinstance(then_value, ArrayValue) and isinstance(other_value, ArrayValue):
                return self.select_array(node, test, then_value, other_value)
            then, other = (self.as_scalar(v, n) for v, n in ((then_value, node.body), (other_value, node.orelse)))
            result = semantics.select(test.operand, then.operand, other.operand)
            return ScalarValue(result.kind, result.code, result.const)
        if isinstance(node, ast.Call):
            called = self.call(node)
            return called.value if isinstance(called, Claimed) else called
        if isinstance(node, ast.Subscript):
            return self.subscript(node)
        if isinstance(node, ast.Attribute):
            return self.attribute(node)
        if isinstance(node, ast.Tuple):
            return TupleValue(tuple(self.expr(e) for e in node.elts))
        raise self.refuse(node, construct(node), why(node))

    def constant(self, node: ast.Constant) -> Value:
        value = node.value
        if value is None:
            return NoneValue()
        kind = kind_of_value(value)
        if kind is None:
            raise self.refuse(
                node, f"the constant {value!r}", "kernels compute with numbers (no strings, bytes or complex numbers)"
            )
        operand = self.program.literals.of(value, kind)  # type: ignore[arg-type]
        return ScalarValue(operand.kind, operand.code, operand.const)

    def name_value(self, name: str, node: ast.AST) -> Value:
        local = self.scope.get(name)
        if local is not None:
            value = local.value
            if isinstance(value, ScalarValue) and value.const is None and value.known is not None:
                baked = self.program.baked_value(value.known)
                if baked is not None:
                    return ScalarValue(value.kind, value.code, baked)
            return value
        if name in self.facts.stores:
            raise self.refuse(
                node, f"the name {name}, read before it is assigned", "assign it first (Python would raise UnboundLocalError)"
            )
        where, obj = self.source.lookup(name)
        if not where:
            raise self.refuse(node, f"the unknown name {name}", "it is not a local, a closure cell, a global or a builtin")
        if where == "closure" and kind_of_value(obj) is not None:
            return self.literal(obj)  # a number captured by a closure is a constant of this function
        return self.program.global_value(name, obj, self.source, lambda c, w: self.refuse(node, c, w))

    def literal(self, obj: object) -> ScalarValue:
        operand = self.program.literals.of(obj, kind_of_value(obj))  # type: ignore[arg-type]
        return ScalarValue(operand.kind, operand.code, operand.const)

    def comparison(self, node: ast.Compare) -> ScalarValue:
        operands = [self.scalar(node.left), *(self.scalar(c) for c in node.comparators)]
        parts: list[ScalarValue] = []
        for i, op_node in enumerate(node.ops):
            op = COMPARISONS.get(type(op_node))
            if op is None:
                raise self.refuse(node, f"the comparison {type(op_node).__name__}", "compare numbers with < <= > >= == !=")
            left, right = operands[i], operands[i + 1]
            if i > 0 and has_call(left.code):
                raise self.refuse(node, "a chained comparison whose middle term calls a function", "assign it to a name first")
            result = semantics.compare(op, left.operand, right.operand)
            parts.append(
                ScalarValue(
                    Kind.BOOL,
                    result.code,
                    result.const,
                    refolded(left, right, result, comparer(op)),
                )
            )
        if len(parts) == 1:
            return parts[0]
        return self.combined("and", parts)

    def combined(self, op: str, values: list[ScalarValue]) -> ScalarValue:
        """`and`/`or` of translated bools, known values folded where they decide the result."""
        result = semantics.logical(op, [v.operand for v in values])
        if all(v.const is not None or v.known is not None for v in values) and result.const is None:
            folded = semantics.logical(op, [Operand(v.kind, v.code, value_of(v)) for v in values]).const
            entries: frozenset[Entry] = frozenset[Entry]().union(*(entries_of(v) for v in values))
            return ScalarValue(Kind.BOOL, result.code, None, None if folded is None else Known(folded, entries))
        return ScalarValue(Kind.BOOL, result.code, result.const)

    def boolean(self, node: ast.BoolOp) -> ScalarValue:
        op = "and" if isinstance(node.op, ast.And) else "or"
        first = self.scalar(node.values[0])
        values = [first]
        self.lazy += 1
        try:
            for value_node in node.values[1:]:
                last = values[-1]
                if last.const is not None and (bool(last.const) is (op == "or")):
                    break  # decided at generation: the rest is neither evaluated nor translated
                values.append(self.scalar(value_node))
        finally:
            self.lazy -= 1
        with self.located(node):
            live = [v for v in values if v.const is None]
            decided = [v for v in values if v.const is not None]
            if any(bool(v.const) is (op == "or") for v in decided):
                return ScalarValue(Kind.BOOL, Lit("1" if op == "or" else "0"), op == "or")
            if not live:
                return ScalarValue(Kind.BOOL, Lit("1" if op == "and" else "0"), op == "and")
            return self.combined(op, live)

    def attribute(self, node: ast.Attribute) -> Value:
        base = self.expr(node.value)
        if isinstance(base, ModuleValue):
            if not hasattr(base.module, node.attr):
                raise self.refuse(node, f"{base.module.__name__}.{node.attr}", "the module has no such attribute")
            return self.program.global_value(
                f"{base.module.__name__}.{node.attr}",
                getattr(base.module, node.attr),
                self.source,
                lambda c, w: self.refuse(node, c, w),
            )
        if isinstance(base, ArrayValue):
            if node.attr == "size":
                extent = base.size
                return ScalarValue(Kind.INT, extent.code, extent.static, nonneg=True)
            if node.attr == "shape":
                return TupleValue(tuple(ScalarValue(Kind.INT, e.code, e.static, nonneg=True) for e in base.shape))
            if node.attr == "ndim":
                return ScalarValue(Kind.INT, Lit(str(base.ndim)), base.ndim)
            raise self.refuse(
                node, f"the array attribute .{node.attr}", "kernels read .size, .shape and .ndim of arrays (methods allocate)"
            )
        raise self.refuse(node, f"the attribute .{node.attr} of {describe(base)}", "kernels read numbers and arrays, not objects")

    def subscript(self, node: ast.Subscript) -> Value:
        base = self.expr(node.value)
        if isinstance(base, TupleValue):
            if isinstance(node.slice, ast.Slice):
                raise self.refuse(node, "a slice of a tuple", "index tuples with constants")
            at = self.static(self.scalar(node.slice))
            if at is None:
                raise self.refuse(
                    node,
                    "a tuple indexed at run time",
                    "index tuples with constants (or make it a module-level tuple of numbers)",
                )
            return base.items[int(at)]
        if isinstance(base, ConstArrayValue):
            index = self.wrapped(self.index(node.slice, node), Extent.fixed(len(base.values)))
            at = self.static(index)
            code = Index(Const(base.name), index.code)
            return ScalarValue(base.kind, code, None if at is None else base.values[int(at)])
        if not isinstance(base, ArrayValue):
            raise self.refuse(node, f"indexing {describe(base)}", "index arrays, tuples and module-level tuples of numbers")
        self.reads_before = True
        if isinstance(node.slice, ast.Slice):
            return self.slice(base, node.slice, node)
        if base.ndim == 2 and not isinstance(node.slice, ast.Tuple):
            row = self.wrapped(self.index(node.slice, node), base.shape[0])
            cols = base.shape[1]
            offset = None if cols.static is None or row.const is None else int(row.const) * cols.static
            return base.view(offset_of(base.data, Bin("*", row.code, cols.code)), (cols,), offset, row=True)
        return self.element_value(base, node)

    def select_array(self, node: ast.IfExp, test: ScalarValue, then: ArrayValue, other: ArrayValue) -> ArrayValue:
        """`then if test else other` of two arrays of one type: the pointer (and the sizes)
        selected at run time; written through, it writes both arms."""
        if then.ndim != other.ndim or then.kind != other.kind:
            raise self.refuse(node, "a conditional expression of arrays of different types", "both arms need one type")
        shape = tuple(
            a if a.static is not None and a.static == b.static else Extent(Cond(test.code, a.code, b.code))
            for a, b in zip(then.shape, other.shape, strict=True)
        )
        pointer = self.program.node(f"{self.source.name}.select")
        self.program.edge(pointer, then.node)
        self.program.edge(pointer, other.node)
        contents = then.contents if then.contents == other.contents else None
        return ArrayValue(then.ndim, Cond(test.code, then.data, other.data), shape, pointer, contents, then.kind)

    def index(self, node: ast.expr, where: ast.AST) -> ScalarValue:
        value = self.expr(node)
        if isinstance(value, ArrayValue):
            raise self.refuse(where, "fancy indexing (an array of indices)", "it allocates a new array: loop over the indices")
        if not isinstance(value, ScalarValue):
            raise self.refuse(where, f"an index that is {describe(value)}", "indices are integers")
        self.check_index(value, where)
        return value

    def check_index(self, index: ScalarValue, node: ast.AST) -> None:
        if not (index.kind.integer or index.kind == Kind.BOOL):
            raise self.refuse(node, f"an index of type {index.kind.value}", "indices are integers (int() of a float truncates)")

    def wrapped(self, index: ScalarValue, extent: Extent) -> ScalarValue:
        """An index as numba takes it: a negative one counted from the end, as in Python (rule
        wrap_index), checked at run time unless the index is >= 0 for certain."""
        if index.const is not None and int(index.const) < 0:
            if extent.static is not None:
                at = extent.static + int(index.const)
                return ScalarValue(Kind.INT, Lit(str(at)), at, nonneg=at >= 0)
            return ScalarValue(Kind.INT, Bin("+", extent.code, index.code))
        if index.non_negative:
            return index
        kind = semantics.widened(index.kind)
        size = semantics.convert(Operand(Kind.INT, extent.code, extent.static), kind)
        code = Helper("wrap_index", kind, (semantics.convert(index.operand, kind).code, size.code))
        return ScalarValue(kind, code, index.const)

    def element(self, node: ast.Subscript) -> tuple[ArrayValue, Expr, int | None]:
        """(the array, the C index, the static index) of `a[i]` or `m[i, j]`."""
        base = self.expr(node.value)
        if not isinstance(base, ArrayValue):
            raise self.refuse(node, f"storing into {describe(base)}", "store into array elements")
        if isinstance(node.slice, ast.Slice):
            raise self.refuse(node, "slice assignment (a[i:j] = ...)", "it copies arrays: write an element loop")
        if base.ndim == 2 and not isinstance(node.slice, ast.Tuple):
            raise self.refuse(node, "storing a matrix row as a whole", "store elements m[i, j]")
        index, at = self.element_index(base, node)
        return base, index, at

    def element_index(self, base: ArrayValue, node: ast.Subscript) -> tuple[Expr, int | None]:
        if base.ndim == 2:
            if (
                not isinstance(node.slice, ast.Tuple)
                or len(node.slice.elts) != 2
                or any(isinstance(e, ast.Slice) for e in node.slice.elts)
            ):
                raise self.refuse(node, "this index of a matrix", "index a matrix by [i, j] or take a row [i]")
            rows, cols = base.shape
            i = self.wrapped(self.index(node.slice.elts[0], node), rows)
            j = self.wrapped(self.index(node.slice.elts[1], node), cols)
            at = None if i.const is None or j.const is None or cols.static is None else int(i.const) * cols.static + int(j.const)
            return Bin("+", Bin("*", i.code, cols.code), j.code), at
        if isinstance(node.slice, ast.Tuple):
            raise self.refuse(node, "a vector indexed by a tuple", "index a vector by one integer")
        index = self.wrapped(self.index(node.slice, node), base.shape[0])
        return index.code, None if index.const is None else int(index.const)

    def element_value(self, base: ArrayValue, node: ast.Subscript) -> ScalarValue:
        index, at = self.element_index(base, node)
        code = Index(base.data, index)
        if at is not None and base.contents is not None:
            known = base.contents.read(at)
            if known is not None:
                baked = self.program.baked_value(known)
                if baked is not None:  # fixed in the C: the program does not read it
                    self.program.requests |= known.entries
                    return ScalarValue(base.kind, self.program.literals.of(baked, base.kind).code, baked, known)
                return ScalarValue(base.kind, code, None, known)
        return ScalarValue(base.kind, code)

    def slice(self, base: ArrayValue, part: ast.Slice, node: ast.Subscript) -> ArrayValue:
        if base.ndim != 1:
            raise self.refuse(node, "a slice of a matrix", "take a row m[i] and slice it")
        if part.step is not None and self.static(self.scalar(part.step)) != 1:
            raise self.refuse(node, "a slice with a step", "views have unit steps (a strided view is not a pointer)")
        extent = base.shape[0]
        lower = (
            self.wrapped(self.index(part.lower, node), extent) if part.lower is not None else ScalarValue(Kind.INT, Lit("0"), 0)
        )
        upper = (
            self.wrapped(self.index(part.upper, node), extent)
            if part.upper is not None
            else ScalarValue(Kind.INT, extent.code, extent.static)
        )
        lower = ScalarValue(Kind.INT, semantics.convert(lower.operand, Kind.INT).code, lower.const)
        upper = ScalarValue(Kind.INT, semantics.convert(upper.operand, Kind.INT).code, upper.const)
        static = None if lower.const is None or upper.const is None else max(int(upper.const) - int(lower.const), 0)
        size = Extent(difference(upper.code, lower.code), static)
        data = base.data if lower.const == 0 else offset_of(base.data, lower.code)
        return base.view(data, (size,), None if lower.const is None else int(lower.const))

    # --- calls ----------------------------------------------------------------------------

    def call(
        self, node: ast.expr, destination: ast.expr | None = None, outermost: bool = False, statement: bool = False
    ) -> Value | Claimed:
        if not isinstance(node, ast.Call):
            return self.expr(node)
        with self.located(node):
            reads_before = self.reads_before
            function = self.expr(node.func)
            if isinstance(function, BuiltinValue):
                if node.keywords:
                    raise self.refuse(node, f"keyword arguments to {function.name}", "pass them by position")
                return self.builtin(function, node)
            if isinstance(function, FunctionValue):
                return self.call_kernel(function, node, destination, outermost, statement, reads_before)
            raise self.refuse(
                node, f"calling {describe(function)}", "call kernels, and the numpy and math functions of the subset"
            )

    def arguments(self, function: FunctionValue, node: ast.Call) -> list[Value]:
        target = python_function(function.target)
        code = target.__code__
        names = list(code.co_varnames[: code.co_argcount])
        values: list[Value | None] = [None] * len(names)
        for i, arg in enumerate(node.args):
            if isinstance(arg, ast.Starred):
                raise self.refuse(node, "*arguments", "pass the arguments one by one")
            if i >= len(names):
                raise self.refuse(node, f"{len(node.args)} arguments to {target.__qualname__}", f"it takes {len(names)}")
            values[i] = self.expr(arg)
        for keyword in node.keywords:
            if keyword.arg is None or keyword.arg not in names:
                raise self.refuse(node, f"the keyword argument {keyword.arg}", f"{target.__qualname__} takes {', '.join(names)}")
            values[names.index(keyword.arg)] = self.expr(keyword.value)
        defaults = target.__defaults__ or ()
        for i, name in enumerate(names):
            if values[i] is None:
                d = i - (len(names) - len(defaults))
                if d < 0:
                    raise self.refuse(node, f"a call of {target.__qualname__} without {name}", "give every argument")
                default = defaults[d]
                values[i] = (
                    self.literal(default)
                    if kind_of_value(default) is not None
                    else self.program.global_value(name, default, self.source, lambda c, w: self.refuse(node, c, w))
                )
        return values  # type: ignore[return-value]

    def call_kernel(
        self,
        function: FunctionValue,
        node: ast.Call,
        destination: ast.expr | None,
        outermost: bool,
        statement: bool,
        reads_before: bool,
    ) -> Value | Claimed:
        arguments = self.arguments(function, node)
        callee = self.program.call(function.target, arguments, lambda c, w: self.refuse(node, c, w))
        folded = callee.folded()
        if folded is not None:
            values = iter(ScalarValue(v.kind, self.program.literals.of(v.const, v.kind).code, v.const) for v in folded)  # type: ignore[arg-type]
            return rebuild(callee.returns, values)  # type: ignore[arg-type]
        if callee.writes:
            self.writes = True
            if not outermost and (reads_before or self.lazy):
                raise self.refuse(
                    node,
                    f"a call of {callee.source.name}, which writes arrays, inside a larger expression",
                    "call it in a statement of its own (C does not keep Python's order of evaluation there)",
                )
        self.reads_before = True
        c_args: list[Expr] = []
        for param in callee.params:
            c_args.append(argument_code(arguments, param.path))
            if isinstance(param.ctype, Pointer):
                source = component(arguments, param.path)
                assert isinstance(source, ArrayValue)
                self.program.edge(param.ctype.node, source.node)
        if callee.returns is None:
            if not statement:
                raise self.refuse(node, f"the value of {callee.source.name}, which returns nothing", "call it as a statement")
            self.emit(Do(Call(callee, tuple(c_args))))
            return NoneValue()
        if isinstance(callee.returns, ScalarReturn):
            value = ScalarValue(callee.returns.kind, Call(callee, tuple(c_args)), callee.returns.const, callee.returns.known)
            if callee.writes and not outermost:
                name = self.names.fresh(f"{callee.source.name}_result")
                self.emit(Decl(name, Scalar(value.kind), value.code, const=True))
                return ScalarValue(value.kind, Var(name), value.const, value.known)
            return value
        if self.lazy:
            raise self.refuse(
                node,
                f"a call of {callee.source.name}, which returns a tuple, inside and/or, a conditional or a while condition",
                "call it before, in a statement",
            )
        return self.call_with_outputs(callee, c_args, arguments, destination)

    def call_with_outputs(
        self, callee: Specialisation, c_args: list[Expr], arguments: list[Value], destination: ast.expr | None
    ) -> Value | Claimed:
        """A call whose results come back through out-parameters: its own variables (or the
        variables it is assigned to) receive them, in a statement before the current one."""
        shape = callee.returns
        assert shape is not None
        targets = destination_names(destination, shape)
        leaves = dict(leaves_of(shape))
        values: dict[tuple[int, ...], Value] = {}
        claimed: set[tuple[int, ...]] = set()
        out_args: list[Expr] = []
        arrays: dict[tuple[int, ...], Received] = {}
        for output in callee.outputs:
            leaf = leaves[output.leaf]
            target = targets.get(output.leaf)
            if output.part == "value":
                assert isinstance(leaf, ScalarReturn)
                cname = self.claim_scalar(target, leaf) if target else None
                if cname is None or target is None:
                    cname = self.names.fresh(f"{output.name.removesuffix('_out')}")
                    self.emit(Decl(cname, Scalar(leaf.kind)))
                    values[output.leaf] = ScalarValue(leaf.kind, Var(cname), leaf.const, leaf.known)
                else:
                    claimed.add(output.leaf)
                    values[output.leaf] = self.scope[target].value
                out_args.append(AddressOf(Var(cname)))
            elif output.part == "data":
                assert isinstance(leaf, ArrayReturn) and isinstance(output.ctype, OutPointer)
                cname = self.names.fresh(target or output.name.removesuffix("_out"))
                node = self.program.node(f"{self.source.name}.{cname}")
                self.program.edge(node, output.ctype.pointer.node)
                self.program.edge(output.ctype.pointer.node, node)
                self.emit(Decl(cname, Pointer(leaf.kind, node)))
                out_args.append(AddressOf(Var(cname)))
                arrays[output.leaf] = Received(cname, node, {})
            else:
                assert isinstance(output.part, tuple)
                received = arrays[output.leaf]
                cname = self.names.fresh(f"{received.data}_extent{output.part[1]}")
                self.emit(Decl(cname, Scalar(Kind.INT)))
                out_args.append(AddressOf(Var(cname)))
                received.extents[output.part[1]] = cname
        self.emit(Do(Call(callee, tuple(c_args + out_args))))
        for at, received in arrays.items():
            leaf = leaves[at]
            assert isinstance(leaf, ArrayReturn)
            shape_of = tuple(
                Extent.fixed(size) if size is not None else Extent(Var(received.extents[d])) for d, size in enumerate(leaf.static)
            )
            value = ArrayValue(leaf.ndim, Var(received.data), shape_of, received.node, leaf.contents, leaf.kind)
            if leaf.provenance is not None:
                source = component(arguments, leaf.provenance[0])
                if isinstance(source, ArrayValue):
                    view = source.view(value.data, shape_of, leaf.provenance[1])
                    value = ArrayValue(leaf.ndim, value.data, shape_of, received.node, view.contents, leaf.kind, view.origin)
            values[at] = value
        result = rebuild_at(shape, values)
        if claimed and not isinstance(shape, TupleReturn):
            return Claimed(result)
        if claimed and isinstance(result, TupleValue):
            items: list[object] = [Claimed(item) if (i,) in claimed else item for i, item in enumerate(result.items)]
            return TupleValue(tuple(items))  # type: ignore[arg-type]
        return result

    def claim_scalar(self, name: str, leaf: ScalarReturn) -> str | None:
        """The C variable of the target `name` when the call can write into it directly: a new
        name assigned once (declared here), or an existing variable of the very kind."""
        local = self.scope.get(name)
        if local is None:
            if self.plan.kinds.get(name, leaf.kind) != leaf.kind or name in self.facts.loop_only:
                return None
            once = self.facts.once(name)
            cname = self.names.fresh(name)
            self.learned.kinds[name] = leaf.kind
            self.learned.nonneg[name] = False
            self.declared[cname] = Scalar(leaf.kind)
            self.scope[name] = Local(
                ScalarValue(leaf.kind, Var(cname), leaf.const if once else None, leaf.known if once else None), cname
            )
            return cname
        value = local.value
        if (
            isinstance(value, ScalarValue)
            and local.cname
            and value.kind == leaf.kind
            and self.plan.kinds.get(name, value.kind) == leaf.kind
        ):
            self.learned.kinds[name] = semantics.unify(self.learned.kinds.get(name, leaf.kind), leaf.kind)
            self.learned.nonneg[name] = False
            return local.cname
        return None

    def builtin(self, function: BuiltinValue, node: ast.Call) -> Value:
        name = function.name
        if name == "len":
            if len(node.args) != 1:
                raise self.refuse(node, "len() with these arguments", "len(array)")
            value = self.expr(node.args[0])
            if isinstance(value, ArrayValue):
                extent = value.shape[0]
                return ScalarValue(Kind.INT, extent.code, extent.static, nonneg=True)
            if isinstance(value, TupleValue | ConstArrayValue):
                size = len(value.items) if isinstance(value, TupleValue) else len(value.values)
                return ScalarValue(Kind.INT, Lit(str(size)), size)
            raise self.refuse(node, f"len() of {describe(value)}", "len() of arrays and tuples")
        args = [self.scalar(a) for a in node.args]
        result = apply_builtin(function, [a.operand for a in args], self.program.literals)
        if name == "int" and args and args[0].known is not None:
            # a size or a count read from known contents: baked (and so its entries are noted)
            fixed = result.const if result.const is not None else self.static(args[0])
            const = None if fixed is None else semantics.convert(Operand(args[0].kind, args[0].code, fixed), Kind.INT).const
            if const is not None:
                return ScalarValue(Kind.INT, result.code, const, Known(const, args[0].known.entries), int(const) >= 0)
        known = None
        if result.const is None and args and all(value_of(a) is not None for a in args) and any(a.known for a in args):
            try:
                folded = apply_builtin(
                    function, [Operand(a.kind, a.code, value_of(a)) for a in args], self.program.literals
                ).const
            except (Unsupported, ValueError, OverflowError, TypeError):
                folded = None
            if folded is not None:
                known = Known(folded, frozenset[Entry]().union(*(entries_of(a) for a in args)))
        nonneg = (
            (name == "abs")
            or (name == "max" and any(a.non_negative for a in args))
            or (name == "min" and all(a.non_negative for a in args))
        )
        return ScalarValue(result.kind, result.code, result.const, known, nonneg and result.kind != Kind.REAL)


def apply_builtin(function: BuiltinValue, operands: list[Operand], literals: Literals) -> Operand:
    """A builtin, numpy or math function of numbers (semantics' rules)."""
    name = function.name
    if name in ("min", "max"):
        return semantics.minmax(name, operands)
    if name == "abs":
        return semantics.absolute(only(operands, name))
    if name == "sign":
        return semantics.sign(only(operands, name))
    if name in ("isfinite", "isnan", "isinf"):
        return semantics.classify(name, only(operands, name))
    if name in ("math.floor", "math.ceil", "math.trunc", "np.floor", "np.ceil", "np.trunc"):
        return semantics.rounding(name.split(".")[1], only(operands, name), name.startswith("math."))
    if name == "copysign":
        if len(operands) != 2:
            raise Unsupported("copysign with these arguments", "copysign(a, b)")
        return semantics.copysign(*operands)
    if name == "power":
        if len(operands) != 2:
            raise Unsupported("power with these arguments", "power(a, b)")
        return semantics.power(operands[0], operands[1], literals)
    if name == "int":
        return semantics.convert(only(operands, name), Kind.INT)
    if name in ("float", "bool"):
        return semantics.convert(only(operands, name), Kind.REAL if name == "float" else Kind.BOOL)
    if name.startswith("kind:"):
        return semantics.convert(only(operands, name), Kind(name.split(":")[1]))
    if name.startswith("math:"):
        return semantics.call_math(function.target, operands)
    raise Unsupported(f"the function {name}", "not in the subset")


def only(operands: list[Operand], name: str) -> Operand:
    if len(operands) != 1:
        raise Unsupported(f"{name} of {len(operands)} arguments", "it takes one")
    return operands[0]


def refolded(
    a: ScalarValue, b: ScalarValue | None, result: Operand, operation: Callable[[Operand, Operand], Operand]
) -> Known | None:
    """The known value of an operation on known (or constant) operands, else None."""
    values = [a] if b is None else [a, b]
    if result.const is not None or not all(value_of(v) is not None for v in values) or not any(v.known for v in values):
        return None
    try:
        operands = [Operand(v.kind, v.code, value_of(v)) for v in values]
        folded = operation(operands[0], operands[1] if b is not None else operands[0]).const
    except (Unsupported, ZeroDivisionError, OverflowError, ValueError):
        return None
    return None if folded is None else Known(folded, frozenset[Entry]().union(*(entries_of(v) for v in values)))


def comparer(op: str) -> Callable[[Operand, Operand], Operand]:
    """The comparison `op` of two operands."""
    return lambda a, b: semantics.compare(op, a, b)


def value_of(value: ScalarValue) -> Number | None:
    if value.const is not None:
        return value.const
    return None if value.known is None else value.known.value


def entries_of(value: ScalarValue) -> frozenset[Entry]:
    return frozenset() if value.known is None else value.known.entries


def rebuild(shape: ReturnShape, values: Iterator[Value]) -> Value:
    if isinstance(shape, TupleReturn):
        return TupleValue(tuple(rebuild(item, values) for item in shape.items))
    return next(values)


def rebuild_at(shape: ReturnShape, values: dict[tuple[int, ...], Value], at: tuple[int, ...] = ()) -> Value:
    if isinstance(shape, TupleReturn):
        return TupleValue(tuple(rebuild_at(item, values, (*at, i)) for i, item in enumerate(shape.items)))
    return values[at]


def destination_names(destination: ast.expr | None, shape: ReturnShape) -> dict[tuple[int, ...], str]:
    """leaf -> the plain name a call's result is assigned to (`a, b = f(...)`, `a = f(...)`)."""
    if isinstance(destination, ast.Name) and not isinstance(shape, TupleReturn):
        return {(): destination.id}
    if (
        isinstance(destination, ast.Tuple | ast.List)
        and isinstance(shape, TupleReturn)
        and len(destination.elts) == len(shape.items)
    ):
        names = [e.id for e in destination.elts if isinstance(e, ast.Name)]
        return {
            (i,): e.id
            for i, e in enumerate(destination.elts)
            if isinstance(e, ast.Name) and names.count(e.id) == 1 and not isinstance(shape.items[i], TupleReturn)
        }
    return {}


def leaf_of(value: Value, leaf: tuple[int, ...]) -> Value:
    for i in leaf:
        assert isinstance(value, TupleValue)
        value = value.items[i]
    if isinstance(value, Claimed):
        return value.value
    return value


def unify_shapes(a: ReturnShape, b: ReturnShape, refuse: Refuse) -> ReturnShape:
    """The shape of a function's returns: kinds unified, constants kept where all agree."""
    if isinstance(a, ScalarReturn) and isinstance(b, ScalarReturn):
        same = a.const is not None and b.const is not None and same_number(a.const, b.const)
        return ScalarReturn(semantics.unify(a.kind, b.kind), a.const if same else None, a.known if a.known == b.known else None)
    if isinstance(a, ArrayReturn) and isinstance(b, ArrayReturn) and a.ndim == b.ndim:
        static = tuple(x if x == y else None for x, y in zip(a.static, b.static, strict=True))
        return ArrayReturn(
            a.ndim,
            a.kind,
            static,
            a.provenance if a.provenance == b.provenance else None,
            a.contents if a.contents == b.contents else None,
        )
    if isinstance(a, TupleReturn) and isinstance(b, TupleReturn) and len(a.items) == len(b.items):
        return TupleReturn(tuple(unify_shapes(x, y, refuse) for x, y in zip(a.items, b.items, strict=True)))
    raise refuse("returns of different shapes", "every return of a kernel gives the same kinds of values")


def same_number(a: Number, b: Number) -> bool:
    if isinstance(a, float) or isinstance(b, float):
        return np.float64(a).tobytes() == np.float64(b).tobytes()
    return a == b


def offset_of(data: Expr, offset: Expr) -> Expr:
    if isinstance(offset, Lit) and offset.text == "0":
        return data
    return Bin("+", data, offset)


def difference(upper: Expr, lower: Expr) -> Expr:
    if isinstance(lower, Lit) and lower.text == "0":
        return upper
    return Bin("-", upper, lower)


def is_named(code: Expr) -> bool:
    """Whether `code` is made of names and literals only (readable as it is)."""
    return all(isinstance(e, Var | Const | Lit | Bin | Un) for e in walk_expr(code))


def has_call(code: Expr) -> bool:
    return any(isinstance(e, Call) for e in walk_expr(code))


def has_effect(code: Expr) -> bool:
    """Whether evaluating `code` calls a transpiled function that writes."""
    return any(isinstance(e, Call) and getattr(e.function, "writes", False) for e in walk_expr(code))


def describe(value: object) -> str:
    if isinstance(value, ArrayValue):
        return f"a {value.ndim}-D array"
    if isinstance(value, ScalarValue):
        return f"a {value.kind.value}"
    if isinstance(value, TupleValue):
        return "a tuple"
    if isinstance(value, FunctionValue):
        return "a function"
    if isinstance(value, ModuleValue):
        return f"the module {value.module.__name__}"
    if isinstance(value, BuiltinValue):
        return f"the function {value.name}"
    if isinstance(value, ConstArrayValue):
        return f"the tuple {value.name}"
    return "None"


def shown(value: Number) -> str:
    return repr(float(value)) if isinstance(value, float) else str(value)


OPERATORS = {
    ast.Add: "+",
    ast.Sub: "-",
    ast.Mult: "*",
    ast.Div: "/",
    ast.FloorDiv: "//",
    ast.Mod: "%",
    ast.Pow: "**",
    ast.BitAnd: "&",
    ast.BitOr: "|",
    ast.BitXor: "^",
    ast.LShift: "<<",
    ast.RShift: ">>",
}
UNARY = {ast.USub: "-", ast.UAdd: "+", ast.Not: "not", ast.Invert: "~"}
COMPARISONS = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!="}

#: The constructs outside the subset: what they are, and why.
REFUSED: dict[type, tuple[str, str]] = {
    ast.Try: ("try", "compiled code cannot catch: a kernel returns a status"),
    ast.Raise: ("raise", "compiled code cannot raise an error that names a value: return a status"),
    ast.Assert: ("assert", "it raises: return a status"),
    ast.With: ("with", "kernels have no context managers"),
    ast.FunctionDef: ("a nested def", "write it as a module-level kernel"),
    ast.Lambda: ("a lambda", "write it as a module-level kernel"),
    ast.Import: ("import", "import at module level"),
    ast.ImportFrom: ("import", "import at module level"),
    ast.Global: ("global", "kernels read globals as constants and write none"),
    ast.Nonlocal: ("nonlocal", "kernels write no closure cells"),
    ast.Delete: ("del", "not in the subset"),
    ast.ListComp: ("a list comprehension", "it allocates a list: write a loop"),
    ast.GeneratorExp: ("a generator expression", "generators are not in the subset: write a loop"),
    ast.DictComp: ("a dict comprehension", "not in the subset"),
    ast.SetComp: ("a set comprehension", "not in the subset"),
    ast.List: ("a list", "it allocates: use a tuple of numbers, or an array from the caller"),
    ast.Dict: ("a dict", "not in the subset"),
    ast.Set: ("a set", "not in the subset"),
    ast.Yield: ("yield", "generators are not in the subset"),
    ast.YieldFrom: ("yield from", "generators are not in the subset"),
    ast.Await: ("await", "not in the subset"),
    ast.JoinedStr: ("an f-string", "kernels compute numbers"),
    ast.NamedExpr: ("an assignment expression (:=)", "assign in a statement"),
    ast.Starred: ("a starred expression", "not in the subset"),
    ast.Match: ("match", "write if/elif"),
    ast.AsyncFunctionDef: ("async def", "not in the subset"),
    ast.ClassDef: ("a class", "not in the subset"),
}


def construct(node: ast.AST) -> str:
    return REFUSED.get(type(node), (type(node).__name__, ""))[0]


def why(node: ast.AST) -> str:
    return REFUSED.get(type(node), ("", ""))[1] or "not in the subset"
