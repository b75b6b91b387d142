"""Short previews of arguments for error messages: the type and at most ``PREVIEW_CHARS`` of the repr.

An error message never carries a whole argument (a 100 MB bytes object, a 400-digit int), and building
the preview costs no more than the preview: long strings and bytes are cut before their repr is made.
Here, below the command table, so that the request parameters can use it; ``scribbler_aio.arguments``
re-exports it for the upper floors.
"""

from __future__ import annotations

import reprlib

__all__ = ["PREVIEW_CHARS", "preview"]

PREVIEW_CHARS = 40

_SHORT = reprlib.Repr()  # containers: their first few items only (keyword arguments need Python 3.12)
_SHORT.maxlevel = 2
_SHORT.maxtuple = _SHORT.maxlist = _SHORT.maxarray = _SHORT.maxdict = 4
_SHORT.maxset = _SHORT.maxfrozenset = _SHORT.maxdeque = 4
_SHORT.maxstring = _SHORT.maxlong = _SHORT.maxother = PREVIEW_CHARS


def preview(value: object) -> str:
    """``'abc' (str)``; for a long value ``'xxxxxxxx... (str, length 1000000)``; ``None`` for None."""
    if value is None:
        return "None"
    kind = type(value).__name__
    length: int | None = None
    if isinstance(value, str | bytes | bytearray):
        length = len(value)
        shown = repr(value[: PREVIEW_CHARS + 1])
    elif isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        # the repr of a huge int is slow, and refused beyond sys.get_int_max_str_digits()
        return f"an {kind} of {value.bit_length()} bits"
    else:
        if isinstance(value, memoryview):
            length = value.nbytes
        try:
            shown = _SHORT.repr(value)
        except Exception:  # a repr that fails must not hide the error being reported
            shown = f"<{kind} object>"
    cut = len(shown) > PREVIEW_CHARS
    if cut:
        shown = shown[:PREVIEW_CHARS] + "..."
    if length is not None and (cut or isinstance(value, memoryview)):
        return f"{shown} ({kind}, length {length})"
    return f"{shown} ({kind})"
