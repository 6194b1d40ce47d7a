"""Animated obstacles (issue 26): exported as a mesh in its own frame plus a motion
file, baked by the real engine, played back, as unittest cases.

    blender -b --factory-startup --python-exit-code 1 --python tests/blender/test_motion.py
    .venv-bpy-4.5/bin/python tests/blender/test_motion.py

As tests/blender/test_shot.py: installs the add-on zip (the engine inside when
FLIP_TEST_BIN names a flip binary) into throw-away user folders, with no preference
and no flip on PATH.  The shot is make_shot.build_moving: a 1.2 x 0.45 x 0.6 m tank,
0.2 m of water, and a cube (scale 0.16 x 0.10 x 0.12) that is the child of a keyed
empty and has Bezier keys of its own: it dips into the water, travels along the tank
and turns.  Cases that need the engine skip without one; a binary without moving
obstacles (the engine of issue 26) is reported as a skip with its answer.
"""

import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
TMP = tempfile.mkdtemp(prefix="flip-motion-test-")
for _k, _sub in (("BLENDER_USER_CONFIG", "config"), ("BLENDER_USER_SCRIPTS", "scripts"),
                 ("BLENDER_USER_EXTENSIONS", "extensions"), ("BLENDER_USER_DATAFILES", "data")):
    os.environ[_k] = os.path.join(TMP, "user", _sub)

import filecmp  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import struct  # noqa: E402
import time  # noqa: E402
import unittest  # noqa: E402

import bpy  # noqa: E402
from mathutils import Vector  # noqa: E402

sys.path.insert(0, HERE)
import blender_unittest  # noqa: E402
import harness  # noqa: E402
from harness import check  # noqa: E402
import make_shot  # noqa: E402

V = tuple(bpy.app.version)
BIN = os.path.abspath(os.environ["FLIP_TEST_BIN"]) if os.environ.get("FLIP_TEST_BIN") else ""
STATE = {}
FIGURES = []
# Blender's matrices are float32: the file's and the cache's poses are compared to them
# within these (the brief's 1e-4 m and 1e-4 rad for the cache)
POSE_M, POSE_RAD = 1e-4, 1e-4
FILE_TOL = 2e-6


def mod(name):
    return sys.modules[STATE["module"] + "." + name]


def install_addon():
    STATE["module"], _zip = harness.install_addon(TMP, BIN)


def setUpModule():
    path = os.environ.get("PATH", "").split(os.pathsep)
    os.environ["PATH"] = os.pathsep.join(
        p for p in path if not os.path.isfile(os.path.join(p, "flip")))
    os.environ.setdefault("XDG_RUNTIME_DIR", tempfile.mkdtemp(prefix="xdg-"))
    install_addon()


def need_engine():
    if not BIN:
        raise unittest.SkipTest("no flip binary (FLIP_TEST_BIN unset): the engine cases skip")


def run_op(op, **kw):
    try:
        return op(**kw), ""
    except RuntimeError as exc:
        msg = str(exc)
        check("Traceback" not in msg, "a traceback reached the user: " + msg)
        return {"CANCELLED"}, msg


def export(name, **kw):
    path = os.path.join(TMP, name, "scene.json")
    r, msg = run_op(bpy.ops.flip.export_shot, filepath=path, **kw)
    return r, msg, path


def rigid(m):
    """(R 3 x 3, t) of a Blender world matrix with its scale removed (decompose)."""
    loc, rot, _scale = m.decompose()
    return rot.to_matrix(), loc


