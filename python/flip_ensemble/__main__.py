"""`python -m flip_ensemble bake PLAN.json ...`: the scheduler half of
`flip ensemble` (which writes the plan and reduces the maps)."""

import argparse
import sys


def _scheduler_args(p):
    p.add_argument("--address", help="join this Ray cluster (ray start --head prints it); "
                   "default: a local Ray cluster on this machine")
    p.add_argument("--pool", action="store_true",
                   help="no Ray: a local pool of worker threads, each running its own process")
    p.add_argument("--workers", type=int, help="tasks at once (local Ray or pool; default: "
                   "this machine's CPUs / CPUs per task)")
    p.add_argument("--max-retries", type=int, default=3,
                   help="re-runs of a task whose worker or process died (default 3)")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="flip_ensemble")
    sub = ap.add_subparsers(dest="command", required=True)
    b = sub.add_parser("bake", help="bake the members of an ensemble plan")
    b.add_argument("plan")
    b.add_argument("--cpus-per-member", type=int, default=1)
    b.add_argument("--quiet", action="store_true")
    _scheduler_args(b)
    a = ap.parse_args(argv)
    if a.address and a.pool:
        ap.error("--address joins a Ray cluster; --pool runs without Ray: give one")
    if a.command == "bake":
        from .members import run_plan

        try:
            done, failed = run_plan(a.plan, scheduler="pool" if a.pool else "ray",
                                    address=a.address, cpus_per_member=a.cpus_per_member,
                                    workers=a.workers, max_retries=a.max_retries, quiet=a.quiet)
        except KeyboardInterrupt:
            print("flip_ensemble: interrupted", file=sys.stderr)
            return 130
        except (ValueError, RuntimeError, OSError) as e:
            print("flip_ensemble: %s" % e, file=sys.stderr)
            return 2
        return 0 if failed == 0 else 1
    return 2


if __name__ == "__main__":
    sys.exit(main())
