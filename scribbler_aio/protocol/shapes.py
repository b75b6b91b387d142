"""Reply shapes: how many bytes make one reply, decided from the bytes alone (h11 "readers").

Each shape answers one question for the parser: given the bytes buffered so far for this reply's body,
how long is the complete body? ``None`` means "not complete yet"; a :class:`ProtocolError` means the bytes
can never become a valid body (for example a line longer than its bound).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ProtocolError

__all__ = ["Fixed", "Line", "NoReply", "ReplyShape"]


@dataclass(frozen=True, slots=True)
class Fixed:
    """Exactly ``size`` bytes (GET_ALL's 11, a light word's 2...)."""

    size: int

    def complete_length(self, buf: bytes | bytearray) -> int | None:
        return self.size if len(buf) >= self.size else None

    @property
    def max_size(self) -> int:
        return self.size


@dataclass(frozen=True, slots=True)
class Line:
    """Text up to and including ``terminator`` (GET_INFO), at most ``limit`` bytes."""

    limit: int = 256
    terminator: bytes = b"\n"

    def complete_length(self, buf: bytes | bytearray) -> int | None:
        end = buf.find(self.terminator, 0, self.limit)
        if end >= 0:
            return end + len(self.terminator)
        if len(buf) >= self.limit:
            raise ProtocolError(f"reply line longer than {self.limit} bytes without {self.terminator!r}")
        return None

    @property
    def max_size(self) -> int:
        return self.limit


@dataclass(frozen=True, slots=True)
class NoReply:
    """The device sends nothing back (SOFT_RESET's reboot; Fluke LED and IR power settings)."""

    def complete_length(self, buf: bytes | bytearray) -> int | None:
        return 0

    @property
    def max_size(self) -> int:
        return 0


ReplyShape = Fixed | Line | NoReply
