"""Binary PLY reader for flip caches (docs/cache-format.md).

Pure Python, no bpy import.  The per-vertex work is done with strided
``memoryview`` copies (C loops inside CPython), never a Python loop per
vertex; numpy is used when it is importable and ``use_numpy`` allows it.

Every error is a :class:`PlyError` whose message names the file.
"""

import array
import itertools
import os
import sys

try:  # numpy is optional: Debian's Blender 3.4 has none
    import numpy as _np
except Exception:  # pragma: no cover - depends on the interpreter
    _np = None

HAVE_NUMPY = _np is not None

# PLY scalar types -> (size in bytes, array/struct type code)
_TYPES = {
    "char": (1, "b"), "int8": (1, "b"),
    "uchar": (1, "B"), "uint8": (1, "B"),
    "short": (2, "h"), "int16": (2, "h"),
    "ushort": (2, "H"), "uint16": (2, "H"),
    "int": (4, "i"), "int32": (4, "i"),
    "uint": (4, "I"), "uint32": (4, "I"),
    "float": (4, "f"), "float32": (4, "f"),
    "double": (8, "d"), "float64": (8, "d"),
}

_MAX_HEADER = 64 * 1024


class PlyError(ValueError):
    """A PLY file that cannot be read; the message names the file."""


class Property:
    __slots__ = ("name", "type", "size", "code", "list_count_type", "offset")

    def __init__(self, name, type_, list_count_type=None):
        self.name = name
        self.type = type_
        self.size, self.code = _TYPES[type_]
        self.list_count_type = list_count_type
        self.offset = 0

    @property
    def is_list(self):
        return self.list_count_type is not None

    def __repr__(self):
        if self.is_list:
            return "Property(list %s %s %s)" % (self.list_count_type, self.type, self.name)
        return "Property(%s %s @%d)" % (self.type, self.name, self.offset)


class Element:
    __slots__ = ("name", "count", "properties")

    def __init__(self, name, count):
        self.name = name
        self.count = count
        self.properties = []

    @property
    def has_lists(self):
        return any(p.is_list for p in self.properties)

    @property
    def record_size(self):
        """Bytes per record for fixed-size elements (None when a list is present)."""
        if self.has_lists:
            return None
        return sum(p.size for p in self.properties)

    def property(self, name):
        for p in self.properties:
            if p.name == name:
                return p
        return None

    def names(self):
        return [p.name for p in self.properties]


class Header:
    __slots__ = ("format", "elements", "comments", "length")

    def __init__(self):
        self.format = None
        self.elements = []
        self.comments = []
        self.length = 0  # bytes up to and including the end_header line

    def element(self, name):
        for e in self.elements:
            if e.name == name:
                return e
        return None


