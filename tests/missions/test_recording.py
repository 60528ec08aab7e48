"""Mission recordings: valid .rrd files, equal for the same seed."""

import subprocess

from simgesture.jsonio import finite
from simgesture.missions.episode import run_scenario
from simgesture.missions.options import RunOptions
from simgesture.missions.scenario import load_scenario
from simgesture.paths import scenario_path
from simgesture.viz.view import find_rerun_executable

RERUN = str(find_rerun_executable())


def record(name, out, seed=0):
    return run_scenario(
        load_scenario(scenario_path(f"{name}.toml")),
        RunOptions(recognizer="oracle", seed=seed, out=out, camera_fps=1.0),
    )


def rrd(command: str, *runs) -> subprocess.CompletedProcess:
    """``rerun rrd COMMAND`` on the recordings of the runs in these folders."""
    files = [str(run / "recording.rrd") for run in runs]
    return subprocess.run([RERUN, "rrd", command, *files], capture_output=True, text=True)


def test_recordings_verify_and_the_same_seed_records_the_same_run(tmp_path):
    first = record("rover_delivery", tmp_path / "a")
    second = record("rover_delivery", tmp_path / "b")
    for run in ("a", "b"):
        verified = rrd("verify", tmp_path / run)
        assert verified.returncode == 0, verified.stderr
    compared = rrd("compare", tmp_path / "a", tmp_path / "b")
    assert compared.returncode == 0, compared.stdout + compared.stderr
    # as score.json has them (NaN, a term without a value, as null: NaN != NaN)
    assert {k: v for k, v in finite(first.to_dict()).items() if k != "wall_time_s"} == {
        k: v for k, v in finite(second.to_dict()).items() if k != "wall_time_s"
    }


def test_a_different_seed_records_a_different_run(tmp_path):
    record("rover_delivery", tmp_path / "a", seed=0)
    record("rover_delivery", tmp_path / "c", seed=1)
    assert rrd("compare", tmp_path / "a", tmp_path / "c").returncode != 0


def test_a_model_run_records_each_decision_s_llrs_and_each_goal(tmp_path):
    from collections import Counter

    from rerun.chunk import RrdReader

    waypoints = load_scenario(scenario_path("quadrotor_waypoints.toml"))
    score = run_scenario(
        waypoints, RunOptions(recognizer="model", seed=0, out=tmp_path, camera_fps=0.0)
    )
    rows: Counter = Counter()
    for chunk in RrdReader(tmp_path / "recording.rrd").stream():
        if not chunk.is_static:
            rows[chunk.entity_path] += chunk.num_rows
    decisions = rows["/recognition/decisions"]
    assert decisions >= score.commands_accepted > 0
    llr = [n for entity, n in rows.items() if entity.startswith("/recognition/llr/")]
    assert len(llr) == 8 and set(llr) == {decisions}  # every modality, at every decision
    assert rows["/recognition/contribution"] == decisions
    # each goal in turn (wp1, wp2, over the pad), then "every goal done"
    assert rows["/world/current_goal"] == rows["/mission/goal"] == 3 + score.success
    assert rows["/camera/onboard"] == 0  # no camera: not one frame
