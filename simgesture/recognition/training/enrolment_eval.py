"""Enrolment measured offline: per held-out person, the first trials of each class adapt the
recogniser (``enrolment.enrol``), the rest are scored, with and without the adaptation.

Per person: window macro F1 over the scored gesture windows (as ``train`` reports it) and
per-trial accuracy of accumulated evidence over the scored segments, both ways; whether the
guard kept the adaptation, and its CPU time.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from simgesture.atomic import save_figure, write_csv
from simgesture.jsonio import write_json
from simgesture.recognition.data.segments import (
    NO_SEGMENT,
    SegmentTable,
    session_segments,
    window_and_trial_figures,
    window_segments,
)
from simgesture.recognition.data.windows import GESTURE, Windows, session_windows
from simgesture.recognition.model.checkpoint import Recognizer
from simgesture.recognition.training.enrolment import (
    DEFAULT_ENROL,
    MIN_TRIALS,
    EnrolSettings,
    enrol,
    enrolment_labels,
)
from simgesture.streams.types import Dataset, Manifest, Session

COLUMNS = (
    "participant",
    "enrolment_trials",
    "enrolment_windows",
    "accepted",
    "heldout_loss_before",
    "heldout_loss_after",
    "scored_windows",
    "scored_trials",
    "macro_f1_without",
    "macro_f1_with",
    "evidence_accuracy_without",
    "evidence_accuracy_with",
    "enrol_seconds",
)


def enrolment_cut(table: SegmentTable, trials: int) -> int:
    """How many of a person's segments (in session and time order) enrolment takes: up to the
    one that completes ``trials`` of every class performed more than ``trials`` times (so
    each such class keeps a trial to score)."""
    labels, counts = np.unique(table.labels, return_counts=True)
    wanted = set(labels[counts > trials].tolist())
    if not wanted:
        raise ValueError(f"no class was performed more than {trials} times: nothing to score")
    seen: dict[int, int] = {}
    for i, label in enumerate(table.labels):
        seen[int(label)] = seen.get(int(label), 0) + 1
        if all(seen.get(c, 0) >= trials for c in wanted):
            return i + 1
    raise AssertionError("unreachable: every wanted class has more than `trials` segments")


def split_person(
    sessions: list[Session], windows: list[Windows], classes: list[str], trials: int
) -> tuple[Windows, SegmentTable, Windows, SegmentTable]:
    """A person's windows and trials, split at the enrolment cut: (enrolment windows, their
    trials, scored windows, scored trials). Enrolment takes the first ``trials`` trials of
    each class and the Null windows before the cut; the other trials before the cut, and
    windows that straddle it, are in neither."""
    table = session_segments(sessions, classes)
    cut = enrolment_cut(table, trials)
    cut_key, cut_time = table.keys[cut - 1], table.ends[cut - 1]
    taken = np.zeros(len(table), bool)
    for label in np.unique(table.labels[:cut]):
        first = np.flatnonzero(table.labels[:cut] == label)[:trials]
        taken[first] = len(first) == trials  # a class with fewer before the cut is not enrolled
    cut_session = [s.key for s in sessions].index(cut_key)
    everything = Windows.concatenate(windows)
    session_index = np.concatenate([np.full(len(w), i) for i, w in enumerate(windows)])
    before = (session_index < cut_session) | (
        (session_index == cut_session) & (everything.starts + everything.length_s <= cut_time)
    )
    after = (session_index > cut_session) | (
        (session_index == cut_session) & (everything.starts >= cut_time)
    )
    segment = window_segments(everything, table)
    enrolled = before & np.where(segment == NO_SEGMENT, everything.kinds != GESTURE, taken[segment])
    index = np.arange(len(table))
    return (
        everything.select(enrolled),
        _rows(table, index[taken]),
        everything.select(after),
        _rows(table, index[cut:]),
    )


def _rows(table: SegmentTable, index: np.ndarray) -> SegmentTable:
    return SegmentTable(
        table.keys[index], table.starts[index], table.ends[index], table.labels[index]
    )


def _figures(recognizer: Recognizer, windows: Windows, table: SegmentTable, classes: list[str]):
    """Window macro F1 and per-trial evidence accuracy of ``recognizer`` on ``windows``, in the
    dataset's class order ``classes`` (the recogniser's outputs mapped by name)."""
    output = recognizer.classify(windows.inputs)
    to_dataset = np.array([classes.index(c) for c in recognizer.classes])
    scores = np.full((len(windows), len(classes)), -np.inf)
    scores[:, to_dataset] = output.scores.numpy()
    scores = np.where(np.isfinite(scores), scores, -1e9)  # classes the recogniser lacks
    return window_and_trial_figures(scores, windows, table, len(classes))


def evaluate_person(
    recognizer: Recognizer,
    sessions: list[Session],
    manifest: Manifest,
    trials: int,
    settings: EnrolSettings,
) -> dict[str, Any]:
    """One person's row of ``COLUMNS``."""
    classes = list(manifest.classes)
    windows = [
        session_windows(s, manifest, recognizer.stream_ids, recognizer.window) for s in sessions
    ]
    enrol_windows, enrol_table, scored, scored_table = split_person(
        sessions, windows, classes, trials
    )
    labelled = enrolment_labels(recognizer, enrol_windows, classes)
    in_model = [recognizer.classes.index(classes[label]) for label in enrol_table.labels]
    model_table = SegmentTable(
        enrol_table.keys, enrol_table.starts, enrol_table.ends, np.array(in_model, int)
    )
    outcome = enrol(recognizer, labelled, model_table, settings)
    f1_without, accuracy_without, scored_trials = _figures(
        recognizer, scored, scored_table, classes
    )
    f1_with, accuracy_with, _ = _figures(outcome.recognizer, scored, scored_table, classes)
    return {
        "participant": sessions[0].participant,
        "enrolment_trials": len(enrol_table),
        "enrolment_windows": outcome.windows,
        "accepted": outcome.accepted,
        "heldout_loss_before": outcome.heldout_loss_before,
        "heldout_loss_after": outcome.heldout_loss_after,
        "scored_windows": len(scored),
        "scored_trials": scored_trials,
        "macro_f1_without": f1_without,
        "macro_f1_with": f1_with,
        "evidence_accuracy_without": accuracy_without,
        "evidence_accuracy_with": accuracy_with,
        "enrol_seconds": outcome.seconds,
    }


