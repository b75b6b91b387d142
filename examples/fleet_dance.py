"""Several robots dancing in a pattern from one event loop.

    python examples/fleet_dance.py                    # five emulated robots on ptys
    python examples/fleet_dance.py /dev/rfcomm0 /dev/rfcomm1 COM5

Every robot has its own port, queue and errors: a robot that fails to connect, or drops out, is reported
and the others dance on.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import sys
from collections.abc import AsyncIterator, Sequence

from scribbler_aio import Fleet, Robot, RobotResult
from scribbler_aio.emulator import Emulator, EmulatorConfig

CHORD = [262, 330, 392, 523, 659]  # C E G C E: one note per robot, round-robin


@contextlib.asynccontextmanager
async def emulated(count: int) -> AsyncIterator[list[str]]:
    """``count`` emulated robots, Scribbler 1 and 2 alternating, each on its own pty."""
    async with contextlib.AsyncExitStack() as stack:
        ports = []
        for i in range(count):
            config = EmulatorConfig(robot="scribbler2" if i % 2 else "scribbler", name=f"Dancer{i + 1}")
            ports.append(await stack.enter_async_context(Emulator(config).serve_pty()))
        yield ports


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


async def main(argv: Sequence[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("ports", nargs="*", help="robot ports (default: five emulated robots)")
    parser.add_argument("--robots", type=int, default=5, help="how many emulated robots (default 5)")
    args = parser.parse_args(argv)

    async with contextlib.AsyncExitStack() as stack:
        ports = args.ports or await stack.enter_async_context(emulated(args.robots))
        if not args.ports:
            print(f"No ports given: dancing with {len(ports)} emulated robots")
        async with Fleet.connect(ports) as fleet:
            for port, error in fleet.failures.items():
                print(f"{port}: not dancing: {error}")
            print(f"{len(fleet)} robots connected: {', '.join(robot.name for robot in fleet)}")
            if not fleet:
                return 1
            await dance(fleet)
            total = sum(robot.stats.completed for robot in fleet)
            print(f"{total} commands completed, {sum(r.stats.timeouts for r in fleet)} timeouts")
    return 0


if __name__ == "__main__":
    sys.exit(asyncio.run(main(sys.argv[1:])))
