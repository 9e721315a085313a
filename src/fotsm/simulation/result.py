"""The result of a simulation: named signals over the sample times, as columns, files and figures."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from fotsm import _tables
from fotsm._validation import Replaceable
from fotsm.errors import ConfigurationError
from fotsm.metrics.tracking import angle_errors
from fotsm.signals import SignalVector

if TYPE_CHECKING:
    from matplotlib.figure import Figure


@dataclass(frozen=True, eq=False)
class SimulationResult(Replaceable):
    """Signals at the sample times $t_k$: `x[k]` is the state, `inputs[k]` the control held
    over $[t_k, t_{k+1})$, `logs[k]` the controller's logged signals (s first).

    Arrays are time-major: `x` has shape (N, n). `u` and `s` are 1-D for a single input.
    With an actuator model, the law's commands are logged too (`<input>_command`), and
    `input_limits` holds its saturation (rows u_min, u_max; None without one). A tracking
    run (a joint-space controller) carries the `reference` $q_d(t)$ it tracks.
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
    reference: SignalVector | None = None
    input_limits: np.ndarray | None = None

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

    @property
    def tracking(self) -> bool:
        """Whether the run tracks a reference (its errors are what is measured)."""
        return self.reference is not None

    @property
    def errors(self) -> np.ndarray:
        """The angle errors $e_i = q_i - q_{d,i}$ of a tracking run, shape (N, m)."""
        if self.reference is None:
            raise ConfigurationError("errors: this run tracks no reference (its states are the errors)")
        return angle_errors(self, self.reference)

    def columns(self) -> dict[str, np.ndarray]:
        """Every signal by name, for tables and files: t, the states, for a tracking run the
        reference of each tracked state (`q1_d`, ...) and its error (`e_q1`, ...), the inputs
        and the logs."""
        table: dict[str, np.ndarray] = {"t": self.t}
        tracked: tuple[tuple[tuple[str, ...], np.ndarray], ...] = ()
        if self.reference is not None:
            names = self.state_names[: self.reference.size]
            tracked = (
                (tuple(f"{n}_d" for n in names), self.reference.sample(self.t)),
                (tuple(f"e_{n}" for n in names), self.errors),
            )
        for names, array in ((self.state_names, self.x), *tracked, (self.input_names, self.inputs), (self.log_names, self.logs)):
            for i, name in enumerate(names):
                table[name] = array[:, i]
        return table

    def to_pandas(self) -> Any:
        """The `columns` as a pandas DataFrame indexed by t (pandas must be installed)."""
        return _tables.data_frame(self.columns(), index="t")

    def to_csv(self, path: str | os.PathLike[str]) -> None:
        """The `columns` as a CSV file (12 significant digits), written atomically."""
        _tables.write_csv(path, self.columns())

    def to_parquet(self, path: str | os.PathLike[str]) -> None:
        """The `columns` as a Parquet file (float64, every bit kept), written atomically; its
        metadata holds the name, Ts and substeps."""
        _tables.write_parquet(path, self.columns(), {"name": self.name, "Ts": repr(self.Ts), "substeps": str(self.substeps)})

    def plot(self, title: str | None = None) -> Figure:
        """A figure of the run: the states (a tracking run's errors), the sliding variable s
        and the control (the law's command and the actuator's limits too, when it has them)."""
        from fotsm.simulation.figures import run_figure

        return run_figure(self, self.name if title is None else title)

    def truncated(self, n_samples: int) -> SimulationResult:
        """The first `n_samples` samples (what a stopped run reached)."""
        keep = slice(0, n_samples)
        fields: dict[str, Any] = {name: getattr(self, name) for name in self.__dataclass_fields__}
        fields.update(t=self.t[keep], x=self.x[keep], inputs=self.inputs[keep], logs=self.logs[keep])
        return SimulationResult(**fields)
