"""Sans-I/O core of scribbler_aio: the command table, codecs, the reply parser and the link state.

Pure: bytes in, events out. Nothing here imports asyncio or touches a clock, so it can be driven by any
I/O layer (or a test) and fuzzed deterministically.
"""

from __future__ import annotations

from . import commands
from .codecs import Param, ReplyCodec
from .commands import COMMANDS, PACKET_SIZE, Command, Opcode, Target, by_name, by_opcode
from .dialect import Dialect, dialect_for
from .fluke_versions import FlukeDialect, FlukeVersion, classify_fluke
from .link_state import Begun, Completed, Failed, Held, LinkEvent, LinkState, ResetHeard, StrayBytes
from .models import Announcement, BinarySensors, Model, RobotInfo, SensorReading
from .parser import (
    Broadcast,
    Event,
    Expectation,
    Garbage,
    ParserState,
    Reply,
    ReplyFailed,
    ReplyParser,
    broadcast_name,
)
from .shapes import Fixed, Line, NoReply, ReplyShape
from .wire import BROADCAST_MAGIC, BROADCAST_SIZE, broadcast_frame, fluke_rewrite_motors

__all__ = [
    "BROADCAST_MAGIC",
    "BROADCAST_SIZE",
    "COMMANDS",
    "PACKET_SIZE",
    "Announcement",
    "BinarySensors",
    "Broadcast",
    "Command",
    "Dialect",
    "Event",
    "Expectation",
    "Fixed",
    "FlukeDialect",
    "FlukeVersion",
    "Garbage",
    "Line",
    "Model",
    "NoReply",
    "Opcode",
    "Param",
    "ParserState",
    "Reply",
    "ReplyCodec",
    "ReplyFailed",
    "ReplyParser",
    "ReplyShape",
    "RobotInfo",
    "SensorReading",
    "Target",
    "Begun",
    "Completed",
    "Failed",
    "Held",
    "LinkEvent",
    "LinkState",
    "ResetHeard",
    "StrayBytes",
    "broadcast_frame",
    "broadcast_name",
    "by_name",
    "by_opcode",
    "classify_fluke",
    "commands",
    "dialect_for",
    "fluke_rewrite_motors",
]
