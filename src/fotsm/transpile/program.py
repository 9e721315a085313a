"""A translation unit: the root functions asked for, every kernel they reach, once per
specialisation, and the constants and helpers they use, printed as C99.

    program = Program(DOUBLE, "ctrl")
    law = program.root(model_free_law, [REAL, array(z), array(params, contents=params), ...])
    program.build()
    text = program.text()      # constants, helpers, static functions (callees first)

A specialisation is one kernel for one signature of its arguments: the kinds and constants of
its scalars, the shapes (and known contents) of its arrays, the identity of its functions. A
function argument is bound at generation, so the C calls it directly; a constant argument is a
constant of the callee (LLVM folds it there in numba's code, after inlining: `x ** a` with a
= 0.5 is a square root). Two specialisations whose C is the same are one C function.

Known contents (a root vector given with `contents`, the export's packed parameters) are read
at run time, unless a branch, a size or a count of the code depends on an entry: that entry is
then *baked*, fixed in the C, and the program is translated again with it fixed, until no new
entry is baked (`build`). `baked` lists them.

Whether a pointer is `const` is decided when everything is translated: a pointer is writable
when something is written through it, or through a pointer that takes its value
(`PointerNode.implies`, the edges of `edge`).
"""

from __future__ import annotations

import ast
import math
import types as python_types
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from string import Template

import numpy as np
from numba.extending import is_jitted

from fotsm.errors import TranspileError
from fotsm.transpile import semantics
from fotsm.transpile.cir import (
    ArrayDecl,
    Assign,
    Call,
    Const,
    CType,
    Decl,
    Do,
    Expr,
    For,
    Helper,
    If,
    Lit,
    Names,
    OutPointer,
    Pointer,
    PointerNode,
    Printer,
    Scalar,
    Stmt,
    Var,
    While,
    expressions,
    walk,
    walk_expr,
)
from fotsm.transpile.kinds import C_TYPES, NUMPY_KINDS, Kind, kind_of_value
from fotsm.transpile.precision import Precision
from fotsm.transpile.semantics import CONSTANTS, HELPER_NEEDS, HELPER_RULES, MATH_FUNCTIONS, Literals, Number, helper_template
from fotsm.transpile.source import KernelSource, comment_text, kernel_source, short_path
from fotsm.transpile.translate import Plan, Refuse, Specialisation, Translator
from fotsm.transpile.values import (
    ArrayValue,
    BuiltinValue,
    ConstArrayValue,
    Extent,
    FunctionValue,
    Known,
    ModuleValue,
    Root,
    ScalarValue,
    TupleValue,
    Value,
    signature,
)

#: Builtins of Python that kernels may call, by name.
BUILTINS = {abs: "abs", min: "min", max: "max", int: "int", float: "float", bool: "bool", len: "len"}
#: numpy and math functions of numbers the semantics know besides libm's (`MATH_FUNCTIONS`).
FUNCTIONS: dict[int, str] = {
    id(np.sign): "sign",
    id(np.abs): "abs",
    id(np.absolute): "abs",
    id(np.isfinite): "isfinite",
    id(np.isnan): "isnan",
    id(np.isinf): "isinf",
    id(math.isfinite): "isfinite",
    id(math.isnan): "isnan",
    id(math.isinf): "isinf",
    id(np.floor): "np.floor",
    id(np.ceil): "np.ceil",
    id(np.trunc): "np.trunc",
    id(math.floor): "math.floor",
    id(math.ceil): "math.ceil",
    id(math.trunc): "math.trunc",
    id(math.copysign): "copysign",
    id(np.copysign): "copysign",
    id(math.pow): "power",
    id(np.power): "power",
}
#: Functions refused by name, with why.
ALLOCATING = {
    "empty",
    "zeros",
    "ones",
    "full",
    "empty_like",
    "zeros_like",
    "ones_like",
    "full_like",
    "copy",
    "array",
    "asarray",
    "arange",
    "linspace",
    "concatenate",
    "stack",
}
REDUCING = {
    "sum",
    "prod",
    "dot",
    "max",
    "min",
    "mean",
    "amax",
    "amin",
    "maximum",
    "minimum",
    "argmax",
    "argmin",
    "cumsum",
    "sort",
    "clip",
    "where",
    "all",
    "any",
}


