"""The one Rerun blueprint (viewer layout) of a mission recording, and how it is sent.

``mission_blueprint`` declares the layout: on the left the 3D world with the vehicle, its trail
and the operator's arm skeleton above the onboard camera and the photos; on the right tabs of
time-series views (sensors, recognition scores with the decisions marked and per-modality LLRs,
the attention tensor, linear and angular velocity set-points, score terms) above one text log
of the command events, state transitions, gesture decisions and photos. Views of data a run
does not log (no camera, no photos, no LLRs or no attention) are left out. Entity paths are
those documented in :mod:`simgesture.viz.recorder`.

Two details keep a recording deterministic (the same calls give the same file content):

* the ids of the views and containers are UUIDv5s derived from their place in the layout
  (``rerun.blueprint`` draws random UUIDv4s by default);
* the blueprint is logged with the wall-clock ``log_time`` timeline disabled. The public
  ``RecordingStream.send_blueprint`` cannot do that, so ``send_blueprint`` below builds the
  blueprint stream itself with a few internals of rerun-sdk 0.41 (pinned ``~=0.41.0``), and
  falls back to the public call if they are gone (the recorder tests check for ``log_time``).
"""

from __future__ import annotations

import uuid
from collections.abc import Sequence

import rerun as rr
import rerun.blueprint as rrb

TIMELINE = "sim_time"
"""The one timeline of a recording: simulation time, in seconds."""

_ID_NAMESPACE = uuid.UUID("6c1d3f0e-9a51-5b7e-8f0a-51b6e5a9c0de")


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
) -> rrb.Blueprint:
    """The viewer layout of a mission recording.

    ``sensor_streams`` (e.g. ``["watch_left.acc", "watch_left.gyro"]``) gives one sensor plot
    per stream, in tabs; without it one plot shows everything under ``/sensors``. A view whose
    data the run does not log is left out: ``camera`` (onboard frames), ``photos``, ``llr``
    (per-modality LLRs, LLR fusion) and ``attention`` (attention fusion) say what it logs.
    ``classes``: the recording holds a class-colour key (``/recognition/classes``), shown beside
    the class scores, whose own legend is hidden (with 21 classes it would cover the plot).
    """
    trail_range = rrb.VisibleTimeRanges(
        timeline=TIMELINE,
        start=rrb.TimeRangeBoundary.infinite(),
        end=rrb.TimeRangeBoundary.cursor_relative(),
    )
    world = rrb.Spatial3DView(
        name="World",
        origin="/",
        contents=["+ /world/**", "+ /vehicle/**", "+ /operator/**"],
        overrides={"/world/trajectory": trail_range},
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
            rrb.TimeSeriesView(name="Per-modality LLR (top class)", origin="/recognition/llr")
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
            "+ /recognition/decisions",
            "+ /camera/photo_log",
        ],
    )
    left = rrb.Vertical(world, rrb.Horizontal(*images), row_shares=[3, 2]) if images else world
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
    blueprint = rrb.Blueprint(layout, collapse_panels=False)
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
