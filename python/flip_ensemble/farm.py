"""Renders the frames of a flip cache with Blender, one chunk of frames per
task, on Ray or in a local pool (docs/ensembles.md, "Farm renders").

Each chunk is one Blender process (`blender_addon/headless.py
--render-frames`) with as many render threads as the task has CPUs. Blender
renders each frame to a temporary file in the output folder and gives it its
final name (`frame_NNNN.png`) in one step, never over an existing file, and
skips the frames already there. So a chunk whose worker is killed is simply
run again: the retry renders only the frames the killed attempt had not
published, and no frame is rendered to completion twice.

The output folder holds the frames, `farm.json` (this farm's record, written
atomically at the start, after each chunk and at the end) and `.farm/` (one
attempt record and one log per attempt of each chunk). A folder that holds
frame files without a `farm.json` of the same farm is refused: the farm never
deletes or overwrites a file it did not write.
"""

import json
import os
import re
import shutil
import socket
import time

from . import schedule
from .proc import read_json, run_child, write_json

FARM_FILE = "farm.json"
STATE_DIR = ".farm"
LOCK_FILE = ".flip-farm.lock"
FORMAT = "flip-farm"
FRAME_NAME = "frame_%04d.png"
OUTPUT_TEMPLATE = "frame_####"

# names that are, or may be, frames or their temporary files: a folder holding
# any of these without our farm.json is not ours to write frames into
_FRAMEISH = re.compile(r"^\.?frame_\d+")
_PUBLISHED = re.compile(r"^flip: farm: frame (\d+) published (.+) ([0-9.]+) s$")
# headless.py options the farm sets itself for each chunk
_RESERVED = ("--cache", "--blend", "--bake-shot", "--frames", "--output", "--render",
             "--render-frames", "--save", "--no-render", "--resume", "--domain")


class FarmError(Exception):
    """A farm that cannot start (bad input, a folder that is not ours): one line."""


def default_headless():
    """blender_addon/headless.py of the repository this package sits in, or None
    (an installed package has no add-on beside it)."""
    here = os.path.dirname(os.path.abspath(__file__))
    path = os.path.normpath(os.path.join(here, "..", "..", "blender_addon", "headless.py"))
    return path if os.path.isfile(path) else None


def chunk_ranges(first, last, size):
    """[(a, b), ...] covering first..last in order, `size` frames each (the last
    chunk may be shorter)."""
    if size < 1:
        raise FarmError("chunk must be at least 1 frame, not %d" % size)
    return [(a, min(a + size - 1, last)) for a in range(first, last + 1, size)]


def chunk_name(a, b):
    return "%04d-%04d" % (a, b)


def _attempt_file(out, a, b):
    return os.path.join(out, STATE_DIR, "chunk_%s.json" % chunk_name(a, b))


def _log_file(out, a, b, attempt):
    return os.path.join(out, STATE_DIR, "chunk_%s.attempt%d.log" % (chunk_name(a, b), attempt))


def _tmp_re(frame):
    return re.compile(r"^\.%s\.part-\d+$" % re.escape(FRAME_NAME % frame))


def _alive(pid):
    """True while process `pid` exists on this host and is not a zombie."""
    try:
        with open("/proc/%d/stat" % pid) as f:
            state = f.read().rpartition(")")[2].split()[0]
        return state not in ("Z", "X")
    except (OSError, IndexError):
        pass
    if os.path.isdir("/proc/self"):
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _looks_like_blender(pid):
    try:
        with open("/proc/%d/cmdline" % pid, "rb") as f:
            return b"blender" in f.read().lower()
    except OSError:
        return True


def _wait_for_previous(record, wait_s=60.0):
    """A retry starts only once the killed attempt's Blender is gone (it gets
    SIGKILL with its worker, PR_SET_PDEATHSIG; this waits for that to land)."""
    pid = record.get("child_pid")
    if not pid or record.get("host") != socket.gethostname():
        return
    deadline = time.time() + wait_s
    while _alive(pid) and time.time() < deadline:
        time.sleep(0.1)
    if _alive(pid) and _looks_like_blender(pid):
        raise RuntimeError("the previous attempt's blender (pid %d) is still running" % pid)


