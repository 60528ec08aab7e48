"""Synthesise a tiny dataset, train a few epochs, and beat chance by a wide margin."""

import csv
import json

import pytest

from simgesture.recognition.checkpoint import Recognizer
from simgesture.recognition.config import ModelConfig
from simgesture.recognition.decision import DecisionSettings
from simgesture.recognition.experiment import ExperimentSpec, run_experiment
from simgesture.recognition.operating_points import loop_settings, points_key
from simgesture.recognition.tradeoff import main as tradeoff_main
from simgesture.recognition.training import TrainSettings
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
        config=ModelConfig(width=24),
        config_name="test",
        train=TrainSettings(learning_rate=3e-3, max_epochs=12, patience=12, batch_size=32),
    )
    summary = run_experiment(dataset, spec, root / "run")
    return root / "run", summary, dataset


def test_beats_chance_by_a_wide_margin_on_an_unseen_session(trained):
    _, summary, _ = trained
    assert summary["macro_f1"]["mean"] > 0.25  # chance is 1/20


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
    out, _, _ = trained
    recognizer = Recognizer.load(out / "folds" / "P01_S1" / "checkpoint.pt")
    classes = recognizer.classes
    agreement = loop_settings(recognizer.info, classes, DecisionSettings())
    evidence = loop_settings(recognizer.info, classes, DecisionSettings(rule="evidence"))
    assert agreement.rule == "agreement" and len(agreement.class_margins) == len(classes)
    assert evidence.rule == "evidence" and len(evidence.class_margins) == len(classes)
    # the evidence rule's Null hypothesis is the checkpoint's Null calibration
    assert evidence.null_margins == tuple(recognizer.info["rejection_margins"][c] for c in classes)
    stored = recognizer.info[points_key("evidence")]["validation"]
    assert stored["instances"] > 0 and 0.0 <= stored["recall"] <= 1.0


def test_operating_points_command_adds_evidence_points_to_a_checkpoint(trained, tmp_path):
    out, _, _ = trained
    checkpoint = out / "folds" / "P01_S1" / "checkpoint.pt"
    source = Recognizer.load(checkpoint)
    del source.info[points_key("evidence")]  # a checkpoint from before the evidence rule
    older = source.save(tmp_path / "older.pt")
    written = tmp_path / "with-evidence.pt"
    code = tradeoff_main(
        [
            str(older),
            str(out.parent / "data"),
            "--out",
            str(tmp_path / "op"),
            "--select",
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
