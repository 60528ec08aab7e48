"""The training mask: which streams each training window shows."""

from __future__ import annotations

import torch

from simgesture.recognition.training.fit import training_mask

DEVICES = [
    "watch_left",
    "watch_left",
    "watch_left",
    "watch_right",
    "watch_right",
    "watch_right",
    "glove_left",
    "glove_right",
]


def _mask(modality: float, device: float, rows: int = 20000) -> torch.Tensor:
    return training_mask(rows, DEVICES, modality, device, torch.Generator().manual_seed(0))


def _whole_watch_hidden(mask: torch.Tensor) -> float:
    return float((~mask[:, :3]).all(dim=1).float().mean())


def test_no_window_hides_every_stream() -> None:
    assert _mask(0.9, 0.9).any(dim=1).all()


def test_device_dropout_hides_a_device_whole() -> None:
    # Slot by slot, a watch is hidden whole about 0.15**3 of the time; with device dropout
    # about as often as the chance given.
    assert _whole_watch_hidden(_mask(0.15, 0.0)) < 0.01
    assert abs(_whole_watch_hidden(_mask(0.15, 0.25)) - 0.25) < 0.02


def test_no_device_dropout_draws_as_before() -> None:
    generator = torch.Generator().manual_seed(3)
    expected = torch.rand(64, len(DEVICES), generator=generator) >= 0.15
    mask = training_mask(64, DEVICES, 0.15, 0.0, torch.Generator().manual_seed(3))
    # the one forced stream per row only turns slots on
    assert (mask | ~expected).all()
    assert (mask & ~expected).sum(dim=1).le(1).all()
