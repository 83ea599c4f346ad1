#!/usr/bin/env bash
# Installs everything, builds, and runs the whole test suite: the quick tier first, then the
# slow tier (the real CT in ../shared/data, long runs), then each file reader's fuzz target briefly.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
cd build
ctest -L quick --output-on-failure -j"$(nproc)"
ctest -L slow --output-on-failure -j"$(nproc)"
cd ..
# The file readers under libFuzzer, briefly (a clang build of just their libraries, in build-fuzz/).
bash scripts/fuzz.sh --ci
