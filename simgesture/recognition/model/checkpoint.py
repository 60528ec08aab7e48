"""A trained recogniser with everything needed to run it: weights, config, modality streams,
vocabulary, normalisation and window settings — saved to and loaded from one file."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from simgesture.atomic import atomic_path
from simgesture.recognition.data.normalisation import Standardiser
from simgesture.recognition.data.windows import WindowSettings
from simgesture.recognition.model.baseline import BaselineClassifier
from simgesture.recognition.model.config import AnyConfig, BaselineConfig, ModelConfig
from simgesture.recognition.model.encoders import StreamShape
from simgesture.recognition.model.network import GestureRecognizer, RecognizerOutput

CHECKPOINT_FORMAT = "simgesture-recognizer/1"
# The checkpoint's top-level "kind"; a checkpoint without one holds the deep model.
DEEP, BASELINE = "deep", "baseline"
KINDS: dict[str, type[ModelConfig] | type[BaselineConfig]] = {
    DEEP: ModelConfig,
    BASELINE: BaselineConfig,
}


class CheckpointError(ValueError):
    """A checkpoint that is missing, unreadable or not a simgesture recogniser."""


def _what_file(path: Path) -> str:
    """A few words on what a file that is not a checkpoint holds."""
    sample = path.read_bytes()[:512]
    if not sample:
        return "an empty file"
    try:
        sample.decode("utf-8")
    except UnicodeDecodeError:
        return f"a {path.stat().st_size}-byte file that is not a torch archive"
    return "a text file"


def present_streams(
    shapes: list[StreamShape], inputs: dict[str, np.ndarray]
) -> tuple[list[np.ndarray], np.ndarray]:
    """Raw windows per stream id (N, T, C) → one array per stream of ``shapes`` and the
    (N, streams) presence mask; a stream missing from ``inputs`` is zeros, marked absent. A
    window of the wrong shape is an error naming the stream."""
    count = len(next(iter(inputs.values())))
    windows, present = [], np.ones((count, len(shapes)), np.float32)
    for i, shape in enumerate(shapes):
        values = inputs.get(shape.stream_id)
        if values is None:
            windows.append(np.zeros((count, shape.length, shape.channels), np.float32))
            present[:, i] = 0.0
            continue
        if values.shape[1:] != (shape.length, shape.channels):
            raise ValueError(
                f"stream {shape.stream_id}: windows must be "
                f"{shape.length} x {shape.channels}, got {values.shape[1:]}"
            )
        windows.append(np.ascontiguousarray(values, dtype=np.float32))
    return windows, present


@dataclass
class Recognizer:
    """A model and the metadata that makes its inputs and outputs meaningful."""

    model: GestureRecognizer | BaselineClassifier
    stream_ids: list[str]
    rates_hz: list[float]
    classes: list[str]
    standardiser: Standardiser
    window: WindowSettings
    info: dict[str, Any] = field(default_factory=dict)  # how it was trained

    @classmethod
    def create(
        cls,
        stream_ids: list[str],
        channels: list[int],
        rates_hz: list[float],
        classes: list[str],
        config: AnyConfig,
        standardiser: Standardiser,
        window: WindowSettings,
    ) -> Recognizer:
        """An untrained recogniser: the deep model for a ``ModelConfig``, the linear
        baseline for a ``BaselineConfig``."""
        shapes = [
            StreamShape(s, c, window.samples(r))
            for s, c, r in zip(stream_ids, channels, rates_hz, strict=True)
        ]
        model_class = (
            BaselineClassifier if isinstance(config, BaselineConfig) else GestureRecognizer
        )
        return cls(
            model_class(shapes, len(classes), config),
            list(stream_ids),
            list(rates_hz),
            list(classes),
            standardiser,
            window,
        )

    @property
    def config(self) -> AnyConfig:
        return self.model.config

    @property
    def shapes(self) -> list[StreamShape]:
        """Each stream's window (samples × channels), in ``stream_ids`` order."""
        return list(self.model.streams)

    @property
    def has_null(self) -> bool:
        """Whether the model scores Null beside the gestures (``ModelConfig.null_class``)."""
        return bool(getattr(self.config, "null_class", False))

    @property
    def kind(self) -> str:
        """The checkpoint's kind: ``baseline`` (linear) or ``deep`` (fused encoders)."""
        return BASELINE if isinstance(self.model, BaselineClassifier) else DEEP

    def tensors(
        self, inputs: dict[str, np.ndarray], device: str | torch.device = "cpu"
    ) -> tuple[list[torch.Tensor], torch.Tensor]:
        """Raw windows per stream (N, T, C) → normalised tensors and the presence mask; a
        stream missing from ``inputs`` is absent (zeros, presence 0)."""
        windows, present = present_streams(self.shapes, inputs)
        tensors = [
            torch.from_numpy(
                self.standardiser.apply(s.stream_id, w) if s.stream_id in inputs else w
            ).to(device)
            for s, w in zip(self.shapes, windows, strict=True)
        ]
        return tensors, torch.from_numpy(present).to(device)

    @torch.inference_mode()  # lighter than no_grad: matters at batch 1 in missions
    def classify(self, inputs: dict[str, np.ndarray], batch_size: int = 256) -> RecognizerOutput:
        """Scores for raw windows (inference mode, CPU); stream order as ``stream_ids``."""
        self.model.eval()
        parts = []
        count = len(next(iter(inputs.values())))
        for start in range(0, count, batch_size):
            chunk = {k: v[start : start + batch_size] for k, v in inputs.items()}
            tensors, present = self.tensors(chunk)
            parts.append(self.model(tensors, present))

        def cat(name: str) -> torch.Tensor | None:
            values = [getattr(p, name) for p in parts]
            return None if values[0] is None else torch.cat(values)

        return RecognizerOutput(
            cat("scores"), cat("modality_logits"), cat("llr"), cat("attention"), cat("null")
        )

    def save(self, path: str | Path) -> Path:
        """Write the checkpoint atomically: a failed write keeps the file ``path`` held."""
        path = Path(path)
        document = {
            "format": CHECKPOINT_FORMAT,
            "kind": self.kind,
            "config": self.config.to_dict(),
            "streams": [
                {"id": s.stream_id, "channels": s.channels, "rate_hz": r}
                for s, r in zip(self.model.streams, self.rates_hz, strict=True)
            ],
            "classes": self.classes,
            "normalisation": self.standardiser.to_dict(),
            "window": {
                "length_s": self.window.length_s,
                "step_s": self.window.step_s,
                "threshold": self.window.threshold,
            },
            "info": self.info,
            "state_dict": self.model.state_dict(),
        }
        with atomic_path(path) as temporary:
            torch.save(document, temporary)
        return path

    @classmethod
    def load(cls, path: str | Path) -> Recognizer:
        path = Path(path)
        if not path.is_file():
            raise CheckpointError(f"checkpoint not found: {path}")
        with path.open("rb") as handle:
            head = handle.read(4)
        if not head.startswith((b"PK\x03\x04", b"\x80")):  # torch's zip archive, or a pickle
            raise CheckpointError(
                f"{path}: not a checkpoint ({_what_file(path)}); a checkpoint is the "
                "checkpoint.pt that simgesture train writes"
            )
        try:
            data = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as error:  # torch raises many kinds for a bad file
            first = str(error).strip().splitlines()[0] if str(error).strip() else type(error)
            raise CheckpointError(
                f"{path}: a damaged or truncated checkpoint ({first}); train or copy it again"
            ) from None
        if not isinstance(data, dict) or data.get("format") != CHECKPOINT_FORMAT:
            raise CheckpointError(f"{path}: not a {CHECKPOINT_FORMAT} checkpoint")
        kind = data.get("kind", DEEP)
        if kind not in KINDS:
            raise CheckpointError(
                f"{path}: unknown kind {kind!r} (expected one of {sorted(KINDS)})"
            )
        try:
            streams = data["streams"]
            recognizer = cls.create(
                [s["id"] for s in streams],
                [int(s["channels"]) for s in streams],
                [float(s["rate_hz"]) for s in streams],
                list(data["classes"]),
                KINDS[kind].from_dict(data["config"]),
                Standardiser.from_dict(data["normalisation"]),
                WindowSettings(**data["window"]),
            )
            recognizer.model.load_state_dict(data["state_dict"])
        except (KeyError, TypeError, ValueError, RuntimeError) as error:
            raise CheckpointError(f"{path}: damaged checkpoint ({error})") from None
        recognizer.info = dict(data.get("info", {}))
        recognizer.model.eval()
        return recognizer
