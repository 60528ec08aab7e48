"""Reading datasets in the on-disk *recorded* format (``dataset.toml`` + CSV, specified in
docs/recorded-format.md).

Public API: ``read_manifest``, ``discover_sessions``, ``read_raw_session``, ``read_session``,
``read_dataset``, ``RecordedFormatError``, and (from ``synchronise`` and ``claps``, re-exported)
``synchronise`` and ``find_clap_bursts``.

This module finds the sessions and reads them whole; the files are read by ``manifest``
(``dataset.toml``), ``device_csv`` (``<device>.csv``) and ``labels`` (``labels.csv`` or
``labels.json``).

Conventions
- Errors: every rejection is a ``RecordedFormatError`` whose message starts with the file's path
  relative to the dataset root, then ``:line`` where one applies (1-based file line; the header is
  line 1), then the problem: ``P01/S1/watch_left.csv:1234: column 'accelerationX': 'abc' is not
  a number``.
- Synchronisation, the resampling grid, the timing limits (``rate_tolerance``, ``max_gap_s``),
  repairs and the recording span: see ``synchronise``; clap detection and anchoring: see
  ``claps``.
- Bad sessions: ``read_dataset(..., skip_bad_sessions=True)`` leaves out each session it would
  reject and keeps the message in ``Dataset.skipped``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from simgesture.streams.claps import find_clap_bursts

# MAX_MAGNITUDE and LABELS_HEADER stay importable from here, as before the reader was split.
from simgesture.streams.device_csv import MAX_MAGNITUDE as MAX_MAGNITUDE
from simgesture.streams.device_csv import read_device_csv
from simgesture.streams.errors import RecordedFormatError
from simgesture.streams.errors import fail as _fail
from simgesture.streams.labels import LABEL_FILES, check_labels, labels_file, read_labels
from simgesture.streams.labels import LABELS_HEADER as LABELS_HEADER
from simgesture.streams.manifest import MANIFEST_FILE, read_manifest
from simgesture.streams.synchronise import check_inside, common_span, synchronise
from simgesture.streams.text_files import PathLike
from simgesture.streams.types import (
    Dataset,
    DeviceRecording,
    DeviceSpec,
    Manifest,
    RawSession,
    Session,
)

__all__ = [
    "RecordedFormatError",
    "discover_sessions",
    "find_clap_bursts",
    "read_dataset",
    "read_manifest",
    "read_raw_session",
    "read_session",
    "synchronise",
]


# --------------------------------------------------------------------------------------------
# Sessions


def discover_sessions(root: PathLike, manifest: Manifest) -> list[tuple[str, str]]:
    """``(participant, session)`` of every ``<p>/<s>/`` folder holding a labels file, sorted,
    without the manifest's ``exclude``; hidden folders are skipped."""
    base = Path(root)
    if not base.is_dir():
        raise _fail(str(root), "dataset folder not found")
    found = []
    for participant in sorted(p for p in base.iterdir() if p.is_dir()):
        if participant.name.startswith("."):
            continue
        for session in sorted(s for s in participant.iterdir() if s.is_dir()):
            if session.name.startswith("."):
                continue
            if any((session / name).is_file() for name in LABEL_FILES):
                found.append((participant.name, session.name))
    excluded = set(manifest.exclude)
    unknown = [item for item in manifest.exclude if tuple(item.split("/")) not in found]
    if unknown:
        raise _fail(
            MANIFEST_FILE,
            f"exclude entry {unknown[0]!r} names no session (no "
            f"folder {unknown[0]}/ with a labels file)",
        )
    return [(p, s) for p, s in found if f"{p}/{s}" not in excluded]


def read_raw_session(
    root: PathLike, manifest: Manifest, participant: str, session: str
) -> RawSession:
    """Read one session as stored: every device file and the labels, validated."""
    key = f"{participant}/{session}"
    folder = Path(root) / participant / session
    if not folder.is_dir():
        raise _fail(key, "no such session folder")
    recordings = {}
    for device in manifest.devices:
        path, where = folder / f"{device.name}.csv", f"{key}/{device.name}.csv"
        recordings[device.name] = read_device_csv(path, where, device)
    items = read_labels(folder, key)
    labels = check_labels(items, manifest)
    if manifest.sync_method == "none":
        spans = [(r.time[0], r.time[-1], d.rate_hz) for d, r in _pairs(manifest, recordings)]
        check_inside(items, *common_span(spans))
    return RawSession(participant, session, recordings, labels)


def _pairs(
    manifest: Manifest, recordings: Mapping[str, DeviceRecording]
) -> list[tuple[DeviceSpec, DeviceRecording]]:
    return [(d, recordings[d.name]) for d in manifest.devices]


# --------------------------------------------------------------------------------------------
# Whole sessions and datasets


def read_session(
    root: PathLike,
    manifest: Manifest,
    participant: str,
    session: str,
    max_gap_s: float | None = None,
    *,
    rate_tolerance: float | None = None,
) -> Session:
    """Read one session and synchronise it; ``max_gap_s`` and ``rate_tolerance`` override the
    manifest's timing limits (None: the manifest's)."""
    raw = read_raw_session(root, manifest, participant, session)
    _, labels_where = labels_file(Path(root) / participant / session, raw.key)
    return synchronise(
        raw, manifest, max_gap_s, rate_tolerance=rate_tolerance, labels_file=labels_where
    )


def read_dataset(
    root: PathLike,
    max_gap_s: float | None = None,
    progress: Callable[[int, int, str], None] | None = None,
    *,
    rate_tolerance: float | None = None,
    skip_bad_sessions: bool = False,
    sessions: Sequence[str] | None = None,
    manifest: Manifest | None = None,
) -> Dataset:
    """Read the manifest (unless the caller has, ``manifest``) and every discovered session
    (or only ``sessions``, keys such as ``P01/S1``, in dataset order); ``progress(done,
    total, key)`` after each.

    ``max_gap_s`` and ``rate_tolerance`` override the manifest's timing limits. With
    ``skip_bad_sessions`` a session the reader rejects is left out and its error message kept in
    ``Dataset.skipped``; when that leaves none, the dataset is rejected."""
    manifest = manifest or read_manifest(root)
    keys = discover_sessions(root, manifest)
    if sessions is not None:
        unknown = sorted(set(sessions) - {f"{p}/{s}" for p, s in keys})
        if unknown:
            raise _fail(str(root), f"no session(s) {', '.join(unknown)} in the dataset")
        keys = [(p, s) for p, s in keys if f"{p}/{s}" in sessions]
    read, skipped = [], []
    for done, (participant, session) in enumerate(keys, start=1):
        try:
            read.append(
                read_session(
                    root, manifest, participant, session, max_gap_s, rate_tolerance=rate_tolerance
                )
            )
        except RecordedFormatError as error:
            if not skip_bad_sessions:
                raise
            skipped.append(str(error))
        if progress is not None:
            progress(done, len(keys), f"{participant}/{session}")
    if keys and not read:
        raise _fail(
            str(root),
            f"every session ({len(keys)}) was rejected and skipped; the first: {skipped[0]}",
        )
    return Dataset(manifest=manifest, sessions=tuple(read), root=str(root), skipped=tuple(skipped))
