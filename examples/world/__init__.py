"""A small simulated floor for the examples: an emulated robot that moves as its wheels say.

When an example runs without ``--port``, its robot is the built-in emulator; on its own that robot's
sensors never change, so a line follower or an obstacle avoider would have nothing to react to. This
module puts the emulated robot on a floor: a line (a circle of tape) and walls (a box, a pillar), and a
lamp. It reads the wheel speeds the robot was given (``emulator.state.motors``), moves the robot in real
time, and sets its line, IR and light sensors from where it is. It is geometry, not physics: no
inertia, no slip; a robot that would drive into a wall stops against it and a collision is counted.

    track, start = Floor(line_radius=0.4), Pose(0.4, 0.0, math.pi / 2)
    async with robot_on_floor(args.port, track, start) as (port, world):
        ...  # connect to ``port``; ``world`` is None when a real port was given
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import math
import sys
from collections.abc import AsyncIterator
from dataclasses import dataclass, field

from scribbler_aio.emulator import Emulator, EmulatorConfig
from scribbler_aio.script import robot_port

__all__ = ["Floor", "Pose", "World", "robot_on_floor"]

TOP_SPEED = 0.3  # m/s of a wheel at full speed (wire byte 200)
WHEEL_BASE = 0.145  # m between the wheels
RADIUS = 0.09  # m: the robot's footprint is a circle this wide
LINE_SENSORS = (0.03, 0.008)  # m: ahead of the centre, and to each side of it
LINE_WIDTH = 0.025  # m: electrical tape
IR_CONE = tuple(math.radians(a) for a in (3, 18, 33))  # each IR sensor sees this fan on its own side
IR_RANGE = 0.30  # m from the robot's centre


@dataclass
class Pose:
    """Where the robot is (metres) and where it faces (radians, counterclockwise from the x axis)."""

    x: float
    y: float
    heading: float


@dataclass(frozen=True)
class Floor:
    """What is on the floor: a circle of tape of ``line_radius`` round the origin, the walls of a
    ``box`` (side, centred on the origin), round ``pillars`` ((x, y, radius)), and a lamp."""

    line_radius: float | None = None
    box: float | None = None
    pillars: tuple[tuple[float, float, float], ...] = ()
    lamp: tuple[float, float] = (-1.0, 1.0)

    def on_line(self, x: float, y: float) -> bool:
        if self.line_radius is None:
            return False
        return abs(math.hypot(x, y) - self.line_radius) < LINE_WIDTH / 2

    def clearance(self, x: float, y: float) -> float:
        """Distance from (x, y) to the nearest wall or pillar surface (negative inside one)."""
        gaps = [math.inf]
        if self.box is not None:
            half = self.box / 2
            gaps += [half - abs(x), half - abs(y)]
        gaps += [math.hypot(x - px, y - py) - r for px, py, r in self.pillars]
        return min(gaps)

    def ray(self, x: float, y: float, angle: float, reach: float) -> float:
        """How far a ray from (x, y) at ``angle`` goes before it meets a wall or pillar (at most reach)."""
        dx, dy = math.cos(angle), math.sin(angle)
        hit = reach
        if self.box is not None:
            half = self.box / 2
            for position, direction in ((x, dx), (y, dy)):
                if direction > 1e-9:
                    hit = min(hit, (half - position) / direction)
                elif direction < -1e-9:
                    hit = min(hit, (-half - position) / direction)
        for px, py, r in self.pillars:  # the ray meets the circle where |p + t d - c| = r
            fx, fy = x - px, y - py
            b = fx * dx + fy * dy
            disc = b * b - (fx * fx + fy * fy - r * r)
            if disc >= 0 and (t := -b - math.sqrt(disc)) >= 0:
                hit = min(hit, t)
        return hit


@dataclass
class World:
    """One emulated robot on a floor. :meth:`run` moves it until cancelled; the counters say what it did."""

    emulator: Emulator
    floor: Floor
    pose: Pose
    travelled: float = 0.0  # metres
    collisions: int = 0  # times it drove into a wall or pillar
    around: float = 0.0  # radians covered round the origin (the line's centre), counterclockwise
    _touching: bool = field(default=False, repr=False)

    def wheel_speeds(self) -> tuple[float, float]:
        left, right = self.emulator.state.motors
        return (left - 100) / 100 * TOP_SPEED, (right - 100) / 100 * TOP_SPEED

    def step(self, dt: float) -> None:
        """Move by ``dt`` seconds of the current wheel speeds, then set the sensors."""
        left, right = self.wheel_speeds()
        speed, turn = (left + right) / 2, (right - left) / WHEEL_BASE
        p = self.pose
        heading = p.heading + turn * dt / 2  # the arc's mean heading
        x, y = p.x + speed * math.cos(heading) * dt, p.y + speed * math.sin(heading) * dt
        if self.floor.clearance(x, y) < RADIUS and self.floor.clearance(x, y) < self.floor.clearance(
            p.x, p.y
        ):
            if not self._touching:
                self.collisions += 1
            self._touching = True
            x, y = p.x, p.y  # it pushes against the wall and does not move
        else:
            self._touching = False
        self.travelled += math.hypot(x - p.x, y - p.y)
        self.around += _angle(math.atan2(y, x) - math.atan2(p.y, p.x))
        self.pose = Pose(x, y, math.remainder(p.heading + turn * dt, math.tau))
        self.sense()

    def sense(self) -> None:
        """The emulator's sensors, as the robot would read them where it is now."""
        p, f = self.pose, self.floor
        ahead, side = LINE_SENSORS
        ax, ay = p.x + ahead * math.cos(p.heading), p.y + ahead * math.sin(p.heading)
        sx, sy = -side * math.sin(p.heading), side * math.cos(p.heading)  # to the robot's left
        line = (int(f.on_line(ax + sx, ay + sy)), int(f.on_line(ax - sx, ay - sy)))  # 1 = dark
        ir = tuple(
            int(all(f.ray(p.x, p.y, p.heading + side * a, IR_RANGE) >= IR_RANGE for a in IR_CONE))
            for side in (1, -1)
        )  # 1 = clear, 0 = something in that sensor's fan
        lamp = math.hypot(p.x - f.lamp[0], p.y - f.lamp[1])
        light = tuple(min(65535, int(400 + 2500 * (lamp + d))) for d in (0.02, 0.0, -0.02))  # larger = darker
        self.emulator.state.sensors = dataclasses.replace(
            self.emulator.state.sensors, line=line, ir=(ir[0], ir[1]), light=(light[0], light[1], light[2])
        )

    async def run(self, tick: float = 0.01) -> None:
        loop = asyncio.get_running_loop()
        last = loop.time()
        while True:
            await asyncio.sleep(tick)
            now = loop.time()
            self.step(min(now - last, 0.1))  # a stalled loop does not teleport the robot
            last = now


def _angle(delta: float) -> float:
    return math.remainder(delta, math.tau)


@contextlib.asynccontextmanager
async def robot_on_floor(
    port: str | None, floor: Floor, start: Pose, **emulator: object
) -> AsyncIterator[tuple[str, World | None]]:
    """``port`` itself (and no world), or when it is None an emulated robot on ``floor`` at ``start``,
    moving while the block runs. ``emulator`` takes EmulatorConfig keywords."""
    if port is not None:
        async with robot_port(port) as where:
            yield where, None
        return
    emulated = Emulator(EmulatorConfig(**emulator))  # type: ignore[arg-type]
    async with emulated.serve_pty() as where:
        world = World(emulated, floor, start)
        world.sense()
        print(f"No --port given: using an emulated robot on {where}, on a simulated floor", file=sys.stderr)
        mover = asyncio.create_task(world.run(), name="simulated floor")
        try:
            yield where, world
        finally:
            mover.cancel()
            await asyncio.gather(mover, return_exceptions=True)
