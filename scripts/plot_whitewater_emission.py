#!/usr/bin/env python3
"""The whitewater's emission over time, from a cache baked with whitewater on:
per frame, the particles first written in that frame (ids above the last
frame's largest), their count and mean x, drawn as an SVG (no dependencies).

    scripts/plot_whitewater_emission.py CACHE_DIR OUT.svg [--front X_WALL]

Prints the table it draws. Reads whitewater/frame_NNNNNN.ply by the format of
docs/cache-format.md (33-byte records: x y z vx vy vz id type life)."""

import json
import os
import struct
import sys


def read_frame(path):
    data = open(path, "rb").read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").splitlines()
    n = next(int(l.split()[2]) for l in header if l.startswith("element vertex"))
    props = [l.split()[-1] for l in header if l.startswith("property")]
    if props != ["x", "y", "z", "vx", "vy", "vz", "id", "type", "life"]:
        sys.exit("%s: unexpected properties %s" % (path, props))
    rec = struct.Struct("<6fIBf")
    return [rec.unpack_from(data, end + i * rec.size) for i in range(n)]


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    cache, out = sys.argv[1], sys.argv[2]
    m = json.load(open(os.path.join(cache, "cache.json")))
    rows, seen = [], -1
    for f in m["frames"]:
        pts = read_frame(os.path.join(cache, f["whitewater"]))
        fresh = [p for p in pts if p[6] > seen]
        if pts:
            seen = max(seen, max(p[6] for p in pts))
        x = sum(p[0] for p in fresh) / len(fresh) if fresh else None
        rows.append((f["time"], len(fresh), x, f["whitewater_count"]))
    print("time_s emitted mean_x_m alive[spray,foam,bubble]")
    for t, n, x, k in rows:
        print("%.3f %d %s %s" % (t, n, "-" if x is None else "%.3f" % x, k))
    # The SVG: mean x (dots, left axis) and count (bars, right axis) over time.
    W, H, L, R, T, B = 720, 360, 60, 60, 30, 45
    tmax = rows[-1][0] or 1.0
    nmax = max(n for _, n, _, _ in rows) or 1
    xmax = m["domain"]["max"][0]
    sx = lambda t: L + (W - L - R) * t / tmax
    sy = lambda x: H - B - (H - T - B) * x / xmax
    sn = lambda n: H - B - (H - T - B) * n / nmax
    s = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif" font-size="12">' % (W, H),
         '<rect width="100%" height="100%" fill="white"/>']
    bw = max(2.0, (W - L - R) / len(rows) * 0.7)
    for t, n, _, _ in rows:
        s.append('<rect x="%.1f" y="%.1f" width="%.1f" height="%.1f" fill="#b8d4f0"/>' % (sx(t) - bw / 2, sn(n), bw, H - B - sn(n)))
    pts = [(sx(t), sy(x)) for t, n, x, _ in rows if x is not None]
    s.append('<polyline fill="none" stroke="#c0392b" stroke-width="1.5" points="%s"/>' % " ".join("%.1f,%.1f" % p for p in pts))
    for p in pts:
        s.append('<circle cx="%.1f" cy="%.1f" r="3" fill="#c0392b"/>' % p)
    s.append('<line x1="%d" y1="%d" x2="%d" y2="%d" stroke="black"/>' % (L, H - B, W - R, H - B))
    s.append('<line x1="%d" y1="%d" x2="%d" y2="%d" stroke="black"/>' % (L, T, L, H - B))
    s.append('<line x1="%d" y1="%d" x2="%d" y2="%d" stroke="black"/>' % (W - R, T, W - R, H - B))
    for i in range(6):
        t = tmax * i / 5
        s.append('<text x="%.1f" y="%d" text-anchor="middle">%.2f</text>' % (sx(t), H - B + 16, t))
        x = xmax * i / 5
        s.append('<text x="%d" y="%.1f" text-anchor="end" fill="#c0392b">%.1f</text>' % (L - 6, sy(x) + 4, x))
        n = nmax * i / 5
        s.append('<text x="%d" y="%.1f" fill="#3b6ea5">%d</text>' % (W - R + 6, sn(n) + 4, n))
    s.append('<text x="%d" y="%d" text-anchor="middle">time (s)</text>' % ((L + W - R) / 2, H - 8))
    s.append('<text x="%d" y="%d" fill="#c0392b">mean x of the particles emitted in the frame (m)</text>' % (L, T - 10))
    s.append('<text x="%d" y="%d" text-anchor="end" fill="#3b6ea5">emitted per frame</text>' % (W - R, T - 10))
    s.append("</svg>")
    open(out, "w").write("\n".join(s) + "\n")


if __name__ == "__main__":
    main()
