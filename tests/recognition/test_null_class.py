"""A recogniser with a Null class: its outputs, training on Null windows, and both decision
rules reading its Null score."""

import json

import numpy as np
import pytest
import torch

from simgesture.recognition.data.windows import GESTURE, NULL, session_windows
from simgesture.recognition.decisions.evidence import EvidenceRule, evidence_decisions
from simgesture.recognition.decisions.online import _verdict
from simgesture.recognition.decisions.operating_points import loop_settings
from simgesture.recognition.decisions.rules import (
    NULL_ON_TOP,
    SMALL_MARGIN,
    AgreementRule,
    DecisionSettings,
    screen,
)
from simgesture.recognition.model.checkpoint import Recognizer
from simgesture.recognition.model.config import ModelConfig, named_config
from simgesture.recognition.model.network import GestureRecognizer
from simgesture.recognition.training.experiment import run_experiment
from simgesture.recognition.training.fit import TrainSettings, epoch_order
from simgesture.recognition.training.spec import ExperimentSpec
from simgesture.streams.recorded import read_dataset
from simgesture.streams.synth import synthesize_dataset
from tests.recognition.test_model import MIXED, STREAMS, inputs, make_recognizer

N = 20
A, B = 3, 7


def scores(lead_class: int, lead: float) -> np.ndarray:
    row = np.zeros(N)
    row[lead_class] = lead
    return row


def test_the_null_output_comes_apart_from_the_gesture_scores():
    torch.manual_seed(0)
    model = GestureRecognizer(MIXED, N, ModelConfig(width=16, null_class=True)).eval()
    out = model(inputs())
    assert out.scores.shape == (3, N) and out.null.shape == (3,)
    assert out.with_null().shape == (3, N + 1)
    assert out.llr.shape == (3, len(MIXED), N)
    # each gesture's fused score is still the sum of its per-modality LLRs (against the
    # other gestures and Null)
    assert torch.allclose(out.scores, out.llr.sum(dim=1), atol=1e-5)
    plain = GestureRecognizer(MIXED, N, ModelConfig(width=16, null_class=False)).eval()
    assert plain(inputs()).null is None


def test_compact_has_a_null_class_and_the_studys_config_does_not():
    assert named_config("compact").null_class and not named_config("paper").null_class
    assert not named_config("compact", null_class=False).null_class
    with pytest.raises(ValueError, match="baseline has no Null class"):
        named_config("baseline", null_class=True)
    sizes = [
        GestureRecognizer(STREAMS, N, ModelConfig(width=32, null_class=flag)).parameter_count()
        for flag in (False, True)
    ]
    assert 0 < sizes[1] - sizes[0] <= len(STREAMS) * 33  # one more output per modality head


def test_a_null_class_checkpoint_round_trips_and_an_older_one_has_none(tmp_path):
    torch.manual_seed(0)
    recognizer = make_recognizer()
    assert not recognizer.has_null
    assert (
        recognizer.classify(
            {s.stream_id: x.numpy() for s, x in zip(MIXED, inputs(), strict=True)}
        ).null
        is None
    )
    with_null = Recognizer.create(
        recognizer.stream_ids,
        [s.channels for s in MIXED],
        recognizer.rates_hz,
        recognizer.classes,
        ModelConfig(width=16, null_class=True),
        recognizer.standardiser,
        recognizer.window,
    )
    windows = {s.stream_id: x.numpy() for s, x in zip(MIXED, inputs(), strict=True)}
    before = with_null.classify(windows)
    loaded = Recognizer.load(with_null.save(tmp_path / "null.pt"))
    assert loaded.has_null
    after = loaded.classify(windows)
    assert torch.allclose(after.null, before.null) and torch.allclose(after.scores, before.scores)


def test_a_window_null_tops_is_rejected_and_null_counts_as_runner_up():
    settings = DecisionSettings(min_margin=2.0, min_probability=0.0)
    rows = np.stack([scores(A, 6.0)] * 3)
    null = np.array([7.0, 5.0, -10.0])
    codes = screen(rows, settings, null)
    # Null on top; Null only 1 behind A (margin 1 < 2); Null far behind (A leads the others)
    assert codes.tolist() == [NULL_ON_TOP, SMALL_MARGIN, A]
    assert screen(rows, settings).tolist() == [A, A, A]  # without a Null score: A's 6 of lead


