"""Child processes that die with their worker, and files written whole.

A Ray worker that is killed (a node lost, the out-of-memory killer, a
`kill -9`) must not leave its `flip bake` or `blender` running: the retry
would then write the same folder twice over. On Linux the child asks the
kernel for SIGKILL when its parent dies (PR_SET_PDEATHSIG); elsewhere the
bake lock (`.flip-bake.lock`) still refuses a second writer.
"""

import ctypes
import json
import os
import signal
import socket
import subprocess
import sys
import time

_PR_SET_PDEATHSIG = 1


def _die_with_parent():
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except OSError:
        pass


def write_json(path, value):
    """Writes `value` as JSON to `path` atomically (a temporary file in the
    same folder, flushed, then renamed over it)."""
    tmp = "%s.tmp-%d" % (path, os.getpid())
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(value, f, indent=1, sort_keys=True)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def read_json(path):
    """The JSON in `path`, or None when it is missing or unreadable."""
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


class ChildFailed(Exception):
    """A child exited non-zero on its own (bad input, a failed bake): not
    retried, because the same input fails the same way."""

    def __init__(self, cmd, code, tail):
        super().__init__("%s exited with %d: %s" % (os.path.basename(cmd[0]), code, tail))
        self.cmd = cmd
        self.code = code
        self.tail = tail

    def __reduce__(self):  # Ray ships it between processes
        return (ChildFailed, (self.cmd, self.code, self.tail))


class ChildKilled(Exception):
    """A child killed by a signal (its worker or the machine lost): worth a
    retry."""

    def __init__(self, cmd, sig):
        super().__init__("%s killed by signal %d" % (os.path.basename(cmd[0]), sig))
        self.cmd = cmd
        self.sig = sig

    def __reduce__(self):  # Ray ships it between processes
        return (ChildKilled, (self.cmd, self.sig))


def run_child(cmd, attempt_file, env=None, log_file=None):
    """Runs `cmd`, recording in `attempt_file` (JSON, atomically) which
    attempt this is, this worker's pid and host and the child's pid, so that a
    person (or a test) can see which process does the work. Returns the
    attempt record with its wall time; raises ChildKilled or ChildFailed."""
    previous = read_json(attempt_file) or {}
    record = {
        "attempt": int(previous.get("attempt", 0)) + 1,
        "worker_pid": os.getpid(),
        "host": socket.gethostname(),
        "started": time.time(),
    }
    full_env = dict(os.environ)
    if env:
        full_env.update(env)
    out = open(log_file, "wb") if log_file else subprocess.DEVNULL
    try:
        child = subprocess.Popen(
            cmd,
            stdin=subprocess.DEVNULL,
            stdout=out,
            stderr=subprocess.STDOUT if log_file else subprocess.PIPE,
            env=full_env,
            preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None,
        )
        record["child_pid"] = child.pid
        write_json(attempt_file, record)
        _, err = child.communicate()
    finally:
        if log_file:
            out.close()
    record["seconds"] = time.time() - record["started"]
    if child.returncode < 0:
        raise ChildKilled(cmd, -child.returncode)
    if child.returncode != 0:
        if log_file:
            try:
                with open(log_file, "rb") as f:
                    err = f.read()[-2000:]
            except OSError:
                err = b""
        tail = (err or b"").decode("utf-8", "replace").strip().splitlines()
        raise ChildFailed(cmd, child.returncode, tail[-1] if tail else "")
    return record
