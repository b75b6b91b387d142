"""Several robots dancing in a pattern from one event loop.

    python examples/fleet_dance.py                    # five emulated robots
    python examples/fleet_dance.py --port /dev/rfcomm0 --port /dev/rfcomm1 --port COM5

Every robot has its own port, queue and errors: a robot that fails to connect, or drops out, is reported
and the others dance on.
"""

from __future__ import annotations

import asyncio
import sys
from collections.abc import Sequence
from typing import Any

from scribbler_aio import Fleet, Robot, RobotResult, ScribblerError
from scribbler_aio.script import robot_ports, run_script, script_parser

CHORD = [262, 330, 392, 523, 659]  # C E G C E: one note per robot, round-robin


def emulated(count: int) -> list[dict[str, Any]]:
    """``count`` emulated robots, Scribbler 1 and 2 alternating."""
    return [{"robot": "scribbler2" if i % 2 else "scribbler", "name": f"Dancer{i + 1}"} for i in range(count)]


def report(step: str, results: dict[str, RobotResult[None]]) -> None:
    failed = {port: r.error for port, r in results.items() if not r.ok}
    line = f"{step:<12} {len(results) - len(failed)}/{len(results)} ok"
    if failed:
        line += "  (" + "; ".join(f"{port}: {error}" for port, error in failed.items()) + ")"
    print(line)


async def dance(fleet: Fleet) -> None:
    order = {robot.port: index for index, robot in enumerate(fleet)}

    async def roll_call(robot: Robot) -> None:
        index = order[robot.port]
        await asyncio.sleep(0.1 * index)  # one after the other: a rising arpeggio
        await robot.beep(0.15, CHORD[index % len(CHORD)])

    async def wave(robot: Robot) -> None:
        index = order[robot.port]
        for step in range(len(fleet) + 3):  # a light runs along the line of robots
            on = step - index in (0, 1, 2)
            await robot.set_leds(on, on, on)
            await asyncio.sleep(0.05)
        await robot.set_leds(False, False, False)

    async def spin(robot: Robot) -> None:
        # neighbours turn opposite ways, at the same moment
        if order[robot.port] % 2:
            await robot.turn_left(0.6, seconds=0.4)
        else:
            await robot.turn_right(0.6, seconds=0.4)

    async def shuffle(robot: Robot) -> None:
        for _ in range(2):
            await robot.forward(0.5, seconds=0.2)
            await robot.backward(0.5, seconds=0.2)

    async def bow(robot: Robot) -> None:
        await robot.beep(0.3, CHORD[order[robot.port] % len(CHORD)])  # the whole chord together
        await robot.stop()

    for step, move in [("roll call", roll_call), ("wave", wave), ("spin", spin), ("shuffle", shuffle)]:
        report(step, await fleet.each(move))
    report("bow", await fleet.each(bow))


async def main(ports: Sequence[str], robots: int) -> None:
    async with robot_ports(ports, emulated(robots)) as where, Fleet.connect(where) as fleet:
        for port, error in fleet.failures.items():
            print(f"{port}: not dancing: {error}")
        if not fleet:
            raise ScribblerError(f"no robot connected on {', '.join(where)}")
        print(f"{len(fleet)} robots connected: {', '.join(robot.name for robot in fleet)}")
        await dance(fleet)
        total = sum(robot.stats.completed for robot in fleet)
        print(f"{total} commands completed, {sum(r.stats.timeouts for r in fleet)} timeouts")


if __name__ == "__main__":
    parser = script_parser(__doc__, several=True)
    parser.add_argument("--robots", type=int, default=5, help="how many emulated robots (default 5)")
    args = parser.parse_args()
    if not 1 <= args.robots <= 20:
        parser.error(f"--robots must be 1 to 20, got {args.robots}")
    sys.exit(run_script(lambda: main(args.port, args.robots), debug=args.debug))
