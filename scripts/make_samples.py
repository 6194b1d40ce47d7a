#!/usr/bin/env python3
"""Regenerates the STL files of the samples (standard library only).

    python3 scripts/make_samples.py

samples/obstacle_dam_break/box.stl   a 0.16 x 0.40 x 0.24 m box centred on the origin
                                     (the scene turns it and sets it on the floor)
samples/valley_flood/terrain.stl     an open height field: a valley that falls along +x
                                     and meanders, 4.2 x 2.2 m (a 0.1 m margin around the
                                     4 x 2 m domain so every column of cells is covered)

The outputs are committed; rerunning this script reproduces them byte for byte.
"""

import math
import os
import struct

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def write_stl(path, triangles):
    """Binary STL; normals from the vertex order (counter-clockwise = outward)."""
    with open(path, "wb") as f:
        f.write(b"flip sample".ljust(80, b" "))
        f.write(struct.pack("<I", len(triangles)))
        for a, b, c in triangles:
            u = [b[i] - a[i] for i in range(3)]
            v = [c[i] - a[i] for i in range(3)]
            n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
            length = math.sqrt(sum(x * x for x in n)) or 1.0
            f.write(struct.pack("<3f", *[x / length for x in n]))
            for p in (a, b, c):
                f.write(struct.pack("<3f", *p))
            f.write(b"\0\0")


def cuboid(lo, hi):
    def corner(i):
        return (hi[0] if i & 1 else lo[0], hi[1] if i & 2 else lo[1], hi[2] if i & 4 else lo[2])

    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    tris = []
    for q in quads:
        a, b, c, d = (corner(i) for i in q)
        tris += [(a, b, c), (a, c, d)]
    return tris


def valley_height(x, y):
    """Ground height (m): a floor falling 8 cm per metre along x, a parabolic
    cross-section around a centre line that is straight at the reservoir
    (x < 1) and meanders below it, and a few gentle bumps."""
    centre = 1.0 + 0.3 * math.sin(1.6 * max(x - 1.0, 0.0))
    floor = 0.40 - 0.07 * x
    banks = 0.55 * (y - centre) ** 2
    bumps = 0.015 * math.sin(7.0 * x) * math.cos(5.0 * y)
    return floor + banks + bumps


def heightfield(f, x0, x1, y0, y1, n, m):
    def p(i, j):
        x = x0 + (x1 - x0) * i / n
        y = y0 + (y1 - y0) * j / m
        return (x, y, f(x, y))

    tris = []
    for j in range(m):
        for i in range(n):
            tris += [(p(i, j), p(i + 1, j), p(i + 1, j + 1)), (p(i, j), p(i + 1, j + 1), p(i, j + 1))]
    return tris


def main():
    box = os.path.join(ROOT, "samples", "obstacle_dam_break", "box.stl")
    write_stl(box, cuboid((-0.08, -0.20, -0.12), (0.08, 0.20, 0.12)))
    terrain = os.path.join(ROOT, "samples", "valley_flood", "terrain.stl")
    write_stl(terrain, heightfield(valley_height, -0.1, 4.1, -0.1, 2.1, 84, 44))
    for path in (box, terrain):
        print(f"{os.path.relpath(path, ROOT)}: {os.path.getsize(path)} bytes")


if __name__ == "__main__":
    main()
