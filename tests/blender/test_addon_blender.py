"""Tests of the add-on inside real Blender, as unittest.TestCase suites.

    blender -b --factory-startup --python-exit-code 1 --python tests/blender/test_addon_blender.py
    .venv-bpy-4.5/bin/python tests/blender/test_addon_blender.py        # a bpy module

Installs the add-on from the zip that blender_addon/build_zip.py builds (legacy
install on Blender < 4.2, extension install on 4.2+) into throw-away user
folders, imports generated caches (tests/blender/make_cache.py) and, when
FLIP_TEST_CACHE names a cache baked by the real engine, that one too (points, and
the surface when FLIP_TEST_BIN can mesh a copy of it).

FLIP_TEST_TIER=core runs the cases every Blender of the matrix needs (install,
version differences, import, timeline, attributes, surface, motion blur, node
mode, errors, the engine cache and its renders checked against the particles'
projection, about 0.5 s); FLIP_TEST_TIER=full (the default) adds the heavy or
version-independent ones (headless commands, bake operator, save/reopen, preview,
1M-point timing).
Exit status 0 when nothing failed (skips print their reason), else 1.
"""

import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
TMP = tempfile.mkdtemp(prefix="flip-blender-test-")
# throw-away user folders, before bpy starts when this runs as the bpy module
for _k, _sub in (("BLENDER_USER_CONFIG", "config"), ("BLENDER_USER_SCRIPTS", "scripts"),
                 ("BLENDER_USER_EXTENSIONS", "extensions"), ("BLENDER_USER_DATAFILES", "data")):
    os.environ.setdefault(_k, os.path.join(TMP, "user", _sub))
os.environ["FLIP_DEBUG"] = "1"

import array  # noqa: E402
import json  # noqa: E402
import shutil  # noqa: E402
import struct  # noqa: E402
import subprocess  # noqa: E402
import time  # noqa: E402
import unittest  # noqa: E402

import bpy  # noqa: E402

sys.path.insert(0, HERE)
import blender_unittest  # noqa: E402
import make_cache  # noqa: E402

V = tuple(bpy.app.version)
TAG = "Blender %s" % bpy.app.version_string
STATE = {}
TIMINGS = []
TIER = os.environ.get("FLIP_TEST_TIER", "full")
if TIER not in ("core", "full"):
    raise SystemExit("FLIP_TEST_TIER must be core or full, not %r" % TIER)

full_tier = unittest.skipUnless(
    TIER == "full", "heavy or version-independent case: runs in the full tier only "
    "(Blender 3.4 and the newest 5.x in scripts/test-blender.sh)")


def is_blender_binary():
    """True inside the blender executable, False in the bpy module."""
    exe = bpy.app.binary_path
    return bool(exe) and os.path.isfile(exe) and "python" not in os.path.basename(exe).lower() \
        and not exe.endswith(".so")


def check(cond, msg="check failed"):
    if not cond:
        raise AssertionError(msg)


def eq(a, b, msg=""):
    if a != b:
        raise AssertionError("%s: %r != %r" % (msg or "values differ", a, b))


def close(a, b, tol=1e-6, msg=""):
    if abs(a - b) > tol:
        raise AssertionError("%s: %r != %r" % (msg or "values differ", a, b))


_STRUCT = {"float": "f", "uint": "I", "int": "i", "ushort": "H", "short": "h", "uchar": "B",
           "char": "b", "double": "d"}


POINT_NAMES = ("x", "y", "z", "vx", "vy", "vz", "id")


def read_ply_points(path, names=POINT_NAMES):
    """Independent reader (struct) of the documented layout: rows of ``names``
    (x y z vx vy vz id), the properties found by name in the header (a file may carry
    extras after id)."""
    data = open(path, "rb").read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    names_in, codes = [], ""
    for line in data[:end].decode("ascii").splitlines():
        w = line.split()
        if len(w) == 3 and w[0] == "property":
            names_in.append(w[2])
            codes += _STRUCT[w[1]]
    if codes == "6fI" and tuple(names) == POINT_NAMES:
        return list(struct.iter_unpack("<6fI", data[end:]))
    cols = [names_in.index(n) for n in names]
    return [tuple(r[c] for c in cols) for r in struct.iter_unpack("<" + codes, data[end:])]


def mesh_values(me):
    n = len(me.vertices)
    co = array.array("f", bytes(12 * n))
    me.vertices.foreach_get("co", co)
    vel = ids = None
    a = me.attributes.get("velocity")
    if a is not None:
        eq((a.data_type, a.domain), ("FLOAT_VECTOR", "POINT"), "velocity attribute type")
        vel = array.array("f", bytes(12 * n))
        a.data.foreach_get("vector", vel)
    a = me.attributes.get("id")
    if a is not None:
        eq((a.data_type, a.domain), ("INT", "POINT"), "id attribute type")
        ids = array.array("i", bytes(4 * n))
        a.data.foreach_get("value", ids)
    return co, vel, ids


def compare_to_ply(obj, path, step=1):
    rows = read_ply_points(path)[::step]
    co, vel, ids = mesh_values(obj.data)
    eq(len(obj.data.vertices), len(rows), "vertex count vs %s" % path)
    check(vel is not None and ids is not None, "velocity/id attributes missing")
    for i, r in enumerate(rows):
        for k in range(3):
            if co[3 * i + k] != r[k] or vel[3 * i + k] != r[3 + k]:
                raise AssertionError("vertex %d differs from %s: %r vs %r"
                                     % (i, path, (co[3 * i:3 * i + 3], vel[3 * i:3 * i + 3]), r))
        if ids[i] != r[6]:
            raise AssertionError("id %d differs: %d vs %d" % (i, ids[i], r[6]))
    return len(rows)


def op_error(fn, *a, **kw):
    """Run an operator expected to report an ERROR; return the message."""
    try:
        fn(*a, **kw)
    except RuntimeError as exc:
        msg = str(exc)
        check("Traceback" not in msg, "a traceback reached the user: " + msg)
        return msg
    raise AssertionError("operator did not report an error")


def new_scene():
    # read_homefile keeps the preferences (read_factory_settings would disable the add-on)
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.frame_set(1)
    return scene


def cache_obj():
    return STATE["obj"]


def addon_module():
    return STATE.get("module", "flip_fluid")


# -------------------------------------------------------------------------


def install_addon():
    """Build the zip and install it the way this Blender installs add-ons."""
    py = sys.executable if not is_blender_binary() else shutil.which("python3") or "python3"
    out = subprocess.run([py, os.path.join(ROOT, "blender_addon", "build_zip.py"), "-o",
                          os.path.join(TMP, "dist")], capture_output=True, text=True)
    check(out.returncode == 0, "build_zip failed: " + out.stderr)
    zpath = out.stdout.strip().splitlines()[-1]
    check(os.path.isfile(zpath), "zip not built")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    import addon_utils
    if V >= (4, 2, 0):
        r = bpy.ops.extensions.package_install_files(filepath=zpath, repo="user_default",
                                                     enable_on_install=True)
        eq(r, {"FINISHED"}, "extension install")
        name = "bl_ext.user_default.flip_fluid"
    else:
        r = bpy.ops.preferences.addon_install(filepath=zpath)
        eq(r, {"FINISHED"}, "legacy add-on install")
        name = "flip_fluid"
        addon_utils.enable(name, default_set=True)
    check(name in bpy.context.preferences.addons.keys(), "%s not enabled" % name)
    mod = sys.modules[name]
    check(os.path.abspath(mod.__file__).startswith(os.path.join(TMP, "user")),
          "add-on loaded from %s, not from the installed copy" % mod.__file__)
    check(hasattr(bpy.ops.import_scene, "flip_cache"), "import operator missing")
    check(any(getattr(h, "__name__", "") == "flip_frame_change_pre"
              for h in bpy.app.handlers.frame_change_pre), "frame handler not registered")
    STATE["module"] = name
    STATE["cache"] = sys.modules[name + ".cache"]
    STATE["mesh"] = sys.modules[name + ".mesh"]
    STATE["compat"] = sys.modules[name + ".compat"]



def setUpModule():
    install_addon()


class InstallTest(unittest.TestCase):
    """The zip installs (legacy add-on before 4.2, extension from 4.2) and registers."""

    def test_installed_copy_is_used(self):
        name = STATE["module"]
        check(name in bpy.context.preferences.addons.keys(), "%s not enabled" % name)
        eq(name, "bl_ext.user_default.flip_fluid" if V >= (4, 2, 0) else "flip_fluid",
           "add-on module name")
        check(os.path.abspath(sys.modules[name].__file__).startswith(os.path.join(TMP, "user")),
              "add-on loaded from %s" % sys.modules[name].__file__)

    def test_extension_manifest_validates(self):
        """Blender's own strict extension validator (what `blender -c extension validate` runs)."""
        try:
            import bl_pkg
        except ImportError:
            raise unittest.SkipTest("no extension system in this Blender (legacy add-on only)")
        tool = os.path.join(os.path.dirname(bl_pkg.__file__), "cli", "blender_ext.py")
        check(os.path.isfile(tool), "no %s" % tool)
        zpath = [os.path.join(TMP, "dist", f) for f in os.listdir(os.path.join(TMP, "dist"))
                 if f.endswith(".zip")][0]
        py = sys.executable if "python" in os.path.basename(sys.executable) else shutil.which("python3")
        p = subprocess.run([py, tool, "validate", zpath], capture_output=True, text=True, timeout=60)
        check(p.returncode == 0, "extension validate failed: %s %s" % (p.stdout, p.stderr))


