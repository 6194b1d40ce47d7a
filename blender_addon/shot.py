"""The Blender side of a shot: objects with a physics role into ``io.shot`` values.

What the engine sees of an object is its evaluated mesh (modifiers applied,
through the depsgraph) in world space; the domain is its object's world
bounding box.  An obstacle that moves over the shot is its mesh in its own
frame plus its world matrix over time (motion.py).  Mesh data leaves Blender
through ``foreach_get`` into flat buffers (numpy when it is there, C iterators
otherwise): no per-vertex loop.
"""

import array
import itertools
import operator
import os

import bpy
from mathutils import Vector

from . import compat
from . import motion as motion_mod
from .io import shot as shot_io
from .io import stl

try:
    import numpy as np
except ImportError:  # Debian's Blender 3.4 has none
    np = None


def role_objects(scene, role):
    return sorted((o for o in scene.objects if o.type == "MESH"
                   and o.flip_physics.role == role), key=lambda o: o.name)


def find_domain(context, name=""):
    """The domain to bake: the named one, the active object when it is a domain, else
    the scene's only domain.  Raises ShotError."""
    scene = context.scene
    if name:
        obj = scene.objects.get(name)
        if obj is None or obj.type != "MESH" or obj.flip_physics.role != "DOMAIN":
            raise shot_io.ShotError("%s is not a FLIP domain of this scene" % name)
        return obj
    obj = getattr(context, "object", None)
    if obj is not None and obj.type == "MESH" and obj.flip_physics.role == "DOMAIN" \
            and obj.name in scene.objects:
        return obj
    domains = role_objects(scene, "DOMAIN")
    if not domains:
        raise shot_io.ShotError("the scene has no FLIP domain: give a mesh the Domain role "
                                "(Physics properties > FLIP Fluid)")
    if len(domains) > 1:
        raise shot_io.ShotError("the scene has %d FLIP domains (%s): make the one to bake "
                                "active" % (len(domains), ", ".join(d.name for d in domains)))
    return domains[0]


def world_mesh(obj, depsgraph):
    """(vertex coords, triangle corner indices) of the evaluated mesh in world space."""
    return mesh_data(obj, depsgraph, obj.matrix_world)


def mesh_data(obj, depsgraph, matrix):
    """(vertex coords, triangle corner indices) of the evaluated mesh under ``matrix``
    (4 x 4): the world matrix, or a moving obstacle's stretch (its own frame)."""
    ev = obj.evaluated_get(depsgraph)
    me = bpy.data.meshes.new_from_object(ev, preserve_all_data_layers=False,
                                         depsgraph=depsgraph)
    try:
        me.transform(matrix)
        me.calc_loop_triangles()
        nv = len(me.vertices)
        co = array.array("f", bytes(12 * nv))
        me.vertices.foreach_get("co", co)
        nt = len(me.loop_triangles)
        tris = array.array("i", bytes(12 * nt))
        me.loop_triangles.foreach_get("vertices", tris)
    finally:
        bpy.data.meshes.remove(me)
    if matrix.determinant() < 0 and nt:
        # a mirrored object: its transform turned the faces inward; swap two corners
        tris[1::3], tris[2::3] = tris[2::3], tris[1::3]
    return co, tris


def corners_of(co, tris):
    """Flat triangle corners (9 floats per triangle) from vertices and indices."""
    if not len(tris):
        return array.array("f")
    if np is not None:
        c = np.frombuffer(co, dtype=np.float32).reshape(-1, 3)
        i = np.frombuffer(tris, dtype=np.int32)
        return array.array("f", c[i].tobytes())
    pts = list(zip(co[0::3], co[1::3], co[2::3]))
    picked = operator.itemgetter(*tris)(pts)
    if len(tris) == 1:
        picked = (picked,)
    return array.array("f", itertools.chain.from_iterable(picked))


def bounds(co):
    if not len(co):
        return None
    return ((min(co[0::3]), min(co[1::3]), min(co[2::3])),
            (max(co[0::3]), max(co[1::3]), max(co[2::3])))


def bounds_of_object(obj):
    """World bounds of an object's (evaluated) bounding box: cheap, for the panel."""
    mw = obj.matrix_world
    pts = [mw @ Vector(c) for c in obj.bound_box]
    return (tuple(min(p[a] for p in pts) for a in range(3)),
            tuple(max(p[a] for p in pts) for a in range(3)))


def box_if_aligned(co, tris, bbox, tol=1e-6):
    """The bounds when the mesh is an axis-aligned box (8 corners, closed), else None."""
    if bbox is None or len(co) != 24 or len(tris) < 36:
        return None
    (x0, y0, z0), (x1, y1, z1) = bbox
    span = max(x1 - x0, y1 - y0, z1 - z0, 1e-9)
    e = tol * span

    def side(v, lo, hi):
        return 0 if abs(v - lo) <= e else (1 if abs(v - hi) <= e else None)

    seen = set()
    for k in range(8):
        key = (side(co[3 * k], x0, x1), side(co[3 * k + 1], y0, y1), side(co[3 * k + 2], z0, z1))
        if None in key:
            return None
        seen.add(key)
    if len(seen) != 8:
        return None
    vol = stl.signed_volume(corners_of(co, tris))
    box_vol = (x1 - x0) * (y1 - y0) * (z1 - z0)
    if abs(abs(vol) - box_vol) > 1e-4 * box_vol:
        return None
    return bbox


def keyed_discharge(obj, scene, frame_start, frames):
    """One discharge per bake frame when ``flip_physics.discharge`` is animated, else None."""
    fc = compat.find_fcurve(obj, "flip_physics.discharge")
    if fc is None:
        return None
    return [fc.evaluate(frame_start + k) for k in range(frames)]


