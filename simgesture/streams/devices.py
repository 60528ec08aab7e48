"""The wearables: smartwatches (~100 Hz) and capacitive gloves (~50 Hz) as consumer devices,
and a phone held in the hand (~60 Hz, as a browser delivers its motion events).

Each device samples on its own clock (offset, drift, timestamp jitter, the occasional dropped
sample), adds the noise and bias of a consumer IMU, and writes in the recorded format's units:
acceleration in g with gravity, rotation rate in rad/s, a unit orientation quaternion (w, x, y,
z) against its own vertical-z reference frame of arbitrary heading, capacitance in raw counts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simgesture import rotation
from simgesture.streams.operator import ImuReadings
from simgesture.streams.participants import DeviceClock
from simgesture.streams.types import DEVICE_SETS, DeviceSpec, Manifest
from simgesture.vocabulary import CLASS_NAMES, NULL_LABEL, SYNC_LABEL

STANDARD_GRAVITY = 9.80665  # m/s^2 per g

WATCH_MODALITIES = {
    "acc": ("accelerationX", "accelerationY", "accelerationZ"),
    "gyro": ("rotationRateX", "rotationRateY", "rotationRateZ"),
    "quat": ("quaternionW", "quaternionX", "quaternionY", "quaternionZ"),
}
GLOVE_MODALITIES = {"capa": ("cap_0", "cap_1", "cap_2", "cap_3")}
GLOVE_IMU_COLUMNS = ("accX", "accY", "accZ", "gyroX", "gyroY", "gyroZ")
WATCH_RATE_HZ, GLOVE_RATE_HZ = 100.0, 50.0
# Chromium and iOS Safari fire devicemotion at about 60 Hz, their timestamps jittered by the
# event loop by a few milliseconds, and now and then an event late or lost.
PHONE_RATE_HZ = 60.0
PHONE_RATE_TOLERANCE = 0.3  # a browser's rate wanders more than a watch's
DEVICE_KINDS = ("watch", "glove", "phone")

# Written precision: a 16-bit IMU resolves ~0.5 mg and ~1 mdps; the writer and the
# synthesiser both round to these, so a round trip through files is exact.
DECIMALS = {
    "time": 6,
    **dict.fromkeys(WATCH_MODALITIES["acc"], 5),
    **dict.fromkeys(WATCH_MODALITIES["gyro"], 5),
    **dict.fromkeys(WATCH_MODALITIES["quat"], 6),
    **dict.fromkeys(GLOVE_MODALITIES["capa"], 0),
    **dict.fromkeys(GLOVE_IMU_COLUMNS, 4),
}


def standard_devices() -> tuple[DeviceSpec, ...]:
    """The marshalling set: a watch and a glove on each side (eight modality streams)."""
    devices = []
    for side in ("left", "right"):
        devices.append(
            DeviceSpec(
                f"watch_{side}",
                side,
                WATCH_RATE_HZ,
                dict(WATCH_MODALITIES),
                sync_columns=WATCH_MODALITIES["acc"],
            )
        )
        devices.append(
            DeviceSpec(
                f"glove_{side}",
                side,
                GLOVE_RATE_HZ,
                dict(GLOVE_MODALITIES),
                sync_columns=GLOVE_IMU_COLUMNS[:3],
            )
        )
    return tuple(devices)


def phone_devices(side: str = "right") -> tuple[DeviceSpec, ...]:
    """A phone in one hand: its acc (g), gyro (rad/s) and orientation quaternion, the
    watch's modalities and units (a browser's are converted on arrival)."""
    if side not in ("left", "right"):
        raise ValueError(f"a phone is held in the left or right hand, not {side!r}")
    return (
        DeviceSpec(
            f"phone_{side}",
            side,
            PHONE_RATE_HZ,
            dict(WATCH_MODALITIES),
            sync_columns=WATCH_MODALITIES["acc"],
            rate_tolerance=PHONE_RATE_TOLERANCE,
        ),
    )


def device_set(name: str) -> tuple[DeviceSpec, ...]:
    """The devices a set's name stands for (one of ``types.DEVICE_SETS``)."""
    if name == "marshalling":
        return standard_devices()
    if name in DEVICE_SETS:
        return phone_devices(name.removeprefix("phone-"))
    raise ValueError(f"unknown device set {name!r}: expected one of {', '.join(DEVICE_SETS)}")


def device_kind(name: str) -> str:
    """``watch``, ``glove`` or ``phone``: what a device named ``<kind>_<side>`` is."""
    kind = name.split("_", 1)[0]
    if kind not in DEVICE_KINDS:
        raise ValueError(f"no device model for {name!r}: expected watch_*, glove_* or phone_*")
    return kind


