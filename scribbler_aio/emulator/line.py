"""One direction of an 8N1 serial line: bytes come out in order, each 10/baud s after the previous one."""

from __future__ import annotations

import asyncio
from collections.abc import Callable

__all__ = ["SerialLine"]

# The event loop wakes up on a millisecond grid (epoll rounds timeouts up), so waiting for the exact
# completion time makes every hop up to 1 ms late and a paced exchange ~30 % slower than the wire.
# Delivering bytes that are due within half a tick centres the error on zero instead; the virtual
# clock still advances one byte time per byte, so the long-run rate is exactly the baud rate.
EARLY = 0.0005


class SerialLine:
    """Delivers bytes to ``deliver`` at most ``1/byte_time`` bytes per second; unpaced when None.

    Unpaced, :meth:`send` delivers synchronously. Paced, :meth:`run` (a task owned by the caller)
    delivers every byte whose transmission has completed (give or take :data:`EARLY`). It keeps a
    virtual "next byte starts at" clock, so wake-up jitter never accumulates.
    """

    def __init__(self, deliver: Callable[[bytes], None], byte_time: float | None) -> None:
        self._deliver = deliver
        self._byte_time = byte_time
        self._queue = bytearray()
        self._pending: asyncio.Event | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._starts_at = 0.0  # when the wire starts sending the next queued byte

    @property
    def paced(self) -> bool:
        return self._byte_time is not None

    @property
    def queued(self) -> int:
        return len(self._queue)

    def send(self, data: bytes) -> None:
        if not data:
            return
        if self._byte_time is None:
            self._deliver(data)
            return
        if not self._queue and self._loop is not None:
            self._starts_at = max(self._starts_at, self._loop.time())  # an idle line starts at once
        self._queue += data
        if self._pending is not None:
            self._pending.set()

    def clear(self) -> None:
        """Forget bytes not yet on the wire (a rebooting robot's transmit buffer)."""
        self._queue.clear()

    async def run(self) -> None:
        byte_time = self._byte_time
        if byte_time is None:
            return
        self._loop = loop = asyncio.get_running_loop()
        self._pending = pending = asyncio.Event()
        self._starts_at = loop.time()
        try:
            while True:
                if not self._queue:
                    pending.clear()
                    await pending.wait()
                    continue
                now = loop.time()
                done = min(len(self._queue), int((now + EARLY - self._starts_at) / byte_time))
                if done <= 0:
                    await asyncio.sleep(self._starts_at + byte_time - EARLY - now)
                    continue
                chunk = bytes(self._queue[:done])
                del self._queue[:done]
                self._starts_at += done * byte_time
                self._deliver(chunk)
        finally:
            self._pending = None
            self._loop = None