class CompatTest(unittest.TestCase):
    """What compat.py answers on this Blender, and that the add-on's path for it works.

    The expected answers are written per version here, so a Blender that changes an
    API shows up as a failing case rather than as a broken import."""

    def setUp(self):
        self.c = STATE["compat"]

    def test_packaging(self):
        eq(self.c.uses_extension_system(), V >= (4, 2, 0), "extension system (4.2+)")
        init = sys.modules[STATE["module"]]
        folder = os.path.dirname(init.__file__)
        # the extension system drops bl_info from the module it loads; legacy keeps it
        eq(hasattr(init, "bl_info"), V < (4, 2, 0), "bl_info kept by the legacy loader only")
        check('"blender": (3, 4, 0)' in open(os.path.join(folder, "__init__.py")).read(),
              "bl_info minimum 3.4 (legacy install)")
        toml = open(os.path.join(folder, "blender_manifest.toml")).read()
        check('blender_version_min = "4.2.0"' in toml, "extension manifest minimum 4.2")

    def test_node_and_interface_apis(self):
        eq(self.c.has_interface_api(), V >= (4, 0, 0), "NodeTreeInterface (4.0+)")
        eq(self.c.has_import_ply_node(), V >= (4, 3, 0), "GeometryNodeImportPLY (4.3+)")
        ng = self.c.new_geometry_group("compat probe")
        try:
            if V >= (4, 0, 0):
                socks = sorted((i.in_out, i.socket_type) for i in ng.interface.items_tree
                               if i.item_type == "SOCKET")
                eq(socks, [("INPUT", "NodeSocketGeometry"), ("OUTPUT", "NodeSocketGeometry")],
                   "group interface")
            else:
                eq([s.bl_socket_idname for s in ng.inputs], ["NodeSocketGeometry"], "inputs")
                eq([s.bl_socket_idname for s in ng.outputs], ["NodeSocketGeometry"], "outputs")
            # every node type the add-on's trees create exists here
            for t in ("GeometryNodeMeshToPoints", "GeometryNodeSetMaterial", "ShaderNodeMath",
                      "FunctionNodeCompare", "FunctionNodeBooleanMath", "GeometryNodeSwitch"):
                ng.nodes.new(t)
            if self.c.has_import_ply_node():
                for t in ("GeometryNodeInputSceneTime", "FunctionNodeValueToString",
                          "FunctionNodeSliceString", "FunctionNodeReplaceString",
                          "GeometryNodeImportPLY", "GeometryNodeInputNamedAttribute",
                          "GeometryNodeStoreNamedAttribute", "ShaderNodeCombineXYZ",
                          "GeometryNodeInputIndex", "GeometryNodeIsViewport",
                          "GeometryNodeDeleteGeometry", "GeometryNodeRemoveAttribute",
                          "GeometryNodeSetShadeSmooth"):
                    ng.nodes.new(t)
                imp = [n for n in ng.nodes if n.bl_idname == "GeometryNodeImportPLY"][0]
                check(imp.inputs.get("Path") is not None, "Import PLY has a Path input")
                sw = [n for n in ng.nodes if n.bl_idname == "GeometryNodeSwitch"][0]
                sw.input_type = "GEOMETRY"
                for name in ("Switch", "True", "False"):
                    check(sw.inputs.get(name) is not None, "Switch input %r" % name)
        finally:
            bpy.data.node_groups.remove(ng)

    def test_ply_node_keeps_id(self):
        """compat.ply_node_keeps_id (Blender's PLY reader keeps a property named `id`,
        as a float, in 5.0+; 4.x drops it) agrees with what the Import PLY node does
        here: a behaviour with no RNA trace, so the answer goes by the version and this
        case probes it."""
        if not self.c.has_import_ply_node():
            raise unittest.SkipTest("no Import PLY geometry node before Blender 4.3")
        d = os.path.join(TMP, "probe_id")
        make_cache.make_cache(d, frames=1, count=20)
        ng = self.c.new_geometry_group("probe id")
        me = bpy.data.meshes.new("probe id")
        ob = bpy.data.objects.new("probe id", me)
        bpy.context.scene.collection.objects.link(ob)
        try:
            go = [n for n in ng.nodes if n.bl_idname == "NodeGroupOutput"]
            go = go[0] if go else ng.nodes.new("NodeGroupOutput")
            imp = ng.nodes.new("GeometryNodeImportPLY")
            imp.inputs["Path"].default_value = os.path.join(d, "points", "frame_000001.ply")
            ng.links.new(imp.outputs[0], go.inputs[0])
            ob.modifiers.new("probe", "NODES").node_group = ng
            geo = ob.evaluated_get(bpy.context.evaluated_depsgraph_get()).evaluated_geometry()
            eq(len(geo.mesh.vertices), 20, "probe PLY imported")
            kept = geo.mesh.attributes.get("id") is not None
            eq(self.c.ply_node_keeps_id(), kept, "Import PLY keeps `id`")
            eq(kept, V >= (5, 0, 0), "kept from 5.0 on")
        finally:
            bpy.data.objects.remove(ob)
            bpy.data.meshes.remove(me)
            bpy.data.node_groups.remove(ng)

    def test_mesh_data_paths(self):
        me = bpy.data.meshes.new("compat probe")
        try:
            me.vertices.add(3)
            self.c.set_positions(me, array.array("f", range(9)))
            eq(me.attributes.get("position") is not None, V >= (3, 5, 0), "position attribute")
            eq(tuple(me.vertices[2].co), (6.0, 7.0, 8.0), "positions")
            me.loops.add(3)
            self.c.set_corner_verts(me, array.array("i", [0, 1, 2]))
            me.polygons.add(1)
            me.polygons.foreach_set("loop_start", array.array("i", [0]))
            eq(self.c.polygon_sizes_writable(), V < (4, 0, 0), "loop_total writable (< 4.0)")
            if self.c.polygon_sizes_writable():
                me.polygons.foreach_set("loop_total", array.array("i", [3]))
            me.update(calc_edges=True)
            eq(tuple(me.polygons[0].vertices), (0, 1, 2), "face corners")
            self.c.shade_smooth(me, 1)
            check(me.polygons[0].use_smooth, "smooth")
            a = self.c.set_point_attribute(me, "velocity", "FLOAT_VECTOR", "vector",
                                           array.array("f", [1.0] * 9))
            eq((a.data_type, a.domain), ("FLOAT_VECTOR", "POINT"), "velocity attribute")
        finally:
            bpy.data.meshes.remove(me)

    def test_ply_importer(self):
        op, name = self.c.ply_import_operator()
        eq(name, "wm.ply_import" if V >= (4, 0, 0) else "import_mesh.ply", "Blender's PLY importer")

    def test_eevee_engine_id(self):
        scene = bpy.context.scene
        eid = self.c.eevee_engine_id(scene)
        eq(eid, "BLENDER_EEVEE_NEXT" if (4, 2, 0) <= V < (5, 0, 0) else "BLENDER_EEVEE",
           "Eevee identifier (Eevee Next in 4.2 - 4.5)")
        old = scene.render.engine
        scene.render.engine = eid
        eq(scene.render.engine, eid, "engine set")
        scene.render.engine = old

    def test_headless_eevee(self):
        """headless.py --engine eevee picks this version's Eevee (Eevee Next in 4.2 - 4.5);
        not rendered: Eevee needs a GPU (and 3.4's draws no points in background mode)."""
        d = os.path.join(TMP, "cache_eevee")
        make_cache.make_cache(d, frames=2, count=50)
        build_headless_scene(d, False, extra=["--engine", "eevee"])
        eq(bpy.context.scene.render.engine, self.c.eevee_engine_id(), "headless Eevee engine")
        build_headless_scene(d, False)
        eq(bpy.context.scene.render.engine, "CYCLES", "headless default engine")

    def test_water_material(self):
        mat = sys.modules[STATE["module"] + ".material"].water_material()
        check(mat.node_tree is not None, "material has a node tree")
        bsdf = [n for n in mat.node_tree.nodes if n.type == "BSDF_PRINCIPLED"]
        eq(len(bsdf), 1, "Principled BSDF")
        tr = self.c.node_input(bsdf[0], "Transmission Weight", "Transmission")
        check(tr is not None, "transmission socket (renamed in 4.0)")
        close(tr.default_value, 1.0, 1e-6, "transmission set")
        close(self.c.node_input(bsdf[0], "IOR").default_value, 1.333, 1e-5, "IOR")


class WorldOffsetTest(unittest.TestCase):
    """Frames are grid-local; the object goes where the scene's domain was."""

    def test_object_at_the_world_offset(self):
        for name, off, expect in (("cache_off", (1.5, -2.0, 0.25), (1.5, -2.0, 0.25)),
                                  ("cache_utm", (500000.0, 4000000.0, 120.0), (0.0, 0.0, 0.0))):
            d = os.path.join(TMP, name)
            make_cache.make_cache(d, frames=2, count=50, world_offset=off)
            new_scene()
            r = bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json"))
            eq(r, {"FINISHED"}, "import " + name)
            obj = bpy.context.object
            for a in range(3):
                close(obj.location[a], expect[a], 1e-6, "%s location[%d]" % (name, a))
                close(obj["flip_world_offset"][a], off[a], 1e-6, "%s offset[%d]" % (name, a))


class PointsTimelineTest(unittest.TestCase):
    """A generated cache in points mode: attributes, timeline, modes."""

    def test_import_points(self):
        d = os.path.join(TMP, "cache_a")
        make_cache.make_cache(d, frames=4, count=500, mesh=True)
        STATE["cache_a"] = d
        scene = new_scene()
        scene.render.fps = 24
        r = bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json"))
        eq(r, {"FINISHED"}, "import")
        obj = bpy.context.object
        STATE["obj"] = obj
        check(obj.flip_cache.is_cache, "not a cache object")
        m = json.load(open(os.path.join(d, "cache.json")))
        eq(len(obj.data.vertices), m["frames"][0]["count"], "vertex count (frame 1)")
        compare_to_ply(obj, os.path.join(d, m["frames"][0]["points"]))
        mod = obj.modifiers.get("FLIP Points")
        check(mod is not None and mod.type == "NODES", "no Geometry Nodes modifier")
        m2p = [n for n in mod.node_group.nodes if n.bl_idname == "GeometryNodeMeshToPoints"]
        eq(len(m2p), 1, "Mesh to Points nodes")
        close(m2p[0].inputs["Radius"].default_value, m["particle_radius"], 1e-9, "radius")
        check(obj.data.materials and obj.data.materials[0].name == "FLIP Water", "material")
        # the scene's fps and range are the user's: import leaves them unless asked
        # (set_scene_range, tested in test_shot.py)
        eq((scene.render.fps, scene.frame_start, scene.frame_end), (24, 1, 250),
           "scene fps and frame range untouched by import")
        eq(obj.flip_cache.loaded_frame, 1, "loaded frame")
        scene.render.fps = 30
        scene.frame_start, scene.frame_end = 1, 4

    def test_evaluated_point_cloud(self):
        obj = cache_obj()
        dg = bpy.context.evaluated_depsgraph_get()
        ev = obj.evaluated_get(dg)
        n = len(obj.data.vertices)
        if hasattr(ev, "evaluated_geometry"):  # 4.4+
            geo = ev.evaluated_geometry()
            pc = geo.pointcloud
            check(pc is not None, "no point cloud in the evaluated geometry")
            eq(len(pc.points), n, "points after Mesh to Points")
            check("velocity" in pc.attributes, "velocity not carried to the point cloud")
        else:
            types = set()
            for inst in dg.object_instances:  # instances are valid only inside the loop
                if inst.object.original == obj or inst.object.name == obj.name:
                    types.add(inst.object.type)
            check(types, "object not in the depsgraph")
            check("POINTCLOUD" in types, "no point cloud evaluated (types %s)" % types)

    def test_frame_set_loads_frame(self):
        obj = cache_obj()
        d = STATE["cache_a"]
        scene = bpy.context.scene
        for f in (3, 2, 4):
            scene.frame_set(f)
            eq(obj.flip_cache.loaded_frame, f, "loaded frame after frame_set(%d)" % f)
            eq(len(obj.data.vertices), make_cache.point_count(f, 500), "count at frame %d" % f)
        compare_to_ply(obj, os.path.join(d, "points/frame_000004.ply"))

    @full_tier
    def test_follows_rewritten_cache(self):
        """A bake rewriting the cache (manifest rewritten) makes the shown frame reload."""
        d = os.path.join(TMP, "cache_rebake")
        make_cache.make_cache(d, frames=2, count=60)
        scene = bpy.context.scene
        scene.frame_set(2)
        eq(bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json")), {"FINISHED"},
           "import")
        obj = bpy.context.object
        ply_mod = sys.modules[addon_module() + ".io.ply"]
        n = make_cache.point_count(2, 60)
        f2 = os.path.join(d, "points", "frame_000002.ply")
        co = array.array("f", [5.0 + 0.001 * i for i in range(3 * n)])
        ply_mod.write_points(f2, co, array.array("f", bytes(12 * n)), range(n))
        scene.frame_set(2)
        co_now, _v, _i = mesh_values(obj.data)
        check(co_now[0] != 5.0, "no reload while cache.json is unchanged (frame cache works)")
        mpath = os.path.join(d, "cache.json")
        data = open(mpath, "rb").read()
        open(mpath, "wb").write(data)
        st = os.stat(mpath)
        os.utime(mpath, ns=(st.st_atime_ns, st.st_mtime_ns + 2_000_000_000))
        scene.frame_set(2)
        compare_to_ply(obj, f2)
        bpy.data.objects.remove(obj)
        bpy.context.view_layer.objects.active = cache_obj()

    def test_offset_speed_hold(self):
        obj = cache_obj()
        s = obj.flip_cache
        scene = bpy.context.scene
        s.frame_offset = 2
        scene.frame_set(1)
        eq(s.loaded_frame, 1, "held first frame before the offset start")
        scene.frame_set(5)
        eq(s.loaded_frame, 3, "offset 2: scene 5 -> cache 3")
        s.hold_start = False
        scene.frame_set(2)
        eq(len(obj.data.vertices), 0, "no hold_start: nothing before the cache")
        eq(s.loaded_frame, 0, "loaded frame 0 when nothing is shown")
        scene.frame_set(3)
        eq(len(obj.data.vertices), make_cache.point_count(1, 500), "scene 3 -> cache 1")
        scene.frame_set(40)
        eq(s.loaded_frame, 4, "hold last frame")
        s.hold_end = False
        eq(len(obj.data.vertices), 0, "no hold_end (update on change): nothing after the cache")
        s.frame_offset = 0
        s.speed = 0.5
        scene.frame_set(4)
        eq(s.loaded_frame, 2, "speed 0.5: scene 4 -> cache 2")
        scene.frame_set(7)
        eq(s.loaded_frame, 4, "speed 0.5: scene 7 -> cache 4")
        s.speed = 1.0
        s.hold_start = s.hold_end = True
        scene.frame_set(2)
        eq(s.loaded_frame, 2, "back to identity")

    def test_frame_current_assignment_alone_does_not_load(self):
        # documents the Blender behaviour scripts must know: use frame_set
        obj = cache_obj()
        scene = bpy.context.scene
        scene.frame_set(2)
        scene.frame_current = 3
        eq(obj.flip_cache.loaded_frame, 2, "assignment did not fire the handler")
        scene.frame_set(3)
        eq(obj.flip_cache.loaded_frame, 3, "frame_set fired it")

    @full_tier
    def test_preview_every_kth(self):
        obj = cache_obj()
        s = obj.flip_cache
        scene = bpy.context.scene
        scene.frame_set(2)
        s.preview_step = 7
        s.use_preview = True
        n = make_cache.point_count(2, 500)
        eq(len(obj.data.vertices), len(range(0, n, 7)), "preview count")
        compare_to_ply(obj, os.path.join(STATE["cache_a"], "points/frame_000002.ply"), step=7)
        _co, _v, ids = mesh_values(obj.data)
        eq(list(ids[:4]), [0, 7, 14, 21], "every 7th id")
        c = STATE["mesh"]
        c.rendering = True  # what render_init sets: renders load every particle
        try:
            scene.frame_set(3)
            eq(len(obj.data.vertices), make_cache.point_count(3, 500), "full count while rendering")
        finally:
            c.rendering = False
        s.use_preview = False
        eq(len(obj.data.vertices), make_cache.point_count(3, 500), "preview off")

    @full_tier
    def test_panel_draws(self):
        obj = cache_obj()
        panel_cls = getattr(bpy.types, "OBJECT_PT_flip_cache", None)
        check(panel_cls is not None, "panel not registered")
        m = STATE["cache"].object_manifest(obj)
        eq((len(m.frames), m.complete, m.fps), (4, True, 30.0), "panel data from the manifest")
        r = bpy.ops.flip.check()
        eq(r, {"FINISHED"}, "check operator")
        r = bpy.ops.flip.reload()
        eq(r, {"FINISHED"}, "reload operator")

    @full_tier
    def test_save_reopen_relative(self):
        obj = cache_obj()
        name = obj.name
        scene = bpy.context.scene
        scene.frame_set(2)
        bdir = os.path.join(TMP, "blend")
        os.makedirs(bdir, exist_ok=True)
        path = os.path.join(bdir, "scene.blend")
        bpy.ops.wm.save_as_mainfile(filepath=path)
        if V < (4, 0, 0):
            # 3.x gives save_pre no target path: relative from the next save on
            bpy.ops.wm.save_mainfile()
        eq(bpy.data.objects[name].flip_cache.cache_dir, "//../cache_a", "relative path stored")
        # move the .blend and the cache together: the relative path must find the copy
        moved = os.path.join(TMP, "moved")
        os.makedirs(os.path.join(moved, "blend"))
        shutil.copy(path, os.path.join(moved, "blend", "scene.blend"))
        shutil.copytree(STATE["cache_a"], os.path.join(moved, "cache_a"))
        bpy.ops.wm.read_homefile(use_empty=True)
        bpy.ops.wm.open_mainfile(filepath=os.path.join(moved, "blend", "scene.blend"))
        check(any(getattr(h, "__name__", "") == "flip_frame_change_pre"
                  for h in bpy.app.handlers.frame_change_pre), "frame handler gone after load")
        obj = bpy.data.objects[name]
        STATE["obj"] = obj
        scene = bpy.context.scene
        # make the copy distinguishable: frame 3 of the copy holds frame 4's file
        shutil.copy(os.path.join(moved, "cache_a", "points/frame_000004.ply"),
                    os.path.join(moved, "cache_a", "points/frame_000003.ply"))
        mpath = os.path.join(moved, "cache_a", "cache.json")
        m = json.load(open(mpath))
        m["frames"][2]["count"] = m["frames"][3]["count"]
        json.dump(m, open(mpath, "w"))
        scene.frame_set(3)
        eq(obj.flip_cache.loaded_frame, 3, "frame loads after reopen")
        eq(len(obj.data.vertices), make_cache.point_count(4, 500), "loaded from the moved copy")
        scene.frame_set(1)
        compare_to_ply(obj, os.path.join(moved, "cache_a", "points/frame_000001.ply"))
        # reopen the original: loads again, and load_post puts back a removed frame handler
        for h in [h for h in bpy.app.handlers.frame_change_pre
                  if getattr(h, "__name__", "") == "flip_frame_change_pre"]:
            bpy.app.handlers.frame_change_pre.remove(h)
        bpy.ops.wm.open_mainfile(filepath=path)
        check(any(getattr(h, "__name__", "") == "flip_frame_change_pre"
                  for h in bpy.app.handlers.frame_change_pre), "load_post did not re-register")
        obj = STATE["obj"] = bpy.data.objects[name]
        bpy.context.scene.frame_set(3)
        eq(len(obj.data.vertices), make_cache.point_count(3, 500), "original reopened")
        eq(obj.flip_cache.loaded_frame, 3, "loaded frame after reopen")


