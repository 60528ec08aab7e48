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
from simgesture.runlog.reader import digest, log_path
from simgesture.study.plan import Condition, RunKey, slug


@dataclass(frozen=True)
class RunTask:
    key: RunKey
    condition: Condition  # what key.condition spells, parsed
    scenario_file: Path
    runs: Path  # the study's runs/ folder: each run's log (and kept recording) go below it
    keep: str  # which runs keep a recording: failures | all | none
    camera_fps: float
    time_limit_s: float | None
    rule: str | None = None  # the decision rule, over the scenario's
    inference: str = DEFAULT_ENGINE  # what runs a model checkpoint: onnxruntime | torch
    # keep="failures": fly unrecorded and export a failure's recording from its log (False:
    # record every run and delete the successes' recordings, as before)
    export_failures: bool = True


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


def run_directory(runs: Path, key: RunKey) -> Path:
    """Where run ``key`` keeps its log, score and any recording, below a study's runs/."""
    return runs / key.scenario / slug(key.condition) / f"seed-{key.seed}"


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
    """Remove what a run stopped midway left (a resumed study redoes it)."""
    _remove(run_directory(task.runs, task.key), up_to=task.runs)


def study_row(key: RunKey, score, folder: Path, runs: Path) -> dict[str, Any]:
    """A results row: the run's key, every score term, the digest of the log it was scored
    from and the recording it keeps (relative to the study folder), if any."""
    row: dict[str, Any] = {"scenario": key.scenario, "condition": key.condition, "seed": key.seed}
    row.update({k: v for k, v in score.to_dict().items() if k not in row and k != "recognizer"})
    row["error"] = ""
    recording = folder / "recording.rrd"
    if recording.exists():
        row["recording"] = str(recording.relative_to(runs.parent))
    row["log_digest"] = digest(log_path(folder))
    return row


def execute(task: RunTask) -> dict[str, Any]:
    """The run's row: its key, every score term, the log it was scored from, the recording
    kept (if any) and any error.

    Keeping the failures' recordings only, the run goes unrecorded and a failed one's
    recording is exported from its log afterwards (``missions.export``): recording costs a
    mission about a third of its time, which most runs, succeeding, would throw away.
    ``export_failures=False`` records every run and deletes the successes' recordings, the way
    it was done before (``simgesture bench study`` times both)."""
    key = task.key
    out = run_directory(task.runs, key)
    try:
        recorded = task.keep == "all" or (task.keep == "failures" and not task.export_failures)
        score = _fly(task, out, recorded)
        if task.keep == "failures" and not score.success and not recorded:
            from simgesture.missions.export import export_recording

            export_recording(out, camera_fps=task.camera_fps)
        if task.keep == "failures" and score.success:
            (out / "recording.rrd").unlink(missing_ok=True)
        return study_row(key, score, out, task.runs)
    except Exception as error:  # reported in the row: the sweep goes on
        last = traceback.extract_tb(error.__traceback__)[-1]
        return {
            "scenario": key.scenario,
            "condition": key.condition,
            "seed": key.seed,
            "error": f"{type(error).__name__}: {error} ({Path(last.filename).name}:{last.lineno})",
        }


def _fly(task: RunTask, out: Path, record: bool):
    """The task's mission, its log (and, ``record``, its recording) into ``out``, which holds
    nothing of an earlier attempt."""
    from simgesture.missions.episode import run_scenario
    from simgesture.missions.options import RunOptions
    from simgesture.missions.scenario import load_scenario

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
            record=record,
            rule=task.condition.rule or task.rule,
            enrol=task.condition.enrol,
            faults=task.condition.faults,
            inference=task.inference,
        ),
    )
