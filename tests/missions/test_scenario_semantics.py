"""Scenario values that cannot mean anything are errors naming the key, raised when the file is
loaded (before any run starts); the run command reports them in one line with exit status 2."""

import copy
import dataclasses
import re
import tomllib
from pathlib import Path

import pytest

from simgesture.cli import main
from simgesture.missions.episode import Episode
from simgesture.missions.options import RunOptions
from simgesture.missions.scenario import ScenarioError, load_scenario
from simgesture.paths import scenario_path
from simgesture.streams.writer import format_toml

GOOD = tomllib.loads(scenario_path("quadrotor_waypoints.toml").read_text())


def variant(tmp_path, changes: dict) -> Path:
    """The waypoint scenario with each key (dotted; list items by index) set to its value."""
    data = copy.deepcopy(GOOD)
    for key, value in changes.items():
        *parents, last = [int(k) if k.isdigit() else k for k in key.split(".")]
        table = data
        for k in parents:
            table = table.setdefault(k, {}) if isinstance(k, str) else table[k]
        table[last] = value
    path = tmp_path / "bad.toml"
    path.write_text(format_toml(data))
    return path


# (key, value, the problem after "key: ")
VALUES = [
    ("recognizer.hop_s", 0, "must be positive, got 0.0"),
    (
        "recognizer.hop_s",
        0.001,
        "must be a positive multiple of the control step 0.01 s, got 0.001",
    ),
    ("recognizer.hop_s", 0.015, "must be a positive multiple"),
    ("recognizer.min_probability", 5.0, r"must be in \[0, 1\), got 5.0"),
    ("recognizer.min_probability", 1, r"must be in \[0, 1\)"),
    ("recognizer.min_probability", -0.1, r"must be in \[0, 1\)"),
    (
        "recognizer.agreement",
        [5, 4],
        r"\[k, n\] \(k of the last n windows\) needs 1 <= k <= n, got \[5, 4\]",
    ),
    (
        "recognizer.agreement",
        [0, 4],
        r"\[k, n\] \(k of the last n windows\) needs 1 <= k <= n, got \[0, 4\]",
    ),
    ("recognizer.delay_s", -1, "must be at least 0, got -1.0"),
    ("recognizer.half_life_s", 0, "must be positive"),
    ("recognizer.refractory_s", -0.5, "must be at least 0"),
    ("recognizer.kind", "model:", "recognizer 'model:': no checkpoint after 'model:'"),
    ("recognizer.kind", "bogus", "unknown recognizer 'bogus'"),
    ("success.max_collisions", -1, "must be at least 0, got -1"),
    ("success.max_geofence_breaches", -2, "must be at least 0"),
    ("success.min_operator_distance", -1.5, "must be at least 0"),
    ("mission.cruise_altitude", -1.5, "must be positive, got -1.5"),
    ("operator.reaction_time_s", -2, "must be at least 0, got -2.0"),
    ("operator.participant_seed", -1, "must be at least 0"),
    ("commander.climb_speed", 0, "must be positive"),
    ("commander.watchdog_s", -1, "must be positive"),
    ("commander.watchdog_s", 0.25, r"must be longer than recognizer.hop_s \(0.25 s\), got 0.25"),
    ("commander.speed_floor", 2.0, "must be at most 1"),
    ("operator.devices", "ring", "expected one of marshalling, phone-right, phone-left"),
    ("seed", -1, "must be at least 0, got -1"),
    ("world.arena_half_size", "big", "expected a finite number, got 'big'"),
    ("start.x", "far", "expected a finite number, got 'far'"),
]


@pytest.mark.parametrize("key, value, problem", VALUES)
def test_meaningless_values_are_load_time_errors_naming_the_key(tmp_path, key, value, problem):
    path = variant(tmp_path, {key: value})
    with pytest.raises(ScenarioError, match=f"^{re.escape(f'{path}: {key}: ')}{problem}"):
        load_scenario(path)


def test_a_script_step_before_the_start_is_an_error(tmp_path):
    path = variant(
        tmp_path, {"operator.kind": "scripted", "operator.script": [{"at": -1.0, "gesture": "Up"}]}
    )
    with pytest.raises(ScenarioError, match=r"operator\.script\[0\]\.at: must be at least 0"):
        load_scenario(path)


# (key, value, the message after the path): goals, pads, the start and the operator must
# be inside the arena (|x|, |y| < 12 m) and, but the operator, the geofence.
PLACES = [
    (
        "world.geofence",
        {"lower": [11.0, -6.0, 0.0], "upper": [-2.0, 8.0, 4.0]},
        r"world.geofence: lower \[11.0, -6.0, 0.0\] must be below upper \[-2.0, 8.0, 4.0\] on "
        r"every axis \(not on x\)",
    ),
    (
        "world.goals.1.position",
        [8.0, 9.0, 1.5],
        r"world: goal 'wp2' at \(8, 9, 1.5\) is outside the geofence \(-2, -6, 0\)–\(11, 8, 4\)",
    ),
    (
        "world.goals.1.position",
        [13.0, 0.0, 1.5],
        r"world: goal 'wp2' at \(13, 0, 1.5\) is outside the arena \(\|x\|, \|y\| < 12 m\)",
    ),
    ("world.goals.0.position", [8.0, 0.0, 4.5], r"world: goal 'wp1' .* outside the geofence"),
    (
        "world.landing_pads.0.xy",
        [3.0, -7.0],
        r"world: landing pad 'home' at \(3, -7\) is outside the geofence",
    ),
    ("start.x", -3.0, r"start at \(-3, 0\) is outside the geofence"),
    ("start.x", 20.0, r"start at \(20, 0\) is outside the arena"),
    ("start.z", 5.0, r"start at \(3, 0, 5\) is outside the geofence"),
    ("operator.position", [0.0, 12.5], r"operator.position at \(0, 12.5\) is outside the arena"),
]


