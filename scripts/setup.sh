#!/usr/bin/env bash
# Installs every Debian package that roctomap's build, tests and benchmarks need.
# Idempotent: packages already present are left as they are. Runs apt-get as
# root (through sudo when started as another user).
set -euo pipefail

PACKAGES=(
  # build
  build-essential cmake git pkg-config
  # numeric core
  libeigen3-dev libomp-dev libopenblas-dev
  # mapping
  libpcl-dev liboctomap-dev
  # weights, maps, caches
  libhdf5-dev
  # command line, configuration, logging
  libcli11-dev libyaml-cpp-dev nlohmann-json3-dev libspdlog-dev libfmt-dev
  # images (maps, curves): cairo draws and writes the PNGs; its toy text API
  # finds fonts through fontconfig, so a font is installed explicitly
  libcairo2-dev fonts-dejavu-core
  # ROS 1 bags (roctomap import bag): rosbag and the message types it reads,
  # tf2 for lookups; rosbag's headers also need Debian's (ROS 2) pluginlib and
  # its utility headers (src/data/rosbag/CMakeLists.txt)
  librosbag-dev libsensor-msgs-dev libnav-msgs-dev libtf2-msgs-dev libgeometry-msgs-dev libtf2-dev
  pluginlib-dev librcpputils-dev libament-index-cpp-dev
  # tests
  googletest libgtest-dev libgmock-dev
  # fuzzing (libFuzzer) and ThreadSanitizer with OpenMP (Archer)
  clang libclang-rt-14-dev libomp-14-dev lld
  # the 3D map page's browser test (tests/browser) and benchmark (bench/view_page.py):
  # headless Chromium with software WebGL (SwiftShader); fonts for its text
  chromium fonts-dejavu-core
  # the Python module (pybind11, for /usr/bin/python3), its tests and its example's plots
  pybind11-dev python3-pybind11 python3-dev python3-pytest python3-matplotlib
  # reference implementation and benchmarks
  python3 python3-numpy python3-torch python3-h5py
  libopenblas0-openmp libjemalloc2
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=()
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then
    SUDO=(sudo)
  else
    echo "setup: missing packages: ${missing[*]}; run this script as root" >&2
    exit 1
  fi
fi

echo "setup: installing ${missing[*]}"
"${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq
"${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "setup: done"
