"""Enrolment before a mission: the operator performs a short prompted protocol, and the model
recogniser adapts to them from it (``recognition.enrolment``).

The protocol: 2 s of rest, then every gesture of the mission's vocabulary ``TRIALS`` times, in
a shuffled order each round, with ``GAP_S`` of rest before each, and 1 s of rest at the end. For
the quadrotor's 20 gestures that took 178 to 231 s of the person's time for five operators
(their tempo sets it); the rover's vocabulary is smaller, and a mission that keeps to a few
gestures (``commander.vocabulary``) prompts those only. The synthetic operator performs it in
the mission's session, wearing the mission's devices as drawn for it (``SyntheticSource.twin``),
in motions of its own.
"""

from __future__ import annotations

import numpy as np

from simgesture.recognition.data.segments import session_segments
from simgesture.recognition.data.windows import session_windows
from simgesture.recognition.model.checkpoint import Recognizer
from simgesture.recognition.training.enrolment import Enrolment, enrol, enrolment_labels
from simgesture.streams.devices import standard_manifest
from simgesture.streams.live import SyntheticSource
from simgesture.streams.types import Session, Stream
from simgesture.vocabulary import COMMAND_TABLE, Gesture, Vehicle

TRIALS = 2  # of each gesture: the guard cross-fits on two halves
GAP_S = 1.0  # rest before each prompted gesture
REST_S = 2.0  # at the start


def prompted_session(source: SyntheticSource, gestures: list[Gesture], seed: int) -> Session:
    """``source`` performs the protocol for ``gestures``; its streams and labels as a session."""
    rng = np.random.default_rng((seed, 11))
    at = source.time + REST_S
    for _ in range(TRIALS):
        for index in rng.permutation(len(gestures)):
            source.perform(gestures[index], at=at)
            at = source.busy_until + GAP_S
    chunks = source.read(source.busy_until + 1.0)
    streams = {
        c.stream_id: Stream(
            c.stream_id,
            c.start,
            c.rate_hz,
            c.values,
            tuple(str(i) for i in range(c.values.shape[1])),
        )
        for c in chunks
    }
    return Session("operator", "enrolment", streams, source.labels)


def enrolment_gestures(
    recognizer: Recognizer, vehicle: Vehicle, vocabulary: tuple[str, ...] = ()
) -> list[Gesture]:
    """What the protocol prompts: the gestures the mission's commander obeys (its vocabulary,
    or the vehicle's whole table) that the recogniser knows."""
    return [
        g
        for g in COMMAND_TABLE[vehicle]
        if g.label in recognizer.classes and (not vocabulary or g.label in vocabulary)
    ]


def enrol_operator(
    recognizer: Recognizer,
    source: SyntheticSource,
    vehicle: Vehicle,
    seed: int,
    vocabulary: tuple[str, ...] = (),
) -> tuple[Enrolment, Session]:
    """Run the protocol of the mission's ``vocabulary`` (() for ``vehicle``'s whole table)
    with ``source``, wearing its devices, and adapt ``recognizer``."""
    session = prompted_session(source, enrolment_gestures(recognizer, vehicle, vocabulary), seed)
    manifest = standard_manifest(devices=source.devices)
    windows = session_windows(session, manifest, recognizer.stream_ids, recognizer.window)
    labelled = enrolment_labels(recognizer, windows, list(manifest.classes))
    table = session_segments([session], recognizer.classes)
    return enrol(recognizer, labelled, table), session
