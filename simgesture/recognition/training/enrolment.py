"""Enrolment: a few labelled trials of one person adapt the recogniser to that person.

What adapts is the head, the part after the encoders (the per-modality heads and their fusion;
the baseline's linear map): the encoders stay the population's, and the head is fitted to the
person's windows by a few full-batch steps of cross-entropy with an L2 pull toward the
population's weights (L2-SP), so what it knew of everyone else is kept.

A guard cross-fits before anything is kept: the trials are split in two, each half adapts a head
that is scored on the other half, and the adaptation is kept only when that held-out loss falls.
A person who enrols badly (other gestures than prompted, a sensor off) gets the population's
recogniser back, unchanged.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass, replace

import numpy as np
import torch
import torch.nn.functional as F

from simgesture.recognition.data.segments import NO_SEGMENT, SegmentTable, window_segments
from simgesture.recognition.data.windows import GESTURE, NULL, Windows
from simgesture.recognition.model.checkpoint import Recognizer

PARTS = ("heads", "biases")  # every head parameter, or the head's biases alone
MIN_TRIALS = 2  # the guard cross-fits on two halves of the trials


@dataclass(frozen=True)
class EnrolSettings:
    """How a head is fitted to one person's windows."""

    parts: str = "heads"  # what adapts: "heads" (every head parameter) or "biases"
    steps: int = 60  # gradient steps on the person's windows
    learning_rate: float = 0.01  # of those steps
    anchor: float = 0.1  # L2-SP: weight of the squared distance to the population's head
    min_gain: float = 0.0  # the held-out loss (nats per window) must fall by more than this
    min_accuracy: float = 0.5  # and its held-out accuracy on gesture windows reach this

    def __post_init__(self) -> None:
        if self.parts not in PARTS:
            raise ValueError(f"enrolment parts must be one of {PARTS}, got {self.parts!r}")
        if self.steps < 1 or not self.learning_rate > 0 or not self.anchor >= 0:
            raise ValueError(
                "enrolment needs steps >= 1, a positive learning rate and an anchor >= 0, "
                f"got {self.steps}, {self.learning_rate}, {self.anchor}"
            )


DEFAULT_ENROL = EnrolSettings()


@dataclass(frozen=True)
class Enrolment:
    """The outcome of enrolling one person."""

    recognizer: Recognizer  # adapted, or the population's own when the guard refused
    accepted: bool
    windows: int  # labelled enrolment windows used
    heldout_loss_before: float  # cross-fitted: the population's head on each held-out half
    heldout_accuracy_before: float
    heldout_loss_after: float  # the head adapted on the other half
    heldout_accuracy_after: float
    seconds: float  # CPU wall time of the whole enrolment

    def summary(self) -> str:
        verdict = "adapted" if self.accepted else "kept the population's recogniser"
        return (
            f"enrolment: {verdict} ({self.windows} windows; held-out loss "
            f"{self.heldout_loss_before:.3f} -> {self.heldout_loss_after:.3f}, accuracy "
            f"{self.heldout_accuracy_before:.3f} -> {self.heldout_accuracy_after:.3f}; "
            f"{self.seconds:.1f} s)"
        )


def enrolment_labels(recognizer: Recognizer, windows: Windows, classes: list[str]) -> Windows:
    """The windows a head learns from (gestures, and Null for a model with a Null class),
    labelled by the recogniser's own class order: ``classes`` names the windows' labels (a
    dataset's manifest order), mapped by name; gestures the recogniser lacks are dropped."""
    null = len(recognizer.classes)
    index = {name: i for i, name in enumerate(recognizer.classes)}
    mapped = np.array(
        [
            index.get(classes[label], -1) if label < len(classes) else null
            for label in windows.labels
        ]
    )
    keep = ((windows.kinds == GESTURE) & (mapped >= 0)) | (
        (windows.kinds == NULL) & recognizer.has_null
    )
    return replace(windows.select(keep), labels=mapped[keep])


def trial_halves(windows: Windows, table: SegmentTable) -> np.ndarray:
    """Per window, 0 or 1: which half of the trials it belongs to for cross-fitting. Each
    class's trials alternate between the halves in time order; a Null window goes with the
    trial nearest to it in time (the rest before and after a trial is that trial's)."""
    segment = window_segments(windows, table)
    rank = np.zeros(len(table), int)
    for label in np.unique(table.labels):
        mine = np.flatnonzero(table.labels == label)
        rank[mine] = np.arange(len(mine))
    half_of = rank % 2
    halves = np.where(segment == NO_SEGMENT, 0, half_of[np.maximum(segment, 0)])
    keys, centres = windows.keys, windows.starts + windows.length_s / 2
    for i in np.flatnonzero(segment == NO_SEGMENT):
        theirs = np.flatnonzero(table.keys == keys[i])
        if len(theirs):
            middle = (table.starts[theirs] + table.ends[theirs]) / 2
            halves[i] = half_of[theirs[np.argmin(np.abs(middle - centres[i]))]]
    return halves


def sharing_no_sample(windows: Windows, scored: np.ndarray, fitted: np.ndarray) -> np.ndarray:
    """Those of the ``scored`` windows (a mask) that share no sample with any ``fitted``
    window: held out for real (windows overlap their neighbours, so the halves alone would
    score the adapted head partly on samples it was fitted on)."""
    keep = np.array(scored, bool)
    keys, starts = windows.keys, windows.starts
    for i in np.flatnonzero(keep):
        near = fitted & (keys == keys[i]) & (np.abs(starts - starts[i]) < windows.length_s)
        keep[i] = not near.any()
    return keep