def test_the_agreement_rule_never_accepts_what_the_model_calls_null():
    rule = AgreementRule(DecisionSettings(refractory_s=0.0))
    decided = [rule.decide(_verdict(t, scores(A, 9.0), null=12.0), t) for t in np.arange(8) * 0.25]
    assert all(d.gesture is None for d in decided)
    assert decided[-1].reason == "rejected: the recogniser scores Null highest"
    verdict = _verdict(0.0, scores(A, 9.0), null=12.0)
    assert verdict.probabilities.shape == (N + 1,)
    assert np.isclose(verdict.probabilities.sum(), 1.0)
    assert verdict.probabilities[-1] > verdict.probabilities[A]


def test_the_evidence_rule_weighs_the_models_null_as_one_more_hypothesis():
    settings = DecisionSettings(
        rule="evidence", min_margin=6.0, half_life_s=100.0, refractory_s=0.0
    )
    rest = [(scores(A, 3.0), 5.0)] * 30  # A leads the gestures, but Null leads A
    gesture = rest[:4] + [(scores(A, 3.0), 0.0)] * 6  # then Null falls to the others' level
    for rows, expected in ((rest, []), (gesture, [(8, A)])):
        rule = EvidenceRule(settings)
        online = []
        for hop, (row, null) in enumerate(rows):
            decision = rule.decide(_verdict(hop * 0.25, row, null=null), hop * 0.25)
            if decision.gesture is not None:
                online.append((hop, int(decision.gesture)))
        # 4 windows put Null 8 ahead of A; then each window adds 3 to A's lead over Null,
        # which reaches A's margin of 6 on the fifth (-8 + 15 = 7), at hop 8
        assert online == expected
        times, classes = evidence_decisions(
            np.arange(len(rows)) * 0.25,
            np.stack([r for r, _ in rows]),
            settings,
            null=np.array([n for _, n in rows]),
        )
        assert (
            list(zip((times / 0.25).round().astype(int).tolist(), classes.tolist(), strict=True))
            == expected
        )


def test_each_epoch_draws_its_null_windows_afresh_within_the_ratio():
    labels = np.array([0, 1, 2, 3] * 5 + [N] * 40)
    generator = torch.Generator().manual_seed(0)
    first = epoch_order(labels, N, 0.5, generator).numpy()
    second = epoch_order(labels, N, 0.5, generator).numpy()
    for order in (first, second):
        assert len(order) == 30 and len(set(order.tolist())) == 30
        assert set(np.flatnonzero(labels != N)) <= set(order.tolist())  # every gesture
        assert (labels[order] == N).sum() == 10
    assert set(first[labels[first] == N]) != set(second[labels[second] == N])
    assert len(epoch_order(labels, N, 0.0, generator)) == 20
    assert len(epoch_order(labels, N, 10.0, generator)) == 60  # all Null, no more


@pytest.fixture(scope="module")
def trained_with_null(tmp_path_factory):
    root = tmp_path_factory.mktemp("null")
    synthesize_dataset(root / "data", participants=1, sessions=3, seed=11, progress=None)
    dataset = read_dataset(root / "data")
    spec = ExperimentSpec(
        split="loso",
        folds=["P01_S1"],
        config=ModelConfig(width=24, null_class=True),
        config_name="test",
        train=TrainSettings(learning_rate=3e-3, max_epochs=12, patience=12, batch_size=32),
    )
    run_experiment(dataset, spec, root / "run")
    return root / "run", dataset


def test_a_model_trained_with_null_puts_rest_on_null_and_gestures_on_gestures(trained_with_null):
    out, dataset = trained_with_null
    recognizer = Recognizer.load(out / "folds" / "P01_S1" / "checkpoint.pt")
    assert recognizer.has_null
    test = next(s for s in dataset.sessions if s.session == "S1")  # never trained on
    windows = session_windows(test, dataset.manifest, recognizer.stream_ids, recognizer.window)
    output = recognizer.classify(windows.inputs)
    null_top = output.null.numpy() > output.scores.numpy().max(axis=1)
    # one training session and 12 epochs: far from the bundled model, but Null is learnt
    assert null_top[windows.kinds == NULL].mean() > 0.6
    assert null_top[windows.kinds == NULL].mean() > 1.2 * null_top[windows.kinds == GESTURE].mean()
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["null_class"] is True
    assert metrics["null_rejection_auroc"]["mean"] > 0.7


def test_the_evidence_rule_of_a_null_class_model_uses_its_own_null(trained_with_null):
    out, _ = trained_with_null
    recognizer = Recognizer.load(out / "folds" / "P01_S1" / "checkpoint.pt")
    evidence = loop_settings(recognizer.info, recognizer.classes, DecisionSettings(rule="evidence"))
    assert evidence.null_margins is None  # no margins standing in for the model's Null
    assert len(evidence.class_margins) == len(recognizer.classes)
