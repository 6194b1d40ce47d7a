"""Blender side of the cache: object creation, per-frame loading, node trees.

No per-vertex Python loops: the io readers return flat buffers that go
straight into ``foreach_set``.
"""

import itertools
import os
import time

import bpy

from .io import manifest as mf
from .io import ply

DEBUG = bool(os.environ.get("FLIP_DEBUG"))

POINTS_MOD = "FLIP Points"
NODES_MOD = "FLIP Nodes"
MATERIAL_NAME = "FLIP Water"

# mesh pointer -> key of what is loaded in it (runtime only; cleared on file load/undo)
_loaded = {}
# absolute cache.json path -> (mtime_ns, size, Manifest)
_manifests = {}
_serials = itertools.count(1)
# set while an animation render runs (render_init .. render_complete/cancel)
rendering = False


class CacheError(Exception):
    """A user-facing problem (missing cache, bad manifest, bad PLY)."""


def forget_all():
    _loaded.clear()
    _manifests.clear()


def forget(obj):
    if obj.type == "MESH" and obj.data is not None:
        _loaded.pop(obj.data.as_pointer(), None)


def log(msg):
    if DEBUG:
        print("flip:", msg, flush=True)


# -- capabilities --------------------------------------------------------

def has_import_ply_node():
    """True when this Blender has the Geometry Nodes "Import PLY" node."""
    return hasattr(bpy.types, "GeometryNodeImportPLY")


def has_interface_api():
    return hasattr(bpy.types, "NodeTreeInterface")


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


# -- mesh filling ----------------------------------------------------------

def _clear(mesh):
    mesh.clear_geometry()


def _set_attr(mesh, name, type_, key, data):
    attr = mesh.attributes.get(name)
    if attr is not None:
        mesh.attributes.remove(attr)
    attr = mesh.attributes.new(name, type_, "POINT")
    attr.data.foreach_set(key, data)


def _set_positions(mesh, co):
    # Blender 3.5+ stores positions as the "position" attribute: its foreach_set is a
    # plain copy, while vertices.foreach_set("co") goes item by item there (0.3 s / 1M)
    pos = mesh.attributes.get("position")
    if pos is not None and pos.data_type == "FLOAT_VECTOR":
        pos.data.foreach_set("vector", co)
    else:
        mesh.vertices.foreach_set("co", co)


def fill_points(mesh, frame):
    """Put a PointFrame into a mesh: vertices only + velocity + id attributes."""
    _clear(mesh)
    if frame.count:
        mesh.vertices.add(frame.count)
        _set_positions(mesh, frame.co)
        if frame.velocity is not None:
            _set_attr(mesh, "velocity", "FLOAT_VECTOR", "vector", frame.velocity)
        if frame.ids is not None:
            _set_attr(mesh, "id", "INT", "value", frame.ids)
    mesh.update()


def fill_surface(mesh, frame):
    """Put a MeshFrame into a mesh (triangles, smooth shading, velocity)."""
    _clear(mesh)
    if frame.vertex_count:
        mesh.vertices.add(frame.vertex_count)
        _set_positions(mesh, frame.co)
        if frame.triangle_count:
            mesh.loops.add(len(frame.indices))
            corner = mesh.attributes.get(".corner_vert")  # 4.0+: a plain copy, 100x faster
            if corner is not None and corner.data_type == "INT":
                corner.data.foreach_set("value", frame.indices)
            else:
                mesh.loops.foreach_set("vertex_index", frame.indices)
            mesh.polygons.add(frame.triangle_count)
            mesh.polygons.foreach_set("loop_start", frame.loop_start)
            if not bpy.types.MeshPolygon.bl_rna.properties["loop_total"].is_readonly:
                mesh.polygons.foreach_set("loop_total", frame.loop_total)  # Blender < 4.0
        if frame.velocity is not None:
            _set_attr(mesh, "velocity", "FLOAT_VECTOR", "vector", frame.velocity)
    mesh.update(calc_edges=True)
    if frame.triangle_count:
        if hasattr(mesh, "shade_smooth"):
            mesh.shade_smooth()
        else:
            import array
            mesh.polygons.foreach_set("use_smooth", array.array("b", [1]) * frame.triangle_count)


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
        return cf
    t0 = time.perf_counter()
    _loaded.pop(ptr, None)
    if cf is None or cf not in m.frames:
        _clear(mesh)
        mesh.update()
        s.loaded_frame = 0
        s.loaded_count = 0
        _loaded[ptr] = key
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
        _clear(mesh)
        mesh.update()
        s.loaded_frame = 0
        s.loaded_count = 0
        raise CacheError(str(exc))
    s.loaded_frame = cf
    s.loaded_count = count
    _loaded[ptr] = key
    log("loaded frame %d of %s into %s (%d points, step %d) in %.3f s"
        % (cf, directory, obj.name, count, step, time.perf_counter() - t0))
    return cf


