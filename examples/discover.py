"""Find robots, then connect to all of them.

    python examples/discover.py                # emulated robots: two broadcast, two are silent
    python examples/discover.py --scan         # the candidate serial ports of this machine
    python examples/discover.py --port /dev/rfcomm0 --port /dev/rfcomm1

Listening never writes a byte; only robots that broadcast their name (old firmware, or the EEPROM flag
set) are heard. ``probe=True`` then asks the silent ports (GET_INFO and the name); that writes to them and
stops any broadcast, and it is the only way to find a robot behind a Fluke.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from typing import Any

from scribbler_aio import Fleet, ProbedAnnouncement, ScribblerError, discover, list_ports
from scribbler_aio.script import robot_ports, run_script, script_parser

# two robots broadcast their names, two are silent (as a robot behind a Fluke is)
EMULATED: list[dict[str, Any]] = [
    {"robot": "scribbler", "broadcast": True, "broadcast_interval": 0.2, "name": "Loud1"},
    {"robot": "scribbler2", "name": "Quiet2"},
    {"robot": "scribbler2", "broadcast": True, "broadcast_interval": 0.2, "name": "Loud3"},
    {"robot": "scribbler", "name": "Quiet4"},
]


async def main(args: argparse.Namespace) -> int:
    async with contextlib.AsyncExitStack() as stack:
        if args.scan:
            ports = await list_ports()
            print(f"Candidate ports: {', '.join(ports) or 'none'}")
        else:
            ports = await stack.enter_async_context(robot_ports(args.port, EMULATED))

        found = await discover(ports, timeout=args.timeout, probe=True)
        heard = [a for a in found if not isinstance(a, ProbedAnnouncement)]
        probed = [a for a in found if isinstance(a, ProbedAnnouncement)]
        print(f"heard {len(heard)} robots: " + ", ".join(f"{a.name} on {a.port}" for a in heard))
        print(f"probe found {len(probed)} more: " + ", ".join(f"{a.name} on {a.port}" for a in probed))
        for port, error in found.failures.items():
            print(f"{port}: {error}")
        if not found.ports:
            raise ScribblerError(f"no robot found on {', '.join(ports) or 'any port'}")

        async with Fleet.connect(found.ports) as fleet:
            print(f"connected {len(fleet)}: " + ", ".join(f"{r.name} ({r.model})" for r in fleet))
            readings = await fleet.each(lambda robot: robot.get_light())
            for port, result in readings.items():
                print(
                    f"  {fleet[port].name:<10} light {result.value}"
                    if result.ok
                    else f"  {port}: {result.error}"
                )
    return 0


if __name__ == "__main__":
    parser = script_parser(__doc__, several=True)
    parser.add_argument("--scan", action="store_true", help="look at this machine's candidate ports")
    parser.add_argument("--timeout", type=float, default=3.0, help="seconds to listen (default 3)")
    args = parser.parse_args()
    if args.scan and args.port:
        parser.error("give --scan or --port, not both")
    sys.exit(run_script(lambda: main(args), debug=args.debug))
