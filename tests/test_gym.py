"""fotsm.gym: an experiment file as a Gymnasium environment. It passes gymnasium's own checker;
its episode under the file's controller is `simulate()`'s run bit for bit (sensor noise, delay,
quantization, actuator limits, tracking); reset(seed=...) is deterministic; the reward is the
one stated; the action space is the actuator's limits."""

import warnings
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

import fotsm  # noqa: E402
import fotsm.gym  # noqa: E402
from fotsm.errors import ConfigurationError  # noqa: E402
from fotsm.gym import ENV_ID, ControllerPolicy, ExperimentEnv, Reward  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASE2 = ROOT / "examples" / "paper_case2.toml"
REAL_LOOP = ROOT / "examples" / "manipulator_real_loop.toml"
SWEEP = ROOT / "examples" / "sweep_case2.toml"


def episode(env: gymnasium.Env, seed: int, policy=None, options=None) -> tuple[np.ndarray, list[float], dict]:
    """The states and rewards of one episode (the file's controller by default)."""
    observation, info = env.reset(seed=seed, options=options)
    policy = policy or ControllerPolicy(env)
    if isinstance(policy, ControllerPolicy):
        policy.reset()
    states, rewards = [info["x"]], []
    while True:
        observation, reward, terminated, truncated, info = env.step(policy(observation, info))
        states.append(info["x"])
        rewards.append(reward)
        if terminated or truncated:
            return np.array(states), rewards, info


@pytest.mark.parametrize("file", [CASE2, REAL_LOOP, SWEEP], ids=["case2", "real-loop", "sweep-x0"])
def test_gymnasiums_checker_passes(file: Path) -> None:
    env = gymnasium.make(ENV_ID, experiment=file, overrides={"simulation.T": 0.2})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # its advice on unbounded and unnormalised spaces
        check_env(env.unwrapped)


def test_an_episode_under_the_files_controller_is_simulate_bit_for_bit() -> None:
    """The real loop: encoder quantization, velocity noise, a one-sample delay, a computation
    delay and torque limits on the two-link arm tracking its reference."""
    overrides = {"simulation.T": 1.0}
    env = ExperimentEnv(REAL_LOOP, overrides=overrides)
    states, rewards, info = episode(env, seed=5, options={"trajectory": 0})
    _, experiment = fotsm.load_experiment(REAL_LOOP, fotsm.files.overrides.as_overrides(overrides))
    result = fotsm.simulate(experiment)
    assert np.array_equal(states, result.x) and info["status"] == "OK" and len(rewards) == result.t.size - 1
    assert np.array_equal(env.action_space.low, [-25.0, -20.0]) and np.array_equal(env.action_space.high, [25.0, 20.0])
    errors = result.x - np.hstack([result.reference.sample(result.t, order) for order in (0, 1)])
    expected = -(np.sum(errors[1:] ** 2, axis=1) + 0.01 * np.sum(result.inputs[:-1] ** 2, axis=1)) * result.Ts
    assert np.allclose(rewards, expected, rtol=1e-12, atol=0)  # the stated reward, on the tracking errors


def test_reset_with_a_seed_is_deterministic_and_draws_the_files_initial_states() -> None:
    env = ExperimentEnv(SWEEP, overrides={"simulation.T": 0.05})
    first, again, other = (env.reset(seed=seed)[1] for seed in (3, 3, 4))
    assert np.array_equal(first["x"], again["x"]) and first["trajectory"] == again["trajectory"]
    assert not np.array_equal(first["x"], other["x"])
    draws = np.array([env.reset(seed=seed)[1]["x"] for seed in range(200)])
    assert np.all(np.abs(draws) <= 2.0) and draws.std(axis=0).min() > 0.8  # [sweep.system.x0]: uniform on [-2, 2]
    a, b = (episode(env, seed=11)[0] for _ in range(2))
    assert np.array_equal(a, b)
    assert np.array_equal(env.reset(seed=1, options={"x0": [0.5, 0.0]})[1]["x"], [0.5, 0.0])
    assert np.array_equal(ExperimentEnv(CASE2).reset(seed=9)[1]["x"], [1.0, 0.0])  # no [sweep]: the file's x0


def test_an_episode_ends_when_the_state_diverges() -> None:
    env = ExperimentEnv(CASE2, overrides={"simulation.divergence_bound": 5.0}, reward=Reward(state_weight=2.0, effort_weight=0.0))
    states, rewards, info = episode(env, seed=0, policy=lambda observation, info: np.array([500.0]))
    assert info["status"] == "DIVERGED" and np.max(np.abs(states[-1])) > 5.0 >= np.max(np.abs(states[-2]))
    assert np.isfinite(rewards).all() and rewards[-1] == pytest.approx(-2.0 * states[-1] @ states[-1] * 1e-4)


def test_bad_input_is_refused_in_one_line() -> None:
    env = ExperimentEnv(CASE2)
    env.reset(seed=0)
    with pytest.raises(ConfigurationError, match=r"^action must be 1 finite number\(s\); got"):
        env.step(np.array([np.nan]))
    with pytest.raises(ConfigurationError, match=r"^reset options must be x0 and/or trajectory; got seed"):
        env.reset(options={"seed": 1})
    with pytest.raises(ConfigurationError, match="x0 must have 2 entries"):
        env.reset(options={"x0": [1.0]})
    with pytest.raises(ConfigurationError, match=r"^--set simulation\.Ts=0: simulation\.Ts must be greater than 0"):
        ExperimentEnv(CASE2, overrides=["simulation.Ts=0"])
    with pytest.raises(ConfigurationError, match=r"^state_weight must be >= 0"):
        Reward(state_weight=-1.0)
    with pytest.raises(ConfigurationError, match="ControllerPolicy takes a fotsm environment"):
        ControllerPolicy(gymnasium.make("Pendulum-v1"))


def test_an_experiment_object_is_an_environment_too() -> None:
    experiment = fotsm.paper_case(1).replace(T=0.1)
    states, _, info = episode(ExperimentEnv(experiment), seed=0)
    assert np.array_equal(states, fotsm.simulate(experiment).x) and info["status"] == "OK"