def update_object(obj, scene, force=False):
    """Bring one cache object to the scene's current frame; errors go to ``status``."""
    s = obj.flip_cache
    try:
        if s.load_mode == "NODES":
            sync_node_tree(obj)
            s.status = ""
            return True
        load_into(obj, scene.frame_current, force=force)
        if s.status:
            s.status = ""
        return True
    except CacheError as exc:
        msg = str(exc)
        if s.status != msg:
            s.status = msg
            print("flip: %s: %s" % (obj.name, msg), flush=True)
        return False


def cache_objects(scene=None):
    objs = scene.objects if scene is not None else bpy.data.objects
    return [o for o in objs if o.type == "MESH" and o.flip_cache.is_cache]


def settings_changed(obj, scene=None):
    scene = scene or bpy.context.scene
    if "_flip_building" in obj:
        return
    configure_object(obj)
    if scene is not None:
        update_object(obj, scene, force=True)


# -- material and node trees ------------------------------------------------

def _input(node, *names):
    for n in names:
        sock = node.inputs.get(n)
        if sock is not None:
            return sock
    return None


def water_material():
    mat = bpy.data.materials.get(MATERIAL_NAME)
    if mat is not None:
        return mat
    mat = bpy.data.materials.new(MATERIAL_NAME)
    if mat.node_tree is None:  # Blender < 5.0 (5.0 deprecates use_nodes: always on)
        mat.use_nodes = True
    mat.diffuse_color = (0.2, 0.45, 0.8, 1.0)
    nodes = mat.node_tree.nodes if mat.node_tree is not None else ()
    bsdf = next((n for n in nodes if n.type == "BSDF_PRINCIPLED"), None)
    if bsdf is not None:
        for names, value in (
            (("Base Color",), (0.55, 0.75, 0.95, 1.0)),
            (("Roughness",), 0.05),
            (("IOR",), 1.333),
            (("Transmission Weight", "Transmission"), 1.0),   # 4.0 renamed it
            (("Specular IOR Level", "Specular"), 0.5),
        ):
            sock = _input(bsdf, *names)
            if sock is not None:
                try:
                    sock.default_value = value
                except (TypeError, ValueError):
                    pass
    return mat


