#!/usr/bin/env bash
# Regenerates the README pictures in docs/images/ (never edit them by hand):
#   dam_break_points.png    Cycles render of the dam-break sample, points display
#                           (the water made opaque blue: see scripts/make_images.py)
#   dam_break_surface.png   the same frame, meshed surface (`flip mesh`)
#   valley_flood_*.png      flood maps of samples/valley_flood (`flip floodmap`)
#   dam_break_whitewater.png  the dam break at half the sample's cell size with
#                           `"whitewater": {"enabled": true}`, meshed, at the impact on the far
#                           wall: the surface and the add-on's whitewater children (spray,
#                           foam, bubbles) with their default materials, a closer camera
# Bakes into out/images/ (kept; delete it to re-bake), renders with the newest bpy
# venv of scripts/test-blender.sh when there is one, else the blender binary.
#   FLIP_BIN=path/to/flip        default target/release/flip, then target/debug/flip
#   FLIP_SAMPLES=dir             folder holding the sample scenes (default samples/)
#   FLIP_DAM_FRAME=N             dam-break frames baked, the last one shown (default 12)
#   FLIP_VALLEY_FRAMES=N         shorten the valley bake (default: the scene's 90 frames)
#   FLIP_WW_FRAME=N              whitewater frames baked, the last one shown (default 19)
#   FLIP_IMAGES="..."            which pictures (default "dam_break valley_flood whitewater")
set -eu
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
export PYTHONDONTWRITEBYTECODE=1
BIN="${FLIP_BIN:-}"
for b in target/release/flip target/debug/flip; do [ -z "$BIN" ] && [ -x "$b" ] && BIN="$b"; done
[ -n "$BIN" ] || { echo "no flip binary: cargo build --release, or set FLIP_BIN"; exit 1; }
SAMPLES="${FLIP_SAMPLES:-samples}"
FRAME="${FLIP_DAM_FRAME:-12}"
WW_FRAME="${FLIP_WW_FRAME:-19}"
IMAGES=" ${FLIP_IMAGES:-dam_break valley_flood whitewater} "
want() { case "$IMAGES" in *" $1 "*) return 0;; esac; return 1; }
WORK=out/images
OUT=docs/images
mkdir -p "$WORK" "$OUT"

if [ -x .venv-bpy-latest/bin/python ]; then
  BL=(.venv-bpy-latest/bin/python scripts/make_images.py --)
else
  BL=(blender -b --factory-startup --python scripts/make_images.py --)
fi

baked() { [ -f "$1/cache.json" ] && python3 -c 'import json,sys; sys.exit(0 if json.load(open(sys.argv[1]))["complete"] else 1)' "$1/cache.json"; }

if want dam_break; then
  echo "== dam break: bake $FRAME frames, mesh them"
  if ! baked "$WORK/dam_break"; then
    "$BIN" bake "$SAMPLES/dam_break/scene.json" -o "$WORK/dam_break" --frames "$FRAME" --force --quiet
  fi
  [ -f "$WORK/dam_break/mesh/frame_000001.ply" ] || "$BIN" mesh "$WORK/dam_break"
fi

if want valley_flood; then
  echo "== valley flood: bake ${FLIP_VALLEY_FRAMES:-all} frames, flood maps"
  if ! baked "$WORK/valley_flood"; then
    "$BIN" bake "$SAMPLES/valley_flood/scene.json" -o "$WORK/valley_flood" --force --quiet \
      ${FLIP_VALLEY_FRAMES:+--frames "$FLIP_VALLEY_FRAMES"}
  fi
  [ -f "$WORK/valley_flood/flood/max_depth.png" ] || "$BIN" floodmap "$WORK/valley_flood"
fi

if want whitewater; then
  echo "== dam break with whitewater: bake $WW_FRAME frames at 0.025 m, mesh them"
  python3 -c 'import json, sys; s = json.load(open(sys.argv[1])); s["domain"]["cell_size"] = 0.025
s["whitewater"] = {"enabled": True}; json.dump(s, open(sys.argv[2], "w"), indent=1)' \
    "$SAMPLES/dam_break/scene.json" "$WORK/dam_break_whitewater.json"
  if ! baked "$WORK/dam_break_whitewater"; then
    "$BIN" bake "$WORK/dam_break_whitewater.json" -o "$WORK/dam_break_whitewater" \
      --frames "$WW_FRAME" --force --quiet
  fi
  [ -f "$WORK/dam_break_whitewater/mesh/frame_000001.ply" ] || "$BIN" mesh "$WORK/dam_break_whitewater"
fi

echo "== renders (${BL[0]})"
if want dam_break; then
  "${BL[@]}" render "$WORK/dam_break" "$FRAME" "$OUT/dam_break_points.png" --samples 32
  "${BL[@]}" render "$WORK/dam_break" "$FRAME" "$OUT/dam_break_surface.png" --surface --samples 32
fi
if want valley_flood; then
  for p in max_depth arrival_time; do
    "${BL[@]}" resize "$WORK/valley_flood/flood/$p.png" "$OUT/valley_flood_$p.png" 480
  done
fi
if want whitewater; then
  "${BL[@]}" render "$WORK/dam_break_whitewater" "$WW_FRAME" "$OUT/dam_break_whitewater.png" \
    --surface --whitewater --samples 32 --camera 0.9,-1.0,1.1 --target 1.75,0.5,0.2
fi
ls -l "$OUT"
