"""Shipped scenarios run headless and the oracle succeeds in each; bad scenarios are clear
errors."""

import json
import subprocess

import pytest

from simgesture.cli import main
from simgesture.envs.rover import DriveMode
from simgesture.jsonio import finite
from simgesture.missions.episode import Episode, run_scenario
from simgesture.missions.options import RunOptions
from simgesture.missions.scenario import ScenarioError, load_scenario
from simgesture.missions.scoring import SCORE_TERMS
from simgesture.paths import scenario_path
from simgesture.viz.view import find_rerun_executable

SHIPPED = sorted(p.stem for p in scenario_path().glob("*.toml"))


def test_at_least_six_scenarios_ship_for_both_vehicles():
    scenarios = [load_scenario(scenario_path(f"{name}.toml")) for name in SHIPPED]
    assert len(scenarios) >= 6
    assert {s.vehicle for s in scenarios} == {"quadrotor", "rover"}


@pytest.mark.parametrize("name", SHIPPED)
def test_the_oracle_succeeds_in_every_shipped_scenario(name, tmp_path):
    scores = run_scenario(
        load_scenario(scenario_path(f"{name}.toml")), RunOptions(recognizer="oracle", out=tmp_path)
    )
    assert scores.success, scores
    assert scores.collisions == 0 and scores.geofence_breaches == 0
    assert scores.goals_completed == scores.goals_total > 0
    assert scores.unintended_commands == 0 and scores.recognition_accuracy == 1.0
    saved = json.loads((tmp_path / "score.json").read_text())
    assert saved["success"] is True and saved["sim_time_s"] == scores.sim_time_s
    assert tuple(saved) == ("scenario", "recognizer", "rule", "seed", *SCORE_TERMS)
    assert saved["airborne_disarm_attempts"] == saved["unintended_brake_releases"] == 0
    verified = subprocess.run(
        [str(find_rerun_executable()), "rrd", "verify", str(tmp_path / "recording.rrd")],
        capture_output=True,
        text=True,
    )
    assert verified.returncode == 0, verified.stderr


SCRIPTED = """
name = "scripted-rover"
vehicle = "rover"
time_limit_s = 40
[operator]
kind = "scripted"
position = [-3.0, 0.0]
script = [
  { at = 0.5, gesture = "Engine Start Right" },
  { at = 6.0, gesture = "Straight" },
  { at = 14.0, gesture = "Up" },
  { at = 20.0, gesture = "Brake" },
  { at = 26.0, gesture = "Straight" },
  { at = 32.0, gesture = "Cut Engine Right" },
]
[world]
arena_half_size = 10.0
"""


def test_the_bundled_model_completes_the_waypoint_mission_on_the_default_seed():
    """The main job: the operator is a participant style the model never saw."""
    scores = run_scenario(
        load_scenario(scenario_path("quadrotor_waypoints.toml")),
        RunOptions(recognizer="model", record=False),
    )
    assert scores.success, scores
    assert scores.goals_completed == 2 and scores.collisions == 0
    # what the recogniser made of every gesture, misses included, not only what it accepted
    assert scores.recall >= 0.9 and scores.gestures_missed <= 2, scores
    assert scores.false_activations == 0 and scores.unintended_commands <= 1
    assert scores.airborne_disarm_attempts == 0


def test_a_scripted_operator_performs_its_timeline(tmp_path):
    path = tmp_path / "scripted.toml"
    path.write_text(SCRIPTED)
    episode = Episode(load_scenario(path), RunOptions(recognizer="oracle"))
    episode.run()
    first = {}
    for e in episode.events:  # the first verdict on each performed gesture, in order
        if e.kind != "ignored" and e.gesture not in first:
            first[e.gesture] = (e.kind, e.reason)
    assert list(first) == ["Engine Start Right", "Straight", "Up", "Brake", "Cut Engine Right"]
    assert first["Engine Start Right"][0] == "accepted"
    assert first["Up"] == ("rejected", "Up is not applicable to the rover")
    after_brake = [e for e in episode.events if e.gesture == "Straight" and e.time > 26.0]
    assert after_brake and all(
        e.kind == "rejected" and "brake latched" in e.reason for e in after_brake
    )
    assert episode.vehicle.mode is DriveMode.DISABLED  # cut at the end
    assert episode.vehicle.position[0] > 1.0  # it drove forward before the brake


