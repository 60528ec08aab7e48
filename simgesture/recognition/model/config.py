"""Model configuration: the deep model's dataclass and its two named configs, and the
linear baseline's."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar

FUSIONS = ("llr", "attention")


def _from_dict(cls: type, data: dict[str, Any], what: str, tuples: dict[str, type]) -> Any:
    """``cls`` from a checkpoint's dict: unknown keys refused, the ``tuples`` fields (stored
    as lists) turned back into tuples of their element type."""
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ValueError(f"{what}: unknown keys {unknown}")
    values = dict(data)
    for name, kind in tuples.items():
        if name in values:
            values[name] = tuple(kind(v) for v in values[name])
    return cls(**values)


@dataclass(frozen=True)
class ModelConfig:
    """Sizes of the per-modality encoders and the fusion."""

    width: int = 32  # D: conv channels, GRU hidden size, modality feature size
    kernel: int = 5  # conv kernel along time
    strides: tuple[int, ...] = (1, 2, 1, 2)  # one conv layer each: Conv -> ReLU -> BatchNorm
    gru_layers: int = 2  # stacked GRU over the conv features (the recurrence is written for 2)
    fusion: str = "llr"  # "llr": summed log-likelihood ratios; "attention": across modalities
    attention_width: int = 0  # query/key size of attention fusion; 0 means width
    modality_dropout: float = 0.15  # training only: chance each modality is hidden per window
    # Training only: chance each device (a watch's three streams, a glove) is hidden per
    # window, so that a model also learns to decide when a whole device is lost; hiding
    # slots one by one rarely hides all of a watch's.
    device_dropout: float = 0.0
    # One more output beside the gestures, trained on the windows of no gesture: the model's
    # own Null hypothesis, so rejection need not be read from the gestures' margins alone.
    null_class: bool = True

    def __post_init__(self) -> None:
        if self.fusion not in FUSIONS:
            raise ValueError(f"fusion must be one of {FUSIONS}, got {self.fusion!r}")
        if self.gru_layers != 2:
            raise ValueError("the batched GRU recurrence has exactly 2 layers")
        if self.width < 1 or self.kernel % 2 == 0:
            raise ValueError("width must be positive and kernel odd")
        if not 0.0 <= self.modality_dropout < 1.0:
            raise ValueError("modality_dropout must be in [0, 1)")
        if not 0.0 <= self.device_dropout < 1.0:
            raise ValueError("device_dropout must be in [0, 1)")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ModelConfig:
        # a checkpoint written before the Null class existed has none
        return _from_dict(cls, {"null_class": False, **data}, "model config", {"strides": int})


NAMED_CONFIGS = {
    # As released with the study: D = 256 (14.35 M parameters for eight modalities), no Null.
    "paper": ModelConfig(width=256, null_class=False),
    # The default, ModelConfig(): an eighth of the width, ~2 % of the parameters and FLOPs,
    # and a Null class.
    "compact": ModelConfig(),
}


BASELINE = "baseline"
BASELINE_FUSION = "features"  # one linear classifier over every stream's features


@dataclass(frozen=True)
class BaselineConfig:
    """The linear baseline: per-channel summary features, then multinomial logistic
    regression whose inverse L2 strength C is chosen from ``penalties`` on validation."""

    slices: int = 4  # equal time slices, each giving a mean and a standard deviation
    penalties: tuple[float, ...] = (1e-3, 1e-2, 1e-1, 1.0, 1e1, 1e2)  # the grid of C
    max_iter: int = 2000  # L-BFGS iterations per fit

    # What the checkpoint and the summaries call its fusion: there is none to choose.
    fusion: ClassVar[str] = BASELINE_FUSION

    def __post_init__(self) -> None:
        if self.slices < 1:
            raise ValueError(f"baseline config: slices must be at least 1, got {self.slices}")
        if not self.penalties or any(not c > 0 for c in self.penalties):
            raise ValueError(
                f"baseline config: penalties must be positive values of C, got {self.penalties}"
            )
        if self.max_iter < 1:
            raise ValueError(f"baseline config: max_iter must be at least 1, got {self.max_iter}")

    def features_per_channel(self) -> int:
        return 2 * self.slices + 2  # slice means and standard deviations, window min and max

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> BaselineConfig:
        return _from_dict(cls, data, "baseline config", {"penalties": float})


AnyConfig = ModelConfig | BaselineConfig
CONFIG_NAMES = (*NAMED_CONFIGS, BASELINE)


def named_config(name: str, fusion: str | None = None, null_class: bool | None = None) -> AnyConfig:
    """A named config; ``fusion`` (default llr) and ``null_class`` (default: the config's)
    apply to the deep ones only."""
    if name == BASELINE:
        if fusion is not None and fusion != BASELINE_FUSION:
            raise ValueError(
                f"the baseline has no fusion to choose (got {fusion!r}): it is one "
                "linear classifier over every stream's features"
            )
        if null_class:
            raise ValueError("the baseline has no Null class: it classifies gestures only")
        return BaselineConfig()
    if name not in NAMED_CONFIGS:
        raise ValueError(f"unknown config {name!r}; expected one of {sorted(CONFIG_NAMES)}")
    config = NAMED_CONFIGS[name]
    return dataclasses.replace(
        config,
        fusion=fusion or "llr",
        null_class=config.null_class if null_class is None else null_class,
    )
