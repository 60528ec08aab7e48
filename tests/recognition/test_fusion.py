"""LLR and attention fusion on hand-made values."""

import math

import torch

from simgesture.recognition.model.fusion import AttentionFusion, llr_fusion, log_likelihood_ratios


def reference_llr(z: list[float]) -> list[float]:
    return [
        z[i] - math.log(sum(math.exp(z[j]) for j in range(len(z)) if j != i)) for i in range(len(z))
    ]


def test_llr_equals_the_formula_on_hand_made_logits():
    z = [2.0, -1.0, 0.5, 3.0]
    got = log_likelihood_ratios(torch.tensor(z, dtype=torch.float64))
    assert torch.allclose(got, torch.tensor(reference_llr(z), dtype=torch.float64))


def test_llr_stays_finite_for_extreme_logits():
    z = torch.tensor([[1e4, -1e4, 0.0, 5e3], [-1e30, 1e30, 0.0, 0.0]])
    llr = log_likelihood_ratios(z)
    assert torch.isfinite(llr).all()
    assert torch.allclose(llr[0, 0], torch.tensor(5e3))  # 1e4 - logsumexp(-1e4, 0, 5e3)


def test_fused_scores_sum_the_modalities_llrs():
    logits = torch.randn(3, 4, 6)
    fused, llr = llr_fusion(logits, torch.ones(3, 4))
    assert torch.allclose(fused, sum(log_likelihood_ratios(logits[:, m]) for m in range(4)))
    assert torch.allclose(llr, log_likelihood_ratios(logits))


def test_dropping_a_modality_changes_the_fusion_by_exactly_its_llrs():
    logits = torch.randn(5, 3, 20, dtype=torch.float64)
    present = torch.ones(5, 3, dtype=torch.float64)
    full, llr = llr_fusion(logits, present)
    present[:, 1] = 0.0
    without, llr_without = llr_fusion(logits, present)
    assert torch.allclose(full - without, llr[:, 1])
    assert torch.all(llr_without[:, 1] == 0)


def test_attention_fusion_accepts_any_subset_of_modalities():
    torch.manual_seed(0)
    fusion = AttentionFusion(modalities=4, width=8, classes=5)
    tokens = torch.randn(6, 4, 8)
    for subset in ([0], [1, 3], [0, 1, 2], [0, 1, 2, 3]):
        present = torch.zeros(6, 4)
        present[:, subset] = 1.0
        scores, weights = fusion(tokens, present)
        assert scores.shape == (6, 5) and torch.isfinite(scores).all()
        absent = [m for m in range(4) if m not in subset]
        assert torch.all(weights[:, :, absent] == 0)  # nobody attends to an absent modality
        assert torch.allclose(weights[:, subset].sum(-1), torch.ones(6, len(subset)))
        # An absent modality's token has no influence at all.
        changed = tokens.clone()
        changed[:, absent] = torch.randn(6, len(absent), 8) * 100
        assert torch.allclose(fusion(changed, present)[0], scores, atol=1e-5)
