"""``python -m scribbler_aio.emulator``: serve an emulated robot until SIGINT/SIGTERM.

The first stdout line is the port to open: a pty path, or ``socket://HOST:PORT`` with ``--tcp`` (and on
systems without ptys). The options are defined in ``command.py``, shared with ``scribbler-aio emulate``.
"""

from __future__ import annotations

import sys

from .command import main

if __name__ == "__main__":
    sys.exit(main())
