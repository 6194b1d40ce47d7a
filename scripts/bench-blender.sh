#!/usr/bin/env bash
# Import speed of a 1M-point frame on every Blender of the test matrix: the add-on's
# loader beside Blender's own PLY importer of the same file (tests/blender/bench_import.py).
# Uses (or creates) the same venvs as scripts/test-blender.sh. Prints a Markdown table.
#   scripts/bench-blender.sh [--points N] [--repeat R]
set -u
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
export PYTHONDONTWRITEBYTECODE=1
. "$ROOT/scripts/blender-matrix.sh"
LOG="$(mktemp)"
trap 'rm -f "$LOG"' EXIT

bench() {  # bench CMD...: appends the BENCH line (or a note) to $LOG
  local out
  out="$(timeout 600 "$@" </dev/null 2>&1)"
  if echo "$out" | grep -q '^BENCH|'; then
    echo "$out" | grep '^BENCH|' | tee -a "$LOG"
  else
    echo "$out" | tail -n 20; echo "BENCH FAILED: $*" | tee -a "$LOG"
  fi
}

if ensure_blender; then
  note "$(blender --version 2>/dev/null | head -n 1)"
  bench blender -b --factory-startup --python tests/blender/bench_import.py -- "$@"
fi
for row in "${BPY_MATRIX[@]}"; do
  IFS='|' read -r label suffix py spec _tier <<<"$row"
  if [ -z "$py" ]; then echo "== bpy $label: skipped (no interpreter for it)"; continue; fi
  dir="$VENV_ROOT/.venv-bpy-$suffix"
  ensure_venv "$dir" "$py" "$spec" || { echo "== bpy $label: no venv"; continue; }
  note "bpy $(bpy_version "$dir")"
  bench "$dir/bin/python" tests/blender/bench_import.py "$@"
done

echo
echo "| Blender | Python | numpy | points | add-on, one frame (s) | Blender's PLY import (s) | importer |"
echo "|---|---|---|---|---|---|---|"
grep '^BENCH|' "$LOG" | awk -F'|' '{printf "| %s | %s | %s | %s | %s | %s | `%s` |\n", $2, $3, $4, $5, $6, $7, $8}'
