"""A shot (objects with physics roles) into a flip scene description: pure Python.

``blender_addon/shot.py`` gathers the Blender side (evaluated meshes in world
space, the domain's settings) into plain ``ShotObject`` values; this module
turns them into the scene JSON (docs/scene-format.md) and the STL files it
names, so the mapping is testable without Blender.

| role      | scene entry                                                          |
|-----------|----------------------------------------------------------------------|
| DOMAIN    | ``domain`` (its world bounding box, ``resolution`` cells on the longest side), ``physics``, ``output``, ``mesh``, ``boundaries``, ``whitewater`` (when on: ``enabled``, ``max_particles`` and the settings that differ from ``WHITEWATER_DEFAULTS``) |
| LIQUID    | ``fluid[]``: ``{"stl": ..., "velocity": ...}`` (``box`` for an axis-aligned box) |
| OBSTACLE  | ``obstacles[]``: ``{"stl": ..., "fill": "solid", "manning_n": ...}`` (or ``box``); a moving one in its own frame with ``"motion_file"`` |
| INFLOW    | ``sources[]``: ``{"stl"|"box", "hydrograph": [[t, Q], ...], "velocity": ...}`` |
| OUTFLOW   | ``sinks[]``: ``{"stl"|"box"}``                                        |
"""

import json
import re

from . import motion as motion_io

ROLES = ("NONE", "DOMAIN", "LIQUID", "OBSTACLE", "INFLOW", "OUTFLOW")
FACES = ("x_min", "x_max", "y_min", "y_max", "z_min", "z_max")
PARTICLES_PER_CELL = (1, 8, 27, 64)
MAX_CELLS = 512 ** 3

# The engine's whitewater settings and their defaults (src/scene/whitewater.rs,
# docs/scene-format.md "whitewater"), in the scene file's order. The domain's
# properties (properties.py) take their defaults from here, and the export writes a
# setting only when it differs from its default, so a shot with every setting left
# as it is writes the scene it wrote before these settings existed (the same bytes:
# the engine names a scene by its hash). Pairs are [min, max]. ``radius`` 0 stands
# for the engine's default (half the liquid's particle radius) and is never written.
WHITEWATER_DEFAULTS = {
    "max_particles": 1000000,
    "emission_rate": 1.0e8,
    "trapped_air": (0.1, 0.8),
    "wave_crest": (0.05, 0.5),
    "kinetic_energy": (0.5, 5.0),
    "lifetime": (1.0, 3.0),
    "drag": 1.0,
    "bubble_drag": 10.0,
    "buoyancy": 0.25,
    "radius": 0.0,
}
WHITEWATER_MAX_PARTICLES = 50000000  # the engine's bound
WHITEWATER_POTENTIALS = ("trapped_air", "wave_crest", "kinetic_energy")  # 0 <= min < max
WHITEWATER_MIN_LIFETIME = 0.01  # seconds: the engine asks 0 < min <= max
WHITEWATER_LABELS = {"max_particles": "max particles", "emission_rate": "emission rate",
                     "trapped_air": "trapped air", "wave_crest": "wave crest",
                     "kinetic_energy": "kinetic energy", "lifetime": "lifetime",
                     "drag": "drag", "bubble_drag": "bubble drag", "buoyancy": "buoyancy",
                     "radius": "radius"}


class ShotError(Exception):
    """A user-facing problem with the shot (no domain, object outside it, ...)."""


class ShotObject:
    """One object of the shot, in world space.

    ``corners``: flat float buffer of triangle corners (9 per triangle), or None
    when ``box`` is set; ``box``: ((x, y, z), (x, y, z)) for an axis-aligned box
    (written as a ``box`` entry rather than an STL); ``bbox``: world bounds.
    ``discharge``: m^3/s, a number or one value per frame of the bake.
    ``motion``: for a moving obstacle, [(time s, R, t)] of its rigid world matrix;
    its ``corners`` / ``box`` are then in its own frame and ``bbox`` its world
    bounds over the whole motion."""

    def __init__(self, name, role, bbox, corners=None, box=None, velocity=(0.0, 0.0, 0.0),
                 discharge=0.0, manning_n=0.0, motion=None):
        self.name = name
        self.role = role
        self.bbox = bbox
        self.corners = corners
        self.box = box
        self.velocity = tuple(_g(v) for v in velocity)
        self.discharge = discharge
        self.manning_n = _g(manning_n)
        self.motion = motion


