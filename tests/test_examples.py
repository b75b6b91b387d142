"""The embedding examples run against the built-in emulator and exit cleanly."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def run_example(name: str, *args: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run(
        [sys.executable, str(ROOT / "examples" / name), *args],
        capture_output=True, text=True, timeout=60, env=env, check=False,
    )  # fmt: skip


def test_sensor_server_serves_concurrent_requests_from_one_robot() -> None:
    result = run_example("sensor_server.py", "--once")
    assert result.returncode == 0, result.stderr
    bodies = [json.loads(line) for line in result.stdout.splitlines()]
    assert len(bodies) == 5
    for body in bodies:
        assert body["robot"] == "Scribby"
        assert body["light"] == [1854, 4754, 15273]
        assert body["ir"] == [1, 1]


def test_square_under_anyio_run() -> None:
    result = run_example("anyio_square.py")
    assert result.returncode == 0, result.stderr
    assert "drives a square" in result.stdout
    assert result.stdout.count("done, light") == 4
