"""The ``scribbler-aio`` command (also ``python -m scribbler_aio``): a robot from the terminal.

``ports``, ``scan``, ``info``, ``demo``, ``beep``, ``name``, ``picture``, ``sensors`` (``--watch``: a live
view), ``drive`` (the keyboard), ``emulate`` and ``trace`` (the wire, decoded). Without ``--port`` (or
``$SCRIBBLER_PORT``) each runs against a built-in emulator; with one, on the real robot. Every failure is
one line on stderr with a hint, and an exit status from :mod:`~scribbler_aio.cli.failures`; ``--debug``
adds debug logging and the traceback. Arguments are checked before anything is opened.

Modules: ``parser`` (the options and ``--help``), ``app`` (``main``), ``failures`` (the error lines and
exit statuses), ``target`` (which port), ``commands``, ``scan``, ``sensors``, ``drive``, ``trace``, and
``terminal`` (the live view and key presses of the interactive ones).
"""

from __future__ import annotations

from .app import main
from .failures import CommandLineError, check_port
from .sensors import sensor_table

__all__ = ["CommandLineError", "check_port", "main", "sensor_table"]
