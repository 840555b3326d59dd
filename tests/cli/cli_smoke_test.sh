#!/usr/bin/env bash
# Smoke test of the teleopbench executable (the idea of MuJoCo's testspeed_test.sh): run it as a user would and
# check exit codes and key output lines.
#
#   bash tests/cli/cli_smoke_test.sh <teleopbench binary> <source dir>
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_lib.sh" cli_smoke "$@"
pipeline="$src/scenes/pipelines/so101_joint_mirror.yaml"
frames="$src/tests/data/so101_mirror.frames.jsonl"
bad_frames="$src/tests/data/so101_mirror_bad.frames.jsonl"

first_action='{"t_ns":0,"outputs":{"action":{"action_flat":[0.1,0.2,0.3,0.4,0.5,0.6]}}}'
last_action='{"t_ns":30000000,"outputs":{"action":{"action_flat":[-0.5,0.25,1.5,-1,0,0.75]}}}'

# --help lists the subcommand; --version prints the version.
help=$("$bin" --help) || fail "--help exited with $?"
grep -q '^  retarget ' <<<"$help" || fail "--help does not list retarget: $help"
version=$("$bin" --version) || fail "--version exited with $?"
[[ $version =~ ^teleopbench\ [0-9]+\.[0-9]+\.[0-9]+$ ]] || fail "--version printed '$version'"
retarget_help=$("$bin" retarget --help) || fail "retarget --help exited with $?"
grep -q -- '--pipeline' <<<"$retarget_help" || fail "retarget --help does not show --pipeline"

# A subcommand is required.
if "$bin" >/dev/null 2>"$work/no_command.err"; then fail "no subcommand exited with 0"; fi
grep -q '^teleopbench: error: ' "$work/no_command.err" || fail "no subcommand: $(cat "$work/no_command.err")"

# The example pipeline on a small frames file, to --out.
"$bin" retarget --pipeline "$pipeline" --frames "$frames" --out "$work/out.jsonl" 2>"$work/run.err" ||
  fail "retarget exited with $?: $(cat "$work/run.err")"
[[ $(wc -l <"$work/out.jsonl") -eq 4 ]] || fail "expected 4 output lines, got $(wc -l <"$work/out.jsonl")"
[[ $(sed -n 1p "$work/out.jsonl") == "$first_action" ]] || fail "line 1: $(sed -n 1p "$work/out.jsonl")"
[[ $(sed -n 2p "$work/out.jsonl") == "${first_action/\"t_ns\":0/\"t_ns\":10000000}" ]] ||
  fail "line 2 (held action): $(sed -n 2p "$work/out.jsonl")"
[[ $(sed -n 4p "$work/out.jsonl") == "$last_action" ]] || fail "line 4: $(sed -n 4p "$work/out.jsonl")"
grep -q '^teleopbench retarget: 4 frames, mean Graph::Compute time [0-9.]* us per frame$' "$work/run.err" ||
  fail "summary: $(cat "$work/run.err")"
[[ $(ls -A "$work" | grep -c '\.tmp$' || true) -eq 0 ]] || fail "a temporary file was left behind"

# The same to stdout.
[[ $("$bin" retarget --pipeline "$pipeline" --frames "$frames" 2>/dev/null | sed -n 4p) == "$last_action" ]] ||
  fail "stdout output differs"

# No frames (empty input): an empty output and a summary that says so; one frame is "1 frame".
"$bin" retarget --pipeline "$pipeline" --frames - --out "$work/none.jsonl" </dev/null 2>"$work/none.err" ||
  fail "retarget on no frames exited with $?: $(cat "$work/none.err")"
[[ -f $work/none.jsonl && ! -s $work/none.jsonl ]] || fail "no frames: the output is not an empty file"
[[ $(cat "$work/none.err") == "teleopbench retarget: no frames" ]] || fail "no frames: $(cat "$work/none.err")"
head -n 1 "$frames" | "$bin" retarget --pipeline "$pipeline" --frames - >/dev/null 2>"$work/one.err" ||
  fail "retarget on one frame exited with $?: $(cat "$work/one.err")"
