"""Threshold voting, windows and folds."""

import numpy as np
import pytest

from simgesture.recognition.data.splits import explicit_fold, lopo_folds, loso_folds
from simgesture.recognition.data.windows import (
    GESTURE,
    NULL,
    SYNC,
    WindowSettings,
    session_windows,
    vote,
)
from simgesture.recognition.training.folds import resolve_modalities
from simgesture.streams.devices import standard_manifest
from simgesture.streams.types import Segment, Session, Stream

MANIFEST = standard_manifest()
SEGMENTS = (
    Segment(0.0, 1.0, "Clap"),
    Segment(1.0, 2.0, "Null"),
    Segment(2.0, 6.0, "Brake"),
    Segment(6.0, 6.5, "Null"),
    Segment(6.5, 8.0, "Up"),
    Segment(8.0, 9.9, "Down"),
)


@pytest.mark.parametrize(
    "start, label, kind",
    [
        (2.0, "Brake", GESTURE),  # fully inside
        (3.0, "Brake", GESTURE),  # 3.0-6.0 inside
        (4.0, "Null", NULL),  # Brake covers 2 s of 3: below 0.75
        (1.25, "Brake", GESTURE),  # Brake covers exactly 2.25 s: at the threshold
        (3.76, "Null", NULL),  # Brake covers 2.24 s: just below
        (6.5, "Null", NULL),  # Up 1.5 s and Down 1.5 s: neither reaches 0.75
        (0.0, "Null", SYNC),  # touches the clap segment
    ],
)
def test_threshold_voting_labels_hand_made_windows(start, label, kind):
    got_label, got_kind = vote(start, start + 3.0, SEGMENTS, MANIFEST, 0.75)
    names = [*MANIFEST.classes, "Null"]
    assert (names[got_label], got_kind) == (label, kind)


def test_windows_have_fixed_lengths_per_stream_and_sit_on_the_step_grid():
    rng = np.random.default_rng(0)
    streams = {
        "watch_left.acc": Stream(
            "watch_left.acc", 0.0, 100.0, rng.normal(size=(1000, 3)), ("x", "y", "z")
        ),
        "glove_left.capa": Stream(
            "glove_left.capa", 0.02, 50.0, rng.normal(size=(500, 4)), ("a", "b", "c", "d")
        ),
    }
    session = Session("P01", "S1", streams, SEGMENTS)
    windows = session_windows(session, MANIFEST, list(streams), WindowSettings())
    assert windows.inputs["watch_left.acc"].shape[1:] == (300, 3)
    assert windows.inputs["glove_left.capa"].shape[1:] == (150, 4)
    assert np.allclose(windows.starts, np.arange(1.0, 8.0))  # glove starts at 0.02
    # The window at 2 s is Brake and holds exactly the samples from 2 s on.
    i = int(np.flatnonzero(windows.starts == 2.0)[0])
    assert windows.labels[i] == MANIFEST.classes.index("Brake")
    assert np.array_equal(
        windows.inputs["watch_left.acc"][i],
        streams["watch_left.acc"].values[200:500].astype(np.float32),
    )


def test_windows_record_every_class_performed_inside_them():
    rng = np.random.default_rng(0)
    streams = {
        "watch_left.acc": Stream(
            "watch_left.acc", 0.0, 100.0, rng.normal(size=(1000, 3)), ("x", "y", "z")
        )
    }
    windows = session_windows(
        Session("P01", "S1", streams, SEGMENTS), MANIFEST, list(streams), WindowSettings()
    )
    for name, start, end in (("Brake", 2.0, 6.0), ("Up", 6.5, 8.0), ("Down", 8.0, 9.9)):
        inside = (windows.starts < end) & (windows.starts + 3.0 > start)
        assert np.array_equal(windows.touches[:, MANIFEST.classes.index(name)], inside)
    others = [c for c in MANIFEST.classes if c not in ("Brake", "Up", "Down")]
    assert not windows.touches[:, [MANIFEST.classes.index(c) for c in others]].any()
    kept = windows.select(windows.starts >= 5.0)
    assert np.array_equal(kept.touches, windows.touches[windows.starts >= 5.0])


KEYS = [f"P0{p}/S{s}" for p in range(1, 5) for s in range(1, 4)]


def people(keys):
    return {k.split("/")[0] for k in keys}


def test_folds_never_share_a_session_between_train_validation_and_test():
    for folds in (loso_folds(KEYS), lopo_folds(KEYS), explicit_fold(KEYS, ["P02", "P04"])):
        for fold in folds:
            parts = [set(fold.train), set(fold.validation), set(fold.test)]
            assert all(parts) and sum(map(len, parts)) == len(KEYS)
            assert not (parts[0] & parts[1] or parts[0] & parts[2] or parts[1] & parts[2])
    for fold in lopo_folds(KEYS):
        assert len(people(fold.test)) == 1
        assert not people(fold.test) & people(fold.train)
        assert not people(fold.validation) & people(fold.train)


def test_folds_are_deterministic_and_cover_every_session_once():
    assert loso_folds(list(reversed(KEYS))) == loso_folds(KEYS)
    assert sorted(k for f in loso_folds(KEYS) for k in f.test) == sorted(KEYS)
    assert sorted(k for f in lopo_folds(KEYS) for k in f.test) == sorted(KEYS)


def test_explicit_split_rejects_unknown_participants():
    with pytest.raises(ValueError, match="P09"):
        explicit_fold(KEYS, ["P09"])


def test_modalities_resolve_stream_ids_and_sensor_kinds():
    assert resolve_modalities(MANIFEST, "acc") == ["watch_left.acc", "watch_right.acc"]
    assert resolve_modalities(MANIFEST, "capa,watch_left.gyro") == [
        "watch_left.gyro",
        "glove_left.capa",
        "glove_right.capa",
    ]
    assert len(resolve_modalities(MANIFEST, None)) == 8
    with pytest.raises(ValueError, match="'magnetometer'"):
        resolve_modalities(MANIFEST, "acc,magnetometer")
