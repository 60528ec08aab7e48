"""What a cross-validated run is asked to do (``ExperimentSpec``), and the settings its results
depend on."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from simgesture.recognition.data.windows import WindowSettings
from simgesture.recognition.model.config import AnyConfig, BaselineConfig, ModelConfig
from simgesture.recognition.training.fit import TrainSettings


@dataclass
class ExperimentSpec:
    split: str = "lopo"
    test: list[str] | None = None
    config: AnyConfig = field(default_factory=ModelConfig)
    config_name: str = "compact"
    modalities: str | None = None
    window: WindowSettings = field(default_factory=WindowSettings)
    train: TrainSettings = field(default_factory=TrainSettings)
    folds: list[str] | None = None  # run only these folds (by name)
    participants: list[str] | None = None  # use only these participants' sessions
    validation_participants: int = 1  # with ``test``: how many others validate
    enrol_trials: int = 0  # > 0: per test person, with and without enrolment on K trials
    floor: str = "off"  # "choose", "auto" (choose on small data) or "off": see chooses_floor


SMALL_DATA_PEOPLE = 5  # training participants at or below which ``floor="auto"`` chooses


def chooses_floor(spec: ExperimentSpec, training_people: int) -> bool:
    """Whether a fold also fits the baseline and keeps whichever decides the validation
    trials better (the baseline on a tie): ``floor`` "choose", or "auto" on small data (at most
    ``SMALL_DATA_PEOPLE`` training participants); never when the baseline is what is trained."""
    if isinstance(spec.config, BaselineConfig) or spec.floor == "off":
        return False
    return spec.floor == "choose" or training_people <= SMALL_DATA_PEOPLE


def run_settings(spec: ExperimentSpec) -> dict[str, Any]:
    """The training settings a run's results depend on (the device is not one of them)."""
    settings = dataclasses.asdict(spec.train)
    settings.pop("device")
    settings["betas"] = list(settings["betas"])
    return settings


def summary_header(spec: ExperimentSpec, stream_ids: list[str]) -> dict[str, Any]:
    """What a run was: split, recogniser, streams, windows and training settings."""
    return {
        "split": spec.split if not spec.test else "explicit",
        "config": spec.config_name,
        "fusion": spec.config.fusion,
        "null_class": bool(getattr(spec.config, "null_class", False)),
        "modalities": stream_ids,
        "window": {
            "length_s": spec.window.length_s,
            "step_s": spec.window.step_s,
            "threshold": spec.window.threshold,
        },
        "train": run_settings(spec),
    }