@dataclass(frozen=True)
class Argument:
    """A root function's argument, as `Program.root` takes it: a scalar of a kind (a constant
    when `value` is given), an array (`shape`: static sizes, or None for run-time ones;
    `contents`: known contents, bakeable unless `bakeable` is False), a function, or a tuple."""

    kind: Kind | None = None
    value: Number | None = None
    shape: tuple[int | None, ...] | None = None
    contents: np.ndarray | None = field(default=None, compare=False)
    bakeable: bool | frozenset[int] = True
    function: object = None
    items: tuple[Argument, ...] | None = None
    name: str = ""


def scalar(kind: Kind = Kind.REAL, value: Number | None = None) -> Argument:
    """A scalar argument (a constant when `value` is given)."""
    return Argument(kind=kind, value=value)


def array(
    shape: int | tuple[int | None, ...] | None = None,
    contents: np.ndarray | None = None,
    bakeable: bool | frozenset[int] = True,
    name: str = "",
) -> Argument:
    """A float64 array argument: one dimension of `shape` elements (None: a run-time size), or
    the tuple of its extents; `contents` known (the export's packed vectors), of which the
    entries `bakeable` (all, none, or a set of indices) may be fixed in the C."""
    if shape is None or isinstance(shape, int):
        extents: tuple[int | None, ...] = (shape,)
    else:
        extents = tuple(shape)
    return Argument(shape=extents, contents=contents, bakeable=bakeable, name=name)


def function(target: object) -> Argument:
    """A function argument, bound at generation."""
    return Argument(function=target)


def group(*items: Argument) -> Argument:
    """A tuple argument."""
    return Argument(items=tuple(items))


@dataclass
class RootFunction:
    """A function the program was asked for: its kernel, arguments and specialisation."""

    target: object
    arguments: list[Argument]
    name: str | None
    values: list[Value] = field(default_factory=list)
    spec: Specialisation | None = None

    def parameters(self) -> list[tuple[tuple[object, ...], str]]:
        """(argument path, C name) of the C function's parameters, in order (unused arguments
        are not parameters)."""
        assert self.spec is not None
        return [(param.path, param.name) for param in self.spec.params]

    def writes(self, index: int) -> bool:
        """Whether the function writes through its array argument `index`."""
        assert self.spec is not None
        return any(
            param.path[0] == index and isinstance(param.ctype, Pointer) and param.ctype.node.writable
            for param in self.spec.params
        )


