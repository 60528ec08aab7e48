"""The episode loop: operator → wearables → online recogniser → commander → vehicle, each
step appended to the run's log, from which the score and the recording are made.

Per control step (100 Hz) the commander turns its current motion into a set-point for the env;
every recognition hop the new sensor chunks go to the recogniser and a decided gesture to the
commander; whenever the synthetic operator is free, the operator picks the next gesture. The
loop judges nothing: it appends what was observed and done to an ``EventLog``
(``runlog.schema`` names the records), and ``missions.run_score`` scores that log.
"""

from __future__ import annotations

import dataclasses
import hashlib
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from simgesture.envs.quadrotor import QuadrotorEnv
from simgesture.envs.rover import RoverEnv
from simgesture.jsonio import write_json
from simgesture.missions.alert import Alert, NotUnderstoodAlert
from simgesture.missions.enrolment import enrol_operator
from simgesture.missions.episode_records import (
    LoggedBody,
    StepBatch,
    file_digest,
    fusion_of,
    synthetic_source,
    verdict_record,
)
from simgesture.missions.mission_view import MissionView
from simgesture.missions.operators import Performer, ReactiveOperator, ScriptedOperator
from simgesture.missions.options import DEFAULT_OPTIONS, RunOptions
from simgesture.missions.progress import MissionProgress
from simgesture.missions.recognizers import (
    Intended,
    RecognizerChoice,
    decision_settings,
    make_backend,
)
from simgesture.missions.run_score import command_log, score_run
from simgesture.missions.running_scores import RunningScores
from simgesture.missions.scenario import Scenario
from simgesture.missions.scenario_checks import control_steps
from simgesture.missions.scoring import MissionScore
from simgesture.provenance import code_id, code_version
from simgesture.recognition.decisions.instances import shown_class
from simgesture.recognition.decisions.liveness import Liveness
from simgesture.recognition.decisions.online import ModelBackend, OnlineRecognizer
from simgesture.recognition.deploy.engines import engine_for
from simgesture.recognition.model.checkpoint import Recognizer
from simgesture.recognition.training.enrolment import Enrolment
from simgesture.runlog.log import EventLog, FileSink
from simgesture.runlog.reader import RunLog
from simgesture.runlog.schema import (
    ALERT,
    COMMAND,
    END,
    ENROLMENT,
    GOAL,
    GOAL_DONE,
    HOP,
    PHOTO,
    SAMPLES,
    STATE,
    VEHICLE,
    VIEW,
)
from simgesture.teleop.commander import Commander, Event, Request, VehicleState
from simgesture.vocabulary import NULL_LABEL, Vehicle

if TYPE_CHECKING:
    from simgesture.live.source import PhoneSource

PROGRESS_STEPS = 100  # control steps (1 s) between progress reports, and between vehicle batches


