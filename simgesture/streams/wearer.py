"""A participant wearing the devices of one session: samples any of them at any times of a
performance. Files (``synth``) and live chunks (``live``) both sample through this."""

from __future__ import annotations

import numpy as np

from simgesture.streams.devices import Glove, Watch, standard_devices
from simgesture.streams.operator import ARM, FINGERS, OperatorBody
from simgesture.streams.participants import ParticipantStyle, SessionConditions
from simgesture.streams.protocol import Timeline
from simgesture.streams.types import DeviceSpec

WRIST_FLEX = 5  # index of wrist flexion within an arm's joints


class Wearer:
    """The participant's body with a watch and a glove per side, as mounted this session."""

    def __init__(
        self,
        participant: ParticipantStyle,
        conditions: SessionConditions,
        rng: np.random.Generator,
        devices: tuple[DeviceSpec, ...] | None = None,
    ) -> None:
        self.body = OperatorBody(participant.upper_arm, participant.forearm)
        self.devices = {d.name: d for d in devices or standard_devices()}
        self._watches: dict[str, Watch] = {}
        self._gloves: dict[str, Glove] = {}
        for name, device in self.devices.items():
            if name.startswith("watch"):
                self._watches[name] = Watch(conditions.watch_strap[device.side], rng)
            elif name.startswith("glove"):
                self._gloves[name] = Glove(
                    participant.glove_gain[device.side], conditions.glove_baseline[device.side], rng
                )
            else:
                raise ValueError(f"no device model for {name!r}: expected watch_* or glove_*")

    def sample(self, device: str, timeline: Timeline, times: np.ndarray) -> dict[str, np.ndarray]:
        """``device``'s values at reference ``times``: a watch's acc, gyro, quat; a glove's
        capa and its own imu (acc then gyro)."""
        q, qd, qdd = timeline.kinematics(times)
        readings = self.body.imu(q, qd, qdd, sites=(device,))[device]
        if device in self._watches:
            return self._watches[device].modalities(readings, times)
        side = self.devices[device].side
        return self._gloves[device].modalities(
            q[:, FINGERS[side]], q[:, ARM[side].start + WRIST_FLEX], readings, times
        )