def setup_render(scene, res=32):
    scene.render.engine = "CYCLES"
    scene.cycles.samples = 1
    scene.cycles.device = "CPU"
    if hasattr(scene.cycles, "use_denoising"):
        scene.cycles.use_denoising = False
    scene.render.resolution_x = scene.render.resolution_y = res
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    if scene.camera is None:
        cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
        scene.collection.objects.link(cam)
        cam.location = (0.35, -0.9, 0.45)
        cam.rotation_euler = (1.3, 0.0, 0.0)
        scene.camera = cam
        light = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
        light.data.energy = 5.0
        scene.collection.objects.link(light)
    if scene.world is None:
        scene.world = bpy.data.worlds.new("W")
    scene.world.color = (0.0, 0.0, 0.0)
    scene.world.use_nodes = False
    # clear water in a black world is nearly invisible at 1 sample: make the test
    # material opaque and bright so the checks see the geometry, not the shading
    mat = bpy.data.materials.get("FLIP Water")
    if mat is not None and mat.node_tree is not None:
        for n in mat.node_tree.nodes:
            if n.type == "BSDF_PRINCIPLED":
                for name in ("Transmission Weight", "Transmission"):
                    if name in n.inputs:
                        n.inputs[name].default_value = 0.0
                n.inputs["Base Color"].default_value = (1.0, 1.0, 1.0, 1.0)
                n.inputs["Roughness"].default_value = 1.0


def render_pixels(scene, path):
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    check(os.path.isfile(path), "no image written: " + path)
    img = bpy.data.images.load(path)
    try:
        eq(tuple(img.size), (scene.render.resolution_x, scene.render.resolution_y), "image size")
        px = array.array("f", bytes(4 * 4 * img.size[0] * img.size[1]))
        img.pixels.foreach_get(px)
    finally:
        bpy.data.images.remove(img)
    return px


class RenderTest(unittest.TestCase):
    """Cycles renders of the points: stills, animations, the headless commands."""

    @full_tier
    def test_cycles_render(self):
        obj = cache_obj()
        scene = bpy.context.scene
        setup_render(scene)
        scene.frame_set(2)
        obj.flip_cache.particle_radius = 0.02  # bigger spheres for a 32x32 image
        t = time.perf_counter()
        with_liquid = render_pixels(scene, os.path.join(TMP, "render", "with.png"))
        TIMINGS.append("Cycles 32x32 1 sample render of %d points: %.2f s"
                       % (len(obj.data.vertices), time.perf_counter() - t))
        obj.hide_render = True
        without = render_pixels(scene, os.path.join(TMP, "render", "without.png"))
        obj.hide_render = False
        diff = sum(abs(a - b) for a, b in zip(with_liquid, without))
        check(diff > 0.01, "the liquid does not show in the render (pixel difference %g)" % diff)

    @full_tier
    def test_animation_render_fires_handler(self):
        obj = cache_obj()
        scene = bpy.context.scene
        setup_render(scene, 16)
        scene.frame_start, scene.frame_end = 2, 3
        scene.render.filepath = os.path.join(TMP, "anim", "f_####")
        seen = []

        def spy(sc, *args):
            seen.append((sc.frame_current, obj.flip_cache.loaded_frame, len(obj.data.vertices)))

        bpy.app.handlers.render_post.append(spy)
        try:
            scene.frame_set(1)
            bpy.ops.render.render(animation=True)
        finally:
            bpy.app.handlers.render_post.remove(spy)
        eq([s[:2] for s in seen], [(2, 2), (3, 3)], "frames loaded when each frame rendered")
        eq(seen[1][2], make_cache.point_count(3, 500), "frame 3 count during render")
        for f in (2, 3):
            check(os.path.isfile(os.path.join(TMP, "anim", "f_%04d.png" % f)), "frame %d image" % f)
        scene.frame_start, scene.frame_end = 1, 4

    @full_tier
    def test_headless_render_command(self):
        exe = bpy.app.binary_path
        if not exe or not os.path.isfile(exe) or "python" in os.path.basename(exe).lower() \
                or exe.endswith(".so"):
            exe = shutil.which("blender")
            if V >= (4, 0, 0):
                # the bpy module has no Blender executable of its own version; the
                # command is exercised with the blender binary in the 3.4 run
                raise unittest.SkipTest("bpy module has no blender executable of its own; the command runs "
                           "in the Blender 3.4 run, handlers during -a renders are checked above")
        check(exe, "no blender executable")
        scene = bpy.context.scene
        setup_render(scene, 16)
        scene.frame_start, scene.frame_end = 1, 4
        path = os.path.join(TMP, "blend", "headless.blend")
        bpy.ops.wm.save_as_mainfile(filepath=path)
        out = os.path.join(TMP, "headless", "frame_####")
        env = dict(os.environ, FLIP_DEBUG="1")
        for k in ("BLENDER_USER_SCRIPTS", "BLENDER_USER_CONFIG", "BLENDER_USER_EXTENSIONS"):
            env.pop(k, None)  # prove the script enables the add-on from the repo folder
        env["BLENDER_USER_SCRIPTS"] = os.path.join(TMP, "empty_scripts")
        cmd = [exe, "-b", path, "--python", os.path.join(ROOT, "blender_addon", "headless.py"),
               "-o", out, "-s", "2", "-e", "3", "-a"]
        p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120)
        log = p.stdout + p.stderr
        check(p.returncode == 0, "headless render failed (%d): %s" % (p.returncode, log[-2000:]))
        for f in (2, 3):
            check(os.path.isfile(os.path.join(TMP, "headless", "frame_%04d.png" % f)),
                  "headless frame %d missing; log: %s" % (f, log[-1500:]))
        check("loaded frame 3 of" in log, "frame 3 not loaded during the headless render: " + log[-1500:])
        # installed and enabled in the saved preferences: a plain `blender -b file.blend -a`
        bpy.ops.wm.save_userpref()
        env2 = dict(os.environ, FLIP_DEBUG="1")  # the throw-away user folders of this test
        out2 = os.path.join(TMP, "headless_prefs", "frame_####")
        p = subprocess.run([exe, "-b", path, "-o", out2, "-s", "3", "-e", "4", "-a"],
                           capture_output=True, text=True, env=env2, timeout=120)
        log = p.stdout + p.stderr
        check(p.returncode == 0 and "loaded frame 4 of" in log,
              "plain -a render with the add-on in the preferences: " + log[-1500:])
        check(os.path.isfile(os.path.join(TMP, "headless_prefs", "frame_0004.png")), "prefs frame 4")
        # one frame with -f
        cmd = [exe, "-b", path, "--python", os.path.join(ROOT, "blender_addon", "headless.py"),
               "-o", out, "-f", "4"]
        p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120)
        log = p.stdout + p.stderr
        check(p.returncode == 0 and os.path.isfile(os.path.join(TMP, "headless", "frame_0004.png")),
              "headless -f 4 failed: " + log[-1500:])
        check("loaded frame 4 of" in log, "frame 4 not loaded for -f 4: " + log[-1500:])


class SurfaceModeTest(unittest.TestCase):
    """The same object switched to the meshed surface."""

    def test_surface_mode(self):
        obj = cache_obj()
        s = obj.flip_cache
        scene = bpy.context.scene
        scene.frame_set(2)
        s.display_mode = "SURFACE"
        me = obj.data
        verts, tris = make_cache.mesh_data(2)
        eq((len(me.vertices), len(me.polygons)), (len(verts), len(tris)), "surface mesh size")
        eq(sorted(tuple(p.vertices) for p in me.polygons), sorted(tris), "triangles")
        co, vel, _ids = mesh_values(me)
        for i, v in enumerate(verts):
            for k in range(3):
                close(co[3 * i + k], v[k], 1e-6, "surface vertex")
                close(vel[3 * i + k], v[6 + k], 1e-6, "surface velocity")
        check(all(p.use_smooth for p in me.polygons), "smooth shading")
        check(obj.modifiers.get("FLIP Points") is None, "points modifier left in surface mode")
        scene.frame_set(3)
        co3, _v, _i = mesh_values(me)
        close(co3[0], make_cache.mesh_data(3)[0][0][0], 1e-6, "surface follows the frame")
        s.display_mode = "POINTS"
        eq(len(me.vertices), make_cache.point_count(3, 500), "back to points")
        check(obj.modifiers.get("FLIP Points") is not None, "points modifier restored")


class ErrorReportTest(unittest.TestCase):
    """Problems are one-line reports naming the file, never tracebacks."""

    def test_surface_mode_without_meshes_reports(self):
        d = os.path.join(TMP, "cache_nomesh")
        make_cache.make_cache(d, frames=2, count=50)
        msg = op_error(bpy.ops.import_scene.flip_cache, filepath=os.path.join(d, "cache.json"),
                       display_mode="SURFACE")
        check("cache.json" in msg and "surface" in msg, msg)

    def test_error_missing_cache(self):
        path = os.path.join(TMP, "does_not_exist", "cache.json")
        msg = op_error(bpy.ops.import_scene.flip_cache, filepath=path)
        check(path in msg and "not found" in msg, msg)

    def test_error_bad_manifest(self):
        d = os.path.join(TMP, "cache_bad")
        make_cache.make_cache(d, frames=2, count=50)
        p = os.path.join(d, "cache.json")
        m = json.load(open(p))
        m["format"] = "something-else"
        json.dump(m, open(p, "w"))
        msg = op_error(bpy.ops.import_scene.flip_cache, filepath=p)
        check(p in msg and "format" in msg, msg)
        with open(p, "w") as f:
            f.write('{"format": "flip-cache", ')
        msg = op_error(bpy.ops.import_scene.flip_cache, filepath=p)
        check(p in msg and "JSON" in msg, msg)

    def test_error_truncated_ply(self):
        d = os.path.join(TMP, "cache_trunc")
        make_cache.make_cache(d, frames=3, count=80)
        scene = bpy.context.scene
        scene.frame_set(1)
        f1 = os.path.join(d, "points", "frame_000001.ply")
        data = open(f1, "rb").read()
        open(f1, "wb").write(data[:-13])
        n_before = len(bpy.data.objects)
        msg = op_error(bpy.ops.import_scene.flip_cache, filepath=os.path.join(d, "cache.json"))
        check(f1 in msg and "truncated" in msg, msg)
        eq(len(bpy.data.objects), n_before, "no half-made object left")
        open(f1, "wb").write(data)
        f3 = os.path.join(d, "points", "frame_000003.ply")
        data3 = open(f3, "rb").read()
        open(f3, "wb").write(data3[:-5])
        r = bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json"))
        eq(r, {"FINISHED"}, "import with a damaged later frame (warning)")
        obj = bpy.context.object
        scene.frame_set(3)  # the handler must not raise: the error goes to status
        check(f3 in obj.flip_cache.status, "status names the bad file: " + obj.flip_cache.status)
        eq(len(obj.data.vertices), 0, "bad frame shows nothing")
        msg = op_error(bpy.ops.flip.reload)
        check(f3 in msg, msg)
        msg = op_error(bpy.ops.flip.check)
        check(f3 in msg, msg)
        scene.frame_set(2)
        eq(obj.flip_cache.status, "", "status cleared on a good frame")
        eq(len(obj.data.vertices), make_cache.point_count(2, 80), "good frame loads")
        bpy.data.objects.remove(obj)


