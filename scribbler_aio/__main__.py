"""``python -m scribbler_aio demo``: the same as the ``scribbler-aio`` command."""

from __future__ import annotations

import sys

from .cli import main

sys.exit(main())