def test_inspection_photos_show_their_targets(tmp_path):
    scores = run_scenario(
        load_scenario(scenario_path("quadrotor_inspection.toml")),
        RunOptions(recognizer="oracle", out=tmp_path),
    )
    assert scores.photos_on_target == 2 == scores.photos_taken
    assert len(list((tmp_path / "photos").glob("*.png"))) == 2


def test_the_emergency_is_obeyed_and_the_brake_latch_holds():
    episode = Episode(
        load_scenario(scenario_path("quadrotor_emergency.toml")), RunOptions(recognizer="oracle")
    )
    scores = episode.run()
    accepted = [e.command for e in episode.events if e.kind == "accepted"]
    assert "brake" in accepted and "hazard_left" in accepted and "release" in accepted
    brake, release = accepted.index("brake"), accepted.index("release")
    assert all(
        c not in ("forward", "turn_left", "turn_right", "approach")
        for c in accepted[brake + 1 : release]
    )
    assert scores.success


def test_same_seed_gives_the_same_score(tmp_path):
    path = scenario_path("rover_delivery.toml")
    first = run_scenario(load_scenario(path), RunOptions(recognizer="accuracy:0.8", seed=3))
    second = run_scenario(load_scenario(path), RunOptions(recognizer="accuracy:0.8", seed=3))
    first, second = finite(first.to_dict()), finite(second.to_dict())  # NaN as null
    for key in first:
        if key != "wall_time_s":
            assert first[key] == second[key], key


GOOD = scenario_path("quadrotor_waypoints.toml").read_text()


@pytest.mark.parametrize(
    "change, message",
    [
        (('vehicle = "quadrotor"', 'vehicle = "boat"'), "vehicle"),
        (("time_limit_s = 240", 'time_limit_s = "long"'), "time_limit_s"),
        (('policy = "momentary"', 'policy = "sometimes"'), "policy"),
        (("[mission]", "[mission]\nspeed = 3"), r"mission: unknown keys \['speed'\]"),
        (('waypoints = ["wp1", "wp2"]', 'waypoints = ["wp1", "wp9"]'), "wp9"),
        (
            ('kind = "reactive"', 'kind = "scripted"\nscript = [{ at = 1.0, gesture = "Jump" }]'),
            "unknown gesture 'Jump'",
        ),
        (("participant_seed = 1000", "participant_seed = 1.5"), "participant_seed"),
        (('name = "quadrotor-waypoints"', 'nme = "x"'), "unknown keys"),
        (("[mission]", '[commander]\npolicy = "latched"\n[mission]'), "top-level 'policy'"),
        (
            ('kind = "model"', 'kind = "model"\nrule = "vote"'),
            "recognizer.rule: expected one of agreement, evidence",
        ),
        (
            ("[mission]", '[mission]\nfinish = "stop"'),
            "mission.finish: a quadrotor mission ends with 'land'",
        ),
    ],
)
def test_malformed_scenarios_are_clear_errors(tmp_path, change, message):
    path = tmp_path / "bad.toml"
    path.write_text(GOOD.replace(*change, 1))
    with pytest.raises(ScenarioError, match=message):
        load_scenario(path)


def test_a_mission_finish_that_repeats_the_vehicle_is_accepted(tmp_path):
    """Older files name how the mission ends; the vehicle decides it, so it changes nothing."""
    text = scenario_path("rover_delivery.toml").read_text()
    assert 'finish = "stop"' in text
    path = tmp_path / "without.toml"
    path.write_text(text.replace('finish = "stop"\n', ""))
    assert load_scenario(path) == load_scenario(scenario_path("rover_delivery.toml"))


def test_run_command_reports_bad_input_without_a_traceback(tmp_path, capsys):
    assert main(["run", "no_such_scenario"]) == 2
    assert "no scenario 'no_such_scenario'" in capsys.readouterr().err
    assert main(["run", "quadrotor_waypoints", "--recognizer", f"model:{tmp_path}/x.pt"]) == 2
    assert "checkpoint not found" in capsys.readouterr().err
    blocked = tmp_path / "file"
    blocked.write_text("")
    assert (
        main(
            ["run", "quadrotor_waypoints", "--recognizer", "oracle", "--out", str(blocked / "run")]
        )
        == 2
    )
    assert "error" in capsys.readouterr().err
