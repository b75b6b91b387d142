"""The docs' command list, generated from the command table (``python -m scribbler_aio.protocol.reference``).

README.md embeds this output between markers; a test keeps the two in step.
"""

from __future__ import annotations

from .codecs import Param
from .commands import COMMANDS, Command, Target
from .shapes import Fixed, LengthPrefixed, Line, NoReply, UntilMarker

__all__ = ["command_table_markdown"]


def _reply(command: Command[object]) -> str:
    shape = command.reply.shape
    echo = "echo + " if command.echoed and command.target is Target.ROBOT else ""
    if isinstance(shape, Fixed):
        body = "sensor block (11)" if command.updates_sensors else f"{shape.size} bytes"
    elif isinstance(shape, Line):
        body = "text line to `\\n`"
    elif isinstance(shape, LengthPrefixed):
        order = "LE" if shape.byteorder == "little" else "BE"
        body = f"{shape.prefix_size}-byte {order} length + data"
    elif isinstance(shape, UntilMarker):
        body = f"data to `{shape.marker.hex(' ')}` + {shape.trailer} bytes"
    else:
        assert isinstance(shape, NoReply)
        body = "nothing"
    return echo + body


def _argument(param: Param) -> str:
    if param.counted:
        return f"{param.name} (count + bytes)"
    return f"{param.name} ({param.size} B)" if param.size > 1 else param.name


def command_table_markdown() -> str:
    rows = ["| opcode | command | arguments | reply | what it does |", "|---:|---|---|---|---|"]
    for command in sorted(COMMANDS, key=lambda c: (c.target.value != "robot", int(c.opcode))):
        args = ", ".join(_argument(p) for p in command.params) or "-"
        name = f"`{command.name}`" + (" (Fluke)" if command.target is Target.FLUKE else "")
        summary = command.summary + (f" **({command.hazard})**" if command.hazard else "")
        rows.append(f"| {int(command.opcode)} | {name} | {args} | {_reply(command)} | {summary} |")
    return "\n".join(rows)


if __name__ == "__main__":
    print(command_table_markdown())
