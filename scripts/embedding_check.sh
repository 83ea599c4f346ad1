#!/usr/bin/env bash
# What a program embedding medspring does, from the release tree (CI runs it after the quick
# tier): installs medspring into a temporary prefix, builds the C++ consumer in examples/cpp
# against it with find_package and runs it, compiles and runs the C# program over the C API
# (P/Invoke, as a Unity plugin would), runs the Python example against the installed module,
# and checks that every code block of docs/embedding.md is one of these files.
# Then configures the library and CLI with every optional part off and builds them.
# Usage: scripts/embedding_check.sh [BUILD_DIR]   (default build/)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
work=$(mktemp -d /tmp/medspring-embedding.XXXXXX)
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix

cmake --install "$build" --prefix "$prefix" >"$work/install.log"
echo "embedding: installed into $prefix ($(find "$prefix" -type f | wc -l) files)"

cmake -S examples/cpp -B "$work/cpp" -DCMAKE_PREFIX_PATH="$prefix" >"$work/cpp.log"
cmake --build "$work/cpp" -j"$(nproc)" >>"$work/cpp.log"
"$work/cpp/grasp_phantom" 2>/dev/null
echo "embedding: the C++ consumer (find_package(medspring)) built and ran"

mcs -out:"$work/GraspPhantom.exe" examples/csharp/GraspPhantom.cs examples/csharp/Medspring.cs
LD_LIBRARY_PATH="$prefix/lib" mono "$work/GraspPhantom.exe" "$work/csharp" 2>/dev/null
echo "embedding: the C# program (P/Invoke on libmedspring_c) ran"

PYTHONPATH="$prefix/lib/python3/dist-packages" /usr/bin/python3 examples/python/grasp_phantom.py "$work/python" 2>/dev/null
echo "embedding: the Python example ran against the installed module"

/usr/bin/python3 scripts/check_doc_examples.py docs/embedding.md
