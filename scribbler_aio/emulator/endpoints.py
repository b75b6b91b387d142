"""The emulator's end of the cable: a pty's controller side, or a TCP server for ``socket://`` URLs.

Both deliver host bytes to ``on_data`` from event-loop callbacks and take host-bound bytes with a
non-blocking ``write``. A robot keeps transmitting when nobody listens, so each keeps a bounded backlog
and drops the oldest bytes beyond it rather than growing without end.
"""

from __future__ import annotations

import asyncio
import logging
import os
import termios
import tty
from collections.abc import Callable

__all__ = ["PtyEndpoint", "TcpEndpoint", "parse_tcp_address"]

logger = logging.getLogger(__name__)

MAX_BACKLOG = 64 * 1024


class PtyEndpoint:
    """A pty pair: clients open :attr:`port` (the follower); the emulator uses the controller.

    Both ends are raw before anyone can open the follower, and the emulator keeps its own follower fd
    open, so a client closing the port never makes the controller fail with EIO.
    """

    def __init__(self, on_data: Callable[[bytes], None]) -> None:
        self._loop = asyncio.get_running_loop()
        self._on_data = on_data
        controller, follower = os.openpty()
        try:
            for fd in (controller, follower):
                tty.setraw(fd, termios.TCSANOW)
            os.set_blocking(controller, False)
            self.port = os.ttyname(follower)
        except BaseException:
            os.close(controller)
            os.close(follower)
            raise
        self._controller = controller
        self._follower = follower
        self._backlog = bytearray()
        self._dropped = 0
        self._closed = False
        self._loop.add_reader(controller, self._on_readable)

    def write(self, data: bytes) -> None:
        if self._closed or not data:
            return
        if self._backlog:
            self._queue(data)
            return
        try:
            written = os.write(self._controller, data)
        except BlockingIOError:
            written = 0
        except OSError as exc:
            logger.warning("%s: write failed: %s", self.port, exc)
            return
        if written < len(data):
            self._queue(data[written:])
            self._loop.add_writer(self._controller, self._on_writable)

    def hang_up(self) -> None:
        """The dongle goes away: the client's reads fail (EIO) and the port path disappears."""
        self.close()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._loop.remove_reader(self._controller)
        self._loop.remove_writer(self._controller)
        os.close(self._controller)
        os.close(self._follower)

    def _queue(self, data: bytes) -> None:
        self._backlog += data
        excess = len(self._backlog) - MAX_BACKLOG
        if excess > 0:
            del self._backlog[:excess]
            if not self._dropped:
                logger.warning("%s: nobody reads the port, dropping the oldest output", self.port)
            self._dropped += excess

    def _on_writable(self) -> None:
        try:
            written = os.write(self._controller, self._backlog)
        except BlockingIOError:
            return
        except OSError as exc:
            logger.warning("%s: write failed: %s", self.port, exc)
            written = len(self._backlog)
        del self._backlog[:written]
        if not self._backlog:
            self._dropped = 0
            self._loop.remove_writer(self._controller)

    def _on_readable(self) -> None:
        try:
            data = os.read(self._controller, 4096)
        except BlockingIOError:
            return
        except OSError as exc:  # not expected while we hold the follower open
            logger.warning("%s: read failed, no longer reading: %s", self.port, exc)
            self._loop.remove_reader(self._controller)
            return
        if data:
            self._on_data(data)


class _ClientProtocol(asyncio.Protocol):
    def __init__(self, endpoint: TcpEndpoint) -> None:
        self._endpoint = endpoint
        self._transport: asyncio.Transport | None = None

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        assert isinstance(transport, asyncio.Transport)
        self._transport = transport
        self._endpoint.attach(transport)

    def data_received(self, data: bytes) -> None:
        if self._transport is not None and self._endpoint.is_current(self._transport):
            self._endpoint.on_data(data)

    def connection_lost(self, exc: Exception | None) -> None:
        if self._transport is not None:
            self._endpoint.detach(self._transport)
        self._transport = None


class TcpEndpoint:
    """A TCP server for one client at a time; a new client takes over the line from the previous one.

    A Protocol rather than ``asyncio.start_server``: there is no per-client handler task to track, and
    closing the server and the current transport leaves nothing running.
    """

    def __init__(self, on_data: Callable[[bytes], None]) -> None:
        self.on_data = on_data
        self.url = ""
        self._server: asyncio.Server | None = None
        self._client: asyncio.Transport | None = None

    async def start(self, host: str, port: int) -> str:
        loop = asyncio.get_running_loop()
        self._server = await loop.create_server(lambda: _ClientProtocol(self), host, port)
        bound_port = self._server.sockets[0].getsockname()[1]
        shown = f"[{host}]" if ":" in host else host
        self.url = f"socket://{shown}:{bound_port}"
        return self.url

    def is_current(self, transport: asyncio.Transport) -> bool:
        return transport is self._client

    def attach(self, transport: asyncio.Transport) -> None:
        previous, self._client = self._client, transport
        if previous is not None:
            logger.info("%s: a new client took over the line", self.url)
            previous.close()
        else:
            logger.debug("%s: client connected", self.url)

    def detach(self, transport: asyncio.Transport) -> None:
        if transport is self._client:
            self._client = None
            logger.debug("%s: client disconnected", self.url)

    def write(self, data: bytes) -> None:
        client = self._client
        if client is None or client.is_closing():
            return  # nobody on the line: the robot talks into the void
        if client.get_write_buffer_size() > MAX_BACKLOG:
            logger.warning("%s: client does not read, dropping %d bytes", self.url, len(data))
            return
        client.write(data)

    def hang_up(self) -> None:
        """Drop the current client; the server keeps listening, so a client can reconnect."""
        if self._client is not None:
            self._client.abort()
            self._client = None

    async def close(self) -> None:
        if self._client is not None:
            self._client.abort()
            self._client = None
        if self._server is not None:
            self._server.close()
            await self._server.wait_closed()
            self._server = None


def parse_tcp_address(text: str) -> tuple[str, int]:
    """``PORT``, ``:PORT``, ``HOST:PORT`` or ``[V6]:PORT``; the host defaults to 127.0.0.1."""
    host, sep, port_text = text.rpartition(":")
    if not sep:
        host, port_text = "", text
    host = host.strip("[]") or "127.0.0.1"
    try:
        port = int(port_text)
    except ValueError:
        raise ValueError(f"not a TCP port: {text!r}") from None
    if not 0 <= port <= 65535:
        raise ValueError(f"TCP port out of range: {port}")
    return host, port
