"""The mission recorder: valid, deterministic, incremental .rrd files; and `simgesture view`."""

import math
import shlex
import subprocess
import sys
import time
import warnings
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader
from rerun.error_utils import RerunWarning

from simgesture.cli import main
from simgesture.cli.common import EXIT_CHECK_FAILED
from simgesture.envs.world import (
    BoxObstacle,
    CylinderObstacle,
    Geofence,
    GoalMarker,
    LandingPad,
    World,
)
from simgesture.viz.blueprint import Framing
from simgesture.viz.recorder import CLASS_PALETTE, NULL_COLOR, MissionRecorder
from simgesture.viz.view import find_rerun_executable

RERUN = find_rerun_executable()

WORLD = World(
    arena_half_size=6.0,
    wall_height=0.6,
    boxes=(BoxObstacle("crate", (2.0, 1.0, 0.5), (0.5, 0.4, 0.5), yaw=0.3),),
    cylinders=(CylinderObstacle("pillar", (-2.0, 2.0), 0.3, 2.0),),
    goals=(GoalMarker("gate_a", (3.0, 0.0, 1.5)), GoalMarker("gate_b", (-3.0, -3.0, 1.0), 0.5)),
    landing_pads=(LandingPad("home", (0.0, 0.0)),),
    geofence=Geofence((-5.0, -5.0, 0.0), (5.0, 5.0, 3.0)),
)
CLASSES = ["idle", "up", "down", "stop"]
STREAMS = ["watch_left.acc", "ring_right.gyro"]
SENSOR_ROWS = {"watch_left.acc": 500, "ring_right.gyro": 1000}  # 10 s at 50 Hz and 100 Hz


def view_main(argv: list[str]) -> int:
    return main(["view", *argv])


@pytest.fixture(autouse=True)
def strict_rerun():
    before = rr.strict_mode()
    rr.set_strict_mode(True)
    yield
    rr.set_strict_mode(before)


def rerun_cli(*args: str) -> subprocess.CompletedProcess:
    assert RERUN is not None, "the rerun executable of rerun-sdk is missing"
    return subprocess.run([str(RERUN), *args], capture_output=True, text=True, timeout=120)


