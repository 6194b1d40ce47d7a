#!/usr/bin/env python3
"""Write a small flip cache following docs/cache-format.md exactly (pure Python).

Independent of the add-on's reader (uses struct), so tests compare the add-on
against values computed here.  Usage:
    python3 make_cache.py OUT_DIR [--frames 4] [--count 500] [--mesh] [--incomplete]
                          [--whitewater] [--extras]

--whitewater writes whitewater/frame_NNNNNN.ply (x y z vx vy vz id type life, 33 bytes
a particle) and the manifest's "whitewater" fields; --extras gives the liquid points
the extra properties speed vorticity age source and the manifest "point_sources".
"""

import argparse
import json
import math
import os
import struct
import sys

RADIUS = 0.0078125
CELL = 0.03125
WW_RADIUS = 0.004
WW_MAX = 5000
POINT_SOURCES = ["fluid[0]", "sources[0]"]


def point_count(frame, count):
    """Particles in a frame: varies per frame so a test can tell frames apart."""
    return count - 3 * (frame - 1)


def particle(frame, i):
    """(x, y, z, vx, vy, vz, id) of particle i at frame (deterministic)."""
    t = (frame - 1) / 30.0
    x = 0.05 + (i % 17) * 0.02 + 0.1 * t
    y = 0.05 + ((i // 17) % 13) * 0.03
    z = 0.02 + (i // 221) * 0.025 + 0.001 * frame
    vx = 0.5 + 0.001 * i
    vy = -0.25 * frame
    vz = math.sin(i * 0.1)
    return (x, y, z, vx, vy, vz, i)


def point_extras(frame, i):
    """(speed, vorticity, age, source) of liquid particle i at frame (--extras)."""
    p = particle(frame, i)
    speed = math.sqrt(p[3] ** 2 + p[4] ** 2 + p[5] ** 2)
    return (speed, 0.5 * (i % 11), 0.01 * i + (frame - 1) / 30.0, i % len(POINT_SOURCES))


def whitewater_counts(frame):
    """(n_spray, n_foam, n_bubble) of a frame: none at frame 1, then growing."""
    if frame == 1:
        return (0, 0, 0)
    return (40 + 7 * frame, 25 + 5 * frame, 12 + 3 * frame)


def whitewater_particles(frame, order="mixed"):
    """Rows (x, y, z, vx, vy, vz, id, type, life) of a frame.  Spray flies above the
    liquid (z about 0.45), foam lies on it (0.3), bubbles are inside (0.1), each type
    in its own x band.  ``order`` "mixed" interleaves the types (round robin), "grouped"
    stores spray, then foam, then bubbles."""
    per_type = []
    next_id = 0
    for t, n in enumerate(whitewater_counts(frame)):
        rows = []
        for k in range(n):
            x = 0.1 + 0.15 * t + 0.1 * ((k * 7) % 10) / 10.0
            y = 0.1 + 0.3 * ((k * 3) % 10) / 10.0
            z = (0.45, 0.3, 0.1)[t] + 0.002 * (k % 5) + 0.001 * frame
            rows.append([x, y, z, 0.1 * t, -0.2, 1.0 - t + 0.01 * k, 0, t,
                         0.5 + 0.25 * t + 0.01 * k])
        per_type.append(rows)
    if order == "grouped":
        rows = [r for g in per_type for r in g]
    else:
        rows = []
        for k in range(max(len(g) for g in per_type)):
            rows.extend(g[k] for g in per_type if k < len(g))
    for r in rows:
        r[6] = next_id + 1000 * frame
        next_id += 1
    return [tuple(r) for r in rows]


def write_whitewater(path, frame, order="mixed"):
    rows = whitewater_particles(frame, order)
    head = ("ply\nformat binary_little_endian 1.0\ncomment flip-cache whitewater frame %d time %g\n"
            "element vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
            "property float vx\nproperty float vy\nproperty float vz\nproperty uint id\n"
            "property uchar type\nproperty float life\nend_header\n"
            % (frame, (frame - 1) / 30.0, len(rows))).encode("ascii")
    rec = struct.Struct("<6fIBf")
    assert rec.size == 33
    _atomic_write(path, head + b"".join(rec.pack(*r) for r in rows))
    return rows


def _atomic_write(path, data):
    d = os.path.dirname(path)
    tmp = os.path.join(d, "." + os.path.basename(path) + ".tmp")
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


def write_points(path, frame, n, extras=False):
    head = ("ply\nformat binary_little_endian 1.0\ncomment flip-cache frame %d time %g\n"
            "element vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
            "property float vx\nproperty float vy\nproperty float vz\nproperty uint id\n"
            % (frame, (frame - 1) / 30.0, n))
    if extras:
        head += ("property float speed\nproperty float vorticity\nproperty float age\n"
                 "property uint source\n")
        rec = struct.Struct("<6fI3fI")
        body = b"".join(rec.pack(*(particle(frame, i) + point_extras(frame, i))) for i in range(n))
    else:
        rec = struct.Struct("<6fI")
        body = b"".join(rec.pack(*particle(frame, i)) for i in range(n))
    head = (head + "end_header\n").encode("ascii")
    _atomic_write(path, head + body)
    return [particle(frame, i) for i in range(n)]


def mesh_data(frame):
    """A closed octahedron around the liquid, growing with the frame: (verts, tris)."""
    s = 0.2 + 0.02 * frame
    c = (0.3, 0.3, 0.2)
    dirs = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    verts = []
    for d in dirs:
        verts.append((c[0] + s * d[0], c[1] + s * d[1], c[2] + s * d[2], d[0], d[1], d[2],
                      0.1 * frame, 0.0, -0.2))
    tris = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)]
    return verts, tris


def mesh_speed(v):
    """The `speed` a surface vertex carries (--extras): |velocity|."""
    return math.sqrt(v[6] ** 2 + v[7] ** 2 + v[8] ** 2)


def write_mesh(path, frame, extras=False):
    verts, tris = mesh_data(frame)
    head = ("ply\nformat binary_little_endian 1.0\nelement vertex %d\n"
            "property float x\nproperty float y\nproperty float z\n"
            "property float nx\nproperty float ny\nproperty float nz\n"
            "property float vx\nproperty float vy\nproperty float vz\n%s"
            "element face %d\nproperty list uchar uint vertex_indices\nend_header\n"
            % (len(verts), "property float speed\n" if extras else "", len(tris))).encode("ascii")
    if extras:
        body = b"".join(struct.pack("<10f", *(tuple(v) + (mesh_speed(v),))) for v in verts)
    else:
        body = b"".join(struct.pack("<9f", *v) for v in verts)
    body += b"".join(struct.pack("<B3I", 3, *t) for t in tris)
    _atomic_write(path, head + body)
    return verts, tris


def make_cache(out, frames=4, count=500, mesh=False, complete=True, frame_end=None,
               scene=None, progress=None, delay=0.0, world_offset=None, whitewater=False,
               extras=False, ww_order="mixed"):
    os.makedirs(os.path.join(out, "points"), exist_ok=True)
    if whitewater:
        os.makedirs(os.path.join(out, "whitewater"), exist_ok=True)
    if mesh:
        os.makedirs(os.path.join(out, "mesh"), exist_ok=True)
    manifest = {
        "format": "flip-cache",
        "version": 1,
        "generator": {"name": "make_cache.py", "version": "0.0.1"},
        "scene": scene or {"name": "synthetic"},
        "fps": 30.0,
        "frame_start": 1,
        "frame_end": frame_end or frames,
        "cell_size": CELL,
        "grid": [32, 16, 16],
        "particle_radius": RADIUS,
        "domain": {"min": [0.0, 0.0, 0.0], "max": [1.0, 0.5, 0.5]},
        "up_axis": "Z",
        "units": "m",
        "complete": False,
        "frames": [],
        "future_field_readers_must_ignore": {"x": 1},
    }
    if world_offset is not None:
        manifest["world_offset"] = list(world_offset)
    if whitewater:
        manifest["whitewater"] = {"radius": WW_RADIUS, "max_particles": WW_MAX}
    if extras:
        manifest["point_sources"] = list(POINT_SOURCES)
    for f in range(1, frames + 1):
        n = point_count(f, count)
        rel = "points/frame_%06d.ply" % f
        pts = write_points(os.path.join(out, rel), f, n, extras)
        xs = [p[0] for p in pts]; ys = [p[1] for p in pts]; zs = [p[2] for p in pts]
        entry = {
            "frame": f, "time": (f - 1) / 30.0, "points": rel, "count": n,
            "bbox": {"min": [min(xs), min(ys), min(zs)], "max": [max(xs), max(ys), max(zs)]},
            "max_speed": 1.0, "substeps": 0 if f == 1 else 2, "pressure_iterations": 10,
            "pressure_residual": 1e-4, "fluid_volume": 0.01, "unknown_per_frame": True,
        }
        if mesh:
            mrel = "mesh/frame_%06d.ply" % f
            _v, t = write_mesh(os.path.join(out, mrel), f, extras)
            entry["mesh"] = mrel
            entry["triangles"] = len(t)
        if whitewater:
            wrel = "whitewater/frame_%06d.ply" % f
            write_whitewater(os.path.join(out, wrel), f, ww_order)
            entry["whitewater"] = wrel
            entry["whitewater_count"] = list(whitewater_counts(f))
        manifest["frames"].append(entry)
        manifest["complete"] = complete and f == frames
        _atomic_write(os.path.join(out, "cache.json"), json.dumps(manifest, indent=1).encode())
        if progress:
            progress(f, frames)
        if delay:
            import time
            time.sleep(delay)
    return manifest


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("out")
    ap.add_argument("--frames", type=int, default=4)
    ap.add_argument("--count", type=int, default=500)
    ap.add_argument("--mesh", action="store_true")
    ap.add_argument("--incomplete", action="store_true")
    ap.add_argument("--whitewater", action="store_true")
    ap.add_argument("--extras", action="store_true")
    a = ap.parse_args(argv)
    make_cache(a.out, a.frames, a.count, a.mesh, complete=not a.incomplete,
               frame_end=a.frames + (2 if a.incomplete else 0), whitewater=a.whitewater,
               extras=a.extras)
    print("wrote", a.out)


if __name__ == "__main__":
    sys.exit(main())
