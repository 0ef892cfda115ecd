#!/usr/bin/env python3
"""Checks that a PNG an example wrote is a real picture: the expected size, lit (not black) and not
uniform (a scene, not a cleared target). Usage: check_png.py FILE WIDTH HEIGHT.

A decoder of its own (zlib and the five row filters of the PNG specification) so that it needs
nothing the CI machine lacks and shares no code with the engine it judges."""
import struct
import sys
import zlib


def decode(path):
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise SystemExit(f"{path}: not a PNG")
    pos, idat, header = 8, b"", None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
    width, height, depth, colour, _, _, interlace = header
    channels = {0: 1, 2: 3, 4: 2, 6: 4}[colour]
    if depth != 8 or interlace:
        raise SystemExit(f"{path}: only 8-bit, non-interlaced PNGs are checked (depth {depth})")
    raw, stride, bpp = zlib.decompress(idat), width * channels, channels
    rows, prev = [], bytearray(stride)
    for y in range(height):
        kind, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], prev[i - bpp] if i >= bpp else 0
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return width, height, channels, rows


def main():
    path, want_w, want_h = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    width, height, channels, rows = decode(path)
    if (width, height) != (want_w, want_h):
        raise SystemExit(f"{path}: {width}x{height}, expected {want_w}x{want_h}")
    # Luma of every 4th pixel of every 4th row: enough to judge, cheap in Python at 1080p.
    luma = [
        (row[x * channels] * 2 + row[x * channels + 1] * 5 + row[x * channels + 2]) / 8
        for row in rows[::4] for x in range(0, width, 4)
    ]
    mean = sum(luma) / len(luma)
    spread = (sum((v - mean) ** 2 for v in luma) / len(luma)) ** 0.5
    bright = max(luma)
    # A lit scene has bright highlights and a spread of tones; a cleared or unlit target is one
    # flat colour (spread 0) or black (max near 0). Measured on lavapipe (2026-12-21): the demo
    # max 200 / spread 28.1, custom_material 179 / 28.2, world_threads' frames 175-204 /
    # 18.1-31.4, the helmet 255 / 12.9. The bounds sit about half-way below the lowest of each
    # and far above a flat or black image.
    if bright < 96 or spread < 8:
        raise SystemExit(f"{path}: not a lit scene (max luma {bright:.0f}, spread {spread:.1f}, mean {mean:.1f})")
    print(f"{path}: {width}x{height}, luma mean {mean:.1f}, spread {spread:.1f}, max {bright:.0f}")


main()
