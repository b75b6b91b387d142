"""The ``scribbler-aio`` command: ``demo``, ``info``, ``picture`` and ``ports``.

Without ``--port`` the demo starts the built-in emulator on a pty, so it runs anywhere; with ``--port`` it
does exactly the same on a real robot.

Every error is one line on stderr and exit status 1 (2 for a usage error); ``--debug`` adds debug logging
and the full traceback. Arguments (the picture's output path, the port's URL scheme) are checked before
anything is opened or transferred.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import logging
import sys
import traceback
from collections.abc import AsyncIterator, Coroutine, Sequence
from typing import Any, NoReturn, TextIO

from .errors import ScribblerError
from .picture import check_save_path
from .protocol.models import SensorReading
from .robot import Robot, connect
from .transport import list_port_infos

__all__ = ["CommandLineError", "check_port", "main", "sensor_table"]


_log = logging.getLogger(__name__)

_GRAY_MODES = ("gray", "jpeg-gray")
# URL schemes whose pyserial class has a file descriptor the asyncio backends can watch (socket:// runs
# on asyncio's own socket transport; spy://, alt:// and hwgrep:// open a real serial port). loop://,
# rfc2217:// and cp2110:// have none: the backends fail inside the event loop with tracebacks.
_DRIVABLE_SCHEMES = ("socket", "spy", "alt", "hwgrep")


class CommandLineError(ScribblerError, ValueError):
    """A command-line argument that cannot work, found before anything is opened."""


def check_port(port: str) -> None:
    """A device path, or a pyserial URL the asyncio serial backends can drive."""
    scheme, sep, _ = port.partition("://")
    if sep and scheme.lower() not in _DRIVABLE_SCHEMES:
        raise CommandLineError(
            f"{port}: the serial backends cannot drive {scheme}:// ports; "
            "give a device path (/dev/rfcomm0, COM5) or socket://host:port"
        )


def sensor_table(reading: SensorReading) -> str:
    """A small text table of one sensor block."""
    rows = [
        ("", "left", "center", "right"),
        ("light", str(reading.light[0]), str(reading.light[1]), str(reading.light[2])),
        ("ir", str(reading.ir[0]), "", str(reading.ir[1])),
        ("line", str(reading.line[0]), "", str(reading.line[1])),
        ("stall", "", str(reading.stall), ""),
    ]
    widths = [max(len(row[i]) for row in rows) for i in range(4)]
    lines = [
        "  " + "  ".join(cell.rjust(widths[i]) if i else cell.ljust(widths[i]) for i, cell in enumerate(row))
        for row in rows
    ]
    return "\n".join(lines)


@contextlib.asynccontextmanager
async def _port_or_emulator(port: str | None, robot: str, fluke: bool, out: TextIO) -> AsyncIterator[str]:
    if port is not None:
        yield port
        return
    from .emulator import emulated_port

    async with emulated_port(robot=robot, fluke=fluke) as emulated:
        print(f"No --port given: using the built-in {robot} emulator on {emulated}", file=out)
        yield emulated


def _describe(robot: Robot, out: TextIO) -> None:
    info = robot.info
    print(f"Connected to {robot.name!r} on {robot.port}", file=out)
    print(f"  robot    {info.robot} firmware {info.robot_version} ({info.mode})", file=out)
    print(f"  fluke    {info.fluke_version or 'none'}", file=out)


async def _demo(port: str | None, robot_kind: str, fluke: bool, out: TextIO) -> None:
    async with _port_or_emulator(port, robot_kind, fluke, out) as where, connect(where) as robot:
        _describe(robot, out)
        pattern = [
            ("forward", robot.forward, 0.4),
            ("turn left", robot.turn_left, 0.3),
            ("turn right", robot.turn_right, 0.3),
            ("backward", robot.backward, 0.4),
        ]
        for label, motion, seconds in pattern:
            print(f"  drive    {label} at half speed for {seconds} s", file=out)
            await motion(0.5, seconds)
        print("  beep     440 Hz, then 880 Hz", file=out)
        await robot.beep(0.15, 440)
        await robot.beep(0.15, 880)
        await robot.set_leds(True, False, True)
        reading = await robot.get_all()
        await robot.set_led("all", False)
        print("Sensors (light: larger = darker; ir: 1 = clear; line: 1 = dark):", file=out)
        print(sensor_table(reading), file=out)
        s = robot.stats
        print(
            f"Wire: {s.exchanges} exchanges, {s.bytes_out} bytes out, {s.bytes_in} bytes in, "
            f"{s.timeouts} timeouts, {s.resyncs} resyncs",
            file=out,
        )


async def _info(port: str | None, robot_kind: str, fluke: bool, out: TextIO) -> None:
    async with _port_or_emulator(port, robot_kind, fluke, out) as where, connect(where) as robot:
        _describe(robot, out)
        print(f"  raw      {robot.info.raw}", file=out)


async def _picture(port: str | None, mode: str, path: str, out: TextIO) -> None:
    async with _port_or_emulator(port, "scribbler", True, out) as where, connect(where) as robot:
        picture = await robot.take_picture(mode)  # type: ignore[arg-type]
        picture.save(path)
        size = f"{picture.width}x{picture.height}"
        print(f"Saved a {size} {mode} picture from {robot.port} to {path}", file=out)


async def _ports(show_all: bool, out: TextIO) -> None:
    ports = await list_port_infos(all_ports=show_all)
    if not ports:
        print(
            "No candidate serial ports found (pair the robot over Bluetooth first; see the README).", file=out
        )
    for p in ports:
        print(f"{p.device}\t{p.description}", file=out)


class _Parser(argparse.ArgumentParser):
    """argparse, with its usage errors on one line (exit status 2, as argparse's own)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {_one_line(message)} (see {self.prog} --help)\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="scribbler-aio", description="Talk to a Scribbler robot.")
    debug_help = "show debug logging and full tracebacks"
    parser.add_argument("--debug", action="store_true", help=debug_help)
    # --debug after the command too; SUPPRESS keeps the global flag's value when it is not repeated
    common = _Parser(add_help=False)
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=debug_help)
    sub = parser.add_subparsers(dest="command", required=True)
    for name, text in (
        ("demo", "connect, drive a short pattern, beep, show sensors"),
        ("info", "connect and show what the robot reports"),
    ):
        p = sub.add_parser(name, help=text, parents=[common])
        p.add_argument("--port", help="serial port or socket://host:port (default: the built-in emulator)")
        p.add_argument(
            "--robot",
            choices=["scribbler", "scribbler2"],
            default="scribbler",
            help="emulated robot model when no --port is given",
        )
        p.add_argument("--fluke", action="store_true", help="emulate a Fluke dongle too")
    p = sub.add_parser(
        "picture", help="take a picture with the Fluke's camera and save it (PNG, JPEG...)", parents=[common]
    )
    p.add_argument("--port", help="serial port or socket://host:port (default: the emulator, with a Fluke)")
    p.add_argument("--mode", choices=["jpeg", "color", "gray", "jpeg-gray"], default="jpeg")
    p.add_argument("path", help="output file; the format follows its extension (checked before the transfer)")
    p = sub.add_parser("ports", help="list serial ports a robot may be on", parents=[common])
    p.add_argument("--all", action="store_true", help="list every serial port")
    return parser


