"""Request parameters and reply codecs: both directions, so the client and the emulator share them."""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import Generic, TypeVar

from ..errors import ProtocolError
from .models import BinarySensors, SensorReading
from .shapes import Fixed, Line, NoReply, ReplyShape

__all__ = [
    "BINARY_SENSORS",
    "BYTES8",
    "INFO_LINE",
    "NOTHING",
    "SENSOR_BLOCK",
    "STATE_PINS",
    "U8",
    "U8_PAIR",
    "U16",
    "U16_TRIPLE",
    "Param",
    "ReplyCodec",
]

T = TypeVar("T")

ArgValue = int | bytes


@dataclass(frozen=True, slots=True)
class Param:
    """One request argument: ``size`` bytes on the wire, big-endian for integers (protocol.md §3)."""

    name: str
    size: int = 1
    maximum: int | None = None
    raw: bool = False  # a byte string of exactly ``size`` bytes rather than an integer

    def encode(self, value: ArgValue) -> bytes:
        if self.raw:
            if not isinstance(value, bytes | bytearray) or len(value) != self.size:
                raise ValueError(f"{self.name} must be {self.size} bytes, got {value!r}")
            return bytes(value)
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, bool):
                value = int(value)
            else:
                raise ValueError(f"{self.name} must be an int, got {value!r}")
        top = self.maximum if self.maximum is not None else (1 << (8 * self.size)) - 1
        if not 0 <= value <= top:
            raise ValueError(f"{self.name} must be in 0..{top}, got {value}")
        return value.to_bytes(self.size, "big")

    def decode(self, data: bytes) -> ArgValue:
        if self.raw:
            return bytes(data)
        return int.from_bytes(data, "big")


class ReplyCodec(abc.ABC, Generic[T]):
    """How a reply body looks on the wire (its shape) and what it means (decode/encode)."""

    shape: ReplyShape

    @abc.abstractmethod
    def decode(self, data: bytes) -> T: ...

    @abc.abstractmethod
    def encode(self, value: T) -> bytes: ...

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.shape})"


class _SensorBlock(ReplyCodec[SensorReading]):
    shape = Fixed(11)

    def decode(self, data: bytes) -> SensorReading:
        d = data
        return SensorReading(
            ir=(d[0], d[1]),
            light=((d[2] << 8) | d[3], (d[4] << 8) | d[5], (d[6] << 8) | d[7]),
            line=(d[8], d[9]),
            stall=d[10],
        )

    def encode(self, value: SensorReading) -> bytes:
        out = bytearray(value.ir)
        for word in value.light:
            out += word.to_bytes(2, "big")
        out += bytes(value.line)
        out.append(value.stall)
        return bytes(out)


class _BinarySensors(ReplyCodec[BinarySensors]):
    shape = Fixed(1)

    def decode(self, data: bytes) -> BinarySensors:
        b = data[0]
        return BinarySensors(
            ir=((b >> 4) & 1, (b >> 3) & 1), stall=(b >> 2) & 1, line=((b >> 1) & 1, b & 1)
        )

    def encode(self, value: BinarySensors) -> bytes:
        ir_l, ir_r = value.ir
        line_l, line_r = value.line
        return bytes(
            [(ir_l & 1) << 4 | (ir_r & 1) << 3 | (value.stall & 1) << 2 | (line_l & 1) << 1 | (line_r & 1)]
        )


class _U8(ReplyCodec[int]):
    shape = Fixed(1)

    def decode(self, data: bytes) -> int:
        return data[0]

    def encode(self, value: int) -> bytes:
        return bytes([value])


class _U8Pair(ReplyCodec[tuple[int, int]]):
    shape = Fixed(2)

    def decode(self, data: bytes) -> tuple[int, int]:
        return (data[0], data[1])

    def encode(self, value: tuple[int, int]) -> bytes:
        return bytes(value)


class _U16(ReplyCodec[int]):
    shape = Fixed(2)

    def decode(self, data: bytes) -> int:
        return int.from_bytes(data, "big")

    def encode(self, value: int) -> bytes:
        return value.to_bytes(2, "big")


class _U16Triple(ReplyCodec[tuple[int, int, int]]):
    shape = Fixed(6)

    def decode(self, data: bytes) -> tuple[int, int, int]:
        return (
            int.from_bytes(data[0:2], "big"),
            int.from_bytes(data[2:4], "big"),
            int.from_bytes(data[4:6], "big"),
        )

    def encode(self, value: tuple[int, int, int]) -> bytes:
        return b"".join(v.to_bytes(2, "big") for v in value)


class _Bytes8(ReplyCodec[bytes]):
    shape = Fixed(8)

    def decode(self, data: bytes) -> bytes:
        return bytes(data)

    def encode(self, value: bytes) -> bytes:
        if len(value) != 8:
            raise ValueError("an 8-byte reply needs exactly 8 bytes")
        return bytes(value)


BROADCAST_MAGIC = b"IPRE"
BROADCAST_SIZE = 14  # "IPRE" + 9 name bytes + NUL (protocol.md §4.3)
GET_INFO_ECHO = b"P" + bytes(8)  # our GET_INFO packet, which a Scribbler 1 echoes into the line


class _InfoLine(ReplyCodec[str]):
    """GET_INFO's text line. A Scribbler 1 echoes the request into it, a Scribbler 2 does not
    (protocol.md §2.1), so the decoder strips our own NUL-padded echo, and any broadcast, if present."""

    shape = Line(limit=256)

    def decode(self, data: bytes) -> str:
        text = bytes(data)
        changed = True
        while changed:
            changed = False
            if text.startswith(GET_INFO_ECHO):
                text, changed = text[len(GET_INFO_ECHO) :], True
            if (
                text.startswith(BROADCAST_MAGIC)
                and len(text) >= BROADCAST_SIZE
                and text[BROADCAST_SIZE - 1] == 0
            ):
                text, changed = text[BROADCAST_SIZE:], True
        # A Fluke may splice its "fluke:x.y.z," inside our echo's padding (protocol.md §2.3): drop the
        # NULs, then the echoed "P" (and an echo-mode "P" left over), as Myro does; no key starts with P.
        text = text.replace(b"\x00", b"")
        for _ in range(2):
            if text[:1] == b"P":
                text = text[1:]
        try:
            return text.decode("ascii").strip()
        except UnicodeDecodeError as exc:
            raise ProtocolError(f"GET_INFO line is not ASCII: {text!r}") from exc

    def encode(self, value: str) -> bytes:
        return value.encode("ascii") + b"\n"


class _Nothing(ReplyCodec[None]):
    shape = NoReply()

    def decode(self, data: bytes) -> None:
        return None

    def encode(self, value: None) -> bytes:
        return b""


SENSOR_BLOCK: ReplyCodec[SensorReading] = _SensorBlock()
BINARY_SENSORS: ReplyCodec[BinarySensors] = _BinarySensors()
U8: ReplyCodec[int] = _U8()
U8_PAIR: ReplyCodec[tuple[int, int]] = _U8Pair()
STATE_PINS: ReplyCodec[tuple[int, int]] = _U8Pair()
U16: ReplyCodec[int] = _U16()
U16_TRIPLE: ReplyCodec[tuple[int, int, int]] = _U16Triple()
BYTES8: ReplyCodec[bytes] = _Bytes8()
INFO_LINE: ReplyCodec[str] = _InfoLine()
NOTHING: ReplyCodec[None] = _Nothing()
