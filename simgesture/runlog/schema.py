"""The run log's schema: its version, its record kinds and the files it lives in.

A log is JSON Lines: one JSON object per line, the first a ``header``, then records in the
order they happened, each with a ``kind`` (below) and, except the header and truth records,
its simulated time ``t`` in seconds. A run still flying (or cut short) writes
``events.partial.jsonl``; a run that ended renames it to ``events.jsonl``.
"""

from __future__ import annotations

SCHEMA_VERSION = 1
READABLE_VERSIONS = (1,)  # the versions this code reads (an older one it can still score)

LOG_NAME = "events.jsonl"
PARTIAL_NAME = "events.partial.jsonl"

HEADER = "header"  # the run's identity: code version, scenario, seed, recogniser, options
HOP = "hop"  # one recognition hop: streams delivered, liveness, verdict, decision
COMMAND = "command"  # the commander's events: accepted, rejected, ignored, safety, sensor
VEHICLE = "vehicle"  # a batch of control steps: poses, set-points, contact and breach flags
STATE = "state"  # what the vehicle and commander are doing, when it changes
GOAL = "goal"  # the goal being worked on, when it changes (None: every goal done)
GOAL_DONE = "goal_done"  # a waypoint reached or a photo target photographed
PHOTO = "photo"  # a photo taken, and whether it shows its target
PERFORMANCE = "performance"  # the synthetic operator starts a gesture (to re-synthesise)
VIEW = "view"  # what the operator was shown when it looked
TRUTH = "truth"  # what the operator performed: a labelled segment (read by the scorer only)
SAMPLES = "samples"  # raw samples a live or recorded source delivered (not re-synthesisable)
ENROLMENT = "enrolment"  # the enrolment protocol before the run, and whether it adapted
ALERT = "alert"  # the loop says it does not understand its operator (``missions.alert``)
END = "end"  # how the run ended

KINDS = (
    HEADER,
    HOP,
    COMMAND,
    VEHICLE,
    STATE,
    GOAL,
    GOAL_DONE,
    PHOTO,
    PERFORMANCE,
    VIEW,
    TRUTH,
    SAMPLES,
    ENROLMENT,
    ALERT,
    END,
)
