"""The model f(t, x), b(t, x) of a model-based law as C functions.

What C export accepts as a model function:

- a number (a constant);
- an expression of an experiment file (or of an `ExpressionSystem`), printed from its checked
  syntax tree (`fotsm.export.expressions`);
- a function of fotsm's built-in plants, whose C form is written here once, as the checked
  expression that computes the same operations in the same order as its kernel (the
  verification tests pin each to its kernel bit for bit).

A Python function is refused: its source cannot be translated safely.
"""

from __future__ import annotations

from dataclasses import dataclass

from fotsm.errors import ConfigurationError
from fotsm.export.expressions import CExpression, c_expression
from fotsm.transpile.precision import Precision
from fotsm.kernels.functions import ScalarFunction
from fotsm.systems import mismatched, paper
from fotsm.systems.expressions import parse_expression
from fotsm.systems.generated import scalar_expression

#: fotsm's own plant functions of (t, x): their kernels' operations as checked expressions.
BUILTIN_FORMS: dict[object, str] = {
    paper.cubic_velocity: "x2**3",
    paper.fifth_of_cubic_velocity: "0.2*x2**3",
    mismatched.pendulum_with_friction: "x2**3 + 10*sin(x1) - 2*x2*abs(x2)",
    mismatched.third_order_with_friction: "0.2*x2**3 + 10*sin(x1) - x3*abs(x3)",
    mismatched.weak_state_dependent_gain: "0.5 + 0.3*sin(x1 + x2)**2",
}
ALLOWED = "a number, an experiment-file expression, or a function of fotsm's built-in plants"
#: The first lines of NAME_step of a law that knows the model: z = [x, f(t, x), b(t, x)], as the
#: model-based controller's `prepare` writes it for every law given a model.
MODEL_INPUT = """    ${p}_real z[${P}_N_STATES + 2];
    for (i = 0; i < ${P}_N_STATES; ++i) {
        z[i] = x[i];
    }
    z[${P}_N_STATES] = ${p}_model_f(t, x);
    z[${P}_N_STATES + 1] = ${p}_model_b(t, x);
"""


@dataclass(frozen=True)
class CModelFunction:
    """A model function in C: `${p}_<name>(t, x)` returning `expression`."""

    name: str
    expression: CExpression
    comment: str

    def source(self, precision: Precision, prefix: str) -> str:
        """The static C function."""
        unused = "".join(f"    (void){name};\n" for name in ("t", "x") if name not in self.expression.reads)
        return precision.render(
            "\n/* The model's $name(t, x) = $comment */\n"
            "static $real ${p}_model_$name($real t, const $real *x)\n{\n$unused    return $body;\n}\n",
            prefix,
            name=self.name,
            comment=self.comment,
            unused=unused,
            body=self.expression.text,
        )


def c_model_function(name: str, function: ScalarFunction, n_states: int, precision: Precision, prefix: str) -> CModelFunction:
    """The C form of the model function `name` (f or b), or a one-line refusal."""
    source = function.source
    if isinstance(source, int | float) and not isinstance(source, bool):
        return CModelFunction(name, CExpression(precision.literal(float(source))), f"{float(source)!r}")
    found = scalar_expression(source)
    if found is not None:
        expression, values = found
        return CModelFunction(name, c_expression(expression, values, precision, prefix), expression.text)
    builtin = _builtin_form(source)
    if builtin is not None:
        expression = parse_expression(name, builtin, n_states)
        return CModelFunction(name, c_expression(expression, (), precision, prefix), expression.text)
    shown = getattr(getattr(source, "py_func", source), "__qualname__", repr(source))
    raise ConfigurationError(
        f"the model's {name} is the Python function {shown}, which C export cannot translate; give {name} as {ALLOWED}"
    )


def _builtin_form(source: object) -> str | None:
    try:
        return BUILTIN_FORMS.get(source)
    except TypeError:  # an unhashable callable
        return None


def model_code(f: ScalarFunction, b: ScalarFunction, n_states: int, precision: Precision, prefix: str) -> tuple[str, set[str]]:
    """(the C functions `${p}_model_f`, `${p}_model_b`, the helpers they call)."""
    functions = [c_model_function(key, function, n_states, precision, prefix) for key, function in (("f", f), ("b", b))]
    helpers = set().union(*(function.expression.helpers for function in functions))
    return "".join(function.source(precision, prefix) for function in functions), helpers