def fake_flip():
    path = os.path.join(HERE, "fake_flip.py")
    os.chmod(path, 0o755)
    return path


def set_binary(path):
    prefs = bpy.context.preferences.addons[addon_module()].preferences
    prefs.flip_binary = path


class BakeOperatorTest(unittest.TestCase):
    """The bake operator against tests/blender/fake_flip.py."""

    @full_tier
    def test_bake_blocking(self):
        set_binary(fake_flip())
        scene_json = os.path.join(TMP, "scene_ok.json")
        open(scene_json, "w").write('{"name": "ok"}')
        out = os.path.join(TMP, "bake_out")
        n = len(bpy.data.objects)
        r = bpy.ops.flip.bake(scene_path=scene_json, output_dir=out, frames=3, blocking=True)
        eq(r, {"FINISHED"}, "bake")
        eq(len(bpy.data.objects), n + 1, "baked cache imported")
        obj = bpy.context.object
        check(obj.flip_cache.is_cache, "imported object")
        eq(len(obj.data.vertices), make_cache.point_count(bpy.context.scene.frame_current, 200)
           if bpy.context.scene.frame_current <= 3 else make_cache.point_count(3, 200), "baked count")
        # baking again into the same folder refreshes that object instead of adding one
        r = bpy.ops.flip.bake(scene_path=scene_json, output_dir=out, frames=2, blocking=True)
        eq(len(bpy.data.objects), n + 1, "re-bake reuses the object")
        bpy.data.objects.remove(obj)

    @full_tier
    def test_bake_errors_reported(self):
        set_binary(fake_flip())
        bad = os.path.join(TMP, "scene_fail.json")
        open(bad, "w").write('{"fail": true}')
        msg = op_error(bpy.ops.flip.bake, scene_path=bad, output_dir=os.path.join(TMP, "bake_bad"),
                       blocking=True)
        check("flip bake failed" in msg and "invalid field 'fail'" in msg, msg)
        msg = op_error(bpy.ops.flip.bake, scene_path=os.path.join(TMP, "nope.json"),
                       output_dir=os.path.join(TMP, "bake_bad"), blocking=True)
        check("nope.json" in msg and "not found" in msg, msg)
        set_binary(os.path.join(TMP, "no", "such", "flip"))
        ok = os.path.join(TMP, "scene_ok.json")
        msg = op_error(bpy.ops.flip.bake, scene_path=ok, output_dir=os.path.join(TMP, "bake_bad"),
                       blocking=True)
        check("flip binary not found" in msg, msg)
        set_binary(fake_flip())

    @full_tier
    def test_bake_job_polling(self):
        # the non-blocking (modal) operator drives this job from a timer
        ops_mod = sys.modules[addon_module() + ".operators"]
        scene_json = os.path.join(TMP, "scene_ok.json")
        out = os.path.join(TMP, "bake_poll")
        os.environ["FAKE_FLIP_DELAY"] = "0.3"
        try:
            job = ops_mod.BakeJob(fake_flip(), scene_json, out, frames=4)
            job.start()
            progress = []
            deadline = time.monotonic() + 30
            while job.poll() is None and time.monotonic() < deadline:
                p = job.progress()
                if p and (not progress or progress[-1] != p):
                    progress.append(p)
                time.sleep(0.05)
        finally:
            os.environ.pop("FAKE_FLIP_DELAY", None)
        eq(job.returncode, 0, "job exit status")
        check(len(progress) >= 2 and progress[0][0] < progress[-1][0],
              "progress seen while running: %r" % progress)
        check("frame 4/4" in job.output_tail(), "process output captured: " + job.output_tail())
        job.cleanup()
        # cancel
        os.environ["FAKE_FLIP_DELAY"] = "2"
        try:
            job = ops_mod.BakeJob(fake_flip(), scene_json, os.path.join(TMP, "bake_cancel"), frames=4)
            job.start()
            time.sleep(0.5)
            job.cancel()
        finally:
            os.environ.pop("FAKE_FLIP_DELAY", None)
        check(job.returncode is not None and job.returncode != 0, "cancelled job stopped")
        job.cleanup()


class FakeLayout:
    """Records panel drawing; checks every drawn property exists on its data."""

    def __init__(self, log):
        self.log = log
        self.enabled = True

    def prop(self, data, name, **kw):
        check(name in data.bl_rna.properties, "panel draws unknown property %r" % name)
        self.log.append(("prop", name))

    def operator(self, idname, **kw):
        mod, _, op = idname.partition(".")
        check(hasattr(getattr(bpy.ops, mod), op), "panel shows unknown operator %r" % idname)
        self.log.append(("operator", idname))

    def label(self, text="", **kw):
        self.log.append(("label", text))

    def box(self):
        return self

    def column(self, **kw):
        return self

    def row(self, **kw):
        return self

    def separator(self, **kw):
        pass


class FakeContext:
    """bpy.context with a window, a window manager and a workspace that record calls."""

    def __init__(self, **over):
        self.__dict__.update(over)

    def __getattr__(self, name):
        return getattr(bpy.context, name)


class PanelDrawTest(unittest.TestCase):
    """Panels draw only existing properties and operators."""

    @full_tier
    def test_panels_draw(self):
        obj = cache_obj()
        mods = sys.modules[addon_module() + ".panels"]
        log = []
        ctx = FakeContext(object=obj)
        check(mods.OBJECT_PT_flip_cache.poll(ctx), "object panel poll")
        mods.OBJECT_PT_flip_cache.draw(FakeContext(layout=FakeLayout(log)), ctx)
        labels = " ".join(t for k, t in log if k == "label")
        m = STATE["cache"].object_manifest(obj)
        for text in ("Frames: 4 listed", "Particles per frame: 491..500", "Domain:", "fps 30",
                     "Surface meshes: yes"):
            check(text in labels, "panel lacks %r: %s" % (text, labels))
        check(("operator", "flip.reload") in log, "reload button")
        check(("prop", "display_mode") in log, "display mode")
        mods.SCENE_PT_flip_bake.draw(FakeContext(layout=FakeLayout(log)), ctx)
        check(("operator", "flip.bake") in log, "bake button")
        eq(m.complete, True, "complete")


class FakeWM:
    def __init__(self):
        self.calls = []

    def event_timer_add(self, step, window=None):
        self.calls.append("timer_add")
        return "TIMER"

    def event_timer_remove(self, t):
        self.calls.append("timer_remove")

    def modal_handler_add(self, op):
        self.calls.append("modal")

    def progress_begin(self, a, b):
        self.calls.append("progress_begin")

    def progress_update(self, v):
        self.calls.append(("progress", v))

    def progress_end(self):
        self.calls.append("progress_end")


class FakeWorkspace:
    def __init__(self):
        self.texts = []

    def status_text_set(self, text):
        self.texts.append(text)


class ModalBakeTest(unittest.TestCase):
    """The interactive bake path, driven with a fake window and timer events."""

    @full_tier
    def test_modal_bake_driven_by_timer(self):
        """The interactive (non-blocking) bake path, with a fake window and timer events."""
        ops_mod = sys.modules[addon_module() + ".operators"]
        cls = ops_mod.FLIP_OT_bake
        set_binary(fake_flip())
        scene_json = os.path.join(TMP, "scene_ok.json")
        open(scene_json, "w").write('{"name": "ok"}')
        out = os.path.join(TMP, "bake_modal")
        wm, ws = FakeWM(), FakeWorkspace()
        ctx = FakeContext(window="WINDOW", window_manager=wm, workspace=ws)
        reports = []

        class Self:  # stands in for the operator instance (properties + bound methods)
            scene_path = scene_json
            output_dir = out
            frames = 4
            blocking = False
            import_result = True
            display_mode = "POINTS"
            _job = None
            _timer = None

            def report(self, kind, msg):
                reports.append((set(kind), msg))

        me = Self()
        for name in ("_resolve", "_stop_ui", "_finish", "modal", "execute"):
            setattr(me, name, getattr(cls, name).__get__(me))
        n_objects = len(bpy.data.objects)
        os.environ["FAKE_FLIP_DELAY"] = "0.2"
        try:
            eq(me.execute(ctx), {"RUNNING_MODAL"}, "execute starts the bake and returns at once")
            check(me._job.poll() is None, "process still running after execute")
            result = None
            deadline = time.monotonic() + 30
            while time.monotonic() < deadline:
                result = me.modal(ctx, type("E", (), {"type": "TIMER"})())
                if result != {"PASS_THROUGH"}:
                    break
                time.sleep(0.1)
        finally:
            os.environ.pop("FAKE_FLIP_DELAY", None)
        eq(result, {"FINISHED"}, "modal finishes")
        check(any(t and "frame" in t and "/ 4" in t for t in ws.texts),
              "status bar progress: %r" % ws.texts[-3:])
        check(ws.texts[-1] is None, "status bar cleared")
        check("timer_remove" in wm.calls and "progress_end" in wm.calls, "timer/progress cleaned up")
        check(any(isinstance(c, tuple) and c[1] > 0 for c in wm.calls), "progress updates")
        eq(len(bpy.data.objects), n_objects + 1, "bake result imported")
        check(any("Imported" in m for _k, m in reports), "import reported: %r" % reports)
        # Esc cancels a running bake
        os.environ["FAKE_FLIP_DELAY"] = "2"
        try:
            me._job = None
            me.output_dir = os.path.join(TMP, "bake_modal_cancel")
            eq(me.execute(ctx), {"RUNNING_MODAL"}, "second bake starts")
            job = me._job
            eq(me.modal(ctx, type("E", (), {"type": "ESC"})()), {"CANCELLED"}, "Esc cancels")
            check(job.returncode is not None, "process ended on cancel")
            check(any("cancelled" in m for _k, m in reports), "cancel reported")
        finally:
            os.environ.pop("FAKE_FLIP_DELAY", None)
        bpy.data.objects.remove(bpy.context.view_layer.objects.active)


class MotionBlurTest(unittest.TestCase):
    """Cycles motion blur follows the `velocity` attribute."""

    def test_motion_blur_uses_velocity(self):
        """Cycles motion blur of the points follows the velocity attribute."""
        ply_mod = sys.modules[addon_module() + ".io.ply"]
        scene = new_scene()
        setup_render(scene, 32)
        imgs = []
        for speed in (0.0, 30.0):
            d = os.path.join(TMP, "cache_blur_%d" % speed)
            os.makedirs(os.path.join(d, "points"))
            n = 60
            co = array.array("f", [v for i in range(n) for v in (0.1 + 0.01 * i, 0.3, 0.2)])
            vel = array.array("f", [v for i in range(n) for v in (0.0, 0.0, speed)])
            ply_mod.write_points(os.path.join(d, "points", "frame_000001.ply"), co, vel, range(n))
            man = {"format": "flip-cache", "version": 1, "fps": 30.0, "frame_start": 1,
                   "frame_end": 1, "particle_radius": 0.02, "complete": True,
                   "frames": [{"frame": 1, "points": "points/frame_000001.ply", "count": n}]}
            json.dump(man, open(os.path.join(d, "cache.json"), "w"))
            for o in list(bpy.data.objects):
                if o.type == "MESH":
                    bpy.data.objects.remove(o)
            eq(bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json"),
                                               set_scene_range=False), {"FINISHED"}, "import")
            scene.render.use_motion_blur = True
            setup_render(scene, 32)  # material of the new import
            scene.frame_set(1)
            imgs.append(render_pixels(scene, os.path.join(TMP, "render", "blur_%d.png" % speed)))
        # control: the same moving points without motion blur render like the static ones
        scene.render.use_motion_blur = False
        still = render_pixels(scene, os.path.join(TMP, "render", "noblur.png"))
        control = sum(abs(a - b) for a, b in zip(imgs[0], still))
        check(control < 1e-3, "without motion blur velocity should not matter (diff %g)" % control)
        diff = sum(abs(a - b) for a, b in zip(imgs[0], imgs[1]))
        print("  motion blur pixel difference %.3f; sums %.3f %.3f" % (diff, sum(imgs[0]), sum(imgs[1])))
        check(diff > 0.05, "velocity did not change the motion-blurred render (diff %g)" % diff)


