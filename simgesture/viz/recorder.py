"""Record one mission run to one Rerun recording (``recording.rrd``), to replay it offline.

A :class:`MissionRecorder` owns an explicit ``rr.RecordingStream`` (no global recording state)
streaming to a file sink. Everything lies on ONE timeline, ``sim_time`` (simulation time, in
seconds); the wall-clock ``log_time`` and ``log_tick`` timelines are disabled and the recording
properties (which carry the machine's start time) are not sent, so the same calls give
recordings that ``rerun rrd compare`` finds equal. Chunk and row ids, which rerun derives from
the clock, still differ between files: byte-identical files are not possible.

Series are buffered in memory and sent with ``send_columns`` (one chunk per entity per flush,
not one ``log`` per sample) every ``flush_every_s`` of simulation time covered, on
:meth:`MissionRecorder.flush` and on :meth:`MissionRecorder.close`; each flush waits until the
data is written, so a crash keeps everything up to the last flush. Camera frames and photos
are written at once. ``close()`` writes the file's footer.

Entity layout (all temporal data on ``sim_time``; *static* = timeless)::

    world/floor                     static  LineStrips3D  arena floor outline
    world/walls                     static  Boxes3D       boundary walls (north/south/east/west)
    world/obstacles/<name>          static  Boxes3D (yawed) or Cylinders3D
    world/goals/<name>              static  Ellipsoids3D  goal sphere (reach radius)
    world/current_goal                      Ellipsoids3D  the goal worked on (gold); empty
                                                          once every goal is done
    mission/goal                            TextLog       "next goal: <name>" as it changes
    world/pads/<name>               static  Cylinders3D   landing pad disc
    world/geofence                  static  Boxes3D       geofence (wireframe)
    world/operator                  static  Capsules3D + Arrows3D  operator and heading
    world/trajectory                        LineStrips3D  trail pieces (blueprint shows all up
                                                          to the time cursor)
    vehicle                                 Transform3D   vehicle pose (translation, quaternion)
    vehicle/body                    static  Boxes3D + Arrows3D  body (labelled "vehicle") and
                                                          heading (vehicle frame)
    follow                                  Transform3D   the vehicle's position and heading,
                                                          no roll or pitch: the Follow view's
                                                          frame
    operator/skeleton                       LineStrips3D  arm bones, world frame
    operator/joints                         Points3D      arm joints, world frame
    sensors/<device>/<modality>/<column>    Scalars       e.g. sensors/watch_left/acc/x, line
                                                          "acc x (g)"
    recognition/scores/<class>              Scalars       class scores (CLASS_PALETTE colours)
    recognition/classes             static  TextDocument  the colour of each class
    recognition/decided/<class>             Scalars       decisions: points at the decided
                                                          class's score, in its colour
    recognition/llr/<stream>                Scalars       at each decision, the decided class's
                                                          LLR from the modality (points)
    recognition/contribution                TextDocument  the last decision's class and its
                                                          LLR per modality, largest first
    recognition/attention                   Tensor        modality attention (query x key)
    recognition/streams             static  TextDocument  the order of the modalities
    recognition/decisions                   TextLog       accepted gesture decisions and
                                                          their confidence
    teleop/events                           TextLog       accepted (INFO) / rejected (WARN) /
                                                          ignored (DEBUG) commands + reason
    teleop/setpoints/linear/<name>          Scalars       velocity set-points in m/s
    teleop/setpoints/angular/<name>         Scalars       ... in rad/s (line "yaw_rate (rad/s)")
    teleop/state                            TextLog       state-machine transitions "A -> B"
    score/<term>                            Scalars       mission score terms
    camera/onboard                          EncodedImage  onboard camera frame (JPEG)
    camera/photos                           EncodedImage  photo taken (PNG, lossless)
    camera/photo_log                        TextLog       "photo <name>"

Each scalar entity carries a static ``SeriesLines`` naming its line (``SeriesPoints`` for the
decisions and the decided class's LLRs). The stream id of a sensor stream is
``"<device>.<modality>"`` (``"watch_left.acc"``). The blueprint (viewer layout) is in
:mod:`simgesture.viz.blueprint`.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any

import imageio.v3 as iio
import numpy as np
import pyarrow as pa
import rerun as rr

from simgesture.atomic import disk_full, partial_path
from simgesture.envs.world import WALL_HALF_THICKNESS
from simgesture.rotation import heading_only
from simgesture.viz.blueprint import (
    TIMELINE,
    Framing,
    mission_blueprint,
    send_blueprint,
    stream_path,
)

if TYPE_CHECKING:
    from simgesture.envs.world import World

TRAIL_PIECE_SAMPLES = 10
"""Vehicle poses per piece of the trail line (one ``world/trajectory`` row per piece)."""

EVENT_LEVELS: Mapping[str, str] = {
    "accepted": rr.TextLogLevel.INFO,
    "rejected": rr.TextLogLevel.WARN,
    "ignored": rr.TextLogLevel.DEBUG,
    "error": rr.TextLogLevel.ERROR,
    "sensor": rr.TextLogLevel.WARN,
    "safety": rr.TextLogLevel.WARN,
}
"""Text-log level of a command event by its kind; other kinds are INFO."""

_FLOOR = (150, 150, 150, 255)
_WALL = (140, 128, 115, 255)
_OBSTACLE = (120, 110, 170, 255)
_GOAL = (40, 200, 80, 255)
_PAD = (230, 170, 40, 255)
_FENCE = (230, 80, 60, 255)
_OPERATOR = (60, 140, 230, 255)
_VEHICLE = (220, 60, 60, 255)
_TRAIL = (240, 120, 60, 255)
_CURRENT_GOAL = (255, 215, 0, 110)  # translucent gold
_SKELETON = (60, 140, 230, 255)

CLASS_PALETTE: tuple[tuple[int, int, int, int], ...] = tuple(
    (int(h[0:2], 16), int(h[2:4], 16), int(h[4:6], 16), 255)
    for h in [
        "1f77b4",
        "aec7e8",
        "ff7f0e",
        "ffbb78",
        "2ca02c",
        "98df8a",
        "d62728",
        "ff9896",
        "9467bd",
        "c5b0d5",
        "8c564b",
        "c49c94",
        "e377c2",
        "f7b6d2",
        "7f7f7f",
        "c7c7c7",
        "bcbd22",
        "dbdb8d",
        "17becf",
        "9edae5",
    ]
)
"""Matplotlib's qualitative tab20: class j of the vocabulary is drawn in colour j (mod 20), so a
class has the same colour in every run and every view."""

NULL_COLOR = (250, 250, 250, 255)
"""The Null class: near-white (drawn wider), apart from every tab20 colour."""

SETPOINT_UNITS: Mapping[str, str] = {
    "vx": "m/s",
    "vy": "m/s",
    "vz": "m/s",
    "v": "m/s",
    "yaw_rate": "rad/s",
    "omega": "rad/s",
}
"""The unit of a set-point by its name, where :meth:`MissionRecorder.setpoints` is not told."""


def optimize_recording(path: Path, *, timeout_s: float = 600.0) -> bool:
    """Compact ``path`` in place with ``rerun rrd optimize`` (fewer, larger chunks).

    The optimised copy replaces the file only when the command succeeds; otherwise the file is
    left as written and one warning line is printed. Returns whether it was replaced.
    """
    from simgesture.viz.view import find_rerun_executable

    executable = find_rerun_executable()
    if executable is None:
        print(f"warning: {path} left unoptimised: no 'rerun' executable found", file=sys.stderr)
        return False
    tmp = path.with_name(path.name + ".optimized.tmp")
    try:
        done = subprocess.run(
            [str(executable), "rrd", "optimize", str(path), "-o", str(tmp)],
            capture_output=True,
            text=True,
            timeout=timeout_s,
        )
        if done.returncode != 0 or not tmp.is_file() or tmp.stat().st_size == 0:
            last = (done.stderr.strip().splitlines() or ["no output"])[-1]
            print(
                f"warning: {path} left unoptimised: rerun rrd optimize failed ({last})",
                file=sys.stderr,
            )
            return False
        os.replace(tmp, path)
        return True
    except (OSError, subprocess.SubprocessError) as e:
        print(f"warning: {path} left unoptimised: {e}", file=sys.stderr)
        return False
    finally:
        tmp.unlink(missing_ok=True)


def class_color(index: int) -> tuple[int, int, int, int]:
    """The colour of class ``index`` of the vocabulary."""
    return CLASS_PALETTE[index % len(CLASS_PALETTE)]


def _hex(color: Sequence[int]) -> str:
    return "#" + "".join(f"{c:02x}" for c in color[:3])


Columns = list[Any]
"""What an ``Archetype.columns(...)`` call gives (a list of component columns)."""


@dataclass
class _Series:
    """Buffered rows of one entity: ``build(parts)`` makes its columns at flush time."""

    build: Callable[[list[Any]], Columns]
    times: list[np.ndarray] = field(default_factory=list)
    parts: list[Any] = field(default_factory=list)


def _times(times: Any, what: str) -> np.ndarray:
    t = np.array(times, dtype=np.float64)
    if t.ndim != 1:
        raise ValueError(f"{what}: times must be one-dimensional, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError(f"{what}: times must be finite")
    return t


def _rows(values: Any, n: int, what: str, shape: tuple[int | None, ...]) -> np.ndarray:
    """``values`` as a float64 copy of shape ``(n, *shape)`` (``None``: any size)."""
    v = np.array(values, dtype=np.float64)
    want = (n, *shape)
    if v.ndim != len(want) or any(
        w is not None and s != w for s, w in zip(v.shape, want, strict=True)
    ):
        pretty = "(" + ", ".join("*" if w is None else str(w) for w in want) + ")"
        raise ValueError(f"{what}: expected shape {pretty}, got {v.shape}")
    return v


def _names(names: Sequence[str], count: int, what: str) -> list[str]:
    names = [str(n) for n in names]
    if len(names) != count:
        raise ValueError(f"{what}: expected {count} names, got {len(names)}")
    if len(set(names)) != len(names):
        raise ValueError(f"{what}: names must be unique, got {names}")
    return names


def _texts(texts: Sequence[str], n: int, what: str) -> list[str]:
    texts = [str(s) for s in texts]
    if len(texts) != n:
        raise ValueError(f"{what}: expected {n} entries (one per time), got {len(texts)}")
    return texts


def _part(name: str) -> str:
    return rr.escape_entity_path_part(str(name))


def _rgb_image(image: Any, what: str) -> np.ndarray:
    img = np.asarray(image)
    if img.dtype != np.uint8 or not (img.ndim == 2 or (img.ndim == 3 and img.shape[2] == 3)):
        raise ValueError(
            f"{what}: expected a uint8 image of shape (H, W, 3) or (H, W), got "
            f"{img.dtype} {img.shape}"
        )
    return np.ascontiguousarray(img)


def _scalar_columns(parts: list[np.ndarray]) -> Columns:
    return rr.Scalars.columns(scalars=np.concatenate(parts))


def _text_columns(parts: list[tuple[list[str], list[str]]]) -> Columns:
    return rr.TextLog.columns(
        text=[s for texts, _ in parts for s in texts],
        level=[lv for _, levels in parts for lv in levels],
    )


def _pose_columns(parts: list[tuple[np.ndarray, np.ndarray]]) -> Columns:
    return rr.Transform3D.columns(
        translation=np.concatenate([p for p, _ in parts]),
        quaternion=np.concatenate([q for _, q in parts]),
    )


def _strip_columns(parts: list[tuple[np.ndarray, list[int]]]) -> Columns:
    strips = np.concatenate([s for s, _ in parts])
    return rr.LineStrips3D.columns(strips=strips).partition(
        [n for _, lengths in parts for n in lengths]
    )


def _point_columns(parts: list[tuple[np.ndarray, list[int]]]) -> Columns:
    return rr.Points3D.columns(positions=np.concatenate([p for p, _ in parts])).partition(
        [n for _, lengths in parts for n in lengths]
    )


def _document_columns(parts: list[list[str]]) -> Columns:
    texts = [text for block in parts for text in block]
    return rr.TextDocument.columns(text=texts, media_type=[rr.MediaType.MARKDOWN] * len(texts))


def _goal_columns(parts: list[tuple[np.ndarray, np.ndarray]]) -> Columns:
    return rr.Ellipsoids3D.columns(
        centers=np.concatenate([c for c, _ in parts]),
        half_sizes=np.concatenate([h for _, h in parts]),
    ).partition([len(c) for c, _ in parts])


def _contribution_table(label: str, time: float, llr: np.ndarray, streams: Sequence[str]) -> str:
    """A decision's per-modality LLRs of its class, largest first, as Markdown."""
    rows = sorted(zip(streams, llr, strict=True), key=lambda r: -r[1])
    body = "\n".join(f"| {stream} | {value:+.2f} |" for stream, value in rows)
    return (
        f"**{label}** at {time:.1f} s: each modality's log-likelihood ratio for it "
        f"(sum {float(np.sum(llr)):+.2f})\n\n| modality | LLR |\n|---|---:|\n{body}"
    )