class DomainSettings:
    """The domain object's settings, as plain values (see properties of flip_physics)."""

    def __init__(self, bbox, resolution=64, particles_per_cell=8, flip_ratio=0.97, cfl=1.0,
                 gravity=(0.0, 0.0, -9.81), open_faces=(), use_mesh=False, mesh_resolution=2.0,
                 mesh_smoothing=2, fps=30.0, frames=60, checkpoint_every=10,
                 use_whitewater=False, whitewater_max_particles=1000000, whitewater=None):
        self.bbox = bbox
        self.resolution = int(resolution)
        self.particles_per_cell = int(particles_per_cell)
        self.flip_ratio = _g(flip_ratio)
        self.cfl = _g(cfl)
        self.gravity = tuple(_g(g) for g in gravity)
        self.open_faces = tuple(open_faces)
        self.use_mesh = bool(use_mesh)
        self.mesh_resolution = _g(mesh_resolution)
        self.mesh_smoothing = int(mesh_smoothing)
        self.fps = _g(fps)
        self.frames = int(frames)
        self.checkpoint_every = int(checkpoint_every)
        self.use_whitewater = bool(use_whitewater)
        self.whitewater_max_particles = int(whitewater_max_particles)
        # the other whitewater settings: {name: value} of WHITEWATER_DEFAULTS (a pair for
        # a range); those not given keep the engine's defaults
        ww = dict(whitewater or {})
        bad = set(ww) - (set(WHITEWATER_DEFAULTS) - {"max_particles"})
        if bad:
            raise ValueError("unknown whitewater settings %s" % sorted(bad))
        self.whitewater = ww


def _r(x):
    """Coordinates as written: rounded to a micrometre (Blender's float32 noise
    gone), so the file reads cleanly and the same shot always writes the same bytes."""
    v = round(float(x), 6)
    return 0.0 if v == 0 else v


def _g(x):
    """A setting from a Blender float (float32): its 7 significant digits."""
    v = float("%.7g" % float(x))
    return 0.0 if v == 0 else v


def domain_grid(bmin, bmax, resolution):
    """(min, max, cell_size, dims): ``resolution`` cells along the longest side; the
    other sides rounded to whole cells (at least 2), from the box's minimum corner."""
    if resolution < 2:
        raise ShotError("domain resolution must be at least 2 cells, got %d" % resolution)
    size = [float(bmax[a]) - float(bmin[a]) for a in range(3)]
    longest = max(size)
    if not longest > 0:
        raise ShotError("the domain object has no extent (a flat or empty mesh)")
    cell = longest / resolution
    dims = [max(2, int(round(s / cell))) for s in size]
    cells = dims[0] * dims[1] * dims[2]
    if cells > MAX_CELLS:
        raise ShotError("%d x %d x %d cells is more than the engine handles (512^3): lower the "
                        "domain resolution" % tuple(dims))
    lo = [_r(v) for v in bmin]
    hi = [_r(lo[a] + dims[a] * cell) for a in range(3)]
    return lo, hi, cell, dims


def safe_name(name):
    s = re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._") or "object"
    return s[:80]


def _clip_box(box, lo, hi):
    bmin = [max(box[0][a], lo[a]) for a in range(3)]
    bmax = [min(box[1][a], hi[a]) for a in range(3)]
    if any(bmax[a] <= bmin[a] for a in range(3)):
        return None
    return {"min": [_r(v) for v in bmin], "max": [_r(v) for v in bmax]}


def _overlaps(bbox, lo, hi):
    return all(bbox[1][a] > lo[a] and bbox[0][a] < hi[a] for a in range(3))


def hydrograph(discharge, fps, frames):
    """``[[t, Q], ...]``: a constant discharge over the whole bake, or one point per
    frame of a keyed one (frame k of the bake at t = (k - 1) / fps)."""
    duration = max(frames - 1, 1) / fps
    if isinstance(discharge, (int, float)):
        q = max(0.0, _g(discharge))
        return [[0.0, q], [_r(duration), q]]
    qs = [max(0.0, _g(q)) for q in discharge]
    if len(qs) < 2:
        q = qs[0] if qs else 0.0
        return [[0.0, q], [_r(duration), q]]
    return [[_r(k / fps), q] for k, q in enumerate(qs)]


