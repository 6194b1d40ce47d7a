#!/usr/bin/env bash
# Tests of the Blender add-on (blender_addon/) on every Blender an artist runs today:
#
#   version                     how                                    cases
#   io unit tests               python3 (no numpy), a venv's (numpy)   all
#   Blender 3.4 (Debian)        blender -b --python-exit-code 1        full tier
#   Blender 3.4 UI              the same binary under xvfb-run         UI steps
#   bpy 4.2 LTS, 4.5 LTS, 5.0   PyPI wheel in a python3 (3.11) venv    core tier
#   bpy newest 5.x              PyPI wheel in a python3.13 venv        full tier
#
# core tier: install, version differences (CompatTest), import, timeline, velocity/id,
# surface, motion blur, node mode, errors, the engine cache (points, surface, nodes).
# full tier adds the heavy or version-independent cases: renders checked against the
# particles' projection, headless commands, bake operator, save/reopen, 1M-point timing.
#
# Installs what is missing: Debian's blender and xvfb (apt-get, as root), one venv per
# bpy version (.venv-bpy-4.2, .venv-bpy-4.5, .venv-bpy-5.0, .venv-bpy-latest; kept
# between runs; delete one to rebuild it). No python3.13: the newest 5.x is skipped,
# with the reason printed.
# Each suite is one result, counted by its exit status. Ends with "N passed, N failed"
# (suites); exits non-zero when anything failed.
# FLIP_TEST_SW_CACHE=/path/to/cache (a `"model": "shallow_water"` bake) likewise for the
# 2D engine; without it, samples/breach_valley/scene_shallow.json is baked (4 frames).
# FLIP_TEST_COUPLED_CACHE=/path/to/cache (a `"model": "coupled"` bake) likewise; without it,
# tests/data/coupled_channel.json is baked (16 frames, seconds).
# FLIP_TEST_WW_CACHE=/path/to/cache (a bake with whitewater on) likewise; without it, the
# dam break with `"whitewater": {"enabled": true}` is baked (24 frames, past the impact).
# FLIP_TEST_CACHE=/path/to/cache (made by `flip bake`) imports an engine cache; without
# it, a 4-frame cache is baked when a flip binary is found (FLIP_TEST_BIN, else
# target/release/flip or target/debug/flip).
# tests/blender/test_shot.py (a shot set up with physics roles, baked by that binary,
# shipped inside the add-on zip) runs on every version; its cases that need an engine
# feature the binary lacks are skipped with the engine's answer as the reason.
# tests/blender/test_motion.py (an animated obstacle: export, bake, playback) likewise.
set -u
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
export PYTHONDONTWRITEBYTECODE=1
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
LOG_DIR="$(mktemp -d "${TMPDIR:-/tmp}/flip-test-blender.XXXXXX")"
trap 'rm -rf "$LOG_DIR"' EXIT
T0=$SECONDS

PASSED=0
FAILED=0
SKIPPED=0
SUMMARY=()

. "$ROOT/scripts/blender-matrix.sh"

# run NAME TIMEOUT CMD...: one result, from the exit status
run() {
  local name="$1" limit="$2"; shift 2
  local log="$LOG_DIR/$(echo "$name" | tr -c 'A-Za-z0-9' '_').log"
  note "$name"
  local start=$SECONDS
  timeout "$limit" "$@" </dev/null >"$log" 2>&1
  local rc=$?
  # keep the output readable: cases, failures, timings (no per-frame loader lines)
  grep -E '^(ok  |FAIL|skip|ERROR:|Traceback|  File|    |[A-Za-z]*Error|TIMING|  render check|  motion blur|  export|  bake|  cancelled|  re-mesh|  headless)|^=== | run, [0-9]+ failed' "$log" || true
  local counts
  counts="$(grep -Eo '[0-9]+ run, [0-9]+ failed, [0-9]+ skipped' "$log" | tail -n 1)"
  if [ "$rc" = "0" ]; then
    PASSED=$((PASSED + 1)); SUMMARY+=("ok     $name: ${counts:-?} ($((SECONDS - start)) s)")
  else
    FAILED=$((FAILED + 1))
    [ "$rc" = "124" ] && echo "   timed out after $limit s"
    [ -z "$counts" ] && { echo "   exit status $rc; last output:"; tail -n 30 "$log"; }
    SUMMARY+=("FAILED $name: ${counts:-no summary} (exit status $rc, $((SECONDS - start)) s)")
  fi
}

