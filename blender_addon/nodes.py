"""Geometry Nodes groups of a cache object.

- the points display (frame-handler mode): Mesh to Points (radius) -> Set Material;
- the node loading mode: Scene Time -> cache frame -> zero-padded path -> Import PLY
  -> velocity / id attributes -> Mesh to Points or smooth surface -> Set Material,
  so that no Python runs per frame.  Needs the Import PLY node (``compat``);
- the same for a whitewater child: whitewater/frame_NNNNNN.ply -> the child's type
  only -> velocity (id where the importer keeps it) -> Mesh to Points -> Set Material.
"""

import os

import bpy

from . import compat
from .cache import CacheError, cache_dir, object_manifest
from .io import ply
from .material import object_material

POINTS_MOD = "FLIP Points"
NODES_MOD = "FLIP Nodes"


def new_group(name):
    ng = compat.new_geometry_group(name)
    gi = ng.nodes.new("NodeGroupInput")
    go = ng.nodes.new("NodeGroupOutput")
    gi.location = (-900, 0)
    go.location = (900, 0)
    return ng, gi, go


def set_modifier(obj, name, group):
    mod = obj.modifiers.get(name)
    if mod is None:
        mod = obj.modifiers.new(name, "NODES")
    if mod.node_group is not group:
        old = mod.node_group
        mod.node_group = group
        if old is not None and old.users == 0:
            bpy.data.node_groups.remove(old)
    return mod


def drop_modifier(obj, name):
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
        ng, gi, go = new_group("FLIP Points " + obj.name)
        ng["flip_points"] = 1
        m2p = ng.nodes.new("GeometryNodeMeshToPoints")
        m2p.name = "Mesh to Points"
        setm = ng.nodes.new("GeometryNodeSetMaterial")
        setm.name = "Set Material"
        ng.links.new(gi.outputs[0], m2p.inputs["Mesh"])
        ng.links.new(m2p.outputs["Points"], setm.inputs["Geometry"])
        ng.links.new(setm.outputs["Geometry"], go.inputs[0])
    ng.nodes["Mesh to Points"].inputs["Radius"].default_value = display_radius(obj)
    sync_material(obj, ng)
    return ng


def whitewater_parent(obj):
    """The cache object a whitewater child belongs to (None for any other object)."""
    if obj.flip_cache.whitewater_kind == "NONE":
        return None
    p = obj.parent
    if p is not None and p.type == "MESH" and p.flip_cache.is_cache:
        return p
    return None


def display_radius(obj):
    """Sphere radius of the object's points: the cache's particle radius, or for a
    whitewater child its cache object's whitewater radius."""
    p = whitewater_parent(obj)
    if p is not None:
        return p.flip_cache.whitewater_radius
    return obj.flip_cache.particle_radius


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


def _frame_import(ng, s, m, template):
    """Scene Time -> the cache frame ``s`` (a cache object's settings) shows -> the
    zero-padded path -> Import PLY.  Returns (imported geometry, shown): ``shown`` is
    False before / after the cache when the first / last frame is not held."""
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
    rep.inputs["String"].default_value = template
    rep.inputs["Find"].default_value = "######"
    ng.links.new(sl.outputs["String"], rep.inputs["Replace"])
    imp = ng.nodes.new("GeometryNodeImportPLY")
    imp.name = "Import PLY"
    ng.links.new(rep.outputs["String"], imp.inputs["Path"])
    return imp.outputs[0], shown


def _velocity_from_vxyz(ng, geo):
    """velocity (FLOAT_VECTOR) from the vx vy vz float attributes the importer made."""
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
    return st.outputs["Geometry"]


def _store_as_int(ng, geo, name):
    """The importer's float attribute ``name`` stored again as INT (same name)."""
    na = ng.nodes.new("GeometryNodeInputNamedAttribute")
    na.data_type = "FLOAT"
    na.inputs["Name"].default_value = name
    st = ng.nodes.new("GeometryNodeStoreNamedAttribute")
    st.data_type = "INT"
    st.domain = "POINT"
    st.inputs["Name"].default_value = name
    ng.links.new(geo, st.inputs["Geometry"])
    ng.links.new(na.outputs["Attribute"], st.inputs["Value"])
    return st.outputs["Geometry"]


def _remove_attributes(ng, geo, names):
    if compat.has_remove_attribute_node():
        for name in names:
            rm = ng.nodes.new("GeometryNodeRemoveAttribute")
            rm.inputs["Name"].default_value = name
            ng.links.new(geo, rm.inputs["Geometry"])
            geo = rm.outputs["Geometry"]
    return geo


