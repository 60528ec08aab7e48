"""A mission's model runs on onnxruntime by default, from a graph made once per checkpoint and
cached; its decisions and scores are torch's."""

import dataclasses
import json

import numpy as np
import pytest
import torch

from simgesture.missions.episode import Episode
from simgesture.missions.options import RunOptions
from simgesture.missions.recognizers import BUNDLED_MODEL, load_recognizer
from simgesture.missions.scenario import load_scenario
from simgesture.paths import scenario_path
from simgesture.recognition.deploy import export, inference
from simgesture.recognition.deploy.runtime import OnnxRecognizer
from simgesture.recognition.model.checkpoint import CheckpointError, Recognizer


def fly(name: str, seed: int, engine: str, time_limit_s: float | None = None):
    scenario = load_scenario(scenario_path(f"{name}.toml"))
    if time_limit_s is not None:
        scenario = dataclasses.replace(scenario, time_limit_s=time_limit_s)
    episode = Episode(scenario, RunOptions(seed=seed, inference=engine, record=False))
    try:
        score = episode.run()
    finally:
        episode.env.close()
    terms = {k: v for k, v in score.to_dict().items() if k != "wall_time_s"}
    return episode, json.dumps(terms, sort_keys=True)  # so that NaN equals NaN


@pytest.mark.parametrize(
    ("scenario", "seed", "time_limit_s"),
    [("quadrotor_waypoints", 5, None), ("rover_slalom", 7, 60.0)],
)
def test_onnxruntime_decides_and_scores_as_torch_does(scenario, seed, time_limit_s):
    with torch.inference_mode():
        default, default_terms = fly(scenario, seed, "onnxruntime", time_limit_s)
        reference, reference_terms = fly(scenario, seed, "torch", time_limit_s)
    assert isinstance(default.recognizer.backend.recognizer, OnnxRecognizer)
    assert isinstance(reference.recognizer.backend.recognizer, Recognizer)
    assert len(reference.decisions) > 5  # the mission decided something to compare
    assert [what(d) for d in default.decisions] == [what(d) for d in reference.decisions]
    for a, b in zip(default.decisions, reference.decisions, strict=True):
        if b.verdict is not None:  # the same numbers, to float32 rounding
            assert np.allclose(a.verdict.scores, b.verdict.scores, atol=1e-4)
    assert default_terms == reference_terms


def what(decision) -> tuple:
    """A decision, its numbers aside: when, which gesture, why, whether a repeat."""
    return decision.time, decision.gesture, decision.reason, decision.repeat


@pytest.fixture()
def checkpoint(tmp_path, monkeypatch):
    """A copy of the bundled checkpoint, and a cache of this test's own."""
    monkeypatch.setenv("SIMGESTURE_CACHE", str(tmp_path / "cache"))
    copy = tmp_path / "model.pt"
    copy.write_bytes(BUNDLED_MODEL.file.read_bytes())
    return copy


def cached_graphs() -> list:
    return sorted(inference.cache_root().glob("onnx/*/model.onnx"))


def test_the_graph_is_made_once_and_read_from_the_cache_after(checkpoint, monkeypatch):
    made = []
    real_export = export.export_onnx
    monkeypatch.setattr(
        export, "export_onnx", lambda *a, **k: made.append(1) or real_export(*a, **k)
    )
    first = inference.load_for_inference(checkpoint)
    second = inference.load_for_inference(checkpoint)
    assert isinstance(first, OnnxRecognizer) and isinstance(second, OnnxRecognizer)
    assert len(made) == 1 and len(cached_graphs()) == 1
    assert first.classes == Recognizer.load(checkpoint).classes
    assert first.info == Recognizer.load(checkpoint).info  # the operating points come along


def test_another_checkpoint_gets_its_own_graph(checkpoint, tmp_path):
    inference.load_for_inference(checkpoint)
    other = Recognizer.load(checkpoint)
    with torch.no_grad():
        next(other.model.parameters()).add_(0.01)
    inference.load_for_inference(other.save(tmp_path / "other.pt"))
    assert len(cached_graphs()) == 2


def test_a_damaged_cached_graph_is_made_again(checkpoint):
    inference.load_for_inference(checkpoint)
    (graph,) = cached_graphs()
    whole = graph.read_bytes()
    graph.write_bytes(whole[: len(whole) // 3])  # a copy cut short by a full disk
    recognizer = inference.load_for_inference(checkpoint)
    assert isinstance(recognizer, OnnxRecognizer)
    assert graph.stat().st_size == len(whole)


def test_a_graph_that_computes_otherwise_is_refused(checkpoint, monkeypatch):
    monkeypatch.setattr(export, "parity", lambda *a, **k: {"scores": 0.5})
    with pytest.raises(
        CheckpointError, match=r"model\.pt: its ONNX graph differs.*--inference torch"
    ):
        inference.load_for_inference(checkpoint)
    assert cached_graphs() == []  # nothing wrong is kept


def test_torch_stays_selectable_and_an_exported_graph_needs_onnxruntime(checkpoint, tmp_path):
    assert isinstance(inference.load_for_inference(checkpoint, "torch"), Recognizer)
    with pytest.raises(ValueError, match="unknown inference engine 'tf'"):
        inference.load_for_inference(checkpoint, "tf")
    graph = tmp_path / "model.onnx"
    export.export_onnx(Recognizer.load(checkpoint), graph)
    with pytest.raises(CheckpointError, match=r"model\.onnx: an exported graph runs through"):
        inference.load_for_inference(graph, "torch")
    with pytest.raises(ValueError, match="inference: expected one of"):
        RunOptions(inference="tf")


def test_the_cache_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.delenv("SIMGESTURE_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert inference.cache_root() == tmp_path / "simgesture"
    monkeypatch.setenv("SIMGESTURE_CACHE", str(tmp_path / "mine"))
    assert inference.cache_root() == tmp_path / "mine"


def test_a_mission_loads_its_model_once_per_engine():
    load_recognizer.cache_clear()
    default = load_recognizer(BUNDLED_MODEL.file)
    assert isinstance(default, OnnxRecognizer) and load_recognizer(BUNDLED_MODEL.file) is default
    in_torch = load_recognizer(BUNDLED_MODEL.file, "torch")
    assert (
        isinstance(in_torch, Recognizer)
        and load_recognizer(BUNDLED_MODEL.file, "torch") is in_torch
    )


def test_a_check_cut_short_leaves_nothing_that_would_be_trusted(checkpoint, monkeypatch):
    checks = []
    real_parity = export.parity

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(export, "parity", interrupted)
    with pytest.raises(KeyboardInterrupt):
        inference.load_for_inference(checkpoint)
    assert cached_graphs() == [] and not list(inference.cache_root().glob("onnx/.*partial"))
    monkeypatch.setattr(export, "parity", lambda *a, **k: checks.append(1) or real_parity(*a, **k))
    assert isinstance(inference.load_for_inference(checkpoint), OnnxRecognizer)
    assert checks == [1]  # made and checked again, not taken as it was left
