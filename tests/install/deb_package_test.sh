#!/usr/bin/env bash
# `cpack -G DEB` gives two working Debian packages: teleopbench (the binary, its data and the Python module when it
# is built) and teleopbench-dev (the embeddable libraries). Builds them, checks their control fields and contents,
# installs them, runs the packaged `teleopbench --version` and a short default `teleopbench run` from an empty folder,
# imports the packaged Python module and computes a frame with it, builds and runs the consumer project against the
# packaged development files, and uninstalls them.
#
# Installing: as root with no teleopbench package already on the machine (CI), with dpkg -i, which also proves that
# the declared dependencies are satisfiable, then dpkg -r. Otherwise (not root, or someone's teleopbench package is
# installed, which this test must not replace), the packages are unpacked into a temporary root with dpkg-deb -x and
# run from there.
#
# The packages are made from the Release build; a sanitized build exits 77 (skipped).
#
#   bash tests/install/deb_package_test.sh <build dir> <source dir> <c++ compiler> <version> <sanitized: 0|1> \
#     <python3 | -> <module folder>
# <python3> is the interpreter the Python module was built for, - when it was not built; <module folder> is where it
# is installed, relative to the prefix (TB_PYTHON_INSTALL_DIR).
# shellcheck source-path=SCRIPTDIR source=../support/cli_test_lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_lib.sh" package_deb
build=$1
source=$2
cxx=$3
version=$4
sanitized=$5
python=$6
python_dir=$7

if [[ $sanitized == 1 ]]; then
  echo "package_deb: SKIP: this is a sanitized build; the .deb is made and tested from the Release build (build/)"
  exit 77
fi
command -v dpkg-shlibdeps >/dev/null || fail "dpkg-shlibdeps not found (CPack needs it for Depends: apt-get install dpkg-dev)"

# Whatever happens, packages this test installed are removed again.
installed_by_us=0
# shellcheck disable=SC2016  # expanded when the test exits, not now
on_exit 'if [[ $installed_by_us == 1 ]]; then dpkg -r teleopbench-dev teleopbench >/dev/null 2>&1 || echo "package_deb: dpkg -r failed" >&2; fi'

# 1. Build the packages.
cpack --config "$build/CPackConfig.cmake" -G DEB -B "$work/cpack" >"$work/cpack.log" 2>&1 ||
  fail "cpack -G DEB: $(grep -m3 -i 'error' "$work/cpack.log" || tail -5 "$work/cpack.log")"
runtime_deb=$(find "$work/cpack" -maxdepth 1 -name "teleopbench_${version}_*.deb")
dev_deb=$(find "$work/cpack" -maxdepth 1 -name "teleopbench-dev_${version}_*.deb")
[[ -f $runtime_deb && -f $dev_deb ]] || fail "cpack made: $(ls "$work/cpack")"

# 2. Control fields: names, version, maintainer, and the dependencies that matter (dpkg-shlibdeps' and ours).
field() { dpkg-deb -f "$1" "$2"; }
[[ $(field "$runtime_deb" Package) == teleopbench && $(field "$dev_deb" Package) == teleopbench-dev ]] ||
  fail "package names: $(field "$runtime_deb" Package), $(field "$dev_deb" Package)"
[[ $(field "$runtime_deb" Version) == "$version" ]] || fail "version $(field "$runtime_deb" Version), expected $version"
[[ $(field "$runtime_deb" Maintainer) == *@* ]] || fail "no maintainer address: '$(field "$runtime_deb" Maintainer)'"
runtime_depends=$(field "$runtime_deb" Depends)
for package in libmujoco2.2.2 libyaml-cpp0.7 liburdfdom-model3.0 libavcodec59 libnlopt0 libstdc++6 libosmesa6 gnuplot-nox; do
  [[ ", $runtime_depends," == *", $package"[\ ,]* ]] || fail "teleopbench does not depend on $package: $runtime_depends"
done
# The Python module links no libpython, so these two are declared by hand (cmake/packaging.cmake).
if [[ $python != - ]]; then
  for package in python3 python3-numpy; do
    [[ ", $runtime_depends," == *", $package"[\ ,]* ]] || fail "teleopbench does not depend on $package: $runtime_depends"
  done
fi
dev_depends=$(field "$dev_deb" Depends)
for package in "teleopbench (= $version)" libeigen3-dev liburdfdom-dev libyaml-cpp-dev libmujoco-dev libavcodec-dev; do
  [[ ", $dev_depends," == *", $package,"* ]] || fail "teleopbench-dev does not depend on $package: $dev_depends"
done

# 3. Contents: the binary and data in one package, the embedding files in the other.
dpkg-deb -c "$runtime_deb" | awk '{print $6}' >"$work/runtime.files"
dpkg-deb -c "$dev_deb" | awk '{print $6}' >"$work/dev.files"
for file in ./usr/bin/teleopbench ./usr/share/teleopbench/scenes/so101_follower.xml \
  ./usr/share/teleopbench/scenarios/so101_joint_mirror.yaml; do
  grep -qxF "$file" "$work/runtime.files" || fail "teleopbench does not hold $file"
done
for file in ./usr/include/teleopbench/retarget/graph/graph.h ./usr/lib/cmake/teleopbench/teleopbenchConfig.cmake \
  ./usr/lib/pkgconfig/teleopbench.pc ./usr/lib/libtb_retarget.a; do
  grep -qxF "$file" "$work/dev.files" || fail "teleopbench-dev does not hold $file"
