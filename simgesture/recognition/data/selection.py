"""Choosing what of a dataset to use: the streams a recogniser needs, and sessions named by
key (``P01/S1``) or by participant (``P01``: all of theirs)."""

from __future__ import annotations

from collections.abc import Sequence

from simgesture.streams.types import Manifest


def check_streams(needed: Sequence[str], manifest: Manifest) -> None:
    """A dataset must provide every stream a recogniser reads (``needed``)."""
    missing = [s for s in needed if s not in manifest.stream_ids]
    if missing:
        raise ValueError(
            f"the dataset lacks the checkpoint's stream(s) {', '.join(missing)} "
            f"(dataset streams: {', '.join(manifest.stream_ids)})"
        )


def check_sessions(available: Sequence[str], wanted: Sequence[str] | None) -> list[str]:
    """The wanted session keys ("P01/S1"), in dataset order; all when ``wanted`` is None."""
    if wanted is None:
        return list(available)
    unknown = [k for k in wanted if k not in available]
    if unknown:
        raise ValueError(
            f"unknown session(s) {', '.join(unknown)} (the dataset has: {', '.join(available)})"
        )
    if not wanted:
        raise ValueError("no sessions chosen")
    return [k for k in available if k in wanted]


def session_keys(available: Sequence[str], items: Sequence[str] | None) -> list[str]:
    """The sessions ``items`` name, in dataset order: a key (``P01/S1``) names one, a
    participant id (``P01``) all of theirs; None names every session."""
    if items is None:
        return list(available)
    wanted = [
        key
        for item in items
        for key in (
            [item] if "/" in item else [k for k in available if k.startswith(item + "/")] or [item]
        )
    ]
    return check_sessions(available, wanted)