grep -q '^teleopbench retarget: 1 frame, mean' "$work/one.err" || fail "one frame: $(cat "$work/one.err")"

# A bad frame line: exit 1, one error line naming the file and line 3, and no output file (nor a temporary one).
status=0
"$bin" retarget --pipeline "$pipeline" --frames "$bad_frames" --out "$work/bad.jsonl" 2>"$work/bad.err" || status=$?
[[ $status -eq 1 ]] || fail "bad frames exited with $status"
[[ $(wc -l <"$work/bad.err") -eq 1 ]] || fail "expected one error line: $(cat "$work/bad.err")"
grep -q "^teleopbench: error: .*so101_mirror_bad.frames.jsonl:3: leaf 'leader' input 'deviceio_joint_state'" \
  "$work/bad.err" || fail "bad frames message: $(cat "$work/bad.err")"
[[ ! -e "$work/bad.jsonl" ]] || fail "a failed run left $work/bad.jsonl"
[[ $(ls -A "$work" | grep -c '\.tmp$' || true) -eq 0 ]] || fail "a failed run left a temporary file"

# A failed run does not touch an existing output file.
cp "$work/out.jsonl" "$work/keep.jsonl"
"$bin" retarget --pipeline "$pipeline" --frames "$bad_frames" --out "$work/keep.jsonl" 2>/dev/null && fail "exit 0"
cmp -s "$work/out.jsonl" "$work/keep.jsonl" || fail "a failed run changed an existing output file"

# A bad pipeline file: its line in the message.
printf 'nodes:\n  - id: x\n    kind: Foo\noutputs: {a: [x, y]}\n' >"$work/bad.yaml"
status=0
"$bin" retarget --pipeline "$work/bad.yaml" --frames "$frames" 2>"$work/pipe.err" >/dev/null || status=$?
[[ $status -eq 1 ]] || fail "bad pipeline exited with $status"
grep -q "^teleopbench: error: .*bad.yaml:3: node 'x': unknown kind 'Foo'" "$work/pipe.err" ||
  fail "bad pipeline message: $(cat "$work/pipe.err")"

# stdin: two piped lines give two answers.
line1=$(sed -n 1p "$frames")
line2=$(sed -n 2p "$frames")
piped=$(printf '%s\n%s\n' "$line1" "$line2" | "$bin" retarget --pipeline "$pipeline" --frames - 2>/dev/null)
[[ $(wc -l <<<"$piped") -eq 2 ]] || fail "piped stdin: expected 2 lines, got: $piped"

# Interactive: each answer arrives before the next frame is sent (the output is flushed per line).
coproc RETARGET { "$bin" retarget --pipeline "$pipeline" --frames - 2>/dev/null; }
# Copied at once: bash unsets the coproc's variables as soon as it has reaped the process.
retarget_pid=$RETARGET_PID
to_tb=${RETARGET[1]}
from_tb=${RETARGET[0]}
echo "$line1" >&"$to_tb"
read -r -t 10 answer1 <&"$from_tb" || fail "no answer to the first frame within 10 s (output not flushed?)"
[[ $answer1 == "$first_action" ]] || fail "interactive answer 1: $answer1"
echo "$line2" >&"$to_tb"
read -r -t 10 answer2 <&"$from_tb" || fail "no answer to the second frame within 10 s"
[[ $answer2 == "${first_action/\"t_ns\":0/\"t_ns\":10000000}" ]] || fail "interactive answer 2: $answer2"
exec {to_tb}>&-
wait "$retarget_pid" || fail "interactive run exited with $?"

# render: one still as PNG (the 8-byte PNG signature, the size in its IHDR), and errors that name what is wrong.
"$bin" render "$src/scenes/so101_follower.xml" --keyframe home --joint shoulder_pan=0.5 --camera front \
  --size 96x64 --out "$work/still.png" 2>"$work/render.err" || fail "render exited with $?: $(cat "$work/render.err")"
