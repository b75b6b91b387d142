"""The IPRE Fluke (v1, firmware 2.9.1) between the host and the robot (protocol.md §2.2-2.3).

The Fluke tracks the position inside the current 9-byte robot packet and looks only at the byte at
position 0: a Fluke command is answered here (unpadded, not echoed), anything else is forwarded to the
robot together with the next 8 bytes, whatever they are.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable, Mapping
from typing import Any

from ..protocol.codecs import ArgValue
from ..protocol.commands import PACKET_SIZE, Command, Opcode, Target, by_opcode
from .config import EmulatorConfig
from .trace import Hex

__all__ = ["Fluke", "FlukeHandler", "fluke_handlers"]

logger = logging.getLogger(__name__)

FlukeHandler = Callable[[Mapping[str, ArgValue]], object]

# The Fluke ends a GET_INFO line itself when the robot stays silent (after 100000 main-loop
# iterations, protocol.md §2.3); this is our stand-in for that count.
INFO_FALLBACK_SECONDS = 1.0


def fluke_handlers(config: EmulatorConfig) -> dict[Opcode, FlukeHandler]:
    """The Fluke's own commands, keyed by opcode: each takes the decoded arguments and returns the value
    for the command's reply codec. The table has no Target.FLUKE commands yet (issue 6 adds them)."""
    return {}


class Fluke:
    """Demultiplexes host bytes; relays robot bytes once the first robot command went through."""

    def __init__(
        self,
        config: EmulatorConfig,
        to_host: Callable[[bytes], None],
        to_robot: Callable[[bytes], None],
        on_request: Callable[[bytes], None],
        label: str = "emulator",
    ) -> None:
        self.config = config
        self.handlers: dict[Opcode, FlukeHandler] = fluke_handlers(config)
        self.lookup: Callable[[int], Command[Any] | None] = by_opcode
        self.label = label
        self.relaying = False
        self._to_host = to_host
        self._to_robot = to_robot
        self._on_request = on_request
        self._rx = bytearray()
        self._rx_event: asyncio.Event | None = None
        self._splice_comma = False
        self._splice_timer: asyncio.TimerHandle | None = None

    def feed(self, data: bytes) -> None:
        """Bytes from the host (Bluetooth side)."""
        self._rx += data
        if self._rx_event is not None:
            self._rx_event.set()

    def from_robot(self, data: bytes) -> None:
        """Bytes from the robot (UART0)."""
        if not self.relaying:
            # nothing is relayed before the first robot command, and what was pending then is
            # discarded (protocol.md §2.3): dropping it now is the same thing
            logger.debug("%s: fluke not relaying yet, dropped %s", self.label, Hex(data))
            return
        if self._splice_comma:
            data = b"," + data  # the first robot byte after "fluke:x.y.z" gets a comma (§2.3)
            self._splice_comma = False
        if self._splice_timer is not None and b"\n" in data:
            self._end_splice()
        self._to_host(data)

    def power_on(self) -> None:
        self._rx_event = asyncio.Event()
        self._rx.clear()
        self.relaying = False
        self._splice_comma = False

    async def run(self) -> None:
        """Serve host bytes until cancelled. Calls :meth:`power_on` unless done."""
        if self._rx_event is None:
            self.power_on()
        try:
            while True:
                first = (await self._take(1))[0]
                cmd = self.lookup(first)
                if cmd is not None and cmd.target is Target.FLUKE:
                    await self._serve(cmd, first)
                else:
                    await self._forward_packet(first)
        finally:
            self._end_splice()
            self._rx_event = None

    # -- internals -------------------------------------------------------------------------------------

    async def _take(self, limit: int) -> bytes:
        """At least one and at most ``limit`` host bytes; the Fluke blocks until they arrive."""
        event = self._rx_event
        assert event is not None
        while not self._rx:
            event.clear()
            await event.wait()
        chunk = bytes(self._rx[:limit])
        del self._rx[:limit]
        return chunk

    async def _serve(self, cmd: Command[Any], first: int) -> None:
        request = bytearray([first])
        while len(request) < cmd.request_size:
            request += await self._take(cmd.request_size - len(request))
        self._on_request(bytes(request))
        logger.debug("%s: fluke command %s", self.label, Hex(request))
        handler = self.handlers.get(cmd.opcode)
        if handler is None:
            logger.warning("%s: no emulator handler for Fluke command %s", self.label, cmd.name)
            return
        args = cmd.decode_request(bytes(request))
        value = handler(args)
        delay = cmd.reply_delay(args)
        if delay > 0:
            await asyncio.sleep(delay)
        self._to_host(cmd.reply.encode(value))

    async def _forward_packet(self, first: int) -> None:
        self.relaying = True  # the first robot command opens the relay (protocol.md §2.3)
        packet = bytearray([first])
        if first == Opcode.SET_MOTORS and self.config.fluke_forward:
            while len(packet) < 3:
                packet += await self._take(3 - len(packet))
            # fluke-forward orientation: left/right swapped and mirrored, 200 - x (protocol.md §2.3);
            # the robot echoes (and acts on) what it received, as in the seed's trace
            self._to_robot(bytes([first, (200 - packet[2]) & 0xFF, (200 - packet[1]) & 0xFF]))
        else:
            self._to_robot(bytes([first]))
        while len(packet) < PACKET_SIZE:
            chunk = await self._take(PACKET_SIZE - len(packet))
            packet += chunk
            self._to_robot(chunk)
        self._on_request(bytes(packet))
        if first == Opcode.GET_INFO:
            self._start_splice()

    def _start_splice(self) -> None:
        # placed after the whole echo, as protocol.md §2.3 recommends
        self._end_splice()
        self._to_host(b"fluke:" + self.config.fluke_version.encode("ascii"))
        self._splice_comma = True
        self._splice_timer = asyncio.get_running_loop().call_later(
            INFO_FALLBACK_SECONDS, self._robot_silent
        )

    def _robot_silent(self) -> None:
        self._splice_timer = None
        self._splice_comma = False
        self._to_host(b"\n")

    def _end_splice(self) -> None:
        if self._splice_timer is not None:
            self._splice_timer.cancel()
            self._splice_timer = None
