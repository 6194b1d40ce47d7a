#!/usr/bin/env bash
# What the whitewater costs: the res-N dam break (2 x 1 x 1 m tank,
# 0.5 x 1 x 0.5 m column, N cells along x; default 64) baked with the
# whitewater off and on, alternated in the same run (REPS times each,
# default 3), on the native engine (--backend cpu, the CPU path) and, with
# BACKEND=gpu, on the WGSL one. Prints each bake's wall time, the best of
# each, the ratio on/off, the diffuse particles alive at the last frame,
# and the 'whitewater' pass's share from --stats.
#   scripts/bench-whitewater.sh [N] [FRAMES]
set -eu
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
RES="${1:-64}"
FRAMES="${2:-60}"
REPS="${REPS:-3}"
BACKEND="${BACKEND:-cpu}"
BIN="${FLIP_BIN:-target/release/flip}"
[ -x "$BIN" ] || cargo build --release
WORK="$(mktemp -d "${TMPDIR:-/tmp}/flip-bench-ww.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
cell=$(python3 -c "print(2.0 / $RES)")
for ww in false true; do
  cat >"$WORK/scene-$ww.json" <<JSON
{ "version": 1, "domain": { "min": [0,0,0], "max": [2,1,1], "cell_size": $cell },
  "fluid": [ { "box": { "min": [0,0,0], "max": [0.5,1,0.5] } } ],
  "output": { "fps": 30, "frames": $FRAMES },
  "whitewater": { "enabled": $ww } }
JSON
done
echo "dam break res $RES ($FRAMES frames), backend $BACKEND, $REPS runs each, alternated"
declare -A best
for rep in $(seq "$REPS"); do
  for ww in false true; do
    t0=$(date +%s.%N)
    "$BIN" bake "$WORK/scene-$ww.json" -o "$WORK/out-$ww" --force --backend "$BACKEND" --stats \
      >"$WORK/stats-$ww.txt" 2>&1
    t1=$(date +%s.%N)
    s=$(python3 -c "print(f'{$t1 - $t0:.2f}')")
    echo "  run $rep whitewater $ww: $s s"
    b="${best[$ww]:-1e9}"
    best[$ww]=$(python3 -c "print(min($b, $s))")
  done
done
alive=$(python3 -c "
import json
m = json.load(open('$WORK/out-true/cache.json'))
print(m['frames'][-1]['whitewater_count'], sum(sum(f['whitewater_count']) for f in m['frames']))")
share=$(grep -E '^whitewater_|whitewater (read back|PLY)' "$WORK/stats-true.txt" | sed 's/  */ /g' | paste -sd ';' || true)
echo "best: off ${best[false]} s, on ${best[true]} s, on/off $(python3 -c "print(f'{${best[true]} / ${best[false]}:.3f}')")"
echo "diffuse particles at the last frame [spray, foam, bubble], summed over frames: $alive"
echo "whitewater's passes and host stages (--stats, last run: name total_ms count mean_us share): ${share:-not reported}"
