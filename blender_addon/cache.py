"""The cache on disk, as Blender sees it: folders, manifests (re-read when a bake
rewrites them) and the file check.  No object, mesh or node code here:

- ``mesh.py``: a frame's points or surface into a mesh datablock;
- ``material.py``: the water and whitewater materials;
- ``whitewater.py``: a cache object's spray / foam / bubble children;
- ``nodes.py``: the Geometry Nodes groups (points display, node loading mode);
- ``objects.py``: the cache object (creation, modes, update per frame);
- ``compat.py``: what differs between the Blender versions supported.
"""

import itertools
import os

import bpy

from .io import manifest as mf
from .io import ply

DEBUG = bool(os.environ.get("FLIP_DEBUG"))

# absolute cache.json path -> (mtime_ns, size, Manifest)
_manifests = {}
_serials = itertools.count(1)


class CacheError(Exception):
    """A user-facing problem (missing cache, bad manifest, bad PLY)."""


def forget_manifests():
    _manifests.clear()


def log(msg):
    if DEBUG:
        print("flip:", msg, flush=True)


# -- paths and manifests -------------------------------------------------

def to_stored_path(abs_dir):
    """Path to store on the object: relative to the .blend when it is saved."""
    abs_dir = os.path.abspath(abs_dir)
    if bpy.data.filepath:
        try:
            return bpy.path.relpath(abs_dir)
        except ValueError:  # other drive on Windows
            pass
    return abs_dir


def cache_dir(settings):
    """Absolute cache folder of an object's settings, or raise CacheError."""
    candidates = []
    if settings.cache_dir:
        candidates.append(os.path.normpath(bpy.path.abspath(settings.cache_dir)))
    if settings.cache_dir_abs:
        candidates.append(os.path.normpath(settings.cache_dir_abs))
    for c in candidates:
        if os.path.isfile(os.path.join(c, mf.MANIFEST_NAME)):
            return c
    if not candidates:
        raise CacheError("no cache folder set")
    raise CacheError("%s: cache manifest not found" % os.path.join(candidates[0], mf.MANIFEST_NAME))


def get_manifest(directory):
    """Manifest of a cache folder, re-read when cache.json changed (a bake in progress)."""
    path = os.path.join(directory, mf.MANIFEST_NAME)
    try:
        st = os.stat(path)
    except OSError:
        raise CacheError("%s: cache manifest not found" % path)
    hit = _manifests.get(path)
    if hit is not None and hit[0] == st.st_mtime_ns and hit[1] == st.st_size:
        return hit[2]
    try:
        m = mf.load(path)
    except mf.ManifestError as exc:
        raise CacheError(str(exc))
    m.serial = next(_serials)
    _manifests[path] = (st.st_mtime_ns, st.st_size, m)
    return m


def object_manifest(obj):
    return get_manifest(cache_dir(obj.flip_cache))


def cache_frame_for(settings, m, scene_frame):
    return mf.cache_frame(scene_frame, m.first_frame, m.last_frame, settings.frame_offset,
                          settings.speed, settings.hold_start, settings.hold_end)


def check_files(m, kind="points"):
    """Header + size check of every listed frame (``kind``: points, mesh, whitewater):
    list of error strings."""
    errors = []
    for n in m.frame_numbers:
        e = m.frames[n]
        path = {"points": m.points_path, "mesh": m.mesh_path,
                "whitewater": m.whitewater_path}[kind](n)
        if path is None:
            continue
        expected = e.count
        if kind == "whitewater":
            expected = None if e.whitewater_count is None else sum(e.whitewater_count)
        try:
            with open(path, "rb") as f:
                head = f.read(4096)
                size = os.fstat(f.fileno()).st_size
            h = ply.parse_header(head, path)
            v = h.element("vertex")
            if kind in ("points", "whitewater"):
                if v is None or v.has_lists:
                    raise ply.PlyError("%s: no fixed-size vertex element" % path)
                need = h.length + v.record_size * v.count
                if size < need:
                    raise ply.PlyError("%s: truncated PLY: %d bytes, %d needed" % (path, size, need))
                if size > need:
                    raise ply.PlyError("%s: PLY vertex count disagrees with the file size" % path)
                if expected is not None and v.count != expected:
                    raise ply.PlyError("%s: has %d vertices but cache.json lists count %d"
                                       % (path, v.count, expected))
                if kind == "whitewater" and v.property("type") is None:
                    raise ply.PlyError("%s: whitewater vertex element has no 'type' property"
                                       % path)
        except FileNotFoundError:
            errors.append("%s: file not found" % path)
        except (OSError, ply.PlyError) as exc:
            errors.append(str(exc))
    return errors


def cache_objects(scene=None):
    objs = scene.objects if scene is not None else bpy.data.objects
    return [o for o in objs if o.type == "MESH" and o.flip_cache.is_cache]


def objects_showing(directory, scene=None):
    """The cache objects (of ``scene``, else of the file) whose cache folder is ``directory``."""
    found = []
    for o in cache_objects(scene):
        try:
            if os.path.samefile(cache_dir(o.flip_cache), directory):
                found.append(o)
        except (CacheError, OSError):
            pass
    return found
