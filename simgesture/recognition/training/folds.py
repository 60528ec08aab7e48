"""A run's folds: which participants and streams it uses, which sessions train, validate and
test each fold, their windows, and what each fold's checkpoint records it was made from."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import torch

from simgesture.provenance import code_version, command
from simgesture.recognition.data.splits import Fold, explicit_fold, lopo_folds, loso_folds
from simgesture.recognition.data.windows import Windows, WindowSettings, session_windows
from simgesture.recognition.training.spec import ExperimentSpec
from simgesture.streams.types import Dataset, Manifest, modality_of


def resolve_modalities(manifest: Manifest, spec: str | None) -> list[str]:
    """Stream ids from ``watch_left.acc,gyro`` style specs: a stream id, or a sensor kind
    (``acc`` = every device's acc). None means every stream of the manifest."""
    available = list(manifest.stream_ids)
    if not spec:
        return available
    chosen: list[str] = []
    for item in (part.strip() for part in spec.split(",")):
        if not item:
            continue
        matches = [s for s in available if s == item or modality_of(s) == item]
        if not matches:
            raise ValueError(
                f"--modalities: {item!r} is neither a stream id nor a sensor kind "
                f"of this dataset (streams: {', '.join(available)})"
            )
        chosen.extend(m for m in matches if m not in chosen)
    return [s for s in available if s in chosen]  # manifest order


def make_folds(
    keys: list[str], split: str, test: list[str] | None, validation_participants: int = 1
) -> list[Fold]:
    if test:
        return explicit_fold(keys, test, validation_participants)
    if split == "loso":
        return loso_folds(keys)
    if split == "lopo":
        return lopo_folds(keys)
    raise ValueError(f"--split must be loso or lopo (or give --test), got {split!r}")


def select_folds(folds: list[Fold], names: list[str] | None) -> list[Fold]:
    """The folds named (all for None or none named), in split order; a name that is no
    fold's is an error listing the folds there are."""
    if not names:
        return folds
    unknown = [n for n in names if n not in {f.name for f in folds}]
    if unknown:
        raise ValueError(
            f"--folds: no fold {', '.join(map(repr, unknown))}; the folds are "
            f"{', '.join(f.name for f in folds)}"
        )
    return [f for f in folds if f.name in names]


def select_participants(dataset: Dataset, participants: list[str] | None) -> Dataset:
    """The dataset restricted to ``participants`` (all of it for None)."""
    if not participants:
        return dataset
    have = sorted({s.participant for s in dataset.sessions})
    unknown = sorted(set(participants) - set(have))
    if unknown:
        raise ValueError(
            f"--participants: {', '.join(unknown)} not in the dataset (have {', '.join(have)})"
        )
    chosen = tuple(s for s in dataset.sessions if s.participant in participants)
    return dataclasses.replace(dataset, sessions=chosen)


def with_skipped(problem: str, dataset: Dataset) -> str:
    """``problem``, and the sessions the reader left out, which may be its cause."""
    if not dataset.skipped:
        return problem
    shown = "; ".join(dataset.skipped[:3]) + ("; ..." if len(dataset.skipped) > 3 else "")
    return (
        f"{problem} ({len(dataset.skipped)} session(s) were left out by --skip-bad-sessions: "
        f"{shown})"
    )


def dataset_windows(
    dataset: Dataset, stream_ids: list[str], window: WindowSettings
) -> dict[str, Windows]:
    return {
        s.key: session_windows(s, dataset.manifest, stream_ids, window) for s in dataset.sessions
    }


def fold_provenance(dataset: Dataset, fold: Fold, spec: ExperimentSpec) -> dict[str, Any]:
    """What a fold's checkpoint was made from: who trained, validated and tested it, the data
    and how it was made, the command, the seed and the code."""

    return {
        "participants": {
            "train": participants_of(fold.train),
            "validation": participants_of(fold.validation),
            "test": participants_of(fold.test),
        },
        "sessions": {
            "train": list(fold.train),
            "validation": list(fold.validation),
            "test": list(fold.test),
        },
        "data": {
            "path": dataset.root,
            "name": dataset.manifest.name,
            **dict(dataset.manifest.provenance),
        },
        "command": command(),
        "seed": spec.train.seed,
        "code": {**code_version(), "torch": str(torch.__version__)},
    }


def participants_of(keys: Sequence[str]) -> list[str]:
    """The participants of session keys (``P01/S1`` → ``P01``), sorted."""
    return sorted({key.split("/")[0] for key in keys})


def planned_folds(dataset: Dataset, spec: ExperimentSpec) -> tuple[Dataset, list[Fold]]:
    """The dataset restricted to the spec's participants, and the folds the spec runs on it;
    an error names the sessions the reader skipped, which may be its cause."""
    try:
        dataset = select_participants(dataset, spec.participants)
        keys = sorted(s.key for s in dataset.sessions)
        folds = make_folds(keys, spec.split, spec.test, spec.validation_participants)
        return dataset, select_folds(folds, spec.folds)
    except ValueError as error:
        raise ValueError(with_skipped(str(error), dataset)) from None
