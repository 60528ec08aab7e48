"""Per-modality encoders with separate weights, evaluated as one batched computation.

Each modality stream has its own encoder: four Conv1D layers along time (Conv → ReLU →
BatchNorm), a two-layer GRU, and temporal attention over the GRU states whose context, scaled by
a learnable gate initialised at 0, is added to the last state. All encoders' weights live in
stacked tensors (modality first), so every layer runs once for all modalities: convolutions as
grouped convolutions (one group per modality, per input length), the GRU as batched matrix
products. Modalities are kept sorted by input length, longest first, so that at each GRU step
the still-running modalities are a prefix of the stack (like a packed sequence): no encoder ever
reads padding. ``sequential=True`` evaluates the same weights one modality after another — the
study's way, kept for comparison.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from simgesture.recognition.model.config import ModelConfig


@dataclass(frozen=True)
class StreamShape:
    """One modality stream's input: ``channels`` × ``length`` samples."""

    stream_id: str
    channels: int
    length: int


def conv_length(length: int, stride: int, kernel: int) -> int:
    pad = kernel // 2
    return (length + 2 * pad - kernel) // stride + 1


def _gru_segment(
    xp: torch.Tensor,
    h1: torch.Tensor,
    h2: torch.Tensor,
    w1: torch.Tensor,
    b1: torch.Tensor,
    wi2: torch.Tensor,
    bi2: torch.Tensor,
    w2: torch.Tensor,
    b2: torch.Tensor,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Two GRU layers over time steps of ``xp`` (T, M, B, 3H), the first layer's input
    projection; weights (M, H, 3H), biases (M, 1, 3H). Gates as torch.nn.GRU: r, z, n."""
    hidden = h1.shape[-1]
    outputs = []
    # unbind, not xp[t]: the backward of indexing would zero-fill a full-size gradient per step.
    for x in xp.unbind(0):
        g = torch.baddbmm(b1, h1, w1)
        rz = torch.sigmoid(x[:, :, : 2 * hidden] + g[:, :, : 2 * hidden])
        n = torch.tanh(x[:, :, 2 * hidden :] + rz[:, :, :hidden] * g[:, :, 2 * hidden :])
        h1 = n + rz[:, :, hidden:] * (h1 - n)
        x2 = torch.baddbmm(bi2, h1, wi2)
        g2 = torch.baddbmm(b2, h2, w2)
        rz2 = torch.sigmoid(x2[:, :, : 2 * hidden] + g2[:, :, : 2 * hidden])
        n2 = torch.tanh(x2[:, :, 2 * hidden :] + rz2[:, :, :hidden] * g2[:, :, 2 * hidden :])
        h2 = n2 + rz2[:, :, hidden:] * (h2 - n2)
        outputs.append(h2)
    return torch.stack(outputs), h1, h2


def _scripted(function):
    """TorchScript runs the recurrence ~1.6x faster than eager at batch 1 (fewer interpreter
    round trips per step). torch 2.13 marks ``torch.jit.script`` deprecated; fall back to eager
    where it is gone."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            return torch.jit.script(function)
    except Exception:  # scripting unavailable in this torch build
        return function


_gru_segment_scripted = _scripted(_gru_segment)


def _exporting() -> bool:
    return torch.onnx.is_in_onnx_export() or torch.jit.is_tracing() or torch.compiler.is_compiling()


def _recurrence():
    """The scripted recurrence, except while exporting (ONNX, tracing, compiling): exporters
    follow eager Python."""
    return _gru_segment if _exporting() else _gru_segment_scripted


class EncoderBank(nn.Module):
    """Encoders for ``streams``; ``forward`` maps their inputs to features (B, M, D)."""

    def __init__(self, streams: list[StreamShape], config: ModelConfig) -> None:
        super().__init__()
        order = sorted(range(len(streams)), key=lambda i: (-streams[i].length, i))
        self.streams = [streams[i] for i in order]  # longest input first
        self.order = order  # position in self.streams -> position in the caller's list
        m, d, k = len(streams), config.width, config.kernel
        self.kernel, self.strides = k, config.strides
        self.max_channels = max(s.channels for s in streams)
        # Per-layer conv weights for all modalities (modality first); channel-poor modalities
        # see zero-padded inputs, and the mask keeps their unused weights at zero.
        in_channels = [self.max_channels] + [d] * (len(config.strides) - 1)
        self.conv_weight = nn.ParameterList(
            nn.Parameter(torch.empty(m, d, c, k)) for c in in_channels
        )
        self.conv_bias = nn.ParameterList(nn.Parameter(torch.zeros(m, d)) for _ in in_channels)
        self.bn = nn.ModuleList(nn.BatchNorm1d(m * d) for _ in in_channels)
        mask = torch.zeros(m, 1, self.max_channels, 1)
        for i, s in enumerate(self.streams):
            mask[i, :, : s.channels] = 1.0
        self.register_buffer("input_mask", mask)
        # GRU (2 layers), stored transposed for batched products: (M, in, 3H).
        self.gru_w_ih = nn.ParameterList(nn.Parameter(torch.empty(m, d, 3 * d)) for _ in range(2))
        self.gru_w_hh = nn.ParameterList(nn.Parameter(torch.empty(m, d, 3 * d)) for _ in range(2))
        self.gru_b_ih = nn.ParameterList(nn.Parameter(torch.zeros(m, 1, 3 * d)) for _ in range(2))
        self.gru_b_hh = nn.ParameterList(nn.Parameter(torch.zeros(m, 1, 3 * d)) for _ in range(2))
        # Temporal attention and its gate.
        self.attention = nn.Parameter(torch.zeros(m, d))
        self.gate = nn.Parameter(torch.zeros(m))
        self.width = d
        self._lengths = [self._encoded_length(s.length) for s in self.streams]
        self._groups = self._length_groups()
        self.reset_parameters()

    def _encoded_length(self, length: int) -> int:
        for stride in self.strides:
            length = conv_length(length, stride, self.kernel)
        return length

    def _length_groups(self) -> list[tuple[int, int]]:
        """Consecutive modality ranges [a, b) sharing an input length."""
        groups, start = [], 0
        for i in range(1, len(self.streams) + 1):
            if i == len(self.streams) or self.streams[i].length != self.streams[start].length:
                groups.append((start, i))
                start = i
        return groups

    def reset_parameters(self) -> None:
        for i, w in enumerate(self.conv_weight):
            fan_in = w.shape[2] * w.shape[3]
            nn.init.uniform_(w, -1 / math.sqrt(fan_in), 1 / math.sqrt(fan_in))
            if i == 0:
                with torch.no_grad():
                    w.mul_(self.input_mask)
        bound = 1 / math.sqrt(self.width)  # as torch.nn.GRU
        for p in (*self.gru_w_ih, *self.gru_w_hh, *self.gru_b_ih, *self.gru_b_hh):
            nn.init.uniform_(p, -bound, bound)

    def effective_parameters(self) -> int:
        """Trainable parameters, not counting the masked first-layer weights."""
        masked = int((1 - self.input_mask).sum().item()) * self.width * self.kernel
        return sum(p.numel() for p in self.parameters()) - masked

    # -- forward ----------------------------------------------------------------------------

    def forward(self, inputs: list[torch.Tensor], sequential: bool = False) -> torch.Tensor:
        """``inputs[i]`` (B, T_i, C_i) for the caller's i-th stream → features (B, M, D) in the
        caller's order."""
        ordered = [inputs[i] for i in self.order]
        if sequential:
            features = torch.cat(
                [self._encode(ordered[i : i + 1], i, i + 1) for i in range(len(ordered))], dim=1
            )
        else:
            features = self._encode(ordered, 0, len(ordered))
        inverse = [0] * len(self.order)
        for position, caller in enumerate(self.order):
            inverse[caller] = position
        return features[:, inverse]

    def _encode(self, inputs: list[torch.Tensor], first: int, last: int) -> torch.Tensor:
        """Encoders first..last-1 (sorted order) on their inputs → (B, last - first, D)."""
        convolved = []
        for a, b in self._groups:
            lo, hi = max(a, first), min(b, last)
            if lo < hi:
                convolved.append(self._convolve(inputs[lo - first : hi - first], lo, hi))
        return self._recur_and_pool(convolved, first, last)

    def _convolve(self, inputs: list[torch.Tensor], a: int, b: int) -> torch.Tensor:
        """Conv stack for modalities [a, b) sharing a length → (B, b - a, D, T')."""
        batch = inputs[0].shape[0]
        padded = [
            F.pad(x.transpose(1, 2), (0, 0, 0, self.max_channels - x.shape[2])) for x in inputs
        ]
        x = torch.stack(padded, dim=1).flatten(1, 2)  # (B, m*C, T)
        m, d = b - a, self.width
        for layer, stride in enumerate(self.strides):
            weight = self.conv_weight[layer][a:b]
            if layer == 0:
                weight = weight * self.input_mask[a:b]
            x = F.conv1d(
                x,
                weight.flatten(0, 1),
                self.conv_bias[layer][a:b].flatten(),
                stride=stride,
                padding=self.kernel // 2,
                groups=m,
            )
            x = F.relu(x)
            bn = self.bn[layer]
            channels = slice(a * d, b * d)
            x = F.batch_norm(
                x,
                None if bn.running_mean is None else bn.running_mean[channels],
                None if bn.running_var is None else bn.running_var[channels],
                bn.weight[channels],
                bn.bias[channels],
                self.training,
                bn.momentum if bn.momentum is not None else 0.1,
                bn.eps,
            )
        return x.view(batch, m, d, -1)

    def _recur_and_pool(self, convolved: list[torch.Tensor], first: int, last: int) -> torch.Tensor:
        d = self.width
        lengths = self._lengths[first:last]
        longest = lengths[0]
        # Time-major (T, M, B, D); shorter groups end early and their tail is never read.
        steps = [
            F.pad(c.permute(3, 1, 0, 2), (0, 0, 0, 0, 0, 0, 0, longest - c.shape[3]))
            for c in convolved
        ]
        x = torch.cat(steps, dim=1)
        m, batch = x.shape[1], x.shape[2]
        span = slice(first, last)
        if _exporting():
            states, last_state = self._recur_per_stream(x, first, lengths)
            return self._pool(states, last_state, span, lengths)
        xp = torch.einsum("tmbd,mdg->tmbg", x, self.gru_w_ih[0][span]) + self.gru_b_ih[0][span]
        h1 = x.new_zeros(m, batch, d)
        h2 = x.new_zeros(m, batch, d)
        pieces, finals = [], [None] * m
        t = 0
        for active, until in self._segments(lengths):
            out, h1a, h2a = _recurrence()(
                xp[t:until, :active],
                h1[:active],
                h2[:active],
                self.gru_w_hh[0][first : first + active],
                self.gru_b_hh[0][first : first + active],
                self.gru_w_ih[1][first : first + active],
                self.gru_b_ih[1][first : first + active],
                self.gru_w_hh[1][first : first + active],
                self.gru_b_hh[1][first : first + active],
            )
            pieces.append(F.pad(out, (0, 0, 0, 0, 0, m - active)))
            h1 = torch.cat([h1a, h1[active:]])
            h2 = torch.cat([h2a, h2[active:]])
            for i in range(active):
                if lengths[i] == until:
                    finals[i] = h2a[i]
            t = until
        states = torch.cat(pieces)  # (T, M, B, D)
        last_state = torch.stack(finals)  # (M, B, D)
        return self._pool(states, last_state, span, lengths)

    def _recur_per_stream(
        self, x: torch.Tensor, first: int, lengths: list[int]
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """The same two GRU layers as ``_gru_segment``, one stream at a time through torch's
        GRU kernel (same gates), which an ONNX export writes as one GRU node per stream: an
        exporter would otherwise unroll every time step into the graph."""
        longest, states, finals = lengths[0], [], []
        for j, length in enumerate(lengths):
            i = first + j
            params = [
                p
                for layer in range(2)
                for p in (
                    self.gru_w_ih[layer][i].T,
                    self.gru_w_hh[layer][i].T,
                    self.gru_b_ih[layer][i, 0],
                    self.gru_b_hh[layer][i, 0],
                )
            ]
            sequence = x[:length, j]  # (T_j, B, D)
            hidden = sequence.new_zeros(2, sequence.shape[1], self.width)
            out, _ = torch._VF.gru(sequence, hidden, params, True, 2, 0.0, False, False, False)
            states.append(F.pad(out, (0, 0, 0, 0, 0, longest - length)))
            finals.append(out[-1])
        return torch.stack(states, dim=1), torch.stack(finals)

    def _pool(
        self, states: torch.Tensor, last_state: torch.Tensor, span: slice, lengths: list[int]
    ) -> torch.Tensor:
        """Gated temporal attention over each modality's own steps of ``states`` (T, M, B, D),
        added to its last state (M, B, D) → features (B, M, D)."""
        longest = lengths[0]
        scores = torch.einsum("tmbd,md->tmb", states, self.attention[span])
        valid = (
            torch.arange(longest, device=states.device)[:, None]
            < torch.tensor(lengths, device=states.device)[None, :]
        )
        scores = scores.masked_fill(~valid[:, :, None], float("-inf"))
        weights = torch.softmax(scores, dim=0)
        context = torch.einsum("tmb,tmbd->mbd", weights, states)
        features = last_state + self.gate[span, None, None] * context
        return features.transpose(0, 1)  # (B, M, D)

    @staticmethod
    def _segments(lengths: list[int]) -> list[tuple[int, int]]:
        """(active modalities, run until step) for lengths sorted longest first."""
        segments = []
        for until in sorted(set(lengths)):
            active = sum(1 for n in lengths if n >= until)
            segments.append((active, until))
        return segments