class Episode:
    """One mission run, logged as it goes (``log``)."""

    def __init__(
        self,
        scenario: Scenario,
        options: RunOptions = DEFAULT_OPTIONS,
        person: PhoneSource | None = None,
    ) -> None:
        """``person``: a live person's phone instead of the seed's synthetic operator."""
        self.scenario, self.options = scenario, options
        self.seed = scenario.seed if options.seed is None else options.seed
        self.rng = np.random.default_rng((self.seed, 7))
        env_class = QuadrotorEnv if scenario.vehicle == Vehicle.QUADROTOR else RoverEnv
        self.env = env_class(world=scenario.world)
        self.env.reset(seed=self.seed, options={"start": scenario.start})
        self.vehicle = self.env.readout()
        if person is None:
            self.source = synthetic_source(scenario, self.seed)
            devices = self.source.devices
        else:
            if options.enrol:
                raise ValueError("a live person is not enrolled in the loop: drop --enrol")
            devices, self.source = person.devices, person
        self.live = person is not None
        self.faults = scenario.faults + options.faults
        self.injector = self.faults.injector((self.seed, 13))
        self.intended = Intended(self.source)
        r = scenario.recognizer
        self.recognizer_choice: RecognizerChoice = options.recognizer or r.kind
        engine = engine_for(options.inference, options.enrol)
        backend = make_backend(self.recognizer_choice, self.intended, r.delay_s, self.rng, engine)
        worn = tuple(s for d in devices for s in d.stream_ids)
        streams = getattr(getattr(backend, "recognizer", None), "stream_ids", ())
        if streams and not set(streams) & set(worn):  # before any enrolment on them
            raise ValueError(
                f"{self.recognizer_choice} reads {', '.join(streams)}, none of which the "
                f"operator's devices deliver ({', '.join(worn)}): set the scenario's "
                "operator.devices to what the recogniser was trained on"
            )
        self.enrolment: Enrolment | None = None
        self.enrolment_s = 0.0  # the operator's time in the protocol
        if options.enrol:
            backend = self._enrolled(backend)
        self.recognizer = OnlineRecognizer(
            backend, decision_settings(r, backend, options.rule), worn
        )
        self.commander = Commander(
            scenario.vehicle,
            scenario.commander,
            scenario.operator.position,
            scenario.world.geofence,
        )
        self.decisions: list[Any] = []  # the recogniser's, hop by hop (a live page reads them)
        self.photos: list[tuple[float, np.ndarray]] = []
        self.progress = MissionProgress(scenario)
        self.running = RunningScores(scenario.operator.position, self.env.control_dt)
        self.timings = dict.fromkeys(
            ("synthesis", "recognition", "control_and_physics", "recording", "operator"), 0.0
        )
        self.log = EventLog(self._header(worn, tuple(streams), backend), [self.running])
        if options.out is not None:
            self.log.add_sink(FileSink(Path(options.out)))
        self.recording = None
        if options.record and options.out is not None:
            from simgesture.missions.recording import RecordingSink

            self.recording = RecordingSink(
                Path(options.out) / "recording.rrd",
                scenario,
                self.log.header,
                options.camera_fps,
                lambda t: self.env.onboard_image(),
                options.watch,
                self.running,  # fed by the log before this sink: one tally, not two
            )
            self.log.add_sink(self.recording)
        if self.enrolment is not None:
            self.log.append(
                ENROLMENT,
                None,
                s=self.enrolment_s,
                adapted=self.enrolment.accepted,
                prompted=self.enrolment_prompted,
            )
        operator = ScriptedOperator if scenario.operator.kind == "scripted" else ReactiveOperator
        # each seed: another person; a live person chooses for themselves
        self.performer = (
            None
            if person
            else Performer(
                operator(scenario, seed=self.seed),
                LoggedBody(self.source, self.log),
                scenario.operator.reaction_time_s,
            )
        )
        self._state: str | None = None
        self._goal: object = ()  # as logged: nothing yet
        self._steps = StepBatch()
        self._first_hop = True
        self.alert = NotUnderstoodAlert()
        self.last_alert: Alert | None = None  # what the live page shows
        self._last_verdict = 0.0  # when a window was last classified: the watchdog's feed

    def _header(self, worn: tuple[str, ...], streams: tuple[str, ...], backend) -> dict:
        s, code = self.scenario, code_version()
        return {
            "code": {**code, "id": code_id(code)},
            "scenario": {
                "name": s.name,
                "path": s.path,
                "sha256": hashlib.sha256(s.text.encode()).hexdigest() if s.text else None,
                "text": s.text or None,
            },
            "seed": self.seed,
            "recognizer": {
                "choice": str(self.recognizer_choice),
                "sha256": file_digest(self.recognizer_choice.file),  # its checkpoint's
                "streams": list(streams),
                "fusion": fusion_of(backend),
            },
            "options": {
                "rule": self.recognizer.settings.rule,
                "faults": str(self.faults),
                # each fault whole (its text rounds numbers): the injector is drawn again
                "fault_list": [dataclasses.asdict(f) for f in self.faults.faults],
                "enrol": self.options.enrol,
                "inference": self.options.inference,
                "time_limit_s": s.time_limit_s,
            },
            "source": "live" if self.live else "synthetic",
            "operator": {
                "kind": "person" if self.live else s.operator.kind,
                "participant_seed": None if self.live else s.operator.participant_seed,
                "devices": s.operator.devices,
            },
            "worn": list(worn),
            "hop_s": self.recognizer.hop_s,
            "control_dt": self.env.control_dt,
            # what a live person meant is unknown: the log holds no truth to judge by
            "intent_known": not self.live,
        }

    def _enrolled(self, backend):
        """The model backend adapted to this operator by the enrolment protocol, performed
        in this session with the devices as worn for the mission, by a source of its own (a
        twin), so that the mission's streams are the same with enrolment as without."""
        recognizer = getattr(backend, "recognizer", None)
        if not isinstance(recognizer, Recognizer):
            raise ValueError(
                f"enrolment adapts a model checkpoint (model[:CKPT], a .pt file); "
                f"{self.recognizer_choice} has nothing to adapt"
            )
        # the mission's person and devices as drawn for it, in draws of its own
        source = self.source.twin((*self.source.conditions.seed, 101))
        self.enrolment, session = enrol_operator(
            recognizer,
            source,
            self.scenario.vehicle,
            self.seed,
            self.scenario.commander.vocabulary,
        )
        self.enrolment_s = session.labels[-1].end if session.labels else 0.0
        self.enrolment_prompted = sorted({s.label for s in session.labels} - {NULL_LABEL})
        return ModelBackend(self.enrolment.recognizer)

    # -- readouts ---------------------------------------------------------------------------

    def vehicle_state(self) -> VehicleState:
        return VehicleState.of(self.vehicle)

    def view(self, t: float) -> MissionView:
        target = self.progress.target(self.vehicle.yaw)
        c = self.commander
        return MissionView.of(t, self.vehicle, target, c.state, c.speed_scale)

    @property
    def events(self) -> list[Event]:
        """The command log so far, read from the run log (``run_score.command_log``)."""
        return command_log(self.log.records)

    def _look(self, t: float) -> MissionView:
        """What the operator sees when it looks, logged."""
        view = self.view(t)
        self.log.append(VIEW, t, view=view.to_dict())
        return view

    # -- the loop ---------------------------------------------------------------------------

    def run(
        self,
        progress: Callable[[float, dict[str, float]], None] | None = None,
        pace: Callable[[float], bool] | None = None,
    ) -> MissionScore:
        """Fly or drive the mission to its end and score it; ``progress(t, running scores)``
        every sim second; ``pace(t)`` before each control step (a live run waits there for
        the wall clock) ends the run early when it returns False."""
        started = time.perf_counter()
        dt = self.env.control_dt
        hop = control_steps(self.recognizer.hop_s)
        steps = round(self.scenario.time_limit_s / dt)
        t, ended = 0.0, "time limit"
        for step in range(1, steps + 1):
            if pace is not None and not pace(step * dt):
                ended = "stopped"
                break
            t = step * dt
            if step % hop == 0:
                self._recognise(t)
            if self.performer is not None:
                clock = time.perf_counter()
                self.performer.step(t, self._look)
                self.timings["operator"] += time.perf_counter() - clock
            clock = time.perf_counter()
            events, requests = self.commander.tick(
                t, self.vehicle_state(), self._last_verdict, self.recognizer.sensing_lost
            )
            self._commands(events, requests, t)
            action = self.commander.setpoint(self.vehicle_state(), dt)
            _, _, terminated, _, _ = self.env.step(np.array(action))
            self.vehicle = self.env.readout()
            self._step(t, action)
            self.timings["control_and_physics"] += time.perf_counter() - clock
            if step % PROGRESS_STEPS == 0:
                self._flush_steps()
                if progress is not None:
                    progress(t, self.running.terms())
            if terminated or self.progress.done(self.vehicle):
                ended = "terminated" if terminated else "done"
                break
        self._flush_steps()
        done = self.progress.done(self.vehicle)
        self.log.append(
            END,
            t,
            finished_at=t if done else None,
            pending_goal=self.progress.pending_goal,
            ended=ended,
            wall_s=time.perf_counter() - started,
        )
        return self.score()

    def score(self) -> MissionScore:
        """The score of the log so far (``missions.run_score``)."""
        return score_run(RunLog(tuple(self.log.records), complete=True), self.scenario)

    def _recognise(self, t: float) -> None:
        clock = time.perf_counter()
        chunks = self.injector.apply(self.source.read(t))
        self.timings["synthesis"] += time.perf_counter() - clock
        clock = time.perf_counter()
        decision = self.recognizer.update(t, chunks)
        self.timings["recognition"] += time.perf_counter() - clock
        self.decisions.append(decision)
        if decision.verdict is not None:
            self._last_verdict = t
        clock = time.perf_counter()
        if self.live:  # a person's samples cannot be synthesised again: the log keeps them
            self.log.append(
                SAMPLES, t, chunks=[[c.stream_id, c.start, c.rate_hz, c.values] for c in chunks]
            )
        self.log.append(
            HOP,
            t,
            extras={"chunks": chunks, "skeleton": self.source.skeleton},
            chunks=[[c.stream_id, c.start, len(c.values), c.rate_hz] for c in chunks],
            changes=self._changes(),
            lost=self.recognizer.sensing_lost,
            verdict=verdict_record(decision.verdict),
            decision={
                "gesture": None if decision.gesture is None else decision.gesture.label,
                "reason": decision.reason,
                "repeat": decision.repeat,
            },
        )
        self.timings["recording"] += time.perf_counter() - clock
        accepted = False
        if decision.gesture is not None:
            events, requests = self.commander.on_gesture(
                t, decision.gesture, self.vehicle_state(), decision.repeat
            )
            accepted = any(e.kind == "accepted" for e in events)
            self._commands(events, requests, t)
        verdict = decision.verdict
        shown = verdict is not None and shown_class(verdict.scores, verdict.null) is not None
        alert = self.alert.update(t, shown, accepted, self.progress.current is not None)
        if alert is not None:
            self.last_alert = alert
            self.log.append(ALERT, t, reason=alert.reason)

    def _changes(self) -> list[list[str]]:
        """The streams' changes of state at this hop: at the first, the streams not
        delivering (that the others deliver is no news)."""
        if self._first_hop:
            self._first_hop = False
            return [
                [stream, state.value, f"{stream} {state.value} at the start"]
                for stream, state in self.recognizer.liveness.states.items()
                if state is not Liveness.LIVE
            ]
        return [[c.stream_id, c.state.value, c.describe()] for c in self.recognizer.changes]

    def _commands(self, events: list[Event], requests: list[Request], t: float) -> None:
        for e in events:
            self.log.append(
                COMMAND,
                e.time,
                event=e.kind,
                gesture=e.gesture,
                command=e.command,
                reason=e.reason,
                airborne=self.vehicle.airborne,
            )
        for request in requests:
            self._carry_out(request, t)

    def _carry_out(self, request: Request, t: float) -> None:
        env = self.env
        actions = {
            Request.ARM: lambda: env.arm(),
            Request.TAKEOFF: lambda: env.takeoff(self.scenario.commander.takeoff_height),
            Request.LAND: lambda: env.land(),
            Request.DISARM: lambda: env.disarm(),
            Request.ENABLE: lambda: env.enable_motors(),
            Request.DISABLE: lambda: env.disable_motors(),
            Request.BRAKE_ON: lambda: env.set_brake(True),
            Request.BRAKE_OFF: lambda: env.set_brake(False),
        }
        if request in actions:
            actions[request]()
        elif request is Request.PHOTO:
            self._take_photo(t)

    def _take_photo(self, t: float) -> None:
        image = self.env.onboard_image()
        target = self.progress.photo_target()
        shows = target is not None and self.env.sees(target.position)
        name = f"photo_{len(self.photos):02d}"
        self.photos.append((t, image))
        self.log.append(PHOTO, t, extras={"image": image}, name=name, on_target=shows)
        if shows:
            self.log.append(GOAL_DONE, t, goal=self.progress.photographed())

    def _step(self, t: float, action: list[float]) -> None:
        """One control step: its pose into the batch; the state and goal when they change."""
        v = self.vehicle
        self._steps.add(t, v, action)
        reached = self.progress.reached(v)
        if reached is not None:
            self.log.append(GOAL_DONE, t, goal=reached)
        state = f"{v.mode.name} / {self.commander.state}"
        if state != self._state:
            self._state = state
            self.log.append(STATE, t, state=state)
        goal = self.progress.current
        if goal != self._goal:
            self._goal = goal
            marker = (
                None
                if goal is None
                else {"name": goal.name, "position": goal.position, "radius": goal.radius}
            )
            self.log.append(GOAL, t, goal=marker)

    def _flush_steps(self) -> None:
        if self._steps.t0 is not None:
            fields = self._steps.fields(self.env.control_dt)
            self.log.append_plain(VEHICLE, self._steps.t0, fields)
            self._steps = StepBatch()


