"""The exported C files of a controller, made from its kernels by the transpiler.

`controller_files` transpiles what `SampledController.step()` runs: the controller's
`law_parts().prepare` (when it has one: a model's f and b, a reference, a manipulator model)
and its `law`, with the same packed vectors the kernels read (`params`, `prepare_params`, the
state), and wraps them in the API of `NAME.h`:

- `NAME_real`, the statuses (fotsm's own, `fotsm.kernels.status.Status`), the sizes, the named
  offsets of the parameters (`NAME_P_...`) and of the state (`NAME_S_...`) and their tables
  (`NAME_params_table`, `NAME_state_table`, with which parameters are tunable);
- `NAME_state` (the packed state vector `values` and the `log`), owned by the caller;
- `NAME_init` (the state at export), `NAME_reset` (the design's initial state),
  `NAME_step(state, t, x, u)` = `NAME_step_with(NAME_default_params, state, t, x, u)`.

`NAME_step_with` works on a copy of the state and commits it, with u, only when the law's
status is OK: a non-finite measurement, a singular b or a non-finite control returns its status
and leaves both as they were, so the caller never sees a NaN.

Entries of `params` that decide the code's shape (the order, the number of nodes, which
estimator, whether an option is on: what a branch, a size or a count reads) are fixed in the C
when it is generated (`fotsm.transpile.program`: baked), so that the C of a law holds only what
its design uses; `NAME_step_with` reads every other entry (gains, rates, limits) from the
`params` it is given, and the table says which are which.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from string import Template

import numpy as np

from fotsm.controllers.base import SampledController
from fotsm.errors import ConfigurationError
from fotsm.kernels.jit import is_compiled
from fotsm.kernels.status import Status
from fotsm.transpile import Program, RootFunction, array, scalar
from fotsm.transpile.precision import Precision
from fotsm.transpile.semantics import Literals, Number
from fotsm.transpile.source import comment_text, kernel_source

#: The statuses a law returns, in the header (fotsm's own codes).
STATUSES = (
    ("OK", Status.OK, "the sample is good: u and the state are updated"),
    ("NONFINITE_INPUT", Status.NONFINITE_INPUT, "a measurement (or a model value) is NaN or infinite"),
    ("SINGULAR_INPUT_GAIN", Status.SINGULAR_INPUT_GAIN, "the model's b(t, x) is 0: the law cannot divide by it"),
    ("NONFINITE_CONTROL", Status.NONFINITE_CONTROL, "the computed control is NaN or infinite"),
)
#: The names of the API (NAME_<suffix>) that no transpiled function may take.
API_NAMES = (
    "real",
    "state",
    "entry",
    "init",
    "reset",
    "step",
    "step_with",
    "sample",
    "default_params",
    "params_table",
    "state_table",
    "exported",
    "initial",
    "prepare_params",
)
#: The name a parameter has in the tables when the law does not name it.
UNNAMED = "param"
#: The parameters zeroed by --frozen: the adaptation rate of the weights (Ts / gamma).
ADAPTATION = "adapt_rate"


@dataclass(frozen=True)
class ExportedLaw:
    """What the files export: the law's names and sizes, for the README, the header and the
    verification (`fotsm.export.verify`)."""

    title: str
    equations: str
    n_states: int
    n_inputs: int
    state_names: tuple[str, ...]
    log_names: tuple[str, ...]
    param_names: tuple[str, ...]
    #: the entries of params fixed in the C (not tunable through NAME_step_with)
    fixed: tuple[int, ...]
    #: the entries of params that --frozen set to 0 (the weights' adaptation rates)
    adaptation: tuple[int, ...]
    #: the values of params at export (NAME_default_params, before rounding to the precision)
    default_params: tuple[float, ...] = ()


@dataclass(frozen=True)
class CFiles:
    """The emitted files' text (NAME.h, NAME.c, and NAME_tables.c: the tables of the named
    entries, for wrappers such as an FMU's), and the cffi declarations of the header."""

    name: str
    header: str
    source: str
    declarations: str
    law: ExportedLaw
    precision: Precision
    tables: str = ""

    def render(self, template: str, **values: str) -> str:
        """A wrapper's C `template` (a `string.Template`) with the files' names filled in:
        `${p}` the prefix (`${p}_step`), `${P}` its upper case (`${P}_N_STATES`), and `values`."""
        return Template(template).substitute(p=self.name, P=self.name.upper(), **values)


