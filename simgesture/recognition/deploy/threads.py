"""How many torch threads a process classifies with."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import torch

MISSION_THREADS = 1
"""Torch threads for a process that runs missions. A mission classifies one window at a time,
where more threads only contend, with each other and with any process beside them (a window
took 80 ms on 2 threads with the other core busy, 6.5 ms on one); and one thread gives every
process, a study's workers or ``simgesture run``, the same numbers."""


@contextmanager
def torch_threads(count: int = MISSION_THREADS) -> Iterator[None]:
    """``count`` torch threads inside the block, the caller's again after it."""
    previous = torch.get_num_threads()
    torch.set_num_threads(count)
    try:
        yield
    finally:
        torch.set_num_threads(previous)


def use_mission_threads() -> None:
    """``MISSION_THREADS`` for the rest of this process (a study's worker)."""
    torch.set_num_threads(MISSION_THREADS)
