#!/usr/bin/env python3
"""Build the installable add-on zip (legacy add-on and Blender 4.2+ extension in one).

    python3 blender_addon/build_zip.py [-o OUT_DIR]

Writes OUT_DIR/flip_fluid-VERSION.zip (default OUT_DIR: blender_addon/dist).
The zip holds one folder, flip_fluid/, with __init__.py (bl_info) and
blender_manifest.toml: Blender 3.4-4.1 install it with Preferences > Add-ons >
Install, Blender 4.2+ with Install from Disk (extension).  Prints the path.
"""

import argparse
import os
import re
import sys
import zipfile

HERE = os.path.dirname(os.path.abspath(__file__))
PACKAGE = "flip_fluid"
EXCLUDE_DIRS = {"__pycache__", "dist"}
EXCLUDE_FILES = {"build_zip.py", ".gitignore"}


def manifest_version():
    with open(os.path.join(HERE, "blender_manifest.toml"), encoding="utf-8") as f:
        text = f.read()
    m = re.search(r'^version\s*=\s*"([^"]+)"', text, re.M)
    if not m:
        raise SystemExit("blender_manifest.toml has no version")
    idm = re.search(r'^id\s*=\s*"([^"]+)"', text, re.M)
    if not idm or idm.group(1) != PACKAGE:
        raise SystemExit("blender_manifest.toml id must be %r" % PACKAGE)
    return m.group(1)


def files():
    for root, dirs, names in os.walk(HERE):
        dirs[:] = sorted(d for d in dirs if d not in EXCLUDE_DIRS and not d.startswith("."))
        for n in sorted(names):
            if n in EXCLUDE_FILES or n.endswith((".pyc", ".blend1")) or n.startswith("."):
                continue
            full = os.path.join(root, n)
            yield full, os.path.relpath(full, HERE).replace(os.sep, "/")


def build(out_dir):
    version = manifest_version()
    init = open(os.path.join(HERE, "__init__.py"), encoding="utf-8").read()
    bl = re.search(r'"version":\s*\((\d+),\s*(\d+),\s*(\d+)\)', init)
    if not bl or ".".join(bl.groups()) != version:
        raise SystemExit("bl_info version and blender_manifest.toml version differ")
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, "%s-%s.zip" % (PACKAGE, version))
    tmp = path + ".tmp"
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        for full, rel in files():
            z.write(full, PACKAGE + "/" + rel)
    os.replace(tmp, path)
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("-o", "--out-dir", default=os.path.join(HERE, "dist"))
    a = ap.parse_args(argv)
    print(build(a.out_dir))
    return 0


if __name__ == "__main__":
    sys.exit(main())