def record_run(
    path: Path, recording_id: str = "corridor-seed3", bump: float = 0.0, **logs: bool
) -> Path:
    """A small synthetic 10 s mission; ``bump`` changes one sensor value; ``logs``: what the
    blueprint expects (camera, photos, llr, attention)."""
    rng = np.random.default_rng(3)
    with MissionRecorder(
        path, recording_id, sensor_streams=STREAMS, classes=CLASSES, **logs
    ) as rec:
        rec.world(WORLD, operator_xy=(-4.0, 0.0), operator_yaw=0.0)

        t = np.arange(1000) / 100.0  # 10 s at 100 Hz
        yaw = 0.2 * t
        positions = np.stack([2 * np.cos(yaw), 2 * np.sin(yaw), 1.0 + 0.05 * t], axis=1)
        quats = np.stack([np.cos(yaw / 2), 0 * t, 0 * t, np.sin(yaw / 2)], axis=1)
        rec.vehicle(t, positions, quats)

        to = np.arange(200) / 20.0
        joints = rng.normal(size=(200, 5, 3)) * 0.05 + np.array([-4.0, 0.0, 1.4])
        rec.operator(to, joints, [(0, 1), (1, 2), (0, 3), (3, 4)])

        for stream, n in SENSOR_ROWS.items():  # fed second by second, as a live run would
            ts = np.arange(n) * (10.0 / n)
            values = np.stack([np.sin(ts), np.cos(ts), 0.1 * ts], axis=1)
            values[7, 1] += bump if stream == "watch_left.acc" else 0.0
            for second in range(10):
                sel = (ts >= second) & (ts < second + 1)
                rec.sensors(
                    stream,
                    ts[sel],
                    values[sel],
                    ["x", "y", "z"],
                    "g" if stream.endswith("acc") else "rad/s",
                )

        tr = np.arange(100) / 10.0
        scores = rng.dirichlet(np.ones(len(CLASSES)), size=100)
        attention = rng.dirichlet(np.ones(len(STREAMS)), size=(100, len(STREAMS)))
        rec.recognition(tr[:50], scores[:50], CLASSES)
        rec.recognition(
            tr[50:],
            scores[50:],
            CLASSES,
            attention=attention[50:],
            stream_ids=STREAMS,
            null=rng.normal(size=50),
        )  # a Null-class model

        rec.decisions(
            [2.0, 6.5],
            ["up", "stop"],
            [0.91, 0.77],
            [3.2, 2.5],
            contributions=np.array([[1.5, -0.5], [0.25, 2.0]]),  # per stream, of the class
            stream_ids=STREAMS,
        )
        rec.goal(0.0, "gate_a", (3.0, 0.0, 1.5), 0.3)
        rec.goal(5.0, "gate_b", (-3.0, -3.0, 1.0), 0.5)
        rec.goal(9.0, None)
        rec.events(
            [2.0, 4.0, 6.5],
            ["accepted", "ignored", "rejected"],
            ["takeoff", "low confidence 0.41", "geofence: too high"],
        )
        rec.setpoints(
            tr,
            np.stack([np.sin(tr), np.cos(tr), 0 * tr, 0.1 + 0 * tr], axis=1),
            ["vx", "vy", "vz", "yaw_rate"],
        )
        rec.states([0.0, 2.0, 6.5], ["DISARMED", "FLYING", "HOVER"])
        rec.scores(tr, {"progress": tr / 10.0, "collisions": 0 * tr})
        frame = (rng.random((24, 32, 3)) * 255).astype(np.uint8)
        rec.camera(1.0, frame)
        rec.camera(2.0, frame[::-1].copy())
        rec.photo(5.0, frame, "gate_a")
    return path


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Path:
    before = rr.strict_mode()
    rr.set_strict_mode(True)
    try:
        return record_run(tmp_path_factory.mktemp("rec") / "recording.rrd")
    finally:
        rr.set_strict_mode(before)


def chunks_of(path: Path, blueprint: bool = False):
    # rerun's flush() returns once the data is handed to the file sink, which may still be
    # finishing its last write: a reader can then meet a truncated frame. Retry briefly.
    for attempt in range(40):
        try:
            with warnings.catch_warnings():  # a file still being written has no footer yet
                warnings.filterwarnings("ignore", "RRD file has no footer", RerunWarning)
                reader = RrdReader(path)
            store = reader.blueprints()[0] if blueprint else None
            return list(reader.stream(store=store))
        except RuntimeError as error:
            if "exceeds file size" not in str(error) or attempt == 39:
                raise
            time.sleep(0.05)
    raise AssertionError("unreachable")


def temporal_rows(path: Path) -> Counter:
    rows: Counter = Counter()
    for chunk in chunks_of(path):
        if not chunk.is_static:
            rows[chunk.entity_path] += chunk.num_rows
    return rows


def rows_reach(path: Path, entity: str, expected: int, seconds: float = 2.0) -> int:
    """Temporal rows of ``entity`` once the file sink has written them (or the last count)."""
    deadline = time.perf_counter() + seconds
    while True:
        count = temporal_rows(path)[entity]
        if count == expected or time.perf_counter() > deadline:
            return count
        time.sleep(0.05)


def test_recording_verifies(recording):
    result = rerun_cli("rrd", "verify", str(recording))
    assert result.returncode == 0, result.stderr


