"""Sensor faults, injected into streams as they are delivered: seeded and reproducible.

A ``FaultSet`` changes the chunks a live source delivers (``FaultSet.injector(seed)`` gives an
``Injector`` for one run), so a synthetic operator and a replayed session fail the same way.
Each fault is written one way, in a scenario's ``[[faults]]`` tables or as text (a study's
``--faults`` and ``run --faults``), times in seconds of the mission:

====================================  =======================================================
text                                  what happens
====================================  =======================================================
``drop:DEVICE@START[+DURATION]``      DEVICE delivers nothing from START, for DURATION s
                                      (for good without); DEVICE ``all`` is every device
``loss:FRACTION[/BURST]``             every device loses FRACTION of its 50 ms packets, in
                                      bursts of BURST packets on average (default 2)
``clock:DEVICE@START=STEP``           DEVICE's timestamps step by STEP s at START
``drift:DEVICE=PPM``                  DEVICE's clock runs PPM parts per million fast
``flat:GLOVE@START[+DURATION]``       the glove stops touching: capacitance flat, each
                                      channel at the lowest it had read
``slip:WATCH@START=DEGREES``          the watch turns DEGREES about the forearm at START
``noise:DEVICE@START+DURATION=SCALE``  a noise burst: Gaussian noise of SCALE times each
                                      channel's spread so far
====================================  =======================================================

Several faults are joined by ``&`` (``drop:watch_left@30+30&loss:0.3``); ``none`` is no fault.
In TOML each is a table with ``kind`` and the same fields by name (``device``, ``start``,
``duration``, ``fraction``, ``burst``, ``step``, ``ppm``, ``degrees``, ``scale``).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from simgesture import rotation
from simgesture.streams.types import StreamChunk, device_of, modality_of

DEVICES = ("watch_left", "watch_right", "glove_left", "glove_right")
ALL = "all"
PACKET_S = 0.05  # a packet of one device's samples, as its radio sends them
DEFAULT_BURST = 2.0  # packets per burst of loss
NONE = "none"


class FaultError(ValueError):
    """A fault specification that cannot be used; the message names the key and the problem."""


@dataclass(frozen=True)
class Fault:
    """One fault: ``kind`` and what it needs (the fields it does not need are None)."""

    kind: str
    device: str | None = None
    start: float | None = None
    duration: float | None = None  # None: for good
    fraction: float | None = None
    burst: float | None = None
    step: float | None = None
    ppm: float | None = None
    degrees: float | None = None
    scale: float | None = None

    @property
    def end(self) -> float:
        start = self.start or 0.0
        return math.inf if self.duration is None else start + self.duration

    def active(self, times: np.ndarray) -> np.ndarray:
        """Which of the sample ``times`` it affects."""
        return (times >= (self.start or 0.0)) & (times < self.end)

    def touches(self, device: str) -> bool:
        return self.device in (None, ALL, device)

    def __str__(self) -> str:
        k, d = self.kind, self.device
        if k == "loss":
            burst = "" if self.burst == DEFAULT_BURST else f"/{self.burst:g}"
            return f"loss:{self.fraction:g}{burst}"
        if k == "drift":
            return f"drift:{d}={self.ppm:g}"
        if k == "clock":
            return f"clock:{d}@{self.start:g}={self.step:g}"
        if k == "slip":
            return f"slip:{d}@{self.start:g}={self.degrees:g}"
        span = f"@{self.start:g}" + ("" if self.duration is None else f"+{self.duration:g}")
        if k == "noise":
            return f"noise:{d}{span}={self.scale:g}"
        return f"{k}:{d}{span}"  # drop, flat


# kind -> (required fields, optional fields); every kind but loss names a device
_FIELDS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "drop": (("device", "start"), ("duration",)),
    "loss": (("fraction",), ("burst",)),
    "clock": (("device", "start", "step"), ()),
    "drift": (("device", "ppm"), ()),
    "flat": (("device", "start"), ("duration",)),
    "slip": (("device", "start", "degrees"), ()),
    "noise": (("device", "start", "duration", "scale"), ()),
}
KINDS = tuple(_FIELDS)


def fault_from_table(table: Mapping[str, Any], where: str) -> Fault:
    """A fault from its fields by name (a ``[[faults]]`` table); errors name ``where``."""
    kind = table.get("kind")
    if kind not in _FIELDS:
        raise FaultError(f"{where}: kind must be one of {', '.join(KINDS)}, got {kind!r}")
    required, optional = _FIELDS[kind]
    unknown = sorted(set(table) - {"kind", *required, *optional})
    if unknown:
        raise FaultError(
            f"{where}: a {kind} fault has no {', '.join(unknown)} "
            f"(it takes {', '.join(required + optional)})"
        )
    missing = [name for name in required if name not in table]
    if missing:
        raise FaultError(f"{where}: a {kind} fault needs {', '.join(missing)}")
    values: dict[str, Any] = {"kind": kind}
    for name in required + optional:
        if name in table:
            values[name] = _checked(kind, name, table[name], where)
    if kind == "loss":
        values.setdefault("burst", DEFAULT_BURST)
    return Fault(**values)


def _checked(kind: str, name: str, value: Any, where: str) -> Any:
    if name == "device":
        allowed = {
            "flat": tuple(d for d in DEVICES if d.startswith("glove")),
            "slip": tuple(d for d in DEVICES if d.startswith("watch")),
        }.get(kind, (*DEVICES, ALL) if kind == "drop" else DEVICES)
        if value not in allowed:
            raise FaultError(
                f"{where}: device {value!r} is not one a {kind} fault can touch "
                f"({', '.join(allowed)})"
            )
        return value
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise FaultError(f"{where}: {name} must be a finite number, got {value!r}")
    value = float(value)
    if name in ("start",) and value < 0:
        raise FaultError(f"{where}: start must be at least 0 s, got {value:g}")
    if name in ("duration", "scale", "burst") and value <= 0:
        raise FaultError(f"{where}: {name} must be above 0, got {value:g}")
    if name == "burst" and value < 1:
        raise FaultError(f"{where}: burst is in packets, at least 1, got {value:g}")
    if name == "fraction" and not 0 <= value < 1:
        raise FaultError(f"{where}: fraction must be within [0, 1), got {value:g}")
    return value


_TEXT = re.compile(
    r"^(?P<kind>[a-z]+):(?P<head>[^@=/+]+)(?:/(?P<burst>[^@=+]+))?"
    r"(?:@(?P<start>[^+=]+))?(?:\+(?P<duration>[^=]+))?(?:=(?P<value>.+))?$"
)
_VALUE_FIELD = {"clock": "step", "drift": "ppm", "slip": "degrees", "noise": "scale"}


def parse_fault(text: str, where: str = "--faults") -> Fault:
    """One fault from its text (see the module docstring)."""
    match = _TEXT.match(text.strip())
    if match is None or match["kind"] not in _FIELDS:
        raise FaultError(
            f"{where}: {text!r} is not a fault: expected KIND:... with KIND one of "
            f"{', '.join(KINDS)} (for example drop:watch_left@30+30 or loss:0.3)"
        )
    kind, parts = match["kind"], match.groupdict()
    table: dict[str, Any] = {"kind": kind}
    if kind == "loss":
        table["fraction"] = _number(parts["head"], "fraction", text, where)
        if parts["burst"] is not None:
            table["burst"] = _number(parts["burst"], "burst", text, where)
    else:
        table["device"] = parts["head"]
    for name in ("start", "duration"):
        if parts[name] is not None:
            table[name] = _number(parts[name], name, text, where)
    if parts["value"] is not None:
        if kind not in _VALUE_FIELD:
            raise FaultError(f"{where}: {text!r}: a {kind} fault takes no =VALUE")
        table[_VALUE_FIELD[kind]] = _number(parts["value"], _VALUE_FIELD[kind], text, where)
    return fault_from_table(table, f"{where}: {text!r}")


def _number(text: str, name: str, whole: str, where: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise FaultError(f"{where}: {whole!r}: {name} {text!r} is not a number") from None


@dataclass(frozen=True)
class FaultSet:
    """The faults of one run, applied in a fixed order: the readings first (flat, slip,
    noise), then the timestamps (clock, drift), then delivery (drop, loss)."""

    faults: tuple[Fault, ...] = ()

    @classmethod
    def parse(cls, text: str, where: str = "--faults") -> FaultSet:
        """``none``, or faults joined by ``&``."""
        text = text.strip()
        if text == NONE:
            return cls()
        if not text:
            raise FaultError(f"{where}: an empty fault set (use {NONE!r} for no fault)")
        return cls(tuple(parse_fault(part, where) for part in text.split("&")))

    @classmethod
    def from_tables(cls, tables: Iterable[Mapping[str, Any]], where: str) -> FaultSet:
        return cls(
            tuple(fault_from_table(t, f"{where}[[faults]] #{i + 1}") for i, t in enumerate(tables))
        )

    def __add__(self, other: FaultSet) -> FaultSet:
        return FaultSet(self.faults + other.faults)

    def __bool__(self) -> bool:
        return bool(self.faults)

    def __str__(self) -> str:
        return "&".join(str(f) for f in self.faults) if self.faults else NONE

    def injector(self, seed: tuple[int, ...] | int) -> Injector:
        return Injector(self, np.random.default_rng(seed))


_ORDER = {
    kind: i for i, kind in enumerate(("flat", "slip", "noise", "clock", "drift", "drop", "loss"))
}
NO_FAULTS = FaultSet()


class Injector:
    """A ``FaultSet`` applied to one run's chunks, in the order they are delivered."""

    def __init__(self, faults: FaultSet, rng: np.random.Generator) -> None:
        self.faults = sorted(faults.faults, key=lambda f: _ORDER[f.kind])
        self.rng = rng
        self._lowest: dict[str, np.ndarray] = {}  # per stream, for a flat glove
        self._spread: dict[str, _Spread] = {}  # per stream, for a noise burst
        self._packets: dict[str, _Packets] = {}  # per device, for packet loss

    def apply(self, chunks: list[StreamChunk]) -> list[StreamChunk]:
        """The chunks as the faults let them arrive (some split, some gone)."""
        if not self.faults:
            return chunks
        out = []
        for chunk in chunks:
            out.extend(self._one(chunk))
        return out

    def _one(self, chunk: StreamChunk) -> list[StreamChunk]:
        device, modality = device_of(chunk.stream_id), modality_of(chunk.stream_id)
        times = chunk.start + np.arange(len(chunk.values)) / chunk.rate_hz
        values = np.array(chunk.values, dtype=float)
        flat = np.zeros(len(times), bool)
        for fault in (f for f in self.faults if f.kind == "flat" and f.touches(device)):
            flat |= fault.active(times)
        self._observe(chunk.stream_id, values, ~flat)
        stamps = times.copy()  # what the device's clock says
        keep = np.ones(len(times), bool)
        for fault in (f for f in self.faults if f.touches(device)):
            hit = fault.active(times)
            if fault.kind == "flat" and modality == "capa" and hit.any():
                # flat from the start: the lowest of its first chunk, then held
                lowest = self._lowest.setdefault(chunk.stream_id, values.min(axis=0))
                values[hit] = lowest
            elif fault.kind == "slip":
                values[hit] = _slipped(modality, values[hit], fault.degrees)
            elif fault.kind == "noise" and hit.any():
                spread = self._spread[chunk.stream_id].std()
                values[hit] += self.rng.normal(0.0, 1.0, values[hit].shape) * fault.scale * spread
            elif fault.kind == "clock":
                stamps[hit] += fault.step
            elif fault.kind == "drift":
                stamps += times * fault.ppm * 1e-6
            elif fault.kind == "drop":
                keep &= ~hit
            elif fault.kind == "loss":
                packets = self._packets.setdefault(device, _Packets(fault, self.rng))
                keep &= ~packets.lost(times)
        return _runs(chunk, stamps, values, keep)

    def _observe(self, stream_id: str, values: np.ndarray, touching: np.ndarray) -> None:
        """Keep what a flat glove and a noise burst are measured against: the true readings
        (the lowest only while the glove touches, so a flat glove stays flat)."""
        if not len(values):
            return
        self._spread.setdefault(stream_id, _Spread(values.shape[1])).add(values)
        if not touching.any():
            return
        low = values[touching].min(axis=0)
        seen = self._lowest.get(stream_id)
        self._lowest[stream_id] = low if seen is None else np.minimum(seen, low)


