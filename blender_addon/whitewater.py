"""The whitewater children of a cache object: spray, foam and bubbles.

A cache baked with whitewater (manifest field ``whitewater``) gets three child
point objects, parented to the cache object (so its world offset applies), each
marked by ``obj.flip_cache.whitewater_kind`` and showing only its type's
particles of the frame the cache object shows (its offset, speed and hold):

- frame-handler loading: ``mesh.load_whitewater`` fills each child's mesh (from
  the cache object's update, so the same handlers and render safety apply), with
  the points display group (Mesh to Points, the whitewater radius);
- node loading: each child's own Geometry Nodes tree reads
  ``whitewater/frame_NNNNNN.ply`` (``nodes.build_whitewater_tree``).

Each child gets its default material (material.whitewater_material) only when it
has none; a material the artist gave it is kept.  Children are made at import,
when a bake brings whitewater to an object that had none, and when Whitewater is
turned on; a child the artist deleted is not made again otherwise.
"""

import bpy

from . import mesh as mesh_mod
from . import nodes
from .cache import CacheError
from .material import object_material

KINDS = mesh_mod.WHITEWATER_KINDS  # "SPRAY", "FOAM", "BUBBLE": the PLY's type 0, 1, 2
SUFFIX = {"SPRAY": "Spray", "FOAM": "Foam", "BUBBLE": "Bubbles"}


def children(obj):
    """{kind: child object} of a cache object (only the kinds that exist)."""
    return mesh_mod.whitewater_children(obj)


def ensure_children(obj, m, collection=None):
    """Create the missing children of ``obj`` when its cache ``m`` has whitewater and
    Whitewater is on.  Linked to the cache object's collections (else ``collection``),
    parented with an identity transform: the particles' grid-local coordinates are
    the cache object's.  Returns the children made."""
    if not (m.has_whitewater and obj.flip_cache.show_whitewater):
        return []
    have = children(obj)
    made = []
    for kind in KINDS:
        if kind in have:
            continue
        name = "%s %s" % (obj.name, SUFFIX[kind])
        me = bpy.data.meshes.new(name)
        child = bpy.data.objects.new(name, me)
        child.flip_cache.whitewater_kind = kind
        cols = list(obj.users_collection) or ([collection] if collection is not None else [])
        for c in cols:
            c.objects.link(child)
        child.parent = obj
        child.matrix_parent_inverse.identity()
        made.append(child)
    return made


def configure_children(obj):
    """Modifiers and materials of the children for the cache object's loading mode."""
    s = obj.flip_cache
    for kind, child in children(obj).items():
        object_material(child)  # the default one only when the child has none
        if s.load_mode == "NODES":
            nodes.drop_modifier(child, nodes.POINTS_MOD)
            mesh_mod.clear(child.data)
            mesh_mod.forget(child)
            child.flip_cache.loaded_count = 0
            try:
                nodes.sync_material(child, nodes.sync_whitewater_tree(child, obj))
            except CacheError as exc:
                s.status = str(exc)
        else:
            nodes.drop_modifier(child, nodes.NODES_MOD)
            nodes.set_modifier(child, nodes.POINTS_MOD, nodes.points_group(child))


def sync_node_trees(obj):
    """Node mode: bring the children's trees up to date (settings, path, range)."""
    for child in children(obj).values():
        nodes.sync_whitewater_tree(child, obj)


def sync_materials(obj):
    for child in children(obj).values():
        nodes.sync_material(child)
