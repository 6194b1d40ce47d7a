"""`cache.json` manifest reader and frame mapping (docs/cache-format.md).

Pure Python, no bpy import.  Errors are :class:`ManifestError` naming the file.
"""

import json
import math
import os

FORMAT = "flip-cache"
VERSION = 1
MANIFEST_NAME = "cache.json"


class ManifestError(ValueError):
    """A cache.json that cannot be used; the message names the file."""


# whitewater particle types (the `type` vertex property of whitewater/frame_NNNNNN.ply)
WHITEWATER_TYPES = ("spray", "foam", "bubble")


class FrameEntry:
    __slots__ = ("frame", "time", "points", "count", "mesh", "triangles", "max_speed", "bbox",
                 "whitewater", "whitewater_count", "raw")

    def __init__(self, d, path):
        try:
            self.frame = int(d["frame"])
            self.points = str(d["points"])
            self.count = int(d["count"])
        except (KeyError, TypeError, ValueError) as exc:
            raise ManifestError("%s: frame entry %r lacks a valid %s" % (path, _short(d), exc))
        self.time = float(d.get("time", 0.0) or 0.0)
        self.mesh = d.get("mesh") or None
        self.triangles = int(d.get("triangles", 0) or 0)
        self.max_speed = float(d.get("max_speed", 0.0) or 0.0)
        self.bbox = d.get("bbox")
        # whitewater (absent in caches baked without it): file and [n_spray, n_foam, n_bubble]
        ww = d.get("whitewater") or None
        if ww is not None and not isinstance(ww, str):
            raise ManifestError("%s: frame %d: 'whitewater' is not a path" % (path, self.frame))
        self.whitewater = ww
        wc = d.get("whitewater_count")
        if wc is not None:
            try:
                wc = tuple(int(c) for c in wc)
            except (TypeError, ValueError):
                wc = None
            if wc is None or len(wc) != len(WHITEWATER_TYPES) or min(wc) < 0:
                raise ManifestError("%s: frame %d: 'whitewater_count' must be %d counts "
                                    "(spray, foam, bubble)" % (path, self.frame,
                                                               len(WHITEWATER_TYPES)))
        self.whitewater_count = wc
        self.raw = d


def _short(d):
    s = repr(d)
    return s if len(s) < 80 else s[:77] + "..."


