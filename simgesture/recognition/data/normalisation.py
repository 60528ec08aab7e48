"""Per-stream standardisation, fitted on training sessions only and stored with the model."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simgesture.streams.types import Session


@dataclass(frozen=True)
class Standardiser:
    """Channel means and standard deviations per stream id."""

    mean: dict[str, np.ndarray]
    std: dict[str, np.ndarray]

    @classmethod
    def fit(cls, sessions: list[Session], stream_ids: list[str]) -> Standardiser:
        mean, std = {}, {}
        for sid in stream_ids:
            values = np.concatenate([s.streams[sid].values for s in sessions])
            mean[sid] = values.mean(axis=0).astype(np.float32)
            std[sid] = np.maximum(values.std(axis=0), 1e-6).astype(np.float32)
        return cls(mean, std)

    def apply(self, stream_id: str, values: np.ndarray) -> np.ndarray:
        return ((values - self.mean[stream_id]) / self.std[stream_id]).astype(np.float32)

    def to_dict(self) -> dict[str, dict[str, list[float]]]:
        return {
            sid: {"mean": self.mean[sid].tolist(), "std": self.std[sid].tolist()}
            for sid in self.mean
        }

    @classmethod
    def from_dict(cls, data: dict[str, dict[str, list[float]]]) -> Standardiser:
        return cls(
            {k: np.asarray(v["mean"], np.float32) for k, v in data.items()},
            {k: np.asarray(v["std"], np.float32) for k, v in data.items()},
        )
