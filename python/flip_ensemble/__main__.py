"""python -m flip_ensemble SUBCOMMAND ... (also the `flip-ensemble` script).

    bake   bake the members of an ensemble plan (`flip ensemble` writes the plan
           and reduces the maps; docs/ensembles.md)
    farm   render a flip cache's frames with Blender, chunk by chunk, on Ray or
           in a local pool (docs/ensembles.md, "Farm renders")

Arguments after a lone `--` are handed to the subcommand as its `extra`
(for `farm`: more headless.py arguments, e.g. -- --resolution 960x540).
"""

import argparse
import sys

EXIT_OK, EXIT_INCOMPLETE, EXIT_USAGE = 0, 1, 2


def _frames(text):
    a, sep, b = text.partition("-")
    try:
        first = int(a)
        last = int(b) if sep else first
    except ValueError:
        raise argparse.ArgumentTypeError("frames must be A-B (or A), not %r" % text)
    return first, last


def _at_least(lo):
    """An argparse type: a whole number >= lo."""
    def parse(text):
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError("not a whole number: %r" % text)
        if n < lo:
            raise argparse.ArgumentTypeError("must be at least %d, not %d" % (lo, n))
        return n
    return parse


_positive, _count = _at_least(1), _at_least(0)


def _ranges(frames):
    """'1-4,9,11-12' for [1, 2, 3, 4, 9, 11, 12]."""
    out, start, prev = [], None, None
    for f in list(frames) + [None]:
        if start is not None and (f is None or f != prev + 1):
            out.append(str(start) if start == prev else "%d-%d" % (start, prev))
            start = None
        if f is not None and start is None:
            start = f
        prev = f
    return ",".join(out)


def _chunk_line(c):
    name = "%04d-%04d" % (c["first"], c["last"])
    n = c["last"] - c["first"] + 1
    if c["status"] == "kept":
        return "chunk %s kept: its %d frames are already there" % (name, n)
    tries = "%d attempt%s" % (c["attempts"], "" if c["attempts"] == 1 else "s")
    if c["status"] == "done":
        return "chunk %s done: %d rendered, %d kept, %s, host %s, %.1f s" % (
            name, len(c["rendered"]), len(c["kept"]), tries, c["host"], c["seconds"])
    return "chunk %s failed after %s: %s%s" % (
        name, tries, c["error"], " (log %s)" % c["log"] if c.get("log") else "")


def _farm(args, extra):
    from .farm import FarmError, render_farm

    def on_chunk(c):
        print(_chunk_line(c), flush=True)

    try:
        farm = render_farm(
            args.cache, args.out, frames=args.frames, chunk=args.chunk, blend=args.blend,
            blender=args.blender, headless=args.headless, extra=extra,
            scheduler="pool" if args.pool else "ray", address=args.address,
            cpus_per_chunk=args.cpus_per_chunk, workers=args.workers,
            max_retries=args.max_retries, on_chunk=on_chunk)
    except FarmError as e:
        print("flip-ensemble farm: error: %s" % e, file=sys.stderr, flush=True)
        return EXIT_USAGE
    except RuntimeError as e:  # the scheduler could not start (no Ray, no cluster)
        print("flip-ensemble farm: error: %s" % e, file=sys.stderr, flush=True)
        return EXIT_USAGE
    a, b = farm["range"]
    total = b - a + 1
    where = "%s (farm.json)" % args.out
    if farm["missing"]:
        print("farm: %d of %d frames in %s; missing: %s" % (
            total - len(farm["missing"]), total, where, _ranges(farm["missing"])), flush=True)
        return EXIT_INCOMPLETE
    print("farm: %d of %d frames in %s, %.1f s" % (total, total, where,
                                                   farm["timings"]["seconds"]), flush=True)
    return EXIT_OK


