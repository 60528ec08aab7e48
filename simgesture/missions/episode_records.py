"""What the episode loop appends to its run log, made into records: the synthetic operator
of a seed (whose performances are logged, to re-synthesise its samples), a window's verdict,
and the control steps batched per simulated second."""

from __future__ import annotations

import dataclasses
import functools
import hashlib
from pathlib import Path
from typing import Any

import numpy as np

from simgesture.missions.scenario import Scenario
from simgesture.recognition.decisions.online import ModelBackend
from simgesture.runlog.log import EventLog, plain
from simgesture.runlog.schema import PERFORMANCE, TRUTH
from simgesture.streams.devices import device_set
from simgesture.streams.live import SyntheticSource
from simgesture.streams.motions import NORMAL, Emphasis
from simgesture.streams.participants import make_participant, make_session
from simgesture.vocabulary import Gesture


def synthetic_source(scenario: Scenario, seed: int) -> SyntheticSource:
    """The synthetic operator of ``seed`` on ``scenario``: a participant style the bundled
    recogniser never saw (the scenario's ``participant_seed`` draws them), in a session of its
    own, wearing the scenario's devices. Every draw its sensors make follows from these, so a
    run log's performances re-synthesise its samples (``missions.export``)."""
    devices = device_set(scenario.operator.devices)
    style = make_participant(seed, scenario.operator.participant_seed)
    conditions = make_session(style, 0, 0, seed, tuple(d.name for d in devices))
    return SyntheticSource(style, conditions, devices=devices)


VERDICT_DECIMALS = 5  # a verdict's scores, LLRs and weights as the log keeps them


def _rounded(values, decimals: int) -> list | None:
    """``values`` to ``decimals`` as plain lists (a NaN or infinity as None)."""
    if values is None:
        return None
    rounded = np.round(np.asarray(values, float), decimals)
    return rounded.tolist() if np.isfinite(rounded).all() else plain(rounded)


def verdict_record(verdict) -> dict[str, Any] | None:
    """A window's verdict as the log keeps it: the streams it read, the fused class scores
    (vocabulary order), the Null score, per-stream LLRs and attention weights (or None), each
    to ``VERDICT_DECIMALS`` decimals."""
    if verdict is None:
        return None
    return {
        "streams": list(verdict.streams),
        "scores": _rounded(verdict.scores, VERDICT_DECIMALS),
        "null": None if verdict.null is None else round(float(verdict.null), VERDICT_DECIMALS),
        "llr": _rounded(verdict.llr, VERDICT_DECIMALS),
        "attention": _rounded(verdict.attention, VERDICT_DECIMALS),
    }


def file_digest(path: Path | None) -> str | None:
    """sha256 of the recogniser's file (a checkpoint, a confusion matrix), None without one;
    read once per process and file version."""
    if path is None:
        return None
    stat = path.stat()
    return _digest(path, stat.st_size, stat.st_mtime_ns)


@functools.lru_cache(maxsize=16)
def _digest(path: Path, size: int, mtime_ns: int) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def fusion_of(backend) -> str | None:
    """``"llr"``, ``"attention"``, another fusion, ``"none"`` (no model), or ``None`` where the
    model does not say (an exported graph: it may give either)."""
    if not isinstance(backend, ModelBackend):
        return "none"
    return getattr(getattr(backend.recognizer, "config", None), "fusion", None)


class LoggedBody:
    """The synthetic body as the operator drives it, each performance logged (what was
    started, to re-synthesise it) with the truth it leaves (the labelled segments, which only
    the scorer reads)."""

    def __init__(self, source: SyntheticSource, log: EventLog) -> None:
        self.source, self.log = source, log

    @property
    def busy_until(self) -> float:
        return self.source.busy_until

    def perform(self, gesture: Gesture, at: float, emphasis: Emphasis = NORMAL):
        self.log.append(
            PERFORMANCE,
            at,
            gesture=gesture.label,
            emphasis=dataclasses.asdict(emphasis),
        )
        known = len(self.source.labels)
        segment = self.source.perform(gesture, at=at, emphasis=emphasis)
        for label in self.source.labels[known:]:
            self.log.append(TRUTH, None, segment=[label.start, label.end, label.label])
        return segment


class StepBatch:
    """The control steps since the last vehicle record, as the log keeps them (positions to
    the µm, quaternions to 1e-7, set-points to 1e-6)."""

    def __init__(self) -> None:
        self.t0: float | None = None
        self.position: list[tuple[float, ...]] = []
        self.quaternion: list[tuple[float, ...]] = []
        self.setpoint: list[list[float]] = []
        self.collided: list[int] = []
        self.breach: list[int] = []

    def add(self, t: float, vehicle, action: list[float]) -> None:
        if self.t0 is None:
            self.t0 = t
        self.position.append(vehicle.position)
        self.quaternion.append(vehicle.quaternion)
        self.setpoint.append(action)
        self.collided.append(int(vehicle.collided))
        self.breach.append(int(vehicle.geofence_breach))

    def fields(self, dt: float) -> dict[str, Any]:
        """The batch's record fields, plain JSON values already (``EventLog.append_plain``)."""
        return {
            "t0": self.t0,
            "dt": dt,
            "position": _rounded(self.position, 6),
            "quaternion": _rounded(self.quaternion, 7),
            "setpoint": _rounded(self.setpoint, 6),
            "collided": self.collided,
            "breach": self.breach,
        }