def param_names(controller: SampledController) -> tuple[str, ...]:
    """The names of the law's parameters (`LawParts.param_names`, or param0, param1, ...)."""
    parts = controller.law_parts()
    return parts.param_names or tuple(f"{UNNAMED}{i}" for i in range(parts.params.size))


def adaptation_entries(controller: SampledController) -> tuple[int, ...]:
    """The entries of params that hold a weight adaptation rate (`ADAPTATION`, per joint too)."""
    return tuple(i for i, name in enumerate(param_names(controller)) if name.rsplit(".", 1)[-1] == ADAPTATION)


def frozen_twin(controller: SampledController) -> SampledController:
    """The controller with its adaptation rates 0 (`--frozen`): the weights stay as they are.
    The same law with other packed parameters: its `step()` is the reference of frozen C."""
    parts = controller.law_parts()
    params = parts.params.copy()
    params[list(adaptation_entries(controller))] = 0.0
    return controller.with_law_params(params)


def exported_design(files: CFiles, controller: SampledController) -> SampledController:
    """The controller whose `step()` the files of `controller` reproduce: its `frozen_twin`
    when they were exported with frozen weights, else itself."""
    return frozen_twin(controller) if files.law.adaptation else controller


def controller_files(controller: SampledController, name: str, precision: Precision, frozen: bool) -> CFiles:
    """NAME.h and NAME.c of `controller` in its current state (see the module)."""
    if not isinstance(controller, SampledController):
        raise ConfigurationError(f"C export takes fotsm's controllers (a SampledController); got {type(controller).__name__}")
    source_controller = frozen_twin(controller) if frozen else controller
    parts = source_controller.law_parts()
    for role, step in (("law", parts.law), ("prepare step", parts.prepare)):
        python = None if step is None else uncompiled(step)
        if python is not None:
            raise ConfigurationError(
                f"the controller's {role} runs on the Python engine: {python} is a Python function numba cannot compile "
                "(see the PerformanceWarning it gave); C export translates what numba compiles"
            )
    upper = name.upper()
    predefined: dict[tuple[str, Number], str] = {(key, int(value)): f"{upper}_{key}" for key, value, _ in STATUSES}
    program = Program(precision, name, f"{name}_real", predefined, reserved=tuple(f"{name}_{n}" for n in API_NAMES))
    n, m = controller.n_states, parts.n_inputs
    prepare = None
    if parts.prepare is not None:
        prepare = program.root(
            parts.prepare,
            [
                scalar(),
                array(n),
                array(parts.prepare_params.size, parts.prepare_params, name="prepare_params"),
                array(parts.z_size),
            ],
        )
    law = program.root(
        parts.law,
        [
            scalar(),
            array(parts.z_size if prepare is not None else n),
            array(parts.params.size, parts.params, name="params"),
            array(parts.initial_state.size),
            array(parts.work_size),
            array(m),
            array(len(parts.log_names)),
        ],
    )
    program.build()
    functions = program.text()
    _require_const(law, 2, "its parameters")
    names = param_names(source_controller)
    fixed = tuple(index for root, index, _ in program.baked_entries() if root == "params")
    exported = ExportedLaw(
        title=law_title(type(controller).__doc__) or type(controller).__name__,
        equations=kernel_source(parts.law).summary,
        n_states=n,
        n_inputs=m,
        state_names=tuple(controller.state_names),
        log_names=tuple(parts.log_names),
        param_names=names,
        fixed=fixed,
        adaptation=adaptation_entries(controller) if frozen else (),
        default_params=tuple(float(v) for v in parts.params),
    )
    layout = _Layout(name, precision, parts, exported, frozen)
    declarations = layout.declarations()
    header = layout.header(declarations, program)
    source = layout.source(functions, program, law, prepare, controller.state)
    return CFiles(name, header, source, declarations, exported, precision, layout.tables())


def uncompiled(function: object) -> str | None:
    """The name of the Python function (not compiled by numba) that `function` is or calls
    through its closure, or None when it is compiled."""
    if is_compiled(function):
        return None
    for cell in getattr(function, "__closure__", None) or ():
        inner = cell.cell_contents
        if callable(inner) and not isinstance(inner, type) and getattr(inner, "__code__", None) is not None:
            found = uncompiled(inner)
            if found is not None:
                return found
    return getattr(function, "__qualname__", repr(function))


