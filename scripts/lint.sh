#!/usr/bin/env bash
# The checks CI runs first, so they fail fast: clang-format over the C++ sources (the tree's
# .clang-format), then clang-tidy (.clang-tidy: names, function size) on src/ and apps/ from
# the release tree's compile commands. Needs only a configured tree, not a build.
# Usage: scripts/lint.sh [--format-only]
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t sources < <(git ls-files 'src/*.cpp' 'src/*.hpp' 'src/*.h' 'apps/*.cpp' 'apps/*.hpp' 'tests/*.cpp' 'tests/*.hpp' \
                                     'bench/*.cpp' 'bench/*.hpp' 'fuzz/*.cpp' 'fuzz/*.hpp' 'examples/*.cpp' 'examples/*.c' \
                                     'examples/*.h' 'python/*.cpp')
clang-format-14 --dry-run -Werror "${sources[@]}"
echo "lint: clang-format clean (${#sources[@]} files)"
[ "${1:-}" = "--format-only" ] && exit 0

cmake --preset release >/dev/null
# Debian's ITK 5.2 headers refuse clang ("Unsupported compiler"); the one file that includes
# them gets the same shim as the fuzz tree: ITK's detection header, taking clang for GCC 12.
shim=build/lint-itk-shim
detection=$(find /usr/include -name itk_compiler_detection.h | head -1)
mkdir -p "$shim/compilers"
sed 's/#  if ITK_COMPILER_IS_GNU$/#  if ITK_COMPILER_IS_GNU || ITK_COMPILER_IS_Clang/' "$detection" >"$shim/itk_compiler_detection.h"
sed 's/(__GNUC__ \* 100 + __GNUC_MINOR__)/(1200)/' "$(dirname "$detection")/compilers/ITK_COMPILER_INFO_GNU_CXX.h" \
  >"$shim/compilers/ITK_COMPILER_INFO_GNU_CXX.h"

mapfile -t units < <(git ls-files 'src/*.cpp' 'apps/*.cpp' | grep -v 'itk_bridge.cpp')
status=0
run-clang-tidy-14 -quiet -p build -j "$(nproc)" "${units[@]}" >build/lint-tidy.log 2>&1 || status=1
clang-tidy-14 --quiet -p build --extra-arg=-include --extra-arg="$PWD/$shim/itk_compiler_detection.h" \
  src/medspring/image/itk_bridge.cpp >>build/lint-tidy.log 2>&1 || status=1
if [ $status -ne 0 ]; then
  grep -E '(warning|error): ' build/lint-tidy.log | sort -u >&2
  echo "lint: clang-tidy found the problems above (build/lint-tidy.log)" >&2
  exit 1
fi
echo "lint: clang-tidy clean (${#units[@]} + 1 translation units)"
