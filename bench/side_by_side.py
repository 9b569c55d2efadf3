#!/usr/bin/env python3
"""A contact sheet of image pairs, each row LEFT | RIGHT at half size: side_by_side.py OUT.png
L1.png R1.png [L2.png R2.png ...]. 8-bit RGB or RGBA PNGs of one size; the standard library
only (zlib), so it runs where Pillow is not installed."""
import struct
import sys
import zlib


def read_png(path):
    data = open(path, "rb").read()
    i, idat = 8, b""
    while i < len(data):
        n = struct.unpack(">I", data[i:i + 4])[0]
        kind, body = data[i + 4:i + 8], data[i + 8:i + 8 + n]
        i += 12 + n
        if kind == b"IHDR":
            w, h, depth, colour = struct.unpack(">IIBB", body[:10])
        elif kind == b"IDAT":
            idat += body
    if depth != 8 or colour not in (2, 6):
        sys.exit(f"{path}: only 8-bit RGB or RGBA PNGs")
    bpp = 3 if colour == 2 else 4
    raw, stride = zlib.decompress(idat), w * bpp
    rows, prev, k = [], bytearray(stride), 0
    for _ in range(h):
        f = raw[k]
        line = bytearray(raw[k + 1:k + 1 + stride])
        k += 1 + stride
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if f == 1:
                line[x] = (line[x] + a) & 255
            elif f == 2:
                line[x] = (line[x] + b) & 255
            elif f == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    return w, h, bpp, rows


def half(img):
    w, h, bpp, rows = img
    return [bytes(rows[y][x * bpp + c] for x in range(0, w, 2) for c in range(3)) for y in range(0, h, 2)]


def main():
    out, images = sys.argv[1], sys.argv[2:]
    sheet = []
    for left, right in zip(images[0::2], images[1::2]):
        a, b = half(read_png(left)), half(read_png(right))
        sheet += [ra + rb for ra, rb in zip(a, b)]
    w = len(sheet[0]) // 3
    raw = b"".join(b"\x00" + r for r in sheet)

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, len(sheet), 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    open(out, "wb").write(png)


main()
