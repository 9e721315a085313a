"""The installed version of fotsm (from the package metadata: pyproject.toml is its one source)."""

from importlib.metadata import version

__version__ = version("fotsm")
