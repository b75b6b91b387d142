"""(g) What a serial-over-TCP bridge (socat) adds per command, against the same robot's direct pty.

A classroom with more robots than one host's Bluetooth adapters puts robots on several hosts and
exposes each port with socat (docs/multi-host.md); one loop then drives them all through ``socket://``.
Here one emulator process serves two ptys; socat bridges the second to TCP on 127.0.0.1 with the
command line the guide gives, and the library drives the first directly and the second through the
bridge, from one loop, in alternating slices of the same run. The figures are the bridge's own cost
(two more copies through the socat process and its wake-ups); a real network adds its round trip.

Unpaced: each command's round trip (call to return) and the socat process's CPU per command. Paced at
38400 baud (a Scribbler 1's wire time, 5.208 ms per GET_ALL): the rate through the bridge as a share
of the direct rate, which is what a class would notice.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import re
import shutil
import signal
import time
from collections.abc import AsyncIterator

from scribbler_aio import Robot

from ._common import BAUD, Config, Figure, Section, connected, emulator_fleet, percentile, process_cpu_seconds

KEY = "bridge"
TITLE = "(g) serial-over-TCP bridge (socat) vs the direct pty, per GET_ALL, one loop"
SLICES = 10  # each repeat alternates direct and bridged slices of count / SLICES commands

_LISTENING = re.compile(rb"listening on AF=\d+ (\S+):(\d+)")


def socat_command(device: str, *, host: str = "127.0.0.1", tcp_port: int = 0, baud: int = BAUD) -> list[str]:
    """The bridge of docs/multi-host.md: one client at a time, a fresh open of the port per client.
    ``nodelay`` matters: without it the reply's second write waits for the client's delayed ACK
    (Nagle's algorithm), about 40 ms per command."""
    return [
        "socat", "-d", "-d",
        f"TCP-LISTEN:{tcp_port},bind={host},reuseaddr,nodelay,fork,max-children=1",
        f"FILE:{device},b{baud},rawer",
    ]  # fmt: skip


@contextlib.asynccontextmanager
async def socat_bridge(
    device: str, *, host: str = "127.0.0.1", tcp_port: int = 0
) -> AsyncIterator[tuple[str, int]]:
    """Run socat bridging ``device`` to ``tcp_port`` on ``host`` (0: a free one, read from socat's own
    log line, so there is no race for it); yields (the ``socket://`` URL, socat's pid)."""
    if shutil.which("socat") is None:
        raise RuntimeError("socat is not installed (apt-get install -y socat)")
    proc = await asyncio.create_subprocess_exec(
        *socat_command(device, host=host, tcp_port=tcp_port),
        stdin=asyncio.subprocess.DEVNULL,
        stderr=asyncio.subprocess.PIPE,
        start_new_session=True,  # its own process group: stopping the bridge ends the forked children too
    )
    assert proc.stderr is not None
    log = proc.stderr
    drain: asyncio.Task[None] | None = None
    try:
        async with asyncio.timeout(30):
            while (match := _LISTENING.search(await log.readline())) is None:
                if proc.returncode is not None or log.at_eof():
                    raise RuntimeError(f"socat exited with {await proc.wait()} before listening")
        drain = asyncio.create_task(_drain(log))  # socat logs every connection: keep its pipe empty
        yield f"socket://{host}:{int(match.group(2))}", proc.pid
    finally:
        if proc.returncode is None:
            _signal_group(proc.pid, signal.SIGTERM)
            try:
                async with asyncio.timeout(10):
                    await proc.wait()
            except TimeoutError:
                _signal_group(proc.pid, signal.SIGKILL)
                await proc.wait()
        _signal_group(proc.pid, signal.SIGTERM)  # a child serving a client may outlive its parent
        if drain is not None:
            drain.cancel()
            await asyncio.gather(drain, return_exceptions=True)


def _signal_group(pid: int, sig: signal.Signals) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pid, sig)


