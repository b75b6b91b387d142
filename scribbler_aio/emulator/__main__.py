"""``python -m scribbler_aio.emulator``: serve an emulated robot until SIGINT/SIGTERM.

The first stdout line is the port to open: a pty path, or ``socket://HOST:PORT`` with ``--tcp``.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import logging
import signal
import sys
from collections.abc import Sequence

from .config import EmulatorConfig
from .endpoints import parse_tcp_address
from .server import Emulator


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m scribbler_aio.emulator", description=__doc__)
    parser.add_argument("--robot", choices=("scribbler", "scribbler2"), default="scribbler")
    parser.add_argument("--fluke", action="store_true", help="put an IPRE Fluke (2.9.1) in front")
    parser.add_argument("--broadcast", action="store_true", help="send IPRE name broadcasts after boot")
    parser.add_argument("--name", default="Scribby", help="the robot's name (at most 16 characters)")
    parser.add_argument("--echo-mode", action="store_true", help="start with echo mode on")
    parser.add_argument("--tcp", metavar="[HOST]:PORT", help="serve TCP instead of a pty (port 0 = any)")
    parser.add_argument("--baud", type=int, default=None, help="pace every byte at 10/baud s")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="log to stderr (-vv: bytes)")
    return parser


async def _serve(emulator: Emulator, tcp: tuple[str, int] | None) -> None:
    loop = asyncio.get_running_loop()
    stop = asyncio.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    try:
        serving = emulator.serve_tcp(*tcp) if tcp is not None else emulator.serve_pty()
        async with serving as port:
            print(port, flush=True)
            await stop.wait()
    finally:
        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.remove_signal_handler(sig)


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        config = EmulatorConfig(
            robot=args.robot, fluke=args.fluke, broadcast=args.broadcast, name=args.name,
            echo_mode=args.echo_mode, baud=args.baud,
        )
        tcp = parse_tcp_address(args.tcp) if args.tcp is not None else None
    except ValueError as exc:
        parser.error(str(exc))
    if args.verbose:
        logging.basicConfig(
            level=logging.DEBUG if args.verbose > 1 else logging.INFO,
            format="%(asctime)s %(name)s %(levelname)s %(message)s",
        )
    with contextlib.suppress(KeyboardInterrupt):
        asyncio.run(_serve(Emulator(config), tcp))
    return 0


if __name__ == "__main__":
    sys.exit(main())
