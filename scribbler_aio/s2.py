"""The Scribbler 2's own features, as a mixin of :class:`~scribbler_aio.robot.Robot`: wheel encoders,
odometry, moves and turns that wait for the robot, microphone, IR distance and volume (IPRE firmware
1.1.5, reference/protocol.md §3.1 rows 160-175, §5, §6).

The mixin's contract is public (docs/design.md): it needs ``port``, ``model``, ``options``, ``link`` and
``execute()`` from its host, and the host calls nothing of it. Every method raises
:class:`~scribbler_aio.errors.Scribbler2RequiredError` before writing anything when the robot is a
Scribbler 1, and ``TypeError`` / ``ValueError`` for bad arguments, also before anything is written.

Units. Distances and positions are **mm** (sent with the firmware's MM flag; it keeps S2 units of about
0.5 mm, so positions read back in whole mm). Angles are **degrees**, counterclockwise positive; the robot
boots at (0, 0) facing the x axis (heading 0), and ``get_angle()`` reads 0-359. A radius is mm, positive
for a counterclockwise (left) arc, negative for a clockwise one.

Motion waits. SET_MOVE, SET_TURN and SET_ARC are answered at once and the robot moves on (protocol.md
§9 quirk 20), so ``move_to``, ``move_by``, ``turn_to``, ``turn_by``, ``arc_to``, ``arc_by`` and
``end_path`` then poll GET_MOTOR_STATS every ``RobotOptions.motion_poll`` seconds (0.1 s: a 23-byte
exchange, about 6 % of a 38400-baud link) until the robot reports that no motor turns and no motion is
pending. A motion that has not finished after ``motion_slack + travel / 12.5 mm/s`` (``motion_slack``
5 s by default) fails with ``CommandTimeoutError``. ``travel`` is how far the wheels must go for the
request: a turn of ``a`` degrees moves each wheel ``|a| / 360 * 477.5`` mm (the shorter way, at most
180 degrees); a move by (dx, dy) adds up to a half turn to ``hypot(dx, dy)``; an arc adds up to two half
turns, the straight part and half a circle of ``|radius|`` + 76.5 mm (the outer wheel); ``*_to`` reads the
position first to know the distance. 12.5 mm/s is half the slowest speed the robot drives a stroke at
(speed level 2). Cancelling the call, a timeout and any other failure stop the robot: SET_MOTORS_OFF is
queued at once, ahead of everything, and awaited shielded; the error (or ``CancelledError``) is then
re-raised as it was.

Inside ``begin_path()`` ... ``end_path()`` the moves return as soon as the robot has taken them, so that it
can blend them into one path; ``end_path()`` waits for the whole path. The firmware holds one motion
behind the running one and answers a new one only once it has a free slot, so a path segment whose
predecessor takes longer than ``reply_timeout`` to start fails with ``CommandTimeoutError``: keep path
segments short.
"""

from __future__ import annotations

import asyncio
import logging
import math
from typing import TYPE_CHECKING, Any, Literal, TypeVar

from .arguments import choice, flag, integer, number
from .errors import CommandTimeoutError, Scribbler2RequiredError, ScribblerError
from .link import Priority
from .protocol import commands as cmds
from .protocol.codecs import ArgValue
from .protocol.commands import Command
from .protocol.models import MotorStats
from .protocol.s2_facts import (
    BY,
    DEFAULT_SPEED,
    DEG,
    FULL_TURN_MM,
    MIN_SPEED,
    MM,
    PATH_BEGIN,
    PATH_END,
    SPEED_STEP_MM_S,
    TO,
    UNITS_PER_MM,
    WHEEL_SPACE,
)

if TYPE_CHECKING:
    from .link import Link
    from .options import RobotOptions
    from .protocol.models import Model

__all__ = ["MotorStats", "Scribbler2Mixin", "Side", "motion_travel_bound"]

_log = logging.getLogger(__name__)
T = TypeVar("T")

Side = Literal["left", "right"]
_SIDES: dict[str, int] = {"left": 0, "right": 1}

