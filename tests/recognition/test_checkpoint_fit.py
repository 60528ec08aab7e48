"""A checkpoint or exported graph must fit what it is asked to decide: classes matched by name,
streams, rates and windows the mission's devices give, and a sidecar that is its graph's."""

import dataclasses
import json
import shutil

import numpy as np
import pytest

from simgesture.cli import main
from simgesture.missions.episode import Episode
from simgesture.missions.options import RunOptions
from simgesture.missions.recognizers import BUNDLED_CHECKPOINT, fit_problems, load_recognizer
from simgesture.missions.scenario import load_scenario
from simgesture.paths import asset_path
from simgesture.recognition.data.normalisation import Standardiser
from simgesture.recognition.data.windows import WindowSettings
from simgesture.recognition.deploy.export import export_onnx, sidecar_path
from simgesture.recognition.model.checkpoint import CheckpointError, Recognizer
from simgesture.recognition.model.config import ModelConfig
from simgesture.vocabulary import CLASS_NAMES
from tests.missions.test_scoring import SHORT
from tests.recognition.test_model import make_recognizer

BUNDLED = asset_path(*BUNDLED_CHECKPOINT)


def refused(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err, err
    return err


def test_a_checkpoint_of_other_classes_is_refused_by_run_and_study(tmp_path, capsys):
    four = make_recognizer(("Up", "Down", "Left", "Wave")).save(tmp_path / "four.pt")
    run = ["run", str(SHORT), "--recognizer", f"model:{four}", "--out", str(tmp_path / "r")]
    line = refused(capsys, run)
    assert "does not fit the missions: classes are not the vocabulary's 20 gestures" in line
    assert "unknown Wave" in line and "lacking Brake" in line
    study = [
        "study",
        "--scenarios",
        str(SHORT),
        "--conditions",
        f"model:{four}",
        "--operators",
        "1",
    ]
    line = refused(capsys, [*study, "--out", str(tmp_path / "s")])
    assert "does not fit the missions" in line
    assert not (tmp_path / "s" / "results.csv").exists()  # refused before the first run


def recognizer_of(streams: dict[str, tuple[int, float]]) -> Recognizer:
    """An untrained recogniser of the vocabulary over ``streams`` (id -> channels, rate)."""
    std = Standardiser(
        {s: np.zeros(c, np.float32) for s, (c, _) in streams.items()},
        {s: np.ones(c, np.float32) for s, (c, _) in streams.items()},
    )
    return Recognizer.create(
        list(streams),
        [c for c, _ in streams.values()],
        [r for _, r in streams.values()],
        list(CLASS_NAMES),
        ModelConfig(width=8),
        std,
        WindowSettings(),
    )


@pytest.mark.parametrize(
    ("streams", "problem"),
    [
        ({"watch_left.acc": (3, 100.0), "watch_left.mag": (3, 100.0)}, "watch_left.mag is not"),
        ({"watch_left.acc": (3, 50.0)}, "watch_left.acc at 50 Hz, the mission's at 100 Hz"),
        ({"watch_left.quat": (3, 100.0)}, "watch_left.quat has 3 channels, the mission's 4"),
    ],
    ids=["unknown stream", "other rate", "other width"],
)
def test_a_checkpoint_of_other_streams_is_refused(tmp_path, streams, problem):
    path = recognizer_of(streams).save(tmp_path / "streams.pt")
    with pytest.raises(CheckpointError, match="does not fit the missions") as refusal:
        load_recognizer(path)
    assert problem in str(refusal.value)
    assert not fit_problems(recognizer_of({"watch_left.acc": (3, 100.0)}))


def reordered() -> Recognizer:
    """The bundled checkpoint with its 20 gesture outputs in the reverse order, weights
    permuted to match: the same model, its classes listed otherwise."""
    recognizer = Recognizer.load(BUNDLED)
    order = list(range(20))[::-1]
    state = recognizer.model.state_dict()
    for name in ("head_weight", "head_bias"):
        state[name][..., :20] = state[name][..., order].clone()
    recognizer.model.load_state_dict(state)
    recognizer.classes = [recognizer.classes[i] for i in order]
    return recognizer


def decisions(recognizer_text: str) -> list[tuple[float, str]]:
    scenario = dataclasses.replace(load_scenario(SHORT), time_limit_s=30.0)
    episode = Episode(scenario, RunOptions(recognizer=recognizer_text, record=False))
    episode.run()
    episode.env.close()
    return [(d.time, d.gesture.label) for d in episode.decisions if d.gesture is not None]


def test_classes_in_another_order_map_by_name_and_decide_the_same(tmp_path):
    path = reordered().save(tmp_path / "reversed.pt")
    assert Recognizer.load(path).classes == list(CLASS_NAMES[::-1])
    ours = decisions(f"model:{path}")
    assert ours == decisions("model") and len(ours) >= 4


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    folder = tmp_path_factory.mktemp("exported")
    export_onnx(Recognizer.load(BUNDLED), folder / "m.onnx")
    return folder / "m.onnx"


def edited_copy(exported, tmp_path, edit):
    graph = tmp_path / "m.onnx"
    shutil.copy(exported, graph)
    document = json.loads(sidecar_path(exported).read_text())
    edit(document)
    sidecar_path(graph).write_text(json.dumps(document))
    return graph


def swap_two_classes(document):
    document["classes"][0], document["classes"][1] = document["classes"][1], document["classes"][0]


def double_every_rate(document):
    for stream in document["streams"]:
        stream["rate_hz"] *= 2


def another_graph(document):
    document["graph_sha256"] = "0" * 64


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (swap_two_classes, "its classes differ from what the graph m.onnx was exported with"),
        (double_every_rate, "its streams differ from what the graph"),
        (another_graph, "written for another graph than m.onnx"),
    ],
)
def test_an_edited_sidecar_is_refused(exported, tmp_path, capsys, edit, message):
    graph = edited_copy(exported, tmp_path, edit)
    run = ["run", str(SHORT), "--recognizer", f"model:{graph}", "--out", str(tmp_path / "r")]
    assert message in refused(capsys, run)


def test_the_unedited_export_loads(exported):
    assert load_recognizer(exported).classes == list(CLASS_NAMES)
