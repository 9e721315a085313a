"""Plants by name, for experiment files and the command line."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from fotsm.errors import ConfigurationError
from fotsm.systems.manipulator import feng_two_link_arm
from fotsm.systems.mismatched import mismatched_second_order, mismatched_third_order
from fotsm.systems.paper import paper_second_order, paper_third_order

BUILTIN_PLANTS: dict[str, Callable[[], Any]] = {
    "paper-2nd-order": paper_second_order,
    "paper-3rd-order": paper_third_order,
    "mismatch-2nd-order": mismatched_second_order,
    "mismatch-3rd-order": mismatched_third_order,
    "manipulator-2link": feng_two_link_arm,
}


def builtin_plant(name: str) -> Any:
    """A new instance of the built-in plant `name`, or an error listing the known names."""
    if name not in BUILTIN_PLANTS:
        raise ConfigurationError(f"builtin plant must be one of {', '.join(sorted(BUILTIN_PLANTS))}; got {name!r}")
    return BUILTIN_PLANTS[name]()
