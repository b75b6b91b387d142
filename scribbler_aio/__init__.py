"""scribbler_aio: an asyncio protocol stack for the Scribbler robot and its IPRE Fluke dongle.

>>> async with scribbler_aio.connect("/dev/rfcomm0") as robot:   # doctest: +SKIP
...     await robot.forward(0.5, seconds=1)

The asyncio layers (link, robot, transport...) load on first use, so ``import scribbler_aio.protocol``
stays free of asyncio and serial libraries (the sans-I/O core can be used on its own).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from .errors import (
    CommandTimeoutError,
    ConnectionLostError,
    FlukeRequiredError,
    PortOpenError,
    ProtocolError,
    ScribblerError,
)
from .options import RobotOptions
from .protocol import commands
from .protocol.models import Announcement, BinarySensors, RobotInfo, SensorReading

if TYPE_CHECKING:
    from .events import BroadcastHeard, ConnectionLost, Reinitialized, RobotEvent
    from .link import LinkStats
    from .robot import Robot, connect

__version__ = "0.1.0.dev0"

# public names of the asyncio layers: name -> module (add new ones here and under TYPE_CHECKING)
_LAZY = {
    "BroadcastHeard": ".events",
    "ConnectionLost": ".events",
    "Reinitialized": ".events",
    "RobotEvent": ".events",
    "LinkStats": ".link",
    "Robot": ".robot",
    "connect": ".robot",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'scribbler_aio' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


__all__ = [
    "Announcement",
    "BinarySensors",
    "BroadcastHeard",
    "CommandTimeoutError",
    "ConnectionLost",
    "ConnectionLostError",
    "FlukeRequiredError",
    "LinkStats",
    "PortOpenError",
    "ProtocolError",
    "Reinitialized",
    "Robot",
    "RobotEvent",
    "RobotInfo",
    "RobotOptions",
    "ScribblerError",
    "SensorReading",
    "__version__",
    "commands",
    "connect",
]