def build_scene(domain, objects):
    """(scene dict, {file name: STL corners, or a motion file's text}, warnings, names)
    for a domain and its objects;
    ``names`` maps the engine's field names (``fluid[0]``, ``sources[1]``...) to the
    objects' names, for its error messages."""
    lo, hi, cell, dims = domain_grid(domain.bbox[0], domain.bbox[1], domain.resolution)
    if domain.particles_per_cell not in PARTICLES_PER_CELL:
        raise ShotError("particles per cell must be one of %s" % (PARTICLES_PER_CELL,))
    if domain.frames < 1:
        raise ShotError("the shot has no frame to bake (frame range or frames override)")
    if not domain.fps > 0:
        raise ShotError("frames per second must be positive")
    warnings = []
    files = {}
    used = set()

    def file_for(obj, suffix=".stl", content=None):
        base = "%s_%s" % (obj.role.lower(), safe_name(obj.name))
        name, k = base + suffix, 1
        while name.lower() in used:
            k += 1
            name = "%s_%d%s" % (base, k, suffix)
        used.add(name.lower())
        files[name] = obj.corners if content is None else content
        return name

    def shape(obj, clip):
        """{"box": ...} or {"stl": ...}; None when it lies outside the domain."""
        if not _overlaps(obj.bbox, lo, hi):
            return None
        if obj.box is not None:
            b = _clip_box(obj.box, lo, hi) if clip else {
                "min": [_r(v) for v in obj.box[0]], "max": [_r(v) for v in obj.box[1]]}
            return None if b is None else {"box": b}
        if obj.corners is None or len(obj.corners) < 9:
            raise ShotError("%s: the mesh has no faces (a closed mesh is needed)" % obj.name)
        return {"stl": file_for(obj)}

    fluid, obstacles, sources, sinks = [], [], [], []
    names = {}
    for obj in sorted(objects, key=lambda o: (ROLES.index(o.role), o.name)):
        if obj.role == "LIQUID":
            e = shape(obj, True)
            if e is None:
                raise ShotError("liquid %s lies outside the domain" % obj.name)
            e["velocity"] = list(obj.velocity)
            names["fluid[%d]" % len(fluid)] = obj.name
            fluid.append(e)
        elif obj.role == "OBSTACLE":
            moves = bool(obj.motion)
            e = shape(obj, not moves)  # a moving one: its own frame, whole
            if e is None:
                warnings.append("obstacle %s %s the domain: left out" % (
                    obj.name, "never enters" if moves else "lies outside"))
                continue
            if "stl" in e:
                e["fill"] = "solid"
            e["manning_n"] = obj.manning_n
            if moves:
                e["motion_file"] = file_for(obj, "_motion.json",
                                            motion_io.motion_text(obj.motion))
            names["obstacles[%d]" % len(obstacles)] = obj.name
            obstacles.append(e)
        elif obj.role == "INFLOW":
            e = shape(obj, True)
            if e is None:
                raise ShotError("inflow %s lies outside the domain" % obj.name)
            e["hydrograph"] = hydrograph(obj.discharge, domain.fps, domain.frames)
            e["velocity"] = list(obj.velocity)
            names["sources[%d]" % len(sources)] = obj.name
            sources.append(e)
        elif obj.role == "OUTFLOW":
            e = shape(obj, True)
            if e is None:
                warnings.append("outflow %s lies outside the domain: left out" % obj.name)
                continue
            names["sinks[%d]" % len(sinks)] = obj.name
            sinks.append(e)
    if not fluid:
        raise ShotError("the shot has no liquid: give a mesh the Liquid role")
    open_faces = set(domain.open_faces)
    bad = open_faces - set(FACES)
    if bad:
        raise ShotError("unknown domain faces %s" % sorted(bad))
    scene = {
        "version": 1,
        "domain": {"min": lo, "max": hi, "cell_size": cell},
        "fluid": fluid,
        "obstacles": obstacles,
        "physics": {
            "gravity": list(domain.gravity),
            "flip_ratio": domain.flip_ratio,
            "particles_per_cell": domain.particles_per_cell,
            "cfl": domain.cfl,
        },
        "output": {
            "fps": domain.fps,
            "frames": domain.frames,
            "points": True,
            "mesh": domain.use_mesh,
            "checkpoint_every": domain.checkpoint_every,
        },
        "mesh": {"resolution": domain.mesh_resolution, "smoothing": domain.mesh_smoothing},
        "boundaries": {f: ("open" if f in open_faces else "wall") for f in FACES},
    }
    if sources:
        scene["sources"] = sources
    if sinks:
        scene["sinks"] = sinks
    if domain.use_whitewater:  # written only when on: a shot without it is as before
        ww, ww_warnings = whitewater_section(domain.whitewater_max_particles, domain.whitewater)
        scene["whitewater"] = ww
        warnings.extend(ww_warnings)
    return scene, files, warnings, names


