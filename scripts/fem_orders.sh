#!/usr/bin/env bash
# Linear (P1) against quadratic (P2) tets, and the compressible against the isochoric
# neo-Hookean, on the left kidney of the shared CT under validate's global-force problem
# (bench/fem_orders.cpp says what it solves). Not run by CI: the P2 solves take minutes.
# Usage: scripts/fem_orders.sh [BUILD_DIR] [REFINE] [PUSH]   (defaults: build/, 1, 0.25)
#   REFINE: subdivisions of the 458-vertex surface before TetGen (1: validate's default)
#   PUSH: the full load's linear push, as a share of the kidney's height
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
refine=${2:-1}
push=${3:-0.25}
mask=../shared/data/abdomen_ct_3mm/kidney_left_mask.nii.gz
[ -f "$mask" ] || { echo "fem_orders: $mask is missing (the shared data)" >&2; exit 1; }
for tool in medspring fem_orders; do
  [ -x "$build/bin/$tool" ] || {
    echo "fem_orders: $build/bin/$tool is not built (cmake --build $build --target ${tool/medspring/medspring_cli})" >&2
    exit 1
  }
done
work=$(mktemp -d /tmp/medspring-fem-orders.XXXXXX)
trap 'rm -rf "$work"' EXIT
"$build/bin/medspring" --quiet segment --mask "$mask" --vertices 458 --out "$work/kidney"
"$build/bin/fem_orders" "$work/kidney/surface.ply" "$refine" "$push"
