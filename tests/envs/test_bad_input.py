"""Bad input to the envs: huge actions are clipped, never overflow; stepping a terminated
episode and starting outside the arena are clear errors."""

import gymnasium
import numpy as np
import pytest

import simgesture  # noqa: F401  (registers the envs)
from simgesture.envs.registration import ENVS

ENV_IDS = sorted(ENVS)
START = {
    "simgesture/Quadrotor-v0": {"start_mode": "hover"},
    "simgesture/Rover-v0": {"start_mode": "enabled"},
}


@pytest.fixture(params=ENV_IDS)
def env(request):
    env = gymnasium.make(request.param).unwrapped
    env.reset(seed=0, options=START[request.param])
    yield env
    env.close()


@pytest.mark.parametrize("size", [-1e308, 1e308, -1.7e308, 1e300])
def test_finite_actions_of_any_size_are_clipped(env, size):
    action = np.full(env.action_space.shape, size)
    obs, _, terminated, _, info = env.step(action)
    assert info["action_clipped"] and not terminated
    assert env.observation_space.contains(obs)
    mixed = np.resize([size, -size], env.action_space.shape)
    assert env.step(mixed)[4]["action_clipped"]


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_actions_are_still_rejected(env, bad):
    action = np.full(env.action_space.shape, -1e308)
    action[-1] = bad
    with pytest.raises(ValueError, match="finite"):
        env.step(action)


def test_a_terminated_episode_must_be_reset_before_stepping_on(env):
    env.data.qvel[:3] = 1e12  # as if a solver blew up
    _, _, terminated, _, info = env.step(np.zeros(env.action_space.shape))
    assert terminated and info["diverged"]
    with pytest.raises(gymnasium.error.ResetNeeded, match="reset"):
        env.step(np.zeros(env.action_space.shape))
    env.reset(seed=0)
    assert not env.step(np.zeros(env.action_space.shape))[2]


@pytest.mark.parametrize("start", [{"x": 1e9}, {"y": -10.0}, {"x": 10.5, "y": 0.0}])
def test_a_start_outside_the_arena_is_an_error(env, start):
    message = r"start at .* is outside the arena \(\|x\|, \|y\| < 10 m\)"
    with pytest.raises(ValueError, match=message):
        env.reset(seed=0, options={"start": start})


@pytest.mark.parametrize(
    "start, message",
    [
        ({"x": "far"}, "start.x: expected a finite number, got 'far'"),
        ({"yaw": True}, "start.yaw: expected a finite number, got True"),
        ({"z": float("nan")}, "start.z: expected a finite number"),
    ],
)
def test_a_start_that_is_not_numbers_names_the_key(env, start, message):
    with pytest.raises(ValueError, match=message):
        env.reset(seed=0, options={"start": start})
