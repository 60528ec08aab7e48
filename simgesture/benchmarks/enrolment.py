"""``simgesture bench enrolment``: CPU seconds to enrol one operator before a mission, and the
protocol's length in the operator's time.

Target: the whole enrolment (synthesising the protocol the operator performs, windowing it and
adapting the head, ``missions.enrolment.enrol_operator``) in at most 10 s of CPU on one
thread, as in a study's worker. The adaptation's own wall time (``Enrolment.seconds``) is
given beside it.
"""

from __future__ import annotations

import argparse
import statistics
import time

from simgesture.missions.enrolment import enrol_operator
from simgesture.missions.recognizers import BUNDLED_MODEL, load_recognizer
from simgesture.recognition.deploy.threads import use_mission_threads
from simgesture.streams.devices import standard_devices
from simgesture.streams.live import SyntheticSource
from simgesture.streams.participants import make_participant, make_session
from simgesture.vocabulary import Vehicle

TARGET_CPU_S = 10.0
PARTICIPANT_SEED = 1001  # the shipped scenarios' population of operators


def run(args: argparse.Namespace) -> None:
    """The bench, with ``arguments.BENCHMARKS``' options."""
    use_mission_threads()
    recognizer = load_recognizer(BUNDLED_MODEL.file, "torch")  # enrolment adapts in torch
    devices = tuple(d.name for d in standard_devices())
    print(f"{'vehicle':10s} {'operator':>8s} {'protocol':>9s} {'CPU':>7s} {'adapt':>7s}  kept")
    cpu_seconds = []
    for vehicle in Vehicle:
        for seed in range(args.seed, args.seed + args.operators):
            style = make_participant(seed, PARTICIPANT_SEED)
            source = SyntheticSource(style, make_session(style, 0, 0, seed, devices))
            started = time.process_time()
            enrolment, session = enrol_operator(recognizer, source, vehicle, seed)
            cpu = time.process_time() - started
            cpu_seconds.append(cpu)
            print(
                f"{vehicle.value:10s} {seed:8d} {session.labels[-1].end:7.0f} s "
                f"{cpu:5.2f} s {enrolment.seconds:5.2f} s  {enrolment.accepted}"
            )
    worst = max(cpu_seconds)
    verdict = "met" if worst <= TARGET_CPU_S else "NOT met"
    print(
        f"CPU per enrolment: median {statistics.median(cpu_seconds):.2f} s, worst {worst:.2f} s; "
        f"target <= {TARGET_CPU_S:g} s: {verdict}"
    )
