"""Log a Scribbler 2's wheel encoders while it drives: one asyncio.TaskGroup runs the motion and a logger
side by side on the same robot, and the robot's link keeps their commands in order on the wire.

    python examples/s2_encoder_log.py                                  # an emulated Scribbler 2
    python examples/s2_encoder_log.py --port /dev/rfcomm0 --distance 300 --every 0.2

The robot drives ahead by --distance mm and comes back (move_by turns it round first). The encoders
count 2 per S2 unit of about 0.5 mm, so about 4 per mm: both rise together on the straights and run
apart while it turns. The emulated robot drives 4 times faster than a real one.
"""

from __future__ import annotations

import asyncio
import contextlib
import sys

import scribbler_aio
from scribbler_aio import Robot
from scribbler_aio.script import robot_port, run_script, script_parser


async def drive(robot: Robot, distance: float, done: asyncio.Event) -> None:
    try:
        await robot.move_by(distance, 0)
        await robot.move_by(-distance, 0)
    finally:
        done.set()


async def log_encoders(robot: Robot, every: float, done: asyncio.Event) -> int:
    loop = asyncio.get_running_loop()
    start, readings = loop.time(), 0
    while not done.is_set():
        left, right = await robot.get_encoders()
        readings += 1
        print(f"  {loop.time() - start:6.2f} s   left {left:6d}   right {right:6d}")
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(done.wait(), every)
    return readings


async def main(port: str | None, distance: float, every: float) -> None:
    emulated = {"robot": "scribbler2", "motion_time_scale": 4.0}
    async with robot_port(port, **emulated) as where, scribbler_aio.connect(where) as robot:
        print(f"{robot.name} ({robot.model}) drives {distance:g} mm and back, logging its encoders")
        await robot.set_position(0, 0)
        await robot.set_angle(0)
        await robot.get_encoders(reset=True)
        done = asyncio.Event()
        async with asyncio.TaskGroup() as group:
            group.create_task(drive(robot, distance, done))
            logging = group.create_task(log_encoders(robot, every, done))
        left, right = await robot.get_encoders()
        print(f"done after {logging.result()} readings: {left} and {right} counts, back at "
              f"{await robot.get_position()} mm")  # fmt: skip


if __name__ == "__main__":
    parser = script_parser(__doc__)
    parser.add_argument("--distance", type=float, default=150.0, help="mm to drive each way (default 150)")
    parser.add_argument("--every", type=float, default=0.25, help="seconds between readings (default 0.25)")
    args = parser.parse_args()
    if not 10 <= args.distance <= 2000:
        parser.error(f"--distance must be 10 to 2000 mm, got {args.distance:g}")
    if not 0.02 <= args.every <= 10:
        parser.error(f"--every must be 0.02 to 10 seconds, got {args.every:g}")
    sys.exit(run_script(lambda: main(args.port, args.distance, args.every), debug=args.debug))
