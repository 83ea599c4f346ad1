#!/usr/bin/env bash
# Installs everything, builds, and runs the whole test suite, cheapest checks first so a
# mistake fails fast:
#   1. format and lint (clang-format, clang-tidy: scripts/lint.sh);
#   2. the release tree (position-independent: the CLI, libmedspring, libmedspring_c and the
#      Python module come from it) and its quick tier (C++, C and pytest tests);
#   3. embedding: the install, the C++ consumer, the C# program and the Python example against
#      the installed prefix (scripts/embedding_check.sh), then the library and CLI with every
#      optional part off (the minimal preset), then the cohort workflow on three small phantoms
#      (scripts/workflow_check.sh);
#   4. the slow tier (the real CT in ../shared/data, long runs);
#   5. the real-time loop under ThreadSanitizer (the tsan preset: its libraries only);
#   6. the quick tier under ASan + UBSan, and each file reader's fuzz target briefly (one clang
#      tree, build-asan/, the sanitize preset).
set -euo pipefail
cd "$(dirname "$0")/.."
t0=$(date +%s)
stage() { echo "test.sh: $1 done at $(($(date +%s) - t0))s"; }
bash scripts/install-deps.sh
stage deps
# Trees of the same sources share ccache's objects (paths relative to the project).
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1
bash scripts/lint.sh
stage "format and lint"
bash scripts/build.sh
stage "release build"
(cd build && ctest -L quick --output-on-failure -j"$(nproc)")
stage "quick tier"
bash scripts/embedding_check.sh build
cmake --preset minimal >/dev/null
cmake --build build-minimal -j"$(nproc)" >/dev/null
bash scripts/workflow_check.sh >/dev/null
stage "embedding, the minimal build and the cohort workflow"
(cd build && ctest -L slow --output-on-failure -j"$(nproc)")
stage "slow tier"

# The loop, a render thread and a commanding thread together under ThreadSanitizer; the
# solver's OpenMP regions stay serial there (one thread enters no parallel region).
cmake --preset tsan >/dev/null
cmake --build --preset tsan -j"$(nproc)" >/dev/null
ctest --preset tsan -j"$(nproc)"
stage "ThreadSanitizer"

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
