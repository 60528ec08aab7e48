"""Synthesise a tiny dataset, train a few epochs, and beat chance by a wide margin."""

import csv
import json

import numpy as np
import pytest
from sklearn.metrics import f1_score

from simgesture.cli import main
from simgesture.recognition.decisions.operating_points import loop_settings, points_key
from simgesture.recognition.decisions.rules import DecisionSettings
from simgesture.recognition.model.checkpoint import Recognizer
from simgesture.recognition.model.config import ModelConfig
from simgesture.recognition.training.experiment import run_experiment
from simgesture.recognition.training.fit import TrainSettings
from simgesture.recognition.training.spec import ExperimentSpec
from simgesture.streams.recorded import read_dataset
from simgesture.streams.synth import synthesize_dataset


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    root = tmp_path_factory.mktemp("e2e")
    synthesize_dataset(root / "data", participants=1, sessions=3, seed=11, progress=None)
    dataset = read_dataset(root / "data")
    # One LOSO fold: train on S3, stop early on S2, test on S1 (whole sessions throughout).
    spec = ExperimentSpec(
        split="loso",
        folds=["P01_S1"],
        config=ModelConfig(width=24, null_class=False),  # Null read from the margins
        config_name="test",
        train=TrainSettings(learning_rate=3e-3, max_epochs=12, patience=12, batch_size=32),
    )
    summary = run_experiment(dataset, spec, root / "run")
    return root / "run", summary, dataset


def gesture_predictions(out):
    """(true, predicted) labels of the test windows that hold a gesture."""
    with (out / "predictions.csv").open() as handle:
        rows = [r for r in csv.DictReader(handle) if r["true_label"] != "Null"]
    return np.array([r["true_label"] for r in rows]), np.array([r["predicted_label"] for r in rows])


def test_beats_chance_by_a_wide_margin_on_an_unseen_session(trained):
    out, summary, _ = trained
    true, predicted = gesture_predictions(out)
    labels = sorted(set(true))
    assert len(labels) == 20 and len(true) >= 100

    def macro_f1(truth):
        return f1_score(truth, predicted, labels=labels, average="macro", zero_division=0)

    # The figure reported is the macro F1 of the predictions written (scikit-learn's count).
    assert summary["macro_f1"]["mean"] == pytest.approx(macro_f1(true))
    # Chance, measured: the best macro F1 these very predictions reach against the true
    # labels shuffled, 100 times over. The model beats it three times over.
    rng = np.random.default_rng(0)
    chance = max(macro_f1(rng.permutation(true)) for _ in range(100))
    assert summary["macro_f1"]["mean"] > 3 * chance, (summary["macro_f1"]["mean"], chance)


def test_writes_metrics_confusion_predictions_and_a_runnable_checkpoint(trained):
    out, summary, dataset = trained
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["macro_f1"] == summary["macro_f1"] and len(metrics["folds"]) == 1
    assert metrics["folds"][0]["test_sessions"] == ["P01/S1"]
    assert metrics["folds"][0]["validation_sessions"] == ["P01/S2"]
    with (out / "predictions.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert rows and set(rows[0]) == {
        "participant",
        "session",
        "window_start",
        "window_end",
        "true_label",
        "predicted_label",
        "fused_score",
    }
    assert {(r["participant"], r["session"]) for r in rows} == {("P01", "S1")}
    assert "Null" in {r["true_label"] for r in rows}  # rejection windows are kept
    with (out / "confusion.csv").open() as handle:
        confusion = list(csv.reader(handle))
    gestures = sum(r["true_label"] != "Null" for r in rows)
    assert sum(int(v) for row in confusion[1:] for v in row[1:]) == gestures
    recognizer = Recognizer.load(out / "folds" / "P01_S1" / "checkpoint.pt")
    assert recognizer.classes == list(dataset.manifest.classes)
    assert recognizer.info["fold"] == "P01_S1"


def test_the_checkpoint_carries_operating_points_for_both_rules_into_the_loop(trained):
    out, _, dataset = trained
    recognizer = Recognizer.load(out / "folds" / "P01_S1" / "checkpoint.pt")
    classes = recognizer.classes
    agreement = loop_settings(recognizer.info, classes, DecisionSettings())
    evidence = loop_settings(recognizer.info, classes, DecisionSettings(rule="evidence"))
    assert agreement.rule == "agreement" and len(agreement.class_margins) == len(classes)
    assert evidence.rule == "evidence" and len(evidence.class_margins) == len(classes)
    # the evidence rule's Null hypothesis is the checkpoint's Null calibration
    assert evidence.null_margins == tuple(recognizer.info["rejection_margins"][c] for c in classes)
    # Each rule's points were chosen on the validation session, P01/S2: on every gesture in
    # it, and its recall is a share of them, some let through.
    validation = next(s for s in dataset.sessions if s.key == "P01/S2")
    gestures = sum(s.label not in ("Null", dataset.manifest.sync_label) for s in validation.labels)
    for rule in ("agreement", "evidence"):
        stored = recognizer.info[points_key(rule)]["validation"]
        assert stored["instances"] == gestures, rule
        decided = stored["recall"] * gestures
        assert decided == pytest.approx(round(decided), abs=1e-6) and decided >= 1, rule


def test_operating_points_command_adds_evidence_points_to_a_checkpoint(trained, tmp_path):
    out, _, _ = trained
    checkpoint = out / "folds" / "P01_S1" / "checkpoint.pt"
    source = Recognizer.load(checkpoint)
    del source.info[points_key("evidence")]  # a checkpoint from before the evidence rule
    older = source.save(tmp_path / "older.pt")
    written = tmp_path / "with-evidence.pt"
    code = main(
        [
            "operating-points",
            str(older),
            str(out.parent / "data"),
            "--out",
            str(tmp_path / "op"),
            "--sessions",
            "P01/S2",
            "--rule",
            "evidence",
            "--write",
            str(written),
        ]
    )
    assert code == 0
    recognizer = Recognizer.load(written)
    settings = loop_settings(recognizer.info, recognizer.classes, DecisionSettings(rule="evidence"))
    assert settings.rule == "evidence" and len(settings.class_margins) == len(source.classes)
    assert recognizer.info["operating_points"] == source.info["operating_points"]  # kept
    report = json.loads((tmp_path / "op" / "operating_points.json").read_text())
    assert report["selection_sessions"] == ["P01/S2"]
    assert report["operating_points"]["rule"]["rule"] == "evidence"
