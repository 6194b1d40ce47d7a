"""Application handlers: per-frame loading, file load/save, renders, undo.

All handlers are ``@persistent`` so they survive loading another .blend; the
``load_post`` handler also re-registers the frame handler should anything have
removed it, and loads the current frame of every cache object of the new file.
"""

import contextlib
import os

import bpy
from bpy.app.handlers import persistent

from . import cache, nodes, objects, whitewater
from . import mesh as mesh_mod


def _scene_arg(args):
    for a in args:
        if isinstance(a, bpy.types.Scene):
            return a
    return bpy.context.scene


def unsafe_to_write(scene):
    """True while a render runs in the UI with Lock Interface off: the render thread
    reads the scene while the UI may draw it, so mesh data must not change then
    (the pattern behind Blender's render crashes with frame-change handlers)."""
    return (mesh_mod.rendering and not bpy.app.background
            and not scene.render.use_lock_interface)


_warned = set()
_paused = [0]


@contextlib.contextmanager
def frame_loading_paused():
    """The frame handler loads nothing meanwhile: the export steps the scene through
    the shot's frames to sample animated obstacles (motion.sample), and a cache
    object showing a previous bake need not read a frame file at each."""
    _paused[0] += 1
    try:
        yield
    finally:
        _paused[0] -= 1


@persistent
def flip_frame_change_pre(*args):
    if _paused[0]:
        return
    scene = _scene_arg(args)
    if scene is None:
        return
    objs = [o for o in cache.cache_objects(scene) if o.flip_cache.load_mode == "PYTHON"]
    if not objs:
        return
    if unsafe_to_write(scene):
        if scene.name not in _warned:
            _warned.add(scene.name)
            print("flip: Render > Lock Interface is off: the FLIP frame handler leaves the mesh "
                  "alone during this render (turn Lock Interface on, or use Geometry Nodes "
                  "loading on Blender 4.3+)", flush=True)
        return
    for obj in objs:
        objects.update_object(obj, scene)


@persistent
def flip_load_post(*args):
    objects.forget_all()
    ensure_frame_handler()
    scene = bpy.context.scene
    for obj in cache.cache_objects():
        if obj.flip_cache.load_mode == "NODES":
            objects.update_object(obj, scene)
        elif scene is not None and obj.name in scene.objects:
            objects.update_object(obj, scene, force=True)


def _new_blend_path(args):
    for a in args:
        if isinstance(a, str) and a:
            return a
    return bpy.data.filepath


@persistent
def flip_save_pre(*args):
    """Store cache folders relative to the .blend being written (when possible).

    Blender 4.x passes the new file path; 3.x does not, so there the path of the
    file as it was opened is used (and save_post fixes a first "Save As")."""
    _make_relative(_new_blend_path(args))


@persistent
def flip_save_post(*args):
    # Blender 3.x: after a first Save As the relative path is known only now; it is
    # written with the next save (the absolute path stored meanwhile still works).
    _make_relative(bpy.data.filepath)


def _make_relative(target):
    if not target:
        return
    start = os.path.dirname(os.path.abspath(target))
    for obj in cache.cache_objects():
        s = obj.flip_cache
        try:
            directory = cache.cache_dir(s)
        except cache.CacheError:
            continue
        try:
            rel = "//" + os.path.relpath(directory, start).replace(os.sep, "/")
        except ValueError:
            rel = directory
        obj["_flip_building"] = 1  # no reload for a path rewrite
        try:
            if s.cache_dir != rel:
                s.cache_dir = rel
            if s.cache_dir_abs != directory:
                s.cache_dir_abs = directory
        finally:
            del obj["_flip_building"]


@persistent
def flip_render_init(*args):
    mesh_mod.rendering = True
    _warned.clear()


@persistent
def flip_render_pre(*args):
    """Before each rendered frame: the full cache frame, never the viewport preview
    subset (F12 stills render the frame already loaded, so it is reloaded here)."""
    scene = _scene_arg(args)
    if scene is None or unsafe_to_write(scene):
        return
    for obj in cache.cache_objects(scene):
        if obj.flip_cache.load_mode == "PYTHON":
            objects.update_object(obj, scene)


@persistent
def flip_render_done(*args):
    mesh_mod.rendering = False
    if not bpy.app.background:
        # back to the preview subset in the viewport, from the main thread
        bpy.app.timers.register(_after_render, first_interval=0.05)


def _after_render():
    try:
        scene = bpy.context.scene
        for obj in cache.cache_objects(scene):
            if obj.flip_cache.load_mode == "PYTHON" and obj.flip_cache.use_preview:
                objects.update_object(obj, scene)
    except (AttributeError, ReferenceError):
        pass
    return None


@persistent
def flip_depsgraph_update_post(*args):
    """A material the artist gives the result object shows at once (the points'
    Set Material node follows the object's own material)."""
    scene = _scene_arg(args)
    if scene is None or mesh_mod.rendering:
        return
    for obj in cache.cache_objects(scene):
        nodes.sync_material(obj)
        whitewater.sync_materials(obj)


@persistent
def flip_undo_post(*args):
    objects.forget_all()


_HANDLERS = (
    ("frame_change_pre", flip_frame_change_pre),
    ("load_post", flip_load_post),
    ("save_pre", flip_save_pre),
    ("save_post", flip_save_post),
    ("render_init", flip_render_init),
    ("render_pre", flip_render_pre),
    ("depsgraph_update_post", flip_depsgraph_update_post),
    ("render_complete", flip_render_done),
    ("render_cancel", flip_render_done),
    ("undo_post", flip_undo_post),
    ("redo_post", flip_undo_post),
)


def _add(name, fn):
    lst = getattr(bpy.app.handlers, name)
    for h in list(lst):  # drop stale copies (add-on reloaded)
        if getattr(h, "__name__", "") == fn.__name__ and h is not fn:
            lst.remove(h)
    if fn not in lst:
        lst.append(fn)


def ensure_frame_handler():
    _add("frame_change_pre", flip_frame_change_pre)


def register():
    for name, fn in _HANDLERS:
        _add(name, fn)
    # an add-on enabled after the file was loaded (e.g. blender -b f.blend --python ...)
    if bpy.app.background:
        try:
            _initial_load()
        except Exception as exc:  # restricted context at startup
            print("flip: initial load skipped:", exc)
    else:  # the UI may still be starting: load from a timer
        bpy.app.timers.register(_initial_load, first_interval=0.0)


def _initial_load():
    try:
        scene = bpy.context.scene
        if scene is not None:
            for obj in cache.cache_objects(scene):
                objects.update_object(obj, scene, force=True)
    except AttributeError:
        pass
    return None


def unregister():
    for name, fn in _HANDLERS:
        lst = getattr(bpy.app.handlers, name)
        while fn in lst:
            lst.remove(fn)
