#!/usr/bin/env bash
# `cmake --install` gives an embeddable engine: installs the build into a temporary prefix, then, against that tree
# only,
#   1. compiles every installed retarget/ and devices/ header in one translation unit, with the include flags their
#      .pc files give, and fails if the compiler read any MuJoCo or GL header (MuJoCo and GL stay behind sim/);
#   2. configures, builds and runs tests/install/consumer with find_package(teleopbench) (CMAKE_PREFIX_PATH), and
#      checks that the retarget-only program does not link MuJoCo;
#   3. builds the same program with one c++ line through `pkg-config --cflags --libs teleopbench-retarget`, and the
#      follower program through `pkg-config ... teleopbench`, and runs both;
#   4. when the Python module was built: imports it from the prefix's site-packages (and nowhere else) and computes
#      one pipeline frame (tests/install/python_frame.py).
#
#   bash tests/install/embed_test.sh <build dir> <source dir> <c++ compiler> <python3 | -> <module folder> [NAME=VALUE...]
# <python3> is the interpreter the module was built for, - when it was not built; <module folder> is where it is
# installed, relative to the prefix (TB_PYTHON_INSTALL_DIR); NAME=VALUE... is the environment python3 needs for it
# (a sanitized build's preloaded runtimes).
# shellcheck source-path=SCRIPTDIR source=../support/cli_test_lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_lib.sh" install_embed
build=$1
source=$2
cxx=$3
python=$4
python_dir=$5
python_env=("${@:6}")

prefix=$work/prefix
cmake --install "$build" --prefix "$prefix" >"$work/install.log" || fail "cmake --install: $(tail -3 "$work/install.log")"

config=$(find "$prefix" -name teleopbenchConfig.cmake -print -quit)
[[ -n $config ]] || fail "no teleopbenchConfig.cmake under the prefix"
[[ -f $(dirname "$config")/teleopbenchConfigVersion.cmake ]] || fail "no teleopbenchConfigVersion.cmake beside $config"
pcdir=$(dirname "$(find "$prefix" -name teleopbench.pc -print -quit)")
[[ -f $pcdir/teleopbench-retarget.pc ]] || fail "no teleopbench-retarget.pc under the prefix"
include=$prefix/include/teleopbench
for header in retarget/graph/graph.h retarget/nodes/so101_pipelines.h devices/leader_device.h sim/mujoco/model.h; do
  [[ -f $include/$header ]] || fail "not installed: include/teleopbench/$header"
done
# Headers that include a PRIVATE dependency (yaml-cpp, MuJoCo; all of retarget/yaml/) and the CLI's are not part of
# the package.
for header in retarget/pipeline/yaml_support.h retarget/yaml sim/mujoco/position_actuator.h \
  sim/cli/usage.h; do
  [[ ! -e $include/$header ]] || fail "installed, but private: include/teleopbench/$header"
done
export PKG_CONFIG_PATH=$pcdir

# 1. Every retarget/ and devices/ header, compiled; the dependency list names every file the compiler read.
# MuJoCo's and Mesa's headers sit on the default include path (/usr/include), so "no -I for them" proves nothing:
# the files read do.
leaks='/(mujoco|GL|GLES[0-9]*|EGL|KHR)/'
(cd "$include" && find retarget devices -name '*.h' | sort | sed 's/.*/#include "&"/') >"$work/all_headers.cc"
count=$(wc -l <"$work/all_headers.cc")
[[ $count -gt 40 ]] || fail "only $count retarget/devices headers installed"
# shellcheck disable=SC2046  # pkg-config's flags are meant to be split
"$cxx" -std=c++20 -fsyntax-only -MD -MF "$work/all_headers.d" -MT headers \
  $(pkg-config --cflags teleopbench-pipeline teleopbench-replay teleopbench-feetech) "$work/all_headers.cc" \
  2>"$work/headers.err" || fail "the installed headers do not compile on their own: $(head -5 "$work/headers.err")"
if grep -qE "$leaks" "$work/all_headers.d"; then
  fail "retarget/devices headers read MuJoCo/GL headers: $(grep -oE "[^ ]*${leaks}[^ ]*" "$work/all_headers.d" | head -3)"
