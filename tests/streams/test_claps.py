"""Clap synchronisation with imperfect claps."""

import numpy as np

from simgesture.streams.claps import clap_clock_map
from simgesture.streams.types import DeviceRecording, DeviceSpec, Segment

DEVICE = DeviceSpec(
    "watch", "left", 100.0, {"acc": ("ax", "ay", "az")}, sync_columns=("ax", "ay", "az")
)


def recording(clap_times, drift_ppm=35.0, offset=12.3, seconds=120.0, seed=0):
    """A still watch (1 g plus noise) with sharp 5 g spikes at the reference ``clap_times``,
    sampled on a clock that runs ``drift_ppm`` fast from ``offset``."""
    rng = np.random.default_rng(seed)
    reference = np.arange(0.0, seconds, 0.01)
    az = 1.0 + rng.normal(0.0, 0.003, len(reference))
    for t in clap_times:
        az += 4.0 * np.exp(-0.5 * ((reference - t) / 0.008) ** 2)
    device_time = offset + reference * (1 + drift_ppm * 1e-6)
    zeros = np.zeros(len(reference))
    return DeviceRecording("watch", device_time, {"ax": zeros, "ay": zeros, "az": az}), (
        lambda t: (t - offset) / (1 + drift_ppm * 1e-6)
    )


def test_a_missed_first_clap_still_aligns_within_one_sample():
    start = [2.0 + 0.5 * i for i in range(5)]
    end = [110.0 + 0.5 * i for i in range(5)]
    first, last = Segment(start[0], start[-1], "Clap"), Segment(end[0], end[-1], "Clap")
    # The device never registered the first clap (too soft).
    rec, truth = recording(start[1:] + end)
    fitted = clap_clock_map(rec, DEVICE, first, last, "P01/S1/watch.csv")
    error = fitted.to_reference(rec.time) - truth(rec.time)
    assert np.abs(error).max() < 0.01
