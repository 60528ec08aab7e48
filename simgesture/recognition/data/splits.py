"""Deterministic cross-validation folds over whole sessions or participants.

Validation data (for early stopping) are always whole held-out sessions or participants from
the training side, never windows that overlap training windows.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Fold:
    name: str
    train: tuple[str, ...]  # session keys "P01/S1"
    validation: tuple[str, ...]
    test: tuple[str, ...]


def _participant(key: str) -> str:
    return key.split("/", 1)[0]


def loso_folds(keys: list[str], validation_fraction: float = 0.1) -> list[Fold]:
    """Leave one session out; validation: the next sessions after it, in sorted order."""
    keys = sorted(keys)
    if len(keys) < 3:
        raise ValueError(f"LOSO needs at least 3 sessions, found {len(keys)}")
    folds = []
    count = max(1, round(validation_fraction * (len(keys) - 1)))
    for i, test in enumerate(keys):
        validation = tuple(keys[(i + j) % len(keys)] for j in range(1, count + 1))
        train = tuple(k for k in keys if k != test and k not in validation)
        folds.append(Fold(test.replace("/", "_"), train, validation, (test,)))
    return folds


def lopo_folds(keys: list[str]) -> list[Fold]:
    """Leave one participant out; validation: all sessions of the next participant."""
    keys = sorted(keys)
    people = sorted({_participant(k) for k in keys})
    if len(people) < 3:
        raise ValueError(f"LOPO needs at least 3 participants, found {len(people)}")
    folds = []
    for i, person in enumerate(people):
        held = people[(i + 1) % len(people)]
        test = tuple(k for k in keys if _participant(k) == person)
        validation = tuple(k for k in keys if _participant(k) == held)
        train = tuple(k for k in keys if _participant(k) not in (person, held))
        folds.append(Fold(person, train, validation, test))
    return folds


def explicit_fold(
    keys: list[str], test_participants: list[str], validation_participants: int = 1
) -> list[Fold]:
    """One fold testing on the named participants; validation: the first
    ``validation_participants`` other participants."""
    keys = sorted(keys)
    people = sorted({_participant(k) for k in keys})
    unknown = sorted(set(test_participants) - set(people))
    if unknown:
        raise ValueError(
            f"--test names participants not in the dataset: {', '.join(unknown)} "
            f"(have {', '.join(people)})"
        )
    rest = [p for p in people if p not in test_participants]
    if validation_participants < 1:
        raise ValueError(
            f"--validation-participants must be at least 1, got {validation_participants}"
        )
    if len(rest) < validation_participants + 1:
        raise ValueError(
            f"--test must leave at least {validation_participants + 1} "
            "participants for training and validation"
        )
    held = rest[:validation_participants]
    test = tuple(k for k in keys if _participant(k) in test_participants)
    validation = tuple(k for k in keys if _participant(k) in held)
    train = tuple(k for k in keys if _participant(k) not in (*test_participants, *held))
    return [Fold("test_" + "_".join(test_participants), train, validation, test)]
