"""A structure-of-arrays prototype of the paper's Case 2: what a fast batch kernel could reach.

NOT a library path: the model-free law, the RBF layer and the plant are written out by hand for
Case 2 only (like the C reference, benchmarks/c/case2_loop.c), to measure what a block of
trajectories advanced in lockstep buys over the scalar loop, and by which step:
- `shared_exp`: the 5 Gaussians of the diagonal layout from 2 exponentials. With centres
  c_i = -1 + i h on the diagonal of [-1, 1]^3 and y = (x1, x2, x2'),
  |y - c_i 1|^2 = |y|^2 - 2 c_i S + 3 c_i^2 (S = y1 + y2 + y3), so
  phi_{i+1} = phi_i exp(2 k h S) exp(-3 k (c_{i+1}^2 - c_i^2)), k = 1/(2 omega^2) (Eq. 5);
- `use_pow=False`: sig^a(v) = sgn(v) exp(a log|v|) instead of pow (Eq. 2);
- the disturbance 0.1 sin(20 t) once per RK4 stage for the whole block (t is shared);
- `fastmath` on or off.
A trajectory whose state leaves 1e6 in magnitude, or becomes NaN, is masked: its input is
zeroed and its state frozen at 0, so the block runs on; `alive` marks it.

The library's own fast kernel (`BatchRun(exact=False)`) and its agreement with the exact one:
benchmarks/agreement.py.

Run: .venv/bin/python benchmarks/soa_case2.py
"""

from __future__ import annotations

import argparse
import math
import re
import time
from typing import Any

import numpy as np
from numba import njit

import fotsm

BOUND = 1e6


def make_block(fastmath: bool) -> Any:
    """The block kernel, compiled with or without fastmath."""

    @njit(fastmath=fastmath, error_model="numpy", boundscheck=False, cache=False)
    def block(x1, x2, n_samples, Ts, shared_exp, use_pow, alive, last_outside, tol, band, tail_start):  # type: ignore[no-untyped-def]
        width = x1.size
        beta0, beta1, a0, a1 = 10.0, 7.0, 9.0 / 23.0, 9.0 / 16.0
        gain, chi = 40.0, 5.0
        rate, filter_a = Ts / 50.0, math.exp(-chi * Ts)
        nodes = 5
        spacing = 2.0 / (nodes - 1)
        k2 = 1.0 / (2.0 * (math.sqrt(3.0) * spacing) ** 2)
        weights = np.zeros((nodes, width))
        filtered, previous, u = np.zeros(width), np.zeros(width), np.zeros(width)
        h = Ts
        for k in range(n_samples):
            t = k * Ts
            first = 1.0 if k == 0 else 0.0
            for j in range(width):
                v1, v2 = x1[j], x2[j]
                xdot = (1.0 - first) * (v2 - previous[j]) / Ts
                previous[j] = v2
                m1, m2 = abs(v1), abs(v2)
                if use_pow:
                    p1, p2 = m1**a0, m2**a1
                else:
                    p1 = math.exp(a0 * math.log(m1)) if m1 > 0 else 0.0
                    p2 = math.exp(a1 * math.log(m2)) if m2 > 0 else 0.0
                sg1 = 1.0 if v1 > 0 else (-1.0 if v1 < 0 else 0.0)
                sg2 = 1.0 if v2 > 0 else (-1.0 if v2 < 0 else 0.0)
                s = xdot + beta0 * sg1 * p1 + beta1 * sg2 * p2
                output = 0.0
                if shared_exp:
                    total = v1 + v2 + xdot
                    phi = math.exp(-k2 * (v1 * v1 + v2 * v2 + xdot * xdot + 2.0 * total + 3.0))
                    ratio = math.exp(2.0 * k2 * spacing * total)
                    for i in range(nodes):
                        c = -1.0 + i * spacing
                        w = weights[i, j] + rate * s * phi
                        weights[i, j] = w
                        output += w * phi
                        phi = phi * ratio * math.exp(-3.0 * k2 * ((c + spacing) ** 2 - c * c))
                else:
                    for i in range(nodes):
                        c = -1.0 + i * spacing
                        phi = math.exp(-((v1 - c) ** 2 + (v2 - c) ** 2 + (xdot - c) ** 2) * k2)
                        w = weights[i, j] + rate * s * phi
                        weights[i, j] = w
                        output += w * phi
                sg = 1.0 if s > 0 else (-1.0 if s < 0 else 0.0)
                filtered[j] = filter_a * filtered[j] + (1.0 - filter_a) * (-gain * sg - output / chi)
                u[j] = filtered[j] * alive[j]
                magnitude = max(m1, m2)
                if magnitude >= tol:
                    last_outside[j] = k
                if t >= tail_start and magnitude > band[j]:
                    band[j] = magnitude
            if k + 1 == n_samples:
                break
            d0, dh, d1 = 0.1 * math.sin(20.0 * t), 0.1 * math.sin(20.0 * (t + 0.5 * h)), 0.1 * math.sin(20.0 * (t + h))
            for j in range(width):
                y1, y2, uj = x1[j], x2[j], u[j]
                k11, k12 = y2, y2 * y2 * y2 + d0 + uj
                t2 = y2 + 0.5 * h * k12
                k21, k22 = t2, t2 * t2 * t2 + dh + uj
                t2 = y2 + 0.5 * h * k22
                k31, k32 = t2, t2 * t2 * t2 + dh + uj
                t2 = y2 + h * k32
                k41, k42 = t2, t2 * t2 * t2 + d1 + uj
                n1 = y1 + h / 6.0 * (k11 + 2.0 * k21 + 2.0 * k31 + k41)
                n2 = y2 + h / 6.0 * (k12 + 2.0 * k22 + 2.0 * k32 + k42)
                inside = abs(n1) <= BOUND and abs(n2) <= BOUND  # False for NaN too
                alive[j] = alive[j] if inside else 0.0
                x1[j] = n1 if inside else 0.0
                x2[j] = n2 if inside else 0.0

    return block


