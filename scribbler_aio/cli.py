"""The ``scribbler-aio`` command: ``demo``, ``info``, ``picture`` and ``ports``.

Without ``--port`` the demo starts the built-in emulator on a pty, so it runs anywhere; with ``--port`` it
does exactly the same on a real robot.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import sys
from collections.abc import AsyncIterator, Sequence
from typing import TextIO

from .errors import ScribblerError
from .protocol.models import SensorReading
from .robot import Robot, connect
from .transport import list_port_infos

__all__ = ["main", "sensor_table"]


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


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="scribbler-aio", description="Talk to a Scribbler robot.")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, text in (
        ("demo", "connect, drive a short pattern, beep, show sensors"),
        ("info", "connect and show what the robot reports"),
    ):
        p = sub.add_parser(name, help=text)
        p.add_argument("--port", help="serial port or socket://host:port (default: the built-in emulator)")
        p.add_argument(
            "--robot",
            choices=["scribbler", "scribbler2"],
            default="scribbler",
            help="emulated robot model when no --port is given",
        )
        p.add_argument("--fluke", action="store_true", help="emulate a Fluke dongle too")
    p = sub.add_parser("picture", help="take a picture with the Fluke's camera and save it (PNG, JPEG...)")
    p.add_argument("--port", help="serial port or socket://host:port (default: the emulator, with a Fluke)")
    p.add_argument("--mode", choices=["jpeg", "color", "gray", "jpeg-gray"], default="jpeg")
    p.add_argument("path", help="output file; the format follows its extension")
    p = sub.add_parser("ports", help="list serial ports a robot may be on")
    p.add_argument("--all", action="store_true", help="list every serial port")
    return parser


def main(argv: Sequence[str] | None = None, out: TextIO | None = None) -> int:
    args = _parser().parse_args(argv)
    stream = out or sys.stdout
    try:
        if args.command == "demo":
            asyncio.run(_demo(args.port, args.robot, args.fluke, stream))
        elif args.command == "picture":
            asyncio.run(_picture(args.port, args.mode, args.path, stream))
        elif args.command == "info":
            asyncio.run(_info(args.port, args.robot, args.fluke, stream))
        else:
            asyncio.run(_ports(args.all, stream))
    except ScribblerError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    return 0
