"""Physical sanity of the synthetic operator and its wearables."""

import numpy as np
import pytest

from simgesture import rotation as quat
from simgesture.streams.devices import ImuNoise, Watch
from simgesture.streams.motions import MotionStyle, build_gesture
from simgesture.streams.operator import ARM, FINGERS, OperatorBody
from simgesture.streams.participants import make_participant, make_session
from simgesture.streams.protocol import Timeline
from simgesture.streams.synth import synthesize_session
from simgesture.vocabulary import GESTURES, Gesture

QUIET = ImuNoise(acc_noise=0.0, acc_bias=0.0, gyro_noise=0.0, gyro_bias=0.0, heading_walk=0.0)
BODY = OperatorBody()


DEFAULT_STYLE = MotionStyle()


def perform(
    gesture: Gesture, rate_hz: float = 100.0, style: MotionStyle = DEFAULT_STYLE, seed: int = 0
):
    """Timeline, sample times and kinematics of one performance of ``gesture``."""
    timeline = Timeline()
    timeline.append(build_gesture(gesture, style, np.random.default_rng(seed)))
    times = np.arange(0.0, timeline.end, 1.0 / rate_hz)
    return timeline, times, timeline.kinematics(times)


def watch_values(gesture, side, noise=QUIET, strap=0.0, rate_hz=100.0):
    _, times, (q, qd, qdd) = perform(gesture, rate_hz)
    readings = BODY.imu(q, qd, qdd, sites=(f"watch_{side}",))[f"watch_{side}"]
    return times, q, Watch(strap, np.random.default_rng(1), noise).modalities(readings, times)


def test_still_wrist_reads_one_g_and_no_rotation():
    timeline = Timeline()  # nothing performed: standing at rest, no sway
    times = np.arange(0.0, 10.0, 0.01)
    q, qd, qdd = timeline.kinematics(times)
    readings = BODY.imu(q, qd, qdd, sites=("watch_left",))["watch_left"]
    values = Watch(0.3, np.random.default_rng(2)).modalities(readings, times)  # real noise
    magnitude = np.linalg.norm(values["acc"], axis=1)
    assert abs(magnitude.mean() - 1.0) <= 0.02
    assert np.all(np.abs(magnitude - 1.0) <= 0.02)
    assert np.all(np.abs(values["gyro"].mean(axis=0)) < 0.03)  # bias only


@pytest.mark.parametrize(
    "gesture", [Gesture.ENGINE_START_LEFT, Gesture.COME_CLOSE, Gesture.MOVE_AWAY]
)
def test_integrating_the_gyro_reproduces_the_orientation_change(gesture):
    times, _, values = watch_values(gesture, "right", strap=0.4, rate_hz=1000.0)
    integrated = quat.integrate_body_rates(values["quat"][0], values["gyro"][:-1], np.diff(times))
    for i in range(0, len(times), 500):
        relative = quat.multiply(quat.conjugate(values["quat"][i]), integrated[i])
        angle = 2 * np.degrees(np.arccos(np.clip(abs(relative[0]), 0.0, 1.0)))
        assert angle < 1.0, f"{angle:.2f} deg off at t = {times[i]:.2f} s"


def test_session_quaternions_stay_unit_norm():
    style = make_participant(0, seed=5)
    conditions = make_session(
        style, 0, 0, 5, ("watch_left", "watch_right", "glove_left", "glove_right")
    )
    raw, _ = synthesize_session(style, conditions)
    for side in ("left", "right"):
        columns = raw.recordings[f"watch_{side}"].columns
        q = np.stack(
            [columns[c] for c in ("quaternionW", "quaternionX", "quaternionY", "quaternionZ")],
            axis=1,
        )
        assert np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=2e-6)


def held_gravity(gesture: Gesture, side: str) -> np.ndarray:
    """Mean acceleration direction in the watch frame while the gesture is held/repeated."""
    times, _, values = watch_values(gesture, side)
    middle = (times > 1.0) & (times < times[-1] - 1.0)
    g = values["acc"][middle].mean(axis=0)
    return g / np.linalg.norm(g)


