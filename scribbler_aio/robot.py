"""The high-level async API: one :class:`Robot` per connected Scribbler.

Speeds are -1.0..1.0 and map to the wire exactly as Myro does (protocol.md §5): ``left = clamp(t - r)``,
``right = clamp(t + r)``, byte ``int((x + 1) * 100)``, packet ``[109, right, left]``.
"""

from __future__ import annotations

import asyncio
import dataclasses
import logging
from collections.abc import AsyncIterator, Callable
from types import TracebackType
from typing import Any, Literal, TypeVar, overload

from .errors import CommandTimeoutError, ConnectionLostError, ProtocolError, ScribblerError
from .events import (
    BroadcastHeard,
    ConnectionLost,
    EventHub,
    Reconnected,
    Reconnecting,
    Reinitialized,
    RobotEvent,
)
from .fluke import FlukeMixin
from .link import Link, LinkStats, Priority
from .opening import Opening
from .options import RobotOptions
from .protocol import commands as cmds
from .protocol.codecs import ArgValue
from .protocol.commands import Command
from .protocol.models import BinarySensors, Model, RobotInfo, SensorReading
from .protocol.parser import Broadcast
from .registry import claim, release
from .transport import open_serial

__all__ = ["Robot", "connect"]

_log = logging.getLogger(__name__)
T = TypeVar("T")

Side = Literal["left", "right"]
Position = Literal["left", "center", "right"]
LedPosition = Literal["left", "center", "right", "all"]

_LEDS: dict[str, tuple[Command[Any], Command[Any]]] = {
    "left": (cmds.SET_LED_LEFT_ON, cmds.SET_LED_LEFT_OFF),
    "center": (cmds.SET_LED_CENTER_ON, cmds.SET_LED_CENTER_OFF),
    "right": (cmds.SET_LED_RIGHT_ON, cmds.SET_LED_RIGHT_OFF),
    "all": (cmds.SET_LED_ALL_ON, cmds.SET_LED_ALL_OFF),
}
_LIGHT: dict[str, Command[int]] = {
    "left": cmds.GET_LIGHT_LEFT,
    "center": cmds.GET_LIGHT_CENTER,
    "right": cmds.GET_LIGHT_RIGHT,
}
_IR: dict[str, Command[int]] = {"left": cmds.GET_IR_LEFT, "right": cmds.GET_IR_RIGHT}
_LINE: dict[str, Command[int]] = {"left": cmds.GET_LINE_LEFT, "right": cmds.GET_LINE_RIGHT}


def _choice(table: dict[str, T], key: str, what: str) -> T:
    try:
        return table[key]
    except (KeyError, TypeError):
        raise ValueError(f"{what} must be one of {', '.join(map(repr, table))}; got {key!r}") from None


