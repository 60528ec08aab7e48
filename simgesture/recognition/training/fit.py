"""The training loop: Adam on cross-entropy of the fused scores, early stopping on validation
macro F1, the best weights restored at the end. It prints nothing: ``on_epoch`` does.

Two schedules. ``paper`` is the study's: a constant learning rate of 1e-4 at batch 32, which
on this testbed is still improving after 130 epochs. ``fast`` (the default) takes batches of
128 under a one-cycle schedule: the learning rate warms up to 3e-3 over the first 15 % of the
steps, then anneals along a cosine. Per window it costs about the same on a CPU; it converges
in a fraction of the epochs (``simgesture bench recognizer`` measures both)."""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F

from simgesture.recognition.data.metrics import macro_scores
from simgesture.recognition.data.windows import GESTURE, NULL, Windows
from simgesture.recognition.model.checkpoint import Recognizer
from simgesture.recognition.model.network import GestureRecognizer
from simgesture.streams.types import device_of, modality_of

SCHEDULES = ("fast", "paper")


@dataclass(frozen=True)
class TrainSettings:
    """How to train; ``for_schedule`` gives each schedule's defaults."""

    learning_rate: float = 3e-3  # the peak, under the one-cycle schedule
    betas: tuple[float, float] = (0.9, 0.999)  # Adam's moment decay rates
    batch_size: int = 128  # windows per step
    max_epochs: int = 40  # also the one-cycle schedule's length
    patience: int = 10  # epochs without a better validation macro F1 before stopping
    schedule: str = "fast"  # "fast": one-cycle; "paper": constant learning rate
    seed: int = 0  # of initialisation, shuffling and sampling
    device: str = "auto"  # "auto": CUDA when present, else CPU
    # Glove fit varies per person and per mounting (gain and baseline of every capacitance
    # channel), and a handful of training participants cannot cover it: each training window's
    # capacitance channels get a random gain exp(N(0, s)) and offset N(0, s), in standard units.
    glove_fit_jitter: float = 0.25
    # A model with a Null class trains on Null windows too: each epoch draws afresh this many
    # of them per gesture window (all of them, when there are fewer), so an epoch costs at most
    # 1 + null_ratio times a gesture-only one while every Null window is seen over the epochs.
    null_ratio: float = 0.5

    def __post_init__(self) -> None:
        if self.schedule not in SCHEDULES:
            raise ValueError(f"schedule must be one of {SCHEDULES}, got {self.schedule!r}")
        if self.max_epochs < 1 or self.batch_size < 1 or self.patience < 1:
            raise ValueError("max_epochs, batch_size and patience must be at least 1")
        if not (math.isfinite(self.learning_rate) and self.learning_rate > 0):
            raise ValueError(f"learning_rate must be positive, got {self.learning_rate}")
        if not self.null_ratio >= 0:
            raise ValueError(f"null_ratio must be non-negative, got {self.null_ratio}")
        self.torch_device()  # a device this torch cannot use is refused before any work

    @classmethod
    def for_schedule(cls, schedule: str, **overrides) -> TrainSettings:
        """The defaults of ``schedule`` (the study's for "paper"), with ``overrides``; an
        override of None keeps the default."""
        base = {
            "paper": {"learning_rate": 1e-4, "batch_size": 32, "max_epochs": 150, "patience": 20}
        }.get(schedule, {})
        given = {k: v for k, v in overrides.items() if v is not None}
        return cls(schedule=schedule, **{**base, **given})

    def torch_device(self) -> torch.device:
        if self.device == "auto":
            return torch.device("cuda" if torch.cuda.is_available() else "cpu")
        try:
            device = torch.device(self.device)
        except RuntimeError:
            raise ValueError(
                f"--device: unknown device {self.device!r} (auto, cpu, cuda)"
            ) from None
        if device.type == "cuda" and not torch.cuda.is_available():
            raise ValueError(
                "--device cuda: this torch has no usable CUDA device (a CPU build, or no GPU); "
                "use --device cpu, or auto"
            )
        return device