SLOWEST_MM_S = SPEED_STEP_MM_S * MIN_SPEED / 2  # 12.5 mm/s: half the slowest stroke speed
_HALF_TURN_MM = FULL_TURN_MM / 2  # each wheel's travel in a 180-degree turn in place
_HALF_TRACK_MM = WHEEL_SPACE / UNITS_PER_MM  # from the robot's centre to a wheel
# s2.spin takes coordinates in -32000..32000 S2 units: 16000 mm either way
MM_MAX = 16000
_ANGLE_MAX = 2**15 - 1  # SET_TURN's int16
_HEADING_MAX = 2**31 - 1  # SET_ANGLE's int32
_VOLUME_MAX = 100


def motion_travel_bound(options: RobotOptions, travel_mm: float) -> float:
    """Seconds a motion whose wheels travel ``travel_mm`` may take before it counts as stuck."""
    return options.motion_slack + travel_mm / SLOWEST_MM_S


def _mm(value: object, name: str) -> int:
    return round(number(value, f"{name} (mm)", minimum=-MM_MAX, maximum=MM_MAX))


def _degrees(value: object, name: str, top: int) -> int:
    return round(number(value, f"{name} (degrees)", minimum=-top, maximum=top))


def _turn_travel(degrees: int) -> float:
    """Each wheel's travel for a turn by ``degrees``, the shorter way as the firmware turns."""
    shorter = degrees % 360
    if shorter > 180:
        shorter -= 360
    return abs(shorter) / 360 * FULL_TURN_MM


def _arc_travel(dx: float, dy: float, radius: int) -> float:
    return 2 * _HALF_TURN_MM + math.hypot(dx, dy) + math.pi * (abs(radius) + _HALF_TRACK_MM)


