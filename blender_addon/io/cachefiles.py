"""Which files of a folder belong to the flip cache in it: pure Python.

The add-on's Free button deletes exactly these and nothing else (a user's
notes, renders or .blend files in the same folders survive):

- ``cache.json`` (and its temporary ``.cache.json.tmp``);
- every frame file the manifest lists (``points``, ``mesh``, ``whitewater``), and the engine's
  standard frame names up to ``frame_end`` (a frame being written when a bake
  died is on disk but not listed yet);
- the flood products the manifest lists (with the ``.prj`` beside a grid);
- the checkpoints (``checkpoints/ckpt_NNNNNN.bin``);
- the scene bundle: ``scene/scene.json`` and every file it names;
- the bake lock file;
- each of these under its temporary name ``.NAME.tmp``.

Folders the cache made (``points/``, ``mesh/``, ``whitewater/``, ``flood/``, ``checkpoints/``,
``scene/`` and below) are removed only when nothing else is left in them.
"""

import json
import os
import re

MANIFEST = "cache.json"
SUBDIRS = ("points", "mesh", "whitewater", "flood", "checkpoints", "scene")
FRAME_DIRS = ("points", "mesh", "whitewater")
# the lock a bake holds on its folder (the engine's src/cache/lock.rs: "pid N", "host H")
LOCK_FILE = ".flip-bake.lock"
LOCK_NAMES = (LOCK_FILE,)
FRAME_RE = re.compile(r"^frame_(\d{6})\.ply$")
CKPT_RE = re.compile(r"^ckpt_(\d{6})\.bin$")
SCENE_PATH_KEYS = ("stl", "dem", "manning_n_raster", "motion_file")


def _inside(root, rel):
    """Absolute path of ``rel`` under ``root``; None when it would leave the folder."""
    if not isinstance(rel, str) or not rel or os.path.isabs(rel):
        return None
    full = os.path.normpath(os.path.join(root, rel))
    root_n = os.path.normpath(root)
    if full != root_n and not full.startswith(root_n + os.sep):
        return None
    return full


def _with_tmp(path):
    d, n = os.path.split(path)
    return [path, os.path.join(d, "." + n + ".tmp")]


def _scene_paths(node, out):
    if isinstance(node, dict):
        for k, v in node.items():
            if k in SCENE_PATH_KEYS and isinstance(v, str):
                out.append(v)
                if k == "dem":
                    out.append(os.path.splitext(v)[0] + ".prj")
            else:
                _scene_paths(v, out)
    elif isinstance(node, list):
        for v in node:
            _scene_paths(v, out)


def _flood_paths(node, out):
    if isinstance(node, str):
        if "/" in node or node.endswith((".asc", ".png", ".json", ".csv", ".tif")):
            out.append(node)
            if node.endswith(".asc"):
                out.append(node[:-4] + ".prj")
    elif isinstance(node, dict):
        for v in node.values():
            _flood_paths(v, out)
    elif isinstance(node, list):
        for v in node:
            _flood_paths(v, out)


