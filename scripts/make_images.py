"""Blender side of scripts/make-images.sh: renders README pictures of baked caches.

    python make_images.py -- render CACHE FRAME OUT.png [--surface] [--samples N]
                             [--whitewater] [--ww-radius R] [--camera X,Y,Z --target X,Y,Z]
    python make_images.py -- resize IN.png OUT.png WIDTH

(or `blender -b --factory-startup --python scripts/make_images.py -- ...`). The scene
is the one `blender_addon/headless.py --cache` builds (camera framing the domain,
sun, floor, Cycles, the add-on's water material): the pictures show what an artist
gets from a plain import.  With --whitewater the cache's spray / foam / bubble children
render with their default materials (without it they are hidden); --ww-radius
overrides the manifest's whitewater radius (metres); --camera / --target move the
camera (world metres) and point it at a spot, for a closer view.
"""

import os
import runpy
import shutil
import sys
import tempfile

import bpy

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
W, H = 480, 270


def render(cache, frame, out, surface=False, samples=32, denoise=True, whitewater=False,
           ww_radius=None, camera=None, target=None):
    g = runpy.run_path(os.path.join(ROOT, "blender_addon", "headless.py"), run_name="flip_headless")
    argv = ["--cache", cache, "--resolution", "%dx%d" % (W, H), "--samples", str(samples),
            "--frames", "%d-%d" % (frame, frame)]
    if surface:
        argv.append("--surface")
    try:  # the bpy wheels are built with OpenImageDenoise; Debian's 3.4 is not
        import _cycles
        if denoise and getattr(_cycles, "with_openimagedenoise", False):
            argv.append("--denoise")
    except ImportError:
        pass
    args = g["_parse"](argv)
    obj = g["build_scene"](args)
    scene = bpy.context.scene
    obj.flip_cache.show_whitewater = whitewater
    if ww_radius:
        obj.flip_cache.whitewater_radius = ww_radius
    if camera and target:
        from mathutils import Vector
        cam = scene.camera
        cam.location = Vector(camera)
        cam.rotation_euler = (Vector(target) - cam.location).to_track_quat("-Z", "Y").to_euler()
    # The add-on's clear water, through thousands of spheres or onto the floor with no
    # caustics, renders as dark noise at these sizes: the pictures make it an opaque,
    # glossy blue so the liquid's shape reads (the only change to the imported scene).
    tree = bpy.data.materials["FLIP Water"].node_tree
    bsdf = next(n for n in tree.nodes if n.type == "BSDF_PRINCIPLED")
    for names, value in ((("Transmission Weight", "Transmission"), 0.0),
                         (("Base Color",), (0.08, 0.3, 0.75, 1.0)),
                         (("Roughness",), 0.2)):
        sock = next(bsdf.inputs[n] for n in names if n in bsdf.inputs)
        sock.default_value = value
    scene.frame_set(frame)
    scene.render.image_settings.color_mode = "RGB"
    scene.render.image_settings.compression = 90
    tmp = tempfile.mkdtemp()
    scene.render.filepath = os.path.join(tmp, "frame.png")
    bpy.ops.render.render(write_still=True)
    shutil.move(os.path.join(tmp, "frame.png"), out)
    shutil.rmtree(tmp, ignore_errors=True)
    print("wrote", out, flush=True)


def resize(src, out, width):
    img = bpy.data.images.load(os.path.abspath(src))
    w, h = img.size
    if w > width:
        img.scale(width, max(1, round(h * width / w)))
    img.filepath_raw = os.path.abspath(out)
    img.file_format = "PNG"
    img.save()
    print("wrote", out, img.size[0], "x", img.size[1], flush=True)


def main(argv):
    cmd = argv[0]
    if cmd == "render":
        cache, frame, out = argv[1], int(argv[2]), argv[3]
        samples = int(argv[argv.index("--samples") + 1]) if "--samples" in argv else 32
        ww_radius = float(argv[argv.index("--ww-radius") + 1]) if "--ww-radius" in argv else None
        def vec(flag):
            if flag not in argv:
                return None
            return tuple(float(v) for v in argv[argv.index(flag) + 1].split(","))
        render(cache, frame, out, "--surface" in argv, samples, "--no-denoise" not in argv,
               "--whitewater" in argv, ww_radius, vec("--camera"), vec("--target"))
    elif cmd == "resize":
        resize(argv[1], argv[2], int(argv[3]))
    else:
        raise SystemExit("unknown command %r" % cmd)


if __name__ in ("__main__", "<run_path>"):
    code = 1
    try:
        main(sys.argv[sys.argv.index("--") + 1:])
        code = 0
    except BaseException:
        import traceback
        traceback.print_exc()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)  # the bpy module can hang at interpreter exit
