#!/usr/bin/env bash
# check_layering.sh ROOT: greps the #include lines under ROOT/retarget and ROOT/devices and fails if a lower layer
# reaches up. target_link_libraries already stops a lower target from *linking* MuJoCo or the
# graph, but a stray header include can still compile through a transitive include path, so we check the text too.
#
# Rules:
#   retarget/ and devices/: no MuJoCo (<mujoco/...>, "mujoco..."), no GL/GLES/EGL/OSMesa/GLFW, no "sim/...".
#   sim/mujoco/, sim/scoring/ and sim/render/ (the leaves): of retarget/ only retarget/core/; no devices/; no
#                           sim/loop or sim/cli.
#   sim/scoring/:           no MuJoCo, not even through sim/mujoco/.
#   sim/:                   no GL outside sim/render/, the one place that renders (sim/loop and sim/cli compose
#                           everything else).
#   retarget/:              no "devices/..." (devices sit beside the graph, not under it).
#   devices/:               of retarget/ only retarget/core/ (so a device driver never drags in the graph,
#                           nodes, pipeline files or kinematics).
#
# Usage:
#   check_layering.sh ROOT         exit 0 and "layering: ok (N files checked)", or exit 1 listing file:line per hit
#   check_layering.sh --self-test  builds throw-away trees with known-good and known-bad includes and checks that
#                                  this script accepts and rejects them (exit 0 when it behaves, 1 otherwise)
# Exit 2 means a usage error (bad arguments, ROOT/retarget missing), so a misconfigured test cannot pass silently.
set -euo pipefail

# An include directive, allowing the spacing the preprocessor allows ("#  include", "# include").
readonly inc='^[[:space:]]*#[[:space:]]*include[[:space:]]*'
# Forbidden in both folders. "mujoco" has no slash so that <mujoco/mujoco.h>, <mujoco.h> and "mujoco_*.h" all hit.
readonly no_sim_or_gl="${inc}[<\"](mujoco|GL/|GLES[0-9]*/|EGL/|GLFW/|sim/)"
readonly no_devices="${inc}[<\"]devices/"
readonly any_retarget="${inc}[<\"]retarget/"
readonly retarget_core="${inc}[<\"]retarget/core/"
readonly gl="${inc}[<\"](GL/|GLES[0-9]*/|EGL/|GLFW/)"
readonly mujoco_or_sim_mujoco="${inc}[<\"](mujoco|sim/mujoco/)"
readonly sim_composers="${inc}[<\"]sim/(loop|cli)/"

usage() {
  echo "usage: $0 ROOT | --self-test" >&2
}

# grep, but "no match" (status 1) is a normal answer here; only status 2 (unreadable file, bad pattern) is an error.
grep_includes() {
  local pattern=$1
  shift
  grep -nHIE -- "$pattern" "$@" || [ $? -eq 1 ]
}