def _remove_tmp(out, frames):
    """Removes the temporary files a killed render of `frames` left (names only
    headless.py --render-frames writes); returns their names."""
    pats = [_tmp_re(f) for f in frames]
    gone = []
    try:
        names = os.listdir(out)
    except OSError:
        return gone
    for name in names:
        if any(p.match(name) for p in pats):
            try:
                os.unlink(os.path.join(out, name))
                gone.append(name)
            except FileNotFoundError:
                pass
    return sorted(gone)


def _published(log):
    """{frame: seconds} for the frames a headless.py log says it published."""
    found = {}
    try:
        with open(log, encoding="utf-8", errors="replace") as f:
            for line in f:
                m = _PUBLISHED.match(line.strip())
                if m:
                    found[int(m.group(1))] = float(m.group(3))
    except OSError:
        pass
    return found


def blender_command(spec, cpus):
    """The Blender command line that renders one chunk."""
    cmd = [spec["blender"], "-b"]
    if spec.get("blend"):
        cmd.append(spec["blend"])
    else:
        cmd.append("--factory-startup")
    cmd += ["-t", str(max(1, int(cpus))), "--python-exit-code", "1",
            "--python", spec["headless"], "--"]
    cmd += ["--blend"] if spec.get("blend") else ["--cache", spec["cache"]]
    cmd += ["--frames", "%d-%d" % (spec["first"], spec["last"]),
            "--output", os.path.join(spec["out"], OUTPUT_TEMPLATE), "--render-frames"]
    return cmd + list(spec.get("extra") or [])


def render_chunk(cpus, spec):
    """One task: renders frames spec["first"]..spec["last"] into spec["out"] in one
    Blender process with `cpus` threads. Raises ChildKilled (retried) when Blender
    was killed, ChildFailed when it failed on its own."""
    out, a, b = spec["out"], spec["first"], spec["last"]
    frames = list(range(a, b + 1))
    attempt_file = _attempt_file(out, a, b)
    previous = read_json(attempt_file) or {}
    _wait_for_previous(previous)
    _remove_tmp(out, frames)
    attempt = int(previous.get("attempt", 0)) + 1
    log = _log_file(out, a, b, attempt)
    record = run_child(blender_command(spec, cpus), attempt_file, log_file=log)
    base = int(spec.get("base_attempt", 0))
    rendered = {}
    for n in range(base + 1, record["attempt"] + 1):
        for f, secs in _published(_log_file(out, a, b, n)).items():
            if a <= f <= b:
                rendered[f] = {"frame": f, "attempt": n - base, "seconds": secs}
    missing = [f for f in frames if not os.path.isfile(os.path.join(out, FRAME_NAME % f))]
    if missing:
        raise RuntimeError("blender exited 0 but frames %s are missing (log %s)"
                           % (",".join(map(str, missing)), log))
    return {
        "first": a,
        "last": b,
        "attempts": record["attempt"] - base,
        "host": record["host"],
        "worker_pid": record["worker_pid"],
        "seconds": round(record["seconds"], 3),
        "rendered": [rendered[f] for f in sorted(rendered)],
        "kept": [f for f in frames if f not in rendered],
        "log": os.path.relpath(log, out),
    }


def _identity(farm):
    return {k: farm.get(k) for k in ("cache", "range", "blend", "extra")}


