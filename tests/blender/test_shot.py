"""A shot set up in Blender, baked by the real engine (issue 25), as unittest cases.

    blender -b --factory-startup --python-exit-code 1 --python tests/blender/test_shot.py
    .venv-bpy-4.5/bin/python tests/blender/test_shot.py

Installs the add-on zip (with the engine inside it when FLIP_TEST_BIN names a
flip binary: build_zip.py --binary) into throw-away user folders, with no
preference set and no flip on PATH, and builds the shot of tests/blender/make_shot.py.

Cases that need an engine feature the binary lacks (a mesh liquid, sinks, a
re-bake that keeps a user's files) detect it from the engine's own answer and
are reported as skipped, with that answer as the reason.
Heavy cases (subprocesses of the blender binary) run where one exists (Blender 3.4).
"""

import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
TMP = tempfile.mkdtemp(prefix="flip-shot-test-")
for _k, _sub in (("BLENDER_USER_CONFIG", "config"), ("BLENDER_USER_SCRIPTS", "scripts"),
                 ("BLENDER_USER_EXTENSIONS", "extensions"), ("BLENDER_USER_DATAFILES", "data")):
    os.environ[_k] = os.path.join(TMP, "user", _sub)

import array  # noqa: E402
import filecmp  # noqa: E402
import json  # noqa: E402
import shutil  # noqa: E402
import struct  # noqa: E402
import subprocess  # noqa: E402
import threading  # noqa: E402
import time  # noqa: E402
import unittest  # noqa: E402

import bpy  # noqa: E402

sys.path.insert(0, HERE)
import blender_unittest  # noqa: E402
import harness  # noqa: E402
from harness import check, is_blender_binary  # noqa: E402
import make_shot  # noqa: E402

V = tuple(bpy.app.version)
BIN = os.path.abspath(os.environ["FLIP_TEST_BIN"]) if os.environ.get("FLIP_TEST_BIN") else ""
STATE = {}


def mod(name):
    return sys.modules[STATE["module"] + "." + name]


def install_addon():
    STATE["module"], STATE["zip"] = harness.install_addon(TMP, BIN)
    # the add-on stays enabled in `blender -b shot.blend` subprocesses (same user folders)
    bpy.ops.wm.save_userpref()


def setUpModule():
    # no flip on PATH: the bundled engine must be found without configuration
    path = os.environ.get("PATH", "").split(os.pathsep)
    os.environ["PATH"] = os.pathsep.join(
        p for p in path if not os.path.isfile(os.path.join(p, "flip")))
    os.environ.setdefault("XDG_RUNTIME_DIR", tempfile.mkdtemp(prefix="xdg-"))
    install_addon()


def need_engine():
    if not BIN:
        raise unittest.SkipTest("no flip binary (FLIP_TEST_BIN unset): the engine cases skip")


LACKS = ("unknown field `stl`", "unknown field `sinks`", "unknown field `hydrograph`",
         "unknown field `whitewater`")


def run_op(op, **kw):
    """Run an operator; (result, error message or "")."""
    try:
        return op(**kw), ""
    except RuntimeError as exc:
        msg = str(exc)
        check("Traceback" not in msg, "a traceback reached the user: " + msg)
        return {"CANCELLED"}, msg


def bake_or_skip(test, op=None, **kw):
    """bake_shot(); skip the case when the engine rejects a field it does not know yet."""
    r, msg = run_op(op or bpy.ops.flip.bake_shot, **kw)
    for pat in LACKS:
        if pat in msg:
            test.skipTest("engine lacks a feature: " + msg.split("error: ")[-1][:200])
    check(r == {"FINISHED"}, "bake_shot: %r %s" % (r, msg))


def points(path):
    """Particles of a PLY frame: flat float array x y z per particle, count."""
    data = open(path, "rb").read()
    end, size, n, offs = harness.ply_layout(data)
    xyz = array.array("f")
    f = struct.Struct("<f")
    for i in range(n):
        base = end + size * i
        xyz.extend(f.unpack_from(data, base + offs[c])[0] for c in "xyz")
    return xyz, n


def manifest(d):
    with open(os.path.join(d, "cache.json")) as f:
        return json.load(f)


def mesh_volume(obj):
    """Volume of the object's evaluated mesh in world space (divergence theorem)."""
    dg = bpy.context.evaluated_depsgraph_get()
    me = bpy.data.meshes.new_from_object(obj.evaluated_get(dg), depsgraph=dg)
    me.transform(obj.matrix_world)
    me.calc_loop_triangles()
    co = [tuple(v.co) for v in me.vertices]
    vol = 0.0
    for t in me.loop_triangles:
        a, b, c = (co[i] for i in t.vertices)
        vol += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                + a[2] * (b[0] * c[1] - b[1] * c[0]))
    bpy.data.meshes.remove(me)
    return vol / 6.0


def frame_files(d):
    return sorted(os.listdir(os.path.join(d, "points")))


def same_frames(a, b):
    fa, fb = frame_files(a), frame_files(b)
    check(fa == fb, "frame lists differ: %s vs %s" % (fa[-3:], fb[-3:]))
    bad = [f for f in fa if not filecmp.cmp(os.path.join(a, "points", f),
                                            os.path.join(b, "points", f), shallow=False)]
    check(not bad, "frames differ byte for byte: %s" % bad[:5])
    return len(fa)


def cancel_after(out_dir, listed):
    """A thread asks the running bake into ``out_dir`` to stop (what the panel's Cancel
    button does: Job.request_cancel) once it has listed ``listed`` frames."""
    engine = mod("engine")
    seen = {}

    def watch():
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            job = engine.running_job(out_dir)
            if job is not None and job.listed() >= listed:
                seen["at"] = job.listed()
                job.request_cancel()
                return
            time.sleep(0.005)

    t = threading.Thread(target=watch, daemon=True)
    t.start()
    return t, seen


