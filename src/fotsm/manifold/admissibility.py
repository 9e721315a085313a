"""Which alpha the reduced dynamics of a given beta tolerate.

The paper asks alpha in (1 - eps, 1) and leaves eps open. eps is real and depends on n and beta:
on the manifold (s = 0) the state obeys the reduced dynamics

$$\\dot x_i = x_{i+1}\\ (i < n),\\qquad \\dot x_n = -\\sum_i \\beta_i \\operatorname{sig}^{\\alpha_i}(x_i),$$

which are finite-time stable for alpha close enough to 1 (Bhat and Bernstein, 2005), but not
for every alpha in (0, 1): with beta from poles -2, ..., -(n+1) they reach the origin down to
alpha = 0.5 for n = 2 and 3, but diverge at alpha = 0.7 for n = 4 and at alpha = 0.8 for n = 5.
For n <= 2 they are finite-time stable for every alpha in (0, 1) (the double integrator result
of Bhat and Bernstein); for n >= 3 the range is found here by simulation.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import types

from fotsm._validation import one_of, positive
from fotsm.kernels.jit import F8, I8, MATRIX, RHS_TYPE, VECTOR, compiled, kernel
from fotsm.kernels.rk4 import max_abs, rk4_step
from fotsm.manifold.exponents import exponents
from fotsm.manifold.hurwitz import closed_loop_poles, require_hurwitz
from fotsm.manifold.kernels import manifold_terms

#: An initial state counts as converged when max|x_i| ends below this, from |x(0)| = 1.
CONVERGED_BELOW = 1e-2
#: A trajectory that leaves this bound counts as diverged.
DIVERGED_ABOVE = 1e3
COARSE_STEP = 0.05
N_RANDOM_STATES = 16


@dataclass(frozen=True)
class AlphaRange:
    """The alphas (lower, 1] (or [lower, 1]) for which the reduced dynamics reach the origin."""

    lower: float
    lower_included: bool
    method: str
    upper: float = 1.0

    def __contains__(self, alpha: object) -> bool:
        value = float(alpha)  # type: ignore[arg-type]
        above = value >= self.lower if self.lower_included else value > self.lower
        return above and value <= self.upper

    def __str__(self) -> str:
        bracket = "[" if self.lower_included else "("
        return f"{bracket}{self.lower:.3g}, {self.upper:g}]"


@kernel
def reduced_rhs(t, x, u, params, dx):  # type: ignore[no-untyped-def]
    """The reduced dynamics on s = 0; `params` is `[beta_1..beta_n, alpha_1..alpha_n]`."""
    n = x.size
    for i in range(n - 1):
        dx[i] = x[i + 1]
    dx[n - 1] = -manifold_terms(x, params[:n], params[n:])


@compiled(types.boolean(RHS_TYPE, VECTOR, MATRIX, F8, I8, VECTOR, VECTOR, MATRIX))
def reduced_dynamics_converge(rhs, params, initial_states, h, n_steps, x, u, stages):  # type: ignore[no-untyped-def]
    """Whether `rhs` (the reduced dynamics) reaches the origin from every row of
    `initial_states`; x (n), u (1) and stages (5 x n) are scratch."""
    for j in range(initial_states.shape[0]):
        for i in range(x.size):
            x[i] = initial_states[j, i]
        for k in range(n_steps):
            rk4_step(rhs, k * h, x, u, params, h, stages, x)
            if max_abs(x) > DIVERGED_ABOVE:
                return False
        if max_abs(x) > CONVERGED_BELOW:
            return False
    return True


def _initial_states(n: int) -> np.ndarray:
    """The unit vectors +-e_i and a fixed set of random directions, all of norm 1."""
    random = np.random.default_rng(0).normal(size=(N_RANDOM_STATES, n))
    states = np.vstack([np.eye(n), -np.eye(n), random])
    return np.ascontiguousarray(states / np.linalg.norm(states, axis=1, keepdims=True))


def _horizon_and_step(beta: np.ndarray) -> tuple[float, int]:
    """Step h and step count: 20 time constants of the slowest pole, 50 steps per fastest."""
    poles = closed_loop_poles(beta)
    horizon = 20.0 / float(np.min(np.abs(poles.real)))
    h = min(0.02 / float(np.max(np.abs(poles))), horizon / 1000.0)
    return h, int(min(np.ceil(horizon / h), 400_000))


def reduced_dynamics_reach_origin(beta: np.ndarray, alpha: float) -> bool:
    """Whether, for this beta and the exponents of Eq. (3) from alpha, every test state converges."""
    gains = require_hurwitz(beta)
    alphas = np.array([float(a) for a in exponents(gains.size, alpha)])
    h, n_steps = _horizon_and_step(gains)
    params = np.concatenate([gains, alphas])
    n = gains.size
    scratch = (np.empty(n), np.zeros(1), np.empty((5, n)))
    return bool(reduced_dynamics_converge(reduced_rhs, params, _initial_states(n), h, n_steps, *scratch))


def admissible_alpha_range(beta: Sequence[float] | np.ndarray, *, resolution: float = 0.01, method: str = "auto") -> AlphaRange:
    """The range of alpha for which the reduced dynamics of `beta` reach the origin.

    `method="auto"` uses theory for n <= 2 (every alpha in (0, 1]) and simulation for n >= 3;
    `method="simulate"` simulates for every n. Simulation scans alpha down from 1 in steps of
    0.05, then bisects to `resolution` below the last alpha from which every initial state
    (+-e_i and 16 random directions on the unit sphere) reached max|x_i| < 1e-2 within 20 time
    constants of the slowest pole, without leaving |x| < 1e3. Results are cached per beta.
    """
    gains = require_hurwitz(beta)
    one_of("method", method, ("auto", "simulate"))
    step = positive("resolution", resolution)
    if method == "auto" and gains.size <= 2:
        return AlphaRange(lower=0.0, lower_included=False, method="theory: finite-time stable for every alpha")
    return _simulated_range(tuple(gains.tolist()), step)


@functools.lru_cache(maxsize=256)
def _simulated_range(beta: tuple[float, ...], resolution: float) -> AlphaRange:
    gains = np.array(beta)
    passing = 1.0
    failing = None
    alpha = 1.0 - COARSE_STEP
    while alpha > COARSE_STEP / 2:
        if not reduced_dynamics_reach_origin(gains, alpha):
            failing = alpha
            break
        passing = alpha
        alpha = round(alpha - COARSE_STEP, 10)
    method = "simulation of the reduced dynamics on s = 0"
    if failing is None:
        return AlphaRange(lower=passing, lower_included=True, method=method)
    while passing - failing > resolution:
        middle = 0.5 * (passing + failing)
        if reduced_dynamics_reach_origin(gains, middle):
            passing = middle
        else:
            failing = middle
    return AlphaRange(lower=passing, lower_included=True, method=method)