class Manifest:
    """A parsed cache manifest.  ``directory`` is the cache folder."""

    def __init__(self, data, path):
        self.path = path
        self.directory = os.path.dirname(os.path.abspath(path))
        if not isinstance(data, dict):
            raise ManifestError("%s: top level is not a JSON object" % path)
        fmt = data.get("format")
        if fmt != FORMAT:
            raise ManifestError("%s: 'format' is %r, expected %r" % (path, fmt, FORMAT))
        ver = data.get("version")
        if ver != VERSION:
            raise ManifestError("%s: unsupported cache version %r (this add-on reads version %d)"
                                % (path, ver, VERSION))
        try:
            self.fps = float(data["fps"])
            self.frame_start = int(data.get("frame_start", 1))
            self.frame_end = int(data["frame_end"])
            self.particle_radius = float(data["particle_radius"])
            frames = data["frames"]
        except KeyError as exc:
            raise ManifestError("%s: missing field %s" % (path, exc))
        except (TypeError, ValueError) as exc:
            raise ManifestError("%s: bad field value: %s" % (path, exc))
        if not isinstance(frames, list):
            raise ManifestError("%s: 'frames' is not a list" % path)
        if not (self.fps > 0):
            raise ManifestError("%s: 'fps' must be positive, got %r" % (path, self.fps))
        self.cell_size = float(data.get("cell_size", 0.0) or 0.0)
        self.grid = data.get("grid") or []
        dom = data.get("domain") or {}
        self.domain_min = tuple(dom.get("min", (0.0, 0.0, 0.0)))
        self.domain_max = tuple(dom.get("max", (0.0, 0.0, 0.0)))
        # World position of the cache's local origin (absent in older caches).
        try:
            off = [float(c) for c in (data.get("world_offset") or (0.0, 0.0, 0.0))]
        except (TypeError, ValueError):
            raise ManifestError("%s: 'world_offset' must be three numbers" % path)
        if len(off) != 3:
            raise ManifestError("%s: 'world_offset' must be three numbers" % path)
        self.world_offset = tuple(off)
        self.complete = bool(data.get("complete", False))
        gen = data.get("generator") or {}
        self.generator = "%s %s" % (gen.get("name", "?"), gen.get("version", "?"))
        self.up_axis = data.get("up_axis", "Z")
        self.units = data.get("units", "m")
        if self.up_axis != "Z" or self.units != "m":
            raise ManifestError("%s: up_axis/units are %r/%r, expected 'Z'/'m'"
                                % (path, self.up_axis, self.units))
        # whitewater (spray, foam, bubbles): {"radius": R, "max_particles": N} when baked with it
        ww = data.get("whitewater")
        self.whitewater = None
        self.whitewater_radius = None
        self.whitewater_max_particles = None
        if ww is not None:
            if not isinstance(ww, dict):
                raise ManifestError("%s: 'whitewater' is not an object" % path)
            self.whitewater = ww
            try:
                r = ww.get("radius")
                self.whitewater_radius = None if r is None else float(r)
                n = ww.get("max_particles")
                self.whitewater_max_particles = None if n is None else int(n)
            except (TypeError, ValueError):
                raise ManifestError("%s: 'whitewater' radius / max_particles must be numbers" % path)
            if self.whitewater_radius is not None and not (self.whitewater_radius > 0):
                raise ManifestError("%s: 'whitewater' radius must be positive, got %r"
                                    % (path, self.whitewater_radius))
        # names of the liquid points' `source` values (index into this list)
        ps = data.get("point_sources")
        if ps is None:
            self.point_sources = []
        elif isinstance(ps, list) and all(isinstance(x, str) for x in ps):
            self.point_sources = list(ps)
        else:
            raise ManifestError("%s: 'point_sources' must be a list of names" % path)
        self.raw = data
        self.frames = {}
        last = None
        for d in frames:
            if not isinstance(d, dict):
                raise ManifestError("%s: frame entry %r is not an object" % (path, _short(d)))
            e = FrameEntry(d, path)
            if last is not None and e.frame <= last:
                raise ManifestError("%s: frames are not in ascending order (%d after %d)"
                                    % (path, e.frame, last))
            last = e.frame
            self.frames[e.frame] = e
        self.frame_numbers = sorted(self.frames)

    # -- queries ---------------------------------------------------------
    @property
    def first_frame(self):
        return self.frame_numbers[0] if self.frame_numbers else None

    @property
    def last_frame(self):
        return self.frame_numbers[-1] if self.frame_numbers else None

    @property
    def has_mesh(self):
        return any(e.mesh for e in self.frames.values())

    @property
    def has_whitewater(self):
        """True when the bake had whitewater on (the top-level field, or a frame's file)."""
        return self.whitewater is not None or any(e.whitewater for e in self.frames.values())

    def whitewater_path(self, frame):
        e = self.frames.get(frame)
        if e is None or not e.whitewater:
            return None
        return os.path.join(self.directory, e.whitewater)

    def whitewater_count(self, frame):
        """(n_spray, n_foam, n_bubble) of a frame, or None when the manifest has none."""
        e = self.frames.get(frame)
        return None if e is None else e.whitewater_count

    def point_source_name(self, index):
        """Name of a liquid point's `source` value (None when out of the list)."""
        if 0 <= index < len(self.point_sources):
            return self.point_sources[index]
        return None

    def entry(self, frame):
        return self.frames.get(frame)

    def points_path(self, frame):
        e = self.frames.get(frame)
        return None if e is None else os.path.join(self.directory, e.points)

    def mesh_path(self, frame):
        e = self.frames.get(frame)
        if e is None or not e.mesh:
            return None
        return os.path.join(self.directory, e.mesh)

    def max_count(self):
        return max((e.count for e in self.frames.values()), default=0)

    def standard_names(self, kind="points"):
        """True when every listed frame uses ``KIND/frame_NNNNNN.ply`` (needed by node mode)."""
        for n, e in self.frames.items():
            p = {"points": e.points, "mesh": e.mesh, "whitewater": e.whitewater}[kind]
            if p != "%s/frame_%06d.ply" % (kind, n):
                return False
        return bool(self.frames)

    def contiguous(self):
        f = self.frame_numbers
        return bool(f) and f[-1] - f[0] + 1 == len(f)


def load(path):
    """Load ``path`` (a cache.json file or the cache folder)."""
    if os.path.isdir(path):
        path = os.path.join(path, MANIFEST_NAME)
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except FileNotFoundError:
        raise ManifestError("%s: cache manifest not found" % path)
    except OSError as exc:
        raise ManifestError("%s: cannot read: %s" % (path, exc.strerror or exc))
    try:
        data = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as exc:
        raise ManifestError("%s: not valid JSON: %s" % (path, exc))
    return Manifest(data, path)


def cache_frame(scene_frame, first, last, offset=0, speed=1.0, hold_start=True, hold_end=True):
    """Map a scene frame to a cache frame, or None when nothing is shown.

    Scene frame ``1 + offset`` shows cache frame 1; ``speed`` scales playback
    (0.5 = every cache frame shown for two scene frames).  Outside
    ``first..last`` the first/last frame is held when asked, else None.
    """
    if first is None or last is None:
        return None
    x = (scene_frame - 1 - offset) * speed
    f = 1 + int(math.floor(x + 1e-6))
    if f < first:
        return first if hold_start else None
    if f > last:
        return last if hold_end else None
    return f
