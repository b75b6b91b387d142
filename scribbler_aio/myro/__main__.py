"""``python -m scribbler_aio.myro PROGRAM.py [ARGS...]``: run a Myro program unchanged.

The program's ``from myro import *`` (or ``import myro``) gets :mod:`scribbler_aio.myro`; everything else
runs as with ``python PROGRAM.py``. ``-c CODE`` runs a line of code the same way.
"""

from __future__ import annotations

import runpy
import sys
from collections.abc import Sequence

USAGE = "usage: python -m scribbler_aio.myro PROGRAM.py [ARGS...]  (or -c CODE)"


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help"):
        print(__doc__.strip() if __doc__ else "", USAGE, sep="\n\n")
        return 0 if args else 2
    from scribbler_aio import myro

    sys.modules["myro"] = myro  # the program's "from myro import *" finds this layer
    if args[0] == "-c":
        if len(args) < 2:
            print(USAGE, file=sys.stderr)
            return 2
        sys.argv = ["-c", *args[2:]]
        exec(compile(args[1], "<string>", "exec"), {"__name__": "__main__"})
        return 0
    sys.argv = args
    runpy.run_path(args[0], run_name="__main__")
    return 0


if __name__ == "__main__":
    sys.exit(main())
