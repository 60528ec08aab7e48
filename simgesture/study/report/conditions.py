"""What a condition's name says: its recogniser, decision rule and faults, and a short name
to show it by."""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from functools import lru_cache

from simgesture.missions.recognizers import RecognizerKind
from simgesture.streams.faults import NONE
from simgesture.study.plan import FAULTS, Condition


@lru_cache(maxsize=256)
def read_condition(text: str) -> Condition | None:
    """A condition column's value, parsed without looking for its files (a study's checkpoint
    may be gone since); None for one this version cannot read."""
    try:
        return Condition.parse(text, require_files=False)
    except ValueError:
        return None


def short_names(conditions: Iterable[str]) -> dict[str, str]:
    """A name to show for each condition: a file named by its name alone (``model:x.onnx``)
    where no other condition's file has that name; every other condition as it is."""

    def short(text: str) -> str:
        parsed = read_condition(text)
        if parsed is None or parsed.recognizer.path is None:
            return text
        rule = f"+{parsed.rule}" if parsed.rule else ""
        faults = f"{FAULTS}{parsed.faults}" if parsed.faults else ""
        return f"{parsed.recognizer.kind}:{parsed.recognizer.path.name}{rule}{faults}"

    names = {text: short(text) for text in set(conditions)}
    counts = Counter(names.values())
    return {
        text: name if counts[name] == 1 and (name == text or name not in names) else text
        for text, name in names.items()
    }


def nominal_accuracy(condition: str) -> float | None:
    """The accuracy a condition stands for: 1 for the oracle, P for ``accuracy:P`` (under
    any decision rule, ``accuracy:P+evidence``)."""
    parsed = read_condition(condition)
    if parsed is None:
        return None
    if parsed.recognizer.kind == RecognizerKind.ORACLE:
        return 1.0
    if parsed.recognizer.kind == RecognizerKind.ACCURACY:
        return parsed.recognizer.probability
    return None


def is_swap(condition: str) -> bool:
    """Whether a condition is a targeted swap (``swap:A>B@P``)."""
    parsed = read_condition(condition)
    return parsed is not None and parsed.recognizer.kind == RecognizerKind.SWAP


def names_rule(condition: str) -> bool:
    """Whether a condition names its own decision rule (``oracle+evidence``)."""
    parsed = read_condition(condition)
    return parsed is not None and parsed.rule is not None


def fault_axis(condition: str) -> tuple[str, str]:
    """(the recogniser and rule, the fault set) a condition's name stands for: the study
    spells each condition one way, so its name splits where the faults begin."""
    recognizer, _, faults = condition.partition(FAULTS)
    return recognizer, faults or NONE
