"""The robot's memory: EEPROM-persisted settings plus live actuator and sensor values."""

from __future__ import annotations

from dataclasses import dataclass

from ..protocol.models import SensorReading
from .config import NAME_SIZE, EmulatorConfig

__all__ = ["DEFAULT_SENSORS", "RobotState", "info_text"]

# The seed trace's sensor block 01 01 07 3e 12 92 3b a9 00 00 00 (protocol.md §3.1 value semantics).
DEFAULT_SENSORS = SensorReading(ir=(1, 1), light=(1854, 4754, 15273), line=(0, 0), stall=0)
DEFAULT_DATA = bytes([127, 127, 127, 127, 0, 0, 0, 0])  # bytes 0-3: S1 motor fudge factors
MOTORS_STOPPED = (100, 100)

# Factory passwords (protocol.md §3.1 GET_PASS1): the S2 firmware ships with "YBBIRCs".
_DEFAULT_PASSWORD = {"scribbler": b"Scribby", "scribbler2": b"YBBIRCs"}
# GET_INFO texts (protocol.md §4.3), without the trailing LF the reply codec adds.
_INFO = {
    "scribbler": "Robot-Version:2.6.2,Robot:Scribbler,Mode:Serial",
    "scribbler2": "Robot-Version:1.1.5,Robot:Scribbler2,Mode:Serial",
}


def _padded(text: bytes) -> bytes:
    return text.ljust(NAME_SIZE, b" ")[:NAME_SIZE]


def info_text(config: EmulatorConfig) -> str:
    return _INFO[config.robot]


@dataclass(slots=True)
class RobotState:
    """Mutable on purpose: tests set ``sensors`` and inspect the rest.

    ``name``/``password``: 16 bytes exactly as stored (clients pad with NUL or spaces). ``data``: 8 bytes.
    ``send_data`` is the EEPROM broadcast flag, read at every boot. ``motors`` = (left, right) wire bytes,
    0 = full back, 100 = stop, 200 = full forward. ``leds`` = (left, center, right), 0 or 1.
    ``last_tone`` = (duration_ms, frequency, frequency2) of the latest SET_SPEAKER(_2).
    """

    name: bytes
    password: bytes
    data: bytes = DEFAULT_DATA
    echo_mode: bool = False
    send_data: bool = False
    quiet: bool = False
    sensors: SensorReading = DEFAULT_SENSORS
    leds: tuple[int, int, int] = (0, 0, 0)
    motors: tuple[int, int] = MOTORS_STOPPED
    last_tone: tuple[int, int, int] | None = None

    @classmethod
    def factory(cls, config: EmulatorConfig) -> RobotState:
        return cls(
            name=_padded(config.name.encode("latin-1")),
            password=_padded(_DEFAULT_PASSWORD[config.robot]),
            echo_mode=config.echo_mode,
            send_data=config.broadcast,
        )

    def power_on(self) -> None:
        """What a (re)boot does to the live state; EEPROM fields survive."""
        self.motors = MOTORS_STOPPED
        self.leds = (0, 0, 0)
