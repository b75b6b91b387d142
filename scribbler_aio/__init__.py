"""scribbler_aio: an asyncio protocol stack for the Scribbler robot and its IPRE Fluke dongle.

>>> async with scribbler_aio.connect("/dev/rfcomm0") as robot:   # doctest: +SKIP
...     await robot.forward(0.5, seconds=1)
"""

from __future__ import annotations

from .errors import (
    CommandTimeoutError,
    ConnectionLostError,
    FlukeRequiredError,
    ProtocolError,
    ScribblerError,
)
from .events import BroadcastHeard, ConnectionLost, Reinitialized, RobotEvent
from .link import LinkStats
from .options import RobotOptions
from .protocol import commands
from .protocol.models import Announcement, BinarySensors, RobotInfo, SensorReading
from .robot import Robot, connect
from .transport import PortOpenError

__version__ = "0.1.0.dev0"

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
