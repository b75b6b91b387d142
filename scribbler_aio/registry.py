"""Which ports this process's connected robots own, so discovery never opens them (and two Robot
objects never share one port, which would interleave their packets)."""

from __future__ import annotations

import os

from .errors import ScribblerError

__all__ = ["claim", "is_claimed", "owned_ports", "release"]

_owned: set[str] = set()


def _key(port: str) -> str:
    if "://" in port:
        return port
    return os.path.realpath(port)  # /dev/serial/by-id/... and /dev/ttyUSB0 are the same port


def claim(port: str) -> None:
    key = _key(port)
    if key in _owned:
        raise ScribblerError(f"{port}: already in use by another Robot in this process")
    _owned.add(key)


def release(port: str) -> None:
    _owned.discard(_key(port))


def is_claimed(port: str) -> bool:
    return _key(port) in _owned


def owned_ports() -> frozenset[str]:
    return frozenset(_owned)