def _add_farm(sub):
    p = sub.add_parser(
        "farm", help="render a flip cache's frames with Blender, chunk by chunk",
        description="Renders frames A-B of a flip cache with Blender (blender_addon/headless.py "
                    "--render-frames), one Blender process per chunk of frames, as Ray tasks "
                    "or in a local pool, into OUT/frame_NNNN.png, with OUT/farm.json as the "
                    "record. A chunk whose worker or Blender is killed is retried and renders "
                    "only the frames not yet published. Exit status: 0 all frames there, 1 some "
                    "missing, 2 the farm could not start. Arguments after -- go to headless.py "
                    "(--resolution WxH, --samples N, --engine cycles|eevee, --surface, "
                    "--motion-blur, --denoise).",
        usage="%(prog)s --cache DIR --out DIR [--frames A-B] [--chunk N] [--blend FILE] "
              "[--blender PATH] [--headless PATH] [--address ADDR | --pool] "
              "[--cpus-per-chunk K] [--workers N] [--max-retries N] [-- headless args]")
    p.add_argument("--cache", required=True, help="the flip cache folder (holding cache.json)")
    p.add_argument("--out", required=True, help="output folder for frame_NNNN.png and farm.json")
    p.add_argument("--frames", type=_frames, default=None,
                   help="A-B (default: the cache's frame range)")
    p.add_argument("--chunk", type=_positive, default=10, help="frames per task (default 10)")
    p.add_argument("--blend", default=None,
                   help="render this .blend (holding the cache object, a camera and its "
                        "settings) instead of the scene headless.py builds around the cache")
    p.add_argument("--blender", default="blender",
                   help="Blender executable (default: blender on each node's PATH)")
    p.add_argument("--headless", default=None,
                   help="the add-on's headless.py (default: blender_addon/headless.py of the "
                        "repository this package sits in)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--address", default=None,
                       help="Ray cluster to join (e.g. auto, or HOST:6379); default: a local "
                            "Ray started for this farm")
    where.add_argument("--pool", action="store_true",
                       help="a local pool of processes instead of Ray")
    p.add_argument("--cpus-per-chunk", type=_positive, default=1,
                   help="CPUs per task, also Blender's render threads (-t) (default 1)")
    p.add_argument("--workers", type=_positive, default=None,
                   help="chunks at once on the local Ray or pool (default: CPUs / "
                        "--cpus-per-chunk)")
    p.add_argument("--max-retries", type=_count, default=3,
                   help="retries of a chunk whose worker or Blender was killed (default 3)")
    p.set_defaults(run=_farm, takes_extra=True)
    return p


def _bake(args, extra):
    from .members import run_plan

    try:
        done, failed = run_plan(args.plan, scheduler="pool" if args.pool else "ray",
                                address=args.address, cpus_per_member=args.cpus_per_member,
                                workers=args.workers, max_retries=args.max_retries,
                                quiet=args.quiet)
    except KeyboardInterrupt:
        print("flip-ensemble bake: interrupted", file=sys.stderr, flush=True)
        return 130
    except (ValueError, RuntimeError, OSError) as e:
        print("flip-ensemble bake: error: %s" % e, file=sys.stderr, flush=True)
        return EXIT_USAGE
    return EXIT_OK if failed == 0 else EXIT_INCOMPLETE


def _add_bake(sub):
    p = sub.add_parser(
        "bake", help="bake the members of an ensemble plan (flip ensemble's scheduler)",
        description="Bakes every member of OUT/plan.json (written by `flip ensemble`) with "
                    "`flip bake`, one task per member, as Ray tasks or in a local pool, and "
                    "writes each member's record.json. A member whose worker or bake is "
                    "killed is retried. Exit status: 0 all done, 1 some failed, 2 the plan "
                    "or the scheduler could not start.")
    p.add_argument("plan", help="the ensemble's plan.json")
    p.add_argument("--cpus-per-member", type=_positive, default=1,
                   help="CPUs per task, also the bake's threads (default 1)")
    p.add_argument("--quiet", action="store_true", help="no line per member")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--address", default=None,
                       help="Ray cluster to join (HOST:6379); default: a local Ray")
    where.add_argument("--pool", action="store_true",
                       help="a local pool of processes instead of Ray")
    p.add_argument("--workers", type=_positive, default=None,
                   help="members at once on the local Ray or pool (default: CPUs / "
                        "--cpus-per-member)")
    p.add_argument("--max-retries", type=_count, default=3,
                   help="retries of a member whose worker or bake was killed (default 3)")
    p.set_defaults(run=_bake, takes_extra=False)
    return p


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    extra = []
    if "--" in argv:
        i = argv.index("--")
        argv, extra = argv[:i], argv[i + 1:]
    ap = argparse.ArgumentParser(prog="python -m flip_ensemble",
                                 description="Runs flip bakes and Blender renders as Ray "
                                             "tasks or in a local pool.")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    _add_bake(sub)
    _add_farm(sub)
    args = ap.parse_args(argv)
    if extra and not getattr(args, "takes_extra", False):
        ap.error("%s takes no arguments after --" % args.command)
    return args.run(args, extra)


if __name__ == "__main__":
    sys.exit(main())