class Program:
    """See the module."""

    def __init__(
        self,
        precision: Precision,
        prefix: str,
        real_name: str | None = None,
        predefined: Mapping[tuple[str, Number], str] | None = None,
        reserved: Sequence[str] = (),
    ) -> None:
        self.precision = precision
        self.prefix = prefix
        self.real_name = real_name or precision.ctype
        self.literals = Literals(precision.literal)
        self.predefined = dict(predefined or {})
        self.roots: list[RootFunction] = []
        self.baked: set[tuple[Root, int]] = set()
        self.pending: set[tuple[Root, int]] = set()
        #: every entry a static value was asked of, baked before or not (`Translator.unrolls`)
        self.requests: set[tuple[Root, int]] = set()
        self.memo: dict[tuple[object, ...], Specialisation] = {}
        self.constants: dict[str, tuple[Number | tuple[Number, ...], Kind, str]] = {}
        self.constant_names: dict[tuple[object, ...], str] = {}
        self.roots_data: list[Root] = []
        self._names: dict[int, str] = {}
        self._reserved = set(reserved)
        self._built = False

    # --- asking --------------------------------------------------------------------------

    def root(self, target: object, arguments: Sequence[Argument], name: str | None = None) -> RootFunction:
        """Ask for `target` called with `arguments` (translated by `build`)."""
        root = RootFunction(target, list(arguments), name)
        self.roots.append(root)
        return root

    def build(self) -> None:
        """Translate every root and what it calls, baking known entries until none is new."""
        for _ in range(64):
            self.memo = {}
            self.constants = {}
            self.constant_names = {}
            self.pending = set()
            for root in self.roots:
                root.values = [self._value(argument, f"{_root_name(root, i)}") for i, argument in enumerate(root.arguments)]
                root.spec = self.call(root.target, root.values, _refuser(root.target))
            if not self.pending - self.baked:
                self._built = True
                return
            self.baked |= self.pending
        raise TranspileError("the baking of known parameters does not settle (64 rounds)")

    def _value(self, argument: Argument, name: str) -> Value:
        if argument.items is not None:
            return TupleValue(tuple(self._value(item, f"{name}_{i}") for i, item in enumerate(argument.items)))
        if argument.function is not None:
            return FunctionValue(argument.function)
        if argument.shape is not None:
            node = PointerNode(name)
            contents = None
            if argument.contents is not None:
                from fotsm.transpile.values import Contents

                root = self._root_data(argument.name or name, argument.contents, argument.bakeable)
                contents = Contents(root, 0)
            shape = tuple(Extent.fixed(s) if s is not None else Extent(Lit("?")) for s in argument.shape)
            return ArrayValue(len(shape), Var(name), shape, node, contents)
        kind = argument.kind or Kind.REAL
        if argument.value is not None:
            operand = self.literals.of(argument.value, kind)
            return ScalarValue(kind, operand.code, operand.const)
        return ScalarValue(kind, Var(name))

    def _root_data(self, name: str, values: np.ndarray, bakeable: bool | frozenset[int]) -> Root:
        for root in self.roots_data:
            same = root.values.shape == np.shape(values) and np.array_equal(
                root.values.view(np.uint64), np.ascontiguousarray(values, dtype=np.float64).view(np.uint64)
            )
            if root.name == name and same and root.bakeable == bakeable:
                return root
        root = Root(name, values, bakeable)
        self.roots_data.append(root)
        return root

    # --- what the translation asks (`ProgramLike`) ---------------------------------------

    def call(self, target: object, arguments: list[Value], refuse: Refuse) -> Specialisation:
        """The specialisation of `target` for `arguments`, translated if new."""
        if not (is_jitted(target) or hasattr(target, "py_func")):  # type: ignore[arg-type]
            name = getattr(target, "__qualname__", repr(target))
            raise refuse(
                f"calling the Python function {name}",
                "it is not compiled by numba: C export translates what numba runs (make it a kernel)",
            )
        source = kernel_source(target)
        key = (id(source.function), tuple(signature(a) for a in arguments))
        spec = self.memo.get(key)
        if spec is not None:
            if not spec.done:
                raise refuse(f"a recursive call of {source.name}", "kernels do not recurse")
            self.requests |= spec.requests
            return spec
        spec = Specialisation(source, arguments, key)
        self.memo[key] = spec
        outer, self.requests = self.requests, set()
        try:
            self._translate(spec)
        finally:
            spec.requests = frozenset(self.requests)
            self.requests = outer | self.requests
        return spec

    def _translate(self, spec: Specialisation) -> None:
        plan = Plan()
        for _ in range(16):
            translator = Translator(self, spec, plan)
            body = translator.run()
            learned = translator.learned
            merged = Plan(
                kinds={n: semantics.unify(plan.kinds.get(n, k), k) for n, k in learned.kinds.items()},
                arrays=learned.arrays,
                returns=learned.returns,
                returns_value=learned.returns_value,
                returns_nothing=learned.returns_nothing,
                return_names=learned.return_names or plan.return_names,
            )
            if merged.same(plan):
                break
            plan = merged
        else:
            raise spec.source.refuse(spec.source.tree, "types that do not settle", "a variable's type keeps changing")
        body = place_declarations(body, translator.declared, self.literals)
        body, used = remove_unused(body)
        spec.params = [p for p in translator.params if p.name in used]
        spec.outputs = translator.outputs
        spec.body = body
        spec.returns = plan.returns
        spec.writes = translator.writes
        spec.specialised = translator.specialised
        spec.done = True

    def bake(self, known: Known) -> bool:
        if not all(root.may_bake(index) for root, index in known.entries):
            return False
        self.requests |= known.entries
        self.pending |= known.entries
        return True

    def baked_value(self, known: Known) -> Number | None:
        entries = known.entries
        if entries and all(entry in self.baked or entry in self.pending for entry in entries):
            return known.value
        return None

    def edge(self, writable: PointerNode, implies: PointerNode) -> None:
        if writable is not implies:
            writable.implies.append(implies)

    def node(self, label: str) -> PointerNode:
        return PointerNode(label)

    def global_value(self, name: str, obj: object, source: KernelSource, refuse: Refuse) -> Value:
        """The value of a global, closure cell, builtin or module attribute named `name`."""
        kind = kind_of_value(obj)
        if kind is not None and not isinstance(obj, np.ndarray):
            return self._number(name, obj, kind, source.function.__module__)  # type: ignore[arg-type]
        if isinstance(obj, tuple):
            kinds = [kind_of_value(item) for item in obj]
            if obj and all(k is not None for k in kinds):
                unified = kinds[0]
                for k in kinds[1:]:
                    unified = semantics.unify(unified, k)  # type: ignore[arg-type]
                values = tuple(semantics.convert(self.literals.of(v, k), unified).const for v, k in zip(obj, kinds, strict=True))  # type: ignore[arg-type]
                cname = self.constant(name, values, unified, source.function.__module__)  # type: ignore[arg-type]
                return ConstArrayValue(cname, values, unified)  # type: ignore[arg-type]
            return TupleValue(tuple(self.global_value(f"{name}_{i}", item, source, refuse) for i, item in enumerate(obj)))
        if isinstance(obj, python_types.ModuleType):
            if obj is np or obj is math:
                return ModuleValue(obj)
            raise refuse(f"the module {obj.__name__}", "kernels use numpy and math (import the kernels they call by name)")
        if isinstance(obj, type) and obj in NUMPY_KINDS:
            return BuiltinValue(f"kind:{NUMPY_KINDS[obj].value}")
        if callable(obj) and id(obj) in MATH_FUNCTIONS:
            return BuiltinValue(f"math:{MATH_FUNCTIONS[id(obj)].c}", MATH_FUNCTIONS[id(obj)])
        if callable(obj) and id(obj) in FUNCTIONS:
            return BuiltinValue(FUNCTIONS[id(obj)])
        try:
            builtin = BUILTINS.get(obj)
        except TypeError:
            builtin = None
        if builtin is not None:
            return BuiltinValue(builtin)
        short = name.rsplit(".", maxsplit=1)[-1]
        if getattr(obj, "__module__", None) in ("numpy", "builtins") or isinstance(obj, np.ufunc):
            if short in ALLOCATING:
                raise refuse(f"{name}", "it allocates an array: take the array from the caller")
            if short in REDUCING:
                raise refuse(f"{name}", "an array function: it allocates or loops in numpy, write the loop")
            if short == "print":
                raise refuse("print", "compiled code has no output: return a status or log into an array")
            if short in ("range", "enumerate", "zip", "reversed"):
                raise refuse(short, "it is a loop's iterable only: for i in range(...)")
            raise refuse(name, "not in the subset (the numpy and math functions of fotsm.transpile.semantics are)")
        if is_jitted(obj) or hasattr(obj, "py_func") or isinstance(obj, python_types.FunctionType):  # type: ignore[arg-type]
            return FunctionValue(obj)
        if isinstance(obj, np.ndarray):
            raise refuse(f"the global array {name}", "kernels take arrays as arguments (or read tuples of numbers)")
        raise refuse(
            f"the global {name} ({type(obj).__name__})",
            "kernels read numbers, tuples of numbers, kernels and numpy/math functions",
        )

    def _number(self, name: str, value: Number, kind: Kind, module: str) -> ScalarValue:
        if "." in name:  # np.pi, math.inf: a literal
            attribute = name.rsplit(".", maxsplit=1)[-1]
            if attribute in CONSTANTS:
                operand = self.literals.of(float(value), Kind.REAL)
                return ScalarValue(Kind.REAL, operand.code, operand.const)
        operand = self.literals.of(value, kind)
        if kind == Kind.BOOL or not name.isidentifier():
            return ScalarValue(kind, operand.code, operand.const)
        cname = self.constant(name, operand.const, kind, module)  # type: ignore[arg-type]
        return ScalarValue(kind, Const(cname), operand.const)

    def constant(self, name: str, value: Number | tuple[Number, ...], kind: Kind, module: str) -> str:
        """The C name of the module-level constant `name` of `module` with this value."""
        exact = tuple(
            np.float64(v).tobytes() if isinstance(v, float) else v for v in (value if isinstance(value, tuple) else (value,))
        )
        key = (name, kind, exact, isinstance(value, tuple))
        if key in self.constant_names:
            return self.constant_names[key]
        if not isinstance(value, tuple) and (name, value) in self.predefined and kind in (Kind.INT, Kind.BOOL):
            cname = self.predefined[(name, value)]
        else:
            cname = name.lstrip("_") or "constant"
            if cname in RESERVED_CONSTANTS or cname.upper().startswith(self.prefix.upper() + "_"):
                cname += "_"
            if cname in self.constants:
                qualified = f"{module.rsplit('.', 1)[-1].upper()}_{cname}"
                cname, n = qualified, 2
                while cname in self.constants:
                    cname = f"{qualified}_{n}"
                    n += 1
            self.constants[cname] = (value, kind, module)
        self.constant_names[key] = cname
        return cname

    # --- printing ------------------------------------------------------------------------

    def specialisations(self) -> list[Specialisation]:
        """Every function reached from the roots, callees before callers."""
        order: list[Specialisation] = []
        seen: set[int] = set()

        def visit(spec: Specialisation) -> None:
            if id(spec) in seen:
                return
            seen.add(id(spec))
            for expr in expressions(spec.body):
                if isinstance(expr, Call):
                    visit(expr.function)  # type: ignore[arg-type]
            order.append(spec)

        for root in self.roots:
            assert root.spec is not None
            visit(root.spec)
        return order

    def text(self) -> str:
        """The C of the program: constants, helpers, functions."""
        if not self._built:
            self.build()
        specs = self.specialisations()
        propagate(specs, self.roots)
        canonical = self._deduplicate(specs)
        unique = [spec for spec in specs if canonical[id(spec)] is spec]
        self._name_functions(unique, canonical)
        printer = Printer(_Resolver(self, canonical))
        bodies = [self._function_text(spec, printer) for spec in unique]
        constants, helpers = self._used(unique)
        return "".join([self._constants_text(constants), self._helpers_text(helpers), *bodies])

    def function_name(self, root: RootFunction) -> str:
        """The C name of a root, once `text` has named the functions."""
        assert root.spec is not None
        return self._names[id(root.spec)]

    def _deduplicate(self, specs: list[Specialisation]) -> dict[int, Specialisation]:
        canonical: dict[int, Specialisation] = {}
        seen: dict[tuple[int, str], Specialisation] = {}
        for spec in specs:  # callees first: their canonical forms are known
            printer = Printer(_Resolver(self, canonical, anonymous=True))
            text = self._signature(spec, printer, "@") + "\n".join(printer.statements(spec.body, 1))
            key = (id(spec.source.function), text)
            canonical[id(spec)] = seen.setdefault(key, spec)
        for root in self.roots:
            if root.spec is not None and canonical[id(root.spec)] is not root.spec:
                canonical[id(root.spec)] = root.spec  # a root keeps its own function
        return canonical

    def _name_functions(self, unique: list[Specialisation], canonical: dict[int, Specialisation]) -> None:
        by_kernel: dict[str, list[Specialisation]] = {}
        for spec in unique:
            by_kernel.setdefault(spec.source.name, []).append(spec)
        taken: set[str] = set(self._reserved)
        for root in self.roots:
            if root.name and root.spec is not None:
                self._names[id(root.spec)] = root.name
                taken.add(root.name)
        modules: dict[str, set[str]] = {}
        for spec in unique:
            modules.setdefault(spec.source.name, set()).add(spec.source.function.__module__)
        for name, group_specs in by_kernel.items():
            for spec in group_specs:
                if id(spec) in self._names:
                    continue
                base = f"{self.prefix}_{name}"
                if len(modules[name]) > 1:
                    base = f"{self.prefix}_{spec.source.function.__module__.rsplit('.', 1)[-1]}_{name}"
                siblings = [s for s in group_specs if s.source.function.__module__ == spec.source.function.__module__]
                if len(siblings) > 1 and spec.specialised:
                    base += "_" + _suffix(spec.specialised)
                candidate, n = base, 2
                while candidate in taken:
                    candidate = f"{base}_{n}"
                    n += 1
                taken.add(candidate)
                self._names[id(spec)] = candidate
        for spec_id, target in canonical.items():
            if spec_id not in self._names and id(target) in self._names:
                self._names[spec_id] = self._names[id(target)]

    def _signature(self, spec: Specialisation, printer: Printer, name: str) -> str:
        kind = spec.return_kind
        result = "void" if kind is None else printer.names.type_name(kind)
        params = [printer.ctype(p.ctype, p.name) for p in spec.params] + [printer.ctype(o.ctype, o.name) for o in spec.outputs]
        return f"static {result} {name}({', '.join(params) or 'void'})"

    def _function_text(self, spec: Specialisation, printer: Printer) -> str:
        source = spec.source
        summary = comment_text(source.summary)
        lines = [f"/* {source.name}: {summary}" if summary else f"/* {source.name}"]
        equations = [e for e in source.equations if e not in summary]
        notes = [f"{short_path(source.file)}:{source.line(source.tree)}"]
        if equations:
            notes.insert(0, ", ".join(equations))
        if spec.specialised:
            notes.append("specialised: " + ", ".join(spec.specialised))
        lines.append(" * " + comment_text("; ".join(notes)) + " */")
        body = printer.statements(spec.body, 1)
        return (
            "\n"
            + "\n".join(lines)
            + "\n"
            + self._signature(spec, printer, self._names[id(spec)])
            + "\n{\n"
            + "\n".join(body)
            + ("\n" if body else "")
            + "}\n"
        )

    def _used(self, specs: list[Specialisation]) -> tuple[list[str], list[tuple[str, Kind | None]]]:
        constants: list[str] = []
        helpers: list[tuple[str, Kind | None]] = []
        for spec in specs:
            for expr in expressions(spec.body):
                if isinstance(expr, Const) and expr.name in self.constants and expr.name not in constants:
                    constants.append(expr.name)
                if isinstance(expr, Helper) and (expr.rule, expr.kind) not in helpers:
                    helpers.append((expr.rule, expr.kind))
        pending = list(helpers)
        while pending:
            rule, kind = pending.pop()
            for need in HELPER_NEEDS.get(rule, ()):
                if (need, kind) not in helpers:
                    helpers.append((need, kind))
                    pending.append((need, kind))
        return constants, helpers

    def _constants_text(self, names: list[str]) -> str:
        if not names:
            return ""
        enums, others = [], []
        for name in sorted(names, key=lambda n: (self.constants[n][2], n)):
            value, kind, module = self.constants[name]
            if isinstance(value, tuple):
                type_name = self._type_name(kind)
                items = ", ".join(self._literal(v, kind) for v in value)
                others.append(f"static const {type_name} {name}[{len(value)}] = {{{items}}}; /* {module} */")
            elif kind in (Kind.INT, Kind.BOOL) and abs(int(value)) < 2**31:
                enums.append(f"    {name} = {int(value)}, /* {module} */")
            else:
                others.append(f"static const {self._type_name(kind)} {name} = {self._literal(value, kind)}; /* {module} */")
        text = "\n/* The kernels' module-level constants (layout offsets, flags, coefficients). */\n"
        if enums:
            text += "enum {\n" + "\n".join(enums) + "\n};\n"
        return text + "".join(line + "\n" for line in others)

    def _literal(self, value: Number, kind: Kind) -> str:
        code = self.literals.of(value, kind).code
        assert isinstance(code, Lit)
        return code.text

    def _helpers_text(self, helpers: list[tuple[str, Kind | None]]) -> str:
        order = list(semantics.RULES) + list(semantics.WRAPPERS)
        text = ""
        for rule, kind in sorted(helpers, key=lambda h: (order.index(h[0]) if h[0] in order else len(order), str(h[1]))):
            described = semantics.RULES.get(HELPER_RULES.get(rule, rule))
            note = described.numba if described is not None else ""
            values = {
                "name": self.helper_name(rule, kind),
                "real": self.real_name,
                "type": self._type_name(kind or Kind.REAL),
                "f": self.precision.suffix,
                "one": self.precision.literal(1.0),
                "zero": self.precision.literal(0.0),
                "half": self.precision.literal(0.5),
            }
            for need in HELPER_NEEDS.get(rule, ()):
                values[need] = self.helper_name(need, kind)
            body = Template(helper_template(rule)).substitute(values)
            text += f"\n/* {values['name']}: {comment_text(note)} */\n{body}"
        return text

    def helper_name(self, rule: str, kind: Kind | None) -> str:
        name = f"{self.prefix}_{rule}"
        if kind is not None and kind != Kind.REAL and not (rule.endswith("_int") and kind == Kind.INT):
            name += f"_{kind.value}"
        return name

    def _type_name(self, kind: Kind) -> str:
        return self.real_name if kind == Kind.REAL else C_TYPES[kind]

    def baked_entries(self) -> list[tuple[str, int, float]]:
        """(root name, index, value) of every entry fixed in the C, in order."""
        return sorted((root.name, index, float(root.values[index])) for root, index in self.baked)