def _check_folder(out, identity):
    """Raises FarmError unless `out` is safe to render into: no frame files, or a
    farm.json of ours for the same farm (a resume). Returns the previous farm.json
    (or None)."""
    farm_path = os.path.join(out, FARM_FILE)
    previous = None
    if os.path.exists(farm_path):
        previous = read_json(farm_path)
        if not isinstance(previous, dict) or previous.get("format") != FORMAT:
            raise FarmError("%s is not a farm record of flip_ensemble: refusing to overwrite it "
                            "(render into another folder)" % farm_path)
    try:
        names = sorted(os.listdir(out))
    except FileNotFoundError:
        return None
    frameish = [n for n in names if _FRAMEISH.match(n)]
    state = os.path.join(out, STATE_DIR)
    if previous is None:
        if frameish:
            raise FarmError("%s holds frame files but no %s of a farm (first: %s): refusing to "
                            "render over them; render into another folder"
                            % (out, FARM_FILE, os.path.join(out, frameish[0])))
        if os.path.isdir(state) and os.listdir(state):
            raise FarmError("%s exists without a %s of a farm: refusing to write into it; "
                            "render into another folder" % (state, FARM_FILE))
        return None
    theirs = _identity(previous)
    if theirs != identity and frameish:
        diff = [k for k in ("cache", "range", "blend", "extra") if theirs.get(k) != identity.get(k)]
        raise FarmError("%s is the record of another farm (%s: %s there, %s here) and the folder "
                        "holds its frames (first: %s): refusing to mix them; render into another "
                        "folder, or resume that farm with the same cache, frames, .blend and "
                        "headless arguments"
                        % (farm_path, diff[0], theirs.get(diff[0]), identity.get(diff[0]),
                           os.path.join(out, frameish[0])))
    return previous if theirs == identity else None


def _lock(out):
    """Takes OUT/.flip-farm.lock (this pid and host) so that one farm at a time
    renders into a folder; a lock whose process is gone (same host) is taken over.
    Returns the lock's path."""
    path = os.path.join(out, LOCK_FILE)
    me = {"pid": os.getpid(), "host": socket.gethostname(), "started": time.time()}
    for _ in range(3):
        try:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:
            held = read_json(path)
            if not isinstance(held, dict):
                # being written this instant, or not ours
                time.sleep(0.2)
                held = read_json(path)
            if not isinstance(held, dict) or "pid" not in held:
                raise FarmError("%s exists and is not a farm lock: refusing to render into %s"
                                % (path, out))
            if held.get("host") == me["host"] and not _alive(int(held["pid"])):
                try:
                    os.unlink(path)  # left by a farm that is gone
                except FileNotFoundError:
                    pass
                continue
            raise FarmError("%s: another farm (pid %s on %s) is rendering into this folder; "
                            "if it is gone, remove the lock" % (path, held.get("pid"),
                                                                held.get("host")))
        with os.fdopen(fd, "w") as f:
            f.write(json.dumps(me) + "\n")
        return path
    raise FarmError("%s: could not take the farm lock" % path)


def _unlock(path):
    held = read_json(path)
    if isinstance(held, dict) and held.get("pid") == os.getpid() \
            and held.get("host") == socket.gethostname():
        try:
            os.unlink(path)
        except FileNotFoundError:
            pass


def _check_extra(extra):
    for arg in extra:
        opt = arg.split("=", 1)[0]
        if opt in _RESERVED:
            raise FarmError("%s is set by the farm for each chunk; it cannot be among the "
                            "headless arguments" % opt)


def _which(blender):
    if os.sep in blender:
        return os.path.abspath(blender) if os.access(blender, os.X_OK) else None
    found = shutil.which(blender)
    return found and blender  # by name: each node finds its own on PATH


def _frame_list(out, first, last, chunks, rendered_by, earlier):
    """The frames there, in order: frame, file, chunk, attempt, seconds, kept (there
    before this run; attempt and seconds then from the earlier run's record), and
    the frames missing."""
    frames, missing = [], []
    for f in range(first, last + 1):
        name = FRAME_NAME % f
        if not os.path.isfile(os.path.join(out, name)):
            missing.append(f)
            continue
        entry = {"frame": f, "file": name, "chunk": None, "attempt": None, "seconds": None,
                 "kept": f not in rendered_by}
        for c in chunks:
            if c["first"] <= f <= c["last"]:
                entry["chunk"] = chunk_name(c["first"], c["last"])
        if f in rendered_by:
            entry.update(attempt=rendered_by[f]["attempt"], seconds=rendered_by[f]["seconds"])
        elif isinstance(earlier.get(f), dict):
            entry.update(attempt=earlier[f].get("attempt"), seconds=earlier[f].get("seconds"))
        frames.append(entry)
    return frames, missing