@dataclass(frozen=True)
class EpochReport:
    epoch: int
    loss: float
    validation_f1: float
    best_f1: float
    best_epoch: int
    seconds: float


def gesture_only(windows: Windows) -> Windows:
    """Training and validation use gesture windows; Null and sync ones are for rejection."""
    return windows.select(windows.kinds == GESTURE)


def labelled_windows(windows: Windows, null_class: bool) -> Windows:
    """What a model learns from: gesture windows, and Null ones (labelled with the Null
    class's index, ``len(classes)``) for a model with a Null class. Sync windows never."""
    if not null_class:
        return gesture_only(windows)
    return windows.select((windows.kinds == GESTURE) | (windows.kinds == NULL))


def null_draw(gestures: int, nulls: int, null_ratio: float) -> int:
    """How many of ``nulls`` Null windows an epoch of ``gestures`` gesture windows draws."""
    return min(nulls, round(null_ratio * gestures))


def epoch_order(
    labels: np.ndarray, null_label: int, null_ratio: float, generator: torch.Generator
) -> torch.Tensor:
    """One epoch's shuffled window indices: every gesture window, and at most ``null_ratio``
    Null windows per gesture window, drawn afresh."""
    null = torch.from_numpy(np.flatnonzero(labels == null_label))
    gestures = torch.from_numpy(np.flatnonzero(labels != null_label))
    keep = null_draw(len(gestures), len(null), null_ratio)
    drawn = null[torch.randperm(len(null), generator=generator)[:keep]]
    chosen = torch.cat([gestures, drawn])
    return chosen[torch.randperm(len(chosen), generator=generator)]


def predict_scores(
    recognizer: Recognizer, tensors: list[torch.Tensor], batch_size: int = 256
) -> torch.Tensor:
    """Fused scores (N, classes[+1], Null's last) for already-normalised tensors (all
    modalities present)."""
    recognizer.model.eval()
    out = []
    with torch.no_grad():
        for start in range(0, len(tensors[0]), batch_size):
            batch = [t[start : start + batch_size] for t in tensors]
            out.append(recognizer.model(batch).with_null())
    return torch.cat(out)


CAPACITANCE_MODALITY = "capa"


def glove_fit_jitter(
    batch: list[torch.Tensor], streams: list[int], scale: float, generator: torch.Generator
) -> list[torch.Tensor]:
    """A random per-window, per-channel gain and offset on the capacitance streams."""
    if scale <= 0:
        return batch
    out = list(batch)
    for i in streams:
        x = batch[i]
        shape = (x.shape[0], 1, x.shape[2])
        gain = torch.exp(scale * torch.randn(shape, generator=generator)).to(x.device)
        offset = (scale * torch.randn(shape, generator=generator)).to(x.device)
        out[i] = x * gain + offset
    return out


def _scheduler(
    optimiser: torch.optim.Optimizer, settings: TrainSettings, steps_per_epoch: int
) -> torch.optim.lr_scheduler.LRScheduler | None:
    if settings.schedule == "paper":
        return None
    return torch.optim.lr_scheduler.OneCycleLR(
        optimiser,
        max_lr=settings.learning_rate,
        total_steps=settings.max_epochs * steps_per_epoch,
        pct_start=0.15,
        anneal_strategy="cos",
        cycle_momentum=False,
    )


def training_mask(
    rows: int,
    devices: list[str],
    modality_dropout: float,
    device_dropout: float,
    generator: torch.Generator,
) -> torch.Tensor:
    """Which streams each training window shows (rows x streams, bool): each stream hidden
    with chance ``modality_dropout``, each device (all of its streams) with chance
    ``device_dropout``, and never every stream of a window."""
    present = torch.rand(rows, len(devices), generator=generator) >= modality_dropout
    forced = torch.randint(len(devices), (rows,), generator=generator)
    if device_dropout == 0.0:
        # As every model before device dropout was trained: one random stream always shown.
        present[torch.arange(rows), forced] = True
        return present
    names = sorted(set(devices))
    kept = torch.rand(rows, len(names), generator=generator) >= device_dropout
    present &= kept[:, torch.tensor([names.index(d) for d in devices])]
    # Forced only where nothing is left, so a hidden device stays hidden at its chance.
    empty = ~present.any(dim=1)
    present[torch.arange(rows)[empty], forced[empty]] = True
    return present


