"""Enrolment: a person's prompted trials adapt the bundled recogniser to them, a bad enrolment
changes nothing, and the population's recogniser is never touched."""

import csv
import json
from dataclasses import replace

import numpy as np
import pytest
import torch

from simgesture.cli import main
from simgesture.missions.enrolment import prompted_session
from simgesture.missions.recognizers import BUNDLED_CHECKPOINT
from simgesture.paths import asset_path
from simgesture.recognition.data.segments import SegmentTable, session_segments, window_segments
from simgesture.recognition.data.windows import GESTURE, session_windows
from simgesture.recognition.model.checkpoint import Recognizer
from simgesture.recognition.training.enrolment import enrol, enrolment_labels
from simgesture.recognition.training.enrolment_eval import enrolment_cut
from simgesture.streams.devices import standard_devices, standard_manifest
from simgesture.streams.live import SyntheticSource
from simgesture.streams.participants import make_participant, make_session
from simgesture.streams.types import Session
from simgesture.study.plan import Condition
from simgesture.vocabulary import COMMAND_TABLE, Vehicle

MANIFEST = standard_manifest()
OPERATOR = 6  # a tuning seed


@pytest.fixture(scope="module")
def bundled() -> Recognizer:
    return Recognizer.load(asset_path(*BUNDLED_CHECKPOINT))


def protocol(operator: int, take: int) -> Session:
    """The enrolment protocol performed by ``operator``, the ``take``-th time (same devices)."""
    style = make_participant(operator, 0)
    conditions = make_session(style, 0, 0, operator, tuple(d.name for d in standard_devices()))
    source = SyntheticSource(style, replace(conditions, seed=(*conditions.seed, take)))
    return prompted_session(source, list(COMMAND_TABLE[Vehicle.QUADROTOR]), take)


def sides_swapped(session: Session) -> Session:
    """The same person with each watch and glove on the other hand."""

    def other(stream_id: str) -> str:
        return stream_id.replace("left", "@").replace("right", "left").replace("@", "right")

    streams = {other(k): replace(s, stream_id=other(k)) for k, s in session.streams.items()}
    return replace(session, streams=streams)


def enrolled(recognizer: Recognizer, session: Session, shuffle: bool = False):
    windows = session_windows(session, MANIFEST, recognizer.stream_ids, recognizer.window)
    labelled = enrolment_labels(recognizer, windows, list(MANIFEST.classes))
    table = session_segments([session], recognizer.classes)
    if shuffle:  # the person performed any gesture but the one prompted, each trial another
        segment = window_segments(labelled, table)
        drawn = np.random.default_rng(0).integers(1, len(recognizer.classes), len(table))
        wrong = (table.labels + drawn) % len(recognizer.classes)
        labels = np.where(segment >= 0, wrong[np.maximum(segment, 0)], labelled.labels)
        labelled = replace(labelled, labels=labels)
    return enrol(recognizer, labelled, table)


def window_accuracy(recognizer: Recognizer, session: Session) -> float:
    windows = session_windows(session, MANIFEST, recognizer.stream_ids, recognizer.window)
    gesture = windows.kinds == GESTURE
    predicted = recognizer.classify(windows.inputs).scores.numpy()[gesture].argmax(axis=1)
    return float((predicted == windows.labels[gesture]).mean())


def test_enrolment_understands_a_person_wearing_the_devices_the_other_way_round(bundled):
    first, later = sides_swapped(protocol(OPERATOR, 1)), sides_swapped(protocol(OPERATOR, 2))
    outcome = enrolled(bundled, first)
    assert outcome.accepted and outcome.heldout_loss_after < outcome.heldout_loss_before / 2
    without, with_ = window_accuracy(bundled, later), window_accuracy(outcome.recognizer, later)
    # measured: 0.43 -> 0.92 on a take the enrolment never saw
    assert without < 0.6 and with_ >= 0.8, (without, with_)


