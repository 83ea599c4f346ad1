#!/usr/bin/env bash
# Installs everything, builds, and runs `medspring demo` on the project's own kidney phantom.
# Output: out/demo/ (report.md, the phantom, the segmentation).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
rm -rf out/demo
build/bin/medspring demo --out out/demo
echo "demo: see out/demo/report.md"