[[ $(head -c 8 "$work/still.png" | od -An -tx1 | tr -d ' \n') == 89504e470d0a1a0a ]] || fail "render wrote no PNG"
[[ $(od -An -tu1 -j16 -N8 "$work/still.png" | tr -s ' ') == " 0 0 0 96 0 0 0 64" ]] || fail "render: wrong PNG size"
status=0
"$bin" render "$src/scenes/so101_follower.xml" --joint elbow=1 --out "$work/x.png" 2>"$work/render_joint.err" || status=$?
[[ $status -eq 2 ]] || fail "render with an unknown joint exited with $status"
grep -q "has no hinge or slide joint of that name; its hinge and slide joints are \[shoulder_pan, " "$work/render_joint.err" ||
  fail "render joint error: $(cat "$work/render_joint.err")"
status=0
"$bin" render "$src/scenes/so101_follower.xml" --size 9000x10 --out "$work/x.png" 2>/dev/null || status=$?
[[ $status -eq 2 && ! -e "$work/x.png" ]] || fail "render with a bad size exited with $status"

# render from a run's timeseries.csv: the follower at the row nearest --time is the picture of the same joint values
# given by hand, byte for byte; --ghost adds the leader; a time past the run is refused.
(cd "$src" && "$bin" run --duration 1 --out "$work/series_run" >/dev/null 2>&1) || fail "run for the timeseries failed"
series=$work/series_run/timeseries.csv
"$bin" render "$src/scenes/so101_follower.xml" --timeseries "$series" --time 0.5 --camera front --size 96x64 \
  --out "$work/row.png" 2>/dev/null || fail "render --timeseries exited with $?"
joints=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i ~ /^follower_/) col[i] = substr($i, 10) }
  NR > 1 && $1 == 0.5 { for (i in col) printf "--joint %s=%s ", col[i], $i }' "$series")
[[ -n $joints ]] || fail "no row at t_s = 0.5 in $series"
# shellcheck disable=SC2086  # $joints is a list of flags
"$bin" render "$src/scenes/so101_follower.xml" $joints --camera front --size 96x64 --out "$work/by_hand.png" \
  2>/dev/null || fail "render --joint of the row's values exited with $?"
cmp -s "$work/row.png" "$work/by_hand.png" || fail "render --timeseries differs from the row's joints given by hand"
"$bin" render "$src/scenes/so101_follower.xml" --timeseries "$series" --time 0.5 --ghost --camera front --size 96x64 \
  --out "$work/row_ghost.png" 2>/dev/null || fail "render --timeseries --ghost exited with $?"
! cmp -s "$work/row.png" "$work/row_ghost.png" || fail "render --ghost drew no ghost"
status=0
"$bin" render "$src/scenes/so101_follower.xml" --timeseries "$series" --time 5 --out "$work/late.png" \
  2>"$work/late.err" || status=$?
[[ $status -eq 2 && ! -e "$work/late.png" ]] || fail "render --time past the run exited with $status"
grep -qF "render: --time 5: '$series' spans 0 to 1 s" "$work/late.err" || fail "render --time error: $(cat "$work/late.err")"

# --version on every subcommand (the ones --help lists) prints what `teleopbench --version` does, and exits 0.
commands=$(sed -n '/^Subcommands:/,$p' <<<"$help" | awk '/^  [a-z]/ { print $1 }')
[[ $(wc -w <<<"$commands") -ge 10 ]] || fail "--help lists too few subcommands: $commands"
for command in $commands; do
  command_version=$("$bin" "$command" --version 2>&1) || fail "$command --version exited with $?"
  [[ $command_version == "$version" ]] || fail "$command --version printed '$command_version'"
done

# --compression: a help line of plain text, a one-line usage error for a name not in the list, and a warning that
# Isaac Teleop's replay (its mcap library built without zstd and lz4) cannot read a compressed file.
csv="$src/recordings/so101_bipu_startled.csv"
for command in record convert; do
  command_help=$("$bin" "$command" --help)
  grep -qF -- '--compression NAME:{none,zstd,lz4}=none' <<<"$command_help" ||
    fail "$command --help: $(grep -A1 -- --compression <<<"$command_help")"
  ! LC_ALL=C grep -q '[[:cntrl:]]' <<<"$command_help" || fail "$command --help has control characters"
