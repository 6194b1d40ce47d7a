"""A cache frame into a mesh datablock (frame-handler loading mode).

The io readers return flat buffers that go straight into ``foreach_set`` (through
``compat`` where the fastest path differs by version): no per-vertex Python loop.
"""

import time

from . import compat
from .cache import CacheError, cache_dir, cache_frame_for, get_manifest, log
from .io import ply

# mesh pointer -> key of what is loaded in it (runtime only; cleared on file load/undo)
_loaded = {}
# set while an animation render runs (render_init .. render_complete/cancel)
rendering = False


def forget_all():
    _loaded.clear()


def forget(obj):
    if obj.type == "MESH" and obj.data is not None:
        _loaded.pop(obj.data.as_pointer(), None)


def clear(mesh):
    mesh.clear_geometry()
    mesh.update()


# attribute names an extra PLY property never takes (Blender's own, and the add-on's)
RESERVED_ATTRIBUTES = frozenset(("position", "velocity", "id", "radius", "material_index",
                                 "sharp_face", "sharp_edge", "crease", "normal", "UVMap"))


def extra_attribute_names(frame):
    """The extra PLY properties of ``frame`` that become point attributes."""
    return [name for name, _kind, _v in frame.extras
            if name not in RESERVED_ATTRIBUTES and not name.startswith(".") and len(name) < 64]


def fill_points(mesh, frame):
    """Put a PointFrame into a mesh: vertices only + velocity + id attributes, and one
    POINT attribute per extra scalar property of the file (FLOAT or INT, same name)."""
    mesh.clear_geometry()
    if frame.count:
        mesh.vertices.add(frame.count)
        compat.set_positions(mesh, frame.co)
        if frame.velocity is not None:
            compat.set_point_attribute(mesh, "velocity", "FLOAT_VECTOR", "vector", frame.velocity)
        if frame.ids is not None:
            compat.set_point_attribute(mesh, "id", "INT", "value", frame.ids)
        keep = set(extra_attribute_names(frame))
        for name, kind, values in frame.extras:
            if name in keep:
                compat.set_point_attribute(mesh, name, kind, "value", values)
    mesh.update()


def fill_surface(mesh, frame):
    """Put a MeshFrame into a mesh (triangles, smooth shading, velocity, and the extra
    scalar vertex properties such as ``speed`` as POINT attributes)."""
    mesh.clear_geometry()
    if frame.vertex_count:
        mesh.vertices.add(frame.vertex_count)
        compat.set_positions(mesh, frame.co)
        if frame.triangle_count:
            mesh.loops.add(len(frame.indices))
            compat.set_corner_verts(mesh, frame.indices)
            mesh.polygons.add(frame.triangle_count)
            mesh.polygons.foreach_set("loop_start", frame.loop_start)
            if compat.polygon_sizes_writable():  # Blender < 4.0
                mesh.polygons.foreach_set("loop_total", frame.loop_total)
        if frame.velocity is not None:
            compat.set_point_attribute(mesh, "velocity", "FLOAT_VECTOR", "vector", frame.velocity)
        keep = set(extra_attribute_names(frame))
        for name, kind, values in frame.extras:
            if name in keep:
                compat.set_point_attribute(mesh, name, kind, "value", values)
    mesh.update(calc_edges=True)
    if frame.triangle_count:
        compat.shade_smooth(mesh, frame.triangle_count)


def _shown_nothing(s, mesh):
    clear(mesh)
    s.loaded_frame = 0
    s.loaded_count = 0


