"""One study run in whatever process executes it, and the per-process warm-up.

A run never raises: an error becomes a row whose ``error`` column says what went wrong, so one
broken run cannot sink a sweep of hundreds.
"""

from __future__ import annotations

import contextlib
import dataclasses
import shutil
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from simgesture.missions.recognizers import RecognizerKind, load_recognizer
from simgesture.recognition.deploy.engines import DEFAULT_ENGINE, engine_for
from simgesture.study.plan import Condition, RunKey, slug


@dataclass(frozen=True)
class RunTask:
    key: RunKey
    condition: Condition  # what key.condition spells, parsed
    scenario_file: Path
    recordings: Path | None  # where kept recordings go; None: record nothing
    keep: str  # failures | all
    camera_fps: float
    time_limit_s: float | None
    rule: str | None = None  # the decision rule, over the scenario's
    inference: str = DEFAULT_ENGINE  # what runs a model checkpoint: onnxruntime | torch
    reflight: bool = True  # keep="failures": fly unrecorded, a failure again recorded


def warm_up(conditions: tuple[Condition, ...], engine: str = DEFAULT_ENGINE) -> None:
    """Pin torch to one thread (workers run side by side, and every backend must compute the
    same numbers) and load each model checkpoint on ``engine`` once for all the runs of this
    process."""
    from simgesture.recognition.deploy.threads import use_mission_threads

    use_mission_threads()
    for condition in conditions:
        if condition.recognizer.kind == RecognizerKind.MODEL:
            # a worker must come up whatever a model's trouble: each run then reports it
            with contextlib.suppress(Exception):
                load_recognizer(condition.recognizer.file, engine_for(engine, condition.enrol))


def check_models(conditions: tuple[Condition, ...], engine: str = DEFAULT_ENGINE) -> None:
    """Load every model a study's conditions name, as a worker will (on ``engine``: a graph
    made here once is the cache every worker reads), and check it fits the missions: a
    checkpoint that cannot be read or cannot decide a mission is refused before the first run,
    in one line naming it and what differs."""
    for condition in conditions:
        if condition.recognizer.kind == RecognizerKind.MODEL:
            load_recognizer(condition.recognizer.file, engine_for(engine, condition.enrol))


def run_directory(recordings: Path, key: RunKey) -> Path:
    return recordings / key.scenario / slug(key.condition) / f"seed-{key.seed}"


def _remove(folder: Path, up_to: Path) -> None:
    """Delete ``folder`` and then its parents below ``up_to`` that it left empty."""
    shutil.rmtree(folder, ignore_errors=True)
    for parent in folder.parents:
        if parent == up_to:
            break
        try:
            parent.rmdir()
        except OSError:  # not empty (or another worker just wrote there): keep it
            break


def discard(task: RunTask) -> None:
    """Remove what a run stopped midway left of its recording (a resumed study redoes it)."""
    if task.recordings is not None:
        _remove(run_directory(task.recordings, task.key), up_to=task.recordings)


def execute(task: RunTask) -> dict[str, Any]:
    """The run's row: its key, every score term, the recording kept (if any) and any error.

    Keeping the failures' recordings only, the run goes unrecorded first, and a failed one is
    flown again, recorded: a run is reproducible (same seed, same score), and recording costs
    a mission about a third of its time, which most runs, succeeding, would throw away.
    ``reflight=False`` records every run and deletes the successes' recordings, the way it
    was done before (``simgesture bench study`` times both)."""
    key = task.key
    row: dict[str, Any] = {"scenario": key.scenario, "condition": key.condition, "seed": key.seed}
    out = None if task.recordings is None else run_directory(task.recordings, key)
    try:
        recorded = out is not None
        if recorded and task.keep == "failures" and task.reflight:
            score = _fly(task, None)
            recorded = not score.success
            if recorded:
                _same_run(score, _fly(task, out), key)
        else:
            score = _fly(task, out)
        if out is not None and task.keep == "failures" and score.success:
            _remove(out, up_to=task.recordings)  # and whatever an earlier attempt left there
            recorded = False
    except Exception as error:  # reported in the row: the sweep goes on
        last = traceback.extract_tb(error.__traceback__)[-1]
        row["error"] = f"{type(error).__name__}: {error} ({Path(last.filename).name}:{last.lineno})"
        return row
    row.update({k: v for k, v in score.to_dict().items() if k not in row and k != "recognizer"})
    row["error"] = ""
    if recorded:
        row["recording"] = str(out.relative_to(task.recordings.parent) / "recording.rrd")
    return row


def _fly(task: RunTask, out: Path | None):
    """The task's mission, recorded into ``out`` (None: not recorded, nothing written), which
    holds nothing of an earlier attempt."""
    from simgesture.missions.episode import run_scenario
    from simgesture.missions.options import RunOptions
    from simgesture.missions.scenario import load_scenario

    if out is not None:
        shutil.rmtree(out, ignore_errors=True)

    scenario = load_scenario(task.scenario_file)
    if task.time_limit_s is not None:
        scenario = dataclasses.replace(scenario, time_limit_s=task.time_limit_s)
    return run_scenario(
        scenario,
        RunOptions(
            recognizer=task.condition.recognizer,
            seed=task.key.seed,
            out=out,
            camera_fps=task.camera_fps,
            record=out is not None,
            rule=task.condition.rule or task.rule,
            enrol=task.condition.enrol,
            faults=task.condition.faults,
            inference=task.inference,
        ),
    )


def _same_run(first, recorded, key: RunKey) -> None:
    """A failed run flown again to record it must be the same run, or its recording lies."""
    differ = [
        name
        for name, value in first.to_dict().items()
        if name != "wall_time_s" and str(value) != str(recorded.to_dict()[name])
    ]
    if differ:
        raise RuntimeError(
            f"run {key}: flown again to record it, it scored otherwise ({', '.join(differ)}): "
            "the run is not reproducible"
        )
