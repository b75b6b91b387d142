"""The house rule of issue 9: one job per module, so no module is over 400 lines (the command table,
one row per wire command, is the one exception)."""

from __future__ import annotations

from pathlib import Path

import scribbler_aio

PACKAGE = Path(scribbler_aio.__file__).resolve().parent
LIMIT = 400
EXCEPTED = {"protocol/commands.py"}


def lines_of(path: Path) -> int:
    return len(path.read_text(encoding="utf-8").splitlines())


def test_no_module_is_over_400_lines() -> None:
    sizes = {p.relative_to(PACKAGE).as_posix(): lines_of(p) for p in PACKAGE.rglob("*.py")}
    assert len(sizes) > 50  # the whole package was read
    over = {name: size for name, size in sizes.items() if size > LIMIT and name not in EXCEPTED}
    assert over == {}


def test_the_exception_is_still_needed() -> None:
    for name in EXCEPTED:
        assert lines_of(PACKAGE / name) > LIMIT, f"{name} fits now: drop it from EXCEPTED"
