"""``simgesture export`` and the ONNX runtime: the graph computes what the checkpoint computes,
for every subset of present streams, and a mission decides the same with either."""

import json

import numpy as np
import pytest
import torch

from simgesture.cli import main as cli_main
from simgesture.missions.episode import Episode
from simgesture.missions.options import RunOptions
from simgesture.missions.recognizers import BUNDLED_CHECKPOINT
from simgesture.missions.scenario import load_scenario
from simgesture.paths import asset_path, scenario_path
from simgesture.recognition.data.normalisation import Standardiser
from simgesture.recognition.data.windows import WindowSettings
from simgesture.recognition.deploy.export import export_onnx, parity, sidecar_path
from simgesture.recognition.deploy.runtime import OnnxRecognizer
from simgesture.recognition.model.checkpoint import CheckpointError, Recognizer
from simgesture.recognition.model.config import BaselineConfig, ModelConfig
from tests.recognition.test_model import MIXED

PARITY = 1e-4  # the bound on the fused scores, max absolute difference
BUNDLED = asset_path(*BUNDLED_CHECKPOINT)


def raw_windows(recognizer, count: int, seed: int = 0) -> dict[str, np.ndarray]:
    """Windows on the sensors' own scale (not standardised), so normalisation is exercised."""
    rng = np.random.default_rng(seed)
    return {
        s.stream_id: (rng.normal(size=(count, s.length, s.channels)) * 3 + 2).astype(np.float32)
        for s in recognizer.shapes
    }


def assert_parity(recognizer: Recognizer, tmp_path, outputs: set[str]) -> None:
    export_onnx(recognizer, tmp_path / "m.onnx")
    differences = parity(recognizer, tmp_path / "m.onnx")
    assert set(differences) == outputs
    for name, difference in differences.items():
        assert difference <= PARITY, (name, difference)


def small_recognizer(config) -> Recognizer:
    ids = [s.stream_id for s in MIXED]
    rng = np.random.default_rng(1)
    std = Standardiser(
        {s.stream_id: rng.normal(size=s.channels).astype(np.float32) for s in MIXED},
        {s.stream_id: rng.uniform(0.5, 2.0, s.channels).astype(np.float32) for s in MIXED},
    )
    torch.manual_seed(0)
    return Recognizer.create(
        ids,
        [s.channels for s in MIXED],
        [100.0 if s.length == 300 else 50.0 for s in MIXED],
        [f"c{i}" for i in range(20)],
        config,
        std,
        WindowSettings(),
    )


def test_the_bundled_checkpoint_exports_with_parity_for_every_mask(tmp_path):
    recognizer = Recognizer.load(BUNDLED)
    outputs = {"scores", "llr"} | ({"null"} if recognizer.has_null else set())
    assert_parity(recognizer, tmp_path, outputs)


def test_attention_fusion_exports_its_weights(tmp_path):
    recognizer = small_recognizer(ModelConfig(width=16, fusion="attention", null_class=True))
    assert_parity(recognizer, tmp_path, {"scores", "null", "attention"})


def test_the_linear_baseline_exports_too(tmp_path):
    recognizer = small_recognizer(BaselineConfig())
    model = recognizer.model
    with torch.no_grad():  # a non-trivial classifier: zeros would make every score equal
        # scores of a trained model's size (a few units): unit weights over hundreds of
        # features give scores near 100, where float32 rounding alone exceeds the bound
        model.weight.normal_(std=model.weight.shape[1] ** -0.5)
        model.bias.normal_()
        model.feature_scale.uniform_(0.5, 2.0)
    assert_parity(recognizer, tmp_path, {"scores"})