# Prints each violation as "path:line: why: text" and the summary; returns 0 (clean) or 1 (violations).
check_tree() {
  local root=$1
  if [ ! -d "$root/retarget" ]; then
    echo "check_layering: $root/retarget does not exist (is ROOT the repository root?)" >&2
    return 2
  fi
  # Paths are printed relative to ROOT, which is what a reader wants to click on.
  cd "$root"

  local dirs=(retarget)
  # devices/ may legitimately be empty or absent while it is being written; retarget/ may not.
  if [ -d devices ]; then dirs+=(devices); fi

  local files=() retarget_files=() devices_files=()
  mapfile -d '' files < <(find "${dirs[@]}" -type f -print0 | sort -z)
  mapfile -d '' retarget_files < <(find retarget -type f -print0 | sort -z)
  if [ -d devices ]; then mapfile -d '' devices_files < <(find devices -type f -print0 | sort -z); fi

  local hits=""
  if [ ${#files[@]} -gt 0 ]; then
    hits+=$(grep_includes "$no_sim_or_gl" "${files[@]}" | sed 's/^\([^:]*:[0-9]*\):/\1: MuJoCo, GL or sim include: /')
    hits+=$'\n'
  fi
  if [ ${#retarget_files[@]} -gt 0 ]; then
    hits+=$(grep_includes "$no_devices" "${retarget_files[@]}" | sed 's/^\([^:]*:[0-9]*\):/\1: retarget includes devices: /')
    hits+=$'\n'
  fi
  if [ ${#devices_files[@]} -gt 0 ]; then
    # ERE has no negative look-ahead, so take every retarget/ include and drop the allowed retarget/core/ ones.
    hits+=$(grep_includes "$any_retarget" "${devices_files[@]}" | { grep -vE "^[^:]*:[0-9]*:${retarget_core#^}" || [ $? -eq 1 ]; } |
      sed 's/^\([^:]*:[0-9]*\):/\1: devices may include only retarget\/core: /')
    hits+=$'\n'
  fi
  # sim/: its leaves mujoco/, scoring/ and render/ include only retarget/core of the engine, no devices and no
  # composer (loop/, cli/); scoring/ never MuJoCo; nothing in sim/ but render/ includes GL.
  local sim_leaf_files=() scoring_files=() sim_files=() sim_gl_free_files=()
  if [ -d sim ]; then
    mapfile -d '' sim_files < <(find sim -type f \( -name '*.h' -o -name '*.cc' \) -print0 | sort -z)
    mapfile -d '' sim_gl_free_files < <(find sim -path sim/render -prune -o -type f \( -name '*.h' -o -name '*.cc' \) -print0 | sort -z)
    mapfile -d '' sim_leaf_files < <(find sim/mujoco sim/scoring sim/render -type f \( -name '*.h' -o -name '*.cc' \) -print0 2>/dev/null | sort -z)
    mapfile -d '' scoring_files < <(find sim/scoring -type f \( -name '*.h' -o -name '*.cc' \) -print0 2>/dev/null | sort -z)
    files+=("${sim_files[@]}")
  fi
  if [ ${#sim_leaf_files[@]} -gt 0 ]; then
    hits+=$(grep_includes "$any_retarget" "${sim_leaf_files[@]}" | { grep -vE "^[^:]*:[0-9]*:${retarget_core#^}" || [ $? -eq 1 ]; } |
      sed 's/^\([^:]*:[0-9]*\):/\1: sim\/mujoco and sim\/scoring may include only retarget\/core: /')
    hits+=$'\n'
    hits+=$(grep_includes "$no_devices" "${sim_leaf_files[@]}" | sed 's/^\([^:]*:[0-9]*\):/\1: a sim leaf includes devices: /')
    hits+=$'\n'
    hits+=$(grep_includes "$sim_composers" "${sim_leaf_files[@]}" | sed 's/^\([^:]*:[0-9]*\):/\1: a sim leaf includes sim\/loop or sim\/cli: /')
    hits+=$'\n'
  fi
  if [ ${#scoring_files[@]} -gt 0 ]; then
    hits+=$(grep_includes "$mujoco_or_sim_mujoco" "${scoring_files[@]}" | sed 's/^\([^:]*:[0-9]*\):/\1: sim\/scoring includes MuJoCo: /')
    hits+=$'\n'
  fi
  if [ ${#sim_gl_free_files[@]} -gt 0 ]; then
    hits+=$(grep_includes "$gl" "${sim_gl_free_files[@]}" | sed 's/^\([^:]*:[0-9]*\):/\1: GL include in sim outside sim\/render: /')
    hits+=$'\n'
  fi
  # Drop the blank separators.
  hits=$(printf '%s' "$hits" | sed '/^$/d')

  if [ -n "$hits" ]; then
    printf '%s\n' "$hits"
    echo "layering: FAILED ($(printf '%s\n' "$hits" | wc -l) violation(s) in ${#files[@]} files)"
    return 1
  fi
  echo "layering: ok (${#files[@]} files checked)"
}

# Runs this script (as a separate process, exactly as CTest does) on a generated tree and compares the outcome.
# Args: a label, the expected exit status, an expected output fragment (or ""), then "relative/path=content" pairs.
self_test_case() {
  local label=$1 want_rc=$2 want_text=$3
  shift 3
  local tree
  tree=$(mktemp -d)
  mkdir -p "$tree/retarget/core" "$tree/devices"
  local spec path
  for spec in "$@"; do
    path=${spec%%=*}
    mkdir -p "$(dirname "$tree/$path")"
    printf '%b\n' "${spec#*=}" >"$tree/$path"
  done
  local out rc=0
  out=$(bash "$self" "$tree" 2>&1) || rc=$?
  rm -rf "$tree"
  if [ "$rc" -ne "$want_rc" ]; then
    echo "self-test FAIL [$label]: exit $rc, want $want_rc; output:"
    printf '%s\n' "$out" | sed 's/^/    /'
    return 1
  fi
  if [ -n "$want_text" ] && ! grep -qF -- "$want_text" <<<"$out"; then
    echo "self-test FAIL [$label]: output lacks '$want_text'; output:"
    printf '%s\n' "$out" | sed 's/^/    /'
    return 1
  fi
  echo "self-test ok   [$label]"
}

self_test() {
  local failed=0
  local good_core='retarget/core/error.h=#pragma once\n#include <string>\n#include "retarget/core/joint_state.h"'
  local good_dev='devices/fake.h=#pragma once\n#include <vector>\n#include "retarget/core/joint_state.h"'
  # Mentions in comments and strings are not includes and must not trip the check.
  local good_comment='retarget/graph/a.cc=// we never #include <mujoco/mujoco.h> here\nconst char* s = "sim/model.h";'

  self_test_case "clean tree passes" 0 "layering: ok (3 files checked)" \
    "$good_core" "$good_dev" "$good_comment" || failed=1
  self_test_case "retarget <mujoco/mujoco.h>" 1 "retarget/graph/bad.h:3: MuJoCo" \
    "$good_core" 'retarget/graph/bad.h=#pragma once\n\n#include <mujoco/mujoco.h>' || failed=1
  self_test_case 'retarget "mujoco.h"' 1 "retarget/nodes/bad.cc:1:" \
    "$good_core" 'retarget/nodes/bad.cc=#include "mujoco.h"' || failed=1
  self_test_case "retarget <GL/osmesa.h>, odd spacing" 1 "retarget/bad.cc:2:" \
    "$good_core" 'retarget/bad.cc=int x;\n  #  include   <GL/osmesa.h>' || failed=1
  self_test_case 'retarget "sim/..."' 1 "retarget/pipeline/bad.cc:1:" \
    'retarget/pipeline/bad.cc=#include "sim/model.h"' || failed=1
  self_test_case 'retarget "devices/..."' 1 "retarget/graph/bad.cc:1: retarget includes devices" \
    'retarget/graph/bad.cc=#include "devices/fake_device.h"' || failed=1
  self_test_case "devices <EGL/egl.h>" 1 "devices/bad.cc:1:" \
    "$good_dev" 'devices/bad.cc=#include <EGL/egl.h>' || failed=1
  self_test_case "devices <mujoco/mujoco.h>" 1 "devices/feetech/bad.cc:2:" \
    'devices/feetech/bad.cc=#include <cstdint>\n#include <mujoco/mujoco.h>' || failed=1
  self_test_case 'devices "retarget/graph/..."' 1 "devices/bad.h:1: devices may include only retarget/core" \
    "$good_dev" 'devices/bad.h=#include "retarget/graph/graph.h"' || failed=1
  self_test_case 'devices "retarget/nodes/..."' 1 "devices/bad.h:1:" \
    'devices/bad.h=#include "retarget/nodes/joint_state_source.h"' || failed=1
  self_test_case 'devices "retarget/pipeline/..."' 1 "devices/bad.h:1:" \
    'devices/bad.h=#include "retarget/pipeline/pipeline_file.h"' || failed=1
  self_test_case "every violation is listed" 1 "layering: FAILED (2 violation(s)" \
    'retarget/a.h=#include <mujoco/mujoco.h>' 'devices/b.h=#include "retarget/graph/graph.h"' || failed=1
  local good_sim='sim/mujoco/m.cc=#include <mujoco/mujoco.h>\n#include "retarget/core/error.h"\n#include "sim/mujoco/model.h"'
  local good_loop='sim/loop/l.cc=#include "devices/leader_device.h"\n#include "retarget/graph/graph.h"\n#include "sim/mujoco/model.h"'
  self_test_case "sim: leaves on core, composers on anything" 0 "layering: ok (5 files checked)" \
    "$good_core" "$good_dev" "$good_comment" "$good_sim" "$good_loop" || failed=1
  self_test_case 'sim/mujoco "retarget/graph/..."' 1 "sim/mujoco/bad.cc:1: sim/mujoco and sim/scoring may include only" \
    'sim/mujoco/bad.cc=#include "retarget/graph/graph.h"' || failed=1
  self_test_case 'sim/scoring <mujoco/mujoco.h>' 1 "sim/scoring/bad.h:1: sim/scoring includes MuJoCo" \
    'sim/scoring/bad.h=#include <mujoco/mujoco.h>' || failed=1
  self_test_case 'sim/scoring "devices/..."' 1 "sim/scoring/bad.h:1: a sim leaf includes devices" \
    'sim/scoring/bad.h=#include "devices/leader_device.h"' || failed=1
  self_test_case 'sim/mujoco "sim/loop/..."' 1 "sim/mujoco/bad.h:1: a sim leaf includes sim/loop or sim/cli" \
    'sim/mujoco/bad.h=#include "sim/loop/closed_loop.h"' || failed=1
  self_test_case 'sim/loop <GL/osmesa.h>' 1 "sim/loop/bad.cc:1: GL include in sim outside sim/render" \
    'sim/loop/bad.cc=#include <GL/osmesa.h>' || failed=1
  self_test_case 'sim/render <GL/osmesa.h> <EGL/egl.h> "sim/mujoco/..."' 0 "layering: ok" \
    'sim/render/r.cc=#include <GL/osmesa.h>\n#include <EGL/egl.h>\n#include "sim/mujoco/model.h"' || failed=1
  self_test_case 'sim/render "sim/loop/..."' 1 "sim/render/bad.h:1: a sim leaf includes sim/loop or sim/cli" \
    'sim/render/bad.h=#include "sim/loop/closed_loop.h"' || failed=1

  # A missing ROOT/retarget is a usage error, not a pass.
  local empty out rc=0
  empty=$(mktemp -d)
  out=$(bash "$self" "$empty" 2>&1) || rc=$?
  rmdir "$empty"
  if [ "$rc" -eq 2 ]; then echo "self-test ok   [missing ROOT/retarget is exit 2]"; else
    echo "self-test FAIL [missing ROOT/retarget]: exit $rc, want 2: $out"
    failed=1
  fi

  if [ "$failed" -ne 0 ]; then
    echo "check_layering self-test: FAILED"
    return 1
  fi
  echo "check_layering self-test: ok"
}

self=$(realpath "${BASH_SOURCE[0]}")

if [ $# -ne 1 ]; then
  usage
  exit 2
fi
case $1 in
  --self-test) self_test ;;
  -h | --help) usage ;;
  -*)
    usage
    exit 2
    ;;
  *) check_tree "$1" ;;
esac