def standard_manifest(
    name: str = "marshalling-synthetic",
    sync_method: str = "claps",
    devices: tuple[DeviceSpec, ...] | None = None,
) -> Manifest:
    """The manifest of a synthetic dataset of ``devices`` (the marshalling set by default)."""
    return Manifest(
        name=name,
        classes=CLASS_NAMES,
        devices=devices or standard_devices(),
        null_label=NULL_LABEL,
        sync_label=SYNC_LABEL,
        sync_method=sync_method,
    )


@dataclass(frozen=True)
class ImuNoise:
    """Consumer-grade IMU errors (1 sigma)."""

    acc_noise: float = 0.002  # g per sample
    acc_bias: float = 0.01  # g, per session
    gyro_noise: float = 0.004  # rad/s per sample
    gyro_bias: float = 0.008  # rad/s, per session
    heading_walk: float = 0.002  # rad per sqrt(s): slow drift of the fused heading


@dataclass(frozen=True)
class SampleTiming:
    """How irregularly a kind of device samples: timestamp jitter (s, 1 sigma) and the chance
    that a run of one to three samples is lost."""

    jitter_s: float = 0.0004
    drop_probability: float = 0.0015


SAMPLE_TIMING = {
    "watch": SampleTiming(),
    "glove": SampleTiming(),
    "phone": SampleTiming(jitter_s=0.0025, drop_probability=0.01),
}


@dataclass(frozen=True)
class SampleTimes:
    """When a device sampled: its own timestamps and the same instants on the reference
    timeline."""

    device: np.ndarray
    reference: np.ndarray


def sample_times(
    clock: DeviceClock,
    rate_hz: float,
    end_reference: float,
    rng: np.random.Generator,
    timing: SampleTiming = SampleTiming(),
) -> SampleTimes:
    """Nominal ticks of the device clock from its start to ``end_reference``, with ``timing``'s
    jitter and occasional runs of one to three dropped samples."""
    span = clock.to_device(np.array([end_reference]))[0] - clock.origin
    ticks = clock.origin + np.arange(int(span * rate_hz)) / rate_hz
    jitter = rng.normal(0.0, timing.jitter_s, len(ticks))
    ticks = ticks + np.clip(jitter, -0.3 / rate_hz, 0.3 / rate_hz)
    keep = np.ones(len(ticks), dtype=bool)
    for start in np.flatnonzero(rng.random(len(ticks)) < timing.drop_probability):
        keep[start : start + int(rng.integers(1, 4))] = False
    keep[[0, -1]] = True
    device = np.round(ticks[keep], DECIMALS["time"])
    return SampleTimes(device, clock.to_reference(device))


class _Imu:
    """An IMU's session-long state: biases and a slowly drifting heading reference."""

    def __init__(self, mount: np.ndarray, noise: ImuNoise, rng: np.random.Generator) -> None:
        self.mount, self.noise, self.rng = mount, noise, rng
        self.acc_bias = rng.normal(0.0, noise.acc_bias, 3)
        self.gyro_bias = rng.normal(0.0, noise.gyro_bias, 3)
        self.yaw = float(rng.uniform(0.0, 2 * np.pi))
        self.last_time: float | None = None

    def read(self, readings: ImuReadings, times: np.ndarray) -> dict[str, np.ndarray]:
        """Site readings → device axes with noise and bias: acc (g), gyro, quat."""
        noise, rng, n = self.noise, self.rng, len(times)
        inverse_mount = rotation.conjugate(self.mount)
        acc = rotation.rotate(inverse_mount, readings.acc) / STANDARD_GRAVITY
        acc += self.acc_bias + rng.normal(0.0, noise.acc_noise, (n, 3))
        gyro = rotation.rotate(inverse_mount, readings.gyro)
        gyro += self.gyro_bias + rng.normal(0.0, noise.gyro_noise, (n, 3))
        previous = times[0] if self.last_time is None else self.last_time
        steps = (
            rng.normal(0.0, 1.0, n) * noise.heading_walk * np.sqrt(np.diff(times, prepend=previous))
        )
        yaw = self.yaw + np.cumsum(steps)
        self.yaw, self.last_time = float(yaw[-1]), float(times[-1])
        heading = rotation.from_axis_angle(np.array([0.0, 0.0, 1.0]), yaw)
        orientation = rotation.multiply(rotation.multiply(heading, readings.quat), self.mount)
        return {"acc": acc, "gyro": gyro, "quat": rotation.canonical(orientation)}


