"""What kind of robot the emulator plays, and its timing knobs."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

__all__ = ["EmulatorConfig", "RobotKind"]

RobotKind = Literal["scribbler", "scribbler2"]

NAME_SIZE = 16


@dataclass(frozen=True, slots=True)
class EmulatorConfig:
    """One emulated robot (+ optional Fluke).

    ``robot``: ``"scribbler"`` (BS2 firmware 2.6.2) or ``"scribbler2"`` (ipre_s2_port 1.1.5).
    ``broadcast``: EEPROM sendData at power-on, i.e. the ``IPRE`` name broadcast (protocol.md §4.3).
    ``name``: the factory name, padded with spaces to 16 bytes. ``echo_mode``: EEPROM echo flag at power-on.
    ``baud``: ``None`` is unpaced; a number paces every byte, both directions, at 10/baud s (8N1).
    ``fluke_forward``: the Fluke's orientation (a fresh Fluke is fluke-forward, protocol.md §2.3).
    ``fluke_baud``: when pacing (``baud`` set), the Fluke's own replies (pictures) go to the host at this
    rate: its UART to the Bluetooth module runs at 460800 (protocol.md §1); robot bytes keep ``baud``.
    ``reset_time``: how long SOFT_RESET keeps the robot deaf (the S1 chirp is ~0.4 s).
    ``byte_timeout``: the firmware's inter-byte timeout; a partial packet is then discarded.
    ``deaf_while_busy``: Scribbler 1 only; bytes arriving while a command executes (a tone) are echoed
    but lost, as on the real BS2, which has no receive buffer (protocol.md §2.1, §9 quirk 7).
    ``s2_reset_echo``: how many bytes of its SOFT_RESET echo a Scribbler 2 gets out before rebooting.
    """

    robot: RobotKind = "scribbler"
    fluke: bool = False
    broadcast: bool = False
    name: str = "Scribby"
    echo_mode: bool = False
    baud: int | None = None
    broadcast_interval: float = 1.0
    fluke_forward: bool = True
    fluke_version: str = "2.9.1"
    fluke_baud: int = 460800
    reset_time: float = 0.4
    byte_timeout: float = 1.0
    deaf_while_busy: bool = False
    s2_reset_echo: int = 3

    def __post_init__(self) -> None:
        if self.robot not in ("scribbler", "scribbler2"):
            raise ValueError(f"robot must be 'scribbler' or 'scribbler2', got {self.robot!r}")
        try:
            encoded = self.name.encode("latin-1")
        except UnicodeEncodeError as exc:
            raise ValueError(f"name must be latin-1 text, got {self.name!r}") from exc
        if len(encoded) > NAME_SIZE:
            raise ValueError(f"name must be at most {NAME_SIZE} bytes, got {self.name!r}")
        if self.baud is not None and self.baud <= 0:
            raise ValueError(f"baud must be positive or None, got {self.baud}")
        if self.fluke_baud <= 0:
            raise ValueError(f"fluke_baud must be positive, got {self.fluke_baud}")
        for field_name in ("broadcast_interval", "byte_timeout"):
            if getattr(self, field_name) <= 0:
                raise ValueError(f"{field_name} must be positive")
        if self.reset_time < 0:
            raise ValueError("reset_time must not be negative")
        if not 0 <= self.s2_reset_echo <= 9:
            raise ValueError("s2_reset_echo must be in 0..9")

    @property
    def is_scribbler2(self) -> bool:
        return self.robot == "scribbler2"

    @property
    def byte_time(self) -> float | None:
        """Seconds per byte on the wire (start + 8 data + stop bits), or None when unpaced."""
        return None if self.baud is None else 10.0 / self.baud

    @property
    def fluke_byte_time(self) -> float | None:
        """Seconds per byte of the Fluke's own replies when pacing, or None when unpaced."""
        return None if self.baud is None else 10.0 / self.fluke_baud
