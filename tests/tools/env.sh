# Sourced by tests/run.sh and the benchmarks: makes sure the external tools
# the tests need are installed, in a cache outside the clone, and exports
# where they are. Safe to source repeatedly: it only installs what is missing.
#   EDGEFLUX_CACHE        cache root (default: ~/.cache/edgeflux)
#   EDGEFLUX_BPY_PYTHON   a Python with bpy, numpy, OpenEXR, trimesh
#   EDGEFLUX_NODE_MODULES node_modules holding gltf-validator
set -euo pipefail
_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
EDGEFLUX_CACHE="${EDGEFLUX_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/edgeflux}"
mkdir -p "$EDGEFLUX_CACHE"
_req="$_root/plugins/blender/requirements.txt"
_hash="$(sha256sum "$_req" | cut -c1-12)"
_venv="$EDGEFLUX_CACHE/venv-$_hash"
if ! "$_venv/bin/python" -c "import bpy, numpy, OpenEXR, trimesh, jsonschema" >/dev/null 2>&1; then
  _py=""
  for c in python3.11 python3; do
    if command -v "$c" >/dev/null 2>&1 && "$c" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
      _py="$c"; break
    fi
  done
  if [ -z "$_py" ]; then
    echo "tests/run.sh: bpy 4.5 needs Python 3.11, and none was found (install python3.11)" >&2
    exit 2
  fi
  echo "== installing bpy and friends into $_venv (once; about 1 GB)" >&2
  rm -rf "$EDGEFLUX_CACHE"/venv-*  # older requirement sets
  "$_py" -m venv "$_venv"
  "$_venv/bin/python" -m pip install --quiet --upgrade pip >&2
  "$_venv/bin/python" -m pip install --quiet -r "$_req" >&2
fi
_validator_version="2.0.0-dev.3.10"
_npm="$EDGEFLUX_CACHE/npm-gltf-validator-$_validator_version"
if [ ! -f "$_npm/node_modules/gltf-validator/package.json" ]; then
  if ! command -v npm >/dev/null 2>&1; then
    echo "tests/run.sh: npm is needed for Khronos' glTF-Validator (install nodejs and npm)" >&2
    exit 2
  fi
  echo "== installing gltf-validator $_validator_version into $_npm" >&2
  mkdir -p "$_npm"
  npm install --silent --no-audit --no-fund --prefix "$_npm" "gltf-validator@$_validator_version" >&2
fi
export EDGEFLUX_CACHE
export EDGEFLUX_BPY_PYTHON="$_venv/bin/python"
export EDGEFLUX_NODE_MODULES="$_npm/node_modules"
# Headless Chromium for the report screenshot test (Debian's package).
if ! command -v chromium >/dev/null 2>&1; then
  if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    echo "== installing chromium (Debian package) for the report test" >&2
    apt-get update -qq >&2 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >&2
  else
    echo "tests/run.sh: chromium is needed for the report test (apt-get install chromium)" >&2
    exit 2
  fi
fi
export EDGEFLUX_CHROMIUM="$(command -v chromium)"
