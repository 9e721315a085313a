"""The result of a simulation: named signals over the sample times."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from fotsm._validation import Replaceable
from fotsm.errors import ConfigurationError


@dataclass(frozen=True, eq=False)
class SimulationResult(Replaceable):
    """Signals at the sample times $t_k$: `x[k]` is the state, `inputs[k]` the control held
    over $[t_k, t_{k+1})$, `logs[k]` the controller's logged signals (s first).

    Arrays are time-major: `x` has shape (N, n). `u` and `s` are 1-D for a single input.
    """

    t: np.ndarray
    x: np.ndarray
    inputs: np.ndarray
    logs: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    log_names: tuple[str, ...]
    Ts: float
    substeps: int
    engine: str
    name: str = "experiment"
    wall_time: float = float("nan")

    @property
    def u(self) -> np.ndarray:
        """The control: shape (N,) for one input, else (N, m)."""
        return self.inputs[:, 0] if self.inputs.shape[1] == 1 else self.inputs

    def signal(self, name: str) -> np.ndarray:
        """A logged signal by name, a state by name (x1, ...), or an input by name."""
        for names, array in ((self.log_names, self.logs), (self.state_names, self.x), (self.input_names, self.inputs)):
            if name in names:
                return array[:, names.index(name)]
        known = self.log_names + self.state_names + self.input_names
        raise ConfigurationError(f"signal must be one of {', '.join(known)}; got {name!r}")

    @property
    def s(self) -> np.ndarray:
        """The sliding variable at each sample."""
        return self.signal("s")

    @property
    def network_output(self) -> np.ndarray:
        """$\\hat W^T \\varphi(y)$ at each sample (adaptive controllers)."""
        return self.signal("network_output")

    @property
    def weight_norm(self) -> np.ndarray:
        """$\\lVert \\hat W \\rVert$ at each sample (adaptive controllers)."""
        return self.signal("weight_norm")

    @property
    def T(self) -> float:
        """The simulated horizon."""
        return float(self.t[-1] - self.t[0])

    def columns(self) -> dict[str, np.ndarray]:
        """Every signal by name, for tables and CSV: t, states, inputs, logs."""
        table: dict[str, np.ndarray] = {"t": self.t}
        for names, array in ((self.state_names, self.x), (self.input_names, self.inputs), (self.log_names, self.logs)):
            for i, name in enumerate(names):
                table[name] = array[:, i]
        return table

    def truncated(self, n_samples: int) -> SimulationResult:
        """The first `n_samples` samples (what a stopped run reached)."""
        keep = slice(0, n_samples)
        fields: dict[str, Any] = {name: getattr(self, name) for name in self.__dataclass_fields__}
        fields.update(t=self.t[keep], x=self.x[keep], inputs=self.inputs[keep], logs=self.logs[keep])
        return SimulationResult(**fields)
