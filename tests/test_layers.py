"""The layers of docs/architecture.md: no module of fotsm imports a module of a higher layer.

The walk reads every import of every module, those inside functions too, and leaves out only
the imports under `if TYPE_CHECKING:` (annotations, never run).
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "fotsm"

#: Bottom to top; a module may import its own layer and the ones below it.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("errors", "_validation", "_io", "_tables", "_version"),
    ("kernels",),
    ("transpile",),
    ("manifold", "networks", "signals"),
    ("systems",),
    ("controllers",),
    ("metrics",),
    ("simulation",),
    ("catalog",),
    ("files",),
    ("interop", "export"),
    ("studies", "gym"),
    ("cli",),
)
LAYER_OF = {name: level for level, names in enumerate(LAYERS) for name in names}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer(module: str) -> int | None:
    """The layer of a module of fotsm (None for the package root, which re-exports)."""
    parts = module.split(".")
    return LAYER_OF[parts[1]] if len(parts) > 1 else None


def is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def imported_modules(tree: ast.AST) -> list[tuple[int, str]]:
    """(line, module) for every fotsm module imported, outside `if TYPE_CHECKING:` blocks."""
    found: list[tuple[int, str]] = []

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and is_type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.extend((node.lineno, alias.name) for alias in node.names if alias.name.startswith("fotsm"))
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("fotsm"):
            if node.module == "fotsm":
                found.extend((node.lineno, f"fotsm.{alias.name}") for alias in node.names)
            else:
                found.append((node.lineno, node.module))
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found


MODULES = sorted(PACKAGE.rglob("*.py"))


def test_every_folder_has_a_layer() -> None:
    tops = {path.relative_to(PACKAGE).parts[0].removesuffix(".py") for path in MODULES} - {"__init__"}
    assert tops <= set(LAYER_OF), f"no layer for {sorted(tops - set(LAYER_OF))}: add it to LAYERS and docs/architecture.md"


def test_relative_imports_are_not_used() -> None:
    relative = [
        f"{path.relative_to(PACKAGE)}:{node.lineno}"
        for path in MODULES
        for node in ast.walk(ast.parse(path.read_text()))
        if isinstance(node, ast.ImportFrom) and node.level
    ]
    assert not relative, "imports are absolute (from fotsm.x import y), so that layers can be read off: " + ", ".join(relative)


@pytest.mark.parametrize("path", MODULES, ids=lambda path: str(path.relative_to(PACKAGE)))
def test_no_module_imports_upward(path: Path) -> None:
    own = layer(module_name(path))
    if own is None:
        return
    upward = [
        f"line {line}: {module} (layer {layer(module)}: {LAYERS[layer(module)][0]})"  # type: ignore[index]
        for line, module in imported_modules(ast.parse(path.read_text()))
        if module == "fotsm" or (layer(module) or 0) > own
    ]
    assert not upward, f"{module_name(path)} (layer {own}) imports upward: " + "; ".join(upward)


def test_import_fotsm_leaves_plotting_studies_and_extras_for_when_they_are_used() -> None:
    """Figures, Parquet, tuning and Dask load with the first figure, sweep or tune; the extras
    (gymnasium, opensmc, pandas) only when fotsm.gym, a benchmark or to_pandas() asks."""
    heavy = ("matplotlib", "pyarrow", "optuna", "distributed", "gymnasium", "opensmc", "pandas")
    check = f"import sys, fotsm; fotsm.sweep; fotsm.tune; print(sorted(m for m in {heavy!r} if m in sys.modules))"
    loaded = subprocess.run([sys.executable, "-c", check], check=True, capture_output=True, text=True).stdout.strip()
    assert loaded == "['matplotlib', 'optuna', 'pyarrow']", "fotsm.sweep and fotsm.tune load the studies, not the extras nor Dask"
    check = check.replace("fotsm.sweep; fotsm.tune; ", "")
    loaded = subprocess.run([sys.executable, "-c", check], check=True, capture_output=True, text=True).stdout.strip()
    assert loaded == "[]"
