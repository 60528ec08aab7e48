"""``simgesture train`` refuses what it cannot train on with one clear line, writing nothing."""

import csv
import json

import numpy as np
import pytest

from simgesture.cli import main
from simgesture.recognition.model.checkpoint import Recognizer
from simgesture.streams.types import DeviceRecording, DeviceSpec, Manifest, RawSession, Segment
from simgesture.streams.writer import write_manifest, write_raw_session

MANIFEST = Manifest(
    name="small",
    classes=("Up", "Down"),
    null_label="Null",
    devices=(DeviceSpec("watch_left", "left", 50.0, {"acc": ("ax", "ay", "az")}),),
)


def session(participant: str, seed: int) -> RawSession:
    """6 s of noise: Up, Null, Down, Null."""
    rng = np.random.default_rng(seed)
    time = np.arange(300) / 50.0
    recording = DeviceRecording(
        "watch_left", time, {c: rng.normal(size=len(time)) for c in ("ax", "ay", "az")}
    )
    labels = (
        Segment(0.0, 1.5, "Up"),
        Segment(1.5, 3.0, "Null"),
        Segment(3.0, 4.5, "Down"),
        Segment(4.5, 5.9, "Null"),
    )
    return RawSession(participant, "S1", {"watch_left": recording}, labels)


@pytest.fixture(scope="module")
def data_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("small-dataset")
    write_manifest(root, MANIFEST)
    for seed, participant in enumerate(("P01", "P02", "P03")):
        write_raw_session(root, MANIFEST, session(participant, seed))
    return root


def refused(capsys, argv: list[str]) -> str:
    """The one error line of a command that must exit 2."""
    assert main(argv) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines and "Traceback" not in "\n".join(lines)
    return lines[-1]


def test_an_unknown_fold_is_an_error_that_lists_the_folds(data_root, tmp_path, capsys):
    out = tmp_path / "out"
    line = refused(capsys, ["train", str(data_root), "--folds", "0", "--out", str(out)])
    assert line.startswith("simgesture train: error: --folds: no fold '0'")
    assert line.endswith("the folds are P01, P02, P03")
    line = refused(capsys, ["train", str(data_root), "--folds", "P02,P9", "--out", str(out)])
    assert "no fold 'P9'" in line and "'P02'" not in line
    assert not out.exists()


def test_a_folder_without_a_manifest_is_named(tmp_path, capsys):
    folder = tmp_path / "recordings"
    (folder / "P01" / "S1").mkdir(parents=True)
    out = tmp_path / "out"
    line = refused(capsys, ["train", str(folder), "--out", str(out)])
    assert line.startswith(f"simgesture train: error: {folder}: not a dataset folder")
    assert "no dataset.toml" in line and "<participant>/<session>/" in line
    line = refused(capsys, ["train", str(tmp_path / "nowhere"), "--out", str(out)])
    assert line == f"simgesture train: error: {tmp_path / 'nowhere'}: dataset folder not found"
    assert not out.exists()


def test_a_trained_checkpoint_records_its_provenance_and_info_prints_it(
    data_root, tmp_path, capsys
):
    out = tmp_path / "run"
    argv = ["train", str(data_root), "--test", "P03", "--epochs", "1", "--window", "1.0"]
    argv += ["--step", "0.5", "--seed", "4", "--out", str(out)]
    assert main(argv) == 0
    checkpoint = out / "folds" / "test_P03" / "checkpoint.pt"
    capsys.readouterr()
    assert main(["info", str(checkpoint)]) == 0
    card = capsys.readouterr().out
    assert "participants: train P02 (1); validation P01 (1); test P03 (1)" in card
    assert f"data: {data_root} (small)" in card
    assert f"training command: simgesture {' '.join(argv)}" in card
    assert "training seed: 4" in card
    from simgesture.provenance import code_version

    commit = code_version()["commit"]
    assert commit is None or f"at {commit[:10]}" in card  # None: installed from a wheel


def test_device_dropout_is_kept_in_the_checkpoint_and_refused_where_it_cannot_apply(
    data_root, tmp_path, capsys
):
    out = tmp_path / "run"
    argv = ["train", str(data_root), "--test", "P03", "--epochs", "1", "--window", "1.0"]
    argv += ["--step", "0.5", "--floor", "off", "--device-dropout", "0.3", "--out", str(out)]
    assert main(argv) == 0
    checkpoint = out / "folds" / "test_P03" / "checkpoint.pt"
    assert Recognizer.load(checkpoint).config.device_dropout == 0.3
    capsys.readouterr()
    assert main(["info", str(checkpoint)]) == 0
    assert "each device 0.3 of windows" in capsys.readouterr().out
    elsewhere = tmp_path / "refused"
    line = refused(capsys, [*argv[:-4], "--device-dropout", "1.0", "--out", str(elsewhere)])
    assert line.endswith("--device-dropout: device_dropout must be in [0, 1)")
    line = refused(capsys, [*argv[:-1], str(elsewhere), "--config", "baseline"])
    assert "--device-dropout: the baseline has no training mask" in line
    assert not elsewhere.exists()


