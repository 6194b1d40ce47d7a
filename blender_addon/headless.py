"""Headless use of the FLIP add-on.

1. Render a .blend that holds a FLIP cache object: enable the add-on, then let
   Blender's own arguments render (Blender runs its arguments in order: it loads
   the file, runs this script, then renders):

       blender -b scene.blend --python blender_addon/headless.py -o //render/frame_#### -a
       blender -b scene.blend --python blender_addon/headless.py -f 12

2. Bake the shot a .blend sets up (objects with FLIP physics roles), import the
   cache, then render the scene's animation with the .blend's own camera and
   output settings (``--no-render``: bake only):

       blender -b shot.blend --python blender_addon/headless.py -- --bake-shot \\
           [--domain Domain] [--resume] [--frames 1-60] [--output //render/frame_####] \\
           [--save baked.blend] [--no-render]

3. Render a cache without any .blend: import it into an empty scene with a
   camera framing the domain, a sun and a floor, then render the animation:

       blender -b --factory-startup --python blender_addon/headless.py -- \\
           --cache OUT_DIR --output /tmp/render/frame_#### --frames 1-60 \\
           --resolution 960x540 --samples 32 [--surface] [--motion-blur] [--denoise] \\
           [--engine cycles|eevee] [--save scene.blend] --render

4. Render frame by frame for a render farm (``--render-frames`` instead of
   ``--render``), from a cache (as 3.) or from the .blend Blender opened
   (``--blend``: its cache objects, camera and settings as they are; only the
   options given change it):

       blender -b --factory-startup -t 2 --python-exit-code 1 \\
           --python blender_addon/headless.py -- --cache OUT_DIR \\
           --output /tmp/render/frame_#### --frames 5-8 --render-frames
       blender -b scene.blend -t 2 --python-exit-code 1 \\
           --python blender_addon/headless.py -- --blend \\
           --output /tmp/render/frame_#### --frames 5-8 --render-frames

   Each frame is rendered to a temporary file in the output folder
   (``.frame_0005.png.part-PID``), then linked to its final name
   (``frame_0005.png``, always PNG), so a killed render leaves no partial
   frame; a frame whose final file exists is skipped, never overwritten. One
   line per frame: ``flip: farm: frame 5 published /tmp/render/frame_0005.png
   0.52 s`` or ``flip: farm: frame 5 exists /tmp/render/frame_0005.png``.

The add-on is enabled from the installed copy (legacy `flip_fluid` or the
extension) when there is one, else from the folder this script sits in.
"""

import argparse
import importlib
import errno
import json
import os
import sys
import time

import addon_utils
import bpy


def enable():
    if hasattr(bpy.types.Object, "flip_cache"):
        return "already enabled"
    for name in ("bl_ext.user_default.flip_fluid", "flip_fluid"):
        try:
            mod = addon_utils.enable(name, default_set=False, handle_error=lambda exc: None)
        except Exception:
            mod = None
        if mod is not None and hasattr(bpy.types.Object, "flip_cache"):
            return name
    # not installed: register the add-on folder this script lives in
    here = os.path.dirname(os.path.abspath(__file__))
    parent, name = os.path.split(here)
    if parent not in sys.path:
        sys.path.insert(0, parent)
    mod = importlib.import_module(name)
    mod.register()
    return here


def addon_module(name):
    """A sub-module of the enabled add-on, whichever way it was installed."""
    package = bpy.types.IMPORT_SCENE_OT_flip_cache.__module__.rpartition(".")[0]
    return importlib.import_module(package + "." + name)


