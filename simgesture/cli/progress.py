"""Progress on stderr that suits where it goes: redrawn in place on a terminal, plain lines in
a log or a pipe (no carriage returns), at most one every few seconds there."""

from __future__ import annotations

import sys
import time
from typing import TYPE_CHECKING, TextIO

if TYPE_CHECKING:
    from simgesture.recognition.training.baseline_fit import PenaltyReport
    from simgesture.recognition.training.fit import EpochReport

LOG_EVERY_S = 5.0  # off a terminal, the least time between two progress lines


class StatusLine:
    """One status line: :meth:`show` replaces it. On a terminal every update is drawn at once;
    elsewhere an update is written as a line when ``LOG_EVERY_S`` have passed since the last
    line, or when it is ``final``, and the last one held back is written on :meth:`close`."""

    def __init__(self, stream: TextIO | None = None, every_s: float = LOG_EVERY_S) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty()
        self.every_s = every_s
        self._drawn = False
        self._last_line = -float("inf")
        self._held: str | None = None  # off a terminal: the latest update not yet written

    def show(self, text: str, final: bool = False) -> None:
        if self.tty:
            print(f"\r{text}\x1b[K", end="", file=self.stream, flush=True)
            self._drawn = True
            if final:
                self.close()
            return
        now = time.monotonic()
        if final or now - self._last_line >= self.every_s:
            print(text, file=self.stream, flush=True)
            self._last_line, self._held = now, None
        else:
            self._held = text

    def close(self) -> None:
        """End the line on a terminal, so that what follows starts on a line of its own; off a
        terminal, write the last update held back."""
        if self._drawn:
            print(file=self.stream, flush=True)
            self._drawn = False
        if self._held is not None:
            print(self._held, file=self.stream, flush=True)
            self._held = None


def counted(what: str, done: int, total: int, detail: str = "") -> str:
    """``reading data: 3/12 sessions (P01/S2)``."""
    return f"{what}: {done}/{total}" + (f" ({detail})" if detail else "")


class FoldProgress:
    """A fold's training on stderr: a bar with epoch, loss, validation F1 and time left,
    redrawn on a terminal (a line every few seconds in a log, and the last epoch's); for the
    baseline, one line per penalty tried."""

    def __init__(self, fold: str, index: int, total: int, epochs: int) -> None:
        self.prefix, self.epochs = f"fold {index}/{total} {fold}", epochs
        self.started = time.perf_counter()
        self.status = StatusLine()

    def __call__(self, r: EpochReport | PenaltyReport) -> None:
        from simgesture.recognition.training.baseline_fit import PenaltyReport

        if isinstance(r, PenaltyReport):
            note = "" if r.converged else " (not converged)"
            print(
                f"{self.prefix} C {r.index}/{r.total} = {r.penalty:g}: val F1 "
                f"{r.validation_f1:.3f} loss {r.validation_loss:.3f} best {r.best_f1:.3f}"
                f"@C={r.best_penalty:g} {r.seconds:.1f} s{note}",
                file=self.status.stream,
                flush=True,
            )
            return
        done = r.epoch / self.epochs
        bar = "#" * int(20 * done) + "-" * (20 - int(20 * done))
        eta = (time.perf_counter() - self.started) / r.epoch * (self.epochs - r.epoch)
        self.status.show(
            f"{self.prefix} [{bar}] epoch {r.epoch}/{self.epochs} loss {r.loss:.3f} "
            f"val F1 {r.validation_f1:.3f} best {r.best_f1:.3f}@{r.best_epoch} "
            f"<= {eta:.0f} s left",
            final=r.epoch == self.epochs,
        )

    def close(self) -> None:
        self.status.close()