def test_recording_reads_back_with_the_expected_entities(recording):
    reader = RrdReader(recording)
    (entry,) = reader.recordings()
    assert (entry.application_id, entry.recording_id) == ("simgesture", "corridor-seed3")
    chunks = chunks_of(recording)
    static = {c.entity_path for c in chunks if c.is_static}
    rows = temporal_rows(recording)
    assert {
        "/world/floor",
        "/world/walls",
        "/world/obstacles/crate",
        "/world/obstacles/pillar",
        "/world/goals/gate_a",
        "/world/goals/gate_b",
        "/world/pads/home",
        "/world/geofence",
        "/world/operator",
        "/vehicle/body",
        "/recognition/streams",
    } <= static
    for stream, n in SENSOR_ROWS.items():
        device, modality = stream.split(".")
        for column in "xyz":
            assert rows[f"/sensors/{device}/{modality}/{column}"] == n
    assert rows["/vehicle"] == 1000
    assert rows["/world/trajectory"] == math.ceil(999 / 10)  # pieces of 10 poses
    assert rows["/operator/skeleton"] == rows["/operator/joints"] == 200
    for name in CLASSES:
        assert rows[f"/recognition/scores/{name}"] == 100
    for stream in STREAMS:
        assert rows[f"/recognition/llr/{stream}"] == 2  # one point per decision
    assert rows["/recognition/contribution"] == 2
    assert rows["/world/current_goal"] == rows["/mission/goal"] == 3
    assert rows["/recognition/attention"] == 50
    assert rows["/recognition/scores/Null"] == 50
    assert rows["/recognition/decisions"] == 2
    assert rows["/teleop/events"] == 3
    assert rows["/teleop/state"] == 3
    for name in ["vx", "vy", "vz"]:
        assert rows[f"/teleop/setpoints/linear/{name}"] == 100
    assert rows["/teleop/setpoints/angular/yaw_rate"] == 100
    assert rows["/recognition/decided/up"] == rows["/recognition/decided/stop"] == 1
    assert "/recognition/classes" in static
    assert rows["/score/progress"] == rows["/score/collisions"] == 100
    assert rows["/camera/onboard"] == 2
    assert rows["/camera/photos"] == rows["/camera/photo_log"] == 1


def test_one_timeline_and_no_wall_clock(recording):
    for chunk in chunks_of(recording) + chunks_of(recording, blueprint=True):
        names = set(chunk.timeline_names)
        assert not names & {"log_time", "log_tick"}, chunk.entity_path
        assert names <= {"sim_time", "blueprint"}, (chunk.entity_path, names)
        assert chunk.is_static or names, chunk.entity_path
    properties = [c for c in chunks_of(recording) if c.entity_path.startswith("/__properties")]
    columns = {n for c in properties for n in c.to_record_batch().schema.names}
    assert columns == {"rerun.controls.RowId", "RecordingInfo:name"}  # no start time


def views_of(recording: Path) -> set:
    views = set()
    for chunk in chunks_of(recording, blueprint=True):
        batch = chunk.to_record_batch()
        if "ViewBlueprint:class_identifier" in batch.schema.names:
            views.add(
                tuple(
                    batch.column(f"ViewBlueprint:{field}")[0][0].as_py()
                    for field in ("class_identifier", "space_origin")
                )
            )
    return views


ALWAYS = {
    ("3D", "/"),
    ("3D", "/follow"),  # the follow view
    ("TextLog", "/"),
    ("TimeSeries", "/sensors/watch_left/acc"),
    ("TimeSeries", "/sensors/ring_right/gyro"),
    ("TimeSeries", "/recognition"),
    ("TextDocument", "/recognition/classes"),
    ("TimeSeries", "/teleop/setpoints/linear"),
    ("TimeSeries", "/teleop/setpoints/angular"),
    ("TimeSeries", "/score"),
}


def test_blueprint_lays_out_the_views(recording):
    assert views_of(recording) == ALWAYS | {
        ("2D", "/camera/onboard"),
        ("2D", "/camera/photos"),
        ("TimeSeries", "/recognition/llr"),
        ("TextDocument", "/recognition/contribution"),
        ("Tensor", "/recognition/attention"),
    }
    overrides = [
        c.entity_path
        for c in chunks_of(recording, blueprint=True)
        if c.entity_path.endswith("/ViewContents/overrides/world/trajectory/visualizers")
    ]
    assert len(overrides) == 2  # both 3D views: the trail shows all up to the time cursor


