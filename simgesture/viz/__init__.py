"""Rerun recordings of missions: the only package of simgesture that imports ``rerun``.

``MissionRecorder`` (``simgesture.viz.recorder``) writes one run to one ``.rrd`` file, whose
entities ``simgesture.viz.layout`` documents; ``simgesture.viz.blueprint`` holds its viewer
layout; ``simgesture.viz.view`` opens a file in the Rerun viewer (``simgesture view FILE.rrd``).
The names below are imported on first use, so ``import simgesture.viz`` stays cheap.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from simgesture.viz.blueprint import mission_blueprint
    from simgesture.viz.recorder import MissionRecorder

__all__ = ["MissionRecorder", "mission_blueprint"]


def __getattr__(name: str) -> Any:
    if name == "MissionRecorder":
        from simgesture.viz.recorder import MissionRecorder

        return MissionRecorder
    if name == "mission_blueprint":
        from simgesture.viz.blueprint import mission_blueprint

        return mission_blueprint
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
