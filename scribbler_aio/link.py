"""The link: one worker task per robot owns the wire.

Rules (GUIDE.md "The link"):

1. Only the worker writes; only the parser consumes bytes. Callers enqueue a request and await its future.
2. The parser's expectation is registered in the same synchronous step as the write.
3. Once a command's first byte is written its whole reply is consumed, or the link resyncs, whatever
   happens to the caller. A request whose caller gave up while it was queued is never written.
4. The link's own deadline decides desync; a caller's timeout only ends that caller's wait.
   Resync = write nothing, wait for a quiet line (bounded), discard, then one probe at most.
5. ``CancelledError`` is never wrapped or swallowed.
6. A reply is released to its caller only once it is known to be whole: the line stayed quiet for the
   guard time, or the next command's echo arrived intact. Stray bytes right after a reply (garbage that
   landed inside it shifts its tail out) fail it with ``ProtocolError`` instead of returning wrong data.
7. Connection lost: every pending and queued request fails at once with ``ConnectionLostError``.
"""

from __future__ import annotations

import asyncio
import dataclasses
import enum
import itertools
import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

from .errors import (
    CommandTimeoutError,
    ConnectionLostError,
    ProtocolError,
    RobotResetError,
    ScribblerError,
)
from .options import RobotOptions
from .protocol import commands as cmds
from .protocol.codecs import BROADCAST_MAGIC, BROADCAST_SIZE, ArgValue
from .protocol.commands import Command, Target
from .protocol.models import SensorReading
from .protocol.parser import (
    Broadcast,
    Event,
    Expectation,
    Garbage,
    ParserState,
    Reply,
    ReplyFailed,
    ReplyParser,
    broadcast_name,
)

__all__ = ["TRACE", "Link", "LinkStats", "Priority"]

_log = logging.getLogger(__name__)
TRACE = 5
logging.addLevelName(TRACE, "TRACE")

T = TypeVar("T")

_RETRYABLE = (CommandTimeoutError, ProtocolError, RobotResetError)


class Priority(enum.IntEnum):
    URGENT = 0  # stop: overtakes everything still queued
    NORMAL = 1
    BACKGROUND = 2  # keepalive


@dataclass(slots=True)
class LinkStats:
    """Counters of one link, for the demo, the benchmarks and diagnostics."""

    exchanges: int = 0  # commands written to the wire (probes and keepalives included)
    completed: int = 0  # replies matched to their command
    bytes_out: int = 0
    bytes_in: int = 0
    timeouts: int = 0
    protocol_errors: int = 0  # echo mismatches, malformed replies, stray bytes after a reply
    resets_seen: int = 0  # broadcasts while a command was under way
    resyncs: int = 0
    retries: int = 0  # opt-in retries of pure reads
    broadcasts: int = 0
    garbage_bytes: int = 0
    dropped_before_write: int = 0  # requests whose caller gave up while they were queued

    def plus(self, other: LinkStats) -> LinkStats:
        """Field-by-field sum (a Robot's counters over the links its reconnects used)."""
        return LinkStats(*(getattr(self, f.name) + getattr(other, f.name) for f in dataclasses.fields(self)))


@dataclass(eq=False, slots=True)
class _Request(Generic[T]):
    command: Command[T]
    args: tuple[ArgValue, ...]
    packet: bytes
    future: asyncio.Future[T]
    internal: bool = False  # the link's own probe


_EXPIRED = CommandTimeoutError("the link's deadline passed")  # marker: never raised itself


@dataclass(eq=False, slots=True)
class _Exchange:
    request: _Request[Any]
    expectation: Expectation
    done: asyncio.Future[Reply | ReplyFailed | ScribblerError] = field(repr=False)
    stray: bytes = b""  # bytes that followed the complete reply before the worker took it (rule 6)


@dataclass(eq=False, slots=True)
class _Held:
    """A complete, decoded reply waiting for proof that nothing followed it (rule 6)."""

    request: _Request[Any]
    value: Any
    timer: asyncio.Handle