def test_views_of_data_the_run_does_not_log_are_left_out(tmp_path):
    # no photos and the oracle (neither LLRs nor attention): no "No data available" views
    bare = record_run(tmp_path / "bare.rrd", photos=False, llr=False, attention=False)
    assert views_of(bare) == ALWAYS | {("2D", "/camera/onboard")}
    only_llr = record_run(tmp_path / "llr.rrd", camera=False, attention=False)
    assert views_of(only_llr) == ALWAYS | {
        ("2D", "/camera/photos"),
        ("TimeSeries", "/recognition/llr"),
        ("TextDocument", "/recognition/contribution"),
    }


def test_the_world_view_frames_the_mission_over_the_operator_s_shoulder():
    framing = Framing.of_mission(WORLD, operator_xy=(-4.0, 0.0))
    # the geofence holds the goals, the pad and the operator here: the box is the fence
    assert (framing.lower, framing.upper) == ((-5.0, -5.0, 0.0), (5.0, 5.0, 3.0))
    eye = framing.eye()
    (position,) = eye.position.as_arrow_array().to_pylist()
    (target,) = eye.look_target.as_arrow_array().to_pylist()
    assert target == pytest.approx([0.0, 0.0, 1.5])
    assert position[0] < -4.0 and position[1] == pytest.approx(0.0)  # behind the operator
    assert position[2] > 3.0  # looking down on the fence
    half_diagonal = math.dist(framing.lower, framing.upper) / 2
    assert 1.5 * half_diagonal < math.dist(position, target) < 3.0 * half_diagonal
    # without a fence, the arena is framed
    open_world = Framing.of_mission(World(arena_half_size=8.0), operator_xy=(0.0, -6.0))
    assert open_world.lower[:2] == (-8.0, -8.0) and open_world.upper[:2] == (8.0, 8.0)


def static_values(path: Path, entity: str, column: str) -> list:
    for chunk in chunks_of(path):
        batch = chunk.to_record_batch()
        if chunk.entity_path == entity and chunk.is_static and column in batch.schema.names:
            return batch.column(column)[0].as_py()
    raise AssertionError(f"no static {column} on {entity}")


def test_series_names_colours_and_decisions(recording):
    # a class keeps its vocabulary colour (tab20) in every run; decisions show their class
    up = CLASS_PALETTE[CLASSES.index("up")]
    packed = (up[0] << 24) | (up[1] << 16) | (up[2] << 8) | up[3]
    assert static_values(recording, "/recognition/scores/up", "SeriesLines:colors") == [packed]
    assert static_values(recording, "/recognition/decided/up", "SeriesPoints:colors") == [packed]
    assert len(set(CLASS_PALETTE) | {NULL_COLOR}) == 21  # 20 gestures + Null, all distinct
    names = static_values(recording, "/sensors/watch_left/acc/x", "SeriesLines:names")
    assert names == ["acc x (g)"]
    assert static_values(recording, "/teleop/setpoints/angular/yaw_rate", "SeriesLines:names") == [
        "yaw_rate (rad/s)"
    ]
    texts = [
        t
        for c in chunks_of(recording)
        if c.entity_path == "/recognition/decisions"
        for t in c.to_record_batch().column("TextLog:text").to_pylist()
    ]
    assert [t for row in texts for t in (row if isinstance(row, list) else [row])] == [
        "up (confidence 0.91)",
        "stop (confidence 0.77)",
    ]


def texts_of(path: Path, entity: str, column: str) -> list[str]:
    rows = [
        t
        for c in chunks_of(path)
        if c.entity_path == entity and not c.is_static
        for t in c.to_record_batch().column(column).to_pylist()
    ]
    return [t for row in rows for t in (row if isinstance(row, list) else [row])]


def test_decisions_name_their_class_and_each_modality_s_share(recording):
    # The LLR view holds the decided class's LLRs, not whichever class leads each window.
    assert static_values(recording, "/recognition/llr/watch_left.acc", "SeriesPoints:names") == [
        "watch_left.acc"
    ]
    up, stop = texts_of(recording, "/recognition/contribution", "TextDocument:text")
    assert up.startswith("**up** at 2.0 s") and "(sum +1.00)" in up
    assert up.index("watch_left.acc | +1.50") < up.index("ring_right.gyro | -0.50")
    assert stop.index("ring_right.gyro | +2.00") < stop.index("watch_left.acc | +0.25")