class NodeModeTest(unittest.TestCase):
    """Geometry Nodes loading mode (Import PLY node, 4.3+)."""

    def test_node_mode(self):
        if not hasattr(bpy.types, "GeometryNodeImportPLY"):
            check(not STATE["compat"].has_import_ply_node(), "capability check")
            raise unittest.SkipTest("no Geometry Nodes Import PLY node in this Blender: node mode not offered")
        scene = new_scene()
        d = STATE["cache_a"]
        r = bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json"), load_mode="NODES")
        eq(r, {"FINISHED"}, "node-mode import")
        obj = bpy.context.object
        eq(len(obj.data.vertices), 0, "the mesh itself stays empty")
        check(obj.modifiers.get("FLIP Nodes") is not None, "node modifier")
        handlers = list(bpy.app.handlers.frame_change_pre)
        for h in handlers:  # prove no Python runs per frame: take the handler out
            bpy.app.handlers.frame_change_pre.remove(h)
        try:
            for f in (2, 4, 3):
                scene.frame_set(f)
                dg = bpy.context.evaluated_depsgraph_get()
                geo = obj.evaluated_get(dg).evaluated_geometry()  # keep alive while pc is used
                pc = geo.pointcloud
                check(pc is not None, "no point cloud at frame %d" % f)
                eq(len(pc.points), make_cache.point_count(f, 500), "node-mode count at frame %d" % f)
                check("velocity" in pc.attributes, "velocity in node mode")
                rows = read_ply_points(os.path.join(d, "points/frame_%06d.ply" % f))
                pos = array.array("f", bytes(12 * len(pc.points)))
                pc.attributes["position"].data.foreach_get("vector", pos)
                vel = array.array("f", bytes(12 * len(pc.points)))
                pc.attributes["velocity"].data.foreach_get("vector", vel)
                for i in (0, 17, len(rows) - 1):
                    eq(tuple(pos[3 * i:3 * i + 3]), rows[i][:3], "node-mode position %d" % i)
                    eq(tuple(vel[3 * i:3 * i + 3]), rows[i][3:6], "node-mode velocity %d" % i)
                ida = pc.attributes.get("id")
                check(ida is not None and ida.data_type == "INT", "node-mode id attribute")
                ids = array.array("i", bytes(4 * len(pc.points)))
                ida.data.foreach_get("value", ids)
                eq(list(ids), [r[6] for r in rows], "node-mode ids")
            s = obj.flip_cache
            s.hold_end = False
            scene.frame_set(9)
            dg = bpy.context.evaluated_depsgraph_get()
            geo = obj.evaluated_get(dg).evaluated_geometry()
            pc = geo.pointcloud
            check(pc is None or len(pc.points) == 0, "node mode: nothing after the cache")
            s.hold_end = True
            s.frame_offset = 1
            scene.frame_set(3)
            dg = bpy.context.evaluated_depsgraph_get()
            geo = obj.evaluated_get(dg).evaluated_geometry()
            pc = geo.pointcloud
            eq(len(pc.points), make_cache.point_count(2, 500), "node mode offset")
            s.frame_offset = 0
            s.display_mode = "SURFACE"
            scene.frame_set(2)
            dg = bpy.context.evaluated_depsgraph_get()
            me = obj.evaluated_get(dg).to_mesh()
            eq((len(me.vertices), len(me.polygons)), (6, 8), "node-mode surface")
            obj.evaluated_get(dg).to_mesh_clear()
            # save, reopen: the node tree still loads the frames (no handler in the list)
            s.display_mode = "POINTS"
            name = obj.name
            path = os.path.join(TMP, "blend", "nodes.blend")
            os.makedirs(os.path.dirname(path), exist_ok=True)
            bpy.ops.wm.save_as_mainfile(filepath=path)
            bpy.ops.wm.open_mainfile(filepath=path)
            for h in [h for h in bpy.app.handlers.frame_change_pre
                      if getattr(h, "__name__", "") == "flip_frame_change_pre"]:
                bpy.app.handlers.frame_change_pre.remove(h)
            obj = bpy.data.objects[name]
            bpy.context.scene.frame_set(4)
            dg = bpy.context.evaluated_depsgraph_get()
            geo = obj.evaluated_get(dg).evaluated_geometry()
            eq(len(geo.pointcloud.points), make_cache.point_count(4, 500), "node mode after reopen")
        finally:
            for h in handlers:
                bpy.app.handlers.frame_change_pre.append(h)


def read_ply_whitewater(path):
    """Independent reader (struct) of the documented whitewater layout: rows
    (x y z vx vy vz id type life), found by name (33 bytes a particle today)."""
    return read_ply_points(path, POINT_NAMES + ("type", "life"))


WW_KINDS = ("SPRAY", "FOAM", "BUBBLE")
WW_MATERIALS = ("FLIP Spray", "FLIP Foam", "FLIP Bubbles")


def ww_children(obj):
    kids = {c.flip_cache.whitewater_kind: c for c in obj.children}
    eq(sorted(kids), sorted(WW_KINDS), "whitewater children of %s" % obj.name)
    return [kids[k] for k in WW_KINDS]


def attr_values(me, name, kind):
    a = me.attributes.get(name)
    check(a is not None, "%s: no %r attribute" % (me.name, name))
    eq((a.data_type, a.domain), (kind, "POINT"), "%r attribute type" % name)
    out = array.array("f" if kind == "FLOAT" else "i", bytes(4 * len(me.vertices)))
    a.data.foreach_get("value", out)
    return out


def compare_whitewater(kids, path, counts, step=1):
    """Each child holds exactly its type's particles of the file, in file order, with
    velocity, id and life; counts as the manifest's whitewater_count."""
    rows = read_ply_whitewater(path)[::step]
    for t, child in enumerate(kids):
        exp = [r for r in rows if r[7] == t]
        me = child.data
        eq(len(me.vertices), len(exp), "%s count in %s" % (child.name, path))
        if step == 1:
            eq(len(exp), counts[t], "%s: whitewater_count[%d]" % (path, t))
        if not exp:
            continue
        co, vel, ids = mesh_values(me)
        life = attr_values(me, "life", "FLOAT")
        eq(list(ids), [r[6] for r in exp], "%s ids" % child.name)
        for i, r in enumerate(exp):
            if tuple(co[3 * i:3 * i + 3]) != tuple(array.array("f", r[:3])) \
                    or tuple(vel[3 * i:3 * i + 3]) != tuple(array.array("f", r[3:6])) \
                    or life[i] != array.array("f", [r[8]])[0]:
                raise AssertionError("%s particle %d differs from %s: %r vs %r"
                                     % (child.name, i, path, (co[3 * i:3 * i + 3], life[i]), r))


