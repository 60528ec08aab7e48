"""Fusing per-modality evidence: summed log-likelihood ratios, or self-attention across
modalities. Both take a presence mask, so any subset of modalities works, at training and at
run time."""

from __future__ import annotations

import math

import torch
from torch import nn


def log_likelihood_ratios(logits: torch.Tensor) -> torch.Tensor:
    """LLR_i = z_i - log sum_{j != i} exp z_j over the last axis (N classes).

    The "others" term is a logsumexp with the diagonal masked out: stable for any logits,
    never a difference of exponentials."""
    n = logits.shape[-1]
    others = logits.unsqueeze(-2).expand(*logits.shape[:-1], n, n)
    # eye in the logits' dtype, then bool: onnxruntime has no boolean EyeLike.
    diagonal = torch.eye(n, dtype=logits.dtype, device=logits.device).bool()
    return logits - torch.logsumexp(others.masked_fill(diagonal, float("-inf")), dim=-1)


def llr_fusion(logits: torch.Tensor, present: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-modality logits (B, M, N) and presence (B, M) → fused scores (B, N) and the
    per-modality LLRs (B, M, N); an absent modality contributes nothing."""
    llr = log_likelihood_ratios(logits) * present[..., None].to(logits.dtype)
    return llr.sum(dim=1), llr


class AttentionFusion(nn.Module):
    """Scaled dot-product attention across the modality tokens, then a linear map of the
    attended tokens to one vector and a linear map to the classes — no nonlinearity after
    fusion. Absent modalities are masked out as keys and contribute nothing to the vector."""

    def __init__(self, modalities: int, width: int, classes: int, key_width: int = 0) -> None:
        super().__init__()
        key_width = key_width or width
        self.query = nn.Linear(width, key_width, bias=False)
        self.key = nn.Linear(width, key_width, bias=False)
        self.value = nn.Linear(width, width, bias=False)
        # One weight block per modality slot: works for any subset of present slots.
        self.combine = nn.Parameter(torch.empty(modalities, width, width))
        self.combine_bias = nn.Parameter(torch.zeros(width))
        self.classify = nn.Linear(width, classes)
        nn.init.uniform_(
            self.combine, -1 / math.sqrt(modalities * width), 1 / math.sqrt(modalities * width)
        )
        self.scale = 1.0 / math.sqrt(key_width)

    def forward(
        self, tokens: torch.Tensor, present: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """tokens (B, M, D), present (B, M) → scores (B, N), attention weights (B, M, M)."""
        mask = present.bool()
        scores = torch.einsum("bqd,bkd->bqk", self.query(tokens), self.key(tokens)) * self.scale
        scores = scores.masked_fill(~mask[:, None, :], float("-inf"))
        weights = torch.softmax(scores, dim=-1)
        attended = torch.einsum("bqk,bkd->bqd", weights, self.value(tokens))
        attended = attended * mask[..., None].to(tokens.dtype)
        vector = torch.einsum("bmd,mde->be", attended, self.combine) + self.combine_bias
        weights = weights * mask[..., None].to(tokens.dtype)  # rows of absent queries: zero
        return self.classify(vector), weights