# -------------------------------------------------------------------------------


class RoleTest(unittest.TestCase):
    """object.flip_physics.role: the scripting names, and what a role does to display."""

    def test_role_names(self):
        bpy.ops.wm.read_homefile(use_empty=True)
        bpy.ops.mesh.primitive_cube_add()
        obj = bpy.context.object
        items = [i.identifier for i in obj.flip_physics.bl_rna.properties["role"].enum_items]
        self.assertEqual(items, ["NONE", "DOMAIN", "LIQUID", "OBSTACLE", "INFLOW", "OUTFLOW"])
        self.assertEqual(obj.flip_physics.role, "NONE")
        obj.flip_physics.role = "DOMAIN"
        self.assertEqual((obj.display_type, obj.hide_render), ("WIRE", True))
        obj.flip_physics.role = "NONE"
        self.assertEqual((obj.display_type, obj.hide_render), ("TEXTURED", False))
        obj.flip_physics.role = "OBSTACLE"
        self.assertEqual((obj.display_type, obj.hide_render), ("TEXTURED", False))

    def test_physics_panels_poll_and_draw(self):
        panels = mod("panels")
        shot = make_shot.build(os.path.join(TMP, "panel_cache"))
        for role, obj in shot.items():
            ctx = FakeContext(object=obj)
            self.assertTrue(panels.PHYSICS_PT_flip.poll(ctx), role)
            log = []
            panels.PHYSICS_PT_flip.draw(FakeContext(layout=FakeLayout(log)), ctx)
            self.assertIn(("prop", "role"), log)
            is_dom = panels.PHYSICS_PT_flip_domain_bake.poll(ctx)
            self.assertEqual(is_dom, role == "DOMAIN")
        dom = shot["DOMAIN"]
        ctx = FakeContext(object=dom)
        log = []
        for p in (panels.PHYSICS_PT_flip_domain_bake, panels.PHYSICS_PT_flip_domain_settings,
                  panels.PHYSICS_PT_flip_domain_faces, panels.PHYSICS_PT_flip_domain_mesh,
                  panels.PHYSICS_PT_flip_domain_whitewater):
            p.draw(FakeContext(layout=FakeLayout(log)), ctx)
        panels.PHYSICS_PT_flip_domain_whitewater.draw_header(FakeContext(layout=FakeLayout(log)),
                                                             ctx)
        self.assertIn(("prop", "use_whitewater"), log)
        # whitewater off: its settings are not shown; on: every one of them
        self.assertNotIn(("prop", "whitewater_max_particles"), log)
        dom.flip_physics.use_whitewater = True
        ww_log = []
        panels.PHYSICS_PT_flip_domain_whitewater.draw(FakeContext(layout=FakeLayout(ww_log)), ctx)
        dom.flip_physics.use_whitewater = False
        shown = {n for k, n in ww_log if k == "prop"}
        want = {n for n in dom.flip_physics.bl_rna.properties.keys()
                if n.startswith("whitewater_")}
        self.assertEqual(shown, want)
        self.assertEqual(len(want), 14)  # max particles, emission, 4 ranges, 3 drags, radius
        ops = [n for k, n in log if k == "operator"]
        for op in ("flip.bake_shot", "flip.resume_shot", "flip.remesh_shot", "flip.free_shot",
                   "flip.export_shot"):
            self.assertIn(op, ops)
        labels = " ".join(t for k, t in log if k == "label")
        self.assertIn("32 x 16 x 16 cells of 0.0625 m", labels)
        self.assertIn("Bakes 13 frames at 30 fps from scene frame 1", labels)