done
status=0
"$bin" convert "$csv" "$work/bogus.mcap" --compression bogus 2>"$work/bogus.err" || status=$?
[[ $status -eq 2 && $(wc -l <"$work/bogus.err") -eq 1 ]] || fail "--compression bogus: exit $status: $(cat "$work/bogus.err")"
grep -qF -- "--compression: bogus not in {none,zstd,lz4}" "$work/bogus.err" || fail "--compression bogus: $(cat "$work/bogus.err")"
warning="warning: --compression zstd: Isaac Teleop's own replay cannot read this file"
"$bin" convert "$csv" "$work/zstd.mcap" --compression ZSTD 2>"$work/zstd.err" || fail "convert --compression ZSTD: $(cat "$work/zstd.err")"
grep -qF "convert: $warning" "$work/zstd.err" || fail "convert --compression zstd gave no warning: $(cat "$work/zstd.err")"
"$bin" inspect "$work/zstd.mcap" | grep -q '^chunks:   [0-9]*, [0-9]* zstd' || fail "convert --compression ZSTD wrote no zstd chunks"
"$bin" record --device synthetic --sim-clock --duration 0.1 --compression lz4 --out "$work/lz4.mcap" 2>"$work/lz4.err" ||
  fail "record --compression lz4: $(cat "$work/lz4.err")"
grep -qF "record: ${warning/zstd/lz4}" "$work/lz4.err" || fail "record --compression lz4 gave no warning: $(cat "$work/lz4.err")"
"$bin" convert "$csv" "$work/none.mcap" --compression none 2>"$work/none.err" || fail "convert --compression none"
! grep -q warning "$work/none.err" || fail "convert --compression none warned: $(cat "$work/none.err")"

# Every output path creates its parent folders (--out of record, retarget, render, run and test; convert's OUT).
new=$work/new
"$bin" record --device synthetic --sim-clock --duration 0.1 --out "$new/record/a/rec.mcap" 2>/dev/null ||
  fail "record into a new folder exited with $?"
"$bin" record --device xr:figure8 --duration 0.1 --out "$new/record_xr/a/rec.mcap" 2>/dev/null ||
  fail "record xr:figure8 into a new folder exited with $?"
"$bin" convert "$csv" "$new/convert/a/trace.mcap" 2>/dev/null || fail "convert to a new folder (MCAP) exited with $?"
"$bin" convert "$new/convert/a/trace.mcap" "$new/convert/b/trace.csv" 2>/dev/null ||
  fail "convert to a new folder (CSV) exited with $?"
"$bin" retarget --pipeline "$pipeline" --frames "$frames" --out "$new/retarget/a/out.jsonl" 2>/dev/null ||
  fail "retarget into a new folder exited with $?"
"$bin" render "$src/scenes/so101_follower.xml" --size 32x32 --out "$new/render/a/still.png" 2>/dev/null ||
  fail "render into a new folder exited with $?"
"$bin" run --duration 0.2 --video=false --plots=false --quiet --out "$new/run/a/out" 2>/dev/null ||
  fail "run into a new folder exited with $?"
printf 'name: tiny\nduration: 0.2\nvideo: false\nplots: false\n' >"$work/tiny.yaml"
"$bin" test "$work/tiny.yaml" --out "$new/test/a/out" --junit "$new/test/b/junit.xml" >/dev/null 2>&1 ||
  fail "test into new folders exited with $?"
for file in record/a/rec.mcap record_xr/a/rec.mcap convert/a/trace.mcap convert/b/trace.csv retarget/a/out.jsonl \
  render/a/still.png run/a/out/report.json test/a/out/tiny/report.json test/b/junit.xml; do
  [[ -s $new/$file ]] || fail "no $file in the new folders: $(cd "$new" && find . | sort)"
done

echo "cli_smoke: OK"
