"""A run's Rerun recording, made from its log (``RecordingSink``).

The sink takes the run log's records as they are appended (or as a stored log is read back:
``missions.export``) and turns them into arrays for ``viz.MissionRecorder``, the one buffering
layer (it gathers them into chunks and writes them every few seconds of simulation; only viz
imports rerun). The onboard photos are written as PNG files beside it (``write_photos``).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from simgesture.atomic import write_bytes
from simgesture.missions.run_score import command_events
from simgesture.missions.running_scores import RunningScores
from simgesture.missions.scenario import Scenario
from simgesture.recognition.decisions.rules import softmax, with_null_column
from simgesture.rotation import from_axis_angle, rotate
from simgesture.runlog.schema import GOAL, HOP, PHOTO, STATE, VEHICLE
from simgesture.streams.operator import SKELETON_SITES
from simgesture.streams.types import StreamChunk, modality_of
from simgesture.teleop.commander import Event
from simgesture.vocabulary import GESTURES, Vehicle


def _bones() -> list[tuple[int, int]]:
    """Neck → shoulder → elbow → wrist → index tip, on both sides."""
    index = {name: i for i, name in enumerate(SKELETON_SITES)}
    bones = []
    for side in ("left", "right"):
        chain = [
            "neck",
            *(f"{part}_{side}" for part in ("shoulder", "elbow", "wrist", "index_tip")),
        ]
        bones += [(index[a], index[b]) for a, b in itertools.pairwise(chain)]
    return bones


SKELETON_BONES = _bones()
SKELETON_HZ = 10.0
SCORE_HZ = 1.0
SENSOR_AXES = {"acc": ("xyz", "g"), "gyro": ("xyz", "rad/s"), "quat": ("wxyz", None)}
"""Axis letters and unit of a modality's columns (the recorded format's units: acceleration in
g with gravity, rotation rate in rad/s, a unit quaternion w-first); others are numbered."""


def sensor_columns(modality: str, count: int) -> tuple[list[str], str | None]:
    """The column names and the unit of a modality with ``count`` columns."""
    axes, unit = SENSOR_AXES.get(modality, ("", None))
    if len(axes) == count:
        return list(axes), unit
    return [str(i) for i in range(count)], None


LIVE_FLUSH_S = 0.5

Camera = Callable[[float], np.ndarray]  # the onboard frame at a time of the run


class RecordingSink:
    """A run's log, record by record, sent to a ``viz.MissionRecorder`` (a sink of
    ``runlog.EventLog``): the recording is a function of the log. Beside a hop record it takes
    the extras the log leaves out: the sensor chunks (``chunks``), the operator's skeleton
    (``skeleton``: times -> points, None for a live person) and, beside a photo, its image;
    ``camera`` renders an onboard frame when one is due."""

    def __init__(
        self,
        path: Path,
        scenario: Scenario,
        header: dict[str, Any],
        camera_fps: float,
        camera: Camera | None,
        watch: str | None = None,
        running: RunningScores | None = None,
    ) -> None:
        """``header``: the run log's header (the recogniser's streams and fusion say whether
        per-modality LLRs or attention weights come: neither from the oracle or a confusion
        model). ``running``: the run's running scores when the log already feeds them to
        another sink (the episode's); else the sink keeps and feeds its own."""
        from simgesture.viz.blueprint import Framing
        from simgesture.viz.recorder import MissionRecorder

        classes = [g.label for g in GESTURES]
        recognizer = header["recognizer"]
        stream_ids = list(recognizer["streams"]) or list(header["worn"])
        fusion = recognizer["fusion"]
        llr, attention = fusion in ("llr", None), fusion in ("attention", None)
        self.recorder = MissionRecorder(
            path,
            f"{scenario.name}-seed{header['seed']}-{recognizer['choice']}",
            sensor_streams=stream_ids,
            classes=classes,
            camera=camera_fps > 0,
            photos=bool(scenario.mission.photo_targets),
            llr=llr,
            attention=attention,
            framing=Framing.of_mission(scenario.world, scenario.operator.position),
            # watched live: series reach the viewer every half second, not every five
            **({"watch": watch, "flush_every_s": LIVE_FLUSH_S} if watch else {}),
        )
        self.recorder.world(scenario.world, scenario.operator.position, scenario.operator.yaw)
        self.classes, self.stream_ids = classes, stream_ids
        self.camera = camera
        self.camera_period = 1.0 / camera_fps if camera_fps > 0 else math.inf
        # no camera: no frame at all (it used to log one at the first hop, and set up a
        # renderer for it: a third of a second)
        self._next_camera = 0.0 if camera_fps > 0 and camera is not None else math.inf
        self._next_skeleton = 0.0
        self._next_score = 0.0
        self._events: list[Event] = []  # the command log's lines since the last hop
        self._skeleton: Callable[[np.ndarray], np.ndarray | None] | None = None
        self._t = 0.0
        self._setpoint_names = (
            ["vx", "vy", "vz", "yaw_rate"]
            if scenario.vehicle == Vehicle.QUADROTOR
            else ["v", "omega"]
        )
        self._feeds_running = running is None
        self.running = running or RunningScores(scenario.operator.position, header["control_dt"])
        yaw = scenario.operator.yaw
        self._operator_rotation = from_axis_angle(np.array([0.0, 0.0, 1.0]), yaw)
        self._operator_offset = np.array([*scenario.operator.position, 0.0])

    def write(self, record: dict[str, Any], extras: Mapping[str, Any]) -> None:
        if self._feeds_running:
            self.running.write(record, extras)
        kind = record["kind"]
        if kind == VEHICLE:
            self._vehicle(record)
        elif kind == STATE:
            self.recorder.states(np.array([record["t"]]), [record["state"]])
        elif kind == GOAL:
            goal = record["goal"]
            if goal is None:
                self.recorder.goal(record["t"], None)
            else:
                self.recorder.goal(record["t"], goal["name"], goal["position"], goal["radius"])
        self._events += command_events(record)
        if kind == HOP:
            self._hop(record, extras)
        elif kind == PHOTO and "image" in extras:
            self.recorder.photo(record["t"], extras["image"], record["name"])

    def _vehicle(self, batch: dict[str, Any]) -> None:
        """A batch of control steps: poses and set-points."""
        times = batch["t0"] + batch["dt"] * np.arange(len(batch["position"]))
        self.recorder.vehicle(times, np.array(batch["position"]), np.array(batch["quaternion"]))
        self.recorder.setpoints(times, np.array(batch["setpoint"]), self._setpoint_names)

    def _hop(self, hop: dict[str, Any], extras: Mapping[str, Any]) -> None:
        t = self._t = hop["t"]
        if t >= self._next_camera:
            self.recorder.camera(t, self.camera(t))
            self._next_camera = t + self.camera_period
        self._send_sensors(extras.get("chunks", ()))
        if hop["verdict"] is not None:
            self._send_verdict(t, hop["verdict"])
        if hop["decision"]["gesture"] is not None:
            self._send_decision(t, hop["decision"]["gesture"], hop["verdict"])
        self._send_events()
        self._skeleton = extras.get("skeleton", self._skeleton)
        self._send_skeleton(t)
        if t >= self._next_score:
            terms = self.running.terms()
            self.recorder.scores(np.array([t]), {k: np.array([v]) for k, v in terms.items()})
            self._next_score = t + 1.0 / SCORE_HZ

    def _send_events(self) -> None:
        if self._events:
            self.recorder.events(
                np.array([e.time for e in self._events]),
                [e.kind for e in self._events],
                [
                    f"{e.gesture or '-'} -> {e.command or '-'}"
                    + (f": {e.reason}" if e.reason else "")
                    for e in self._events
                ],
            )
            self._events = []

    def _send_sensors(self, chunks) -> None:
        by_stream: dict[str, list[StreamChunk]] = {}
        for chunk in chunks:
            by_stream.setdefault(chunk.stream_id, []).append(chunk)
        for stream_id, parts in by_stream.items():
            times = np.concatenate([c.start + np.arange(len(c.values)) / c.rate_hz for c in parts])
            values = np.concatenate([c.values for c in parts])
            columns, unit = sensor_columns(modality_of(stream_id), values.shape[1])
            self.recorder.sensors(stream_id, times, values, columns, unit)

    def _send_verdict(self, t: float, verdict: dict[str, Any]) -> None:
        """One window's class scores, Null score and attention weights (where it has them)."""
        attention = verdict["attention"]
        self.recorder.recognition(
            np.array([t]),
            np.asarray(verdict["scores"], dtype=float)[None],
            self.classes,
            None if attention is None else np.asarray(attention, dtype=float)[None],
            self.stream_ids if attention is not None else (),
            None if verdict["null"] is None else np.array([verdict["null"]], dtype=float),
        )

    def _send_decision(self, t: float, label: str, verdict: dict[str, Any] | None) -> None:
        """A decided gesture, its confidence and (LLR fusion) each modality's LLR for it."""
        probability = score = math.nan
        llr = None
        if verdict is not None and label in self.classes:
            j = self.classes.index(label)
            scores = np.asarray(verdict["scores"], dtype=float)
            probability = float(softmax(with_null_column(scores, verdict["null"]))[j])
            score = float(scores[j])
            if verdict["llr"] is not None:
                llr = np.asarray(verdict["llr"], dtype=float)[:, j]
        self.recorder.decisions(
            np.array([t]),
            [label],
            [probability],
            [score],
            None if llr is None else llr[None],
            self.stream_ids,
        )

    def _send_skeleton(self, t: float) -> None:
        """The operator's arms at ``SKELETON_HZ`` up to ``t``."""
        times = np.arange(self._next_skeleton, t + 1e-9, 1.0 / SKELETON_HZ)
        points = self._skeleton(times) if len(times) and self._skeleton is not None else None
        if points is not None:  # a live person's arms are not tracked
            world = rotate(self._operator_rotation, points)
            self.recorder.operator(times, world + self._operator_offset, SKELETON_BONES)
            self._next_skeleton = times[-1] + 1.0 / SKELETON_HZ

    def close(self, complete: bool) -> None:
        self._send_events()
        self._send_skeleton(self._t)
        self.recorder.close()


def write_photos(folder: Path, photos: list[tuple[float, np.ndarray]]) -> list[Path]:
    """The mission's photos as ``folder/photo_<i>_<t>s.png``, in place of any photos an earlier
    run left there (other files are kept); the folder only while it holds something."""
    for stale in folder.glob("photo_*.png"):
        stale.unlink()
    written = []
    if photos:
        import imageio.v3 as iio

        folder.mkdir(parents=True, exist_ok=True)
        for i, (t, image) in enumerate(photos):
            written.append(folder / f"photo_{i:02d}_{t:07.2f}s.png")
            write_bytes(written[-1], bytes(iio.imwrite("<bytes>", image, extension=".png")))
    elif folder.is_dir() and not any(folder.iterdir()):
        folder.rmdir()
    return written
