"""Drive a square under ``anyio.run`` (asyncio backend), with an anyio deadline around every side.

    python examples/anyio_square.py                   # an emulated robot
    python examples/anyio_square.py /dev/rfcomm0

scribbler_aio runs on asyncio; anyio code on its asyncio backend can use it directly, and anyio's
``fail_after`` only ends the caller's wait: the robot still gets its stop, and the wire stays in sync.
"""

from __future__ import annotations

import sys

import anyio

import scribbler_aio


async def square(port: str) -> None:
    async with scribbler_aio.connect(port) as robot:
        print(f"{robot.name} ({robot.model}) drives a square")
        for side in range(4):
            with anyio.fail_after(5):
                await robot.forward(0.6, seconds=0.3)
                await robot.turn_right(0.6, seconds=0.2)
            print(f"  side {side + 1} done, light {await robot.get_light()}")
        await robot.beep(0.1, 660)


async def main() -> None:
    if len(sys.argv) > 1:
        await square(sys.argv[1])
        return
    from scribbler_aio.emulator import emulated_port

    async with emulated_port() as port:
        await square(port)


if __name__ == "__main__":
    anyio.run(main, backend="asyncio")
