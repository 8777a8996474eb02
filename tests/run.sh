#!/usr/bin/env bash
# Every test, the Blender comparisons and the glTF-Validator included.
# Installs what it needs on a fresh machine (cached outside the clone):
# a virtual environment with bpy 4.5 LTS, and Khronos' gltf-validator.
set -euo pipefail
cd "$(dirname "$0")/.."
source tests/tools/env.sh
# Tests that need bpy or node fail instead of skipping when this is set.
export EDGEFLUX_REQUIRE_EXTERNAL=1
echo "== cargo test (bpy: $EDGEFLUX_BPY_PYTHON)"
cargo test --all-targets
echo "== cargo test --doc"
cargo test --doc