def parse_header(data, path="<bytes>"):
    """Parse a PLY header from the start of ``data`` (bytes-like).

    Returns a :class:`Header`; ``header.length`` is the offset of the body.
    """
    head = bytes(data[:_MAX_HEADER])
    if not head.startswith(b"ply"):
        raise PlyError("%s: not a PLY file (missing 'ply' magic)" % path)
    end = head.find(b"end_header")
    if end < 0:
        raise PlyError("%s: PLY header has no 'end_header' (truncated or not a PLY file)" % path)
    # the end_header line ends with \n or \r\n
    nl = head.find(b"\n", end)
    if nl < 0:
        raise PlyError("%s: PLY header is truncated after 'end_header'" % path)
    header = Header()
    header.length = nl + 1
    try:
        text = head[:end].decode("ascii")
    except UnicodeDecodeError:
        raise PlyError("%s: PLY header is not ASCII" % path)
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    if lines[0].strip() != "ply":
        raise PlyError("%s: first line is not 'ply'" % path)
    current = None
    for lineno, raw in enumerate(lines[1:], start=2):
        line = raw.strip()
        if not line:
            continue
        words = line.split()
        key = words[0]
        if key in ("comment", "obj_info"):
            header.comments.append(line[len(key):].strip())
        elif key == "format":
            if len(words) != 3:
                raise PlyError("%s: bad format line %d: %r" % (path, lineno, line))
            header.format = words[1]
        elif key == "element":
            if len(words) != 3:
                raise PlyError("%s: bad element line %d: %r" % (path, lineno, line))
            try:
                count = int(words[2])
            except ValueError:
                raise PlyError("%s: bad element count on line %d: %r" % (path, lineno, line))
            if count < 0:
                raise PlyError("%s: negative element count on line %d" % (path, lineno))
            current = Element(words[1], count)
            header.elements.append(current)
        elif key == "property":
            if current is None:
                raise PlyError("%s: property before any element on line %d" % (path, lineno))
            try:
                if len(words) == 5 and words[1] == "list":
                    prop = Property(words[4], words[3], list_count_type=words[2])
                    _TYPES[words[2]]
                elif len(words) == 3:
                    prop = Property(words[2], words[1])
                else:
                    raise KeyError(line)
            except KeyError:
                raise PlyError("%s: unsupported property on line %d: %r" % (path, lineno, line))
            current.properties.append(prop)
        else:
            raise PlyError("%s: unknown header keyword on line %d: %r" % (path, lineno, line))
    if header.format is None:
        raise PlyError("%s: PLY header has no format line" % path)
    if header.format not in ("binary_little_endian", "binary_big_endian"):
        raise PlyError("%s: unsupported PLY format %r (only binary PLY is read)" % (path, header.format))
    for e in header.elements:
        off = 0
        for p in e.properties:
            p.offset = off
            off += p.size
    return header


def read_file(path):
    try:
        with open(path, "rb") as f:
            return f.read()
    except FileNotFoundError:
        raise PlyError("%s: file not found" % path)
    except OSError as exc:
        raise PlyError("%s: cannot read: %s" % (path, exc.strerror or exc))


def _need_swap(header):
    return (header.format == "binary_big_endian") != (sys.byteorder == "big")