def _parse(argv):
    ap = argparse.ArgumentParser(prog="blender -b --python headless.py --",
                                 description="Bake the shot of a .blend, or import a flip cache, "
                                             "and render it.")
    what = ap.add_mutually_exclusive_group(required=True)
    what.add_argument("--cache", help="cache folder (holding cache.json) to import and render")
    what.add_argument("--bake-shot", action="store_true",
                      help="bake the shot stored in the .blend (its FLIP domain), then render")
    what.add_argument("--blend", action="store_true",
                      help="render the .blend Blender opened as it is (its cache objects, camera "
                           "and settings; --resolution, --samples, --engine change it when given)")
    ap.add_argument("--domain", default="", help="domain object to bake (default: the only one)")
    ap.add_argument("--resume", action="store_true",
                    help="with --bake-shot: continue the domain's cache from its last checkpoint")
    ap.add_argument("--no-render", action="store_true", help="with --bake-shot: bake only")
    ap.add_argument("--surface", action="store_true", help="show the meshed surface")
    ap.add_argument("--output", default=None,
                    help="render output path (default //render/frame_####; with --bake-shot the "
                         ".blend's own)")
    ap.add_argument("--frames", default=None, help="A-B (default: the whole cache)")
    ap.add_argument("--resolution", default=None, help="WxH (default 960x540)")
    ap.add_argument("--samples", type=int, default=None, help="render samples (default 32)")
    ap.add_argument("--engine", choices=("cycles", "eevee"), default=None,
                    help="render engine (default cycles; eevee needs a GPU and, in Blender "
                         "3.4's background mode, draws no Geometry Nodes points)")
    ap.add_argument("--motion-blur", action="store_true")
    ap.add_argument("--denoise", action="store_true",
                    help="Cycles denoising (needs a Blender built with OpenImageDenoise; "
                         "Debian's 3.4 is not)")
    ap.add_argument("--save", default=None, help="save the scene to this .blend")
    ap.add_argument("--render", action="store_true", help="render the animation")
    ap.add_argument("--render-frames", action="store_true",
                    help="render frame by frame, each published whole under its final name "
                         "(PNG); frames already there are skipped (render farms, resumes)")
    args = ap.parse_args(argv)
    if args.blend and args.surface:
        ap.error("--surface needs --cache (with --blend the .blend's cache objects render as "
                 "they are set up)")
    if args.blend and not bpy.data.filepath:
        ap.error("--blend renders the .blend Blender opened: give the file first "
                 "(blender -b scene.blend --python headless.py -- --blend ...)")
    return args


def build_scene(args):
    """Import the cache into the current (emptied) scene and set up a render."""
    from mathutils import Vector

    scene = bpy.context.scene
    for obj in list(scene.objects):
        bpy.data.objects.remove(obj)
    r = bpy.ops.import_scene.flip_cache(filepath=os.path.join(os.path.abspath(args.cache),
                                                             "cache.json"),
                                        display_mode="SURFACE" if args.surface else "POINTS")
    if r != {"FINISHED"}:
        raise RuntimeError("import of %s failed" % args.cache)
    obj = bpy.context.object
    with open(os.path.join(args.cache, "cache.json")) as f:
        dom = json.load(f).get("domain") or {}
    lo = Vector(dom.get("min", (0.0, 0.0, 0.0)))
    hi = Vector(dom.get("max", (1.0, 1.0, 1.0)))
    size = hi - lo
    centre = (lo + hi) / 2
    # camera: in front (-Y) and above, looking at the domain centre
    cam = bpy.data.objects.new("FLIP Camera", bpy.data.cameras.new("FLIP Camera"))
    scene.collection.objects.link(cam)
    extent = max(size.x, size.y, size.z, 1e-3)
    cam.location = centre + Vector((0.35 * extent, -1.6 * extent, 0.9 * extent))
    cam.rotation_euler = (centre - cam.location).to_track_quat("-Z", "Y").to_euler()
    cam.data.lens = 30
    scene.camera = cam
    sun = bpy.data.objects.new("FLIP Sun", bpy.data.lights.new("FLIP Sun", "SUN"))
    sun.data.energy = 3.0
    sun.rotation_euler = (0.6, 0.2, 0.4)
    scene.collection.objects.link(sun)
    floor_me = bpy.data.meshes.new("FLIP Floor")
    floor_me.from_pydata([(lo.x, lo.y, lo.z), (hi.x, lo.y, lo.z), (hi.x, hi.y, lo.z),
                          (lo.x, hi.y, lo.z)], [], [(0, 1, 2, 3)])
    floor = bpy.data.objects.new("FLIP Floor", floor_me)
    scene.collection.objects.link(floor)
    if scene.world is None:
        scene.world = bpy.data.worlds.new("FLIP World")
    scene.world.color = (0.4, 0.45, 0.5)
    set_render(scene, args.resolution or "960x540", args.samples or 32, args.engine or "cycles")
    scene.cycles.device = "CPU"
    scene.cycles.use_denoising = args.denoise
    scene.render.use_motion_blur = args.motion_blur
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = args.output or "//render/frame_####"
    set_frames(scene, args.frames)
    return obj


def set_render(scene, resolution, samples, engine):
    """The resolution (WxH), samples and engine given (None: left as they are)."""
    if resolution:
        w, _, h = resolution.partition("x")
        scene.render.resolution_x, scene.render.resolution_y = int(w), int(h)
        scene.render.resolution_percentage = 100
    if engine == "eevee":  # BLENDER_EEVEE_NEXT in 4.2 - 4.5, BLENDER_EEVEE otherwise
        scene.render.engine = addon_module("compat").eevee_engine_id(scene)
    elif engine == "cycles":
        scene.render.engine = "CYCLES"
    if samples:
        if hasattr(scene, "eevee") and hasattr(scene.eevee, "taa_render_samples"):
            if scene.render.engine != "CYCLES":
                scene.eevee.taa_render_samples = samples
        scene.cycles.samples = samples


