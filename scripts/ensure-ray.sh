#!/usr/bin/env bash
# Creates .venv-ensemble (python3) with the repository's flip_ensemble package
# installed editable (the venv runs python/ as it is in the checkout, and the
# farm finds blender_addon/headless.py beside it) and the Ray it pins
# (python/pyproject.toml), for `flip ensemble`, `flip render-farm` and their
# tests. An existing venv is kept; pip runs again only when
# python/pyproject.toml changed (a stamp in the venv).
set -u
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${FLIP_ENSEMBLE_VENV:-$ROOT/.venv-ensemble}"
PY="${PYTHON:-python3}"
if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV" || { echo "ensure-ray: could not create $VENV"; exit 1; }
fi
stamp="$VENV/.flip-ensemble-stamp"
want=$(sha256sum "$ROOT/python/pyproject.toml" | cut -c1-16)
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -e "$ROOT/python" \
    || { echo "ensure-ray: pip install -e ./python failed"; exit 1; }
  echo "$want" >"$stamp"
fi
"$VENV/bin/python" -c 'import ray, flip_ensemble' || { echo "ensure-ray: ray or flip_ensemble does not import"; exit 1; }
