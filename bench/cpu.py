"""(b) Client CPU per command, end to end over a pty against an unpaced emulator in another process.

Client process CPU time (``time.process_time``: user + system, all threads) divided by the number of
commands, awaited one after another through the public Robot API. For context, the same figure for a
bare ``asyncio.Protocol`` on the same transport (pyserial-asyncio-fast) doing the same exchange with
no stack at all: the floor any client on this transport pays on this machine.
"""

from __future__ import annotations

import asyncio
import dataclasses
import time
from typing import cast

import serial_asyncio_fast

from scribbler_aio import RobotOptions
from scribbler_aio.protocol import commands as cmds

from ._common import (
    OPTIONS,
    PACKET,
    SENSOR_BLOCK,
    Config,
    Figure,
    Section,
    command,
    connected,
    emulator_fleet,
    has_option,
)

KEY = "cpu"
TITLE = "(b) client CPU per command (unpaced emulator, other process)"


class _Bare(asyncio.Protocol):
    """Waits for ``need`` bytes: the least a client can do per exchange."""

    def __init__(self) -> None:
        self.buf = bytearray()
        self.need = PACKET + SENSOR_BLOCK
        self.waiter: asyncio.Future[None] | None = None

    def data_received(self, data: bytes) -> None:
        self.buf += data
        if len(self.buf) >= self.need and self.waiter is not None and not self.waiter.done():
            self.waiter.set_result(None)


async def bare_exchanges(port: str, count: int) -> tuple[float, float]:
    """(CPU seconds, wall seconds) for ``count`` bare GET_ALL exchanges."""
    loop = asyncio.get_running_loop()
    transport, created = await serial_asyncio_fast.create_serial_connection(loop, _Bare, port, baudrate=38400)
    proto = cast(_Bare, created)
    packet = cmds.GET_ALL.encode()
    try:

        async def one() -> None:
            proto.buf.clear()
            proto.waiter = loop.create_future()
            transport.write(packet)
            await proto.waiter

        for _ in range(min(50, count)):
            await one()
        cpu, wall = time.process_time(), time.perf_counter()
        for _ in range(count):
            await one()
        return time.process_time() - cpu, time.perf_counter() - wall
    finally:
        transport.close()
        await asyncio.sleep(0.05)


async def _measure(config: Config) -> Section:
    section = Section(KEY, TITLE)
    count = config.count(3000, 200)
    async with emulator_fleet(1) as procs:
        port = procs[0].ports[0]
        variants = [("", OPTIONS)]
        if has_option("reply_guard"):
            # the stricter guard for paced links (the line must also stay quiet 1 ms): what it costs
            variants.append((", reply_guard=1ms", dataclasses.replace(OPTIONS, reply_guard=0.001)))
        for suffix, options in variants:
            await _per_command(section, port, options, suffix, count, config.repeats)
        floor = section.add(Figure("bare asyncio.Protocol, same transport (floor)", "us"))
        for _ in range(config.repeats):
            cpu, _ = await bare_exchanges(port, count)
            floor.values.append(cpu / count * 1e6)
    section.notes.append(
        "The floor row is a bare `asyncio.Protocol` over pyserial-asyncio-fast doing the same GET_ALL "
        "exchange with no parser, queue or decoding: what this transport costs on this machine before any "
        "stack runs. Stack cost = row minus floor."
    )
    return section


async def _per_command(
    section: Section, port: str, options: RobotOptions, suffix: str, count: int, repeats: int
) -> None:
    async with connected([port], options) as (robot,):
        for name in ("get_all", "motors", "beep0"):
            figure = section.add(Figure(f"{name}{suffix}: client CPU per command", "us", target="<= 50"))
            call = command(robot, name)
            for _ in range(min(100, count)):
                await call()
            for _ in range(repeats):
                start = time.process_time()
                for _ in range(count):
                    await call()
                figure.values.append((time.process_time() - start) / count * 1e6)


def run(config: Config) -> Section:
    return asyncio.run(_measure(config))
