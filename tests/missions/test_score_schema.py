"""``MissionScore`` is the one schema of a mission's score: ``score.json``'s keys, the study's
``results.csv`` columns and ``simgesture run``'s summary all come from its fields, and the
study's parent process reads them without loading MuJoCo or torch."""

import dataclasses
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from simgesture.cli.missions import RUN_SUMMARY
from simgesture.missions.scenario import SuccessSpec
from simgesture.missions.scoring import SCORE_FIELDS, SCORE_TERMS, MissionScore, failure_reason
from simgesture.study.runner import COLUMNS

HEAVY = ("mujoco", "torch", "dm_control", "simgesture.missions.episode")


def loaded_after(statement: str) -> set[str]:
    """The modules a fresh interpreter, this checkout first on its path, holds after
    ``statement``."""
    paths = [str(Path(__file__).parents[2]), os.environ.get("PYTHONPATH", "")]
    listed = subprocess.run(
        [sys.executable, "-c", f"{statement}; import sys; print('\\n'.join(sys.modules))"],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(p for p in paths if p)},
    )
    return set(listed.stdout.split())


def test_the_study_runner_and_the_scores_load_neither_mujoco_nor_torch():
    for module in ("simgesture.study.runner", "simgesture.missions.scoring"):
        loaded = loaded_after(f"import {module}")
        assert module in loaded
        assert not loaded & set(HEAVY), (module, sorted(loaded & set(HEAVY)))


def test_the_scores_import_no_env_and_no_episode():
    bare = {m for m in loaded_after("import simgesture") if m.startswith("simgesture.envs")}
    loaded = loaded_after("import simgesture.missions.scoring")
    assert {m for m in loaded if m.startswith("simgesture.envs")} <= bare
    assert "simgesture.missions.episode" not in loaded


def score(**changes) -> MissionScore:
    terms = dict(
        scenario="s",
        recognizer="oracle",
        rule="agreement",
        seed=3,
        success=False,
        goals_completed=1,
        goals_total=2,
        time_to_complete_s=None,
        path_length_m=4.0,
        path_length_ratio=1.5,
        collisions=0,
        geofence_breaches=0,
        closest_operator_distance_m=math.inf,
        photos_taken=0,
        photos_on_target=0,
        unintended_commands=0,
        recognition_accuracy=math.nan,
        mean_latency_from_onset_s=math.nan,
        commands_accepted=0,
        gestures_performed=2,
        gestures_accepted_intended=0,
        gestures_accepted_other=1,
        gestures_corrected=0,
        gestures_missed=1,
        misreadings=1,
        recall=0.0,
        false_activations=0,
        null_time_s=10.0,
        false_activations_per_null_minute=0.0,
        false_activations_per_null_hour=0.0,
        median_latency_from_end_s=math.nan,
        p95_latency_from_end_s=math.nan,
        levenshtein_accuracy=0.0,
        command_edit_distance=2,
        latencies_from_end_s=(),
        airborne_disarm_attempts=0,
        unintended_brake_releases=0,
        duplicate_acceptances=0,
        late_acceptances=0,
        pending_goal="wp2",
        sim_time_s=30.0,
        wall_time_s=0.5,
    )
    return MissionScore(**{**terms, **changes})


def test_the_columns_and_the_summary_come_from_the_fields():
    assert ("scenario", "recognizer", "rule", "seed", *SCORE_TERMS) == SCORE_FIELDS
    assert SCORE_TERMS[0] == "success" and SCORE_TERMS[-1] == "failure_reason"
    assert tuple(score().to_dict()) == SCORE_FIELDS
    assert [c for c in COLUMNS if c in SCORE_TERMS] == list(SCORE_TERMS)
    assert set(RUN_SUMMARY) <= set(SCORE_FIELDS)


def test_a_score_is_a_frozen_value_and_its_failure_reason_reads_its_terms():
    first = score()
    with pytest.raises(dataclasses.FrozenInstanceError):
        first.success = True
    reason = failure_reason(first, SuccessSpec(), time_limit_s=30.0)
    assert reason == (
        "timed out at 30 s with goal wp2 pending (1/2 goals done); "
        "1 of 2 gestures missed, 1 read as another command"
    )
    assert "2 collisions" in failure_reason(score(collisions=2), SuccessSpec(), 60.0)


def test_a_safety_event_is_named_first_in_the_failure_reason():
    reason = failure_reason(
        score(airborne_disarm_attempts=1, unintended_brake_releases=2), SuccessSpec(), 30.0
    )
    assert reason.startswith(
        "1 engine cuts commanded in the air; 2 unintended brake releases; timed out at 30 s"
    )
