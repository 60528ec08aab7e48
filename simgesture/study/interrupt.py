"""Stopping a study cleanly on SIGINT or SIGTERM.

While a ``SignalGuard`` is active, the first SIGINT or SIGTERM raises ``StudyInterrupted`` in
the main thread; later ones are ignored, so that stopping the workers and keeping the rows
cannot itself be cut short. Writing a row is ``held``: a signal during it takes effect once the
row is whole.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Any

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StudyInterrupted(KeyboardInterrupt):
    """A study stopped by a signal; ``str`` says what was kept (when the runner has said)."""

    def __init__(self, signum: int, message: str = "") -> None:
        super().__init__(message or f"stopped by {signal.Signals(signum).name}")
        self.signum = signum

    @property
    def exit_status(self) -> int:
        """128 + the signal's number, as a shell reports a process the signal ended."""
        return 128 + self.signum

    def __str__(self) -> str:
        return str(self.args[0])


class SignalGuard:
    """A context manager: SIGINT and SIGTERM raise ``StudyInterrupted`` (once) inside it, and
    the handlers from before come back after it. Off the main thread it does nothing (Python
    handles signals there only)."""

    _active: SignalGuard | None = None

    def __init__(self) -> None:
        self.signum: int | None = None
        self.raised = False
        self.holding = 0
        self.previous: dict[int, Any] = {}

    def __enter__(self) -> SignalGuard:
        if threading.current_thread() is threading.main_thread():
            self.previous = {s: signal.getsignal(s) for s in SIGNALS}
            self.install()
            SignalGuard._active = self
        return self

    def __exit__(self, *_: object) -> None:
        for signum, handler in self.previous.items():
            signal.signal(signum, handler)
        if SignalGuard._active is self:
            SignalGuard._active = None

    def install(self) -> None:
        for signum in SIGNALS:
            signal.signal(signum, self._handle)

    def _handle(self, signum: int, _frame: FrameType | None) -> None:
        if self.signum is None:
            self.signum = signum
        self._raise()

    def _raise(self) -> None:
        if self.signum is not None and not self.holding and not self.raised:
            self.raised = True
            raise StudyInterrupted(self.signum)

    @contextmanager
    def held(self) -> Iterator[None]:
        """A signal arriving in this block is raised when the block ends (without error)."""
        self.holding += 1
        try:
            yield
        finally:
            self.holding -= 1
        self._raise()


def reclaim_signals() -> None:
    """Take SIGINT and SIGTERM back for the active guard after a library set its own handlers
    (``ray.init`` sets SIGTERM's)."""
    if SignalGuard._active is not None:
        SignalGuard._active.install()
