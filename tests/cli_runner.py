"""Running ``python -m scribbler_aio`` from async tests, whose emulator serves on the same event loop.

``subprocess.run`` would block that loop, so the emulator could not answer: the command runs with
``asyncio.create_subprocess_exec`` instead. ``$SCRIBBLER_PORT`` is removed unless a test sets it.
"""

from __future__ import annotations

import asyncio
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def cli_env(**extra: str) -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.pop("SCRIBBLER_PORT", None)
    env.update(extra)
    return env


async def run_cli_async(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    process = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "scribbler_aio", *args,
        stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE, env=env or cli_env(),
    )  # fmt: skip
    try:
        out, err = await asyncio.wait_for(process.communicate(), timeout=60)
    except BaseException:
        process.kill()
        await process.wait()
        raise
    assert process.returncode is not None
    return subprocess.CompletedProcess(list(args), process.returncode, out.decode(), err.decode())
