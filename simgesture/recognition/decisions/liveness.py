"""Which sensor streams are delivering: live, stale or absent, from when their samples arrive.

A stream is *live* while its samples keep arriving, *stale* once none has arrived for
``STALE_AFTER_S`` on the reference clock (a watch's link dropped, its battery died), and
*absent* when nothing has ever arrived or nothing for a whole window. Arrival, not the samples'
own timestamps, decides: a device whose clock steps still delivers. The recogniser gives the
model only what is live (``online.ModelBackend``); a stale stream's window is never decided on.

Whether what is live is enough to decide from is the checkpoint's to say
(``recognition.device_subsets``); ``Sensing`` is that verdict for one hop.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Iterable
from dataclasses import dataclass

from simgesture.streams.types import StreamChunk

STALE_AFTER_S = 0.5  # the one threshold: no sample for this long and a stream is stale


class Liveness(enum.Enum):
    LIVE = "live"
    STALE = "stale"
    ABSENT = "absent"


@dataclass(frozen=True)
class StreamChange:
    """A stream's change of state at ``time``."""

    time: float
    stream_id: str
    state: Liveness
    silent_s: float  # how long nothing had arrived (0 for a stream coming live)

    def describe(self) -> str:
        if self.state is Liveness.LIVE:
            return f"{self.stream_id} live"
        if math.isinf(self.silent_s):
            return f"{self.stream_id} absent (never delivered)"
        return f"{self.stream_id} {self.state.value} (nothing for {self.silent_s:.1f} s)"


@dataclass(frozen=True)
class Sensing:
    """What the recogniser can decide from at one hop."""

    usable: bool
    used: tuple[str, ...]  # the streams the model is given (live, a full window each)
    reason: str  # why not usable ("" when usable)


class StreamLiveness:
    """Every expected stream's state, updated from the chunks as they arrive."""

    def __init__(self, stream_ids: Iterable[str], absent_after_s: float) -> None:
        if not absent_after_s > STALE_AFTER_S:
            raise ValueError(
                f"a stream turns absent after a window ({absent_after_s} s), which must be "
                f"longer than it takes to turn stale ({STALE_AFTER_S} s)"
            )
        self.absent_after_s = absent_after_s
        self._arrived: dict[str, float] = dict.fromkeys(stream_ids, -math.inf)
        self.states: dict[str, Liveness] = dict.fromkeys(self._arrived, Liveness.ABSENT)

    def update(self, t: float, chunks: list[StreamChunk]) -> list[StreamChange]:
        """Note what arrived at ``t``; the streams whose state changed."""
        for chunk in chunks:
            if chunk.stream_id in self._arrived and len(chunk.values):
                self._arrived[chunk.stream_id] = t
        changes = []
        for stream_id, arrived in self._arrived.items():
            silent = t - arrived
            if silent < STALE_AFTER_S:
                state = Liveness.LIVE
            elif silent < self.absent_after_s:
                state = Liveness.STALE
            else:
                state = Liveness.ABSENT
            if state is not self.states[stream_id]:
                self.states[stream_id] = state
                changes.append(
                    StreamChange(t, stream_id, state, 0.0 if state is Liveness.LIVE else silent)
                )
        return changes

    def live(self) -> tuple[str, ...]:
        return tuple(s for s, state in self.states.items() if state is Liveness.LIVE)
