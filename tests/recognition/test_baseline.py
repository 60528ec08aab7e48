"""The linear baseline: its features, checkpoints, missing streams, and a whole experiment."""

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import torch
from sklearn.metrics import f1_score

from simgesture.paths import asset_path
from simgesture.recognition.data.normalisation import Standardiser
from simgesture.recognition.data.windows import WindowSettings
from simgesture.recognition.model.baseline import window_features
from simgesture.recognition.model.checkpoint import CheckpointError, Recognizer
from simgesture.recognition.model.config import BaselineConfig, ModelConfig, named_config
from simgesture.recognition.training.ablation import COMBINATIONS, parse_combinations, run_ablation
from simgesture.recognition.training.experiment import run_experiment
from simgesture.recognition.training.fit import TrainSettings
from simgesture.recognition.training.spec import ExperimentSpec
from simgesture.streams.recorded import read_dataset
from simgesture.streams.types import DeviceRecording, DeviceSpec, Manifest, RawSession, Segment
from simgesture.streams.writer import write_manifest, write_raw_session
from simgesture.vocabulary import CLASS_NAMES

WINDOW = WindowSettings(length_s=1.0, step_s=0.5)
STREAMS = ["watch_left.acc", "watch_left.gyro", "glove_left.capa"]
CHANNELS = [3, 3, 4]
RATES = [100.0, 100.0, 50.0]
MANIFEST = Manifest(
    name="toy",
    classes=tuple(CLASS_NAMES),
    null_label="Null",
    sync_label="Clap",
    devices=(
        DeviceSpec(
            "watch_left", "left", 100.0, {"acc": ("ax", "ay", "az"), "gyro": ("gx", "gy", "gz")}
        ),
        DeviceSpec("glove_left", "left", 50.0, {"capa": ("c0", "c1", "c2", "c3")}),
    ),
)
PERFORMED = 4  # classes 0..3: +ax, +ay, +az, -ax while the gesture lasts


def toy_session(participant: str, seed: int) -> RawSession:
    """40 s of noise; 1.5 s gestures of four classes, each an offset on one acc axis, with
    0.5 s of Null between them."""
    rng = np.random.default_rng(seed)
    segments, t = [], 0.5
    for i in range(20):
        segments.append(Segment(t, t + 1.5, CLASS_NAMES[(i + seed) % PERFORMED]))
        segments.append(Segment(t + 1.5, t + 2.0, "Null"))
        t += 2.0
    recordings = {}
    for device in MANIFEST.devices:
        time = np.arange(int(41 * device.rate_hz)) / device.rate_hz
        columns = {
            c: rng.normal(size=len(time)) for cols in device.modalities.values() for c in cols
        }
        if device.name == "watch_left":
            for s in segments:
                if s.label == "Null":
                    continue
                k = CLASS_NAMES.index(s.label)
                during = (time >= s.start) & (time < s.end)
                columns["axayaz"[2 * (k % 3) : 2 * (k % 3) + 2]][during] += 3.0 if k < 3 else -3.0
        recordings[device.name] = DeviceRecording(device.name, time, columns)
    return RawSession(participant, "S1", recordings, tuple(segments))


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("toy-dataset")
    write_manifest(root, MANIFEST)
    for p, seed in (("P01", 0), ("P02", 1), ("P03", 2)):
        write_raw_session(root, MANIFEST, toy_session(p, seed))
    return read_dataset(root)


def baseline_recognizer(seed: int = 0) -> Recognizer:
    pairs = list(zip(STREAMS, CHANNELS, strict=True))
    std = Standardiser(
        {s: np.zeros(c, np.float32) for s, c in pairs},
        {s: np.ones(c, np.float32) for s, c in pairs},
    )
    recognizer = Recognizer.create(
        STREAMS, CHANNELS, RATES, list(CLASS_NAMES), BaselineConfig(), std, WINDOW
    )
    generator = torch.Generator().manual_seed(seed)
    with torch.no_grad():  # as if fitted: any weights, mean and scale
        for tensor in (
            recognizer.model.weight,
            recognizer.model.bias,
            recognizer.model.feature_mean,
        ):
            tensor.copy_(torch.randn(tensor.shape, generator=generator))
        recognizer.model.feature_scale.copy_(
            torch.rand(recognizer.model.feature_scale.shape, generator=generator) + 0.5
        )
    return recognizer


