#!/usr/bin/env bash
# Installs everything, builds, and runs the whole test suite: the quick tier first, then the
# slow tier (the real CT in ../shared/data, long runs).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
cd build
ctest -L quick --output-on-failure -j"$(nproc)"
ctest -L slow --output-on-failure -j"$(nproc)"