RESERVED_CONSTANTS = frozenset({"NAN", "INFINITY", "NULL", "HUGE_VAL", "M_PI", "M_E", "INT64_MIN", "INT64_MAX", "UINT64_MAX"})


class _Resolver(Names):
    """The printer's names: functions (through the deduplication), helpers, types, libm."""

    def __init__(self, program: Program, canonical: dict[int, Specialisation], anonymous: bool = False) -> None:
        self.program = program
        self.canonical = canonical
        self.anonymous = anonymous

    def function_name(self, function: object) -> str:
        target = self.canonical.get(id(function), function)
        if self.anonymous:
            return f"@{id(target)}"
        return self.program._names[id(target)]

    def helper_name(self, rule: str, kind: Kind | None) -> str:
        return self.program.helper_name(rule, kind)

    def type_name(self, kind: Kind) -> str:
        return self.program._type_name(kind)

    def libm_name(self, name: str) -> str:
        return name + self.program.precision.suffix


def _refuser(target: object) -> Refuse:
    def refuse(construct: str, why: str) -> TranspileError:
        return TranspileError(f"cannot transpile {getattr(target, '__qualname__', target)}: {construct}: {why}")

    return refuse


def _root_name(root: RootFunction, index: int) -> str:
    try:
        source = kernel_source(root.target)
        names = [a.arg for a in source.tree.args.args]
        return names[index]
    except (TranspileError, IndexError):
        return f"argument{index}"