def set_frames(scene, frames):
    if frames:
        a, _, b = frames.partition("-")
        scene.frame_start, scene.frame_end = int(a), int(b or a)


def open_blend(args):
    """The .blend Blender opened, changed only by the options given."""
    scene = bpy.context.scene
    set_render(scene, args.resolution, args.samples, args.engine)
    if args.denoise:
        scene.cycles.use_denoising = True
    if args.motion_blur:
        scene.render.use_motion_blur = True
    if args.output:
        scene.render.filepath = args.output
    set_frames(scene, args.frames)
    if scene.camera is None:
        raise RuntimeError("%s: the scene has no camera to render with" % bpy.data.filepath)
    return scene


def _render_result():
    for img in bpy.data.images:
        if img.type == "RENDER_RESULT":
            return img
    raise RuntimeError("no render result after rendering")


def _publish(tmp, final):
    """Gives the finished file `tmp` its name `final` in one step, never over an
    existing file (a hard link fails when `final` exists; where the file system has
    no hard links, an existence check then a rename). True when published."""
    try:
        os.link(tmp, final)
    except FileExistsError:
        os.unlink(tmp)
        return False
    except OSError as e:
        if e.errno not in (errno.EPERM, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EXDEV,
                           errno.EMLINK, errno.ENOSYS):
            raise
        if os.path.exists(final):
            os.unlink(tmp)
            return False
        os.replace(tmp, final)
        return True
    os.unlink(tmp)
    return True


def render_frames(scene):
    """Renders frame_start .. frame_end one at a time, each to a temporary file next
    to its final name, then published under it (PNG); frames already there are
    skipped. A render killed at any point leaves no partial frame under a final name."""
    scene.render.image_settings.file_format = "PNG"
    scene.render.use_file_extension = True
    for f in range(scene.frame_start, scene.frame_end + 1):
        final = os.path.abspath(bpy.path.abspath(scene.render.frame_path(frame=f)))
        if os.path.exists(final):
            print("flip: farm: frame %d exists %s" % (f, final), flush=True)
            continue
        folder, name = os.path.split(final)
        os.makedirs(folder, exist_ok=True)
        tmp = os.path.join(folder, ".%s.part-%d" % (name, os.getpid()))
        t0 = time.time()
        scene.frame_set(f)
        bpy.ops.render.render(write_still=False)
        _render_result().save_render(filepath=tmp, scene=scene)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        if _publish(tmp, final):
            print("flip: farm: frame %d published %s %.3f s" % (f, final, time.time() - t0),
                  flush=True)
        else:
            print("flip: farm: frame %d exists %s (published meanwhile by another render; "
                  "kept)" % (f, final), flush=True)


def bake_shot(args):
    """Bake the .blend's shot (blocking), import it; then render unless --no-render."""
    scene = bpy.context.scene
    op = bpy.ops.flip.resume_shot if args.resume else bpy.ops.flip.bake_shot
    r = op(domain=args.domain, blocking=True)
    if r != {"FINISHED"}:
        raise RuntimeError("bake of the shot failed")
    print("flip: shot baked", flush=True)
    if args.output:
        scene.render.filepath = args.output
    if args.frames:
        a, _, b = args.frames.partition("-")
        scene.frame_start, scene.frame_end = int(a), int(b or a)
    if args.save:
        path = os.path.abspath(args.save)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        bpy.ops.wm.save_as_mainfile(filepath=path, copy=True)
    if not args.no_render:
        if scene.camera is None:
            raise RuntimeError("the scene has no camera to render with (or pass --no-render)")
        bpy.ops.render.render(animation=True)
    return 0


def main(argv):
    args = _parse(argv)
    if args.bake_shot:
        return bake_shot(args)
    if args.blend:
        scene = open_blend(args)
    else:
        build_scene(args)
        scene = bpy.context.scene
    if args.save:
        path = os.path.abspath(args.save)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        bpy.ops.wm.save_as_mainfile(filepath=path, copy=args.blend)
    if args.render_frames:
        render_frames(scene)
    elif args.render:
        bpy.ops.render.render(animation=True)
    return 0


print("flip: add-on:", enable(), flush=True)
if __name__ == "__main__" and "--" in sys.argv:
    try:
        main(sys.argv[sys.argv.index("--") + 1:])
    except (RuntimeError, OSError, ValueError) as exc:  # operator reports arrive as RuntimeError
        print("flip: error:", exc, file=sys.stderr, flush=True)
        sys.exit(1)
