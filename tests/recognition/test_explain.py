"""``simgesture explain``: per-class LLR contributions and attention maps, files and figures."""

import csv
import json

import matplotlib
import numpy as np
import pytest
import torch
from PIL import Image

from simgesture.cli import main as cli_main
from simgesture.figures.heatmap import DIVERGING, MISSING, heatmap_png
from simgesture.recognition.data.normalisation import Standardiser
from simgesture.recognition.data.windows import GESTURE, WindowSettings, session_windows
from simgesture.recognition.evaluation.explanations import explain
from simgesture.recognition.model.checkpoint import Recognizer
from simgesture.recognition.model.config import ModelConfig
from simgesture.streams.recorded import read_dataset
from simgesture.streams.types import DeviceRecording, DeviceSpec, Manifest, RawSession, Segment
from simgesture.streams.writer import write_manifest, write_raw_session
from simgesture.vocabulary import CLASS_NAMES

WINDOW = WindowSettings(length_s=1.0, step_s=0.5)
STREAMS = ["watch_left.acc", "watch_left.gyro", "glove_left.capa"]
MANIFEST = Manifest(
    name="tiny",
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


def raw_session(participant: str, seed: int) -> RawSession:
    """30 s of noise; 1.5 s gestures of 12 classes separated by 0.5 s of Null."""
    rng = np.random.default_rng(seed)
    recordings = {}
    for device in MANIFEST.devices:
        time = np.arange(int(30 * device.rate_hz)) / device.rate_hz
        columns = [c for cols in device.modalities.values() for c in cols]
        recordings[device.name] = DeviceRecording(
            device.name, time, {c: rng.normal(size=len(time)) for c in columns}
        )
    labels, t = [], 0.5
    for i in range(12):
        labels.append(Segment(t, t + 1.5, CLASS_NAMES[(i + seed) % 20]))
        labels.append(Segment(t + 1.5, t + 2.0, "Null"))
        t += 2.0
    return RawSession(participant, "S1", recordings, tuple(labels))


@pytest.fixture(scope="module")
def data_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("tiny-dataset")
    write_manifest(root, MANIFEST)
    for p, seed in (("P01", 0), ("P02", 5)):
        write_raw_session(root, MANIFEST, raw_session(p, seed))
    return root


@pytest.fixture(scope="module")
def dataset(data_root):
    return read_dataset(data_root)


def recognizer(fusion: str, streams=STREAMS) -> Recognizer:
    torch.manual_seed(0)
    channels = [4 if s.endswith("capa") else 3 for s in streams]
    std = Standardiser(
        {s: np.zeros(c, np.float32) for s, c in zip(streams, channels, strict=True)},
        {s: np.ones(c, np.float32) for s, c in zip(streams, channels, strict=True)},
    )
    return Recognizer.create(
        streams,
        channels,
        [50.0 if s.endswith("capa") else 100.0 for s in streams],
        list(CLASS_NAMES),
        ModelConfig(width=8, fusion=fusion),
        std,
        WINDOW,
    )


def direct(model: Recognizer, dataset, keys=None):
    """Gesture windows, true labels and classifier output, computed here independently."""
    inputs, labels = {s: [] for s in model.stream_ids}, []
    for session in dataset.sessions:
        if keys is not None and session.key not in keys:
            continue
        w = session_windows(session, dataset.manifest, model.stream_ids, model.window)
        keep = w.kinds == GESTURE
        for s in model.stream_ids:
            inputs[s].append(w.inputs[s][keep])
        labels.append(w.labels[keep])
    inputs = {s: np.concatenate(v) for s, v in inputs.items()}
    return np.concatenate(labels), model.classify(inputs)


def read_matrix(path):
    with path.open() as handle:
        rows = list(csv.reader(handle))
    return (
        rows[0],
        [r[0] for r in rows[1:]],
        np.array([[float(x) for x in r[1:]] for r in rows[1:]]),
    )


def test_llr_by_class_is_the_mean_llr_of_each_modality_for_the_true_class(dataset, tmp_path):
    model = recognizer("llr")
    summary = explain(model, dataset, tmp_path)
    labels, output = direct(model, dataset)
    llr, predicted = output.llr.numpy(), output.scores.numpy().argmax(axis=1)
    assert summary["windows"] == len(labels) and summary["sessions"] == ["P01/S1", "P02/S1"]

    header, rows, by_class = read_matrix(tmp_path / "llr_by_class.csv")
    assert header == ["class", *STREAMS] and rows == list(CLASS_NAMES)
    present = sorted(set(labels.tolist()))
    for c in range(20):
        if c in present:
            expected = llr[labels == c][:, :, c].mean(axis=0)
            assert np.allclose(by_class[c], expected, rtol=1e-4, atol=1e-5)
            assert summary["per_class"][CLASS_NAMES[c]]["accuracy"] == pytest.approx(
                float((predicted[labels == c] == c).mean())
            )
        else:
            assert np.isnan(by_class[c]).all()
            assert summary["per_class"][CLASS_NAMES[c]] == {"windows": 0, "accuracy": None}
    assert 12 <= len(present) < 20  # some classes have windows, some not

    _, _, by_predicted = read_matrix(tmp_path / "llr_by_predicted_class.csv")
    for p in set(predicted.tolist()):
        expected = llr[predicted == p][:, :, p].mean(axis=0)
        assert np.allclose(by_predicted[p], expected, rtol=1e-4, atol=1e-5)
    # Shares: each window's |shares| sum to 1, so the signed mean share lies in [-1, 1].
    chosen = llr[np.arange(len(labels)), :, predicted]
    share = (chosen / np.abs(chosen).sum(axis=1, keepdims=True)).mean(axis=0)
    assert np.allclose([summary["llr"]["share"][s] for s in STREAMS], share, atol=1e-6)
    _, share_rows, shares = read_matrix(tmp_path / "llr_share.csv")
    assert share_rows[-1] == "all" and np.allclose(shares[-1], share, atol=1e-5)
    assert summary["fusion"] == "llr" and "attention" not in summary


def test_attention_maps_are_means_whose_rows_sum_to_one(dataset, tmp_path):
    model = recognizer("attention")
    summary = explain(model, dataset, tmp_path, sessions=["P02/S1"])
    labels, output = direct(model, dataset, keys={"P02/S1"})
    attention = output.attention.numpy()
    assert summary["sessions"] == ["P02/S1"] and summary["windows"] == len(labels)

    header, rows, mean = read_matrix(tmp_path / "attention_mean.csv")
    assert header[1:] == STREAMS and rows == STREAMS
    assert np.allclose(mean, attention.mean(axis=0), atol=1e-5)
    assert np.allclose(mean.sum(axis=1), 1.0, atol=1e-4)
    by_class = json.loads((tmp_path / "attention_by_class.json").read_text())
    assert by_class["stream_ids"] == STREAMS
    for c, name in enumerate(CLASS_NAMES):
        entry = by_class["classes"][name]
        assert entry["windows"] == int((labels == c).sum())
        if entry["windows"]:
            maps = np.array(entry["attention"])
            assert np.allclose(maps, attention[labels == c].mean(axis=0), atol=1e-6)
            assert np.allclose(maps.sum(axis=1), 1.0, atol=1e-5)
        else:
            assert entry["attention"] is None
    assert summary["fusion"] == "attention" and "llr" not in summary
    assert not (tmp_path / "llr_by_class.csv").exists()


@pytest.mark.parametrize(
    "fusion, figures",
    [
        ("llr", ["llr_by_class.png", "llr_by_predicted_class.png", "llr_share.png"]),
        ("attention", ["attention_mean.png", "attention_received_by_class.png"]),
    ],
)
def test_every_file_is_written_and_the_figures_are_not_blank(dataset, tmp_path, fusion, figures):
    summary = explain(recognizer(fusion), dataset, tmp_path, sessions=["P01/S1"])
    for name in [*summary["files"], *figures]:
        assert (tmp_path / name).is_file(), name
    assert json.loads((tmp_path / "explain.json").read_text()) == summary
    for name in figures:
        image = Image.open(tmp_path / name).convert("RGB")
        rows = 8 if name == "attention_mean.png" else 20
        assert image.width >= 3 * 28 + 100 and image.height >= rows * 28 + 60
        colours = image.getcolors(maxcolors=1 << 20)
        assert len(colours) > 50  # text, cells, colour bar
        inked = sum(count for count, colour in colours if colour != (255, 255, 255))
        assert inked > 0.5 * rows * 3 * 28 * 28  # at least half the grid's area is coloured


def test_heatmaps_use_a_diverging_scale_grey_for_missing_and_grow_with_the_matrix(tmp_path):
    matrix = np.array([[-2.0, 0.0], [1.0, 2.0], [np.nan, 0.5]])
    path = heatmap_png(
        matrix, ["a", "b", "c"], ["x.acc", "y.gyro"], "t", tmp_path / "h.png", diverging=True
    )
    colours = np.array([c for _, c in Image.open(path).convert("RGB").getcolors(1 << 20)])
    cmap = matplotlib.colormaps[DIVERGING]
    # -2, 0 and 2 are the ends and the middle of the scale; NaN is grey.
    for expected in [*(np.round(255 * np.array(cmap(t)[:3])) for t in (0.0, 0.5, 1.0)), MISSING]:
        assert np.abs(colours - expected).max(axis=1).min() <= 1, expected
    assert path.with_suffix(".svg").is_file()
    small, large = (
        heatmap_png(
            np.zeros((n, 2)),
            [f"r{i}" for i in range(n)],
            ["x.acc", "y.gyro"],
            "t",
            tmp_path / f"{n}.png",
        )
        for n in (6, 16)
    )
    small, large = Image.open(small), Image.open(large)
    assert large.height - small.height >= 10 * 28 and small.width >= 2 * 28 + 60
    with pytest.raises(ValueError, match="does not match"):
        heatmap_png(matrix, ["a"], ["x"], "t", tmp_path / "bad.png")


def test_main_writes_next_to_the_checkpoint_by_default(data_root, tmp_path, capsys):
    checkpoint = recognizer("llr").save(tmp_path / "fold" / "checkpoint.pt")
    assert cli_main(["explain", str(checkpoint), str(data_root), "--sessions", "P02/S1"]) == 0
    out = tmp_path / "fold" / "explain"
    assert json.loads((out / "explain.json").read_text())["sessions"] == ["P02/S1"]
    assert (out / "llr_by_class.png").is_file()
    assert str(out) in capsys.readouterr().out


@pytest.mark.parametrize(
    "problem, message",
    [
        ("no checkpoint", "checkpoint not found"),
        ("unknown session", "unknown session(s) P09/S1"),
        ("missing stream", "lacks the checkpoint's stream(s) watch_left.quat"),
        ("no dataset", "nowhere: dataset folder not found"),
    ],
)
def test_main_reports_problems_clearly(data_root, tmp_path, capsys, problem, message):
    streams = [*STREAMS, "watch_left.quat"] if problem == "missing stream" else STREAMS
    checkpoint = recognizer("llr", streams).save(tmp_path / "checkpoint.pt")
    if problem == "no checkpoint":
        checkpoint = tmp_path / "nope.pt"
    data = tmp_path / "nowhere" if problem == "no dataset" else data_root
    sessions = ["--sessions", "P01/S1,P09/S1"] if problem == "unknown session" else []
    assert (
        cli_main(["explain", str(checkpoint), str(data), "--out", str(tmp_path / "x"), *sessions])
        == 2
    )
    err = capsys.readouterr().err
    assert err.startswith("simgesture explain: error: ") and message in err
    assert "Traceback" not in err and not (tmp_path / "x").exists()
