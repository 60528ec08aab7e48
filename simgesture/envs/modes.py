"""The vehicles' modes, importable without MuJoCo (the command layer and the operators read
them; the envs set them)."""

from __future__ import annotations

import enum


class FlightMode(enum.IntEnum):
    """The quadrotor's flight mode; its value is the observation's last element."""

    DISARMED = 0  # rotors off
    LANDED = 1  # armed, on the ground, rotors at idle
    TAKING_OFF = 2  # climbing to the take-off height; actions are ignored
    FLYING = 3  # actions are velocity commands
    LANDING = 4  # descending until touchdown; actions are ignored


class DriveMode(enum.IntEnum):
    """The rover's drive mode; its value is the observation's last element."""

    DISABLED = 0  # motors off: wheels turn freely
    ENABLED = 1  # actions are (v, ω) commands
    BRAKED = 2  # motors hold the wheels still; actions are ignored


VehicleMode = FlightMode | DriveMode


def mode_in(mode: VehicleMode, *modes: VehicleMode) -> bool:
    """``mode`` is one of ``modes``, by identity: as IntEnums, ``DriveMode.ENABLED`` equals
    ``FlightMode.LANDED`` (both 1), so ``in`` would confuse the vehicles."""
    return any(mode is m for m in modes)