def _preview(ng, s, geo):
    """Preview: in the viewport keep every k-th point (renders keep all)."""
    if not (s.use_preview and s.preview_step > 1):
        return geo
    idx = ng.nodes.new("GeometryNodeInputIndex")
    mod = _math(ng, "FLOORED_MODULO", idx.outputs[0], float(s.preview_step), 0)
    drop = _compare(ng, "GREATER_THAN", mod, 0.5)
    isv = ng.nodes.new("GeometryNodeIsViewport")
    sel = _bool_and(ng, drop, isv.outputs[0])
    dg = ng.nodes.new("GeometryNodeDeleteGeometry")
    dg.domain = "POINT"
    ng.links.new(geo, dg.inputs["Geometry"])
    ng.links.new(sel, dg.inputs["Selection"])
    return dg.outputs["Geometry"]


def _finish(ng, go, geo, shown, obj):
    """Switch (nothing when not shown) -> Set Material (the object's own) -> output."""
    sw = ng.nodes.new("GeometryNodeSwitch")
    sw.input_type = "GEOMETRY"
    if isinstance(shown, bool):
        sw.inputs["Switch"].default_value = shown
    else:
        ng.links.new(shown, sw.inputs["Switch"])
    ng.links.new(geo, sw.inputs["True"])
    setm = ng.nodes.new("GeometryNodeSetMaterial")
    setm.name = "Set Material"
    setm.inputs["Material"].default_value = object_material(obj)
    ng.links.new(sw.outputs[0], setm.inputs["Geometry"])
    ng.links.new(setm.outputs["Geometry"], go.inputs[0])


def points_extras(m):
    """(name, kind) of the extra vertex properties of the cache's first points file
    (speed, vorticity, age, source, ...): what node mode turns into attributes."""
    if not m.frame_numbers:
        return ()
    path = m.points_path(m.first_frame)
    try:
        with open(path, "rb") as f:
            head = f.read(4096)
        vert = ply.parse_header(head, path).element("vertex")
    except (OSError, ply.PlyError):
        return ()
    if vert is None:
        return ()
    return tuple((p.name, "FLOAT" if p.code in ("f", "d") else "INT") for p in vert.properties
                 if p.name not in ply.CORE_PROPERTIES and not p.is_list)


def build_node_tree(obj):
    """Node-mode tree: Scene Time -> cache frame -> path -> Import PLY -> attributes."""
    if not compat.has_import_ply_node():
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
    ng, gi, go = new_group("FLIP Nodes " + obj.name)
    ng["flip_nodes"] = 1
    geo, shown = _frame_import(ng, s, m, node_path_template(obj, m))
    geo = _velocity_from_vxyz(ng, geo)
    if kind == "points":
        # Blender's PLY reader drops the uint `id` property (4.x; 5.x reads it as a
        # float); the cache format stores particles in id order with ids
        # 0..count-1, so the id is the point index
        na = ng.nodes.new("GeometryNodeInputIndex")
        sti = ng.nodes.new("GeometryNodeStoreNamedAttribute")
        sti.data_type = "INT"
        sti.domain = "POINT"
        sti.inputs["Name"].default_value = "id"
        ng.links.new(geo, sti.inputs["Geometry"])
        ng.links.new(na.outputs[0], sti.inputs["Value"])
        geo = sti.outputs["Geometry"]
        # extra properties (speed, vorticity, age, source, ...) arrive as float
        # attributes of their own names; the integer ones are stored as INT again
        for name, akind in points_extras(m):
            if akind == "INT" and name not in ("type", "id"):
                geo = _store_as_int(ng, geo, name)
    geo = _remove_attributes(ng, geo, ("vx", "vy", "vz", "nx", "ny", "nz"))
    if kind == "points":
        geo = _preview(ng, s, geo)
        m2p = ng.nodes.new("GeometryNodeMeshToPoints")
        m2p.inputs["Radius"].default_value = s.particle_radius
        ng.links.new(geo, m2p.inputs["Mesh"])
        geo = m2p.outputs["Points"]
    else:
        if compat.has_set_shade_smooth_node():
            sm = ng.nodes.new("GeometryNodeSetShadeSmooth")
            ng.links.new(geo, sm.inputs["Geometry"])
            geo = sm.outputs["Geometry"]
    _finish(ng, go, geo, shown, obj)
    ng["flip_key"] = node_key(obj, m)
    return ng


def node_key(obj, m):
    s = obj.flip_cache
    return repr((cache_dir(s), s.display_mode, s.frame_offset, round(s.speed, 6), s.hold_start,
                 s.hold_end, s.use_preview, s.preview_step, round(s.particle_radius, 9),
                 m.first_frame, m.last_frame, points_extras(m)))


