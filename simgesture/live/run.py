"""``simgesture live``: a person's phone flies a scenario in real time.

The server takes the phone's samples on its thread; the episode loop, on the main thread,
holds each control step until the wall clock reaches it (``WallClockPace``), so recognition,
commander and vehicle run as they do in any mission, only no faster than real time.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from simgesture.live.interrupts import interrupts_set
from simgesture.live.server import LiveServer
from simgesture.live.source import PhoneSource, RunClock
from simgesture.missions.episode import Episode, run_scenario
from simgesture.missions.options import RunOptions
from simgesture.missions.scenario import Scenario
from simgesture.missions.scoring import MissionScore
from simgesture.streams.devices import phone_devices

STATUS_EVERY_S = 0.2


@dataclass
class WallClockPace:
    """``Episode.run``'s pace: waits for the wall clock at each control step, notes how far
    behind it ran and how busy the loop was, and ends the run once ``stop`` is set or
    ``interrupted`` (a plain flag, which a signal handler may set safely)."""

    clock: RunClock
    stop: threading.Event
    on_tick: Callable[[float, float], None] = lambda t, now: None  # (step, when its wait began)
    lags: list[float] = field(default_factory=list)  # s behind the wall clock, per late step
    busy_s: float = 0.0  # the loop's own work, between waits
    interrupted: bool = False
    _resumed: float | None = None

    def __call__(self, t: float) -> bool:
        now = self.clock()
        if self._resumed is not None:
            self.busy_s += now - self._resumed
        self.on_tick(t, now)
        if t > now:
            time.sleep(t - now)  # one control step at most
        else:
            self.lags.append(now - t)
        self._resumed = self.clock()
        return not (self.stop.is_set() or self.interrupted)

    def headroom(self, elapsed_s: float) -> float:
        """Wall time over the loop's own work: how many times real time it could run."""
        return elapsed_s / self.busy_s if self.busy_s > 0 else float("inf")


@dataclass
class LiveReport:
    """What a live run measured besides its score."""

    samples: int
    elapsed_s: float
    headroom: float
    late_steps: int
    worst_lag_s: float
    sample_to_decision_s: list[float]
    refused: dict[str, int]
    dropped: dict[str, int]
    connections: int
    disconnects: int


class _Status:
    """What the page shows, refreshed by the loop and read by the server's thread."""

    def __init__(self) -> None:
        self.snapshot: dict[str, Any] = {"gesture": None, "vehicle": "waiting", "t": 0.0}

    def refresh(self, episode: Episode, t: float) -> None:
        decided = next((d.gesture for d in reversed(episode.decisions) if d.gesture), None)
        vehicle = f"{episode.vehicle.mode.name.lower()} / {episode.commander.state}"
        alert = episode.last_alert
        self.snapshot = {
            "gesture": decided.label if decided else None,
            "vehicle": vehicle,
            "t": t,
            # the loop's word that it does not understand the person (``missions.alert``)
            "alert": None if alert is None else f"{alert.reason} (at {alert.time:.0f} s)",
            "view": episode.view(t).to_dict(),  # what an operator sees, for a synthetic one
        }


def run_live(
    scenario: Scenario,
    options: RunOptions,
    *,
    hand: str = "right",
    server: Callable[..., LiveServer],
    announce: Callable[[LiveServer], None] = lambda server: None,
    stop: threading.Event | None = None,
) -> tuple[MissionScore, LiveReport]:
    """Fly ``scenario`` from a phone in ``hand`` until it ends, the time limit passes or
    ``stop`` is set (Ctrl-C sets it). ``server(on_samples, status, on_connect)`` makes the
    (unstarted) server that feeds the phone's source; it starts once the episode is built, and
    ``announce(server)`` once it listens."""
    _load_model(scenario, options)  # a first load may export its graph for seconds
    clock, stop = RunClock(), stop or threading.Event()
    person = PhoneSource(phone_devices(hand), clock)
    status = _Status()
    live = server(person.add, lambda: status.snapshot, person.new_stream)
    episode_box: list[Episode] = []
    decided_after: list[float] = []
    next_status = [0.0]

    def begin(episode: Episode) -> None:
        """The episode is built: the run's clock starts, and the phone may connect."""
        episode_box.append(episode)
        clock.restart()
        live.start()
        announce(live)

    def on_tick(t: float, now: float) -> None:
        # the step before this one read the newest samples and decided on them
        if person.read_arrival is not None:
            decided_after.append(now - person.read_arrival)
            person.read_arrival = None
        if episode_box and t >= next_status[0]:
            status.refresh(episode_box[0], t)
            next_status[0] = t + STATUS_EVERY_S

    pace = WallClockPace(clock, stop, on_tick)
    try:
        with interrupts_set(lambda: setattr(pace, "interrupted", True)):
            score = run_scenario(scenario, options, person=person, pace=pace, started=begin)
    finally:
        live.stop()
    elapsed = clock()
    report = LiveReport(
        samples=person.samples,
        elapsed_s=elapsed,
        headroom=pace.headroom(elapsed),
        late_steps=len(pace.lags),
        worst_lag_s=max(pace.lags, default=0.0),
        sample_to_decision_s=decided_after,
        refused=dict(live.tally.refused),
        dropped=dict(live.tally.dropped),
        connections=live.tally.connections,
        disconnects=live.tally.disconnects,
    )
    return score, report


def _load_model(scenario: Scenario, options: RunOptions) -> None:
    """Load the run's checkpoint now (a process keeps it), so that its first load, which may
    export and check its graph for seconds, does not hold the real-time loop."""
    from simgesture.missions.recognizers import RecognizerKind, load_recognizer

    choice = options.recognizer or scenario.recognizer.kind
    if choice.kind != RecognizerKind.MODEL:
        raise ValueError(f"a live run flies a model trained on phone streams, not {choice}")
    load_recognizer(choice.file, options.inference)


def with_time_limit(scenario: Scenario, seconds: float | None) -> Scenario:
    return scenario if seconds is None else dataclasses.replace(scenario, time_limit_s=seconds)


def latency_summary(latencies: list[float]) -> str:
    if not latencies:
        return "no samples reached a decision"
    ms = 1000.0 * np.asarray(latencies)
    return (
        f"newest sample to its decision: median {np.median(ms):.0f} ms, "
        f"95th percentile {np.percentile(ms, 95):.0f} ms, worst {ms.max():.0f} ms"
    )
