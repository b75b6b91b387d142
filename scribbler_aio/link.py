"""The link: the I/O shell around one robot's :class:`~scribbler_aio.protocol.LinkState`.

What it does: the asyncio Protocol callbacks, the queue, the deadlines (one watchdog timer per link),
the reply guard's timing, resync and drain, and failing everything when the port goes. What bytes mean
is decided by the sans-I/O link state. Rules (GUIDE.md "The link"):

1. Only the link writes, and one exchange at a time. An idle link writes a command from the caller's
   own call (expectation registered first, no await between); otherwise the request is queued and the
   link's worker task writes it. ``data_received`` completes the caller's future itself.
2. Once a command's first byte is written its whole reply is consumed, or the link resyncs, whatever
   happens to the caller. A request whose caller gave up while it was queued is never written.
3. The link's own deadline decides desync; a caller's timeout only ends that caller's wait. Resync =
   write nothing, wait for a quiet line (bounded), discard, then one probe at most.
4. ``CancelledError`` is never wrapped or swallowed.
5. A reply is released only once it is known to be whole (see ``LinkState``): the read that completed
   it was shorter than the transport's read size, or the next echo arrived intact, or (with an unknown
   read size) the next event-loop round's reads brought nothing, or ``reply_guard`` passed.
6. Silence alone never ends the link: a failed resync leaves it open and out of sync, and the next
   command resyncs first. Only the port going away (EOF, an OS error, ``close()``) or
   :meth:`Link.declare_lost` (the keepalive) fail it for good with ``ConnectionLostError``.
"""

from __future__ import annotations

import asyncio
import heapq
import itertools
import logging
from collections.abc import Awaitable, Callable
from typing import Any, TypeVar

from .errors import CommandTimeoutError, ConnectionLostError, ProtocolError, RobotResetError, ScribblerError
from .link_parts import TRACE, LinkStats, PortLogger, Priority, Request, with_port
from .options import RobotOptions
from .protocol import commands as cmds
from .protocol.codecs import ArgValue
from .protocol.commands import Command
from .protocol.link_state import Completed, Failed, Held, LinkEvent, LinkState, ResetHeard, StrayBytes
from .protocol.models import SensorReading
from .protocol.parser import Broadcast
from .resync import resync
from .transport import read_size_of

__all__ = ["TRACE", "Link", "LinkStats", "Priority"]

_log = logging.getLogger(__name__)
T = TypeVar("T")
_RETRYABLE = (CommandTimeoutError, ProtocolError, RobotResetError)