def _suffix(specialised: list[str]) -> str:
    parts = []
    for item in specialised:
        name, _, value = item.partition(" = ")
        value = value.rsplit(".", 1)[-1]
        cleaned = "".join(c if c.isalnum() else "_" for c in value.replace("-", "m").replace(".", "p"))
        parts.append(f"{name}_{cleaned}")
    return "_".join(parts)[:40].rstrip("_")


def propagate(specs: list[Specialisation], roots: list[RootFunction]) -> None:
    """Make writable every pointer that a writable pointer implies (to the fixpoint)."""
    nodes: list[PointerNode] = []
    seen: set[int] = set()

    def collect(node: PointerNode) -> None:
        stack = [node]
        while stack:
            current = stack.pop()
            if id(current) in seen:
                continue
            seen.add(id(current))
            nodes.append(current)
            stack.extend(current.implies)

    for spec in specs:
        for param in spec.params:
            if isinstance(param.ctype, Pointer):
                collect(param.ctype.node)
        for output in spec.outputs:
            if isinstance(output.ctype, OutPointer):
                collect(output.ctype.pointer.node)
        for statement in walk(spec.body):
            if isinstance(statement, Decl) and isinstance(statement.ctype, Pointer):
                collect(statement.ctype.node)
    stack = [node for node in nodes if node.writable]
    while stack:
        node = stack.pop()
        for implied in node.implies:
            if not implied.writable:
                implied.writable = True
                stack.append(implied)