def _require_const(root: RootFunction, index: int, what: str) -> None:
    if root.writes(index):
        raise ConfigurationError(f"the law {kernel_source(root.target).qualname} writes {what}: C export keeps them const")


def law_title(text: str | None) -> str:
    """The lead of a docstring's first paragraph, up to its first ". ", ";" or ":" (the class
    docstrings go on to list their design's fields): "The continuous twisting controller at
    sample period Ts"."""
    paragraph = " ".join((text or "").strip().split("\n\n")[0].split())
    return re.split(r"[;:]\s|\.\s+(?=[A-Z`])|\.$", paragraph, maxsplit=1)[0]


def c_identifier(text: str) -> str:
    """`text` as the upper-case tail of a C name (BETA1, JOINT1_GAIN)."""
    cleaned = re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_").upper()
    return cleaned if cleaned and not cleaned[0].isdigit() else f"E{cleaned}"


def named_offsets(names: tuple[str, ...]) -> list[tuple[str, int, int]]:
    """(name, offset, size) of the entries: a run name1, name2, ... (or name0, name1, ...) is
    one block `name`."""
    found: list[tuple[str, int, int]] = []
    i = 0
    while i < len(names):
        match = re.fullmatch(r"(.*?[A-Za-z_.])(\d+)", names[i])
        if match and match.group(2) in ("0", "1"):
            base, first, size = match.group(1), int(match.group(2)), 1
            while i + size < len(names) and names[i + size] == f"{base}{first + size}":
                size += 1
            if size > 1:
                found.append((base, i, size))
                i += size
                continue
        found.append((names[i], i, 1))
        i += 1
    taken: dict[str, int] = {}
    unique = []
    for base, offset, size in found:
        key = c_identifier(base)
        taken[key] = taken.get(key, 0) + 1
        unique.append((base if taken[key] == 1 else f"{base}_{taken[key]}", offset, size))
    return unique


