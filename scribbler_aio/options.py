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
    dtr: bool = False  # DTR at open; low as Myro (a DTR transition resets a Scribbler 2 on a cable)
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
    # Before a reply is released, bytes right behind it mean it may be corrupt (garbage inside a reply
    # pushes its tail out). 0: check what already arrived, one event-loop round, no measurable cost;
    # > 0: the line must also stay quiet that long (or the next echo arrive intact), e.g. 0.001 on a
    # paced 38400-baud link, at that much latency per command.
    reply_guard: float = 0.0
    retry_reads: int = 0  # opt-in: retry pure reads (GET_*) this many times after a timeout or mismatch
    keepalive_interval: float | None = None  # opt-in: probe an idle link this often to detect silence
    reconnect: bool = False  # opt-in: reopen and re-initialise after the link is lost
    reconnect_initial: float = 0.5  # first backoff delay
    reconnect_max: float = 10.0  # backoff cap
    reconnect_factor: float = 2.0
    reconnect_attempts: int | None = None  # None = keep trying until close()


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
        if self.reply_guard < 0:
            raise ValueError("reply_guard must be >= 0")
        if self.retry_reads < 0:
            raise ValueError("retry_reads must be >= 0")
        if self.keepalive_interval is not None and self.keepalive_interval <= 0:
            raise ValueError("keepalive_interval must be > 0 or None")
        if self.reconnect_initial <= 0 or self.reconnect_max < self.reconnect_initial:
            raise ValueError("need 0 < reconnect_initial <= reconnect_max")
        if self.reconnect_factor < 1:
            raise ValueError("reconnect_factor must be >= 1")
        if self.events_buffer < 1:
            raise ValueError("events_buffer must be >= 1")
        if self.backend not in (None, "fast", "classic"):
            raise ValueError(f"backend must be 'fast', 'classic' or None, not {self.backend!r}")
