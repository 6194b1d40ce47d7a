"""The cache object: creation, display/loading modes, bringing it to a frame.

The object is a mesh with ``obj.flip_cache`` settings (properties.py).  In the
frame-handler mode ``mesh.load_into`` fills its mesh each frame; in the node mode a
Geometry Nodes modifier (nodes.py) reads the files itself.
"""

import contextlib
import os

import bpy

from . import cache, compat, nodes, whitewater
from . import mesh as mesh_mod
from .cache import CacheError, get_manifest, to_stored_path
from .material import object_material


# The import options a cache object keeps in ``obj.flip_cache`` (the import
# operator's properties of the same names).
IMPORT_OPTIONS = ("display_mode", "load_mode", "frame_offset", "speed", "hold_start",
                  "hold_end", "use_preview", "preview_step", "show_whitewater")


@contextlib.contextmanager
def building(obj):
    """Change several settings of ``obj`` with their update callbacks silenced."""
    obj["_flip_building"] = 1
    try:
        yield obj
    finally:
        del obj["_flip_building"]


def point_at_cache(obj, directory, m):
    """Make ``obj`` show the cache in ``directory`` (manifest ``m``): its stored folder
    (relative to the .blend when saved, absolute as a fallback) and particle radius."""
    s = obj.flip_cache
    s.cache_dir = to_stored_path(directory)
    s.cache_dir_abs = directory
    s.particle_radius = m.particle_radius
    if m.whitewater_radius is not None:
        s.whitewater_radius = m.whitewater_radius


def forget_all():
    """Drop every runtime cache (manifests, what each mesh holds): file load, undo."""
    cache.forget_manifests()
    mesh_mod.forget_all()


def update_object(obj, scene, force=False):
    """Bring one cache object to the scene's current frame; errors go to ``status``."""
    s = obj.flip_cache
    try:
        if s.load_mode == "NODES":
            nodes.sync_node_tree(obj)
            whitewater.sync_node_trees(obj)
            s.status = ""
            return True
        mesh_mod.load_into(obj, scene.frame_current, force=force)
        if s.status:
            s.status = ""
        return True
    except CacheError as exc:
        msg = str(exc)
        if s.status != msg:
            s.status = msg
            print("flip: %s: %s" % (obj.name, msg), flush=True)
        return False


def settings_changed(obj, scene=None, create_whitewater=False):
    scene = scene or bpy.context.scene
    if "_flip_building" in obj:
        return
    configure_object(obj, create_whitewater=create_whitewater)
    if scene is not None:
        update_object(obj, scene, force=True)


def configure_object(obj, create_whitewater=False, collection=None):
    """Set modifiers and materials for the object's display and loading modes (and
    its whitewater children's; ``create_whitewater``: make the missing children first
    when the cache has whitewater)."""
    s = obj.flip_cache
    mesh = obj.data
    if create_whitewater:
        try:
            whitewater.ensure_children(obj, cache.object_manifest(obj), collection)
        except CacheError as exc:
            s.status = str(exc)
    # the artist's material is kept: one is assigned only when the object has none
    object_material(obj)
    whitewater.configure_children(obj)
    if s.load_mode == "NODES":
        nodes.drop_modifier(obj, nodes.POINTS_MOD)
        mesh_mod.clear(mesh)
        mesh_mod.forget(obj)
        try:
            nodes.sync_node_tree(obj)
        except CacheError as exc:
            s.status = str(exc)
        return
    nodes.drop_modifier(obj, nodes.NODES_MOD)
    if s.display_mode == "POINTS":
        nodes.set_modifier(obj, nodes.POINTS_MOD, nodes.points_group(obj))
    else:
        nodes.drop_modifier(obj, nodes.POINTS_MOD)


def ensure_render_lock(scene):
    """Turn on Render > Lock Interface for a scene with a frame-handler cache object:
    the handler rewrites the mesh for each rendered frame, which is safe only while
    the interface is locked.  Returns True when it was turned on now."""
    r = scene.render
    if bpy.app.background:  # no interface to race with
        return False
    if hasattr(r, "use_lock_interface") and not r.use_lock_interface:
        r.use_lock_interface = True
        print("flip: Render > Lock Interface turned on in scene %s (the FLIP frame handler "
              "loads each frame during renders)" % scene.name, flush=True)
        return True
    return False


# Largest |component| of a cache's world offset the object is moved to:
# beyond it (UTM metres) Blender's float32 locations lose centimetres, so the
# object stays at the origin, the cache in its local frame.
WORLD_OFFSET_MAX = 10000.0


def place_at_world_offset(obj, offset):
    """The PLY frames are grid-local; put the object where the scene was."""
    obj["flip_world_offset"] = list(offset)
    if all(abs(c) <= WORLD_OFFSET_MAX for c in offset):
        obj.location = offset


def create_object(context, directory, display_mode="POINTS", load_mode="PYTHON", frame_offset=0,
                  speed=1.0, hold_start=True, hold_end=True, use_preview=False, preview_step=10,
                  set_scene_range=False, name=None, show_whitewater=True):
    """Create the cache object (raises CacheError); loads the current frame."""
    directory = os.path.abspath(directory)
    m = get_manifest(directory)
    if not m.frames:
        raise CacheError("%s: the cache lists no finished frame yet" % m.path)
    if display_mode == "SURFACE" and not m.has_mesh:
        raise CacheError("%s: the cache has no surface meshes (bake with meshing on, or import as "
                         "Points)" % m.path)
    if load_mode == "NODES" and not compat.has_import_ply_node():
        raise CacheError("Geometry Nodes loading needs the 'Import PLY' node (Blender 4.3+; "
                         "this Blender has none)")
    name = name or ("FLIP " + os.path.basename(os.path.normpath(directory)))
    mesh = bpy.data.meshes.new(name)
    obj = bpy.data.objects.new(name, mesh)
    options = dict(display_mode=display_mode, load_mode=load_mode, frame_offset=frame_offset,
                   speed=speed, hold_start=hold_start, hold_end=hold_end,
                   use_preview=use_preview, preview_step=preview_step,
                   show_whitewater=show_whitewater)
    with building(obj):
        obj.flip_cache.is_cache = True
        point_at_cache(obj, directory, m)
        for k in IMPORT_OPTIONS:
            setattr(obj.flip_cache, k, options[k])
    place_at_world_offset(obj, m.world_offset)
    context.collection.objects.link(obj)
    scene = context.scene
    if set_scene_range:
        scene.render.fps = max(1, int(round(m.fps)))
        scene.render.fps_base = scene.render.fps / m.fps
        scene.frame_start = 1 + frame_offset
        scene.frame_end = 1 + frame_offset + int((m.frame_end - 1) / max(speed, 1e-6))
    configure_object(obj, create_whitewater=True, collection=context.collection)
    if load_mode == "PYTHON":
        ensure_render_lock(scene)
    try:
        if load_mode == "NODES":
            nodes.sync_node_tree(obj)
            whitewater.sync_node_trees(obj)
        else:
            mesh_mod.load_into(obj, scene.frame_current, force=True)
    except CacheError:
        remove_object(obj)
        raise
    return obj


def remove_object(obj):
    """Delete a cache object made here, with its whitewater children and their meshes."""
    doomed = [obj] + list(whitewater.children(obj).values())
    for o in doomed:
        me = o.data
        bpy.data.objects.remove(o)
        if me is not None and me.users == 0:
            bpy.data.meshes.remove(me)