def owned_files(root):
    """Sorted absolute paths of the cache's own files that exist in ``root``.

    Raises ValueError when ``root`` holds no readable cache.json (nothing is known
    to be the cache's then, so nothing may be deleted)."""
    root = os.path.abspath(root)
    mpath = os.path.join(root, MANIFEST)
    try:
        with open(mpath, "rb") as f:
            man = json.loads(f.read().decode("utf-8"))
    except (OSError, ValueError) as exc:
        raise ValueError("%s: no readable cache manifest (%s)" % (mpath, exc))
    if not isinstance(man, dict) or man.get("format") != "flip-cache":
        raise ValueError("%s is not a flip cache manifest" % mpath)
    rels = [MANIFEST]
    frame_end = man.get("frame_end") if isinstance(man.get("frame_end"), int) else 0
    for e in man.get("frames") or []:
        if isinstance(e, dict):
            for k in FRAME_DIRS:
                if isinstance(e.get(k), str):
                    rels.append(e[k])
            if isinstance(e.get("frame"), int):
                frame_end = max(frame_end, e["frame"])
    _flood_paths(man.get("flood"), rels)
    if isinstance(man.get("scene_file"), str):
        rels.append(man["scene_file"])
    rels.extend(LOCK_NAMES)
    paths = set()
    for r in rels:
        full = _inside(root, r)
        if full is not None:
            paths.update(_with_tmp(full))
    # standard frame names not (yet) listed: a frame being written when a bake died
    for sub in FRAME_DIRS:
        d = os.path.join(root, sub)
        for n in _listdir(d):
            m = FRAME_RE.match(n[1:-4] if n.startswith(".") and n.endswith(".tmp") else n)
            if m and 1 <= int(m.group(1)) <= max(frame_end, 1):
                paths.add(os.path.join(d, n))
    d = os.path.join(root, "checkpoints")
    for n in _listdir(d):
        base = n[1:-4] if n.startswith(".") and n.endswith(".tmp") else n
        if CKPT_RE.match(base):
            paths.add(os.path.join(d, n))
    # the scene bundle: scene/scene.json and the files it names
    sdir = os.path.join(root, "scene")
    spath = os.path.join(sdir, "scene.json")
    paths.update(_with_tmp(spath))
    try:
        with open(spath, "rb") as f:
            bundled = json.loads(f.read().decode("utf-8"))
    except (OSError, ValueError):
        bundled = None
    found = []
    _scene_paths(bundled, found)
    for r in found:
        full = _inside(sdir, r)
        if full is not None:
            paths.update(_with_tmp(full))
    return sorted(p for p in paths if os.path.isfile(p) or os.path.islink(p))


def _listdir(d):
    try:
        return sorted(os.listdir(d))
    except OSError:
        return []


def free(root):
    """Delete the cache's own files in ``root`` (``owned_files``) and the cache's
    folders left empty.  Returns (deleted paths, other files left in place)."""
    root = os.path.abspath(root)
    files = owned_files(root)
    for p in files:
        try:
            os.remove(p)
        except FileNotFoundError:
            pass
    # remove the cache's folders, deepest first, when empty
    for sub in SUBDIRS:
        top = os.path.join(root, sub)
        if not os.path.isdir(top) or os.path.islink(top):
            continue
        for dirpath, _dirs, _names in os.walk(top, topdown=False):
            try:
                os.rmdir(dirpath)
            except OSError:
                pass
    left = []
    for dirpath, dirnames, names in os.walk(root):
        dirnames.sort()
        for n in sorted(names):
            left.append(os.path.join(dirpath, n))
    return files, left


def lock_holder(root):
    """(pid, host) of a bake holding the folder's lock, or None (no lock, or a stale one:
    its process is gone on this host)."""
    import socket
    try:
        with open(os.path.join(root, LOCK_FILE), "r", encoding="utf-8", errors="replace") as f:
            text = f.read()
    except OSError:
        return None
    pid = host = None
    for line in text.splitlines():
        k, _, v = line.partition(" ")
        if k == "pid":
            try:
                pid = int(v.strip())
            except ValueError:
                pid = None
        elif k == "host":
            host = v.strip()
    if pid is None:
        return None
    if host and host != socket.gethostname():
        return pid, host  # another machine's bake: cannot tell, so it holds
    if os.name == "nt":  # os.kill(pid, 0) would send Ctrl-C there
        return pid, host or ""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return None
    except (PermissionError, OSError):
        pass
    return pid, host or ""


def is_cache(root):
    return os.path.isfile(os.path.join(root, MANIFEST))


def foreign_files(root, limit=20):
    """Files in ``root`` that are not the cache's (all files when it holds no cache)."""
    root = os.path.abspath(root)
    try:
        own = set(owned_files(root))
    except ValueError:
        own = set()
    out = []
    for dirpath, dirnames, names in os.walk(root):
        dirnames.sort()
        for n in sorted(names):
            p = os.path.join(dirpath, n)
            if p not in own:
                out.append(os.path.relpath(p, root))
                if len(out) >= limit:
                    return out
    return out
