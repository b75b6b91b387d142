"""Checks of user arguments, raised as ValueError before anything is written (GUIDE.md "Style")."""

from __future__ import annotations

from typing import TypeVar

__all__ = ["choice", "read_text16", "seconds", "speed", "text16", "wheel_byte"]

T = TypeVar("T")


def choice(table: dict[str, T], key: str, what: str) -> T:
    try:
        return table[key]
    except (KeyError, TypeError):
        raise ValueError(f"{what} must be one of {', '.join(map(repr, table))}; got {key!r}") from None


def speed(value: float, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not -1.0 <= value <= 1.0:
        raise ValueError(f"{name} must be a number in -1.0..1.0, got {value!r}")
    return float(value)


def wheel_byte(value: float) -> int:
    """Myro's speed to wire byte: ``int((x + 1) * 100)``, 0 = full back, 100 = stop (protocol.md §5)."""
    return int((max(-1.0, min(1.0, value)) + 1.0) * 100)


def seconds(value: float | None) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0:
        raise ValueError(f"seconds must be a number >= 0 or None, got {value!r}")
    return float(value)


def text16(value: str, what: str) -> tuple[bytes, bytes]:
    if not isinstance(value, str):
        raise ValueError(f"{what} must be a str, got {value!r}")
    if len(value) > 16 or not all(0x20 <= ord(c) <= 0x7E for c in value):
        raise ValueError(f"{what} must be at most 16 printable ASCII characters, got {value!r}")
    raw = value.encode("ascii").ljust(16, b"\x00")  # NUL padded on the wire, as Myro's _write
    return raw[:8], raw[8:]


def read_text16(raw: bytes) -> str:
    # trailing NULs and spaces are padding: the factory name "Scribby" is stored space padded
    return raw.rstrip(b"\x00 ").decode("ascii", errors="replace")
