#!/usr/bin/env bash
# Fuzzes the readers of untrusted input with libFuzzer for a fixed time each:
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]
# Targets: scene stl ply_points ply_mesh checkpoint dem_asc (all by default).
# Works on the stable toolchain: cargo-fuzz is not needed (nor nightly). The
# coverage instrumentation cargo-fuzz would add is passed as stable -C flags;
# only AddressSanitizer (-Zsanitizer, nightly) is left out, which safe Rust
# barely needs. Crashes land in fuzz/artifacts/TARGET/; the script fails if
# any target finds one. Not part of the test suite (it runs for minutes).
set -euo pipefail
cd "$(dirname "$0")/.."
SECS=${1:-60}
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(scene stl ply_points ply_mesh checkpoint dem_asc)
HOST=$(rustc -vV | sed -n 's/^host: //p')

# Instrument like `cargo fuzz build -s none`. --target keeps the flags off
# build scripts and proc macros.
export RUSTFLAGS="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares --cfg fuzzing -Cdebug-assertions -Coverflow-checks"
cargo build --release --manifest-path fuzz/Cargo.toml --target "$HOST" --target-dir fuzz/target --bins

failed=0
for t in "${TARGETS[@]}"; do
  corpus=fuzz/corpus/$t
  mkdir -p "$corpus" "fuzz/artifacts/$t"
  # Seed the corpus from the committed seeds and the project's samples.
  cp -n fuzz/seeds/$t/* "$corpus"/ 2>/dev/null || true
  if [ "$t" = scene ]; then
    for s in samples/*/*.json; do cp -n "$s" "$corpus/sample_$(basename "$(dirname "$s")").json"; done
  fi
  echo "== fuzzing $t for ${SECS}s ($(ls "$corpus" | wc -l) inputs in the corpus)"
  # rss_limit: a reader that allocates from a lying header dies here;
  # timeout: a hang counts as a crash.
  if ! "fuzz/target/$HOST/release/$t" "$corpus" -max_total_time="$SECS" -rss_limit_mb=2048 \
      -malloc_limit_mb=1024 -timeout=10 -max_len=65536 -print_final_stats=1 \
      -artifact_prefix="fuzz/artifacts/$t/" 2>"fuzz/artifacts/$t.log"; then
    echo "!! $t: crash, hang or memory blow-up; see fuzz/artifacts/$t/ and fuzz/artifacts/$t.log"
    tail -30 "fuzz/artifacts/$t.log"
    failed=1
  else
    grep -E "stat::number_of_executed_units|stat::new_units_added|cov:" "fuzz/artifacts/$t.log" | tail -3
  fi
done
exit $failed
