"""Differences between the Blender versions the add-on supports (3.4 to 5.x).

Every check here tests for the feature (an RNA type, property or socket), never
the version number, so a Blender that back-ports or renames something still
works.  ``tests/blender/test_addon_blender.py`` (CompatTest) pins what each
check answers on each Blender of the test matrix.

| what                       | 3.4            | 4.0 - 4.1       | 4.2 - 4.5              | 5.x                |
|----------------------------|----------------|-----------------|------------------------|--------------------|
| add-on packaging           | bl_info        | bl_info         | extension manifest     | extension manifest |
| group sockets              | ng.inputs/outputs | ng.interface | ng.interface           | ng.interface       |
| mesh positions             | vertices "co"  | "position" attr | "position" attr        | "position" attr    |
| face corners               | loops          | ".corner_vert"  | ".corner_vert"         | ".corner_vert"     |
| polygon sizes              | loop_total     | from loop_start | from loop_start        | from loop_start    |
| Import PLY geometry node   | no             | no              | 4.3+                   | yes                |
| Eevee engine id            | BLENDER_EEVEE  | BLENDER_EEVEE   | BLENDER_EEVEE_NEXT     | BLENDER_EEVEE      |
| material node tree         | use_nodes      | use_nodes       | use_nodes              | always on          |
| Principled transmission    | "Transmission" | "Transmission Weight" | same             | same               |
"""

import array

import bpy


def version_tuple():
    return tuple(bpy.app.version)


def operator_exists(module, name):
    """True when ``bpy.ops.<module>.<name>`` is a registered operator.

    (``hasattr(bpy.ops.wm, "anything")`` is always true: bpy.ops makes stubs on access.)"""
    try:
        getattr(getattr(bpy.ops, module), name).get_rna_type()
        return True
    except (AttributeError, KeyError, RuntimeError):
        return False


def uses_extension_system():
    """True where add-ons install as extensions (blender_manifest.toml, 4.2+)."""
    return operator_exists("extensions", "package_install_files")


def has_import_ply_node():
    """True when this Blender has the Geometry Nodes "Import PLY" node (4.3+)."""
    return hasattr(bpy.types, "GeometryNodeImportPLY")


def has_interface_api():
    """Node groups declare sockets through ``ng.interface`` (4.0+), not ng.inputs."""
    return hasattr(bpy.types, "NodeTreeInterface")


def has_remove_attribute_node():
    return hasattr(bpy.types, "GeometryNodeRemoveAttribute")


def has_set_shade_smooth_node():
    return hasattr(bpy.types, "GeometryNodeSetShadeSmooth")


def ply_import_operator():
    """Blender's own PLY importer: (operator, kind) or (None, None).

    4.0+ has the C++ ``wm.ply_import`` (keeps extra float properties as attributes);
    3.x has the Python ``import_mesh.ply`` add-on (drops them)."""
    if operator_exists("wm", "ply_import"):
        return bpy.ops.wm.ply_import, "wm.ply_import"
    if operator_exists("import_mesh", "ply"):
        return bpy.ops.import_mesh.ply, "import_mesh.ply"
    return None, None


def eevee_engine_id(scene=None):
    """The render engine identifier of Eevee: BLENDER_EEVEE_NEXT in 4.2 - 4.5, else BLENDER_EEVEE."""
    scene = scene or bpy.context.scene
    items = scene.render.bl_rna.properties["engine"].enum_items.keys()
    if not items:  # enum items of a dynamic enum may be empty outside a context
        items = ()
    for name in ("BLENDER_EEVEE_NEXT", "BLENDER_EEVEE"):
        if name in items:
            return name
    # dynamic enum not listed: 4.2 - 4.5 renamed the engine
    return "BLENDER_EEVEE_NEXT" if (4, 2, 0) <= version_tuple() < (5, 0, 0) else "BLENDER_EEVEE"


# -- mesh data ---------------------------------------------------------------