skip() {  # skip NAME REASON: printed, counted apart
  echo "== $1: SKIPPED: $2"
  SKIPPED=$((SKIPPED + 1)); SUMMARY+=("skip   $1: $2")
}

fail_setup() {  # fail_setup NAME REASON
  echo "== $1: FAILED: $2"
  FAILED=$((FAILED + 1)); SUMMARY+=("FAILED $1: $2")
}

# flip_binary: FLIP_TEST_BIN, else target/release/flip, else target/debug/flip, else ""
flip_binary() {
  local bin="${FLIP_TEST_BIN:-}" b
  for b in "$ROOT/target/release/flip" "$ROOT/target/debug/flip"; do
    [ -z "$bin" ] && [ -x "$b" ] && bin="$b"
  done
  echo "$bin"
}

# -- an engine cache --------------------------------------------------------
if [ -z "${FLIP_TEST_CACHE:-}" ]; then
  bin="$(flip_binary)"
  if [ -z "$bin" ]; then
    echo "== no engine cache (FLIP_TEST_CACHE unset, no flip binary found): the engine cases skip"
  elif "$bin" bake samples/dam_break/scene.json -o "$LOG_DIR/engine-cache" \
       --frames 4 --quiet >"$LOG_DIR/bake.log" 2>&1; then
    export FLIP_TEST_CACHE="$LOG_DIR/engine-cache" FLIP_TEST_BIN="$bin"
    note "engine cache baked with $bin"
  else
    grep -v XDG_RUNTIME_DIR "$LOG_DIR/bake.log" | tail -n 5
    fail_setup "engine cache" "$bin could not bake samples/dam_break (the engine cases skip)"
  fi
fi

# -- a whitewater cache (issue 29): the dam break with whitewater on, past its impact
# on the far wall (frame 17 of 30 fps), so the spray of the run-up is in it
if [ -z "${FLIP_TEST_WW_CACHE:-}" ]; then
  bin="$(flip_binary)"
  if [ -z "$bin" ]; then
    echo "== no whitewater cache (no flip binary found): its cases skip"
  else
    python3 -c 'import json, sys; s = json.load(open(sys.argv[1])); s["whitewater"] = {"enabled": True}
json.dump(s, open(sys.argv[2], "w"), indent=1)' samples/dam_break/scene.json "$LOG_DIR/ww_scene.json"
    if "$bin" bake "$LOG_DIR/ww_scene.json" -o "$LOG_DIR/ww-cache" --frames 24 --quiet \
         >"$LOG_DIR/bake-ww.log" 2>&1; then
      export FLIP_TEST_WW_CACHE="$LOG_DIR/ww-cache"
      note "whitewater cache baked with $bin"
    elif grep -q "unknown field .whitewater" "$LOG_DIR/bake-ww.log"; then
      echo "== $bin has no whitewater (an engine before issue 29): the whitewater engine cases skip"
    else
      grep -v XDG_RUNTIME_DIR "$LOG_DIR/bake-ww.log" | tail -n 5
      fail_setup "whitewater cache" "$bin could not bake the dam break with whitewater on"
    fi
  fi
fi

# -- a shallow-water cache (the 2D engine: a point per wet cell, a height-field surface)
if [ -z "${FLIP_TEST_SW_CACHE:-}" ]; then
  bin="$(flip_binary)"
  if [ -z "$bin" ]; then
    echo "== no shallow-water cache (no flip binary found): its case skips"
  elif "$bin" bake samples/breach_valley/scene_shallow.json -o "$LOG_DIR/sw-cache" \
       --frames 4 --quiet >"$LOG_DIR/bake-sw.log" 2>&1; then
    export FLIP_TEST_SW_CACHE="$LOG_DIR/sw-cache"
    note "shallow-water cache baked with $bin"
  else
    grep -v XDG_RUNTIME_DIR "$LOG_DIR/bake-sw.log" | tail -n 5
    fail_setup "shallow-water cache" "$bin could not bake samples/breach_valley/scene_shallow.json"
  fi
