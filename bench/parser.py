"""(a) Parser throughput: complete replies per second through ReplyParser, chunked as a serial port does.

The parser holds one expectation at a time (the link writes the next command only after the reply), so
every reply is ``expect()`` then its bytes in chunks: whole (unpaced pty), echo then body (a paced
Scribbler 1: the echo arrives with the request, the body later), and 4-byte chunks (a small FIFO).
"""

from __future__ import annotations

import time

from scribbler_aio.protocol import commands as cmds
from scribbler_aio.protocol.parser import Expectation, Reply, ReplyParser

from ._common import Config, Figure, Section

KEY = "parser"
TITLE = "(a) parser throughput"

BODY11 = bytes([1, 1, 7, 0x3E, 0x12, 0x92, 0x3B, 0xA9, 0, 0, 0])  # the seed trace's sensor block


def _chunks(reply: bytes, pattern: str) -> list[bytes]:
    if pattern == "whole":
        return [reply]
    if pattern == "echo+body":
        return [reply[:9], reply[9:]]
    return [reply[i : i + 4] for i in range(0, len(reply), 4)]


def _rate(expectation: Expectation, chunks: list[bytes], count: int) -> float:
    parser = ReplyParser()
    expect, feed = parser.expect, parser.feed
    replies = 0
    start = time.perf_counter()
    for _ in range(count):
        expect(expectation)
        for chunk in chunks:
            for event in feed(chunk):
                replies += type(event) is Reply
    elapsed = time.perf_counter() - start
    assert replies == count, f"{replies} replies from {count}"
    return count / elapsed


def run(config: Config) -> Section:
    section = Section(KEY, TITLE)
    count = config.count(100_000, 5_000)
    cases = [
        ("GET_ALL", cmds.GET_ALL, ()),
        ("SET_MOTORS", cmds.SET_MOTORS, (150, 50)),
    ]
    for label, command, args in cases:
        packet = command.encode(*args)
        expectation = Expectation((packet,), command.reply.shape)
        reply = packet + BODY11
        for pattern in ("whole", "echo+body", "4-byte"):
            figure = section.add(
                Figure(
                    f"{label} replies (9+11 bytes), {pattern} chunks",
                    "replies/s",
                    target=">= 200000",
                    digits=4,
                )
            )
            chunks = _chunks(reply, pattern)
            _rate(expectation, chunks, count // 10)  # warm-up
            for _ in range(config.repeats):
                figure.values.append(_rate(expectation, chunks, count))
    section.notes.append(
        "Each reply is one `expect()` plus its chunks; several replies never share a chunk because the link "
        "writes the next command only after the previous reply (one expectation at a time)."
    )
    return section
