"""Live sources: sensor streams delivered chunk by chunk on a simulated clock.

``ReplaySource`` plays back a synchronised session; ``SyntheticSource`` synthesises as time
goes by, performing whatever gestures its operator decides on. Both deliver ``StreamChunk``s
with the units and sample grids of a synchronised ``Stream`` (sample k of a stream at
``k / rate_hz`` on the reference timeline), so downstream code cannot tell them apart.
"""

from __future__ import annotations

import math

import numpy as np

from simgesture.streams.devices import standard_devices
from simgesture.streams.motions import NORMAL, Emphasis, build_gesture, build_null
from simgesture.streams.participants import ParticipantStyle, SessionConditions
from simgesture.streams.protocol import Sway, Timeline
from simgesture.streams.types import DeviceSpec, Segment, Session, StreamChunk
from simgesture.streams.wearer import Wearer
from simgesture.vocabulary import NULL_LABEL, Gesture


def _first_index_at_or_after(t: float, rate_hz: float) -> int:
    return math.ceil(round(t * rate_hz, 9))


class ReplaySource:
    """Plays a synchronised session back: ``read(until)`` gives every sample before ``until``
    not yet delivered."""

    def __init__(self, session: Session) -> None:
        self.session = session
        self._next = {sid: 0 for sid in session.streams}
        self.time = min(s.start for s in session.streams.values())

    @property
    def end(self) -> float:
        return max(s.start + len(s.values) / s.rate_hz for s in self.session.streams.values())

    def read(self, until: float) -> list[StreamChunk]:
        chunks = []
        for sid, stream in self.session.streams.items():
            stop = min(
                len(stream.values),
                max(0, _first_index_at_or_after(until - stream.start, stream.rate_hz)),
            )
            first = self._next[sid]
            if stop > first:
                chunks.append(
                    StreamChunk(
                        sid,
                        stream.start + first / stream.rate_hz,
                        stream.rate_hz,
                        stream.values[first:stop],
                    )
                )
                self._next[sid] = stop
        self.time = max(self.time, until)
        return chunks


class SyntheticSource:
    """A synthetic operator wearing the standard devices, performing on request.

    ``perform(gesture)`` queues a gesture after whatever is being performed (or at a given
    time); between gestures the operator stands idle. ``read(until)`` synthesises the samples
    up to ``until``. ``labels`` is the ground truth so far.
    """

    def __init__(
        self,
        participant: ParticipantStyle,
        conditions: SessionConditions,
        start: float = 0.0,
        devices: tuple[DeviceSpec, ...] | None = None,
    ) -> None:
        self.participant, self.conditions = participant, conditions
        self.rng = np.random.default_rng(conditions.seed)
        self.timeline = Timeline(start, Sway.draw(participant.sway, self.rng))
        self.devices = devices or standard_devices()
        self._wearer = Wearer(participant, conditions, self.rng, self.devices)
        self._next = {d.name: _first_index_at_or_after(start, d.rate_hz) for d in self.devices}
        self._labels: list[Segment] = []
        self.time = start

    @property
    def labels(self) -> tuple[Segment, ...]:
        return tuple(self._labels)

    def twin(self, seed: tuple[int, ...] | int) -> SyntheticSource:
        """This person in this session, the devices as drawn for it (the IMUs' biases and
        heading, the strap and grip, the gloves' fit), from the start, performing and
        sensing with draws of its own from ``seed``: the enrolment before a mission, as worn
        for it, in motions the mission will not repeat."""
        twin = SyntheticSource(self.participant, self.conditions, devices=self.devices)
        twin.rng = np.random.default_rng(seed)
        twin._wearer.draw_noise_from(twin.rng)
        return twin

    @property
    def busy_until(self) -> float:
        """When the operator is free to start another gesture."""
        return self.timeline.end

    def perform(
        self, gesture: Gesture, at: float | None = None, emphasis: Emphasis = NORMAL
    ) -> Segment:
        """Queue ``gesture`` to start at ``at`` (or as soon as the operator is free), performed
        with ``emphasis`` (larger, slower); without one the streams are as they always were."""
        start = max(self.timeline.end, self.time if at is None else at)
        if start > self.timeline.end:
            idle_start = self.timeline.append(
                build_null("idle", start - self.timeline.end, self.conditions.motion, self.rng)
            )
            self._labels.append(Segment(idle_start, start, NULL_LABEL))
        clip = build_gesture(gesture, self.conditions.motion, self.rng, emphasis)
        begin = self.timeline.append(clip)
        segment = Segment(begin, self.timeline.end, gesture.label)
        self._labels.append(segment)
        return segment

    def skeleton(self, times: np.ndarray) -> np.ndarray:
        """The arm skeleton's points (N, K, 3) at ``times``, in the operator's own frame."""
        return self._wearer.body.skeleton(self.timeline.pose(times))

    def read(self, until: float) -> list[StreamChunk]:
        """Every device's samples from where it stopped up to ``until``. Devices at one rate
        share their sample times, and the body is posed once for them (``Wearer.pose_at``);
        each then draws its noise in device order, as it always did."""
        spans: dict[tuple[int, int, float], list[str]] = {}
        for device in self.devices:
            first = self._next[device.name]
            stop = _first_index_at_or_after(until, device.rate_hz)
            if stop > first:
                spans.setdefault((first, stop, device.rate_hz), []).append(device.name)
        posed = {}
        for (first, stop, rate), names in spans.items():
            times = np.arange(first, stop) / rate
            body = self._wearer.pose_at(self.timeline, times, tuple(names))
            posed |= {name: (times, body) for name in names}
        chunks = []
        for device in self.devices:
            if device.name not in posed:
                continue
            times, body = posed[device.name]
            values = self._wearer.read(device.name, body, times)
            for modality in device.modalities:
                chunks.append(
                    StreamChunk(
                        device.stream_id(modality), times[0], device.rate_hz, values[modality]
                    )
                )
            self._next[device.name] = _first_index_at_or_after(until, device.rate_hz)
        self.time = max(self.time, until)
        return chunks
