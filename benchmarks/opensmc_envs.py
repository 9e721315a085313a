"""fotsm's controllers as outside clients of opensmc 2.0.0's Gymnasium environments, beside
opensmc's own NFTSMC and ITSMC, measured with opensmc's metrics.

Environments (`gymnasium.make(ID)`, opensmc's defaults):
- `OpenSMC/DoubleIntegrator-v0`: x'' = u, x0 uniform on [-3, 3]^2, |u| <= 10, dt = 1e-3, 5 s,
  reward -(x^2 + 0.01 u^2) per step;
- `OpenSMC/InvertedPendulum-v0`: the cart-pole upright, theta0 and theta0' uniform on
  [-0.2, 0.2], cart on [-0.1, 0.1], |u| <= 30, dt = 2e-3, 10 s, reward
  -(theta^2 + 0.1 x_cart^2 + 0.001 u^2) per step, terminated when |theta| > 0.5 or |x| > 5.

Every controller acts at the environment's dt on the controlled pair (x, x') of the double
integrator, (theta, theta') of the pendulum: the second-order chain of the paper's Eq. (1),
theta'' = f + b u. The pendulum is underactuated: no controller here (opensmc's two
included) acts on the cart, which drifts freely (its cost is in the reward). A controller
without a model is given the input gain b0 = b(0) = -1/(l M) = -2 of the pendulum at rest
upright (opensmc's NFTSMC as its `g_input`; the others through u = v / b0), and for the
double integrator b0 = 1. fotsm's model-based law gets the pendulum's f and b with the cart's
friction left out. Gains are chosen once, by the rules stated in `CONTROLLERS`, not tuned on
these metrics. fotsm's controllers run through `SampledController.step()`.

Metrics, per episode, averaged over the seeds: the environment's return (opensmc's reward),
and opensmc.metrics' `rmse`, `settling_time` (2 % of the initial error), `chattering_index`
(total variation of u) and `control_effort` (integral of u^2) on the controlled coordinate;
and how many episodes terminated early; and the wall time per step of the episode (the
environment's own step included; the controllers' construction, and so fotsm's compiling,
left out).

Run: .venv/bin/python benchmarks/opensmc_envs.py [--seeds 20]  (needs `pip install -e '.[bench]'`)
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np
import opensmc
import opensmc.envs  # registers the environments
from opensmc import metrics
from opensmc.controllers import ITSMC, NFTSMC

from fotsm.catalog.controllers import build_controller
from fotsm.systems.expression_system import ExpressionSystem

Policy = Callable[[float, np.ndarray], float]


@dataclass(frozen=True)
class Environment:
    """An opensmc environment: its id, the controlled pair in its state, the input gain b0
    at rest, and the pair's dynamics as fotsm expressions (f, b of x1, x2)."""

    id: str
    pair: tuple[int, int]
    b0: float
    f: str
    b: str


# The pendulum's theta'' with opensmc's defaults M = 1, m = 0.1, l = 0.5, g = 9.81 and the cart's
# friction left out: M_tot = M + m - m cos^2 theta (opensmc.plants.InvertedPendulum).
M_TOT = "(1.1 - 0.1*cos(x1)**2)"
ENVIRONMENTS = (
    Environment("OpenSMC/DoubleIntegrator-v0", (0, 1), 1.0, "0", "1"),
    Environment(
        "OpenSMC/InvertedPendulum-v0",
        (2, 3),
        -2.0,
        f"(-0.1*0.5*x2**2*sin(x1)*cos(x1) + 1.1*9.81*sin(x1))/(0.5*{M_TOT})",
        f"-cos(x1)/(0.5*{M_TOT})",
    ),
)

#: fotsm's controllers: the paper's two laws with the manifold of Cases 1-2 (alpha = 9/16,
#: beta = 10, 7), Case 1's k + eta and gamma for the model-based law, Case 2's for the
#: model-free one, and Feng et al.'s law with the same manifold; the model-free law and
#: super-twisting through the input gain b0.
FOTSM = {
    "fotsm model-based": ("model-based", {"alpha": "9/16", "beta": [10, 7], "k_eta": 3, "gamma": 50}, False),
    "fotsm model-free": ("model-free", {"alpha": "9/16", "beta": [10, 7], "k_eta": 40, "gamma": 50, "chi": 5}, True),
    "fotsm super-twisting": ("super-twisting", {"poles": [-5], "k1": 6, "k2": 5, "f": 0.0, "b": 1.0}, True),
}


