"""Which Fluke a version string means: the Fluke 1 or the Fluke 2 dialect (docs/fluke2.md "Detection").

GET_INFO's line carries the dongle's version (``fluke:2.9.1`` from a Fluke 1, ``fluke:3.0.9`` from a
Fluke 2). Myro and Calico pick the dialect from its major number; so does :func:`classify_fluke`:

* below 3: a Fluke 1 (2.9.1 is the last Fluke 1 firmware);
* 3.0.x: a Fluke 2, the series the clients were written against (3.0.5, 3.0.9);
* any other 3.x, and 4.x: a Fluke 2, with a warning: newer than anything the clients knew;
* 5 and above: a Fluke 2 as well, with a warning. Myro treats every version >= 3 as a Fluke 2, and
  speaking the Fluke 1 dialect to a Fluke 2 desynchronises the link (its 8-byte SET_WINDOW);
* no readable major number: a Fluke 1 with a warning (what every dongle spoke before the Fluke 2).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

__all__ = ["FlukeDialect", "FlukeVersion", "classify_fluke"]

FlukeDialect = Literal["fluke1", "fluke2"]

_FLUKE2_MAJOR = 3


@dataclass(frozen=True, slots=True)
class FlukeVersion:
    """A dongle's version string, read: its leading numbers, the dialect it speaks, and a warning
    when the version is outside the ones the clients know."""

    text: str
    numbers: tuple[int, ...]
    dialect: FlukeDialect
    warning: str | None = None

    def at_least(self, *numbers: int) -> bool:
        """The version is ``numbers`` or later (missing parts count as 0)."""
        width = max(len(self.numbers), len(numbers))
        return self.numbers + (0,) * (width - len(self.numbers)) >= numbers + (0,) * (width - len(numbers))


def _numbers(text: str) -> tuple[int, ...]:
    numbers: list[int] = []
    for part in text.strip().split("."):
        digits = ""
        for char in part.strip():
            if not char.isdigit():
                break
            digits += char
        if not digits:
            break
        numbers.append(int(digits))
        if len(digits) != len(part.strip()):
            break  # "3.0.9b": the numbers end at the first suffix
    return tuple(numbers)


def classify_fluke(version: str) -> FlukeVersion:
    """The dialect a Fluke reporting ``version`` (e.g. ``"3.0.9"``) speaks."""
    if not isinstance(version, str):
        raise TypeError(f"a Fluke version is a str, got {type(version).__name__}")
    numbers = _numbers(version)
    if not numbers:
        why = f"Fluke version {version!r} is not a version number; speaking the Fluke 1 dialect"
        return FlukeVersion(version, numbers, "fluke1", why)
    major = numbers[0]
    if major < _FLUKE2_MAJOR:
        return FlukeVersion(version, numbers, "fluke1")
    if major == _FLUKE2_MAJOR and numbers[1:2] in ((), (0,)):
        return FlukeVersion(version, numbers, "fluke2")
    newer = "far newer than" if major > _FLUKE2_MAJOR + 1 else "newer than"
    why = (
        f"Fluke version {version} is {newer} the Fluke 2 firmware the clients know (3.0.x); "
        "speaking the Fluke 2 dialect"
    )
    return FlukeVersion(version, numbers, "fluke2", why)