def test_synth_records_how_it_made_the_data(tmp_path):
    from simgesture.streams.recorded import read_manifest

    assert main(["synth", "--out", str(tmp_path), "--participants", "1", "--sessions", "1"]) == 0
    provenance = dict(read_manifest(tmp_path).provenance)
    assert provenance["command"] == (
        f"simgesture synth --out {tmp_path} --participants 1 --sessions 1"
    )
    assert provenance["synthesis"] == "1 participants x 1 sessions, seed 0"
    assert provenance["code"].startswith("0.1.0")


def test_info_of_the_bundled_checkpoint_prints_its_provenance(capsys):
    from simgesture.paths import asset_path

    assert main(["info", str(asset_path("recognizer", "compact_llr.pt"))]) == 0
    card = capsys.readouterr().out
    assert "classes (20 + Null)" in card and "operating points" in card
    assert "participants: train P05-P44 (40); validation P01-P04 (4); test P45-P48 (4)" in card
    assert "command: simgesture synth --out data/synth-48x2 --participants 48" in card
    assert "training command: simgesture train data/synth-48x2 --test P45,P46,P47,P48" in card
    assert "code: 0.1.0 at b6423dcb85" in card and "provenance recorded afterwards" in card


def test_info_of_a_checkpoint_without_provenance_says_so(tmp_path, capsys):
    from tests.recognition.test_model import make_recognizer

    path = make_recognizer().save(tmp_path / "old.pt")
    assert main(["info", str(path)]) == 0
    assert "provenance: not recorded" in capsys.readouterr().out


def test_a_train_whose_write_fails_half_way_keeps_the_earlier_checkpoint(
    data_root, tmp_path, capsys, monkeypatch
):
    import errno

    import torch

    from simgesture.recognition.model.checkpoint import Recognizer

    out = tmp_path / "run"
    argv = ["train", str(data_root), "--test", "P03", "--epochs", "1", "--window", "1.0"]
    argv += ["--step", "0.5", "--out", str(out)]
    assert main(argv) == 0
    checkpoint = out / "folds" / "test_P03" / "checkpoint.pt"
    before = checkpoint.read_bytes()
    real_save = torch.save

    def full_disk(document, target):
        real_save(document, target)
        with open(target, "r+b") as handle:
            handle.truncate(len(before) // 2)
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(torch, "save", full_disk)
    line = refused(capsys, argv)  # the same run again, on a full disk
    assert "the disk is full" in line and "checkpoint.pt" in line
    assert checkpoint.read_bytes() == before
    Recognizer.load(checkpoint)
    assert not list(out.rglob("*.partial*")) and not list(out.glob(".replaced-*"))


def test_on_small_data_train_keeps_whichever_of_deep_and_baseline_decides_validation_better(
    data_root, tmp_path
):
    argv = ["train", str(data_root), "--test", "P03", "--epochs", "1", "--window", "1.0"]
    argv += ["--step", "0.5"]
    assert main([*argv, "--out", str(tmp_path / "auto")]) == 0  # 1 training person: small
    fold = tmp_path / "auto" / "folds" / "test_P03"
    metrics = json.loads((fold / "metrics.json").read_text())
    figures, kept = metrics["validation_evidence_accuracy"], metrics["chosen"]
    assert set(figures) == {"deep", "baseline"}
    assert figures[kept] == max(figures.values())
    assert kept != "deep" or figures["deep"] > figures["baseline"]  # a tie keeps the floor
    assert Recognizer.load(fold / "checkpoint.pt").kind == kept
    tested = metrics["floor"]  # both, on the test trials
    assert set(tested) == {"deep", "baseline"}
    assert tested[kept]["macro_f1"] == pytest.approx(metrics["macro_f1"])
    assert main([*argv, "--floor", "off", "--out", str(tmp_path / "off")]) == 0
    off = json.loads((tmp_path / "off" / "folds" / "test_P03" / "metrics.json").read_text())
    assert "chosen" not in off
    assert Recognizer.load(tmp_path / "off" / "folds" / "test_P03" / "checkpoint.pt").kind == "deep"


def test_train_writes_each_fold_s_history_learning_curve_and_confusion_heatmap(
    data_root, tmp_path, capsys
):
    from PIL import Image

    out = tmp_path / "run"
    argv = ["train", str(data_root), "--test", "P03", "--epochs", "2", "--window", "1.0"]
    argv += ["--step", "0.5", "--floor", "off", "--out", str(out)]
    assert main(argv) == 0
    fold = out / "folds" / "test_P03"
    metrics = json.loads((fold / "metrics.json").read_text())
    with (fold / "history.csv").open() as handle:
        history = list(csv.DictReader(handle))
    assert [int(r["epoch"]) for r in history] == list(range(1, metrics["epochs_run"] + 1))
    assert max(float(r["validation_f1"]) for r in history) == pytest.approx(
        float(history[-1]["best_f1"]), abs=1e-4
    )
    for name in ("learning_curve", "confusion"):
        with Image.open(fold / f"{name}.png") as image:
            assert image.width > 300 and image.height > 200
        assert (fold / f"{name}.svg").read_text().lstrip().startswith("<?xml")
    # off a terminal, progress is plain lines: no carriage return reaches a log
    assert "\r" not in capsys.readouterr().err