def fotsm_policy(environment: Environment, dt: float, kind: str, params: dict[str, Any], through_b0: bool) -> tuple[Policy, Any]:
    """u = the fotsm controller's step() on the pair (over b0 for a law without the model)."""
    plant = ExpressionSystem(2, f=environment.f, b=environment.b)
    controller = build_controller(kind, plant, dt, **params)
    scale = 1.0 / environment.b0 if through_b0 else 1.0
    return (lambda t, pair: scale * float(controller.step(t, pair))), controller


def opensmc_policy(environment: Environment, dt: float, name: str) -> tuple[Policy, Any]:
    """opensmc's NFTSMC (its g_input = b0) or ITSMC (over b0), with their default gains, at dt."""
    if name == "opensmc NFTSMC":
        controller = NFTSMC(g_input=environment.b0, dt=dt)
        return (lambda t, pair: float(controller.compute(t, pair, np.zeros(2))[0])), controller
    controller = ITSMC(dt=dt)
    return (lambda t, pair: float(controller.compute(t, pair, np.zeros(2))[0]) / environment.b0), controller


def episode(env: gymnasium.Env, environment: Environment, policy: Policy, seed: int) -> dict[str, float]:
    """One episode: the return and opensmc's metrics of the controlled coordinate."""
    observation, _ = env.reset(seed=seed)
    dt = env.unwrapped.dt
    i, j = environment.pair
    times, pairs, inputs, total, terminated, k = [], [], [], 0.0, False, 0
    started = time.perf_counter()
    while True:
        pair = np.array([observation[i], observation[j]], dtype=np.float64)
        u = float(np.clip(policy(k * dt, pair), -env.unwrapped.u_max, env.unwrapped.u_max))
        times.append(k * dt)
        pairs.append(pair)
        inputs.append(u)
        observation, reward, terminated, truncated, _ = env.step(np.array([u], dtype=np.float32))
        total += reward
        k += 1
        if terminated or truncated:
            break
    elapsed = time.perf_counter() - started
    x = np.array(pairs)
    result = {
        "t": np.array(times),
        "x": x,
        "e": x[:, :1],
        "u": np.array(inputs)[:, None],
        "s": x[:, :1],
        "xref": np.zeros_like(x),
    }
    return {
        "return": total,
        "rmse": metrics.rmse(result),
        "settling_time": metrics.settling_time(result) if not terminated else math.nan,
        "chattering_index": metrics.chattering_index(result),
        "control_effort": metrics.control_effort(result),
        "terminated": float(terminated),
        "steps": float(k),
        "seconds": elapsed,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    args = parser.parse_args()
    print(f"opensmc {opensmc.__version__}, gymnasium {gymnasium.__version__}, {args.seeds} seeds (0..{args.seeds - 1}) per cell")
    for environment in ENVIRONMENTS:
        env = gymnasium.make(environment.id)
        dt = env.unwrapped.dt
        print(f"\n{environment.id} (dt = {dt:g} s, |u| <= {env.unwrapped.u_max:g}):")
        print("| controller | return | rmse | settling time (s) | chattering index | control effort | terminated | ms/step |")
        print("|---|---|---|---|---|---|---|---|")
        names = ["opensmc NFTSMC", "opensmc ITSMC", *FOTSM]
        for name in names:
            rows = []
            # Built once and reset per episode: a model-based law on an expression plant compiles
            # its model's closure at its first step, once per controller built (about 2 s).
            policy, controller = (
                fotsm_policy(environment, dt, *FOTSM[name]) if name in FOTSM else opensmc_policy(environment, dt, name)
            )
            for seed in range(args.seeds):
                controller.reset()
                rows.append(episode(env, environment, policy, seed))
            per_step = 1e3 * sum(row["seconds"] for row in rows) / sum(row["steps"] for row in rows)
            mean = {
                key: float(np.nanmean([row[key] for row in rows])) if any(np.isfinite(row[key]) for row in rows) else math.nan
                for key in rows[0]
            }
            settled = "not reached" if math.isnan(mean["settling_time"]) else f"{mean['settling_time']:.3f}"
            print(
                f"| {name} | {mean['return']:.4g} | {mean['rmse']:.4g} | {settled} | {mean['chattering_index']:.4g} | "
                f"{mean['control_effort']:.4g} | {int(sum(row['terminated'] for row in rows))} of {args.seeds} | {per_step:.3f} |"
            )


if __name__ == "__main__":
    main()