fi
if [ -z "${FLIP_TEST_COUPLED_CACHE:-}" ]; then
  bin="$(flip_binary)"
  if [ -z "$bin" ]; then
    echo "== no coupled cache (no flip binary found): its case skips"
  elif "$bin" bake tests/data/coupled_channel.json -o "$LOG_DIR/coupled-cache" \
       --quiet >"$LOG_DIR/bake-coupled.log" 2>&1; then
    export FLIP_TEST_COUPLED_CACHE="$LOG_DIR/coupled-cache"
    note "coupled cache baked with $bin"
  else
    grep -v XDG_RUNTIME_DIR "$LOG_DIR/bake-coupled.log" | tail -n 5
    fail_setup "coupled cache" "$bin could not bake tests/data/coupled_channel.json"
  fi
fi

# -- the matrix -------------------------------------------------------------
run "io unit tests (python3, no numpy)" 120 python3 tests/blender/test_io.py

if ensure_blender; then
  B="$(blender --version 2>/dev/null | head -n 1)"
  FLIP_TEST_TIER=full run "$B (Debian binary, full tier)" 300 \
    blender -b --factory-startup --python-exit-code 1 --python tests/blender/test_addon_blender.py
  run "$B shot (Debian binary)" 300 \
    blender -b --factory-startup --python-exit-code 1 --python tests/blender/test_shot.py
  run "$B moving obstacles (Debian binary)" 300 \
    blender -b --factory-startup --python-exit-code 1 --python tests/blender/test_motion.py
  if ensure_xvfb; then
    run "$B UI (xvfb)" 180 xvfb-run -a -s "-screen 0 1280x800x24" \
      blender --factory-startup --enable-event-simulate --python-exit-code 1 --python tests/blender/test_ui.py
  else
    fail_setup "$B UI" "xvfb-run is not available and could not be installed"
  fi
else
  fail_setup "Blender 3.4" "blender is not installed and could not be installed (run as root)"
fi

IO_NUMPY_DONE=""
for row in "${BPY_MATRIX[@]}"; do
  IFS='|' read -r label suffix py spec tier <<<"$row"
  if [ -z "$py" ]; then
    if [ "$suffix" = "latest" ]; then
      skip "bpy $label" "no python3.13 on this machine (bpy 5.1+ wheels are for Python 3.13 only)"
    else
      fail_setup "bpy $label" "no python3.11 for the bpy $label wheel"
    fi
    continue
  fi
  dir="$VENV_ROOT/.venv-bpy-$suffix"
  if ! ensure_venv "$dir" "$py" "$spec"; then
    fail_setup "bpy $label" "could not create $dir with $spec"
    continue
  fi
  if [ -z "$IO_NUMPY_DONE" ]; then
    run "io unit tests ($(basename "$dir") python, numpy)" 120 "$dir/bin/python" tests/blender/test_io.py
    IO_NUMPY_DONE=1
  fi
  pyv="$("$dir/bin/python" -c 'import sys; print("%d.%d" % sys.version_info[:2])')"
  FLIP_TEST_TIER="$tier" run "bpy $(bpy_version "$dir") on Python $pyv ($tier tier)" 300 \
    "$dir/bin/python" tests/blender/test_addon_blender.py
  run "bpy $(bpy_version "$dir") shot" 300 "$dir/bin/python" tests/blender/test_shot.py
  run "bpy $(bpy_version "$dir") moving obstacles" 300 "$dir/bin/python" tests/blender/test_motion.py
done

echo
for l in "${SUMMARY[@]}"; do echo "   $l"; done
[ "$SKIPPED" != "0" ] && echo "   ($SKIPPED suites skipped, not counted)"
echo "   test-blender.sh wall time: $((SECONDS - T0)) s"
echo "$PASSED passed, $FAILED failed"
[ "$FAILED" = "0" ]