def raw_inputs(count: int = 5, seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {
        s: rng.normal(size=(count, WINDOW.samples(r), c)).astype(np.float32)
        for s, c, r in zip(STREAMS, CHANNELS, RATES, strict=True)
    }


def test_window_features_are_slice_means_and_stds_then_min_and_max():
    x = torch.arange(8.0).reshape(1, 8, 1) ** 2  # 0, 1, 4, ..., 49 in one channel
    f = window_features(x, slices=4)[0]
    pairs = x[0, :, 0].reshape(4, 2)
    assert torch.allclose(f[:4], pairs.mean(dim=1))
    assert torch.allclose(f[4:8], pairs.std(dim=1, unbiased=False))
    assert f[8:].tolist() == [0.0, 49.0]


def test_scores_are_finite_log_probabilities_of_the_right_shape():
    out = baseline_recognizer().classify(raw_inputs())
    assert out.scores.shape == (5, len(CLASS_NAMES)) and torch.isfinite(out.scores).all()
    assert torch.allclose(out.scores.exp().sum(dim=1), torch.ones(5), atol=1e-5)
    assert out.modality_logits.numel() == 0 and out.llr is None and out.attention is None


def test_a_checkpoint_round_trips_scores_kind_and_config(tmp_path):
    recognizer = baseline_recognizer()
    recognizer.config  # noqa: B018 - the property must work for the baseline
    before = recognizer.classify(raw_inputs()).scores
    path = recognizer.save(tmp_path / "baseline.pt")
    loaded = Recognizer.load(path)
    assert loaded.kind == "baseline" and loaded.config == recognizer.config
    assert torch.equal(loaded.classify(raw_inputs()).scores, before)
    assert torch.load(path, weights_only=True)["kind"] == "baseline"


def test_a_checkpoint_without_a_kind_is_the_deep_model_and_an_unknown_kind_is_refused(tmp_path):
    assert Recognizer.load(asset_path("recognizer", "compact_llr.pt")).kind == "deep"
    data = torch.load(asset_path("recognizer", "compact_llr.pt"), weights_only=True)
    torch.save({**data, "kind": "forest"}, tmp_path / "odd.pt")
    with pytest.raises(CheckpointError, match="unknown kind 'forest'"):
        Recognizer.load(tmp_path / "odd.pt")


def test_a_missing_stream_adds_nothing_as_if_its_weights_were_zero():
    recognizer, inputs = baseline_recognizer(), raw_inputs()
    missing = recognizer.classify({k: v for k, v in inputs.items() if k != STREAMS[1]}).scores
    assert torch.isfinite(missing).all()
    zeroed = baseline_recognizer()
    first = zeroed.model.widths[0]
    with torch.no_grad():
        zeroed.model.weight[:, first : first + zeroed.model.widths[1]] = 0.0
    assert torch.allclose(missing, zeroed.classify(inputs).scores, atol=1e-5)
    assert not torch.allclose(missing, recognizer.classify(inputs).scores, atol=1e-3)


def test_named_baseline_config_refuses_a_fusion():
    assert named_config("baseline") == BaselineConfig()
    assert named_config("compact").fusion == "llr"
    with pytest.raises(ValueError, match="no fusion"):
        named_config("baseline", "attention")
    assert BaselineConfig.from_dict(BaselineConfig().to_dict()) == BaselineConfig()
    with pytest.raises(ValueError, match="unknown keys"):
        BaselineConfig.from_dict({"slices": 4, "width": 8})


@pytest.fixture(scope="module")
def experiment(dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("baseline-run")
    spec = ExperimentSpec(
        test=["P03"],
        config=BaselineConfig(penalties=(0.01, 1.0)),
        config_name="baseline",
        window=WINDOW,
    )
    reports = []
    summary = run_experiment(dataset, spec, out, progress=lambda *_: reports.append)
    return out, summary, reports


def test_the_baseline_learns_a_separable_toy_set(experiment):
    _, summary, reports = experiment
    # Separable (each class an offset of 3 noise deviations on its own axis): every test
    # window and every test gesture right, by either segment rule.
    assert summary["macro_f1"]["mean"] == 1.0
    assert summary["segment_vote_accuracy"]["mean"] == 1.0
    assert summary["segment_evidence_accuracy"]["mean"] == 1.0
    assert [r.penalty for r in reports] == [0.01, 1.0]  # progress: one report per C


def macro_f1(true, predicted):
    return f1_score(true, predicted, labels=sorted(set(true)), average="macro", zero_division=0)


def read_rows(path):
    with path.open() as handle:
        return list(csv.DictReader(handle))


@pytest.fixture(scope="module")
def mislabelled(tmp_path_factory):
    """The toy set with every fourth gesture of the test participant, P03, labelled as the
    next class: a learner right about every performance is wrong about exactly those."""
    root = tmp_path_factory.mktemp("mislabelled")
    write_manifest(root, MANIFEST)
    for p, seed in (("P01", 0), ("P02", 1)):
        write_raw_session(root, MANIFEST, toy_session(p, seed))
    performed = toy_session("P03", 2)
    gestures = [s for s in performed.labels if s.label != "Null"]
    wrong = {id(s) for s in gestures[::4]}
    relabelled = tuple(
        dataclasses.replace(s, label=CLASS_NAMES[(CLASS_NAMES.index(s.label) + 1) % PERFORMED])
        if id(s) in wrong
        else s
        for s in performed.labels
    )
    write_raw_session(root, MANIFEST, dataclasses.replace(performed, labels=relabelled))
    spec = ExperimentSpec(
        test=["P03"], config=BaselineConfig(penalties=(1.0,)), config_name="baseline", window=WINDOW
    )
    out = root / "run"
    run_experiment(read_dataset(root), spec, out)
    return out, [s.label for s in gestures], [s.label for s in relabelled if s.label != "Null"]


def test_segment_and_window_metrics_are_those_of_the_predictions_written(mislabelled):
    out, performed, labelled = mislabelled
    fold = json.loads((out / "metrics.json").read_text())["folds"][0]
    rows = read_rows(out / "predictions_segments.csv")
    true = [r["true_label"] for r in rows]
    assert true == labelled
    share_labelled_right = np.mean(np.equal(labelled, performed))
    assert share_labelled_right == 15 / 20  # every fourth of the 20 gestures mislabelled
    for rule in ("vote", "evidence"):
        predicted = [r[f"{rule}_label"] for r in rows]
        assert predicted == performed, rule  # right about every performance ...
        # ... so wrong exactly where the label is
        assert fold[f"segment_{rule}_accuracy"] == pytest.approx(share_labelled_right), rule
        assert fold[f"segment_{rule}_macro_f1"] == pytest.approx(macro_f1(true, predicted))
    windows = [r for r in read_rows(out / "predictions.csv") if r["true_label"] != "Null"]
    window_true = [r["true_label"] for r in windows]
    window_predicted = [r["predicted_label"] for r in windows]
    assert fold["macro_f1"] == pytest.approx(macro_f1(window_true, window_predicted))
    assert fold["accuracy"] == pytest.approx(np.mean(np.equal(window_true, window_predicted)))


def test_an_experiment_writes_metrics_predictions_segments_and_a_checkpoint(experiment):
    out, _, _ = experiment
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["config"] == "baseline" and metrics["fusion"] == "features"
    fold = metrics["folds"][0]
    rows = read_rows(out / "predictions_segments.csv")
    for rule in ("vote", "evidence"):
        right = [r[f"{rule}_label"] == r["true_label"] for r in rows]
        assert fold[f"segment_{rule}_accuracy"] == pytest.approx(np.mean(right)), rule
        assert set(metrics[f"segment_{rule}_accuracy"]) == {"mean", "std"}
        assert set(metrics[f"segment_{rule}_macro_f1"]) == {"mean", "std"}
    assert fold["penalty"] in (0.01, 1.0) and fold["penalties_tried"] == 2
    assert metrics["segments"] == fold["segments"] == 20  # every gesture of P03 has windows
    assert read_rows(out / "predictions.csv")
    assert list(rows[0]) == [
        "participant",
        "session",
        "segment_start",
        "segment_end",
        "true_label",
        "vote_label",
        "evidence_label",
        "evidence_margin",
        "windows",
    ]
    assert len(rows) == 20 and {r["participant"] for r in rows} == {"P03"}
    assert all(float(r["evidence_margin"]) >= 0 and int(r["windows"]) >= 1 for r in rows)
    recognizer = Recognizer.load(out / "folds" / fold["fold"] / "checkpoint.pt")
    assert recognizer.kind == "baseline" and recognizer.info["penalty"] == fold["penalty"]
    assert recognizer.model.streams[0].stream_id == STREAMS[0]  # what the online backend reads


def test_ablation_of_a_deep_config_ends_with_a_baseline_row(dataset, tmp_path):
    spec = ExperimentSpec(
        test=["P03"],
        config=ModelConfig(width=8),
        config_name="tiny",
        window=WINDOW,
        train=TrainSettings(max_epochs=1, batch_size=64),
    )
    rows = run_ablation(
        dataset, spec, tmp_path, combinations=(("acc",),), baseline=BaselineConfig(penalties=(1.0,))
    )
    assert [(r["modalities"], r["recognizer"]) for r in rows] == [
        ("ACC", "tiny"),
        ("ACC", "baseline"),
    ]
    assert "| ACC | baseline | 1 |" in (tmp_path / "ablation.md").read_text()
    from PIL import Image

    with Image.open(tmp_path / "ablation.png") as chart:  # a bar per row
        assert chart.width > 300 and chart.height > 100
    assert (tmp_path / "ablation.svg").read_text().lstrip().startswith("<?xml")
    plain = run_ablation(
        dataset,
        dataclasses.replace(spec, config=BaselineConfig(penalties=(1.0,)), config_name="baseline"),
        tmp_path / "b",
        combinations=(("acc",),),
    )
    assert [r["recognizer"] for r in plain] == ["baseline"]  # no second baseline row


def test_an_ablation_reads_back_the_runs_it_finished_and_reruns_changed_ones(
    dataset, tmp_path, monkeypatch
):
    spec = ExperimentSpec(
        test=["P03"], config=BaselineConfig(penalties=(1.0,)), config_name="baseline", window=WINDOW
    )
    first = run_ablation(dataset, spec, tmp_path, combinations=(("acc",), ("gyro",)))
    trained = []

    def counting(dataset, spec, out, progress=None):
        trained.append(Path(out).name)
        return run_experiment(dataset, spec, out, progress)

    monkeypatch.setattr("simgesture.recognition.training.ablation.run_experiment", counting)
    again = run_ablation(dataset, spec, tmp_path, combinations=(("acc",), ("gyro",)))
    assert trained == [] and again == first  # both read back
    shorter = dataclasses.replace(spec, window=WindowSettings(length_s=1.0, step_s=0.25))
    run_ablation(dataset, shorter, tmp_path, combinations=(("acc",),))
    assert trained == ["ACC"]  # other windows: not the same run


def test_ablation_combinations_are_named_as_in_the_table():
    assert parse_combinations("cap, ACC+gyro+QUAT") == (("acc", "gyro", "quat"), ("capa",))
    assert parse_combinations(None) == COMBINATIONS and len(COMBINATIONS) == 11
    with pytest.raises(ValueError, match="unknown GYRO\\+CAP; the study's are CAP\\+ACC"):
        parse_combinations("gyro+cap")
