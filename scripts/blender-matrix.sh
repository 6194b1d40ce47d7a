# Sourced by scripts/test-blender.sh and scripts/bench-blender.sh: the Blender versions
# the add-on is tested on, and how to get each (apt-get for Debian's blender, one venv
# per PyPI bpy version). Needs ROOT; VENV_ROOT defaults to ROOT (FLIP_VENV_ROOT).
VENV_ROOT="${FLIP_VENV_ROOT:-$ROOT}"

note() { echo "== $*"; }
as_root() { [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; }

apt_install() {
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@" </dev/null >/dev/null 2>&1 || {
    apt-get update -qq </dev/null >/dev/null 2>&1
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@" </dev/null >/dev/null 2>&1; }
}

ensure_blender() {
  command -v blender >/dev/null 2>&1 && return 0
  if as_root; then note "installing Debian's blender package"; apt_install blender; fi
  command -v blender >/dev/null 2>&1
}

ensure_xvfb() {
  command -v xvfb-run >/dev/null 2>&1 && return 0
  if as_root; then note "installing xvfb (virtual display for the UI test)"; apt_install xvfb xauth; fi
  command -v xvfb-run >/dev/null 2>&1
}

# find_python MAJOR.MINOR: an interpreter of that version (PATH, then pyenv's versions)
find_python() {
  local want="$1" p
  for p in "python$want" python3 "$(pyenv root 2>/dev/null)"/versions/"$want"*/bin/"python$want" \
           "$HOME"/.pyenv/versions/"$want"*/bin/"python$want" /usr/local/bin/"python$want"; do
    [ -n "$p" ] || continue
    if command -v "$p" >/dev/null 2>&1 &&
       "$p" -c "import sys; sys.exit(0 if '%d.%d' % sys.version_info[:2] == '$want' else 1)" 2>/dev/null; then
      command -v "$p"; return 0
    fi
  done
  return 1
}

# ensure_venv DIR PYTHON PIP_SPEC: a venv holding bpy (created when missing, then kept)
ensure_venv() {
  local dir="$1" py="$2" spec="$3"
  if [ -x "$dir/bin/python" ] && "$dir/bin/python" -c 'import importlib.util as u, sys; sys.exit(0 if u.find_spec("bpy") else 1)' 2>/dev/null; then
    return 0
  fi
  note "creating $(basename "$dir") with $spec (a 350-400 MB wheel)"
  rm -rf "$dir"
  "$py" -m venv "$dir" && "$dir/bin/pip" install -q --disable-pip-version-check "$spec" </dev/null
}

bpy_version() {
  "$1/bin/python" -c 'import importlib.metadata as m; print(m.version("bpy"))' 2>/dev/null
}

# FLIP_PYTHON311 / FLIP_PYTHON313 pick the interpreters (set to "" to go without one)
PY311="${FLIP_PYTHON311-$(find_python 3.11)}"
PY313="${FLIP_PYTHON313-$(find_python 3.13)}"
# the bpy part of the matrix: label | venv suffix | python | pip spec | test tier
BPY_MATRIX=(
  "4.2 LTS|4.2|$PY311|bpy==4.2.*|core"
  "4.5 LTS|4.5|$PY311|bpy==4.5.*|core"
  "5.0|5.0|$PY311|bpy==5.0.*|core"
  "newest 5.x|latest|$PY313|bpy>=5.1,<6|full"
)