done
if [[ $python != - ]]; then
  grep -qE "^\./usr/$python_dir/teleopbench\.[^/]*\.so$" "$work/runtime.files" ||
    fail "teleopbench does not hold the Python module in /usr/$python_dir: $(grep -m3 python "$work/runtime.files")"
fi
! grep -q '^./usr/include/' "$work/runtime.files" || fail "teleopbench holds headers"
! grep -q '^./usr/bin/' "$work/dev.files" || fail "teleopbench-dev holds executables"

# 4. Install.
root=""
if [[ $(id -u) -eq 0 ]] && command -v flock >/dev/null; then
  # One installing run at a time on this machine (several build trees may run this test).
  exec 9>/tmp/teleopbench-deb-package-test.lock
  flock -w 300 9 || fail "waited 5 min for /tmp/teleopbench-deb-package-test.lock"
  if dpkg-query -W -f='${db:Status-Status}\n' teleopbench teleopbench-dev 2>/dev/null | grep -qx installed; then
    echo "package_deb: a teleopbench package is already installed here; unpacking into a temporary root instead"
    root=$work/root
  fi
else
  echo "package_deb: not root; unpacking into a temporary root instead of dpkg -i"
  root=$work/root
fi
if [[ -z $root ]]; then
  installed_by_us=1
  dpkg -i "$runtime_deb" "$dev_deb" >"$work/install.log" 2>&1 || fail "dpkg -i: $(grep -m5 -iE 'depend|error' "$work/install.log")"
  mode="dpkg -i"
else
  for deb in "$runtime_deb" "$dev_deb"; do dpkg-deb -x "$deb" "$root"; done
  mode="dpkg-deb -x"
fi
bin=$root/usr/bin/teleopbench
share=$root/usr/share/teleopbench

# 5. Run the packaged binary.
[[ $("$bin" --version) == "teleopbench $version" ]] || fail "--version printed '$("$bin" --version)'"
mkdir "$work/empty"
cd "$work/empty"
# The default run (video and plots on): it needs the OSMesa and gnuplot dependencies declared by hand.
env -u TELEOPBENCH_DATA_DIR "$bin" run --duration 0.5 >"$work/run.out" 2>"$work/run.err" ||
  fail "the packaged teleopbench run failed: $(cat "$work/run.err")"
out=teleopbench-out/so101_joint_mirror
for file in report.json video.mp4 plot_joints.png; do
  [[ -s $out/$file ]] || fail "the packaged run wrote no $out/$file"
done
python3 - "$out/report.json" "$share" <<'PY' || fail "the packaged run did not use the packaged data"
import json, os, sys
configuration = json.load(open(sys.argv[1]))["configuration"]
share = os.path.realpath(sys.argv[2])
for key in ("scene", "stream", "pipeline"):
    assert os.path.realpath(configuration[key]).startswith(share), (key, configuration[key], share)
PY

# The packaged Python module: installed under /usr, Debian's python3 finds it with no PYTHONPATH.
python_note=""
if [[ $python != - ]]; then
  site=$root/usr/$python_dir
  python_path=()
  if [[ -n $root ]]; then python_path=(PYTHONPATH="$site"); fi
  env "${python_path[@]}" "$python" "$source/tests/install/python_frame.py" "$site" >"$work/python.out" 2>&1 ||
    fail "the packaged Python module: $(tail -5 "$work/python.out")"
  python_note="; $(cat "$work/python.out")"
fi

# 6. Embed against the packaged development files (under /usr: no CMAKE_PREFIX_PATH at all).
prefix_args=()
if [[ -n $root ]]; then prefix_args=(-DCMAKE_PREFIX_PATH="$root/usr"); fi
cmake -S "$source/tests/install/consumer" -B "$work/consumer" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$cxx" \
  "${prefix_args[@]}" >"$work/configure.log" 2>&1 ||
  fail "configuring the consumer: $(grep -A5 -m1 'Error' "$work/configure.log" || tail -5 "$work/configure.log")"
found=$(sed -n 's/^teleopbench_DIR:PATH=//p' "$work/consumer/CMakeCache.txt")
[[ $(realpath "$found") == $(realpath "$root/usr/lib/cmake/teleopbench") ]] ||
  fail "the consumer found teleopbench in $found, not in the package's $root/usr/lib/cmake/teleopbench"
cmake --build "$work/consumer" --target so101_joint_frame >"$work/build.log" 2>&1 ||
  fail "building the consumer: $(grep -m3 -A3 'error' "$work/build.log")"
"$work/consumer/so101_joint_frame" >"$work/frame.out" 2>&1 || fail "so101_joint_frame: $(cat "$work/frame.out")"

# 7. Uninstall.
if [[ $installed_by_us == 1 ]]; then
  dpkg -r teleopbench-dev teleopbench >"$work/remove.log" 2>&1 || fail "dpkg -r: $(cat "$work/remove.log")"
  installed_by_us=0
  [[ ! -e /usr/bin/teleopbench && ! -e /usr/lib/cmake/teleopbench ]] || fail "dpkg -r left files behind"
fi

echo "package_deb: OK ($mode; $(basename "$runtime_deb") $(du -k "$runtime_deb" | cut -f1) KiB, $(basename "$dev_deb") $(du -k "$dev_deb" | cut -f1) KiB$python_note)"
