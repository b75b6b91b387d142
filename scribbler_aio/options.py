"""Connection options: every timing the link uses, injectable (tests pass milliseconds)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

__all__ = ["Backend", "RobotOptions"]

Backend = Literal["fast", "classic"]


@dataclass(frozen=True, slots=True)
class RobotOptions:
    """Options for :func:`scribbler_aio.connect`. Times are seconds.

    ``reply_timeout`` is the link's own deadline for a reply, on top of the command's argument-dependent
    time (a beep's duration) and the bytes' time on the wire. A command whose reply never comes fails with
    ``CommandTimeoutError`` after that long. Callers may wait less (``asyncio.timeout``); that only ends
    their wait, never the exchange on the wire.
    """

    baudrate: int = 38400
    backend: Backend | None = None  # None: pyserial-asyncio-fast when installed, else pyserial-asyncio
    open_timeout: float = 5.0
    connect_timeout: float = 10.0
    reply_timeout: float = 2.0
    quiet_period: float = 0.1  # the line counts as quiet after this long without a byte
    drain_max: float = 1.5  # at connect: how long to wait for stale bytes to stop
    resync_max: float = 2.0  # after a fault: how long the line may keep talking before the link gives up
    resync_probe: bool = True  # after a resync, one GET_ALL proves the stream is in sync again
    reset_settle: float = 1.0  # after SOFT_RESET: the robot's reboot time before re-initialising
    close_timeout: float = 2.0
    events_buffer: int = 64  # per-subscriber bound of robot.events()

    def __post_init__(self) -> None:
        for name in (
            "open_timeout",
            "connect_timeout",
            "reply_timeout",
            "quiet_period",
            "drain_max",
            "resync_max",
            "reset_settle",
            "close_timeout",
        ):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be > 0")
        if self.baudrate <= 0:
            raise ValueError("baudrate must be > 0")
        if self.events_buffer < 1:
            raise ValueError("events_buffer must be >= 1")
        if self.backend not in (None, "fast", "classic"):
            raise ValueError(f"backend must be 'fast', 'classic' or None, not {self.backend!r}")
