#!/usr/bin/env bash
# Configures and builds the release tree in build/ (the tool lands in build/bin/medspring).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --preset release >/dev/null
cmake --build build -j"$(nproc)"
