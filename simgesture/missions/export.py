"""A stored run's Rerun recording, made after the fact from its log (``export_recording``).

The log keeps what the run observed and did but not its sensor samples: those are
re-synthesised from the seed, the operator's logged performances replayed in the order they
happened (every draw the sensors make follows from them), and the faults applied again by an
injector drawn from the same seed. A live run's log keeps its samples, which are read back.
Camera frames and photos are rendered again at the logged poses. The records then go through
the same ``RecordingSink`` a flown run's went through.
"""

from __future__ import annotations

import bisect
from pathlib import Path
from typing import Any

import numpy as np

from simgesture.envs.quadrotor import QuadrotorEnv
from simgesture.envs.rover import RoverEnv
from simgesture.missions.episode_records import synthetic_source
from simgesture.missions.recording import RecordingSink
from simgesture.missions.stored import ended_log, faults_of, scenario_of
from simgesture.runlog.reader import RunLog, RunLogError
from simgesture.runlog.schema import HOP, PERFORMANCE, PHOTO, SAMPLES, VEHICLE
from simgesture.streams.motions import Emphasis
from simgesture.streams.types import StreamChunk
from simgesture.vocabulary import Gesture, Vehicle


class Poses:
    """The vehicle's logged poses, looked up by time: a frame at hop ``t`` shows the pose of
    the control step before it (the hop comes before that step's physics)."""

    def __init__(self, log: RunLog) -> None:
        self.times: list[float] = []
        self.poses: list[tuple[list[float], list[float]]] = []
        for batch in log.of(VEHICLE):
            for i, (p, q) in enumerate(zip(batch["position"], batch["quaternion"], strict=True)):
                self.times.append(batch["t0"] + i * batch["dt"])
                self.poses.append((p, q))

    def before(self, t: float) -> tuple[list[float], list[float]] | None:
        i = bisect.bisect_left(self.times, t - 1e-9) - 1
        return self.poses[i] if i >= 0 else None


def _same_chunks(hop: dict[str, Any], chunks: list[StreamChunk], where: str) -> None:
    """The re-synthesised chunks must be the ones the run delivered, or the export lies."""
    made = [[c.stream_id, c.start, len(c.values), c.rate_hz] for c in chunks]
    logged = [list(c) for c in hop["chunks"]]
    if made != logged:
        raise RunLogError(
            f"{where}: at t={hop['t']} s the samples synthesised again differ from those the "
            "run delivered: the log was made by other code (see its header's code version)"
        )


def export_recording(run: Path, out: Path | None = None, camera_fps: float = 2.0) -> Path:
    """Write the recording of the run in folder ``run`` (``run/recording.rrd`` unless
    ``out``) from its log; returns where it went."""
    log = ended_log(run)
    where = str(log.path)
    scenario, header = scenario_of(log), log.header
    out = out or log.path.parent / "recording.rrd"
    env_class = QuadrotorEnv if scenario.vehicle == Vehicle.QUADROTOR else RoverEnv
    env = env_class(world=scenario.world)
    env.reset(seed=header["seed"], options={"start": scenario.start})
    poses = Poses(log)

    def render(t: float) -> np.ndarray:
        pose = poses.before(t)
        if pose is not None:
            env.show_pose(*pose)
        return env.onboard_image()

    live = header["source"] == "live"
    source = None if live else synthetic_source(scenario, header["seed"])
    injector = None if live else faults_of(log).injector((header["seed"], 13))
    sink = RecordingSink(out, scenario, header, camera_fps, render)
    delivered: list[StreamChunk] = []
    try:
        for record in log.records[1:]:
            kind, extras = record["kind"], {}
            if kind == PERFORMANCE and source is not None:
                source.perform(
                    Gesture.from_label(record["gesture"]),
                    at=record["t"],
                    emphasis=Emphasis(**record["emphasis"]),
                )
            elif kind == SAMPLES:
                delivered = [
                    StreamChunk(sid, start, rate, np.asarray(values, dtype=float))
                    for sid, start, rate, values in record["chunks"]
                ]
            elif kind == HOP:
                if source is not None and injector is not None:
                    delivered = injector.apply(source.read(record["t"]))
                _same_chunks(record, delivered, where)
                skeleton = None if source is None else source.skeleton
                extras = {"chunks": delivered, "skeleton": skeleton}
            elif kind == PHOTO:
                extras = {"image": render(record["t"])}
            sink.write(record, extras)
    finally:
        sink.close(True)
        env.close()
    return out