def fit(
    recognizer: Recognizer,
    train: Windows,
    validation: Windows,
    settings: TrainSettings,
    on_epoch: Callable[[EpochReport], None] | None = None,
) -> list[EpochReport]:
    """Train ``recognizer`` in place on gesture windows (and Null ones, for a model with a
    Null class, validated on macro F1 over the gestures and Null); returns the epoch
    history."""
    if not isinstance(recognizer.model, GestureRecognizer):
        raise TypeError(
            "fit trains the deep model; the baseline has no epochs "
            "(use baseline_training.fit_baseline)"
        )
    torch.manual_seed(settings.seed)
    device = settings.torch_device()
    model = recognizer.model.to(device)
    null_class = recognizer.has_null
    train = labelled_windows(train, null_class)
    validation = labelled_windows(validation, null_class)
    if not (train.kinds == GESTURE).any() or not (validation.kinds == GESTURE).any():
        raise ValueError("training and validation need gesture windows")
    x_train, _ = recognizer.tensors(train.inputs, device)
    y_train = torch.from_numpy(train.labels).to(device)
    x_val, _ = recognizer.tensors(validation.inputs, device)
    y_val = torch.from_numpy(validation.labels).to(device)
    null_label = len(recognizer.classes)  # the Null windows' label: the Null class's index
    classes = null_label + null_class
    gestures = int((train.labels != null_label).sum())
    per_epoch = gestures + null_draw(gestures, len(train) - gestures, settings.null_ratio)
    optimiser = torch.optim.Adam(
        model.parameters(), lr=settings.learning_rate, betas=settings.betas
    )
    scheduler = _scheduler(
        optimiser, settings, steps_per_epoch=-(-per_epoch // settings.batch_size)
    )
    generator = torch.Generator().manual_seed(settings.seed)
    dropout = recognizer.config.modality_dropout
    device_dropout = recognizer.config.device_dropout
    devices = [device_of(sid) for sid in recognizer.stream_ids]
    gloves = [
        i for i, sid in enumerate(recognizer.stream_ids) if modality_of(sid) == CAPACITANCE_MODALITY
    ]
    best_f1, best_loss, best_epoch, best_state, history = -1.0, float("inf"), 0, None, []
    for epoch in range(1, settings.max_epochs + 1):
        started = time.perf_counter()
        model.train()
        order = epoch_order(train.labels, null_label, settings.null_ratio, generator).to(device)
        total = 0.0
        for start in range(0, len(order), settings.batch_size):
            index = order[start : start + settings.batch_size]
            present = training_mask(len(index), devices, dropout, device_dropout, generator)
            present = present.float().to(device)
            batch = glove_fit_jitter(
                [x[index] for x in x_train], gloves, settings.glove_fit_jitter, generator
            )
            batch = [x * present[:, i, None, None] for i, x in enumerate(batch)]
            loss = F.cross_entropy(model(batch, present).with_null(), y_train[index])
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            if scheduler is not None:
                scheduler.step()
            total += loss.item() * len(index)
        scores = predict_scores(recognizer, x_val)
        f1 = macro_scores(validation.labels, scores.argmax(dim=1).cpu().numpy(), classes)[
            "macro_f1"
        ]
        # A few validation participants saturate F1 early; among equal F1s, the lower
        # validation loss (more confident on the right class) is the better model.
        validation_loss = F.cross_entropy(scores, y_val).item()
        if (f1, -validation_loss) > (best_f1, -best_loss):
            best_f1, best_loss, best_epoch = f1, validation_loss, epoch
            best_state = copy.deepcopy(model.state_dict())
        report = EpochReport(
            epoch, total / len(order), f1, best_f1, best_epoch, time.perf_counter() - started
        )
        history.append(report)
        if on_epoch is not None:
            on_epoch(report)
        if epoch - best_epoch >= settings.patience:
            break
    model.load_state_dict(best_state)
    recognizer.model = model.cpu()
    return history
