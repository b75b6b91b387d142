"""Rate-limited warnings: a garbage flood or a resync storm logs a few lines, not thousands.

Each link has one :class:`WarningLimiter`. A warning of a given cause is let through at most once per
``interval`` seconds; the ones held back in between are counted, and the next one let through says how
many there were. The link's counters (``link.stats``) still count every event exactly.
"""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["WARNING_INTERVAL", "WarningLimiter"]

WARNING_INTERVAL = 1.0  # seconds between two warnings of one cause on one link


class WarningLimiter:
    """Decides which warnings of one link are logged; it formats and logs nothing itself."""

    __slots__ = ("_causes", "_clock", "_interval")

    def __init__(self, clock: Callable[[], float], interval: float = WARNING_INTERVAL) -> None:
        self._clock = clock
        self._interval = interval
        self._causes: dict[str, list[float]] = {}  # cause -> [when one was last let through, held back]

    def admit(self, cause: str) -> str | None:
        """None: hold this warning back (it is counted). Otherwise log it, followed by the returned
        suffix: ``""``, or ``" (N more in the last X s)"`` for the ones held back before it."""
        now = self._clock()
        entry = self._causes.get(cause)
        if entry is None:
            self._causes[cause] = [now, 0]
            return ""
        last, held = entry
        if now - last < self._interval:
            entry[1] = held + 1
            return None
        entry[0], entry[1] = now, 0
        return f" ({held:.0f} more in the last {now - last:.1f} s)" if held else ""

    def summaries(self) -> list[str]:
        """One line per cause with warnings still held back (``"resync: N more in the last X s"``), and
        forget them: for the link's end, so that no count is missing from the log."""
        now = self._clock()
        lines = []
        for cause, entry in self._causes.items():
            last, held = entry
            if held:
                lines.append(f"{cause}: {held:.0f} more in the last {now - last:.1f} s")
                entry[1] = 0
        return lines