def test_up_and_down_differ_in_the_gravity_direction_at_the_wrist():
    for side in ("left", "right"):
        up, down = held_gravity(Gesture.UP, side), held_gravity(Gesture.DOWN, side)
        assert np.dot(up, down) < -0.5  # palms up vs palms down: gravity roughly reversed


def glove_capacitance(gesture: Gesture) -> np.ndarray:
    from simgesture.streams.devices import Glove

    _, times, (q, qd, qdd) = perform(gesture, rate_hz=50.0)
    readings = BODY.imu(q, qd, qdd, sites=("glove_right",))["glove_right"]
    glove = Glove(np.ones(4), np.full(4, 2000.0), np.random.default_rng(3))
    return glove.modalities(q[:, FINGERS["right"]], q[:, ARM["right"].start + 5], readings, times)[
        "capa"
    ]


def test_brake_and_release_brake_differ_in_the_glove_and_hardly_in_the_imu():
    # Same arm path: the wrist sees the same gravity direction and hardly any rotation.
    imu_gap = np.linalg.norm(
        held_gravity(Gesture.BRAKE, "right") - held_gravity(Gesture.RELEASE_BRAKE, "right")
    )
    cap_brake, cap_release = (
        glove_capacitance(Gesture.BRAKE),
        glove_capacitance(Gesture.RELEASE_BRAKE),
    )
    # Brake ends in a fist, Release Brake ends open: compare the last held second.
    hold = slice(-60, -40)
    index_gap = cap_brake[hold, 1].mean() - cap_release[hold, 1].mean()
    assert imu_gap < 0.05
    assert index_gap > 300  # counts


def motion_energy(gesture: Gesture, side: str) -> float:
    _, _, values = watch_values(gesture, side)
    return float(np.sqrt((values["gyro"] ** 2).sum(axis=1).mean()))


@pytest.mark.parametrize("gesture", [Gesture.BRAKE_FIRE_RIGHT, Gesture.CUT_ENGINE_RIGHT])
def test_a_left_arm_gesture_moves_the_left_watch_more(gesture):
    assert motion_energy(gesture, "left") > 2 * motion_energy(gesture, "right")
    mirror = gesture.mirror
    assert motion_energy(mirror, "right") > 2 * motion_energy(mirror, "left")


def test_every_gesture_starts_and_ends_at_rest_and_moves_the_arms():
    for gesture in GESTURES:
        timeline, _, (q, _, _) = perform(gesture)
        _, ends, _ = timeline.kinematics(np.array([0.0, timeline.end]))
        assert np.abs(ends).max() < 1e-3, gesture.label  # still at both ends
        assert np.abs(q - q[0]).max() > np.radians(20), gesture.label


def test_left_handed_performers_mirror_one_armed_gestures():
    left = MotionStyle(left_handed=True)
    _, _, (q_right, *_) = perform(Gesture.BRAKE)
    _, _, (q_left, *_) = perform(Gesture.BRAKE, style=left)
    assert np.allclose(q_right[:, ARM["right"]], q_left[:, ARM["left"]])


def test_a_twin_wears_the_devices_as_drawn_and_draws_its_own_noise():
    """The enrolment before a mission: the same person, the watch strapped and biased as for
    the mission, in motions and noise of its own."""
    from simgesture.streams.devices import device_set
    from simgesture.streams.live import SyntheticSource
    from simgesture.streams.participants import make_participant, make_session

    devices = device_set("marshalling")
    style = make_participant(5, 1000)

    def source(seed):
        conditions = make_session(style, 0, 0, seed, tuple(d.name for d in devices))
        return SyntheticSource(style, conditions, devices=devices)

    mission = source(5)
    twin, stranger = mission.twin((5, 101)), source(6)

    def at_rest(s):
        (quat,) = [c.values for c in s.read(2.0) if c.stream_id == "watch_right.quat"]
        return quat

    mine, theirs, other = at_rest(mission), at_rest(twin), at_rest(stranger)
    assert not np.array_equal(mine, theirs)  # noise of its own
    assert np.abs(mine.mean(axis=0) - theirs.mean(axis=0)).max() < 0.02  # the same heading
    assert np.abs(mine.mean(axis=0) - other.mean(axis=0)).max() > 0.05  # another session's
