"""A minimal 8-bit grayscale PNG writer and reader (zlib only), for masks."""
import struct
import zlib

import numpy as np


def write_gray_png(path, mask):
    """Write a boolean or uint8 array (rows top to bottom) as a gray PNG;
    True becomes 255."""
    a = np.asarray(mask)
    if a.dtype == bool:
        a = a.astype(np.uint8) * 255
    h, w = a.shape
    raw = b"".join(b"\0" + a[y].astype(np.uint8).tobytes() for y in range(h))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    with open(path, "wb") as f:
        f.write(png)


def read_gray_png(path):
    """Read an 8-bit grayscale, non-interlaced PNG as written above (filter
    type 0 on every row) into a uint8 array."""
    with open(path, "rb") as f:
        data = f.read()
    at, idat, w, h = 8, b"", 0, 0
    while at < len(data):
        (length,) = struct.unpack_from(">I", data, at)
        kind = data[at + 4:at + 8]
        body = data[at + 8:at + 8 + length]
        if kind == b"IHDR":
            w, h, depth, color = struct.unpack_from(">IIBB", body)
            if depth != 8 or color != 0:
                raise ValueError(f"{path}: not an 8-bit gray PNG")
        elif kind == b"IDAT":
            idat += body
        at += 12 + length
    raw = zlib.decompress(idat)
    rows = np.frombuffer(raw, np.uint8).reshape(h, w + 1)
    if np.any(rows[:, 0] != 0):
        raise ValueError(f"{path}: only unfiltered rows are supported")
    return rows[:, 1:].copy()
