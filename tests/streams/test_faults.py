"""Sensor faults: spelt one way, refused clearly, and applied to delivered chunks as said."""

import numpy as np
import pytest

from simgesture.streams.devices import standard_devices
from simgesture.streams.faults import PACKET_S, FaultError, FaultSet
from simgesture.streams.live import SyntheticSource
from simgesture.streams.participants import make_participant, make_session
from simgesture.vocabulary import Gesture

DEVICES = tuple(d.name for d in standard_devices())
HOP = 0.1


def delivered(faults: str, until: float = 12.0, seed: int = 4, fault_seed: int = 0):
    """Every chunk a synthetic operator delivers through ``faults``, hop by hop."""
    style = make_participant(seed, 1001)
    source = SyntheticSource(style, make_session(style, 0, 0, seed, DEVICES))
    source.perform(Gesture.STRAIGHT, at=1.0)
    source.perform(Gesture.LEFT, at=6.0)
    injector = FaultSet.parse(faults).injector(fault_seed)
    chunks = []
    for step in range(1, round(until / HOP) + 1):
        chunks += injector.apply(source.read(step * HOP))
    return chunks


def stream(chunks, stream_id):
    """(times, values) of one stream's delivered samples."""
    mine = [c for c in chunks if c.stream_id == stream_id]
    times = np.concatenate([c.start + np.arange(len(c.values)) / c.rate_hz for c in mine])
    return times, np.concatenate([c.values for c in mine])


@pytest.mark.parametrize(
    "text",
    [
        "none",
        "drop:watch_left@30",
        "drop:all@10+5",
        "loss:0.3",
        "loss:0.3/4",
        "clock:glove_left@10=0.2",
        "drift:watch_right=200",
        "flat:glove_right@5+10",
        "slip:watch_left@20=45",
        "noise:watch_left@3+2=2",
        "drop:watch_left@30+30&loss:0.3",
    ],
)
def test_a_fault_set_is_spelt_one_way(text):
    assert str(FaultSet.parse(text)) == text


@pytest.mark.parametrize(
    "text, message",
    [
        ("drop:wrist@3", "device 'wrist' is not one a drop fault can touch"),
        ("slip:glove_left@3=20", "device 'glove_left' is not one a slip fault can touch"),
        ("flat:watch_left@3", "device 'watch_left' is not one a flat fault can touch"),
        ("loss:1.2", "fraction must be within [0, 1), got 1.2"),
        ("loss:0.3/0.5", "burst is in packets, at least 1"),
        ("drop:watch_left", "a drop fault needs start"),
        ("drop:watch_left@-1", "start must be at least 0 s"),
        ("drop:watch_left@x", "start 'x' is not a number"),
        ("noise:watch_left@3=2", "a noise fault needs duration"),
        ("clock:watch_left@3+2=0.1", "a clock fault has no duration"),
        ("loss:0.3=4", "a loss fault takes no =VALUE"),
        ("bogus:1", "is not a fault: expected KIND"),
        ("", "an empty fault set"),
    ],
)
def test_a_bad_fault_is_refused_with_the_key_and_the_problem(text, message):
    with pytest.raises(FaultError, match="--faults") as error:
        FaultSet.parse(text)
    assert message in str(error.value)


def test_a_table_fault_is_the_same_fault_and_its_errors_name_the_table():
    tables = [{"kind": "drop", "device": "watch_left", "start": 30, "duration": 30}]
    assert FaultSet.from_tables(tables, "s.toml: ") == FaultSet.parse("drop:watch_left@30+30")
    with pytest.raises(FaultError, match=r"s.toml: \[\[faults\]\] #1: a drop fault has no ppm"):
        FaultSet.from_tables([{**tables[0], "ppm": 3}], "s.toml: ")
    with pytest.raises(FaultError, match="duration must be a finite number, got 'long'"):
        FaultSet.from_tables([{**tables[0], "duration": "long"}], "")


def test_no_fault_delivers_the_chunks_unchanged():
    plain, through = delivered("none", 3.0), delivered("loss:0", 3.0)
    assert len(plain) == len(through)
    for a, b in zip(plain, through, strict=True):
        assert a.stream_id == b.stream_id and a.start == b.start
        np.testing.assert_array_equal(a.values, b.values)


