"""The docs' command list, generated from the command table (``python -m scribbler_aio.protocol.reference``).

README.md embeds this output between markers; a test keeps the two in step.
"""

from __future__ import annotations

from .commands import COMMANDS, Command, Target
from .shapes import Fixed, Line, NoReply

__all__ = ["command_table_markdown"]


def _reply(command: Command[object]) -> str:
    shape = command.reply.shape
    echo = "echo + " if command.echoed and command.target is Target.ROBOT else ""
    if isinstance(shape, Fixed):
        body = "sensor block (11)" if command.updates_sensors else f"{shape.size} bytes"
    elif isinstance(shape, Line):
        body = "text line to `\\n`"
    else:
        assert isinstance(shape, NoReply)
        body = "nothing"
    return echo + body


def command_table_markdown() -> str:
    rows = ["| opcode | command | arguments | reply | what it does |", "|---:|---|---|---|---|"]
    for command in sorted(COMMANDS, key=lambda c: (c.target.value, int(c.opcode))):
        args = ", ".join(f"{p.name} ({p.size} B)" if p.size > 1 else p.name for p in command.params) or "-"
        rows.append(
            f"| {int(command.opcode)} | `{command.name}` | {args} | {_reply(command)} | {command.summary} |"
        )
    return "\n".join(rows)


if __name__ == "__main__":
    print(command_table_markdown())
