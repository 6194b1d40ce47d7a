#!/usr/bin/env bash
# Tests of the Blender add-on (blender_addon/):
#   1. io unit tests (plain python3, no numpy; then again with numpy from .venv-bpy)
#   2. the add-on inside Debian's Blender 3.4 (blender -b --factory-startup --python ...)
#   3. the add-on inside Blender 4.5 LTS (PyPI bpy module in .venv-bpy)
# Installs what is missing: Debian's blender package (as root, apt-get) and the venv.
# Ends with one line "N passed, N failed"; exits non-zero when anything failed.
# Set FLIP_TEST_CACHE=/path/to/cache (made by `flip bake`) to import an engine cache too.
set -u
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
VENV="${FLIP_BPY_VENV:-$ROOT/.venv-bpy}"
export PYTHONDONTWRITEBYTECODE=1
LOG_DIR="$(mktemp -d "${TMPDIR:-/tmp}/flip-test-blender.XXXXXX")"
trap 'rm -rf "$LOG_DIR"' EXIT

PASSED=0
FAILED=0
SKIPPED=0
SUMMARY=()

note() { echo "== $*"; }

ensure_blender() {
  if command -v blender >/dev/null 2>&1; then return 0; fi
  if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then
    note "installing Debian's blender package"
    apt-get update -qq </dev/null >/dev/null || true
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq blender </dev/null >/dev/null
  fi
  command -v blender >/dev/null 2>&1
}

pick_python311() {
  for p in python3.11 python3; do
    if command -v "$p" >/dev/null 2>&1 &&
       "$p" -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else 1)' 2>/dev/null; then
      command -v "$p"; return 0
    fi
  done
  return 1
}

ensure_venv() {
  if [ -x "$VENV/bin/python" ] && "$VENV/bin/python" -c 'import importlib.util as u, sys; sys.exit(0 if u.find_spec("bpy") else 1)' 2>/dev/null; then
    return 0
  fi
  local py
  py="$(pick_python311)" || { echo "no python3.11 for the bpy 4.5 wheel"; return 1; }
  note "creating $VENV with bpy==4.5.* (a 373 MB wheel)"
  "$py" -m venv "$VENV" && "$VENV/bin/pip" install -q --disable-pip-version-check 'bpy==4.5.*' </dev/null
}

# run NAME TIMEOUT CMD...: counts the RESULT line the test prints
run() {
  local name="$1" limit="$2"; shift 2
  local log="$LOG_DIR/$(echo "$name" | tr -c 'A-Za-z0-9' '_').log"
  note "$name"
  local start=$SECONDS
  timeout "$limit" "$@" </dev/null >"$log" 2>&1
  local rc=$?
  # keep the output readable: drop Cycles' per-tile progress lines
  grep -v -E '^(Fra:|Saved: |Time: |flip: loaded|Read blend|Info: Saved|Info: Total files)' "$log" \
    | grep -E '^(ok |FAIL|skip|TIMING|RESULT|Traceback|  File|    |[A-Za-z]*Error|AssertionError)' || true
  local line p f s
  line="$(grep -E '^RESULT: passed=[0-9]+ failed=[0-9]+' "$log" | tail -n 1)"
  if [ -z "$line" ]; then
    echo "   no RESULT line (exit status $rc); last output:"; tail -n 30 "$log"
    p=0; f=1; s=0
  else
    p="$(echo "$line" | sed -E 's/.*passed=([0-9]+).*/\1/')"
    f="$(echo "$line" | sed -E 's/.*failed=([0-9]+).*/\1/')"
    s="$(echo "$line" | sed -nE 's/.*skipped=([0-9]+).*/\1/p')"; s="${s:-0}"
    if [ "$rc" != "0" ] && [ "$f" = "0" ]; then
      echo "   exit status $rc although no case failed"; f=1
    fi
  fi
  PASSED=$((PASSED + p)); FAILED=$((FAILED + f)); SKIPPED=$((SKIPPED + s))
  SUMMARY+=("$name: $p passed, $f failed, $s skipped ($((SECONDS - start)) s)")
}

run "io unit tests (python3, no numpy)" 120 python3 tests/blender/test_io.py

if ensure_blender; then
  run "add-on in $(blender --version 2>/dev/null | head -n 1)" 300 \
    blender -b --factory-startup --python tests/blender/test_addon_blender.py
else
  echo "blender is not installed and could not be installed"; FAILED=$((FAILED + 1))
  SUMMARY+=("Blender 3.4: not available (counted as 1 failed)")
fi

# the real UI (event loop, modal bake, Esc) under a virtual X display
ensure_xvfb() {
  if command -v xvfb-run >/dev/null 2>&1; then return 0; fi
  if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then
    note "installing xvfb (virtual display for the UI test)"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq xvfb xauth </dev/null >/dev/null 2>&1 || {
      apt-get update -qq </dev/null >/dev/null 2>&1
      DEBIAN_FRONTEND=noninteractive apt-get install -y -qq xvfb xauth </dev/null >/dev/null 2>&1; }
  fi
  command -v xvfb-run >/dev/null 2>&1
}
if command -v blender >/dev/null 2>&1; then
  if ensure_xvfb; then
    run "add-on in the Blender UI (xvfb)" 180 \
      xvfb-run -a -s "-screen 0 1280x800x24" \
      blender --factory-startup --enable-event-simulate --python tests/blender/test_ui.py
  else
    echo "xvfb-run is not available: UI test not run"; SKIPPED=$((SKIPPED + 1))
    SUMMARY+=("Blender UI: not run (no xvfb-run)")
  fi
fi

if ensure_venv; then
  run "io unit tests ($VENV python, numpy)" 120 "$VENV/bin/python" tests/blender/test_io.py
  run "add-on in bpy $("$VENV/bin/python" -c 'import importlib.metadata as m; print(m.version("bpy"))' 2>/dev/null) module" 300 \
    "$VENV/bin/python" tests/blender/test_addon_blender.py
else
  echo "the bpy 4.5 venv could not be set up"; FAILED=$((FAILED + 1))
  SUMMARY+=("bpy 4.5: not available (counted as 1 failed)")
fi

echo
for l in "${SUMMARY[@]}"; do echo "   $l"; done
[ "$SKIPPED" != "0" ] && echo "   ($SKIPPED skipped cases are not counted)"
echo "$PASSED passed, $FAILED failed"
[ "$FAILED" = "0" ]
