"""A kernel's Python source, as the transpiler reads it: its syntax tree (`inspect.getsource`,
`ast`), the comments of its lines (`tokenize`), where it is (file and line), its docstring's
first line and equation numbers, and the names it can see (closure cells, globals, builtins).

A function is read from its `py_func` when it is a numba dispatcher (or a `compiled` entry
point), else as it is. Lambdas are refused: their source is part of a line of other code.
"""

from __future__ import annotations

import ast
import builtins
import functools
import inspect
import io
import re
import textwrap
import tokenize
import types
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fotsm.errors import TranspileError

#: "Eq. (9)", "Eqs. (6)-(9)", "Eqs. (23), (28), (29)", "Eq. 2", "Eqs. 9, 29": the paper's equations.
#: Comments for tools, not readers: left out of the C.
PRAGMAS = ("noqa", "type:", "pragma", "fmt:")
EQUATIONS = re.compile(r"Eqs?\.\s*\(?\d+\)?(?:\s*(?:,|-|and|/)\s*\(?\d+\)?)*")


def python_function(target: object) -> types.FunctionType:
    """The Python function behind `target` (a numba dispatcher's `py_func`, or the function)."""
    function = getattr(target, "py_func", target)
    if not isinstance(function, types.FunctionType):
        raise TranspileError(f"cannot transpile {target!r}: it is not a Python function (its source is what C export reads)")
    return function


@dataclass(frozen=True)
class KernelSource:
    """One function's source."""

    function: types.FunctionType
    tree: ast.FunctionDef
    file: str
    #: The line of the file where the snippet `tree` numbers 1.
    offset: int
    #: line of the file -> the text of its comment (without #)
    comments: dict[int, str]
    #: lines of the file that hold nothing but a comment
    comment_lines: frozenset[int]

    @property
    def name(self) -> str:
        return self.function.__name__

    @property
    def qualname(self) -> str:
        return f"{self.function.__module__}.{self.function.__qualname__}"

    def line(self, node: ast.AST) -> int:
        """The line of the file where `node` starts."""
        return self.offset + getattr(node, "lineno", 1) - 1

    def where(self, node: ast.AST) -> str:
        """file:line of `node`, the file relative to the package's parent when it is fotsm's."""
        return f"{short_path(self.file)}:{self.line(node)}"

    def refuse(self, node: ast.AST, construct: str, why: str) -> TranspileError:
        """The error of a construct outside the subset."""
        return TranspileError(f"cannot transpile {self.qualname} ({self.where(node)}): {construct}: {why}")

    @property
    def summary(self) -> str:
        """The first line of the docstring."""
        doc = inspect.getdoc(self.function) or ""
        return doc.strip().splitlines()[0].strip() if doc.strip() else ""

    @property
    def equations(self) -> list[str]:
        """The paper's equations that the docstring and the comments name, in order, once each."""
        texts = [inspect.getdoc(self.function) or "", *self.comments.values()]
        found: list[str] = []
        for text in texts:
            for match in EQUATIONS.findall(text):
                cleaned = " ".join(match.split())
                if cleaned not in found:
                    found.append(cleaned)
        return found

    def lookup(self, name: str) -> tuple[str, Any]:
        """(where, value) of a name the function does not assign: "closure", "global",
        "builtin", or "" when there is none."""
        code = self.function.__code__
        if name in code.co_freevars:
            cell = self.function.__closure__[code.co_freevars.index(name)]  # type: ignore[index]
            try:
                return "closure", cell.cell_contents
            except ValueError:
                return "", None
        namespace = self.function.__globals__
        if name in namespace:
            return "global", namespace[name]
        if hasattr(builtins, name):
            return "builtin", getattr(builtins, name)
        return "", None


def short_path(file: str) -> str:
    """A path shown in messages and comments: from the `fotsm` folder for the package's files."""
    parts = Path(file).parts
    if "fotsm" in parts:
        return "/".join(parts[len(parts) - 1 - parts[::-1].index("fotsm") :])
    return Path(file).name


@functools.lru_cache(maxsize=1024)
def _read(function: types.FunctionType) -> KernelSource:
    if function.__name__ == "<lambda>":
        raise TranspileError(
            f"cannot transpile the lambda at {short_path(function.__code__.co_filename)}:{function.__code__.co_firstlineno}: "
            "a lambda is part of a line of other code; write it as a def"
        )
    try:
        lines, first = inspect.getsourcelines(function)
    except (OSError, TypeError) as error:
        raise TranspileError(f"cannot transpile {function.__qualname__}: its source is not available ({error})") from None
    text = textwrap.dedent("".join(lines))
    module = ast.parse(text)
    tree = module.body[0]
    if not isinstance(tree, ast.FunctionDef):
        raise TranspileError(f"cannot transpile {function.__qualname__}: its source is not a def")
    comments: dict[int, str] = {}
    comment_lines: set[int] = set()
    seen_code: set[int] = set()
    for token in tokenize.generate_tokens(io.StringIO(text).readline):
        line = first + token.start[0] - 1
        if token.type == tokenize.COMMENT:
            text = token.string.lstrip("#").strip()
            if text.startswith(PRAGMAS):
                continue
            comments[line] = text
            if line not in seen_code:
                comment_lines.add(line)
        elif token.type not in (tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT, tokenize.ENDMARKER):
            seen_code.add(line)
    return KernelSource(function, tree, function.__code__.co_filename, first, comments, frozenset(comment_lines))


def kernel_source(target: object) -> KernelSource:
    """The source of the kernel (or function) `target`."""
    return _read(python_function(target))


def comment_text(text: str) -> str:
    """`text` safe inside a C comment."""
    return text.replace("*/", "* /").replace("/*", "/ *")
