"""`flip ensemble` end to end on samples/breach_valley (the shallow-water
scene with a gradual breach, 4 m cells, 150 x 50 rasters): 20 members over
breach width and Manning's n.

- on a local Ray cluster, with one member's worker killed mid-bake: it is
  baked again and the ensemble completes; the maps equal the reduction
  computed here, directly from the members' rasters;
- the same seed gives the same members and the same maps in the local
  pool, and an interrupted ensemble re-uses its finished members.

Run from the repository root:
    .venv-ensemble/bin/python -m unittest discover -s python/tests -v
"""

import glob
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
FLIP = os.environ.get("FLIP_TEST_BIN", os.path.join(ROOT, "target", "debug", "flip"))
SPEC = os.path.join(ROOT, "samples", "breach_valley", "ensemble.json")

try:
    import ray  # noqa: F401
    HAVE_RAY = True
except ImportError:
    HAVE_RAY = False


def read_asc(path):
    with open(path) as f:
        head = [next(f).split() for _ in range(6)]
        h = {k.lower(): v for k, v in head}
        body = f.read().split()
    return h, body


def ensemble(out, *extra, wait=True):
    cmd = [FLIP, "ensemble", SPEC, "-o", out, "--python", sys.executable] + list(extra)
    if not wait:
        # its own process group, so the test can press Ctrl-C on it alone
        return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True, start_new_session=True)
    return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def records(out):
    import json
    rs = {}
    for p in sorted(glob.glob(os.path.join(out, "members", "*", "record.json"))):
        with open(p) as f:
            rs[os.path.basename(os.path.dirname(p))] = json.load(f)
    return rs


def f32(x):
    import struct
    return struct.unpack("f", struct.pack("f", x))[0]


def direct_maps(out, depths=(0.1, 0.5, 1.0), quantiles=(0.05, 0.5, 0.95)):
    """The reduction written out by hand from the members' rasters."""
    members = sorted(glob.glob(os.path.join(out, "members", "*", "flood")))
    depth = [read_asc(os.path.join(m, "max_depth.asc"))[1] for m in members]
    arr = [read_asc(os.path.join(m, "arrival_time.asc"))[1] for m in members]
    n, cells = len(members), len(depth[0])
    maps = {}
    for d in depths:
        tag = ("%g" % d)
        maps["p_depth_gt_" + tag] = [
            f32(sum(1 for k in range(n) if max(float(depth[k][c]), 0.0) > d) / n)
            for c in range(cells)]
    for q in quantiles:
        r = max(1, math.ceil(q * n)) - 1
        tag = "%g" % (q * 100)
        maps["max_depth_p" + tag] = [
            sorted(max(float(depth[k][c]), 0.0) for k in range(n))[r] for c in range(cells)]
        col = []
        for c in range(cells):
            a = sorted(float(arr[k][c]) if float(arr[k][c]) != -9999 else math.inf
                       for k in range(n))[r]
            col.append(a if math.isfinite(a) else -9999.0)
        maps["arrival_time_p" + tag] = col
    return n, maps


