"""Reply codecs of the Fluke 2's dialect (docs/fluke2.md): its log, 3-byte run lengths, scaled blobs.

Both directions, like ``codecs.py``: the client decodes with them, the emulated Fluke 2 encodes.
"""

from __future__ import annotations

from ..errors import ProtocolError
from .codecs import ReplyCodec
from .fluke2_facts import BLOB_X_SHIFT, BLOB_Y_SHIFT, LOG_LIMIT, RLE_LIMIT
from .shapes import Fixed, LengthPrefixed

__all__ = ["FLUKE2_BLOB", "FLUKE2_LOG", "FLUKE2_RUN_LENGTHS"]

_RUN = 3  # a Fluke 2 run length is 3 bytes, big-endian (Myro and Calico _grab_blob_array)


class _LogText(ReplyCodec[str]):
    """GET_ERRORS: a 2-byte big-endian count, then that many bytes of the Fluke 2's log (text)."""

    shape = LengthPrefixed(2, "big", limit=LOG_LIMIT)

    def decode(self, data: bytes) -> str:
        # a log is ASCII text; a byte outside it (a garbled line) must not lose the rest of the log
        return bytes(data[2:]).decode("ascii", errors="replace")

    def encode(self, value: str) -> bytes:
        body = value.encode("ascii")
        if len(body) > LOG_LIMIT:
            raise ValueError(f"a Fluke 2 log holds at most {LOG_LIMIT} bytes, got {len(body)}")
        return len(body).to_bytes(2, "big") + body


class _RunLengths3(ReplyCodec[tuple[int, ...]]):
    """GET_RLE on a Fluke 2: a 2-byte byte count, then 3-byte big-endian run lengths in 4-pixel units,
    alternating outside / inside the colour box, outside first (a large picture's runs exceed 65535)."""

    shape = LengthPrefixed(2, "big", limit=RLE_LIMIT)

    def decode(self, data: bytes) -> tuple[int, ...]:
        body = data[2:]
        if len(body) % _RUN:
            raise ProtocolError(f"GET_RLE body of {len(body)} bytes is not a whole number of 3-byte runs")
        return tuple(int.from_bytes(body[i : i + _RUN], "big") for i in range(0, len(body), _RUN))

    def encode(self, value: tuple[int, ...]) -> bytes:
        body = b"".join(run.to_bytes(_RUN, "big") for run in value)
        return len(body).to_bytes(2, "big") + body


class _ScaledBlob(ReplyCodec[tuple[int, int, int]]):
    """GET_BLOB on a Fluke 2: pixel count (2 bytes), then x >> 3 and y >> 2 (one byte each); decoded
    back to picture coordinates (x << 3, y << 2) as Myro and Calico do. Encoding drops the low bits."""

    shape = Fixed(4)

    def decode(self, data: bytes) -> tuple[int, int, int]:
        return (int.from_bytes(data[0:2], "big"), data[2] << BLOB_X_SHIFT, data[3] << BLOB_Y_SHIFT)

    def encode(self, value: tuple[int, int, int]) -> bytes:
        count, x, y = value
        return count.to_bytes(2, "big") + bytes([x >> BLOB_X_SHIFT, y >> BLOB_Y_SHIFT])


FLUKE2_LOG: ReplyCodec[str] = _LogText()
FLUKE2_RUN_LENGTHS: ReplyCodec[tuple[int, ...]] = _RunLengths3()
FLUKE2_BLOB: ReplyCodec[tuple[int, int, int]] = _ScaledBlob()
