"""``python -m examples.dashboard``: see :mod:`examples.dashboard.app`."""

import sys

from .app import main

sys.exit(main())
