#!/usr/bin/env bash
# `teleopbench emulate so101` + `teleopbench calibrate`, scripted: the emulator runs as its own process, the
# calibration is written as LeRobot JSON, and the emulator stops promptly on SIGTERM.
#
#   bash tests/devices/device_cli_test.sh <teleopbench binary>
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_lib.sh" device_cli "$@"
emulator_pid=""
on_exit 'if [[ -n "$emulator_pid" ]] && kill -0 "$emulator_pid" 2>/dev/null; then kill -KILL "$emulator_pid"; fi'

"$bin" emulate so101 --link "$work/so101" --synthetic 2>"$work/emulate.log" &
emulator_pid=$!
for _ in $(seq 100); do [[ -e "$work/so101" ]] && break; sleep 0.05; done
[[ -e "$work/so101" ]] || fail "the emulator did not create $work/so101: $(cat "$work/emulate.log")"

"$bin" calibrate --port "$work/so101" --out "$work/calib.json" --yes --sweep-seconds 1.1 </dev/null \
  2>"$work/calibrate.log" || fail "calibrate: $(cat "$work/calibrate.log")"
for joint in shoulder_pan shoulder_lift elbow_flex wrist_flex wrist_roll gripper; do
  grep -q "\"$joint\": {" "$work/calib.json" || fail "no $joint in calib.json: $(cat "$work/calib.json")"
done
grep -q '"homing_offset"' "$work/calib.json"
ls "$work" | grep -q '\.tmp' && fail "a temporary file was left behind"

# Feetech's 250000 baud (set through termios2, no termios constant) on the same bus, into a folder made for it; a rate
# the driver cannot set is refused in one line that lists the rates it can.
"$bin" calibrate --port "$work/so101" --baud 250000 --out "$work/calibrations/250k/calib.json" --yes \
  --sweep-seconds 1.1 </dev/null 2>"$work/calibrate_250k.log" ||
  fail "calibrate at 250000: $(cat "$work/calibrate_250k.log")"
grep -q '"gripper": {' "$work/calibrations/250k/calib.json" || fail "calibrate at 250000 wrote no gripper"
set +e
"$bin" calibrate --port "$work/so101" --baud 123456 --out "$work/x.json" --yes 2>"$work/baud.log"
code=$?
set -e
[[ $code -eq 1 && $(wc -l <"$work/baud.log") -eq 1 ]] || fail "--baud 123456 exited with $code: $(cat "$work/baud.log")"
grep -q "unsupported baud rate 123456 for '$work/so101'; supported: \[.*128000, .*250000, " "$work/baud.log" ||
  fail "--baud 123456: $(cat "$work/baud.log")"

# A missing port is named in a one-line error, exit code 1.
set +e
"$bin" calibrate --port "$work/missing" --out "$work/x.json" --yes 2>"$work/missing.log"
code=$?
set -e
[[ $code -eq 1 ]] || fail "exit code $code for a missing port"
grep -q "'$work/missing'" "$work/missing.log" || fail "error does not name the port: $(cat "$work/missing.log")"

kill -TERM "$emulator_pid"
for _ in $(seq 40); do kill -0 "$emulator_pid" 2>/dev/null || break; sleep 0.05; done
if kill -0 "$emulator_pid" 2>/dev/null; then fail "the emulator did not stop within 2 s of SIGTERM"; fi
wait "$emulator_pid" || fail "the emulator exited with an error: $(cat "$work/emulate.log")"
emulator_pid=""
[[ ! -e "$work/so101" ]] || fail "the link was not removed"
# `record --device emulated`: the real driver on an in-process emulator, recorded to MCAP and read back.
"$bin" record --device emulated --out "$work/emulated.mcap" --duration 0.5 2>"$work/record.log" ||
  fail "record --device emulated: $(cat "$work/record.log")"
"$bin" inspect "$work/emulated.mcap" >"$work/inspect.log"
grep -q "leader/joint_state " "$work/inspect.log" || fail "no joint_state channel: $(cat "$work/inspect.log")"
# Faults (retried timeouts) depend on how busy the machine is, so only the outcome is checked: frames were written.
grep -qE "wrote [1-9][0-9]* frames" "$work/record.log" || fail "no frames recorded: $(cat "$work/record.log")"


# emulate --link never replaces someone's file: refused (exit 1), the file untouched.
echo "precious" >"$work/taken"
set +e
"$bin" emulate so101 --link "$work/taken" --duration 1 2>"$work/taken.log"
code=$?
set -e
[[ $code -eq 1 ]] || fail "emulate onto a regular file exited with $code: $(cat "$work/taken.log")"
grep -q "'$work/taken' exists and is not a link to a pseudo-terminal" "$work/taken.log" ||
  fail "emulate onto a file: $(cat "$work/taken.log")"
[[ $(cat "$work/taken") == precious ]] || fail "emulate changed the file at --link"

# An unplug during a recording is reported when it happens and in the summary, with its times. The unplug comes 2 s
# after the emulator starts, so that the recorder (a slow start under the sanitizers on a busy machine) is reading.
"$bin" emulate so101 --link "$work/unplug" --synthetic --unplug-after 2 --replug-after 0.6 --duration 6 \
  2>"$work/unplug_emulate.log" &
emulator_pid=$!
for _ in $(seq 100); do [[ -e "$work/unplug" ]] && break; sleep 0.05; done
"$bin" record --device "so101:$work/unplug" --out "$work/unplug.mcap" --duration 3.5 2>"$work/unplug_record.log" ||
  fail "record across an unplug: $(cat "$work/unplug_record.log")"
wait "$emulator_pid" || true
emulator_pid=""
grep -qE "record: the device disconnected at [0-9.]+ s" "$work/unplug_record.log" ||
  fail "no disconnect report: $(cat "$work/unplug_record.log")"
grep -qE "record: the device reconnected at [0-9.]+ s, after [0-9.]+ s without data" "$work/unplug_record.log" ||
  fail "no reconnect report: $(cat "$work/unplug_record.log")"
grep -qE "record: the device was away 1 time\(s\), [0-9.]+ s in all" "$work/unplug_record.log" ||
  fail "no away summary: $(cat "$work/unplug_record.log")"
# ... and inspect lists the hole it left, which the average rate would hide.
"$bin" inspect "$work/unplug.mcap" >"$work/unplug_inspect.log"
grep -qE "gaps: [1-9][0-9]* longer than 10 sample periods \(median period [0-9.]+ ms\): [0-9.]+ s after" \
  "$work/unplug_inspect.log" || fail "inspect shows no gap: $(cat "$work/unplug_inspect.log")"

echo "device cli: ok"
