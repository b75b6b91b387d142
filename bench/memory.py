"""(f) Memory per connected robot: the Python objects it holds, and the process's resident set growth.

Each repeat is a fresh client process (``python -m bench.memory --child N``), so the allocator's history
does not leak between repeats: it connects one robot (imports, first-use caches), reads VmRSS and starts
``tracemalloc``, connects N more, reads both again and reports the deltas / N. Emulators run in other
processes.
"""

from __future__ import annotations

import argparse
import asyncio
import gc
import json
import subprocess
import sys
import tracemalloc
from collections.abc import Sequence

from ._common import Config, Figure, Section, connected, emulator_fleet

KEY = "memory"
TITLE = "(f) memory per connected robot"


def vm_rss_kib() -> int:
    """This process's resident set size in KiB (/proc/self/status VmRSS; ru_maxrss elsewhere)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    import resource

    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


async def _child(count: int, trace: bool) -> dict[str, float]:
    async with emulator_fleet(count + 1) as procs:
        ports = [p for proc in procs for p in proc.ports]
        async with connected(ports[:1]) as first:
            await first[0].get_all()
            gc.collect()
            before = vm_rss_kib()
            if trace:  # tracemalloc costs memory of its own: RSS is measured in a run without it
                tracemalloc.start()
            traced_before = tracemalloc.get_traced_memory()[0]
            async with connected(ports[1:]) as robots:
                await asyncio.gather(*(r.get_all() for r in robots))
                gc.collect()
                traced = tracemalloc.get_traced_memory()[0] - traced_before
                tracemalloc.stop()
                after = vm_rss_kib()
    return {
        "before_kib": before,
        "after_kib": after,
        "per_robot_kib": (after - before) / count,
        "python_kib": traced / 1024 / count,
    }


def run(config: Config) -> Section:
    section = Section(KEY, TITLE)
    count = config.count(100, 10)
    python = section.add(Figure(f"Python objects per connected robot ({count} robots, tracemalloc)", "KiB"))
    figure = section.add(Figure(f"RSS per connected robot ({count} robots)", "KiB"))
    for _ in range(config.repeats):
        for trace in (False, True):
            flags = ["--trace"] if trace else []
            out = subprocess.run(
                [sys.executable, "-m", "bench.memory", "--child", str(count), *flags],
                check=True,
                capture_output=True,
                text=True,
                timeout=300,
            )
            measured = json.loads(out.stdout.strip().splitlines()[-1])
            if trace:
                python.values.append(measured["python_kib"])
            else:
                figure.values.append(measured["per_robot_kib"])
    section.notes.append(
        "Python objects: `tracemalloc`'s traced memory after connecting the robots and one GET_ALL each, "
        "divided by their number (what the robots themselves hold: link, state, parser, session, events). "
        "RSS: the VmRSS delta over the same step in a run without tracemalloc, which also counts the "
        "allocator's arenas and the pty transports' buffers; the ptys' kernel buffers are not in it."
    )
    return section


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.memory")
    parser.add_argument("--child", type=int, required=True, help="connect this many robots, print JSON")
    parser.add_argument("--trace", action="store_true", help="measure Python objects with tracemalloc")
    args = parser.parse_args(argv)
    print(json.dumps(asyncio.run(_child(args.child, args.trace))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