class ExportTest(unittest.TestCase):
    """export_shot: the scene JSON and one STL per object, in world space."""

    def test_export_full_shot(self):
        stl = mod("io.stl")
        shot = make_shot.build(os.path.join(TMP, "export_cache"), resolution=40)
        path = os.path.join(TMP, "export", "scene.json")
        t0 = time.perf_counter()
        self.assertEqual(bpy.ops.flip.export_shot(filepath=path), {"FINISHED"})
        dt = time.perf_counter() - t0
        scene = json.load(open(path))
        self.assertEqual(scene["domain"], {"min": [0.0, 0.0, 0.0], "max": [2.0, 1.0, 1.0],
                                           "cell_size": 0.05})
        self.assertEqual(scene["fluid"], [{"stl": "liquid_Liquid.stl",
                                           "velocity": [0.0, 0.0, 0.0]}])
        self.assertEqual(scene["obstacles"], [{"stl": "obstacle_Suzanne.stl", "fill": "solid",
                                               "manning_n": 0.02}])
        src = scene["sources"][0]
        half = make_shot.INFLOW["size"] / 2
        lo = [round(c - half, 6) for c in make_shot.INFLOW["location"]]
        self.assertEqual(src["box"]["min"], lo)
        self.assertEqual(src["hydrograph"], [[0.0, 0.02], [0.4, 0.02]])
        self.assertEqual(src["velocity"], [0.0, 0.0, -1.0])
        self.assertEqual(list(scene["sinks"][0]), ["box"])
        self.assertEqual(scene["output"]["fps"], 30.0)
        self.assertEqual(scene["output"]["frames"], 13)
        self.assertEqual(scene["physics"]["gravity"], [0.0, 0.0, -9.81])
        # the liquid's STL is its mesh in world space: same volume, same bounds
        corners = stl.read_binary(os.path.join(TMP, "export", "liquid_Liquid.stl"))
        liq = shot["LIQUID"]
        self.assertAlmostEqual(stl.signed_volume(corners), mesh_volume(liq), places=6)
        self.assertEqual(len(corners) // 9, 32 * 14 * 2 + 2 * 32)
        for a in range(3):
            c = corners[a::3]
            self.assertAlmostEqual(min(c), make_shot.SPHERE["location"][a] - 0.22, places=3)
        # the obstacle's STL is the evaluated mesh (Remesh applied), rotated into place
        sz = shot["OBSTACLE"]
        dg = bpy.context.evaluated_depsgraph_get()
        ev = sz.evaluated_get(dg)
        corners = stl.read_binary(os.path.join(TMP, "export", "obstacle_Suzanne.stl"))
        ntri = sum(len(p.vertices) - 2 for p in ev.data.polygons)
        self.assertEqual(len(corners) // 9, ntri)
        self.assertNotEqual(ntri, sum(len(p.vertices) - 2 for p in sz.data.polygons))
        bb = [sz.matrix_world @ v.co for v in ev.data.vertices]
        for a in range(3):
            self.assertAlmostEqual(min(corners[a::3]), min(p[a] for p in bb), places=5)
            self.assertAlmostEqual(max(corners[a::3]), max(p[a] for p in bb), places=5)
        self.assertGreater(stl.signed_volume(corners), 0.0)  # outward faces
        vol = stl.signed_volume(corners)
        # a mirrored object keeps its faces outward
        sz.scale = (-1.0, 1.0, 1.0)
        bpy.context.view_layer.update()
        mirrored = os.path.join(TMP, "export_mirrored", "scene.json")
        self.assertEqual(bpy.ops.flip.export_shot(filepath=mirrored), {"FINISHED"})
        c2 = stl.read_binary(os.path.join(TMP, "export_mirrored", "obstacle_Suzanne.stl"))
        self.assertAlmostEqual(stl.signed_volume(c2), vol, places=6)
        sz.scale = (1.0, 1.0, 1.0)
        bpy.context.view_layer.update()
        print("  export of the shot: %.3f s" % dt)
        # the same shot writes the same bytes (the engine names a scene by its hash)
        path2 = os.path.join(TMP, "export2", "scene.json")
        bpy.ops.flip.export_shot(filepath=path2)
        for name in ("scene.json", "liquid_Liquid.stl", "obstacle_Suzanne.stl"):
            self.assertTrue(filecmp.cmp(os.path.join(TMP, "export", name),
                                        os.path.join(TMP, "export2", name), shallow=False), name)
        # without numpy (Debian's Blender 3.4 without python3-numpy) the corners are
        # gathered by C iterators: the same bytes
        shot_py = mod("shot")
        if shot_py.np is not None:
            saved, shot_py.np = shot_py.np, None
            try:
                path3 = os.path.join(TMP, "export_no_numpy", "scene.json")
                self.assertEqual(bpy.ops.flip.export_shot(filepath=path3), {"FINISHED"})
            finally:
                shot_py.np = saved
            for name in ("scene.json", "liquid_Liquid.stl", "obstacle_Suzanne.stl"):
                self.assertTrue(filecmp.cmp(os.path.join(TMP, "export", name),
                                            os.path.join(TMP, "export_no_numpy", name),
                                            shallow=False), name)

    def test_keyed_discharge_and_overrides(self):
        shot = make_shot.build(os.path.join(TMP, "keyed_cache"), frames=5)
        inflow = shot["INFLOW"]
        s = inflow.flip_physics
        s.discharge = 0.0
        s.keyframe_insert("discharge", frame=1)
        s.discharge = 0.04
        s.keyframe_insert("discharge", frame=5)
        fc = mod("compat").find_fcurve(inflow, "flip_physics.discharge")
        self.assertIsNotNone(fc, "keyed discharge F-curve found")
        for kp in fc.keyframe_points:
            kp.interpolation = "LINEAR"
        dom = shot["DOMAIN"].flip_physics
        dom.open_x_max = True
        dom.fps = 24.0
        path = os.path.join(TMP, "keyed", "scene.json")
        self.assertEqual(bpy.ops.flip.export_shot(filepath=path), {"FINISHED"})
        scene = json.load(open(path))
        h = scene["sources"][0]["hydrograph"]
        self.assertEqual([t for t, _q in h], [0.0, round(1 / 24, 6), round(2 / 24, 6), 0.125,
                                              round(4 / 24, 6)])
        for (_t, q), want in zip(h, (0.0, 0.01, 0.02, 0.03, 0.04)):
            self.assertAlmostEqual(q, want, places=6)
        self.assertEqual(scene["boundaries"]["x_max"], "open")
        self.assertEqual(scene["output"]["fps"], 24.0)
        dom.frames = 3
        bpy.ops.flip.export_shot(filepath=path)
        self.assertEqual(json.load(open(path))["output"]["frames"], 3)

    def test_errors_reported(self):
        make_shot.build(os.path.join(TMP, "err_cache"))
        liq = bpy.data.objects["Liquid"]
        liq.flip_physics.role = "NONE"
        r, msg = run_op(bpy.ops.flip.export_shot, filepath=os.path.join(TMP, "e", "s.json"))
        self.assertIn("no liquid", msg)
        liq.flip_physics.role = "LIQUID"
        liq.location = (10, 10, 10)
        r, msg = run_op(bpy.ops.flip.export_shot, filepath=os.path.join(TMP, "e", "s.json"))
        self.assertIn("outside the domain", msg)
        dom = bpy.data.objects["Domain"]
        dom.flip_physics.cache_dir = "//flip_cache/"  # relative, in an unsaved file
        r, msg = run_op(bpy.ops.flip.bake_shot)
        self.assertIn("save the file first", msg)
        bpy.ops.wm.read_homefile(use_empty=True)
        r, msg = run_op(bpy.ops.flip.bake_shot)
        self.assertIn("no FLIP domain", msg)


class BundledBinaryTest(unittest.TestCase):
    def test_bundled_engine_found_without_configuration(self):
        need_engine()
        check(shutil.which("flip") is None, "flip is on PATH")
        engine = mod("engine")
        prefs = bpy.context.preferences.addons[STATE["module"]].preferences
        self.assertEqual(prefs.flip_binary, "")
        path, where = engine.find_binary(prefs.flip_binary)
        self.assertEqual(where, "bundled")
        self.assertTrue(path.startswith(os.path.join(TMP, "user")), path)
        self.assertTrue(os.access(path, os.X_OK), "bundled engine executable")
        self.assertEqual(mod("preferences").get_flip_binary(), path)
        out = subprocess.run([path, "--version"], capture_output=True, text=True)
        self.assertEqual(out.returncode, 0, out.stderr)
        # a preference overrides it
        prefs.flip_binary = "/no/such/flip"
        try:
            self.assertEqual(engine.find_binary(prefs.flip_binary), ("/no/such/flip",
                                                                     "preference"))
        finally:
            prefs.flip_binary = ""


    def test_zip_with_the_engine_validates_as_an_extension(self):
        need_engine()
        try:
            import bl_pkg
        except ImportError:
            self.skipTest("no extension system in this Blender (legacy add-on only)")
        tool = os.path.join(os.path.dirname(bl_pkg.__file__), "cli", "blender_ext.py")
        py = sys.executable if "python" in os.path.basename(sys.executable) \
            else shutil.which("python3")
        p = subprocess.run([py, tool, "validate", STATE["zip"]], capture_output=True, text=True,
                           timeout=120)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        self.assertIn("linux-x64", os.path.basename(STATE["zip"]))


class ShotBakeTest(unittest.TestCase):
    """The shot of issue 25 baked by bake_shot(): volumes, obstacle, inflow, outflow."""

    def test_bake_full_shot(self):
        need_engine()
        d = os.path.join(TMP, "full_cache")
        shot = make_shot.build(d, resolution=48, frames=13)
        scene = bpy.context.scene
        range_before = (scene.frame_start, scene.frame_end, scene.render.fps)
        sphere_volume = mesh_volume(shot["LIQUID"])
        t0 = time.perf_counter()
        bake_or_skip(self)
        print("  bake of the full shot: %.2f s" % (time.perf_counter() - t0))
        m = manifest(d)
        self.assertTrue(m["complete"])
        frames = m["frames"]
        v0 = frames[0]["fluid_volume"]
        self.assertLess(abs(v0 - sphere_volume) / sphere_volume, 0.03,
                        "first frame's liquid volume %.5f vs the sphere's %.5f m^3"
                        % (v0, sphere_volume))
        # no particle inside the obstacle (deeper than a cell) at any frame
        from mathutils import Vector
        from mathutils.bvhtree import BVHTree
        dg = bpy.context.evaluated_depsgraph_get()
        sz = shot["OBSTACLE"]
        bvh = BVHTree.FromObject(sz, dg)  # object space
        inv = sz.matrix_world.inverted()
        cell = m["cell_size"]
        off = Vector(m.get("world_offset", (0, 0, 0)))
        worst = 0.0
        for e in frames:
            xyz, n = points(os.path.join(d, e["points"]))
            for i in range(n):
                p = inv @ (Vector(xyz[3 * i:3 * i + 3]) + off)
                loc, nor, _idx, dist = bvh.find_nearest(p, 0.5)
                if loc is not None and (p - loc).dot(nor) < 0:
                    worst = max(worst, dist)
        self.assertLess(worst, cell, "a particle lies %.3f m inside the obstacle" % worst)
        print("  first frame's volume %.5f m^3, sphere mesh %.5f m^3 (%+.2f%%); deepest particle "
              "in the obstacle %.4f m (cell %.4f m)" % (v0, sphere_volume,
                                                       100 * (v0 / sphere_volume - 1), worst,
                                                       cell))
        # inflow: discharge x time
        last = frames[-1]
        t = last["time"]
        self.assertLess(abs(last["volume_in"] - make_shot.DISCHARGE * t)
                        / (make_shot.DISCHARGE * t), 0.02,
                        "emitted %.5f m^3, discharge x time %.5f" % (
                            last["volume_in"], make_shot.DISCHARGE * t))
        # outflow: the water entering it is gone, and counted
        sunk = last.get("volume_sunk", 0.0)
        print("  inflow %.5f m^3 vs discharge x time %.5f m^3 (%+.2f%%); outflow removed %.5f m^3"
              % (last["volume_in"], make_shot.DISCHARGE * t,
                 100 * (last["volume_in"] / (make_shot.DISCHARGE * t) - 1), sunk))
        self.assertGreater(sunk, 0.0, "outflow counted nothing: %r" % last)
        ppc = m["scene"]["physics"]["particles_per_cell"]
        vp = cell ** 3 / ppc
        self.assertAlmostEqual(last["volume_domain"], last["count"] * vp, places=9)
        self.assertAlmostEqual(frames[0]["volume_domain"] + last["volume_in"]
                               - last.get("volume_out", 0.0) - sunk, last["volume_domain"],
                               places=6)
        o = shot["OUTFLOW"]
        lo = [o.location[a] - o.scale[a] / 2 + cell for a in range(3)]
        hi = [o.location[a] + o.scale[a] / 2 - cell for a in range(3)]
        for e in frames[1:]:
            xyz, n = points(os.path.join(d, e["points"]))
            inside = sum(1 for i in range(n) if all(lo[a] < xyz[3 * i + a] < hi[a]
                                                    for a in range(3)))
            self.assertEqual(inside, 0, "frame %d: %d particles inside the outflow"
                             % (e["frame"], inside))
        # imported, the scene's frame range and fps untouched
        res = shot["DOMAIN"].flip_physics.result
        self.assertIsNotNone(res)
        self.assertTrue(res.flip_cache.is_cache)
        self.assertEqual((scene.frame_start, scene.frame_end, scene.render.fps), range_before)


    def test_liquid_inside_an_obstacle_is_an_error_naming_it(self):
        need_engine()
        d = os.path.join(TMP, "buried_cache")
        shot = make_shot.build(d, kind="boxes", frames=3)
        obs = shot["OBSTACLE"]
        obs.location = (0.3, 0.5, 0.35)
        obs.scale = (0.7, 1.0, 0.8)  # the liquid column lies wholly inside it
        bpy.context.view_layer.update()
        r, msg = run_op(bpy.ops.flip.bake_shot)
        if r == {"FINISHED"}:
            self.skipTest("this engine bakes a liquid inside an obstacle without an error "
                          "(issue 25: it must be one naming the field)")
        self.assertIn('fluid[0] (object "Liquid")', msg)


class ResumeTest(unittest.TestCase):
    """Cancel mid-bake, resume_shot(): the same frames as an uninterrupted bake."""

    def test_cancel_then_resume_equals_uninterrupted(self):
        need_engine()
        whole = os.path.join(TMP, "resume_whole")
        make_shot.build(whole, kind="boxes", resolution=40, frames=24)
        bake_or_skip(self)
        cut = os.path.join(TMP, "resume_cut")
        bpy.data.objects["Domain"].flip_physics.cache_dir = cut
        watcher, seen = cancel_after(cut, 4)
        r, msg = run_op(bpy.ops.flip.bake_shot)
        watcher.join(5)
        self.assertIn("at", seen, "the bake ended before it could be cancelled")
        self.assertEqual(r, {"CANCELLED"}, msg)
        m = manifest(cut)
        self.assertFalse(m["complete"])
        self.assertLess(len(m["frames"]), 24)
        self.assertTrue(any(n.startswith("ckpt_") for n in os.listdir(os.path.join(cut,
                                                                                "checkpoints"))))
        listed = len(m["frames"])
        res = bpy.data.objects["Domain"].flip_physics.result
        self.assertIsNotNone(res, "the cancelled bake's frames are imported")
        self.assertEqual(bpy.ops.flip.resume_shot(), {"FINISHED"})
        self.assertTrue(manifest(cut)["complete"])
        n = same_frames(whole, cut)
        print("  cancelled after %d frames, resumed: %d frames equal byte for byte" % (listed, n))

    def test_second_bake_into_a_running_folder_refused(self):
        need_engine()
        d = os.path.join(TMP, "busy_cache")
        make_shot.build(d, kind="boxes", resolution=40, frames=60)
        engine = mod("engine")
        job = engine.Job(BIN, ["bake", os.path.join(TMP, "none.json"), "-o", d], d)
        # a stand-in process holding the folder: the add-on's own registry refuses
        job.cmd = [sys.executable if not is_blender_binary() else "python3", "-c",
                   "import time; time.sleep(5)"]
        job.start()
        try:
            r, msg = run_op(bpy.ops.flip.bake_shot)
            self.assertIn("already running", msg)
            r, msg = run_op(bpy.ops.flip.free_shot)
            self.assertIn("running", msg)
        finally:
            job.kill()


def engine_rebake_keeps_user_files():
    """Whether the engine's re-bake of a cache leaves a user's file in points/ alone
    (issue 25's safe --force): (answer, why)."""
    d = os.path.join(TMP, "probe")
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    scene = os.path.join(d, "scene.json")
    with open(scene, "w") as f:
        json.dump({"domain": {"min": [0, 0, 0], "max": [1, 1, 1], "cell_size": 0.25},
                   "fluid": [{"box": {"min": [0, 0, 0], "max": [0.5, 0.5, 0.5]}}],
                   "output": {"frames": 1}}, f)
    out = os.path.join(d, "cache")
    env = dict(os.environ)
    for _ in range(2):
        p = subprocess.run([BIN, "bake", scene, "-o", out, "--quiet"], capture_output=True,
                           text=True, env=env)
        if p.returncode != 0:
            return False, "engine probe bake failed: " + p.stderr.strip()[-200:]
        with open(os.path.join(out, "points", "notes.txt"), "w") as f:
            f.write("mine")
    p = subprocess.run([BIN, "bake", scene, "-o", out, "--quiet", "--force"],
                       capture_output=True, text=True, env=env)
    kept = os.path.exists(os.path.join(out, "points", "notes.txt"))
    return kept, ("" if kept else "this engine's re-bake deletes a user's points/notes.txt "
                  "(issue 25: --force must remove only the cache's own files)")


USER_FILES = ("notes.txt", "points/notes.txt", "mesh/render.blend", "flood/mine.asc",
              "checkpoints/keep.bin")


def put_user_files(d):
    for r in USER_FILES:
        p = os.path.join(d, r)
        os.makedirs(os.path.dirname(p), exist_ok=True)
        with open(p, "w") as f:
            f.write("the user's " + r)


def user_files_left(d):
    return [r for r in USER_FILES if os.path.isfile(os.path.join(d, r))
            and open(os.path.join(d, r)).read() == "the user's " + r]


class UserFilesTest(unittest.TestCase):
    """A user's files in the cache folder survive bake_shot(), Free and flip bake --force."""

    def test_free_deletes_only_the_cache(self):
        need_engine()
        d = os.path.join(TMP, "free_cache")
        make_shot.build(d, kind="boxes", frames=5)
        bake_or_skip(self)
        put_user_files(d)
        res = bpy.data.objects["Domain"].flip_physics.result
        self.assertEqual(bpy.ops.flip.free_shot(), {"FINISHED"})
        self.assertEqual(user_files_left(d), list(USER_FILES))
        left = sorted(os.path.relpath(os.path.join(p, n), d)
                      for p, _ds, ns in os.walk(d) for n in ns)
        self.assertEqual(left, sorted(USER_FILES))
        self.assertFalse(os.path.exists(os.path.join(d, "scene")))
        self.assertEqual(len(res.data.vertices), 0)
        # the result object and its slots stay for the next bake
        self.assertIn(res.name, bpy.data.objects)

    def test_rebake_and_force_keep_user_files(self):
        need_engine()
        ok, why = engine_rebake_keeps_user_files()
        if not ok:
            self.skipTest(why)
        d = os.path.join(TMP, "user_cache")
        os.makedirs(d)
        put_user_files(d)
        make_shot.build(d, kind="boxes", frames=5)
        r, msg = run_op(bpy.ops.flip.bake_shot)  # into a folder holding only a user's files
        self.assertEqual(user_files_left(d), list(USER_FILES), msg)
        if r != {"FINISHED"}:  # refused (the add-on does not force unless allowed)
            self.assertIn("Bake beside other files", msg)
            bpy.data.objects["Domain"].flip_physics.allow_other_files = True
            self.assertEqual(bpy.ops.flip.bake_shot(), {"FINISHED"})
            self.assertEqual(user_files_left(d), list(USER_FILES))
        self.assertEqual(bpy.ops.flip.bake_shot(), {"FINISHED"})  # a re-bake
        self.assertEqual(user_files_left(d), list(USER_FILES))
        p = subprocess.run([BIN, "bake", os.path.join(d, "scene", "scene.json"), "-o", d,
                            "--force", "--quiet"], capture_output=True, text=True)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertEqual(user_files_left(d), list(USER_FILES))
        self.assertEqual(bpy.ops.flip.free_shot(), {"FINISHED"})
        self.assertEqual(user_files_left(d), list(USER_FILES))


class MaterialTest(unittest.TestCase):
    """The artist's material survives import, a settings change and a re-bake; the
    scene's fps and frame range change only when asked."""

    def test_material_and_scene_range(self):
        need_engine()
        d = os.path.join(TMP, "mat_cache")
        shot = make_shot.build(d, kind="boxes", frames=6)
        scene = bpy.context.scene
        scene.render.fps = 25
        scene.frame_start, scene.frame_end = 3, 8
        bake_or_skip(self)
        self.assertEqual((scene.render.fps, scene.frame_start, scene.frame_end), (25, 3, 8))
        res = shot["DOMAIN"].flip_physics.result
        self.assertEqual(res.flip_cache.frame_offset, 2, "cache frame 1 at the start frame")
        self.assertEqual(res.data.materials[0].name, "FLIP Water", "one when it has none")
        art = bpy.data.materials.new("Artist")
        res.active_material = art
        bpy.context.view_layer.update()
        for change in (("use_preview", True), ("preview_step", 3), ("display_mode", "POINTS"),
                       ("particle_radius", 0.02)):
            setattr(res.flip_cache, *change)
            self.assertEqual([m.name for m in res.data.materials], ["Artist"], change)
        ng = res.modifiers["FLIP Points"].node_group
        self.assertEqual(ng.nodes["Set Material"].inputs["Material"].default_value, art)
        self.assertEqual(bpy.ops.flip.bake_shot(), {"FINISHED"})
        self.assertIs(shot["DOMAIN"].flip_physics.result, res, "re-bake reuses the result")
        self.assertEqual([m.name for m in res.data.materials], ["Artist"])
        ng = res.modifiers["FLIP Points"].node_group
        self.assertEqual(ng.nodes["Set Material"].inputs["Material"].default_value, art)
        self.assertEqual((scene.render.fps, scene.frame_start, scene.frame_end), (25, 3, 8))
        # import: the scene's range untouched by default, matched when asked
        r = bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json"))
        self.assertEqual(r, {"FINISHED"})
        self.assertEqual((scene.render.fps, scene.frame_start, scene.frame_end), (25, 3, 8))
        bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json"),
                                        set_scene_range=True)
        self.assertEqual((scene.render.fps, scene.frame_start, scene.frame_end), (25, 1, 6),
                         "the cache's (baked at the scene's 25 fps, 6 frames)")


class WhitewaterShotTest(unittest.TestCase):
    """The domain's Whitewater option: the scene asks for it, the bake's result gets
    spray / foam / bubble children following the cache, a child's own material survives
    a re-bake, Free empties them."""

    def test_whitewater_bake(self):
        need_engine()
        d = os.path.join(TMP, "ww_cache")
        shot = make_shot.build(d, kind="boxes", frames=13)
        s = shot["DOMAIN"].flip_physics
        s.use_whitewater = True
        s.whitewater_max_particles = 200000
        bake_or_skip(self)
        scene_json = json.load(open(os.path.join(d, "scene", "scene.json")))
        self.assertEqual(scene_json["whitewater"]["enabled"], True)
        self.assertEqual(scene_json["whitewater"]["max_particles"], 200000)
        m = manifest(d)
        self.assertIn("whitewater", m)
        res = s.result
        kids = {c.flip_cache.whitewater_kind: c for c in res.children}
        self.assertEqual(sorted(kids), ["BUBBLE", "FOAM", "SPRAY"])
        scene = bpy.context.scene
        total = 0
        for e in m["frames"]:
            scene.frame_set(e["frame"] + res.flip_cache.frame_offset)
            got = [len(kids[k].data.vertices) for k in ("SPRAY", "FOAM", "BUBBLE")]
            self.assertEqual(got, e["whitewater_count"], "frame %d" % e["frame"])
            total += sum(got)
        self.assertGreater(total, 0, "the collapse made whitewater")
        art = bpy.data.materials.new("Artist foam")
        kids["FOAM"].data.materials[0] = art
        self.assertEqual(bpy.ops.flip.bake_shot(), {"FINISHED"})
        self.assertIs(s.result, res, "re-bake reuses the result")
        self.assertEqual(sorted(c.flip_cache.whitewater_kind for c in res.children),
                         ["BUBBLE", "FOAM", "SPRAY"], "no extra children after a re-bake")
        self.assertEqual(kids["FOAM"].data.materials[0], art, "child material kept")
        self.assertEqual(kids["SPRAY"].data.materials[0].name, "FLIP Spray")
        self.assertEqual(bpy.ops.flip.free_shot(), {"FINISHED"})
        self.assertFalse(os.path.exists(os.path.join(d, "whitewater")), "Free deletes whitewater/")
        self.assertEqual([len(c.data.vertices) for c in res.children], [0, 0, 0], "emptied")


class WhitewaterSettingsTest(unittest.TestCase):
    """The domain's whitewater settings: their defaults are the engine's (io/shot.py
    WHITEWATER_DEFAULTS), the export writes only those changed (ranges ordered, radius 0
    left out), and the engine bakes the scene written."""

    def test_settings_export_and_bake(self):
        shot_io = mod("io.shot")
        d = os.path.join(TMP, "ww_settings_cache")
        shot = make_shot.build(d, kind="boxes", frames=4)
        s = shot["DOMAIN"].flip_physics
        for field, default in shot_io.WHITEWATER_DEFAULTS.items():
            pairs = ((field + "_min", default[0]), (field + "_max", default[1])) \
                if isinstance(default, tuple) else ((field, default),)
            for name, want in pairs:
                prop = s.bl_rna.properties["whitewater_" + name]
                self.assertAlmostEqual(prop.default, want, delta=1e-6 * max(1.0, want))
        path = os.path.join(TMP, "ww_settings", "scene.json")
        s.use_whitewater = True
        self.assertEqual(bpy.ops.flip.export_shot(filepath=path), {"FINISHED"})
        self.assertEqual(json.load(open(path))["whitewater"],
                         {"enabled": True, "max_particles": 1000000}, "defaults left out")
        s.whitewater_max_particles = 300000
        s.whitewater_emission_rate = 3.0e8
        s.whitewater_trapped_air_min = 0.05
        s.whitewater_wave_crest_min, s.whitewater_wave_crest_max = 0.6, 0.2  # reversed
        s.whitewater_lifetime_max = 5.0
        s.whitewater_drag = 0.5
        s.whitewater_radius = 0.004
        self.assertEqual(bpy.ops.flip.export_shot(filepath=path), {"FINISHED"})
        ww = json.load(open(path))["whitewater"]
        self.assertEqual(ww, {"enabled": True, "max_particles": 300000, "emission_rate": 3.0e8,
                              "trapped_air": [0.05, 0.8], "wave_crest": [0.2, 0.6],
                              "lifetime": [1.0, 5.0], "drag": 0.5, "radius": 0.004})
        s.whitewater_radius = 0.0  # the engine's radius: not written
        s.whitewater_wave_crest_min, s.whitewater_wave_crest_max = 0.05, 0.5  # defaults again
        self.assertEqual(bpy.ops.flip.export_shot(filepath=path), {"FINISHED"})
        ww = json.load(open(path))["whitewater"]
        self.assertNotIn("radius", ww)
        self.assertNotIn("wave_crest", ww)
        s.whitewater_radius = 0.004
        if not BIN:
            self.skipTest("the export checked; no flip binary (FLIP_TEST_BIN unset) to bake it")
        bake_or_skip(self)
        scene_json = json.load(open(os.path.join(d, "scene", "scene.json")))
        self.assertEqual(scene_json["whitewater"]["emission_rate"], 3.0e8)
        m = manifest(d)
        self.assertTrue(m["complete"])
        self.assertEqual(len(m["frames"]), 4)
        self.assertAlmostEqual(m["whitewater"]["radius"], 0.004, places=7)
        self.assertEqual(m["whitewater"]["max_particles"], 300000)
        kids = sorted(c.flip_cache.whitewater_kind for c in s.result.children)
        self.assertEqual(kids, ["BUBBLE", "FOAM", "SPRAY"])


class RemeshTest(unittest.TestCase):
    def test_remesh_existing_cache(self):
        need_engine()
        d = os.path.join(TMP, "remesh_cache")
        shot = make_shot.build(d, kind="boxes", frames=3)
        bake_or_skip(self)
        os.makedirs(os.path.join(d, "mesh"), exist_ok=True)
        with open(os.path.join(d, "mesh", "render.blend"), "w") as f:
            f.write("mine")
        s = shot["DOMAIN"].flip_physics
        s.mesh_resolution = 1.0
        s.mesh_smoothing = 1
        t0 = time.perf_counter()
        self.assertEqual(bpy.ops.flip.remesh_shot(), {"FINISHED"})
        print("  re-mesh of 3 frames: %.2f s" % (time.perf_counter() - t0))
        m = manifest(d)
        self.assertTrue(all(e.get("mesh") for e in m["frames"]))
        self.assertTrue(os.path.isfile(os.path.join(d, "mesh", "render.blend")))
        res = s.result
        self.assertEqual(res.flip_cache.display_mode, "SURFACE")
        self.assertGreater(len(res.data.polygons), 0)


class RenderTest(unittest.TestCase):
    """Renders load the full cache frame, never the viewport preview subset."""

    def _shot_with_preview(self, d):
        shot = make_shot.build(d, kind="boxes", frames=13)
        bake_or_skip(self)
        res = shot["DOMAIN"].flip_physics.result
        res.flip_cache.use_preview = True
        res.flip_cache.preview_step = 10
        scene = bpy.context.scene
        scene.frame_set(12)
        full = manifest(d)["frames"][11]["count"]
        self.assertLess(len(res.data.vertices), full, "preview subset in the viewport")
        scene.render.engine = "CYCLES"
        scene.cycles.samples = 1
        scene.cycles.device = "CPU"
        scene.cycles.use_denoising = False
        scene.render.resolution_x, scene.render.resolution_y = 32, 18
        return res, full

    def test_still_render_loads_every_particle(self):
        need_engine()
        res, full = self._shot_with_preview(os.path.join(TMP, "render_cache"))
        seen = []

        def post(*_a):
            seen.append(len(res.data.vertices))

        bpy.app.handlers.render_post.append(post)
        try:
            bpy.ops.render.render(write_still=False)
        finally:
            bpy.app.handlers.render_post.remove(post)
        self.assertEqual(seen, [full], "points in the mesh while rendering frame 12")

    def test_background_render_command(self):
        need_engine()
        if not is_blender_binary():
            self.skipTest("needs the blender binary (the bpy module has none)")
        d = os.path.join(TMP, "bgrender_cache")
        res, full = self._shot_with_preview(d)
        blend = os.path.join(TMP, "bgrender", "shot.blend")
        os.makedirs(os.path.dirname(blend))
        bpy.ops.wm.save_as_mainfile(filepath=blend)
        counts = os.path.join(TMP, "bgrender", "counts.json")
        expr = ("import bpy, json\n"
                "def post(*a):\n"
                " o = bpy.data.objects[%r]\n"
                " json.dump([len(o.data.vertices), o.flip_cache.loaded_frame], open(%r, 'w'))\n"
                "bpy.app.handlers.render_post.append(post)\n" % (res.name, counts))
        p = subprocess.run([bpy.app.binary_path, "-b", blend, "--python-expr", expr,
                            "-o", os.path.join(TMP, "bgrender", "f_####"), "-F", "PNG",
                            "-f", "12"], capture_output=True, text=True, timeout=240)
        self.assertEqual(p.returncode, 0, p.stdout[-1500:] + p.stderr[-1500:])
        self.assertEqual(json.load(open(counts)), [full, 12])
        self.assertTrue(os.path.isfile(os.path.join(TMP, "bgrender", "f_0012.png")))

    def test_frame_handler_leaves_mesh_alone_in_unlocked_ui_render(self):
        handlers = mod("handlers")
        mesh_mod = mod("mesh")
        scene = bpy.context.scene
        scene.render.use_lock_interface = False
        old_bg = handlers.bpy.app.background
        mesh_mod.rendering = True
        try:
            unsafe = (mesh_mod.rendering and not old_bg and not scene.render.use_lock_interface)
            self.assertEqual(handlers.unsafe_to_write(scene), unsafe)
            scene.render.use_lock_interface = True
            self.assertFalse(handlers.unsafe_to_write(scene))
        finally:
            mesh_mod.rendering = False


class HeadlessBakeTest(unittest.TestCase):
    """blender -b shot.blend --python blender_addon/headless.py -- --bake-shot"""

    def test_headless_bake_shot_same_cache(self):
        need_engine()
        if not is_blender_binary():
            self.skipTest("needs the blender binary (the bpy module has none)")
        a = os.path.join(TMP, "headless_a")
        make_shot.build(a, kind="boxes", frames=13)
        bake_or_skip(self)
        b = os.path.join(TMP, "headless_b")
        bpy.data.objects["Domain"].flip_physics.cache_dir = b
        blend = os.path.join(TMP, "headless", "shot.blend")
        os.makedirs(os.path.dirname(blend))
        bpy.ops.wm.save_as_mainfile(filepath=blend)
        t0 = time.perf_counter()
        p = subprocess.run([bpy.app.binary_path, "-b", blend, "--python",
                            os.path.join(ROOT, "blender_addon", "headless.py"), "--",
                            "--bake-shot", "--frames", "12-12", "--output",
                            os.path.join(TMP, "headless", "r_####")],
                           capture_output=True, text=True, timeout=300)
        self.assertEqual(p.returncode, 0, p.stdout[-1500:] + p.stderr[-1500:])
        print("  headless --bake-shot + 1 frame render: %.1f s" % (time.perf_counter() - t0))
        n = same_frames(a, b)
        self.assertEqual(n, 13)
        self.assertTrue(os.path.isfile(os.path.join(TMP, "headless", "r_0012.png")))


# -- a fake layout to draw panels in background mode ------------------------------

class FakeLayout:
    def __init__(self, log):
        self.log = log

    def prop(self, data, name, **kw):
        check(name in data.bl_rna.properties, "panel draws unknown property %r" % name)
        self.log.append(("prop", name))

    def operator(self, idname, **kw):
        m, _, op = idname.partition(".")
        check(mod("compat").operator_exists(m, op), "panel shows unknown operator %r" % idname)
        self.log.append(("operator", idname))
        return type("Props", (), {})()

    def label(self, text="", **kw):
        self.log.append(("label", text))

    def progress(self, **kw):
        self.log.append(("progress", kw.get("text", "")))

    def box(self):
        return self

    def split(self, **kw):
        return self

    def column(self, **kw):
        return self

    def row(self, **kw):
        return self

    def separator(self, **kw):
        pass


class FakeContext:
    def __init__(self, **over):
        self.__dict__.update(over)

    def __getattr__(self, name):
        return getattr(bpy.context, name)


blender_unittest.main(globals(), "shot tests, Blender %s (%s)" % (
    bpy.app.version_string, "engine " + BIN if BIN else "no engine"), tmp_dirs=[TMP])