def _finite(v):
    return v == v and v not in (float("inf"), float("-inf"))


def whitewater_section(max_particles, settings):
    """(the scene's ``whitewater`` section, warnings) for whitewater on:
    ``enabled`` and ``max_particles`` (always, as before the other settings existed),
    then each setting of ``settings`` ({name: value}, see WHITEWATER_DEFAULTS) that
    differs from the engine's default, in the engine's units.

    What is written always passes the engine's checks: ``max_particles`` clamped to
    [1, 50 000 000]; rates, drags and buoyancy at least 0; a potential's range
    ordered (a reversed one swapped) with 0 <= min < max (equal ends, a hard
    threshold, get a max one part in 10^5 above the min); lifetime ordered with
    min >= WHITEWATER_MIN_LIFETIME; a value that is not a finite number keeps its
    default. Each change is a warning naming the setting."""
    warnings = []

    def warn(field, text):
        warnings.append("whitewater %s: %s" % (WHITEWATER_LABELS[field], text))

    n = int(max_particles)
    if not 1 <= n <= WHITEWATER_MAX_PARTICLES:
        clamped = min(max(n, 1), WHITEWATER_MAX_PARTICLES)
        warn("max_particles", "%d is outside [1, %d]: written as %d" % (
            n, WHITEWATER_MAX_PARTICLES, clamped))
        n = clamped
    ww = {"enabled": True, "max_particles": n}
    for field, default in WHITEWATER_DEFAULTS.items():
        if field == "max_particles":
            continue
        value = settings.get(field, default)
        if isinstance(default, tuple):
            try:
                lo, hi = (float(v) for v in value)
            except (TypeError, ValueError):
                lo = hi = float("nan")
            if not (_finite(lo) and _finite(hi)):
                warn(field, "%r is not a [min, max] pair of numbers: the default %s kept"
                     % (value, list(default)))
                continue
            lo, hi = _g(lo), _g(hi)
            if lo > hi:
                warn(field, "min %g is above max %g: written swapped" % (lo, hi))
                lo, hi = hi, lo
            if field == "lifetime":
                if lo < WHITEWATER_MIN_LIFETIME:
                    warn(field, "min %g s is below %g s: written as %g s" % (
                        lo, WHITEWATER_MIN_LIFETIME, WHITEWATER_MIN_LIFETIME))
                    lo = WHITEWATER_MIN_LIFETIME
                    hi = max(hi, lo)
            else:
                if lo < 0:
                    warn(field, "min %g is below 0: written as 0" % lo)
                    lo = 0.0
                    hi = max(hi, lo)
                if hi <= lo:
                    bumped = _g(lo * (1.0 + 1e-5)) if lo > 0 else 1e-6
                    warn(field, "min and max are both %g (the engine needs min < max): max "
                         "written as %g" % (lo, bumped))
                    hi = bumped
            v = [lo, hi]
            if v == list(default):
                continue
        else:
            try:
                v = float(value)
            except (TypeError, ValueError):
                v = float("nan")
            if not _finite(v):
                warn(field, "%r is not a finite number: the default kept" % (value,))
                continue
            v = _g(v)
            if v < 0:
                warn(field, "%g is below 0: written as %s" % (
                    v, "the engine's default" if field == "radius" else "0"))
                v = 0.0
            if field == "radius" and v == 0:
                continue  # the engine's default: half the particle radius
            if v == default:
                continue
        ww[field] = v
    return ww, warnings


def name_objects(message, names):
    """The engine's message with each field it names followed by the object's name:
    ``fluid[0]`` -> ``fluid[0] (object "Sphere")``."""
    for field in sorted(names, key=len, reverse=True):
        pat = re.compile(re.escape(field) + r"(?![0-9\]])")
        message = pat.sub('%s (object "%s")' % (field, names[field]), message, count=1)
    return message


def dumps(scene):
    """The scene file's text, a section per line: the same shot always gives the same
    bytes (the engine's checkpoints name the scene by a hash of it)."""
    rows = []
    for k, v in scene.items():
        if isinstance(v, list) and v:
            inner = ",\n".join("    " + json.dumps(e) for e in v)
            rows.append('  "%s": [\n%s\n  ]' % (k, inner))
        else:
            rows.append('  "%s": %s' % (k, json.dumps(v)))
    return "{\n" + ",\n".join(rows) + "\n}\n"


def duration(fps, frames):
    return (frames - 1) / fps if fps > 0 else 0.0
