"""Exception tree of scribbler_aio.

Every error the library raises on purpose is a :class:`ScribblerError`. Subclasses also inherit the
standard library meaning, so ``except TimeoutError`` and ``except ConnectionError`` work too.
``asyncio.CancelledError`` is never wrapped or replaced by any of these.
"""

from __future__ import annotations

__all__ = [
    "CommandTimeoutError",
    "ConnectionLostError",
    "FlukeRequiredError",
    "PortOpenError",
    "ProtocolError",
    "RobotResetError",
    "ScribblerError",
]


class ScribblerError(Exception):
    """Base class of every error raised by scribbler_aio."""


class ConnectionLostError(ScribblerError, ConnectionError):
    """The link to the robot is gone (unplugged, hung up, closed, or declared dead)."""


class CommandTimeoutError(ScribblerError, TimeoutError):
    """The robot did not complete its reply within the link's deadline for that command."""


class ProtocolError(ScribblerError, ValueError):
    """Bytes on the wire did not match what the protocol allows (echo mismatch, overlong reply...)."""


class FlukeRequiredError(ScribblerError):
    """The command needs an IPRE Fluke dongle and this robot is connected without one."""


class PortOpenError(ScribblerError, ConnectionError):
    """The port could not be opened (missing, busy, permission denied, nothing listening)."""


class RobotResetError(ScribblerError):
    """The robot rebooted (it broadcast its name) while this command was under way; it was not replayed."""
