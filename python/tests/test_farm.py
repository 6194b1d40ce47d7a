"""The farm render (flip_ensemble.farm, `python -m flip_ensemble farm`).

    PYTHONPATH=python .venv-ensemble/bin/python -m unittest discover -s python/tests -v

Bakes a 24-frame cache with the flip binary (FLIP_TEST_BIN, default
target/debug/flip), renders it with Blender (FLIP_TEST_BLENDER, default
`blender` on PATH) at 64x36 in Cycles; the Ray case starts a local Ray
cluster of 2 CPUs. Cases that need what is missing are skipped, with the
reason; the folder rules need neither.
"""

import json
import os
import re
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PYDIR = os.path.join(ROOT, "python")
if PYDIR not in sys.path:
    sys.path.insert(0, PYDIR)
# Ray's local workers (and the CLI's subprocess) import this tree's package
os.environ["PYTHONPATH"] = os.pathsep.join(
    [PYDIR] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])

from flip_ensemble import farm as farm_mod  # noqa: E402
from flip_ensemble.farm import FarmError, render_farm  # noqa: E402

FLIP = os.environ.get("FLIP_TEST_BIN") or os.path.join(ROOT, "target", "debug", "flip")
if not os.path.isabs(FLIP):
    FLIP = os.path.join(ROOT, FLIP)
BLENDER = os.environ.get("FLIP_TEST_BLENDER") or shutil.which("blender")
HEADLESS = os.path.join(ROOT, "blender_addon", "headless.py")
try:
    import ray
except ImportError:
    ray = None

W, H = 64, 36
FAST = ["--resolution", "%dx%d" % (W, H), "--samples", "1"]
# slow enough (about 0.5 s a frame) that a chunk can be killed between frames
SLOW = ["--resolution", "%dx%d" % (W, H), "--samples", "512"]

TMP = None
CACHE = None
CACHE_WHY = None


def setUpModule():
    global TMP, CACHE, CACHE_WHY
    TMP = tempfile.mkdtemp(prefix="flip-farm-test-")
    os.environ.setdefault("XDG_RUNTIME_DIR", os.path.join(TMP, "xdg"))
    os.makedirs(os.environ["XDG_RUNTIME_DIR"], exist_ok=True)
    if not os.access(FLIP, os.X_OK):
        CACHE_WHY = "no flip binary at %s (build it, or set FLIP_TEST_BIN)" % FLIP
        return
    with open(os.path.join(ROOT, "samples", "dam_break", "scene.json")) as f:
        scene = json.load(f)
    scene["domain"]["cell_size"] = 0.125
    scene["output"]["frames"] = 24
    path = os.path.join(TMP, "scene.json")
    with open(path, "w") as f:
        json.dump(scene, f)
    CACHE = os.path.join(TMP, "cache")
    p = subprocess.run([FLIP, "bake", path, "-o", CACHE, "--frames", "24", "-q"],
                       capture_output=True, text=True, timeout=300)
    if p.returncode != 0:
        CACHE, CACHE_WHY = None, "flip bake failed: %s" % (p.stderr or p.stdout)[-500:]


def tearDownModule():
    if TMP:
        shutil.rmtree(TMP, ignore_errors=True)


def need_render(test):
    if CACHE is None:
        test.skipTest(CACHE_WHY)
    if not BLENDER:
        test.skipTest("no blender on PATH (or set FLIP_TEST_BLENDER)")


def png_size(path):
    """(width, height) of a whole PNG file (signature, IHDR first, IEND last)."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n" or data[12:16] != b"IHDR":
        raise AssertionError("%s: not a PNG" % path)
    if data[-8:-4] != b"IEND":
        raise AssertionError("%s: truncated PNG (no IEND)" % path)
    return struct.unpack(">II", data[16:24])


def published_counts(out):
    """{frame: how many times a render published it}, over every attempt's log."""
    counts = {}
    state = os.path.join(out, farm_mod.STATE_DIR)
    for name in os.listdir(state):
        if name.endswith(".log"):
            for f in farm_mod._published(os.path.join(state, name)):
                counts[f] = counts.get(f, 0) + 1
    return counts


def fake_cache(path, first=1, last=24):
    os.makedirs(path, exist_ok=True)
    with open(os.path.join(path, "cache.json"), "w") as f:
        json.dump({"format": "flip-cache", "version": 1, "frame_start": first,
                   "frame_end": last}, f)
    return path


def cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "flip_ensemble", "farm"] + list(args),
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT)


