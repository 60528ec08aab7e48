"""The one Rerun blueprint (viewer layout) of a mission recording, and how it is sent.

``mission_blueprint`` declares the layout: on the left the 3D world (framed on the mission's
geofence, goals and operator, seen over the operator's shoulder) with the vehicle, its trail,
the goal being worked on in gold and the operator's arm skeleton, above a view that rides
behind the vehicle, the onboard camera and the photos; on the right tabs of time-series views
(sensors, recognition scores with the decisions marked, the decided class's LLR per modality
beside a table of the last decision's, the attention tensor, linear and angular velocity
set-points, score terms) above one text log of the command events, state transitions, goals,
gesture decisions and photos. The side panels start collapsed. Views of data a run does not
log (no camera, no photos, no LLRs or no attention) are left out. Entity paths are those
documented in :mod:`simgesture.viz.layout`.

Two details keep a recording deterministic (the same calls give the same file content):

* the ids of the views and containers are UUIDv5s derived from their place in the layout
  (``rerun.blueprint`` draws random UUIDv4s by default);
* the blueprint is logged with the wall-clock ``log_time`` timeline disabled. The public
  ``RecordingStream.send_blueprint`` cannot do that, so ``send_blueprint`` below builds the
  blueprint stream itself with a few internals of rerun-sdk 0.41 (pinned ``~=0.41.0``), and
  falls back to the public call if they are gone (the recorder tests check for ``log_time``).
"""

from __future__ import annotations

import math
import uuid
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import rerun as rr
import rerun.blueprint as rrb

if TYPE_CHECKING:
    from simgesture.envs.world import World

TIMELINE = "sim_time"
"""The one timeline of a recording: simulation time, in seconds."""

_ID_NAMESPACE = uuid.UUID("6c1d3f0e-9a51-5b7e-8f0a-51b6e5a9c0de")
_EYE_ELEVATION = math.radians(35.0)  # how far above the horizon the World view looks down
_EYE_FIT = 2.2  # eye distance over the framed box's half diagonal: the box fills the view
FOLLOW_OFFSET = (-3.5, 0.0, 1.5)  # m behind and above the vehicle, along its heading
WORLD_CONTENTS = ["+ /world/**", "+ /vehicle/**", "+ /operator/**"]


@dataclass(frozen=True)
class Framing:
    """The box (m, world axes) the World view shows whole, seen from ``viewer_xy``'s side (the
    operator's: the view looks over their shoulder) or from the south-west."""

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]
    viewer_xy: tuple[float, float] | None = None

    @classmethod
    def around(
        cls, points: Iterable[Sequence[float]], viewer_xy: tuple[float, float] | None = None
    ) -> Framing:
        """The box around ``points`` (x, y, z each)."""
        xyz = list(zip(*points, strict=True))
        if not xyz:
            raise ValueError("a framing needs at least one point")
        return cls(
            tuple(float(min(a)) for a in xyz),
            tuple(float(max(a)) for a in xyz),
            None if viewer_xy is None else (float(viewer_xy[0]), float(viewer_xy[1])),
        )

    @classmethod
    def of_mission(cls, world: World, operator_xy: tuple[float, float]) -> Framing:
        """The geofence (or the arena), the goals, the pads and the operator."""
        if world.geofence is not None:
            lower, upper = world.geofence.lower, world.geofence.upper
        else:
            half = world.arena_half_size
            lower, upper = (-half, -half, 0.0), (half, half, world.wall_height)
        points = [lower, upper, (*operator_xy, 1.8)]  # the operator, head high
        points += [g.position for g in world.goals]
        points += [(*p.xy, 0.0) for p in world.landing_pads]
        return cls.around(points, operator_xy)

    def eye(self) -> rrb.EyeControls3D:
        """An orbital eye on the box's centre, far enough back to show all of it."""
        centre = [(a + b) / 2 for a, b in zip(self.lower, self.upper, strict=True)]
        radius = max(0.5, math.dist(self.lower, self.upper) / 2)
        away = (-1.0, -1.0)  # from the centre toward the eye, in the plane
        if self.viewer_xy is not None:
            dx, dy = self.viewer_xy[0] - centre[0], self.viewer_xy[1] - centre[1]
            if math.hypot(dx, dy) > 1e-6:
                away = (dx, dy)
        norm = math.hypot(*away)
        distance = _EYE_FIT * radius
        flat = distance * math.cos(_EYE_ELEVATION) / norm
        position = [
            centre[0] + away[0] * flat,
            centre[1] + away[1] * flat,
            centre[2] + distance * math.sin(_EYE_ELEVATION),
        ]
        return rrb.EyeControls3D(position=position, look_target=centre, eye_up=[0.0, 0.0, 1.0])


def stream_path(stream_id: str) -> str:
    """``"watch_left.acc"`` -> ``"watch_left/acc"`` (each part escaped for an entity path)."""
    return "/".join(rr.escape_entity_path_part(p) for p in stream_id.split(".", 1))


