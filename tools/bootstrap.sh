#!/usr/bin/env bash
# One-command set-up for a fresh Debian 12 machine: installs the Debian packages that are
# missing, configures and builds mfrt in Release with Ninja, then either renders the
# default scene (`render`) or runs the whole test suite (`test`).
#   tools/bootstrap.sh render   # build the mfrt executable only + render scenes/default.json
#   tools/bootstrap.sh test     # build everything + ctest + install check (tools/check-install.sh)
# Environment: BUILD_DIR (default: build), JOBS (default: nproc).
set -euo pipefail

mode=${1:-render}
case "$mode" in render|test|build) ;; *) echo "usage: $0 render|test|build" >&2; exit 2 ;; esac

root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$root/build}
jobs=${JOBS:-$(nproc)}

packages=(
  cmake ninja-build g++ ccache pkg-config
  libembree-dev libopenvdb-dev libboost-iostreams-dev libtbb-dev
  libopenimageio-dev openimageio-tools libopencv-core-dev python3-imath
  libglm-dev libhwy-dev nlohmann-json3-dev libcli11-dev libassimp-dev libnifti2-dev libnanovdb-dev
  openmpi-bin libopenmpi-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  pybind11-dev python3-dev python3-numpy python3-pytest python3-openimageio
  python3-matplotlib python3-venv python3-openvdb
  zlib1g-dev  # mfrt convert: .mgz, NRRD gzip, MetaImage and VTI zlib data
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "== installing missing Debian packages: ${missing[*]}"
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

echo "== configuring ($build)"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
# `render` builds what the image needs (the mfrt executable and the libraries under it), not
# the tests, benchmarks or the Python module; `test` and `build` then build the rest in the
# same build dir, reusing every object already compiled.
if [ "$mode" = render ]; then
  echo "== building the mfrt executable with $jobs jobs"
  cmake --build "$build" -j "$jobs" --target mfrt
else
  echo "== building everything with $jobs jobs"
  cmake --build "$build" -j "$jobs"
fi

# The scenes write to out/ (their output.path): made in every mode, so that the README's
# renders work after `test` alone too.
mkdir -p "$root/out"
case "$mode" in
  render)
    "$build/tools/mfrt" render "$root/scenes/default.json" -o "$root/out/default.png"
    echo "== the image is at $root/out/default.png"
    ;;
  test)
    ctest --test-dir "$build" -j "$jobs" --output-on-failure
    # The installed package, proven by a consumer project built against it (reuses $build).
    BUILD_DIR="$build" JOBS="$jobs" "$root/tools/check-install.sh"
    # The Python package: `pip install .` into a fresh venv (scikit-build-core, numpy and
    # pytest from PyPI; build-pip/ beside $build, so ccache serves build/'s objects), then the
    # Python tests against the installed module, run from outside the tree.
    venv=$(mktemp -d "${TMPDIR:-/tmp}/mfrt-venv.XXXXXX")
    /usr/bin/python3 -m venv "$venv"
    echo "== pip install . into $venv"
    start=$(date +%s)
    "$venv/bin/pip" install -q "$root"
    echo "== pip install . took $(( $(date +%s) - start )) s"
    "$venv/bin/pip" install -q pytest
    (cd / && "$venv/bin/python" -c 'import mfrt, sys; assert mfrt.__file__.startswith(sys.prefix), mfrt.__file__' &&
      MFRT_SOURCE_DIR="$root" MFRT_BINARY="$build/tools/mfrt" \
      "$venv/bin/python" -m pytest -q -p no:cacheprovider "$root/tests/python")
    rm -rf "$venv"
    ;;
esac
