"""Embed a robot in an async app: a tiny HTTP server that serves live sensor readings as JSON.

    python examples/sensor_server.py                  # emulated robot, http://127.0.0.1:8080/sensors
    python examples/sensor_server.py --port /dev/rfcomm0 --http 8080
    python examples/sensor_server.py --once           # serve, fetch /sensors 5 times at once, exit

The robot and the server share one event loop: any number of HTTP requests may ask for readings at the
same time; the robot's link serialises them on the wire. Only the standard library is used, so the same
pattern drops into aiohttp, FastAPI or a GUI's event loop unchanged.
"""

from __future__ import annotations

import asyncio
import dataclasses
import json
import sys

import scribbler_aio
from scribbler_aio import Robot, ScribblerError
from scribbler_aio.script import robot_port, run_script, script_parser


async def handle(robot: Robot, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
    try:
        request = await reader.readline()
        while (await reader.readline()).strip():
            pass  # headers
        path = request.split()[1].decode() if len(request.split()) > 1 else "/"
        if path == "/sensors":
            try:
                async with asyncio.timeout(5):
                    reading = await robot.get_all()
                status, body = "200 OK", {"robot": robot.name, **dataclasses.asdict(reading)}
            except (ScribblerError, TimeoutError) as exc:
                status, body = "503 Service Unavailable", {"error": str(exc)}
        else:
            status, body = "404 Not Found", {"error": f"no such page: {path}; try /sensors"}
        payload = json.dumps(body).encode()
        writer.write(
            f"HTTP/1.1 {status}\r\nContent-Type: application/json\r\nContent-Length: {len(payload)}\r\n"
            "Connection: close\r\n\r\n".encode() + payload
        )
        await writer.drain()
    finally:
        writer.close()
        await writer.wait_closed()


async def fetch(host: str, port: int, path: str) -> str:
    reader, writer = await asyncio.open_connection(host, port)
    writer.write(f"GET {path} HTTP/1.1\r\nHost: {host}\r\n\r\n".encode())
    await writer.drain()
    response = await reader.read()
    writer.close()
    await writer.wait_closed()
    return response.split(b"\r\n\r\n", 1)[1].decode()


async def main(port: str | None, http_port: int, once: bool) -> None:
    async with robot_port(port, robot="scribbler2") as where, scribbler_aio.connect(where) as robot:
        try:
            server = await asyncio.start_server(lambda r, w: handle(robot, r, w), "127.0.0.1", http_port)
        except OSError as exc:
            raise OSError(f"cannot serve HTTP on 127.0.0.1:{http_port}: {exc.strerror or exc}") from exc
        bound = server.sockets[0].getsockname()[1]
        async with server:
            if once:
                # several clients at once, one robot: each gets its own complete reading
                bodies = await asyncio.gather(*(fetch("127.0.0.1", bound, "/sensors") for _ in range(5)))
                for body in bodies:
                    print(body)
                return
            print(f"serving {robot.name}'s sensors on http://127.0.0.1:{bound}/sensors (Ctrl-C to stop)")
            await server.serve_forever()


if __name__ == "__main__":
    parser = script_parser(__doc__)
    parser.add_argument("--http", type=int, default=8080, help="HTTP port (0 picks a free one)")
    parser.add_argument("--once", action="store_true", help="fetch /sensors five times at once, then exit")
    args = parser.parse_args()
    if not 0 <= args.http <= 65535:
        parser.error(f"--http must be a TCP port (0 to 65535), got {args.http}")
    status = run_script(lambda: main(args.port, 0 if args.once else args.http, args.once), debug=args.debug)
    sys.exit(0 if status == 130 else status)  # Ctrl-C is how the server is meant to stop
