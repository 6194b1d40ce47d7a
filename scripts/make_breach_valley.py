#!/usr/bin/env python3
"""Writes samples/breach_valley/valley.asc and valley.prj: a synthetic DEM of
a valley with a reservoir basin at its upstream (west) end behind a dam line,
the valley floor falling downstream (east), at a UTM-like position in
WGS 84 / UTM zone 32N (EPSG:32632). Standard library only; the output is
deterministic (regenerates byte for byte).

    python3 scripts/make_breach_valley.py [--cell 10] [--out samples/breach_valley]
"""
import argparse
import math
import os

# WGS 84 / UTM zone 32N, OGC WKT 1 as GDAL writes a .prj (the same text
# src/collision/dem/crs.rs builds for EPSG 32632).
WKT_32632 = (
    'PROJCS["WGS 84 / UTM zone 32N",GEOGCS["WGS 84",DATUM["WGS_1984",'
    'SPHEROID["WGS 84",6378137,298.257223563,AUTHORITY["EPSG","7030"]],'
    'AUTHORITY["EPSG","6326"]],PRIMEM["Greenwich",0,AUTHORITY["EPSG","8901"]],'
    'UNIT["degree",0.0174532925199433,AUTHORITY["EPSG","9122"]],'
    'AUTHORITY["EPSG","4326"]],PROJECTION["Transverse_Mercator"],'
    'PARAMETER["latitude_of_origin",0],PARAMETER["central_meridian",9],'
    'PARAMETER["scale_factor",0.9996],PARAMETER["false_easting",500000],'
    'PARAMETER["false_northing",0],UNIT["metre",1,AUTHORITY["EPSG","9001"]],'
    'AXIS["Easting",EAST],AXIS["Northing",NORTH],AUTHORITY["EPSG","32632"]]'
)

# Lower-left corner (UTM metres) and size of the DEM.
XLL, YLL = 500000.0, 4000000.0
LENGTH, WIDTH = 600.0, 200.0
# The dam line (x, m from the west edge), its crest and the reservoir floor.
DAM_X, DAM_HALF_WIDTH, DAM_CREST = 150.0, 20.0, 22.0
# The breach: a notch this wide (m) through the dam, down to the valley floor.
BREACH_WIDTH = 30.0
BASIN_FLOOR = 4.0
# Valley floor elevation at the dam and its fall downstream (m per m).
FLOOR_AT_DAM, SLOPE = 12.0, 0.02
BASE = 100.0  # datum: elevations are 100 m above sea level and more


def ground(x, y):
    """Elevation (m) at plan position (x, y) relative to the lower-left corner."""
    yc = WIDTH / 2 + 12.0 * math.sin(2 * math.pi * max(x - DAM_X, 0.0) / 400.0)
    off = abs(y - yc)
    if x < DAM_X:
        # Reservoir: a bowl 140 m across, its floor at BASIN_FLOOR.
        floor = BASIN_FLOOR + 0.0005 * (x - 70.0) ** 2
        half = 70.0
    else:
        floor = FLOOR_AT_DAM - SLOPE * (x - DAM_X)
        half = 25.0
    # Banks rising beyond the floor's half width, 0.4 m per m.
    z = floor + 0.4 * max(off - half, 0.0) + 0.002 * off * off
    # The dam: a ridge across the valley along x = DAM_X, breached in the
    # middle of the valley (the notch falls to the valley floor).
    dam = DAM_CREST - abs(x - DAM_X) * (DAM_CREST - FLOOR_AT_DAM) / DAM_HALF_WIDTH
    if abs(y - WIDTH / 2) < BREACH_WIDTH / 2:
        dam = 0.0
    return BASE + max(z, dam, 0.0)


def write(out, cell):
    ncols, nrows = int(LENGTH / cell), int(WIDTH / cell)
    lines = [
        f"ncols {ncols}",
        f"nrows {nrows}",
        f"xllcorner {XLL:.1f}",
        f"yllcorner {YLL:.1f}",
        f"cellsize {cell:g}",
        "NODATA_value -9999",
    ]
    for r in range(nrows):
        y = (nrows - 1 - r + 0.5) * cell  # north row first
        row = [f"{ground((i + 0.5) * cell, y):.2f}" for i in range(ncols)]
        lines.append(" ".join(row))
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "valley.asc"), "w", newline="\n") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(out, "valley.prj"), "w", newline="\n") as f:
        f.write(WKT_32632 + "\n")
    print(f"wrote {out}/valley.asc ({ncols} x {nrows} cells of {cell:g} m) and valley.prj")


if __name__ == "__main__":
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cell", type=float, default=10.0, help="DEM cell size, m")
    ap.add_argument("--out", default=os.path.join(root, "samples", "breach_valley"))
    a = ap.parse_args()
    write(a.out, a.cell)