def mission_blueprint(
    sensor_streams: Sequence[str] = (),
    *,
    camera: bool = True,
    photos: bool = True,
    llr: bool = True,
    attention: bool = True,
    classes: bool = False,
    framing: Framing | None = None,
) -> rrb.Blueprint:
    """The viewer layout of a mission recording.

    ``sensor_streams`` (e.g. ``["watch_left.acc", "watch_left.gyro"]``) gives one sensor plot
    per stream, in tabs; without it one plot shows everything under ``/sensors``. A view whose
    data the run does not log is left out: ``camera`` (onboard frames), ``photos``, ``llr``
    (per-modality LLRs, LLR fusion) and ``attention`` (attention fusion) say what it logs.
    ``classes``: the recording holds a class-colour key (``/recognition/classes``), shown beside
    the class scores, whose own legend is hidden (with 21 classes it would cover the plot).
    ``framing``: the part of the world the World view shows at first (by default the viewer
    fits everything, the whole arena); beside it a Follow view keeps the vehicle in sight.
    """
    trail_range = rrb.VisibleTimeRanges(
        timeline=TIMELINE,
        start=rrb.TimeRangeBoundary.infinite(),
        end=rrb.TimeRangeBoundary.cursor_relative(),
    )
    world = rrb.Spatial3DView(
        name="World",
        origin="/",
        contents=WORLD_CONTENTS,
        overrides={"/world/trajectory": trail_range},
        eye_controls=None if framing is None else framing.eye(),
    )
    # The vehicle's position and heading as the view's space: the eye rides behind the
    # vehicle, level (the viewer's tracking_entity does not move the eye when a screenshot
    # jumps in time).
    follow = rrb.Spatial3DView(
        name="Follow vehicle",
        origin="/follow",
        contents=WORLD_CONTENTS,
        overrides={"/world/trajectory": trail_range},
        eye_controls=rrb.EyeControls3D(
            position=list(FOLLOW_OFFSET), look_target=[0.0, 0.0, 0.0], eye_up=[0.0, 0.0, 1.0]
        ),
    )
    images = [rrb.Spatial2DView(name="Onboard camera", origin="/camera/onboard")] * camera + [
        rrb.Spatial2DView(name="Photos", origin="/camera/photos")
    ] * photos
    if sensor_streams:
        sensors: list[rrb.View] = [
            rrb.TimeSeriesView(name=s, origin=f"/sensors/{stream_path(s)}") for s in sensor_streams
        ]
    else:
        sensors = [rrb.TimeSeriesView(name="Sensors", origin="/sensors")]
    scores = rrb.TimeSeriesView(
        name="Class scores",
        origin="/recognition",
        contents=["+ /recognition/scores/**", "+ /recognition/decided/**"],
        plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.LeftTop, visible=not classes),
    )
    recognition: list[rrb.View | rrb.Container] = [
        rrb.Horizontal(
            scores,
            rrb.TextDocumentView(name="Class colours", origin="/recognition/classes"),
            column_shares=[5, 1],
            name="Class scores",
        )
        if classes
        else scores
    ]
    if llr:
        recognition.append(
            rrb.Horizontal(
                rrb.TimeSeriesView(
                    name="Decided class: LLR per modality",
                    origin="/recognition/llr",
                    plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.LeftTop),
                ),
                rrb.TextDocumentView(
                    name="Last decision, by modality", origin="/recognition/contribution"
                ),
                column_shares=[3, 2],
                name="LLR per modality",
            )
        )
    if attention:
        recognition.append(rrb.TensorView(name="Attention", origin="/recognition/attention"))
    teleop = [
        rrb.TimeSeriesView(name="Linear set-points (m/s)", origin="/teleop/setpoints/linear"),
        rrb.TimeSeriesView(name="Angular set-points (rad/s)", origin="/teleop/setpoints/angular"),
        rrb.TimeSeriesView(name="Score terms", origin="/score"),
    ]
    log = rrb.TextLogView(
        name="Command log",
        origin="/",
        contents=[
            "+ /teleop/events",
            "+ /teleop/state",
            "+ /mission/goal",
            "+ /recognition/decisions",
            "+ /camera/photo_log",
        ],
    )
    left = rrb.Vertical(world, rrb.Horizontal(follow, *images), row_shares=[3, 2])
    layout = rrb.Horizontal(
        left,
        rrb.Vertical(
            rrb.Tabs(*sensors),
            rrb.Tabs(*recognition),
            rrb.Tabs(*teleop),
            log,
            row_shares=[2, 2, 2, 3],
        ),  # the log: a third of the column, ~10 rows
        column_shares=[3, 2],
    )
    blueprint = rrb.Blueprint(
        layout,
        # the layout gets the window; the panels are a click away
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed"),
    )
    _assign_stable_ids(layout)
    return blueprint


def _assign_stable_ids(root: rrb.Container) -> None:
    """Replace the random ids of the views and containers by ids derived from the layout."""
    counter = 0

    def visit(part: rrb.Container | rrb.View, where: str) -> None:
        nonlocal counter
        part.id = uuid.uuid5(_ID_NAMESPACE, f"{where}#{counter}")
        counter += 1
        children = part.contents if isinstance(part, rrb.Container) else ()
        for i, child in enumerate(children):
            visit(child, f"{where}/{i}")

    visit(root, "root")


def send_blueprint(recording: rr.RecordingStream, blueprint: rrb.Blueprint) -> None:
    """Send ``blueprint`` to ``recording`` (active and default), without wall-clock times."""
    try:
        from rerun import bindings

        application_id = recording.get_application_id()
        stream = rr.RecordingStream._from_native(
            bindings.new_blueprint(
                application_id=application_id,
                make_default=False,
                make_thread_default=False,
                default_enabled=True,
            )
        )
        stream.set_log_time_enabled(False)
        stream.set_log_tick_enabled(False)
        stream.set_time("blueprint", sequence=0)
        blueprint._log_to_stream(stream)
        storage = stream.memory_recording().storage
    except (AttributeError, TypeError, ImportError):  # the internals moved: public fallback
        recording.send_blueprint(blueprint, make_active=True, make_default=True)
        return
    bindings.send_blueprint(storage, True, True, recording=recording.to_native())
