"""One way to run independent tasks, on Ray or in a local pool.

A task is a module-level function `fn(cpus, *args) -> dict` (so Ray can
ship it by reference to any node that has this package installed). Both
schedulers give each task `cpus` CPUs and retry a task whose process died
(ChildKilled, or on Ray a worker that was lost) up to `max_retries` times;
a task that failed on its own (ChildFailed, any other exception) is not
retried and is reported with its message.
"""

import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor, as_completed

from .proc import ChildKilled


class Outcome:
    """How one task ended: `value` (the task's dict) or `error` (a line)."""

    def __init__(self, key, value=None, error=None):
        self.key = key
        self.value = value
        self.error = error

    @property
    def ok(self):
        return self.error is None


def _call(fn, cpus, args):
    return fn(cpus, *args)


def default_workers(cpus_per_task):
    return max(1, (os.cpu_count() or 1) // max(1, cpus_per_task))


def run(tasks, scheduler="ray", address=None, cpus_per_task=1, workers=None,
        max_retries=3, on_done=None):
    """Runs `tasks` (a list of (key, fn, args)) and returns {key: Outcome}.
    `on_done(outcome)` is called in the driver as each task ends, in the
    order they end."""
    if not tasks:
        return {}
    if scheduler == "ray":
        return _run_ray(tasks, address, cpus_per_task, workers, max_retries, on_done)
    if scheduler == "pool":
        return _run_pool(tasks, cpus_per_task, workers, max_retries, on_done)
    raise ValueError("scheduler must be 'ray' or 'pool', not %r" % scheduler)


def _run_pool(tasks, cpus, workers, max_retries, on_done):
    def attempt(fn, args):
        for n in range(max_retries + 1):
            try:
                return fn(cpus, *args)
            except ChildKilled as e:
                if n == max_retries:
                    raise
                print("retrying after: %s" % e, file=sys.stderr, flush=True)

    out = {}
    pool = ThreadPoolExecutor(max_workers=workers or default_workers(cpus))
    try:
        futures = {pool.submit(attempt, fn, args): key for key, fn, args in tasks}
        for f in as_completed(futures):
            key = futures[f]
            try:
                o = Outcome(key, value=f.result())
            except Exception as e:  # reported per task, the others go on
                o = Outcome(key, error=str(e) or type(e).__name__)
            out[key] = o
            if on_done:
                on_done(o)
    except KeyboardInterrupt:
        # Ctrl-C reached the children too (one process group): queued tasks
        # are dropped, running ones end with their children.
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    return out


def _run_ray(tasks, address, cpus, workers, max_retries, on_done):
    try:
        import ray
    except ImportError as e:
        raise RuntimeError(
            "the Ray scheduler needs the `ray` package (pip install ./python, "
            "which pins it), or run with the local pool (--pool): %s" % e
        )
    started_here = False
    if not ray.is_initialized():
        kw = dict(include_dashboard=False, log_to_driver=False,
                  configure_logging=False)
        if address:
            ray.init(address=address, **kw)
        else:
            total = (workers or default_workers(cpus)) * cpus
            ray.init(num_cpus=total, **kw)
        started_here = True
    try:
        remote = ray.remote(_call)
        refs = {}
        for key, fn, args in tasks:
            ref = remote.options(
                num_cpus=cpus, max_retries=max_retries, retry_exceptions=[ChildKilled]
            ).remote(fn, cpus, args)
            refs[ref] = key
        out = {}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                key = refs[ref]
                try:
                    o = Outcome(key, value=ray.get(ref))
                except Exception as e:
                    o = Outcome(key, error=_ray_error_line(e))
                out[key] = o
                if on_done:
                    on_done(o)
        return out
    finally:
        if started_here:
            ray.shutdown()


def _ray_error_line(e):
    cause = getattr(e, "cause", None)
    text = str(cause if cause is not None else e).strip().splitlines()
    return text[-1] if text else type(e).__name__
