"""(b) Client CPU per command and event-loop iterations per command: the library against the bare floor.

Headline (section "lean"): one robot, unpaced, a cheap responder (``python -m bench.responder``) in
another process serving two ptys: the library (``Robot.get_all``) on one, a bare ``asyncio.Protocol``
(bench/bare.py: same transport, same GET_ALL exchange, no stack) on the other, both open on the same loop
and measured in alternating slices of the same run. Client CPU is process time (``time.process_time``:
user + system, all threads) divided by the commands awaited one after another; the ratio is taken per
repeat. Run once on the default asyncio loop and once on uvloop when it is installed.

Iterations (section "iterations"): the same exchange on a default selector loop whose selector counts
``select()`` calls, with every callback the loop runs counted too (bench/loops.py); counted on their own
run, since counting costs time.

Context (section "cpu"): the library's get_all, motors and beep0 against the project's own unpaced
emulator, with the bare floor on the same port.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import time
from collections.abc import AsyncIterator, Awaitable, Callable

from scribbler_aio import Robot, RobotOptions

from ._common import (
    OPTIONS,
    Config,
    Figure,
    Section,
    command,
    connected,
    emulator_fleet,
    has_option,
    progress,
    responder_fleet,
)
from .bare import BareClient
from .loops import UVLOOP_MISSING, counting_callbacks, counting_loop, loop_factories

KEY = "cpu"
TITLE = "(b) client CPU per command (unpaced project emulator, other process)"
LEAN_TITLE = "(b) client CPU per GET_ALL: library vs bare, same loop, same run (unpaced responder)"
ITER_TITLE = "(b) event-loop iterations and callbacks per GET_ALL (default loop, unpaced responder)"
RATIO_TARGET = "<= 1.3"
ITERATIONS_TARGET = "<= 2"
SLICES = 10  # each repeat alternates library and bare slices of count / SLICES commands


async def bare_exchanges(port: str, count: int) -> tuple[float, float]:
    """(CPU seconds, wall seconds) for ``count`` bare GET_ALL exchanges on a fresh connection."""
    client = await BareClient.open(port)
    try:
        for _ in range(min(50, count)):
            await client.get_all()
        cpu, wall = time.process_time(), time.perf_counter()
        for _ in range(count):
            await client.get_all()
        return time.process_time() - cpu, time.perf_counter() - wall
    finally:
        await client.close()


@contextlib.asynccontextmanager
async def robot_and_bare(count: int) -> AsyncIterator[tuple[Robot, BareClient]]:
    """A robot and a bare client on two ptys of one unpaced responder, both warmed up."""
    async with responder_fleet(1, 2) as (proc,), connected(proc.ports[:1]) as (robot,):
        client = await BareClient.open(proc.ports[1])
        try:
            for _ in range(min(200, count)):
                await robot.get_all()
                await client.get_all()
            yield robot, client
        finally:
            await client.close()


async def _cpu_per_call(call: Callable[[], Awaitable[object]], count: int) -> float:
    """Client CPU microseconds per ``await call()``, ``count`` in a row."""
    start = time.process_time()
    for _ in range(count):
        await call()
    return (time.process_time() - start) / count * 1e6


async def _library_vs_bare(section: Section, loop_name: str, count: int, repeats: int) -> None:
    library = section.add(Figure(f"{loop_name}: library (Robot.get_all)", "us"))
    bare = section.add(Figure(f"{loop_name}: bare asyncio.Protocol", "us"))
    ratio = section.add(
        Figure(f"{loop_name}: library / bare", "ratio", target="" if loop_name == "uvloop" else RATIO_TARGET)
    )
    async with robot_and_bare(count) as (robot, client):
        for _ in range(repeats):
            # interleaved in slices, so a burst of load on this shared machine hits both alike
            lib = b = 0.0
            for i in range(SLICES):
                if i % 2:
                    b += await _cpu_per_call(client.get_all, count // SLICES)
                    lib += await _cpu_per_call(robot.get_all, count // SLICES)
                else:
                    lib += await _cpu_per_call(robot.get_all, count // SLICES)
                    b += await _cpu_per_call(client.get_all, count // SLICES)
            library.values.append(lib / SLICES)
            bare.values.append(b / SLICES)
            ratio.values.append(lib / b)


async def _count_per_call(
    call: Callable[[], Awaitable[object]], count: int, selects: Callable[[], int]
) -> tuple[float, float]:
    """(loop iterations, callbacks run) per ``await call()``, ``count`` in a row."""
    with counting_callbacks() as callbacks:
        before = selects()
        for _ in range(count):
            await call()
        iterations = selects() - before
        ran = callbacks.count
    return iterations / count, ran / count


async def _iterations(section: Section, count: int, repeats: int, selects: Callable[[], int]) -> None:
    lib_iter = section.add(Figure("library: loop iterations per command", "n", target=ITERATIONS_TARGET))
    lib_cb = section.add(Figure("library: callbacks per command", "n"))
    bare_iter = section.add(Figure("bare asyncio.Protocol: loop iterations per command", "n"))
    bare_cb = section.add(Figure("bare asyncio.Protocol: callbacks per command", "n"))
    async with robot_and_bare(count) as (robot, client):
        for _ in range(repeats):
            it, cb = await _count_per_call(robot.get_all, count, selects)
            lib_iter.values.append(it)
            lib_cb.values.append(cb)
            it, cb = await _count_per_call(client.get_all, count, selects)
            bare_iter.values.append(it)
            bare_cb.values.append(cb)


def _run_lean(config: Config) -> list[Section]:
    lean = Section("lean", LEAN_TITLE)
    count = config.count(3000, 300)
    for loop_name, factory in loop_factories().items():
        if factory is None:
            lean.notes.append(UVLOOP_MISSING)
            continue
        progress(f"library vs bare, {loop_name}")
        with asyncio.Runner(loop_factory=factory) as runner:
            runner.run(_library_vs_bare(lean, loop_name, count, config.repeats))
    lean.notes.append(
        "One robot, unpaced: a `python -m bench.responder` process answers two ptys, the library on one "
        "and the bare `asyncio.Protocol` client (bench/bare.py, on the library's own transport, the same "
        "GET_ALL exchange with no parser, queue or decoding) on the other, both open on one loop and "
        f"measured in {SLICES} alternating slices per repeat; ratio per repeat. Issue 9 target: library "
        "<= 1.3x bare "
        "on the default loop."
    )
    iterations = Section("iterations", ITER_TITLE)
    progress("loop iterations and callbacks per command")
    loop, selector = counting_loop()
    with asyncio.Runner(loop_factory=lambda: loop) as runner:
        runner.run(_iterations(iterations, config.count(2000, 200), config.repeats, lambda: selector.selects))
    iterations.notes.append(
        "Iterations = `select()` calls of the loop's selector per command; callbacks = `asyncio.Handle`s "
        "run per command (task steps, reader, future and timer callbacks), counted by wrapping "
        "`asyncio.events.Handle._run` in the bench. Same peer and clients as the CPU rows above, on a "
        "default selector loop (uvloop's cannot be counted this way). The bare client takes 2: the read "
        "that completes its future, and the task step that resumes the caller."
    )
    return [lean, iterations]


async def _measure(config: Config) -> Section:
    section = Section(KEY, TITLE)
    progress("library and bare against the project's emulator")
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
        "The floor row is a bare `asyncio.Protocol` on the library's own transport doing the same GET_ALL "
        "exchange with no parser, queue or decoding: what this transport costs on this machine before any "
        "stack runs. Stack cost = row minus floor."
    )
    return section


async def _per_command(
    section: Section, port: str, options: RobotOptions, suffix: str, count: int, repeats: int
) -> None:
    async with connected([port], options) as (robot,):
        for name in ("get_all", "motors", "beep0"):
            figure = section.add(Figure(f"{name}{suffix}: client CPU per command", "us"))
            call = command(robot, name)
            for _ in range(min(100, count)):
                await call()
            for _ in range(repeats):
                start = time.process_time()
                for _ in range(count):
                    await call()
                figure.values.append((time.process_time() - start) / count * 1e6)


def run(config: Config) -> list[Section]:
    sections = _run_lean(config)
    return [*sections, asyncio.run(_measure(config))]
