"""Kernels transpiled to C: the `@kernel` subset of Python, with numba's semantics, as C99.

`Program` takes root functions with their arguments, translates them and every kernel they
call (once per specialisation), and prints the C; `fotsm.transpile.semantics` is the table of
numba's and LLVM's semantics that the C follows (docs/c-export.md lists the subset).
"""

from fotsm.transpile.program import Argument, Program, RootFunction, array, function, group, scalar

__all__ = ["Argument", "Program", "RootFunction", "array", "function", "group", "scalar"]
