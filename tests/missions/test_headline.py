"""The headline claim, guarded: the bundled recogniser flies every shipped mission for operators
it never saw.

Every shipped scenario, three operators at a fixed offset (each seed is another person, a
participant style the recogniser was not trained on), the bundled checkpoint under the default
decision rule: success, in-loop recall, unintended commands and safety events must stay within
the bounds below. A regression net: a weaker recogniser fails it. To see it fail, swap the
recogniser through the environment (any recogniser string of ``simgesture run``)::

    SIMGESTURE_HEADLINE_RECOGNIZER=accuracy:0.5 pytest tests/missions/test_headline.py
    SIMGESTURE_HEADLINE_RECOGNIZER=model:OTHER.pt pytest tests/missions/test_headline.py
"""

import os

import pytest

from simgesture.paths import scenario_path
from simgesture.study.plan import StudySpec, parse_conditions, scenario_files
from simgesture.study.runner import run_study

OFFSET = 1100  # operators 1100-1102: above the tuning seeds, not a reporting offset
OPERATORS = 3
RECOGNIZER = os.environ.get("SIMGESTURE_HEADLINE_RECOGNIZER", "model")

# Bounds: at 3 operators x 6 scenarios, the bundled checkpoint gave 18/18 missions, recall
# 0.945, 1.39 unintended commands and misreadings per run (at most 8 in one run) and no safety
# event, at e7c8668; the bounds leave room for two failed missions and some noise. accuracy:0.5
# gave 4/18, recall 0.50, 33 unintended commands per run and 12 safety events.
MIN_SUCCESSES = 16  # of 18 missions
MIN_RECALL = 0.90  # pooled: gestures decided as intended / performed
MAX_UNINTENDED_PER_RUN = 2.5  # accepted commands the operator did not give
MAX_MISREAD_PER_RUN = 2.5  # decisions credited to a gesture of another class


@pytest.fixture(scope="module")
def rows(tmp_path_factory):
    scenarios = sorted(scenario_path().glob("*.toml"))
    spec = StudySpec(
        scenario_files([str(p) for p in scenarios]),
        parse_conditions(RECOGNIZER),
        tuple(range(OFFSET, OFFSET + OPERATORS)),
        "none",
    )
    table = run_study(spec, tmp_path_factory.mktemp("headline"), workers=2, progress=False)
    rows = list(table.rows.values())
    assert len(rows) == len(scenarios) * OPERATORS == 18
    assert not [r["error"] for r in rows if r["error"]]
    return rows


def test_the_bundled_model_completes_the_shipped_missions_for_unseen_operators(rows):
    failed = [
        f"{r['scenario']}/{r['seed']}: {r['failure_reason']}" for r in rows if not r["success"]
    ]
    assert len(rows) - len(failed) >= MIN_SUCCESSES, failed


def test_the_bundled_model_understands_the_gestures_of_unseen_operators(rows):
    performed = sum(r["gestures_performed"] for r in rows)
    decided = sum(r["gestures_accepted_intended"] + r["gestures_corrected"] for r in rows)
    assert decided / performed >= MIN_RECALL
    unintended = sum(r["unintended_commands"] for r in rows) / len(rows)
    misread = sum(r["misreadings"] for r in rows) / len(rows)
    assert unintended <= MAX_UNINTENDED_PER_RUN and misread <= MAX_MISREAD_PER_RUN


def test_no_safety_event_for_unseen_operators(rows):
    events = {
        (r["scenario"], r["seed"]): (r["airborne_disarm_attempts"], r["unintended_brake_releases"])
        for r in rows
    }
    assert all(e == (0, 0) for e in events.values()), events