def evaluate_enrolment(
    recognizer: Recognizer,
    dataset: Dataset,
    participants: list[str],
    trials: int,
    settings: EnrolSettings = DEFAULT_ENROL,
    progress: Callable[[str], None] | None = None,
) -> list[dict[str, Any]]:
    """A row of ``COLUMNS`` per person of ``participants``."""
    if trials < MIN_TRIALS:
        raise ValueError(
            f"enrolment needs at least {MIN_TRIALS} trials per class (the guard cross-fits "
            f"on two halves), got {trials}"
        )
    rows = []
    for i, person in enumerate(participants, start=1):
        sessions = [s for s in dataset.sessions if s.participant == person]
        if not sessions:
            raise ValueError(f"participant {person}: not in the dataset")
        try:
            rows.append(evaluate_person(recognizer, sessions, dataset.manifest, trials, settings))
        except ValueError as error:
            raise ValueError(f"participant {person}: {error}") from None
        if progress is not None:
            row = rows[-1]
            progress(
                f"[{i}/{len(participants)}] {person}: macro F1 {row['macro_f1_without']:.3f} -> "
                f"{row['macro_f1_with']:.3f}{'' if row['accepted'] else ' (kept)'}"
            )
    return rows


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Mean and worst person, both ways, and how many adaptations the guard kept."""
    out: dict[str, Any] = {"participants": len(rows), "accepted": sum(r["accepted"] for r in rows)}
    for figure in ("macro_f1", "evidence_accuracy"):
        for way in ("without", "with"):
            values = np.array([r[f"{figure}_{way}"] for r in rows], float)
            out[f"{figure}_{way}_mean"] = float(np.nanmean(values))
            out[f"{figure}_{way}_worst"] = float(np.nanmin(values))
    out["worse_after"] = sum(r["macro_f1_with"] < r["macro_f1_without"] - 1e-9 for r in rows)
    out["enrol_seconds_max"] = max(r["enrol_seconds"] for r in rows)
    return out


def write_enrolment(out: str | Path, rows: list[dict[str, Any]], trials: int) -> dict[str, Any]:
    """``enrolment.csv`` (a row per person), ``enrolment.json`` (the summary) and
    ``enrolment.png`` (each person's macro F1 without and with) under ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    out = Path(out)
    write_csv(out / "enrolment.csv", [list(COLUMNS), *([r[c] for c in COLUMNS] for r in rows)])
    summary = {"trials_per_class": trials, **summarise(rows)}
    write_json(out / "enrolment.json", summary)
    ordered = sorted(rows, key=lambda r: r["macro_f1_without"])
    figure, axes = plt.subplots(figsize=(max(4.0, 0.45 * len(rows) + 1.5), 3.2))
    x = np.arange(len(ordered))
    without = [r["macro_f1_without"] for r in ordered]
    with_ = [r["macro_f1_with"] for r in ordered]
    axes.vlines(x, without, with_, color="0.7")
    axes.scatter(x, without, label="without enrolment", color="tab:gray")
    axes.scatter(x, with_, label=f"with enrolment ({trials} trials per class)", color="tab:blue")
    axes.set_xticks(x, [r["participant"] for r in ordered], rotation=60, fontsize=7)
    axes.set_ylabel("window macro F1")
    axes.set_title("Each held-out person, without and with enrolment")
    axes.legend(fontsize=7)
    figure.tight_layout()
    save_figure(figure, out / "enrolment.png", dpi=120)
    plt.close(figure)
    print(
        f"enrolment: {summary['participants']} people, macro F1 mean "
        f"{summary['macro_f1_without_mean']:.3f} -> {summary['macro_f1_with_mean']:.3f}, worst "
        f"{summary['macro_f1_without_worst']:.3f} -> {summary['macro_f1_with_worst']:.3f}",
        file=sys.stderr,
    )
    return summary
