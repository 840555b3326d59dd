#!/usr/bin/env bash
# Installs every Debian package teleopbench needs to build, test and benchmark.
# Idempotent: packages already present are skipped, and `apt-get update` runs at most once per call.
set -euo pipefail

packages=(
  # build tools
  cmake ninja-build g++ clang pkg-config git
  # packaging: cpack -G DEB runs dpkg-shlibdeps (tests/install/deb_package_test.sh)
  dpkg-dev
  # core libraries
  libeigen3-dev libcli11-dev nlohmann-json3-dev libyaml-cpp-dev liburdfdom-dev
  # teleopbench tune: NLopt's optimisers (BOBYQA, Nelder-Mead, CRS2, MLSL)
  libnlopt-cxx-dev
  # MuJoCo follower (libqhull-dev is needed for Debian's mujoco CMake target to generate)
  libmujoco-dev libqhull-dev
  # offscreen rendering: OSMesa (the default), EGL surfaceless (needs Mesa's DRI drivers), PNG through stb
  libosmesa6-dev libegl-dev libegl-mesa0 libgl1-mesa-dri libstb-dev
  # video: H.264 (libx264 inside Debian's libavcodec) in MP4, encoded in-process
  libavcodec-dev libavformat-dev libavutil-dev libswscale-dev
  # run plots: gnuplot without X (its pngcairo terminal); report.html is tested in a headless chromium
  gnuplot-nox chromium
  # mujoco-testspeed, the outside reference for the closed-loop benchmark
  libmujoco-samples
  # recording and replay: MCAP chunk compression and the FlatBuffers joint-state schema
  libzstd-dev liblz4-dev flatbuffers-compiler flatbuffers-compiler-dev libflatbuffers-dev
  # the teleopbench Python module (python/, built when these are found) and its tests, for Debian's /usr/bin/python3
  pybind11-dev python3-dev python3-numpy
  # tests and benchmarks; libclang-rt-14-dev gives clang's sanitizer and fuzzer runtimes
  libgtest-dev libgmock-dev libbenchmark-dev libclang-rt-14-dev
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup.sh: all ${#packages[@]} packages already installed"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
echo "setup.sh: installing ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