WHITEWATER_KINDS = ("SPRAY", "FOAM", "BUBBLE")  # the PLY's `type` 0, 1, 2


def build_whitewater_tree(child, parent):
    """Node-mode tree of a whitewater child: the frame its cache object shows (the
    parent's offset, speed, hold) -> whitewater/frame_NNNNNN.ply -> this child's type
    only -> velocity, life (and id where Blender's importer keeps it: 5.0+) -> Mesh to
    Points (the whitewater radius) -> Set Material (the child's own)."""
    s = parent.flip_cache
    m = object_manifest(parent)
    ng, gi, go = new_group("FLIP Nodes " + child.name)
    ng["flip_nodes"] = 1
    if not (s.show_whitewater and m.has_whitewater and m.frame_numbers
            and m.standard_names("whitewater") and m.contiguous()):
        # nothing to show (Whitewater off, none in this cache, or non-standard names)
        _finish(ng, go, gi.outputs[0], False, child)
        ng["flip_key"] = whitewater_node_key(child, parent, m)
        return ng
    template = os.path.join(cache_dir(s), "whitewater", "frame_######.ply")
    geo, shown = _frame_import(ng, s, m, template)
    # keep this child's type: delete the points whose `type` differs
    na = ng.nodes.new("GeometryNodeInputNamedAttribute")
    na.data_type = "FLOAT"
    na.inputs["Name"].default_value = "type"
    t = float(WHITEWATER_KINDS.index(child.flip_cache.whitewater_kind))
    diff = _math(ng, "ABSOLUTE", _math(ng, "SUBTRACT", na.outputs["Attribute"], t), None)
    other = _compare(ng, "GREATER_THAN", diff, 0.5)
    dg = ng.nodes.new("GeometryNodeDeleteGeometry")
    dg.domain = "POINT"
    ng.links.new(geo, dg.inputs["Geometry"])
    ng.links.new(other, dg.inputs["Selection"])
    geo = _velocity_from_vxyz(ng, dg.outputs["Geometry"])
    if compat.ply_node_keeps_id():
        geo = _store_as_int(ng, geo, "id")  # exact below 2**24 (a float on the way)
    geo = _remove_attributes(ng, geo, ("vx", "vy", "vz", "type"))
    geo = _preview(ng, s, geo)
    m2p = ng.nodes.new("GeometryNodeMeshToPoints")
    m2p.inputs["Radius"].default_value = s.whitewater_radius
    ng.links.new(geo, m2p.inputs["Mesh"])
    _finish(ng, go, m2p.outputs["Points"], shown, child)
    ng["flip_key"] = whitewater_node_key(child, parent, m)
    return ng


def whitewater_node_key(child, parent, m):
    s = parent.flip_cache
    return repr((node_key(parent, m), child.flip_cache.whitewater_kind, s.show_whitewater,
                 round(s.whitewater_radius, 9), m.has_whitewater, m.standard_names("whitewater")))


def sync_whitewater_tree(child, parent):
    """(Re)build a whitewater child's node-mode tree when its cache object's settings,
    path or range changed."""
    m = object_manifest(parent)
    mod = child.modifiers.get(NODES_MOD)
    ng = mod.node_group if mod is not None else None
    if ng is not None and ng.get("flip_key") == whitewater_node_key(child, parent, m):
        return ng
    ng = build_whitewater_tree(child, parent)
    set_modifier(child, NODES_MOD, ng)
    child.flip_cache.loaded_frame = 0
    return ng


def sync_node_tree(obj):
    """(Re)build the node-mode tree when settings, the path or the cache range changed."""
    m = object_manifest(obj)
    mod = obj.modifiers.get(NODES_MOD)
    ng = mod.node_group if mod is not None else None
    if ng is not None and ng.get("flip_key") == node_key(obj, m):
        return ng
    ng = build_node_tree(obj)
    set_modifier(obj, NODES_MOD, ng)
    obj.flip_cache.loaded_frame = 0
    return ng


def sync_material(obj, ng=None):
    """Point the group's Set Material at the object's own material (the artist's)."""
    if ng is None:
        for name in (POINTS_MOD, NODES_MOD):
            mod = obj.modifiers.get(name)
            if mod is not None and mod.node_group is not None:
                ng = mod.node_group
                break
    if ng is None:
        return
    node = ng.nodes.get("Set Material")
    if node is None:
        return
    mat = object_material(obj)
    sock = node.inputs["Material"]
    if sock.default_value != mat:
        sock.default_value = mat