def _slipped(modality: str, values: np.ndarray, degrees: float) -> np.ndarray:
    """A watch's readings after it turned ``degrees`` about the forearm (its x axis): vectors
    seen from the turned frame, the orientation composed with the turn."""
    turn = rotation.from_axis_angle(np.array([1.0, 0.0, 0.0]), math.radians(degrees))
    if modality == "quat":
        return rotation.canonical(rotation.multiply(values, turn))
    if modality in ("acc", "gyro"):
        return rotation.rotate(rotation.conjugate(turn), values)
    return values


def _runs(
    chunk: StreamChunk, stamps: np.ndarray, values: np.ndarray, keep: np.ndarray
) -> list[StreamChunk]:
    """The kept samples as chunks of consecutive samples, each starting at its own stamp."""
    if keep.all() and np.allclose(np.diff(stamps), 1.0 / chunk.rate_hz):
        return [StreamChunk(chunk.stream_id, float(stamps[0]), chunk.rate_hz, values)]
    out = []
    index = np.flatnonzero(keep)
    if not len(index):
        return out
    # a new run where a sample was dropped or the stamps jump (a clock step)
    jumps = np.abs(np.diff(stamps[index]) - 1.0 / chunk.rate_hz) > 0.5 / chunk.rate_hz
    breaks = np.flatnonzero((np.diff(index) > 1) | jumps) + 1
    for run in np.split(index, breaks):
        out.append(StreamChunk(chunk.stream_id, float(stamps[run[0]]), chunk.rate_hz, values[run]))
    return out


