"""The water material a cache object gets when it has none (Principled BSDF, clear),
the whitewater materials its spray / foam / bubble children get when they have none
(white, scattering), and the material an object shows (its own first slot, kept as
the artist set it)."""

import bpy

from . import compat

MATERIAL_NAME = "FLIP Water"


def water_material():
    mat = bpy.data.materials.get(MATERIAL_NAME)
    if mat is not None:
        return mat
    mat = bpy.data.materials.new(MATERIAL_NAME)
    mat.diffuse_color = (0.2, 0.45, 0.8, 1.0)
    tree = compat.material_node_tree(mat)
    nodes = tree.nodes if tree is not None else ()
    bsdf = next((n for n in nodes if n.type == "BSDF_PRINCIPLED"), None)
    if bsdf is not None:
        for names, value in (
            (("Base Color",), (0.55, 0.75, 0.95, 1.0)),
            (("Roughness",), 0.05),
            (("IOR",), 1.333),
            (("Transmission Weight", "Transmission"), 1.0),   # 4.0 renamed it
            (("Specular IOR Level", "Specular"), 0.5),        # 4.0 renamed it
        ):
            sock = compat.node_input(bsdf, *names)
            if sock is not None:
                try:
                    sock.default_value = value
                except (TypeError, ValueError):
                    pass
    return mat


# whitewater kind -> (material name, base colour, roughness, subsurface, transmission,
# emission strength): white and milky (subsurface scattering); a faint white emission
# keeps foam white in shadow; bubbles partly clear
WHITEWATER_MATERIALS = {
    "SPRAY": ("FLIP Spray", (0.95, 0.97, 1.0, 1.0), 0.3, 0.6, 0.0, 0.15),
    "FOAM": ("FLIP Foam", (1.0, 1.0, 1.0, 1.0), 0.7, 1.0, 0.0, 0.2),
    "BUBBLE": ("FLIP Bubbles", (0.9, 0.95, 1.0, 1.0), 0.15, 0.5, 0.4, 0.1),
}


def _set(bsdf, names, value):
    sock = compat.node_input(bsdf, *names)
    if sock is None:
        return
    try:
        sock.default_value = value
    except (TypeError, ValueError):
        try:  # a colour socket given a scalar (or the reverse) across versions
            sock.default_value = value if not isinstance(value, float) else (value,) * 4
        except (TypeError, ValueError):
            pass


def whitewater_material(kind):
    """The default material of a whitewater child ("SPRAY", "FOAM", "BUBBLE"): a
    Principled BSDF, white, with subsurface scattering and a faint emission (Cycles
    and Eevee, 3.4 to 5.x; sockets found under each version's names)."""
    name, color, rough, sss, trans, emit = WHITEWATER_MATERIALS[kind]
    mat = bpy.data.materials.get(name)
    if mat is not None:
        return mat
    mat = bpy.data.materials.new(name)
    mat.diffuse_color = color  # the viewport's solid colour
    tree = compat.material_node_tree(mat)
    nodes = tree.nodes if tree is not None else ()
    bsdf = next((n for n in nodes if n.type == "BSDF_PRINCIPLED"), None)
    if bsdf is not None:
        _set(bsdf, ("Base Color",), color)
        _set(bsdf, ("Roughness",), rough)
        _set(bsdf, ("Subsurface Weight", "Subsurface"), sss)       # 4.0 renamed it
        _set(bsdf, ("Subsurface Color",), color)                    # 3.x only
        _set(bsdf, ("Transmission Weight", "Transmission"), trans)  # 4.0 renamed it
        _set(bsdf, ("IOR",), 1.333)
        _set(bsdf, ("Emission Color", "Emission"), (1.0, 1.0, 1.0, 1.0))  # 4.0 renamed it
        _set(bsdf, ("Emission Strength",), emit)
    return mat


def default_material(obj):
    """The material an object of the add-on gets when it has none."""
    kind = obj.flip_cache.whitewater_kind if hasattr(obj, "flip_cache") else "NONE"
    if kind in WHITEWATER_MATERIALS:
        return whitewater_material(kind)
    return water_material()


def object_material(obj):
    """The material the object renders with: its first filled slot, else the default
    material (water, or the whitewater child's own; only then assigned to the object's
    mesh)."""
    for slot in obj.material_slots:
        if slot.material is not None:
            return slot.material
    mesh = obj.data
    mat = default_material(obj)
    if mesh is not None and hasattr(mesh, "materials"):
        if len(mesh.materials) and mesh.materials[0] is None:
            mesh.materials[0] = mat
        elif not len(mesh.materials):
            mesh.materials.append(mat)
    return mat