@pytest.mark.parametrize("key, value, message", PLACES)
def test_places_outside_the_arena_or_the_geofence_are_errors(tmp_path, key, value, message):
    path = variant(tmp_path, {key: value})
    with pytest.raises(ScenarioError, match=f"^{re.escape(f'{path}: ')}{message}"):
        load_scenario(path)


CRATE = {"name": "crate", "center": [6.0, 4.0, 0.75], "half_size": [0.6, 0.6, 0.75]}
POLE = {"name": "pole", "xy": [-1.0, 3.0], "radius": 0.3, "height": 3.0}

# (changes, the message after the path): places a vehicle or a person cannot be, heights the
# quadrotor cannot fly at inside its fence, a time limit that never ends
UNFLYABLE = [
    (
        {"world.boxes": [{**CRATE, "center": [3.0, 0.0, 0.75]}]},
        r"start at \(3, 0\) is inside the obstacle 'crate'",
    ),
    (
        {"world.boxes": [CRATE], "world.goals.0.position": [6.0, 4.0, 1.0]},
        r"world: goal 'wp1' at \(6, 4, 1\) is inside the obstacle 'crate'",
    ),
    (
        {"world.cylinders": [{**POLE, "xy": [0.1, 0.0]}]},
        r"operator.position at \(0, 0\) is inside the obstacle 'pole'",
    ),
    (
        {"operator.position": [3.5, 0.0]},
        r"operator.position: 0.50 m from the start, within success.min_operator_distance",
    ),
    (
        {"mission.cruise_altitude": 6.0},
        r"mission.cruise_altitude: 6 m is outside the geofence's heights \(0–4 m\)",
    ),
    (
        {"commander.takeoff_height": 4.5},
        r"commander.takeoff_height: 4.5 m is outside the geofence's heights",
    ),
    ({"time_limit_s": 1e9}, r"time_limit_s: must be positive and at most 3600 s"),
    (
        {
            "operator.kind": "scripted",
            "operator.script": [{"at": 5.0, "gesture": "Up"}, {"at": 2.0, "gesture": "Down"}],
        },
        r"operator.script\[1\].at: 2 s comes before the step above it \(5 s\)",
    ),
]


@pytest.mark.parametrize("changes, message", UNFLYABLE)
def test_places_and_times_that_cannot_be_flown_are_errors(tmp_path, changes, message):
    path = variant(tmp_path, changes)
    with pytest.raises(ScenarioError, match=f"^{re.escape(f'{path}: ')}{message}"):
        load_scenario(path)
    assert load_scenario(variant(tmp_path, {"world.boxes": [CRATE], "world.cylinders": [POLE]}))


def test_every_shipped_scenario_passes_the_checks():
    paths = list(scenario_path().rglob("*.toml"))
    assert any(p.parent.name == "phone" for p in paths)
    for path in paths:
        load_scenario(path)


def test_a_vocabulary_names_gestures(tmp_path):
    path = variant(tmp_path, {"commander.vocabulary": ["Up", "Wave"]})
    with pytest.raises(ScenarioError, match=r"commander\.vocabulary\[1\]: unknown gesture 'Wave'"):
        load_scenario(path)


def test_an_emergency_gesture_the_commander_would_reject_is_an_error(tmp_path):
    path = variant(
        tmp_path, {"mission.emergency": ["Stop"], "commander.vocabulary": ["Up", "Down"]}
    )
    with pytest.raises(ScenarioError, match=r"mission\.emergency: Stop not in commander\.vocab"):
        load_scenario(path)


def test_a_hop_the_loop_cannot_keep_is_an_error_not_a_division_by_zero():
    scenario = load_scenario(scenario_path("quadrotor_waypoints.toml"))
    spec = dataclasses.replace(scenario.recognizer, hop_s=0.001)
    episode = Episode(
        dataclasses.replace(scenario, recognizer=spec),
        RunOptions(recognizer="oracle", record=False),
    )
    with pytest.raises(ValueError, match=r"recognizer\.hop_s: must be a positive multiple"):
        episode.run()
    episode.env.close()


def test_the_run_command_reports_a_bad_scenario_in_one_line(tmp_path, capsys):
    path = variant(tmp_path, {"recognizer.hop_s": 0})
    assert main(["run", str(path), "--recognizer", "oracle", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("simgesture run: error: ") and "recognizer.hop_s" in err
    assert not (tmp_path / "o").exists()
