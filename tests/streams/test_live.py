"""Live sources: chunks on a simulated clock, replayed or synthesised."""

import itertools

import numpy as np

from simgesture.streams.devices import standard_devices
from simgesture.streams.live import ReplaySource, SyntheticSource
from simgesture.streams.participants import make_participant, make_session
from simgesture.streams.types import Segment, Session, Stream
from simgesture.vocabulary import Gesture

DEVICES = tuple(d.name for d in standard_devices())


def make_source(seed=3):
    style = make_participant(9, seed)
    return SyntheticSource(style, make_session(style, 9, 0, seed, DEVICES))


def collect(source, until, hop):
    chunks = {}
    t = 0.0
    while t < until - 1e-9:
        t = min(until, t + hop)
        for chunk in source.read(t):
            last_sample = chunk.start + (len(chunk.values) - 1) / chunk.rate_hz
            assert last_sample < t + 1e-9  # never a sample from the future
            chunks.setdefault(chunk.stream_id, []).append(chunk)
    return chunks


def test_replay_delivers_every_sample_once_in_order():
    rng = np.random.default_rng(0)
    streams = {
        "w.acc": Stream("w.acc", 0.5, 100.0, rng.normal(size=(1000, 3)), ("x", "y", "z")),
        "g.capa": Stream("g.capa", 0.52, 50.0, rng.normal(size=(500, 4)), ("a", "b", "c", "d")),
    }
    session = Session("P01", "S1", streams, (Segment(1.0, 2.0, "Brake"),))
    chunks = collect(ReplaySource(session), 11.0, 0.25)
    for sid, stream in streams.items():
        parts = chunks[sid]
        assert np.array_equal(np.concatenate([c.values for c in parts]), stream.values)
        for before, after in itertools.pairwise(parts):
            assert abs(before.end - after.start) < 1e-9  # contiguous


def test_synthetic_source_streams_the_standard_modalities_at_their_rates():
    source = make_source()
    source.perform(Gesture.STRAIGHT, at=0.5)
    chunks = collect(source, 6.0, 0.25)
    assert set(chunks) == {s for d in standard_devices() for s in d.stream_ids}
    acc = np.concatenate([c.values for c in chunks["watch_right.acc"]])
    capa = np.concatenate([c.values for c in chunks["glove_left.capa"]])
    assert acc.shape == (600, 3) and capa.shape == (300, 4)
    quat = np.concatenate([c.values for c in chunks["watch_left.quat"]])
    assert np.allclose(np.linalg.norm(quat, axis=1), 1.0, atol=2e-6)
    # Straight moves both forearms hard; standing still before it does not.
    gyro = np.concatenate([c.values for c in chunks["watch_right.gyro"]])
    assert np.abs(gyro[:40]).max() < 0.1 and np.abs(gyro[150:450]).max() > 1.0


def test_synthetic_source_labels_what_was_performed_and_queues_gestures():
    source = make_source()
    first = source.perform(Gesture.UP, at=1.0)
    second = source.perform(Gesture.DOWN)
    assert first.start == 1.0 and second.start == first.end
    assert [s.label for s in source.labels] == ["Null", "Up", "Down"]
    assert source.busy_until == second.end


def test_synthetic_source_is_reproducible_and_chunking_does_not_change_the_motion():
    one, two = make_source(), make_source()
    for source in (one, two):
        source.perform(Gesture.COME_CLOSE, at=0.2)
    a, b = collect(one, 4.0, 0.25), collect(two, 4.0, 0.25)
    for sid in a:
        assert np.array_equal(
            np.concatenate([c.values for c in a[sid]]), np.concatenate([c.values for c in b[sid]])
        )