def _one_line(text: str) -> str:
    return " ".join(text.split())


def _loop_error(loop: asyncio.AbstractEventLoop, context: dict[str, Any]) -> None:
    # Without --debug, errors the event loop reports itself (a backend's failing callback) go to the
    # debug log instead of a traceback on stderr; the command's own error says what went wrong.
    _log.debug("event loop: %s", context.get("message"), exc_info=context.get("exception"))


def _run(job: Coroutine[Any, Any, None], debug: bool) -> None:
    async def run() -> None:
        if not debug:
            asyncio.get_running_loop().set_exception_handler(_loop_error)
        await job

    asyncio.run(run())


def _start(args: argparse.Namespace, stream: TextIO) -> None:
    if args.command == "ports":
        _run(_ports(args.all, stream), args.debug)
        return
    if args.port is not None:
        check_port(args.port)
    if args.command == "picture":
        check_save_path(args.path, gray=args.mode in _GRAY_MODES)  # before the emulator or the port
        _run(_picture(args.port, args.mode, args.path, stream), args.debug)
    elif args.command == "info":
        _run(_info(args.port, args.robot, args.fluke, stream), args.debug)
    else:
        _run(_demo(args.port, args.robot, args.fluke, stream), args.debug)


def main(argv: Sequence[str] | None = None, out: TextIO | None = None) -> int:
    args = _parser().parse_args(argv)
    stream = out or sys.stdout
    if args.debug:
        logging.basicConfig(level=logging.DEBUG, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    try:
        _start(args, stream)
    except KeyboardInterrupt:
        return 130
    except Exception as exc:
        if args.debug:
            traceback.print_exception(exc)
        message = _one_line(str(exc)) or type(exc).__name__
        if not isinstance(exc, ScribblerError | ValueError | TypeError | OSError):  # else: a bug
            message = f"unexpected {type(exc).__name__}: {message}"
            if not args.debug:
                message += " (run with --debug for the traceback)"
        print(f"error: {message}", file=sys.stderr)
        return 1
    return 0