def written_precision(values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """A watch's or phone's acc, gyro and quat rounded as the recorded format writes them."""
    return {m: np.round(v, DECIMALS[WATCH_MODALITIES[m][0]]) for m, v in values.items()}


class _WornImu:
    """An IMU worn as some mount (``_imu``), read in the recorded format's precision."""

    _imu: _Imu

    def modalities(self, readings: ImuReadings, times: np.ndarray) -> dict[str, np.ndarray]:
        """acc (N, 3) g, gyro (N, 3) rad/s, quat (N, 4), rounded to the written precision."""
        return written_precision(self._imu.read(readings, times))

    def draw_noise_from(self, rng: np.random.Generator) -> None:
        """Its noise from ``rng`` from now on; its biases and heading stay as drawn."""
        self._imu.rng = rng


class Watch(_WornImu):
    """A smartwatch strapped on with rotation ``strap`` (rad) about the forearm (its x axis)."""

    def __init__(
        self, strap: float, rng: np.random.Generator, noise: ImuNoise = ImuNoise()
    ) -> None:
        self._imu = _Imu(rotation.from_axis_angle(np.array([1.0, 0.0, 0.0]), strap), noise, rng)


class Phone(_WornImu):
    """A phone held in the hand with ``grip`` (rad: rotations about its x, y, z axes) against
    the palm's frame: the same IMU model and modalities as a watch's, mounted otherwise."""

    def __init__(
        self, grip: np.ndarray, rng: np.random.Generator, noise: ImuNoise = ImuNoise()
    ) -> None:
        mount = np.array([1.0, 0.0, 0.0, 0.0])
        for axis, angle in zip(np.eye(3), grip, strict=True):
            mount = rotation.multiply(mount, rotation.from_axis_angle(axis, angle))
        self._imu = _Imu(mount, noise, rng)


@dataclass(frozen=True)
class CapacitiveModel:
    """Counts per channel: baseline + gain × response to flexion and contact + drift + noise."""

    flexion_counts: float = 420.0  # counts at full flexion
    contact_counts: float = 160.0  # fingers pressed into the palm (a fist)
    wrist_counts: float = 300.0  # at full wrist flexion
    drift: float = 1.5  # counts per sqrt(s), random walk
    noise: float = 3.0  # counts per sample


class Glove:
    """A capacitive glove: four channels (thumb, index, middle-to-little, wrist) responding
    to flexion and contact, with its fit's gain and baseline, plus its own small IMU."""

    def __init__(
        self,
        gain: np.ndarray,
        baseline: np.ndarray,
        rng: np.random.Generator,
        model: CapacitiveModel = CapacitiveModel(),
        noise: ImuNoise = ImuNoise(),
    ) -> None:
        self.gain, self.model, self.rng = gain, model, rng
        self.offset = np.array(baseline, dtype=float)  # baseline plus drift so far
        self.last_time: float | None = None
        self._imu = _Imu(np.array([1.0, 0.0, 0.0, 0.0]), noise, rng)

    def draw_noise_from(self, rng: np.random.Generator) -> None:
        """Its noise and drift from ``rng`` from now on; its fit stays as drawn."""
        self.rng = self._imu.rng = rng

    def modalities(
        self, fingers: np.ndarray, wrist_flex: np.ndarray, readings: ImuReadings, times: np.ndarray
    ) -> dict[str, np.ndarray]:
        """capa (N, 4) counts from finger and wrist flexion (rad); imu (N, 6): acc g, gyro."""
        model, rng, n = self.model, self.rng, len(times)
        flex = np.clip(fingers / np.radians(95.0), 0.0, 1.2)
        response = np.empty((n, 4))
        response[:, :3] = model.flexion_counts * flex**1.4 + model.contact_counts / (
            1.0 + np.exp(-(flex - 0.85) / 0.04)
        )
        response[:, 3] = model.wrist_counts * np.abs(wrist_flex) / np.radians(70.0)
        previous = times[0] if self.last_time is None else self.last_time
        walk = (
            np.cumsum(
                rng.normal(0.0, 1.0, (n, 4))
                * model.drift
                * np.sqrt(np.diff(times, prepend=previous))[:, None],
                axis=0,
            )
            + self.offset
        )
        self.offset, self.last_time = walk[-1], float(times[-1])
        counts = walk + self.gain * response + rng.normal(0.0, model.noise, (n, 4))
        imu = self._imu.read(readings, times)
        return {
            "capa": np.round(counts),
            "imu": np.round(
                np.concatenate([imu["acc"], imu["gyro"]], axis=1), DECIMALS[GLOVE_IMU_COLUMNS[0]]
            ),
        }


_FILE_COLUMNS = {**WATCH_MODALITIES, **GLOVE_MODALITIES, "imu": GLOVE_IMU_COLUMNS}


def file_columns(values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """A device's values (by modality) as its file's named columns, in file order."""
    return {name: values[m][:, k] for m in values for k, name in enumerate(_FILE_COLUMNS[m])}