def _new_group(name):
    ng = bpy.data.node_groups.new(name, "GeometryNodeTree")
    if has_interface_api():  # Blender 4.0+
        ng.interface.new_socket(name="Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
        ng.interface.new_socket(name="Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    else:  # Blender 3.x
        ng.inputs.new("NodeSocketGeometry", "Geometry")
        ng.outputs.new("NodeSocketGeometry", "Geometry")
    if hasattr(ng, "is_modifier"):
        ng.is_modifier = True
    gi = ng.nodes.new("NodeGroupInput")
    go = ng.nodes.new("NodeGroupOutput")
    gi.location = (-900, 0)
    go.location = (900, 0)
    return ng, gi, go


def _modifier(obj, name, group):
    mod = obj.modifiers.get(name)
    if mod is None:
        mod = obj.modifiers.new(name, "NODES")
    if mod.node_group is not group:
        old = mod.node_group
        mod.node_group = group
        if old is not None and old.users == 0:
            bpy.data.node_groups.remove(old)
    return mod


def _drop_modifier(obj, name):
    mod = obj.modifiers.get(name)
    if mod is not None:
        group = mod.node_group
        obj.modifiers.remove(mod)
        if group is not None and group.users == 0:
            bpy.data.node_groups.remove(group)


def points_group(obj):
    """Group: Mesh to Points (radius) -> Set Material, for frame-handler points mode."""
    mod = obj.modifiers.get(POINTS_MOD)
    ng = mod.node_group if mod is not None else None
    if ng is None or "flip_points" not in ng:
        ng, gi, go = _new_group("FLIP Points " + obj.name)
        ng["flip_points"] = 1
        m2p = ng.nodes.new("GeometryNodeMeshToPoints")
        m2p.name = "Mesh to Points"
        setm = ng.nodes.new("GeometryNodeSetMaterial")
        setm.name = "Set Material"
        ng.links.new(gi.outputs[0], m2p.inputs["Mesh"])
        ng.links.new(m2p.outputs["Points"], setm.inputs["Geometry"])
        ng.links.new(setm.outputs["Geometry"], go.inputs[0])
    ng.nodes["Mesh to Points"].inputs["Radius"].default_value = obj.flip_cache.particle_radius
    ng.nodes["Set Material"].inputs["Material"].default_value = water_material()
    return ng


def _math(ng, op, a=None, b=None, x=0):
    n = ng.nodes.new("ShaderNodeMath")
    n.operation = op
    n.location = (x, 0)
    for i, v in enumerate((a, b)):
        if v is None:
            continue
        if isinstance(v, (int, float)):
            n.inputs[i].default_value = v
        else:
            ng.links.new(v, n.inputs[i])
    return n.outputs[0]


def _compare(ng, op, a, b):
    n = ng.nodes.new("FunctionNodeCompare")
    n.data_type = "FLOAT"
    n.operation = op
    ng.links.new(a, n.inputs[0])
    n.inputs[1].default_value = b
    return n.outputs[0]


def _bool_and(ng, a, b):
    n = ng.nodes.new("FunctionNodeBooleanMath")
    n.operation = "AND"
    ng.links.new(a, n.inputs[0])
    ng.links.new(b, n.inputs[1])
    return n.outputs[0]


def node_path_template(obj, m):
    """Path given to the Import PLY node, with ###### standing for the frame number."""
    s = obj.flip_cache
    kind = "mesh" if s.display_mode == "SURFACE" else "points"
    directory = cache_dir(s)
    return os.path.join(directory, kind, "frame_######.ply")


def build_node_tree(obj):
    """Node-mode tree: Scene Time -> cache frame -> path -> Import PLY -> attributes."""
    if not has_import_ply_node():
        raise CacheError("this Blender has no Geometry Nodes 'Import PLY' node "
                         "(use the frame-handler loading mode)")
    s = obj.flip_cache
    m = object_manifest(obj)
    kind = "mesh" if s.display_mode == "SURFACE" else "points"
    if kind == "mesh" and not m.has_mesh:
        raise CacheError("%s: the cache has no surface meshes" % m.path)
    if not m.standard_names(kind) or not m.contiguous():
        raise CacheError("%s: node mode needs contiguous frames named %s/frame_NNNNNN.ply"
                         % (m.path, kind))
    ng, gi, go = _new_group("FLIP Nodes " + obj.name)
    ng["flip_nodes"] = 1
    t = ng.nodes.new("GeometryNodeInputSceneTime")
    t.location = (-1500, 200)
    # cache frame = 1 + floor((frame - 1 - offset) * speed + eps), clamped to the cache
    x = _math(ng, "SUBTRACT", t.outputs["Frame"], 1.0 + s.frame_offset, -1300)
    x = _math(ng, "MULTIPLY", x, s.speed, -1200)
    x = _math(ng, "ADD", x, 1e-6, -1100)
    x = _math(ng, "FLOOR", x, None, -1000)
    f = _math(ng, "ADD", x, 1.0, -900)
    c = _math(ng, "MINIMUM", f, float(m.last_frame), -800)
    c = _math(ng, "MAXIMUM", c, float(m.first_frame), -700)
    shown = _bool_and(
        ng,
        _compare(ng, "GREATER_EQUAL", f, -1e9 if s.hold_start else m.first_frame - 0.5),
        _compare(ng, "LESS_EQUAL", f, 1e9 if s.hold_end else m.last_frame + 0.5))
    # zero-padded frame number: str(frame + 1000000)[1:7]
    v = _math(ng, "ADD", c, 1000000.0, -600)
    vts = ng.nodes.new("FunctionNodeValueToString")
    vts.inputs["Decimals"].default_value = 0
    ng.links.new(v, vts.inputs["Value"])
    sl = ng.nodes.new("FunctionNodeSliceString")
    sl.inputs["Position"].default_value = 1
    sl.inputs["Length"].default_value = 6
    ng.links.new(vts.outputs["String"], sl.inputs["String"])
    rep = ng.nodes.new("FunctionNodeReplaceString")
    rep.name = "Path"
    rep.inputs["String"].default_value = node_path_template(obj, m)
    rep.inputs["Find"].default_value = "######"
    ng.links.new(sl.outputs["String"], rep.inputs["Replace"])
    imp = ng.nodes.new("GeometryNodeImportPLY")
    imp.name = "Import PLY"
    ng.links.new(rep.outputs["String"], imp.inputs["Path"])
    geo = imp.outputs[0]
    # velocity (FLOAT_VECTOR) from the vx vy vz float attributes, id as INT
    comb = ng.nodes.new("ShaderNodeCombineXYZ")
    for i, name in enumerate(("vx", "vy", "vz")):
        na = ng.nodes.new("GeometryNodeInputNamedAttribute")
        na.data_type = "FLOAT"
        na.inputs["Name"].default_value = name
        ng.links.new(na.outputs["Attribute"], comb.inputs[i])
    st = ng.nodes.new("GeometryNodeStoreNamedAttribute")
    st.data_type = "FLOAT_VECTOR"
    st.domain = "POINT"
    st.inputs["Name"].default_value = "velocity"
    ng.links.new(geo, st.inputs["Geometry"])
    ng.links.new(comb.outputs[0], st.inputs["Value"])
    geo = st.outputs["Geometry"]
    if kind == "points":
        # Blender's PLY reader drops the uint `id` property; the cache format stores
        # particles in id order with ids 0..count-1, so the id is the point index
        na = ng.nodes.new("GeometryNodeInputIndex")
        sti = ng.nodes.new("GeometryNodeStoreNamedAttribute")
        sti.data_type = "INT"
        sti.domain = "POINT"
        sti.inputs["Name"].default_value = "id"
        ng.links.new(geo, sti.inputs["Geometry"])
        ng.links.new(na.outputs[0], sti.inputs["Value"])
        geo = sti.outputs["Geometry"]
    if hasattr(bpy.types, "GeometryNodeRemoveAttribute"):
        for name in ("vx", "vy", "vz", "nx", "ny", "nz"):
            rm = ng.nodes.new("GeometryNodeRemoveAttribute")
            rm.inputs["Name"].default_value = name
            ng.links.new(geo, rm.inputs["Geometry"])
            geo = rm.outputs["Geometry"]
    if kind == "points":
        if s.use_preview and s.preview_step > 1:
            # preview: in the viewport keep every k-th point (renders keep all)
            idx = ng.nodes.new("GeometryNodeInputIndex")
            mod = _math(ng, "FLOORED_MODULO", idx.outputs[0], float(s.preview_step), 0)
            drop = _compare(ng, "GREATER_THAN", mod, 0.5)
            isv = ng.nodes.new("GeometryNodeIsViewport")
            sel = _bool_and(ng, drop, isv.outputs[0])
            dg = ng.nodes.new("GeometryNodeDeleteGeometry")
            dg.domain = "POINT"
            ng.links.new(geo, dg.inputs["Geometry"])
            ng.links.new(sel, dg.inputs["Selection"])
            geo = dg.outputs["Geometry"]
        m2p = ng.nodes.new("GeometryNodeMeshToPoints")
        m2p.inputs["Radius"].default_value = s.particle_radius
        ng.links.new(geo, m2p.inputs["Mesh"])
        geo = m2p.outputs["Points"]
    else:
        if hasattr(bpy.types, "GeometryNodeSetShadeSmooth"):
            sm = ng.nodes.new("GeometryNodeSetShadeSmooth")
            ng.links.new(geo, sm.inputs["Geometry"])
            geo = sm.outputs["Geometry"]
    sw = ng.nodes.new("GeometryNodeSwitch")
    sw.input_type = "GEOMETRY"
    ng.links.new(shown, sw.inputs["Switch"])
    ng.links.new(geo, sw.inputs["True"])
    setm = ng.nodes.new("GeometryNodeSetMaterial")
    setm.inputs["Material"].default_value = water_material()
    ng.links.new(sw.outputs[0], setm.inputs["Geometry"])
    ng.links.new(setm.outputs["Geometry"], go.inputs[0])
    ng["flip_key"] = node_key(obj, m)
    return ng


def node_key(obj, m):
    s = obj.flip_cache
    return repr((cache_dir(s), s.display_mode, s.frame_offset, round(s.speed, 6), s.hold_start,
                 s.hold_end, s.use_preview, s.preview_step, round(s.particle_radius, 9),
                 m.first_frame, m.last_frame))


def sync_node_tree(obj):
    """(Re)build the node-mode tree when settings, the path or the cache range changed."""
    m = object_manifest(obj)
    mod = obj.modifiers.get(NODES_MOD)
    ng = mod.node_group if mod is not None else None
    if ng is not None and ng.get("flip_key") == node_key(obj, m):
        return ng
    ng = build_node_tree(obj)
    _modifier(obj, NODES_MOD, ng)
    obj.flip_cache.loaded_frame = 0
    return ng


def configure_object(obj):
    """Set modifiers and materials for the object's display and loading modes."""
    s = obj.flip_cache
    mesh = obj.data
    mat = water_material()
    if s.load_mode == "NODES":
        _drop_modifier(obj, POINTS_MOD)
        _clear(mesh)
        mesh.update()
        forget(obj)
        try:
            sync_node_tree(obj)
        except CacheError as exc:
            s.status = str(exc)
        return
    _drop_modifier(obj, NODES_MOD)
    if s.display_mode == "POINTS":
        _modifier(obj, POINTS_MOD, points_group(obj))
    else:
        _drop_modifier(obj, POINTS_MOD)
    if mat.name not in [m.name for m in mesh.materials if m is not None]:
        mesh.materials.clear()
        mesh.materials.append(mat)


def create_object(context, directory, display_mode="POINTS", load_mode="PYTHON", frame_offset=0,
                  speed=1.0, hold_start=True, hold_end=True, use_preview=False, preview_step=10,
                  set_scene_range=False, name=None):
    """Create the cache object (raises CacheError); loads the current frame."""
    directory = os.path.abspath(directory)
    m = get_manifest(directory)
    if not m.frames:
        raise CacheError("%s: the cache lists no finished frame yet" % m.path)
    if display_mode == "SURFACE" and not m.has_mesh:
        raise CacheError("%s: the cache has no surface meshes (bake with meshing on, or import as "
                         "Points)" % m.path)
    if load_mode == "NODES" and not has_import_ply_node():
        raise CacheError("Geometry Nodes loading needs the 'Import PLY' node (Blender 4.5+)")
    name = name or ("FLIP " + os.path.basename(os.path.normpath(directory)))
    mesh = bpy.data.meshes.new(name)
    obj = bpy.data.objects.new(name, mesh)
    obj["_flip_building"] = 1
    s = obj.flip_cache
    s.is_cache = True
    s.cache_dir = to_stored_path(directory)
    s.cache_dir_abs = directory
    s.display_mode = display_mode
    s.load_mode = load_mode
    s.frame_offset = frame_offset
    s.speed = speed
    s.hold_start = hold_start
    s.hold_end = hold_end
    s.use_preview = use_preview
    s.preview_step = preview_step
    s.particle_radius = m.particle_radius
    del obj["_flip_building"]
    context.collection.objects.link(obj)
    scene = context.scene
    if set_scene_range:
        scene.render.fps = max(1, int(round(m.fps)))
        scene.render.fps_base = scene.render.fps / m.fps
        scene.frame_start = 1 + frame_offset
        scene.frame_end = 1 + frame_offset + int((m.frame_end - 1) / max(speed, 1e-6))
    configure_object(obj)
    try:
        if load_mode == "NODES":
            sync_node_tree(obj)
        else:
            load_into(obj, scene.frame_current, force=True)
    except CacheError:
        bpy.data.objects.remove(obj)
        if mesh.users == 0:
            bpy.data.meshes.remove(mesh)
        raise
    return obj


def check_files(m, kind="points"):
    """Header + size check of every listed frame: list of error strings."""
    errors = []
    for n in m.frame_numbers:
        e = m.frames[n]
        path = m.points_path(n) if kind == "points" else m.mesh_path(n)
        if path is None:
            continue
        try:
            with open(path, "rb") as f:
                head = f.read(4096)
                size = os.fstat(f.fileno()).st_size
            h = ply.parse_header(head, path)
            v = h.element("vertex")
            if kind == "points":
                if v is None or v.has_lists:
                    raise ply.PlyError("%s: no fixed-size vertex element" % path)
                need = h.length + v.record_size * v.count
                if size < need:
                    raise ply.PlyError("%s: truncated PLY: %d bytes, %d needed" % (path, size, need))
                if size > need:
                    raise ply.PlyError("%s: PLY vertex count disagrees with the file size" % path)
                if v.count != e.count:
                    raise ply.PlyError("%s: has %d vertices but cache.json lists count %d"
                                       % (path, v.count, e.count))
        except FileNotFoundError:
            errors.append("%s: file not found" % path)
        except (OSError, ply.PlyError) as exc:
            errors.append(str(exc))
    return errors