def _head_names(model: torch.nn.Module, parts: str) -> list[str]:
    names = [n for n, _ in model.named_parameters() if not n.startswith("encoders.")]
    return names if parts == "heads" else [n for n in names if n.endswith("bias")]


def _features(recognizer: Recognizer, windows: Windows) -> tuple[torch.Tensor, torch.Tensor]:
    """What the head decides from, for every window (computed once: the encoders are fixed)."""
    recognizer.model.eval()
    with torch.no_grad():  # not inference mode: its tensors cannot enter autograd
        inputs, present = recognizer.tensors(windows.inputs)
        return recognizer.model.encode(inputs, present), present


def _loss_and_accuracy(model: torch.nn.Module, features, present, labels) -> tuple[float, float]:
    """Cross-entropy over every window; accuracy over the gesture windows (Null's, the
    majority, would hide a head that has learnt no gesture)."""
    with torch.no_grad():
        scores = model.decide(features, present).with_null()
        gesture = labels < model.classes
        right = scores[gesture].argmax(dim=1) == labels[gesture]
        return float(F.cross_entropy(scores, labels)), float(right.float().mean())


def fit_head(
    model: torch.nn.Module,
    features: torch.Tensor,
    present: torch.Tensor,
    labels: torch.Tensor,
    settings: EnrolSettings,
) -> torch.nn.Module:
    """A copy of ``model`` whose head is fitted to the windows (class-balanced cross-entropy
    plus the L2-SP pull); ``model`` is untouched."""
    adapted = copy.deepcopy(model)  # a compact model: a few ms
    names = set(_head_names(adapted, settings.parts))
    trained = [p for n, p in adapted.named_parameters() if n in names]
    anchors = [p.detach().clone() for p in trained]
    outputs = adapted.decide(features[:1], present[:1]).with_null().shape[1]
    counts = torch.bincount(labels, minlength=outputs).float()
    weights = torch.where(counts > 0, counts.sum() / (counts.clamp(min=1) * (counts > 0).sum()), 0)
    optimiser = torch.optim.Adam(trained, lr=settings.learning_rate)
    with torch.enable_grad():
        for _ in range(settings.steps):
            scores = adapted.decide(features, present).with_null()
            loss = F.cross_entropy(scores, labels, weight=weights)
            loss = loss + settings.anchor * sum(
                ((p - a) ** 2).sum() for p, a in zip(trained, anchors, strict=True)
            )
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
    for p in trained:
        p.requires_grad_(False)
    return adapted


def enrol(
    recognizer: Recognizer,
    windows: Windows,
    table: SegmentTable,
    settings: EnrolSettings = DEFAULT_ENROL,
) -> Enrolment:
    """Adapt ``recognizer`` to one person from their labelled enrolment ``windows`` (labels in
    the recogniser's class order, see ``enrolment_labels``) and the trials they came from
    (``table``, labels in the same order): see the module docstring. The recogniser passed in
    is never changed."""
    started = time.perf_counter()
    per_class = np.bincount(table.labels, minlength=len(recognizer.classes))
    enrolled = per_class[per_class > 0]
    if not len(enrolled) or enrolled.min() < MIN_TRIALS:
        raise ValueError(
            f"enrolment needs at least {MIN_TRIALS} trials of each class it enrols, "
            f"got {int(enrolled.min()) if len(enrolled) else 0}"
        )
    features, present = _features(recognizer, windows)
    labels = torch.from_numpy(np.asarray(windows.labels, np.int64))
    halves = trial_halves(windows, table)
    held_out = [sharing_no_sample(windows, halves == held, halves != held) for held in (0, 1)]
    total = sum(int(mask.sum()) for mask in held_out)
    before, after = np.zeros(2), np.zeros(2)  # (loss, accuracy) on the held-out halves
    for held, scored_mask in zip((0, 1), held_out, strict=True):
        if not scored_mask.any():
            continue
        fit_on, score_on = torch.from_numpy(halves != held), torch.from_numpy(scored_mask)
        head = fit_head(
            recognizer.model, features[fit_on], present[fit_on], labels[fit_on], settings
        )
        share = int(scored_mask.sum()) / total
        scored = (features[score_on], present[score_on], labels[score_on])
        before += share * np.array(_loss_and_accuracy(recognizer.model, *scored))
        after += share * np.array(_loss_and_accuracy(head, *scored))
    # An adaptation is kept when it predicts the person's held-out trials better than the
    # population does, and well: a loss alone would also fall for a head that has merely
    # grown unsure, as it does on trials that contradict each other (a bad enrolment).
    accepted = bool(
        after[0] < before[0] - settings.min_gain
        and after[1] >= before[1]
        and after[1] >= settings.min_accuracy
    )
    adapted = recognizer
    if accepted:
        model = fit_head(recognizer.model, features, present, labels, settings)
        adapted = replace(recognizer, model=model, info={**recognizer.info, "enrolled": True})
    return Enrolment(
        adapted,
        accepted,
        len(windows),
        *map(float, before),
        *map(float, after),
        time.perf_counter() - started,
    )