@unittest.skipUnless(os.path.isfile(FLIP), "no flip binary at %s" % FLIP)
class EnsembleTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="flip-ensemble-")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def assert_maps_equal_direct(self, out):
        n, want = direct_maps(out)
        self.assertEqual(n, 20)
        for stem, values in want.items():
            _, got = read_asc(os.path.join(out, "maps", stem + ".asc"))
            got = [float(v) for v in got]
            self.assertEqual(len(got), len(values), stem)
            bad = [c for c, (g, w) in enumerate(zip(got, values)) if abs(g - w) > 1e-6]
            self.assertEqual(bad, [], "%s differs in %d cells" % (stem, len(bad)))
            for ext in (".prj", ".tif", ".png"):
                self.assertTrue(os.path.isfile(os.path.join(out, "maps", stem + ext)), stem + ext)

    @unittest.skipUnless(HAVE_RAY, "ray is not installed (bash scripts/ensure-ray.sh)")
    def test_1_ray_ensemble_with_a_killed_worker_completes_and_maps_match(self):
        out = os.path.join(self.tmp, "ray")
        p = ensemble(out, wait=False)
        killed = None
        deadline = time.time() + 240
        import json
        while p.poll() is None and time.time() < deadline and killed is None:
            for a in sorted(glob.glob(os.path.join(out, "members", "*", "attempt.json"))):
                mdir = os.path.dirname(a)
                if os.path.exists(os.path.join(mdir, "record.json")):
                    continue
                try:
                    with open(a) as f:
                        rec = json.load(f)
                except (OSError, ValueError):
                    continue
                # mid-bake: its cache has a manifest, its record is not written
                if os.path.isfile(os.path.join(mdir, "cache", "cache.json")):
                    try:
                        os.kill(rec["worker_pid"], signal.SIGKILL)
                    except ProcessLookupError:
                        continue
                    killed = os.path.basename(mdir)
                    break
            time.sleep(0.05)
        log, _ = p.communicate(timeout=300)
        self.assertEqual(p.returncode, 0, log)
        self.assertIsNotNone(killed, "no member was caught mid-bake:\n" + log)
        rs = records(out)
        self.assertEqual(len(rs), 20, log)
        self.assertTrue(all(r["status"] == "done" for r in rs.values()), rs)
        self.assertEqual(rs[killed]["attempts"], 2, (killed, rs[killed], log))
        self.assertTrue(all(r["attempts"] == 1 for k, r in rs.items() if k != killed))
        self.assert_maps_equal_direct(out)
        with open(os.path.join(out, "ensemble.json")) as f:
            e = json.load(f)
        self.assertTrue(e["complete"])
        self.assertEqual(e["members_done"], 20)
        self.assertEqual(e["timings"]["scheduler"], "ray")
        widths = [m["parameters"]["breach_width"] for m in e["members"]]
        # Latin hypercube: one member in each 1/20 of [8, 32]
        self.assertEqual(sorted(int((w - 8) / 24 * 20) for w in widths), list(range(20)))

    def test_2_pool_gives_the_same_members_and_maps_and_resumes(self):
        out = os.path.join(self.tmp, "pool")
        p = ensemble(out, "--pool", wait=False)
        # interrupt once a few members are done
        deadline = time.time() + 120
        while p.poll() is None and time.time() < deadline and len(records(out)) < 4:
            time.sleep(0.05)
        os.killpg(p.pid, signal.SIGINT)  # Ctrl-C: the whole process group
        log, _ = p.communicate(timeout=120)
        self.assertNotEqual(p.returncode, 0, log)
        self.assertIn("interrupted", log)
        before = {k: (r, os.path.getmtime(os.path.join(out, "members", k, "record.json")))
                  for k, r in records(out).items() if r["status"] == "done"}
        self.assertGreaterEqual(len(before), 4, log)
        self.assertLess(len(before), 20, log)
        r = ensemble(out, "--pool")
        self.assertEqual(r.returncode, 0, r.stdout)
        self.assertIn("%d done, %d to bake" % (len(before), 20 - len(before)), r.stdout)
        after = records(out)
        for k, (rec, mtime) in before.items():
            self.assertEqual(after[k], rec, k)
            self.assertEqual(os.path.getmtime(os.path.join(out, "members", k, "record.json")),
                             mtime, "%s was baked again" % k)
        self.assert_maps_equal_direct(out)
        # a third run bakes nothing and writes the same maps
        r = ensemble(out, "--pool")
        self.assertEqual(r.returncode, 0, r.stdout)
        self.assertIn("20 done, 0 to bake", r.stdout)
        ray_out = os.path.join(self.tmp, "ray")
        if os.path.isdir(os.path.join(ray_out, "maps")):
            for f in sorted(glob.glob(os.path.join(ray_out, "maps", "*.asc"))):
                with open(f, "rb") as a, open(os.path.join(out, "maps", os.path.basename(f)), "rb") as b:
                    self.assertEqual(a.read(), b.read(), os.path.basename(f))
            for s in sorted(glob.glob(os.path.join(ray_out, "members", "*", "scene.json"))):
                rel = os.path.relpath(s, ray_out)
                with open(s, "rb") as a, open(os.path.join(out, rel), "rb") as b:
                    self.assertEqual(a.read(), b.read(), rel)

    def test_3_a_folder_of_other_files_is_refused_and_left_alone(self):
        out = os.path.join(self.tmp, "user")
        os.makedirs(out)
        with open(os.path.join(out, "notes.txt"), "w") as f:
            f.write("mine")
        r = ensemble(out, "--pool")
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("not an ensemble folder", r.stdout)
        self.assertEqual(os.listdir(out), ["notes.txt"])


if __name__ == "__main__":
    unittest.main()