def run_scenario(
    scenario: Scenario,
    options: RunOptions = DEFAULT_OPTIONS,
    progress: Callable[[float, dict[str, float]], None] | None = None,
    phase: Callable[[str], None] | None = None,
    person: PhoneSource | None = None,
    pace: Callable[[float], bool] | None = None,
    started: Callable[[Episode], None] | None = None,
) -> MissionScore:
    """Run one mission; write its log, ``score.json`` (and photos) under ``options.out``.
    ``progress(t, running scores)`` about every simulated second; ``phase(what)`` when the
    work after the mission starts (finishing the recording takes seconds). A live run:
    ``person`` flies, ``pace`` as for ``Episode.run``, ``started(episode)`` once it is made.
    A run that raises leaves its log as ``events.partial.jsonl``."""
    episode = Episode(scenario, options, person)
    complete = False
    try:
        if started is not None:
            started(episode)
        score = episode.run(progress, pace)
        complete = True
    finally:
        if episode.recording is not None and phase is not None:
            phase("finishing the recording (its last chunks, then rerun rrd optimize)")
        episode.log.close(complete)
        episode.env.close()
    if options.out is not None:
        from simgesture.missions.recording import write_photos

        out = Path(options.out)
        write_json(out / "score.json", score.to_dict())
        write_photos(out / "photos", episode.photos)
    return score
