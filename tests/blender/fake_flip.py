#!/usr/bin/env python3
"""Stand-in for the `flip` binary, used to test the add-on's bake operator.

Accepts `bake SCENE.json -o OUT_DIR --force [--frames N]`, writes a synthetic
cache frame by frame (like the engine: manifest rewritten after each frame)
and prints progress.  A scene file containing "fail" makes it exit 2 with an
error message on stderr, like a real failed bake.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import make_cache  # noqa: E402


def main():
    ap = argparse.ArgumentParser(prog="flip")
    sub = ap.add_subparsers(dest="cmd", required=True)
    b = sub.add_parser("bake")
    b.add_argument("scene")
    b.add_argument("-o", "--out", required=True)
    b.add_argument("--force", action="store_true")
    b.add_argument("--frames", type=int, default=3)
    a = ap.parse_args()
    try:
        with open(a.scene) as f:
            text = f.read()
    except OSError as exc:
        print("error: cannot read scene %s: %s" % (a.scene, exc), file=sys.stderr)
        return 2
    if "fail" in text:
        print("error: scene %s: invalid field 'fail'" % a.scene, file=sys.stderr)
        return 2
    if os.path.exists(os.path.join(a.out, "cache.json")) and not a.force:
        print("error: %s exists (use --force)" % a.out, file=sys.stderr)
        return 2

    pidfile = os.environ.get("FAKE_FLIP_PIDFILE")
    if pidfile:
        with open(pidfile, "w") as f:
            f.write(str(os.getpid()))

    def progress(f, n):
        print("frame %d/%d" % (f, n), file=sys.stderr, flush=True)

    make_cache.make_cache(a.out, frames=a.frames, count=200, mesh=False, progress=progress,
                          delay=float(os.environ.get("FAKE_FLIP_DELAY", "0.05")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