# --- declarations and unused code ---------------------------------------------------------


def place_declarations(body: list[Stmt], declared: dict[str, CType], literals: Literals) -> list[Stmt]:
    """Declare each variable where it is first assigned when that assignment is in the
    innermost block holding all its uses (C99's `T x = value;`), else at the top of that block
    (or of the block around a loop, when the variable carries a value across iterations),
    initialised to zero."""
    occurrences: dict[str, list[tuple[tuple[int, ...], Stmt]]] = {name: [] for name in declared}
    owners: dict[int, Stmt | None] = {id(body): None}
    blocks: dict[int, list[Stmt]] = {id(body): body}

    def visit(statements: list[Stmt], chain: tuple[int, ...]) -> None:
        for statement in statements:
            names = {e.name for x in statement.exprs() for e in walk_expr(x) if isinstance(e, Var)}
            if isinstance(statement, For):
                names.add(statement.counter)
            for name in names & occurrences.keys():
                occurrences[name].append((chain, statement))
            for block in statement.blocks():
                owners[id(block)] = statement
                blocks[id(block)] = block
                visit(block, (*chain, id(block)))

    visit(body, (id(body),))
    inserts: dict[int, list[Stmt]] = {}
    for name, found in occurrences.items():
        if not found:
            continue
        chains = [chain for chain, _ in found]
        common = chains[0]
        for chain in chains[1:]:
            length = 0
            while length < min(len(common), len(chain)) and common[length] == chain[length]:
                length += 1
            common = common[:length]
        first_chain, first = found[0]
        ctype = declared[name]
        if first_chain == common and isinstance(first, Assign) and first.op == "=" and first.target == Var(name):
            value = first.value
            if not any(isinstance(e, Var) and e.name == name for e in walk_expr(value)):
                block = blocks[common[-1]]
                block[block.index(first)] = Decl(name, ctype, value, first.comment)
                continue
        while len(common) > 1 and isinstance(owners[common[-1]], For | While):
            common = common[:-1]
        zero: Expr = Lit("NULL") if isinstance(ctype, Pointer) else literals.of(0, ctype.kind).code  # type: ignore[union-attr]
        inserts.setdefault(common[-1], []).append(Decl(name, ctype, zero))
    for block_id, decls in inserts.items():
        block = blocks[block_id]
        at = 0
        while at < len(block) and isinstance(block[at], Decl):
            at += 1
        block[at:at] = decls
    return body