def flip_cli(cache, *args, timeout=300):
    """`flip render-farm CACHE ...`: the binary's front door to the same farm."""
    return subprocess.run([FLIP, "render-farm", cache, "--python", sys.executable] + list(args),
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT)


class Killer(threading.Thread):
    """Kills one chunk's first attempt with SIGKILL once its first frame is published
    (and while its Blender still runs): the worker (`which="worker_pid"`, Ray) or
    Blender itself (`which="child_pid"`, the pool, where the worker is the test)."""

    def __init__(self, out, first, last, which):
        super().__init__(daemon=True)
        self.record = farm_mod._attempt_file(out, first, last)
        self.first_png = os.path.join(out, farm_mod.FRAME_NAME % first)
        self.pngs = [os.path.join(out, farm_mod.FRAME_NAME % f) for f in range(first, last + 1)]
        self.which = which
        self.stop = threading.Event()
        self.killed = None

    def run(self):
        while not self.stop.is_set():
            rec = farm_mod.read_json(self.record) or {}
            if (rec.get("attempt") == 1 and os.path.exists(self.first_png)
                    and farm_mod._alive(rec["child_pid"])):
                present = [os.path.exists(p) for p in self.pngs]
                os.kill(rec[self.which], signal.SIGKILL)
                self.killed = dict(rec, present=present)
                return
            time.sleep(0.02)


class FarmFolderTest(unittest.TestCase):
    """The folder rules: never a file the farm did not write (no Blender needed)."""

    def setUp(self):
        self.d = tempfile.mkdtemp(dir=TMP)
        self.cache = fake_cache(os.path.join(self.d, "cache"))

    def farm(self, out, **kw):
        kw.setdefault("blender", "/bin/false")
        return render_farm(self.cache, out, frames=(1, 8), chunk=4, headless=HEADLESS,
                           scheduler="pool", workers=1, **kw)

    def test_refuses_frames_of_another(self):
        out = os.path.join(self.d, "out")
        os.makedirs(out)
        mine = os.path.join(out, "frame_0003.png")
        with open(mine, "wb") as f:
            f.write(b"not ours")
        with self.assertRaises(FarmError) as e:
            self.farm(out)
        self.assertIn(mine, str(e.exception))
        self.assertEqual(sorted(os.listdir(out)), ["frame_0003.png"])
        with open(mine, "rb") as f:
            self.assertEqual(f.read(), b"not ours")
        p = cli("--cache", self.cache, "--out", out, "--frames", "1-8", "--pool",
                "--blender", "/bin/false", "--headless", HEADLESS)
        self.assertEqual(p.returncode, 2, p.stdout + p.stderr)
        self.assertIn(mine, p.stderr)

    def test_refuses_a_farm_json_not_ours(self):
        out = os.path.join(self.d, "out")
        os.makedirs(out)
        with open(os.path.join(out, "farm.json"), "w") as f:
            f.write('{"hello": 1}\n')
        with self.assertRaises(FarmError) as e:
            self.farm(out)
        self.assertIn(os.path.join(out, "farm.json"), str(e.exception))
        with open(os.path.join(out, "farm.json")) as f:
            self.assertEqual(f.read(), '{"hello": 1}\n')

    def test_another_farms_frames_refused_same_farm_resumed(self):
        out = os.path.join(self.d, "out")
        # a complete farm of frames 1-8 (as a finished run leaves it)
        os.makedirs(out)
        farm_mod.write_json(os.path.join(out, "farm.json"), {
            "format": farm_mod.FORMAT, "version": 1, "cache": self.cache, "range": [1, 8],
            "blend": None, "extra": [], "frames": []})
        for f in range(1, 9):
            with open(os.path.join(out, farm_mod.FRAME_NAME % f), "wb") as fh:
                fh.write(b"frame %d" % f)
        before = {n: os.stat(os.path.join(out, n)).st_mtime_ns for n in os.listdir(out)
                  if n.startswith("frame_")}
        for kw in ({"frames": (1, 12)}, {"extra": ["--samples", "9"]}):
            with self.assertRaises(FarmError) as e:
                render_farm(self.cache, out, chunk=4, headless=HEADLESS, scheduler="pool",
                            blender="/bin/false", **dict({"frames": (1, 8)}, **kw))
            self.assertIn("another farm", str(e.exception))
        # the same farm again: every chunk is there, nothing runs (/bin/false would fail)
        rec = self.farm(out)
        self.assertEqual(rec["missing"], [])
        self.assertTrue(rec["resumed"])
        self.assertEqual([c["status"] for c in rec["chunks"]], ["kept", "kept"])
        self.assertEqual([e["frame"] for e in rec["frames"]], list(range(1, 9)))
        after = {n: os.stat(os.path.join(out, n)).st_mtime_ns for n in before}
        self.assertEqual(before, after)

    def test_failed_chunk_not_retried_exit_1(self):
        out = os.path.join(self.d, "out")
        p = cli("--cache", self.cache, "--out", out, "--frames", "1-8", "--chunk", "4",
                "--pool", "--blender", "/bin/false", "--headless", HEADLESS)
        self.assertEqual(p.returncode, 1, p.stdout + p.stderr)
        self.assertEqual(len(re.findall(r"^chunk 000[15]-000[48] failed after 1 attempt:",
                                        p.stdout, re.M)), 2, p.stdout)
        self.assertIn("missing: 1-8", p.stdout)
        rec = farm_mod.read_json(os.path.join(out, "farm.json"))
        self.assertEqual(rec["status"], "incomplete")
        self.assertEqual(rec["missing"], list(range(1, 9)))
        self.assertEqual([c["attempts"] for c in rec["chunks"]], [1, 1])

    def test_lock_held_refused_stale_taken_over(self):
        out = os.path.join(self.d, "out")
        os.makedirs(out)
        lock = os.path.join(out, farm_mod.LOCK_FILE)
        host = farm_mod.socket.gethostname()
        with open(lock, "w") as f:
            json.dump({"pid": os.getppid(), "host": host}, f)
        with self.assertRaises(FarmError) as e:
            self.farm(out)
        self.assertIn("another farm (pid %d" % os.getppid(), str(e.exception))
        self.assertFalse(os.path.exists(os.path.join(out, "farm.json")))
        gone = subprocess.Popen(["true"])
        gone.wait()
        with open(lock, "w") as f:
            json.dump({"pid": gone.pid, "host": host}, f)
        rec = self.farm(out)  # /bin/false: the chunks fail, but the farm ran
        self.assertEqual(len(rec["missing"]), 8)
        self.assertFalse(os.path.exists(lock))

    def test_reserved_headless_args(self):
        with self.assertRaises(FarmError) as e:
            self.farm(os.path.join(self.d, "out"), extra=["--output", "/tmp/x"])
        self.assertIn("--output", str(e.exception))
        self.assertFalse(os.path.exists(os.path.join(self.d, "out")))