def _tensor_columns(parts: list[np.ndarray]) -> Columns:
    # rr.Tensor.columns refuses batches ("Tensors do not support batches"): build one row's
    # arrow value per tensor with rr.Tensor and concatenate them into a column.
    arrays = []
    for block in parts:
        for matrix in block:
            (batch,) = rr.Tensor(matrix, dim_names=["query", "key"]).as_component_batches()
            arrays.append(batch.as_arrow_array())
    data = rr.components.TensorDataBatch(pa.concat_arrays(arrays))
    return [rr.ComponentColumn(rr.Tensor.descriptor_data(), data)]


def _image_bytes(image: np.ndarray, extension: str, **kwargs: Any) -> bytes:
    return bytes(iio.imwrite("<bytes>", image, extension=extension, **kwargs))


class MissionRecorder:
    """Records one run to ``path`` as one Rerun recording; see the module for the layout.

    ``recording_id`` is the caller's name for the run (e.g. ``"corridor-seed3"``): it is the
    recording id and name, so recording the same run twice gives equal recordings. Use as a
    context manager, or call :meth:`close` at the end.

    What the run will log shapes the blueprint: ``camera``, ``photos``, ``llr`` and
    ``attention`` say whether onboard frames, photos, per-modality LLRs (LLR fusion) and
    attention weights (attention fusion) come; the views of the others are left out.
    ``classes`` (the vocabulary, in order) fixes the class colours and logs their key.
    """

    def __init__(
        self,
        path: str | Path,
        recording_id: str,
        *,
        application_id: str = "simgesture",
        flush_every_s: float = 5.0,
        sensor_streams: Sequence[str] = (),
        classes: Sequence[str] = (),
        camera: bool = True,
        photos: bool = True,
        llr: bool = True,
        attention: bool = True,
        framing: Framing | None = None,
    ) -> None:
        if not str(recording_id):
            raise ValueError("recording_id must be a non-empty string")
        if not (math.isfinite(flush_every_s) and flush_every_s > 0):
            raise ValueError(f"flush_every_s must be a positive number, got {flush_every_s!r}")
        self.path = Path(path)
        self.recording_id = str(recording_id)
        self.flush_every_s = float(flush_every_s)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        # Everything is sent as ready-made chunks (send_columns), which bypass the batcher;
        # NEVER keeps its timer from cutting chunks should anything be logged row by row.
        self._rec = rr.RecordingStream(
            application_id,
            recording_id=self.recording_id,
            make_default=False,
            make_thread_default=False,
            send_properties=False,
            batcher_config=rr.ChunkBatcherConfig.NEVER(),
        )
        self._rec.set_log_time_enabled(False)
        self._rec.set_log_tick_enabled(False)
        # written under a partial name, renamed into place once finished (``close``)
        self._writing = partial_path(self.path)
        self._rec.save(self._writing)
        self._rec.send_recording_name(self.recording_id)
        self._classes = _names(classes, len(classes), "classes")
        send_blueprint(
            self._rec,
            mission_blueprint(
                sensor_streams,
                camera=camera,
                photos=photos,
                llr=llr,
                attention=attention,
                classes=bool(self._classes),
                framing=framing,
            ),
        )
        self._series: dict[str, _Series] = {}
        self._covered_from: float | None = None  # sim time of the last flush (or first data)
        self._latest = -math.inf
        self._trail_times: list[np.ndarray] = []
        self._trail_points: list[np.ndarray] = []
        self._done: set[str] = set()  # static extras already logged
        self._last_state: str | None = None
        self._closed = False
        if self._classes:
            rows = "\n".join(
                f"| {name} | `{_hex(class_color(j))}` |" for j, name in enumerate(self._classes)
            )
            self._static(
                "recognition/classes",
                rr.TextDocument(
                    "| class | colour |\n|---|---|\n" + rows + f"\n| Null | `{_hex(NULL_COLOR)}` |",
                    media_type=rr.MediaType.MARKDOWN,
                ),
            )
        self._rec.flush()

    # ---- plumbing -------------------------------------------------------------------------

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError(f"recorder for {self.path} is closed")

    def _once(self, key: str) -> bool:
        """True the first time ``key`` is asked for."""
        if key in self._done:
            return False
        self._done.add(key)
        return True

    def _static(self, path: str, *archetypes: Any) -> None:
        """Log static (timeless) archetypes, as one-row ``send_columns`` chunks without index.

        Not ``rr.log(..., static=True)``: logged rows go through the batcher, which emits the
        chunks of one flush in an order of its own; direct chunks keep the order of the calls.
        """
        for archetype in archetypes:
            columns = [
                batch.partition([len(batch.as_arrow_array())])
                for batch in archetype.as_component_batches()
            ]
            self._rec.send_columns(path, indexes=[], columns=columns)

    def _buffer(
        self,
        path: str,
        build: Callable[[list[Any]], Columns],
        times: np.ndarray,
        part: Any,
        *,
        line_name: str | None = None,
        style: Any = None,
    ) -> None:
        series = self._series.get(path)
        if series is None:
            series = self._series[path] = _Series(build)
            if style is not None:
                self._static(path, style)
            elif line_name is not None:
                self._static(path, rr.SeriesLines(names=[line_name]))
        series.times.append(times)
        series.parts.append(part)

    def _covered(self, times: np.ndarray) -> None:
        """Note that data up to ``times.max()`` arrived; flush when enough time is covered."""
        if times.size == 0:
            return
        if self._covered_from is None:
            self._covered_from = float(times.min())
        self._latest = max(self._latest, float(times.max()))
        if self._latest - self._covered_from >= self.flush_every_s:
            self.flush()

    def _send(self, path: str, times: np.ndarray, columns: Columns) -> None:
        self._rec.send_columns(
            path, indexes=[rr.TimeColumn(TIMELINE, duration=times)], columns=columns
        )

    def _buffer_trail(self, *, final: bool = False) -> None:
        """Cut the poses that arrived into trail pieces of ``TRAIL_PIECE_SAMPLES`` steps, each
        starting where the previous one ended. Pieces are counted from the first pose, not
        from the last flush, so how callers batch their calls does not change the trail; the
        poses of an unfinished piece wait for the next flush (``final``: the last piece, at
        close, may be shorter)."""
        if not self._trail_times:
            return
        times, points = np.concatenate(self._trail_times), np.concatenate(self._trail_points)
        steps = len(times) - 1
        cut = steps if final else steps - steps % TRAIL_PIECE_SAMPLES
        # the pose at the cut starts the next piece
        self._trail_times[:] = [times[cut:]]
        self._trail_points[:] = [points[cut:]]
        if cut < 1:
            return
        if self._once("world/trajectory"):
            self._static(
                "world/trajectory", rr.LineStrips3D.from_fields(colors=[_TRAIL], radii=[0.02])
            )
        starts = np.arange(0, cut, TRAIL_PIECE_SAMPLES)
        ends = np.minimum(starts + TRAIL_PIECE_SAMPLES, cut)
        strips = [points[a : b + 1] for a, b in zip(starts, ends, strict=True)]
        # a piece appears when the vehicle reaches its end: the trail follows the vehicle
        self._buffer("world/trajectory", self._trail_columns, times[ends], strips)

    @staticmethod
    def _trail_columns(parts: list[list[np.ndarray]]) -> Columns:
        return rr.LineStrips3D.columns(strips=[s for strips in parts for s in strips])

    # ---- static world ---------------------------------------------------------------------

    def world(self, world: World, operator_xy: tuple[float, float], operator_yaw: float) -> None:
        """Log the static 3D world: floor, walls, obstacles, goals, pads, geofence, operator."""
        self._check_open()
        half, height, wall = world.arena_half_size, world.wall_height, WALL_HALF_THICKNESS
        corners = [
            [-half, -half, 0.0],
            [half, -half, 0.0],
            [half, half, 0.0],
            [-half, half, 0.0],
            [-half, -half, 0.0],
        ]
        self._static("world/floor", rr.LineStrips3D([corners], colors=[_FLOOR], radii=0.02))
        offset, z = half + wall, height / 2
        self._static(
            "world/walls",
            rr.Boxes3D(
                centers=[[0, offset, z], [0, -offset, z], [offset, 0, z], [-offset, 0, z]],
                half_sizes=[[half + 2 * wall, wall, z]] * 2 + [[wall, half, z]] * 2,
                labels=["north", "south", "east", "west"],
                colors=[_WALL],
                fill_mode=rr.components.FillMode.Solid,
                show_labels=False,
            ),
        )
        for box in world.boxes:
            self._static(
                f"world/obstacles/{_part(box.name)}",
                rr.Boxes3D(
                    centers=[box.center],
                    half_sizes=[box.half_size],
                    rotation_axis_angles=[rr.RotationAxisAngle(axis=(0, 0, 1), radians=box.yaw)],
                    labels=[box.name],
                    colors=[_OBSTACLE],
                    fill_mode=rr.components.FillMode.Solid,
                ),
            )
        for cyl in world.cylinders:
            self._static(
                f"world/obstacles/{_part(cyl.name)}",
                rr.Cylinders3D(
                    centers=[[cyl.xy[0], cyl.xy[1], cyl.height / 2]],
                    lengths=[cyl.height],
                    radii=[cyl.radius],
                    labels=[cyl.name],
                    colors=[_OBSTACLE],
                    fill_mode=rr.components.FillMode.Solid,
                ),
            )
        for goal in world.goals:
            self._static(
                f"world/goals/{_part(goal.name)}",
                rr.Ellipsoids3D(
                    centers=[goal.position],
                    half_sizes=[[goal.radius] * 3],
                    labels=[goal.name],
                    colors=[_GOAL],
                    fill_mode=rr.components.FillMode.MajorWireframe,
                ),
            )
        for pad in world.landing_pads:
            self._static(
                f"world/pads/{_part(pad.name)}",
                rr.Cylinders3D(
                    centers=[[pad.xy[0], pad.xy[1], 0.005]],
                    lengths=[0.01],
                    radii=[pad.radius],
                    labels=[pad.name],
                    colors=[_PAD],
                    fill_mode=rr.components.FillMode.Solid,
                ),
            )
        if world.geofence is not None:
            lo, hi = np.array(world.geofence.lower), np.array(world.geofence.upper)
            self._static(
                "world/geofence",
                rr.Boxes3D(
                    centers=[(lo + hi) / 2],
                    half_sizes=[(hi - lo) / 2],
                    labels=["geofence"],
                    colors=[_FENCE],
                    fill_mode=rr.components.FillMode.MajorWireframe,
                    show_labels=False,
                ),
            )
        x, y = float(operator_xy[0]), float(operator_xy[1])
        heading = [math.cos(operator_yaw) * 0.6, math.sin(operator_yaw) * 0.6, 0.0]
        self._static(
            "world/operator",
            rr.Capsules3D(
                lengths=[1.1],
                radii=[0.18],
                translations=[[x, y, 0.2]],
                labels=["operator"],
                colors=[_OPERATOR],
            ),
            rr.Arrows3D(origins=[[x, y, 0.02]], vectors=[heading], colors=[_OPERATOR]),
        )
        self._rec.flush()

    # ---- series ---------------------------------------------------------------------------

    def vehicle(
        self,
        times: np.ndarray,
        positions: np.ndarray,
        quats_wxyz: np.ndarray,
        *,
        body_half_size: tuple[float, float, float] = (0.2, 0.2, 0.05),
    ) -> None:
        """Vehicle poses (world frame): ``positions`` (N, 3), unit quaternions (N, 4) w-first."""
        self._check_open()
        t = _times(times, "vehicle")
        pos = _rows(positions, len(t), "vehicle positions", (3,))
        quat = _rows(quats_wxyz, len(t), "vehicle quaternions", (4,))
        if self._once("vehicle/body"):
            hx = float(body_half_size[0])
            self._static(
                "vehicle/body",
                rr.Boxes3D(
                    half_sizes=[body_half_size],
                    colors=[_VEHICLE],
                    fill_mode=rr.components.FillMode.Solid,
                    labels=["vehicle"],
                    show_labels=True,
                ),
                rr.Arrows3D(vectors=[[2.5 * hx, 0, 0]], colors=[_VEHICLE]),
            )
        self._buffer("vehicle", _pose_columns, t, (pos, quat[:, [1, 2, 3, 0]]))
        self._buffer("follow", _pose_columns, t, (pos, heading_only(quat)[:, [1, 2, 3, 0]]))
        self._trail_times.append(t)
        self._trail_points.append(pos)
        self._covered(t)

    def operator(
        self, times: np.ndarray, points: np.ndarray, bones: Sequence[tuple[int, int]]
    ) -> None:
        """The operator's arm skeleton in the world frame: joints (N, K, 3), bones (i, j)."""
        self._check_open()
        t = _times(times, "operator")
        pts = _rows(points, len(t), "operator points", (None, 3))
        k = pts.shape[1]
        pairs = np.array([(int(i), int(j)) for i, j in bones], dtype=np.int64).reshape(-1, 2)
        if pairs.size and (pairs.min() < 0 or pairs.max() >= k):
            raise ValueError(f"operator: bones must index the {k} joints, got {list(bones)}")
        if pairs.size:
            strips = pts[:, pairs].reshape(-1, 2, 3)  # (N * bones, 2, 3)
            self._buffer("operator/skeleton", _strip_columns, t, (strips, [len(pairs)] * len(t)))
        self._buffer("operator/joints", _point_columns, t, (pts.reshape(-1, 3), [k] * len(t)))
        if self._once("operator"):
            self._static(
                "operator/skeleton", rr.LineStrips3D.from_fields(colors=[_SKELETON], radii=[0.015])
            )
            self._static(
                "operator/joints", rr.Points3D.from_fields(colors=[_SKELETON], radii=[0.025])
            )
        self._covered(t)

    def sensors(
        self,
        stream_id: str,
        times: np.ndarray,
        values: np.ndarray,
        columns: Sequence[str],
        unit: str | None = None,
    ) -> None:
        """One sensor stream (``"watch_left.acc"``): values (n, C), one scalar line per column
        (``columns``: axis letters, e.g. ``"x"``), named ``"acc x (g)"`` with ``unit``."""
        self._check_open()
        t = _times(times, f"sensors {stream_id}")
        names = _names(columns, len(columns), f"sensors {stream_id} columns")
        v = _rows(values, len(t), f"sensors {stream_id} values", (len(names),))
        base = f"sensors/{stream_path(stream_id)}"
        modality = stream_id.split(".", 1)[-1]
        suffix = f" ({unit})" if unit else ""
        for j, name in enumerate(names):
            self._buffer(
                f"{base}/{_part(name)}",
                _scalar_columns,
                t,
                v[:, j].copy(),
                line_name=f"{modality} {name}{suffix}",
            )
        self._covered(t)

    def recognition(
        self,
        times: np.ndarray,
        scores: np.ndarray,
        classes: Sequence[str],
        attention: np.ndarray | None = None,
        stream_ids: Sequence[str] = (),
        null: np.ndarray | None = None,
    ) -> None:
        """Recognition outputs per window: class scores (n, N); optionally attention weights
        (n, M, M) between the M modalities ``stream_ids`` names, and the Null score (n,) of a
        recogniser with a Null class, as one more score line. (Per-modality LLRs are recorded
        for the decided class, with :meth:`decisions`.)"""
        self._check_open()
        t = _times(times, "recognition")
        n_classes = len(classes)
        names = _names(classes, n_classes, "recognition classes")
        s = _rows(scores, len(t), "recognition scores", (n_classes,))
        for j, name in enumerate(names):
            self._buffer(
                f"recognition/scores/{_part(name)}",
                _scalar_columns,
                t,
                s[:, j].copy(),
                style=rr.SeriesLines(names=[name], colors=[self._color(name, j)], widths=[1.5]),
            )
        if null is not None:
            self._buffer(
                "recognition/scores/Null",
                _scalar_columns,
                t,
                _rows(null, len(t), "recognition null", ()),
                style=rr.SeriesLines(names=["Null"], colors=[NULL_COLOR], widths=[2.5]),
            )
        if attention is not None:
            streams = self._streams(stream_ids, "recognition")
            m = len(streams)
            weights = _rows(attention, len(t), "recognition attention", (m, m))
            self._buffer("recognition/attention", _tensor_columns, t, weights.astype(np.float32))
        self._covered(t)

    def _streams(self, stream_ids: Sequence[str], what: str) -> list[str]:
        """The modalities' names, checked; their order is logged once (``recognition/streams``)."""
        streams = _names(stream_ids, len(stream_ids), f"{what} stream_ids")
        if not streams:
            raise ValueError(f"{what}: stream_ids must name the modalities")
        if self._once("recognition/streams"):
            self._static(
                "recognition/streams",
                rr.TextDocument(
                    "Modalities (the LLR lines; attention rows and columns), in order:\n\n"
                    + "\n".join(f"{i}. {name}" for i, name in enumerate(streams)),
                    media_type=rr.MediaType.MARKDOWN,
                ),
            )
        return streams

    def _color(self, name: str, index: int) -> tuple[int, int, int, int]:
        """A class's colour: by its place in the vocabulary given to the recorder, else by
        ``index`` (its place in the caller's list)."""
        if name in self._classes:
            index = self._classes.index(name)
        return class_color(index)

    def decisions(
        self,
        times: np.ndarray,
        labels: Sequence[str],
        confidences: Sequence[float] | None = None,
        marks: Sequence[float] | None = None,
        contributions: np.ndarray | None = None,
        stream_ids: Sequence[str] = (),
    ) -> None:
        """Accepted gesture decisions (one label per time) as a text log, with each one's
        ``confidence`` (a probability) where given; ``marks`` (the decided class's score at
        each time) mark the decisions as points on the class-score plot; ``contributions``
        (n, M), the decided class's LLR from each of the M modalities ``stream_ids`` names
        (LLR fusion), as points per modality and a table naming the class."""
        self._check_open()
        t = _times(times, "decisions")
        texts = _texts(labels, len(t), "decisions labels")
        if confidences is not None:
            conf = _rows(confidences, len(t), "decisions confidences", ())
            lines = [
                f"{label} (confidence {c:.2f})" if math.isfinite(c) else label
                for label, c in zip(texts, conf, strict=True)
            ]
        else:
            lines = texts
        self._buffer(
            "recognition/decisions", _text_columns, t, (lines, [rr.TextLogLevel.INFO] * len(t))
        )
        if marks is not None:
            y = _rows(marks, len(t), "decisions marks", ())
            for label in dict.fromkeys(texts):
                at = np.array([x == label for x in texts])
                index = self._classes.index(label) if label in self._classes else 0
                self._buffer(
                    f"recognition/decided/{_part(label)}",
                    _scalar_columns,
                    t[at],
                    y[at],
                    style=rr.SeriesPoints(
                        names=[f"decided: {label}"],
                        colors=[self._color(label, index)],
                        markers=[rr.components.MarkerShape.Diamond],
                        marker_sizes=[6.0],
                    ),
                )
        if contributions is not None:
            streams = self._streams(stream_ids, "decisions")
            llr = _rows(contributions, len(t), "decisions contributions", (len(streams),))
            for i, stream in enumerate(streams):
                self._buffer(
                    f"recognition/llr/{_part(stream)}",
                    _scalar_columns,
                    t,
                    llr[:, i].copy(),
                    style=rr.SeriesPoints(
                        names=[stream],
                        colors=[class_color(2 * i)],  # tab20's darker half: tab10
                        markers=[rr.components.MarkerShape.Circle],
                        marker_sizes=[4.0],
                    ),
                )
            tables = [
                _contribution_table(label, time, row, streams)
                for label, time, row in zip(texts, t, llr, strict=True)
            ]
            self._buffer("recognition/contribution", _document_columns, t, tables)
        self._covered(t)

    def goal(
        self,
        t: float,
        name: str | None,
        position: Sequence[float] | None = None,
        radius: float | None = None,
    ) -> None:
        """From ``t`` on, the mission works toward goal ``name`` at ``position`` (reached
        within ``radius``): a highlighted sphere (``world/current_goal``); ``None``: every
        goal is done, and the highlight goes."""
        self._check_open()
        times = _times([t], "goal")
        if name is not None and (position is None or radius is None):
            raise ValueError(f"goal {name!r}: give its position and radius")
        if name is None:
            part = (np.zeros((0, 3)), np.zeros((0, 3)))
            line = "every goal done"
        else:
            centre = _rows([position], 1, f"goal {name} position", (3,))
            part = (centre, np.full((1, 3), float(radius) * 1.15))
            line = f"next goal: {name}"
        # unlabelled, not to write over a waypoint's own label: the command log names it
        style = rr.Ellipsoids3D.from_fields(
            colors=[_CURRENT_GOAL], fill_mode=rr.components.FillMode.Solid
        )
        self._buffer("world/current_goal", _goal_columns, times, part, style=style)
        self._buffer("mission/goal", _text_columns, times, ([line], [rr.TextLogLevel.INFO]))
        self._covered(times)

    def events(self, times: np.ndarray, kinds: Sequence[str], texts: Sequence[str]) -> None:
        """Command events: ``kinds`` (accepted / rejected / ignored / ...) with their reasons."""
        self._check_open()
        t = _times(times, "events")
        kinds = _texts(kinds, len(t), "events kinds")
        texts = _texts(texts, len(t), "events texts")
        lines = [f"{k}: {x}" if x else k for k, x in zip(kinds, texts, strict=True)]
        levels = [EVENT_LEVELS.get(k, rr.TextLogLevel.INFO) for k in kinds]
        self._buffer("teleop/events", _text_columns, t, (lines, levels))
        self._covered(t)

    def setpoints(
        self,
        times: np.ndarray,
        values: np.ndarray,
        names: Sequence[str],
        units: Sequence[str] | None = None,
    ) -> None:
        """Velocity set-points (n, K), one scalar line per name (``"vx"``, ``"yaw_rate"``...),
        under ``teleop/setpoints/linear`` (m/s) or ``.../angular`` (rad/s) by its unit
        (``units``, one per name; else from ``SETPOINT_UNITS``)."""
        self._check_open()
        t = _times(times, "setpoints")
        names = _names(names, len(names), "setpoints names")
        v = _rows(values, len(t), "setpoints values", (len(names),))
        if units is None:
            unknown = [n for n in names if n not in SETPOINT_UNITS]
            if unknown:
                raise ValueError(f"setpoints: no unit known for {unknown}; pass units")
            units = [SETPOINT_UNITS[n] for n in names]
        units = _texts(units, len(names), "setpoints units")
        for j, (name, unit) in enumerate(zip(names, units, strict=True)):
            group = "angular" if unit.startswith("rad") else "linear"
            self._buffer(
                f"teleop/setpoints/{group}/{_part(name)}",
                _scalar_columns,
                t,
                v[:, j].copy(),
                line_name=f"{name} ({unit})",
            )
        self._covered(t)

    def states(self, times: np.ndarray, names: Sequence[str]) -> None:
        """State-machine transitions: the state entered at each time, logged as "A -> B"."""
        self._check_open()
        t = _times(times, "states")
        names = _texts(names, len(t), "states names")
        lines = []
        for name in names:
            lines.append(name if self._last_state is None else f"{self._last_state} -> {name}")
            self._last_state = name
        self._buffer("teleop/state", _text_columns, t, (lines, [rr.TextLogLevel.INFO] * len(t)))
        self._covered(t)

    def scores(self, times: np.ndarray, terms: Mapping[str, np.ndarray]) -> None:
        """Mission score terms over time, one scalar line per term."""
        self._check_open()
        t = _times(times, "scores")
        for name, values in terms.items():
            v = _rows(values, len(t), f"score term {name!r}", ())
            self._buffer(f"score/{_part(name)}", _scalar_columns, t, v, line_name=str(name))
        self._covered(t)

    # ---- images ---------------------------------------------------------------------------

    def camera(self, t: float, image: np.ndarray, jpeg_quality: int = 75) -> None:
        """An onboard camera frame (uint8 RGB), stored as JPEG; written at once."""
        self._check_open()
        times = _times([t], "camera")
        if not 1 <= int(jpeg_quality) <= 100:
            raise ValueError(f"camera: jpeg_quality must be in 1..100, got {jpeg_quality}")
        blob = _image_bytes(_rgb_image(image, "camera"), ".jpeg", quality=int(jpeg_quality))
        self._send(
            "camera/onboard", times, rr.EncodedImage.columns(blob=[blob], media_type=["image/jpeg"])
        )
        self._rec.flush()
        self._covered(times)

    def photo(self, t: float, image: np.ndarray, name: str) -> None:
        """A photo taken (uint8 RGB), stored losslessly (PNG); written at once."""
        self._check_open()
        times = _times([t], "photo")
        blob = _image_bytes(_rgb_image(image, "photo"), ".png")
        self._send(
            "camera/photos", times, rr.EncodedImage.columns(blob=[blob], media_type=["image/png"])
        )
        self._send(
            "camera/photo_log",
            times,
            rr.TextLog.columns(text=[f"photo {name}"], level=[rr.TextLogLevel.INFO]),
        )
        self._rec.flush()
        self._covered(times)

    # ---- lifetime -------------------------------------------------------------------------

    def flush(self, *, final: bool = False) -> None:
        """Send every buffered series (``send_columns``) and wait until it is in the file
        (``final``: the trail's unfinished piece too, as at close)."""
        self._check_open()
        self._buffer_trail(final=final)
        for path, series in self._series.items():
            if not series.times:
                continue
            times = np.concatenate(series.times)
            columns = series.build(series.parts)
            series.times.clear()
            series.parts.clear()
            self._send(path, times, columns)
        self._rec.flush()
        if self._covered_from is not None:
            self._covered_from = self._latest

    @property
    def writing(self) -> Path:
        """The file being written: the recording's partial name until ``close`` renames it."""
        return self._writing

    def close(self) -> None:
        """Flush everything, finish the file (footer) and rename it into place; closing twice
        is harmless."""
        if self._closed:
            return
        try:
            try:
                self.flush(final=True)
            finally:
                self._closed = True
                self._rec.flush()
                self._rec.disconnect()
            optimize_recording(self._writing)
            os.replace(self._writing, self.path)
        except Exception as error:  # rerun reports a full disk as its writer thread dying
            self._writing.unlink(missing_ok=True)
            full = disk_full(error, self.path)
            if full is not None:
                raise full from None
            raise

    def __enter__(self) -> MissionRecorder:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