def test_the_goal_worked_on_is_highlighted_and_logged(recording):
    assert texts_of(recording, "/mission/goal", "TextLog:text") == [
        "next goal: gate_a",
        "next goal: gate_b",
        "every goal done",
    ]
    centres = [
        c.to_record_batch().column("Ellipsoids3D:centers").to_pylist()
        for c in chunks_of(recording)
        if c.entity_path == "/world/current_goal" and not c.is_static
    ]
    flat = [row for chunk in centres for row in chunk]
    assert flat == [[[3.0, 0.0, 1.5]], [[-3.0, -3.0, 1.0]], []]  # cleared at the end


def test_same_calls_give_equal_recordings_and_a_change_shows(recording, tmp_path):
    again = record_run(tmp_path / "again.rrd")
    result = rerun_cli("rrd", "compare", str(recording), str(again))
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    changed = record_run(tmp_path / "changed.rrd", bump=0.5)
    result = rerun_cli("rrd", "compare", str(recording), str(changed))
    assert result.returncode != 0
    assert "sensors/watch_left/acc/y" in result.stdout + result.stderr


def test_how_calls_are_batched_does_not_change_the_recording(tmp_path):
    # The same poses sent in one call, or hop by hop with a flush every 0.3 s: the trail's
    # pieces are counted from the first pose, so the data compare equal.
    t = np.arange(1000) / 100.0
    positions = np.stack([np.cos(0.2 * t), np.sin(0.2 * t), 1.0 + 0.05 * t], axis=1)
    quats = np.tile([1.0, 0.0, 0.0, 0.0], (len(t), 1))
    files = []
    for name, flush_every_s, hop in (("whole", 5.0, 1000), ("hops", 0.3, 7)):
        files.append(tmp_path / f"{name}.rrd")
        with MissionRecorder(files[-1], "batching", flush_every_s=flush_every_s) as rec:
            for a in range(0, len(t), hop):
                rec.vehicle(t[a : a + hop], positions[a : a + hop], quats[a : a + hop])
    result = rerun_cli("rrd", "compare", "--unordered", *map(str, files))
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    assert temporal_rows(files[0])["/world/trajectory"] == math.ceil(999 / 10)


def test_file_holds_data_before_close(tmp_path):
    final = tmp_path / "live.rrd"
    rec = MissionRecorder(final, "live", flush_every_s=2.0)
    path = rec.writing  # the file grows under a partial name, renamed into place at close
    assert path.parent == tmp_path and path.name.endswith(".partial.rrd")
    try:
        rec.world(WORLD, (0.0, 0.0), 0.0)
        assert "/world/geofence" in {c.entity_path for c in chunks_of(path)}
        t = np.arange(100) / 100.0
        rec.sensors("watch_left.acc", t, np.ones((100, 3)), ["x", "y", "z"])
        assert temporal_rows(path)["/sensors/watch_left/acc/x"] == 0  # still buffered
        rec.flush()
        assert rows_reach(path, "/sensors/watch_left/acc/x", 100) == 100
        # a flush comes by itself once flush_every_s of simulation time is covered
        rec.sensors("watch_left.acc", 1.0 + t, np.ones((100, 3)), ["x", "y", "z"])
        assert temporal_rows(path)["/sensors/watch_left/acc/x"] == 100
        rec.sensors("watch_left.acc", 2.0 + t, np.ones((100, 3)), ["x", "y", "z"])
        assert rows_reach(path, "/sensors/watch_left/acc/x", 300) == 300  # 0.99 s to 2.99 s
        rec.camera(3.5, np.zeros((8, 8, 3), np.uint8))  # frames are written at once
        assert rows_reach(path, "/camera/onboard", 1) == 1
        assert not final.exists()  # no half recording passes for a whole one
    finally:
        rec.close()
    assert rerun_cli("rrd", "verify", str(final)).returncode == 0 and not path.exists()
    with pytest.raises(RuntimeError, match="closed"):
        rec.sensors("watch_left.acc", t, np.ones((100, 3)), ["x", "y", "z"])


