"""Drive a square with a Scribbler 2's own odometry: move_by() and turn_by() return once the robot has
stopped, so every side starts where the last one ended.

    python examples/s2_square.py                         # an emulated Scribbler 2
    python examples/s2_square.py --port /dev/rfcomm0      # a real one (COM5 on Windows)
    python examples/s2_square.py --side 200              # sides of 200 mm

Each side is one move_by() to the next corner (mm, from where the robot is; x along heading 0, y at 90
degrees) and one turn_by(90) (degrees, counterclockwise) to face along the next side. The robot is told
it starts at (0, 0), heading 0. The emulated robot drives 4 times faster than a real one, so the demo is
short; a real Scribbler 2 takes about 10 s for 100 mm sides. A Scribbler 1 has no odometry: the example
then stops with one line saying so.
"""

from __future__ import annotations

import sys

import scribbler_aio
from scribbler_aio.script import robot_port, run_script, script_parser


async def square(port: str | None, side: float) -> None:
    emulated = {"robot": "scribbler2", "motion_time_scale": 4.0}
    async with robot_port(port, **emulated) as where, scribbler_aio.connect(where) as robot:
        print(f"{robot.name} ({robot.model}) drives a square of {side:g} mm sides")
        await robot.set_position(0, 0)
        await robot.set_angle(0)
        corners = ((side, 0), (0, side), (-side, 0), (0, -side))
        for number, (dx, dy) in enumerate(corners, 1):
            await robot.move_by(dx, dy)
            await robot.turn_by(90)
            x, y = await robot.get_position()
            print(f"  side {number}: at ({x}, {y}) mm, heading {await robot.get_angle()} degrees")
        left, right = await robot.get_encoders()
        print(f"back at {await robot.get_position()}; the wheels turned {left} and {right} encoder counts")


if __name__ == "__main__":
    parser = script_parser(__doc__)
    parser.add_argument("--side", type=float, default=100.0, help="side length in mm (default 100)")
    args = parser.parse_args()
    if not 10 <= args.side <= 2000:
        parser.error(f"--side must be 10 to 2000 mm, got {args.side:g}")
    sys.exit(run_script(lambda: square(args.port, args.side), debug=args.debug))
