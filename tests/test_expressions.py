"""Expressions in experiment files: a whitelist of syntax, compiled from generated source."""

import math
import os
import time
from pathlib import Path

import numpy as np
import pytest

from fotsm.errors import ConfigurationError
from fotsm.systems import generated
from fotsm.systems.expression_system import ExpressionSystem
from fotsm.systems.expressions import MAX_LENGTH, parse_expression
from fotsm.systems.generated import compile_scalar


def test_expressions_compile_to_the_functions_they_name() -> None:
    x = np.array([0.7, -1.3, 0.4])
    cases = {
        "x2**3": x[1] ** 3,
        "-x1 + 2*x3/(1 + x2**2)": -x[0] + 2 * x[2] / (1 + x[1] ** 2),
        "0.1*sin(20*t) + cos(x1) * exp(-t)": 0.1 * math.sin(20 * 0.3) + math.cos(x[0]) * math.exp(-0.3),
        "sqrt(abs(x2)) * sign(x2) + tanh(x3) - log(1 + x1)": math.sqrt(1.3) * -1 + math.tanh(0.4) - math.log(1.7),
        "sig(x2, 0.5) + atan2(x1, x2) + max(x1, x3) * min(x1, x3)": -math.sqrt(1.3) + math.atan2(0.7, -1.3) + 0.7 * 0.4,
        "pi * e ** -x1 + 2**-1": math.pi * math.e**-0.7 + 0.5,
        "a * x1 + b0": 3.0 * 0.7 - 1.5,
        "7": 7.0,
    }
    for text, expected in cases.items():
        function = compile_scalar(parse_expression("f", text, 3, ("a", "b0")), [3.0, -1.5])
        assert function(0.3, x) == pytest.approx(expected, rel=1e-14), text


MALICIOUS = [
    "__import__('os').system('touch {marker}')",
    "().__class__.__bases__[0].__subclasses__()",
    "x1.__class__",
    "x1.real.imag",
    "np.sin(x1)",
    "os.system('touch {marker}')",
    "eval('1')",
    "exec('import os')",
    "open('{marker}', 'w')",
    "(lambda: __import__('os'))()",
    "[c for c in ().__class__.__mro__]",
    "{{k: 1 for k in 'ab'}}",
    "(y := 1)",
    "x1 if x2 > 0 else x2",
    "x1 < x2",
    "x1 and x2",
    "'abc'",
    "f'{{x1}}'",
    "b'x'",
    "x[0]",
    "x1[0]",
    "globals()",
    "__builtins__",
    "sin(x=x1)",
    "sin(*[x1])",
    "True + x1",
    "None",
    "1j * x1",
    "x1 @ x2",
    "x1 // x2",
    "x1 % 2",
    "~x1",
    "not x1",
    "x1; import os",
    "import os",
    "x1\nimport os",
    "1e999",
    "x4",
    "x0",
    "sin",
    "(" * 300 + "x1" + ")" * 300,
    "sin(" * 100 + "x1" + ")" * 100,
    "-" * 3000 + "x1",
    "+".join(["x1"] * 600),
    "",
]


@pytest.mark.parametrize("template", MALICIOUS)
def test_malicious_or_foreign_syntax_is_refused_and_runs_nothing(template: str, tmp_path: Path, monkeypatch) -> None:
    marker = tmp_path / "executed"
    calls = []
    monkeypatch.setattr(os, "system", lambda *a: calls.append(a))
    text = template.format(marker=marker)
    started = time.perf_counter()
    with pytest.raises(ConfigurationError) as refused:
        parse_expression("system.f", text, 3)
    message = str(refused.value)
    assert message.startswith("system.f = ") and "is not allowed" in message
    assert "\n" not in message and len(message) < 400
    assert time.perf_counter() - started < 0.5
    assert not marker.exists() and calls == []


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("__import__('os')", "'__import__' is not a known function"),
        ("x1.real", "attributes (.name) are not allowed (column 1)"),
        ("(lambda: 1)()", "only the named functions may be called"),
        ("[x1 for _ in ()]", "comprehensions are not allowed"),
        ("y + 1", "unknown name 'y' (column 1); allowed: x1, x2, t, pi, e"),
        ("x3", "unknown name 'x3'"),
        ("sin(x1, x2)", "sin takes 1 argument, got 2"),
        ("'rm -rf'", "strings are not allowed"),
        ("x" * (MAX_LENGTH + 1), f"at most {MAX_LENGTH} are allowed"),
        ("sin(" * 50 + "x1" + ")" * 50, "nested too deeply"),
    ],
)
def test_the_error_points_at_the_expression_and_says_what_is_allowed(text: str, reason: str) -> None:
    with pytest.raises(ConfigurationError, match=r"^system\.f = .* is not allowed: ") as refused:
        parse_expression("system.f", text, 2)
    assert reason in str(refused.value)


def test_generated_source_holds_only_tokens_of_the_whitelist(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv(generated.CACHE_ENVIRONMENT, str(tmp_path))
    plant = ExpressionSystem(2, f="-k*sin(x1)  # a comment", d="0.2*cos(3*t)", b="2 + x1**2", parameters={"k": 9.81})
    files = list((tmp_path / "expressions").glob("fotsm_generated_*.py"))
    assert files, "the generated modules live in the cache folder"
    source = "\n".join(f.read_text() for f in files)
    assert "comment" not in source and "params[0]" in source and "9.81" in source
    dx = plant.dynamics(0.0, [0.5, 0.0], 1.0)
    assert dx[1] == pytest.approx(-9.81 * math.sin(0.5) + 0.2 + (2 + 0.25))
    assert plant.f(0.0, np.array([0.5, 0.0])) == pytest.approx(-9.81 * math.sin(0.5))  # the nominal model


def test_a_parameter_must_be_a_plain_name_and_used() -> None:
    with pytest.raises(ConfigurationError, match="'x1' cannot name a parameter"):
        ExpressionSystem(2, f="x1", parameters={"x1": 1.0})
    with pytest.raises(ConfigurationError, match="'__class__' cannot name a parameter"):
        ExpressionSystem(2, f="x1", parameters={"__class__": 1.0})
    with pytest.raises(ConfigurationError, match=r"system\.parameters\.m is not used by f, d or b"):
        ExpressionSystem(2, f="x1", parameters={"m": 1.0})


def test_a_non_finite_part_is_named_at_the_start() -> None:
    plant = ExpressionSystem(1, f="log(x1)")
    with pytest.raises(ConfigurationError, match=r"system.f = 'log\(x1\)' is -inf at t = 0, x = \[0"):
        plant.check(0.0, np.array([0.0]))


@pytest.mark.parametrize(
    ("number", "reason"),
    [(10**400, "an integer of 401 digits, too large for a 64-bit float"), (float("inf"), "must be finite; got inf")],
)
def test_a_number_that_is_no_finite_float_is_refused_in_one_line(number: float, reason: str) -> None:
    with pytest.raises(ConfigurationError, match=reason):
        parse_expression("f", number, 2)