class WhitewaterTest(unittest.TestCase):
    """A cache with whitewater (make_cache.py --whitewater --extras): three children
    (spray, foam, bubbles) following the cache object on the timeline; the liquid's
    extra properties as point attributes."""

    def test_import_creates_children(self):
        d = os.path.join(TMP, "cache_ww")
        make_cache.make_cache(d, frames=4, count=300, whitewater=True, extras=True,
                              world_offset=(1.5, -2.0, 0.25), mesh=True)
        STATE["cache_ww"] = d
        scene = new_scene()
        scene.frame_set(3)
        r = bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json"))
        eq(r, {"FINISHED"}, "import")
        obj = bpy.context.object
        STATE["ww_obj"] = obj.name
        kids = ww_children(obj)
        m = json.load(open(os.path.join(d, "cache.json")))
        for kind, child, mat in zip(WW_KINDS, kids, WW_MATERIALS):
            eq(child.parent, obj, "%s parent" % kind)
            check(not child.flip_cache.is_cache, "a child is not a cache object of its own")
            eq(child.name, "%s %s" % (obj.name, {"SPRAY": "Spray", "FOAM": "Foam",
                                                  "BUBBLE": "Bubbles"}[kind]), "child name")
            eq([mm.name for mm in child.data.materials], [mat], "%s default material" % kind)
            mod = child.modifiers.get("FLIP Points")
            check(mod is not None and mod.type == "NODES", "%s points modifier" % kind)
            m2p = [n for n in mod.node_group.nodes if n.bl_idname == "GeometryNodeMeshToPoints"]
            close(m2p[0].inputs["Radius"].default_value, m["whitewater"]["radius"], 1e-9,
                  "%s radius from the manifest" % kind)
            eq(mod.node_group.nodes["Set Material"].inputs["Material"].default_value.name, mat,
               "%s Set Material" % kind)
            check(child.name in scene.objects, "%s in the scene" % kind)
            for a in range(3):  # grid-local particles: the cache object's offset applies
                close(child.matrix_world.translation[a], (1.5, -2.0, 0.25)[a], 1e-6,
                      "%s world position" % kind)
        close(obj.flip_cache.whitewater_radius, m["whitewater"]["radius"], 1e-9, "radius setting")
        check(obj.flip_cache.show_whitewater, "whitewater shown by default")
        mat = bpy.data.materials["FLIP Foam"]
        check(mat.node_tree is not None and any(n.type == "BSDF_PRINCIPLED"
                                                for n in mat.node_tree.nodes), "foam shader")
        for f in (3, 1, 4, 2):
            scene.frame_set(f)
            eq(obj.flip_cache.loaded_frame, f, "cache object frame")
            eq([c.flip_cache.loaded_frame for c in kids], [f] * 3, "children follow frame %d" % f)
            e = m["frames"][f - 1]
            compare_whitewater(kids, os.path.join(d, e["whitewater"]), e["whitewater_count"])
        compare_to_ply(obj, os.path.join(d, "points/frame_000002.ply"))

    def test_liquid_extra_attributes(self):
        obj = bpy.data.objects[STATE["ww_obj"]]
        scene = bpy.context.scene
        scene.frame_set(2)
        me = obj.data
        n = make_cache.point_count(2, 300)
        eq(len(me.vertices), n, "liquid count")
        got = {name: attr_values(me, name, kind) for name, kind in
               (("speed", "FLOAT"), ("vorticity", "FLOAT"), ("age", "FLOAT"), ("source", "INT"))}
        for i in (0, 1, 150, n - 1):
            x = make_cache.point_extras(2, i)
            for k, name in enumerate(("speed", "vorticity", "age")):
                close(got[name][i], x[k], 1e-5, "%s of particle %d" % (name, i))
            eq(got["source"][i], x[3], "source of particle %d" % i)
        sources = STATE["cache"].object_manifest(obj).point_sources
        eq(sources, make_cache.POINT_SOURCES, "point_sources names")

    def test_surface_extra_attribute(self):
        """The surface's extra vertex property (the engine's `speed`) is an attribute;
        the whitewater children keep showing in surface display."""
        obj = bpy.data.objects[STATE["ww_obj"]]
        scene = bpy.context.scene
        scene.frame_set(3)
        obj.flip_cache.display_mode = "SURFACE"
        try:
            verts, _tris = make_cache.mesh_data(3)
            eq(len(obj.data.vertices), len(verts), "surface vertices")
            sp = attr_values(obj.data, "speed", "FLOAT")
            for i, v in enumerate(verts):
                close(sp[i], make_cache.mesh_speed(v), 1e-5, "surface speed %d" % i)
            eq([len(c.data.vertices) for c in ww_children(obj)],
               list(make_cache.whitewater_counts(3)), "whitewater in surface display")
        finally:
            obj.flip_cache.display_mode = "POINTS"

    def test_follows_offset_speed_hold(self):
        obj = bpy.data.objects[STATE["ww_obj"]]
        kids = ww_children(obj)
        s = obj.flip_cache
        scene = bpy.context.scene
        s.frame_offset = 2
        scene.frame_set(5)
        eq([c.flip_cache.loaded_frame for c in kids], [3] * 3, "offset 2: scene 5 -> cache 3")
        eq([len(c.data.vertices) for c in kids], list(make_cache.whitewater_counts(3)), "counts")
        s.hold_start = False
        scene.frame_set(2)
        eq([len(c.data.vertices) for c in kids], [0, 0, 0], "nothing before the cache")
        s.hold_end = False
        scene.frame_set(40)
        eq([len(c.data.vertices) for c in kids], [0, 0, 0], "nothing after the cache")
        s.hold_end = True
        eq([c.flip_cache.loaded_frame for c in kids], [4] * 3, "last frame held")
        s.frame_offset = 0
        s.speed = 0.5
        scene.frame_set(5)
        eq([c.flip_cache.loaded_frame for c in kids], [3] * 3, "speed 0.5: scene 5 -> cache 3")
        s.speed = 1.0
        s.hold_start = True
        scene.frame_set(4)
        eq([len(c.data.vertices) for c in kids], list(make_cache.whitewater_counts(4)), "back")

    def test_toggle_radius_and_user_material(self):
        obj = bpy.data.objects[STATE["ww_obj"]]
        spray, foam, bubble = ww_children(obj)
        s = obj.flip_cache
        scene = bpy.context.scene
        scene.frame_set(4)
        mine = bpy.data.materials.new("artist foam")
        foam.data.materials[0] = mine
        s.frame_offset = 1  # a settings change reconfigures every child
        s.whitewater_radius = 0.02
        s.frame_offset = 0
        eq([mm.name for mm in foam.data.materials], ["artist foam"], "user material kept")
        ng = foam.modifiers["FLIP Points"].node_group
        eq(ng.nodes["Set Material"].inputs["Material"].default_value, mine,
           "points group renders the user's material")
        eq(spray.data.materials[0].name, "FLIP Spray", "other child's default untouched")
        for c in (spray, foam, bubble):
            m2p = [n for n in c.modifiers["FLIP Points"].node_group.nodes
                   if n.bl_idname == "GeometryNodeMeshToPoints"][0]
            close(m2p.inputs["Radius"].default_value, 0.02, 1e-7, "radius follows the setting")
        s.show_whitewater = False
        eq([len(c.data.vertices) for c in (spray, foam, bubble)], [0, 0, 0], "hidden: empty")
        scene.frame_set(3)
        eq([len(c.data.vertices) for c in (spray, foam, bubble)], [0, 0, 0], "stays empty")
        s.show_whitewater = True
        eq([len(c.data.vertices) for c in (spray, foam, bubble)],
           list(make_cache.whitewater_counts(3)), "shown again")
        # a child the artist deleted is not made again by a settings change ...
        name = bubble.name
        bpy.data.objects.remove(bubble)
        s.frame_offset = 0
        eq(len(obj.children), 2, "deleted child not recreated by a settings change")
        # ... but turning Whitewater on makes the missing one
        s.show_whitewater = False
        s.show_whitewater = True
        eq(len(obj.children), 3, "Whitewater on makes the missing child")
        check(name in bpy.data.objects or any(c.flip_cache.whitewater_kind == "BUBBLE"
                                              for c in obj.children), "bubble child back")
        eq(foam.data.materials[0], mine, "user material survives the toggle")
        s.whitewater_radius = STATE["cache"].object_manifest(obj).whitewater_radius

    def test_cache_without_whitewater(self):
        d = os.path.join(TMP, "cache_no_ww")
        make_cache.make_cache(d, frames=2, count=50)
        new_scene()
        n = len(bpy.data.objects)
        eq(bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json")),
           {"FINISHED"}, "import")
        obj = bpy.context.object
        eq(len(obj.children), 0, "no whitewater children")
        eq(len(bpy.data.objects), n + 1, "one object")
        obj.flip_cache.show_whitewater = False
        obj.flip_cache.show_whitewater = True
        eq(len(obj.children), 0, "still none after the toggle")
        check(obj.data.attributes.get("speed") is None, "no extra attributes")
        bpy.data.objects.remove(obj)

    def test_import_without_whitewater_option(self):
        new_scene()
        eq(bpy.ops.import_scene.flip_cache(filepath=os.path.join(STATE["cache_ww"], "cache.json"),
                                           show_whitewater=False), {"FINISHED"}, "import")
        obj = bpy.context.object
        eq(len(obj.children), 0, "show_whitewater=False: no children")
        obj.flip_cache.show_whitewater = True
        kids = ww_children(obj)
        bpy.context.scene.frame_set(2)
        eq([len(c.data.vertices) for c in kids], list(make_cache.whitewater_counts(2)),
           "made and filled when turned on")

    def test_damaged_whitewater_frame(self):
        d = os.path.join(TMP, "cache_ww_bad")
        make_cache.make_cache(d, frames=3, count=60, whitewater=True)
        f3 = os.path.join(d, "whitewater", "frame_000003.ply")
        data = open(f3, "rb").read()
        open(f3, "wb").write(data[:-7])
        scene = new_scene()
        r = bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json"))
        eq(r, {"FINISHED"}, "import with a damaged whitewater frame (warning)")
        obj = bpy.context.object
        kids = ww_children(obj)
        scene.frame_set(3)
        check(f3 in obj.flip_cache.status, "status names the file: " + obj.flip_cache.status)
        eq(len(obj.data.vertices), make_cache.point_count(3, 60), "the liquid still loads")
        eq([len(c.data.vertices) for c in kids], [0, 0, 0], "bad whitewater frame shows nothing")
        msg = op_error(bpy.ops.flip.check)
        check(f3 in msg, msg)
        scene.frame_set(2)
        eq(obj.flip_cache.status, "", "status cleared on a good frame")
        eq([len(c.data.vertices) for c in kids], list(make_cache.whitewater_counts(2)), "good")

    @full_tier
    def test_preview_panel_save_reopen(self):
        scene = new_scene()
        d = STATE["cache_ww"]
        eq(bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json")), {"FINISHED"},
           "import")
        obj = bpy.context.object
        kids = ww_children(obj)
        scene.frame_set(4)
        obj.flip_cache.preview_step = 4
        obj.flip_cache.use_preview = True
        compare_whitewater(kids, os.path.join(d, "whitewater/frame_000004.ply"), None, step=4)
        obj.flip_cache.use_preview = False
        mods = sys.modules[addon_module() + ".panels"]
        log = []
        mods.OBJECT_PT_flip_cache.draw(FakeContext(layout=FakeLayout(log)), FakeContext(object=obj))
        labels = " ".join(t for k, t in log if k == "label")
        check("Whitewater: radius 0.004 m; frame 4: spray 68, foam 45, bubbles 24" in labels, labels)
        check(("prop", "show_whitewater") in log, "whitewater toggle drawn")
        log = []
        check(mods.OBJECT_PT_flip_whitewater.poll(FakeContext(object=kids[1])), "child panel poll")
        mods.OBJECT_PT_flip_whitewater.draw(FakeContext(layout=FakeLayout(log)),
                                            FakeContext(object=kids[1]))
        labels = " ".join(t for k, t in log if k == "label")
        check("Foam of %s" % obj.name in labels and "45 particles" in labels, labels)
        name = obj.name
        path = os.path.join(TMP, "blend", "ww.blend")
        os.makedirs(os.path.dirname(path), exist_ok=True)
        bpy.ops.wm.save_as_mainfile(filepath=path)
        bpy.ops.wm.read_homefile(use_empty=True)
        bpy.ops.wm.open_mainfile(filepath=path)
        obj = bpy.data.objects[name]
        kids = ww_children(obj)
        bpy.context.scene.frame_set(3)
        compare_whitewater(kids, os.path.join(d, "whitewater/frame_000003.ply"),
                           make_cache.whitewater_counts(3))

    def test_node_mode(self):
        if not STATE["compat"].has_import_ply_node():
            raise unittest.SkipTest("no Geometry Nodes Import PLY node in this Blender: node "
                                    "mode not offered")
        scene = new_scene()
        d = STATE["cache_ww"]
        eq(bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json"),
                                           load_mode="NODES"), {"FINISHED"}, "node-mode import")
        obj = bpy.context.object
        kids = ww_children(obj)
        for c in kids:
            check(c.modifiers.get("FLIP Nodes") is not None, "%s node modifier" % c.name)
            check(c.modifiers.get("FLIP Points") is None, "no points modifier in node mode")
            eq(len(c.data.vertices), 0, "%s mesh stays empty" % c.name)
        mine = bpy.data.materials.new("artist spray")
        kids[0].data.materials[0] = mine
        obj.flip_cache.frame_offset = 0  # any change re-syncs the trees
        handlers = list(bpy.app.handlers.frame_change_pre)
        for h in handlers:  # no Python per frame
            bpy.app.handlers.frame_change_pre.remove(h)
        try:
            for f in (4, 2, 3):
                scene.frame_set(f)
                dg = bpy.context.evaluated_depsgraph_get()
                rows = read_ply_whitewater(os.path.join(d, "whitewater/frame_%06d.ply" % f))
                for t, c in enumerate(kids):
                    geo = c.evaluated_get(dg).evaluated_geometry()
                    pc = geo.pointcloud
                    exp = [r for r in rows if r[7] == t]
                    check(pc is not None, "%s: no point cloud at frame %d" % (c.name, f))
                    n = len(pc.points)
                    eq(n, make_cache.whitewater_counts(f)[t], "%s node count, frame %d" % (c.name, f))
                    pos = array.array("f", bytes(12 * n))
                    pc.attributes["position"].data.foreach_get("vector", pos)
                    eq([tuple(pos[3 * i:3 * i + 3]) for i in range(n)],
                       [tuple(array.array("f", r[:3])) for r in exp], "%s positions" % c.name)
                    vel = array.array("f", bytes(12 * n))
                    pc.attributes["velocity"].data.foreach_get("vector", vel)
                    eq(tuple(vel[:3]), tuple(array.array("f", exp[0][3:6])), "velocity")
                    life = array.array("f", bytes(4 * n))
                    pc.attributes["life"].data.foreach_get("value", life)
                    eq(list(life), [array.array("f", [r[8]])[0] for r in exp], "life")
                    close(pc.attributes["radius"].data[0].value, make_cache.WW_RADIUS, 1e-7,
                          "node-mode radius")
                    ida = pc.attributes.get("id")
                    if STATE["compat"].ply_node_keeps_id():
                        check(ida is not None and ida.data_type == "INT", "node-mode id (5.0+)")
                        ids = array.array("i", bytes(4 * n))
                        ida.data.foreach_get("value", ids)
                        eq(list(ids), [r[6] for r in exp], "node-mode ids")
                    else:
                        check(ida is None, "4.x: Blender's importer drops id")
                    check("type" not in pc.attributes, "type removed")
                # the liquid's extras: float attributes, source as INT
                geo = obj.evaluated_get(dg).evaluated_geometry()
                pc = geo.pointcloud
                for name, kind in (("speed", "FLOAT"), ("vorticity", "FLOAT"), ("age", "FLOAT"),
                                   ("source", "INT")):
                    a = pc.attributes.get(name)
                    check(a is not None and a.data_type == kind, "node-mode liquid %s" % name)
                src = array.array("i", bytes(4 * len(pc.points)))
                pc.attributes["source"].data.foreach_get("value", src)
                eq(list(src[:4]), [make_cache.point_extras(f, i)[3] for i in range(4)], "source")
            # the user's material in the spray tree; nothing at frame 1 (no whitewater yet)
            ng = kids[0].modifiers["FLIP Nodes"].node_group
            eq(ng.nodes["Set Material"].inputs["Material"].default_value, mine, "user material")
            scene.frame_set(1)
            dg = bpy.context.evaluated_depsgraph_get()
            geo = kids[1].evaluated_get(dg).evaluated_geometry()
            check(geo.pointcloud is None or len(geo.pointcloud.points) == 0, "frame 1: none")
            obj.flip_cache.show_whitewater = False
            scene.frame_set(3)
            dg = bpy.context.evaluated_depsgraph_get()
            geo = kids[1].evaluated_get(dg).evaluated_geometry()
            check(geo.pointcloud is None or len(geo.pointcloud.points) == 0, "hidden: none")
            obj.flip_cache.show_whitewater = True
            obj.flip_cache.load_mode = "PYTHON"
        finally:
            for h in handlers:
                bpy.app.handlers.frame_change_pre.append(h)
        scene.frame_set(4)
        compare_whitewater(kids, os.path.join(d, "whitewater/frame_000004.ply"),
                           make_cache.whitewater_counts(4))
        check(all(c.modifiers.get("FLIP Nodes") is None for c in kids), "back to handler mode")


def engine_cache():
    d = os.environ.get("FLIP_TEST_CACHE")
    if not d:
        raise unittest.SkipTest("FLIP_TEST_CACHE not set: no engine cache to import "
                                "(scripts/test-blender.sh bakes one when it finds the flip binary)")
    return d


def engine_mesh_cache():
    """The engine cache with surface meshes: itself when baked with meshing, else a copy
    meshed by `flip mesh` (FLIP_TEST_BIN)."""
    if "mesh_cache" in STATE:
        return STATE["mesh_cache"]
    d = engine_cache()
    if json.load(open(os.path.join(d, "cache.json"))).get("frames", [{}])[0].get("mesh"):
        STATE["mesh_cache"] = d
        return d
    exe = os.environ.get("FLIP_TEST_BIN")
    if not exe:
        raise unittest.SkipTest("the engine cache has no meshes and FLIP_TEST_BIN is not set "
                                "to mesh a copy")
    out = os.path.join(TMP, "engine_meshed")
    shutil.copytree(d, out)
    p = subprocess.run([exe, "mesh", out], capture_output=True, text=True, timeout=300)
    check(p.returncode == 0, "flip mesh failed: " + p.stdout[-800:] + p.stderr[-800:])
    STATE["mesh_cache"] = out
    return out


def ply_counts(path):
    """(vertex count, face count) from a PLY header."""
    head = open(path, "rb").read(4096)
    head = head[:head.index(b"end_header")].decode("ascii")
    counts = {}
    for line in head.splitlines():
        w = line.split()
        if len(w) == 3 and w[0] == "element":
            counts[w[1]] = int(w[2])
    return counts.get("vertex", 0), counts.get("face", 0)


def check_surface_frames(obj, d, m, what):
    """The imported surface at the first and last frame has the cache's mesh sizes,
    is a real surface and carries `velocity`."""
    scene = bpy.context.scene
    for fr in (m["frames"][-1], m["frames"][0]):
        scene.frame_set(fr["frame"])
        nv, nf = ply_counts(os.path.join(d, fr["mesh"]))
        me = obj.data
        eq((len(me.vertices), len(me.polygons)), (nv, nf), "%s, frame %d" % (what, fr["frame"]))
        check(nf > 100, "a real surface")
        a = me.attributes.get("velocity")
        check(a is not None and a.data_type == "FLOAT_VECTOR", "surface velocity attribute")
        # the file's extra vertex properties (the engine's `speed`) as attributes
        path = os.path.join(d, fr["mesh"])
        ply_mod = sys.modules[addon_module() + ".io.ply"]
        vert = ply_mod.parse_header(open(path, "rb").read(8192), path).element("vertex")
        for p in vert.properties:
            if p.name not in ply_mod.MESH_CORE_PROPERTIES:
                check(me.attributes.get(p.name) is not None,
                      "surface attribute %r (a vertex property of %s)" % (p.name, path))