FAST, STRICT = make_block(True), make_block(False)


def run_block(
    kernel: Any,
    x0s: np.ndarray,
    n_samples: int,
    Ts: float,
    shared_exp: bool = True,
    use_pow: bool = False,
    tol: float = 1e-3,
    tail_start: float = np.inf,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(last sample outside tol or -1, tail peak of max|x_i|, alive) of each row of x0s."""
    rows = x0s.shape[0]
    alive, last, band = np.ones(rows), np.full(rows, -1.0), np.zeros(rows)
    kernel(x0s[:, 0].copy(), x0s[:, 1].copy(), n_samples, Ts, shared_exp, use_pow, alive, last, tol, band, tail_start)
    return last, band, alive


def per_sample(kernel: Any, width: int, n_samples: int, Ts: float, repeats: int, **options: bool) -> float:
    """Best CPU seconds per trajectory-sample of a block of `width` trajectories from (1, 0)."""
    x0s = np.tile([1.0, 0.0], (width, 1))
    run_block(kernel, x0s, 10, Ts, **options)
    best = np.inf
    for _ in range(repeats):
        started = time.thread_time()
        run_block(kernel, x0s, n_samples, Ts, **options)
        best = min(best, time.thread_time() - started)
    return best / (width * n_samples)


def packed_share(kernel: Any) -> tuple[int, int, list[str]]:
    """Packed (ymm/zmm) and scalar double instructions in the kernel's assembly, and what it calls."""
    assembly = kernel.inspect_asm(kernel.signatures[0])
    packed = len(re.findall(r"\bv\w+pd\s+[^\n]*%[yz]mm", assembly))
    scalar = len(re.findall(r"\bv\w+sd\s", assembly))
    return packed, scalar, sorted(set(re.findall(r"movabsq\s+\$(\w*(?:exp|log|pow|sin)\w*)", assembly)))


def main() -> None:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    experiment = fotsm.paper_case(2)
    n, Ts = experiment.n_samples(), experiment.Ts
    print(f"Case 2, Ts = {Ts:g} s, {n} samples; CPU ns per trajectory-sample, best of 5")
    steps = (
        ("pow, 5 exp, no fastmath", STRICT, {"shared_exp": False, "use_pow": True}),
        ("exp(a log|x|), 5 exp, no fastmath", STRICT, {"shared_exp": False, "use_pow": False}),
        ("exp(a log|x|), 2 shared exp, no fastmath", STRICT, {"shared_exp": True, "use_pow": False}),
        ("exp(a log|x|), 2 shared exp, fastmath", FAST, {"shared_exp": True, "use_pow": False}),
    )
    for width in (1, 8, 32):
        for name, kernel, options in steps:
            print(f"  block of {width:2d}, {name:<42} {1e9 * per_sample(kernel, width, n, Ts, 5, **options):6.1f}")
    packed, scalar, called = packed_share(FAST)
    print(f"fastmath kernel's assembly: {packed} packed ymm/zmm double instructions, {scalar} scalar; calls {called}")


if __name__ == "__main__":
    main()
