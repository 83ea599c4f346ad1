#!/usr/bin/env bash
# CI's check of the cohort workflow (workflows/Snakefile): the Slurm profile's dry run, then the
# workflow itself with -j 2 on three small generated phantoms (no figures, no tuning,
# global-force only) and one case meant to fail (a seed in the air). The three must finish, the
# failure must be in the cohort table, and the run's exit status must say so. Needs
# build/bin/medspring and Debian's snakemake; takes about half a minute. Prints the table.
set -euo pipefail
cd "$(dirname "$0")/.."
medspring="$PWD/build/bin/medspring"
[ -x "$medspring" ] || { echo "workflow_check: build $medspring first" >&2; exit 1; }
work=$(mktemp -d "${TMPDIR:-/tmp}/medspring-workflow.XXXXXX")
trap 'rm -rf "$work"' EXIT

# Three small phantoms: the kidney at 2.5 and 3 mm (another noise seed), the heart at 3 mm.
"$medspring" -q phantom --voxel-mm 2.5 --out "$work/kidney_a" >/dev/null
"$medspring" -q phantom --voxel-mm 3 --seed 2 --out "$work/kidney_b" >/dev/null
"$medspring" -q phantom --organ heart --voxel-mm 3 --out "$work/heart" >/dev/null
seed() { python3 -c "import json,sys; print(','.join(map(str, json.load(open(sys.argv[1]))[sys.argv[2]])))" "$1/phantom.json" "$2"; }
{
  echo "case,image,seed_ras,label_map,label,mask,reference"
  echo "kidney_a,$work/kidney_a/ct.nii.gz,\"$(seed "$work/kidney_a" seed_ras_mm)\",,,,$work/kidney_a/mask.nii.gz"
  echo "kidney_b,,,$work/kidney_b/mask.nii.gz,1,,$work/kidney_b/mask.nii.gz"
  echo "heart,,,,,$work/heart/mask.nii.gz,"
  echo "in_air,$work/kidney_a/ct.nii.gz,\"$(seed "$work/kidney_a" air_ras_mm)\",,,,"
} >"$work/cases.csv"

config=(cases="$work/cases.csv" out="$work/cohort" medspring="$medspring"
        pipeline_args="--no-figures --no-tune --scenarios global-force --frame-every -1")

# The cluster profile: every case would be one batch job.
snakemake --snakefile workflows/Snakefile --directory "$work" --profile workflows/profiles/slurm \
  -n --quiet --config "${config[@]}" >"$work/dry-run.txt" 2>&1 ||
  { cat "$work/dry-run.txt" >&2; echo "workflow_check: the Slurm profile's dry run failed" >&2; exit 1; }
grep -q "case" "$work/dry-run.txt" ||
  { cat "$work/dry-run.txt" >&2; echo "workflow_check: the dry run plans no case jobs" >&2; exit 1; }

# The run: it must fail, for the one case meant to.
set +e
snakemake --snakefile workflows/Snakefile --directory "$work" -j 2 --config "${config[@]}" \
  >"$work/run.txt" 2>&1
status=$?
set -e
fail() { cat "$work/run.txt" >&2; echo "workflow_check: $1" >&2; exit 1; }
[ "$status" -ne 0 ] || fail "the run exited 0 although case in_air failed"
table="$work/cohort/cohort.csv"
[ -f "$table" ] || fail "no cohort table"
python3 - "$table" <<'PY' || fail "the cohort table is not as expected"
import csv, sys
rows = {r["case"]: r for r in csv.DictReader(open(sys.argv[1]))}
assert set(rows) == {"kidney_a", "kidney_b", "heart", "in_air"}, rows.keys()
for case in ("kidney_a", "kidney_b", "heart"):
    r = rows[case]
    assert r["status"] == "ok", r
    assert int(r["atoms"]) == 24 and float(r["volume_ml"]) > 0, r
    assert float(r["global_force_volume_ratio"]) > 0.9 and float(r["steps_per_second"]) > 0, r
for case in ("kidney_a", "kidney_b"):
    assert float(rows[case]["dice"]) > 0.9, rows[case]
assert rows["in_air"]["status"] == "failed" and "air" in rows["in_air"]["error"], rows["in_air"]
PY
grep -q "case in_air failed" "$work/run.txt" || fail "the run does not name the failed case"
for case in kidney_a kidney_b heart in_air; do
  [ -s "$work/cohort/cases/$case/log.txt" ] || fail "no log for case $case"
done
cat "$work/cohort/cohort.md"
echo "workflow_check: ok (3 cases finished, in_air failed and is reported; exit status $status)"
