#!/usr/bin/env python3
"""Unit tests of blender_addon/io (pure Python, no Blender): python3 tests/blender/test_io.py

Exit status 0 when every case passed, else 1.
"""

import array
import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import unittest
import zipfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, ROOT)
sys.path.insert(0, HERE)

from blender_addon.io import manifest as mf  # noqa: E402
from blender_addon.io import ply  # noqa: E402
from blender_addon.io import cachefiles  # noqa: E402
from blender_addon.io import motion  # noqa: E402
from blender_addon.io import shot as shot_io  # noqa: E402
from blender_addon.io import stl  # noqa: E402
import make_cache  # noqa: E402


def write_ply(path, header_lines, body, fmt="binary_little_endian"):
    head = "ply\nformat %s 1.0\n" % fmt + "".join(l + "\n" for l in header_lines) + "end_header\n"
    with open(path, "wb") as f:
        f.write(head.encode("ascii") + body)
    return len(head)


class Tmp(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="flip-io-")

    def tearDown(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def p(self, name):
        return os.path.join(self.dir, name)


class HeaderTests(Tmp):
    def test_header_fields_and_comments_anywhere(self):
        path = self.p("a.ply")
        write_ply(path, ["comment first", "element vertex 2", "comment between",
                         "property float x", "obj_info made by hand", "property float y",
                         "property float z", "comment last"], struct.pack("<6f", *range(6)))
        data = open(path, "rb").read()
        h = ply.parse_header(data, path)
        self.assertEqual(h.format, "binary_little_endian")
        self.assertEqual(h.comments, ["first", "between", "made by hand", "last"])
        v = h.element("vertex")
        self.assertEqual(v.count, 2)
        self.assertEqual(v.names(), ["x", "y", "z"])
        self.assertEqual(v.record_size, 12)
        self.assertEqual(data[h.length:], struct.pack("<6f", *range(6)))
        fr = ply.read_points(path, use_numpy=False)
        self.assertEqual(list(fr.co), [0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
        self.assertIsNone(fr.velocity)
        self.assertIsNone(fr.ids)

    def test_crlf_header(self):
        path = self.p("crlf.ply")
        head = b"ply\r\nformat binary_little_endian 1.0\r\nelement vertex 1\r\nproperty float x\r\n" \
               b"property float y\r\nproperty float z\r\nend_header\r\n"
        with open(path, "wb") as f:
            f.write(head + struct.pack("<3f", 1, 2, 3))
        self.assertEqual(list(ply.read_points(path, use_numpy=False).co), [1.0, 2.0, 3.0])

    def test_not_ply_and_ascii_refused(self):
        path = self.p("x.ply")
        with open(path, "wb") as f:
            f.write(b"hello")
        with self.assertRaises(ply.PlyError) as cm:
            ply.read_points(path)
        self.assertIn(path, str(cm.exception))
        write_ply(path, ["element vertex 1", "property float x", "property float y",
                         "property float z"], b"1 2 3\n", fmt="ascii")
        with self.assertRaises(ply.PlyError) as cm:
            ply.read_points(path)
        self.assertIn("ascii", str(cm.exception))
        self.assertIn(path, str(cm.exception))

    def test_missing_end_header(self):
        path = self.p("noend.ply")
        with open(path, "wb") as f:
            f.write(b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n")
        with self.assertRaises(ply.PlyError) as cm:
            ply.read_points(path)
        self.assertIn("end_header", str(cm.exception))
        self.assertIn(path, str(cm.exception))

    def test_missing_file_named(self):
        path = self.p("nope/frame_000001.ply")
        with self.assertRaises(ply.PlyError) as cm:
            ply.read_points(path)
        self.assertIn(path, str(cm.exception))
        self.assertIn("not found", str(cm.exception))

    def test_unknown_keyword_and_bad_type(self):
        path = self.p("bad.ply")
        write_ply(path, ["element vertex 1", "property quux x"], b"")
        with self.assertRaises(ply.PlyError):
            ply.read_points(path)
        write_ply(path, ["elephant vertex 1"], b"")
        with self.assertRaises(ply.PlyError):
            ply.read_points(path)


ORDER = ["id", "vz", "x", "vy", "z", "vx", "y"]


def shuffled_points(path, n, extra=None, fmt="binary_little_endian"):
    """Vertices with properties in a scrambled order; returns the expected values."""
    e = ">" if fmt == "binary_big_endian" else "<"
    props = list(ORDER)
    types = {"id": "I"}
    lines = ["element vertex %d" % n]
    for name in props:
        lines.append("property %s %s" % ("uint" if name == "id" else "float", name))
    if extra:
        for name, t, code in extra:
            lines.append("property %s %s" % (t, name))
    body = b""
    rows = []
    for i in range(n):
        vals = {"x": i * 0.5, "y": -i * 0.25, "z": 1.0 + i, "vx": 0.125 * i, "vy": 2.0, "vz": -1.0 * i,
                "id": i}
        rows.append(vals)
        rec = b"".join(struct.pack(e + types.get(nm, "f"), vals[nm]) for nm in props)
        if extra:
            rec += b"".join(struct.pack(e + code, 7) for _n, _t, code in extra)
        body += rec
    write_ply(path, lines, body, fmt)
    return rows


class PointTests(Tmp):
    def check(self, fr, rows, step=1):
        sel = rows[::step]
        self.assertEqual(fr.count, len(sel))
        self.assertEqual(list(fr.co), [v for r in sel for v in (r["x"], r["y"], r["z"])])
        self.assertEqual(list(fr.velocity), [v for r in sel for v in (r["vx"], r["vy"], r["vz"])])
        self.assertEqual(list(fr.ids), [r["id"] for r in sel])

    def modes(self):
        return [False, True] if ply.HAVE_NUMPY else [False]

    def test_property_order_by_name(self):
        path = self.p("order.ply")
        rows = shuffled_points(path, 37)
        for np in self.modes():
            self.check(ply.read_points(path, use_numpy=np), rows)

    def test_unaligned_extra_properties(self):
        # uchar + double break 4-byte alignment: the byte-strided path is used
        path = self.p("extra.ply")
        rows = shuffled_points(path, 23, extra=[("flag", "uchar", "B"), ("density", "double", "d")])
        for np in self.modes():
            self.check(ply.read_points(path, use_numpy=np), rows)
            self.check(ply.read_points(path, step=4, use_numpy=np), rows, step=4)

    def test_big_endian(self):
        path = self.p("be.ply")
        rows = shuffled_points(path, 11, fmt="binary_big_endian")
        for np in self.modes():
            self.check(ply.read_points(path, use_numpy=np), rows)

    def test_preview_step(self):
        path = self.p("step.ply")
        rows = shuffled_points(path, 100)
        for np in self.modes():
            for k in (1, 2, 3, 7, 100, 1000):
                fr = ply.read_points(path, step=k, use_numpy=np)
                self.check(fr, rows, step=k)
                self.assertEqual(fr.file_count, 100)

    def test_truncated_file_named(self):
        path = self.p("points/frame_000002.ply")
        os.makedirs(os.path.dirname(path))
        shuffled_points(path, 50)
        data = open(path, "rb").read()
        with open(path, "wb") as f:
            f.write(data[:-10])
        for np in self.modes():
            with self.assertRaises(ply.PlyError) as cm:
                ply.read_points(path, use_numpy=np)
            msg = str(cm.exception)
            self.assertIn(path, msg)
            self.assertIn("truncated", msg)

    def test_count_size_mismatch(self):
        path = self.p("extra_bytes.ply")
        shuffled_points(path, 5)
        with open(path, "ab") as f:
            f.write(b"\0" * 28)
        with self.assertRaises(ply.PlyError) as cm:
            ply.read_points(path)
        self.assertIn("disagrees with the file size", str(cm.exception))
        self.assertIn(path, str(cm.exception))

    def test_manifest_count_mismatch(self):
        path = self.p("c.ply")
        shuffled_points(path, 5)
        self.assertEqual(ply.read_points(path, expected_count=5).count, 5)
        with self.assertRaises(ply.PlyError) as cm:
            ply.read_points(path, expected_count=6)
        self.assertIn("count 6", str(cm.exception))

    def test_empty_frame(self):
        path = self.p("empty.ply")
        rows = shuffled_points(path, 0)
        for np in self.modes():
            fr = ply.read_points(path, use_numpy=np)
            self.assertEqual(fr.count, 0)
            self.assertEqual(len(fr.co), 0)
        self.assertEqual(rows, [])

    def test_writer_roundtrip(self):
        path = self.p("w.ply")
        co = array.array("f", [0.5 * i for i in range(30)])
        vel = array.array("f", [-0.25 * i for i in range(30)])
        ply.write_points(path, co, vel, range(10), comments=["flip-cache frame 1 time 0"])
        fr = ply.read_points(path, use_numpy=False)
        self.assertEqual(list(fr.co), list(co))
        self.assertEqual(list(fr.velocity), list(vel))
        self.assertEqual(list(fr.ids), list(range(10)))
        self.assertEqual(os.path.getsize(path), ply.parse_header(open(path, "rb").read()).length + 280)

    def test_make_cache_values(self):
        d = self.p("cache")
        make_cache.make_cache(d, frames=2, count=300)
        m = mf.load(d)
        for f in (1, 2):
            fr = ply.read_points(m.points_path(f), use_numpy=False, expected_count=m.frames[f].count)
            exp = [make_cache.particle(f, i) for i in range(make_cache.point_count(f, 300))]
            self.assertEqual(fr.count, len(exp))
            for i in (0, 1, 150, len(exp) - 1):
                for k in range(3):
                    self.assertAlmostEqual(fr.co[3 * i + k], exp[i][k], places=6)
                    self.assertAlmostEqual(fr.velocity[3 * i + k], exp[i][3 + k], places=6)
                self.assertEqual(fr.ids[i], exp[i][6])


class LiquidExtrasTests(Tmp):
    """points/ PLYs with the extra properties after id (speed vorticity age source):
    x..id still read by name, every extra scalar property comes back by name."""

    def modes(self):
        return [False, True] if ply.HAVE_NUMPY else [False]

    def test_extras_read_by_name(self):
        d = self.p("cache")
        make_cache.make_cache(d, frames=2, count=120, extras=True)
        m = mf.load(d)
        self.assertEqual(m.point_sources, make_cache.POINT_SOURCES)
        self.assertEqual(m.point_source_name(1), "sources[0]")
        self.assertIsNone(m.point_source_name(7))
        path = m.points_path(2)
        v = ply.parse_header(open(path, "rb").read(), path).element("vertex")
        self.assertEqual(v.record_size, 44)
        n = make_cache.point_count(2, 120)
        for np in self.modes():
            fr = ply.read_points(path, use_numpy=np, expected_count=n)
            self.assertEqual([e[:2] for e in fr.extras], [("speed", "FLOAT"), ("vorticity", "FLOAT"),
                                                         ("age", "FLOAT"), ("source", "INT")])
            for i in (0, 1, 57, n - 1):
                p = make_cache.particle(2, i)
                x = make_cache.point_extras(2, i)
                for k in range(3):
                    self.assertAlmostEqual(fr.co[3 * i + k], p[k], places=6)
                    self.assertAlmostEqual(fr.velocity[3 * i + k], p[3 + k], places=6)
                self.assertEqual(fr.ids[i], p[6])
                self.assertAlmostEqual(fr.extra("speed")[i], x[0], places=5)
                self.assertAlmostEqual(fr.extra("vorticity")[i], x[1], places=6)
                self.assertAlmostEqual(fr.extra("age")[i], x[2], places=6)
                self.assertEqual(fr.extra("source")[i], x[3])
            st = ply.read_points(path, step=5, use_numpy=np)
            self.assertEqual(list(st.extra("source")), [make_cache.point_extras(2, i)[3]
                                                        for i in range(0, n, 5)])
            self.assertEqual(list(st.ids), list(range(0, n, 5)))

    def test_without_extras_nothing_extra(self):
        d = self.p("plain")
        make_cache.make_cache(d, frames=1, count=30)
        m = mf.load(d)
        self.assertEqual(m.point_sources, [])
        for np in self.modes():
            self.assertEqual(ply.read_points(m.points_path(1), use_numpy=np).extras, [])

    def test_integer_and_double_extras(self):
        path = self.p("types.ply")
        rows = shuffled_points(path, 9, extra=[("flag", "uchar", "B"), ("density", "double", "d"),
                                               ("big", "uint", "I"), ("neg", "short", "h")])
        for np in self.modes():
            fr = ply.read_points(path, use_numpy=np)
            self.assertEqual([e[:2] for e in fr.extras], [("flag", "INT"), ("density", "FLOAT"),
                                                         ("big", "INT"), ("neg", "INT")])
            self.assertEqual(list(fr.extra("flag")), [7] * 9)
            self.assertEqual(list(fr.extra("density")), [7.0] * 9)
            self.assertEqual(list(fr.ids), [r["id"] for r in rows])


class WhitewaterTests(Tmp):
    """whitewater/frame_NNNNNN.ply: x y z vx vy vz id type life (33 bytes a particle)."""

    def modes(self):
        return [False, True] if ply.HAVE_NUMPY else [False]

    def check_subsets(self, fr, rows):
        for t in range(3):
            exp = [r for r in rows if r[7] == t]
            sub = fr.subset(t)
            self.assertEqual(sub.count, len(exp))
            self.assertEqual(len(sub.co), 3 * len(exp))
            self.assertEqual(list(sub.ids), [r[6] for r in exp])
            self.assertEqual([e[0] for e in sub.extras], ["life"])
            for i, r in enumerate(exp):
                for k in range(3):
                    self.assertAlmostEqual(sub.co[3 * i + k], r[k], places=6)
                    self.assertAlmostEqual(sub.velocity[3 * i + k], r[3 + k], places=6)
                self.assertAlmostEqual(sub.extra("life")[i], r[8], places=6)

    def test_read_and_split_by_type(self):
        for order in ("mixed", "grouped"):
            d = self.p("cache_" + order)
            make_cache.make_cache(d, frames=3, count=40, whitewater=True, ww_order=order)
            m = mf.load(d)
            self.assertTrue(m.has_whitewater)
            self.assertEqual(m.whitewater_radius, make_cache.WW_RADIUS)
            self.assertEqual(m.whitewater_max_particles, make_cache.WW_MAX)
            self.assertTrue(m.standard_names("whitewater"))
            for f in (1, 2, 3):
                counts = m.whitewater_count(f)
                self.assertEqual(counts, make_cache.whitewater_counts(f))
                path = m.whitewater_path(f)
                self.assertEqual(path, os.path.join(d, "whitewater", "frame_%06d.ply" % f))
                h = ply.parse_header(open(path, "rb").read(), path)
                self.assertEqual(h.element("vertex").record_size, 33)
                self.assertIn("flip-cache whitewater frame %d time %g" % (f, (f - 1) / 30.0),
                              h.comments)
                rows = make_cache.whitewater_particles(f, order)
                for np in self.modes():
                    fr = ply.read_whitewater(path, use_numpy=np, expected_count=sum(counts))
                    self.assertEqual(fr.count, sum(counts))
                    self.assertEqual(fr.counts(), list(counts))
                    self.assertEqual(list(fr.types), [r[7] for r in rows])
                    self.assertEqual(list(fr.ids), [r[6] for r in rows])
                    for i in (0, len(rows) - 1) if rows else ():
                        self.assertAlmostEqual(fr.life[i], rows[i][8], places=6)
                    self.check_subsets(fr, rows)

    def test_preview_step_and_count_check(self):
        d = self.p("c")
        make_cache.make_cache(d, frames=4, count=20, whitewater=True)
        m = mf.load(d)
        rows = make_cache.whitewater_particles(4)[::3]
        for np in self.modes():
            fr = ply.read_whitewater(m.whitewater_path(4), step=3, use_numpy=np)
            self.assertEqual(fr.file_count, sum(m.whitewater_count(4)))
            self.assertEqual(fr.count, len(rows))
            self.check_subsets(fr, rows)
            with self.assertRaises(ply.PlyError) as cm:
                ply.read_whitewater(m.whitewater_path(4), use_numpy=np, expected_count=3)
            self.assertIn("count 3", str(cm.exception))

    def test_by_name_other_order_unknown_type_and_errors(self):
        # properties in another order, an extra one, a type the reader does not know (7)
        path = self.p("ww.ply")
        rows = [(0.1 * i, 0.2, 0.3, 1.0, 2.0, 3.0 * i, 100 + i, (0, 1, 2, 7)[i % 4], 0.5 * i, i)
                for i in range(10)]
        lines = ["element vertex 10", "property uchar type", "property float life",
                 "property uint id", "property float z", "property float y", "property float x",
                 "property float vz", "property float vy", "property float vx",
                 "property short tag"]
        body = b"".join(struct.pack("<BfI6fh", r[7], r[8], r[6], r[2], r[1], r[0], r[5], r[4],
                                    r[3], r[9]) for r in rows)
        write_ply(path, lines, body)
        for np in self.modes():
            fr = ply.read_whitewater(path, use_numpy=np)
            self.assertEqual(fr.counts(), [3, 3, 2])
            self.assertEqual([e[0] for e in fr.extras], ["life", "tag"])
            for t in range(3):
                sub = fr.subset(t)
                exp = [r for r in rows if r[7] == t]
                self.assertEqual(list(sub.ids), [r[6] for r in exp])
                self.assertEqual(list(sub.extra("tag")), [r[9] for r in exp])
                self.assertEqual(list(sub.co[0::3]), [array.array("f", [r[0]])[0] for r in exp])
        # no type: refused, naming the file
        write_ply(path, ["element vertex 1", "property float x", "property float y",
                         "property float z"], struct.pack("<3f", 1, 2, 3))
        with self.assertRaises(ply.PlyError) as cm:
            ply.read_whitewater(path)
        self.assertIn(path, str(cm.exception))
        self.assertIn("'type'", str(cm.exception))

    def test_empty_frame(self):
        d = self.p("c")
        make_cache.make_cache(d, frames=1, count=20, whitewater=True)
        m = mf.load(d)
        self.assertEqual(m.whitewater_count(1), (0, 0, 0))
        for np in self.modes():
            fr = ply.read_whitewater(m.whitewater_path(1), use_numpy=np, expected_count=0)
            self.assertEqual((fr.count, fr.counts()), (0, [0, 0, 0]))
            for t in range(3):
                self.assertEqual(fr.subset(t).count, 0)
                self.assertEqual(len(fr.subset(t).co), 0)

    def test_manifest_fields(self):
        d = self.p("old")
        make_cache.make_cache(d, frames=2, count=20)
        m = mf.load(d)  # a cache without whitewater: nothing, as before
        self.assertFalse(m.has_whitewater)
        self.assertIsNone(m.whitewater_radius)
        self.assertIsNone(m.whitewater_path(1))
        self.assertIsNone(m.whitewater_count(1))
        self.assertFalse(m.standard_names("whitewater"))
        man = json.load(open(os.path.join(d, "cache.json")))
        for bad, word in (({"whitewater": 3}, "'whitewater'"),
                          ({"whitewater": {"radius": -1}}, "radius"),
                          ({"whitewater": {"radius": "x"}}, "radius"),
                          ({"point_sources": "fluid"}, "point_sources")):
            json.dump(dict(man, **bad), open(os.path.join(d, "cache.json"), "w"))
            with self.assertRaises(mf.ManifestError) as cm:
                mf.load(d)
            self.assertIn(word, str(cm.exception))
            self.assertIn("cache.json", str(cm.exception))
        for bad in ([1, 2], [1, 2, -3], "abc", [1, "x", 2]):
            frames = [dict(man["frames"][0], whitewater="whitewater/frame_000001.ply",
                           whitewater_count=bad)]
            json.dump(dict(man, frames=frames), open(os.path.join(d, "cache.json"), "w"))
            with self.assertRaises(mf.ManifestError) as cm:
                mf.load(d)
            self.assertIn("whitewater_count", str(cm.exception))


class MeshTests(Tmp):
    def test_triangles(self):
        d = self.p("cache")
        make_cache.make_cache(d, frames=2, count=50, mesh=True)
        m = mf.load(d)
        mesh = ply.read_mesh(m.mesh_path(2))
        verts, tris = make_cache.mesh_data(2)
        self.assertEqual(mesh.vertex_count, 6)
        self.assertEqual(mesh.triangle_count, 8)
        self.assertEqual(list(mesh.indices), [i for t in tris for i in t])
        self.assertEqual(list(mesh.loop_start), [0, 3, 6, 9, 12, 15, 18, 21])
        self.assertEqual(list(mesh.loop_total), [3] * 8)
        for i, v in enumerate(verts):
            for k in range(3):
                self.assertAlmostEqual(mesh.co[3 * i + k], v[k], places=6)
                self.assertAlmostEqual(mesh.normals[3 * i + k], v[3 + k], places=6)
                self.assertAlmostEqual(mesh.velocity[3 * i + k], v[6 + k], places=6)

    def test_surface_extras(self):
        d = self.p("cache_x")
        make_cache.make_cache(d, frames=2, count=50, mesh=True, extras=True)
        m = mf.load(d)
        mesh = ply.read_mesh(m.mesh_path(2))
        verts, tris = make_cache.mesh_data(2)
        self.assertEqual([e[:2] for e in mesh.extras], [("speed", "FLOAT")])
        for i, v in enumerate(verts):
            self.assertAlmostEqual(mesh.extras[0][2][i], make_cache.mesh_speed(v), places=5)
            self.assertAlmostEqual(mesh.velocity[3 * i + 2], v[8], places=6)
        self.assertEqual(list(mesh.indices), [i for t in tris for i in t])
        d0 = self.p("cache_plain")
        make_cache.make_cache(d0, frames=1, count=20, mesh=True)
        self.assertEqual(ply.read_mesh(mf.load(d0).mesh_path(1)).extras, [])

    def _mesh(self, faces, nverts=4, cut=0):
        lines = ["element vertex %d" % nverts, "property float x", "property float y",
                 "property float z", "element face %d" % len(faces),
                 "property list uchar uint vertex_indices"]
        body = b"".join(struct.pack("<3f", i, 0, 0) for i in range(nverts))
        body += b"".join(struct.pack("<B%dI" % len(f), len(f), *f) for f in faces)
        path = self.p("m.ply")
        write_ply(path, lines, body[: len(body) - cut])
        return path

    def test_quads_fallback(self):
        path = self._mesh([(0, 1, 2, 3), (0, 1, 2)])
        mesh = ply.read_mesh(path)
        self.assertEqual(list(mesh.indices), [0, 1, 2, 3, 0, 1, 2])
        self.assertEqual(list(mesh.loop_start), [0, 4])
        self.assertEqual(list(mesh.loop_total), [4, 3])

    def test_bad_index_and_truncated(self):
        with self.assertRaises(ply.PlyError) as cm:
            ply.read_mesh(self._mesh([(0, 1, 9)]))
        self.assertIn("out of range", str(cm.exception))
        path = self._mesh([(0, 1, 2), (1, 2, 3)], cut=5)
        with self.assertRaises(ply.PlyError) as cm:
            ply.read_mesh(path)
        self.assertIn(path, str(cm.exception))
        self.assertIn("truncated", str(cm.exception))


class ManifestTests(Tmp):
    def make(self, **kw):
        d = self.p("c")
        make_cache.make_cache(d, frames=3, count=40, **kw)
        return d

    def edit(self, d, fn):
        path = os.path.join(d, "cache.json")
        data = json.load(open(path))
        fn(data)
        with open(path, "w") as f:
            json.dump(data, f)
        return path

    def test_load(self):
        d = self.make(mesh=True)
        m = mf.load(os.path.join(d, "cache.json"))
        self.assertEqual(m.frame_numbers, [1, 2, 3])
        self.assertEqual((m.first_frame, m.last_frame), (1, 3))
        self.assertEqual(m.fps, 30.0)
        self.assertTrue(m.complete)
        self.assertTrue(m.has_mesh)
        self.assertEqual(m.particle_radius, make_cache.RADIUS)
        self.assertEqual(m.domain_max, (1.0, 0.5, 0.5))
        self.assertEqual(m.frames[2].count, make_cache.point_count(2, 40))
        self.assertEqual(m.points_path(3), os.path.join(os.path.abspath(d), "points/frame_000003.ply"))
        self.assertTrue(m.standard_names("points"))
        self.assertTrue(m.standard_names("mesh"))
        self.assertTrue(m.contiguous())
        self.assertEqual(mf.load(d).frame_numbers, [1, 2, 3])  # folder works too

    def test_incomplete_and_unknown_fields_ignored(self):
        d = self.make(complete=False, frame_end=10)
        m = mf.load(d)
        self.assertFalse(m.complete)
        self.assertEqual(m.frame_end, 10)
        self.assertFalse(m.has_mesh)
        self.assertIsNone(m.mesh_path(1))

    def test_errors_name_the_file(self):
        d = self.make()
        cases = [
            (lambda x: x.update(format="other"), "format"),
            (lambda x: x.update(version=2), "version"),
            (lambda x: x.pop("fps"), "fps"),
            (lambda x: x.update(frames=[{"frame": 1}]), "frame entry"),
            (lambda x: x["frames"].reverse(), "ascending"),
            (lambda x: x.update(fps=0), "fps"),
            (lambda x: x.update(up_axis="Y"), "up_axis"),
        ]
        for fn, word in cases:
            shutil.rmtree(d)
            d = self.make()
            path = self.edit(d, fn)
            with self.assertRaises(mf.ManifestError) as cm:
                mf.load(path)
            self.assertIn(path, str(cm.exception))
            self.assertIn(word, str(cm.exception))

    def test_bad_json_and_missing(self):
        d = self.make()
        path = os.path.join(d, "cache.json")
        with open(path, "w") as f:
            f.write("{ not json")
        with self.assertRaises(mf.ManifestError) as cm:
            mf.load(path)
        self.assertIn(path, str(cm.exception))
        self.assertIn("JSON", str(cm.exception))
        with self.assertRaises(mf.ManifestError) as cm:
            mf.load(self.p("missing"))
        self.assertIn("not found", str(cm.exception))


class FrameMapTests(unittest.TestCase):
    def test_identity_and_offset(self):
        f = lambda s, **kw: mf.cache_frame(s, 1, 10, **kw)  # noqa: E731
        self.assertEqual([f(s) for s in (1, 5, 10)], [1, 5, 10])
        self.assertEqual(f(15, offset=5), 10)
        self.assertEqual(f(6, offset=5), 1)
        self.assertEqual(f(3, offset=5), 1)
        self.assertIsNone(f(3, offset=5, hold_start=False))
        self.assertEqual(f(0), 1)
        self.assertIsNone(f(0, hold_start=False))
        self.assertEqual(f(11), 10)
        self.assertIsNone(f(11, hold_end=False))
        self.assertEqual(f(-3, offset=-10), 7)

    def test_speed(self):
        f = lambda s, sp: mf.cache_frame(s, 1, 100, speed=sp)  # noqa: E731
        self.assertEqual([f(s, 0.5) for s in range(1, 7)], [1, 1, 2, 2, 3, 3])
        self.assertEqual([f(s, 2.0) for s in range(1, 5)], [1, 3, 5, 7])
        self.assertEqual([f(s, 1.0 / 3.0) for s in range(1, 8)], [1, 1, 1, 2, 2, 2, 3])

    def test_empty_cache(self):
        self.assertIsNone(mf.cache_frame(1, None, None))


class PackagingTests(Tmp):
    def test_zip_builds_with_manifest(self):
        out = subprocess.run([sys.executable, os.path.join(ROOT, "blender_addon", "build_zip.py"),
                              "-o", self.dir], capture_output=True, text=True, check=True)
        path = out.stdout.strip().splitlines()[-1]
        self.assertTrue(os.path.isfile(path), path)
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
            self.assertIn("flip_fluid/blender_manifest.toml", names)
            self.assertIn("flip_fluid/__init__.py", names)
            self.assertIn("flip_fluid/io/ply.py", names)
            self.assertFalse([n for n in names if "__pycache__" in n or n.endswith(".pyc")])
            toml_text = z.read("flip_fluid/blender_manifest.toml").decode()
            init = z.read("flip_fluid/__init__.py").decode()
        self.assertIn("bl_info", init)
        try:
            import tomllib
        except ImportError:  # Python < 3.11
            tomllib = None
        if tomllib is not None:
            t = tomllib.loads(toml_text)
            for key in ("schema_version", "id", "version", "name", "tagline", "maintainer", "type",
                        "blender_version_min", "license"):
                self.assertIn(key, t)
            self.assertEqual(t["id"], "flip_fluid")
            self.assertEqual(t["type"], "add-on")

    def test_zip_with_bundled_binary(self):
        fake = self.p("flip")
        with open(fake, "wb") as f:
            f.write(b"#!/bin/sh\necho flip 0\n")
        out = subprocess.run([sys.executable, os.path.join(ROOT, "blender_addon", "build_zip.py"),
                              "-o", self.dir, "--binary", fake, "--platform", "linux-x64"],
                             capture_output=True, text=True, check=True)
        path = out.stdout.strip().splitlines()[-1]
        self.assertTrue(path.endswith("-linux-x64.zip"), path)
        with zipfile.ZipFile(path) as z:
            info = z.getinfo("flip_fluid/bin/linux-x64/flip")
            self.assertEqual((info.external_attr >> 16) & 0o777, 0o755)
            toml_text = z.read("flip_fluid/blender_manifest.toml").decode()
        self.assertIn('platforms = ["linux-x64"]', toml_text)
        self.assertEqual(toml_text.count("platforms"), 1)

    def test_io_has_no_bpy(self):
        for name in ("ply.py", "manifest.py", "__init__.py", "shot.py", "stl.py", "cachefiles.py"):
            text = open(os.path.join(ROOT, "blender_addon", "io", name)).read()
            self.assertNotIn("import bpy", text)


def cube_corners(lo=(0, 0, 0), hi=(1, 1, 1)):
    """12 outward triangles of a box."""
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    v = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
         (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    quads = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    out = []
    for a, b, c, d in quads:
        for t in ((a, b, c), (a, c, d)):
            for i in t:
                out.extend(v[i])
    return array.array("f", out)


class StlTests(Tmp):
    def test_round_trip_and_layout(self):
        c = cube_corners((0.5, 0, 0), (1.5, 2, 3))
        path = self.p("cube.stl")
        self.assertEqual(stl.write_binary(path, c), 12)
        data = open(path, "rb").read()
        self.assertEqual(len(data), 84 + 50 * 12)
        self.assertEqual(struct.unpack_from("<I", data, 80)[0], 12)
        # record 3: zero normal, then its 9 corner floats, then a zero attribute
        rec = struct.unpack_from("<12fH", data, 84 + 50 * 3)
        self.assertEqual(rec[:3], (0.0, 0.0, 0.0))
        self.assertEqual(list(rec[3:12]), list(c[27:36]))
        self.assertEqual(rec[12], 0)
        self.assertEqual(list(stl.read_binary(path)), list(c))
        self.assertAlmostEqual(stl.signed_volume(c), 6.0, places=5)

    def test_empty_and_bad_length(self):
        path = self.p("e.stl")
        self.assertEqual(stl.write_binary(path, array.array("f")), 0)
        self.assertEqual(os.path.getsize(path), 84)
        with self.assertRaises(ValueError):
            stl.write_binary(path, array.array("f", [0.0] * 10))


def shot_domain(**kw):
    d = dict(bbox=((0, 0, 0), (2, 1, 1)), resolution=32, fps=30.0, frames=13)
    d.update(kw)
    return shot_io.DomainSettings(**d)


class ShotTests(unittest.TestCase):
    def test_domain_grid(self):
        lo, hi, cell, dims = shot_io.domain_grid((0, 0, 0), (2, 1, 1), 64)
        self.assertEqual((cell, dims, hi), (2 / 64, [64, 32, 32], [2.0, 1.0, 1.0]))
        lo, hi, cell, dims = shot_io.domain_grid((-1, 0, 0), (1.0, 0.33, 0.5), 10)
        self.assertEqual(dims, [10, 2, 2])  # 0.33 m is 1.65 cells: 2 (at least 2)
        self.assertAlmostEqual(hi[1], 0.4)
        with self.assertRaises(shot_io.ShotError):
            shot_io.domain_grid((0, 0, 0), (1, 1, 1), 600)
        with self.assertRaises(shot_io.ShotError):
            shot_io.domain_grid((0, 0, 0), (0, 0, 0), 10)

    def test_scene_entries_per_role(self):
        sphere = cube_corners((0.2, 0.2, 0.2), (0.6, 0.6, 0.6))  # stands in for any mesh
        objs = [
            shot_io.ShotObject("Water", "LIQUID", ((0.2,) * 3, (0.6,) * 3), corners=sphere,
                               velocity=(1, 0, 0)),
            shot_io.ShotObject("Block", "LIQUID", ((0, 0, 0), (0.5, 1, 3)),
                               box=((0, 0, 0), (0.5, 1, 3))),
            shot_io.ShotObject("Rock", "OBSTACLE", ((1, 0, 0), (1.2, 1, 0.3)), corners=sphere,
                               manning_n=0.03),
            shot_io.ShotObject("Tap", "INFLOW", ((1.8, 0.4, 0.8), (1.9, 0.6, 0.9)),
                               box=((1.8, 0.4, 0.8), (1.9, 0.6, 0.9)), discharge=0.02,
                               velocity=(0, 0, -1)),
            shot_io.ShotObject("Drain", "OUTFLOW", ((1.7, 0, 0), (2.2, 1, 0.1)),
                               corners=sphere),
            shot_io.ShotObject("Far", "OBSTACLE", ((5, 5, 5), (6, 6, 6)), corners=sphere),
        ]
        scene, files, warnings, names = shot_io.build_scene(shot_domain(open_faces=("x_max",)),
                                                            objs)
        self.assertEqual(names, {"fluid[0]": "Block", "fluid[1]": "Water", "obstacles[0]": "Rock",
                                 "sources[0]": "Tap", "sinks[0]": "Drain"})
        msg = shot_io.name_objects("error: s.json: fluid[1]: seeds no particle; fluid[10] x",
                                   {"fluid[1]": "Water"})
        self.assertEqual(msg, 'error: s.json: fluid[1] (object "Water"): seeds no particle; '
                              'fluid[10] x')
        self.assertEqual(scene["fluid"][0], {"box": {"min": [0.0, 0.0, 0.0],
                                                     "max": [0.5, 1.0, 1.0]},
                                             "velocity": [0.0, 0.0, 0.0]})  # clipped
        self.assertEqual(scene["fluid"][1], {"stl": "liquid_Water.stl", "velocity": [1.0, 0, 0]})
        self.assertEqual(scene["obstacles"], [{"stl": "obstacle_Rock.stl", "fill": "solid",
                                               "manning_n": 0.03}])
        self.assertEqual(scene["sources"][0]["hydrograph"], [[0.0, 0.02], [0.4, 0.02]])
        self.assertEqual(scene["sources"][0]["velocity"], [0.0, 0.0, -1.0])
        self.assertEqual(scene["sinks"], [{"stl": "outflow_Drain.stl"}])
        self.assertEqual(sorted(files), ["liquid_Water.stl", "obstacle_Rock.stl",
                                         "outflow_Drain.stl"])
        self.assertEqual(scene["boundaries"]["x_max"], "open")
        self.assertEqual(scene["boundaries"]["x_min"], "wall")
        self.assertEqual(scene["output"]["frames"], 13)
        self.assertNotIn("whitewater", scene)  # off: the scene is as before
        self.assertTrue(any("Far" in w for w in warnings), warnings)
        ww, _f, _w, _n = shot_io.build_scene(
            shot_domain(use_whitewater=True, whitewater_max_particles=25000), objs)
        self.assertEqual(ww["whitewater"], {"enabled": True, "max_particles": 25000})
        text = shot_io.dumps(scene)
        self.assertEqual(json.loads(text), scene)
        self.assertEqual(text, shot_io.dumps(json.loads(text)))

    def test_keyed_hydrograph_and_errors(self):
        self.assertEqual(shot_io.hydrograph([0.0, 0.1, 0.2], 10.0, 3),
                         [[0.0, 0.0], [0.1, 0.1], [0.2, 0.2]])
        self.assertEqual(shot_io.hydrograph(-1, 10.0, 1), [[0.0, 0.0], [0.1, 0.0]])
        with self.assertRaises(shot_io.ShotError):  # no liquid
            shot_io.build_scene(shot_domain(), [])
        with self.assertRaises(shot_io.ShotError):  # liquid outside
            shot_io.build_scene(shot_domain(), [shot_io.ShotObject(
                "W", "LIQUID", ((5, 5, 5), (6, 6, 6)), box=((5, 5, 5), (6, 6, 6)))])
        names = [shot_io.safe_name(n) for n in ("Suzanne.001", "a b/c", "...")]
        self.assertEqual(names, ["Suzanne.001", "a_b_c", "object"])


def f32(x):
    """x as Blender stores a FloatProperty (float32)."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


class WhitewaterExportTests(unittest.TestCase):
    """The domain's whitewater settings into the scene's ``whitewater`` section: only
    what differs from the engine's defaults, always valid for the engine."""

    OBJS = [shot_io.ShotObject("Block", "LIQUID", ((0, 0, 0), (0.5, 1, 1)),
                               box=((0, 0, 0), (0.5, 1, 1)))]

    def scene(self, **ww):
        mp = ww.pop("max_particles", 1000000)
        scene, _f, warnings, _n = shot_io.build_scene(
            shot_domain(use_whitewater=True, whitewater_max_particles=mp, whitewater=ww),
            self.OBJS)
        return scene["whitewater"], warnings

    def test_defaults_are_the_engines(self):
        """WHITEWATER_DEFAULTS against the engine's Default (src/scene/whitewater.rs)
        and docs/scene-format.md's table."""
        src = open(os.path.join(ROOT, "src", "scene", "whitewater.rs")).read()
        body = src[src.index("impl Default for Whitewater"):]
        body = body[:body.index("\n}\n")]
        engine = {}
        for m in re.finditer(r"^\s*(\w+): (.+),$", body, re.M):
            v = m.group(2).replace("_", "")
            engine[m.group(1)] = (None if v == "None" else v == "true" if v in ("true", "false")
                                  else json.loads(v) if v.startswith("[") else float(v))
        doc = open(os.path.join(ROOT, "docs", "scene-format.md")).read()
        table = {}
        for m in re.finditer(r"^\| `(\w+)` \| ([^|]+) \|", doc[doc.index("## `whitewater`"):],
                             re.M):
            table.setdefault(m.group(1), m.group(2).strip())
        self.assertEqual(set(engine) - {"enabled"}, set(shot_io.WHITEWATER_DEFAULTS))
        for field, default in shot_io.WHITEWATER_DEFAULTS.items():
            if field == "radius":
                self.assertIsNone(engine[field])  # None: 0 in the add-on, never written
                self.assertEqual(default, 0.0)
                continue
            want = list(default) if isinstance(default, tuple) else default
            self.assertEqual(engine[field], want, field)
            self.assertEqual(json.loads(table[field]), want, field)

    def test_defaults_omitted(self):
        ww, warnings = self.scene()
        self.assertEqual(ww, {"enabled": True, "max_particles": 1000000})  # as before
        self.assertEqual(warnings, [])
        # every default given explicitly, as Blender's float32 properties hold them
        given = {f: (tuple(f32(v) for v in d) if isinstance(d, tuple) else f32(d))
                 for f, d in shot_io.WHITEWATER_DEFAULTS.items() if f != "max_particles"}
        ww2, warnings = self.scene(**given)
        self.assertEqual((ww2, warnings), (ww, []))
        # off: no section at all, whatever the settings
        scene, _f, _w, _n = shot_io.build_scene(
            shot_domain(whitewater=dict(given, drag=3.0)), self.OBJS)
        self.assertNotIn("whitewater", scene)
        with self.assertRaises(ValueError):
            shot_domain(whitewater={"emmision_rate": 1.0})

    def test_changed_fields_written(self):
        ww, warnings = self.scene(max_particles=25000, emission_rate=f32(2.5e8),
                                  trapped_air=(f32(0.05), f32(0.8)), lifetime=(2.0, 6.0),
                                  drag=0.0, buoyancy=f32(0.4), radius=f32(0.004),
                                  wave_crest=(0.05, 0.5))
        self.assertEqual(warnings, [])
        self.assertEqual(ww, {"enabled": True, "max_particles": 25000, "emission_rate": 2.5e8,
                              "trapped_air": [0.05, 0.8], "lifetime": [2.0, 6.0], "drag": 0.0,
                              "buoyancy": 0.4, "radius": 0.004})
        # the engine's order, whatever the order given
        self.assertEqual(list(ww), ["enabled", "max_particles", "emission_rate", "trapped_air",
                                    "lifetime", "drag", "buoyancy", "radius"])
        scene, _f, _w, _n = shot_io.build_scene(
            shot_domain(use_whitewater=True, whitewater={"bubble_drag": 20.0}), self.OBJS)
        text = shot_io.dumps(scene)
        self.assertIn('"whitewater": {"enabled": true, "max_particles": 1000000, '
                      '"bubble_drag": 20.0}', text)
        self.assertEqual(json.loads(text), scene)

    def test_radius_zero_omitted(self):
        ww, warnings = self.scene(radius=0.0)
        self.assertNotIn("radius", ww)
        ww, warnings = self.scene(radius=-0.01)  # not from the UI (min 0): the default
        self.assertNotIn("radius", ww)
        self.assertTrue(any("radius" in w for w in warnings), warnings)
        ww, _w = self.scene(radius=f32(0.0125))
        self.assertEqual(ww["radius"], 0.0125)

    def test_ranges_ordered(self):
        ww, warnings = self.scene(trapped_air=(f32(0.9), f32(0.2)), lifetime=(4.0, 1.5),
                                  kinetic_energy=(f32(0.5), f32(0.5)), wave_crest=(0.0, 0.0))
        self.assertEqual(ww["trapped_air"], [0.2, 0.9])
        self.assertEqual(ww["lifetime"], [1.5, 4.0])
        lo, hi = ww["kinetic_energy"]  # equal ends: a hard threshold, max just above
        self.assertEqual(lo, 0.5)
        self.assertTrue(0.5 < hi < 0.50001, hi)
        self.assertEqual(ww["wave_crest"][0], 0.0)
        self.assertGreater(ww["wave_crest"][1], 0.0)
        text = " / ".join(warnings)
        for word in ("trapped air", "lifetime", "kinetic energy", "wave crest"):
            self.assertIn("whitewater " + word, text)
        self.assertEqual(len(warnings), 4, warnings)
        # a lifetime with equal ends is valid (min <= max): written as it is
        ww, warnings = self.scene(lifetime=(2.0, 2.0))
        self.assertEqual((ww["lifetime"], warnings), ([2.0, 2.0], []))

    def test_always_valid_for_the_engine(self):
        """Whatever the settings (values a script can set), the section passes the
        engine's checks (src/scene/whitewater.rs validate), restated here."""
        nan, inf = float("nan"), float("inf")
        cases = [
            dict(max_particles=0, emission_rate=-5.0, drag=-1.0, bubble_drag=-0.1,
                 buoyancy=-2.0),
            dict(max_particles=10 ** 9, trapped_air=(-1.0, -0.5), lifetime=(0.0, 0.0)),
            dict(lifetime=(-3.0, 0.001), kinetic_energy=(7.0, -7.0), wave_crest=(nan, 1.0)),
            dict(emission_rate=inf, drag=nan, radius=inf, trapped_air="x", lifetime=(1.0,)),
            dict(trapped_air=(1e-30, 1e-30), kinetic_energy=(1e6, 1e6)),
        ]
        for c in cases:
            ww, warnings = self.scene(**dict(c))
            self.assertTrue(warnings, c)
            full = dict((f, list(d) if isinstance(d, tuple) else d)
                        for f, d in shot_io.WHITEWATER_DEFAULTS.items())
            full.update(ww)
            self.assertTrue(1 <= full["max_particles"] <= 50000000, (c, ww))
            for f in ("emission_rate", "drag", "bubble_drag", "buoyancy"):
                self.assertTrue(math.isfinite(full[f]) and full[f] >= 0, (c, f, ww))
            for f in shot_io.WHITEWATER_POTENTIALS:
                lo, hi = full[f]
                self.assertTrue(math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi,
                                (c, f, ww))
            lo, hi = full["lifetime"]
            self.assertTrue(math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi, (c, ww))
            if "radius" in ww:
                self.assertTrue(math.isfinite(ww["radius"]) and ww["radius"] > 0, (c, ww))
            self.assertEqual(json.loads(json.dumps(ww, allow_nan=False)), ww)


def rot_xyz(rx, ry, rz):
    """Rotation about x, then y, then z (radians), as a 3 x 3 list."""
    def about(axis, a):
        c, s = math.cos(a), math.sin(a)
        m = [[1.0 if i == j else 0.0 for j in range(3)] for i in range(3)]
        i, j = [k for k in range(3) if k != axis]
        m[i][i], m[i][j], m[j][i], m[j][j] = c, -s, s, c
        return m
    return motion._mul(about(2, rz), motion._mul(about(1, ry), about(0, rx)))


def max_diff(a, b):
    return max(abs(x - y) for ra, rb in zip(a, b) for x, y in zip(ra, rb))


class MotionTests(unittest.TestCase):
    """io/motion.py: a world matrix into rotation + stretch, the sampling plan, the file."""

    def test_polar_split(self):
        r = rot_xyz(0.3, -1.2, 2.9)
        for s in ([[2, 0, 0], [0, 0.5, 0], [0, 0, 3]],       # non-uniform scale
                  [[100, 3, 0], [3, 50, 1], [0, 1, 70]],      # scale and shear
                  [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]):
            a = motion._mul(r, s)
            m = [row + [t] for row, t in zip(a, (1.0, -2.0, 3.0))] + [[0, 0, 0, 1]]
            rr, ss, t = motion.split(m)
            self.assertLess(max_diff(rr, r), 1e-12)
            self.assertLess(max_diff(ss, s), 1e-9 * max(map(max, s)))
            self.assertEqual(t, (1.0, -2.0, 3.0))
        # a mirror: the rotation stays proper, the reflection goes into the stretch
        a = motion._mul(r, [[-1, 0, 0], [0, 2, 0], [0, 0, 1]])
        rr, ss = motion.polar(a)
        self.assertAlmostEqual(motion._det(rr), 1.0, places=12)
        self.assertLess(motion._det(ss), 0)
        self.assertLess(max_diff(motion._mul(rr, ss), a), 1e-12)
        g = motion._mul(motion._t(rr), rr)
        self.assertLess(max_diff(g, [[1, 0, 0], [0, 1, 0], [0, 0, 1]]), 1e-14)
        with self.assertRaises(motion.MotionError):
            motion.polar([[1, 0, 0], [0, 0, 0], [0, 0, 1]])

    def test_quaternions_and_slerp_as_the_engine(self):
        r = rot_xyz(0.3, -1.2, 2.9)
        self.assertLess(max_diff(motion.rotation(motion.quat(r)), r), 1e-14)
        a, b = motion.quat(rot_xyz(0, 0, 0.2)), motion.quat(rot_xyz(0, 0, 1.0))
        mid = motion.rotation(motion.slerp(a, b, 0.5))
        self.assertLess(max_diff(mid, rot_xyz(0, 0, 0.6)), 1e-14)
        # the shorter way round, whatever the sign of the quaternion
        nb = tuple(-c for c in b)
        self.assertLess(max_diff(motion.rotation(motion.slerp(a, nb, 0.5)), mid), 1e-14)

    def test_interpolation_in_the_engines_frame(self):
        p0 = (rot_xyz(0, 0, 0.0), (0.0, 0.0, 0.0))
        p1 = (rot_xyz(0, 0, 0.5), (1.0, 0.0, 0.0))
        for pivot in ((0, 0, 0), (100.0, -50.0, 3.0)):
            for u, p in ((0.0, p0), (1.0, p1)):
                r, t = motion.interpolate(p0, p1, u, pivot)
                self.assertLess(max_diff(r, p[0]), 1e-12)
                self.assertLess(max(abs(a - b) for a, b in zip(t, p[1])), 1e-9)
        r, t = motion.interpolate(p0, p1, 0.5, (0, 0, 0))
        self.assertEqual(t, (0.5, 0.0, 0.0))  # linear in scene coordinates about the origin
        # about another pivot the translation differs by (lerp(R) - slerp(R)) s
        _r, t2 = motion.interpolate(p0, p1, 0.5, (100.0, 0.0, 0.0))
        self.assertGreater(abs(t2[0] - 0.5) + abs(t2[1]), 0.1)

    def test_plan_samples_frames_and_sub_frames_and_refines(self):
        body = [motion.corners((-0.1, -0.1, -0.1), (0.1, 0.1, 0.1))]

        def sliding(f):  # uniform translation, no rotation: linear is exact
            return [(rot_xyz(0, 0, 0), (0.1 * f, 0.0, 0.0))]

        times, seen, worst, capped = motion.plan(sliding, 1, 5, body, 1e-4)
        self.assertEqual(times, [1 + k / 4 for k in range(17)])  # 4 per frame, every frame
        self.assertLess(worst, 1e-12)
        self.assertEqual(capped, 0)

        def falling(f):  # accelerating: halves its intervals until the error is below tol
            return [(rot_xyz(0, 0, 0), (0.0, 0.0, -0.5 * 9.81 * (f / 24.0) ** 2))]

        tol = 1e-6
        times, seen, worst, capped = motion.plan(falling, 1, 5, body, tol)
        self.assertLessEqual(worst, tol)
        self.assertEqual(capped, 0)
        self.assertGreater(len(times), 17)
        self.assertEqual(times, sorted(set(times)))
        self.assertTrue(all(float(k) in times for k in range(1, 6)))
        # with the true error of every interval's midpoint below tol
        for a, b in zip(times, times[1:]):
            self.assertLessEqual(motion.point_error(falling(a)[0], falling(b)[0],
                                                    falling((a + b) / 2)[0], body[0]), tol)

        def spinning(f):  # a uniform spin is a slerp: 3 turns a frame need no more than
            return [(rot_xyz(0, 0, 6 * math.pi * f), (0.0, 0.0, 0.0))]  # 8 samples a frame

        times, seen, worst, capped = motion.plan(spinning, 1, 2, body, 1e-6)
        self.assertEqual((len(times), capped), (9, 0))
        self.assertLess(worst, 1e-12)

        def shaking(f):  # 7.3 wobbles of a radian a frame: beyond 64 samples a frame, capped
            return [(rot_xyz(0, 0, math.sin(14.6 * math.pi * f)), (0.0, 0.0, 0.0))]

        times, seen, worst, capped = motion.plan(shaking, 1, 2, body, 1e-4)
        self.assertGreater(capped, 0)
        self.assertEqual(len(times), 65)  # 64 a frame, and the last frame
        self.assertGreater(worst, 1e-4)

    def test_motion_file_text(self):
        r = rot_xyz(0.1, 0.2, 0.3)
        samples = [(0.0, r, (1.0, 2.0, -0.0)), (1 / 24, r, (1.5, 2.0, 3.0))]
        text = motion.motion_text(samples)
        self.assertEqual(text, motion.motion_text(samples))
        data = json.loads(text)
        self.assertEqual([s["time"] for s in data["samples"]], [0.0, round(1 / 24, 10)])
        m = data["samples"][0]["matrix"]
        self.assertEqual(m[3], [0.0, 0.0, 0.0, 1.0])
        self.assertEqual([row[3] for row in m[:3]], [1.0, 2.0, 0.0])
        self.assertLess(max_diff([row[:3] for row in m[:3]], r), 1e-10)
        self.assertNotIn("-0.0", text)
        self.assertEqual(len(text.splitlines()), 2 + 2 + 2)  # a line per sample

    def test_moving_obstacle_in_the_scene(self):
        r = rot_xyz(0, 0, 0)
        track = [(0.0, r, (-0.5, 0.5, 0.5)), (0.4, r, (1.0, 0.5, 0.5))]
        water = shot_io.ShotObject("Water", "LIQUID", ((0, 0, 0), (0.5, 1, 0.3)),
                                   box=((0, 0, 0), (0.5, 1, 0.3)))
        # a box in its own frame, starting outside the domain: not clipped, not left out
        cube = shot_io.ShotObject("Cube", "OBSTACLE", ((-0.6, 0.4, 0.4), (1.1, 0.6, 0.6)),
                                  box=((-0.1, -0.1, -0.1), (0.1, 0.1, 0.1)), motion=track)
        rock = shot_io.ShotObject("Rock", "OBSTACLE", ((0.9, 0.4, 0.4), (1.1, 0.6, 0.6)),
                                  corners=cube_corners((-0.1,) * 3, (0.1,) * 3), motion=track)
        far = shot_io.ShotObject("Far", "OBSTACLE", ((5, 5, 5), (6, 6, 6)),
                                 box=((-0.1,) * 3, (0.1,) * 3), motion=track)
        scene, files, warnings, names = shot_io.build_scene(shot_domain(),
                                                            [water, cube, rock, far])
        self.assertEqual(scene["obstacles"], [
            {"box": {"min": [-0.1, -0.1, -0.1], "max": [0.1, 0.1, 0.1]}, "manning_n": 0.0,
             "motion_file": "obstacle_Cube_motion.json"},
            {"stl": "obstacle_Rock.stl", "fill": "solid", "manning_n": 0.0,
             "motion_file": "obstacle_Rock_motion.json"}])
        self.assertEqual(names["obstacles[1]"], "Rock")
        self.assertEqual(sorted(files), ["obstacle_Cube_motion.json", "obstacle_Rock.stl",
                                         "obstacle_Rock_motion.json"])
        self.assertEqual(files["obstacle_Cube_motion.json"], motion.motion_text(track))
        self.assertTrue(any("Far never enters the domain" in w for w in warnings), warnings)


class CacheFilesTests(Tmp):
    def make(self):
        d = self.p("c")
        make_cache.make_cache(d, frames=3, count=20, mesh=True, whitewater=True)
        os.makedirs(os.path.join(d, "checkpoints"))
        os.makedirs(os.path.join(d, "scene", "meshes"))
        os.makedirs(os.path.join(d, "flood"))
        own = ["checkpoints/ckpt_000002.bin", "checkpoints/.ckpt_000003.bin.tmp",
               "scene/scene.json", "scene/meshes/rock.stl", "scene/rock_motion.json",
               "points/frame_000004.ply", "whitewater/frame_000004.ply",
               "whitewater/.frame_000005.ply.tmp",
               ".flip-bake.lock", "flood/max_depth.asc", "flood/max_depth.prj"]
        user = ["notes.txt", "points/notes.txt", "mesh/render.blend", "flood/mine.asc",
                "whitewater/notes.txt", "whitewater/frame_1.ply",
                "checkpoints/keep.bin", "scene/other.stl", "points/frame_1.ply"]
        for r in own + user:
            with open(os.path.join(d, r), "w") as f:
                f.write("x")
        with open(os.path.join(d, "scene", "scene.json"), "w") as f:
            json.dump({"obstacles": [{"stl": "meshes/rock.stl",
                                      "motion_file": "rock_motion.json"}]}, f)
        man = json.load(open(os.path.join(d, "cache.json")))
        man["frame_end"] = 5
        man["flood"] = {"max_depth": "flood/max_depth.asc"}
        json.dump(man, open(os.path.join(d, "cache.json"), "w"))
        return d, own, user

    def test_free_deletes_exactly_the_cache(self):
        d, own, user = self.make()
        owned = cachefiles.owned_files(d)
        rel = sorted(os.path.relpath(p, d) for p in owned)
        for r in own + ["cache.json", "points/frame_000001.ply", "mesh/frame_000003.ply",
                        "whitewater/frame_000002.ply"]:
            self.assertIn(r, rel)
        for r in user:
            self.assertNotIn(r, rel)
        self.assertEqual(sorted(cachefiles.foreign_files(d)), sorted(user))
        deleted, left = cachefiles.free(d)
        self.assertEqual(sorted(deleted), owned)
        self.assertEqual(sorted(os.path.relpath(p, d) for p in left), sorted(user))
        self.assertFalse(os.path.exists(os.path.join(d, "scene", "meshes")))
        self.assertFalse(cachefiles.is_cache(d))
        with self.assertRaises(ValueError):  # no cache: nothing is the cache's
            cachefiles.owned_files(d)

    def test_listed_paths_outside_are_ignored(self):
        d, _own, _user = self.make()
        man = json.load(open(os.path.join(d, "cache.json")))
        man["frames"][0]["points"] = "../../thesis.txt"
        json.dump(man, open(os.path.join(d, "cache.json"), "w"))
        for p in cachefiles.owned_files(d):
            self.assertTrue(p.startswith(d + os.sep), p)

    def test_lock_holder(self):
        d = self.p("l")
        os.makedirs(d)
        self.assertIsNone(cachefiles.lock_holder(d))
        import socket
        with open(os.path.join(d, ".flip-bake.lock"), "w") as f:
            f.write("pid %d\nhost %s\n" % (os.getpid(), socket.gethostname()))
        self.assertEqual(cachefiles.lock_holder(d)[0], os.getpid())
        p = subprocess.Popen([sys.executable, "-c", "pass"])
        p.wait()
        with open(os.path.join(d, ".flip-bake.lock"), "w") as f:
            f.write("pid %d\nhost %s\n" % (p.pid, socket.gethostname()))
        self.assertIsNone(cachefiles.lock_holder(d))  # stale


if __name__ == "__main__":
    import blender_unittest
    blender_unittest.main(globals(), "io unit tests, Python %s (%s)" % (
        sys.version.split()[0], "numpy" if blender_unittest.has_numpy() else "no numpy"))