def set_positions(mesh, co):
    """Vertex positions from a flat float buffer.

    Blender 3.5+ stores positions as the "position" attribute: its foreach_set is a
    plain copy, while vertices.foreach_set("co") goes item by item there (0.3 s / 1M)."""
    pos = mesh.attributes.get("position")
    if pos is not None and pos.data_type == "FLOAT_VECTOR":
        pos.data.foreach_set("vector", co)
    else:
        mesh.vertices.foreach_set("co", co)


def set_corner_verts(mesh, indices):
    """Face-corner vertex indices: the ".corner_vert" attribute (4.0+, a plain copy,
    100x faster) or loops "vertex_index"."""
    corner = mesh.attributes.get(".corner_vert")
    if corner is not None and corner.data_type == "INT":
        corner.data.foreach_set("value", indices)
    else:
        mesh.loops.foreach_set("vertex_index", indices)


def polygon_sizes_writable():
    """Blender < 4.0 needs loop_total set; 4.0+ derives it from loop_start."""
    return not bpy.types.MeshPolygon.bl_rna.properties["loop_total"].is_readonly


def shade_smooth(mesh, face_count):
    if hasattr(mesh, "shade_smooth"):  # 4.1+
        mesh.shade_smooth()
    else:
        mesh.polygons.foreach_set("use_smooth", array.array("b", [1]) * face_count)


def set_point_attribute(mesh, name, type_, key, data):
    """(Re)create a POINT attribute and fill it from a flat buffer."""
    attr = mesh.attributes.get(name)
    if attr is not None:
        mesh.attributes.remove(attr)
    attr = mesh.attributes.new(name, type_, "POINT")
    attr.data.foreach_set(key, data)
    return attr


# -- materials and node groups ----------------------------------------------------

def material_node_tree(mat):
    """The material's shader tree; Blender < 5.0 needs use_nodes (5.0 deprecates it: always on)."""
    if mat.node_tree is None:
        mat.use_nodes = True
    return mat.node_tree


def node_input(node, *names):
    """First input socket found under any of ``names`` (sockets renamed across versions)."""
    for n in names:
        sock = node.inputs.get(n)
        if sock is not None:
            return sock
    return None


def new_geometry_group(name):
    """A Geometry Nodes group with one Geometry input and output, usable as a modifier."""
    ng = bpy.data.node_groups.new(name, "GeometryNodeTree")
    if has_interface_api():  # Blender 4.0+
        ng.interface.new_socket(name="Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
        ng.interface.new_socket(name="Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    else:  # Blender 3.x
        ng.inputs.new("NodeSocketGeometry", "Geometry")
        ng.outputs.new("NodeSocketGeometry", "Geometry")
    if hasattr(ng, "is_modifier"):
        ng.is_modifier = True
    return ng



# -- animation -------------------------------------------------------------------

def find_fcurve(id_data, data_path, index=0):
    """The F-curve animating ``data_path`` of an ID, or None.

    Blender < 4.4: ``action.fcurves``; 4.4+ layered actions keep them in the
    channelbag of the ID's action slot (``action.fcurves`` is gone in 5.0)."""
    ad = getattr(id_data, "animation_data", None)
    action = ad.action if ad is not None else None
    if action is None:
        return None
    fcurves = getattr(action, "fcurves", None)
    if fcurves is None or not hasattr(fcurves, "find"):
        fcurves = None
        slot = getattr(ad, "action_slot", None)
        for layer in getattr(action, "layers", ()):
            for strip in layer.strips:
                bag = strip.channelbag(slot) if slot is not None and hasattr(strip, "channelbag") \
                    else None
                if bag is not None:
                    fc = bag.fcurves.find(data_path, index=index)
                    if fc is not None:
                        return fc
        return None
    return fcurves.find(data_path, index=index)


# -- UI ------------------------------------------------------------------------

def has_layout_progress():
    """``UILayout.progress`` (a progress bar widget in a panel) exists in 4.0+."""
    return hasattr(bpy.types.UILayout, "progress")


def ply_node_keeps_id():
    """Blender's PLY reader (the Import PLY node) keeps a vertex property named `id`
    (as a float attribute) in 5.0+; 4.x drops it."""
    return version_tuple() >= (5, 0, 0)
