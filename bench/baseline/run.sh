#!/usr/bin/env bash
# The speed and accuracy figures every later change is set against: `medspring bench` at every size on one
# and two threads with its Bullet peer, the roofline, and the tuned left kidney's hybrid and
# surface-only models at the presets' tolerance. Writes bench/baseline/*.json and
# bench/baseline/machine.txt (the machine, the date, the commit). Needs build/bin/medspring and
# the kidney's models (MODELS, default: what `scripts/results.py --only pipeline` leaves).
# Run it on a quiet machine: about ten minutes.
set -euo pipefail
cd "$(dirname "$0")/../.."
cli=build/bin/medspring
models=${MODELS:-/tmp/medspring-results/kl}
out=bench/baseline
for f in "$models/hybrid.json" "$models/surface_only.json"; do
  [ -f "$f" ] || { echo "baseline: $f is missing (run scripts/results.py --only pipeline)" >&2; exit 1; }
done
{
  echo "date: $(date -u +%Y-%m-%dT%H:%MZ)"
  echo "commit: $(git rev-parse --short HEAD)"
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores"
  echo "memory: $(awk '/MemTotal/ {printf "%.0f GiB", $2 / 2^20}' /proc/meminfo)"
  echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
} >"$out/machine.txt"
$cli -q bench --sizes 642,2562,10242,40962 --threads 1,2 --seconds 1 --json >"$out/icospheres.json"
$cli -q bench --roofline --sizes 642,2562,10242,40962 --seconds 1 --json >"$out/roofline.json"
$cli -q bench --models "$models/hybrid.json,$models/surface_only.json" --engines projective,chebyshev \
  --threads 1 --seconds 2 --tolerance 5e-6 --json >"$out/kidney.json"
# The fast solver's distance to the converged answer after 100 steps (text: the bench prints it
# below its table), at the sizes it is computed for and on the kidney at the presets' tolerance.
$cli -q bench --sizes 642,2562,10242 --engines chebyshev --threads 1 --seconds 0.2 | grep ' vs ' \
  >"$out/accuracy.txt"
$cli -q bench --models "$models/hybrid.json,$models/surface_only.json" --engines chebyshev --threads 1 \
  --seconds 0.2 --tolerance 5e-6 | grep ' vs ' >>"$out/accuracy.txt"
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)" >>"$out/machine.txt"
cat "$out/machine.txt"