def render_farm(cache, out, frames=None, chunk=10, blend=None, blender="blender",
                headless=None, extra=(), scheduler="ray", address=None, cpus_per_chunk=1,
                workers=None, max_retries=3, on_chunk=None):
    """Renders frames `frames` = (first, last) (default: the cache's) of the flip
    cache folder `cache` into the folder `out` as frame_NNNN.png, `chunk` frames per
    Blender process; from the .blend `blend` (holding the cache object) when given,
    else from a scene headless.py builds around the cache. `extra`: more headless.py
    arguments (--resolution, --samples, --engine, --surface, ...). Returns the farm
    record, also written to OUT/farm.json; its "missing" lists the frames not
    rendered. `on_chunk(entry)` is called as each chunk ends (or is found done).
    Raises FarmError when the farm cannot start."""
    t0 = time.time()
    cache = os.path.abspath(cache)
    out = os.path.abspath(out)
    manifest = read_json(os.path.join(cache, "cache.json"))
    if not isinstance(manifest, dict):
        raise FarmError("%s: not a flip cache (no readable cache.json)" % cache)
    c_first, c_last = manifest.get("frame_start"), manifest.get("frame_end")
    if frames is None:
        if not isinstance(c_first, int) or not isinstance(c_last, int):
            raise FarmError("%s: cache.json names no frame range: give frames" % cache)
        frames = (c_first, c_last)
    first, last = int(frames[0]), int(frames[1])
    if first > last or first < 0:
        raise FarmError("frames %d-%d: give A-B with 0 <= A <= B" % (first, last))
    if (not blend and isinstance(c_first, int) and isinstance(c_last, int)
            and (first < c_first or last > c_last)):
        raise FarmError("frames %d-%d are outside the cache's %d-%d (%s)"
                        % (first, last, c_first, c_last, cache))
    if blend:
        blend = os.path.abspath(blend)
        if not os.path.isfile(blend):
            raise FarmError("%s: no such .blend" % blend)
    if headless is None:
        headless = default_headless()
        if headless is None:
            raise FarmError("no blender_addon/headless.py beside this package: give --headless "
                            "PATH (the add-on's headless.py)")
    headless = os.path.abspath(headless)
    if not os.path.isfile(headless):
        raise FarmError("%s: no such headless.py" % headless)
    exe = _which(blender)
    if not exe:
        raise FarmError("%s: Blender not found (give --blender PATH)" % blender)
    extra = list(extra or [])
    _check_extra(extra)
    if chunk < 1:
        raise FarmError("chunk must be at least 1 frame, not %d" % chunk)
    if cpus_per_chunk < 1:
        raise FarmError("cpus_per_chunk must be at least 1, not %d" % cpus_per_chunk)
    if scheduler == "ray":
        try:
            import ray  # noqa: F401
        except ImportError as e:
            raise FarmError("the Ray scheduler needs the `ray` package (pip install ./python, "
                            "which pins it), or use the local pool (--pool): %s" % e)
    elif scheduler != "pool":
        raise FarmError("scheduler must be 'ray' or 'pool', not %r" % scheduler)

    farm = {
        "format": FORMAT,
        "version": 1,
        "cache": cache,
        "range": [first, last],
        "blend": blend,
        "extra": extra,
        "chunk": chunk,
        "blender": exe,
        "headless": headless,
        "scheduler": scheduler,
        "address": address,
        "cpus_per_chunk": cpus_per_chunk,
        "workers": workers,
        "max_retries": max_retries,
        "host": socket.gethostname(),
        "status": "running",
    }
    os.makedirs(out, exist_ok=True)
    _check_folder(out, _identity(farm))
    lock = _lock(out)
    try:
        return _render_locked(farm, out, first, last, chunk, exe, headless, blend, cache, extra,
                              scheduler, address, cpus_per_chunk, workers, max_retries,
                              on_chunk, t0)
    finally:
        _unlock(lock)


