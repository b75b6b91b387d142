"""Decoded values the robot reports: frozen, slotted, comparable."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

__all__ = ["Announcement", "BinarySensors", "JpegScan", "Model", "RobotInfo", "SensorReading"]

Model = Literal["Scribbler", "Scribbler2"]


@dataclass(frozen=True, slots=True)
class SensorReading:
    """The 11-byte GET_ALL sensor block, which also answers every SET command.

    ``ir``: 1 = no obstacle. ``light``: 16 bit, larger = darker. ``line``: 1 = dark line seen.
    ``stall``: 1 = wheels stalled (reference/protocol.md §3.1, value semantics).
    """

    ir: tuple[int, int]
    light: tuple[int, int, int]
    line: tuple[int, int]
    stall: int


@dataclass(frozen=True, slots=True)
class BinarySensors:
    """GET_ALL_BINARY: one byte, bits ``000 irL irR stall lineL lineR``."""

    ir: tuple[int, int]
    line: tuple[int, int]
    stall: int


@dataclass(frozen=True, slots=True)
class RobotInfo:
    """The GET_INFO line, parsed the way Myro does (split on ``,`` then ``:``, keys lower-cased)."""

    robot: str
    robot_version: str
    mode: str
    fluke_version: str | None
    raw: str
    fields: dict[str, str] = field(default_factory=dict, compare=False, repr=False)

    @property
    def model(self) -> Model:
        return "Scribbler2" if self.robot == "Scribbler2" else "Scribbler"

    @classmethod
    def parse(cls, text: str) -> RobotInfo:
        """Parse e.g. ``fluke:2.9.1,Robot-Version:2.6.2,Robot:Scribbler,Mode:Serial``."""
        fields: dict[str, str] = {}
        for part in text.strip().split(","):
            key, sep, value = part.partition(":")
            if sep:
                fields[key.strip().lower()] = value.strip()
        fluke = fields.get("fluke", fields.get("dongle"))
        return cls(
            robot=fields.get("robot", ""),
            robot_version=fields.get("robot-version", fields.get("api", "")),
            mode=fields.get("mode", ""),
            fluke_version=fluke,
            raw=text.strip(),
            fields=fields,
        )


@dataclass(frozen=True, slots=True)
class Announcement:
    """An ``IPRE`` name broadcast heard on a port (reference/protocol.md §4.3)."""

    port: str
    name: str
    seen_at: float


@dataclass(frozen=True, slots=True)
class JpegScan:
    """A Fluke JPEG scan: ``data`` is the entropy-coded segment through the EOI marker ``FF D9``;
    ``timestamps`` are the three uint32 timer stamps the Fluke appends (protocol.md §3.2)."""

    data: bytes
    timestamps: tuple[int, int, int] = (0, 0, 0)