def test_the_sidecar_carries_what_the_graph_needs_to_be_read(tmp_path):
    recognizer = Recognizer.load(BUNDLED)
    sidecar = export_onnx(recognizer, tmp_path / "m.onnx", source=BUNDLED.name)
    assert sidecar == sidecar_path(tmp_path / "m.onnx") == tmp_path / "m.onnx.json"
    document = json.loads(sidecar.read_text())
    assert document["classes"] == recognizer.classes
    assert [s["id"] for s in document["streams"]] == recognizer.stream_ids
    assert [s["rate_hz"] for s in document["streams"]] == recognizer.rates_hz
    assert document["window"]["length_s"] == recognizer.window.length_s
    assert document["source_checkpoint"] == BUNDLED.name
    deployed = OnnxRecognizer.load(tmp_path / "m.onnx")
    # the calibrated operating points travel with the graph
    assert deployed.info == json.loads(json.dumps(recognizer.info))
    assert any(key.startswith("operating_points") for key in deployed.info)
    assert deployed.shapes == recognizer.shapes and deployed.has_null == recognizer.has_null


def test_classify_matches_the_checkpoint_with_a_stream_left_out(tmp_path):
    recognizer = Recognizer.load(BUNDLED)
    export_onnx(recognizer, tmp_path / "m.onnx")
    deployed = OnnxRecognizer.load(tmp_path / "m.onnx")
    windows = raw_windows(recognizer, 5, seed=3)
    del windows["glove_left.capa"]
    got, want = deployed.classify(windows, batch_size=2), recognizer.classify(windows)
    assert torch.allclose(got.scores, want.scores, atol=PARITY)
    assert torch.allclose(
        got.llr[:, recognizer.stream_ids.index("glove_left.capa")],
        torch.zeros(5, len(recognizer.classes)),
    )


def test_a_mission_decides_the_same_with_the_onnx_model(tmp_path):
    export_onnx(Recognizer.load(BUNDLED), tmp_path / "m.onnx")
    scenario = load_scenario(scenario_path("quadrotor_waypoints.toml"))
    runs = {}
    for name, recognizer in (
        ("checkpoint", f"model:{BUNDLED}"),
        ("onnx", f"model:{tmp_path / 'm.onnx'}"),
    ):
        episode = Episode(scenario, RunOptions(recognizer=recognizer, record=False))
        scores = episode.run().to_dict()
        runs[name] = (scores, [(d.time, d.gesture, d.reason) for d in episode.decisions])
    (checkpoint_scores, checkpoint_decisions), (onnx_scores, onnx_decisions) = runs.values()
    assert any(gesture is not None for _, gesture, _ in checkpoint_decisions)
    assert onnx_decisions == checkpoint_decisions
    for key in checkpoint_scores:
        if key not in ("wall_time_s", "recognizer") and "timing" not in key:
            assert onnx_scores[key] == checkpoint_scores[key], key


def test_missing_or_foreign_files_are_clear_errors(tmp_path):
    with pytest.raises(CheckpointError, match="ONNX model not found"):
        OnnxRecognizer.load(tmp_path / "absent.onnx")
    (tmp_path / "m.onnx").write_bytes(b"not a graph")
    with pytest.raises(CheckpointError, match=r"sidecar m\.onnx\.json is missing"):
        OnnxRecognizer.load(tmp_path / "m.onnx")
    sidecar_path(tmp_path / "m.onnx").write_text('{"format": "something-else"}')
    with pytest.raises(CheckpointError, match="not a simgesture-onnx/1 sidecar"):
        OnnxRecognizer.load(tmp_path / "m.onnx")
    sidecar_path(tmp_path / "m.onnx").write_text('{"format": "simgesture-onnx/1"}')
    with pytest.raises(CheckpointError, match="not a readable ONNX model"):
        OnnxRecognizer.load(tmp_path / "m.onnx")


def test_the_export_command(tmp_path, capsys):
    out = tmp_path / "model.onnx"
    assert cli_main(["export", str(BUNDLED), "--out", str(out)]) == 0
    assert out.is_file() and sidecar_path(out).is_file()
    assert "wrote" in capsys.readouterr().out
    assert cli_main(["export", str(tmp_path / "none.pt"), "--out", str(out)]) == 2
    assert "checkpoint not found" in capsys.readouterr().err
    assert cli_main(["export", str(BUNDLED), "--out", str(tmp_path / "model.bin")]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("simgesture export: error: --out:") and "should end in .onnx" in line