def pose_error(r, t, m):
    """(translation error m, rotation angle error rad) of pose (R rows, t) against
    Blender's world matrix ``m`` with its scale removed."""
    rb, tb = rigid(m)
    dt = math.sqrt(sum((t[a] - tb[a]) ** 2 for a in range(3)))
    # R^T Rb in doubles; its angle from sin and cos (acos alone is blind near 0)
    rel = [[sum(r[k][i] * rb[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    sin = 0.5 * math.sqrt((rel[2][1] - rel[1][2]) ** 2 + (rel[0][2] - rel[2][0]) ** 2
                          + (rel[1][0] - rel[0][1]) ** 2)
    cos = 0.5 * (rel[0][0] + rel[1][1] + rel[2][2] - 1.0)
    return dt, math.atan2(sin, cos)


def go(frame):
    """The scene at a (fractional) frame; the cube's world matrix there."""
    scene = bpy.context.scene
    fi = math.floor(frame)
    scene.frame_set(int(fi), subframe=frame - fi)
    return bpy.data.objects["Cube"].matrix_world.copy()


def keys_of(obj):
    """Every keyframe of the object's location and rotation F-curves (to see the add-on
    left the artist's animation alone)."""
    find = mod("compat").find_fcurve
    out = []
    for path in ("location", "rotation_euler", "scale"):
        for i in range(3):
            fc = find(obj, path, i)
            if fc is not None:
                out.append((path, i, [tuple(k.co) + tuple(k.handle_left) + tuple(k.handle_right)
                                      + (k.interpolation,) for k in fc.keyframe_points]))
    return out


def columns(path):
    """(xs, ys, zs, count) of a PLY frame's positions (properties found by name)."""
    data = open(path, "rb").read()
    end, size, n, offs = harness.ply_layout(data)
    f = struct.Struct("<f")
    xs, ys, zs = [], [], []
    for i in range(n):
        base = end + size * i
        xs.append(f.unpack_from(data, base + offs["x"])[0])
        ys.append(f.unpack_from(data, base + offs["y"])[0])
        zs.append(f.unpack_from(data, base + offs["z"])[0])
    return xs, ys, zs, n


def inside_margins(rb, tb, half, x):
    """How far world point ``x`` lies inside each pair of faces of the box of half sizes
    ``half`` at pose (rb, tb) (negative: outside)."""
    q = rb.transposed() @ (x - tb)
    return [half[a] - abs(q[a]) for a in range(3)]


def box_distance(rb, tb, half, x):
    """Signed distance from ``x`` to that box (negative inside)."""
    d = [-m for m in inside_margins(rb, tb, half, x)]
    out = math.sqrt(sum(max(v, 0.0) ** 2 for v in d))
    return out + min(max(d), 0.0)


def field_at(rb, tb, half, y, cell, off):
    """The box's distance as the engine's solid field holds it: exact at the grid's cell
    centres, trilinear between them (``y`` grid-local: world = y + ``off``)."""
    g = [y[a] / cell - 0.5 for a in range(3)]
    i0 = [math.floor(v) for v in g]
    f = [g[a] - i0[a] for a in range(3)]
    total = 0.0
    for dx in (0, 1):
        for dy in (0, 1):
            for dz in (0, 1):
                c = Vector([(i0[a] + (dx, dy, dz)[a] + 0.5) * cell for a in range(3)])
                w = 1.0
                for a, bit in enumerate((dx, dy, dz)):
                    w *= f[a] if bit else 1.0 - f[a]
                total += w * box_distance(rb, tb, half, c + off)
    return total


def manifest(d):
    with open(os.path.join(d, "cache.json")) as f:
        return json.load(f)


# -------------------------------------------------------------------------------


class ExportTest(unittest.TestCase):
    """What an animated obstacle exports: its mesh in its own frame and a motion file."""

    def test_static_obstacle_exports_as_before(self):
        make_shot.build_moving(os.path.join(TMP, "static_cache"), static=True)
        cube = bpy.data.objects["Cube"]
        r, msg, path = export("static")
        self.assertEqual(r, {"FINISHED"}, msg)
        scene = json.load(open(path))
        (ob,) = scene["obstacles"]
        self.assertNotIn("motion_file", ob)
        # an axis-aligned cube at rest: a box in world space, as before issue 26
        loc = make_shot.CUBE_KEYS[0][1]
        base = make_shot.RIG_KEYS[0][1]
        want_lo = [round(base[a] + loc[a] - make_shot.CUBE_SCALE[a] / 2, 6) for a in range(3)]
        self.assertEqual(ob["box"]["min"], want_lo)
        self.assertEqual(sorted(os.listdir(os.path.dirname(path))), ["scene.json"])
        # keys that do not move it (the same pose twice) leave it static: matrix_world
        # over the frames decides, not animation_data
        for f in (1, 20):
            cube.keyframe_insert("location", frame=f)
        r, msg, path2 = export("static_keyed")
        self.assertEqual(r, {"FINISHED"}, msg)
        self.assertTrue(filecmp.cmp(path, path2, shallow=False), "same scene file")

    def test_the_shot_is_read_at_its_first_frame(self):
        # The artist stands at frame 13 and the water is keyed to move: what the
        # engine gets is the water at frame 1, and the scene is left at frame 13.
        shot = make_shot.build_moving(os.path.join(TMP, "first_cache"), static=True)
        water, scene = shot["LIQUID"], bpy.context.scene
        water.keyframe_insert("location", frame=1)
        water.location.x += 0.1
        water.keyframe_insert("location", frame=20)
        scene.frame_set(1)
        r, msg, at_first = export("first_frame_1")
        self.assertEqual(r, {"FINISHED"}, msg)
        scene.frame_set(13)
        moved_x = water.matrix_world.translation.x
        r, msg, at_13 = export("first_frame_13")
        self.assertEqual(r, {"FINISHED"}, msg)
        self.assertEqual(json.load(open(at_first))["fluid"], json.load(open(at_13))["fluid"])
        self.assertEqual(scene.frame_current, 13)
        self.assertAlmostEqual(water.matrix_world.translation.x, moved_x, places=6)

    def test_drivers_and_constraints_count_as_motion(self):
        make_shot.build_moving(os.path.join(TMP, "driven_cache"), static=True)
        cube = bpy.data.objects["Cube"]
        # a driver alone (no action): x follows the frame (a simple expression, which
        # Blender evaluates without Python)
        fc = cube.driver_add("location", 0)
        fc.driver.type = "SCRIPTED"
        fc.driver.expression = "frame / 100"
        self.assertIsNone(cube.animation_data.action)
        r, msg, path = export("driven")
        self.assertEqual(r, {"FINISHED"}, msg)
        ob = json.load(open(path))["obstacles"][0]
        self.assertEqual(ob.get("motion_file"), "obstacle_Cube_motion.json", ob)
        cube.driver_remove("location", 0)
        # a constraint alone: Copy Location of a keyed empty
        target = bpy.data.objects.new("Target", None)
        bpy.context.scene.collection.objects.link(target)
        target.location = (0.5, 0.2, 0.3)
        target.keyframe_insert("location", frame=1)
        target.location = (0.7, 0.2, 0.3)
        target.keyframe_insert("location", frame=25)
        con = cube.constraints.new("COPY_LOCATION")
        con.target = target
        r, msg, path = export("constrained")
        self.assertEqual(r, {"FINISHED"}, msg)
        ob = json.load(open(path))["obstacles"][0]
        self.assertIn("motion_file", ob)
        data = json.load(open(os.path.join(os.path.dirname(path), ob["motion_file"])))
        xs = [s["matrix"][0][3] for s in data["samples"]]
        self.assertAlmostEqual(xs[0], 0.5, places=5)
        self.assertAlmostEqual(xs[-1], 0.7, places=5)

    def test_scale_change_refused(self):
        make_shot.build_moving(os.path.join(TMP, "scaled_cache"))
        cube = bpy.data.objects["Cube"]
        cube.keyframe_insert("scale", frame=1)
        cube.scale = (0.2, 0.1, 0.12)
        cube.keyframe_insert("scale", frame=25)
        r, msg, _path = export("scaled")
        self.assertEqual(r, {"CANCELLED"})
        self.assertIn("Cube changes scale over the shot (at frame 25 its scale is 25% off "
                      "frame 1's)", msg)
        self.assertEqual(bpy.context.scene.frame_current, 1, "frame put back after a refusal")

    def test_motion_file_follows_blender(self):
        shot = make_shot.build_moving(os.path.join(TMP, "moving_cache"))
        scene = bpy.context.scene
        cube = shot["OBSTACLE"]
        before = keys_of(cube) + keys_of(shot["RIG"])
        scene.frame_set(7)
        t0 = time.perf_counter()
        r, msg, path = export("moving")
        dt = time.perf_counter() - t0
        self.assertEqual(r, {"FINISHED"}, msg)
        self.assertEqual((scene.frame_current, scene.frame_subframe), (7, 0.0),
                         "the scene's frame put back")
        self.assertEqual(keys_of(cube) + keys_of(shot["RIG"]), before, "keys untouched")
        folder = os.path.dirname(path)
        sc = json.load(open(path))
        (ob,) = sc["obstacles"]
        # the cube in its own frame, its scale baked in: an exact box about its origin
        half = [round(s / 2, 6) for s in make_shot.CUBE_SCALE]
        self.assertEqual(ob, {"box": {"min": [-h for h in half], "max": half},
                              "manning_n": 0.0, "motion_file": "obstacle_Cube_motion.json"})
        data = json.load(open(os.path.join(folder, ob["motion_file"])))
        samples = data["samples"]
        times = [s["time"] for s in samples]
        fps = float(make_shot.MOVING_FPS)
        frames = sc["output"]["frames"]
        self.assertEqual(times, sorted(set(times)), "strictly increasing")
        self.assertEqual(times[0], 0.0)
        self.assertAlmostEqual(times[-1], (frames - 1) / fps, places=9)
        for k in range(frames):  # every frame is a sample
            self.assertTrue(any(abs(t - k / fps) < 1e-9 for t in times), k)
        self.assertGreaterEqual(len(samples), 4 * (frames - 1) + 1)
        worst_t = worst_r = worst_o = 0.0
        for s in samples:
            m = s["matrix"]
            self.assertEqual(m[3], [0.0, 0.0, 0.0, 1.0])
            rr = [row[:3] for row in m[:3]]  # in doubles (mathutils is float32)
            g = [[sum(rr[k][i] * rr[k][j] for k in range(3)) for j in range(3)]
                 for i in range(3)]
            worst_o = max(worst_o, max(abs(g[i][j] - (i == j)) for i in range(3)
                                       for j in range(3)))
            e_t, e_r = pose_error([row[:3] for row in m[:3]], [row[3] for row in m[:3]],
                                  go(1 + s["time"] * fps))
            worst_t, worst_r = max(worst_t, e_t), max(worst_r, e_r)
        self.assertLess(worst_o, 1e-8, "rotations orthonormal")
        self.assertLess(worst_t, FILE_TOL, "translations = Blender's (m)")
        self.assertLess(worst_r, FILE_TOL * 10, "rotations = Blender's (rad)")
        # between samples, the engine's interpolation (linear, slerp) stays on the
        # animation within the export's tolerance (1% of a cell) at the cube's corners
        motion = mod("io.motion")
        cell = sc["domain"]["cell_size"]
        pts = motion.corners([-h for h in half], half)
        poses = [([row[:3] for row in s["matrix"][:3]], [row[3] for row in s["matrix"][:3]])
                 for s in samples]
        off = 0.0
        for a in range(0, len(samples) - 1, 3):
            for u in (0.25, 0.5, 0.7):
                f = 1 + (times[a] + u * (times[a + 1] - times[a])) * fps
                rr, tt = motion.interpolate(poses[a], poses[a + 1], u, sc["domain"]["min"])
                rb, tb = rigid(go(f))
                for x in pts:
                    p = motion.apply(rr, tt, x)
                    q = rb @ Vector(x) + tb
                    off = max(off, (Vector(p) - q).length)
        self.assertLess(off, 0.01 * cell + 1e-6, "interpolated poses off the animation")
        per_frame = (len(samples) - 1) / (frames - 1)
        FIGURES.append("export: %d samples over %d frames (%.1f a frame), file vs Blender: "
                       "%.2g m, %.2g rad, interpolation off the animation by %.3g m "
                       "(%.2g%% of a %.4f m cell); export %.2f s" % (
                           len(samples), frames, per_frame, worst_t, worst_r, off,
                           100 * off / cell, cell, dt))
        print("  " + FIGURES[-1])
        # the same shot writes the same bytes, with numpy or without
        r, msg, path2 = export("moving2")
        for name in ("scene.json", ob["motion_file"]):
            self.assertTrue(filecmp.cmp(os.path.join(folder, name),
                                        os.path.join(os.path.dirname(path2), name),
                                        shallow=False), name)
        shot_py = mod("shot")
        if shot_py.np is not None:
            saved, shot_py.np = shot_py.np, None
            try:
                r, msg, path3 = export("moving_no_numpy")
            finally:
                shot_py.np = saved
            self.assertTrue(filecmp.cmp(os.path.join(folder, ob["motion_file"]),
                                        os.path.join(os.path.dirname(path3), ob["motion_file"]),
                                        shallow=False))

    def test_mesh_obstacle_in_its_own_frame(self):
        make_shot.build_moving(os.path.join(TMP, "mesh_cache"))
        cube = bpy.data.objects["Cube"]
        mod_ = cube.modifiers.new("Bevel", "BEVEL")  # no longer a box: an STL
        mod_.width = 0.2
        mod_.segments = 2
        r, msg, path = export("moving_mesh")
        self.assertEqual(r, {"FINISHED"}, msg)
        ob = json.load(open(path))["obstacles"][0]
        self.assertEqual((ob["stl"], ob["fill"], ob["motion_file"]),
                         ("obstacle_Cube.stl", "solid", "obstacle_Cube_motion.json"))
        corners = mod("io.stl").read_binary(os.path.join(os.path.dirname(path), ob["stl"]))
        for a in range(3):  # local coordinates, scaled: centred on the origin
            self.assertAlmostEqual(max(corners[a::3]), make_shot.CUBE_SCALE[a] / 2, places=5)
            self.assertAlmostEqual(min(corners[a::3]), -make_shot.CUBE_SCALE[a] / 2, places=5)
        vol = mod("io.stl").signed_volume(corners)
        self.assertGreater(vol, 0.0)
        # mirrored (a negative scale): the reflection goes into the mesh, faces outward
        sx, sy, sz = make_shot.CUBE_SCALE
        cube.scale = (-sx, sy, sz)
        r, msg, path = export("moving_mirrored")
        self.assertEqual(r, {"FINISHED"}, msg)
        folder = os.path.dirname(path)
        corners = mod("io.stl").read_binary(os.path.join(folder, ob["stl"]))
        self.assertAlmostEqual(mod("io.stl").signed_volume(corners), vol, places=7)
        data = json.load(open(os.path.join(folder, ob["motion_file"])))
        for smp in data["samples"][::8]:
            rr = [row[:3] for row in smp["matrix"][:3]]
            self.assertGreater(mod("io.motion")._det(rr), 0.999999, "a proper rotation")


    def test_deforming_mesh_moves_rigidly_with_a_warning(self):
        shot = make_shot.build_moving(os.path.join(TMP, "deform_cache"))
        cube = shot["OBSTACLE"]
        # a shape key keyed from 0 to 1: the mesh grows by half over the shot
        cube.shape_key_add(name="Basis")
        key = cube.shape_key_add(name="Grow")
        co = [0.0] * (3 * len(cube.data.vertices))
        cube.data.vertices.foreach_get("co", co)
        key.data.foreach_set("co", [1.5 * c for c in co])
        key.value = 0.0
        key.keyframe_insert("value", frame=1)
        key.value = 1.0
        key.keyframe_insert("value", frame=25)
        bpy.context.scene.frame_set(1)
        path = os.path.join(TMP, "deform", "scene.json")
        scene, written, warnings, _names = mod("shot").export(
            bpy.context, shot["DOMAIN"], path)
        self.assertTrue(any("Cube changes shape over the shot" in w and "moved rigidly" in w
                            for w in warnings), warnings)
        ob = scene["obstacles"][0]
        self.assertIn("motion_file", ob)
        # its shape at the first frame (the key at 0): the plain cube, as a box
        half = [round(s / 2, 6) for s in make_shot.CUBE_SCALE]
        self.assertEqual(ob["box"]["max"], half)


class BakeTest(unittest.TestCase):
    """bake_shot() of the moving cube: the cache's poses are Blender's, no water inside
    the cube, the artist's animation untouched, the cache plays back with it."""

    def test_bake_and_play_back(self):
        need_engine()
        d = os.path.join(TMP, "bake_cache")
        shot = make_shot.build_moving(d)
        scene = bpy.context.scene
        cube, rig = shot["OBSTACLE"], shot["RIG"]
        before = keys_of(cube) + keys_of(rig)
        parent_inv = cube.matrix_parent_inverse.copy()
        scene.frame_set(3)
        t0 = time.perf_counter()
        r, msg = run_op(bpy.ops.flip.bake_shot)
        if "unknown field `motion_file`" in msg:
            self.skipTest("engine without moving obstacles: " + msg.split("error: ")[-1][:200])
        self.assertEqual(r, {"FINISHED"}, msg)
        wall = time.perf_counter() - t0
        self.assertEqual(scene.frame_current, 3, "the scene's frame put back")
        self.assertEqual(keys_of(cube) + keys_of(rig), before, "the artist's keys untouched")
        self.assertIs(cube.parent, rig)
        self.assertEqual(cube.matrix_parent_inverse, parent_inv)
        self.assertEqual(len(cube.constraints), 0)
        m = manifest(d)
        self.assertTrue(m["complete"])
        frames = m["frames"]
        self.assertEqual(len(frames), 25)
        cell = m["cell_size"]
        off = Vector(m.get("world_offset", (0, 0, 0)))
        half = [s / 2 for s in make_shot.CUBE_SCALE]
        worst_t = worst_r = 0.0
        deep = {"face": (0.0, 0), "edge": (0.0, 0), "field": (0.0, 0)}
        near = {}
        for e in frames:  # every frame
            k = e["frame"]
            pose = e["obstacle_poses"]["0"]
            mb = go(k)
            e_t, e_r = pose_error([row[:3] for row in pose[:3]], [row[3] for row in pose[:3]],
                                  mb)
            worst_t, worst_r = max(worst_t, e_t), max(worst_r, e_r)
            # no particle inside the cube: positions in its frame (scale removed)
            rb, tb = rigid(mb)
            xs, ys, zs, n = columns(os.path.join(d, e["points"]))
            near[k] = 0
            for i in range(n):
                x = Vector((xs[i], ys[i], zs[i])) + off
                margins = sorted(inside_margins(rb, tb, half, x))
                if margins[0] <= -cell:
                    continue
                near[k] += 1
                if margins[0] <= 0:
                    continue
                # inside: where the nearest face is the only one within half a cell, the
                # exact cube; by an edge or a corner, the engine's cell-centred distance
                # field rounds the cube off, so there also the depth in that field
                # (the exact distance at the cell centres, trilinear between them)
                where = "face" if margins[1] >= cell / 2 else "edge"
                if margins[0] > deep[where][0]:
                    deep[where] = (margins[0], k)
                fd = -field_at(rb, tb, half, x - off, cell, off)
                if fd > deep["field"][0]:
                    deep["field"] = (fd, k)
        self.assertLess(worst_t, POSE_M, "cache pose vs Blender: %.3g m" % worst_t)
        self.assertLess(worst_r, POSE_RAD, "cache pose vs Blender: %.3g rad" % worst_r)
        for where, limit in (("face", cell / 4), ("field", cell / 4), ("edge", cell / 2)):
            self.assertLess(deep[where][0], limit, "a particle %.4f m inside the cube (%s) at "
                            "frame %d" % (deep[where][0], where, deep[where][1]))
        self.assertGreater(near[13], 100, "the cube is in the water at frame 13: %s" % near)
        for e in frames:
            self.assertTrue(math.isfinite(e["solid_work"]), e["frame"])
        v0, v1 = frames[0]["fluid_volume"], frames[-1]["fluid_volume"]
        FIGURES.append("bake: 25 frames in %.1f s (%d particles, cell %.4f m); cache pose vs "
                       "Blender at every frame: %.2g m, %.2g rad; deepest particle inside the "
                       "cube: %.3f cells by a face, %.3f cells by an edge or corner, %.3f cells "
                       "in the engine's distance field; particles within a cell of it at "
                       "frame 13: %d; liquid volume %.5f -> %.5f m^3 (%+.2f%%); solid work "
                       "%.4g J" % (wall, frames[0]["count"], cell, worst_t, worst_r,
                                   deep["face"][0] / cell, deep["edge"][0] / cell,
                                   deep["field"][0] / cell, near[13], v0, v1,
                                   100 * (v1 / v0 - 1), frames[-1]["solid_work"]))
        print("  " + FIGURES[-1])
        # the motion file went into the cache's scene bundle
        bundled = json.load(open(os.path.join(d, "scene", "scene.json")))
        self.assertEqual(bundled["obstacles"][0]["motion_file"], "obstacle_Cube_motion.json")
        self.assertTrue(os.path.isfile(os.path.join(d, "scene", "obstacle_Cube_motion.json")))
        # playback: the imported cache follows the timeline, the cube keeps its animation
        res = shot["DOMAIN"].flip_physics.result
        self.assertIsNotNone(res)
        for k in (1, 13, 25, 7):
            mb = go(k)
            self.assertEqual(res.flip_cache.loaded_frame, k)
            self.assertEqual(len(res.data.vertices), frames[k - 1]["count"])
            pose = frames[k - 1]["obstacle_poses"]["0"]
            e_t, e_r = pose_error([row[:3] for row in pose[:3]], [row[3] for row in pose[:3]],
                                  mb)
            self.assertLess(e_t, POSE_M)
            self.assertLess(e_r, POSE_RAD)
        self.assertEqual(keys_of(cube) + keys_of(rig), before)
        STATE["baked"] = d

    def test_export_leaves_the_result_alone(self):
        """Stepping the frames to sample the cube loads no cache frame into the result."""
        need_engine()
        if "baked" not in STATE:
            self.skipTest("needs the bake of test_bake_and_play_back")
        objects = sys.modules[STATE["module"] + ".handlers"].objects
        calls = []
        real = objects.update_object

        def counting(obj, scene, force=False):
            calls.append(scene.frame_current)
            return real(obj, scene, force)

        objects.update_object = counting
        try:
            bpy.context.scene.frame_set(5)
            calls.clear()
            r, msg, _path = export("rebake_export")
        finally:
            objects.update_object = real
        self.assertEqual(r, {"FINISHED"}, msg)
        self.assertEqual(calls, [5], "only the frame put back is loaded")
        res = bpy.data.objects["Tank"].flip_physics.result
        if mod("compat").has_import_ply_node():  # node loading: its modifier back on
            res.flip_cache.load_mode = "NODES"
            r, msg, _path = export("rebake_export_nodes")
            self.assertEqual(r, {"FINISHED"}, msg)
            self.assertTrue(res.modifiers[mod("nodes").NODES_MOD].show_viewport)
            res.flip_cache.load_mode = "PYTHON"

    def test_free_deletes_the_bundled_motion_file(self):
        need_engine()
        if "baked" not in STATE:
            self.skipTest("needs the bake of test_bake_and_play_back")
        d = STATE["baked"]
        self.assertEqual(bpy.ops.flip.free_shot(), {"FINISHED"})
        self.assertFalse(os.path.exists(os.path.join(d, "scene")), os.listdir(d)
                         if os.path.isdir(d) else "")


blender_unittest.main(globals(), "moving obstacle tests, Blender %s (%s)" % (
    bpy.app.version_string, "engine " + BIN if BIN else "no engine"), timings=FIGURES,
    tmp_dirs=[TMP])
