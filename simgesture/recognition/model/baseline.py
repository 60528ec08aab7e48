"""The linear baseline: summary features of each stream's window, one linear classifier.

Per stream and channel of the normalised window (what ``Recognizer.tensors`` gives): the mean
and standard deviation in each of ``slices`` equal time slices, and the minimum and maximum
over the window. The features are standardised with a mean and scale fitted on training
windows, and a linear map gives the class logits; ``scores`` are their log-softmax, so they
are log-probabilities. Fitting lives in ``baseline_training``; this module needs no sklearn.
"""

from __future__ import annotations

import torch
from torch import nn

from simgesture.recognition.model.config import BaselineConfig
from simgesture.recognition.model.encoders import StreamShape
from simgesture.recognition.model.network import RecognizerOutput


def window_features(x: torch.Tensor, slices: int) -> torch.Tensor:
    """(B, T, C) → (B, C · (2 · slices + 2)): slice means, slice standard deviations, then
    window min and max, grouped by feature (all channels' first-slice means first)."""
    if x.shape[1] < slices:
        raise ValueError(f"a window of {x.shape[1]} samples cannot give {slices} slices")
    parts = torch.tensor_split(x, slices, dim=1)  # equal up to one sample
    means = [p.mean(dim=1) for p in parts]
    stds = [p.std(dim=1, unbiased=False) for p in parts]
    return torch.cat([*means, *stds, x.amin(dim=1), x.amax(dim=1)], dim=1)


class BaselineClassifier(nn.Module):
    """Windows of modality streams → log-probabilities over ``classes``, linearly.

    Same interface as ``GestureRecognizer``: one tensor (B, T_i, C_i) per stream in
    ``streams`` order and a presence mask (B, M). A missing stream's features stand at their
    training mean (0 once standardised), so it adds nothing to any logit."""

    def __init__(self, streams: list[StreamShape], classes: int, config: BaselineConfig) -> None:
        super().__init__()
        self.streams = list(streams)
        self.classes = classes
        self.config = config
        per_channel = config.features_per_channel()
        self.widths = [s.channels * per_channel for s in self.streams]
        features = sum(self.widths)
        self.weight = nn.Parameter(torch.zeros(classes, features))
        self.bias = nn.Parameter(torch.zeros(classes))
        self.register_buffer("feature_mean", torch.zeros(features))
        self.register_buffer("feature_scale", torch.ones(features))

    @property
    def feature_count(self) -> int:
        return len(self.feature_mean)

    def raw_features(self, inputs: list[torch.Tensor]) -> torch.Tensor:
        """(B, F): every stream's window features, unstandardised, in ``streams`` order."""
        if len(inputs) != len(self.streams):
            raise ValueError(f"expected {len(self.streams)} streams, got {len(inputs)}")
        return torch.cat([window_features(x, self.config.slices) for x in inputs], dim=1)

    def features(
        self, inputs: list[torch.Tensor], present: torch.Tensor | None = None
    ) -> torch.Tensor:
        """(B, F): standardised features; an absent stream's are 0."""
        z = (self.raw_features(inputs) - self.feature_mean) / self.feature_scale
        if present is None:
            return z
        mask = torch.repeat_interleave(present, torch.tensor(self.widths, device=z.device), dim=1)
        return z * mask

    def forward(
        self,
        inputs: list[torch.Tensor],
        present: torch.Tensor | None = None,
        sequential: bool = False,
    ) -> RecognizerOutput:
        """``sequential`` is accepted for the deep model's interface; it changes nothing."""
        return self.decide(self.encode(inputs, present), present)

    def encode(
        self, inputs: list[torch.Tensor], present: torch.Tensor | None, sequential: bool = False
    ) -> torch.Tensor:
        """(B, F): the standardised features, what the linear map decides from."""
        return self.features(inputs, present)

    def decide(self, features: torch.Tensor, present: torch.Tensor | None) -> RecognizerOutput:
        """The linear map and its log-softmax (``weight``, ``bias``: what enrolment adapts)."""
        logits = features @ self.weight.T + self.bias
        scores = torch.log_softmax(logits, dim=1)
        return RecognizerOutput(scores, scores.new_zeros(0), None, None)

    def parameter_count(self) -> int:
        """Trained numbers: the weights and biases (the feature mean and scale are fitted
        statistics, like the deep model's normalisation)."""
        return self.weight.numel() + self.bias.numel()