CRASHING_RUN = """
import os, sys
import numpy as np
from simgesture.viz.recorder import MissionRecorder
rec = MissionRecorder(sys.argv[1], "crash", flush_every_s=1.0)
t = np.arange(300) / 100.0
rec.sensors("watch_left.acc", t, np.ones((300, 3)), ["x", "y", "z"])  # covers 2.99 s: flushed
rec.sensors("watch_left.acc", 3 + t[:50], np.ones((50, 3)), ["x", "y", "z"])  # still buffered
os._exit(3)  # no close(), no atexit handlers: as a crash
"""


def test_a_crash_keeps_what_was_flushed_under_its_partial_name(tmp_path):
    final = tmp_path / "crash.rrd"
    run = subprocess.run(
        [sys.executable, "-c", CRASHING_RUN, str(final)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 3, run.stderr
    assert not final.exists()
    (path,) = tmp_path.glob(".crash.*.partial.rrd")
    assert temporal_rows(path)["/sensors/watch_left/acc/x"] == 300
    result = rerun_cli("rrd", "verify", "--check-footers", "false", str(path))
    assert result.returncode == 0, result.stderr


def test_bad_input_is_a_clear_error(tmp_path):
    with MissionRecorder(tmp_path / "bad.rrd", "bad") as rec:
        with pytest.raises(ValueError, match=r"expected shape \(4, 3\)"):
            rec.sensors("watch_left.acc", np.arange(4.0), np.ones((4, 2)), ["x", "y", "z"])
        with pytest.raises(ValueError, match="finite"):
            rec.setpoints([0.0, math.nan], np.ones((2, 1)), ["vx"])
        with pytest.raises(ValueError, match="bones"):
            rec.operator([0.0], np.zeros((1, 3, 3)), [(0, 3)])
        with pytest.raises(ValueError, match="stream_ids"):
            rec.recognition([0.0], np.ones((1, 2)), ["a", "b"], attention=np.ones((1, 1, 1)))
        with pytest.raises(ValueError, match="stream_ids"):
            rec.decisions([0.0], ["a"], contributions=np.ones((1, 2)))
        with pytest.raises(ValueError, match="uint8"):
            rec.camera(0.0, np.zeros((4, 4, 3)))
        with pytest.raises(ValueError, match="entries"):
            rec.events([0.0, 1.0], ["accepted"], ["a", "b"])
    with pytest.raises(ValueError, match="recording_id"):
        MissionRecorder(tmp_path / "x.rrd", "")


def test_many_sensor_rows_go_in_quickly(tmp_path):
    n, columns = 100_000, ["x", "y", "z", "gx", "gy", "gz"]
    t = np.arange(n) / 1000.0  # 100 s at 1 kHz
    values = np.random.default_rng(0).normal(size=(n, len(columns)))
    path = tmp_path / "big.rrd"
    start = time.perf_counter()
    with MissionRecorder(path, "big") as rec:
        for lo in range(0, n, 10_000):  # 10 s pieces, so the recorder flushes on its own too
            rec.sensors("imu.raw", t[lo : lo + 10_000], values[lo : lo + 10_000], columns)
    elapsed = time.perf_counter() - start
    rows = n * len(columns)
    print(
        f"\n{rows} sensor values ({n} rows x {len(columns)} columns) recorded in "
        f"{elapsed * 1e3:.0f} ms: {rows / elapsed:,.0f} values/s, {n / elapsed:,.0f} rows/s"
    )
    counts = temporal_rows(path)
    assert all(counts[f"/sensors/imu/raw/{c}"] == n for c in columns)
    # one rr.log per value manages ~30k/s, which would take ~20 s here
    assert elapsed < 10.0


# ---- simgesture view ---------------------------------------------------------------------


def test_view_rejects_a_missing_file(tmp_path, capsys):
    assert view_main([str(tmp_path / "nothing.rrd")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_view_rejects_a_file_that_is_not_a_recording(tmp_path, capsys):
    fake = tmp_path / "fake.rrd"
    fake.write_text("not a recording\n")
    assert view_main([str(fake)]) == 2
    assert "not a Rerun recording" in capsys.readouterr().err
    assert view_main([str(tmp_path)]) == 2
    assert "not a file" in capsys.readouterr().err


def test_view_runs_the_rerun_executable_of_the_sdk(recording, capsys):
    assert view_main([str(recording), "--dry-run"]) == 0
    assert shlex.split(capsys.readouterr().out) == [str(RERUN), str(recording)]
    assert RERUN.name == "rerun" and RERUN.is_file()
    assert view_main([str(recording), "--web", "--dry-run"]) == 0
    assert shlex.split(capsys.readouterr().out) == [
        str(RERUN),
        "--web-viewer",
        "--bind",
        "127.0.0.1",
        str(recording),
    ]  # this machine only
    assert view_main([str(recording), "--web", "--bind", "0.0.0.0", "--dry-run"]) == 0
    assert shlex.split(capsys.readouterr().out) == [
        str(RERUN),
        "--web-viewer",
        "--bind",
        "0.0.0.0",
        str(recording),
    ]
    assert view_main([str(recording), "--bind", "0.0.0.0", "--dry-run"]) == 0  # native: unused
    assert shlex.split(capsys.readouterr().out) == [str(RERUN), str(recording)]


def test_the_rerun_executable_takes_the_bind_option():
    result = rerun_cli("--help")
    assert result.returncode == 0 and "--bind <BIND>" in result.stdout, result.stdout[-2000:]


def test_view_without_a_display_says_so(recording, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    assert view_main([str(recording)]) == EXIT_CHECK_FAILED
    assert "no display" in capsys.readouterr().err


LAVAPIPE = sorted(Path("/usr/share/vulkan/icd.d").glob("lvp_icd*.json"))


def _has_vulkan_driver() -> bool:
    return bool(LAVAPIPE) or bool(sorted(Path("/usr/share/vulkan/icd.d").glob("*.json")))


def test_close_optimizes_the_recording(tmp_path: Path) -> None:
    path = record_run(tmp_path / "rec.rrd")
    assert not list(tmp_path.glob("*.tmp"))  # the optimised copy replaced the file
    stats = rerun_cli("rrd", "stats", str(path))
    assert stats.returncode == 0, stats.stderr
    again = tmp_path / "again.rrd"
    done = rerun_cli("rrd", "optimize", str(path), "-o", str(again))
    assert done.returncode == 0, done.stderr
    assert rerun_cli("rrd", "compare", str(path), str(again)).returncode == 0


def test_optimize_failure_keeps_the_file(tmp_path: Path, monkeypatch, capsys) -> None:
    from simgesture.viz import optimize

    path = tmp_path / "not.rrd"
    path.write_bytes(b"RRF2 not really a recording")
    monkeypatch.setattr(optimize, "find_rerun_executable", lambda: RERUN)
    assert optimize.optimize_recording(path) is False
    assert path.read_bytes() == b"RRF2 not really a recording"
    assert capsys.readouterr().err.count("\n") == 1
    assert not list(tmp_path.glob("*.tmp"))


@pytest.mark.skipif(
    not _has_vulkan_driver(),
    reason="no Vulkan driver (install mesa-vulkan-drivers for the headless viewer)",
)
def test_view_screenshot(tmp_path: Path, capsys) -> None:
    path = record_run(tmp_path / "rec.rrd")
    out = tmp_path / "shot.png"
    assert (
        view_main([str(path), "--screenshot", str(out), "--time", "5", "--window-size", "800x450"])
        == 0
    ), capsys.readouterr().err
    assert "5.00 s" in capsys.readouterr().out
    import imageio.v3 as iio

    image = iio.imread(out)
    assert image.ndim == 3 and image.shape[0] >= 450 and image.shape[1] >= 800
    assert float(image[..., :3].std()) > 5.0  # not blank