class EngineCacheTest(unittest.TestCase):
    """A cache baked by the real engine (FLIP_TEST_CACHE): points and surface, on the
    timeline, with `velocity` and `id`, in both loading modes where this Blender has them."""

    def test_points_follow_timeline(self):
        d = engine_cache()
        scene = new_scene()
        m = json.load(open(os.path.join(d, "cache.json")))
        r = bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json"))
        eq(r, {"FINISHED"}, "import of the engine cache")
        obj = bpy.context.object
        for fr in (m["frames"][-1], m["frames"][0], m["frames"][len(m["frames"]) // 2]):
            scene.frame_set(fr["frame"])
            eq(obj.flip_cache.loaded_frame, fr["frame"], "engine cache frame")
            eq(len(obj.data.vertices), fr["count"], "engine cache count, frame %d" % fr["frame"])
            compare_to_ply(obj, os.path.join(d, fr["points"]))  # positions, velocity, id
        check(obj.modifiers.get("FLIP Points") is not None, "points modifier")
        STATE["engine_obj"] = obj.name

    def test_points_node_mode(self):
        if not STATE["compat"].has_import_ply_node():
            raise unittest.SkipTest("no Import PLY geometry node before Blender 4.3: the "
                                    "frame-handler mode is the only one offered")
        d = engine_cache()
        scene = new_scene()
        m = json.load(open(os.path.join(d, "cache.json")))
        r = bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json"),
                                            load_mode="NODES")
        eq(r, {"FINISHED"}, "node-mode import")
        obj = bpy.context.object
        for fr in (m["frames"][-1], m["frames"][0]):
            scene.frame_set(fr["frame"])
            geo = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).evaluated_geometry()
            pc = geo.pointcloud
            n = fr["count"]
            eq(len(pc.points), n, "engine cache in node mode, frame %d" % fr["frame"])
            rows = read_ply_points(os.path.join(d, fr["points"]))
            pos = array.array("f", bytes(12 * n))
            pc.attributes["position"].data.foreach_get("vector", pos)
            vel = array.array("f", bytes(12 * n))
            pc.attributes["velocity"].data.foreach_get("vector", vel)
            ids = array.array("i", bytes(4 * n))
            pc.attributes["id"].data.foreach_get("value", ids)
            for i in (0, n // 2, n - 1):
                eq(tuple(pos[3 * i:3 * i + 3]), rows[i][:3], "node-mode position %d" % i)
                eq(tuple(vel[3 * i:3 * i + 3]), rows[i][3:6], "node-mode velocity %d" % i)
            eq(list(ids), [r[6] for r in rows], "node-mode ids")

    def test_surface_follows_timeline(self):
        d = engine_mesh_cache()
        scene = new_scene()
        m = json.load(open(os.path.join(d, "cache.json")))
        r = bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json"),
                                            display_mode="SURFACE")
        eq(r, {"FINISHED"}, "surface import of the engine cache")
        obj = bpy.context.object
        check_surface_frames(obj, d, m, "surface size")
        if STATE["compat"].has_import_ply_node():
            obj.flip_cache.load_mode = "NODES"
            fr = m["frames"][-1]
            scene.frame_set(fr["frame"])
            ev = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
            me = ev.to_mesh()
            try:
                eq((len(me.vertices), len(me.polygons)), ply_counts(os.path.join(d, fr["mesh"])),
                   "node-mode surface")
                check("velocity" in me.attributes, "node-mode surface velocity")
            finally:
                ev.to_mesh_clear()


class ShallowWaterCacheTest(unittest.TestCase):
    """A cache of the shallow-water engine (FLIP_TEST_SW_CACHE, samples/breach_valley/
    scene_shallow.json): its height-field surface and its per-cell points follow the
    timeline like a FLIP cache's."""

    def test_surface_and_points_follow_timeline(self):
        d = os.environ.get("FLIP_TEST_SW_CACHE")
        if not d:
            raise unittest.SkipTest("FLIP_TEST_SW_CACHE not set (scripts/test-blender.sh "
                                    "bakes one when it finds the flip binary)")
        scene = new_scene()
        m = json.load(open(os.path.join(d, "cache.json")))
        eq(m.get("model"), "shallow_water", "the cache's model")
        r = bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json"),
                                            display_mode="SURFACE")
        eq(r, {"FINISHED"}, "surface import of the shallow-water cache")
        obj = bpy.context.object
        check_surface_frames(obj, d, m, "shallow-water surface size")
        obj.flip_cache.display_mode = "POINTS"
        fr = m["frames"][1]
        scene.frame_set(fr["frame"])
        eq(len(obj.data.vertices), fr["count"], "one point per wet cell")
        compare_to_ply(obj, os.path.join(d, fr["points"]))


class CoupledCacheTest(unittest.TestCase):
    """A cache of the coupled model (FLIP_TEST_COUPLED_CACHE, tests/data/coupled_channel.json):
    FLIP particles and 2D cells in one point cloud, both surfaces in one mesh, following
    the timeline like any cache."""

    def test_surface_and_points_follow_timeline(self):
        d = os.environ.get("FLIP_TEST_COUPLED_CACHE")
        if not d:
            raise unittest.SkipTest("FLIP_TEST_COUPLED_CACHE not set (scripts/test-blender.sh "
                                    "bakes one when it finds the flip binary)")
        scene = new_scene()
        m = json.load(open(os.path.join(d, "cache.json")))
        eq(m.get("model"), "coupled", "the cache's model")
        base = m["coupling"]["shallow_id_base"]
        r = bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json"),
                                            display_mode="SURFACE")
        eq(r, {"FINISHED"}, "surface import of the coupled cache")
        obj = bpy.context.object
        check_surface_frames(obj, d, m, "coupled surface size")
        obj.flip_cache.display_mode = "POINTS"
        fr = m["frames"][-1]
        scene.frame_set(fr["frame"])
        eq(len(obj.data.vertices), fr["count"], "particles and wet cells")
        compare_to_ply(obj, os.path.join(d, fr["points"]))
        ids = obj.data.attributes.get("id")
        if ids is not None:
            vals = [0] * len(obj.data.vertices)
            ids.data.foreach_get("value", vals)
            cells = sum(1 for v in vals if v >= base)
            self.assertTrue(cells > 0 and cells < len(vals),
                            "both particles and cells, ids positive: %d of %d" % (cells, len(vals)))
            self.assertTrue(min(vals) >= 0, "ids fit int32: %d" % min(vals))


def build_headless_scene(cache, surface, res=(192, 108), samples=4, extra=()):
    """The scene headless.py builds (camera framing the domain, sun, floor, Cycles)."""
    import runpy
    g = runpy.run_path(os.path.join(ROOT, "blender_addon", "headless.py"), run_name="flip_headless")
    new_scene()
    args = g["_parse"](["--cache", cache, "--resolution", "%dx%d" % res, "--samples", str(samples)]
                       + (["--surface"] if surface else []) + list(extra))
    return g["build_scene"](args)


def render_liquid_check(surface):
    """Render one frame of the engine cache as the headless script sets it up; the
    liquid pixels must be where the particles project, and cover only part of it."""
    d = engine_mesh_cache() if surface else engine_cache()
    W, H = 192, 108
    obj = build_headless_scene(d, surface, (W, H))
    scene = bpy.context.scene
    m = json.load(open(os.path.join(d, "cache.json")))
    fr = m["frames"][-1]
    scene.frame_set(fr["frame"])
    # white emission liquid over a black, empty world: liquid pixels are the bright ones
    water_tree = STATE["compat"].material_node_tree(bpy.data.materials["FLIP Water"])
    water_tree.nodes.clear()
    em = water_tree.nodes.new("ShaderNodeEmission")
    em.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    out = water_tree.nodes.new("ShaderNodeOutputMaterial")
    water_tree.links.new(em.outputs[0], out.inputs["Surface"])
    bpy.data.objects["FLIP Floor"].hide_render = True
    scene.world.color = (0.0, 0.0, 0.0)
    if scene.world.node_tree is not None:
        for n in scene.world.node_tree.nodes:
            if n.type == "BACKGROUND":
                n.inputs["Strength"].default_value = 0.0
    scene.view_settings.view_transform = "Standard"
    path = os.path.join(TMP, "render_check", "%s.png" % ("surface" if surface else "points"))
    t = time.perf_counter()
    px = render_pixels(scene, path)
    TIMINGS.append("render check, %s, %dx%d, %d samples: %.2f s"
                   % ("surface" if surface else "points", W, H, scene.cycles.samples,
                      time.perf_counter() - t))
    liquid = [px[4 * i] > 0.25 for i in range(W * H)]
    # where the particles project (the camera headless.py placed), dilated by 2 pixels
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Vector
    rows = read_ply_points(os.path.join(d, fr["points"]))
    cam = scene.camera
    mw = obj.matrix_world

    def project(offset):
        hit = bytearray(W * H)
        for r in rows[::3]:
            p = world_to_camera_view(scene, cam, mw @ Vector(r[:3]) + offset)
            x, y = int(p.x * W), int(p.y * H)
            if 0 <= x < W and 0 <= y < H and p.z > 0:
                hit[y * W + x] = 1
        near = bytearray(W * H)
        for i in range(W * H):
            if hit[i]:
                x, y = i % W, i // W
                for yy in range(max(0, y - 2), min(H, y + 3)):
                    for xx in range(max(0, x - 2), min(W, x + 3)):
                        near[yy * W + xx] = 1
        return hit, near

    hit, near = project(Vector((0.0, 0.0, 0.0)))
    # control: the same check against particles moved 0.6 m along x must fail
    _hit_moved, near_moved = project(Vector((0.6, 0.0, 0.0)))
    inside_moved = sum(1 for i in range(W * H) if liquid[i] and near_moved[i])
    n_liquid = sum(liquid)
    n_hit = sum(hit)
    inside = sum(1 for i in range(W * H) if liquid[i] and near[i])
    covered = sum(1 for i in range(W * H) if hit[i] and liquid[i])
    frac = n_liquid / float(W * H)
    print("  render check %s: %d liquid pixels (%.1f%% of the image), %.1f%% of them where "
          "particles project, %.1f%% of projected pixels liquid; control, particles moved "
          "0.6 m: %.1f%%" % ("surface" if surface else "points", n_liquid, 100 * frac,
                             100.0 * inside / max(n_liquid, 1), 100.0 * covered / max(n_hit, 1),
                             100.0 * inside_moved / max(n_liquid, 1)))
    check(n_hit > 50, "particles project into the camera (%d pixels)" % n_hit)
    check(frac > 0.01, "blank render: %d liquid pixels" % n_liquid)
    check(frac < 0.6, "all-liquid render: %.0f%% of the image" % (100 * frac))
    check(inside >= 0.97 * n_liquid, "liquid pixels away from the particles: %d of %d"
          % (n_liquid - inside, n_liquid))
    check(covered >= 0.9 * n_hit, "particles with no liquid drawn: %d of %d pixels"
          % (n_hit - covered, n_hit))
    check(inside_moved < 0.7 * n_liquid, "the check does not tell a moved liquid apart "
          "(%d of %d liquid pixels near particles moved 0.6 m)" % (inside_moved, n_liquid))


def _projection(scene, mw, points, W, H, offset, grow):
    """Pixels where ``points`` (local coordinates, matrix ``mw``) project, and those
    pixels dilated by ``grow``."""
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Vector
    cam = scene.camera
    off = Vector(offset)
    hit = bytearray(W * H)
    for r in points:
        p = world_to_camera_view(scene, cam, mw @ Vector(r[:3]) + off)
        x, y = int(p.x * W), int(p.y * H)
        if 0 <= x < W and 0 <= y < H and p.z > 0:
            hit[y * W + x] = 1
    near = bytearray(W * H)
    for i in range(W * H):
        if hit[i]:
            x, y = i % W, i // W
            for yy in range(max(0, y - grow), min(H, y + grow + 1)):
                for xx in range(max(0, x - grow), min(W, x + grow + 1)):
                    near[yy * W + xx] = 1
    return hit, near


