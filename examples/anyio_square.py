"""Drive a square under anyio.run (asyncio backend), with an anyio deadline around every side.

    python examples/anyio_square.py                       # an emulated robot
    python examples/anyio_square.py --port /dev/rfcomm0   # a real one (COM5 on Windows)

scribbler_aio runs on asyncio; anyio code on its asyncio backend can use it directly, and anyio's
fail_after only ends the caller's wait: the robot still gets its stop, and the wire stays in sync.
"""

from __future__ import annotations

import sys
from collections.abc import Awaitable, Callable

import anyio

import scribbler_aio
from scribbler_aio.script import robot_port, run_script, script_parser


async def square(port: str | None, side_seconds: float) -> None:
    async with robot_port(port) as where, scribbler_aio.connect(where) as robot:
        print(f"{robot.name} ({robot.model}) drives a square")
        for side in range(4):
            with anyio.fail_after(5 + 2 * side_seconds):
                await robot.forward(0.6, seconds=side_seconds)
                await robot.turn_right(0.6, seconds=0.2)
            print(f"  side {side + 1} done, light {await robot.get_light()}")
        await robot.beep(0.1, 660)


def under_anyio(main: Callable[[], Awaitable[int | None]]) -> int | None:
    return anyio.run(main, backend="asyncio")


if __name__ == "__main__":
    parser = script_parser(__doc__)
    parser.add_argument("--side", type=float, default=0.3, help="seconds of driving per side (default 0.3)")
    args = parser.parse_args()
    if not 0 < args.side <= 10:
        parser.error(f"--side must be more than 0 and at most 10 seconds, got {args.side}")
    sys.exit(run_script(lambda: square(args.port, args.side), debug=args.debug, runner=under_anyio))