def _speed(value: float, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not -1.0 <= value <= 1.0:
        raise ValueError(f"{name} must be a number in -1.0..1.0, got {value!r}")
    return float(value)


def _wheel_byte(speed: float) -> int:
    return int((max(-1.0, min(1.0, speed)) + 1.0) * 100)


def _seconds(value: float | None) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0:
        raise ValueError(f"seconds must be a number >= 0 or None, got {value!r}")
    return float(value)


def _text16(value: str, what: str) -> tuple[bytes, bytes]:
    if not isinstance(value, str):
        raise ValueError(f"{what} must be a str, got {value!r}")
    if len(value) > 16 or not all(0x20 <= ord(c) <= 0x7E for c in value):
        raise ValueError(f"{what} must be at most 16 printable ASCII characters, got {value!r}")
    raw = value.encode("ascii").ljust(16, b"\x00")  # NUL padded on the wire, as Myro's _write
    return raw[:8], raw[8:]


def _read_text16(raw: bytes) -> str:
    # trailing NULs and spaces are padding: the factory name "Scribby" is stored space padded
    return raw.rstrip(b"\x00 ").decode("ascii", errors="replace")


class Robot(FlukeMixin):
    """A connected Scribbler. Get one with :func:`connect`; every method is a coroutine.

    Any number of tasks may call methods concurrently: commands are serialised on the wire in order of
    arrival (``stop()`` jumps the queue). A caller that is cancelled or times out never leaves the byte
    stream out of sync.
    """

    def __init__(self, port: str, options: RobotOptions | None = None) -> None:
        self.port = port
        self.options = options or RobotOptions()
        self._link: Link | None = None
        self._events = EventHub(self.options.events_buffer)
        self._info: RobotInfo | None = None
        self._name = ""
        self._last_sensors: SensorReading | None = None
        self._closed = False
        self._reinit_task: asyncio.Task[None] | None = None
        self._reconnect_task: asyncio.Task[None] | None = None
        self._claimed = False
        self._retired_stats = LinkStats()  # counters of links replaced by reconnects
        self._ready = False  # the current link is set up (False while connecting, lost, reconnecting)
        self._initializing = False

    # -- lifecycle ----------------------------------------------------------------------------------

    async def open(self) -> None:
        """Open the port and initialise the robot; bounded by ``options.connect_timeout``."""
        if self._link is not None:
            raise ScribblerError(f"{self.port}: already open")
        claim(self.port)
        self._claimed = True
        try:
            await self._connect_link()
        except BaseException:
            self._release_port()
            raise

    async def _connect_link(self) -> None:
        """Open a new link and set the robot up; on any failure the new link is closed again."""
        opts = self.options
        try:
            async with asyncio.timeout(opts.connect_timeout):
                _, link = await open_serial(
                    self.port,
                    self._new_link,
                    baudrate=opts.baudrate,
                    backend=opts.backend,
                    open_timeout=opts.open_timeout,
                    dtr=opts.dtr,
                )
                self._link = link
                self._ready = False
                await link.wait_connected()
                await link.drain()
                await self._initialize()
                self._ready = True
        except ScribblerError as exc:
            await self._drop_link()
            if isinstance(exc, ConnectionLostError | ProtocolError | CommandTimeoutError):
                detail = str(exc).removeprefix(f"{self.port}: ")
                raise type(exc)(f"{self.port}: no working Scribbler here: {detail}") from exc
            raise
        except TimeoutError:
            await self._drop_link()
            raise CommandTimeoutError(
                f"{self.port}: no Scribbler answered within {opts.connect_timeout:g} s"
            ) from None
        except BaseException:
            await self._drop_link()
            raise

    async def _drop_link(self) -> None:
        link, self._link = self._link, None
        if link is not None:
            await link.close()

    def _release_port(self) -> None:
        if self._claimed:
            self._claimed = False
            release(self.port)

    def _new_link(self) -> Link:
        link: Link | None = None

        def lost(error: ConnectionLostError) -> None:
            if link is not None and link is self._link:  # not a link already replaced by a reconnect
                self._lost(error)

        link = Link(
            self.port,
            self.options,
            on_broadcast=self._broadcast_heard,
            on_sensors=self._sensors_seen,
            on_lost=lost,
        )
        return link

    async def _initialize(self) -> None:
        self._initializing = True
        try:
            await self._set_up()
        finally:
            self._initializing = False

    async def _set_up(self) -> None:
        """Myro's connect sequence, made robust (protocol.md §4.1, §9 quirks 5 and 6): pin echo mode off
        first (its own reply already has no trailer, so a robot left in echo mode is fine), then read
        info and name, then stop the motors."""
        link = self._require_link()
        link.echo_mode = False
        link.quiet_expected = True  # a robot that was broadcasting may finish a broadcast first (§9.6)
        try:
            await link.request(cmds.SET_ECHO_MODE, 0, priority=Priority.URGENT)
        finally:
            link.quiet_expected = False
        info = RobotInfo.parse(await self._retry_once(cmds.GET_INFO))
        self._info = info
        link.via_fluke = info.fluke_version is not None
        await self._initialize_fluke()  # Myro's Fluke set-up (protocol.md Appendix A); none without one
        self._name = await self.get_name()
        await link.request(cmds.SET_MOTORS_OFF, priority=Priority.URGENT)

    async def _retry_once(self, command: Command[T], *args: ArgValue) -> T:
        # only pure reads, only during initialisation
        assert command.idempotent
        link = self._require_link()
        try:
            return await link.request(command, *args, priority=Priority.URGENT)
        except (CommandTimeoutError, ProtocolError) as exc:
            _log.info("[%s] %s failed during set-up (%s); trying once more", self.port, command.name, exc)
            return await link.request(command, *args, priority=Priority.URGENT)

    async def close(self) -> None:
        """Close the port. Idempotent; afterwards every method raises ScribblerError."""
        self._closed = True
        for task in (self._reinit_task, self._reconnect_task):
            if task is not None and not task.done():
                task.cancel()
                await asyncio.gather(task, return_exceptions=True)
        self._reinit_task = self._reconnect_task = None
        link = self._link
        if link is not None:
            await link.close()
        self._release_port()
        self._events.close()

    # -- reconnect ----------------------------------------------------------------------------------

    @property
    def is_reconnecting(self) -> bool:
        return self._reconnect_task is not None and not self._reconnect_task.done()

    async def _reconnect(self, error: ConnectionLostError) -> None:
        """Reopen the port with exponential backoff and set the robot up again (opt-in). Commands sent
        meanwhile fail at once with ConnectionLostError; nothing queued before the loss is replayed."""
        opts = self.options
        delay = opts.reconnect_initial
        attempt = 0
        while opts.reconnect_attempts is None or attempt < opts.reconnect_attempts:
            attempt += 1
            self._events.publish(Reconnecting(self.port, attempt, delay))
            await asyncio.sleep(delay)
            old = self._link
            try:
                await self._connect_link()
            except ScribblerError as exc:
                self._link = old  # keep the dead link: calls keep failing fast with ConnectionLostError
                _log.info("[%s] reconnect attempt %d failed: %s", self.port, attempt, exc)
                delay = min(delay * opts.reconnect_factor, opts.reconnect_max)
                continue
            if old is not None:
                self._retired_stats = self._retired_stats.plus(old.stats)
            self._events.publish(Reconnected(self.port, attempt))
            return
        self._events.publish(ConnectionLost(self.port, error, final=True))

    async def __aenter__(self) -> Robot:
        if self._link is None:
            await self.open()
        return self

    async def __aexit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        await self.close()

    # -- state --------------------------------------------------------------------------------------

    @property
    def info(self) -> RobotInfo:
        if self._info is None:
            raise ScribblerError(f"{self.port}: not connected")
        return self._info

    @property
    def name(self) -> str:
        """The robot's name as read at connect (or set since)."""
        return self._name

    @property
    def has_fluke(self) -> bool:
        return self.info.fluke_version is not None

    @property
    def model(self) -> Model:
        return self.info.model

    @property
    def last_sensors(self) -> SensorReading | None:
        """The sensor block of the latest SET reply (every SET answers with GET_ALL), or GET_ALL."""
        return self._last_sensors

    @property
    def stats(self) -> LinkStats:
        """Wire counters since connect (exchanges, bytes, timeouts, resyncs), summed over reconnects."""
        current = self._require_link(check_open=False).stats
        return self._retired_stats.plus(current) if self._retired_stats.exchanges else current

    @property
    def is_connected(self) -> bool:
        return not self._closed and self._ready and self._link is not None and self._link.is_connected

    def _require_link(self, *, check_open: bool = True) -> Link:
        if check_open and self._closed:
            raise ScribblerError(f"{self.port}: robot is closed")
        link = self._link
        if link is None:
            raise ConnectionLostError(f"{self.port}: not connected")
        if check_open and not (self._ready or self._initializing):
            # lost, or reconnecting: fail fast rather than queue on a link that is not set up
            raise ConnectionLostError(f"{self.port}: not connected (reconnecting: {self.is_reconnecting})")
        return link

    # -- events -------------------------------------------------------------------------------------

    def subscribe(self, callback: Callable[[RobotEvent], None]) -> Callable[[], None]:
        """Call ``callback(event)`` for every event; returns a function that unsubscribes."""
        return self._events.subscribe(callback)

    def events(self) -> AsyncIterator[RobotEvent]:
        """Iterate over events as they happen (bounded buffer; ends when the robot closes)."""
        return self._events.iterate()

    def _sensors_seen(self, reading: SensorReading) -> None:
        self._last_sensors = reading

    def _lost(self, error: ConnectionLostError) -> None:
        if self._closed or self.is_reconnecting:  # a failed attempt: the reconnect loop carries on
            return
        self._ready = False
        reconnect = self.options.reconnect
        self._events.publish(ConnectionLost(self.port, error, final=not reconnect))
        if reconnect:
            self._reconnect_task = asyncio.get_running_loop().create_task(
                self._reconnect(error), name=f"scribbler-reconnect {self.port}"
            )

    def _broadcast_heard(self, broadcast: Broadcast) -> None:
        # A broadcast while connected means the robot rebooted (protocol.md §4.3): set it up again.
        self._events.publish(BroadcastHeard(self.port, broadcast.name))
        if self._reinit_task is None or self._reinit_task.done():
            self._reinit_task = asyncio.get_running_loop().create_task(
                self._reinitialize("robot broadcast its name: it rebooted")
            )

    async def _reinitialize(self, reason: str) -> None:
        try:
            await self._initialize()
        except ScribblerError as exc:
            _log.warning("[%s] re-initialisation failed: %s", self.port, exc)
            return
        self._events.publish(Reinitialized(self.port, reason))

    # -- the low-level call -------------------------------------------------------------------------

    async def execute(self, command: Command[T], *args: ArgValue) -> T:
        """Send any command of the table (``scribbler_aio.protocol.commands``) and return its decoded
        reply, e.g. ``await robot.execute(commands.GET_LIGHT_LEFT)``. Arguments are wire values."""
        return await self._require_link().request(command, *args)

    # -- motion -------------------------------------------------------------------------------------

    async def motors(self, left: float, right: float, seconds: float | None = None) -> None:
        """Set each wheel's speed (-1.0 full back .. 1.0 full forward); with ``seconds``, stop after."""
        await self._drive(_speed(left, "left"), _speed(right, "right"), _seconds(seconds))

    async def move(self, translate: float, rotate: float, seconds: float | None = None) -> None:
        """Drive with a forward speed and a turn rate (positive rotate turns left), each -1.0..1.0."""
        t, r = _speed(translate, "translate"), _speed(rotate, "rotate")
        await self._drive(t - r, t + r, _seconds(seconds))

    async def forward(self, speed: float = 1.0, seconds: float | None = None) -> None:
        await self.move(_speed(speed, "speed"), 0.0, seconds)

    async def backward(self, speed: float = 1.0, seconds: float | None = None) -> None:
        await self.move(-_speed(speed, "speed"), 0.0, seconds)

    async def turn_left(self, speed: float = 1.0, seconds: float | None = None) -> None:
        await self.move(0.0, _speed(speed, "speed"), seconds)

    async def turn_right(self, speed: float = 1.0, seconds: float | None = None) -> None:
        await self.move(0.0, -_speed(speed, "speed"), seconds)

    async def stop(self) -> None:
        """Stop both motors (SET_MOTORS_OFF); overtakes every command still queued."""
        await self._require_link().request(cmds.SET_MOTORS_OFF, priority=Priority.URGENT)

    async def _drive(self, left: float, right: float, seconds: float | None) -> None:
        link = self._require_link()
        packet_args = (_wheel_byte(right), _wheel_byte(left))
        if seconds is None:
            await link.request(cmds.SET_MOTORS, *packet_args)
            return
        try:
            await link.request(cmds.SET_MOTORS, *packet_args)
            await asyncio.sleep(seconds)
        except BaseException:
            await self._stop_after_motion(raise_errors=False)
            raise
        await self._stop_after_motion(raise_errors=True)

    async def _stop_after_motion(self, *, raise_errors: bool) -> None:
        # enqueued synchronously, so it goes out even if this task is cancelled again while waiting
        link = self._link
        try:
            if link is None:
                raise ScribblerError(f"{self.port}: not connected")
            await asyncio.shield(link.submit(cmds.SET_MOTORS_OFF, priority=Priority.URGENT))
        except ScribblerError as exc:
            if raise_errors:
                raise
            _log.warning("[%s] could not stop after a timed motion: %s", self.port, exc)

    # -- sound and lights ---------------------------------------------------------------------------

    async def beep(self, duration: float, frequency: float, frequency2: float | None = None) -> None:
        """Play a tone for ``duration`` seconds (0..65.535) at ``frequency`` Hz (optionally two tones).
        Returns when the tone has ended (the robot replies then)."""
        if isinstance(duration, bool) or not isinstance(duration, int | float) or not 0 <= duration <= 65.535:
            raise ValueError(f"duration must be 0..65.535 seconds, got {duration!r}")
        ms = round(duration * 1000)
        freqs = [frequency] if frequency2 is None else [frequency, frequency2]
        for f in freqs:
            if isinstance(f, bool) or not isinstance(f, int | float) or not 0 <= f <= 65535:
                raise ValueError(f"frequency must be 0..65535 Hz, got {f!r}")
        hz = [round(f) for f in freqs]
        link = self._require_link()
        if frequency2 is None:
            await link.request(cmds.SET_SPEAKER, ms, hz[0])
        else:
            await link.request(cmds.SET_SPEAKER_2, ms, hz[0], hz[1])

    async def set_led(self, position: LedPosition, on: bool) -> None:
        on_cmd, off_cmd = _choice(_LEDS, position, "position")
        await self._require_link().request(on_cmd if on else off_cmd)

    async def set_leds(self, left: bool, center: bool, right: bool) -> None:
        await self._require_link().request(
            cmds.SET_LED_ALL, int(bool(left)), int(bool(center)), int(bool(right))
        )

    async def set_volume(self, on: bool) -> None:
        """Speaker on (SET_LOUD) or off (SET_QUIET); persisted by the robot."""
        await self._require_link().request(cmds.SET_LOUD if on else cmds.SET_QUIET)

    async def set_echo_mode(self, on: bool) -> None:
        """Turn the trailer byte after every reply on or off (persisted). The link follows either way."""
        await self._require_link().request(cmds.SET_ECHO_MODE, int(bool(on)))

    async def soft_reset(self) -> None:
        """Reboot the robot, wait for it, and set it up again; later commands work as before."""
        link = self._require_link()
        await link.request(cmds.SOFT_RESET)
        await self._initialize()
        self._events.publish(Reinitialized(self.port, "soft_reset()"))

    # -- sensors ------------------------------------------------------------------------------------

    async def get_all(self) -> SensorReading:
        reading = await self._require_link().request(cmds.GET_ALL)
        assert isinstance(reading, SensorReading)
        return reading

    async def get_all_binary(self) -> BinarySensors:
        value = await self._require_link().request(cmds.GET_ALL_BINARY)
        assert isinstance(value, BinarySensors)
        return value

    @overload
    async def get_light(self) -> tuple[int, int, int]: ...
    @overload
    async def get_light(self, position: Position) -> int: ...
    async def get_light(self, position: Position | None = None) -> int | tuple[int, int, int]:
        """Light sensors, 16 bit, larger = darker: all three, or one of "left", "center", "right"."""
        link = self._require_link()
        if position is None:
            return await link.request(cmds.GET_LIGHT_ALL)
        return await link.request(_choice(_LIGHT, position, "position"))

    @overload
    async def get_ir(self) -> tuple[int, int]: ...
    @overload
    async def get_ir(self, side: Side) -> int: ...
    async def get_ir(self, side: Side | None = None) -> int | tuple[int, int]:
        """IR obstacle sensors, 1 = no obstacle: both, or "left" / "right"."""
        link = self._require_link()
        if side is None:
            return await link.request(cmds.GET_IR_ALL)
        return await link.request(_choice(_IR, side, "side"))

    @overload
    async def get_line(self) -> tuple[int, int]: ...
    @overload
    async def get_line(self, side: Side) -> int: ...
    async def get_line(self, side: Side | None = None) -> int | tuple[int, int]:
        """Line sensors, 1 = dark: both, or "left" / "right"."""
        link = self._require_link()
        if side is None:
            return await link.request(cmds.GET_LINE_ALL)
        return await link.request(_choice(_LINE, side, "side"))

    async def get_stall(self) -> int:
        return await self._require_link().request(cmds.GET_STALL)

    async def get_state(self) -> tuple[int, int]:
        """``(in_pins, out_pins)``: the robot's input pins 0-7 and output pins 8-15."""
        return await self._require_link().request(cmds.GET_STATE)

    # -- identity and memory ------------------------------------------------------------------------

    async def get_info(self) -> RobotInfo:
        info = RobotInfo.parse(await self._require_link().request(cmds.GET_INFO))
        self._info = info
        return info

    async def get_name(self) -> str:
        link = self._require_link()
        first = await link.request(cmds.GET_NAME1)
        second = await link.request(cmds.GET_NAME2)
        self._name = _read_text16(first + second)
        return self._name

    async def set_name(self, name: str) -> None:
        """Store a name of at most 16 printable ASCII characters (persisted)."""
        first, second = _text16(name, "name")
        link = self._require_link()
        await link.request(cmds.SET_NAME1, first)
        await link.request(cmds.SET_NAME2, second)
        self._name = name.rstrip(" ")

    async def get_password(self) -> str:
        link = self._require_link()
        first = await link.request(cmds.GET_PASS1)
        second = await link.request(cmds.GET_PASS2)
        return _read_text16(first + second)

    async def set_password(self, password: str) -> None:
        first, second = _text16(password, "password")
        link = self._require_link()
        await link.request(cmds.SET_PASS1, first)
        await link.request(cmds.SET_PASS2, second)

    async def get_data(self) -> bytes:
        """The 8 bytes of user flash data (bytes 0-3 are the Scribbler 1's motor fudge factors)."""
        return await self._require_link().request(cmds.GET_DATA)

    async def set_data(self, data: bytes) -> None:
        if not isinstance(data, bytes | bytearray) or len(data) != 8:
            raise ValueError(f"data must be exactly 8 bytes, got {data!r}")
        await self._require_link().request(cmds.SET_DATA, bytes(data))

    async def set_single_data(self, index: int, value: int) -> None:
        await self._require_link().request(cmds.SET_SINGLE_DATA, index, value)

    def __repr__(self) -> str:
        state = "closed" if self._closed else ("connected" if self.is_connected else "not connected")
        return f"<Robot {self._name or '?'} on {self.port} ({state})>"


def connect(port: str, *, options: RobotOptions | None = None, **overrides: Any) -> Opening[Robot]:
    """Connect to the robot on ``port`` (a device path, ``COM5``, or ``socket://host:port``).

    ``robot = await connect(port)`` or ``async with connect(port) as robot:``. Keyword arguments override
    fields of :class:`RobotOptions`, e.g. ``connect(port, reply_timeout=1.0)``.
    """
    opts = options or RobotOptions()
    if overrides:
        try:
            opts = dataclasses.replace(opts, **overrides)
        except TypeError as exc:
            raise TypeError(f"connect(): {exc}") from None
    robot = Robot(port, opts)

    async def open_robot() -> Robot:
        await robot.open()
        return robot

    return Opening(open_robot, Robot.close)
