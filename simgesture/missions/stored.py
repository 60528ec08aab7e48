"""Stored runs: a run folder's log read back as the scenario it flew and the score it gets
(``rescore_run``), so that a run is re-scored without flying it again."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from simgesture.jsonio import write_json
from simgesture.missions.run_score import score_run
from simgesture.missions.scenario import Scenario, scenario_from_text
from simgesture.missions.scoring import MissionScore, ScoreSettings
from simgesture.runlog.reader import RunLog, RunLogError, read_log
from simgesture.streams.faults import Fault, FaultSet


def scenario_of(log: RunLog) -> Scenario:
    """The scenario the run flew, from the text its log's header keeps (with the time limit
    it flew under)."""
    where = log.path or "the run log"
    scenario = log.header["scenario"]
    if not scenario.get("text"):
        raise RunLogError(
            f"{where}: its header keeps no scenario file (the run flew a scenario made in "
            "code): it cannot be re-scored"
        )
    # the checkpoint it names need not be there: the log holds what it decided
    read = scenario_from_text(scenario["text"], scenario["path"] or scenario["name"], False)
    return dataclasses.replace(read, time_limit_s=log.header["options"]["time_limit_s"])


def faults_of(log: RunLog) -> FaultSet:
    """The faults the run's sensors had, each as it was given."""
    return FaultSet(tuple(Fault(**f) for f in log.header["options"]["fault_list"]))


def ended_log(run: Path) -> RunLog:
    """The log of a run that ended (a run cut short cannot be scored as a whole)."""
    log = read_log(run)
    if not log.ended:
        raise RunLogError(
            f"{log.path}: the run was cut short (its log has no end record); fly it again"
        )
    return log


def rescore_run(run: Path, settings: ScoreSettings = ScoreSettings()) -> MissionScore:
    """Score the run in folder ``run`` again from its log and write its ``score.json``."""
    log = ended_log(run)
    score = score_run(log, scenario_of(log), settings)
    write_json(log.path.parent / "score.json", score.to_dict())
    return score
