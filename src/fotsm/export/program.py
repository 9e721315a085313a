"""The emitted C files: a law's parts (from its family's module in `fotsm.export.laws`)
assembled into `NAME.h` and `NAME.c`, in one shape for every law.

- `NAME.h`: the floating type `NAME_real`, the status codes (fotsm's own, `fotsm.kernels.status.Status`),
  the sizes, the state struct the caller owns, and the three functions.
- `NAME.c`: the design as `const` data, the helpers and the law's static functions, then
  `NAME_init` (the state at export: learned weights included), `NAME_reset` (the design's
  initial state, as `reset()` in Python) and `NAME_step`.

`NAME_step` works on a copy of the state and commits it, with u, only when the sample is
good: a non-finite measurement, a singular b or a non-finite control returns its status and
leaves both the state and u as they were, so the caller never sees a NaN.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from fotsm.export.helpers import helper_source
from fotsm.transpile.precision import Precision
from fotsm.kernels.status import Status

STATUSES = (
    ("OK", Status.OK, "the sample is good: u and the state are updated"),
    ("NONFINITE_INPUT", Status.NONFINITE_INPUT, "a measurement (or a model value) is NaN or infinite"),
    ("SINGULAR_INPUT_GAIN", Status.SINGULAR_INPUT_GAIN, "the model's b(t, x) is 0: the law cannot divide by it"),
    ("NONFINITE_CONTROL", Status.NONFINITE_CONTROL, "the computed control is NaN or infinite"),
)


@dataclass(frozen=True)
class StateBlock:
    """Values of the state struct, in its declaration order (the order of `state_names`)."""

    exported: tuple[float, ...]
    initial: tuple[float, ...]


@dataclass
class LawCode:
    """What a law family writes for one controller.

    `header_types` go before the state struct in NAME.h; `state_members` are the struct's
    members (NAME_real only, in the order of the controller's `state_names`, then `log`);
    `nest(values)` groups a flat list of state values as the struct's members nest (a list
    for each struct or array), for its initialiser;
    `definitions` are the const data and static functions of NAME.c; `step` is the body of
    NAME_step, which writes the control into `out` and the new state into `next`, and sets
    `status`; `weights` are the positions of the network weights in the state.
    """

    title: str
    equations: str
    n_states: int
    n_inputs: int
    state_names: tuple[str, ...]
    log_names: tuple[str, ...]
    exported_state: tuple[float, ...]
    initial_state: tuple[float, ...]
    header_types: str
    state_members: str
    nest: Callable[[Sequence[float]], list[object]]
    definitions: str
    step: str
    helpers: set[str] = field(default_factory=set)
    reads_time: bool = True
    weights: tuple[int, ...] = ()

    def initialiser(self, values: Sequence[float], precision: Precision) -> str:
        """The state struct's initialiser: the nested values, then the log (zeros)."""
        return braced([*self.nest(values), [0.0] * len(self.log_names)], precision)


def braced(value: object, precision: Precision) -> str:
    """A C initialiser: a list in braces, a number as a literal."""
    if isinstance(value, list | tuple):
        return "{" + ", ".join(braced(v, precision) for v in value) + "}"
    return precision.literal(float(value))  # type: ignore[arg-type]


@dataclass(frozen=True)
class CFiles:
    """The emitted files' text, and the cffi declarations of the header (for the SIL test)."""

    name: str
    header: str
    source: str
    declarations: str
    law: LawCode
    precision: Precision


def assemble(name: str, law: LawCode, precision: Precision, notes: str) -> CFiles:
    """NAME.h and NAME.c of `law`."""
    guard = f"{name.upper()}_H"
    statuses = "\n".join(f"    {name.upper()}_{key} = {int(value)}, /* {meaning} */" for key, value, meaning in STATUSES)
    declarations = precision.render(
        _DECLARATIONS,
        name,
        statuses=statuses,
        types=law.header_types,
        members=law.state_members,
        n_states=str(law.n_states),
        n_inputs=str(law.n_inputs),
        n_logs=str(len(law.log_names)),
        n_state=str(len(law.state_names)),
        P=name.upper(),
    )
    logs = ", ".join(f"{i}: {n}" for i, n in enumerate(law.log_names))
    header = precision.render(
        _HEADER, name, guard=guard, title=law.title, notes=notes, declarations=declarations, logs=logs, P=name.upper()
    )
    unused_time = "" if law.reads_time else "    (void)t;\n"
    source = precision.render(
        _SOURCE,
        name,
        title=law.title,
        equations=law.equations,
        helpers=helper_source(law.helpers, precision, name),
        definitions=law.definitions,
        exported=law.initialiser(law.exported_state, precision),
        initial=law.initialiser(law.initial_state, precision),
        step=law.step,
        unused_time=unused_time,
        P=name.upper(),
    )
    return CFiles(name, header, source, declarations, law, precision)


_DECLARATIONS = """typedef $ctype ${p}_real;

enum {
$statuses
};

enum { ${P}_N_STATES = $n_states, ${P}_N_INPUTS = $n_inputs, ${P}_N_STATE = $n_state, ${P}_N_LOGS = $n_logs };
$types
typedef struct {
$members
    ${p}_real log[$n_logs]; /* the signals logged at the last good sample */
} ${p}_state;

void ${p}_init(${p}_state *state);
void ${p}_reset(${p}_state *state);
int ${p}_step(${p}_state *state, ${p}_real t, const ${p}_real *x, ${p}_real *u);
"""

_HEADER = """/* $title
 *
 * Generated by fotsm (fotsm export-c). C99, no heap, no global mutable state: the state lives
 * in a ${p}_state that the caller owns.
$notes */
#ifndef $guard
#define $guard

#include <stddef.h>
#include <stdint.h>

$declarations
/* ${p}_init: the state at export (learned weights, filters, derivative memory).
 * ${p}_reset: the design's initial state (fotsm's reset()).
 * ${p}_step: one sample at time t (s) from the measured state x (${P}_N_STATES values);
 *   writes u (${P}_N_INPUTS values) and returns ${P}_OK, or returns another status and leaves
 *   u and the state unchanged. state->log holds $logs. */

#endif
"""

_SOURCE = """/* $title: $equations
 * Generated by fotsm (fotsm export-c); each step mirrors fotsm's compiled law statement by
 * statement, so that double precision reproduces it bit for bit. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "${p}.h"
$helpers$definitions
/* The state at export, and the design's initial state. */
static const ${p}_state ${p}_exported = $exported;
static const ${p}_state ${p}_initial = $initial;

void ${p}_init(${p}_state *state)
{
    *state = ${p}_exported;
}

void ${p}_reset(${p}_state *state)
{
    *state = ${p}_initial;
}

int ${p}_step(${p}_state *state, ${p}_real t, const ${p}_real *x, ${p}_real *u)
{
    ${p}_state next = *state;
    ${p}_real out[${P}_N_INPUTS];
    int status;
    size_t i;
$unused_time$step
    if (status != ${P}_OK) {
        return status;
    }
    *state = next;
    for (i = 0; i < ${P}_N_INPUTS; ++i) {
        u[i] = out[i];
    }
    return ${P}_OK;
}
"""