class PoolFarmTest(unittest.TestCase):
    """The local pool (no Ray): the command line, a resume, a killed Blender."""

    def setUp(self):
        need_render(self)

    def test_cli_pool_then_resume(self):
        out = os.path.join(TMP, "pool")
        t0 = time.time()
        p = flip_cli(CACHE, "-o", out, "--frames", "3-8", "--chunk", "3", "--pool",
                     "--workers", "2", "--blender", BLENDER, "--", *FAST)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        lines = [ln for ln in p.stdout.splitlines() if ln.startswith("chunk ")]
        self.assertEqual(sorted(ln.split()[1] for ln in lines), ["0003-0005", "0006-0008"])
        self.assertTrue(all(" done: 3 rendered, 0 kept, 1 attempt," in ln for ln in lines), lines)
        rec = farm_mod.read_json(os.path.join(out, "farm.json"))
        self.assertEqual(rec["status"], "complete")
        self.assertEqual([(e["frame"], e["file"]) for e in rec["frames"]],
                         [(f, "frame_%04d.png" % f) for f in range(3, 9)])
        for f in range(3, 9):
            self.assertEqual(png_size(os.path.join(out, "frame_%04d.png" % f)), (W, H))
        self.assertEqual(published_counts(out), {f: 1 for f in range(3, 9)})
        print("\n  pool, 6 frames, 2 chunks: %.1f s" % (time.time() - t0), file=sys.stderr)
        before = {n: os.stat(os.path.join(out, n)).st_ino for n in os.listdir(out)
                  if n.startswith("frame_")}
        p = cli("--cache", CACHE, "--out", out, "--frames", "3-8", "--chunk", "3", "--pool",
                "--blender", BLENDER, "--", *FAST)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        self.assertEqual(p.stdout.count(" kept: its 3 frames are already there"), 2, p.stdout)
        self.assertEqual(before, {n: os.stat(os.path.join(out, n)).st_ino for n in before})

    def test_pool_killed_blender_retried(self):
        out = os.path.join(TMP, "pool_kill")
        killer = Killer(out, 1, 4, "child_pid")
        killer.start()
        try:
            rec = render_farm(CACHE, out, frames=(1, 4), chunk=4, blender=BLENDER,
                              headless=HEADLESS, extra=SLOW, scheduler="pool", workers=1)
        finally:
            killer.stop.set()
        self.assertIsNotNone(killer.killed, "the chunk ended before it could be killed")
        self.assertFalse(killer.killed["present"][-1], "killed after its last frame")
        self.assertEqual(rec["missing"], [])
        self.assertEqual(rec["chunks"][0]["attempts"], 2)
        self.assertEqual(published_counts(out), {f: 1 for f in range(1, 5)})
        self.assertEqual(sorted(n for n in os.listdir(out) if n != ".farm"),
                         ["farm.json"] + ["frame_%04d.png" % f for f in range(1, 5)])