def _column(body, record, count, prop, swap, step=1, out_code=None):
    """One fixed-size property of ``count`` records -> array (strided copies only)."""
    n = len(range(0, count, step))
    size = prop.size
    stride = record * step
    src = memoryview(body)
    if size in (4, 8) and record % size == 0 and prop.offset % size == 0:
        # word-aligned layout: one strided copy of whole words
        words = src[: record * count].cast(prop.code)
        col = array.array(prop.code, bytes(n * size))
        memoryview(col)[:] = words[prop.offset // size :: stride // size][:n]
    else:
        raw = bytearray(n * size)
        dst = memoryview(raw)
        base = src[: record * count]
        for k in range(size):  # one strided copy per byte of the property
            dst[k::size] = base[prop.offset + k :: stride][:n]
        col = array.array(prop.code)
        col.frombytes(bytes(raw))
    if swap and size > 1:
        col.byteswap()
    if out_code is not None and col.typecode != out_code:
        col = array.array(out_code, col)
    return col


def _vector(body, record, count, props, swap, step):
    """Three float properties -> one interleaved float32 array (x0 y0 z0 x1 ...).

    Fast path (all float32, 4-byte aligned records, native byte order): three
    strided copies straight from the file buffer into the result.
    """
    if (not swap and record % 4 == 0 and all(p.code == "f" and p.offset % 4 == 0 for p in props)):
        n = len(range(0, count, step))
        out = array.array("f", bytes(12 * n))
        dst = memoryview(out)
        words = memoryview(body)[: record * count].cast("f")
        w = record // 4 * step
        for k, p in enumerate(props):
            dst[k::3] = words[p.offset // 4 :: w]
        return out
    return _interleave([_column(body, record, count, p, swap, step, "f") for p in props], "f")


def _interleave(cols, code):
    """[a, b, c] equal-length arrays -> a0 b0 c0 a1 b1 c1 ... (strided copies)."""
    n = len(cols[0])
    k = len(cols)
    out = array.array(code, bytes(n * k * array.array(code).itemsize))
    mv = memoryview(out)
    for i, c in enumerate(cols):
        mv[i::k] = memoryview(c)
    return out


def _check_size(path, data, header, body_size, what):
    actual = len(data) - header.length
    if actual < body_size:
        raise PlyError(
            "%s: truncated PLY: %s needs %d bytes of data after the header, the file has %d"
            % (path, what, body_size, actual))
    if actual > body_size:
        raise PlyError(
            "%s: PLY vertex count disagrees with the file size: %s needs %d bytes after the header, "
            "the file has %d (%d extra)" % (path, what, body_size, actual, actual - body_size))


# vertex properties read into co / velocity / ids; every other scalar one is an "extra"
CORE_PROPERTIES = ("x", "y", "z", "vx", "vy", "vz", "id")
_FLOAT_CODES = ("f", "d")


class PointFrame:
    """Particles of one frame as flat arrays ready for ``foreach_set``.

    ``co`` and ``velocity``: float32, 3 values per point (x y z interleaved);
    ``ids``: int32; ``count``: number of points returned (after ``step``);
    ``file_count``: number of vertices in the file; ``extras``: every other
    scalar vertex property, in file order, as ``(name, kind, values)`` with kind
    ``"FLOAT"`` (float32 values, from float or double) or ``"INT"`` (int32, from
    any integer type; a uint above 2**31 keeps its bits).
    """

    __slots__ = ("co", "velocity", "ids", "count", "file_count", "path", "comments", "extras")

    def __init__(self):
        self.co = self.velocity = self.ids = None
        self.count = self.file_count = 0
        self.path = ""
        self.comments = []
        self.extras = []

    def extra(self, name):
        """Values of the extra property ``name`` (None when the file has none)."""
        for n, _kind, values in self.extras:
            if n == name:
                return values
        return None


def _vertex_element(path, header):
    vert = header.element("vertex")
    if vert is None:
        raise PlyError("%s: PLY has no 'vertex' element" % path)
    if vert.has_lists:
        raise PlyError("%s: list properties in the vertex element are not supported" % path)
    for name in ("x", "y", "z"):
        if vert.property(name) is None:
            raise PlyError("%s: vertex element has no '%s' property" % (path, name))
    return vert


def read_points(path, step=1, data=None, use_numpy=None, expected_count=None):
    """Read a particle PLY.  Returns a :class:`PointFrame`.

    ``step`` > 1 keeps every ``step``-th particle (preview).  ``velocity`` is
    None when the file has no vx/vy/vz, ``ids`` None when it has no id.
    ``expected_count`` (the manifest's count) is checked when given.
    """
    if data is None:
        data = read_file(path)
    step = max(1, int(step))
    header = parse_header(data, path)
    vert = _vertex_element(path, header)
    # every element must be fixed-size for a points file; size check on the whole body
    body_size = 0
    for e in header.elements:
        if e.has_lists:
            if e.count:
                raise PlyError("%s: unexpected list element %r in a points file" % (path, e.name))
            continue
        body_size += e.record_size * e.count
    _check_size(path, data, header, body_size, "%d vertices of %d bytes" % (vert.count, vert.record_size))
    if expected_count is not None and expected_count != vert.count:
        raise PlyError("%s: has %d vertices but cache.json lists count %d"
                       % (path, vert.count, expected_count))
    start = header.length
    for e in header.elements:
        if e is vert:
            break
        start += e.record_size * e.count
    body = memoryview(data)[start : start + vert.record_size * vert.count]
    swap = _need_swap(header)
    frame = PointFrame()
    frame.path = path
    frame.comments = header.comments
    frame.file_count = vert.count
    frame.count = len(range(0, vert.count, step))
    has_vel = all(vert.property(n) is not None for n in ("vx", "vy", "vz"))
    has_id = vert.property("id") is not None
    if use_numpy is None:
        use_numpy = HAVE_NUMPY
    extras = [p for p in vert.properties if p.name not in CORE_PROPERTIES]
    if use_numpy and _np is not None:
        _read_points_numpy(frame, body, vert, header, step, has_vel, has_id, extras)
        return frame
    rec = vert.record_size
    n = vert.count
    frame.co = _vector(body, rec, n, [vert.property(c) for c in "xyz"], swap, step)
    if has_vel:
        frame.velocity = _vector(body, rec, n, [vert.property(c) for c in ("vx", "vy", "vz")],
                                 swap, step)
    if has_id:
        frame.ids = _as_int32(_column(body, rec, n, vert.property("id"), swap, step))
    for p in extras:
        col = _column(body, rec, n, p, swap, step)
        if p.code in _FLOAT_CODES:
            frame.extras.append((p.name, "FLOAT", col if col.typecode == "f" else array.array("f", col)))
        else:
            frame.extras.append((p.name, "INT", _as_int32(col)))
    return frame


def _as_int32(col):
    """An integer column as int32 (a 4-byte unsigned one keeps its bits: ids fit)."""
    if col.typecode == "i" and col.itemsize == 4:
        return col
    if col.typecode in ("I", "i") and col.itemsize == 4:
        conv = array.array("i")
        conv.frombytes(col.tobytes())
        return conv
    return array.array("i", col)


def _np_dtype(element, header):
    endian = ">" if header.format == "binary_big_endian" else "<"
    fields = []
    for p in element.properties:
        fields.append((p.name, endian + p.code))
    return _np.dtype(fields)


def _read_points_numpy(frame, body, vert, header, step, has_vel, has_id, extras=()):
    dt = _np_dtype(vert, header)
    rec = _np.frombuffer(body, dtype=dt, count=vert.count)[::step]
    co = _np.empty((len(rec), 3), dtype=_np.float32)
    co[:, 0] = rec["x"]; co[:, 1] = rec["y"]; co[:, 2] = rec["z"]
    frame.co = co.reshape(-1)
    if has_vel:
        v = _np.empty((len(rec), 3), dtype=_np.float32)
        v[:, 0] = rec["vx"]; v[:, 1] = rec["vy"]; v[:, 2] = rec["vz"]
        frame.velocity = v.reshape(-1)
    if has_id:
        frame.ids = _np.ascontiguousarray(rec["id"]).astype(_np.int32)
    for p in extras:
        if p.code in _FLOAT_CODES:
            frame.extras.append((p.name, "FLOAT", _np.ascontiguousarray(rec[p.name], _np.float32)))
        else:
            frame.extras.append((p.name, "INT", _np.ascontiguousarray(rec[p.name]).astype(_np.int32)))


# -- whitewater ------------------------------------------------------------

WHITEWATER_TYPES = ("spray", "foam", "bubble")  # the `type` values 0, 1, 2


class WhitewaterFrame(PointFrame):
    """Diffuse particles of one frame (whitewater/frame_NNNNNN.ply): ``co``,
    ``velocity``, ``ids`` as in :class:`PointFrame`, ``types`` (uint8, one per
    particle: 0 spray, 1 foam, 2 bubble), ``life`` (float32 seconds left, None
    when the file has none); ``extras`` holds ``life`` and any other scalar
    property except ``type``."""

    __slots__ = ("types", "life")

    def __init__(self):
        PointFrame.__init__(self)
        self.types = None
        self.life = None

    def counts(self):
        """[n_spray, n_foam, n_bubble] of the particles read."""
        if _np is not None and not isinstance(self.types, array.array):
            return [int(c) for c in _np.bincount(self.types, minlength=3)[:3]]
        raw = bytes(self.types)
        return [raw.count(bytes((t,))) for t in range(len(WHITEWATER_TYPES))]

    def subset(self, t):
        """A :class:`PointFrame` of the particles of type ``t`` (0, 1, 2) only: co,
        velocity, ids and the extras (``life`` among them), no Python loop per particle
        (a slice when the type's particles are stored together, as flip writes them;
        else numpy's boolean indexing, or ``itertools.compress`` without numpy)."""
        out = PointFrame()
        out.path = self.path
        out.comments = self.comments
        out.file_count = self.file_count
        if _np is not None and not isinstance(self.types, array.array):
            sel = self.types == t
            n = int(sel.sum())

            def pick(a, w):
                return a.reshape(-1, w)[sel].reshape(-1) if w > 1 else a[sel]
        else:
            raw = bytes(self.types)
            key = bytes((t,))
            n = raw.count(key)
            first = raw.find(key)
            if n == 0:
                def pick(a, w):
                    return a[:0]
            elif raw.rfind(key) - first + 1 == n:  # stored together: one slice
                def pick(a, w, a0=first, a1=first + n):
                    return a[a0 * w:a1 * w]
            else:
                table = bytearray(256)
                table[t] = 1
                mask = raw.translate(bytes(table))
                masks = {1: mask}

                def pick(a, w):
                    m = masks.get(w)
                    if m is None:
                        m = bytearray(w * len(mask))
                        for k in range(w):  # the row mask repeated for each component
                            m[k::w] = mask
                        masks[w] = m
                    return array.array(a.typecode, itertools.compress(a, m))
        out.count = n
        out.co = pick(self.co, 3)
        if self.velocity is not None:
            out.velocity = pick(self.velocity, 3)
        if self.ids is not None:
            out.ids = pick(self.ids, 1)
        out.extras = [(name, kind, pick(v, 1)) for name, kind, v in self.extras]
        return out


def read_whitewater(path, step=1, data=None, use_numpy=None, expected_count=None):
    """Read a whitewater PLY (x y z vx vy vz id type life, found by name).

    Returns a :class:`WhitewaterFrame`; ``expected_count`` (the sum of the
    manifest's ``whitewater_count``) is checked when given."""
    fr = read_points(path, step=step, data=data, use_numpy=use_numpy,
                     expected_count=expected_count)
    types = fr.extra("type")
    if types is None:
        raise PlyError("%s: whitewater vertex element has no 'type' property" % path)
    out = WhitewaterFrame()
    for k in PointFrame.__slots__:
        setattr(out, k, getattr(fr, k))
    out.extras = [e for e in fr.extras if e[0] != "type"]
    if isinstance(types, array.array):
        b = array.array("B")
        b.frombytes(_low_bytes(types))
        out.types = b
    else:
        out.types = types.astype(_np.uint8)
    out.life = out.extra("life")
    return out


def _low_bytes(values):
    """int32 array -> the low byte of each value (type codes 0..255), strided copy."""
    raw = memoryview(values.tobytes())
    lo = 0 if sys.byteorder == "little" else 3
    return bytes(raw[lo::4])


MESH_CORE_PROPERTIES = ("x", "y", "z", "nx", "ny", "nz", "vx", "vy", "vz")


class MeshFrame:
    """Surface mesh of one frame: ``co``/``normals``/``velocity`` float32 x3,
    ``indices`` int32 (3 per triangle), ``vertex_count``, ``triangle_count``;
    ``extras``: every other scalar vertex property (the engine's ``speed``), as in
    :class:`PointFrame`."""

    __slots__ = ("co", "normals", "velocity", "indices", "loop_start", "loop_total",
                 "vertex_count", "triangle_count", "path", "extras")

    def __init__(self):
        self.co = self.normals = self.velocity = self.indices = None
        self.loop_start = self.loop_total = None
        self.vertex_count = self.triangle_count = 0
        self.path = ""
        self.extras = []


def read_mesh(path, data=None):
    """Read a surface-mesh PLY (vertex x y z [nx ny nz] [vx vy vz], face list)."""
    if data is None:
        data = read_file(path)
    header = parse_header(data, path)
    vert = _vertex_element(path, header)
    face = header.element("face")
    if header.elements[0] is not vert or (face is not None and header.elements.index(face) != 1) \
            or len(header.elements) > (2 if face is not None else 1):
        raise PlyError("%s: expected a 'vertex' element followed by a 'face' element" % path)
    swap = _need_swap(header)
    vbytes = vert.record_size * vert.count
    out = MeshFrame()
    out.path = path
    out.vertex_count = vert.count
    available = len(data) - header.length
    if available < vbytes:
        raise PlyError("%s: truncated PLY: %d vertices need %d bytes after the header, the file has %d"
                       % (path, vert.count, vbytes, available))
    vbody = memoryview(data)[header.length : header.length + vbytes]
    rec = vert.record_size
    n = vert.count
    out.co = _vector(vbody, rec, n, [vert.property(c) for c in "xyz"], swap, 1)
    if all(vert.property(c) is not None for c in ("nx", "ny", "nz")):
        out.normals = _vector(vbody, rec, n, [vert.property(c) for c in ("nx", "ny", "nz")], swap, 1)
    if all(vert.property(c) is not None for c in ("vx", "vy", "vz")):
        out.velocity = _vector(vbody, rec, n, [vert.property(c) for c in ("vx", "vy", "vz")], swap, 1)
    for p in vert.properties:
        if p.name in MESH_CORE_PROPERTIES:
            continue
        col = _column(vbody, rec, n, p, swap, 1)
        if p.code in _FLOAT_CODES:
            out.extras.append((p.name, "FLOAT", col if col.typecode == "f" else array.array("f", col)))
        else:
            out.extras.append((p.name, "INT", _as_int32(col)))
    fstart = header.length + vbytes
    if face is None or face.count == 0:
        _check_size(path, data, header, vbytes, "%d vertices and no faces" % n)
        out.indices = array.array("i")
        out.loop_start = array.array("i")
        out.loop_total = array.array("i")
        return out
    if len(face.properties) != 1 or not face.properties[0].is_list:
        raise PlyError("%s: face element must hold exactly one list property (vertex_indices)" % path)
    lp = face.properties[0]
    csize, ccode = _TYPES[lp.list_count_type]
    isize, icode = lp.size, lp.code
    m = face.count
    fbody = memoryview(data)[fstart:]
    tri_rec = csize + 3 * isize
    tri_bytes = tri_rec * m
    counts_ok = False
    if len(fbody) >= tri_bytes:
        cnt = _column(fbody, tri_rec, m, _FakeProp(0, csize, ccode), swap)
        counts_ok = cnt.count(3) == m
    if counts_ok:
        # all triangles: fixed 13-byte (uchar + 3 uint) records, strided copies
        _check_size(path, data, header, vbytes + tri_bytes, "%d vertices and %d triangles" % (n, m))
        out.indices = _triangle_indices(fbody, tri_rec, m, csize, isize, icode, swap)
        out.loop_total = array.array("i", [3]) * m
        out.loop_start = _loop_starts(m)
        out.triangle_count = m
    else:
        # general polygons (never written by flip): walk the faces one by one
        import struct
        endian = ">" if header.format == "binary_big_endian" else "<"
        cfmt = struct.Struct(endian + ccode)
        pos = 0
        idx = array.array("i")
        starts = array.array("i")
        totals = array.array("i")
        for _ in range(m):
            if pos + csize > len(fbody):
                raise PlyError("%s: truncated PLY: face data ends early" % path)
            (k,) = cfmt.unpack_from(fbody, pos)
            pos += csize
            if pos + k * isize > len(fbody):
                raise PlyError("%s: truncated PLY: face data ends early" % path)
            starts.append(len(idx))
            totals.append(k)
            idx.extend(struct.unpack_from(endian + icode * k, fbody, pos))
            pos += k * isize
        if pos != len(fbody):
            raise PlyError("%s: %d bytes of unexpected data after the faces" % (path, len(fbody) - pos))
        out.indices, out.loop_start, out.loop_total = idx, starts, totals
        out.triangle_count = m
    if len(out.indices):
        if _np is not None:
            arr = _np.frombuffer(out.indices, dtype=_np.int32)
            lo, hi = int(arr.min()), int(arr.max())
        else:  # one pass: as unsigned, a negative index is huge too
            lo, hi = 0, max(memoryview(out.indices).cast("B").cast("I"))
        if lo < 0 or hi >= n:
            raise PlyError("%s: face vertex index out of range (0..%d): %d..%d" % (path, n - 1, lo, hi))
    return out


_LOOP_STARTS = array.array("i")


def _loop_starts(m):
    """[0, 3, 6, ...] of length m, sliced from a cached array (grown when needed)."""
    global _LOOP_STARTS
    if len(_LOOP_STARTS) < m:
        _LOOP_STARTS = array.array("i", range(0, 3 * max(m, 2 * len(_LOOP_STARTS)), 3))
    return _LOOP_STARTS[:m]


def _triangle_indices(fbody, rec, m, csize, isize, icode, swap):
    """3 indices per fixed-size face record -> int32 array, by strided byte copies
    (the 12 index bytes of a uchar+3*uint record are copied as they are)."""
    if isize == 4 and not swap:
        raw = bytearray(12 * m)
        dst = memoryview(raw)
        src = fbody[: rec * m]
        for k in range(12):
            dst[k::12] = src[csize + k :: rec]
        out = array.array("i")
        out.frombytes(bytes(raw))  # uint -> int: same bits below 2**31
        return out
    cols = [_column(fbody, rec, m, _FakeProp(csize + k * isize, isize, icode), swap, 1, "i")
            for k in range(3)]
    return _interleave(cols, "i")


class _FakeProp:
    """A fixed-size 'property' at an offset (used to read face records)."""

    __slots__ = ("offset", "size", "code")

    def __init__(self, offset, size, code):
        self.offset, self.size, self.code = offset, size, code


def write_points(path, co, velocity=None, ids=None, comments=()):
    """Write a flip-cache particle PLY (used by tests and fake bakes)."""
    n = len(co) // 3
    cols = [co[0::3], co[1::3], co[2::3]]
    props = ["x", "y", "z"]
    if velocity is not None:
        cols += [velocity[0::3], velocity[1::3], velocity[2::3]]
        props += ["vx", "vy", "vz"]
    lines = ["ply", "format binary_little_endian 1.0"]
    lines += ["comment " + c for c in comments]
    lines.append("element vertex %d" % n)
    lines += ["property float " + p for p in props]
    if ids is not None:
        lines.append("property uint id")
    lines.append("end_header")
    k = len(props) + (1 if ids is not None else 0)
    words = array.array("f", bytes(4 * n * k))
    mv = memoryview(words)
    for i, c in enumerate(cols):
        mv[i::k] = memoryview(array.array("f", c))
    raw = bytearray(words.tobytes())
    if ids is not None:
        idw = memoryview(raw).cast("I")
        idw[k - 1::k] = memoryview(array.array("I", ids))
    if sys.byteorder == "big":  # pragma: no cover
        a = array.array("I"); a.frombytes(bytes(raw)); a.byteswap(); raw = a.tobytes()
    tmp = os.path.join(os.path.dirname(path) or ".", "." + os.path.basename(path) + ".tmp")
    with open(tmp, "wb") as f:
        f.write(("\n".join(lines) + "\n").encode("ascii"))
        f.write(bytes(raw))
    os.replace(tmp, path)
