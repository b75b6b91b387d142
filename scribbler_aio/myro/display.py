"""Myro's ``show(picture)``: inline in Jupyter, in a window where there is a display (Tk, no Pillow
needed), else saved as a PNG file whose path is printed, so a program over SSH still shows its result.

Windows are served by one Tk thread of their own, started on the first ``show``; like Myro's they stay
open while the program runs and close with it. One window per ``name``; showing again replaces its
picture.
"""

from __future__ import annotations

import base64
import importlib.util
import itertools
import os
import queue
import sys
import tempfile
import threading
from typing import Any

from ..picture import Picture as CorePicture
from .pictures import as_picture

__all__ = ["display_available", "in_jupyter", "show"]

_POLL_MS = 50  # how often the Tk thread looks for pictures to show
_saved = itertools.count(1)


def in_jupyter() -> bool:
    """True inside a Jupyter kernel (IPython's ZMQ shell), where pictures are shown inline."""
    shell = sys.modules.get("IPython")
    get = getattr(shell, "get_ipython", None)
    running = get() if callable(get) else None
    return running is not None and type(running).__name__ == "ZMQInteractiveShell"


def display_available() -> bool:
    """A screen a window can open on, and Tk to open it with."""
    if os.environ.get("SCRIBBLER_AIO_NO_WINDOW"):
        return False
    if sys.platform not in ("win32", "darwin") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        return False
    return importlib.util.find_spec("tkinter") is not None


class _Windows:
    """The Tk thread: it owns every Tk object; other threads only put (name, PNG) on its queue."""

    def __init__(self) -> None:
        self.pending: queue.Queue[tuple[str, bytes, str]] = queue.Queue()
        # what each window shows now, (title, width, height), written by the Tk thread once it is shown
        self.shown: dict[str, tuple[str, int, int]] = {}
        self.ready = threading.Event()
        self.error: BaseException | None = None
        self.thread = threading.Thread(target=self._run, name="scribbler_aio.myro show", daemon=True)
        self.thread.start()
        self.ready.wait()

    def _run(self) -> None:
        try:
            import tkinter

            root = tkinter.Tk()
            root.withdraw()
        except Exception as exc:  # no usable display after all
            self.error = exc
            self.ready.set()
            return
        windows: dict[str, tuple[Any, Any]] = {}

        def poll() -> None:
            while True:
                try:
                    name, png, title = self.pending.get_nowait()
                except queue.Empty:
                    break
                photo = tkinter.PhotoImage(
                    master=root, data=base64.b64encode(png).decode("ascii"), format="png"
                )
                if name not in windows or not windows[name][0].winfo_exists():
                    top = tkinter.Toplevel(root)
                    label = tkinter.Label(top)
                    label.pack()
                    windows[name] = (top, label)
                top, label = windows[name]
                top.title(title)
                label.configure(image=photo)
                label.image = photo  # keep a reference, or Tk shows nothing
                self.shown = {**self.shown, name: (title, photo.width(), photo.height())}
            root.after(_POLL_MS, poll)

        root.after(0, poll)
        self.ready.set()
        root.mainloop()


_windows: _Windows | None = None
_windows_lock = threading.Lock()


def _window_thread() -> _Windows | None:
    global _windows
    with _windows_lock:
        if _windows is None:
            _windows = _Windows()
        return None if _windows.error is not None else _windows


def _save(picture: CorePicture, name: str) -> str:
    folder = os.path.join(tempfile.gettempdir(), "scribbler_aio-pictures")
    os.makedirs(folder, exist_ok=True)
    safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in name) or "picture"
    path = os.path.join(folder, f"{safe}-{os.getpid()}-{next(_saved)}.png")
    with open(path, "wb") as f:
        f.write(picture.to_png())
    return path


def show(picture: object, name: str = "default") -> str | None:
    """Show ``picture``: inline in Jupyter, in a window titled "Myro: NAME", or, with no display, in a
    PNG file (its path is printed and returned)."""
    core = as_picture(picture).picture
    if in_jupyter():
        importlib.import_module("IPython.display").display(core)
        return None
    if display_available():
        windows = _window_thread()
        if windows is not None:
            windows.pending.put((str(name), core.to_png(), f"Myro: {name}"))
            return None
    path = _save(core, str(name))
    print(f"show(): no display here, so the picture is saved in {path}")
    return path
