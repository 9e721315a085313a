"""The Gaussian radial basis function network of Eqs. (4), (5) and its adaptive law (9), (29).

$$\\rho = W^{*T}\\varphi(y) + \\varepsilon,\\qquad
\\varphi_i(y) = \\exp\\!\\Big(-\\frac{\\lVert y - \\nu_i\\rVert^2}{2\\omega_i^2}\\Big),\\quad i = 1..l,
\\qquad y = [x_1, \\dots, x_n, \\dot x_n]^T$$

and the weights adapt by $\\dot{\\hat W} = s\\,\\varphi(y)/\\gamma$ (Eq. 9 with gamma1, Eq. 29
with gamma2). The paper gives neither l, nor the centres nu_i, nor the widths omega_i:
`RBFNetwork.evenly_spaced` is the layout of the field's convention (centres spread evenly over
the expected range of y, one shared width), and any other layout can be given explicitly.

On such a line of centres the features follow from one another by a factor, and
`gaussian_features_fast`, the fast flavour of `gaussian_features` (`kernels.flavour`), computes
them from three exponentials instead of l.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fotsm._validation import MAX_ENTRIES, positive, positive_int, vector
from fotsm.errors import ConfigurationError
from fotsm.kernels.flavour import fast_version_of
from fotsm.kernels.jit import kernel

#: The smallest normal float64: a feature below it has lost bits (it is subnormal), which the
#: recursion of `gaussian_features_fast` would carry on to the next nodes.
SMALLEST_NORMAL = float(np.finfo(np.float64).tiny)
#: How far a second difference of the centres, $\\nu_{i+1} - 2\\nu_i + \\nu_{i-1}$, may be from 0,
#: in ulps of the layout's size, for the centres to count as evenly on a line (those of
#: `RBFNetwork.evenly_spaced` are within 1.6).
LINE_TOLERANCE = 4.0 * float(np.finfo(np.float64).eps)


@kernel
def gaussian_features(y, centres, inv_two_width_sq, phi):  # type: ignore[no-untyped-def]
    """phi_i(y) of Eq. (5); `centres` is flat (l * dim), `inv_two_width_sq` is 1/(2 omega_i^2)."""
    dim = y.size
    for i in range(phi.size):
        distance_sq = 0.0
        for j in range(dim):
            delta = y[j] - centres[i * dim + j]
            distance_sq += delta * delta
        phi[i] = np.exp(-distance_sq * inv_two_width_sq[i])


@kernel
def on_a_line(centres, inv_two_width_sq, dim):  # type: ignore[no-untyped-def]
    """Whether l >= 2 nodes share one width and their centres lie evenly on a line: every second
    difference $\\nu_{i+1} - 2\\nu_i + \\nu_{i-1}$ within `LINE_TOLERANCE` B of 0, with
    $B = \\max_j (|\\nu_{0j}| + |\\nu_{l-1,j}|)$. The centres then lie within
    $2 (l-1)^2\\varepsilon B$ of the line through the first two.

    The loops run on unsigned indices and do not stop at the first failure: numba then leaves
    out its handling of negative indices, and LLVM vectorises them (3x faster for 5 nodes).
    """
    nodes = inv_two_width_sq.size
    if nodes < 2:
        return False
    last = (nodes - 1) * dim
    size = 0.0
    for j in range(dim):
        size = max(size, abs(centres[j]) + abs(centres[last + j]))
    bound = LINE_TOLERANCE * size
    width = inv_two_width_sq[0]
    off = False
    for i in range(np.uint64(1), np.uint64(nodes)):
        off |= inv_two_width_sq[i] != width
    step = np.uint64(dim)
    for m in range(step, np.uint64(last)):
        off |= abs(centres[m + step] - 2.0 * centres[m] + centres[m - step]) > bound
    return not off


@fast_version_of(gaussian_features)
@kernel
def gaussian_features_fast(y, centres, inv_two_width_sq, phi):  # type: ignore[no-untyped-def]
    """phi_i(y) of Eq. (5) from three exponentials when l > 3 centres lie evenly on a line,
    $\\nu_i = \\nu_0 + i v$, with one width omega; `gaussian_features` otherwise.

    With $k = 1/(2\\omega^2)$ and $w = y - \\nu_0$,
    $\\varphi_i = e^{-k|w - i v|^2} = \\varphi_0\\, g^i q^{i^2}$, where
    $\\varphi_0 = e^{-k|w|^2}$, $g = e^{2k\\, v \\cdot w}$ and $q = e^{-k|v|^2}$: so
    $\\varphi_{i+1} = \\varphi_i\\, (g q^{2i+1})$, the factor in brackets multiplied by $q^2$
    from one node to the next. phi_0 is `gaussian_features`' own; the others differ from it
    by rounding (bounds in docs/performance.md). When phi_0 or $q^2$ is not a normal float
    (underflow) or g is not finite (overflow), the recursion would lose what the direct
    formula keeps: then `gaussian_features` computes them, as it does for NaN input.
    """
    dim = y.size
    nodes = phi.size
    if nodes <= 3 or not on_a_line(centres, inv_two_width_sq, dim):
        gaussian_features(y, centres, inv_two_width_sq, phi)
        return
    k = inv_two_width_sq[0]
    distance_sq = 0.0
    along = 0.0
    step_sq = 0.0
    for j in range(dim):
        delta = y[j] - centres[j]
        step = centres[dim + j] - centres[j]
        distance_sq += delta * delta
        along += step * delta
        step_sq += step * step
    first = np.exp(-distance_sq * k)
    growth = np.exp(2.0 * k * along)
    shrink = np.exp(-k * step_sq)
    shrink_sq = shrink * shrink
    if not (first >= SMALLEST_NORMAL and np.isfinite(growth) and shrink_sq >= SMALLEST_NORMAL):
        gaussian_features(y, centres, inv_two_width_sq, phi)
        return
    phi[0] = first
    factor = growth * shrink
    for i in range(1, nodes):
        phi[i] = phi[i - 1] * factor
        factor *= shrink_sq


@kernel
def adapt_weights(weights, phi, s, rate):  # type: ignore[no-untyped-def]
    """One Euler step of Eq. (9)/(29), $W \\leftarrow W + \\mathrm{rate}\\, s\\,\\varphi$ with
    rate = Ts/gamma; returns the network output $W^T\\varphi$ with the updated weights."""
    output = 0.0
    for i in range(phi.size):
        weights[i] += rate * s * phi[i]
        output += weights[i] * phi[i]
    return output


class RBFNetwork:
    """A Gaussian RBF network: `n_nodes` centres in a `dim`-dimensional input space, each with
    its width (Eq. 5). The weights are not part of the network: controllers adapt them."""

    def __init__(self, centres: Sequence[Sequence[float]] | np.ndarray, widths: float | Sequence[float]) -> None:
        nodes = np.array(centres, dtype=np.float64)
        if nodes.ndim != 2 or nodes.shape[0] == 0 or nodes.shape[1] == 0:
            raise ConfigurationError(f"centres must be a 2-D array of shape (n_nodes, dim); got shape {nodes.shape}")
        if not np.all(np.isfinite(nodes)):
            raise ConfigurationError("centres must be finite")
        if np.ndim(widths) == 0:
            spread = np.full(nodes.shape[0], positive("width", widths))
        else:
            spread = vector("widths", widths, nodes.shape[0])
            if np.any(spread <= 0):
                raise ConfigurationError(f"widths must all be > 0; got {spread.tolist()}")
        self._centres = np.ascontiguousarray(nodes)
        self._widths = spread

    @classmethod
    def evenly_spaced(
        cls,
        dim: int,
        n_nodes: int = 5,
        ranges: Sequence[tuple[float, float]] | tuple[float, float] = (-1.0, 1.0),
        width: float | None = None,
    ) -> RBFNetwork:
        """The default layout: node i sits at $lo_d + i (hi_d - lo_d)/(l - 1)$ in every input d,
        so the centres are spread evenly along the diagonal of the expected range of y, and all
        nodes share one width, by default the distance between neighbouring centres.

        `ranges` is one (lo, hi) pair for every input, or a single pair for all of them.
        """
        d = positive_int("dim", dim, maximum=MAX_ENTRIES)
        nodes = positive_int("n_nodes", n_nodes, maximum=MAX_ENTRIES)
        try:
            bounds = np.array(ranges, dtype=np.float64)
        except (TypeError, ValueError):
            bounds = np.empty(0)  # refused below, naming ranges
        if bounds.shape == (2,):
            bounds = np.tile(bounds, (d, 1))
        if bounds.shape != (d, 2) or not np.all(np.isfinite(bounds)) or np.any(bounds[:, 1] <= bounds[:, 0]):
            raise ConfigurationError(
                f"ranges must be one (lo, hi) pair with lo < hi, or {d} such pairs; got {np.asarray(ranges).tolist()}"
            )
        fractions = np.linspace(0.0, 1.0, nodes) if nodes > 1 else np.array([0.5])
        centres = bounds[:, 0] + fractions[:, None] * (bounds[:, 1] - bounds[:, 0])
        spacing = (bounds[:, 1] - bounds[:, 0]) / max(nodes - 1, 2)
        shared = float(np.linalg.norm(spacing)) if width is None else positive("width", width)
        return cls(centres, shared)

    @property
    def n_nodes(self) -> int:
        """l, the number of nodes."""
        return int(self._centres.shape[0])

    @property
    def dim(self) -> int:
        """The size of the input y (n + 1 for the paper's y = [x, x_n'])."""
        return int(self._centres.shape[1])

    @property
    def centres(self) -> np.ndarray:
        """The node centres nu_i, shape (n_nodes, dim)."""
        return self._centres.copy()

    @property
    def widths(self) -> np.ndarray:
        """The node widths omega_i, shape (n_nodes,)."""
        return self._widths.copy()

    def packed(self) -> tuple[np.ndarray, np.ndarray]:
        """The kernel form: flat centres and 1 / (2 omega_i^2)."""
        return self._centres.ravel().copy(), 1.0 / (2.0 * self._widths**2)

    def features(self, y: Sequence[float] | np.ndarray) -> np.ndarray:
        """phi(y) of Eq. (5), each entry in (0, 1]."""
        inputs = vector("y", y, self.dim)
        phi = np.empty(self.n_nodes)
        centres, inv_two_width_sq = self.packed()
        gaussian_features(inputs, centres, inv_two_width_sq, phi)
        return phi

    def output(self, weights: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray) -> float:
        """$W^T \\varphi(y)$, the estimate of rho (Eq. 4)."""
        return float(vector("weights", weights, self.n_nodes) @ self.features(y))

    def __repr__(self) -> str:
        return f"RBFNetwork(n_nodes={self.n_nodes}, dim={self.dim})"
