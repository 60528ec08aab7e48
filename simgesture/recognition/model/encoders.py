"""Per-modality encoders with separate weights, evaluated as a few batched computations.

Each modality stream has its own encoder: four Conv1D layers along time (Conv → ReLU →
BatchNorm), a two-layer GRU, and temporal attention over the GRU states whose context, scaled by
a learnable gate initialised at 0, is added to the last state. All encoders' weights live in
stacked tensors (modality first). Modalities are kept sorted by input length, longest first;
those sharing a length run each conv layer as one grouped convolution (one group per modality)
and their GRUs through torch's GRU kernel (``torch.gru``), several streams side by side per call
with their weights assembled block-diagonal, so that no stream sees another's state and no
encoder reads padding. That one call trains, runs online and exports: an ONNX export writes it
as native GRU nodes. ``sequential=True`` evaluates the same weights one modality after another
— the study's way, and the export's (one GRU node per stream and layer).
"""

from __future__ import annotations

import math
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


# Streams of one input length share a GRU call, side by side, up to this much hidden state.
# Packing k streams divides the kernel's calls (each a dozen ops per time step) by k but makes
# each product k times the useful work (the off-diagonal blocks are zeros). At D = 32, one
# thread, packs of 1, 3, 6 and 8 streams took 18.0, 9.7, 8.6 and 8.4 ms per window at batch 1
# and 327, 234, 250 and 251 ms per training step of 32 windows: three is the fastest to train,
# which is torch's main work now that missions run the exported graph; at D = 256 each stream
# gets its own call.
PACKED_HIDDEN = 96


def _block_diagonal(weight: torch.Tensor, m: int, width: int) -> torch.Tensor:
    """Stacked weights of m streams (m, D, 3D), D = ``width`` → torch.nn.GRU's layout
    (3·m·D, m·D) for the streams side by side: each gate (r, z, n) block-diagonal."""
    if m == 1:
        return weight[0].T
    eye = torch.eye(m, dtype=weight.dtype, device=weight.device)
    # packed[i, k, g, j, h] = weight[i, k, g·D + h] where i = j, else 0. Built (m·D, 3·m·D) and
    # returned as its transpose, like weight[0].T: the kernel's one-row products at batch 1
    # are faster on this layout than on a contiguous (3·m·D, m·D).
    packed = weight.view(m, width, 3, 1, width) * eye.view(m, 1, 1, m, 1)
    return packed.reshape(m * width, 3 * m * width).T


def _packed_bias(bias: torch.Tensor, m: int, width: int) -> torch.Tensor:
    """Stacked biases of m streams (m, 1, 3D) → torch.nn.GRU's (3·m·D,), gate-major."""
    return bias.view(m, 3, width).transpose(0, 1).reshape(3 * m * width)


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
        lengths = self._lengths[first:last]
        pack = max(1, PACKED_HIDDEN // self.width)
        states, finals = [], []
        for a, b in self._groups:
            lo, hi = max(a, first), min(b, last)
            if lo >= hi:
                continue
            convolved = self._convolve(inputs[lo - first : hi - first], lo, hi)
            for start in range(lo, hi, pack):
                stop = min(start + pack, hi)
                out = self._recur(convolved[:, start - lo : stop - lo], start, stop)
                # Time-major (T, k, B, D); a shorter stream's padded tail is never read.
                padding = lengths[0] - self._lengths[start]
                states.append(F.pad(out, (0, 0, 0, 0, 0, 0, 0, padding)))
                finals.append(out[-1])
        return self._pool(torch.cat(states, dim=1), torch.cat(finals), slice(first, last), lengths)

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

    def _recur(self, x: torch.Tensor, first: int, last: int) -> torch.Tensor:
        """Both GRU layers of encoders first..last-1, sharing an input length, on their conv
        features x (B, k, D, T') → states (T', k, B, D). One call of torch's GRU kernel, which
        an ONNX export writes as native GRU nodes (one per layer): the k streams side by side,
        weights block-diagonal. Sizes come from Python ints, not tensor shapes, so that an
        exporter sees them as constants (its GRU node needs a static hidden size)."""
        k, d, steps = last - first, self.width, self._lengths[first]
        params = [
            p
            for layer in range(2)
            for p in (
                _block_diagonal(self.gru_w_ih[layer][first:last], k, d),
                _block_diagonal(self.gru_w_hh[layer][first:last], k, d),
                _packed_bias(self.gru_b_ih[layer][first:last], k, d),
                _packed_bias(self.gru_b_hh[layer][first:last], k, d),
            )
        ]
        # contiguous: at batch 1 the reshape is a strided view, on which the kernel's input
        # projection falls back to a batched product over the time steps (slower).
        sequence = x.permute(3, 0, 1, 2).reshape(steps, -1, k * d).contiguous()
        hidden = sequence.new_zeros(2, sequence.shape[1], k * d)
        out, _ = torch.gru(sequence, hidden, params, True, 2, 0.0, self.training, False, False)
        return out.view(steps, -1, k, d).transpose(1, 2)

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