class _Layout:
    """The text of the two files (see the module)."""

    def __init__(self, name: str, precision: Precision, parts: object, law: ExportedLaw, frozen: bool) -> None:
        self.name = name
        self.upper = name.upper()
        self.precision = precision
        self.parts = parts
        self.law = law
        self.frozen = frozen

    def sizes(self) -> dict[str, int]:
        parts = self.parts
        return {
            "N_STATES": self.law.n_states,
            "N_INPUTS": self.law.n_inputs,
            "N_STATE": parts.initial_state.size,  # type: ignore[attr-defined]
            "N_LOGS": len(self.law.log_names),
            "N_PARAMS": parts.params.size,  # type: ignore[attr-defined]
        }

    def declarations(self) -> str:
        """The header's declarations (also what cffi reads)."""
        p, P = self.name, self.upper
        sizes = self.sizes()
        statuses = "\n".join(f"    {P}_{key} = {int(value)}, /* {meaning} */" for key, value, meaning in STATUSES)
        size_lines = ",\n".join(f"    {P}_{key} = {value}" for key, value in sizes.items())
        fixed = set(self.law.fixed)
        params = []
        for base, offset, size in named_offsets(self.law.param_names):
            tail = " /* fixed at export */" if all(offset + k in fixed for k in range(size)) else ""
            params.append(f"    {P}_P_{c_identifier(base)} = {offset},{tail}")
            if size > 1:
                params.append(f"    {P}_P_{c_identifier(base)}_SIZE = {size},")
        state = []
        for base, offset, size in named_offsets(self.law.state_names):
            state.append(f"    {P}_S_{c_identifier(base)} = {offset},")
            if size > 1:
                state.append(f"    {P}_S_{c_identifier(base)}_SIZE = {size},")
        state_storage, log_storage = max(sizes["N_STATE"], 1), max(sizes["N_LOGS"], 1)
        return (
            f"""typedef {self.precision.ctype} {p}_real;

enum {{
{statuses}
}};

enum {{
{size_lines}
}};

/* The law's parameters ({p}_default_params, or those given to {p}_step_with), by name. */
enum {{
{chr(10).join(params)}
}};
"""
            + (
                f"""
/* The entries of the controller's state vector (state.values), by name. */
enum {{
{chr(10).join(state)}
}};
"""
                if state
                else ""
            )
            + f"""
/* One named entry (a field, or a block of `size` values) of the parameters or of the state:
 * its offset, and for a parameter whether {p}_step_with reads it (1: tunable) or it is fixed in
 * the code at export (0). The tables are in {p}_tables.c: compile it where they are needed. */
typedef struct {{
    const char *name;
    int offset;
    int size;
    int tunable;
}} {p}_entry;

enum {{ {P}_N_PARAM_ENTRIES = {max(len(named_offsets(self.law.param_names)), 1)}, {P}_N_STATE_ENTRIES = {max(len(named_offsets(self.law.state_names)), 1)} }};
extern const {p}_entry {p}_params_table[{P}_N_PARAM_ENTRIES];
extern const {p}_entry {p}_state_table[{P}_N_STATE_ENTRIES];
extern const {p}_real {p}_default_params[{max(sizes["N_PARAMS"], 1)}];

typedef struct {{
    {p}_real values[{state_storage}]; /* the packed state vector: {P}_S_... offsets */
    {p}_real log[{log_storage}]; /* the signals logged at the last good sample */
}} {p}_state;

void {p}_init({p}_state *state);
void {p}_reset({p}_state *state);
int {p}_step({p}_state *state, {p}_real t, const {p}_real *x, {p}_real *u);
int {p}_step_with(const {p}_real *params, {p}_state *state, {p}_real t, const {p}_real *x, {p}_real *u);
"""
        )

    def header(self, declarations: str, program: Program) -> str:
        p, P, law = self.name, self.upper, self.law
        weights = "frozen at their exported values (adaptation rate 0)" if self.frozen else "adapting on the target as in Python"
        fixed = [law.param_names[i] for i in law.fixed]
        fixed_note = ", ".join(fixed) if fixed else "none"
        logs = ", ".join(f"{i}: {name}" for i, name in enumerate(law.log_names)) or "nothing"
        return f"""/* {comment_text(law.title)}
 *
 * Generated by fotsm (fotsm export-c) from the kernels of its law: C99, no heap, no global
 * mutable state: the state lives in a {p}_state that the caller owns.
 * Precision: {self.precision.name} ({self.precision.ctype}). Network weights, where the law has any: {weights}.
 * State: {comment_text(", ".join(law.state_names) or "none")}.
 * Parameters fixed at export (the code's shape depends on them; {p}_step_with reads all the
 * others from the params it is given): {comment_text(fixed_note)}.
 */
#ifndef {P}_H
#define {P}_H

#include <stddef.h>
#include <stdint.h>

{declarations}
/* {p}_init: the state at export (learned weights, filters, derivative memory).
 * {p}_reset: the design's initial state (fotsm's reset()).
 * {p}_step: one sample at time t (s) from the measured state x ({P}_N_STATES values), with the
 *   parameters at export; writes u ({P}_N_INPUTS values) and returns {P}_OK, or returns another
 *   status and leaves u and the state unchanged. state->log holds {comment_text(logs)}.
 * {p}_step_with: the same with the parameters `params` ({P}_N_PARAMS values, laid out as
 *   {p}_default_params; the entries marked fixed in {p}_params_table are ignored). */

#endif
"""

    def source(self, functions: str, program: Program, law: RootFunction, prepare: RootFunction | None, state: np.ndarray) -> str:
        p = self.name
        parts = self.parts
        literal = Literals(self.precision.literal).real
        real = f"{p}_real"

        def values(vector: np.ndarray) -> str:
            return ", ".join(literal(float(v)) for v in vector) or literal(0.0)

        def initialiser(vector: np.ndarray) -> str:
            return "{{" + values(vector) + "}, {" + values(np.zeros(len(self.law.log_names))) + "}}"

        data = [
            f"\nconst {real} {p}_default_params[{max(parts.params.size, 1)}] = {{{values(parts.params)}}};",  # type: ignore[attr-defined]
            "",
            "/* The state at export, and the design's initial state. */",
            f"static const {p}_state {p}_exported = {initialiser(state)};",
            f"static const {p}_state {p}_initial = {initialiser(parts.initial_state)};",  # type: ignore[attr-defined]
        ]
        used_prepare_params = prepare is not None and any(path[0] == 2 for path, _ in prepare.parameters())
        if used_prepare_params:
            data.insert(
                0,
                f"\n/* The parameters of the law's prepare step (its model, its reference). */\nstatic const {real} {p}_prepare_params[{max(parts.prepare_params.size, 1)}] = {{{values(parts.prepare_params)}}};",  # type: ignore[attr-defined]
            )
        step = self._step(program, law, prepare)
        return f"""/* {comment_text(self.law.title)}
 * {comment_text(self.law.equations)}
 * Generated by fotsm (fotsm export-c): each function below is one of fotsm's kernels, translated
 * from its Python source with numba's semantics, so that double precision reproduces it bit for bit. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "{p}.h"
{functions}{chr(10).join(data)}

void {p}_init({p}_state *state)
{{
    *state = {p}_exported;
}}

void {p}_reset({p}_state *state)
{{
    *state = {p}_initial;
}}

{step}
int {p}_step_with(const {real} *params, {p}_state *state, {real} t, const {real} *x, {real} *u)
{{
    return {p}_sample(params, state, t, x, u);
}}

int {p}_step({p}_state *state, {real} t, const {real} *x, {real} *u)
{{
    return {p}_sample({p}_default_params, state, t, x, u);
}}
"""

    def tables(self) -> str:
        """NAME_tables.c: the named entries of the parameters and of the state."""
        p = self.name
        fixed = set(self.law.fixed)

        def rows(entries: list[tuple[str, int, int]], parameters: bool) -> str:
            return (
                ",\n".join(
                    f'    {{"{name}", {offset}, {size}, {int(not parameters or not all(offset + k in fixed for k in range(size)))}}}'
                    for name, offset, size in entries
                )
                or '    {"", 0, 0, 0}'
            )

        params, state = named_offsets(self.law.param_names), named_offsets(self.law.state_names)
        return f"""/* The named entries of {p}'s parameters and state (see {p}.h), for wrappers that expose them
 * by name (an FMU's parameters, a debugger). Generated by fotsm (fotsm export-c). */
#include "{p}.h"

const {p}_entry {p}_params_table[{p.upper()}_N_PARAM_ENTRIES] = {{
{rows(params, True)}
}};

const {p}_entry {p}_state_table[{p.upper()}_N_STATE_ENTRIES] = {{
{rows(state, False)}
}};
"""

    def _step(self, program: Program, law: RootFunction, prepare: RootFunction | None) -> str:
        p, P = self.name, self.upper
        real = f"{p}_real"
        parts = self.parts
        lines = [
            "/* One sample with the parameters `params` (a static function: in NAME_step, called with the",
            " * const NAME_default_params, the compiler folds the parameters' values into the code). */",
            f"static int {p}_sample(const {real} *params, {p}_state *state, {real} t, const {real} *x, {real} *u)",
            "{",
        ]
        lines.append(f"    {p}_state next = *state;")
        law_args = {0: "t", 1: "x", 2: "params", 3: "next.values", 4: "work", 5: "out", 6: "next.log"}
        used = {path[0] for path, _ in law.parameters()}
        if prepare is not None or law.writes(1):
            size = parts.z_size if prepare is not None else self.law.n_states  # type: ignore[attr-defined]
            lines.append(f"    {real} z[{max(size, 1)}] = {{0}};")
            law_args[1] = "z"
        if 4 in used:
            lines.append(f"    {real} work[{max(parts.work_size, 1)}] = {{0}};")  # type: ignore[attr-defined]
        lines.append(f"    {real} out[{P}_N_INPUTS] = {{0}};")
        lines.append("    ptrdiff_t status;")
        lines.append("    ptrdiff_t i;")
        if 2 not in used:
            lines.append("    (void)params;")
        if 0 not in used and (prepare is None or not any(path[0] == 0 for path, _ in prepare.parameters())):
            lines.append("    (void)t;")
        if prepare is not None:
            prepare_args = {0: "t", 1: "x", 2: f"{p}_prepare_params", 3: "z"}
            call = ", ".join(prepare_args[path[0]] for path, _ in prepare.parameters())  # type: ignore[index]
            lines.append(f"    {program.function_name(prepare)}({call});")
        elif law_args[1] == "z":
            lines.append(f"    for (i = 0; i < {P}_N_STATES; ++i) {{\n        z[i] = x[i];\n    }}")
        call = ", ".join(law_args[path[0]] for path, _ in law.parameters())  # type: ignore[index]
        lines.append(f"    status = {program.function_name(law)}({call});")
        lines.append(f"    if (status != {P}_OK) {{\n        return (int)status;\n    }}")
        lines.append("    *state = next;")
        lines.append(f"    for (i = 0; i < {P}_N_INPUTS; ++i) {{\n        u[i] = out[i];\n    }}")
        lines.append(f"    return {P}_OK;")
        lines.append("}")
        return "\n".join(lines) + "\n"
