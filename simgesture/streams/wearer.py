"""A participant wearing the devices of one session: samples any of them at any times of a
performance. Files (``synth``) and live chunks (``live``) both sample through this."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simgesture.streams.devices import Glove, Phone, Watch, device_kind, standard_devices
from simgesture.streams.operator import ARM, ARM_JOINTS, FINGERS, ImuReadings, OperatorBody
from simgesture.streams.participants import ParticipantStyle, SessionConditions
from simgesture.streams.protocol import Timeline
from simgesture.streams.types import DeviceSpec

WRIST_FLEX = ARM_JOINTS.index("wrist_flex")  # within an arm's joints


@dataclass(frozen=True)
class BodyAt:
    """The body at some times: joint positions (N, 23) and the readings at some sites."""

    q: np.ndarray
    readings: dict[str, ImuReadings]


class Wearer:
    """The participant's body with its devices (a watch and a glove per side, or a phone in
    one hand), as mounted this session."""

    def __init__(
        self,
        participant: ParticipantStyle,
        conditions: SessionConditions,
        rng: np.random.Generator,
        devices: tuple[DeviceSpec, ...] | None = None,
    ) -> None:
        self.body = OperatorBody(participant.upper_arm, participant.forearm)
        self.devices = {d.name: d for d in devices or standard_devices()}
        self._imus: dict[str, Watch | Phone] = {}
        self._gloves: dict[str, Glove] = {}
        for name, device in self.devices.items():
            kind = device_kind(name)
            if kind == "watch":
                self._imus[name] = Watch(conditions.watch_strap[device.side], rng)
            elif kind == "phone":
                self._imus[name] = Phone(conditions.phone_grip[device.side], rng)
            else:
                self._gloves[name] = Glove(
                    participant.glove_gain[device.side], conditions.glove_baseline[device.side], rng
                )

    def draw_noise_from(self, rng: np.random.Generator) -> None:
        """Every device's noise from ``rng`` from now on, each as mounted and fitted still."""
        for device in (*self._imus.values(), *self._gloves.values()):
            device.draw_noise_from(rng)

    def sample(self, device: str, timeline: Timeline, times: np.ndarray) -> dict[str, np.ndarray]:
        """``device``'s values at reference ``times``: a watch's or phone's acc, gyro, quat; a
        glove's capa and its own imu (acc then gyro)."""
        return self.read(device, self.pose_at(timeline, times, (device,)), times)

    def pose_at(self, timeline: Timeline, times: np.ndarray, devices: tuple[str, ...]) -> BodyAt:
        """The body at ``times`` and the inertial readings at ``devices``' sites: the costly,
        noise-free part of sampling, computed once for every device sampled at these times."""
        q, qd, qdd = timeline.kinematics(times)
        return BodyAt(q, self.body.imu(q, qd, qdd, sites=devices))

    def read(self, device: str, body: BodyAt, times: np.ndarray) -> dict[str, np.ndarray]:
        """``device``'s values from ``body`` (``pose_at`` the same ``times``), its noise drawn
        now: devices read in the same order draw the same noise."""
        if device in self._imus:
            return self._imus[device].modalities(body.readings[device], times)
        side = self.devices[device].side
        return self._gloves[device].modalities(
            body.q[:, FINGERS[side]],
            body.q[:, ARM[side].start + WRIST_FLEX],
            body.readings[device],
            times,
        )