class _PortLogger(logging.LoggerAdapter[logging.Logger]):
    def process(self, msg: Any, kwargs: Any) -> tuple[Any, Any]:
        return f"[{self.extra['port'] if self.extra else '?'}] {msg}", kwargs


class Link(asyncio.Protocol):
    """An asyncio Protocol plus the worker task that serialises one robot's commands."""

    def __init__(
        self,
        port: str,
        options: RobotOptions,
        *,
        on_broadcast: Callable[[Broadcast], None] | None = None,
        on_sensors: Callable[[SensorReading], None] | None = None,
        on_lost: Callable[[ConnectionLostError], None] | None = None,
    ) -> None:
        loop = asyncio.get_running_loop()
        self.port = port
        self.options = options
        self.stats = LinkStats()
        self.echo_mode = False  # the robot appends a trailer byte to every reply (protocol.md §2.1)
        self.via_fluke = False  # SET_MOTORS echoes may be rewritten (protocol.md §2.3)
        self.fluke_forward: bool | None = None  # the Fluke's orientation, once known: rewritten or not
        self.quiet_expected = False  # broadcasts and garbage are expected (connect, reset): not reported
        self._on_broadcast = on_broadcast
        self._on_sensors = on_sensors
        self._on_lost = on_lost
        self._log = _PortLogger(_log, {"port": port})
        self._parser = ReplyParser()
        self._queue: asyncio.PriorityQueue[tuple[int, int, _Request[Any]]] = asyncio.PriorityQueue()
        self._seq = itertools.count()
        self._transport: asyncio.Transport | None = None  # None once the link is lost
        self._opened: asyncio.Transport | None = None  # kept, so close() can wait for the port to close
        self._worker: asyncio.Task[None] | None = None
        self._keepalive: asyncio.Task[None] | None = None
        self._current: _Exchange | None = None
        self._held: _Held | None = None
        self._lost: ConnectionLostError | None = None
        self._closed = loop.create_future()
        self._port_closed = loop.create_future()
        self._made = loop.create_future()
        self._last_rx = loop.time()
        self._last_activity = loop.time()

    # -- asyncio.Protocol ---------------------------------------------------------------------------

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        assert isinstance(transport, asyncio.Transport)
        loop = asyncio.get_running_loop()
        self._transport = self._opened = transport
        self._last_rx = self._last_activity = loop.time()
        self._worker = loop.create_task(self._run(), name=f"scribbler-link {self.port}")
        if self.options.keepalive_interval is not None:
            self._keepalive = loop.create_task(self._keep_alive(), name=f"scribbler-keepalive {self.port}")
        if not self._made.done():
            self._made.set_result(None)

    def data_received(self, data: bytes) -> None:
        self._last_rx = asyncio.get_running_loop().time()
        self.stats.bytes_in += len(data)
        if self._log.isEnabledFor(TRACE):
            self._log.log(TRACE, "<- %s", data.hex(" "))
        self._dispatch(self._parser.feed(data))

    def connection_lost(self, exc: Exception | None) -> None:
        if not self._port_closed.done():
            self._port_closed.set_result(None)
        reason = "link closed" if exc is None else f"connection lost: {exc}"
        self._fail_everything(ConnectionLostError(f"{self.port}: {reason}"), exc)

    # -- public -------------------------------------------------------------------------------------

    @property
    def is_connected(self) -> bool:
        return self._transport is not None and self._lost is None

    @property
    def pending(self) -> int:
        """Requests queued or on the wire."""
        return self._queue.qsize() + (1 if self._current is not None else 0)

    def submit(
        self, command: Command[T], *args: ArgValue, priority: Priority = Priority.NORMAL
    ) -> asyncio.Future[T]:
        """Queue ``command``; the future resolves with its decoded reply. Synchronous on purpose: a
        caller in a ``finally`` (timed motion's stop) can enqueue without awaiting.

        Raises ValueError for bad arguments and ConnectionLostError once the link is gone, before
        anything is queued.
        """
        packet = command.encode(*args)
        if self._lost is not None:
            raise self._lost
        if self._transport is None:
            raise ConnectionLostError(f"{self.port}: not connected")
        future: asyncio.Future[T] = asyncio.get_running_loop().create_future()
        self._queue.put_nowait((priority, next(self._seq), _Request(command, args, packet, future)))
        return future

    async def request(self, command: Command[T], *args: ArgValue, priority: Priority = Priority.NORMAL) -> T:
        """Send ``command`` and wait for its reply. Cancelling the caller never desyncs the wire.

        With ``options.retry_reads`` > 0, a pure read (``command.idempotent``) that timed out or came
        back malformed is sent again, up to that many times. Nothing else is ever retried.
        """
        attempts = self.options.retry_reads if command.idempotent else 0
        while True:
            try:
                return await self.submit(command, *args, priority=priority)
            except _RETRYABLE as exc:
                if attempts <= 0:
                    raise
                attempts -= 1
                self.stats.retries += 1
                self._log.info("retrying %s after: %s", command.name, exc)

    async def drain(self, *, settle: float = 0.0) -> bytes:
        """Wait until the line is quiet (after at least ``settle`` seconds), then discard what the parser
        holds. Only safe while nothing is being written: connect calls it before the first command, and
        the worker calls it itself after SOFT_RESET."""
        loop = asyncio.get_running_loop()
        start = loop.time()
        self.quiet_expected = True
        try:
            if settle:
                await asyncio.sleep(settle)
            quiet = await self._wait_quiet(self.options.drain_max - (loop.time() - start))
            if not quiet:
                self._log.warning("line still busy after %.1f s of draining", self.options.drain_max)
            return self._parser.cancel()
        finally:
            self.quiet_expected = False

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
        for task in (self._worker, self._keepalive):
            if task is not None and not task.done():
                task.cancel()
                await asyncio.gather(task, return_exceptions=True)

    async def wait_connected(self) -> None:
        """Return once the transport has called ``connection_made`` (backends call it soon after opening)."""
        await asyncio.shield(self._made)

    async def wait_closed(self) -> None:
        await asyncio.shield(self._closed)

    # -- worker -------------------------------------------------------------------------------------

    async def _run(self) -> None:
        request: _Request[Any] | None = None
        try:
            while True:
                _, _, request = await self._queue.get()
                if request.future.done():
                    self.stats.dropped_before_write += 1  # its caller gave up: nothing written
                    continue
                await self._exchange(request)
                request = None
        except ScribblerError as exc:  # the link gave up (resync failed)
            self._abort(exc, request)
        except asyncio.CancelledError:
            raise
        except Exception as exc:  # a bug: never leave callers hanging
            self._log.exception("link worker crashed")
            self._abort(exc, request)

    def _abort(self, exc: BaseException, request: _Request[Any] | None = None) -> None:
        if isinstance(exc, ConnectionLostError):
            lost = exc
        else:
            lost = ConnectionLostError(f"{self.port}: link worker failed: {exc!r}")
            lost.__cause__ = exc
        transport = self._transport
        self._fail_everything(lost, None)
        if request is not None:
            self._settle(request, lost)
        if transport is not None:
            transport.abort()

    def _expectation(self, request: _Request[Any]) -> Expectation:
        command = request.command
        echo_mode = self.echo_mode
        if command.sets_echo_mode:
            echo_mode = bool(request.args[0])  # the reply already follows the new mode (protocol.md §3.1)
        trailer = 1 if echo_mode and command.target is Target.ROBOT and not command.resets_robot else 0
        return Expectation(
            command.echo_candidates(
                request.packet, via_fluke=self.via_fluke, fluke_forward=self.fluke_forward
            ),
            command.reply.shape,
            trailer,
        )

    def _deadline(self, request: _Request[Any], expectation: Expectation) -> float:
        command = request.command
        wire = (len(request.packet) + expectation.max_size) * 10 / self.options.baudrate
        delay = command.reply_delay(command.args_by_name(request.args))
        return self.options.reply_timeout + delay + wire

    async def _exchange(self, request: _Request[Any]) -> None:
        transport = self._transport
        assert transport is not None
        command = request.command
        expectation = self._expectation(request)
        exchange = _Exchange(request, expectation, asyncio.get_running_loop().create_future())
        # expectation registered and bytes written in one synchronous step (GUIDE.md, link rule 2)
        self._current = exchange
        early = self._parser.expect(expectation)
        transport.write(request.packet)
        self.stats.exchanges += 1
        self.stats.bytes_out += len(request.packet)
        if self._log.isEnabledFor(TRACE):
            self._log.log(TRACE, "-> %s %s", command.name, request.packet.hex(" "))
        self._dispatch(early)
        try:
            if command.resets_robot:
                await self._finish_reset(exchange)
                return
            deadline = self._deadline(request, expectation)
            # the link's own deadline: a plain timer on the exchange (cheaper than a timeout scope)
            timer = asyncio.get_running_loop().call_later(deadline, self._expire, exchange)
            try:
                outcome = await exchange.done
            finally:
                timer.cancel()
            if outcome is _EXPIRED:
                self.stats.timeouts += 1
                error: ScribblerError = CommandTimeoutError(
                    f"{self.port}: no complete reply to {command.name} within {deadline:.2f} s"
                )
                self._settle(request, error)
                await self._recover(request, f"{command.name} timed out")
                return
            if isinstance(outcome, ScribblerError):  # the robot reset under way
                self._settle(request, outcome)
                await self._recover(request, str(outcome))
                return
            if isinstance(outcome, ReplyFailed):
                self.stats.protocol_errors += 1
                error = ProtocolError(f"{self.port}: {command.name}: {outcome.error}")
                error.__cause__ = outcome.error
                self._settle(request, error)
                await self._recover(request, str(outcome.error))
                return
            try:
                if exchange.stray:
                    raise ProtocolError(
                        f"{self.port}: {command.name}: {len(exchange.stray)} stray bytes followed its reply; "
                        "it may be corrupt"
                    )
                value = self._decode(request, outcome)
            except ProtocolError as exc:
                failure: ScribblerError = self._reset_inside(exchange, outcome) or exc
                if failure is exc:
                    self.stats.protocol_errors += 1
                self._settle(request, failure)
                await self._recover(request, str(failure))
                return
            self.stats.completed += 1
            if command.sets_echo_mode:
                self.echo_mode = bool(request.args[0])
            if command.sets_forwardness:  # before the next request is written (protocol.md §2.3)
                self.fluke_forward = bool(request.args[0])
            self._complete(request, value)
        finally:
            self._current = None
            self._last_activity = asyncio.get_running_loop().time()

    @staticmethod
    def _expire(exchange: _Exchange) -> None:
        if not exchange.done.done():
            exchange.done.set_result(_EXPIRED)

    def _reset_inside(self, exchange: _Exchange, reply: Reply) -> RobotResetError | None:
        """A robot that reboots after echoing sends its broadcast where the reply data should be: the
        body reader takes it for data. Recognise it, so the caller gets the real reason and the robot
        is set up again (a broadcast while connected means a reset, protocol.md §4.3)."""
        raw = reply.data + reply.trailer + exchange.stray
        at = raw.find(BROADCAST_MAGIC)
        if at < 0:
            return None
        self.stats.resets_seen += 1
        frame = raw[at : at + BROADCAST_SIZE]
        if len(frame) == BROADCAST_SIZE and frame[-1] == 0:
            self._dispatch([Broadcast(broadcast_name(frame), frame)])
        return RobotResetError(
            f"{self.port}: the robot reset during {exchange.request.command.name} (its name broadcast "
            "arrived in place of the reply); the command was not replayed"
        )

    def _decode(self, request: _Request[Any], reply: Reply) -> Any:
        command = request.command
        if reply.trailer:
            allowed = {int(command.opcode)}
            if reply.data:
                allowed.add(reply.data[0])  # Scribbler 1 name/pass/data reads (protocol.md §2.1)
            if reply.trailer[0] not in allowed:
                raise ProtocolError(
                    f"{self.port}: {command.name}: echo-mode trailer {reply.trailer.hex()} is neither the "
                    "command nor the first data byte"
                )
        try:
            value = command.reply.decode(reply.data)
        except ProtocolError as exc:
            raise ProtocolError(f"{self.port}: {command.name}: {exc}") from exc
        return value

    def _complete(self, request: _Request[Any], value: Any) -> None:
        if request.command.reply.shape.max_size == 0:
            self._release(request, value)
            return
        loop = asyncio.get_running_loop()
        guard = self.options.reply_guard
        held = _Held(request, value, loop.call_soon(lambda: None))
        if guard:
            held.timer = loop.call_later(guard, self._release_held)
        else:
            # One more round of the event loop. The worker runs here one round after the reply's bytes
            # were parsed, so bytes that were already waiting behind the reply (in the kernel's buffer)
            # are read in this round, before the release in the next: stray bytes fail the reply.
            held.timer = loop.call_soon(self._release_held)
        self._held = held

    def _release(self, request: _Request[Any], value: Any) -> None:
        if request.command.updates_sensors and self._on_sensors is not None:
            try:
                self._on_sensors(value)
            except Exception:
                self._log.exception("sensor listener failed")
        self._settle(request, None, value)

    def _release_held(self) -> None:
        held, self._held = self._held, None
        if held is not None:
            held.timer.cancel()
            self._release(held.request, held.value)

    def _fail_held(self, why: str) -> None:
        held, self._held = self._held, None
        if held is None:
            return
        held.timer.cancel()
        self.stats.protocol_errors += 1
        self._log.warning("%s reply discarded: %s", held.request.command.name, why)
        self._settle(
            held.request,
            ProtocolError(f"{self.port}: {held.request.command.name}: {why}; its reply may be corrupt"),
        )

    def _settle(self, request: _Request[Any], error: BaseException | None, value: Any = None) -> None:
        if request.future.done():
            if error is not None:
                self._log.debug("%s failed after its caller left: %s", request.command.name, error)
            return
        if error is not None:
            request.future.set_exception(error)
            if request.internal:
                request.future.exception()  # the resync reads it; never reported as "never retrieved"
        else:
            request.future.set_result(value)

    async def _finish_reset(self, exchange: _Exchange) -> None:
        # SOFT_RESET: the robot echoes (S2 only partly) and reboots; broadcasts or a chirp may follow.
        self._release_held()
        await self.drain(settle=self.options.reset_settle)
        self.stats.completed += 1
        self._settle(exchange.request, None, None)

    async def _wait_quiet(self, budget: float) -> bool:
        loop = asyncio.get_running_loop()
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

    async def _recover(self, request: _Request[Any], reason: str) -> None:
        if not request.internal:  # a failed probe does not probe again: _resync decides
            await self._resync(reason)

    async def _discard_until_quiet(self) -> None:
        self.quiet_expected = True
        try:
            quiet = await self._wait_quiet(self.options.resync_max)
            dropped = self._parser.cancel()
        finally:
            self.quiet_expected = False
        if dropped:
            self._log.debug("resync discarded %d bytes: %s", len(dropped), dropped[:32].hex(" "))
        if not quiet:
            raise ConnectionLostError(
                f"{self.port}: the line did not go quiet within {self.options.resync_max:g} s"
            )

    async def _resync(self, reason: str) -> None:
        """Write nothing, wait for a quiet line, discard; then one probe proves we are in sync.

        A probe that times out means the line is dead. A probe answered wrongly (a late reply was still
        on its way) gets one more quiet-and-discard round, without another probe."""
        self.stats.resyncs += 1
        self._log.warning("resync after %s", reason)
        self._fail_held("resync")
        await self._discard_until_quiet()
        if not self.options.resync_probe:
            return
        future: asyncio.Future[Any] = asyncio.get_running_loop().create_future()
        probe = _Request(cmds.GET_ALL, (), cmds.GET_ALL.encode(), future, internal=True)
        await self._exchange(probe)
        await asyncio.wait([future])  # a held probe reply resolves within the guard time (rule 6)
        failure = future.exception()
        if isinstance(failure, CommandTimeoutError):
            raise ConnectionLostError(f"{self.port}: no answer to the resync probe") from failure
        if failure is not None:
            self._log.info("resync probe answered out of step (%s); draining once more", failure)
            await self._discard_until_quiet()

    async def _keep_alive(self) -> None:
        """Probe an idle link; a probe that gets no answer means the link is gone (a silent Bluetooth
        drop leaves the port open and quiet). Detects silence within interval + reply_timeout."""
        interval = self.options.keepalive_interval
        assert interval is not None
        loop = asyncio.get_running_loop()
        while self._lost is None:
            idle = loop.time() - max(self._last_activity, self._last_rx)
            if self.pending or idle < interval:
                await asyncio.sleep(max(interval - idle, 0.01))
                continue
            try:
                await self.submit(cmds.GET_STALL, priority=Priority.BACKGROUND)
            except CommandTimeoutError as exc:
                self._abort(ConnectionLostError(f"{self.port}: keepalive got no answer; link is silent"))
                self._log.debug("keepalive failure: %s", exc)
                return
            except ConnectionLostError:
                return
            except ScribblerError as exc:
                self._log.debug("keepalive: %s", exc)

    # -- dispatch -----------------------------------------------------------------------------------

    def _dispatch(self, events: list[Event]) -> None:
        for event in events:
            if isinstance(event, Reply | ReplyFailed):
                if self._held is not None:
                    if isinstance(event, ReplyFailed):
                        self._fail_held("the next reply started with stray bytes")
                    else:
                        self._release_held()
                current = self._current
                if current is not None and not current.done.done():
                    current.done.set_result(event)
                else:
                    self._log.debug("reply with no command waiting: %s", event)
            elif isinstance(event, Broadcast):
                self._release_held()
                self.stats.broadcasts += 1
                self._log.debug("broadcast from %r", event.name)
                if self.quiet_expected:
                    continue
                current = self._current
                if current is not None and not current.done.done():
                    # a broadcast while connected means the robot rebooted: this command is lost
                    self.stats.resets_seen += 1
                    current.done.set_result(
                        RobotResetError(
                            f"{self.port}: the robot reset during {current.request.command.name} "
                            "(it broadcast its name); the command was not replayed"
                        )
                    )
                if self._on_broadcast is not None:
                    try:
                        self._on_broadcast(event)
                    except Exception:
                        self._log.exception("broadcast listener failed")
            elif isinstance(event, Garbage):
                self.stats.garbage_bytes += len(event.data)
                self._fail_held(f"{len(event.data)} stray bytes followed it")
                current = self._current
                if current is not None and current.done.done():
                    current.stray += event.data  # its reply is complete but not yet taken
                level = logging.DEBUG if self.quiet_expected else logging.WARNING
                if self._log.isEnabledFor(level):
                    self._log.log(
                        level, "ignored %d stray bytes: %s", len(event.data), event.data[:32].hex(" ")
                    )
        if self._held is not None and self._parser.state in (ParserState.BODY, ParserState.TRAILER):
            current = self._current
            if current is not None and current.expectation.echoes:
                self._release_held()  # the next command's echo arrived intact: nothing followed

    def _fail_everything(self, error: ConnectionLostError, cause: BaseException | None) -> None:
        if self._lost is not None:
            return
        if cause is not None:
            error.__cause__ = cause
        self._lost = error
        self._transport = None
        self._release_held()  # that reply was whole and checked; only its guard time is cut short
        current = self._current
        if current is not None:
            self._settle(current.request, error)
            if not current.done.done():
                current.done.cancel()
        while not self._queue.empty():
            _, _, request = self._queue.get_nowait()
            self._settle(request, error)
        for task in (self._worker, self._keepalive):
            if task is not None and not task.done() and task is not asyncio.current_task():
                task.cancel()
        if not self._closed.done():
            self._closed.set_result(None)
        if self._on_lost is not None:
            try:
                self._on_lost(error)
            except Exception:
                self._log.exception("connection-lost listener failed")
