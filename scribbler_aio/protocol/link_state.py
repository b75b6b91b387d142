"""The sans-I/O state of one robot link: bytes in, events out; no asyncio, no clock, no I/O.

In the spirit of h11's ``Connection`` and asyncpg's ``CoreProtocol``: :class:`LinkState` owns the reply
parser and every mode that changes how bytes are read (echo mode, whether a Fluke is in front, the
Fluke's orientation). The I/O shell (``scribbler_aio.link``) calls :meth:`LinkState.begin` right before
it writes a command, feeds every byte it reads to :meth:`LinkState.receive`, and acts on the events
(:mod:`~scribbler_aio.protocol.link_events`). Modes change only through this class: a reply to
SET_ECHO_MODE sets the echo mode (its own reply already follows the new mode), GET_INFO's line says
whether a Fluke is in front, SET_FORWARDNESS and reading the orientation mark (GET_SERIAL_MEM at
page 0, offset 0) set the Fluke's orientation, and :meth:`LinkState.assume` states modes known from
elsewhere. Each exchange carries an opaque ``tag`` from the shell (its request); every event names it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..errors import ProtocolError
from .commands import GET_INFO, GET_SERIAL_MEM, Command
from .dialect import DIRECT, Dialect, dialect_for
from .exchange_plan import NO_EVENTS as _NO_EVENTS
from .exchange_plan import Plan, plan_exchange
from .fluke_facts import ORIENTATION_ADDRESS, fluke_forward_from_mark
from .link_events import Begun, Completed, Failed, Held, LinkEvent, ResetHeard, StrayBytes, completed
from .link_events import fast_setters as _fast_setters
from .models import RobotInfo
from .parser import Broadcast, Garbage, ParserState, Reply, ReplyFailed, ReplyParser
from .reply_rules import check_trailer, reset_error, reset_in_reply

__all__ = [
    "Begun",
    "Completed",
    "Failed",
    "Held",
    "LinkEvent",
    "LinkState",
    "ResetHeard",
    "StrayBytes",
]


@dataclass(slots=True)
class _HeldReply:
    tag: Any
    command: Command[Any]
    value: Any


_new_event = object.__new__
_set_tag, _set_value, _set_sensors = _fast_setters()
_BODY, _TRAILER = ParserState.BODY, ParserState.TRAILER


class LinkState:
    """One robot link's protocol state. Not thread-safe; one exchange at a time."""

    __slots__ = (
        "_broadcasts_expected", "_current", "_dialect", "_discarded", "_discarding", "_echo_mode",
        "_expectations", "_fluke_forward", "_held", "_lazy", "_parser", "_tag", "_via_fluke", "overrides",
    )  # fmt: skip

    def __init__(self) -> None:
        self._parser = ReplyParser()
        self._echo_mode = False  # the robot appends a trailer byte to every reply (protocol.md §2.1)
        self._via_fluke = False  # a Fluke relays the robot: SET_MOTORS echoes may be rewritten (§2.3)
        self._fluke_forward: bool | None = None  # the Fluke's orientation, once known
        self._dialect = DIRECT  # which rows go on the wire: the Fluke's version says (protocol/dialect.py)
        # read-only for the shell: a command found here goes through resolve() first (an attribute, not
        # a property: the shell reads it once per command)
        self.overrides = DIRECT.overrides
        # the exchange under way: its plan, the shell's tag, whether a broadcast may precede its echo
        self._current: Plan | None = None
        self._tag: Any = None
        self._broadcasts_expected = False
        self._held: _HeldReply | None = None
        # the parser has not been told the current plan yet (a lean exchange): receive() checks the
        # whole reply itself, and tells the parser only when the bytes are anything else
        self._lazy = False
        self._discarding = False
        self._discarded = bytearray()
        # for the current modes: (command, packet) -> what begin() needs, computed once
        self._expectations: dict[tuple[int, bytes], Plan] = {}

    # -- modes ------------------------------------------------------------------------------------

    @property
    def echo_mode(self) -> bool:
        return self._echo_mode

    @property
    def via_fluke(self) -> bool:
        return self._via_fluke

    @property
    def dialect(self) -> Dialect:
        """The dongle's dialect, from GET_INFO's Fluke version (direct until then)."""
        return self._dialect

    def resolve(self, command: Command[Any], port: str = "") -> Command[Any]:
        """``command``'s row in this dialect; FlukeUnsupportedError for one the dongle cannot do."""
        return self._dialect.row(command, port)

    @property
    def fluke_forward(self) -> bool | None:
        """True: the Fluke rewrites SET_MOTORS; False: it does not; None: not known (either is accepted)."""
        return self._fluke_forward

    def assume(
        self,
        *,
        echo_mode: bool | None = None,
        via_fluke: bool | None = None,
        fluke_forward: bool | None = None,
        dialect: Dialect | None = None,
    ) -> None:
        """State modes known from elsewhere (a robot known to be in echo mode, say). None: unchanged."""
        if dialect is not None:
            self._dialect = dialect
            self.overrides = dialect.overrides
        if echo_mode is not None:
            self._echo_mode = bool(echo_mode)
        if via_fluke is not None:
            self._via_fluke = bool(via_fluke)
        if fluke_forward is not None:
            self._fluke_forward = bool(fluke_forward)
        self._expectations.clear()

    @property
    def busy(self) -> bool:
        """A command is on the wire and its reply is not complete yet."""
        return self._current is not None

    @property
    def holding(self) -> Any:
        """The tag of the reply held for proof that nothing followed it, or None."""
        held = self._held
        return None if held is None else held.tag

    @property
    def discarding(self) -> bool:
        return self._discarding

    @property
    def buffered(self) -> int:
        """Bytes the parser holds (bounded by the largest reply the current expectation allows)."""
        return self._parser.buffered

    @property
    def parser_idle(self) -> bool:
        """Nothing expected and nothing buffered (between exchanges)."""
        parser = self._parser
        idle = parser.state is ParserState.IDLE and not parser.buffered
        return idle and not self._discarded and not self._lazy

    # -- an exchange ------------------------------------------------------------------------------

    def _plan(self, command: Command[Any], packet: bytes, args: tuple[Any, ...]) -> Plan:
        if len(self._expectations) >= 64:  # GET_WINDOW.sized() makes new commands: stay bounded
            self._expectations.clear()
        plan = self._expectations[(id(command), packet)] = plan_exchange(
            command, packet, args, echo_mode=self._echo_mode, via_fluke=self._via_fluke,
            fluke_forward=self._fluke_forward, relay_allowance=self._dialect.relay_allowance,
        )  # fmt: skip
        return plan

    def begin(
        self,
        command: Command[Any],
        args: tuple[Any, ...] = (),
        tag: Any = None,
        packet: bytes | None = None,
        broadcasts_expected: bool = False,
    ) -> Begun:
        """Start an exchange, right before writing (no await between): the packet, and what its reply
        looks like, registered. ``packet``: already encoded by the caller. ``broadcasts_expected``:
        the robot may still be finishing a name broadcast (the first command after connect or a
        reset), so one before the echo is no reset. Raises TypeError or ValueError for bad arguments,
        RuntimeError while an exchange is under way."""
        if self._current is not None or self._discarding:
            raise RuntimeError("begin() while an exchange is under way or the line is being discarded")
        if packet is None:
            packet = command.encode(*args)
        if command.resets_robot:
            # SOFT_RESET: the robot reboots mid-echo; what follows is drained by the shell (§4.2)
            return Begun(packet, None, command.device_time(args), _NO_EVENTS)
        plan = self._expectations.get((id(command), packet)) or self._plan(command, packet, args)
        if plan.no_reply:
            # a Fluke setting: nothing comes back (protocol.md §3.2); it takes effect before the next
            if command.teaches_modes:
                self._learn(command, args, None)
            return Begun(packet, None, plan.busy, [Completed(tag, None)])
        expectation = plan.expectation
        self._current = plan
        self._tag = tag
        self._broadcasts_expected = broadcasts_expected
        if plan.whole and self._held is None and self._parser.idle_and_empty:
            self._lazy = True  # told to the parser only if the reply is not the whole one (receive)
            return plan.begun
        early = self._parser.expect(expectation)
        if not early:
            return plan.begun
        return Begun(packet, expectation, plan.busy, self._handle(early), plan.wire_bytes)

    def receive(self, data: bytes, nothing_follows: bool = False) -> list[LinkEvent]:
        """Feed bytes read from the wire; returns what they mean. ``nothing_follows``: the shell knows
        no byte was waiting behind these (its read came back shorter than the read size), so a reply
        they complete is released at once instead of held."""
        if self._discarding:
            if len(self._discarded) < 64:
                self._discarded += data[: 64 - len(self._discarded)]
            return _NO_EVENTS
        current = self._current
        if self._lazy:
            # the lean path: the parser was not told; exactly the whole reply, with nothing behind it
            self._lazy = False
            assert current is not None
            if nothing_follows and len(data) == current.whole and data.startswith(current.echo):
                body = data[len(current.echo) :]
                try:
                    value = current.decode(body)
                except ProtocolError:
                    return self._whole(current, body)  # reported with the reset-in-reply scan
                self._current = None
                event: Completed = _new_event(Completed)  # as completed(), without the call
                _set_tag(event, self._tag)
                _set_value(event, value)
                _set_sensors(event, current.sensors)
                return [event]
            self._parser.expect(current.expectation)  # nothing is buffered, so no early events
        elif nothing_follows and current is not None and self._held is None:
            whole = self._parser.take_whole(data)
            if whole is not None:
                return self._whole(current, whole)
        parsed = self._parser.feed(data)
        if not parsed:
            if self._held is not None:
                return self._handle(parsed)  # the next echo may have just arrived intact
            return _NO_EVENTS
        if nothing_follows and len(parsed) == 1 and self._held is None and not self._parser.buffered:
            reply = parsed[0]
            if type(reply) is Reply:
                # one whole reply and nothing behind it (an echo the Fluke rewrote, or several reads)
                out: list[LinkEvent] = []
                self._reply(reply, out, True)
                return out
        events = self._handle(parsed)
        held = self._held
        if (
            nothing_follows
            and held is not None
            and events
            and type(events[-1]) is Held
            and not self._parser.buffered
        ):
            self._held = None
            events[-1] = Completed(held.tag, held.value, held.command.updates_sensors)
        return events

    def _whole(self, current: Plan, body: bytes) -> list[LinkEvent]:
        """The reply to ``current`` came whole, in step, and nothing behind it: no hold."""
        if not current.command.teaches_modes:
            try:
                value = current.decode(body)
            except ProtocolError:
                pass  # reported by _reply, with the reset-in-reply scan
            else:
                self._current = None
                return [completed(self._tag, value, current.sensors)]
        events: list[LinkEvent] = []
        self._reply(Reply(current.expectation.echoes[0], body, b""), events, True)
        return events

    def abandon(self) -> Any:
        """Give up on the exchange under way (the shell's deadline passed); returns its tag. The line
        is discarded from now on: call :meth:`stop_discarding` once it is quiet."""
        current, self._current = self._current, None
        self._lazy = False
        self.start_discarding()
        return None if current is None else self._tag

    def release_held(self) -> list[LinkEvent]:
        """Nothing followed the held reply (the read that completed it was short, or the guard time
        passed): release it."""
        held, self._held = self._held, None
        if held is None:
            return _NO_EVENTS
        return [Completed(held.tag, held.value, held.command.updates_sensors)]

    def fail_held(self, why: str) -> list[LinkEvent]:
        """Fail the held reply as possibly corrupt (bytes followed it, or the shell resyncs)."""
        held, self._held = self._held, None
        if held is None:
            return _NO_EVENTS
        error = ProtocolError(f"{held.command.name}: {why}; its reply may be corrupt")
        return [Failed(held.tag, error, resync=False)]

    # -- discarding (connect, resync, reset) -------------------------------------------------------

    def start_discarding(self) -> None:
        """From now on every byte read is dropped unparsed (the shell waits for a quiet line)."""
        self._discarding = True

    def stop_discarding(self) -> bytes:
        """Forget the expectation, the buffer and what was dropped; returns the first bytes dropped
        (at most 64, for the log)."""
        dropped = bytes(self._discarded) + self._parser.cancel()
        self._discarded.clear()
        self._discarding = False
        self._current = None
        self._lazy = False
        return dropped

    # -- internals --------------------------------------------------------------------------------

    def _handle(self, parsed: list[Any]) -> list[LinkEvent]:
        out: list[LinkEvent] = []
        for event in parsed:
            if type(event) is Reply:
                if self._held is not None:
                    out += self.release_held()
                self._reply(event, out)
            elif type(event) is Garbage:
                if self._held is not None:
                    out += self.fail_held(f"{len(event.data)} stray bytes followed it")
                current = self._current
                out.append(StrayBytes(event.data, current is not None and self._broadcasts_expected))
            elif type(event) is Broadcast:
                out += self.release_held()  # an intact frame: the reply before it was whole
                current = self._current
                if current is not None and self._broadcasts_expected:
                    out.append(ResetHeard(event, expected=True))
                    continue
                if current is not None:
                    # a broadcast while connected means the robot rebooted: this command is lost
                    self._current = None
                    self.start_discarding()
                    out.append(Failed(self._tag, reset_error(current.command, "it broadcast its name")))
                out.append(ResetHeard(event))
            elif isinstance(event, ReplyFailed):
                if self._held is not None:
                    out += self.fail_held("the next reply started with stray bytes")
                current, self._current = self._current, None
                if current is not None:
                    self.start_discarding()
                    out.append(Failed(self._tag, ProtocolError(f"{current.command.name}: {event.error}")))
        if self._held is not None and self._parser.state in (_BODY, _TRAILER):
            current = self._current
            if current is not None and current.expectation.echoes:
                out += self.release_held()  # the next command's echo arrived intact: nothing followed
        return out

    def _reply(self, reply: Reply, out: list[LinkEvent], release: bool = False) -> None:
        current = self._current
        if current is None:
            return
        self._current = None
        command = current.command
        try:
            if reply.trailer:
                check_trailer(command, reply)
            try:
                value = command.reply.decode(reply.data)
            except ProtocolError as exc:
                raise ProtocolError(f"{command.name}: {exc}") from exc
        except ProtocolError as error:
            reset, heard = reset_in_reply(command, reply)
            if heard is not None:
                out.append(ResetHeard(heard))
            self.start_discarding()
            out.append(Failed(self._tag, reset or error))
            return
        if command.teaches_modes:
            self._learn(command, current.args, value)
        if release or not command.reply.shape.max_size:
            out.append(completed(self._tag, value, command.updates_sensors))
        else:
            self._held = _HeldReply(self._tag, command, value)
            out.append(Held(self._tag))

    def _learn(self, command: Command[Any], args: tuple[Any, ...], value: Any) -> None:
        """Modes the reply just proved (before the next command is begun)."""
        if command.sets_echo_mode:
            self._echo_mode = bool(args[0])
            self._expectations.clear()
        elif command.sets_forwardness:
            self._fluke_forward = bool(args[0])
            self._expectations.clear()
        elif command is GET_SERIAL_MEM and tuple(args) == ORIENTATION_ADDRESS and isinstance(value, int):
            self._fluke_forward = fluke_forward_from_mark(value)
            self._expectations.clear()
        elif command is GET_INFO:
            # GET_INFO: a Fluke in front adds its own "fluke:x.y.z" key to the line (protocol.md §2.3),
            # and its version says which dialect it speaks (docs/fluke2.md)
            version = RobotInfo.parse(str(value)).fluke_version
            self._via_fluke = version is not None
            self._dialect = dialect = dialect_for(version)[0]
            self.overrides = dialect.overrides
            self._expectations.clear()
