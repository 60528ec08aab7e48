"""Invariants that every registered simgesture env must satisfy."""

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import simgesture  # noqa: F401  (registers the envs)
from simgesture.envs.registration import DEFAULT_EPISODE_SECONDS, ENVS

ENV_IDS = sorted(ENVS)
START = {
    "simgesture/Quadrotor-v0": {"start_mode": "hover"},
    "simgesture/Rover-v0": {"start_mode": "enabled"},
}


def rollout(env, seed, steps=300):
    obs, _ = env.reset(seed=seed, options=START[env.spec.id if env.spec else None])
    rng = np.random.default_rng(seed)
    trajectory = [obs]
    for _ in range(steps):
        action = rng.uniform(env.action_space.low, env.action_space.high)
        trajectory.append(env.step(action)[0])
    return np.array(trajectory)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_check_env_passes_without_warnings(env_id):
    env = gymnasium.make(env_id, render_mode="rgb_array").unwrapped
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    assert [str(w.message) for w in caught] == []
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_make_vec_sync_steps_four_envs(env_id):
    envs = gymnasium.make_vec(env_id, num_envs=4, vectorization_mode="sync")
    obs, _ = envs.reset(seed=7)
    assert obs.shape == (4, *envs.single_observation_space.shape)
    for _ in range(20):
        obs, _, terminated, _, _ = envs.step(envs.action_space.sample())
    assert np.all(np.isfinite(obs)) and obs.shape[0] == 4 and not terminated.any()
    envs.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_same_trajectory_bit_for_bit(env_id):
    first = rollout(gymnasium.make(env_id), seed=11)
    second = rollout(gymnasium.make(env_id), seed=11)
    other = rollout(gymnasium.make(env_id), seed=12)
    assert np.array_equal(first, second)
    assert not np.array_equal(first, other)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_observations_stay_in_the_space_with_unit_quaternions(env_id):
    env = gymnasium.make(env_id)
    trajectory = rollout(env, seed=5)
    assert all(env.observation_space.contains(o) for o in trajectory)
    assert np.allclose(np.linalg.norm(trajectory[:, 3:7], axis=1), 1.0, atol=1e-9)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_renders_chase_and_onboard_cameras_headless(env_id):
    env = gymnasium.make(env_id, render_mode="rgb_array", width=160, height=120)
    env.reset(seed=0)
    for image in (env.render(), env.unwrapped.onboard_image()):
        assert image.shape == (120, 160, 3) and image.dtype == np.uint8
        assert image.std() > 5  # a real picture, not a blank buffer
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_registered_time_limit_truncates(env_id):
    """A made env, left to hold still, is truncated (not terminated) once the default episode
    length of sim time has passed, and not a step before."""
    env = gymnasium.make(env_id)
    env.reset(seed=0, options=START[env_id])
    hold = np.zeros(env.action_space.shape)
    truncated, info = False, {"time": 0.0}
    while not truncated and info["time"] <= DEFAULT_EPISODE_SECONDS + 1.0:
        _, _, terminated, truncated, info = env.step(hold)
        assert not terminated, info["time"]
    assert truncated, f"not truncated by {info['time']:.2f} s"
    assert info["time"] == pytest.approx(DEFAULT_EPISODE_SECONDS, abs=1e-6)
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_unknown_reset_option_is_an_error(env_id):
    env = gymnasium.make(env_id).unwrapped
    with pytest.raises(ValueError, match="start_mod"):
        env.reset(seed=0, options={"start_mod": "hover"})
