"""One ensemble member as one task: bake its scene with `flip bake`, keep
what the spec asks for, and write its record.

The member's folder (members/NNNN/, made by `flip ensemble`) holds
`scene.json`. The task bakes it into `cache/` with as many threads as the
task has CPUs (RAYON_NUM_THREADS), its output in `bake.log` and the attempt
in `attempt.json`. A retry after a lost worker continues a FLIP bake from
its newest checkpoint (`--resume`) and bakes a shallow-water one again.
Then, with `keep: flood`, the cache's `flood/` folder moves to the member's
folder and `flip free` deletes the rest of the cache's own files. Last,
`record.json` (atomically): the member is done. `flip ensemble` reads it
and never bakes a done member again.
"""

import os
import shutil
import socket
import subprocess
import time

from .proc import ChildFailed, read_json, run_child, write_json

RECORD = "record.json"


def bake_member(cpus, root, flip, member, keep):
    """Task body: bakes `member` (a plan entry) of the ensemble in `root`;
    returns its record."""
    mdir = os.path.join(root, member["dir"])
    scene = os.path.join(mdir, "scene.json")
    cache = os.path.join(mdir, "cache")
    started = time.time()
    cmd = [flip, "bake", scene, "-o", cache, "--quiet"]
    manifest = read_json(os.path.join(cache, "cache.json"))
    if member.get("resumable") and manifest is not None and not manifest.get("complete"):
        cmd.append("--resume")
    attempt = run_child(
        cmd,
        os.path.join(mdir, "attempt.json"),
        env={"RAYON_NUM_THREADS": str(max(1, int(cpus)))},
        log_file=os.path.join(mdir, "bake.log"),
    )
    if keep == "flood":
        flood = os.path.join(mdir, "flood")
        src = os.path.join(cache, "flood")
        if os.path.isdir(src):
            if os.path.isdir(flood):
                shutil.rmtree(flood)  # the member's own, from an earlier bake
            os.replace(src, flood)
        free = subprocess.run([flip, "free", cache], capture_output=True, text=True)
        if free.returncode != 0:
            raise ChildFailed([flip, "free"], free.returncode, free.stderr.strip())
        flood_rel = "flood"
    else:
        flood_rel = os.path.join("cache", "flood")
    if not os.path.isfile(os.path.join(mdir, flood_rel, "max_depth.asc")):
        raise RuntimeError(
            "member %s: the bake wrote no flood maps (the scene needs \"flood\": "
            "{\"enabled\": true})" % member["id"]
        )
    record = {
        "status": "done",
        "flood": flood_rel,
        "attempts": attempt["attempt"],
        "host": socket.gethostname(),
        "cpus": cpus,
        "seconds": time.time() - started,
        "bake_seconds": attempt["seconds"],
    }
    write_json(os.path.join(mdir, RECORD), record)
    return dict(record, id=member["id"])


def failed_record(root, member, error):
    """The record of a member whose task failed (written by the driver)."""
    mdir = os.path.join(root, member["dir"])
    attempt = read_json(os.path.join(mdir, "attempt.json")) or {}
    record = {
        "status": "failed",
        "error": error,
        "attempts": attempt.get("attempt", 0),
        "host": attempt.get("host"),
    }
    write_json(os.path.join(mdir, RECORD), record)
    return record


def run_plan(plan_path, scheduler="ray", address=None, cpus_per_member=1, workers=None,
             max_retries=3, quiet=False):
    """Bakes every member of `plan.json`; returns (done, failed) counts."""
    from . import schedule

    root = os.path.dirname(os.path.abspath(plan_path))
    plan = read_json(plan_path)
    if plan is None or plan.get("format") != "flip-ensemble-plan":
        raise ValueError("%s is not a flip ensemble plan" % plan_path)
    members = {m["id"]: m for m in plan["members"]}
    tasks = [
        (m["id"], bake_member, (root, plan["flip"], m, plan["keep"]))
        for m in plan["members"]
    ]
    counts = {"done": 0, "failed": 0}
    total = len(tasks)

    def on_done(o):
        if o.ok:
            counts["done"] += 1
            v = o.value
            line = "member %d done in %.1f s (attempt %d, %s)" % (
                o.key, v["seconds"], v["attempts"], v["host"])
        else:
            counts["failed"] += 1
            failed_record(root, members[o.key], o.error)
            line = "member %d failed: %s" % (o.key, o.error)
        if not quiet:
            print("[%d/%d] %s" % (counts["done"] + counts["failed"], total, line), flush=True)

    schedule.run(tasks, scheduler=scheduler, address=address, cpus_per_task=cpus_per_member,
                 workers=workers, max_retries=max_retries, on_done=on_done)
    return counts["done"], counts["failed"]