@unittest.skipIf(ray is None, "ray is not installed (scripts/ensure-ray.sh)")
class RayFarmTest(unittest.TestCase):
    """24 frames on a local Ray cluster of 2 CPUs, one chunk's worker killed."""

    @classmethod
    def setUpClass(cls):
        if CACHE is None or not BLENDER:
            return
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False,
                 configure_logging=False)

    @classmethod
    def tearDownClass(cls):
        if ray.is_initialized():
            ray.shutdown()

    def setUp(self):
        need_render(self)

    def test_killed_worker_each_frame_once(self):
        out = os.path.join(TMP, "ray")
        killer = Killer(out, 5, 8, "worker_pid")
        killer.start()
        t0 = time.time()
        ended = []
        try:
            rec = render_farm(CACHE, out, frames=(1, 24), chunk=4, blender=BLENDER,
                              headless=HEADLESS, extra=SLOW, scheduler="ray", max_retries=3,
                              on_chunk=lambda c: ended.append(c["first"]))
        finally:
            killer.stop.set()
        took = time.time() - t0
        k = killer.killed
        self.assertIsNotNone(k, "chunk 5-8 ended before it could be killed")
        self.assertTrue(k["present"][0] and not k["present"][-1], k["present"])
        # all 24 frames, once each, whole, nothing else in the folder
        self.assertEqual(rec["status"], "complete")
        self.assertEqual(rec["missing"], [])
        names = sorted(os.listdir(out))
        self.assertEqual(names, [".farm", "farm.json"] + ["frame_%04d.png" % f
                                                         for f in range(1, 25)])
        for f in range(1, 25):
            self.assertEqual(png_size(os.path.join(out, "frame_%04d.png" % f)), (W, H))
        self.assertEqual(published_counts(out), {f: 1 for f in range(1, 25)})
        # the record: frames in order, the killed chunk with 2 attempts
        on_disk = farm_mod.read_json(os.path.join(out, "farm.json"))
        self.assertEqual(on_disk, json.loads(json.dumps(rec)))
        self.assertEqual([e["frame"] for e in rec["frames"]], list(range(1, 25)))
        self.assertEqual([e["file"] for e in rec["frames"]],
                         ["frame_%04d.png" % f for f in range(1, 25)])
        self.assertEqual(sorted(ended), [1, 5, 9, 13, 17, 21])
        by_first = {c["first"]: c for c in rec["chunks"]}
        self.assertEqual([c["first"] for c in rec["chunks"]], [1, 5, 9, 13, 17, 21])
        self.assertEqual({f: c["attempts"] for f, c in by_first.items()},
                         {1: 1, 5: 2, 9: 1, 13: 1, 17: 1, 21: 1})
        killed_chunk = by_first[5]
        self.assertEqual(killed_chunk["status"], "done")
        self.assertNotEqual(killed_chunk["worker_pid"], k["worker_pid"])
        first_try = [e["frame"] for e in rec["frames"] if 5 <= e["frame"] <= 8
                     and e["attempt"] == 1]
        second_try = [e["frame"] for e in rec["frames"] if 5 <= e["frame"] <= 8
                      and e["attempt"] == 2]
        self.assertIn(5, first_try)
        self.assertEqual(sorted(first_try + second_try), [5, 6, 7, 8])
        log2 = os.path.join(out, killed_chunk["log"])
        with open(log2) as f:
            text = f.read()
        for fr in first_try:
            self.assertIn("flip: farm: frame %d exists" % fr, text)
        self.assertTrue(all(e["seconds"] is not None for e in rec["frames"]))
        print("\n  ray, 24 frames, 6 chunks, one worker killed: %.1f s" % took,
              file=sys.stderr)


if __name__ == "__main__":
    unittest.main()
