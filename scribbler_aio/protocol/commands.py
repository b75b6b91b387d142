"""The command table: the single source of truth for every command's bytes, reply and timing.

The client, the emulator, the docs' command list and the tests all read this module; no opcode literal
appears anywhere else. Facts and their sources are in reference/protocol.md §3.1 (robot commands).
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

from .codecs import (
    BINARY_SENSORS,
    BYTES8,
    INFO_LINE,
    NOTHING,
    SENSOR_BLOCK,
    STATE_PINS,
    U8,
    U8_PAIR,
    U16,
    U16_TRIPLE,
    ArgValue,
    Param,
    ReplyCodec,
)

__all__ = ["COMMANDS", "PACKET_SIZE", "Command", "Opcode", "Target", "by_name", "by_opcode"]

T = TypeVar("T")

PACKET_SIZE = 9  # robot commands are always 9 bytes, NUL padded (protocol.md §2.1)


class Opcode(enum.IntEnum):
    SOFT_RESET = 33
    GET_PASS1 = 50
    GET_PASS2 = 51
    SET_PASS1 = 55
    SET_PASS2 = 56
    GET_NAME2 = 64
    GET_ALL = 65
    GET_ALL_BINARY = 66
    GET_LIGHT_LEFT = 67
    GET_LIGHT_CENTER = 68
    GET_LIGHT_RIGHT = 69
    GET_LIGHT_ALL = 70
    GET_IR_LEFT = 71
    GET_IR_RIGHT = 72
    GET_IR_ALL = 73
    GET_LINE_LEFT = 74
    GET_LINE_RIGHT = 75
    GET_LINE_ALL = 76
    GET_STATE = 77
    GET_NAME1 = 78
    GET_STALL = 79
    GET_INFO = 80
    GET_DATA = 81
    SET_SINGLE_DATA = 96
    SET_DATA = 97
    SET_ECHO_MODE = 98
    SET_LED_LEFT_ON = 99
    SET_LED_LEFT_OFF = 100
    SET_LED_CENTER_ON = 101
    SET_LED_CENTER_OFF = 102
    SET_LED_RIGHT_ON = 103
    SET_LED_RIGHT_OFF = 104
    SET_LED_ALL_ON = 105
    SET_LED_ALL_OFF = 106
    SET_LED_ALL = 107
    SET_MOTORS_OFF = 108
    SET_MOTORS = 109
    SET_NAME1 = 110
    SET_LOUD = 111
    SET_QUIET = 112
    SET_SPEAKER = 113
    SET_SPEAKER_2 = 114
    SET_NAME2 = 119


class Target(enum.Enum):
    ROBOT = "robot"  # 9-byte packet, echoed by the robot
    FLUKE = "fluke"  # unpadded, not echoed, answered by the Fluke itself


def _no_delay(args: Mapping[str, ArgValue]) -> float:
    return 0.0


def _tone_delay(args: Mapping[str, ArgValue]) -> float:
    # SET_SPEAKER replies only after the tone ends (protocol.md §3.1, §9 quirk 9)
    duration = args["duration_ms"]
    assert isinstance(duration, int)
    return duration / 1000.0


@dataclass(frozen=True, slots=True, eq=False)
class Command(Generic[T]):
    """One row of the table.

    ``reply_delay`` is how long the device itself takes before its reply can start, as a function of the
    arguments; the link adds it to its base deadline. ``idempotent`` commands may be retried by an opt-in
    policy; the others never are. ``echoed`` is False where the echo cannot be checked as a prefix:
    GET_INFO (the Scribbler 2 does not echo it; the reader strips a Scribbler 1's echo) and SOFT_RESET (the
    robot reboots mid-echo).
    """

    name: str
    opcode: Opcode
    reply: ReplyCodec[T]
    params: tuple[Param, ...] = ()
    target: Target = Target.ROBOT
    idempotent: bool = False
    echoed: bool = True
    reply_delay: Callable[[Mapping[str, ArgValue]], float] = field(default=_no_delay)
    # The Fluke rewrites SET_MOTORS in fluke-forward orientation (protocol.md §2.3).
    fluke_rewrites_echo: bool = False
    # SET_ECHO_MODE's own reply already follows the new mode (protocol.md §3.1).
    sets_echo_mode: bool = False
    # SOFT_RESET: the robot reboots, the link drains and the robot re-initialises.
    resets_robot: bool = False
    summary: str = ""

    @property
    def updates_sensors(self) -> bool:
        """Every SET answers with the GET_ALL sensor block (protocol.md §2.1)."""
        return self.reply is SENSOR_BLOCK

    def encode(self, *args: ArgValue) -> bytes:
        """The request bytes: robot commands NUL padded to 9, Fluke commands exactly as long as needed.

        Raises ValueError for a wrong argument count or value, before anything is written.
        """
        if len(args) != len(self.params):
            names = ", ".join(p.name for p in self.params) or "no arguments"
            raise ValueError(f"{self.name} takes {names}; got {len(args)} argument(s)")
        body = bytearray([self.opcode])
        for param, value in zip(self.params, args, strict=True):
            body += param.encode(value)
        if self.target is Target.ROBOT:
            body += bytes(PACKET_SIZE - len(body))
        return bytes(body)

    def decode_request(self, packet: bytes) -> dict[str, ArgValue]:
        """The arguments of a request packet (used by the emulator). Padding is ignored, as firmware does."""
        values: dict[str, ArgValue] = {}
        pos = 1
        for param in self.params:
            values[param.name] = param.decode(packet[pos : pos + param.size])
            pos += param.size
        return values

    @property
    def request_size(self) -> int:
        if self.target is Target.ROBOT:
            return PACKET_SIZE
        return 1 + sum(p.size for p in self.params)

    def echo_candidates(self, packet: bytes, *, via_fluke: bool) -> tuple[bytes, ...]:
        """The 9-byte echoes that prove the stream is in sync after sending ``packet``."""
        if not self.echoed or self.target is not Target.ROBOT:
            return ()
        if via_fluke and self.fluke_rewrites_echo:
            # the robot echoes what it received: [109, 200 - left, 200 - right] (left/right swapped)
            rewritten = bytes([packet[0], (200 - packet[2]) & 0xFF, (200 - packet[1]) & 0xFF]) + packet[3:]
            if rewritten != packet:
                return (packet, rewritten)
        return (packet,)

    def args_by_name(self, args: tuple[ArgValue, ...]) -> dict[str, ArgValue]:
        return {p.name: v for p, v in zip(self.params, args, strict=True)}

    def __repr__(self) -> str:
        return f"<Command {self.name} ({int(self.opcode)})>"


def _robot_get(name: str, reply: ReplyCodec[T], summary: str) -> Command[T]:
    return Command(name, Opcode[name], reply, idempotent=True, summary=summary)


def _robot_set(name: str, summary: str, *params: Param, idempotent: bool = True) -> Command[Any]:
    return Command(name, Opcode[name], SENSOR_BLOCK, params, idempotent=idempotent, summary=summary)


_CHARS8 = Param("chars", 8, raw=True)
_BIT = 1

SOFT_RESET: Command[None] = Command(
    "SOFT_RESET",
    Opcode.SOFT_RESET,
    NOTHING,
    echoed=False,
    resets_robot=True,
    summary="reboot the robot (broadcast resumes only if enabled in EEPROM)",
)
GET_ALL: Command[Any] = _robot_get("GET_ALL", SENSOR_BLOCK, "IR, light, line and stall sensors")
GET_ALL_BINARY: Command[Any] = _robot_get("GET_ALL_BINARY", BINARY_SENSORS, "IR, line, stall as bits")
GET_LIGHT_LEFT: Command[int] = _robot_get("GET_LIGHT_LEFT", U16, "left light sensor (larger = darker)")
GET_LIGHT_CENTER: Command[int] = _robot_get("GET_LIGHT_CENTER", U16, "center light sensor")
GET_LIGHT_RIGHT: Command[int] = _robot_get("GET_LIGHT_RIGHT", U16, "right light sensor")
GET_LIGHT_ALL: Command[tuple[int, int, int]] = _robot_get("GET_LIGHT_ALL", U16_TRIPLE, "all light sensors")
GET_IR_LEFT: Command[int] = _robot_get("GET_IR_LEFT", U8, "left IR (1 = no obstacle)")
GET_IR_RIGHT: Command[int] = _robot_get("GET_IR_RIGHT", U8, "right IR (1 = no obstacle)")
GET_IR_ALL: Command[tuple[int, int]] = _robot_get("GET_IR_ALL", U8_PAIR, "both IR sensors")
GET_LINE_LEFT: Command[int] = _robot_get("GET_LINE_LEFT", U8, "left line sensor (1 = dark)")
GET_LINE_RIGHT: Command[int] = _robot_get("GET_LINE_RIGHT", U8, "right line sensor")
GET_LINE_ALL: Command[tuple[int, int]] = _robot_get("GET_LINE_ALL", U8_PAIR, "both line sensors")
GET_STATE: Command[tuple[int, int]] = _robot_get("GET_STATE", STATE_PINS, "input and output pin states")
GET_NAME1: Command[bytes] = _robot_get("GET_NAME1", BYTES8, "name bytes 0..7")
GET_NAME2: Command[bytes] = _robot_get("GET_NAME2", BYTES8, "name bytes 8..15")
GET_STALL: Command[int] = _robot_get("GET_STALL", U8, "stall flag (1 = stalled)")
GET_INFO: Command[str] = Command(
    "GET_INFO",
    Opcode.GET_INFO,
    INFO_LINE,
    idempotent=True,
    echoed=False,
    summary="firmware text line, e.g. Robot-Version:2.6.2,Robot:Scribbler,Mode:Serial",
)
GET_DATA: Command[bytes] = _robot_get("GET_DATA", BYTES8, "8 bytes of user flash data")
GET_PASS1: Command[bytes] = _robot_get("GET_PASS1", BYTES8, "password bytes 0..7")
GET_PASS2: Command[bytes] = _robot_get("GET_PASS2", BYTES8, "password bytes 8..15")

SET_SINGLE_DATA: Command[Any] = _robot_set(
    "SET_SINGLE_DATA", "write one byte of user flash data", Param("index", maximum=7), Param("value")
)
SET_DATA: Command[Any] = _robot_set(
    "SET_DATA", "write 8 bytes of user flash data", Param("data", 8, raw=True)
)
SET_ECHO_MODE: Command[Any] = Command(
    "SET_ECHO_MODE",
    Opcode.SET_ECHO_MODE,
    SENSOR_BLOCK,
    (Param("on", maximum=_BIT),),
    idempotent=True,
    sets_echo_mode=True,
    summary="trailer byte after every reply on/off (persisted)",
)
SET_LED_LEFT_ON: Command[Any] = _robot_set("SET_LED_LEFT_ON", "left LED on")
SET_LED_LEFT_OFF: Command[Any] = _robot_set("SET_LED_LEFT_OFF", "left LED off")
SET_LED_CENTER_ON: Command[Any] = _robot_set("SET_LED_CENTER_ON", "center LED on")
SET_LED_CENTER_OFF: Command[Any] = _robot_set("SET_LED_CENTER_OFF", "center LED off")
SET_LED_RIGHT_ON: Command[Any] = _robot_set("SET_LED_RIGHT_ON", "right LED on")
SET_LED_RIGHT_OFF: Command[Any] = _robot_set("SET_LED_RIGHT_OFF", "right LED off")
SET_LED_ALL_ON: Command[Any] = _robot_set("SET_LED_ALL_ON", "all LEDs on")
SET_LED_ALL_OFF: Command[Any] = _robot_set("SET_LED_ALL_OFF", "all LEDs off")
SET_LED_ALL: Command[Any] = _robot_set(
    "SET_LED_ALL",
    "set the three LEDs at once",
    Param("left", maximum=_BIT),
    Param("center", maximum=_BIT),
    Param("right", maximum=_BIT),
)
SET_MOTORS_OFF: Command[Any] = _robot_set("SET_MOTORS_OFF", "stop both motors", idempotent=False)
SET_MOTORS: Command[Any] = Command(
    "SET_MOTORS",
    Opcode.SET_MOTORS,
    SENSOR_BLOCK,
    (Param("right", maximum=200), Param("left", maximum=200)),
    fluke_rewrites_echo=True,
    summary="wheel speeds: 0 = full back, 100 = stop, 200 = full forward",
)
SET_NAME1: Command[Any] = _robot_set("SET_NAME1", "name bytes 0..7 (persisted)", _CHARS8)
SET_NAME2: Command[Any] = _robot_set("SET_NAME2", "name bytes 8..15 (persisted)", _CHARS8)
SET_LOUD: Command[Any] = _robot_set("SET_LOUD", "speaker on (persisted)")
SET_QUIET: Command[Any] = _robot_set("SET_QUIET", "speaker off (persisted)")
SET_SPEAKER: Command[Any] = Command(
    "SET_SPEAKER",
    Opcode.SET_SPEAKER,
    SENSOR_BLOCK,
    (Param("duration_ms", 2), Param("frequency", 2)),
    reply_delay=_tone_delay,
    summary="play a tone; the reply comes when it ends",
)
SET_SPEAKER_2: Command[Any] = Command(
    "SET_SPEAKER_2",
    Opcode.SET_SPEAKER_2,
    SENSOR_BLOCK,
    (Param("duration_ms", 2), Param("frequency", 2), Param("frequency2", 2)),
    reply_delay=_tone_delay,
    summary="play two tones at once; the reply comes when they end",
)
SET_PASS1: Command[Any] = _robot_set("SET_PASS1", "password bytes 0..7 (persisted)", _CHARS8)
SET_PASS2: Command[Any] = _robot_set("SET_PASS2", "password bytes 8..15 (persisted)", _CHARS8)

COMMANDS: tuple[Command[Any], ...] = tuple(
    value for value in list(globals().values()) if isinstance(value, Command)
)

_BY_OPCODE: dict[int, Command[Any]] = {int(c.opcode): c for c in COMMANDS}
_BY_NAME: dict[str, Command[Any]] = {c.name: c for c in COMMANDS}


def by_opcode(opcode: int) -> Command[Any] | None:
    return _BY_OPCODE.get(opcode)


def by_name(name: str) -> Command[Any]:
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ValueError(f"unknown command {name!r}") from None