class Link(asyncio.Protocol):
    """An asyncio Protocol that serialises one robot's commands on its port."""

    def __init__(
        self,
        port: str,
        options: RobotOptions,
        *,
        on_broadcast: Callable[[Broadcast], None] | None = None,
        on_sensors: Callable[[SensorReading], None] | None = None,
        on_lost: Callable[[ConnectionLostError], None] | None = None,
    ) -> None:
        self._loop = loop = asyncio.get_running_loop()
        self.port = port
        self.options = options
        self.stats = LinkStats()
        self._state = LinkState()
        self._on_broadcast = on_broadcast
        self._on_sensors = on_sensors
        self._on_lost = on_lost
        self._log = self.log = PortLogger(_log, {"port": port})
        self._queue: list[tuple[int, int, Request[Any]]] = []
        self._seq = itertools.count()
        self._transport: asyncio.Transport | None = None  # None once the link is lost
        self._opened: asyncio.Transport | None = None  # kept, so close() can wait for the port to close
        self._short_read = 0  # reads shorter than this prove nothing follows them (0: never known)
        self._worker: asyncio.Task[None] | None = None
        self._wakeup: asyncio.Future[None] | None = None
        self._current: Request[Any] | None = None
        self._watchdog: asyncio.TimerHandle | None = None
        self._guard: asyncio.Handle | None = None
        self._recovery: str | None = None  # why the worker must resync before anything else
        self._out_of_sync = False  # a resync failed: the next command resyncs first
        self._busy = False  # the worker holds the wire (drain, resync, reset)
        self._lost: ConnectionLostError | None = None
        self._closed = loop.create_future()
        self._port_closed = loop.create_future()
        self._made = loop.create_future()
        self._last_rx = loop.time()
        self._byte_time = 10 / options.baudrate  # 8N1
        self._reply_timeout = options.reply_timeout
        self._retries = options.retry_reads

    # -- asyncio.Protocol ---------------------------------------------------------------------------

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        assert isinstance(transport, asyncio.Transport)
        self._transport = self._opened = transport
        size = read_size_of(transport)
        self._short_read = size if size is not None and self.options.reply_guard == 0 else 0
        self._worker = self._loop.create_task(self._run(), name=f"scribbler-link {self.port}")
        if not self._made.done():
            self._made.set_result(None)

    def data_received(self, data: bytes) -> None:
        self.stats.bytes_in += len(data)
        if _log.isEnabledFor(TRACE):
            self._log.log(TRACE, "<- %s", data.hex(" "))
        # a read shorter than the read size: the kernel had nothing more, so nothing follows (rule 5)
        events = self._state.receive(data, len(data) < self._short_read)
        if events:
            self._handle(events)
        elif self._state.discarding:
            self._last_rx = self._loop.time()

    def connection_lost(self, exc: Exception | None) -> None:
        if not self._port_closed.done():
            self._port_closed.set_result(None)
        reason = "link closed" if exc is None else f"connection lost: {exc}"
        self._fail_everything(ConnectionLostError(f"{self.port}: {reason}"), exc)

    # -- public -------------------------------------------------------------------------------------

    @property
    def state(self) -> LinkState:
        """The sans-I/O protocol state (modes, parser): read it; change modes only through its methods."""
        return self._state

    @property
    def is_connected(self) -> bool:
        return self._transport is not None and self._lost is None

    @property
    def in_sync(self) -> bool:
        """False after a resync failed (the robot went silent): the next command resyncs first."""
        return not self._out_of_sync

    @property
    def pending(self) -> int:
        """Requests queued or on the wire."""
        return len(self._queue) + (1 if self._current is not None else 0)

    def submit(
        self,
        command: Command[T],
        *args: ArgValue,
        priority: Priority = Priority.NORMAL,
        broadcasts_expected: bool = False,
    ) -> asyncio.Future[T]:
        """Send ``command``; the future resolves with its decoded reply. Synchronous on purpose: an idle
        link writes it right here, and a caller in a ``finally`` (a timed motion's stop) can send
        without awaiting. ``broadcasts_expected``: the robot may still be finishing a name broadcast
        (the first command after connect), so one before the echo is not a reset.

        Raises ValueError for bad arguments and ConnectionLostError once the link is gone, before
        anything is queued or written.
        """
        packet = command.encode(*args)
        if self._transport is None:
            lost = self._lost
            raise ConnectionLostError(str(lost) if lost else f"{self.port}: not connected") from lost
        future: asyncio.Future[T] = self._loop.create_future()
        request = Request(command, args, packet, future, False, broadcasts_expected)
        if (
            self._current is None
            and not self._queue
            and not self._busy
            and self._recovery is None
            and not self._out_of_sync
            and not command.resets_robot
        ):
            self._write(request)
        else:
            heapq.heappush(self._queue, (priority, next(self._seq), request))
            if self._current is None:
                self._kick()
        return future

    def send(
        self, command: Command[T], *args: ArgValue, priority: Priority = Priority.NORMAL
    ) -> Awaitable[T]:
        """:meth:`request` without a coroutine of its own when no retry applies (the lean path)."""
        if self._retries and command.idempotent:
            return self.request(command, *args, priority=priority)
        return self.submit(command, *args, priority=priority)

    async def request(
        self,
        command: Command[T],
        *args: ArgValue,
        priority: Priority = Priority.NORMAL,
        broadcasts_expected: bool = False,
    ) -> T:
        """Send ``command`` and wait for its reply. Cancelling the caller never desyncs the wire.

        With ``options.retry_reads`` > 0, a pure read (``command.idempotent``) that timed out or came
        back malformed is sent again, up to that many times. Nothing else is ever retried.
        """
        attempts = self.options.retry_reads if command.idempotent else 0
        while True:
            try:
                return await self.submit(
                    command, *args, priority=priority, broadcasts_expected=broadcasts_expected
                )
            except _RETRYABLE as exc:
                if attempts <= 0:
                    raise
                attempts -= 1
                self.stats.retries += 1
                self._log.info("retrying %s after: %s", command.name, exc)

    async def drain(self, *, settle: float = 0.0) -> bytes:
        """Wait until the line is quiet (after at least ``settle`` seconds), then discard what came.
        Only while nothing is on the wire: connect calls it before the first command, the worker
        after SOFT_RESET. Returns the first bytes discarded (at most 64)."""
        if self._current is not None:
            raise RuntimeError("drain() while a command is on the wire")
        start = self._loop.time()
        busy, self._busy = self._busy, True
        self.discard_input()
        try:
            if settle:
                await asyncio.sleep(settle)
            if not await self.wait_quiet(self.options.drain_max - (self._loop.time() - start)):
                self._log.warning("line still busy after %.1f s of draining", self.options.drain_max)
        finally:
            dropped = self._state.stop_discarding()
            self._busy = busy
            if self._queue:
                self._kick()
        return dropped

    def declare_lost(self, reason: str) -> None:
        """End the link for good: the robot cannot be reached (the keepalive's verdict). Everything
        pending fails with ConnectionLostError and the port is aborted."""
        self._abort(ConnectionLostError(f"{self.port}: {reason}"))

    def seen_activity(self) -> int:
        """A number that changes whenever a byte moves either way (the keepalive compares two)."""
        return self.stats.bytes_in + self.stats.bytes_out

    async def close(self) -> None:
        """Close the port; pending requests fail with ConnectionLostError at once. Bounded by
        ``close_timeout`` (the port is aborted if it does not close in time)."""
        transport = self._opened
        if self._lost is None:
            self._fail_everything(ConnectionLostError(f"{self.port}: link closed"), None)
        if transport is not None and not self._port_closed.done():
            if not transport.is_closing():
                transport.close()
            try:
                async with asyncio.timeout(self.options.close_timeout):
                    await asyncio.shield(self._port_closed)
            except TimeoutError:
                self._log.warning("port did not close in %.1f s; aborting", self.options.close_timeout)
                transport.abort()
        worker = self._worker
        if worker is not None and not worker.done():
            worker.cancel()
            await asyncio.gather(worker, return_exceptions=True)

    async def wait_connected(self) -> None:
        """Return once the transport has called ``connection_made`` (backends call it soon after opening)."""
        await asyncio.shield(self._made)

    async def wait_closed(self) -> None:
        await asyncio.shield(self._closed)

    # -- writing and reading ------------------------------------------------------------------------

    def _write(self, request: Request[Any]) -> None:
        transport = self._transport
        assert transport is not None
        begun = self._state.begin(
            request.command, request.args, request, request.packet, request.broadcasts_expected
        )
        if begun.expectation is not None:
            self._current = request
            request.allowed = allowed = self._reply_timeout + begun.busy + begun.wire_bytes * self._byte_time
            request.deadline = deadline = self._loop.time() + allowed
            watchdog = self._watchdog
            if watchdog is None or watchdog.when() > deadline:
                if watchdog is not None:
                    watchdog.cancel()
                self._watchdog = self._loop.call_at(deadline, self._watch)
        packet = begun.packet
        transport.write(packet)
        stats = self.stats
        stats.exchanges += 1
        stats.bytes_out += len(packet)
        if _log.isEnabledFor(TRACE):
            self._log.log(TRACE, "-> %s %s", request.command.name, packet.hex(" "))
        if begun.events:
            self._handle(begun.events)

    def _handle(self, events: list[LinkEvent]) -> None:
        for event in events:
            kind = type(event)
            if kind is Completed:
                request = event.tag  # type: ignore[union-attr]
                if request is self._current:
                    self._current = None
                self.stats.completed += 1
                if event.sensors and self._on_sensors is not None:  # type: ignore[union-attr]
                    try:
                        self._on_sensors(event.value)  # type: ignore[union-attr]
                    except Exception:
                        self._log.exception("sensor listener failed")
                future = request.future
                if not future.done():
                    future.set_result(event.value)  # type: ignore[union-attr]
            elif kind is Held:
                if event.tag is self._current:  # type: ignore[union-attr]
                    self._current = None
                self._hold()
            elif kind is Failed:
                assert isinstance(event, Failed)
                self._failed(event)
            elif kind is ResetHeard:
                assert isinstance(event, ResetHeard)
                self.stats.broadcasts += 1
                self._log.debug("broadcast from %r", event.broadcast.name)
                if event.expected:
                    continue
                if self._on_broadcast is not None:
                    try:
                        self._on_broadcast(event.broadcast)
                    except Exception:
                        self._log.exception("broadcast listener failed")
            else:
                assert isinstance(event, StrayBytes)
                self.stats.garbage_bytes += len(event.data)
                level = logging.DEBUG if event.expected else logging.WARNING
                if self._log.isEnabledFor(level):
                    self._log.log(
                        level, "ignored %d stray bytes: %s", len(event.data), event.data[:32].hex(" ")
                    )
        if self._current is None and (self._queue or self._recovery is not None):
            self._kick()

    def _failed(self, event: Failed) -> None:
        request: Request[Any] = event.tag
        if request is self._current:
            self._current = None
        error = event.error
        if isinstance(error, RobotResetError):
            self.stats.resets_seen += 1
        else:
            self.stats.protocol_errors += 1
        if event.resync:
            self._last_rx = self._loop.time()  # the state discards from here: silence counts from now
            if not request.internal:
                self._recovery = str(error)
        else:
            self._log.warning("%s reply discarded: %s", request.command.name, error)
        self._settle(request, with_port(self.port, error))

    def _hold(self) -> None:
        """A reply is whole but may have bytes behind it: release it after the guard."""
        if self._guard is not None:
            self._guard.cancel()
        guard = self.options.reply_guard
        if guard:
            self._guard = self._loop.call_later(guard, self._release_held)
        else:
            # One event-loop round: the next iteration's reads (bytes already waiting behind the reply)
            # run before a callback scheduled from there, so stray bytes fail the reply first.
            self._guard = self._loop.call_soon(self._next_round)

    def _next_round(self) -> None:
        self._guard = self._loop.call_soon(self._release_held)

    def _release_held(self) -> None:
        self._guard = None
        events = self._state.release_held()
        if events:
            self._handle(events)

    def _watch(self) -> None:
        """The watchdog: one timer per link, re-armed for the exchange on the wire."""
        self._watchdog = None
        request = self._current
        if request is None:
            return
        if self._loop.time() < request.deadline:
            self._watchdog = self._loop.call_at(request.deadline, self._watch)
            return
        self._current = None
        self._state.abandon()
        self.discard_input()
        self.stats.timeouts += 1
        name = request.command.name
        self._settle(
            request,
            CommandTimeoutError(f"{self.port}: no complete reply to {name} within {request.allowed:.2f} s"),
        )
        if not request.internal:
            self._recovery = f"{name} timed out"
        self._kick()

    def _settle(self, request: Request[Any], error: BaseException) -> None:
        future = request.future
        if future.done():
            self._log.debug("%s failed after its caller left: %s", request.command.name, error)
            return
        future.set_exception(error)
        if request.internal:
            future.exception()  # the resync reads it; never reported as "never retrieved"

    # -- the worker: queued work, recovery, resets --------------------------------------------------

    def _kick(self) -> None:
        wakeup = self._wakeup
        if wakeup is not None and not wakeup.done():
            wakeup.set_result(None)

    async def _run(self) -> None:
        try:
            while True:
                if self._current is not None or (not self._queue and self._recovery is None):
                    self._wakeup = self._loop.create_future()
                    await self._wakeup
                    continue
                if self._recovery is not None:
                    reason, self._recovery = self._recovery, None
                    await self._recover(reason)
                    continue
                _, _, request = heapq.heappop(self._queue)
                if request.future.done():
                    self.stats.dropped_before_write += 1  # its caller gave up: nothing written
                    continue
                if self._out_of_sync:
                    failure = await self._resync("the robot was not answering")
                    if failure is not None:
                        error = type(failure)(f"{failure}; {request.command.name} was not sent")
                        self._settle(request, error)
                        self._fail_queued(failure)
                        continue
                    self._out_of_sync = False
                if request.command.resets_robot:
                    await self._soft_reset(request)
                    continue
                self._write(request)
        except asyncio.CancelledError:
            raise
        except Exception as exc:  # a bug: never leave callers hanging
            self._log.exception("link worker crashed")
            self._abort(exc)

    async def _resync(self, reason: str) -> ScribblerError | None:
        self._busy = True
        try:
            self._handle(self._state.fail_held("resync"))
            return await resync(self, reason)
        finally:
            self._busy = False

    async def _recover(self, reason: str) -> None:
        failure = await self._resync(reason)
        if failure is not None:
            self._out_of_sync = True
            self._log.warning("%s; the link stays open and the next command resyncs first", failure)
            self._fail_queued(failure)

    def _fail_queued(self, failure: ScribblerError) -> None:
        while self._queue:
            _, _, request = heapq.heappop(self._queue)
            if not request.future.done():
                self._settle(request, type(failure)(f"{failure}; {request.command.name} was not sent"))

    async def _soft_reset(self, request: Request[Any]) -> None:
        # SOFT_RESET: the robot echoes (S2 only partly) and reboots; broadcasts or a chirp may follow
        self._busy = True
        try:
            self._write(request)
            self._handle(self._state.release_held())
            await self.drain(settle=self.options.reset_settle)
        finally:
            self._busy = False
        self.stats.completed += 1
        if not request.future.done():
            request.future.set_result(None)

    def discard_input(self) -> None:
        """From now on, bytes read are dropped unparsed until ``state.stop_discarding()``; the line's
        silence is measured from now (resync and drain)."""
        self._state.start_discarding()
        self._last_rx = self._loop.time()

    async def wait_quiet(self, budget: float) -> bool:
        """Wait until no byte has arrived for ``quiet_period`` while discarding, at most ``budget``
        seconds; False if the line kept talking."""
        loop = self._loop
        give_up = loop.time() + max(budget, 0.0)
        quiet = self.options.quiet_period
        while True:
            now = loop.time()
            silent_for = now - self._last_rx
            if silent_for >= quiet:
                return True
            if now >= give_up:
                return False
            await asyncio.sleep(min(quiet - silent_for, give_up - now) + 0.001)

    def write_probe(self) -> asyncio.Future[Any]:
        """The resync's probe (GET_ALL), written at once; its failure does not start another resync."""
        future: asyncio.Future[Any] = self._loop.create_future()
        self._write(Request(cmds.GET_ALL, (), cmds.GET_ALL.encode(), future, internal=True))
        return future

    # -- the end ------------------------------------------------------------------------------------

    def _abort(self, exc: BaseException) -> None:
        if isinstance(exc, ConnectionLostError):
            lost = exc
        else:
            lost = ConnectionLostError(f"{self.port}: link worker failed: {exc!r}")
            lost.__cause__ = exc
        transport = self._transport
        self._fail_everything(lost, None)
        if transport is not None:
            transport.abort()

    def _fail_everything(self, error: ConnectionLostError, cause: BaseException | None) -> None:
        if self._lost is not None:
            return
        if cause is not None:
            error.__cause__ = cause
        self._lost = error
        self._transport = None
        for handle in (self._watchdog, self._guard):
            if handle is not None:
                handle.cancel()
        self._watchdog = self._guard = None
        self._handle(self._state.release_held())  # that reply was whole and checked; only its guard is cut
        current, self._current = self._current, None
        if current is not None:
            self._settle(current, error)
        while self._queue:
            self._settle(heapq.heappop(self._queue)[2], error)
        worker = self._worker
        if worker is not None and not worker.done() and worker is not asyncio.current_task():
            worker.cancel()
        if not self._closed.done():
            self._closed.set_result(None)
        if self._on_lost is not None:
            try:
                self._on_lost(error)
            except Exception:
                self._log.exception("connection-lost listener failed")