def _render_locked(farm, out, first, last, chunk, exe, headless, blend, cache, extra,
                   scheduler, address, cpus_per_chunk, workers, max_retries, on_chunk, t0):
    previous = _check_folder(out, _identity(farm))  # again, now that no other farm writes
    farm["resumed"] = previous is not None
    farm_path = os.path.join(out, FARM_FILE)
    # leftovers of a farm killed earlier: every attempt of it has ended
    removed = _remove_tmp(out, range(first, last + 1)) if previous is not None else []
    write_json(farm_path, dict(farm, chunks=[], frames=[], missing=[]))
    os.makedirs(os.path.join(out, STATE_DIR), exist_ok=True)

    chunks, tasks = [], []
    for a, b in chunk_ranges(first, last, chunk):
        entry = {"first": a, "last": b, "status": "pending", "attempts": 0, "host": None,
                 "worker_pid": None, "seconds": None, "rendered": [], "kept": [],
                 "error": None, "log": None}
        chunks.append(entry)
        if all(os.path.isfile(os.path.join(out, FRAME_NAME % f)) for f in range(a, b + 1)):
            entry.update(status="kept", kept=list(range(a, b + 1)))
            continue
        base = int((read_json(_attempt_file(out, a, b)) or {}).get("attempt", 0))
        spec = {"blender": exe, "headless": headless, "blend": blend, "cache": cache,
                "out": out, "first": a, "last": b, "extra": extra, "base_attempt": base}
        tasks.append((chunk_name(a, b), render_chunk, (spec,)))
    by_name = {chunk_name(c["first"], c["last"]): c for c in chunks}
    rendered_by = {}
    earlier = {}
    for e in (previous or {}).get("frames") or []:
        if isinstance(e, dict) and isinstance(e.get("frame"), int):
            earlier[e["frame"]] = e

    def record(final=False):
        listed, missing = _frame_list(out, first, last, chunks, rendered_by, earlier)
        secs = [r["seconds"] for r in rendered_by.values()]
        timings = {
            "started": t0,
            "seconds": round(time.time() - t0, 3),
            "frames_rendered": len(secs),
            "render_seconds": round(sum(secs), 3),
            "frame_seconds_mean": round(sum(secs) / len(secs), 3) if secs else None,
            "frame_seconds_max": round(max(secs), 3) if secs else None,
            "chunk_seconds_max": max((c["seconds"] for c in chunks if c["seconds"] is not None),
                                     default=None),
        }
        status = "running"
        if final:
            status = "complete" if not missing else "incomplete"
        value = dict(farm, status=status, chunks=chunks, frames=listed, missing=missing,
                     timings=timings, leftovers_removed=removed)
        write_json(farm_path, value)
        return value

    for c in chunks:
        if c["status"] == "kept" and on_chunk:
            on_chunk(c)
    record()

    def done(outcome):
        entry = by_name[outcome.key]
        if outcome.ok:
            v = outcome.value
            entry.update(status="done", attempts=v["attempts"], host=v["host"],
                         worker_pid=v["worker_pid"], seconds=v["seconds"],
                         rendered=[r["frame"] for r in v["rendered"]], kept=v["kept"],
                         log=v["log"])
            for r in v["rendered"]:
                rendered_by[r["frame"]] = r
        else:
            a, b = entry["first"], entry["last"]
            last_try = read_json(_attempt_file(out, a, b)) or {}
            base = int(next(t[2][0]["base_attempt"] for t in tasks if t[0] == outcome.key))
            n = int(last_try.get("attempt", base))
            entry.update(status="failed", attempts=n - base, host=last_try.get("host"),
                         worker_pid=last_try.get("worker_pid"), error=outcome.error,
                         log=os.path.relpath(_log_file(out, a, b, n), out) if n > base else None)
        record()
        if on_chunk:
            on_chunk(entry)

    schedule.run(tasks, scheduler=scheduler, address=address, cpus_per_task=cpus_per_chunk,
                 workers=workers, max_retries=max_retries, on_done=done)
    # the killed attempts of chunks that failed for good may have left temporaries
    removed += _remove_tmp(out, range(first, last + 1))
    return record(final=True)
