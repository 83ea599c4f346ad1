#!/usr/bin/env bash
# Builds the libFuzzer targets of the file readers with clang in build-asan/ (the sanitize
# preset's tree: the libraries with ASan, UBSan and coverage; the tests run there too) and runs
# each in turn, failing if any finds a crash, a sanitizer report, an uncaught exception, a hang
# (-timeout) or an allocation past -rss_limit_mb.
#
#   bash scripts/fuzz.sh [SECONDS] [TARGET...]   each target for SECONDS (default 60)
#   bash scripts/fuzz.sh --ci                    each target briefly, for CI (scripts/test.sh): a fixed
#                                                seed and run count, so CI's result does not hang on
#                                                the machine's speed or on luck
# MEDSPRING_FUZZ_JOBS sets the build's parallel jobs (default: all cores).
#
# Inputs that find something land in build-asan/artifacts/ (replay one: build-asan/bin/<target>
# <file>). New inputs worth keeping grow build-asan/corpus/<target>; the seeds in fuzz/corpus/
# are read, never written (regenerate them with build-asan/bin/fuzz_make_seeds fuzz/corpus).
# MEDSPRING_FUZZ_BUILD names another folder for the tree (a clean build).
set -euo pipefail
cd "$(dirname "$0")/.."

ALL=(fuzz_volume fuzz_mesh_obj fuzz_mesh_ply fuzz_mesh_stl fuzz_mesh_vtp fuzz_model fuzz_scenario fuzz_medial)
seconds=60
ci=0
if [ "${1:-}" = "--ci" ]; then
  seconds=120  # only a bound: the run count ends each target first
  ci=1
  shift
elif [[ "${1:-}" =~ ^[0-9]+$ ]]; then
  seconds=$1
  shift
fi
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=("${ALL[@]}")

start=$(date +%s)
build=${MEDSPRING_FUZZ_BUILD:-build-asan}
if [ ! -f "$build/CMakeCache.txt" ]; then
  # clang, -O1 with line tables: fast to build, and sanitizer reports still name file and line.
  cmake --preset sanitize -B "$build" >/dev/null
fi
cmake --build "$build" -j"${MEDSPRING_FUZZ_JOBS:-$(nproc)}" --target "${targets[@]}"
built=$(date +%s)

mkdir -p "$build/artifacts"
failed=()
for t in "${targets[@]}"; do
  mkdir -p "$build/corpus/$t"
  log="$build/$t.log"
  limits=(-max_total_time="$seconds")
  if [ "$ci" = 1 ]; then
    runs=100000
    [ "$t" = fuzz_volume ] && runs=3000  # ITK's readers run ~100 inputs/s under the sanitizers
    limits+=(-seed=1 -runs="$runs")
  fi
  echo "fuzz: $t (${limits[*]})"
  # The first corpus folder is the one libFuzzer writes to: the build tree's, never the seeds.
  if ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1}" LSAN_OPTIONS="suppressions=fuzz/lsan.supp" "$build/bin/$t" "${limits[@]}" -timeout=10 \
      -rss_limit_mb=2048 -print_final_stats=1 -close_fd_mask=1 -artifact_prefix="$build/artifacts/$t-" \
      "$build/corpus/$t" "fuzz/corpus/$t" >"$log" 2>&1; then
    echo "fuzz: $t ok: $(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}') runs," \
         "corpus $(ls "$build/corpus/$t" | wc -l) + $(ls "fuzz/corpus/$t" | wc -l) seeds"
  else
    failed+=("$t")
    echo "fuzz: $t FAILED; the end of $log:" >&2
    tail -n 40 "$log" >&2
  fi
done
echo "fuzz: build $((built - start))s, fuzzing $(($(date +%s) - built))s"
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: failures in ${failed[*]} (inputs in $build/artifacts/)" >&2
  exit 1
fi
