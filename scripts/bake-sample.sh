#!/usr/bin/env bash
# The main job on the bundled sample: bakes samples/dam_break into out/dam_break
# (installs the software Vulkan driver first when the machine has none).
set -eu
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/ensure-vulkan.sh
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
cargo run --release --quiet -- bake samples/dam_break/scene.json -o "${1:-out/dam_break}" "${@:2}"
