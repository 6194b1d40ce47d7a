"""Running a unittest module inside Blender (the blender binary or the bpy module).

- cases run in the order they are written (classes, then methods, by line), since
  some share one Blender session (a scene built by one case is used by the next);
- a summary line per run, then the process ends with exit status 0 (all passed or
  skipped) or 1, through ``os._exit`` after flushing: the bpy module can hang in a
  destructor at interpreter exit, and scripts/test-blender.sh counts exit statuses.
"""

import inspect
import os
import shutil
import sys
import time
import traceback
import unittest


def _line(obj):
    try:
        return inspect.getsourcelines(obj)[1]
    except (OSError, TypeError):
        return 0


def ordered_suite(namespace):
    """Every TestCase defined in ``namespace`` (a script's globals()), classes and
    methods in source order."""
    loader = unittest.TestLoader()
    name = namespace.get("__name__")
    classes = [c for c in namespace.values()
               if isinstance(c, type) and issubclass(c, unittest.TestCase)
               and c.__module__ == name]
    suite = unittest.TestSuite()
    for cls in sorted(classes, key=_line):
        names = loader.getTestCaseNames(cls)
        names = sorted(names, key=lambda n: _line(getattr(cls, n)))
        suite.addTests(cls(n) for n in names)
    return suite


class LineResult(unittest.TextTestResult):
    """One line per case, on a line of its own (the add-on's debug output interleaves)."""

    def startTest(self, test):
        self._t0 = time.perf_counter()
        super().startTest(test)

    def _line(self, word, test, extra=""):
        name = "%s.%s" % (type(test).__name__, getattr(test, "_testMethodName", str(test)))
        dt = time.perf_counter() - getattr(self, "_t0", time.perf_counter())
        print("\n%s %s (%.2f s)%s" % (word, name, dt, extra), file=sys.stdout, flush=True)

    def addSuccess(self, test):
        super().addSuccess(test)
        self._line("ok  ", test)

    def addFailure(self, test, err):
        super().addFailure(test, err)
        self._line("FAIL", test)

    def addError(self, test, err):
        super().addError(test, err)
        self._line("FAIL", test, " (error)")

    def addSkip(self, test, reason):
        super().addSkip(test, reason)
        self._line("skip", test, ": " + reason)


def run(namespace, title, timings=()):
    """Run the cases of ``namespace`` (a script's globals()); returns the exit status (0: nothing failed)."""
    print("=== %s ===" % title, flush=True)
    t0 = time.perf_counter()
    runner = unittest.TextTestRunner(stream=sys.stdout, verbosity=0, resultclass=LineResult)
    res = runner.run(ordered_suite(namespace))
    for line in timings:
        print("TIMING [%s]: %s" % (title, line))
    bad = len(res.failures) + len(res.errors) + len(res.unexpectedSuccesses)
    print("%s: %d run, %d failed, %d skipped in %.1f s"
          % (title, res.testsRun, bad, len(res.skipped), time.perf_counter() - t0), flush=True)
    return 0 if bad == 0 and res.testsRun > 0 else 1


def exit_now(code, tmp_dirs=()):
    """Flush, remove temporary folders, and leave at once with ``code``."""
    try:
        for d in tmp_dirs:
            if d:
                shutil.rmtree(d, ignore_errors=True)
        bpy = sys.modules.get("bpy")  # only when this process runs Blender
        if bpy is not None:
            # os._exit skips Blender's own clean-up of its session temp folder
            td = bpy.app.tempdir
            if td and os.path.basename(os.path.normpath(td)).startswith("blender_"):
                shutil.rmtree(td, ignore_errors=True)
    except BaseException:
        traceback.print_exc()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def main(namespace, title, timings=(), tmp_dirs=()):
    code = 1
    try:
        code = run(namespace, title, timings)
    except BaseException:
        traceback.print_exc()
    exit_now(code, tmp_dirs)


def has_numpy():
    try:
        import numpy  # noqa: F401 pylint: disable=unused-import
        return True
    except ImportError:
        return False