def test_a_dropout_delivers_nothing_of_that_device_in_its_span_and_the_rest_untouched():
    chunks = delivered("drop:watch_left@4+3")
    times, _ = stream(chunks, "watch_left.acc")
    assert not np.any((times >= 4.0) & (times < 7.0))
    assert np.any(times < 4.0) and np.any(times >= 7.0)
    other, _ = stream(chunks, "watch_right.acc")
    np.testing.assert_allclose(np.diff(other), 0.01)  # every sample of the other watch


def test_packet_loss_loses_its_fraction_in_bursts_the_same_for_every_modality_of_a_device():
    chunks = delivered("loss:0.3/3", until=60.0)
    acc, _ = stream(chunks, "watch_left.acc")
    gyro, _ = stream(chunks, "watch_left.gyro")
    np.testing.assert_array_equal(acc, gyro)  # one radio packet carries both
    expected = np.arange(1, 6000) / 100.0
    lost = 1 - len(acc) / len(expected)
    assert 0.22 < lost < 0.38
    kept = np.isin(np.round(expected / PACKET_S - 0.5).astype(int), np.floor(acc / PACKET_S))
    packets = ~kept[:: round(PACKET_S * 100)]
    runs = np.diff(np.flatnonzero(np.diff(np.r_[0, packets.astype(int), 0]) != 0))[::2]
    assert 2.0 < runs.mean() < 4.5  # bursts of about three packets, not single losses


def test_faults_are_seeded_the_same_seed_the_same_loss_another_seed_another():
    first = stream(delivered("loss:0.3", 20.0, fault_seed=1), "glove_left.capa")[0]
    again = stream(delivered("loss:0.3", 20.0, fault_seed=1), "glove_left.capa")[0]
    other = stream(delivered("loss:0.3", 20.0, fault_seed=2), "glove_left.capa")[0]
    np.testing.assert_array_equal(first, again)
    assert len(first) != len(other) or not np.array_equal(first, other)


def test_a_flat_glove_reads_its_lowest_capacitance_on_every_channel():
    times, values = stream(delivered("flat:glove_right@5+4"), "glove_right.capa")
    flat = (times >= 5.0) & (times < 9.0)
    assert np.ptp(values[flat], axis=0).max() == 0.0
    np.testing.assert_array_equal(values[flat][0], values[times < 5.0].min(axis=0))
    assert np.ptp(values[times >= 9.0], axis=0).max() > 0.0  # touching again after


def test_a_slipped_watch_still_reads_gravity_and_a_unit_quaternion_but_turned():
    clean = {m: stream(delivered("none"), f"watch_left.{m}") for m in ("acc", "quat")}
    slip = {
        m: stream(delivered("slip:watch_left@0.5=90"), f"watch_left.{m}") for m in ("acc", "quat")
    }
    times, acc = slip["acc"]
    still = times < 0.9  # standing still before the first gesture
    assert np.linalg.norm(acc[still], axis=1).mean() == pytest.approx(1.0, abs=0.05)
    # unit norm, to the 4 decimals a watch's quaternion is written with
    np.testing.assert_allclose(np.linalg.norm(slip["quat"][1], axis=1), 1.0, atol=1e-3)
    after = (times >= 0.5) & still
    # a quarter turn about the forearm (x) swaps y and z; x is untouched
    np.testing.assert_allclose(acc[after, 0], clean["acc"][1][after, 0], atol=1e-9)
    np.testing.assert_allclose(acc[after, 1], clean["acc"][1][after, 2], atol=1e-9)
    assert not np.allclose(acc[after, 1], clean["acc"][1][after, 1], atol=0.05)


def test_a_clock_step_shifts_the_stamps_from_its_start_and_delivers_every_sample():
    clean, _ = stream(delivered("none"), "glove_left.capa")
    stepped, _ = stream(delivered("clock:glove_left@5=0.3"), "glove_left.capa")
    assert len(stepped) == len(clean)
    np.testing.assert_allclose(stepped - clean, np.where(clean >= 5.0, 0.3, 0.0), atol=1e-9)


def test_a_noise_burst_adds_noise_in_its_span_only():
    times, noisy = stream(delivered("noise:watch_right@3+2=3"), "watch_right.gyro")
    _, clean = stream(delivered("none"), "watch_right.gyro")
    burst = (times >= 3.0) & (times < 5.0)
    np.testing.assert_array_equal(noisy[~burst], clean[~burst])
    assert np.abs(noisy[burst] - clean[burst]).mean() > 0.01


def test_a_glove_flat_from_the_start_is_flat_throughout():
    _, values = stream(delivered("flat:glove_left@0", until=4.0), "glove_left.capa")
    assert np.ptp(values, axis=0).max() == 0.0