class Scribbler2Mixin:
    """Scribbler 2 methods of :class:`~scribbler_aio.robot.Robot`; they use the robot's link."""

    # the travel asked for since begin_path() (the bound of end_path()), None outside a path
    _s2_path_travel: float | None = None

    if TYPE_CHECKING:
        port: str
        options: RobotOptions

        @property
        def model(self) -> Model: ...

        @property
        def link(self) -> Link | None: ...

        async def execute(self, command: Command[T], *args: ArgValue) -> T: ...

    # -- plumbing -----------------------------------------------------------------------------------

    def _require_s2(self) -> None:
        if self.model != "Scribbler2":
            raise Scribbler2RequiredError(
                f"{self.port}: this needs a Scribbler 2, and the robot is a {self.model}; nothing was sent"
            )

    async def _s2(self, command: Command[T], *args: ArgValue) -> T:
        self._require_s2()
        return await self.execute(command, *args)

    async def _motion(self, command: Command[Any], *args: ArgValue, travel: float, what: str) -> None:
        """Send a motion, then wait until the robot reports it over (not inside a path); stop the robot
        if anything goes wrong on the way, cancellation included."""
        self._require_s2()
        try:
            await self.execute(command, *args)
            if self._s2_path_travel is not None:
                self._s2_path_travel += travel  # end_path() waits for the blended path
                return
            await self._until_still(travel, what)
        except BaseException:
            await self._stop_motion()
            raise

    async def _until_still(self, travel: float, what: str) -> None:
        bound = motion_travel_bound(self.options, travel)
        loop = asyncio.get_running_loop()
        deadline = loop.time() + bound
        while not (await self.execute(cmds.GET_MOTOR_STATS)).finished:
            if loop.time() >= deadline:
                raise CommandTimeoutError(
                    f"{self.port}: {what} was not finished after {bound:.1f} s (the robot still reports "
                    "moving); it was told to stop"
                )
            await asyncio.sleep(self.options.motion_poll)

    async def _stop_motion(self) -> None:
        # queued synchronously, ahead of everything, so it goes out even if this task is cancelled again
        self._s2_path_travel = None  # SET_MOTORS_OFF ends the robot's path too (s2.spin stop_now)
        link = self.link
        if link is None:
            return
        try:
            stopping = link.submit(cmds.SET_MOTORS_OFF, priority=Priority.URGENT)
            await asyncio.shield(stopping)
        except ScribblerError as exc:
            _log.warning("[%s] could not stop after a Scribbler 2 motion: %s", self.port, exc)

    # -- encoders and odometry ----------------------------------------------------------------------

    async def get_encoders(self, reset: bool = False) -> tuple[int, int]:
        """The wheel encoders' counts ``(left, right)`` since boot or the last reset: 2 counts per S2 unit
        of about 0.5 mm (so about 4 per mm), negative for a wheel turning backwards. ``reset=True`` clears
        them after this reading; a plain read keeps them."""
        keep = 0 if flag(reset, "reset") else 1
        return await self._s2(cmds.GET_ENCODERS, keep)

    async def get_position(self) -> tuple[int, int]:
        """The robot's position ``(x, y)`` in mm, as its firmware keeps it (whole mm, truncated)."""
        return await self._s2(cmds.GET_POSN)

    async def set_position(self, x: float, y: float) -> None:
        """Tell the robot it is at ``(x, y)`` mm (each -16000..16000, rounded to whole mm)."""
        await self._s2(cmds.SET_POSN, _mm(x, "x"), _mm(y, "y"))

    async def get_angle(self) -> int:
        """The robot's heading in degrees, 0-359, counterclockwise from the x axis."""
        return await self._s2(cmds.GET_ANGLE)

    async def set_angle(self, angle: float) -> None:
        """Tell the robot its heading is ``angle`` degrees (rounded; the robot keeps it modulo 360)."""
        await self._s2(cmds.SET_ANGLE, _degrees(angle, "angle", _HEADING_MAX))

    # -- moves, turns and arcs that wait for the robot ----------------------------------------------

    async def move_to(self, x: float, y: float) -> None:
        """Turn towards the point ``(x, y)`` mm (each -16000..16000), drive there, and return when the
        robot has stopped (see the module's "Motion waits" for the bound)."""
        tx, ty = _mm(x, "x"), _mm(y, "y")
        self._require_s2()
        travel = 0.0
        if self._s2_path_travel is None:  # the bound needs the distance; in a path nothing waits
            here_x, here_y = await self.get_position()
            travel = _HALF_TURN_MM + math.hypot(tx - here_x, ty - here_y)
        await self._motion(cmds.SET_MOVE, TO | MM, tx, ty, travel=travel, what=f"move_to({tx}, {ty})")

    async def move_by(self, dx: float, dy: float) -> None:
        """Turn towards the point ``(dx, dy)`` mm away (x along heading 0, y at 90 degrees; each
        -16000..16000), drive there, and return when the robot has stopped. ``move_by(100, 0)`` from the
        boot position drives 100 mm straight ahead."""
        bx, by = _mm(dx, "dx"), _mm(dy, "dy")
        travel = _HALF_TURN_MM + math.hypot(bx, by)
        await self._motion(cmds.SET_MOVE, BY | MM, bx, by, travel=travel, what=f"move_by({bx}, {by})")

    async def turn_to(self, angle: float) -> None:
        """Turn in place to the heading ``angle`` degrees (counterclockwise from the x axis), the shorter
        way, and return when the robot has stopped."""
        degrees = _degrees(angle, "angle", _ANGLE_MAX)
        await self._motion(
            cmds.SET_TURN, TO | DEG, degrees, travel=_HALF_TURN_MM, what=f"turn_to({degrees})"
        )

    async def turn_by(self, angle: float) -> None:
        """Turn in place by ``angle`` degrees (positive = counterclockwise, to the left) and return when
        the robot has stopped. The robot takes the shorter way: ``turn_by(270)`` turns 90 degrees right."""
        degrees = _degrees(angle, "angle", _ANGLE_MAX)
        travel = _turn_travel(degrees)
        await self._motion(cmds.SET_TURN, BY | DEG, degrees, travel=travel, what=f"turn_by({degrees})")

    async def arc_to(self, x: float, y: float, radius: float) -> None:
        """Drive to the point ``(x, y)`` mm on an arc of ``radius`` mm (positive = counterclockwise; each
        -16000..16000) and return when the robot has stopped. A point further than two radii away is
        approached in a straight line first, as the firmware does."""
        tx, ty, r = _mm(x, "x"), _mm(y, "y"), _mm(radius, "radius")
        self._require_s2()
        travel = 0.0
        if self._s2_path_travel is None:
            here_x, here_y = await self.get_position()
            travel = _arc_travel(tx - here_x, ty - here_y, r)
        await self._motion(cmds.SET_ARC, TO | MM, tx, ty, r, travel=travel, what=f"arc_to({tx}, {ty}, {r})")

    async def arc_by(self, dx: float, dy: float, radius: float) -> None:
        """Drive to the point ``(dx, dy)`` mm away on an arc of ``radius`` mm (positive =
        counterclockwise; each -16000..16000) and return when the robot has stopped."""
        bx, by, r = _mm(dx, "dx"), _mm(dy, "dy"), _mm(radius, "radius")
        travel = _arc_travel(bx, by, r)
        await self._motion(cmds.SET_ARC, BY | MM, bx, by, r, travel=travel, what=f"arc_by({bx}, {by}, {r})")

    async def begin_path(self) -> None:
        """Start a path: until :meth:`end_path`, moves, turns and arcs return as soon as the robot has
        taken them, and it blends them into one motion (at speed level 7, the firmware's default).
        ``stop()`` and a reboot end the robot's path as well; call :meth:`end_path` then all the same."""
        await self._s2(cmds.SET_PATH, PATH_BEGIN, DEFAULT_SPEED)  # begin = 1, as the firmware reads it
        self._s2_path_travel = 0.0

    async def end_path(self) -> None:
        """End the path: the robot drives its last segment; returns when all of the path is driven."""
        travel = self._s2_path_travel or 0.0
        self._s2_path_travel = None
        await self._motion(cmds.SET_PATH, PATH_END, 0, travel=travel, what="end_path()")

    # -- sensors and sound --------------------------------------------------------------------------

    async def get_motor_stats(self) -> MotorStats:
        """Both wheels' velocities, the idler wheel's timer and speed, the moving bits and whether a new
        motion would be taken at once (see :class:`~scribbler_aio.protocol.models.MotorStats`)."""
        return await self._s2(cmds.GET_MOTOR_STATS)

    async def get_mic_envelope(self) -> int:
        """The microphone's envelope: how loud it is around the robot (the motors' own noise included)."""
        return await self._s2(cmds.GET_MIC_ENV)

    async def get_distance(self, side: Side) -> int:
        """How near an obstacle the IR sensor of ``side`` ("left" or "right") sees: 0 (touching) .. 99
        (nothing seen). The robot finds it by a binary search over its IR threshold (a few ms)."""
        return await self._s2(cmds.GET_DISTANCE, choice(_SIDES, side, "side"))

    async def get_ir_ex(self, side: Side, threshold: int = 0) -> int:
        """The IR obstacle sensor of ``side`` at a sensitivity ``threshold`` 1-100 (higher sees only
        nearer obstacles; 0: the robot's calibrated default): 1 = no obstacle, 0 = obstacle."""
        where = choice(_SIDES, side, "side")
        level = integer(threshold, "threshold", minimum=0, maximum=100)
        return await self._s2(cmds.GET_IR_EX, where, 0, level)

    async def get_line_ex(self, side: Side, threshold: int = 0) -> int:
        """The line sensor of ``side`` against an analog ``threshold`` 1-255 (0: the robot's calibrated
        default): 1 = dark (below the threshold), 0 = light."""
        where = choice(_SIDES, side, "side")
        level = integer(threshold, "threshold", minimum=0, maximum=255)
        return await self._s2(cmds.GET_LINE_EX, where, 0, level)

    async def set_s2_volume(self, volume: int) -> None:
        """The speaker's volume, 0-100 % (a Scribbler 2 boots at 25 %). ``set_volume(on)`` still turns
        the speaker on or off on either robot."""
        await self._s2(cmds.SET_VOLUME, integer(volume, "volume", minimum=0, maximum=_VOLUME_MAX))