def frame_range(scene, dom):
    """(first scene frame, frames, fps) of the bake: the scene's unless the domain overrides."""
    s = dom.flip_physics
    fps = s.fps if s.fps > 0 else scene.render.fps / scene.render.fps_base
    frames = s.frames if s.frames > 0 else scene.frame_end - scene.frame_start + 1
    return scene.frame_start, max(frames, 1), fps


def domain_settings(context, dom, bbox):
    scene = context.scene
    s = dom.flip_physics
    first, frames, fps = frame_range(scene, dom)
    gravity = tuple(scene.gravity) if scene.use_gravity else (0.0, 0.0, 0.0)
    open_faces = [f for f in shot_io.FACES if getattr(s, "open_" + f)]
    return shot_io.DomainSettings(
        bbox, resolution=s.resolution, particles_per_cell=int(s.particles_per_cell),
        flip_ratio=s.flip_ratio, cfl=s.cfl, gravity=gravity,
        open_faces=open_faces, use_mesh=s.use_mesh, mesh_resolution=s.mesh_resolution,
        mesh_smoothing=s.mesh_smoothing, fps=fps, frames=frames,
        checkpoint_every=s.checkpoint_every, use_whitewater=s.use_whitewater,
        whitewater_max_particles=s.whitewater_max_particles, whitewater=whitewater_settings(s))


def whitewater_settings(s):
    """The domain's whitewater settings other than max particles, as io/shot.py takes
    them ({name: value}, a (min, max) pair for a range)."""
    out = {}
    for field, default in shot_io.WHITEWATER_DEFAULTS.items():
        if field == "max_particles":
            continue
        if isinstance(default, tuple):
            out[field] = (getattr(s, "whitewater_%s_min" % field),
                          getattr(s, "whitewater_%s_max" % field))
        else:
            out[field] = getattr(s, "whitewater_" + field)
    return out


def gather(context, dom):
    """(DomainSettings, [ShotObject], warnings) of the domain's scene, every object as
    it is at the bake's first frame (the scene's frame is put back afterwards)."""
    scene = context.scene
    first = frame_range(scene, dom)[0]
    keep = (scene.frame_current, scene.frame_subframe)
    if keep == (first, 0.0):
        return _gather(context, dom)
    try:
        with motion_mod.frames_stepped(scene):
            scene.frame_set(first)
            return _gather(context, dom)
    finally:
        # outside the pause: a cache object showing a bake loads the frame put back
        scene.frame_set(keep[0], subframe=keep[1])


def _gather(context, dom):
    scene = context.scene
    depsgraph = context.evaluated_depsgraph_get()
    dco, dtris = world_mesh(dom, depsgraph)
    dbox = bounds(dco)
    if dbox is None:
        # an empty mesh: the object's bounding box (e.g. an empty cube with modifiers)
        raise shot_io.ShotError("domain %s has no vertices" % dom.name)
    settings = domain_settings(context, dom, dbox)
    first, frames, fps = frame_range(scene, dom)
    _lo, _hi, cell, _dims = shot_io.domain_grid(dbox[0], dbox[1], settings.resolution)
    # the obstacles that move: sampled over the bake's frames (the scene's frame is
    # put back), at the fps the scene file gives the engine, which interpolates a
    # motion file in the scene's own coordinates (pivot at the origin)
    motions, warnings = motion_mod.sample(context, role_objects(scene, "OBSTACLE"), first,
                                          settings.frames, settings.fps, cell,
                                          (0.0, 0.0, 0.0), mesh_data)
    depsgraph = context.evaluated_depsgraph_get()
    objs = []
    for role in ("LIQUID", "OBSTACLE", "INFLOW", "OUTFLOW"):
        for obj in role_objects(scene, role):
            moving = motions.get(obj.name) if role == "OBSTACLE" else None
            if moving is not None:
                co, tris = moving.co, moving.tris  # in its own frame
            else:
                co, tris = world_mesh(obj, depsgraph)
            bbox = bounds(co)
            if bbox is None or not len(tris):
                raise shot_io.ShotError("%s (%s) has no faces: a closed mesh is needed"
                                        % (obj.name, role.lower()))
            box = box_if_aligned(co, tris, bbox)
            if moving is not None:
                bbox = moving.swept  # where it goes over the shot, in world space
            s = obj.flip_physics
            discharge = s.discharge
            if role == "INFLOW":
                keyed = keyed_discharge(obj, scene, first, frames)
                if keyed is not None:
                    discharge = keyed
            objs.append(shot_io.ShotObject(
                obj.name, role, bbox, corners=None if box else corners_of(co, tris), box=box,
                velocity=tuple(s.velocity), discharge=discharge, manning_n=s.manning_n,
                motion=moving.samples if moving is not None else None))
    return settings, objs, warnings


def export(context, dom, scene_path):
    """Write the scene JSON, one binary STL per mesh object and one motion file per
    moving obstacle beside it.

    Returns (scene dict, [paths of the files beside it], warnings,
    {engine field: object name}).
    Raises ShotError."""
    settings, objs, sampled = gather(context, dom)
    scene, files, warnings, names = shot_io.build_scene(settings, objs)
    folder = os.path.dirname(os.path.abspath(scene_path))
    os.makedirs(folder, exist_ok=True)
    written = []
    for name in sorted(files):
        path = os.path.join(folder, name)
        if isinstance(files[name], str):  # a moving obstacle's motion file
            with open(path, "w", encoding="utf-8", newline="\n") as f:
                f.write(files[name])
        else:
            stl.write_binary(path, files[name])
        written.append(path)
    tmp = scene_path + ".tmp"
    with open(tmp, "w", encoding="utf-8", newline="\n") as f:
        f.write(shot_io.dumps(scene))
    os.replace(tmp, scene_path)
    return scene, written, sampled + warnings, names