def test_a_person_who_enrols_badly_gets_the_population_recogniser_back(bundled):
    outcome = enrolled(bundled, protocol(OPERATOR, 1), shuffle=True)
    assert not outcome.accepted
    assert outcome.heldout_accuracy_after < 0.5  # its trials contradict each other
    assert outcome.recognizer is bundled


def test_enrolment_never_changes_the_population_recogniser(bundled):
    before = {k: v.clone() for k, v in bundled.model.state_dict().items()}
    outcome = enrolled(bundled, sides_swapped(protocol(OPERATOR, 1)))
    assert outcome.accepted
    after = bundled.model.state_dict()
    assert all(torch.equal(before[k], after[k]) for k in before)
    adapted = outcome.recognizer.model.state_dict()
    changed = [k for k in before if not torch.equal(before[k], adapted[k])]
    assert changed and all(not k.startswith("encoders.") for k in changed)  # the head alone


def test_enrolment_takes_the_first_trials_of_every_class_that_has_more():
    labels = np.array([0, 1, 0, 2, 1, 0, 1, 2, 2, 3])  # class 3 once: not waited for
    table = SegmentTable(
        np.full(len(labels), "P01/S1"), np.arange(10.0), np.arange(10.0) + 0.5, labels
    )
    assert enrolment_cut(table, 2) == 8  # the second 2 is the 8th segment
    with pytest.raises(ValueError, match="more than 3 times"):
        enrolment_cut(table, 3)


def test_enrol_is_a_condition_modifier_of_a_model_only():
    condition = Condition.parse("model+enrol+evidence")
    assert condition.enrol and condition.rule == "evidence"
    assert str(condition) == "model+enrol+evidence"
    assert Condition.parse(str(Condition.parse("model+enrol"))).enrol
    assert not Condition.parse("model+evidence").enrol
    with pytest.raises(ValueError, match="nothing to adapt"):
        Condition.parse("oracle+enrol")


def test_the_enrol_command_scores_each_person_with_and_without(tmp_path, capsys):
    data, out = tmp_path / "data", tmp_path / "enrol"
    assert main(["synth", "--out", str(data), "--participants", "2", "--sessions", "1"]) == 0
    bundled = str(asset_path(*BUNDLED_CHECKPOINT))
    assert main(["enrol", bundled, str(data), "--trials", "2", "--out", str(out)]) == 0
    with open(out / "enrolment.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert [r["participant"] for r in rows] == ["P01", "P02"]
    for r in rows:
        assert int(r["scored_trials"]) > 0 and int(r["enrolment_trials"]) >= 2 * 10
        assert all(0.0 <= float(r[k]) <= 1.0 for k in ("macro_f1_without", "macro_f1_with"))
    summary = json.loads((out / "enrolment.json").read_text())
    assert summary["participants"] == 2 and summary["trials_per_class"] == 2
    assert (out / "enrolment.png").stat().st_size > 10_000
    capsys.readouterr()
    assert main(["enrol", bundled, str(data), "--trials", "1", "--out", str(tmp_path / "e1")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "simgesture enrol: error: --trials: at least 2 (the guard cross-fits), got 1"


def test_the_guard_scores_no_window_sharing_a_sample_with_those_it_fitted(bundled):
    from simgesture.recognition.training.enrolment import sharing_no_sample, trial_halves

    session = protocol(OPERATOR, 1)
    windows = session_windows(session, MANIFEST, bundled.stream_ids, bundled.window)
    table = session_segments([session], list(MANIFEST.classes))
    halves = trial_halves(windows, table)
    starts, length = windows.starts, windows.length_s
    overlapping = np.abs(starts[:, None] - starts[None, :]) < length
    for held in (0, 1):
        scored, fitted = halves == held, halves != held
        assert (overlapping & scored[:, None] & fitted[None, :]).any()  # neighbours do share
        kept = sharing_no_sample(windows, scored, fitted)
        assert kept.any() and not (overlapping & kept[:, None] & fitted[None, :]).any()