def remove_unused(body: list[Stmt]) -> tuple[list[Stmt], set[str]]:
    """Drop the variables that are never read (and their assignments, keeping calls that
    write); (the body, the names read)."""
    while True:
        read = _read_names(body)
        changed = _drop(body, read)
        if not changed:
            return body, read


def _read_names(body: list[Stmt]) -> set[str]:
    read: set[str] = set()
    for statement in walk(body):
        for index, expr in enumerate(statement.exprs()):
            if isinstance(statement, Assign) and index == 0 and isinstance(expr, Var) and statement.op == "=":
                continue
            read |= {e.name for e in walk_expr(expr) if isinstance(e, Var)}
        if isinstance(statement, For):
            read.add(statement.counter)
    return read


def _drop(statements: list[Stmt], read: set[str]) -> bool:
    changed = False
    for i in range(len(statements) - 1, -1, -1):
        statement = statements[i]
        for block in statement.blocks():
            changed |= _drop(block, read)
        if isinstance(statement, Decl) and statement.name not in read:
            statements[i : i + 1] = (
                [Do(statement.init, statement.comment)] if statement.init is not None and _writes(statement.init) else []
            )
            changed = True
        elif isinstance(statement, ArrayDecl) and statement.name not in read:
            del statements[i]
            changed = True
        elif (
            isinstance(statement, Assign)
            and statement.op == "="
            and isinstance(statement.target, Var)
            and statement.target.name not in read
        ):
            statements[i : i + 1] = [Do(statement.value, statement.comment)] if _writes(statement.value) else []
            changed = True
        elif (isinstance(statement, Do) and not _writes(statement.expr)) or (
            isinstance(statement, If) and not statement.body and not statement.orelse and not _writes(statement.test)
        ):
            del statements[i]
            changed = True
    return changed


def _writes(expr: Expr) -> bool:
    from fotsm.transpile.cir import AddressOf

    return any(
        (isinstance(e, Call) and getattr(e.function, "writes", False)) or isinstance(e, AddressOf) for e in walk_expr(expr)
    )


_ = (ast, Callable, Scalar, Assign)
