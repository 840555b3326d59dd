#!/usr/bin/env bash
# `teleopbench emulate so101` + `teleopbench calibrate`, scripted: the emulator runs as its own process, the
# calibration is written as LeRobot JSON, and the emulator stops promptly on SIGTERM.
set -euo pipefail
teleopbench="$1"
dir="$(mktemp -d)"
emulator_pid=""
cleanup() {
  if [[ -n "$emulator_pid" ]] && kill -0 "$emulator_pid" 2>/dev/null; then kill -KILL "$emulator_pid"; fi
  rm -rf "$dir"
}
trap cleanup EXIT

"$teleopbench" emulate so101 --link "$dir/so101" --synthetic 2>"$dir/emulate.log" &
emulator_pid=$!
for _ in $(seq 100); do [[ -e "$dir/so101" ]] && break; sleep 0.05; done
[[ -e "$dir/so101" ]] || { echo "FAIL: the emulator did not create $dir/so101"; cat "$dir/emulate.log"; exit 1; }

"$teleopbench" calibrate --port "$dir/so101" --out "$dir/calib.json" --yes --sweep-seconds 1.1 </dev/null \
  2>"$dir/calibrate.log" || { echo "FAIL: calibrate"; cat "$dir/calibrate.log"; exit 1; }
for joint in shoulder_pan shoulder_lift elbow_flex wrist_flex wrist_roll gripper; do
  grep -q "\"$joint\": {" "$dir/calib.json" || { echo "FAIL: no $joint in calib.json"; cat "$dir/calib.json"; exit 1; }
done
grep -q '"homing_offset"' "$dir/calib.json"
ls "$dir" | grep -q '\.tmp' && { echo "FAIL: a temporary file was left behind"; exit 1; }

# Feetech's 250000 baud (set through termios2, no termios constant) on the same bus, into a folder made for it; a rate
# the driver cannot set is refused in one line that lists the rates it can.
"$teleopbench" calibrate --port "$dir/so101" --baud 250000 --out "$dir/calibrations/250k/calib.json" --yes \
  --sweep-seconds 1.1 </dev/null 2>"$dir/calibrate_250k.log" || { echo "FAIL: calibrate at 250000"; cat "$dir/calibrate_250k.log"; exit 1; }
grep -q '"gripper": {' "$dir/calibrations/250k/calib.json" || { echo "FAIL: calibrate at 250000 wrote no gripper"; exit 1; }
set +e
"$teleopbench" calibrate --port "$dir/so101" --baud 123456 --out "$dir/x.json" --yes 2>"$dir/baud.log"
code=$?
set -e
[[ $code -eq 1 && $(wc -l <"$dir/baud.log") -eq 1 ]] || { echo "FAIL: --baud 123456 exited with $code"; cat "$dir/baud.log"; exit 1; }
grep -q "unsupported baud rate 123456 for '$dir/so101'; supported: \[.*128000, .*250000, " "$dir/baud.log" ||
  { echo "FAIL: --baud 123456: $(cat "$dir/baud.log")"; exit 1; }

# A missing port is named in a one-line error, exit code 1.
set +e
"$teleopbench" calibrate --port "$dir/missing" --out "$dir/x.json" --yes 2>"$dir/missing.log"
code=$?
set -e
[[ $code -eq 1 ]] || { echo "FAIL: exit code $code for a missing port"; exit 1; }
grep -q "'$dir/missing'" "$dir/missing.log" || { echo "FAIL: error does not name the port"; cat "$dir/missing.log"; exit 1; }

kill -TERM "$emulator_pid"
for _ in $(seq 40); do kill -0 "$emulator_pid" 2>/dev/null || break; sleep 0.05; done
if kill -0 "$emulator_pid" 2>/dev/null; then echo "FAIL: the emulator did not stop within 2 s of SIGTERM"; exit 1; fi
wait "$emulator_pid" || { echo "FAIL: the emulator exited with an error"; cat "$dir/emulate.log"; exit 1; }
emulator_pid=""
[[ ! -e "$dir/so101" ]] || { echo "FAIL: the link was not removed"; exit 1; }
# `record --device emulated`: the real driver on an in-process emulator, recorded to MCAP and read back.
"$teleopbench" record --device emulated --out "$dir/emulated.mcap" --duration 0.5 2>"$dir/record.log" ||
  { echo "FAIL: record --device emulated"; cat "$dir/record.log"; exit 1; }
"$teleopbench" inspect "$dir/emulated.mcap" >"$dir/inspect.log"
grep -q "leader/joint_state " "$dir/inspect.log" || { echo "FAIL: no joint_state channel"; cat "$dir/inspect.log"; exit 1; }
# Faults (retried timeouts) depend on how busy the machine is, so only the outcome is checked: frames were written.
grep -qE "wrote [1-9][0-9]* frames" "$dir/record.log" || { echo "FAIL: no frames recorded"; cat "$dir/record.log"; exit 1; }


# emulate --link never replaces someone's file: refused (exit 1), the file untouched.
echo "precious" >"$dir/taken"
set +e
"$teleopbench" emulate so101 --link "$dir/taken" --duration 1 2>"$dir/taken.log"
code=$?
set -e
[[ $code -eq 1 ]] || { echo "FAIL: emulate onto a regular file exited with $code"; cat "$dir/taken.log"; exit 1; }
grep -q "'$dir/taken' exists and is not a link to a pseudo-terminal" "$dir/taken.log" ||
  { echo "FAIL: emulate onto a file: $(cat "$dir/taken.log")"; exit 1; }
[[ $(cat "$dir/taken") == precious ]] || { echo "FAIL: emulate changed the file at --link"; exit 1; }

# An unplug during a recording is reported when it happens and in the summary, with its times. The unplug comes 2 s
# after the emulator starts, so that the recorder (a slow start under the sanitizers on a busy machine) is reading.
"$teleopbench" emulate so101 --link "$dir/unplug" --synthetic --unplug-after 2 --replug-after 0.6 --duration 6 \
  2>"$dir/unplug_emulate.log" &
emulator_pid=$!
for _ in $(seq 100); do [[ -e "$dir/unplug" ]] && break; sleep 0.05; done
"$teleopbench" record --device "so101:$dir/unplug" --out "$dir/unplug.mcap" --duration 3.5 2>"$dir/unplug_record.log" ||
  { echo "FAIL: record across an unplug"; cat "$dir/unplug_record.log"; exit 1; }
wait "$emulator_pid" || true
emulator_pid=""
grep -qE "record: the device disconnected at [0-9.]+ s" "$dir/unplug_record.log" ||
  { echo "FAIL: no disconnect report"; cat "$dir/unplug_record.log"; exit 1; }
grep -qE "record: the device reconnected at [0-9.]+ s, after [0-9.]+ s without data" "$dir/unplug_record.log" ||
  { echo "FAIL: no reconnect report"; cat "$dir/unplug_record.log"; exit 1; }
grep -qE "record: the device was away 1 time\(s\), [0-9.]+ s in all" "$dir/unplug_record.log" ||
  { echo "FAIL: no away summary"; cat "$dir/unplug_record.log"; exit 1; }
# ... and inspect lists the hole it left, which the average rate would hide.
"$teleopbench" inspect "$dir/unplug.mcap" >"$dir/unplug_inspect.log"
grep -qE "gaps: [1-9][0-9]* longer than 10 sample periods \(median period [0-9.]+ ms\): [0-9.]+ s after" \
  "$dir/unplug_inspect.log" || { echo "FAIL: inspect shows no gap"; cat "$dir/unplug_inspect.log"; exit 1; }

echo "device cli: ok"
