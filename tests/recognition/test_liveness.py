"""Streams that stop: liveness, what the model is given, and when the loop can decide."""

import numpy as np
import pytest

from simgesture.missions.recognizers import BUNDLED_MODEL, load_recognizer
from simgesture.recognition.decisions.liveness import STALE_AFTER_S, Liveness, StreamLiveness
from simgesture.recognition.decisions.online import ModelBackend, OnlineRecognizer, StreamBuffer
from simgesture.recognition.model.device_subsets import INFO_KEY, is_usable, subset_name
from simgesture.streams.devices import standard_devices
from simgesture.streams.faults import FaultSet
from simgesture.streams.live import SyntheticSource
from simgesture.streams.participants import make_participant, make_session
from simgesture.streams.types import StreamChunk
from simgesture.vocabulary import Gesture

DEVICES = tuple(d.name for d in standard_devices())
HOP = 0.25
LEFT_WATCH = ("watch_left.acc", "watch_left.gyro", "watch_left.quat")


def chunk(stream_id, start, n, rate=100.0, value=0.0):
    return StreamChunk(stream_id, start, rate, np.full((n, 3), value))


def test_a_stream_goes_stale_then_absent_then_live_and_each_change_is_told_once():
    liveness = StreamLiveness(["a", "b"], absent_after_s=3.0)
    changes = liveness.update(0.1, [chunk("a", 0.0, 10), chunk("b", 0.0, 10)])
    assert {c.state for c in changes} == {Liveness.LIVE} and len(changes) == 2
    assert liveness.update(0.1 + STALE_AFTER_S - 0.01, [chunk("b", 0.1, 10)]) == []
    changes = liveness.update(0.1 + STALE_AFTER_S, [chunk("b", 0.2, 10)])
    assert [(c.stream_id, c.state) for c in changes] == [("a", Liveness.STALE)]
    assert "nothing for 0.5 s" in changes[0].describe()
    assert liveness.update(1.0, [chunk("b", 0.3, 10)]) == []  # told once
    changes = liveness.update(3.1, [chunk("b", 0.4, 10)])
    assert [(c.stream_id, c.state) for c in changes] == [("a", Liveness.ABSENT)]
    changes = liveness.update(4.0, [chunk("a", 3.9, 10), chunk("b", 0.5, 10)])
    assert [(c.stream_id, c.state) for c in changes] == [("a", Liveness.LIVE)]
    assert liveness.live() == ("a", "b")


def test_the_samples_arrival_not_their_stamps_keeps_a_stream_live():
    liveness = StreamLiveness(["a"], absent_after_s=3.0)
    liveness.update(0.1, [chunk("a", 0.0, 10)])
    liveness.update(5.0, [chunk("a", 0.1, 10)])  # a clock far behind, still delivering
    assert liveness.states["a"] is Liveness.LIVE


def test_a_short_gap_is_filled_on_the_line_and_a_long_one_starts_the_window_afresh():
    buffer = StreamBuffer(length=20, rate_hz=100.0)
    buffer.add(StreamChunk("a", 0.0, 100.0, np.zeros((10, 1))))
    buffer.add(StreamChunk("a", 0.13, 100.0, np.full((10, 1), 4.0)))  # 3 samples lost
    assert buffer.full and len(buffer.values) == 20
    np.testing.assert_allclose(buffer.values[6:12, 0], [0, 1, 2, 3, 4, 4])  # 3 dropped off
    buffer.add(StreamChunk("a", 0.23 + STALE_AFTER_S + 0.1, 100.0, np.ones((5, 1))))
    assert not buffer.full and len(buffer.values) == 5


@pytest.fixture(scope="module")
def bundled():
    return load_recognizer(BUNDLED_MODEL.file, "torch")  # its tensors() shows the mask


def drive(recognizer, faults, until, seed=5):
    """An online recogniser fed by a synthetic operator through ``faults``; per hop (t,
    decision, the streams used)."""
    style = make_participant(seed, 1001)
    source = SyntheticSource(style, make_session(style, 0, 0, seed, DEVICES))
    for i, gesture in enumerate([Gesture.STRAIGHT, Gesture.LEFT, Gesture.STOP] * 4):
        source.perform(gesture, at=1.0 + 5.0 * i)
    online = OnlineRecognizer(ModelBackend(recognizer))
    injector = FaultSet.parse(faults).injector(0)
    hops = []
    for step in range(1, round(until / HOP) + 1):
        t = step * HOP
        decision = online.update(t, injector.apply(source.read(t)))
        hops.append((t, decision, online.sensing.used, online.sensing.usable))
    return hops, online


def test_a_stale_stream_is_absent_to_the_model_and_used_again_after_a_full_window(bundled):
    hops, _ = drive(bundled, "drop:watch_left@8+4", until=20.0)
    used = {t: set(streams) for t, _, streams, _ in hops}
    assert set(LEFT_WATCH) <= used[7.75]
    stale_from, back_at = 8.0 + STALE_AFTER_S, 12.0 + bundled.window.length_s
    for t, decision, streams, usable in hops:
        if stale_from <= t < back_at:
            assert not set(LEFT_WATCH) & set(streams), t  # never its frozen window
            assert usable and decision.verdict is not None  # still deciding from the rest
            assert not set(LEFT_WATCH) & set(decision.verdict.streams)
    assert set(LEFT_WATCH) <= used[back_at + HOP]


def test_a_verdict_without_a_stream_is_the_model_s_verdict_with_that_slot_absent(bundled):
    hops, online = drive(bundled, "drop:watch_left@8+4", until=10.0)
    verdict = hops[-1][1].verdict
    windows = {s: online.backend._buffers[s].values[None] for s in verdict.streams}
    assert len(windows) == 5
    expected = bundled.classify(windows).scores[0].numpy()
    assert sorted(verdict.scores) == pytest.approx(sorted(expected), abs=1e-5)
    _, present = bundled.tensors(windows)
    assert present[0].tolist() == [0.0 if s in LEFT_WATCH else 1.0 for s in bundled.stream_ids]


def test_a_device_absent_from_the_start_does_not_stop_the_others_deciding(bundled):
    hops, _ = drive(bundled, "drop:glove_right@0", until=8.0)
    deciding = [t for t, decision, _, usable in hops if usable and decision.verdict is not None]
    assert deciding and deciding[0] <= bundled.window.length_s + HOP


def test_gloves_alone_are_too_weak_to_decide_from_and_nothing_is_decided(bundled):
    hops, online = drive(bundled, "drop:watch_left@5&drop:watch_right@5", until=9.0)
    _, decision, _, usable = hops[-1]
    assert not usable and decision.gesture is None and decision.verdict is None
    assert "glove_left+glove_right alone decides" in decision.reason
    assert online.sensing_lost is not None  # it had been usable before


def test_usable_subsets_follow_the_checkpoint_s_measured_figures():
    info = {INFO_KEY: {"accuracy": {"a": 0.9, "b": 0.2, "a+b": 0.95}, "measured_on": "x"}}
    assert is_usable(info, ("a",)) == (True, "")
    usable, reason = is_usable(info, ("b",))
    assert not usable and "b alone decides 20% of gestures right" in reason
    assert is_usable(info, ("b", "a"))[0] and subset_name(("b", "a")) == "a+b"
    assert is_usable(info, ()) == (False, "no sensor stream is live")
    assert is_usable({}, ("b",)) == (True, "")  # never measured: any device will do
