"""The fused recogniser: batched encoders, missing modalities, sizes, checkpoints."""

import numpy as np
import pytest
import torch

from simgesture.recognition.data.normalisation import Standardiser
from simgesture.recognition.data.windows import WindowSettings
from simgesture.recognition.model.checkpoint import CheckpointError, Recognizer
from simgesture.recognition.model.config import ModelConfig, named_config
from simgesture.recognition.model.encoders import StreamShape
from simgesture.recognition.model.fusion import log_likelihood_ratios
from simgesture.recognition.model.network import GestureRecognizer

STREAMS = [
    StreamShape(f"watch_{s}.{m}", 4 if m == "quat" else 3, 300)
    for s in ("left", "right")
    for m in ("acc", "gyro", "quat")
] + [StreamShape(f"glove_{s}.capa", 4, 150) for s in ("left", "right")]
MIXED = [STREAMS[i] for i in (6, 0, 3, 7, 1, 2, 4, 5)]  # input order need not be sorted


def inputs(batch=3, seed=0):
    generator = torch.Generator().manual_seed(seed)
    return [torch.randn(batch, s.length, s.channels, generator=generator) for s in MIXED]


@pytest.mark.parametrize("fusion", ["llr", "attention"])
def test_batched_encoders_compute_what_one_after_another_computes(fusion):
    torch.manual_seed(0)
    model = GestureRecognizer(MIXED, 20, ModelConfig(width=16, fusion=fusion)).eval()
    x = inputs()
    with torch.no_grad():
        batched, sequential = model(x), model(x, sequential=True)
    assert torch.allclose(batched.scores, sequential.scores, atol=1e-5)


def test_each_modality_has_its_own_encoder():
    torch.manual_seed(0)
    model = GestureRecognizer(MIXED, 20, ModelConfig(width=16)).eval()
    x = inputs()
    with torch.no_grad():
        before = model(x).modality_logits
        x[2] = x[2] + 1.0  # change one stream's input only
        after = model(x).modality_logits
    changed = (before - after).abs().amax(dim=(0, 2)) > 1e-6
    assert changed.tolist() == [i == 2 for i in range(8)]


def test_llr_fusion_with_a_missing_modality_sums_only_the_present_ones():
    torch.manual_seed(0)
    model = GestureRecognizer(MIXED, 20, ModelConfig(width=16, null_class=False)).eval()
    x = inputs()
    present = torch.ones(3, 8)
    present[:, 5] = 0.0
    with torch.no_grad():
        out = model(x, present)
    expected = sum(log_likelihood_ratios(out.modality_logits[:, m]) for m in range(8) if m != 5)
    assert torch.allclose(out.scores, expected, atol=1e-5)


def test_attention_fusion_runs_with_modalities_missing():
    torch.manual_seed(0)
    model = GestureRecognizer(MIXED, 20, ModelConfig(width=16, fusion="attention")).eval()
    present = torch.ones(3, 8)
    present[0, :6] = 0.0
    present[1, ::2] = 0.0
    with torch.no_grad():
        out = model(inputs(), present)
    assert torch.isfinite(out.scores).all()
    assert torch.all(out.attention[0, :, :6] == 0)


def test_named_configs_have_the_expected_sizes():
    compact = GestureRecognizer(STREAMS, 20, named_config("compact"))
    paper = GestureRecognizer(STREAMS, 20, named_config("paper"))
    assert compact.parameter_count() <= 500_000
    assert abs(paper.parameter_count() - 14.35e6) / 14.35e6 < 0.02  # as released


def make_recognizer(classes=tuple(f"c{i}" for i in range(20))):
    ids = [s.stream_id for s in MIXED]
    std = Standardiser(
        {s.stream_id: np.zeros(s.channels, np.float32) for s in MIXED},
        {s.stream_id: np.ones(s.channels, np.float32) for s in MIXED},
    )
    return Recognizer.create(
        ids,
        [s.channels for s in MIXED],
        [100.0 if s.length == 300 else 50.0 for s in MIXED],
        list(classes),
        ModelConfig(width=16, null_class=False),
        std,
        WindowSettings(),
    )


def test_checkpoint_round_trip_gives_the_same_scores(tmp_path):
    torch.manual_seed(0)
    recognizer = make_recognizer()
    windows = {s.stream_id: x.numpy() for s, x in zip(MIXED, inputs(), strict=True)}
    before = recognizer.classify(windows).scores
    loaded = Recognizer.load(recognizer.save(tmp_path / "model.pt"))
    assert torch.allclose(loaded.classify(windows).scores, before)
    assert loaded.stream_ids == recognizer.stream_ids and loaded.classes == recognizer.classes
    del windows["glove_left.capa"]  # a missing stream is simply absent
    assert torch.isfinite(loaded.classify(windows).scores).all()


def test_missing_or_damaged_checkpoints_are_clear_errors(tmp_path):
    with pytest.raises(CheckpointError, match="not found"):
        Recognizer.load(tmp_path / "nope.pt")
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match=r"junk\.pt"):
        Recognizer.load(junk)
    other = tmp_path / "other.pt"
    torch.save({"format": "something-else"}, other)
    with pytest.raises(CheckpointError, match=r"not a simgesture-recognizer/1"):
        Recognizer.load(other)


def test_the_packed_gru_computes_what_torch_nn_gru_computes_with_each_streams_weights():
    from simgesture.recognition.model.encoders import EncoderBank

    torch.manual_seed(0)
    width, batch = 6, 4
    streams = [StreamShape(f"s{i}", 3, 36) for i in range(3)]  # 9 GRU steps after the convs
    bank = EncoderBank(streams, ModelConfig(width=width)).eval()
    references = [torch.nn.GRU(width, width, num_layers=2).eval() for _ in streams]
    with torch.no_grad():
        for i, reference in enumerate(references):
            for layer in range(2):  # torch's (3H, in) stored as (in, 3H), gate order r, z, n kept
                bank.gru_w_ih[layer][i] = getattr(reference, f"weight_ih_l{layer}").T
                bank.gru_w_hh[layer][i] = getattr(reference, f"weight_hh_l{layer}").T
                bank.gru_b_ih[layer][i, 0] = getattr(reference, f"bias_ih_l{layer}")
                bank.gru_b_hh[layer][i, 0] = getattr(reference, f"bias_hh_l{layer}")
        x = torch.randn(batch, len(streams), width, 9)
        packed = bank._recur(x, 0, 3)  # the three streams in one call
        alone = bank._recur(x[:, 1:2], 1, 2)
        for i, reference in enumerate(references):
            expected, _ = reference(x[:, i].permute(2, 0, 1))
            assert torch.allclose(packed[:, i], expected, atol=1e-6)
        assert torch.allclose(alone[:, 0], references[1](x[:, 1].permute(2, 0, 1))[0], atol=1e-6)


def test_the_packed_encoders_train_as_one_encoder_after_another_does():
    torch.manual_seed(0)
    model = GestureRecognizer(MIXED, 20, ModelConfig(width=16)).train()  # six streams a call
    x, target = inputs(), torch.tensor([0, 5, 19])
    gradients = []
    for sequential in (False, True):
        model.zero_grad()
        out = model(x, sequential=sequential)
        torch.nn.functional.cross_entropy(out.scores, target).backward()
        gradients.append({n: p.grad.clone() for n, p in model.named_parameters()})
    for name, gradient in gradients[0].items():
        assert "gru" not in name or gradient.abs().amax(dim=(1, 2)).min() > 0, name
        assert torch.allclose(gradient, gradients[1][name], atol=1e-5), name
