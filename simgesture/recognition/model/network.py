"""The fused gesture classifier: one encoder per modality stream, then LLR or attention fusion."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from simgesture.recognition.model.config import ModelConfig
from simgesture.recognition.model.encoders import EncoderBank, StreamShape
from simgesture.recognition.model.fusion import AttentionFusion, llr_fusion


@dataclass
class RecognizerOutput:
    """What a forward pass decides, and why."""

    scores: torch.Tensor  # (B, N) fused gesture scores (LLR sums, or attention logits)
    modality_logits: torch.Tensor  # (B, M, N[+1]), LLR fusion's per-modality heads (else empty)
    llr: torch.Tensor | None  # (B, M, N) per-modality LLRs of the gestures (LLR fusion)
    attention: torch.Tensor | None  # (B, M, M) attention weights (attention fusion)
    null: torch.Tensor | None = None  # (B,) the fused score of Null, for a model with a Null class

    def with_null(self) -> torch.Tensor:
        """(B, N[+1]) the fused scores of every output, Null's last when the model has one."""
        return (
            self.scores
            if self.null is None
            else torch.cat([self.scores, self.null[:, None]], dim=1)
        )


class GestureRecognizer(nn.Module):
    """Windows of modality streams → class scores over ``classes``.

    ``forward`` takes one tensor (B, T_i, C_i) per stream in ``streams`` order and a presence
    mask (B, M); a missing stream may be passed as zeros with presence 0. With
    ``config.null_class`` the heads have one output more, Null, whose fused score comes apart
    from the gestures' (``RecognizerOutput.null``); each gesture's LLR is then against the other
    gestures and Null."""

    def __init__(self, streams: list[StreamShape], classes: int, config: ModelConfig) -> None:
        super().__init__()
        self.streams = list(streams)
        self.classes = classes
        self.config = config
        self.encoders = EncoderBank(self.streams, config)
        m, d = len(streams), config.width
        outputs = classes + config.null_class
        if config.fusion == "llr":
            self.head_weight = nn.Parameter(torch.empty(m, d, outputs))
            self.head_bias = nn.Parameter(torch.zeros(m, outputs))
            nn.init.uniform_(self.head_weight, -(d**-0.5), d**-0.5)
            self.fusion = None
        else:
            self.fusion = AttentionFusion(m, d, outputs, config.attention_width)

    def forward(
        self,
        inputs: list[torch.Tensor],
        present: torch.Tensor | None = None,
        sequential: bool = False,
    ) -> RecognizerOutput:
        if present is None:
            present = torch.ones(inputs[0].shape[0], len(self.streams), device=inputs[0].device)
        return self.decide(self.encode(inputs, present, sequential), present)

    def encode(
        self, inputs: list[torch.Tensor], present: torch.Tensor, sequential: bool = False
    ) -> torch.Tensor:
        """(B, M, D): one token per modality stream, what the head decides from."""
        return self.encoders(inputs, sequential=sequential)

    def decide(self, tokens: torch.Tensor, present: torch.Tensor) -> RecognizerOutput:
        """The head: per-modality logits fused by LLR, or attention across the tokens. Its
        parameters are the ones not under ``encoders.`` (what enrolment adapts)."""
        if self.fusion is None:
            logits = torch.einsum("bmd,mdn->bmn", tokens, self.head_weight) + self.head_bias
            scores, llr = llr_fusion(logits, present)
            return self._output(scores, logits, llr[..., : self.classes], None)
        scores, attention = self.fusion(tokens, present)
        return self._output(scores, tokens.new_zeros(0), None, attention)

    def _output(
        self,
        scores: torch.Tensor,
        logits: torch.Tensor,
        llr: torch.Tensor | None,
        attention: torch.Tensor | None,
    ) -> RecognizerOutput:
        null = scores[:, self.classes] if self.config.null_class else None
        return RecognizerOutput(scores[:, : self.classes], logits, llr, attention, null)

    def parameter_count(self) -> int:
        """Trainable parameters that take part in the computation."""
        head = sum(p.numel() for n, p in self.named_parameters() if not n.startswith("encoders."))
        return self.encoders.effective_parameters() + head
