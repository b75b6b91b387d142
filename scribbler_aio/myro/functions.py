"""Myro's functions on the one global robot that ``init()`` connects, as old programs call them.

``init()`` replaces the global robot (closing the previous one) and, as Myro did, also puts it in the
builtins as ``robot``, so ``robot.forward(1, 1)`` works in any module of the program. A call before
``init()`` raises :class:`NotInitializedError` (Myro: "need to initialize robot"); ``stop()``, ``beep()``
and ``getInfo()`` work without a robot, as in Myro.
"""

from __future__ import annotations

import builtins
import contextlib
import threading
from collections.abc import Sequence
from typing import Any

from ..errors import ScribblerError
from .scribbler import WHOLE_NOTE, Scribbler
from .sensing import version

__all__ = [
    "NotInitializedError",
    "closeConnection",
    "getInfo",
    "getRobot",
    "getStartSong",
    "getVersion",
    "init",
    "initialize",
    "requestStop",
    "scaleDown",
    "scaleUp",
    "setStartSong",
    "stop",
    "beep",
    "translate",
    "rotate",
    "move",
    "forward",
    "backward",
    "turn",
    "turnLeft",
    "turnRight",
    "motors",
    "hardStop",
    "playSong",
    "playNote",
    "setVolume",
    "getVolume",
    "getLight",
    "getIR",
    "getLine",
    "getStall",
    "getAll",
    "getLastSensors",
    "get",
    "set",
    "setLED",
    "getName",
    "setName",
    "getPassword",
    "setPassword",
    "getData",
    "setData",
    "setSingleData",
    "setEchoMode",
    "restart",
    "update",
]

_current: Scribbler | None = None
_current_lock = threading.Lock()
_start_song = "tada"


class NotInitializedError(ScribblerError, RuntimeError):
    """A robot call before ``init()``."""


def _robot() -> Scribbler:
    """The robot ``init()`` connected (Myro's global robot)."""
    if _current is None:
        raise NotInitializedError("no robot yet: call init() first (init('sim') for the built-in emulator)")
    return _current


getRobot = _robot


def init(port: object = None) -> None:
    """Connect the global robot: a port (``"COM5"``, ``"/dev/rfcomm0"``), a COM number, a robot's name,
    ``"sim"`` for the built-in emulator, or nothing (``MYROROBOT``, else the one robot found). Prints
    Myro's "Hello, I'm NAME!"."""
    global _current
    with _current_lock:
        previous, _current = _current, None
        if previous is not None:
            with contextlib.suppress(ScribblerError):
                previous.close()
        _current = Scribbler(port)
        builtins.robot = _current  # type: ignore[attr-defined]  # Myro's builtin ``robot``


initialize = init


def closeConnection() -> None:
    _robot().close()


def stop() -> None:
    """Stop the robot (nothing happens before ``init()``, as in Myro)."""
    if _current is not None:
        _current.stop()


def beep(duration: Any = 0.5, frequency1: Any = None, frequency2: Any = None) -> None:
    """A tone on the robot; without a robot, the computer's bell (as Myro's computer.beep)."""
    if _current is None:
        print("beep!\a")
        return
    _current.beep(duration, frequency1, frequency2)


def scaleDown(loopCount: int) -> None:
    beep(0.5, 9000 - 200 * loopCount)


def scaleUp(loopCount: int) -> None:
    beep(0.5, 200 + 200 * loopCount)


def getInfo(*item: object) -> dict[str, str]:
    return _robot().getInfo(*item) if _current is not None else {"myro": version()}


def getVersion() -> str:
    return version()


def getStartSong() -> str:
    return _start_song


def setStartSong(songName: str) -> None:
    global _start_song
    _start_song = songName


def requestStop() -> None:
    """Myro's way to stop from another thread: stop the robot now."""
    stop()


def translate(amount: float) -> None:
    _robot().translate(amount)


def rotate(amount: float) -> None:
    _robot().rotate(amount)


def move(translate: float, rotate: float, seconds: float | None = None) -> None:
    _robot().move(translate, rotate, seconds)


def forward(speed: float = 1, seconds: float | None = None) -> None:
    _robot().forward(speed, seconds)


def backward(speed: float = 1, seconds: float | None = None) -> None:
    _robot().backward(speed, seconds)


def turn(direction: object, amount: float = 0.8, seconds: float | None = None) -> None:
    _robot().turn(direction, amount, seconds)


def turnLeft(speed: float = 1, seconds: float | None = None) -> None:
    _robot().turnLeft(speed, seconds)


def turnRight(speed: float = 1, seconds: float | None = None) -> None:
    _robot().turnRight(speed, seconds)


def motors(left: float, right: float, seconds: float | None = None) -> None:
    _robot().motors(left, right, seconds)


def hardStop() -> None:
    _robot().hardStop()


def playSong(song: Sequence[Sequence[Any]], wholeNoteDuration: float = WHOLE_NOTE) -> None:
    _robot().playSong(song, wholeNoteDuration)


def playNote(note: Sequence[Any], wholeNoteDuration: float = WHOLE_NOTE) -> None:
    _robot().playNote(note, wholeNoteDuration)


def setVolume(value: object) -> None:
    _robot().setVolume(value)


def getVolume() -> int | None:
    return _robot().getVolume()


def getLight(*position: object) -> Any:
    return _robot().getLight(*position)


def getIR(*position: object) -> Any:
    return _robot().getIR(*position)


def getLine(*position: object) -> Any:
    return _robot().getLine(*position)


def getStall() -> int:
    return _robot().getStall()


def getAll() -> dict[str, Any]:
    return _robot().getAll()


def getLastSensors() -> dict[str, Any]:
    return _robot().getLastSensors()


def get(sensor: str = "all", *position: object) -> Any:
    return _robot().get(sensor, *position)


def set(item: str, position: Any, value: Any = None) -> None:
    _robot().set(item, position, value)


def setLED(position: object, value: object) -> None:
    _robot().setLED(position, value)


def getName() -> str:
    return _robot().getName()


def setName(name: str) -> None:
    _robot().setName(name)


def getPassword() -> str:
    return _robot().getPassword()


def setPassword(password: str) -> None:
    _robot().setPassword(password)


def getData(*position: int) -> Any:
    return _robot().getData(*position)


def setData(position: int, value: int) -> None:
    _robot().setData(position, value)


def setSingleData(position: int, value: int) -> None:
    _robot().setSingleData(position, value)


def setEchoMode(value: object) -> None:
    _robot().setEchoMode(value)


def restart() -> None:
    _robot().restart()


def update() -> None:
    _robot().update()
