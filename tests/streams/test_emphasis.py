"""An emphasised performance is larger or slower; without one the streams are unchanged."""

import numpy as np
import pytest

from simgesture.streams.devices import standard_devices
from simgesture.streams.live import SyntheticSource
from simgesture.streams.motions import NORMAL, Emphasis, MotionStyle, build_gesture
from simgesture.streams.participants import make_participant, make_session
from simgesture.vocabulary import Gesture

DEVICES = tuple(d.name for d in standard_devices())


def perform(emphasis=None, gesture=Gesture.STRAIGHT, seed=5):
    """The streams of one performance from rest, and its segment."""
    style = make_participant(2, seed)
    source = SyntheticSource(style, make_session(style, 2, 0, seed, DEVICES))
    segment = (
        source.perform(gesture, at=0.5)
        if emphasis is None
        else source.perform(gesture, at=0.5, emphasis=emphasis)
    )
    chunks = source.read(segment.end + 0.5)
    return {c.stream_id: c for c in chunks}, segment


def during(chunk, segment):
    times = chunk.start + np.arange(len(chunk.values)) / chunk.rate_hz
    return chunk.values[(times >= segment.start) & (times < segment.end)]


def test_no_emphasis_and_normal_emphasis_give_the_same_streams():
    plain, plain_segment = perform()
    normal, normal_segment = perform(NORMAL)
    assert plain_segment == normal_segment
    for sid, chunk in plain.items():
        assert np.array_equal(chunk.values, normal[sid].values), sid


@pytest.mark.parametrize("stream", ["watch_right.gyro", "watch_right.acc"])
def test_a_larger_amplitude_moves_the_wrists_more(stream):
    plain, segment = perform()
    larger, larger_segment = perform(Emphasis(amplitude=1.3))
    assert larger_segment == segment  # amplitude alone keeps the timing
    spread = [during(s[stream], segment).var(axis=0).sum() for s in (plain, larger)]
    assert spread[1] > 1.2 * spread[0]


def test_a_slower_tempo_lengthens_the_performance_by_its_factor():
    _, segment = perform()
    _, slower = perform(Emphasis(tempo=0.8))
    assert slower.end - slower.start == pytest.approx((segment.end - segment.start) / 0.8)


def test_emphasis_draws_nothing_so_later_performances_stay_in_step():
    style, rng = MotionStyle(), np.random.default_rng(1)
    build_gesture(Gesture.STRAIGHT, style, rng, Emphasis(1.2, 0.85))
    after_emphasis = rng.random()
    rng = np.random.default_rng(1)
    build_gesture(Gesture.STRAIGHT, style, rng)
    assert rng.random() == after_emphasis


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_emphasis_rejects_what_is_not_a_positive_factor(bad):
    with pytest.raises(ValueError, match="Emphasis"):
        Emphasis(amplitude=bad)
    with pytest.raises(ValueError, match="Emphasis"):
        Emphasis(tempo=bad)


@pytest.mark.parametrize("gesture", [Gesture.LEFT, Gesture.RIGHT])
def test_the_other_side_convention_performs_what_the_other_convention_usually_does(gesture):
    egocentric = MotionStyle(icao_convention=False)
    icao = MotionStyle(icao_convention=True)
    usual = build_gesture(gesture, icao, np.random.default_rng(4))
    switched = build_gesture(
        gesture, icao, np.random.default_rng(4), Emphasis(other_convention=True)
    )
    other = build_gesture(gesture, egocentric, np.random.default_rng(4))
    assert np.allclose(switched.poses, other.poses)
    assert not np.allclose(usual.poses, other.poses)  # the conventions are mirror images


def test_the_side_convention_leaves_gestures_without_a_side_convention_alone():
    icao = MotionStyle(icao_convention=True)
    usual = build_gesture(Gesture.STRAIGHT, icao, np.random.default_rng(4))
    switched = build_gesture(
        Gesture.STRAIGHT, icao, np.random.default_rng(4), Emphasis(other_convention=True)
    )
    assert np.allclose(usual.poses, switched.poses)
