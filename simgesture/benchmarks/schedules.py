"""Training schedules compared on real training: seconds per 1,000 training windows, epochs
to converge, and wall time to the same validation macro F1.

A small synthetic dataset (3 participants x 2 sessions, synthesised in memory) is trained on
its LOPO fold P01 once per schedule, compact config, same seed. ``epochs to converge`` is the
best validation epoch; the common target is the lower of the two schedules' best validation F1,
and each schedule's time to it is the wall time of the epochs up to the first that reached it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import torch

from simgesture.recognition.data.normalisation import Standardiser
from simgesture.recognition.data.splits import lopo_folds
from simgesture.recognition.data.windows import GESTURE, Windows, WindowSettings, session_windows
from simgesture.recognition.model.checkpoint import Recognizer
from simgesture.recognition.model.config import named_config
from simgesture.recognition.training.fit import SCHEDULES, EpochReport, TrainSettings, fit
from simgesture.streams.devices import standard_manifest
from simgesture.streams.participants import make_participant, make_session
from simgesture.streams.synchronise import synchronise
from simgesture.streams.synth import synthesize_session


@dataclass(frozen=True)
class ScheduleRun:
    schedule: str
    settings: TrainSettings
    history: list[EpochReport]
    train_windows: int

    @property
    def best(self) -> EpochReport:
        return max(self.history, key=lambda r: (r.validation_f1, -r.epoch))

    @property
    def seconds_per_1k_windows(self) -> float:
        seconds = sum(r.seconds for r in self.history)
        return seconds / (len(self.history) * self.train_windows) * 1000

    def seconds_to(self, f1: float) -> float:
        """Wall time of the epochs up to the first whose validation F1 reached ``f1``."""
        total = 0.0
        for report in self.history:
            total += report.seconds
            if report.validation_f1 >= f1 - 1e-12:
                return total
        return float("inf")


def _small_dataset(participants: int, sessions: int, seed: int) -> dict[str, Windows]:
    manifest = standard_manifest()
    devices = tuple(d.name for d in manifest.devices)
    windows = {}
    for p in range(participants):
        style = make_participant(p, seed)
        for s in range(sessions):
            raw, _ = synthesize_session(style, make_session(style, p, s, seed, devices))
            session = synchronise(raw, manifest)
            windows[session.key] = (
                session,
                session_windows(session, manifest, list(manifest.stream_ids), WindowSettings()),
            )
    return windows


def compare_schedules(
    participants: int = 3,
    sessions: int = 2,
    seed: int = 1,
    max_epochs: dict[str, int] | None = None,
    progress=print,
) -> list[ScheduleRun]:
    """Train fold P01 of a small synthetic dataset under every schedule."""
    manifest = standard_manifest()
    data = _small_dataset(participants, sessions, seed)
    fold = lopo_folds(sorted(data))[0]
    stream_ids = list(manifest.stream_ids)
    first = data[fold.train[0]][0]
    channels = [first.streams[s].values.shape[1] for s in stream_ids]
    rates = [first.streams[s].rate_hz for s in stream_ids]
    train = Windows.concatenate([data[k][1] for k in fold.train])
    validation = Windows.concatenate([data[k][1] for k in fold.validation])
    runs = []
    for schedule in SCHEDULES:
        settings = TrainSettings.for_schedule(
            schedule, max_epochs=(max_epochs or {}).get(schedule), seed=0
        )
        torch.manual_seed(0)
        recognizer = Recognizer.create(
            stream_ids,
            channels,
            rates,
            list(manifest.classes),
            named_config("compact"),
            Standardiser.fit([data[k][0] for k in fold.train], stream_ids),
            WindowSettings(),
        )
        started = time.perf_counter()

        def report(r: EpochReport, name: str = schedule, started: float = started) -> None:
            if progress is not None and (r.epoch % 10 == 0 or r.epoch == 1):
                progress(
                    f"  {name}: epoch {r.epoch} val F1 {r.validation_f1:.3f} best "
                    f"{r.best_f1:.3f}@{r.best_epoch} ({time.perf_counter() - started:.0f} s)"
                )

        history = fit(recognizer, train, validation, settings, report)
        runs.append(ScheduleRun(schedule, settings, history, int((train.kinds == GESTURE).sum())))
    return runs


def print_comparison(runs: list[ScheduleRun]) -> None:
    target = min(r.best.validation_f1 for r in runs)
    print(
        f"{'schedule':8s} {'batch':>5s} {'lr':>7s} {'s/1k win':>8s} {'epochs':>6s} "
        f"{'best@':>5s} {'best F1':>7s} {'s to F1 ' + format(target, '.3f'):>14s}"
    )
    for r in runs:
        print(
            f"{r.schedule:8s} {r.settings.batch_size:5d} {r.settings.learning_rate:7.0e} "
            f"{r.seconds_per_1k_windows:8.2f} {len(r.history):6d} {r.best.epoch:5d} "
            f"{r.best.validation_f1:7.3f} {r.seconds_to(target):14.1f}"
        )
    by = {r.schedule: r for r in runs}
    if {"fast", "paper"} <= set(by):
        fast, paper = by["fast"], by["paper"]
        per_window = paper.seconds_per_1k_windows / fast.seconds_per_1k_windows
        print(
            f"fast vs paper to validation F1 {target:.3f}: "
            f"{paper.seconds_to(target) / fast.seconds_to(target):.1f}x faster (target >= 5x); "
            f"per 1k training windows {per_window:.1f}x"
        )
