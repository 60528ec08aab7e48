"""Enrolment in a mission, as worn: the mission's devices as drawn for it, the gestures its
commander obeys; and a reactive operator that keeps to them too."""

import dataclasses

from simgesture.missions.episode import Episode
from simgesture.missions.options import RunOptions
from simgesture.missions.scenario import load_scenario
from simgesture.paths import scenario_path
from simgesture.runlog.schema import ENROLMENT, TRUTH
from simgesture.vocabulary import NULL_LABEL

PHONE = scenario_path("phone/quadrotor_climb.toml")


def test_the_phone_scenario_enrols_its_operator_on_its_own_vocabulary_and_flies():
    scenario = dataclasses.replace(load_scenario(PHONE), time_limit_s=20.0)
    episode = Episode(scenario, RunOptions(seed=3, enrol=True, record=False))
    score = episode.run()
    episode.env.close()
    (record,) = [r for r in episode.log.records if r["kind"] == ENROLMENT]
    vocabulary = set(scenario.commander.vocabulary)
    assert record["prompted"] and set(record["prompted"]) <= vocabulary
    assert record["s"] > 10.0 and score.enrolment_s == record["s"]
    assert score.enrolment_adapted is record["adapted"] is not None
    assert score.gestures_performed >= 1  # it flew after enrolling


def test_a_reactive_operator_asks_only_for_the_gestures_the_commander_obeys(tmp_path):
    """The beacon off to the side: Straight, Left or Right would steer there, but the phone
    mission's commander obeys none of them, so the operator does not ask for them."""
    path = tmp_path / "aside.toml"
    path.write_text(
        PHONE.read_text().replace(
            "position = [3.0, 0.0, 2.5], radius = 0.6", "position = [5.0, 2.0, 2.5], radius = 0.6"
        )
    )
    scenario = dataclasses.replace(load_scenario(path), time_limit_s=40.0)
    episode = Episode(scenario, RunOptions(recognizer="oracle", seed=3, record=False))
    episode.run()
    episode.env.close()
    performed = {r["segment"][2] for r in episode.log.records if r["kind"] == TRUTH}
    assert performed - {NULL_LABEL}, "the operator performed nothing"
    assert performed - {NULL_LABEL} <= set(scenario.commander.vocabulary)


def test_enrolling_a_model_on_devices_it_does_not_read_is_refused_in_one_line():
    import pytest

    scenario = load_scenario(PHONE)  # a phone: the bundled model reads watches and gloves
    with pytest.raises(ValueError, match="none of which the operator's devices deliver"):
        Episode(scenario, RunOptions(recognizer="model", enrol=True, record=False))
