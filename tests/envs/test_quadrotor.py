"""Tracking, flight modes and bad input of the quadrotor env."""

import numpy as np
import pytest

from simgesture.envs.quadrotor import FlightMode, QuadrotorEnv
from simgesture.envs.world import BoxObstacle, Geofence, World
from tests.envs.conftest import fly_until, run

G = 9.81


def test_hover_after_takeoff_holds_altitude_within_2cm_for_10s():
    env = QuadrotorEnv()
    env.reset(seed=3)
    assert env.arm() and env.takeoff(1.5)
    fly_until(env, FlightMode.FLYING)
    z = run(env, [0, 0, 0, 0], 10.0)[:, 2]
    assert np.max(np.abs(z - 1.5)) <= 0.02


def test_accelerometer_reads_one_g_at_hover(hovering):
    obs = run(hovering, [0, 0, 0, 0], 2.0)
    magnitude = np.linalg.norm(obs[:, 13:16], axis=1)
    assert np.all(np.abs(magnitude / G - 1.0) <= 0.02)
    # Specific force points up the body z axis at hover.
    assert np.all(obs[:, 15] > 0.98 * G)


def test_vx_step_reaches_and_holds_1_m_per_s(hovering):
    vx = run(hovering, [1.0, 0, 0, 0], 5.0)[:, 7]
    t = np.arange(1, len(vx) + 1) * hovering.control_dt
    reached = np.flatnonzero(vx >= 0.95)
    assert reached.size and t[reached[0]] <= 1.5
    assert vx.max() <= 1.15
    after = vx[t > 1.5]
    assert np.all(np.abs(after - 1.0) <= 0.05)


def test_yaw_rate_is_tracked_within_5_percent(hovering):
    obs = run(hovering, [0, 0, 0, 0.5], 5.0)
    body_rate_z = obs[100:, 12]  # after 1 s
    assert np.all(np.abs(body_rate_z - 0.5) <= 0.025)
    # And the heading really turns: 5 s at 0.5 rad/s, minus the start-up lag.
    qw, qz = obs[-1, 3], obs[-1, 6]
    heading = 2 * np.arctan2(qz, qw)
    assert 2.2 < heading < 2.5


@pytest.mark.parametrize("vz", [0.5, -0.5])
def test_climb_and_descent_at_half_a_metre_per_second(hovering, vz):
    climb = run(hovering, [0, 0, vz, 0], 2.5)[:, 9]
    assert np.all(np.abs(climb[100:] - vz) <= 0.1 * abs(vz))


def test_quaternion_stays_unit_norm_in_manoeuvres(hovering):
    obs = np.concatenate(
        [run(hovering, [1.0, -1.0, 0.5, 1.0], 2.0), run(hovering, [-1.0, 1.0, -0.5, -1.0], 2.0)]
    )
    assert np.allclose(np.linalg.norm(obs[:, 3:7], axis=1), 1.0, atol=1e-9)


def test_takeoff_then_landing_then_disarm():
    env = QuadrotorEnv()
    obs, info = env.reset(seed=1)
    assert env.mode is FlightMode.DISARMED and not info["armed"]
    assert info["ground_contact"] and not info["airborne"]
    assert not env.takeoff(1.5)  # must arm first
    assert env.arm() and env.takeoff(1.5)
    took = fly_until(env, FlightMode.FLYING)
    obs, _, _, _, info = env.step(np.zeros(4))
    assert took < 4.0 and abs(obs[2] - 1.5) < 0.05 and info["airborne"]

    assert env.land()
    fly_until(env, FlightMode.LANDED)
    obs, _, _, _, info = env.step(np.zeros(4))
    assert info["ground_contact"] and not info["airborne"] and info["armed"]
    assert obs[2] < 0.1 and abs(obs[9]) < 0.05
    assert env.disarm() and env.mode is FlightMode.DISARMED


def test_disarm_is_refused_in_the_air_and_says_why(hovering):
    assert not hovering.disarm()
    _, _, _, _, info = hovering.step(np.zeros(4))
    assert hovering.mode is FlightMode.FLYING and info["armed"]
    assert "disarm refused" in info["refusal"]
    _, _, _, _, info = hovering.step(np.zeros(4))
    assert info["refusal"] is None


def test_actions_are_ignored_on_the_ground():
    env = QuadrotorEnv()
    env.reset(seed=0)
    env.arm()
    obs = run(env, [1.0, 0.0, 1.0, 0.0], 1.0)
    _, _, _, _, info = env.step(np.array([1.0, 0.0, 1.0, 0.0]))
    assert info["action_ignored"] and np.all(np.abs(obs[:, 0:3] - obs[0, 0:3]) < 0.01)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_action_raises_a_clear_value_error(hovering, bad):
    with pytest.raises(ValueError, match="finite"):
        hovering.step(np.array([0.0, bad, 0.0, 0.0]))


def test_wrong_shape_action_raises(hovering):
    with pytest.raises(ValueError, match="shape"):
        hovering.step(np.zeros(3))


def test_out_of_range_action_is_clipped_and_reported(hovering):
    _, _, _, _, info = hovering.step(np.array([10.0, 0.0, -9.0, 0.0]))
    assert info["action_clipped"]
    assert info["command"] == (1.0, 0.0, -1.0, 0.0)
    _, _, _, _, info = hovering.step(np.array([1.0, 0.0, 0.0, 0.0]))
    assert not info["action_clipped"]


def test_diverging_simulation_ends_the_episode_with_a_reason(hovering):
    hovering.data.qvel[:3] = 1e12  # as if a solver blew up
    obs, _, terminated, _, info = hovering.step(np.zeros(4))
    assert terminated
    assert "diverged" in info["diverged"]
    assert np.all(np.isfinite(obs))


def test_geofence_breach_and_collision_are_reported():
    world = World(
        boxes=(BoxObstacle("wall", (2.0, 0.0, 1.0), (0.2, 1.0, 1.0)),),
        geofence=Geofence((-5, -5, 0), (1.0, 5, 4)),
    )
    env = QuadrotorEnv(world=world)
    env.reset(seed=0, options={"start_mode": "hover", "start": {"z": 1.0}})
    infos = [env.step(np.array([1.0, 0, 0, 0]))[4] for _ in range(300)]
    assert any(i["geofence_breach"] for i in infos)
    assert not infos[0]["geofence_breach"]
    hits = [i for i in infos if i["collided"]]
    assert hits and hits[0]["collisions"] == ("obstacle_wall",)