class _Spread:
    """Each channel's running standard deviation (batches merged as Chan et al. do)."""

    def __init__(self, channels: int) -> None:
        self.n, self.mean, self.m2 = 0, np.zeros(channels), np.zeros(channels)

    def add(self, values: np.ndarray) -> None:
        n = len(values)
        mean = values.mean(axis=0)
        delta = mean - self.mean
        total = self.n + n
        self.m2 += ((values - mean) ** 2).sum(axis=0) + delta**2 * self.n * n / total
        self.mean += delta * n / total
        self.n = total

    def std(self) -> np.ndarray:
        return np.sqrt(self.m2 / max(1, self.n - 1))


class _Packets:
    """One device's packets, lost or not by a two-state (Gilbert) chain drawn in order:
    the stationary loss is ``fraction``, the mean burst ``burst`` packets."""

    def __init__(self, fault: Fault, rng: np.random.Generator) -> None:
        f, b = fault.fraction, fault.burst
        self.to_lost = 0.0 if f == 0 else f / (b * (1.0 - f))
        self.to_kept = 1.0 / b
        self.rng = rng
        self.drawn: list[bool] = []

    def lost(self, times: np.ndarray) -> np.ndarray:
        packets = np.floor(times / PACKET_S + 1e-9).astype(int)
        if len(packets):
            while len(self.drawn) <= packets.max():
                previous = self.drawn[-1] if self.drawn else False
                chance = 1.0 - self.to_kept if previous else self.to_lost
                self.drawn.append(bool(self.rng.random() < chance))
        return np.array([self.drawn[p] for p in packets], bool)
