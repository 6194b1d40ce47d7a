#!/usr/bin/env bash
# Every test of the project: the Rust suite (unit, integration and GPU tests
# on the real wgpu path: lavapipe when there is no GPU), then the Blender
# add-on on the version matrix of scripts/test-blender.sh (Blender 3.4 binary and
# UI, bpy 4.2, 4.5, 5.0 and the newest 5.x) on a cache baked by the engine.
# then flip_ensemble's tests (ensembles and farm renders on a local Ray cluster).
# Installs what is missing (Vulkan driver, GDAL's gdalinfo, Blender, xvfb, one venv per bpy
# version, .venv-ensemble with Ray) when root. Ends with one line "N passed, N failed"
# (Rust tests, one per Blender suite, one per Python test); non-zero exit on any failure.
set -u
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
export CARGO_TERM_COLOR=never
LOG="$(mktemp -d)"
trap 'rm -rf "$LOG"' EXIT
status=0
passed=0
failed=0

bash scripts/ensure-vulkan.sh || status=1
bash scripts/ensure-gdal.sh || status=1
# Blender, xvfb and the bpy venvs download while the Rust side compiles.
bash scripts/prepare-blender.sh >"$LOG/prepare.log" 2>&1 &
PREPARE=$!
bash scripts/ensure-ray.sh >"$LOG/ray.log" 2>&1 &
RAYPREP=$!

echo "== cargo test"
cargo test --no-fail-fast 2>&1 | tee "$LOG/cargo.log" | grep -v 'XDG_RUNTIME_DIR'
[ "${PIPESTATUS[0]}" = "0" ] || status=1
p=$(grep -Eo '^test result: [a-zA-Z]+\. [0-9]+ passed; [0-9]+ failed' "$LOG/cargo.log" | awk '{s+=$4} END {print s+0}')
f=$(grep -Eo '^test result: [a-zA-Z]+\. [0-9]+ passed; [0-9]+ failed' "$LOG/cargo.log" | awk '{s+=$6} END {print s+0}')
passed=$((passed + p)); failed=$((failed + f))
if [ "$p" = "0" ]; then echo "cargo ran no test"; status=1; fi

if [ -f fuzz/Cargo.toml ]; then
  echo "== fuzz targets compile (cargo check)"
  if CARGO_TARGET_DIR="$ROOT/target" cargo check --quiet --manifest-path fuzz/Cargo.toml 2>&1 | tail -20; [ "${PIPESTATUS[0]}" = "0" ]; then
    passed=$((passed + 1))
  else
    failed=$((failed + 1)); status=1
  fi
fi

echo "== engine cache for the Blender tests"
CACHE="$LOG/blender-cache"
if target/debug/flip bake samples/dam_break/scene.json -o "$CACHE" --frames 4 --quiet 2>"$LOG/bake.err"; then
  export FLIP_TEST_CACHE="$CACHE" FLIP_TEST_BIN="$ROOT/target/debug/flip"
else
  grep -v XDG_RUNTIME_DIR "$LOG/bake.err"
  echo "bake for the Blender tests failed"; failed=$((failed + 1)); status=1
fi

echo "== Blender add-on"
wait "$PREPARE"
cat "$LOG/prepare.log"
bash scripts/test-blender.sh 2>&1 | tee "$LOG/blender.log"
[ "${PIPESTATUS[0]}" = "0" ] || status=1
line=$(grep -E '^[0-9]+ passed, [0-9]+ failed' "$LOG/blender.log" | tail -1)
if [ -n "$line" ]; then
  passed=$((passed + $(echo "$line" | awk '{print $1}')))
  failed=$((failed + $(echo "$line" | awk '{print $3}')))
else
  failed=$((failed + 1)); status=1
fi

echo "== ensembles and farm renders (python/tests, flip_ensemble on Ray)"
if wait "$RAYPREP" && [ -x .venv-ensemble/bin/python ]; then
  FLIP_TEST_BIN="$ROOT/target/debug/flip" .venv-ensemble/bin/python -m unittest discover \
    -s python/tests -v >"$LOG/py.log" 2>&1
  grep -E '^test_' "$LOG/py.log" | cut -c1-160
  grep -E '^(FAIL|ERROR):' "$LOG/py.log"
  tail -3 "$LOG/py.log"
  ran=$(grep -Eo '^Ran [0-9]+ test' "$LOG/py.log" | awk '{print $2}')
  ran=${ran:-0}
  bad=$(grep -Eo '(failures|errors)=[0-9]+' "$LOG/py.log" | awk -F= '{s+=$2} END {print s+0}')
  skip=$(grep -Eo 'skipped=[0-9]+' "$LOG/py.log" | awk -F= '{s+=$2} END {print s+0}')
  passed=$((passed + ran - bad - skip)); failed=$((failed + bad))
  [ "$ran" != "0" ] || { echo "python ran no test"; failed=$((failed + 1)); }
  [ "$skip" = "0" ] || echo "($skip Python tests skipped: see the reasons above)"
else
  cat "$LOG/ray.log"
  echo ".venv-ensemble missing: the ensemble tests did not run"; failed=$((failed + 1)); status=1
fi

echo
echo "$passed passed, $failed failed"
[ "$failed" = "0" ] || status=1
exit $status
