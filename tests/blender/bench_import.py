"""Import speed of a 1M-point frame: the add-on's loader beside Blender's own PLY import.

    blender -b --factory-startup --python tests/blender/bench_import.py [-- --points N]
    .venv-bpy-4.5/bin/python tests/blender/bench_import.py [--points N]

Writes one engine-format PLY frame (x y z vx vy vz id, N points; the layout `flip bake`
writes), then times, best of --repeat runs:
  - add-on: one frame into the cache object (read + foreach_set of positions,
    velocity, id), what the frame handler does per frame;
  - Blender's importer of the same file (wm.ply_import from 4.0, the Python
    import_mesh.ply add-on in 3.x), which makes a new object each time.
Prints one line "BENCH|<blender>|<python>|<numpy>|<points>|<addon s>|<blender s>|<op>".
"""

import argparse
import array
import json
import os
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
TMP = tempfile.mkdtemp(prefix="flip-bench-")

import bpy  # noqa: E402

sys.path.insert(0, HERE)
sys.path.insert(0, ROOT)
import blender_unittest  # noqa: E402


def enable_addon():
    import importlib
    mod = importlib.import_module("blender_addon")
    mod.register()
    return sys.modules["blender_addon.mesh"], sys.modules["blender_addon.compat"], \
        sys.modules["blender_addon.io.ply"]


def best(fn, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main(argv):
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--blender-repeat", type=int, default=None,
                    help="repeats of Blender's importer (default: --repeat; 1 for 3.x's slow one)")
    args = ap.parse_args(argv)
    mesh_mod, compat, ply = enable_addon()
    n = args.points
    d = os.path.join(TMP, "cache")
    os.makedirs(os.path.join(d, "points"))
    path = os.path.join(d, "points", "frame_000001.ply")
    co = array.array("f", (0.001 * (i % 1000) for i in range(3 * n)))
    vel = array.array("f", bytes(12 * n))
    ply.write_points(path, co, vel, range(n))
    json.dump({"format": "flip-cache", "version": 1, "fps": 30.0, "frame_start": 1,
               "frame_end": 1, "particle_radius": 0.01, "complete": True,
               "frames": [{"frame": 1, "points": "points/frame_000001.ply", "count": n}]},
              open(os.path.join(d, "cache.json"), "w"))
    bpy.ops.wm.read_homefile(use_empty=True)
    r = bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json"))
    assert r == {"FINISHED"}, r
    obj = bpy.context.object
    addon = best(lambda: mesh_mod.load_into(obj, 1, force=True), args.repeat)
    assert len(obj.data.vertices) == n
    op, opname = compat.ply_import_operator()
    if op is None and hasattr(bpy.ops, "preferences"):
        try:  # 3.x: the PLY importer is a bundled add-on
            import addon_utils
            addon_utils.enable("io_mesh_ply", default_set=False)
        except Exception:
            pass
        op, opname = compat.ply_import_operator()
    blender = None
    if op is not None:
        rep = args.blender_repeat or (1 if opname == "import_mesh.ply" else args.repeat)

        def imp():
            op(filepath=path)
            o = bpy.context.object
            assert len(o.data.vertices) == n, len(o.data.vertices)
            bpy.data.objects.remove(o)
        blender = best(imp, rep)
    print("BENCH|%s|%s|%s|%d|%.3f|%s|%s" % (
        bpy.app.version_string, sys.version.split()[0],
        "numpy" if ply.HAVE_NUMPY else "no numpy", n, addon,
        "%.3f" % blender if blender is not None else "-", opname or "-"), flush=True)
    return 0


if __name__ == "__main__":
    if "--" in sys.argv:
        argv = sys.argv[sys.argv.index("--") + 1:]
    elif sys.argv and sys.argv[0].endswith("bench_import.py"):  # the bpy module
        argv = sys.argv[1:]
    else:  # the blender binary: its own arguments are not ours
        argv = []
    code = 1
    try:
        code = main(argv)
    except BaseException:
        import traceback
        traceback.print_exc()
    blender_unittest.exit_now(code, [TMP])