def render_whitewater_check(d, frame, what):
    """Render the whitewater of cache ``d`` at ``frame`` in the scene headless.py
    --cache builds, with the children's default materials, the liquid and floor
    hidden over a black world: the bright pixels must be where the diffuse particles
    project, for all three children together and for each alone."""
    W, H = 192, 108
    obj = build_headless_scene(d, False, (W, H))
    scene = bpy.context.scene
    scene.frame_set(frame)
    kids = ww_children(obj)
    obj.hide_render = True
    bpy.data.objects["FLIP Floor"].hide_render = True
    scene.world.color = (0.0, 0.0, 0.0)
    if scene.world.node_tree is not None:
        for n in scene.world.node_tree.nodes:
            if n.type == "BACKGROUND":
                n.inputs["Strength"].default_value = 0.0
    scene.view_settings.view_transform = "Standard"
    for c, name in zip(kids, WW_MATERIALS):
        eq(c.data.materials[0].name, name, "default whitewater material rendered")
    # particles at least a pixel across: the manifest radius, or the size of a pixel at
    # the domain's distance when that is larger (a dam break's 4 mm spray is 0.2 px here)
    m = json.load(open(os.path.join(d, "cache.json")))
    from mathutils import Vector
    lo, hi = Vector(m["domain"]["min"]), Vector(m["domain"]["max"])
    centre = obj.matrix_world @ ((lo + hi) / 2)
    import math
    dist = (scene.camera.matrix_world.translation - centre).length
    pixel = 2.0 * dist * math.tan(scene.camera.data.angle / 2.0) / W
    radius = max(m["whitewater"]["radius"], 1.2 * pixel)
    obj.flip_cache.whitewater_radius = radius
    rows = read_ply_whitewater(os.path.join(d, m["frames"][frame - 1]["whitewater"]))
    mw = kids[0].matrix_world
    results = []
    for shown in (None, 0, 1, 2):
        for t, c in enumerate(kids):
            c.hide_render = shown is not None and t != shown
        pts = [r for r in rows if shown is None or r[7] == shown]
        if len(pts) < 5:
            continue
        tag = "all" if shown is None else WW_KINDS[shown].lower()
        path = os.path.join(TMP, "render_check", "whitewater_%s_%s.png" % (what, tag))
        t0 = time.perf_counter()
        px = render_pixels(scene, path)
        dt = time.perf_counter() - t0
        bright = [max(px[4 * i], px[4 * i + 1], px[4 * i + 2]) > 0.08 for i in range(W * H)]
        hit, near = _projection(scene, mw, pts, W, H, (0, 0, 0), 3)
        _h, near_moved = _projection(scene, mw, pts, W, H, (0.6, 0, 0), 3)
        n_b = sum(bright)
        n_hit = sum(hit)
        inside = sum(1 for i in range(W * H) if bright[i] and near[i])
        covered = sum(1 for i in range(W * H) if hit[i] and bright[i])
        moved = sum(1 for i in range(W * H) if bright[i] and near_moved[i])
        print("  render check whitewater %s %s (frame %d, %d particles, radius %.4g m): %d bright "
              "pixels, %.1f%% where particles project, %.1f%% of projected pixels bright; "
              "control, moved 0.6 m: %.1f%% (%.2f s)"
              % (what, tag, frame, len(pts), radius, n_b, 100.0 * inside / max(n_b, 1),
                 100.0 * covered / max(n_hit, 1), 100.0 * moved / max(n_b, 1), dt))
        TIMINGS.append("whitewater render check %s %s, %dx%d, %d samples: %.2f s"
                       % (what, tag, W, H, scene.cycles.samples, dt))
        check(n_hit >= 5, "%s: particles project into the camera (%d pixels)" % (tag, n_hit))
        check(n_b >= 0.5 * n_hit, "%s: too few bright pixels (%d for %d projected)"
              % (tag, n_b, n_hit))
        check(inside >= 0.97 * n_b, "%s: bright pixels away from the particles: %d of %d"
              % (tag, n_b - inside, n_b))
        check(covered >= 0.9 * n_hit, "%s: projected pixels not bright: %d of %d"
              % (tag, n_hit - covered, n_hit))
        check(moved < 0.7 * n_b, "%s: the check does not tell moved particles apart (%d of %d)"
              % (tag, moved, n_b))
        results.append(tag)
    for c in kids:
        c.hide_render = False
    check("all" in results, "whitewater rendered")
    return results


class WhitewaterRenderTest(unittest.TestCase):
    """Cycles renders of the whitewater children, checked pixel by pixel against the
    diffuse particles' projection (headless.py's camera), with their default materials."""

    def test_whitewater_render(self):
        d = os.path.join(TMP, "cache_ww_render")
        make_cache.make_cache(d, frames=4, count=100, whitewater=True)
        eq(render_whitewater_check(d, 4, "generated"), ["all", "spray", "foam", "bubble"],
           "renders checked")


class RenderCheckTest(unittest.TestCase):
    """Cycles renders of the engine cache, checked pixel by pixel against the
    particles' projection (headless.py's camera)."""

    def test_points_render(self):
        render_liquid_check(surface=False)

    def test_surface_render(self):
        render_liquid_check(surface=True)


def engine_ww_cache():
    d = os.environ.get("FLIP_TEST_WW_CACHE")
    if not d:
        raise unittest.SkipTest("FLIP_TEST_WW_CACHE not set: no engine cache with whitewater "
                                "(scripts/test-blender.sh bakes the dam break with whitewater "
                                "on when its flip binary has it)")
    return d


def ww_busiest_frame(m):
    """The frame with the most whitewater particles (the run-up after the impact)."""
    return max(m["frames"], key=lambda e: sum(e.get("whitewater_count") or (0,)))


class EngineWhitewaterTest(unittest.TestCase):
    """A dam break baked by the real engine with whitewater on (FLIP_TEST_WW_CACHE): the
    three children hold the engine's files' particles per type on the timeline, the
    liquid carries the engine's extra properties, and Cycles renders the whitewater where
    the diffuse particles project."""

    def test_children_follow_timeline(self):
        d = engine_ww_cache()
        scene = new_scene()
        m = json.load(open(os.path.join(d, "cache.json")))
        check(isinstance(m.get("whitewater"), dict), "the manifest's whitewater section")
        eq(bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json")), {"FINISHED"},
           "import of the engine's whitewater cache")
        obj = bpy.context.object
        kids = ww_children(obj)
        busy = ww_busiest_frame(m)
        check(sum(busy["whitewater_count"]) > 0, "the bake made whitewater: %r"
              % [e.get("whitewater_count") for e in m["frames"]])
        for e in (busy, m["frames"][0], m["frames"][-1]):
            scene.frame_set(e["frame"])
            eq([c.flip_cache.loaded_frame for c in kids], [e["frame"]] * 3, "children's frame")
            compare_whitewater(kids, os.path.join(d, e["whitewater"]), e["whitewater_count"])
            compare_to_ply(obj, os.path.join(d, e["points"]))
        print("  engine whitewater: frame %d holds spray %d, foam %d, bubbles %d (radius %g m)"
              % ((busy["frame"],) + tuple(busy["whitewater_count"]) + (m["whitewater"]["radius"],)))
        # the liquid: every extra property of the engine's points file is an attribute
        scene.frame_set(busy["frame"])
        ply_mod = sys.modules[addon_module() + ".io.ply"]
        fr = ply_mod.read_points(os.path.join(d, busy["points"]), use_numpy=False)
        for name, kind, values in fr.extras:
            got = attr_values(obj.data, name, kind)
            n = len(values)
            for i in (0, n // 2, n - 1):
                eq(got[i], values[i], "liquid %s of particle %d" % (name, i))
        print("  engine liquid extras: %s; point_sources %r"
              % ([e[0] for e in fr.extras], m.get("point_sources")))

    def test_node_mode(self):
        if not STATE["compat"].has_import_ply_node():
            raise unittest.SkipTest("no Import PLY geometry node before Blender 4.3")
        d = engine_ww_cache()
        scene = new_scene()
        m = json.load(open(os.path.join(d, "cache.json")))
        eq(bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json"),
                                           load_mode="NODES"), {"FINISHED"}, "node-mode import")
        obj = bpy.context.object
        kids = ww_children(obj)
        e = ww_busiest_frame(m)
        scene.frame_set(e["frame"])
        dg = bpy.context.evaluated_depsgraph_get()
        for t, c in enumerate(kids):
            geo = c.evaluated_get(dg).evaluated_geometry()
            n = len(geo.pointcloud.points) if geo.pointcloud is not None else 0
            eq(n, e["whitewater_count"][t], "%s node-mode count, frame %d" % (c.name, e["frame"]))

    def test_render_at_impact(self):
        d = engine_ww_cache()
        m = json.load(open(os.path.join(d, "cache.json")))
        done = render_whitewater_check(d, ww_busiest_frame(m)["frame"], "engine")
        check("all" in done, "rendered")


class EngineBakeTest(unittest.TestCase):
    """The bake operator running the real engine (FLIP_TEST_BIN)."""

    @full_tier
    def test_bake_real_engine(self):
        exe = os.environ.get("FLIP_TEST_BIN")
        if not exe:
            raise unittest.SkipTest("FLIP_TEST_BIN not set: no engine binary to bake with")
        # FLIP_TEST_SCENE: a scene the binary accepts when it comes from another checkout
        scene_json = os.environ.get("FLIP_TEST_SCENE") or os.path.join(ROOT, "samples", "dam_break",
                                                                        "scene.json")
        out = os.path.join(TMP, "bake_real")
        new_scene()
        set_binary(exe)
        try:
            r = bpy.ops.flip.bake(scene_path=scene_json, output_dir=out, frames=1, blocking=True)
        finally:
            set_binary(fake_flip())
        eq(r, {"FINISHED"}, "real bake")
        m = json.load(open(os.path.join(out, "cache.json")))
        obj = bpy.context.object
        eq(len(obj.data.vertices), m["frames"][0]["count"], "real bake count")
        compare_to_ply(obj, os.path.join(out, m["frames"][0]["points"]))


class LoadTimeTest(unittest.TestCase):
    """Time to load a 1M-point frame."""

    @full_tier
    def test_load_time_1m_points(self):
        ply_mod = sys.modules[addon_module() + ".io.ply"]
        d = os.path.join(TMP, "cache_1m")
        os.makedirs(os.path.join(d, "points"))
        n = 1_000_000
        co = array.array("f", range(3 * n))
        vel = array.array("f", bytes(12 * n))
        ply_mod.write_points(os.path.join(d, "points", "frame_000001.ply"), co, vel, range(n))
        man = json.load(open(os.path.join(STATE["cache_a"], "cache.json")))
        man["frames"] = [dict(man["frames"][0], count=n, points="points/frame_000001.ply")]
        man.pop("mesh", None)
        man["frames"][0].pop("mesh", None)
        man["frame_end"] = 1
        json.dump(man, open(os.path.join(d, "cache.json"), "w"))
        new_scene()
        r = bpy.ops.import_scene.flip_cache(filepath=os.path.join(d, "cache.json"))
        eq(r, {"FINISHED"}, "1M import")
        obj = bpy.context.object
        times = []
        for _ in range(3):
            t = time.perf_counter()
            STATE["mesh"].load_into(obj, 1, force=True)
            times.append(time.perf_counter() - t)
        eq(len(obj.data.vertices), n, "1M vertices")
        v = obj.data.vertices[n - 1].co
        eq(tuple(v), (3 * n - 3.0, 3 * n - 2.0, 3 * n - 1.0), "last vertex")
        TIMINGS.append("load one frame of %d points (%s): best %.3f s, mean %.3f s"
                       % (n, "numpy" if ply_mod.HAVE_NUMPY else "no numpy", min(times),
                          sum(times) / len(times)))
        obj.flip_cache.use_preview = True
        obj.flip_cache.preview_step = 10
        t = time.perf_counter()
        STATE["mesh"].load_into(obj, 1, force=True)
        TIMINGS.append("same frame in preview (every 10th): %.3f s" % (time.perf_counter() - t))
        check(min(times) < 2.0, "1M-point frame took %.2f s" % min(times))


class HeadlessCacheRenderTest(unittest.TestCase):
    """headless.py -- --cache: a cache rendered without any .blend."""

    @full_tier
    def test_headless_cache_render(self):
        """headless.py -- --cache DIR ... --render: a cache rendered without any .blend."""
        script = os.path.join(ROOT, "blender_addon", "headless.py")
        out = os.path.join(TMP, "headless_cache")
        args = ["--cache", STATE["cache_a"], "--output", os.path.join(out, "f_####"), "--frames",
                "2-3", "--resolution", "24x16", "--samples", "1", "--save",
                os.path.join(out, "scene.blend"), "--render"]
        exe = bpy.app.binary_path
        if exe and os.path.isfile(exe) and "python" not in os.path.basename(exe).lower():
            p = subprocess.run([exe, "-b", "--factory-startup", "--python", script, "--"] + args,
                               capture_output=True, text=True, timeout=120,
                               env=dict(os.environ, FLIP_DEBUG="1"))
            log = p.stdout + p.stderr
            check(p.returncode == 0, "headless --cache failed (%d): %s" % (p.returncode, log[-1500:]))
            check("loaded frame 3 of" in log, "frame 3 not loaded: " + log[-1500:])
            # a bad cache path is an error exit, not a traceback
            p = subprocess.run([exe, "-b", "--factory-startup", "--python", script, "--", "--cache",
                                os.path.join(TMP, "nope")], capture_output=True, text=True,
                               timeout=60)
            check(p.returncode == 1 and "cache manifest not found" in p.stdout + p.stderr,
                  "bad cache: rc %d %s" % (p.returncode, (p.stdout + p.stderr)[-500:]))
        else:  # bpy module: run the script in this process
            import runpy
            saved = sys.argv
            sys.argv = ["headless.py", "--"] + args
            try:
                runpy.run_path(script, run_name="__main__")
            finally:
                sys.argv = saved
        for f in (2, 3):
            check(os.path.isfile(os.path.join(out, "f_%04d.png" % f)), "frame %d image" % f)
        check(os.path.isfile(os.path.join(out, "scene.blend")), "saved scene")


if __name__ == "__main__":
    blender_unittest.main(globals(), "%s (%s, %s tier)" % (
        TAG, "numpy" if blender_unittest.has_numpy() else "no numpy", TIER), TIMINGS, [TMP])