def tree_cpu_seconds(pid: int) -> float:
    """CPU time of ``pid`` and its children so far: socat serves each client in a forked child."""
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            children = [int(child) for child in f.read().split()]
    except (OSError, ValueError):
        children = []
    return process_cpu_seconds(pid) + sum(process_cpu_seconds(child) for child in children)


async def _drain(log: asyncio.StreamReader) -> None:
    while await log.read(4096):
        pass


async def _round_trips(robot: Robot, count: int) -> list[float]:
    """``count`` GET_ALLs one after another: each one's round trip in microseconds."""
    out: list[float] = []
    for _ in range(count):
        start = time.perf_counter()
        await robot.get_all()
        out.append((time.perf_counter() - start) * 1e6)
    return out


async def _measure(config: Config) -> Section:
    section = Section(KEY, TITLE)
    count = config.count(2000, 200)
    p50 = {
        k: section.add(Figure(f"{k}: GET_ALL round trip p50", "us")) for k in ("direct pty", "socat bridge")
    }
    p99 = {
        k: section.add(Figure(f"{k}: GET_ALL round trip p99", "us")) for k in ("direct pty", "socat bridge")
    }
    added50 = section.add(Figure("added by the bridge, p50", "us"))
    added99 = section.add(Figure("added by the bridge, p99", "us"))
    socat_cpu = section.add(Figure("socat CPU per command (its forked child)", "us"))
    async with emulator_fleet(2) as procs:
        direct, device = procs[0].ports
        async with socat_bridge(device) as (url, socat_pid), connected([direct, url]) as robots:
            for robot in robots:
                await _round_trips(robot, 50)
            for _ in range(config.repeats):
                times: dict[str, list[float]] = {"direct pty": [], "socat bridge": []}
                cpu = 0.0
                for _ in range(SLICES):
                    times["direct pty"] += await _round_trips(robots[0], count // SLICES)
                    before = tree_cpu_seconds(socat_pid)
                    times["socat bridge"] += await _round_trips(robots[1], count // SLICES)
                    cpu += tree_cpu_seconds(socat_pid) - before
                for key, values in times.items():
                    p50[key].values.append(percentile(values, 50))
                    p99[key].values.append(percentile(values, 99))
                added50.values.append(p50["socat bridge"].values[-1] - p50["direct pty"].values[-1])
                added99.values.append(p99["socat bridge"].values[-1] - p99["direct pty"].values[-1])
                socat_cpu.values.append(cpu / (SLICES * (count // SLICES)) * 1e6)
    await _paced(config, section)
    section.notes.append(
        "Bridge: `" + " ".join(socat_command("DEVICE", tcp_port=4001)) + "` (docs/multi-host.md); the "
        "emulators run in another process, socat in a third, the client drives both robots from one loop. "
        "On a real network add the round trip between the hosts (a wired LAN: a few tenths of a ms)."
    )
    return section


async def _paced(config: Config, section: Section) -> None:
    count = config.count(300, 40)
    share = section.add(Figure("paced 38400 baud: bridged rate / direct rate", "ratio"))
    async with emulator_fleet(2, baud=BAUD) as procs:
        direct, device = procs[0].ports
        async with socat_bridge(device) as (url, _), connected([direct, url]) as robots:
            for robot in robots:
                await _round_trips(robot, 10)
            for _ in range(config.repeats):
                spent = {0: 0.0, 1: 0.0}
                for _ in range(SLICES):
                    for index in (0, 1):
                        start = time.perf_counter()
                        await _round_trips(robots[index], count // SLICES)
                        spent[index] += time.perf_counter() - start
                share.values.append(spent[0] / spent[1])


def run(config: Config) -> Section:
    if shutil.which("socat") is None:
        section = Section(KEY, TITLE)
        section.notes.append("not measured: socat is not installed (apt-get install -y socat)")
        return section
    return asyncio.run(_measure(config))
