"""(d) Fleet scaling: many robots on one event loop, emulators in other processes.

Every robot runs GET_ALL back to back for a fixed window; per-robot rate = its commands / window. The
scaling figure is the *slowest* robot's rate over the single-robot rate of the same mode, measured in
the same run (target: every robot >= 0.9 of its single-robot paced rate).
"""

from __future__ import annotations

import asyncio
import statistics
import time

from scribbler_aio import Robot, RobotOptions

from ._common import BAUD, OPTIONS, Config, Figure, Section, connected, emulator_fleet, progress

KEY = "fleet"
TITLE = "(d) fleet scaling on one loop (GET_ALL back to back)"


async def _window(robots: list[Robot], seconds: float) -> list[float]:
    loop = asyncio.get_running_loop()
    go = asyncio.Event()

    async def drive(robot: Robot) -> int:
        await go.wait()
        stop_at = loop.time() + seconds
        done = 0
        while loop.time() < stop_at:
            await robot.get_all()
            done += 1
        return done

    tasks = [asyncio.create_task(drive(r)) for r in robots]
    await asyncio.sleep(0)
    go.set()
    counts = await asyncio.gather(*tasks)
    return [c / seconds for c in counts]


async def _measure(config: Config) -> Section:
    section = Section(KEY, TITLE)
    sizes = (1, 4) if config.quick else (1, 10, 50, 100)
    runs: list[tuple[bool, str, RobotOptions]] = [(True, "", OPTIONS), (False, "", OPTIONS)]
    for paced, suffix, options in runs:
        mode = ("paced" if paced else "unpaced") + suffix
        seconds = (0.5 if config.quick else 2.0) if paced else (0.3 if config.quick else 1.0)
        single: float | None = None
        for n in sizes:
            progress(f"fleet {mode} {n} robots")
            agg = section.add(Figure(f"{mode}, {n} robots: aggregate rate", "cmd/s", digits=4))
            per = section.add(Figure(f"{mode}, {n} robots: median per-robot rate", "cmd/s", digits=4))
            worst = section.add(
                Figure(
                    f"{mode}, {n} robots: slowest robot / single-robot rate",
                    "ratio",
                    target=">= 0.9" if paced else "",
                )
            )
            client_cpu = section.add(Figure(f"{mode}, {n} robots: client CPU per command", "us"))
            emu_cpu = section.add(Figure(f"{mode}, {n} robots: emulators' CPU per command", "us"))
            async with emulator_fleet(n, baud=BAUD if paced else None) as procs:
                ports = [p for proc in procs for p in proc.ports]
                async with connected(ports, options) as robots:
                    await _window(robots, 0.2)  # warm-up
                    for _ in range(config.repeats):
                        cpu0 = time.process_time()
                        emu0 = sum(proc.cpu_seconds() for proc in procs)
                        rates = await _window(robots, seconds)
                        commands = sum(rates) * seconds
                        client_cpu.values.append((time.process_time() - cpu0) / commands * 1e6)
                        emu_cpu.values.append(
                            (sum(proc.cpu_seconds() for proc in procs) - emu0) / commands * 1e6
                        )
                        agg.values.append(sum(rates))
                        per.values.append(statistics.median(rates))
                        worst.values.append(min(rates))
            if n == 1:
                single = per.median  # the single-robot rate of this mode, measured first
            assert single is not None
            worst.values[:] = [v / single for v in worst.values]
    section.notes.append(
        "The CPU rows say where the machine's 2 cores go: client process time and the emulator processes' "
        "time (/proc/PID/stat, 10 ms ticks) per command completed in the window. "
        "Emulators: 25 per helper process (`python -m bench.emulators`), so 100 robots use 4 processes; "
        "the client (all robots on one asyncio loop) and the emulators share the machine's cores."
    )
    return section


def run(config: Config) -> Section:
    return asyncio.run(_measure(config))
