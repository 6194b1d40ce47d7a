"""What the shot and moving-obstacle suites share: a check that raises, and the
add-on built into a zip (the engine inside when a binary is given), installed and
enabled in this Blender (an extension from 4.2 on, a legacy add-on before)."""

import os
import shutil
import subprocess
import sys

import bpy

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
V = tuple(bpy.app.version)


def check(cond, msg="check failed"):
    if not cond:
        raise AssertionError(msg)


def is_blender_binary():
    exe = bpy.app.binary_path
    return bool(exe) and os.path.isfile(exe) and "python" not in os.path.basename(exe).lower() \
        and not exe.endswith(".so")


def install_addon(tmp, binary):
    """Build the zip (the engine inside when ``binary`` is set) into ``tmp`` and install
    it; returns (the add-on's module name, the zip's path)."""
    py = sys.executable if not is_blender_binary() else shutil.which("python3") or "python3"
    cmd = [py, os.path.join(ROOT, "blender_addon", "build_zip.py"), "-o", os.path.join(tmp, "dist")]
    if binary:
        cmd += ["--binary", binary, "--platform", "linux-x64"]
    out = subprocess.run(cmd, capture_output=True, text=True)
    check(out.returncode == 0, "build_zip failed: " + out.stderr)
    zpath = out.stdout.strip().splitlines()[-1]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    import addon_utils
    if V >= (4, 2, 0):
        r = bpy.ops.extensions.package_install_files(filepath=zpath, repo="user_default",
                                                     enable_on_install=True)
        check(r == {"FINISHED"}, "extension install")
        name = "bl_ext.user_default.flip_fluid"
    else:
        bpy.ops.preferences.addon_install(filepath=zpath)
        name = "flip_fluid"
        addon_utils.enable(name, default_set=True)
    check(name in bpy.context.preferences.addons.keys(), "%s not enabled" % name)
    return name, zpath


_PLY_SIZES = {"float": 4, "uint": 4, "int": 4, "ushort": 2, "short": 2, "uchar": 1,
              "char": 1, "double": 8}


def ply_layout(data):
    """(body offset, record size, vertex count, {name: offset}) of a particle PLY,
    from its header: records may carry extra properties after id (44 bytes with the
    engine's speed vorticity age source), so nothing assumes 28 bytes."""
    end = data.index(b"end_header\n") + len(b"end_header\n")
    offs, size, count = {}, 0, 0
    for line in data[:end].decode("ascii").splitlines():
        w = line.split()
        if len(w) == 3 and w[0] == "element" and w[1] == "vertex":
            count = int(w[2])
        elif len(w) == 3 and w[0] == "property":
            offs[w[2]] = size
            size += _PLY_SIZES[w[1]]
    return end, size, count, offs
