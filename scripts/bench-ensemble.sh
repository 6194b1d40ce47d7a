#!/usr/bin/env bash
# Prints what an ensemble costs against its members baked one after another
# on the same machine, and what the reduction costs at 100 members:
#   1. the 20 members of samples/breach_valley/ensemble.json, each baked
#      alone with every thread of the machine, one after another;
#   2. the same 20 as `flip ensemble` in the local pool and on a local Ray
#      cluster (one CPU per member);
#   3. the reduction of 100 members of the 150 x 50 rasters (the 20 members'
#      rasters, each used five times, given done records), through
#      `flip ensemble`, which then bakes nothing.
# Needs .venv-ensemble (bash scripts/ensure-ray.sh). No timed assertion: it
# prints figures and ratios, all from this one run.
set -eu
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
bash scripts/ensure-ray.sh
PY="$ROOT/.venv-ensemble/bin/python"
cargo build --release --quiet
FLIP="$ROOT/target/release/flip"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
SPEC=samples/breach_valley/ensemble.json
now() { date +%s.%N; }

"$FLIP" ensemble "$SPEC" -o "$WORK/plan" --plan-only 2>/dev/null
t0=$(now)
for s in "$WORK"/plan/members/*/scene.json; do
  "$FLIP" bake "$s" -o "$(dirname "$s")/cache" --quiet
done
t1=$(now)
seq_s=$(echo "$t1 - $t0" | bc)

t0=$(now)
"$FLIP" ensemble "$SPEC" -o "$WORK/pool" --pool --python "$PY" >/dev/null 2>&1
t1=$(now)
pool_s=$(echo "$t1 - $t0" | bc)

t0=$(now)
"$FLIP" ensemble "$SPEC" -o "$WORK/ray" --python "$PY" >/dev/null 2>&1
t1=$(now)
ray_s=$(echo "$t1 - $t0" | bc)

# 100 members: plan them, give each a finished member's rasters and a record.
mkdir "$WORK/base"
cp samples/breach_valley/{scene_breach.json,valley.asc,valley.prj} "$WORK/base/"
sed 's/"members": 20/"members": 100/' "$SPEC" >"$WORK/base/ensemble-100.json"
"$FLIP" ensemble "$WORK/base/ensemble-100.json" -o "$WORK/hundred" --plan-only 2>/dev/null
for k in $(seq 0 99); do
  m=$(printf '%s/hundred/members/%04d' "$WORK" "$k")
  src=$(printf '%s/pool/members/%04d/flood' "$WORK" $((k % 20)))
  cp -r "$src" "$m/flood"
  echo '{"status": "done", "flood": "flood", "attempts": 1}' >"$m/record.json"
done
reduce_line=$("$FLIP" ensemble "$WORK/base/ensemble-100.json" -o "$WORK/hundred" 2>&1 | grep reduced)

cores=$(nproc)
echo "ensemble of 20 members (samples/breach_valley/ensemble.json), $cores cores, release build:"
printf '  one after another (each bake with %d threads): %6.1f s\n' "$cores" "$seq_s"
printf '  flip ensemble --pool (1 CPU per member):       %6.1f s  (%.2fx)\n' "$pool_s" "$(echo "$seq_s / $pool_s" | bc -l)"
printf '  flip ensemble on a local Ray cluster:           %6.1f s  (%.2fx)\n' "$ray_s" "$(echo "$seq_s / $ray_s" | bc -l)"
echo "reduction of 100 members of 150 x 50 cells: ${reduce_line#ensemble: }"