fi
# The check can fail: the same scan flags a file that does include MuJoCo.
echo '#include <mujoco/mujoco.h>' >"$work/mujoco.cc"
"$cxx" -std=c++20 -E -M -MF "$work/mujoco.d" "$work/mujoco.cc" >/dev/null || fail "cannot preprocess $work/mujoco.cc"
grep -qE "$leaks" "$work/mujoco.d" || fail "the leak scan does not recognise <mujoco/mujoco.h>"

# 2. The consumer project through find_package.
scene=$prefix/share/teleopbench/scenes/so101_follower.xml
expected_action='action: shoulder_pan=0.1000 shoulder_lift=-0.2000 elbow_flex=0.3000 wrist_flex=0.4000 wrist_roll=-0.5000 gripper=0.6000'
consumer=$work/consumer
cmake -S "$source/tests/install/consumer" -B "$consumer" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_PREFIX_PATH="$prefix" >"$work/configure.log" 2>&1 ||
  fail "configuring the consumer: $(grep -A5 -m1 'Error' "$work/configure.log" || tail -5 "$work/configure.log")"
cmake --build "$consumer" -j2 >"$work/build.log" 2>&1 || fail "building the consumer: $(grep -m3 -A3 'error' "$work/build.log")"
"$consumer/so101_joint_frame" >"$work/frame.out" 2>&1 || fail "so101_joint_frame: $(cat "$work/frame.out")"
[[ $(cat "$work/frame.out") == "$expected_action" ]] || fail "so101_joint_frame printed: $(cat "$work/frame.out")"
"$consumer/so101_follower_step" "$scene" >"$work/step.out" 2>&1 || fail "so101_follower_step: $(cat "$work/step.out")"
grep -q '^after 1.0 s:' "$work/step.out" || fail "so101_follower_step printed: $(cat "$work/step.out")"
if readelf -d "$consumer/so101_joint_frame" | grep -q 'NEEDED.*libmujoco'; then
  fail "so101_joint_frame links only teleopbench::retarget, yet needs libmujoco"
fi

# 3. The same programs, each from one command line through pkg-config.
# shellcheck disable=SC2046
"$cxx" -std=c++20 -O1 "$source/tests/install/consumer/so101_joint_frame.cc" -o "$work/pc_frame" \
  $(pkg-config --cflags --libs teleopbench-retarget) 2>"$work/pc_frame.err" ||
  fail "pkg-config build of so101_joint_frame: $(head -5 "$work/pc_frame.err")"
"$work/pc_frame" >"$work/pc_frame.out" 2>&1 || fail "pkg-config so101_joint_frame: $(cat "$work/pc_frame.out")"
[[ $(cat "$work/pc_frame.out") == "$expected_action" ]] || fail "pkg-config so101_joint_frame printed: $(cat "$work/pc_frame.out")"
# shellcheck disable=SC2046
"$cxx" -std=c++20 -O1 "$source/tests/install/consumer/so101_follower_step.cc" -o "$work/pc_step" \
  $(pkg-config --cflags --libs teleopbench) 2>"$work/pc_step.err" ||
  fail "pkg-config build of so101_follower_step: $(head -5 "$work/pc_step.err")"
"$work/pc_step" "$scene" >"$work/pc_step.out" 2>&1 || fail "pkg-config so101_follower_step: $(cat "$work/pc_step.out")"

# 4. The Python module, from the prefix.
python_note="no Python module"
if [[ $python != - ]]; then
  site=$prefix/$python_dir
  compgen -G "$site/teleopbench.*.so" >/dev/null || fail "the Python module is not installed in $python_dir"
  (cd "$work" && env "${python_env[@]}" PYTHONPATH="$site" "$python" "$source/tests/install/python_frame.py" "$site") \
    >"$work/python.out" 2>&1 || fail "the installed Python module: $(tail -5 "$work/python.out")"
  python_note=$(cat "$work/python.out")
fi

echo "install_embed: OK ($count headers; $(cat "$work/frame.out"); $python_note)"
