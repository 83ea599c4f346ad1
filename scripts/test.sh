#!/usr/bin/env bash
# Installs everything, builds, and runs the whole test suite: the quick tier first, then the
# slow tier (the real CT in ../shared/data, long runs), then the quick tier under ASan + UBSan,
# then each file reader's fuzz target briefly. The last two share one clang tree, build-asan/
# (the sanitize preset): its libraries are compiled once, with the sanitizers and libFuzzer's
# coverage, for the tests and the fuzz targets alike.
set -euo pipefail
cd "$(dirname "$0")/.."
t0=$(date +%s)
stage() { echo "test.sh: $1 done at $(($(date +%s) - t0))s"; }
bash scripts/install-deps.sh
stage deps
bash scripts/build.sh
stage "release build"
(cd build && ctest -L quick --output-on-failure -j"$(nproc)")
stage "quick tier"
(cd build && ctest -L slow --output-on-failure -j"$(nproc)")
stage "slow tier"

# The quick tier under ASan + UBSan (any report, a leak included, fails its test), less what the
# sanitize-ci test preset leaves out to keep CI short: the CLI tests (they need the whole tool
# built a second time) and the longest simulations (10-40 times slower than in release).
# `ctest --preset sanitize` in build-asan/ runs them all.
cmake --preset sanitize >/dev/null
mapfile -t targets < <(cmake --build build-asan --target help | sed -n 's/^\.\.\. \(\(test\|fuzz\)_[a-z_]*\).*/\1/p' |
                       grep -v -E '^test_cli|^fuzz_make_seeds$')
cmake --build build-asan -j"$(nproc)" --target "${targets[@]}"
stage "sanitizer build"
ctest --preset sanitize-ci -j"$(nproc)"
stage "sanitizer quick tier"
# The file readers under libFuzzer, briefly, in the same tree.
bash scripts/fuzz.sh --ci
stage fuzzing
