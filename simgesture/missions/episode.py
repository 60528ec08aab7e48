"""The episode loop: operator → synthetic wearables → online recogniser → commander → vehicle,
scored, and recorded to Rerun.

Per control step (100 Hz) the commander turns its current motion into a set-point for the env;
every recognition hop the new sensor chunks go to the recogniser and a decided gesture to the
commander; whenever the synthetic operator is free, the operator picks the next gesture.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from simgesture.envs.quadrotor import QuadrotorEnv
from simgesture.envs.rover import RoverEnv
from simgesture.jsonio import write_json
from simgesture.missions.operators import MissionView, ReactiveOperator, ScriptedOperator
from simgesture.missions.progress import MissionProgress, route_of
from simgesture.missions.recognizers import (
    Intended,
    RecognizerChoice,
    decision_settings,
    make_backend,
)
from simgesture.missions.scenario import Scenario
from simgesture.missions.scenario_checks import control_steps
from simgesture.missions.scoring import (
    EventCounter,
    MissionScore,
    Trace,
    mission_score,
    running_scores,
    safety_event,
)
from simgesture.recognition.online import ModelBackend, OnlineRecognizer
from simgesture.streams.devices import standard_devices
from simgesture.streams.live import SyntheticSource
from simgesture.streams.participants import make_participant, make_session
from simgesture.teleop.commander import Commander, Request, VehicleState
from simgesture.vocabulary import GESTURES, Vehicle

CONTACT_CHATTER_S = 0.5  # contacts closer together than this are one collision
LOOK_S = 0.25  # s between the operator's looks at the vehicle while performing
PROGRESS_STEPS = 100  # control steps (1 s) between progress reports


@dataclass(frozen=True)
class RunOptions:
    # Overrides the scenario's: a RecognizerChoice, or its string (model[:CKPT], oracle, ...),
    # parsed here (a bad one raises at once).
    recognizer: RecognizerChoice | str | None = None
    rule: str | None = None  # overrides the scenario's decision rule: agreement | evidence
    seed: int | None = None  # overrides the scenario's default seed
    out: Path | None = None  # where score.json, photos/ and recording.rrd go
    camera_fps: float = 2.0  # onboard frames into the recording; 0 = no camera
    record: bool = True

    def __post_init__(self) -> None:
        if isinstance(self.recognizer, str):
            object.__setattr__(self, "recognizer", RecognizerChoice.parse(self.recognizer))
        elif not isinstance(self.recognizer, RecognizerChoice | None):
            raise TypeError(
                f"recognizer: expected a string or a RecognizerChoice, got {self.recognizer!r}"
            )
        if self.seed is not None and self.seed < 0:
            raise ValueError(f"seed must be at least 0, got {self.seed}")
        if not (math.isfinite(self.camera_fps) and self.camera_fps >= 0):
            raise ValueError(
                f"camera_fps must be a finite number at least 0, got {self.camera_fps}"
            )


class Episode:
    """One mission run."""

    def __init__(self, scenario: Scenario, options: RunOptions = RunOptions()) -> None:
        self.scenario, self.options = scenario, options
        self.seed = scenario.seed if options.seed is None else options.seed
        self.rng = np.random.default_rng((self.seed, 7))
        env_class = QuadrotorEnv if scenario.vehicle == Vehicle.QUADROTOR else RoverEnv
        self.env = env_class(world=scenario.world)
        self.env.reset(seed=self.seed, options={"start": scenario.start})
        self.vehicle = self.env.readout()
        devices = standard_devices()
        # Each seed is another operator (a style the bundled recogniser never saw: the
        # scenario's participant_seed draws them) in another session.
        style = make_participant(self.seed, scenario.operator.participant_seed)
        conditions = make_session(style, 0, 0, self.seed, tuple(d.name for d in devices))
        self.source = SyntheticSource(style, conditions)
        self.intended = Intended(self.source)
        r = scenario.recognizer
        self.recognizer_choice = r.kind if options.recognizer is None else options.recognizer
        backend = make_backend(self.recognizer_choice, self.intended, r.delay_s, self.rng)
        self.recognizer = OnlineRecognizer(backend, decision_settings(r, backend, options.rule))
        self.commander = Commander(
            scenario.vehicle,
            scenario.commander,
            scenario.operator.position,
            scenario.world.geofence,
        )
        operator = ScriptedOperator if scenario.operator.kind == "scripted" else ReactiveOperator
        self.operator = operator(scenario, seed=self.seed)  # each seed: another person
        self.trace = Trace(collisions=EventCounter(round(CONTACT_CHATTER_S / self.env.control_dt)))
        self.events: list[Any] = []
        self.decisions: list[Any] = []
        self.photos: list[tuple[float, np.ndarray, bool]] = []
        self.progress = MissionProgress(scenario)
        self._next_choice = self._next_look = 0.0
        self._last_decision = self._last_sample = 0.0
        self._logged_events = 0
        self.timings = dict.fromkeys(
            ("synthesis", "recognition", "control_and_physics", "recording", "operator"), 0.0
        )
        self.recording = None
        if options.record and options.out is not None:
            from simgesture.missions.recording import EpisodeRecording

            backend = self.recognizer.backend
            streams = (
                backend.recognizer.stream_ids
                if isinstance(backend, ModelBackend)
                else [s for d in devices for s in d.stream_ids]
            )
            self.recording = EpisodeRecording(
                Path(options.out) / "recording.rrd",
                scenario,
                self.seed,
                str(self.recognizer_choice),
                [g.label for g in GESTURES],
                list(streams),
                options.camera_fps,
                backend,
            )

    # -- readouts ---------------------------------------------------------------------------

    def vehicle_state(self) -> VehicleState:
        return VehicleState.of(self.vehicle)

    def view(self, t: float) -> MissionView:
        v = self.vehicle
        target = self.progress.target(v.yaw)
        return MissionView(
            t,
            v.position,
            v.yaw,
            v.ground_speed,
            v.yaw_rate,
            v.mode,
            v.armed,
            *(target or (None, 0.0, False, False))[:3],
            target is None,
            self.commander.state,
            target is not None and target.precise,
            self.commander.speed_scale,
        )

    # -- the loop ---------------------------------------------------------------------------

    def run(
        self, progress: Callable[[float, dict[str, float]], None] | None = None
    ) -> MissionScore:
        """Fly or drive the mission to its end and score it; ``progress(t, running scores)``
        every sim second."""
        started = time.perf_counter()
        dt = self.env.control_dt
        hop = control_steps(self.recognizer.hop_s)
        steps = round(self.scenario.time_limit_s / dt)
        t = 0.0
        for step in range(1, steps + 1):
            t = step * dt
            if step % hop == 0:
                self._recognise(t)
            clock = time.perf_counter()
            self._choose_gesture(t)
            self.timings["operator"] += time.perf_counter() - clock
            clock = time.perf_counter()
            events, requests = self.commander.tick(
                t, self.vehicle_state(), self._last_decision, self._last_sample
            )
            self._log(events, requests, t)
            action = self.commander.setpoint(self.vehicle_state(), dt)
            _, _, terminated, _, _ = self.env.step(np.array(action))
            self.vehicle = self.env.readout()
            self._score_step(t)
            self.timings["control_and_physics"] += time.perf_counter() - clock
            if self.recording is not None:
                clock = time.perf_counter()
                v = self.vehicle
                self.recording.step(
                    t,
                    np.array(v.position),
                    np.array(v.quaternion),
                    action,
                    f"{v.mode.name} / {self.commander.state}",
                    self.progress.current,
                )
                self.timings["recording"] += time.perf_counter() - clock
            if progress is not None and step % PROGRESS_STEPS == 0:
                progress(t, running_scores(self.trace))
            if terminated or self.progress.done(self.vehicle):
                break
        self.trace.finished_at = t if self.progress.done(self.vehicle) else None
        return self.score(t, time.perf_counter() - started)

    def score(self, t: float, wall: float) -> MissionScore:
        return mission_score(
            self.scenario,
            self.trace,
            self.source.labels,
            route_of(self.scenario),
            self.progress.pending_goal,
            t,
            wall,
            recognizer=str(self.recognizer_choice),
            rule=self.recognizer.settings.rule,
            seed=self.seed,
        )

    def _recognise(self, t: float) -> None:
        clock = time.perf_counter()
        chunks = self.source.read(t)
        if chunks:
            self._last_sample = t
        self.timings["synthesis"] += time.perf_counter() - clock
        clock = time.perf_counter()
        decision = self.recognizer.update(t, chunks)
        self.timings["recognition"] += time.perf_counter() - clock
        self._last_decision = t
        self.decisions.append(decision)
        if decision.gesture is not None:
            self._command(t, decision)
        if self.recording is not None:
            clock = time.perf_counter()
            self.recording.hop(
                t,
                chunks,
                decision,
                self.source,
                self.events[self._logged_events :],
                self.env.onboard_image,
            )
            self._logged_events = len(self.events)
            self.recording.scores(t, running_scores(self.trace))
            self.timings["recording"] += time.perf_counter() - clock

    def _command(self, t: float, decision) -> None:
        self.trace.decided.append((t, decision.gesture.label))
        events, requests = self.commander.on_gesture(
            t, decision.gesture, self.vehicle_state(), decision.repeat
        )
        if events and events[0].kind == "accepted":
            now = self.intended(t - self.scenario.recognizer.delay_s)
            intended = self.intended(t)
            truth = now or intended
            self.trace.accepted.append(
                (t, decision.gesture.label, truth[0].label if truth else None)
            )
            if truth is None or truth[0] is not decision.gesture:
                kind = safety_event(decision.gesture, self.vehicle.airborne)
                if kind is not None:
                    self.trace.safety_events.append((t, kind))
            if truth and truth[0] is decision.gesture and truth[1] not in self.trace.onsets:
                onset = self.source.labels[truth[1]].start
                self.trace.onsets[truth[1]] = onset
                self.trace.latencies.append(t - onset)
        self._log(events, requests, t)

    def _choose_gesture(self, t: float) -> None:
        busy = t < self._next_choice or self.source.busy_until > t
        if busy and t >= self._next_look:  # it watches for an answer while performing
            self.operator.watch(self.view(t))
            self._next_look = t + LOOK_S
        if busy:
            return
        performance = self.operator.next_gesture(self.view(t))
        self._next_look = t + LOOK_S
        if performance is None:
            self._next_choice = t + 0.25
            return
        segment = self.source.perform(performance.gesture, at=t, emphasis=performance.emphasis)
        self._next_choice = segment.end + self.scenario.operator.reaction_time_s

    def _log(self, events, requests, t: float) -> None:
        self.events.extend(events)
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
        self.photos.append((t, image, shows))
        self.trace.photos.append((t, shows))
        if self.recording is not None:
            self.recording.photo(t, image, f"photo_{len(self.photos) - 1:02d}")
        if shows:
            self.trace.goal_times[self.progress.photographed()] = t

    def _score_step(self, t: float) -> None:
        position = self.vehicle.position
        self.trace.positions.append(position)
        self.trace.collisions.update(self.vehicle.collided)
        self.trace.breaches.update(self.vehicle.geofence_breach)
        ox, oy = self.scenario.operator.position
        self.trace.operator_distances.append(math.hypot(position[0] - ox, position[1] - oy))
        reached = self.progress.reached(self.vehicle)
        if reached is not None:
            self.trace.goal_times[reached] = t

    # -- scores -----------------------------------------------------------------------------


def run_scenario(
    scenario: Scenario,
    options: RunOptions = RunOptions(),
    progress: Callable[[float, dict[str, float]], None] | None = None,
) -> MissionScore:
    """Run one mission; write ``score.json`` (and photos) under ``options.out``."""
    episode = Episode(scenario, options)
    try:
        score = episode.run(progress)
    finally:
        if episode.recording is not None:
            episode.recording.close(episode.source.time, episode.source)
        episode.env.close()
    if options.out is not None:
        from simgesture.missions.recording import write_photos

        out = Path(options.out)
        write_json(out / "score.json", score.to_dict())
        write_photos(out / "photos", [(t, image) for t, image, _ in episode.photos])
    return score
