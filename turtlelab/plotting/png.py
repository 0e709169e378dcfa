"""PNG bytes of a rendered picture, made for speed: a slider panel sends one per change, and
every lab figure is one.

Pillow's encoder tries PNG's five row filters on every row and keeps the best; on a plot,
mostly runs of one colour, deflate packs the unfiltered rows as well, and the filtering takes
longer than the deflating. Here each row is left unfiltered (filter type 0) and deflated at
zlib's quickest level; the format is PNG's own (signature, IHDR, IDAT, IEND).
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

from ..errors import ConfigError

__all__ = ["encode_png"]


def encode_png(rgba: np.ndarray) -> bytes:
    """A PNG of the picture ``rgba`` (height, width, 4) uint8, made for speed: a panel sends one per change.

    RGB when every pixel is opaque (a quarter fewer bytes), each row unfiltered (filter type 0)
    and deflated at zlib's quickest level. A plot is mostly runs of one colour, which deflate
    packs as well unfiltered as after PNG's per-row filters; trying those filters on every row
    (what Pillow's encoder always does) takes longer than the deflating itself.
    """
    rgba = np.asarray(rgba)
    if rgba.dtype != np.uint8 or rgba.ndim != 3 or rgba.shape[2] != 4:
        raise ConfigError(f"rgba must be a (height, width, 4) uint8 array, got {rgba.dtype} of shape {rgba.shape}")
    height, width, _ = rgba.shape
    opaque = bool(rgba[..., 3].min() == 255) if rgba.size else True
    channels, colour_type = (3, 2) if opaque else (4, 6)  # PNG's colour types: 2 RGB, 6 RGBA
    rows = np.zeros((height, 1 + width * channels), dtype=np.uint8)  # each row: its filter byte (0), then its pixels
    rows[:, 1:] = rgba[..., :channels].reshape(height, width * channels)

    def chunk(kind: bytes, data: bytes) -> bytes:  # length, type, data, CRC-32 of type and data
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", width, height, 8, colour_type, 0, 0, 0)  # 8 bits a channel, deflate, no interlace
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows, 1)) + chunk(b"IEND", b"")