def load_into(obj, scene_frame, force=False):
    """Load the cache frame that ``scene_frame`` shows into ``obj`` (frame-handler mode).

    Returns the cache frame shown (None: nothing shown).  Raises CacheError.
    """
    s = obj.flip_cache
    mesh = obj.data
    directory = cache_dir(s)
    m = get_manifest(directory)
    cf = cache_frame_for(s, m, scene_frame)
    step = s.preview_step if (s.use_preview and not rendering and s.display_mode == "POINTS") else 1
    # the serial changes whenever cache.json is re-read (rewritten by a bake): reload then
    key = (directory, m.serial, cf, s.display_mode, step)
    ptr = mesh.as_pointer()
    if not force and _loaded.get(ptr) == key:
        load_whitewater(obj, m, cf)
        return cf
    t0 = time.perf_counter()
    _loaded.pop(ptr, None)
    if cf is None or cf not in m.frames:
        _shown_nothing(s, mesh)
        _loaded[ptr] = key
        load_whitewater(obj, m, None, force)
        return None
    entry = m.frames[cf]
    try:
        if s.display_mode == "SURFACE":
            path = m.mesh_path(cf)
            if path is None:
                raise CacheError("%s: frame %d has no surface mesh (bake with meshing on, or use "
                                 "Points display)" % (m.path, cf))
            fr = ply.read_mesh(path)
            fill_surface(mesh, fr)
            count = fr.vertex_count
        else:
            fr = ply.read_points(m.points_path(cf), step=step, expected_count=entry.count)
            fill_points(mesh, fr)
            count = fr.count
    except ply.PlyError as exc:
        _shown_nothing(s, mesh)
        try:  # the whitewater of the frame still shows
            load_whitewater(obj, m, cf, force)
        except CacheError:
            pass
        raise CacheError(str(exc))
    s.loaded_frame = cf
    s.loaded_count = count
    _loaded[ptr] = key
    log("loaded frame %d of %s into %s (%d points, step %d) in %.3f s"
        % (cf, directory, obj.name, count, step, time.perf_counter() - t0))
    load_whitewater(obj, m, cf, force)
    return cf


def whitewater_children(obj):
    """The spray / foam / bubble child objects of a cache object: {kind: object}."""
    out = {}
    for c in obj.children:
        if c.type == "MESH" and c.data is not None:
            kind = c.flip_cache.whitewater_kind
            if kind != "NONE" and kind not in out:
                out[kind] = c
    return out


WHITEWATER_KINDS = ("SPRAY", "FOAM", "BUBBLE")  # the PLY's type 0, 1, 2


def load_whitewater(obj, m, cf, force=False):
    """Fill the cache object's whitewater children with their type's particles of
    cache frame ``cf`` (frame-handler mode), each with ``velocity``, ``id``, ``life``
    and any other extra property.  Nothing shown: no cache frame, a frame without a
    whitewater file, Whitewater off, or the node loading mode.  Raises CacheError."""
    kids = whitewater_children(obj)
    if not kids:
        return
    s = obj.flip_cache
    step = s.preview_step if (s.use_preview and not rendering) else 1
    path = None
    if s.show_whitewater and s.load_mode == "PYTHON" and cf is not None:
        path = m.whitewater_path(cf)
    key = ("whitewater", m.directory, m.serial, cf, path, step)
    todo = [(k, c) for k, c in kids.items() if force or _loaded.get(c.data.as_pointer()) != key]
    if not todo:
        return
    t0 = time.perf_counter()
    if path is None:
        for _k, c in todo:
            _shown_nothing(c.flip_cache, c.data)
            _loaded[c.data.as_pointer()] = key
        return
    counts = m.whitewater_count(cf)
    try:
        fr = ply.read_whitewater(path, step=step,
                                 expected_count=sum(counts) if counts is not None else None)
    except ply.PlyError as exc:
        for _k, c in kids.items():
            _shown_nothing(c.flip_cache, c.data)
            _loaded.pop(c.data.as_pointer(), None)
        raise CacheError(str(exc))
    for kind, c in todo:
        sub = fr.subset(WHITEWATER_KINDS.index(kind))
        fill_points(c.data, sub)
        c.flip_cache.loaded_frame = cf
        c.flip_cache.loaded_count = sub.count
        _loaded[c.data.as_pointer()] = key
    log("loaded whitewater frame %d of %s into %s (%s) in %.3f s"
        % (cf, m.directory, obj.name,
           ", ".join("%s %d" % (c.name, c.flip_cache.loaded_count) for _k, c in todo),
           time.perf_counter() - t0))
