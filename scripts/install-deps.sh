#!/usr/bin/env bash
# Installs every Debian 12 package medspring needs to build, test and run. Run as root.
# Idempotent: when everything is already installed it returns at once without touching apt.
set -euo pipefail

PACKAGES=(
  # toolchain
  cmake g++ make ninja-build ccache pkg-config
  # libraries
  libinsighttoolkit5-dev libeigen3-dev libcli11-dev nlohmann-json3-dev libspdlog-dev libfmt-dev zlib1g-dev libpng-dev
  # plots: PLplot and its cairo driver (memcairo draws into memory; DejaVu for its text)
  libplplot-dev plplot-driver-cairo fonts-dejavu-core
  libmetis-dev libnanoflann-dev libbullet-dev libbullet-extras-dev
  # the finite-element reference: CHOLMOD's supernodal Cholesky on OpenBLAS (its dense kernels
  # run 5-10x faster than the reference BLAS's), and TetGen's mesher (run as a program, not linked)
  libsuitesparse-dev libopenblas0-pthread tetgen
  # offscreen rendering: EGL and OpenGL from Mesa (llvmpipe when there is no GPU)
  libegl-dev libgl-dev libopengl-dev libegl-mesa0 libgl1-mesa-dri
  # the viewer, and a virtual display to test it on
  libglfw3-dev libimgui-dev xvfb xauth
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # format and lint checks
  clang-format-14 clang-tidy-14
  # the Python module and its tests and example; the C# program over the C API
  pybind11-dev python3-pybind11 python3-dev python3-numpy python3-pytest python3-matplotlib mono-mcs mono-runtime
  # fuzzing the file readers (scripts/fuzz.sh): clang, its libFuzzer and sanitizer runtimes, and
  # its OpenMP (the scenario reader links the solvers)
  clang-14 libclang-rt-14-dev libomp-14-dev
  # many cases at once: the cohort workflow (workflows/Snakefile, Snakemake 7)
  snakemake
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: missing packages: ${missing[*]}" >&2
  echo "install-deps: run as root (sudo bash scripts/install-deps.sh)" >&2
  exit 1
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
